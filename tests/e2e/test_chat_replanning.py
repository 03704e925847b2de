"""Issue 16: belief and truth, and replanning. The robot plans on its world (what it believes); the
simulator flies the true world (``--true-world``). When a hatch turns out closed, the robot takes the
connection off its map, says so, replans from where it is and flies on, or explains and asks."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import yaml

from ring_station import ring_world

ROOT = Path(__file__).resolve().parents[2]

#: The ring (leonardo - unity - tranquility - destiny - leonardo) and, as it truly is, with the hatch
#: between Leonardo and Unity (the short way) closed.
RING = ring_world("ring")
RING_TRUTH = ring_world("ring_truth", closed=[("leonardo", "unity")])
#: A line: leonardo - unity - tranquility - destiny; in truth Unity - Tranquility is closed.
LINE = ring_world("line", closed=[("destiny", "leonardo")])
LINE_TRUTH = ring_world("line_truth", closed=[("destiny", "leonardo"), ("unity", "tranquility")])


def _chat(model, belief, truth, lines, tmp_path, *extra):
    world, true_world = tmp_path / "world.yaml", tmp_path / "truth.yaml"
    world.write_text(belief)
    true_world.write_text(truth)
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "chat", "--model", str(model), "--world",
                           str(world), "--true-world", str(true_world), "--json", *extra],
                          input="\n".join(lines) + "\n", capture_output=True, text=True, env=dict(os.environ),
                          cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return [json.loads(line) for line in proc.stdout.splitlines()]


def test_a_closed_hatch_on_the_short_way_is_flown_round_the_other_way(corpus_model, tmp_path):
    saved = tmp_path / "after.yaml"
    [r] = _chat(corpus_model, RING, RING_TRUTH, ["go to unity"], tmp_path, "--save-world", str(saved))
    assert r["symbols"] == ["action(navigate,unity)"]
    assert r["success"] is True, r["reply"]
    assert r["replans"] == [{"closed": ["leonardo", "unity"], "at": "leonardo"}]
    assert r["path"] == ["leonardo", "destiny", "tranquility", "unity"]
    assert "The hatch from Leonardo to Unity is closed" in r["reply"]
    assert "Done: I flew Leonardo → Destiny → Tranquility → Unity" in r["reply"]
    # the world model learnt it: the connection is gone, and the robot is in Unity
    after = yaml.safe_load(saved.read_text())
    assert sorted(sorted(c) for c in after["connections"]) == [["destiny", "leonardo"], ["destiny", "tranquility"],
                                                               ["tranquility", "unity"]]
    assert next(o for o in after["objects"] if o["id"] == "astrobee")["in"] == "unity"


def test_without_a_closed_hatch_nothing_is_replanned(corpus_model, tmp_path):
    [r] = _chat(corpus_model, RING, RING, ["go to unity"], tmp_path)
    assert r["success"] is True and r["replans"] == []
    assert r["path"] == ["leonardo", "unity"]


def test_with_no_other_way_the_robot_explains_and_asks(corpus_model, tmp_path):
    [r] = _chat(corpus_model, LINE, LINE_TRUTH, ["go to destiny"], tmp_path)
    assert r["success"] is False
    assert r["replans"] == [{"closed": ["unity", "tranquility"], "at": "unity"}]
    assert r["path"] == ["leonardo", "unity"]
    assert r["realizable"] is False
    assert r["reply_kind"] == "question" and r["question"], r["reply"]
    assert "The hatch from Unity to Tranquility is closed" in r["reply"]
    assert "Error" not in r["reply"] and "{" not in r["reply"]
    # the closed hatch is not offered back as a repair
    assert "Is Unity connected to Tranquility" not in r["question"]
    assert "Is Tranquility connected to Unity" not in r["question"]


def test_a_scenario_file_takes_a_true_world(tmp_path):
    from pipeline.harness.scenario import load_scenario_config, parse_scenarios

    (tmp_path / "ring.yaml").write_text(RING)
    (tmp_path / "ring_truth.yaml").write_text(RING_TRUTH)
    cfg_file = tmp_path / "scenarios.yaml"
    cfg_file.write_text(yaml.safe_dump({"scenarios": [
        {"name": "closed", "world": str(tmp_path / "ring.yaml"), "true_world": str(tmp_path / "ring_truth.yaml"),
         "utterances": ["go to unity"]}]}))
    [spec] = parse_scenarios(load_scenario_config(cfg_file))
    assert spec.true_world is not None and not spec.true_world.is_connected("leonardo", "unity")
    assert spec.world.is_connected("leonardo", "unity")
