"""The task language: dcg.tasks (task_of), the kind policy, the meaning notation, parsing."""

from __future__ import annotations

from pathlib import Path

import pytest

from dcg.chunker import annotate_meaning, chunk_parse
from dcg.kinds import Kind, classify_root
from dcg.meanings import load_meaning_set, meaning_symbols, parse_meaning
from dcg.space import build_symbol_space
from dcg.symbols import Symbol, parse_symbols
from dcg.tasks import Event, EventKind, Order, Reaction, Task, TaskError, task_of, task_symbols
from dcg.world import resolve_world

ROOT = Path(__file__).resolve().parents[2]
DIRS = [ROOT / "data" / "corpus" / "worlds", ROOT / "configs" / "worlds"]


@pytest.fixture(scope="module")
def world():
    # a training world with the ISS's seven capsules (iss itself is held out for tasks)
    return resolve_world("iss_columbus", DIRS)


def S(*texts: str) -> tuple[Symbol, ...]:
    return parse_symbols(texts)


# --- task_of on hand-built roots, one per pattern ------------------------------------------
def test_visits_in_any_order(world):
    t = task_of(S("visit(us_lab)", "visit(node1)", "visit(cupola)"), world)
    assert t == Task(visits=("cupola", "node1", "us_lab"), order=Order.ANY)


def test_sequence_is_a_chain(world):
    t = task_of(S("visit(harmony)", "visit(columbus)", "visit(us_lab)", "sequence(harmony,columbus)",
                  "sequence(columbus,us_lab)"), world)
    assert t.visits == ("harmony", "columbus", "us_lab") and t.order == Order.SEQUENCE


def test_goal_with_avoidance(world):
    assert task_of(S("visit(node3)", "avoid(us_lab)"), world) == Task(visits=("node3",), avoid=("us_lab",))
    # the model's navigate action inside a task is one more visit
    assert task_of(S("action(navigate,node3)", "avoid(us_lab)"), world) == Task(visits=("node3",), avoid=("us_lab",))


def test_avoid_alone_until_after(world):
    assert task_of(S("avoid(columbus)"), world) == Task(avoid=("columbus",))
    assert task_of(S("avoid_until(jem,columbus)"), world).avoid_until == (("jem", "columbus"),)
    assert task_of(S("avoid_after(jem,columbus)"), world).avoid_after == (("jem", "columbus"),)


def test_patrols(world):
    two = task_of(S("visit(jem)", "visit(columbus)", "patrol()"), world)
    assert two == Task(visits=("columbus", "jem"), patrol=True)
    one = task_of(S("visit(cupola)", "patrol()"), world)
    assert one.visits == ("cupola",) and one.patrol
    # a cycle of three has no first capsule: both readings are one task
    a = task_of(S("visit(jem)", "visit(harmony)", "visit(node1)", "sequence(jem,harmony)",
                  "sequence(harmony,node1)", "patrol()"), world)
    b = task_of(S("visit(jem)", "visit(harmony)", "visit(node1)", "sequence(harmony,node1)",
                  "sequence(node1,jem)", "patrol()"), world)
    assert a == b and a.order == Order.SEQUENCE


def test_reactions(world):
    assert task_of(S("on_event(crew_call,harmony)"), world).reactions == (
        Reaction(Event(EventKind.CREW_CALL), "harmony"),)
    t = task_of(S("visit(cupola)", "on_hatch_closed(node3,node1,node1)"), world)
    assert t.reactions == (Reaction(Event(EventKind.HATCH_CLOSED, ("node1", "node3")), "node1"),)
    assert t.visits == ("cupola",)
    assert task_of(S("on_visit_next(node1,node3)"), world).reactions == (
        Reaction(Event(EventKind.VISITED, ("node1",)), "node3", prompt=True),)


def test_single_commands_are_no_task(world):
    assert task_of(S("action(navigate,harmony)"), world) is None
    assert task_of(S("action(pickup,laptop)"), world) is None
    assert task_of(S("connected(harmony,jem)"), world) is None


@pytest.mark.parametrize("root, why", [
    (("visit(jem)",), "single visit"),
    (("visit(jem)", "avoid(jem)"), "both to be visited and avoided"),
    (("visit(jem)", "visit(harmony)", "visit(columbus)", "sequence(jem,harmony)"), "says nothing about"),
    (("visit(jem)", "visit(harmony)", "sequence(jem,harmony)", "sequence(harmony,jem)"), "loop"),
    (("visit(jem)", "visit(harmony)", "visited(columbus)"), "no clause uses"),
    (("visit(jem)", "visit(harmony)", "action(pickup,laptop)"), "mixed with"),
    (("visit(jem)", "visit(harmony)", "ask_where(laptop)"), "mixed with"),
    (("patrol()",), "no capsule to go round"),
])
def test_conflicting_or_incomplete_tasks_raise(world, root, why):
    with pytest.raises(TaskError, match=why):
        task_of(S(*root), world)


def test_unknown_capsules_raise(world):
    with pytest.raises(TaskError, match="not a capsule"):
        task_of(S("visit(laptop)", "visit(jem)"), world)
    with pytest.raises(TaskError, match="does not have"):
        task_of(S("visit(wentian)", "visit(jem)"), world)


# --- the kind policy ------------------------------------------------------------------------
def test_kind_policy(world):
    assert classify_root(S("action(navigate,harmony)"))[0] == Kind.ACTION
    assert classify_root(S("action(navigate,harmony)", "action(navigate,jem)"))[0] == Kind.UNKNOWN
    assert classify_root(S("visit(harmony)", "visit(jem)"), world) == (Kind.TASK, None)
    assert Kind.TASK.acts
    kind, reason = classify_root(S("visit(jem)", "avoid(jem)"), world)
    assert kind == Kind.UNKNOWN and "avoided" in reason
    assert classify_root(S("visit(jem)", "visit(wentian)"), world)[0] == Kind.UNKNOWN


# --- the meaning notation -------------------------------------------------------------------
@pytest.mark.parametrize("text", [
    "visit us_lab node1 cupola", "sequence harmony columbus", "navigate node3 ; avoid us_lab",
    "avoid columbus", "avoid_until cupola node3", "avoid_after jem columbus", "patrol jem columbus",
    "patrol jem harmony node1", "on crew_call harmony", "navigate cupola ; on hatch_closed node1 node3 node1",
    "on visit cupola harmony", "on visit_next node1 node3", "sequence harmony columbus ; avoid us_lab",
])
def test_notation_round_trip(world, text):
    task = parse_meaning(text)
    assert isinstance(task, Task)
    assert parse_meaning(task.text) == task
    assert task_of(meaning_symbols(text), world) == task
    assert task_of(task_symbols(task), world) == task


def test_notation_equality_ignores_clause_and_argument_order():
    assert parse_meaning("visit a b ; avoid x y") == parse_meaning("avoid y x ; visit b a")
    assert parse_meaning("sequence a b") != parse_meaning("sequence b a")
    assert parse_meaning("navigate columbus") == Symbol.make("action", "navigate", "columbus")


@pytest.mark.parametrize("bad", ["visit", "avoid_until a", "on rain a", "on hatch_closed a b c",
                                 "sequence a b ; pickup drill", "visit a ; avoid a"])
def test_bad_notation_is_refused(bad):
    with pytest.raises(ValueError):
        meaning_symbols(bad)


def test_tasks_dev_loads():
    examples = load_meaning_set(ROOT / "data" / "corpus" / "free" / "tasks_dev.jsonl")
    tasks = [e for e in examples if isinstance(e.meaning, Task)]
    assert len(examples) >= 50 and len(tasks) >= 40 and all(e.in_scope for e in tasks)


def test_outcomes_compare_tasks():
    from eval.outcomes import Outcome, outcome_of

    want = parse_meaning("sequence harmony columbus")
    right = S("visit(harmony)", "visit(columbus)", "sequence(harmony,columbus)")
    wrong = S("visit(harmony)", "visit(columbus)", "sequence(columbus,harmony)")
    assert outcome_of(want, True, right, Kind.TASK) == Outcome.RIGHT
    assert outcome_of(want, True, wrong, Kind.TASK) == Outcome.ACTED_WRONGLY
    assert outcome_of(want, True, S("action(navigate,harmony)"), Kind.ACTION) == Outcome.ACTED_WRONGLY
    assert outcome_of(want, True, (), Kind.UNKNOWN) == Outcome.NOT_UNDERSTOOD
    nav = Symbol.make("action", "navigate", "harmony")
    assert outcome_of(nav, True, right, Kind.TASK) == Outcome.ACTED_WRONGLY


# --- the symbol space and parsing -----------------------------------------------------------
def test_space_has_task_symbols(world):
    space = build_symbol_space(world)
    for text in ("visit(cupola)", "sequence(harmony,columbus)", "avoid(us_lab)", "patrol()",
                 "on_event(crew_call,harmony)", "on_hatch_closed(node1,node3,node1)", "visited(jem)",
                 "until(jem)", "closed(node3)", "event(crew_call)"):
        assert parse_symbols([text])[0] in space
    table = resolve_world("paper_table", DIRS)
    assert not any(s.kind == "task" for s in build_symbol_space(table))


def _phrases(tree):
    return {(p.label, " ".join(p.tokens())): tuple(g.text for g in p.groundings or ()) for p in tree.postorder()}


def test_parsing_brackets_each_pattern(world):
    t = annotate_meaning("go to harmony and then to columbus", world, meaning_symbols("sequence harmony columbus"))
    assert _phrases(t)[("VP-STEP", "and then to columbus")] == ("visit(columbus)",)
    t = annotate_meaning("go to harmony, then columbus, then the us lab", world,
                         meaning_symbols("sequence harmony columbus us_lab"))
    assert set(_phrases(t)[("VP-STEP", "then columbus then the us lab")]) == {
        "visit(columbus)", "visit(us_lab)", "sequence(columbus,us_lab)"}
    t = annotate_meaning("fly to node 3 without passing through the us lab", world,
                         meaning_symbols("navigate node3 ; avoid us_lab"))
    assert _phrases(t)[("PP", "without passing through the us lab")] == ("avoid(us_lab)",)
    assert t.groundings == S("avoid(us_lab)", "visit(node3)")
    p = _phrases(chunk_parse("stay out of columbus", world))
    assert ("VP-AVOID", "stay out of columbus") in p
    p = _phrases(annotate_meaning("whenever the crew calls, come to harmony", world,
                                  meaning_symbols("on crew_call harmony")))
    assert p[("SBAR", "whenever the crew calls")] == ("event(crew_call)",)
    p = _phrases(annotate_meaning("go to the cupola, but if the hatch to node 3 is closed wait in unity", world,
                                  meaning_symbols("navigate cupola ; on hatch_closed node1 node3 node1")))
    assert p[("SBAR", "if the hatch to node 3 is closed")] == ("closed(node3)",)
    p = _phrases(chunk_parse("do not go to the jem until you visit columbus", world))
    assert ("SBAR", "until you visit columbus") in p and ("VP-AVOID", "do not go to the jem") in p
    p = _phrases(chunk_parse("once you have visited the jem, never enter columbus", world))
    assert ("SBAR", "once you have visited the jem") in p and ("VP-AVOID", "never enter columbus") in p
    p = _phrases(chunk_parse("fly between the jem and columbus again and again", world))
    assert ("ADVP", "again and again") in p


def test_single_commands_keep_their_brackets(world):
    for u in ("go to the jem", "don't go to columbus", "never mind the drill", "go to columbus and grab the camera",
              "the european lab is next to node two through a hatch"):
        labels = {lab for lab, _ in _phrases(chunk_parse(u, world))}
        assert not labels & {"VP-STEP", "VP-AVOID", "SBAR", "ADVP"}, u


def test_a_task_phrase_must_agree_with_the_meaning(world):
    from dcg.fragment import AnnotationError

    with pytest.raises(AnnotationError, match="no part of the meaning"):
        annotate_meaning("fly to node 3 without passing through the us lab", world,
                         meaning_symbols("visit node3 us_lab"))


# --- a trained model ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def task_grounder():
    """A grounder trained on the written task examples only (every task part; a few seconds)."""
    from train.config import load_train_config
    from train.fit import train_grounder

    grounder, _ = train_grounder(load_train_config(None, ["corpus.tags=[task]"]))   # every written task part
    return grounder


@pytest.mark.parametrize("utterance, meaning", [
    ("go to harmony and then to columbus", "sequence harmony columbus"),
    ("visit node 1 and the cupola", "visit node1 cupola"),
    ("fly to node 3 without passing through the us lab", "navigate node3 ; avoid us_lab"),
    ("whenever the crew calls, come to harmony", "on crew_call harmony"),
    ("patrol between the jem and columbus", "patrol jem columbus"),
])
def test_trained_model_grounds_tasks(task_grounder, world, utterance, meaning):
    g = task_grounder.ground(utterance, world)
    assert g.kind == Kind.TASK, (g.root, g.reason)
    assert g.task == parse_meaning(meaning)
