"""The state controller's decision loop (the paper's Sec. 3.3, Fig. 2).

A grounded utterance arrives (any object with ``.root``, ``.kind``,
``.reason`` and ``.latency_ms``, e.g. :class:`train.grounder.Grounding`; a bare
:class:`~dcg.symbols.Symbol` or a tuple of symbols also works):

* **declarative** (``connected(a,b)``, ``located(o,p)``): update the world
  model and acknowledge in words; no synthesis. If a command is waiting for a
  repair, synthesis of that command runs again on the new world.
* **action** (``action(navigate,c)``, ``action(pickup,o)``): write the GR(1)
  specification from the world model (:mod:`pipeline.control.spec`), keep it in
  the run directory, synthesise it (``robotics_init=True, cooperative=True``).
  Realizable: reply with the plan and the controller. Unrealizable: explain
  why (:func:`pipeline.control.repair.diagnose`) and ask a targeted question about
  the best verified repair; :meth:`StateController.answer` takes the reply.

Everything else is answered in words, never changing the world or moving the
robot. The kind comes from the grounding (:class:`dcg.kinds.Kind`), or from
:func:`dcg.kinds.classify_root` on the root for bare symbols:

* **question** (``ask_where``, ``ask_connected``, ``ask_located``,
  ``ask_route``, ``ask_contents``, ``ask_capabilities``): reply kind
  :data:`ANSWER`, answered from the world model by :mod:`pipeline.control.answers`;
  a pending question stays pending;
* **negated** (``negated(navigate,c)``): "OK, I will not go to Columbus."
  (acknowledged; a pending command with that goal is dropped);
* **social**: a short friendly reply; **stop**: "Stopping: I am holding
  position in the JEM." (any pending command is dropped); **unsupported**:
  refused, saying what the robot can do;
* **unknown** / **concept**: not understood, saying which objects or
  capsules were understood and suggesting the nearest command form.

Decisions on bad input (the world is never changed by a refused input):

* commands about unknown things, navigation to a non-capsule, picking up a
  capsule or the robot, unknown actions, several commands at once: refused;
* ``connected(c,c)``, connections of non-capsules or unknown ids: refused;
* ``located(o,p)`` for an object the world places elsewhere: *asked*, not
  refused -- objects do move ("I thought the drill was in JEM. Has it moved
  to Harmony?"); yes moves it, no keeps the world;
* ``located`` of the robot itself (its capsule comes from its sensors), of a
  capsule, into something that is neither a capsule nor a container, or
  making a containment cycle: refused;
* a declaration the world already holds: acknowledged, nothing changes;
* new capsules cannot be declared (symbols only name known objects).

Every reply carries its timings in milliseconds: ``grounding_ms`` (from the
grounding), ``spec_ms`` (writing the specification), ``realizability_ms``
(parse, BDDs and fixpoint), ``strategy_ms`` (strategy or counterstrategy),
``synthesis_ms``, ``repair_ms`` (diagnosis, repair search and verification)
and ``total_ms`` (the whole decision, without grounding).
"""

from __future__ import annotations

import re
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from dcg.errors import WorldError
from dcg.kinds import Kind, canonical_root, classify_root
from dcg.space import is_container
from dcg.symbols import NEGATED as NEGATED_SYMBOL
from dcg.symbols import QUESTION as QUESTION_SYMBOL
from dcg.symbols import SPEECH_ACT, Symbol
from dcg.tasks import Task, TaskError, task_of
from dcg.world import World
from pipeline.synthesis import Controller, SynthesisError, SynthesisResult
from train.grounder import NOT_SURE_REASON, Grounding

from . import task_plans
from .answers import answer as answer_question
from .answers import place_phrase
from .monitor import TaskMonitor
from .readings import in_words
from .repair import (
    CONFIRM_MOVE,
    OPEN,
    Diagnosis,
    Question,
    Repair,
    RepairSession,
    apply_fact,
    diagnose,
    fact_args,
    fact_text,
    oriented,
    plan_text,
)
from .spec import (
    BINARY,
    NAVIGATE,
    ONE_HOT,
    PICKUP,
    CapsuleEncoding,
    CommandError,
    EncodingError,
    Goal,
    MissionGoal,
    RobotSpec,
    display_name,
    list_phrase,
    object_phrase,
    write_spec,
)

#: Reply kinds.
ACKNOWLEDGED = "acknowledged"
PLAN = "plan"
QUESTION = "question"
REFUSED = "refused"
NOT_UNDERSTOOD = "not_understood"
CANCELLED = "cancelled"
UNREALIZABLE = "unrealizable"     # only with repair=False
ANSWER = "answer"                 # a question answered from the world model

#: Repairs of stations with more capsules are verified in the binary encoding (``verify_encoding="auto"``).
VERIFY_BINARY_ABOVE = 12
#: ``encoding="auto"``: one-hot (the paper's) up to this many capsules, binary above.
AUTO_BINARY_ABOVE = 12
INFO = "info"

#: A question that asks the operator to confirm a change the robot was told about, set aside (and
#: the repair question it interrupted kept) until answered: an object that has moved, or a fact the
#: operator says is false that the world model holds ("is not connected", "is not in").
CONFIRM_REMOVE = "confirm_remove"
CONFIRMATIONS = (CONFIRM_MOVE, CONFIRM_REMOVE)
#: Replies kept in :attr:`StateController.history` (each may hold a controller's BDDs): a long
#: session must not grow without bound.
HISTORY = 50


@dataclass
class Reply:
    """What the state controller answers to one input."""

    kind: str
    text: str
    world_changed: bool = False
    spec_paths: dict[str, Path] = field(default_factory=dict)
    realizable: bool | None = None
    question: Question | None = None
    timings: dict[str, float] = field(default_factory=dict)
    symbols: tuple[Symbol, ...] = ()
    goal: Goal | None = None
    spec: RobotSpec | None = None
    controller: Controller | None = None
    synthesis: SynthesisResult | None = field(default=None, repr=False)
    diagnosis: Diagnosis | None = None
    repair: Repair | None = None
    route: tuple[str, ...] = ()
    task: Task | None = None
    patrol_rounds: int = task_plans.DEFAULT_PATROL_ROUNDS

    @property
    def encoding(self) -> CapsuleEncoding | None:
        """The proposition encoding for the executive (None without a spec)."""
        return self.spec.encoding if self.spec is not None else None

    @property
    def mission_goal(self) -> MissionGoal | TaskMonitor | None:
        """The goal in the executive's form (capsule id, ``{capsule, holding}``, or a task's monitor)."""
        if self.spec is None:
            return None
        if self.spec.task is not None:
            return TaskMonitor(self.spec.task, self.patrol_rounds)
        return self.spec.mission_goal()


def _ms(seconds: float) -> float:
    return round(seconds * 1000.0, 4)


#: What the controller acts on: a grounded utterance, or a root given directly (its kind then
#: comes from the one policy, :func:`dcg.kinds.classify_root`).
Utterance = Grounding | Symbol | Sequence[Symbol]


def _roots(grounding: Utterance) -> tuple[tuple[Symbol, ...], Kind | None, str, float | None]:
    if isinstance(grounding, Grounding):
        return tuple(grounding.root), grounding.kind, grounding.reason or "", grounding.latency_ms
    if isinstance(grounding, Symbol):
        return canonical_root((grounding,)), None, "", None
    root = tuple(grounding)
    # equivalent readings one way, as the grounder writes them (checked for non-symbols in _handle)
    return (canonical_root(root) if all(isinstance(s, Symbol) for s in root) else root), None, "", None


_TALK = (QUESTION_SYMBOL, NEGATED_SYMBOL, SPEECH_ACT)


def kind_of(root: Sequence[Symbol], kind: Kind | str | None = None) -> Kind:
    """The utterance's :class:`~dcg.kinds.Kind`, by the one policy (:func:`dcg.kinds.classify_root`).

    The root decides. A grounding that carries a kind which does not act (say
    ``question``, or ``unknown`` because it was not confident enough) is never
    acted on, whatever its root holds.
    """
    if not root or not all(isinstance(s, Symbol) for s in root):
        return Kind.UNKNOWN
    derived = classify_root(root)[0]
    try:
        carried = Kind(str(kind)) if kind is not None else None
    except ValueError:
        carried = None
    if derived.acts and carried is not None and not carried.acts:
        return Kind.UNKNOWN
    return derived


def _mentioned(world: World, root: Sequence[Symbol]) -> list[str]:
    """Ids of world objects the symbols name (objects and places, nested symbols too), in order."""
    out: list[str] = []
    for s in root:
        for v in s.strings():
            if v in world and v != world.robot and v not in out:
                out.append(v)
    return out


@dataclass
class _Decl:
    status: str            # "ok" | "known" | "refused" | "ask"
    text: str
    changed: bool = False
    question: Question | None = None
    world: World | None = None     # the world with the declaration (when ``changed``)


class StateController:
    """The stateful decision loop: ``handle(grounding)``, ``answer(yes)``, ``world``.

    ``run_dir``: specifications are written to ``run_dir/specs`` as
    ``NNN_<action>_<target>_<encoding>.slugsin`` and ``.structuredslugs``.
    ``encoding``: ``"onehot"`` (the paper's), ``"binary"`` or ``"auto"`` (one-hot up
    to :data:`AUTO_BINARY_ABOVE` capsules).
    ``synthesize``: the synthesiser (default :func:`pipeline.synthesis.synthesize`),
    called as ``synthesize(spec, robotics_init=True, cooperative=True)``.
    """

    def __init__(self, world: World, *, run_dir: str | Path | None = None, encoding: str = ONE_HOT,
                 synthesize: Callable[..., SynthesisResult] | None = None, repair: bool = True,
                 max_repairs: int = 25, predict_route: bool = True,
                 verify_encoding: str | None = "auto",
                 patrol_rounds: int = task_plans.DEFAULT_PATROL_ROUNDS):
        if synthesize is None:
            from pipeline.synthesis import synthesize as default_synthesize
            synthesize = default_synthesize
        self._world = world
        self.run_dir = Path(run_dir) if run_dir is not None else None
        self.encoding = encoding
        self._synthesize = synthesize
        self.repair_enabled = repair
        self.max_repairs = max_repairs
        self.predict_route = predict_route
        #: Encoding of the specs that verify candidate repairs: the same semantics in either
        #: encoding; "auto" uses the binary one above VERIFY_BINARY_ABOVE capsules (much faster
        #: to synthesise), else the controller's. The accepted repair is then synthesised in
        #: the controller's encoding anyway.
        self.verify_encoding = verify_encoding
        if patrol_rounds < 1:
            raise ValueError(f"patrol_rounds must be at least 1, got {patrol_rounds}")
        self.patrol_rounds = patrol_rounds
        self._pending_task: Task | None = None     # an impossible task, replanned when the world changes
        self._relaxed_task: Task | None = None     # what a "yes" to DROP_CONSTRAINT plans
        self.history: deque[Reply] = deque(maxlen=HISTORY)
        self._session: RepairSession | None = None
        self._question: Question | None = None
        self._deferred: Symbol | None = None       # a command waiting for a confirmation
        self._suspended: Question | None = None    # a repair question set aside by a confirmation
        self._ruled_out: set[Symbol] = set()       # facts the operator said are false
        self._unsure: tuple[Symbol, ...] = ()      # the reading the grounder was not sure enough to act on
        self._n_specs = 0

    def warm_up(self) -> float:
        """Synthesise a two-capsule spec once (imports, BDD library); returns seconds taken.

        The first synthesis in a process pays for loading the BDD library; call
        this before the first command to keep that out of its timings.
        """
        from dcg.world import WorldObject, validate_world

        t0 = time.perf_counter()
        tiny = validate_world(World(name="warm_up", objects=(
            WorldObject(id="a", type="capsule"), WorldObject(id="b", type="capsule"),
            WorldObject(id="robot", type="robot", inside="a")), connections=frozenset({("a", "b")}),
            robot="robot"))
        for enc in {self._encoding_for(self._world), BINARY}:
            spec = write_spec(tiny, Goal(NAVIGATE, "b"), encoding=enc)
            self._synthesize(spec.gr1, robotics_init=True, cooperative=True)
        return time.perf_counter() - t0

    # --- state ------------------------------------------------------------------------
    @property
    def world(self) -> World:
        return self._world

    @property
    def pending_question(self) -> Question | None:
        return self._question

    @property
    def pending_goal(self) -> Goal | None:
        return self._session.goal if self._session else None

    def set_world(self, world: World) -> None:
        """Replace the world model (e.g. the executive moved the robot)."""
        self._world = world

    def robot_moved(self, capsule: str, position: Sequence[float] | None = None) -> None:
        """The robot is now in ``capsule`` (from the executive), at ``position`` (in the world's
        coordinates) or, when that is not known, at the capsule's own position."""
        world, robot = self._world, self._world.robot
        assert robot is not None   # the executive flew it
        if world[robot].inside != capsule:
            world = world.with_location(robot, capsule)
        self._world = world.with_position(robot, position if position is not None else world[capsule].position)

    def hatch_closed(self, a: str, b: str, goal: Goal, prefix: str = "") -> Reply:
        """The executive found the hatch between ``a`` and ``b`` closed while working on ``goal``:
        the connection leaves the world model, is remembered as closed (no repair question offers
        it again), and ``goal`` is planned anew from where the robot is (a plan, or the diagnosis
        and a question, as for any command)."""
        timings: dict[str, float] = {}
        t0 = time.perf_counter()
        if self._world.is_connected(a, b):
            self._world = self._world.without_connection(a, b)
        self._ruled_out.update({Symbol.make("connected", a, b), Symbol.make("connected", b, a)})
        return self._replan_after_flight(goal, prefix, timings, t0)

    def object_missing(self, obj: str, where: str | None, goal: Goal, prefix: str = "") -> Reply:
        """The executive did not find ``obj`` in ``where``, where the world model had it, while
        working on ``goal``: its place becomes unknown (and ``located(obj, where)`` is remembered as
        false), and ``goal`` is planned anew: with the object's place unknown that is the diagnosis
        and the question about where it is, as for any object of unknown location."""
        timings: dict[str, float] = {}
        t0 = time.perf_counter()
        if obj in self._world:
            believed = self._world[obj].inside
            self._world = without_location(self._world, obj)
            for place in {p for p in (where, believed) if p is not None}:
                self._ruled_out.add(Symbol.make("located", obj, place))
        return self._replan_after_flight(goal, prefix, timings, t0)

    def _replan_after_flight(self, goal: Goal, prefix: str, timings: dict[str, float], t0: float) -> Reply:
        """What a flight taught is in the world model: drop whatever was pending and plan ``goal``
        anew from where the robot is (a plan, or the diagnosis and a question)."""
        self._drop_pending()
        reply = self._plan(goal, prefix, True, timings)
        reply.timings = {**timings, **reply.timings}
        reply.timings["total_ms"] = _ms(time.perf_counter() - t0)
        self.history.append(reply)
        return reply

    def refuse(self, text: str) -> Reply:
        """A refusal the session worked out from the words themselves (an unknown name, a capsule
        connected to itself); the world is unchanged and a pending question stays pending."""
        reply = self._keep_question(Reply(REFUSED, text))
        self.history.append(reply)
        return reply

    def declared_false(self, facts: Sequence[Symbol]) -> Reply:
        """The operator said that a fact is *not* so ("the harmony capsule is not connected to the
        columbus capsule"). Never added: a fact the world model holds is asked about (yes takes it
        off the map), one it does not hold is remembered as false (no repair question offers it)."""
        t0 = time.perf_counter()
        reply = self._declared_false(tuple(facts))
        reply.symbols = tuple(facts)
        reply.timings["total_ms"] = _ms(time.perf_counter() - t0)
        self.history.append(reply)
        return reply

    def _declared_false(self, facts: tuple[Symbol, ...]) -> Reply:
        world = self._world
        if len(facts) != 1 or facts[0].cls not in ("connected", "located") or len(facts[0].args) != 2:
            return self._keep_question(Reply(NOT_UNDERSTOOD, "I understood that something is not so, but "
                                                             "not which one fact, so I changed nothing."))
        fact = facts[0]
        a, b = fact.args
        for x in (a, b):
            if not isinstance(x, str) or x not in world:
                return self._keep_question(Reply(REFUSED, f"I don't know anything called "
                                                          f"{str(x).replace('_', ' ')!r}, so I did not change "
                                                          f"my world model."))
        assert isinstance(a, str) and isinstance(b, str)   # checked just above
        if fact.cls == "connected":
            if a == b:
                return self._keep_question(Reply(ACKNOWLEDGED, f"Right: a capsule is never connected to "
                                                               f"itself. Nothing changes about "
                                                               f"{display_name(world, a)}."))
            for x in (a, b):
                if not world[x].is_capsule:
                    return self._keep_question(Reply(REFUSED, f"{_cap(object_phrase(world, x))} is a "
                                                              f"{world[x].type}, not a capsule; only "
                                                              f"capsules are connected."))
            a, b = oriented(world, a, b)
            holds = world.is_connected(a, b)
            said = f"{display_name(world, a)} is not connected to {display_name(world, b)}"
            ask = (f"I thought {display_name(world, a)} was connected to {display_name(world, b)}. "
                   f"Should I take that connection off my map?")
            variants = {Symbol.make("connected", a, b), Symbol.make("connected", b, a)}
        else:
            if a == world.robot:
                return self._keep_question(Reply(REFUSED, "I know which capsule I am in from my own "
                                                          "sensors, so I did not change my position."))
            holds = world[a].inside == b or (world[b].is_capsule and world.capsule_of(a) == b)
            said = f"{object_phrase(world, a)} is not in {place_phrase(world, b)}"
            ask = (f"I thought {object_phrase(world, a)} was in {place_phrase(world, b)}. Has it been "
                   f"moved out of it?")
            variants = {Symbol.make("located", a, b)}
        if holds:
            q = Question(CONFIRM_REMOVE, ask, Symbol.make(fact.cls, a, b))
            self._ask_confirmation(q)
            return Reply(QUESTION, q.text, question=q)
        pending = self._question
        if pending is not None and pending.kind not in CONFIRMATIONS and pending.fact in variants:
            return self._answer(False)          # the open repair question, answered no
        self._rule_out(variants)
        return self._keep_question(Reply(ACKNOWLEDGED, f"Understood: {said}. I did not have that on my "
                                                       f"map, so nothing changed, and I will not ask about it."))

    def _remove_fact(self, fact: Symbol) -> str:
        """Take a fact the operator confirmed false off the world model; what to say."""
        world = self._world
        a, b = fact_args(fact)
        if fact.cls == "connected":
            a, b = oriented(world, a, b)
            self._world = world.without_connection(a, b)
            variants = {Symbol.make("connected", a, b), Symbol.make("connected", b, a)}
            text = (f"Understood: {display_name(world, a)} is not connected to {display_name(world, b)}; "
                    f"I have taken that connection off my map.")
        else:
            self._world = without_location(world, a)
            variants = {Symbol.make("located", a, b)}
            text = (f"Understood: {object_phrase(world, a)} is no longer in {place_phrase(world, b)}, so I "
                    f"do not know where it is now.")
        self._rule_out(variants)
        return text

    # --- what is pending ---------------------------------------------------------------------
    def _drop_pending(self) -> None:
        """Forget everything pending: the open question, a repair question set aside by a
        confirmation, the command waiting for that confirmation, the repair session, and an
        impossible task with its relaxation. A new command or task does this, and so do "stop" and
        what a flight taught."""
        self._question = None
        self._suspended = None
        self._deferred = None
        self._session = None
        self._pending_task = self._relaxed_task = None

    def _close_session(self) -> None:
        """The repair session's command is planned or refused: the session ends, its question too."""
        self._session = None
        self._question = None

    def _ask_confirmation(self, q: Question) -> None:
        """Ask the confirmation ``q`` now; a repair question it interrupts is set aside, to be asked
        again once ``q`` is answered (:meth:`_resume_suspended`)."""
        if self._question is not None and self._question.kind not in CONFIRMATIONS:
            self._suspended = self._question
        self._question = q

    def _resume_suspended(self) -> None:
        """The confirmation is answered or superseded: the question it set aside is open again."""
        self._question, self._suspended = self._suspended, None

    def _rule_out(self, facts: set[Symbol]) -> None:
        """Remember ``facts`` as false: no repair question offers them, in the open session either."""
        self._ruled_out.update(facts)
        if self._session is not None:
            for v in facts:
                self._session.rule_out(v)

    # --- the loop -----------------------------------------------------------------------
    def handle(self, grounding: Utterance) -> Reply:
        """Act on a grounded utterance (see the module docstring)."""
        t0 = time.perf_counter()
        root, kind, reason, latency = _roots(grounding)
        self._unsure = tuple(grounding.suggestion) if isinstance(grounding, Grounding) else ()
        timings: dict[str, float] = {}
        if latency is not None:
            timings["grounding_ms"] = float(latency)
        reply = self._handle(root, kind, reason, timings)
        reply.symbols = root
        reply.timings = {**timings, **reply.timings}
        reply.timings["total_ms"] = _ms(time.perf_counter() - t0)
        self.history.append(reply)
        return reply

    def answer(self, yes: bool) -> Reply:
        """The operator's yes/no to the pending question."""
        t0 = time.perf_counter()
        reply = self._answer(bool(yes))
        reply.timings["total_ms"] = _ms(time.perf_counter() - t0)
        self.history.append(reply)
        return reply

    # --- handling -----------------------------------------------------------------------
    def _handle(self, root: tuple[Symbol, ...], kind: Kind | None, reason: str,
                timings: dict[str, float]) -> Reply:
        bad = [s for s in root if not isinstance(s, Symbol)]
        if bad:
            return self._keep_question(Reply(NOT_UNDERSTOOD, f"Sorry, I cannot use {bad[0]!r}."))
        k = kind_of(root, kind)
        if k == Kind.QUESTION:
            return self._answer_question(root, reason)
        if k == Kind.NEGATED:
            return self._negated(root, reason)
        if k == Kind.SOCIAL:
            return self._keep_question(Reply(
                ACKNOWLEDGED, "Glad to help! Tell me a module to fly to or an object to pick up, or ask "
                              "me a question (say 'help' to hear what I can do)."))
        if k == Kind.STOP:
            return self._stop()
        if k == Kind.UNSUPPORTED:
            return self._keep_question(Reply(
                REFUSED, "I cannot do that: I can fly to a module or pick up an object."))
        if k == Kind.TASK:
            return self._task(root, reason, timings)
        decls = [s for s in root if s.is_declarative]
        acts = [s for s in root if s.is_action]
        if len(acts) > 1 and not any(s.kind in _TALK for s in root):
            return self._keep_question(Reply(
                REFUSED, "Please give me one command at a time; I did not change anything."))
        if not k.acts or (not decls and not acts):
            return self._not_understood(root, reason)
        # Check every declaration before changing anything: a refused input leaves the world as it was.
        world = self._world
        texts: list[str] = []
        changed = False
        for d in decls:
            r = self._declaration(world, d)
            if r.status == "refused":
                return self._keep_question(Reply(REFUSED, r.text))
            if r.status == "ask":
                assert r.question is not None   # an "ask" declaration carries its question
                self._ask_confirmation(r.question)
                self._deferred = acts[0] if acts else None
                prefix = " ".join(texts)
                if changed:
                    self._world = world
                return Reply(QUESTION, (prefix + " " if prefix else "") + r.question.text,
                             world_changed=changed, question=r.question)
            texts.append(r.text)
            if r.changed:
                assert r.world is not None   # a declaration that changes the world carries it
                world = r.world
                changed = True
        if changed:
            self._world = world
        dropped_confirm: Question | None = None
        if self._question is not None and self._question.kind in CONFIRMATIONS:
            dropped_confirm = self._question
            self._resume_suspended()   # the confirmation is superseded by new input
            self._deferred = None
        prefix = " ".join(texts)
        if acts:
            return self._command(acts[0], prefix, changed, timings, dropped_confirm)
        if dropped_confirm is not None:
            prefix = _join(prefix, self._confirm_dropped_text(dropped_confirm))
        if changed and self._pending_task is not None:
            return self._plan_task(self._pending_task, prefix, changed, timings)
        if changed and self._session is not None:
            return self._replan(prefix, changed, timings)
        reply = Reply(ACKNOWLEDGED, prefix, world_changed=changed)
        return self._keep_question(reply)

    # --- words only: questions, negations, speech acts, not understood ------------------
    def _answer_question(self, root: tuple[Symbol, ...], reason: str) -> Reply:
        questions = [s for s in root if s.kind == QUESTION_SYMBOL]
        if len(questions) != 1:
            return self._not_understood(root, reason)
        return self._keep_question(Reply(ANSWER, answer_question(self._world, questions[0])))

    def _negated(self, root: tuple[Symbol, ...], reason: str) -> Reply:
        negations = [s for s in root if s.kind == NEGATED_SYMBOL]
        if len(negations) != 1 or len(negations[0].args) != 2:
            return self._not_understood(root, reason)
        action, target = negations[0].args
        world = self._world
        if action in (NAVIGATE, PICKUP) and isinstance(target, str) and target in world:
            what = Goal(action, target).describe(world)
        else:
            what = "do that"
        text = f"OK, I will not {what}."
        if self._drop_command(action, target):
            text += " I have dropped that command."
        return self._keep_question(Reply(ACKNOWLEDGED, text))

    def _drop_command(self, action: object, target: object) -> bool:
        """Forget a pending command with this goal (its repair question, or a deferred command)."""
        dropped = False
        session = self._session
        if session is not None and (session.goal.action, session.goal.target) == (action, target):
            self._session = None
            if self._question is not None and self._question.kind in CONFIRMATIONS:
                self._suspended = None
            else:
                self._question = None
            dropped = True
        deferred = self._deferred
        if deferred is not None and tuple(deferred.args) == (action, target):
            self._deferred = None
            dropped = True
        return dropped

    def _stop(self) -> Reply:
        world = self._world
        here = world.robot_capsule
        text = "Stopping: I am holding position" + (f" in {place_phrase(world, here)}." if here else ".")
        goal = self._session.goal if self._session is not None else None
        if goal is None and self._deferred is not None and len(self._deferred.args) == 2:
            action, target = self._deferred.args
            goal = Goal(str(action), str(target))
        pending = self._session is not None or self._deferred is not None or self._question is not None
        self._drop_pending()
        if not pending:
            return Reply(ACKNOWLEDGED, text)
        if goal is not None and goal.target in world:
            text += f" I have dropped the command to {goal.describe(world)}."
        else:
            text += " I have dropped my question."
        return Reply(CANCELLED, text)

    def _not_understood(self, root: tuple[Symbol, ...], reason: str) -> Reply:
        """Say what was understood, if anything, and suggest the nearest command form."""
        world = self._world
        if not root and self._unsure:
            # a reading held back only for want of confidence is said back; one held back because
            # the words say more or otherwise ("the drill is *not* in the jem") is not, as it would
            # put words in the operator's mouth: its objects are what was understood
            guess = in_words(world, self._unsure) if reason.startswith(NOT_SURE_REASON) else None
            if guess is not None:   # and how to say a single command plainly
                example = f" (for example: \"{guess}\")" if len(self._unsure) == 1 and \
                    self._unsure[0].is_action else ""
                return self._keep_question(Reply(NOT_UNDERSTOOD, f"I think you mean: {guess}, but I am not "
                                                                 f"sure enough to do it, so I did nothing. "
                                                                 f"Please say it again in other words{example}."))
            root = self._unsure      # what it mentions is what was understood
        ids = _mentioned(world, root)
        try_text = _suggestion(world, ids)
        if not root:
            why = _plain_reason(reason)
            return self._keep_question(Reply(NOT_UNDERSTOOD, f"Sorry, I did not understand that{why}. "
                                                             f"{try_text}"))
        conflicting = any(s.kind in _TALK for s in root) and (
            any(s.is_action or s.is_declarative for s in root)
            or sum(s.kind in _TALK for s in root) > 1)
        if ids:
            things = list_phrase([f"'{object_phrase(world, i)}'" for i in ids])
            if conflicting:
                text = f"I understood {things} but could not tell what you want me to do, so I did nothing."
            else:
                text = f"I understood {things} but not what to do with {'it' if len(ids) == 1 else 'them'}."
        elif conflicting:
            text = "Sorry, I could not tell what you want me to do, so I did nothing."
        else:
            text = "Sorry, I did not understand what to do."
        return self._keep_question(Reply(NOT_UNDERSTOOD, f"{text} {try_text}"))

    def _keep_question(self, reply: Reply) -> Reply:
        """Remind the operator of a question that is still open."""
        q = self._question
        if q is not None and reply.question is None:
            reply.question = q
            reply.text += f" I still need to know: {q.text}"
        return reply

    def _declaration(self, world: World, sym: Symbol) -> _Decl:
        args = [a for a in sym.args if isinstance(a, str)]
        if len(args) != len(sym.args) or len(args) != 2:
            return _Decl("refused", f"I cannot use the nested declaration {sym}.")
        unknown = [a for a in args if a not in world]
        if unknown:
            return _Decl("refused", f"I don't know anything called {unknown[0].replace('_', ' ')!r}, "
                                    f"so I did not change my world model.")
        if sym.cls == "connected":
            a, b = args
            if a == b:
                return _Decl("refused", f"A capsule cannot be connected to itself, so I did not change "
                                        f"anything about {display_name(world, a)}.")
            for x in (a, b):
                if not world[x].is_capsule:
                    return _Decl("refused", f"{object_phrase(world, x)[:1].upper()}"
                                            f"{object_phrase(world, x)[1:]} is a {world[x].type}, not a "
                                            f"capsule; only capsules are connected.")
            a, b = self._oriented(world, a, b)
            words = f"{display_name(world, a)} is connected to {display_name(world, b)}"
            if world.is_connected(a, b):
                return _Decl("known", f"I already knew that {words}.")
            try:
                new = world.with_connection(a, b)
            except WorldError as e:   # pragma: no cover - checked above
                return _Decl("refused", f"I cannot accept that: {e}.")
            self._ruled_out.discard(Symbol.make("connected", a, b))
            return _Decl("ok", f"Understood: {words}.", changed=True, world=new)
        if sym.cls == "located":
            o, p = args
            if o == world.robot:
                if world.robot_capsule is not None or not world[p].is_capsule:
                    return _Decl("refused", "I know which capsule I am in from my own sensors, so I did "
                                            "not change my position.")
                return _Decl("ok", f"Understood: I am in {display_name(world, p)}.", changed=True,
                             world=world.with_location(o, p))
            if world[o].is_capsule:
                return _Decl("refused", f"{display_name(world, o)} is a capsule; capsules are not inside "
                                        f"anything.")
            if o == p:
                return _Decl("refused", f"{object_phrase(world, o).capitalize()} cannot be inside itself.")
            if not (world[p].is_capsule or is_container(world, p)):
                return _Decl("refused", f"{object_phrase(world, p).capitalize()} is neither a capsule "
                                        f"nor a container, so nothing can be in it.")
            words = f"{object_phrase(world, o)} is in {object_phrase(world, p)}"
            current = world[o].inside
            if current == p:
                return _Decl("known", f"I already knew that {words}.")
            try:
                new = world.with_location(o, p)
            except WorldError as e:
                return _Decl("refused", f"I cannot accept that {words}: {e}.")
            if current is not None:
                thought = (f"I thought I was holding {object_phrase(world, o)}" if current == world.robot
                           else f"I thought {object_phrase(world, o)} was in {object_phrase(world, current)}")
                q = Question(CONFIRM_MOVE, f"{thought}. Has it moved to {object_phrase(world, p)}?",
                             Symbol.make("located", o, p))
                return _Decl("ask", q.text, question=q)
            self._ruled_out.discard(Symbol.make("located", o, p))
            return _Decl("ok", f"Understood: {words}.", changed=True, world=new)
        return _Decl("refused", f"I don't know how to use the fact {sym}.")

    def _oriented(self, world: World, a: str, b: str) -> tuple[str, str]:
        """Name the side the robot can reach first ("Harmony is connected to Columbus")."""
        return oriented(world, a, b)

    # --- commands ------------------------------------------------------------------------
    def _command(self, sym: Symbol, prefix: str, changed: bool, timings: dict[str, float],
                 dropped_confirm: Question | None = None) -> Reply:
        try:
            goal = Goal.from_symbol(sym, self._world)
        except CommandError as e:
            return self._keep_question(Reply(REFUSED, _join(prefix, str(e)), world_changed=changed))
        # A new command cancels whatever was pending, and says so.
        notes = [self._confirm_dropped_text(dropped_confirm)] if dropped_confirm is not None else []
        pending = self._session.goal if self._session is not None else None
        if pending is not None and pending != goal:
            notes.append(f"I have dropped the command to {pending.describe(self._world)} and my question "
                         f"about it.")
        elif pending is None and self._question is not None and self._question.kind not in CONFIRMATIONS:
            notes.append("I have dropped my question.")
        self._drop_pending()
        return self._plan(goal, _join(prefix, *notes), changed, timings)

    # --- multi-step tasks (pipeline.control.task_plans) -------------------------------------
    def _task(self, root: tuple[Symbol, ...], reason: str, timings: dict[str, float]) -> Reply:
        try:
            task = task_of(root, self._world)
        except TaskError as e:
            return self._keep_question(Reply(REFUSED, str(e)))
        if task is None:
            return self._not_understood(root, reason)
        if task.only_avoids:
            # "stay out of columbus" says what not to do and nothing to do: the same as "don't go to
            # columbus" (dcg.kinds), so the same answer; nothing is flown
            moves = list_phrase([Goal(NAVIGATE, c).describe(self._world) for c in task.avoid], "or")
            return self._keep_question(Reply(ACKNOWLEDGED, f"OK, I will not {moves}.", task=task))
        # a new task replaces whatever was pending, as a new command does
        self._drop_pending()
        return self._plan_task(task, "", False, timings)

    def _plan_task(self, task: Task, prefix: str, changed: bool, timings: dict[str, float]) -> Reply:
        world = self._world
        self._pending_task = self._relaxed_task = None
        if self._question is not None and self._question.kind == task_plans.DROP_CONSTRAINT:
            self._question = None
        if not world.capsule_ids:
            return Reply(REFUSED, _join(prefix, f"{task_plans.promise(world, task, can=False)}: my world model "
                                                f"{world.name!r} has no modules, so I have nowhere to fly."),
                         world_changed=changed, realizable=False, task=task)
        try:
            spec, result, write_s, synth_s = task_plans.write_and_solve(
                world, task, self._encoding_for(world), self._synthesize)
        except (TaskError, CommandError) as e:
            return Reply(REFUSED, _join(prefix, str(e)), world_changed=changed, realizable=False, task=task)
        timings["spec_ms"] = _ms(write_s)
        st = result.timings
        timings["realizability_ms"] = _ms(sum(st.get(k, 0.0) for k in ("parse", "build", "realizability")))
        timings["strategy_ms"] = _ms(st.get("strategy", 0.0))
        timings["synthesis_ms"] = _ms(synth_s)
        paths: dict[str, Path] = {}
        if self.run_dir is not None:
            self._n_specs += 1
            paths = spec.write(self.run_dir / "specs", f"{self._n_specs:03d}_task_{spec.encoding_name}")
        if result.realizable:
            route = predicted_route(result.controller, spec, world) if self.predict_route else ()
            rounds = f" ({self.patrol_rounds} rounds)" if task.patrol else ""
            text = _join(prefix, f"{task_plans.promise(world, task)}{rounds}."
                                 f"{task_plans.route_words(world, route)}")
            return Reply(PLAN, text, world_changed=changed, spec_paths=paths, realizable=True, spec=spec,
                         controller=result.controller, synthesis=result, route=route, task=task,
                         patrol_rounds=self.patrol_rounds)

        def realizable(t: Task) -> bool:
            try:
                return bool(task_plans.write_and_solve(world, t, self._encoding_for(world), self._synthesize)[1]
                            .realizable)
            except (TaskError, CommandError):
                return False

        t1 = time.perf_counter()
        why, ask, relaxed = task_plans.explain(world, task, realizable)
        timings["repair_ms"] = _ms(time.perf_counter() - t1)
        self._pending_task, self._relaxed_task = task, relaxed
        self._question = Question(task_plans.DROP_CONSTRAINT if relaxed is not None else OPEN, ask)
        return Reply(QUESTION, _join(prefix, why, ask), world_changed=changed, spec_paths=paths, realizable=False,
                     question=self._question, spec=spec, synthesis=result, task=task)

    def _answer_drop(self, yes: bool, timings: dict[str, float]) -> Reply:
        relaxed, task = self._relaxed_task, self._pending_task
        self._question = None
        if yes and relaxed is not None:
            return self._plan_task(relaxed, "All right.", False, timings)
        return Reply(ACKNOWLEDGED, "All right, I keep the task as you said it; tell me of another hatch and I "
                                   "will try again." if task is not None else "All right.", task=task)

    def _confirm_dropped_text(self, q: Question) -> str:
        """Said when new input supersedes an unanswered "has it moved?" question."""
        o = q.fact.args[0] if q.fact is not None and q.fact.args else None
        if q.kind == CONFIRM_REMOVE and q.fact is not None and q.fact.cls == "connected":
            return "I have dropped my question and keep that connection on my map."
        if not isinstance(o, str) or o not in self._world:
            return "I have dropped my question."
        return (f"I have dropped my question and keep {object_phrase(self._world, o)} where I thought it "
                f"was.")

    def _replan(self, prefix: str, changed: bool, timings: dict[str, float]) -> Reply:
        assert self._session is not None   # replanning is for the command a repair session holds
        goal = self._session.goal
        try:
            goal.check(self._world)
        except CommandError as e:
            self._close_session()
            return Reply(REFUSED, _join(prefix, str(e)), world_changed=changed)
        return self._plan(goal, prefix, changed, timings)

    def _plan(self, goal: Goal, prefix: str, changed: bool, timings: dict[str, float]) -> Reply:
        world = self._world
        done = _already_done(world, goal)
        if done is not None:     # nothing to fly: say so, plan nothing
            self._close_session()
            return Reply(PLAN, _join(prefix, done), world_changed=changed, realizable=True, goal=goal,
                         route=(world.robot_capsule,) if world.robot_capsule else ())
        if not world.capsule_ids:   # a table-top world: there is nowhere to fly to
            self._close_session()
            return Reply(REFUSED, _join(prefix, f"I cannot {goal.describe(world)}: my world model "
                                                f"{world.name!r} has no modules, so I have nowhere to fly."),
                         world_changed=changed, realizable=False, goal=goal)
        t0 = time.perf_counter()
        try:
            spec = write_spec(world, goal, encoding=self._encoding_for(world))
        except CommandError as e:   # a command this world model cannot support: said, not raised
            self._close_session()
            return Reply(REFUSED, _join(prefix, f"I cannot {goal.describe(world)}: {e}"),
                         world_changed=changed, realizable=False, goal=goal)
        timings["spec_ms"] = _ms(time.perf_counter() - t0)
        paths: dict[str, Path] = {}
        if self.run_dir is not None:
            self._n_specs += 1
            stem = f"{self._n_specs:03d}_{goal.slug}_{spec.encoding_name}"
            paths = spec.write(self.run_dir / "specs", stem)
        result = self._synthesize(spec.gr1, robotics_init=True, cooperative=True)
        st = result.timings
        real = sum(st.get(k, 0.0) for k in ("parse", "build", "realizability"))
        timings["realizability_ms"] = _ms(real)
        timings["strategy_ms"] = _ms(st.get("strategy", 0.0))
        timings["synthesis_ms"] = _ms(st.get("total", real + st.get("strategy", 0.0)))
        if result.realizable:
            self._close_session()
            route = predicted_route(result.controller, spec, world) if self.predict_route else ()
            text = _join(prefix, _plan_words(world, goal, route))
            return Reply(PLAN, text, world_changed=changed, spec_paths=paths, realizable=True,
                         goal=goal, spec=spec, controller=result.controller, synthesis=result,
                         route=route)
        t1 = time.perf_counter()
        diagnosis = diagnose(world, goal, spec=spec, result=result)
        if not self.repair_enabled:
            timings["repair_ms"] = _ms(time.perf_counter() - t1)
            return Reply(UNREALIZABLE, _join(prefix, diagnosis.text), world_changed=changed,
                         spec_paths=paths, realizable=False, goal=goal, spec=spec, synthesis=result,
                         diagnosis=diagnosis)
        if self._session is None or self._session.goal != goal:
            self._session = RepairSession(goal, self._verify, excluded=set(self._ruled_out),
                                          max_repairs=self.max_repairs)
        q = self._session.next_question(world)
        timings["repair_ms"] = _ms(time.perf_counter() - t1)
        self._question = q
        extra = plan_text(world, goal, q.repair) if q.repair is not None else ""
        text = _join(prefix, diagnosis.text, extra, q.text)
        return Reply(QUESTION, text, world_changed=changed, spec_paths=paths, realizable=False,
                     question=q, goal=goal, spec=spec, synthesis=result, diagnosis=diagnosis,
                     repair=q.repair)

    def _encoding_for(self, world: World) -> str:
        if self.encoding == "auto":
            return BINARY if len(world.capsule_ids) > AUTO_BINARY_ABOVE else ONE_HOT
        return self.encoding

    def _verify(self, world: World, goal: Goal) -> bool:
        enc = self.verify_encoding
        if enc == "auto":
            enc = BINARY if len(world.capsule_ids) > VERIFY_BINARY_ABOVE else self._encoding_for(world)
        spec = write_spec(world, goal, encoding=enc or self._encoding_for(world))
        return bool(self._synthesize(spec.gr1, robotics_init=True, cooperative=True).realizable)

    # --- answers ---------------------------------------------------------------------------
    def _answer(self, yes: bool) -> Reply:
        q = self._question
        timings: dict[str, float] = {}
        if q is None:
            return Reply(INFO, "I have not asked anything.")
        if q.kind == task_plans.DROP_CONSTRAINT:
            return self._answer_drop(yes, timings)
        fact = q.fact
        if q.kind == CONFIRM_REMOVE:
            assert fact is not None   # a confirmation is about a fact
            self._resume_suspended()
            if not yes:
                kept = _fact_words(self._world, fact)
                return self._keep_question(Reply(ACKNOWLEDGED, f"All right, I keep {kept}."))
            text = self._remove_fact(fact)
            if self._session is not None:
                return self._replan(text, True, timings)
            return self._keep_question(Reply(ACKNOWLEDGED, text, world_changed=True))
        if q.kind == CONFIRM_MOVE:
            self._resume_suspended()
            deferred, self._deferred = self._deferred, None
            assert fact is not None   # a confirmation is about a fact
            o, p = fact_args(fact)
            if yes:
                self._world = self._world.with_location(o, p)
                text = f"Understood: {object_phrase(self._world, o)} is now in {object_phrase(self._world, p)}."
                if deferred is not None:
                    return self._command(deferred, text, True, timings)
                if self._session is not None:
                    return self._replan(text, True, timings)
                return Reply(ACKNOWLEDGED, text, world_changed=True)
            cur = self._world[o].inside
            assert cur is not None   # asked only because the world placed it elsewhere
            text = (f"All right, I keep {object_phrase(self._world, o)} in "
                    f"{object_phrase(self._world, cur)}.")
            if deferred is not None:
                return self._command(deferred, text, False, timings)
            return self._keep_question(Reply(ACKNOWLEDGED, text))
        if q.kind == OPEN:
            if yes:
                return Reply(QUESTION, "Please tell me: " + q.text.split(". ", 1)[-1], question=q)
            goal = q.goal
            self._close_session()
            return Reply(CANCELLED, f"All right, I will not {goal.describe(self._world)}." if goal
                         else "All right.")
        # a targeted repair question
        assert fact is not None   # a repair question asks about one fact
        session = self._session
        if yes:
            order = q.repair.steps[0] if q.repair is not None and q.repair.steps else None
            text = f"Thank you: {fact_text(self._world, fact, order=order)}."
            try:
                self._world = apply_fact(self._world, fact)
            except WorldError as e:   # pragma: no cover - candidates are valid by construction
                return Reply(REFUSED, f"I cannot add that: {e}.")
            self._ruled_out.discard(fact)
            return self._replan(text, True, timings)
        self._ruled_out.add(fact)
        if session is None:       # pragma: no cover - a targeted question always has a session
            self._question = None
            return Reply(INFO, "All right.")
        session.rule_out(fact)
        t1 = time.perf_counter()
        nq = session.next_question(self._world)
        timings["repair_ms"] = _ms(time.perf_counter() - t1)
        self._question = nq
        negated = _negated(self._world, fact, q.repair.steps[0] if q.repair and q.repair.steps else None)
        extra = plan_text(self._world, session.goal, nq.repair) if nq.repair is not None else ""
        return Reply(QUESTION, _join(f"All right: {negated}.", extra, nq.text), question=nq,
                     realizable=False, goal=session.goal, repair=nq.repair, timings=timings)


def _negated(world: World, fact: Symbol, order: tuple[str, str] | None = None) -> str:
    if fact.cls == "connected":
        a, b = order if order is not None and set(order) == set(fact.args) else oriented(world, *fact_args(fact))
        return f"{display_name(world, a)} is not connected to {display_name(world, b)}"
    o, p = fact_args(fact)
    return f"{object_phrase(world, o)} is not in {object_phrase(world, p)}"


#: the grounder's reason for an empty reading when none of the words is known (train.grounder)
_UNKNOWN_WORDS = re.compile(r"none of the words \((?P<words>.*)\) was seen in training\Z")
#: the reason of an empty root (dcg.kinds): "not understood" again, in the grounder's terms
_NOTHING_UNDERSTOOD = classify_root(())[1]


def _plain_reason(reason: str) -> str:
    """The grounder's reason for understanding nothing, as the robot says it after "Sorry, I did not
    understand that": the words it does not know by name, nothing for a reason that only restates
    "not understood" (an empty reading, an empty utterance), any other reason in brackets."""
    unknown = _UNKNOWN_WORDS.match(reason)
    if unknown is not None:
        words = unknown["words"].split()
        if len(words) == 1:
            return f": I don't know the word '{words[0]}'"
        return f": I don't know any of the words '{' '.join(words)}'"
    if not reason or reason in (_NOTHING_UNDERSTOOD, "empty utterance"):
        return ""
    return f" ({reason})"


def _suggestion(world: World, ids: Sequence[str]) -> str:
    """"Try: go to Columbus, or pick up the drill." -- with the capsule and object understood, if any."""
    caps = [i for i in ids if world[i].is_capsule]
    objs = [i for i in ids if not world[i].is_capsule and world[i].can_be_picked]
    here = world.robot_capsule
    if caps and not objs:
        c = display_name(world, caps[0])
        return f"Try: go to {c}, or ask: how do I get to {c}?"
    if objs and not caps:
        o = object_phrase(world, objs[0])
        return f"Try: pick up {o}, or ask: where is {o}?"
    if not caps:
        caps = [c for c in world.capsule_ids if c != here] or list(world.capsule_ids)
    if not objs:
        objs = [o.id for o in world.objects if o.can_be_picked and o.id != world.robot]
    forms = ([f"go to {display_name(world, caps[0])}"] if caps else []) + \
            ([f"pick up {object_phrase(world, objs[0])}"] if objs else [])
    if not forms:
        return "Say 'help' to hear what I can do."
    return "Try: " + ", or ".join(forms) + "."


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def _join(*parts: str) -> str:
    return " ".join(p.strip() for p in parts if p and p.strip())


def _already_done(world: World, goal: Goal) -> str | None:
    """"I am already in Columbus." / "I am already holding the drill." when the goal holds now."""
    robot = world.robot
    if robot is None:
        return None
    if goal.action == NAVIGATE and world.robot_capsule == goal.target:
        return f"I am already in {display_name(world, goal.target)}."
    if goal.action == PICKUP and goal.target in world:
        holder = _held_by_robot(world, goal.target)
        if holder == goal.target:
            return f"I am already holding {object_phrase(world, goal.target)}."
        if holder is not None:
            return (f"I am already holding {object_phrase(world, goal.target)}: it is in "
                    f"{object_phrase(world, holder)}, which I hold.")
    return None


def _held_by_robot(world: World, obj: str) -> str | None:
    """What the robot holds that has ``obj`` in it (``obj`` itself, or a container), else None."""
    seen: set[str] = set()
    cur: str | None = obj
    while cur is not None and cur not in seen and cur in world:
        seen.add(cur)
        parent = world[cur].inside
        if parent is not None and parent == world.robot:
            return cur
        cur = parent
    return None


def without_location(world: World, obj: str) -> World:
    """The world with ``obj``'s place and position unknown (what it held stays in it)."""
    objs = tuple(replace(o, inside=None, position=None) if o.id == obj else o for o in world.objects)
    return replace(world, objects=objs)


def _fact_words(world: World, fact: Symbol) -> str:
    """"the connection between Harmony and Columbus" / "the drill in the JEM"."""
    a, b = fact_args(fact)
    if fact.cls == "connected":
        a, b = oriented(world, a, b)
        return f"the connection between {display_name(world, a)} and {display_name(world, b)} on my map"
    return f"{object_phrase(world, a)} in {place_phrase(world, b)}"


def _plan_words(world: World, goal: Goal, route: Sequence[str]) -> str:
    names = [display_name(world, c) for c in route]
    if goal.action == NAVIGATE:
        if route and len(route) == 1 and route[0] == goal.target:
            return f"I am already in {display_name(world, goal.target)}."
        via = f" Route: {' → '.join(names)}." if len(names) > 1 else ""
        return f"I can go to {display_name(world, goal.target)}.{via}"
    if len(names) == 1:
        return f"I can {goal.describe(world)} here in {names[0]}."
    via = f" Route: {' → '.join(names)}." if len(names) > 1 else ""
    return f"I can {goal.describe(world)}.{via}"


def predicted_route(controller: Controller | None, spec: RobotSpec, world: World, max_steps: int | None = None
                    ) -> tuple[str, ...]:
    """The capsules the controller visits against the simple environment model.

    The model: the sensed capsule becomes the commanded one at the next step,
    and a pickup commanded in the object's capsule succeeds; no event happens
    (no crew call, no closed hatch). A task's route ends when its monitor says
    it is done (a patrol: after one round). The controller is reset afterwards
    by whoever runs it (the executive calls ``reset``).
    """
    enc = spec.encoding
    monitor = TaskMonitor(spec.task, rounds=1) if spec.task is not None else None
    inputs_for = spec.initial_inputs
    here = world.robot_capsule
    if here is None or controller is None:
        return ()
    start = here
    holding = {o for o in spec.pickup if world[o].inside == world.robot}
    steps = max_steps or (4 if monitor is not None else 2) * len(spec.capsules) + 4
    route = [here]
    if monitor is not None:
        monitor.enter(here)
    try:
        out = controller.reset(inputs_for(here, holding))
        for _ in range(steps):
            cmd = enc.command_from_outputs(out)
            if cmd.pickup is not None and world.capsule_of(cmd.pickup) == here:
                holding.add(cmd.pickup)
            if cmd.move_to is not None and cmd.move_to != here:
                here = cmd.move_to
                route.append(here)
            out = controller.step(inputs_for(here, holding))
            if monitor is not None:
                if route[-1] == here and (not monitor.path or monitor.path[-1] != here):
                    monitor.enter(here)
                if monitor.done:
                    break
            elif goal_reached(spec, world, here, holding):
                nxt = enc.command_from_outputs(out)
                if nxt.move_to in (None, here) and nxt.pickup is None:
                    break
        controller.reset(inputs_for(start,
                                    {o for o in spec.pickup if world[o].inside == world.robot}))
    except (SynthesisError, EncodingError):   # inputs the strategy has no move for: the route so far
        return tuple(route)
    return tuple(route)


def goal_reached(spec: RobotSpec, world: World, capsule: str, holding: Iterable[str]) -> bool:
    goal = spec.goal
    if goal.action == NAVIGATE:
        return capsule == goal.target
    return capsule == goal.capsule(world) and goal.target in set(holding)
