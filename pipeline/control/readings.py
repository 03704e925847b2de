"""A reading of an utterance in the operator's words: what the robot took it to mean.

The robot says a reading back when it does not act on it (a reading it is not
sure enough of, or one that leaves out part of what was said: "I think you
mean: pick up the laptop") and ``dcg ground`` prints it beside the symbols
("in words: go to Columbus"). :func:`in_words` covers the readings the robot
can act on or refuse in words: one command, one multi-step task, facts, and a
negated command; anything else (questions, several readings at once, a bare
object) has no such sentence and gets None, so the caller falls back to what
it can say (the objects it understood).
"""

from __future__ import annotations

from collections.abc import Sequence

from dcg.symbols import ACTION, DECLARATIVE, NEGATED, Symbol
from dcg.tasks import TaskError, is_task_root, task_of
from dcg.world import World

from .answers import place_phrase
from .spec import NAVIGATE, PICKUP, Goal, display_name, list_phrase, object_phrase
from .task_plans import describe as describe_task


def _goal_words(world: World, sym: Symbol) -> str | None:
    """"go to Columbus" / "pick up the drill" for the arguments of an action or negated symbol."""
    if len(sym.args) != 2:
        return None
    action, target = sym.args
    if action not in (NAVIGATE, PICKUP) or not isinstance(target, str) or target not in world:
        return None
    return Goal(str(action), target).describe(world)


def _fact_words(world: World, sym: Symbol) -> str | None:
    """"Harmony is connected to Columbus" / "the drill is in the JEM"."""
    args = [a for a in sym.args if isinstance(a, str) and a in world]
    if len(args) != 2 or len(sym.args) != 2:
        return None
    a, b = args
    if sym.cls == "connected":
        return f"{display_name(world, a)} is connected to {display_name(world, b)}"
    if sym.cls == "located":
        return f"{object_phrase(world, a)} is in {place_phrase(world, b)}"
    return None


def in_words(world: World, root: Sequence[Symbol]) -> str | None:
    """The reading ``root`` as the operator would say it, or None when it is not one command, one
    task, facts or one negated command of ``world``."""
    root = tuple(root)
    if not root:
        return None
    if is_task_root(root):
        try:
            task = task_of(root, world)
        except TaskError:
            return None
        return describe_task(world, task) if task is not None else None
    if len(root) == 1 and root[0].kind == ACTION:
        return _goal_words(world, root[0])
    if len(root) == 1 and root[0].kind == NEGATED:
        goal = _goal_words(world, root[0])
        return f"do not {goal}" if goal is not None else None
    if all(s.kind == DECLARATIVE for s in root):
        facts = [_fact_words(world, s) for s in root]
        return list_phrase([f for f in facts if f is not None]) if all(facts) else None
    return None
