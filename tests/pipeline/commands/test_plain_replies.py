"""What ``dcg chat`` and ``dcg ground`` say in words: no grounder jargon ("seen in training", nested
reasons, a confidence figure), a reading the robot was not sure of said back, tasks that read as
promises, and no "I flew Columbus in 0 s"."""

from __future__ import annotations

import io
import sys

import pytest

from dcg.kinds import Kind, classify_root
from dcg.symbols import parse_symbol
from dcg.tasks import make_task
from dcg.tree import Phrase
from pipeline.cli import main
from pipeline.commands.ground import KIND_WORDS
from pipeline.control import task_plans
from pipeline.control.session import Session
from pipeline.control.state_controller import NOT_UNDERSTOOD, StateController
from train.grounder import Grounding


def _grounding(*texts: str, suggestion: tuple[str, ...] = (), reason: str | None = None) -> Grounding:
    """A real Grounding as the grounder makes it: ``suggestion`` is a reading it was not sure of."""
    root = tuple(parse_symbol(t) for t in texts)
    kind = classify_root(root)[0] if root else Kind.UNKNOWN
    return Grounding("", Phrase("S", (), root), root, kind, (), reason, 1.0, 0.0,
                     suggestion=tuple(parse_symbol(t) for t in suggestion))


class _Grounds:
    """A grounder that reads every utterance as one grounding (the session's ``Grounds``)."""

    def __init__(self, grounding: Grounding):
        self.grounding = grounding

    def ground(self, utterance, world):
        return self.grounding


def _chat(model, lines, monkeypatch, capsys) -> list[str]:
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO("\n".join(lines).encode() + b"\n")))
    assert main(["chat", "--model", str(model), "--world", "paper_full", "--no-sim"]) == 0
    return [line.removeprefix("astrobee> ") for line in capsys.readouterr().out.splitlines()]


def test_words_the_model_does_not_know_are_named_without_grounder_terms(tiny_model, monkeypatch, capsys):
    one, several = _chat(tiny_model, ["dance", "blorp fnord"], monkeypatch, capsys)
    assert one.startswith("Sorry, I did not understand that: I don't know the word 'dance'. Try: ")
    assert several.startswith("Sorry, I did not understand that: I don't know any of the words 'blorp fnord'. ")
    for reply in (one, several):
        assert "training" not in reply and "(" not in reply


def test_an_empty_reading_is_not_restated_in_the_grounders_terms(paper_full):
    reply = StateController(paper_full).handle(_grounding(
        reason="nothing in the utterance was understood as a command, a fact or a question"))
    assert reply.kind == NOT_UNDERSTOOD
    assert reply.text.startswith("Sorry, I did not understand that. Try: go to ")


def test_a_reading_the_grounder_was_not_sure_of_is_said_back(paper_full):
    sc = StateController(paper_full)
    unsure = sc.handle(_grounding(suggestion=("action(navigate,columbus)",),
                                  reason="not sure enough to act (confidence 0.40)"))
    assert unsure.kind == NOT_UNDERSTOOD and unsure.realizable is None
    assert unsure.text == ("I think you mean: go to Columbus, but I am not sure enough to do it, so I did "
                           "nothing. Please say it again in other words (for example: \"go to Columbus\").")
    task = sc.handle(_grounding(suggestion=("visit(harmony)", "visit(columbus)", "sequence(harmony,columbus)"),
                                reason="not sure enough to act (confidence 0.70)"))
    assert task.text.startswith("I think you mean: visit Harmony, then Columbus, but I am not sure")
    # a reading with no sentence of its own: what it mentions is what was understood
    bare = sc.handle(_grounding(suggestion=("object(drill)",), reason="not sure enough to act (confidence 0.2)"))
    assert bare.text.startswith("I understood 'the drill' but not what to do with it. Try: pick up the drill")
    for reply in (unsure, task, bare):
        assert "confidence" not in reply.text and "(" not in reply.text.split(" (for example")[0]


def test_a_reading_held_back_because_the_words_say_otherwise_is_not_put_in_the_operators_mouth(paper_full):
    # "the drill is not in the jem": the grounder's reading is the positive fact, held back because
    # the words deny it (dcg.coverage); saying "I think you mean: the drill is in the JEM" would be wrong
    reply = StateController(paper_full).handle(_grounding(suggestion=("located(drill,jem)",),
                                                          reason="the words say the object is not in jem"))
    assert reply.kind == NOT_UNDERSTOOD and "I think you mean" not in reply.text
    assert reply.text.startswith("I understood 'the drill' and ")


def test_a_task_that_holds_already_says_so_instead_of_flying_nowhere_in_0_s(paper_full):
    session = Session(_Grounds(_grounding("visit(jem)", "avoid(harmony)")), paper_full)   # the robot is in the JEM
    turn = session.handle("be in the jem and keep out of harmony")
    assert turn.reply == ("I can visit JEM; never enter Harmony. "
                          "Done: I was already in JEM, so I did not need to move.")
    assert turn.success is True and "0 s" not in turn.reply


def test_a_task_with_nothing_to_visit_reads_as_a_promise():
    from dcg.tasks import Event, EventKind, Reaction
    from dcg.world import resolve_world

    world = resolve_world("paper_full")
    on_call = make_task(reactions=[Reaction(Event(EventKind.CREW_CALL), "harmony")])
    assert task_plans.promise(world, on_call) == "I will come to Harmony whenever the crew calls"
    assert task_plans.promise(world, on_call, can=False) == \
        "I cannot promise to come to Harmony whenever the crew calls"
    visit = make_task(visits=["columbus"], avoid=["harmony"])
    assert task_plans.promise(world, visit) == "I can visit Columbus; never enter Harmony"
    assert task_plans.promise(world, visit, can=False) == "I cannot visit Columbus; never enter Harmony"


@pytest.mark.parametrize("kind", list(Kind))
def test_dcg_ground_says_what_every_kind_means(kind):
    assert KIND_WORDS[kind.value]


def test_dcg_ground_text_explains_the_kind(tiny_model, capsys):
    assert main(["ground", "--model", str(tiny_model), "--world", "paper_full", "go to the columbus capsule"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert head.startswith("'go to the columbus capsule': action (a command: the robot acts on it)")
