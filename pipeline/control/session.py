"""One operator session: typed words -> grounding -> state controller -> flown mission.

This is the paper's Fig. 2 end to end, shared by ``dcg chat`` and ``dcg
scenario``::

    utterance --Grounder--> Grounding --StateController--> Reply
        (plan) --executive + simulator--> MissionResult --> world update

A :class:`Session` keeps the world model, the pending repair question and
the simulated robot between turns; each :meth:`Session.handle` returns a
:class:`Turn` with the reply in words, what was grounded, whether the spec was
realizable, whether the task succeeded (judged on the simulator's true state),
the path flown and the time of every stage.

The robot plans on its world model (what it believes); the simulator flies
``true_world`` when one is given (hatches it lacks are closed). When the
executive finds a hatch closed, the connection leaves the world model (and is
remembered as closed), the robot says so, resynthesises the same goal from where
it is and flies on; an unrealizable replan is explained and asked about as for
any command. Each step is in :attr:`Turn.replans`.

Only commands and facts (and a yes to a repair question) can fly a mission:
questions, negated commands, small talk, stop and unsupported requests are
answered in words (:mod:`pipeline.control.answers`). Typing ``help`` gives the
capabilities answer without the grounder.
"""

from __future__ import annotations

import logging
import re
import time
import traceback
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from dcg.kinds import Kind
from dcg.symbols import Symbol
from dcg.world import World
from pipeline.sim.derive_station import station_from_world
from pipeline.sim.geometry import Station, StationError, load_station
from pipeline.sim.simulator import Simulator
from train.grounder import Grounder, Grounding

from .executive import ExecutiveConfig, MissionResult, run_mission
from .literal import negates_fact, refusal
from .spec import display_name, object_phrase
from .state_controller import NOT_UNDERSTOOD, PLAN, QUESTION, Reply, StateController, kind_of

_YES = {"yes", "y", "yeah", "yep", "yes it is", "correct", "affirmative", "it is", "right", "true",
        "yes they are", "they are", "sure"}
_NO = {"no", "n", "nope", "no it is not", "no it isn't", "negative", "it is not", "false", "wrong",
       "no they are not", "not"}
#: The world and the station share coordinates when they agree on a capsule's centre to this (m).
_SAME_FRAME_M = 0.05
#: Turns a session keeps in :attr:`Session.turns` (each holds its flights' trajectories, which are
#: also on disk with a run directory): a long session's memory must not grow with its length.
KEEP_TURNS = 20
#: Worlds whose symbol spaces the grounder keeps during a session (the current one and a few before).
GROUNDER_SPACES = 4


#: Full details of failures (internal errors, mission failure reasons) go here, never to the operator:
#: to ``run_dir/session.log`` when the session has a run directory, and to stderr with ``dcg chat --verbose``.
log = logging.getLogger("pipeline.control.session")
log.addHandler(logging.NullHandler())

#: Typed without the grounder: the capabilities answer (``ask_capabilities()``).
_HELP = {"help", "help me", "help please", "please help"}
CAPABILITIES = Symbol.make("ask_capabilities")


def _words(text: str) -> str:
    return " ".join(re.sub(r"[^a-z' ]", " ", text.lower()).split())


def is_help(text: str) -> bool:
    """True for the literal word ``help`` ("help", "Help!", "help me")."""
    return _words(text) in _HELP


def yes_or_no(text: str) -> bool | None:
    """True for yes, False for no, None when the words are not an answer."""
    words = _words(text)
    if words in _YES:
        return True
    if words in _NO:
        return False
    return None


@dataclass
class Turn:
    """One input and everything that came of it."""

    utterance: str
    kind: str                      # the utterance's dcg.kinds.Kind value, or "answer" for a yes/no
    symbols: tuple[str, ...]
    reply: str
    reply_kind: str
    realizable: bool | None = None
    success: bool | None = None
    path: list[str] = field(default_factory=list)
    question: str | None = None
    timings: dict[str, float] = field(default_factory=dict)
    failure_reason: str | None = None
    spec_paths: dict[str, str] = field(default_factory=dict)
    #: every replanning step of the mission, each with the fact learnt ({"closed": [a, b], "at": capsule})
    replans: list[dict[str, Any]] = field(default_factory=list)
    #: the command this turn worked on, (action, target), when it planned or flew one
    goal: tuple[str, str] | None = None
    mission: MissionResult | None = field(default=None, repr=False)       # the last flight's
    missions: list[MissionResult] = field(default_factory=list, repr=False)   # every flight, in order

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"utterance": self.utterance, "kind": self.kind, "symbols": list(self.symbols),
             "reply": self.reply, "reply_kind": self.reply_kind, "realizable": self.realizable,
             "success": self.success, "path": self.path, "question": self.question,
             "timings": self.timings, "replans": self.replans}
        if self.failure_reason:   # its category only; the details are in the run log
            d["failure_reason"] = self.failure_reason.split(":", 1)[0]
        if self.spec_paths:
            d["spec_paths"] = self.spec_paths
        return d


class Grounds(Protocol):
    """What a session grounds with: a :class:`train.grounder.Grounder`, or a stand-in in tests."""

    def ground(self, utterance: str, world: World) -> Grounding: ...


@dataclass
class SimulationOptions:
    """How missions are flown: flight mode, faults, station geometry."""

    enabled: bool = True
    #: rounds a patrol flies before it counts as done (``dcg chat --patrol-rounds``)
    patrol_rounds: int = 2
    flight_mode: str = "nominal"
    faults: Mapping[str, Any] | None = None
    station: Station | None = None
    max_steps: int | None = None
    executive: ExecutiveConfig = field(default_factory=ExecutiveConfig)


class Session:
    """A stateful conversation with the robot (see the module docstring)."""

    def __init__(self, grounder: Grounds, world: World, *, run_dir: str | Path | None = None,
                 simulation: SimulationOptions | None = None, encoding: str = "onehot",
                 save_missions: bool = True, warm_up: bool = True, true_world: World | None = None,
                 keep_turns: int = KEEP_TURNS):
        self.grounder = grounder
        # The grounder caches each world's symbol space with its feature tables (about 10 MB with
        # the corpus model); a session only ever grounds in its current world, which changes with
        # nearly every flight, so keeping the grounder's default 32 would grow a long session by
        # hundreds of MB.
        if isinstance(grounder, Grounder):
            grounder.space_cache_size = min(grounder.space_cache_size, GROUNDER_SPACES)
        #: the station as it truly is, which the simulator flies (None: the belief is the truth).
        #: Hatches it lacks between capsules the robot believes connected are closed in the simulator.
        self.true_world = true_world
        #: connections the executive found closed: out of the world model, but their hatches are
        #: still part of the station's geometry
        self._closed: set[frozenset[str]] = set()
        #: declared connections a flight disproved (no hatch at all): out of the world model for good
        self._absent: set[frozenset[str]] = set()
        #: where the objects truly are and what the robot truly holds, kept from the true world and
        #: the flights (None: the belief is the truth)
        self._truth: World | None = true_world
        self.run_dir = Path(run_dir) if run_dir is not None else None
        self.simulation = simulation or SimulationOptions()
        self.controller = StateController(world, run_dir=self.run_dir, encoding=encoding,
                                          patrol_rounds=self.simulation.patrol_rounds)
        # Load the BDD library once at start-up, as a robot would at boot, so the first command's
        # timings are the synthesis itself; the cost is kept in startup_ms, not hidden.
        self.startup_ms = round(self.controller.warm_up() * 1000.0, 3) if warm_up else 0.0
        self.save_missions = save_missions and self.run_dir is not None
        #: the latest turns (older ones are dropped: their flights are on disk with a run directory)
        self.turns: deque[Turn] = deque(maxlen=max(1, keep_turns))
        #: (position, attitude, docked) after the last mission: the next starts from it
        self._pose: tuple[tuple[float, ...], tuple[float, ...], bool] | None = None
        self._missions = 0
        self._derived: tuple[Any, Station] | None = None     # (world geometry key, derived station)

    @property
    def world(self) -> World:
        return self.controller.world

    # --- the log -----------------------------------------------------------------------
    def log(self, message: str, *, level: int = logging.INFO) -> None:
        """Record ``message`` in the run log (``run_dir/session.log``) and the ``pipeline.control.session`` logger."""
        log.log(level, message)
        if self.run_dir is not None:
            try:
                self.run_dir.mkdir(parents=True, exist_ok=True)
                with open(self.run_dir / "session.log", "a", encoding="utf-8") as f:
                    f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {logging.getLevelName(level)} {message}\n")
            except OSError:   # the log must never break the conversation
                pass

    # --- the loop ----------------------------------------------------------------------
    def handle(self, utterance: str) -> Turn:
        """One operator input -> its :class:`Turn`; never raises on what the operator types."""
        t0 = time.perf_counter()
        try:
            turn = self._handle(utterance, t0)
        except Exception as e:   # an internal error: said in words, logged in full
            self.log(f"internal error on {utterance!r}: {type(e).__name__}: {e}\n{traceback.format_exc()}",
                     level=logging.ERROR)
            turn = Turn(utterance=utterance, kind=Kind.UNKNOWN.value, symbols=(),
                        reply="Sorry, something went wrong inside me while I was working on that, so I did "
                              "nothing more. The details are in my log.", reply_kind="error")
            turn.timings["wall_ms"] = round((time.perf_counter() - t0) * 1000.0, 3)
            self.turns.append(turn)
        return turn

    def _handle(self, utterance: str, t0: float) -> Turn:
        symbols: tuple[str, ...]
        answer = yes_or_no(utterance) if self.controller.pending_question is not None else None
        if answer is not None:
            reply = self.controller.answer(answer)
            kind, symbols = "answer", ("yes",) if answer else ("no",)
            acts = True                     # a yes may replan the pending command
        elif is_help(utterance):
            reply = self.controller.handle((CAPABILITIES,))
            kind, symbols, acts = Kind.QUESTION.value, (CAPABILITIES.text,), False
        else:
            grounding = self.grounder.ground(utterance, self.world)
            root = tuple(grounding.root)
            k = kind_of(root, grounding.kind)
            kind, symbols, acts = k.value, tuple(s.text for s in root), k.acts
            # a fact the grounder withheld because the words deny it (dcg.coverage) is its suggestion
            read = root or tuple(grounding.suggestion)
            facts = [s for s in read if s.is_declarative]
            negated_fact = facts and all(s.is_declarative or s.cls == "negated" for s in read) \
                and k in (Kind.DECLARATIVE, Kind.UNKNOWN) and negates_fact(utterance)
            if negated_fact:
                # "X is not connected to Y" grounds to the positive fact (perhaps with a negation
                # beside it): asked about, never added
                reply = self.controller.declared_false(facts)
                kind = Kind.NEGATED.value
            elif not k.acts and k not in (Kind.QUESTION, Kind.NEGATED, Kind.SOCIAL, Kind.STOP) \
                    and (said := refusal(utterance, self.world)) is not None:
                # an unknown name ("go to the airlock" is not an unsupported request: the airlock is
                # unknown), a capsule connected to itself
                reply = self.controller.refuse(said)
            else:
                reply = self.controller.handle(grounding)
                if reply.kind == NOT_UNDERSTOOD and (said := refusal(utterance, self.world)) is not None:
                    reply = self.controller.refuse(said)
        turn = Turn(utterance=utterance, kind=kind, symbols=symbols, reply=reply.text,
                    reply_kind=reply.kind, realizable=reply.realizable,
                    question=reply.question.text if reply.kind == QUESTION and reply.question else None,
                    timings=dict(reply.timings),
                    spec_paths={k: str(v) for k, v in reply.spec_paths.items()})
        goal = reply.goal
        if goal is not None and reply.kind == PLAN:
            turn.goal = (goal.action, goal.target)
        # Only commands, facts and yes/no answers fly: a question, a negation or talk never does.
        if acts and reply.kind == PLAN and reply.controller is not None:
            self._fly(reply, turn)
        elif acts and reply.kind == PLAN and reply.goal is not None and reply.realizable:
            # the goal already holds ("I am already in Columbus."): nothing is flown
            turn.success = True
            turn.path = list(reply.route)
        turn.timings["wall_ms"] = round((time.perf_counter() - t0) * 1000.0, 3)
        self.turns.append(turn)
        return turn

    # --- missions ----------------------------------------------------------------------
    def _station(self) -> Station:
        """The station the next mission flies in.

        The simulation's own station if one was given; else the station file the world names;
        else the ISS (``configs/station/iss.yaml``) when every capsule of the world is one of its
        modules; else a station derived from the world (:func:`pipeline.sim.derive_station.station_from_world`),
        with a hatch for every connection the robot knows.
        Raises :class:`~pipeline.sim.geometry.StationError` when none can be had.
        """
        if self.simulation.station is not None:
            return self.simulation.station
        world = self.world
        for pair in sorted(sorted(p) for p in self._closed):   # the hatch is there, only closed
            if all(c in world for c in pair) and not world.is_connected(*pair):
                world = world.with_connection(*pair)
        key = (tuple((c, world[c].position, world[c].size) for c in world.capsule_ids),
               tuple(sorted(world.connections)), world.station)
        if self._derived is None or self._derived[0] != key:
            self._derived = (key, station_for(world))
        return self._derived[1]

    def _faults(self) -> Mapping[str, Any] | None:
        """The simulation's faults, with the hatches the true world lacks closed."""
        faults = self.simulation.faults
        if self.true_world is None:
            return faults
        truth = self.true_world
        believed = {frozenset(p) for p in self.world.connections} | self._closed
        closed = {p for p in believed if len(p) == 2 and not truth.is_connected(*sorted(p))}
        if not closed:
            return faults
        out = dict(faults or {})
        given = {frozenset(p) for p in out.get("closed_hatches", []) or []}
        out["closed_hatches"] = sorted(sorted(p) for p in given | closed)
        return out

    def _simulator(self) -> Simulator:
        """A simulator for the next mission, starting where the last one ended.

        Each mission gets its own simulator (so its trajectory and path are its
        own); the robot's pose (docked or not) carries over from the previous
        mission. Objects are where they truly are (the true world, as the flights
        changed it), else where the robot believes.
        """
        station = self._station()
        world = self.world
        missing = [c for c in world.capsule_ids if c not in station.capsules]
        if missing:
            raise StationError(f"the station {station.name} has no geometry for {', '.join(missing)}")
        truth = self._truth if self._truth is not None else world
        objects = {o.id: c for o in truth.objects
                   if not o.is_capsule and o.id != truth.robot
                   and (c := truth.capsule_of(o.id)) is not None and c in station.capsules}
        holding = [o.id for o in truth.objects if truth.robot is not None and o.inside == truth.robot]
        if self._pose is not None:
            position, attitude, docked = self._pose
            return Simulator(station, mode=self.simulation.flight_mode, faults=self._faults(),
                             start_position=position, start_attitude=attitude, docked=docked, objects=objects,
                             holding=holding)
        here = world.robot_capsule
        start = None   # the docked start, when the robot begins in the dock's capsule
        if here is not None and station.capsule_of(station.dock.start) != here:
            start = station.centre(here)
        return Simulator(station, mode=self.simulation.flight_mode, faults=self._faults(),
                         start_position=start, docked=None if start is None else False, objects=objects,
                         holding=holding)

    def _world_position(self, station: Station, capsule: str,
                        position: Sequence[float]) -> tuple[float, ...] | None:
        """The simulated ``position`` in the world's coordinates, when the world and the station
        agree on where ``capsule`` is (the shipped worlds do); else None (the capsule's position)."""
        here = self.world[capsule].position
        if here is None or capsule not in station.capsules:
            return None
        if float(np.linalg.norm(np.asarray(here) - station.centre(capsule))) > _SAME_FRAME_M:
            return None
        return tuple(round(float(v), 4) for v in position)

    def _fly(self, reply: Reply, turn: Turn) -> None:
        """Fly ``reply``'s plan. When the flight shows the world model wrong (a hatch closed, a
        declared hatch that is not there, an object not where it was believed), learn it, say so,
        replan from where the robot is and fly on (each step in ``turn.replans``), or explain and
        ask when no plan is left. Any other failure (a sensor dropout that outlasts the executive's
        patience, failed thrusters, a timeout) stops the robot where it is and is said in words."""
        if not self.simulation.enabled:
            return
        goal = reply.goal
        sim_time = 0.0
        wall = 0.0
        max_replans = len(self.world.connections) + len(self.world.objects) + 1
        while True:
            try:
                sim = self._simulator()
            except StationError as e:
                self.log(f"no station to fly {turn.utterance!r} in: {e}", level=logging.WARNING)
                turn.reply += f" But I cannot fly this in the simulator: {e}."
                turn.success = False
                turn.failure_reason = "no_station: " + str(e)
                return
            steps = self.simulation.max_steps or 4 * len(self.world.capsule_ids) + 10
            task = reply.spec.task if reply.spec is not None else None
            if task is not None:   # a patrol flies every round; a task visits several capsules
                steps = max(steps, (reply.patrol_rounds + 1) * steps if task.patrol else 2 * steps)
            controller, encoding, mission_goal = reply.controller, reply.encoding, reply.mission_goal
            # _fly runs, and goes round again, only on a plan with a controller (and so a spec)
            assert controller is not None and encoding is not None and mission_goal is not None
            result = run_mission(controller, encoding, sim, mission_goal,
                                 max_steps=steps, config=self.simulation.executive,
                                 event_inputs=reply.spec.events if reply.spec is not None else None)
            sim_time += result.sim_time_s
            wall += result.wall_time_s
            turn.mission = result
            turn.missions.append(result)
            turn.success = bool(result.success)   # judged by the executive on the true state
            turn.failure_reason = result.failure_reason
            turn.path = _joined(turn.path, result.path)
            turn.timings["flight_sim_s"] = round(sim_time, 3)
            turn.timings["mission_wall_ms"] = round(wall * 1000.0, 3)
            final = self._after_flight(sim, result)
            self.log(f"mission on {turn.utterance!r}: success={result.success} path={result.path} "
                     f"sim_time_s={result.sim_time_s:.1f}")
            if self.save_missions and self.run_dir is not None:
                self._missions += 1
                result.save(self.run_dir / "missions" / f"{self._missions:03d}")
            if result.success:
                names = " → ".join(display_name(self.world, c) for c in turn.path)
                if goal is not None and goal.action == "pickup" and goal.target in self.world:
                    what = object_phrase(self.world, goal.target)
                    turn.reply += (f" Done: I flew {names} in {sim_time:.0f} s and picked up {what}."
                                   if len(turn.path) > 1 else f" Done: I picked up {what}.")
                elif len(turn.path) > 1:
                    turn.reply += f" Done: I flew {names} in {sim_time:.0f} s."
                elif turn.path:   # the task held where the robot was: nothing flown ("I flew Columbus in 0 s")
                    turn.reply += f" Done: I was already in {names}, so I did not need to move."
                else:
                    turn.reply += " Done."
                return
            self.log(f"mission failed on {turn.utterance!r}: {result.failure_reason}", level=logging.WARNING)
            learnt = self._learnt(result, goal, final)
            here = display_name(self.world, final) if final is not None and final in self.world else "here"
            if learnt is None or goal is None or len(turn.replans) >= max_replans:
                where = f"I stopped in {display_name(self.world, final)}" \
                    if final is not None and final in self.world \
                    else "I stopped between modules"
                turn.reply += f" I could not finish: {failure_words(self.world, result)}. {where}."
                return
            fact, said = learnt
            turn.replans.append(fact)
            self.log(f"replanning {turn.utterance!r}: learnt {fact}, robot in {final}")
            if "missing" in fact:
                new = self.controller.object_missing(fact["missing"], fact["from"], goal)
                said += " " + ("I planned again from " + here + "." if new.kind == PLAN else "")
            else:
                a, b = fact.get("closed") or fact["no_hatch"]
                new = self.controller.hatch_closed(a, b, goal)
                said += f" so I have taken that connection off my map and planned again from {here}."
            for k in ("spec_ms", "realizability_ms", "strategy_ms", "synthesis_ms", "repair_ms"):
                if k in new.timings:
                    turn.timings[k] = round(turn.timings.get(k, 0.0) + new.timings[k], 3)
            turn.spec_paths.update({f"replan{len(turn.replans)}_{k}": str(v) for k, v in new.spec_paths.items()})
            turn.reply += " " + " ".join(p for p in (said.strip(), new.text) if p)
            turn.realizable = new.realizable
            turn.reply_kind = new.kind
            if new.kind == PLAN and new.controller is not None:
                reply = new
                continue
            turn.success = False if new.kind != PLAN else turn.success
            turn.question = new.question.text if new.kind == QUESTION and new.question else None
            return

    def _learnt(self, result: MissionResult, goal: Any, final: str | None) -> tuple[dict[str, Any], str] | None:
        """What a failed flight showed about the world model, as a ``replans`` entry and in words;
        None when it showed nothing the robot can plan around."""
        code = (result.failure_reason or "").split(":", 1)[0]
        last = result.moves[-1] if result.moves else None
        world = self.world
        if code in ("blocked", "not_adjacent") and last is not None and last.capsule is not None \
                and last.capsule in world and last.target in world and last.capsule != last.target:
            a, b = last.capsule, last.target
            if code == "blocked":
                self._closed.add(frozenset((a, b)))
                return ({"closed": [a, b], "at": final},
                        f"The hatch from {display_name(world, a)} to {display_name(world, b)} is closed,")
            if not world.is_connected(a, b):
                return None
            self._absent.add(frozenset((a, b)))
            return ({"no_hatch": [a, b], "at": final},
                    f"There is no hatch between {display_name(world, a)} and {display_name(world, b)},")
        if code == "object_missing" and goal is not None and goal.action == "pickup" and goal.target in world:
            obj = goal.target
            where = final if final in world else world.capsule_of(obj)
            if where is None:
                return None
            return ({"missing": obj, "from": where, "at": final},
                    f"{_cap(object_phrase(world, obj))} is not in {display_name(world, where)}, where I "
                    f"thought it was, so I no longer know where it is.")
        return None

    def _after_flight(self, sim: Simulator, result: MissionResult) -> str | None:
        """The world model after a flight: where the robot is and what it holds; its final capsule."""
        state = result.final_state
        self._pose = (state.position, state.attitude, bool(state.docked))
        final = state.capsule
        if final is not None and final in self.world and (final != self.world.robot_capsule
                                                         or len(result.path) > 1):
            # the robot is where it stopped: its capsule and, in the world's coordinates, its position
            self.controller.robot_moved(final, self._world_position(sim.station, final, state.position))
        robot = self.world.robot
        for obj in sorted(state.holding):
            assert robot is not None   # only a robot holds things
            if obj in self.world and self.world[obj].inside != robot:
                self.controller.set_world(self.world.with_location(obj, robot))
            if obj in self.world:   # what the robot holds is where the robot is
                self.controller.set_world(self.world.with_position(obj, self.world[robot].position))
        truth = self._truth
        if truth is not None and truth.robot is not None:   # the truth moves with the robot too
            truth_robot = truth.robot
            if final is not None and final in truth and truth[truth_robot].inside != final:
                truth = truth.with_location(truth_robot, final)
            for obj in sorted(state.holding):
                if obj in truth and truth[obj].inside != truth_robot:
                    truth = truth.with_location(obj, truth_robot)
            self._truth = truth
        return final


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def _joined(path: Sequence[str], more: Sequence[str]) -> list[str]:
    """Two flights' capsule paths as one (the second starts where the first ended)."""
    out = list(path)
    more = list(more)
    if out and more and out[-1] == more[0]:
        more = more[1:]
    return out + more


def station_for(world: World) -> Station:
    """The station a world is flown in: the file it names, else the ISS when every capsule is one
    of its modules, else one derived from the world (see :meth:`Session._station`)."""
    if world.station is not None:
        return load_station(world.station)
    iss = load_station()
    if all(c in iss.capsules for c in world.capsule_ids):
        return iss
    return station_from_world(world)


def failure_words(world: World, result: MissionResult) -> str:
    """Why a mission stopped, in the operator's words (the full reason goes to the log)."""
    reason = result.failure_reason or ""
    code = reason.split(":", 1)[0]

    def name(c: str | None) -> str:
        return display_name(world, c) if c is not None and c in world else (c or "a module").replace("_", " ")

    last = result.moves[-1] if result.moves else None
    if code == "blocked" and last is not None:
        return f"the hatch from {name(last.capsule)} to {name(last.target)} is closed"
    if code == "timeout" and last is not None:
        return f"I did not reach {name(last.target)} in the time a healthy flight takes"
    if code == "not_adjacent" and last is not None:
        return f"I found no hatch from {name(last.capsule)} to {name(last.target)}"
    if code == "object_missing":
        obj = reason.split(":", 1)[1].split(" is not in ")[0].strip() if ":" in reason else ""
        return f"I did not find {object_phrase(world, obj) if obj in world else 'the object'} where I looked"
    if code == "thruster_failure":
        return ("my thrusters are not giving enough thrust to fly safely, so I stopped and am holding "
                "position")
    if code == "sensor_dropout":
        return "my sensor that tells me which module I am in stopped working for too long"
    if code == "keep_in_violation":
        return "the flight would have taken me too close to the station's walls, so I did not make it"
    if code == "arrival_mismatch":
        return "I was not in the module I expected to be in after a move"
    if code in ("max_steps", "stalled"):
        return "I was not getting any closer to the goal"
    if code in ("controller_error", "encoding_error", "command_error"):
        return "my plan and what I sensed did not fit together (an internal error; the details are in my log)"
    return "something went wrong during the flight (the details are in my log)"
