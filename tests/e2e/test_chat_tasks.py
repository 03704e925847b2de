"""Issue 17: multi-step tasks from grounded symbols to flown GR(1) controllers.

The controller and session are driven with real :class:`train.grounder.Grounding` objects whose
roots hold task symbols (kind from the one policy, :func:`dcg.kinds.classify_root`), so these tests
check the control side whatever a trained model grounds; the language side is tested in
tests/dcg/test_tasks.py. Each flight is judged on the simulator's true path.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from dcg.kinds import Kind, classify_root
from dcg.symbols import parse_symbol
from dcg.tasks import task_of
from dcg.tree import Phrase
from dcg.world import load_world, resolve_world
from pipeline.control.monitor import TaskMonitor, judge_path
from pipeline.control.session import Session, SimulationOptions
from ring_station import ring_world
from train.grounder import Grounding

ROOT = Path(__file__).resolve().parents[2]

RING = ring_world("ring")


class SymbolGrounder:
    """Stands in for a trained model: each utterance is the text of its root symbols."""

    metadata: dict = {}

    def ground(self, utterance: str, world) -> Grounding:
        root = tuple(parse_symbol(t) for t in utterance.split(" & ")) if utterance.strip() else ()
        kind, reason = classify_root(root, world)
        task = task_of(root, world) if kind == Kind.TASK else None
        return Grounding(utterance, Phrase("S", (), root), root, kind, (), reason, 0.1, 0.0, task=task)


def _session(world, tmp_path, **sim) -> Session:
    return Session(SymbolGrounder(), world, run_dir=tmp_path, simulation=SimulationOptions(**sim))


@pytest.fixture(scope="module")
def iss():
    return resolve_world("iss")


@pytest.fixture()
def ring(tmp_path):
    p = tmp_path / "ring.yaml"
    p.write_text(RING)
    return load_world(p)


def test_ordered_visit_flies_in_order(iss, tmp_path):
    turn = _session(iss, tmp_path).handle("sequence(harmony,columbus) & visit(harmony) & visit(columbus)")
    assert turn.kind == "task" and turn.success, turn.reply
    assert turn.path[0] == "jem" and turn.path.index("harmony") < turn.path.index("columbus")
    assert turn.path[-1] == "columbus"


def test_unordered_visit_of_three_modules(iss, tmp_path):
    turn = _session(iss, tmp_path).handle("visit(us_lab) & visit(node1) & visit(cupola)")
    assert turn.success, turn.reply
    assert {"us_lab", "node1", "cupola"} <= set(turn.path) and turn.path[0] == "jem"


def test_avoidance_takes_the_detour_on_a_ring(ring, tmp_path):
    turn = _session(ring, tmp_path).handle("visit(tranquility) & avoid(unity)")
    assert turn.success, turn.reply
    assert turn.path == ["leonardo", "destiny", "tranquility"]


def test_avoidance_that_makes_the_task_impossible_is_explained_and_asked(iss, tmp_path):
    s = _session(iss, tmp_path)
    turn = s.handle("visit(columbus) & avoid(harmony)")
    assert not turn.success and "Harmony" in turn.reply and "May I pass through Harmony?" in turn.reply
    assert "every way" in turn.reply
    assert turn.path in ([], ["jem"])                       # nothing flown
    yes = s.handle("yes")
    assert yes.success and yes.path == ["jem", "harmony", "columbus"], yes.reply


def test_a_no_keeps_the_task_and_a_new_hatch_replans_it(iss, tmp_path):
    s = _session(iss, tmp_path, enabled=False)
    s.handle("visit(columbus) & avoid(harmony)")
    no = s.handle("no")
    assert "keep the task" in no.reply
    later = s.handle("connected(jem,columbus)")
    assert later.realizable is True and "Columbus" in later.reply, later.reply


def test_patrol_flies_two_rounds(iss, tmp_path):
    turn = _session(iss, tmp_path).handle("visit(jem) & visit(columbus) & patrol()")
    assert turn.success, turn.reply
    assert turn.path.count("columbus") >= 2 and turn.path.count("jem") >= 2


def test_patrol_rounds_are_configurable(iss, tmp_path):
    turn = _session(iss, tmp_path, patrol_rounds=3).handle("visit(jem) & visit(columbus) & patrol()")
    assert turn.success and turn.path.count("columbus") >= 3, turn.reply


def test_conditional_task_waits_where_told_when_the_hatch_is_closed(iss, tmp_path):
    root = "visit(cupola) & on_hatch_closed(node1,node3,node1)"
    open_turn = _session(iss, tmp_path).handle(root)
    assert open_turn.success and open_turn.path[-1] == "cupola", open_turn.reply
    closed = _session(iss, tmp_path / "c", faults={"closed_hatches": [["node1", "node3"]]}).handle(root)
    assert closed.success and closed.path[-1] == "node1" and "cupola" not in closed.path, closed.reply


def test_a_contradictory_task_is_refused_not_flown(iss, tmp_path):
    turn = _session(iss, tmp_path).handle("visit(columbus) & visit(harmony) & avoid(columbus)")
    assert turn.kind == "unknown" and not turn.path


def test_monitor_judges_the_true_path():
    from dcg.tasks import Order, Task
    t = Task(visits=("a", "b"), order=Order.SEQUENCE, avoid=("x",))
    assert judge_path(t, ["s", "a", "b"]).done
    assert not judge_path(t, ["s", "b", "a"]).done
    broken = judge_path(t, ["s", "x", "a", "b"])
    assert not broken.done and "x" in broken.violation
    assert judge_path(t, ["x", "a", "b"]).done            # leaving the start capsule is fine
    patrol = Task(visits=("a", "b"), patrol=True)
    assert not judge_path(patrol, ["a", "b"], rounds=2).done
    assert judge_path(patrol, ["a", "b", "a", "b"], rounds=2).done
    with pytest.raises(ValueError):
        TaskMonitor(patrol, rounds=0)


@pytest.mark.perf
def test_three_goal_task_specs_and_synthesis_are_fast(iss):
    import time
    from dcg.tasks import Task
    from pipeline.control.spec import write_spec
    from pipeline.synthesis import synthesize
    task = Task(visits=("cupola", "node1", "us_lab"))
    synthesize(write_spec(iss, task).gr1, robotics_init=True, cooperative=True)   # warm-up
    t0 = time.perf_counter()
    result = synthesize(write_spec(iss, task).gr1, robotics_init=True, cooperative=True)
    assert result.realizable
    assert time.perf_counter() - t0 < 0.5      # the 50 ms budget is measured by the benchmark


# --- through piped `dcg chat --json` with the corpus-trained model --------------------------------

def _piped(model, world: str, lines, *extra, cwd=ROOT):
    import json
    import os
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "chat", "--model", str(model), "--world", world,
                           "--json", *extra], input="\n".join(lines) + "\n", capture_output=True, text=True,
                          env=dict(os.environ), cwd=cwd, timeout=600)
    assert proc.returncode == 0, proc.stderr
    replies = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(replies) == len(lines)
    return replies


def test_tasks_through_piped_chat(corpus_model):
    r = _piped(corpus_model, "iss", ["go to columbus but stay out of harmony", "yes",
                                     "go to harmony and then to jem",
                                     "keep going back and forth between the jem and columbus"])
    impossible, yes, seq, patrol = r
    assert seq["kind"] == "task" and seq["realizable"] and seq["success"]
    assert seq["path"] == ["columbus", "harmony", "jem"]
    assert impossible["realizable"] is False and not impossible["success"]
    assert "May I pass through Harmony?" in impossible["reply"]
    assert yes["success"] and yes["path"] == ["jem", "harmony", "columbus"]
    assert patrol["success"] and patrol["path"].count("jem") >= 2 and patrol["path"].count("columbus") >= 2


def test_conditional_task_through_piped_chat_with_a_closed_hatch_in_truth(corpus_model, tmp_path):
    truth = yaml.safe_load((ROOT / "configs" / "worlds" / "iss.yaml").read_text())
    truth["name"] = "iss_truth"
    truth["connections"] = [c for c in truth["connections"] if sorted(c) != ["node1", "node3"]]
    (tmp_path / "truth.yaml").write_text(yaml.safe_dump(truth))
    (r,) = _piped(corpus_model, "iss",
                  ["go to the cupola, but if the hatch between unity and tranquility is closed wait in unity"],
                  "--true-world", str(tmp_path / "truth.yaml"))
    assert r["kind"] == "task" and r["realizable"] and r["success"], r["reply"]
    assert r["path"][-1] == "node1" and "cupola" not in r["path"]
