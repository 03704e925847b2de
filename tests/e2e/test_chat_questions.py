"""`dcg chat --json` answers questions, negations and talk in words and never acts on them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dcg.kinds import Kind
from dcg.world import load_world, resolve_world

ROOT = Path(__file__).resolve().parents[2]

#: (utterance, expected kind, words the reply must contain).
TALK = [
    ("where is the drill?", "question", ["The drill is in the JEM."]),
    ("where is the screwdriver?", "question", ["toolbox", "US Lab"]),
    ("is columbus connected to the jem?", "question", ["Not as far as I know", "JEM", "Columbus", "Harmony"]),
    ("is harmony connected to columbus?", "question", ["Yes: Harmony and Columbus are connected by a hatch."]),
    ("where are you?", "question", ["I am in the JEM."]),
    ("how do I get to columbus?", "question", ["JEM → Harmony → Columbus"]),
    ("what is in the us lab?", "question", ["the toolbox", "the screwdriver"]),
    ("what can you do?", "question", ["fly to a module", "pick up an object"]),
    ("help", "question", ["fly to a module", "pick up an object"]),
    ("don't go to columbus", "negated", ["OK, I will not go to Columbus."]),
    ("don't pick up the drill", "negated", ["OK, I will not pick up the drill."]),
    ("thanks", "social", ["Glad to help"]),
    ("stop", "stop", ["Stopping: I am holding position in the JEM."]),
]


def _chat(model, world, lines, *extra):
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "chat", "--model", str(model), "--world", world,
                           "--json", *extra], input="\n".join(lines) + "\n", capture_output=True, text=True,
                          env=dict(os.environ), cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return [json.loads(line) for line in proc.stdout.splitlines()]


@pytest.fixture(scope="module")
def talk_session(corpus_model, tmp_path_factory):
    saved = tmp_path_factory.mktemp("chat") / "world.yaml"
    replies = _chat(corpus_model, "iss", [u for u, _, _ in TALK], "--no-sim", "--save-world", str(saved))
    return replies, saved


@pytest.mark.parametrize("i", range(len(TALK)), ids=[u for u, _, _ in TALK])
def test_each_question_and_remark_is_answered_in_words(talk_session, i):
    replies, _ = talk_session
    utterance, kind, words = TALK[i]
    r = replies[i]
    assert r["utterance"] == utterance
    assert r["kind"] == kind, (r["symbols"], r["reply"])
    assert r["kind"] not in (Kind.ACTION.value, Kind.DECLARATIVE.value)
    for w in words:
        assert w in r["reply"], (w, r["reply"])
    # never a plan, a flight or a spec
    assert r["reply_kind"] != "plan" and r["realizable"] is None and r["success"] is None
    assert r["path"] == [] and "spec_paths" not in r
    assert {"utterance", "kind", "symbols", "reply", "reply_kind", "realizable", "success", "path"} <= set(r)


def test_the_session_leaves_the_world_as_it_was(talk_session):
    replies, saved = talk_session
    assert len(replies) == len(TALK)
    before, after = resolve_world("iss"), load_world(saved)
    assert after.connections == before.connections
    assert {o.id: o.inside for o in after.objects} == {o.id: o.inside for o in before.objects}


def test_help_needs_no_grounder_and_a_question_keeps_the_repair_question(paper_model):
    # the paper's model knows no questions, but "help" still gets the capabilities answer, and it
    # does not disturb the pending repair question, which a "yes" still answers
    replies = _chat(paper_model, "paper_partial", ["go to the columbus capsule", "help", "yes"], "--no-sim")
    assert [r["kind"] for r in replies] == ["action", "question", "answer"]
    assert replies[1]["symbols"] == ["ask_capabilities()"] and replies[1]["reply_kind"] == "answer"
    assert "fly to a module" in replies[1]["reply"]
    assert "I still need to know: Is Harmony connected to Columbus?" in replies[1]["reply"]
    assert replies[2]["realizable"] is True


def test_json_kind_is_the_utterances_kind(paper_model):
    replies = _chat(paper_model, "paper_full", ["go to the columbus capsule", "zzz qqq"], "--no-sim")
    assert [r["kind"] for r in replies] == ["action", "unknown"]
    assert replies[1]["reply_kind"] == "not_understood" and "Try: go to" in replies[1]["reply"]
