"""Planning multi-step tasks in the state controller: spec, synthesis, explanation and repair.

A grounded task (:class:`dcg.tasks.Task`, kind ``task``) is written into a
GR(1) spec (:mod:`.spec.tasks`) and synthesised like a single command. When
it is unrealizable the robot says which constraint blocks which goal and asks
the question that would repair it:

* a constraint blocks a goal when the task without that constraint is
  realizable (each constraint is dropped in turn: an avoided capsule, an
  "until", an "after", a "straight to"); the robot asks whether it may drop
  it ("May I pass through Harmony?"); *yes* plans the relaxed task, *no*
  keeps the task pending, and a later declaration (a new hatch) replans it;
* otherwise a goal is out of reach on the known hatches even without
  constraints: the robot says which, and the question is the one a single
  command to that goal would get (a missing connection), asked in words; a
  declaration that answers it replans the task.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

from dcg.graph import reachable
from dcg.tasks import EventKind, Reaction, Task, TaskError
from dcg.world import World
from pipeline.synthesis import SynthesisResult

from .monitor import DEFAULT_PATROL_ROUNDS
from .repair import diagnose
from .spec import NAVIGATE, CommandError, Goal, RobotSpec, display_name, list_phrase, write_spec

#: Question kind: may the robot drop the constraint that makes the task impossible?
DROP_CONSTRAINT = "drop_constraint"


@dataclass(frozen=True)
class Relaxation:
    """One constraint of a task, the task without it, and how to ask about dropping it."""

    relaxed: Task
    blocks: str            # "every way to Columbus passes through Harmony"
    ask: str               # "May I pass through Harmony?"


def _names(world: World, ids: Iterable[str]) -> str:
    return list_phrase([display_name(world, c) for c in ids])


def relaxations(world: World, task: Task) -> list[Relaxation]:
    """Each constraint of ``task`` and the task without it, in the order they are tried."""
    out: list[Relaxation] = []
    start = world.robot_capsule
    goals = list(task.visits) + [b for _, b in task.avoid_until]
    for a in task.avoid:
        rest = tuple(x for x in task.avoid if x != a)
        adj = world.adjacency()
        cut = {c: [d for d in ns if d != a] for c, ns in adj.items() if c != a}
        reach = set(reachable(cut, start)) if start is not None and start != a else set()
        blocked = [g for g in goals if g not in reach]
        why = (f"every way I know from {display_name(world, start)} to {_names(world, blocked)} passes through "
               f"{display_name(world, a)}") if blocked and start is not None else \
            f"staying out of {display_name(world, a)} blocks the task"
        out.append(Relaxation(replace(task, avoid=rest), why, f"May I pass through {display_name(world, a)}?"))
    for pair in task.avoid_until:
        a, b = pair
        out.append(Relaxation(replace(task, avoid_until=tuple(p for p in task.avoid_until if p != pair)),
                              f"I cannot reach {display_name(world, b)} before {display_name(world, a)}",
                              f"May I enter {display_name(world, a)} before {display_name(world, b)}?"))
    for pair in task.avoid_after:
        a, b = pair
        out.append(Relaxation(replace(task, avoid_after=tuple(p for p in task.avoid_after if p != pair)),
                              f"after {display_name(world, a)} I would need to pass through {display_name(world, b)}",
                              f"May I enter {display_name(world, b)} after {display_name(world, a)}?"))
    for r in task.reactions:
        if r.event.kind == EventKind.VISITED and r.prompt:
            a = r.event.capsules[0]
            out.append(Relaxation(replace(task, reactions=tuple(x for x in task.reactions if x != r)),
                                  f"{display_name(world, r.goal)} is not next to {display_name(world, a)}",
                                  f"May I leave {display_name(world, a)} for other modules than "
                                  f"{display_name(world, r.goal)}?"))
    return out


def unreachable_goal(world: World, task: Task) -> str | None:
    """A capsule the task must reach that no known hatch leads to (constraints ignored)."""
    start = world.robot_capsule
    if start is None:
        return None
    reach = set(reachable(world.adjacency(), start))
    needed = list(task.visits) + [b for _, b in task.avoid_until] + [r.goal for r in task.reactions]
    for g in needed:
        if g not in reach:
            return g
    return None


def explain(world: World, task: Task, realizable: Callable[[Task], bool]) -> tuple[str, str, Task | None]:
    """Why ``task`` is impossible, the repair question, and the relaxed task a *yes* would plan."""
    missing = unreachable_goal(world, task)
    if missing is None:
        for r in relaxations(world, task):
            if realizable(r.relaxed):
                return f"{promise(world, task, can=False)}: {r.blocks}.", r.ask, r.relaxed
    if missing is not None:
        d = diagnose(world, Goal(NAVIGATE, missing))
        return (f"{promise(world, task, can=False)}. {d.text}",   # d.text: a sentence of its own
                f"Which module is {display_name(world, missing)} connected to?", None)
    return (f"{promise(world, task, can=False)}: its constraints leave no way to do it on the hatches I know.",
            "Tell me about a hatch I do not know of, or give me a task with fewer constraints.", None)


def write_and_solve(world: World, task: Task, encoding: str,
                    synthesize: Callable[..., SynthesisResult]) -> tuple[RobotSpec, SynthesisResult, float, float]:
    """The task's spec and its synthesis result, with the seconds each took."""
    t0 = time.perf_counter()
    spec = write_spec(world, task, encoding=encoding)
    t1 = time.perf_counter()
    result = synthesize(spec.gr1, robotics_init=True, cooperative=True)
    return spec, result, t1 - t0, time.perf_counter() - t1


def describe(world: World, task: Task) -> str:
    """The task in words with the modules' names ("visit Harmony, then Columbus; never enter the US Lab")."""
    return task.describe(lambda c: display_name(world, c))


def promise(world: World, task: Task, can: bool = True) -> str:
    """"I can visit Harmony, then Columbus" / "I cannot visit ..."; a task with nothing to visit is a
    promise about how to fly ("I will never enter Harmony" / "I cannot promise to never enter
    Harmony"), never "I can never enter Harmony", which reads as a thing the robot is unable to do."""
    words = describe(world, task)
    if task.visits:
        return f"I {'can' if can else 'cannot'} {words}"
    return f"I will {words}" if can else f"I cannot promise to {words}"


def route_words(world: World, route: tuple[str, ...]) -> str:
    names = [display_name(world, c) for c in route]
    return f" Route: {' → '.join(names)}." if len(names) > 1 else ""


__all__ = ["DEFAULT_PATROL_ROUNDS", "DROP_CONSTRAINT", "describe", "promise", "Relaxation", "explain", "relaxations",
           "route_words", "unreachable_goal", "write_and_solve", "CommandError", "TaskError", "Reaction"]
