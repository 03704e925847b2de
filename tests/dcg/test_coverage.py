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


@pytest.mark.parametrize("utterance,root,asks", [
    ("check if the drill is in the jem", "located(drill,jem)", True),
    ("see if the camera is still in columbus", "located(camera,columbus)", True),
    ("do you know where the drill is, grab it", "action(pickup,drill)", True),
    # "see if you can ..." asks the listener to do it
    ("let's see if you can find your way over to columbus", "action(navigate,columbus)", False),
    ("see if you could grab the drill for me", "action(pickup,drill)", False),
])
def test_an_open_question_withholds_action_but_a_request_in_its_words_does_not(iss, utterance, root, asks):
    reason = gap(iss, utterance, root)
    assert (reason is not None and "ask" in reason) == asks, reason


@pytest.mark.parametrize("utterance,root,withheld", [
    ("carry the toolbox to the cupola", "action(pickup,toolbox)", True),
    ("could you bring the drill over to harmony for me", "action(pickup,drill)", True),
    ("bring me the drill from the jem", "action(pickup,drill)", False),       # a source, not a goal
    ("take the camera", "action(pickup,camera)", False),
    ("would you mind opening the hatch to node 3 so I can float through?", "action(navigate,node3)", True),
    ("go through the hatch to node 3", "action(navigate,node3)", False),
    ("is there a passage from columbus to the cupola?", "connected(columbus,cupola)", True),
    ("there is a passage from columbus to the cupola", "connected(columbus,cupola)", False),
])
def test_deliveries_hatch_operations_and_questions_of_ways_are_not_acted_on(iss, utterance, root, withheld):
    assert (gap(iss, utterance, root) is not None) == withheld


@pytest.mark.parametrize("utterance,root,withheld", [
    ("do not bring the toolbox", "action(pickup,toolbox)", True),
    ("Astrobee, never go to columbus", "action(navigate,columbus)", True),
    ("please don't fly to the cupola", "action(navigate,cupola)", True),
    ("go to columbus, don't dawdle", "action(navigate,columbus)", False),
])
def test_a_command_opened_by_a_negation_is_not_acted_on(iss, utterance, root, withheld):
    assert (gap(iss, utterance, root) is not None) == withheld
