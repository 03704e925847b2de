"""What kind of utterance a root grounding is: the one policy the grounder and the controller share.

The root phrase's grounding set decides what the robot does with an utterance.
Only two kinds are *acted on*: an ``action`` (fly, pick up) and a
``declarative`` (a fact that changes the world model). Everything else is
answered in words and never moves the robot or changes its world:

=============  ================================================================
kind           root set
=============  ================================================================
action         exactly one ``action(...)``, optionally with one declaration,
               which is applied first ("the drill is in harmony, get it"
               style utterances; :class:`pipeline.control.state_controller.StateController`)
declarative    exactly one ``connected(...)`` / ``located(...)``
task           task symbols (:mod:`dcg.tasks`: several visits, order, avoidance,
               patrol, reactions) that make one consistent task, optionally with
               ``action(navigate,_)`` as one more visit; acted on like an action
question       exactly one ``ask_*(...)`` symbol, nothing executable
negated        exactly one ``negated(a,o)`` ("don't go to columbus")
social         ``speech_act(social)``: thanks, greetings, small talk
stop           ``speech_act(stop)``: stop, abort, hold
unsupported    ``speech_act(unsupported)``: a request the robot cannot do
concept        only concept symbols (a noun phrase such as "the drill")
unknown        empty, several actions or facts, executable symbols mixed with
               questions, negations or speech acts, or task symbols that conflict,
               are incomplete or are mixed with anything else: conflicting readings
               are never acted on
=============  ================================================================

Two readings that say the same thing in two notations are written one way by
:func:`canonical_root` before the policy looks at them: ``visit(X)`` beside
``action(navigate,X)`` and nothing else is the command ("head over to X"), and
``negated(navigate,X)`` beside ``avoid(X)`` for the same capsules is the one
avoidance ("don't go in X"). A lone ``visit(X)`` stays as grounded here: on the
dev sets it was as often a partial reading of something else ("could you
pressurize the airlock") as a command, so only the words can tell, and the
grounder asks them (:func:`dcg.coverage.lone_visit_command`: X the only module
named, a verb of motion or a goal word before it, no cue of anything more). Any
other mixture stays as grounded.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum
from typing import TYPE_CHECKING

from .symbols import ACTION, DECLARATIVE, NEGATED, QUESTION, SPEECH_ACT, Symbol

if TYPE_CHECKING:
    from .world import World


class Kind(str, Enum):
    """The kind of an utterance (a ``str``, so ``kind == "action"`` reads naturally)."""

    ACTION = "action"
    DECLARATIVE = "declarative"
    TASK = "task"
    QUESTION = "question"
    NEGATED = "negated"
    SOCIAL = "social"
    STOP = "stop"
    UNSUPPORTED = "unsupported"
    CONCEPT = "concept"
    UNKNOWN = "unknown"

    def __str__(self) -> str:
        return self.value

    @property
    def acts(self) -> bool:
        """Whether the robot acts on this kind (moves, or changes its world model)."""
        return self in (Kind.ACTION, Kind.DECLARATIVE, Kind.TASK)


def _texts(symbols: Sequence[Symbol]) -> str:
    return " ".join(s.text for s in symbols)


def canonical_root(root: Sequence[Symbol]) -> tuple[Symbol, ...]:
    """The root with equivalent readings written one way (see the module docstring).

    ``(action(navigate,X), visit(X))`` becomes ``(action(navigate,X),)``;
    ``avoid(X)...`` with ``negated(navigate,X)...`` naming the same capsules becomes
    the avoidance alone. Everything else is returned as is.
    """
    root = tuple(root)
    visits = {str(s.args[0]) for s in root if s.cls == "visit"}
    navigations = {str(s.args[1]) for s in root if s.kind == ACTION and s.args[0] == "navigate"}
    if len(visits) == 1 and navigations == visits \
            and all(s.cls == "visit" or (s.kind == ACTION and s.args[0] == "navigate") for s in root):
        return (Symbol.make(ACTION, "navigate", next(iter(visits))),)
    avoided = {str(s.args[0]) for s in root if s.cls == "avoid"}
    negated_moves = {str(s.args[1]) for s in root if s.kind == NEGATED and s.args[0] == "navigate"}
    if avoided and avoided == negated_moves and all(s.cls == "avoid" or s.kind == NEGATED for s in root):
        return tuple(s for s in root if s.cls == "avoid")
    return root


def classify_root(root: Sequence[Symbol], world: World | None = None) -> tuple[Kind, str | None]:
    """(kind, reason) of a root grounding set; the reason explains every kind not acted on.

    With ``world``, a task must also name only capsules of that world.
    """
    if not root:
        return Kind.UNKNOWN, "nothing in the utterance was understood as a command, a fact or a question"
    from .tasks import TaskError, is_task_root, task_from_symbols, task_of

    if is_task_root(root):
        try:
            task = task_of(root, world) if world is not None else task_from_symbols(root)
        except TaskError as e:
            return Kind.UNKNOWN, f"not one task I can do: {e}"
        if task is not None:
            return Kind.TASK, None
    actions = [s for s in root if s.kind == ACTION]
    declarations = [s for s in root if s.kind == DECLARATIVE]
    questions = [s for s in root if s.kind == QUESTION]
    negations = [s for s in root if s.kind == NEGATED]
    acts = [s for s in root if s.kind == SPEECH_ACT]
    executable = actions + declarations
    talk = questions + negations + acts
    if executable and talk:
        return Kind.UNKNOWN, "the utterance reads both as something to do and as " + _texts(talk)
    if len(actions) > 1:
        return Kind.UNKNOWN, "several commands at once: " + _texts(actions)
    if len(declarations) > 1:
        # the corpus states one fact at a time; several at once are far more often a
        # misreading ("the drill in the bag in node 1") than two facts
        return Kind.UNKNOWN, "several facts at once: " + _texts(declarations)
    if actions:
        return Kind.ACTION, None
    if declarations:
        if len(declarations) == len(root):
            return Kind.DECLARATIVE, None
        return Kind.UNKNOWN, "facts mixed with other symbols: " + _texts(root)
    if len(talk) > 1:
        return Kind.UNKNOWN, "several readings at once: " + _texts(talk)
    if questions:
        return Kind.QUESTION, "a question (answered, nothing is done)"
    if negations:
        return Kind.NEGATED, "a negated command (nothing is done)"
    if acts:
        value = str(acts[0].args[0]) if acts[0].args else ""
        try:
            return Kind(value), f"{value} (nothing is done)"
        except ValueError:
            return Kind.UNKNOWN, f"an unknown speech act {acts[0].text}"
    return Kind.CONCEPT, "no command, fact or question; the utterance describes " + _texts(root)
