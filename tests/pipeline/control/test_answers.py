"""Answers from the world model, and the state controller's routing of every kind that does not act."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from dcg.kinds import Kind
from dcg.symbols import Symbol, parse_symbol
from dcg.world import resolve_world, world_from_dict
from pipeline.control import answers
from pipeline.control.state_controller import (ACKNOWLEDGED, ANSWER, CANCELLED, NOT_UNDERSTOOD, PLAN, QUESTION,
                                       REFUSED, StateController, kind_of)


def S(*texts: str) -> tuple[Symbol, ...]:
    return tuple(parse_symbol(t) for t in texts)


@pytest.fixture(scope="module")
def iss():
    return resolve_world("iss")


@pytest.fixture(scope="module")
def lab():
    """Three modules in a line plus an isolated one; a bag in a locker, an unplaced tablet, a held wrench."""
    return world_from_dict({
        "name": "lab",
        "objects": [
            {"id": "galley", "type": "capsule", "names": ["galley"], "position": [0, 0, 0]},
            {"id": "us_lab", "type": "capsule", "names": ["us lab", "destiny"], "position": [5, 0, 0]},
            {"id": "airlock", "type": "capsule", "names": ["airlock"], "position": [10, 0, 0]},
            {"id": "pmm", "type": "capsule", "names": ["pmm", "permanent multipurpose module"],
             "position": [0, 9, 0]},
            {"id": "bee", "type": "robot", "names": ["bumble"], "in": "galley"},
            {"id": "locker", "type": "locker", "in": "airlock"},
            {"id": "bag", "type": "bag", "in": "locker"},
            {"id": "sample", "type": "sample", "in": "bag"},
            {"id": "crate", "type": "crate"},
            {"id": "gauge", "type": "gauge", "in": "crate"},
            {"id": "tablet", "type": "tablet"},
            {"id": "wrench", "type": "wrench", "in": "bee"},
            {"id": "cup", "type": "cup", "in": "galley"},
        ],
        "connections": [["galley", "us_lab"], ["us_lab", "airlock"]],
    })


# --- where -----------------------------------------------------------------------------------

def test_where_follows_the_container_chain_to_the_capsule(iss, lab):
    assert answers.where(iss, "drill") == "The drill is in the JEM."
    assert answers.where(iss, "screwdriver") == "The screwdriver is in the toolbox, in the US Lab."
    assert answers.where(lab, "sample") == "The sample is in the bag, in the locker, in Airlock."


def test_where_says_what_it_does_not_know(lab):
    assert answers.where(lab, "tablet") == "I don't know where the tablet is."
    assert answers.where(lab, "gauge") == "The gauge is in the crate; I don't know where the crate is."
    assert answers.where(lab, "nothing_such") == "I don't know anything called 'nothing such'."


def test_where_of_the_robot_a_held_object_and_a_capsule(iss, lab):
    assert answers.where(iss, "astrobee") == "I am in the JEM."
    assert answers.where(lab, "wrench") == "I am holding the wrench, in Galley."
    assert answers.where(iss, "columbus") == "Columbus is a module of the station, connected to Harmony."
    assert answers.where(iss, "jem") == "The JEM is a module of the station; I am in it now."
    assert "no hatch" in answers.where(lab, "pmm")
    lost = world_from_dict({"objects": [{"id": "a", "type": "capsule"}, {"id": "r", "type": "robot"}]})
    assert answers.where(lost, "r") == "I don't know which module I am in."


# --- connected ---------------------------------------------------------------------------------

def test_connected_is_symmetric_and_names_the_nearer_module_first(iss):
    yes = "Yes: Harmony and Columbus are connected by a hatch."
    assert answers.connected(iss, "columbus", "harmony") == yes
    assert answers.connected(iss, "harmony", "columbus") == yes
    no = answers.connected(iss, "columbus", "jem")
    assert no == answers.connected(iss, "jem", "columbus")
    assert no.startswith("Not as far as I know: I know of no hatch between JEM and Columbus.")
    assert "through Harmony" in no


def test_connected_without_any_known_way_and_bad_arguments(lab):
    text = answers.connected(lab, "galley", "pmm")
    assert text == "Not as far as I know: I know of no hatch between Galley and PMM."
    assert "not a module" in answers.connected(lab, "bag", "galley")
    assert answers.connected(lab, "galley", "galley") == "That is one module: Galley."
    assert "anything called 'mars'" in answers.connected(lab, "galley", "mars")


# --- located -------------------------------------------------------------------------------------

def test_located_follows_containers(iss, lab):
    assert answers.located(iss, "drill", "jem") == "Yes: the drill is in the JEM."
    assert answers.located(iss, "screwdriver", "us_lab") == "Yes: the screwdriver is in the toolbox, in the US Lab."
    assert answers.located(iss, "screwdriver", "toolbox").startswith("Yes: the screwdriver is in the toolbox")
    assert answers.located(lab, "sample", "locker") == "Yes: the sample is in the bag, in the locker, in Airlock."


def test_located_says_where_it_is_when_it_is_not_there(iss, lab):
    assert answers.located(iss, "drill", "columbus") == "No: the drill is in the JEM, not in Columbus."
    assert answers.located(iss, "astrobee", "columbus") == "No: I am in the JEM, not in Columbus."
    assert answers.located(iss, "astrobee", "jem") == "Yes: I am in the JEM."
    assert answers.located(lab, "wrench", "airlock") == "No: I am holding the wrench, in Galley."
    assert answers.located(lab, "wrench", "galley") == "Yes: I am holding the wrench, in Galley."
    assert answers.located(lab, "tablet", "galley").startswith("I don't know where the tablet is")
    assert "modules are not inside anything" in answers.located(iss, "jem", "harmony")


# --- route ----------------------------------------------------------------------------------------

def test_route_is_the_shortest_known_path_from_the_robot(iss):
    assert answers.route(iss, "columbus") == "From the JEM to Columbus: JEM → Harmony → Columbus (2 hatches)."
    assert answers.route(iss, "harmony") == "From the JEM to Harmony: JEM → Harmony (1 hatch)."
    assert answers.route(iss, "jem") == "I am already in the JEM."
    assert answers.route(iss, "camera").startswith("The camera is in Columbus. From the JEM to Columbus:")
    # a known shortcut is taken: harmony-node3 makes the cupola three hatches away, not five
    shortcut = iss.with_connection("harmony", "node3")
    assert answers.route(iss, "cupola").endswith("(5 hatches).")
    assert answers.route(shortcut, "cupola") == \
        "From the JEM to Cupola: JEM → Harmony → Tranquility → Cupola (3 hatches)."


def test_route_says_when_it_knows_no_way(lab):
    assert answers.route(lab, "pmm") == ("I know no way from Galley to PMM: none of the connections I "
                                         "know leads there.")
    assert answers.route(lab, "tablet") == "I don't know where the tablet is, so I know no way there."


def test_world_route_is_the_fewest_hatch_path(lab):
    assert lab.route("galley", "airlock") == ("galley", "us_lab", "airlock")
    assert lab.route("airlock", "galley") == ("airlock", "us_lab", "galley")
    assert lab.route("galley", "galley") == ("galley",)
    assert lab.route("galley", "pmm") == ()


# --- contents ---------------------------------------------------------------------------------------

def test_contents_lists_what_is_directly_in_a_place_and_what_that_contains(iss, lab):
    assert answers.contents(iss, "us_lab") == "In the US Lab: the toolbox (with the screwdriver in it)."
    assert answers.contents(iss, "toolbox") == "In the toolbox: the screwdriver."
    assert answers.contents(iss, "jem") == "In the JEM: the laptop, the drill and me."
    assert answers.contents(lab, "airlock") == \
        "In Airlock: the locker (with the bag (with the sample in it) in it)."
    assert answers.contents(iss, "cupola") == "I know of nothing in Cupola."


def test_contents_of_the_robot_and_of_a_non_container(iss, lab):
    assert answers.contents(lab, "bee") == "I am holding the wrench."
    assert answers.contents(iss, "astrobee") == "I am not holding anything."
    assert answers.contents(iss, "drill") == "The drill is not a container, so nothing is in it."


# --- capabilities -----------------------------------------------------------------------------------

def test_capabilities_name_what_the_robot_does_with_examples_from_the_world(iss, lab):
    text = answers.capabilities(iss)
    for words in ("fly to a module", "pick up an object", "how modules connect", "where things are",
                  "where something is", "what is in a module", "whether two modules are connected",
                  "the way to a module", "Harmony", "Columbus", "the laptop", "the drill"):
        assert words in text, words
    text = answers.capabilities(lab)
    assert "US Lab" in text and "the locker" in text and "bumble" not in text


def test_answer_dispatches_every_question_class(iss):
    assert set(answers.ANSWERS) == {"ask_where", "ask_connected", "ask_located", "ask_route",
                                    "ask_contents", "ask_capabilities"}
    assert answers.answer(iss, parse_symbol("ask_where(drill)")) == answers.where(iss, "drill")
    assert answers.answer(iss, parse_symbol("ask_capabilities()")) == answers.capabilities(iss)
    assert "cannot answer" in answers.answer(iss, parse_symbol("ask_colour(drill)"))
    assert "cannot" in answers.answer(iss, Symbol("ask_where", (parse_symbol("object(drill)"),)))


# --- the controller's routing ---------------------------------------------------------------------

def _never(*args, **kwargs):
    raise AssertionError("synthesis must not run for an utterance that does not act")


@pytest.mark.parametrize("texts,reply", [
    (("ask_where(drill)",), "The drill is in the JEM."),
    (("ask_where(astrobee)",), "I am in the JEM."),
    (("ask_connected(columbus,harmony)",), "Yes: Harmony and Columbus are connected by a hatch."),
    (("ask_located(screwdriver,us_lab)",), "Yes: the screwdriver is in the toolbox, in the US Lab."),
    (("ask_route(columbus)",), "From the JEM to Columbus: JEM → Harmony → Columbus (2 hatches)."),
    (("ask_contents(toolbox)",), "In the toolbox: the screwdriver."),
])
def test_questions_are_answered_and_change_nothing(iss, texts, reply):
    sc = StateController(iss, synthesize=_never)
    r = sc.handle(S(*texts))
    assert r.kind == ANSWER and r.text == reply
    assert not r.world_changed and sc.world is iss and r.spec is None and r.controller is None


def test_capabilities_through_the_controller(iss):
    r = StateController(iss, synthesize=_never).handle(Symbol.make("ask_capabilities"))
    assert r.kind == ANSWER and "fly to a module" in r.text


def test_a_question_keeps_the_pending_repair_question(paper_partial):
    sc = StateController(paper_partial)
    first = sc.handle(S("action(navigate,columbus)"))
    assert first.kind == QUESTION
    pending = sc.pending_question
    r = sc.handle(S("ask_where(drill)"))
    assert r.kind == ANSWER and r.text.startswith("The drill is in the JEM.")
    assert f"I still need to know: {pending.text}" in r.text and r.question is pending
    assert sc.pending_question is pending and sc.world is paper_partial
    # the repair dialogue goes on as if the question had not been asked
    done = sc.answer(True)
    assert done.kind == PLAN and done.realizable
    assert sc.world.is_connected("harmony", "columbus")


@pytest.mark.parametrize("texts,reply", [
    (("negated(navigate,columbus)",), "OK, I will not go to Columbus."),
    (("negated(pickup,drill)",), "OK, I will not pick up the drill."),
])
def test_negated_commands_are_acknowledged_without_synthesis(iss, texts, reply):
    sc = StateController(iss, synthesize=_never)
    r = sc.handle(S(*texts))
    assert r.kind == ACKNOWLEDGED and r.text == reply and sc.world is iss and not r.world_changed


def test_negating_the_pending_command_drops_it(paper_partial):
    sc = StateController(paper_partial)
    sc.handle(S("action(navigate,columbus)"))
    r = sc.handle(S("negated(navigate,columbus)"))
    assert r.kind == ACKNOWLEDGED
    assert r.text == "OK, I will not go to Columbus. I have dropped that command."
    assert sc.pending_question is None and sc.pending_goal is None and sc.world is paper_partial
    # negating another command keeps the pending one and its question
    sc.handle(S("action(navigate,columbus)"))
    r = sc.handle(S("negated(pickup,drill)"))
    assert r.text.startswith("OK, I will not pick up the drill.") and "I still need to know" in r.text
    assert sc.pending_goal is not None


def test_social_stop_and_unsupported(iss, paper_partial):
    sc = StateController(iss, synthesize=_never)
    r = sc.handle(S("speech_act(social)"))
    assert r.kind == ACKNOWLEDGED and r.text.startswith("Glad to help!")
    r = sc.handle(S("speech_act(stop)"))
    assert r.kind == ACKNOWLEDGED and r.text == "Stopping: I am holding position in the JEM."
    r = sc.handle(S("speech_act(unsupported)"))
    assert r.kind == REFUSED and r.text == "I cannot do that: I can fly to a module or pick up an object."
    assert sc.world is iss and not any(h.world_changed for h in sc.history)
    # stop drops a pending command
    sc = StateController(paper_partial)
    sc.handle(S("action(navigate,columbus)"))
    r = sc.handle(S("speech_act(stop)"))
    assert r.kind == CANCELLED
    assert r.text == "Stopping: I am holding position in the JEM. I have dropped the command to go to Columbus."
    assert sc.pending_question is None and sc.pending_goal is None


def test_not_understood_says_what_was_understood_and_suggests_a_command(iss):
    sc = StateController(iss, synthesize=_never)
    r = sc.handle(S("object(drill)"))
    assert r.kind == NOT_UNDERSTOOD
    assert r.text == "I understood 'the drill' but not what to do with it. Try: pick up the drill, or ask: " \
                     "where is the drill?"
    r = sc.handle(S("object(drill)", "object(columbus)"))
    assert r.text == "I understood 'the drill' and 'Columbus' but not what to do with them. " \
                     "Try: go to Columbus, or pick up the drill."
    r = sc.handle(S("region(inside,columbus)"))
    assert r.text.startswith("I understood 'Columbus' but not what to do with it. Try: go to Columbus")
    r = sc.handle(())
    assert r.kind == NOT_UNDERSTOOD and r.text == "Sorry, I did not understand that. " \
                                                  "Try: go to Harmony, or pick up the laptop."
    r = sc.handle(S("spatial_relation(left)"))
    assert r.text.startswith("Sorry, I did not understand what to do. Try: go to Harmony")
    for reply in sc.history:
        assert "(" not in reply.text.split("Try:")[0], reply.text      # no symbol jargon


def test_conflicting_readings_are_never_acted_on(iss):
    sc = StateController(iss, synthesize=_never)
    r = sc.handle(S("action(pickup,drill)", "negated(pickup,drill)"))
    assert r.kind == NOT_UNDERSTOOD and "so I did nothing" in r.text and "'the drill'" in r.text
    r = sc.handle(S("connected(columbus,jem)", "ask_connected(columbus,jem)"))
    assert r.kind == NOT_UNDERSTOOD and sc.world is iss


def _Grounding(root: tuple, kind: Kind | str, reason: str | None = None, latency_ms: float = 1.0):
    """A real train.grounder.Grounding with this root and carried kind."""
    from dcg.tree import Phrase
    from train.grounder import Grounding

    return Grounding("", Phrase("S", (), tuple(root)), tuple(root), Kind(kind), (), reason, latency_ms, 0.0)


def test_kind_of_classifies_the_root_and_never_acts_against_a_carried_kind():
    q = S("ask_where(drill)")
    assert kind_of(q) == Kind.QUESTION and kind_of(q, None) == Kind.QUESTION
    assert kind_of(S("action(navigate,jem)"), "action") == Kind.ACTION
    # one policy: the root decides, a carried kind cannot make a mixed root act
    assert kind_of(S("located(drill,jem)", "object(drill)"), Kind.DECLARATIVE) == Kind.UNKNOWN
    assert kind_of(S("located(drill,jem)", "object(drill)")) == Kind.UNKNOWN
    assert kind_of(S("action(navigate,jem)", "speech_act(stop)"), "action") == Kind.UNKNOWN
    assert kind_of(S("speech_act(stop)")) == Kind.STOP and kind_of(S("object(drill)")) == Kind.CONCEPT
    assert kind_of((), "action") == Kind.UNKNOWN and kind_of(S("object(drill)"), "weird") == Kind.CONCEPT


def test_a_grounding_that_says_question_never_acts(iss):
    sc = StateController(iss, synthesize=_never)
    r = sc.handle(_Grounding(S("ask_route(columbus)"), Kind.QUESTION))
    assert r.kind == ANSWER and r.timings["grounding_ms"] == 1.0
    # a question-kind grounding with an executable symbol in it is still not acted on
    r = sc.handle(_Grounding(S("action(navigate,columbus)"), "question"))
    assert r.kind == NOT_UNDERSTOOD and sc.world is iss


def test_actions_and_declarations_still_act(paper_partial):
    sc = StateController(paper_partial)
    r = sc.handle(S("connected(columbus,harmony)", "action(navigate,columbus)"))
    assert r.kind == PLAN and r.realizable and sc.world.is_connected("harmony", "columbus")
    assert r.route == ("jem", "harmony", "columbus")
