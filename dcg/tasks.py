"""Multi-step tasks: what a root grounding set of task symbols asks the robot to do.

Single commands ground to one goal (``action(navigate,c)``, ``action(pickup,o)``).
Operators also give *tasks*: several destinations ("visit destiny, unity and the
cupola"), an order ("go to harmony and then to columbus"), capsules to avoid
("without passing through the us lab", "stay out of columbus"), "until" and
"after" constraints, repetition ("patrol between the jem and columbus") and
reactions to sensed events ("whenever the crew calls, come to harmony"). Each
clause is one symbol of the space (:data:`dcg.symbols.SYMBOL_CLASSES`, kind
``task``), grounded phrase by phrase like every other symbol:

====================================  ===========================================
root symbol                           Task field
====================================  ===========================================
``visit(c)``                          ``visits`` (any order unless ``sequence``)
``sequence(a,b)``                     ``order=SEQUENCE``: a, then b (a chain)
``avoid(c)``                          ``avoid``: G !c
``avoid_until(a,b)``                  ``avoid_until``: !a U b
``avoid_after(a,b)``                  ``avoid_after``: G(a -> X G !b)
``patrol()``                          ``patrol``: G F v for every visit
``on_event(crew_call,g)``             ``Reaction(Event(CREW_CALL), g)``
``on_hatch_closed(a,b,g)``            ``Reaction(Event(HATCH_CLOSED, (a, b)), g)``
``on_visit(a,g)``                     ``Reaction(Event(VISITED, (a,)), g)``
``on_visit_next(a,g)``                ``Reaction(Event(VISITED, (a,)), g, prompt=True)``
====================================  ===========================================

Phrases inside a task ground *parts* (``event(crew_call)``, ``visited(a)``,
``until(a)``, ``closed(a)``): conditions that only a clause at the root uses. A root that
holds a part, a pick-up, or a chain that does not order every visit is not a
task that can be acted on (:class:`TaskError` says why, and the kind is
``unknown``). Inside a task, ``action(navigate,c)`` counts as ``visit(c)``.

A :class:`Task` is canonical, so two readings of the same task compare equal:
visits in any order are sorted, avoidance lists sorted, a hatch's capsules
sorted, a patrol of two capsules is unordered (going back and forth is the
same either way round), and a patrol cycle of three or more starts at its
smallest capsule id (a cycle has no first element).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import Enum

from .errors import DCGError
from .symbols import ACTION, TASK, TASK_PART, Symbol
from .text import list_phrase
from .world import World

__all__ = ["Order", "EventKind", "Event", "Reaction", "Task", "TaskError", "task_of", "task_from_symbols",
           "task_symbols", "is_task_root"]


class TaskError(DCGError):
    """A task that names unknown capsules or contradicts itself, with the reason in words."""


class Order(str, Enum):
    ANY = "any"            # visit every capsule of `visits` eventually, any order:   AND_i F v_i
    SEQUENCE = "sequence"  # visit them in the order given:                           F(v1 & F(v2 & F(...)))


class EventKind(str, Enum):
    CREW_CALL = "crew_call"        # a crew member calls the robot (an environment input)
    HATCH_CLOSED = "hatch_closed"  # the hatch between capsules[0] and capsules[1] is found closed
    VISITED = "visited"            # the robot is in capsules[0]


@dataclass(frozen=True)
class Event:
    kind: EventKind
    capsules: tuple[str, ...] = ()


@dataclass(frozen=True)
class Reaction:
    event: Event
    goal: str                 # capsule id to go to when the event happens
    # VISITED only: the very next capsule entered is `goal` (G(a -> X g)); else eventually (G(e -> F g))
    prompt: bool = False


@dataclass(frozen=True)
class Task:
    visits: tuple[str, ...] = ()                    # capsule ids, in the order said
    order: Order = Order.ANY
    avoid: tuple[str, ...] = ()                     # never entered:                        G !a
    avoid_until: tuple[tuple[str, str], ...] = ()   # (a, b): a not entered until b visited: !a U b
    avoid_after: tuple[tuple[str, str], ...] = ()   # (a, b): once a visited, b never again: G(a -> X G !b)
    patrol: bool = False                            # repeat `visits` forever (in order if SEQUENCE): G F v_i
    # CREW_CALL: G(call -> F goal); HATCH_CLOSED: if found closed, wait in goal instead of the visits;
    # VISITED: as above
    reactions: tuple[Reaction, ...] = ()

    @property
    def only_avoids(self) -> bool:
        """Whether the task only says where not to go ("stay out of columbus"): plain avoidances,
        no visit, patrol, reaction or until/after; the same as a negated navigation."""
        return bool(self.avoid) and not (self.visits or self.patrol or self.reactions
                                         or self.avoid_until or self.avoid_after)

    def capsules(self) -> set[str]:
        """Every capsule id the task names."""
        out = set(self.visits) | set(self.avoid)
        out |= {c for pair in self.avoid_until + self.avoid_after for c in pair}
        for r in self.reactions:
            out |= set(r.event.capsules) | {r.goal}
        return out

    @property
    def text(self) -> str:
        """The task in the meaning notation of :mod:`dcg.meanings` ("sequence harmony columbus ; avoid us_lab")."""
        clauses: list[str] = []
        if self.patrol:
            clauses.append("patrol " + " ".join(self.visits))
        elif len(self.visits) == 1:
            clauses.append("navigate " + self.visits[0])
        elif self.visits:
            clauses.append(("sequence " if self.order == Order.SEQUENCE else "visit ") + " ".join(self.visits))
        if self.avoid:
            clauses.append("avoid " + " ".join(self.avoid))
        clauses += [f"avoid_until {a} {b}" for a, b in self.avoid_until]
        clauses += [f"avoid_after {a} {b}" for a, b in self.avoid_after]
        for r in self.reactions:
            if r.event.kind == EventKind.CREW_CALL:
                clauses.append(f"on crew_call {r.goal}")
            elif r.event.kind == EventKind.HATCH_CLOSED:
                clauses.append(f"on hatch_closed {' '.join(r.event.capsules)} {r.goal}")
            else:
                clauses.append(f"on {'visit_next' if r.prompt else 'visit'} {r.event.capsules[0]} {r.goal}")
        return " ; ".join(clauses)

    def describe(self, name: Callable[[str], str] = str) -> str:
        """The task in the robot's words, each capsule as ``name`` calls it: by its id by default
        (``Grounding.to_json``: "visit harmony, then columbus; never enter us_lab"), by its display
        name in replies (:func:`pipeline.control.task_plans.describe`: "... never enter the US Lab")."""
        parts: list[str] = []
        if self.visits:
            names = [name(c) for c in self.visits]
            joined = ", then ".join(names) if self.order == Order.SEQUENCE else list_phrase(names)
            parts.append(("patrol " if self.patrol else "visit ") + joined)
        if self.avoid:
            parts.append("never enter " + list_phrase([name(a) for a in self.avoid], "or"))
        parts += [f"stay out of {name(a)} until I have been in {name(b)}" for a, b in self.avoid_until]
        parts += [f"once I have been in {name(a)}, never enter {name(b)}" for a, b in self.avoid_after]
        for r in self.reactions:
            if r.event.kind == EventKind.CREW_CALL:
                parts.append(f"come to {name(r.goal)} whenever the crew calls")
            elif r.event.kind == EventKind.HATCH_CLOSED:
                a, b = r.event.capsules
                parts.append(f"wait in {name(r.goal)} if the hatch between {name(a)} and {name(b)} is closed")
            elif r.prompt:
                parts.append(f"go straight from {name(r.event.capsules[0])} to {name(r.goal)}")
            else:
                parts.append(f"go to {name(r.goal)} after every visit to {name(r.event.capsules[0])}")
        return "; ".join(parts)


def make_task(visits: Iterable[str] = (), order: Order = Order.ANY, avoid: Iterable[str] = (),
              avoid_until: Iterable[tuple[str, str]] = (), avoid_after: Iterable[tuple[str, str]] = (),
              patrol: bool = False, reactions: Iterable[Reaction] = ()) -> Task:
    """The canonical :class:`Task` of these clauses (see the module docstring); raises
    :class:`TaskError` when they contradict each other."""
    visits = tuple(visits)
    if len(set(visits)) != len(visits) and not patrol:
        raise TaskError(f"a capsule is visited twice in one sequence ({' '.join(visits)})")
    if patrol and not visits:
        raise TaskError("a patrol with no capsule to go round")
    if order == Order.ANY or len(visits) <= 1 or (patrol and len(visits) == 2):
        visits, order = tuple(sorted(set(visits))), Order.ANY
    elif patrol:
        k = visits.index(min(visits))
        visits = visits[k:] + visits[:k]
    avoid = tuple(sorted(set(avoid)))
    clash = sorted(set(avoid) & set(visits))
    if clash:
        raise TaskError(f"{clash[0]} is both to be visited and avoided")
    pairs = []
    for name, given in (("avoid_until", avoid_until), ("avoid_after", avoid_after)):
        ps = tuple(sorted(set((str(a), str(b)) for a, b in given)))
        for a, b in ps:
            if a == b:
                raise TaskError(f"{name}: {a} is constrained by itself")
            if name == "avoid_until" and a in avoid:
                raise TaskError(f"{a} is avoided for good and only until {b} at once")
        pairs.append(ps)
    reactions = tuple(sorted(set(_canonical(r) for r in reactions), key=_reaction_key))
    for r in reactions:
        if r.goal in avoid:
            raise TaskError(f"{r.goal} is both a goal of a reaction and avoided")
    return Task(visits, order, avoid, pairs[0], pairs[1], patrol, reactions)


def _canonical(r: Reaction) -> Reaction:
    if r.event.kind == EventKind.HATCH_CLOSED:
        caps = tuple(sorted(r.event.capsules))
        if len(caps) != 2 or caps[0] == caps[1]:
            raise TaskError(f"a hatch joins two different capsules, not {' and '.join(caps) or 'none'}")
        return Reaction(Event(r.event.kind, caps), r.goal, False)
    if r.event.kind == EventKind.VISITED:
        if len(r.event.capsules) != 1:
            raise TaskError("a visit event names exactly one capsule")
        if r.event.capsules[0] == r.goal:
            raise TaskError(f"a reaction to being in {r.goal} that goes to {r.goal}")
        return r
    if r.event.capsules or r.prompt:
        raise TaskError("a crew call names no capsule and has no 'next'")
    return r


def _reaction_key(r: Reaction) -> tuple[str, tuple[str, ...], str, bool]:
    return (r.event.kind.value, r.event.capsules, r.goal, r.prompt)


def is_task_root(root: Iterable[Symbol]) -> bool:
    """Whether a root grounding set holds task symbols or parts (it is then read by :func:`task_of`)."""
    return any(s.kind in (TASK, TASK_PART) for s in root)


def task_from_symbols(root: Iterable[Symbol]) -> Task | None:
    """The task a root's symbols express, without a world (capsule ids unchecked).

    None when the root holds no task symbol (a single command, a fact, talk);
    :class:`TaskError` when it holds task symbols that do not make one task:
    conflicting, incomplete, or mixed with anything but ``action(navigate,_)``.
    """
    root = sorted(set(root))
    if not is_task_root(root):
        return None
    parts = [s for s in root if s.kind == TASK_PART]
    if parts:
        raise TaskError("a condition that no clause uses: " + " ".join(s.text for s in parts))
    other = [s for s in root if s.kind != TASK and not (s.kind == ACTION and s.args[0] == "navigate")]
    if other:
        raise TaskError("task clauses mixed with " + " ".join(s.text for s in other))
    by: dict[str, list[tuple[str, ...]]] = {}
    for s in root:
        cls = "visit" if s.kind == ACTION else s.cls
        args = s.args[1:] if s.kind == ACTION else s.args
        by.setdefault(cls, []).append(tuple(str(a) for a in args))
    visits = {a for (a,) in by.get("visit", ())}
    chain_pairs = by.get("sequence", [])
    order, ordered = Order.ANY, sorted(visits)
    if chain_pairs:
        ordered = _chain(chain_pairs)
        missing = sorted(visits - set(ordered))
        if missing:
            raise TaskError(f"the order says nothing about {', '.join(missing)}")
        order = Order.SEQUENCE
    patrol = "patrol" in by
    reactions = [Reaction(Event(EventKind.CREW_CALL), g) for ev, g in by.get("on_event", ())
                 if ev == EventKind.CREW_CALL.value]
    unknown_events = sorted({ev for ev, _ in by.get("on_event", ())} - {e.value for e in EventKind})
    if unknown_events:
        raise TaskError(f"unknown event {unknown_events[0]!r}")
    reactions += [Reaction(Event(EventKind.HATCH_CLOSED, (a, b)), g) for a, b, g in by.get("on_hatch_closed", ())]
    reactions += [Reaction(Event(EventKind.VISITED, (a,)), g) for a, g in by.get("on_visit", ())]
    reactions += [Reaction(Event(EventKind.VISITED, (a,)), g, prompt=True) for a, g in by.get("on_visit_next", ())]
    avoid = [a for (a,) in by.get("avoid", ())]
    task = make_task(ordered, order, avoid, [(a, b) for a, b in by.get("avoid_until", ())],
                     [(a, b) for a, b in by.get("avoid_after", ())], patrol, reactions)
    if len(task.visits) == 1 and not (task.avoid or task.avoid_until or task.avoid_after or task.patrol
                                      or task.reactions):
        raise TaskError(f"a single visit to {task.visits[0]} with no other clause is a plain command")
    if not task.visits and not (task.avoid or task.avoid_until or task.avoid_after or task.reactions):
        raise TaskError("nothing to do: " + " ".join(s.text for s in root))
    prompts: dict[tuple[str, ...], str] = {}
    for r in task.reactions:
        if r.event.kind == EventKind.VISITED:
            prev = prompts.setdefault(r.event.capsules, r.goal)
            if r.prompt and prev != r.goal:
                raise TaskError(f"after {r.event.capsules[0]} the next capsule cannot be both {prev} and {r.goal}")
    return task


def _chain(pairs: list[tuple[str, ...]]) -> list[str]:
    """The one chain ``a -> b -> c`` the ``sequence`` pairs form, or TaskError."""
    nxt: dict[str, str] = {}
    prev: dict[str, str] = {}
    for a, b in pairs:
        if a == b:
            raise TaskError(f"{a} cannot come after itself")
        if a in nxt and nxt[a] != b:
            raise TaskError(f"after {a} comes both {nxt[a]} and {b}")
        if b in prev and prev[b] != a:
            raise TaskError(f"{b} comes both after {prev[b]} and after {a}")
        nxt[a], prev[b] = b, a
    starts = [a for a in nxt if a not in prev]
    if len(starts) != 1:
        raise TaskError("the order is " + ("a loop" if not starts else "split into separate chains"))
    out = [starts[0]]
    while out[-1] in nxt:
        out.append(nxt[out[-1]])
    if len(out) != len(set(nxt) | set(prev)):
        raise TaskError("the order is split into separate chains")
    return out


def task_of(root: Iterable[Symbol], world: World) -> Task | None:
    """The task a root grounding set expresses, or None if it expresses no task (single commands stay Kind.ACTION).

    Raises :class:`TaskError` for task symbols that conflict, are incomplete,
    or name what is not a capsule of ``world``.
    """
    task = task_from_symbols(root)
    if task is None:
        return None
    for c in sorted(task.capsules()):
        if c not in world:
            raise TaskError(f"the task names {c!r}, which world {world.name!r} does not have")
        if not world[c].is_capsule:
            raise TaskError(f"the task names {c!r}, which is not a capsule of world {world.name!r}")
    return task


def task_symbols(task: Task) -> tuple[Symbol, ...]:
    """The canonical root grounding set of a task (the inverse of :func:`task_from_symbols`)."""
    out: list[Symbol] = [Symbol.make("visit", v) for v in task.visits]
    if task.order == Order.SEQUENCE:
        out += [Symbol.make("sequence", a, b) for a, b in zip(task.visits, task.visits[1:])]
    out += [Symbol.make("avoid", a) for a in task.avoid]
    out += [Symbol.make("avoid_until", a, b) for a, b in task.avoid_until]
    out += [Symbol.make("avoid_after", a, b) for a, b in task.avoid_after]
    if task.patrol:
        out.append(Symbol.make("patrol"))
    for r in task.reactions:
        if r.event.kind == EventKind.CREW_CALL:
            out.append(Symbol.make("on_event", r.event.kind.value, r.goal))
        elif r.event.kind == EventKind.HATCH_CLOSED:
            out.append(Symbol.make("on_hatch_closed", *r.event.capsules, r.goal))
        else:
            out.append(Symbol.make("on_visit_next" if r.prompt else "on_visit", r.event.capsules[0], r.goal))
    return tuple(sorted(set(out)))
