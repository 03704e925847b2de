"""A reading that leaves out part of what was said is never acted on (dcg.coverage)."""

from __future__ import annotations

import pytest

from dcg.coverage import uncovered
from dcg.kinds import Kind, classify_root
from dcg.symbols import parse_symbol
from dcg.tasks import task_of
from dcg.text import tokenize
from dcg.world import resolve_world


@pytest.fixture(scope="module")
def iss():
    return resolve_world("iss")


def gap(world, utterance, root_text):
    root = tuple(parse_symbol(t) for t in root_text.split(" & "))
    kind, _ = classify_root(root, world)
    task = task_of(root, world) if kind == Kind.TASK else None
    return uncovered(tokenize(utterance), world, root, kind, task)


@pytest.mark.parametrize("utterance,root,why", [
    ("visit the lab, node 1 and the cupola", "visit(us_lab) & visit(cupola)", "node1"),
    ("first the cupola, then columbus", "visit(cupola) & visit(columbus)", "order"),
    ("keep circling columbus and the jem", "visit(columbus) & visit(jem)", "repetition"),
    ("go to columbus and harmony but stay out of the lab", "visit(columbus) & visit(harmony)", "avoid"),
    ("go to the cupola and node 1, and whenever the crew calls come to harmony",
     "visit(cupola) & visit(node1) & visit(harmony)", "reaction"),
    ("head over to harmony without going via columbus", "action(navigate,harmony)", "avoidance"),
])
def test_readings_that_leave_something_out_are_caught(iss, utterance, root, why):
    reason = gap(iss, utterance, root)
    assert reason is not None and why in reason


@pytest.mark.parametrize("utterance,root", [
    ("go to harmony and then to columbus", "sequence(harmony,columbus) & visit(harmony) & visit(columbus)"),
    ("patrol between the jem and columbus", "patrol() & visit(jem) & visit(columbus)"),
    ("go to node 3 without passing through the lab", "visit(node3) & avoid(us_lab)"),
    ("go to columbus when you get a chance", "action(navigate,columbus)"),
    ("fly from the jem to columbus", "action(navigate,columbus)"),          # the start capsule is not a goal
    ("go to columbus through harmony", "action(navigate,columbus)"),          # a route, no task cue
])
def test_readings_that_cover_the_words_pass(iss, utterance, root):
    assert gap(iss, utterance, root) is None
