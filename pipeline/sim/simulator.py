"""A light Astrobee simulator: ISS keep-in geometry, flight limits, capsule sensors, faults.

The robot is a rigid body that tracks its planned reference perfectly (no
controller lag): moves are planned as face-forward trapezoidal profiles
(:mod:`pipeline.sim.motion`) and sampled at the 62.5 Hz GNC rate; the
sampled states are the trajectory. Each sample's 0.25 m collision sphere is
checked against the keep-in volume; leaving it raises :class:`KeepInViolation`
and nothing of that move is committed.

Moves go capsule to adjacent capsule through waypoints: current position ->
(this capsule's centre, unless already within 5 cm; from a point where the
straight line is not clear, back along a hatch leg) -> the hatch centre (via a
point on the hatch axis where the straight leg would bring the sphere out of
the keep-in) -> the next capsule's centre. The robot stops at every waypoint,
as Astrobee's trapezoidal planner does. A docked robot first undocks to the
dock's approach point.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import rotation as rot
from .faults import FaultScenario
from .flight import ALREADY_THERE_M, GNC_RATE_HZ, FlightMode, flight_mode
from .geometry import Hatch, Point, Station, load_station
from .motion import MotionPlan, Samples, plan_through
from .sensors import SensorReading, position_noise

#: How far before a closed hatch's centre the robot stops (Astrobee's approach_dist).
HATCH_STANDOFF_M = 0.5
# Keep-in check: one exact clearance query per this many moving samples (see _check_keep_in).
_CHECK_STRIDE = 8


class KeepInViolation(RuntimeError):
    """A commanded motion would take the robot's collision sphere out of the keep-in volume."""

    def __init__(self, time_s: float, position: np.ndarray, clearance: float, radius: float):
        self.time_s = time_s
        self.position = tuple(float(v) for v in position)
        self.clearance = clearance
        self.radius = radius
        super().__init__(
            f"keep-in violation at t={time_s:.3f} s, position ({', '.join(f'{v:.3f}' for v in self.position)}): "
            f"clearance {clearance:.3f} m < collision radius {radius:.3f} m")


@dataclass(frozen=True)
class RobotState:
    """The simulator's true state (not what the sensors say)."""

    time_s: float
    position: tuple[float, float, float]
    attitude: tuple[float, float, float, float]
    capsule: str | None
    docked: bool
    holding: frozenset[str]


@dataclass(frozen=True)
class MoveOutcome:
    """What happened to one commanded move.

    ``status``: ``arrived`` (at the target capsule's centre), ``blocked`` (the
    hatch is closed; stopped before it), ``timeout`` (stopped at the deadline),
    ``not_adjacent`` (no hatch to the target; the robot did not move).
    """

    status: str
    target: str
    start_s: float
    end_s: float
    expected_s: float
    capsule: str | None
    hatch: str | None = None
    detail: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "arrived"

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


@dataclass
class Trajectory:
    """Sampled trajectory: time (N,), position (N, 3), attitude (N, 4, x-y-z-w), capsule index (N,), rates."""

    time: np.ndarray
    position: np.ndarray
    attitude: np.ndarray
    capsule: np.ndarray
    velocity: np.ndarray
    omega: np.ndarray
    capsule_ids: tuple[str, ...]

    @property
    def capsule_names(self) -> list[str | None]:
        return [self.capsule_ids[i] if i >= 0 else None for i in self.capsule]

    @property
    def yaw(self) -> np.ndarray:
        return rot.yaw(self.attitude)

    def capsule_path(self) -> list[str]:
        """Capsules visited, in order, consecutive repeats merged (outside samples skipped)."""
        c = self.capsule[self.capsule >= 0]
        if len(c) == 0:
            return []
        keep = np.concatenate([[True], c[1:] != c[:-1]])
        return [self.capsule_ids[i] for i in c[keep]]

    def __len__(self) -> int:
        return len(self.time)


@dataclass
class _Log:
    chunks: list[tuple[np.ndarray, ...]] = field(default_factory=list)

    def append(self, t: np.ndarray, pos: np.ndarray, att: np.ndarray, cap: np.ndarray, vel: np.ndarray,
               omega: np.ndarray) -> None:
        self.chunks.append((t, pos, att, cap, vel, omega))


class Simulator:
    """Simulated Astrobee in the ISS.

    ``station``: default ``configs/station/iss.yaml``. ``mode``: a flight mode
    name (``nominal``, ``quiet``, ``difficult``, ``precision``).
    ``faults``: a :class:`FaultScenario` or its config mapping (see
    :mod:`pipeline.sim.faults`); its seed drives the position noise.
    ``start_position``: default the docked start in JEM berth 1 (then
    ``docked`` defaults to True); ``start_attitude`` (x, y, z, w).
    ``objects``: object id -> the capsule it is in, for pickups; ``holding``: objects
    the robot holds at the start (a later mission of the same session).
    ``end_attitude``: attitude at the end of each capsule move. ``"keep"``
    (default): stay facing along the last leg, no final rotation: a capsule
    command carries a position only. ``"identity"``: rotate to the
    world-aligned attitude the robot is docked in, as Astrobee's face-forward
    planner does when the commanded pose has that attitude. Or a quaternion.
    """

    def __init__(self, station: Station | None = None, mode: str | FlightMode = "nominal",
                 faults: FaultScenario | Mapping[str, Any] | None = None,
                 start_position: Point | None = None,
                 start_attitude: Point = (0.0, 0.0, 0.0, 1.0),
                 docked: bool | None = None,
                 objects: Mapping[str, str] | None = None,
                 holding: Sequence[str] = (),
                 end_attitude: str | Sequence[float] = "keep",
                 rate_hz: float = GNC_RATE_HZ):
        self.station = station or load_station()
        self.mode = flight_mode(mode)
        self.faults = FaultScenario.from_config(faults, self.station.capsule_ids)
        self.rate_hz = float(rate_hz)
        self._rng = np.random.default_rng(self.faults.seed)
        if start_position is None:
            start_position = self.station.dock.start
            docked = True if docked is None else docked
        self._position = np.asarray(start_position, dtype=float)
        self._attitude = np.asarray(start_attitude, dtype=float) / np.linalg.norm(start_attitude)
        self._docked = bool(docked)
        self._tick = 0
        self._objects = dict(objects or {})
        unknown = set(self._objects.values()) - set(self.station.capsule_ids)
        if unknown:
            raise ValueError(f"objects placed in unknown capsule(s) {sorted(unknown)}")
        self._holding: set[str] = set(holding)     # what the robot already holds at the start
        self._end_attitude = self._parse_end_attitude(end_attitude)
        clearance = self.station.keep_in.clearance(self._position[None], cap=1.0)[0]
        if clearance < self.station.collision_radius - 1e-9:
            raise KeepInViolation(0.0, self._position, float(clearance), self.station.collision_radius)
        self._expected_cache: tuple[tuple[int, str, bool], float | None] | None = None
        self._log = _Log()
        self._log_rest(np.array([0.0]))

    # ---- state and sensors -------------------------------------------------

    @property
    def time_s(self) -> float:
        return self._tick / self.rate_hz

    @property
    def state(self) -> RobotState:
        return RobotState(self.time_s, tuple(self._position), tuple(self._attitude),
                          self.station.capsule_of(self._position), self._docked, frozenset(self._holding))

    def read_sensors(self) -> SensorReading:
        """A sensor snapshot now: noisy position, 'in capsule' from it (or unavailable in a dropout)."""
        t = self.time_s
        sensed = self._position + position_noise(self._rng, self.faults.position_noise_std_m)
        available = not self.faults.capsule_sensor_down(t)
        if available:
            capsule = self.station.capsule_of(sensed) or self.station.nearest_capsule(sensed)
            in_capsule = {c: c == capsule for c in self.station.capsule_ids}
        else:
            in_capsule = {c: False for c in self.station.capsule_ids}
        q = self._attitude
        return SensorReading(t, in_capsule, available, (float(sensed[0]), float(sensed[1]), float(sensed[2])),
                             (float(q[0]), float(q[1]), float(q[2]), float(q[3])), float(rot.yaw(q)),
                             frozenset(self._holding))

    def trajectory(self) -> Trajectory:
        """Everything sampled so far."""
        t, pos, att, cap, vel, omega = (np.concatenate(p) for p in zip(*self._log.chunks))
        return Trajectory(t, pos, att, cap, vel, omega, capsule_ids=self.station.capsule_ids)

    # ---- commands -----------------------------------------------------------

    def expected_move_duration(self, target: str) -> float | None:
        """Planned duration of a move to ``target`` for a healthy robot and open hatch (what an executive expects)."""
        key = (self._tick, target, self._docked)
        if self._expected_cache is not None and self._expected_cache[0] == key:
            return self._expected_cache[1]   # the executive asks just before commanding the same move
        route = self._route(target, respect_faults=False)
        duration = None
        if route is not None:
            duration = plan_through(self._position, self._attitude, route[0], self.mode, self._end_attitude).duration
        self._expected_cache = (key, duration)
        return duration

    def move_to(self, target: str, timeout_s: float | None = None) -> MoveOutcome:
        """Fly to the centre of ``target`` (the current or an adjacent capsule), stopping early on faults.

        With ``timeout_s``, the robot brakes to rest if it has not arrived
        that long after the command (status ``timeout``).
        """
        if target not in self.station.capsules:
            raise ValueError(f"unknown capsule {target!r}")
        start = self.time_s
        here = self.station.capsule_of(self._position)
        expected = self.expected_move_duration(target)
        route = self._route(target, respect_faults=True)
        if route is None or expected is None:
            return MoveOutcome("not_adjacent", target, start, start, 0.0, here,
                               detail=f"no hatch between {here} and {target}")
        waypoints, hatch, blocked = route
        mode = self._current_mode()
        plan = plan_through(self._position, self._attitude, waypoints, mode,
                            None if blocked else self._end_attitude)
        timed_out = timeout_s is not None and plan.duration > timeout_s
        if timeout_s is not None and timed_out:
            plan = plan.stopped_at(float(timeout_s), mode)
        self._execute(plan)
        if waypoints:
            self._docked = False
        capsule = self.station.capsule_of(self._position)
        hatch_name = hatch.name if hatch else None
        if timed_out:
            return MoveOutcome("timeout", target, start, self.time_s, expected, capsule, hatch_name,
                               f"not at {target} after {timeout_s:.1f} s (expected {expected:.1f} s, "
                               f"flying in mode {mode.name})")
        if blocked:
            return MoveOutcome("blocked", target, start, self.time_s, expected, capsule, hatch_name,
                               f"hatch {hatch_name} is closed; stopped {HATCH_STANDOFF_M} m before it")
        return MoveOutcome("arrived", target, start, self.time_s, expected, capsule, hatch_name)

    def fly_to(self, point: Point, timeout_s: float | None = None) -> MotionPlan:
        """Fly straight to an arbitrary point (face-forward, no routing).

        Raises KeepInViolation if it leaves the keep-in."""
        mode = self._current_mode()
        plan = plan_through(self._position, self._attitude, [point], mode)
        if timeout_s is not None and plan.duration > timeout_s:
            plan = plan.stopped_at(float(timeout_s), mode)
        self._execute(plan)
        self._docked = False
        return plan

    def hold(self, duration_s: float) -> None:
        """Stay at rest for (at least) ``duration_s``, advancing time in whole GNC ticks."""
        n = int(math.ceil(duration_s * self.rate_hz - 1e-9))
        if n > 0:
            self._log_rest((self._tick + np.arange(1, n + 1)) / self.rate_hz)
            self._tick += n

    def pickup(self, obj: str) -> bool:
        """Pick up ``obj``: succeeds iff it is not held yet and the robot is in the object's capsule."""
        if obj in self._holding:
            return True
        where = self._objects.get(obj)
        if where is None or self.station.capsule_of(self._position) != where:
            return False
        self._holding.add(obj)
        return True

    # ---- internals ----------------------------------------------------------

    def _current_mode(self) -> FlightMode:
        scale = self.faults.thrust_scale(self.time_s)
        return self.mode if scale == 1.0 else self.mode.scaled(scale)

    @staticmethod
    def _parse_end_attitude(value: str | Sequence[float]) -> np.ndarray | None:
        if isinstance(value, str):
            if value == "identity":
                return rot.IDENTITY.copy()
            if value == "keep":
                return None
            raise ValueError(f"end_attitude must be 'identity', 'keep' or a quaternion, got {value!r}")
        q = np.asarray(value, dtype=float)
        if q.shape != (4,) or not np.isclose(np.linalg.norm(q), 1.0, atol=1e-6):
            raise ValueError(f"end_attitude quaternion must be 4 numbers of norm 1, got {value!r}")
        return q

    def _route(self, target: str, respect_faults: bool) -> tuple[list[np.ndarray], Hatch | None, bool] | None:
        """Waypoints to ``target``'s centre, the hatch crossed, and whether a closed hatch stops the move."""
        st = self.station
        here = st.capsule_of(self._position)
        if here is None:
            raise KeepInViolation(self.time_s, self._position, 0.0, st.collision_radius)
        points: list[np.ndarray] = []
        at = self._position
        if self._docked:
            at = np.array(st.dock.approach)
            points.append(at)
        centre = st.centre(here)
        if np.linalg.norm(at - centre) > ALREADY_THERE_M:
            points += st.path_to_centre(here, at)
        if target == here:
            return points, None, False
        hatch = st.hatch_between(here, target)
        if hatch is None:
            return None
        leg_out = st.leg_to_hatch(here, hatch)
        if respect_faults and self.faults.hatch_closed(here, target):
            before = leg_out[-2] if len(leg_out) > 1 else centre
            gap = np.asarray(hatch.centre) - before
            back = min(HATCH_STANDOFF_M, float(np.linalg.norm(gap)))
            standoff = np.asarray(hatch.centre) - back * gap / np.linalg.norm(gap)
            return points + leg_out[:-1] + [standoff], hatch, True
        leg_in = st.leg_to_hatch(target, hatch)
        return points + leg_out + leg_in[-2::-1] + [st.centre(target)], hatch, False

    def _execute(self, plan: MotionPlan) -> None:
        n = int(math.ceil(plan.duration * self.rate_hz - 1e-9))
        if n <= 0:
            return
        ticks = self._tick + np.arange(1, n + 1)
        samples = plan.sample(np.arange(1, n + 1) / self.rate_hz)
        self._check_keep_in(samples, ticks / self.rate_hz)
        capsule = self.station.classify(samples.position)
        attitude = samples.attitude / np.linalg.norm(samples.attitude, axis=1, keepdims=True)
        self._log.append(ticks / self.rate_hz, samples.position, attitude, capsule, samples.velocity, samples.omega)
        self._tick = int(ticks[-1])
        self._position = samples.position[-1].copy()
        self._attitude = attitude[-1].copy()

    def _check_keep_in(self, samples: Samples, times: np.ndarray) -> None:
        """Raise KeepInViolation at the first sample whose collision sphere leaves the keep-in.

        Exact per sample, but cheap: clearance is 1-Lipschitz, so a sample with
        clearance >= r + (path length to the next checked sample) vouches for
        every sample in between; only blocks that fail this are checked one by one.
        """
        p = samples.position
        moved = np.flatnonzero(np.concatenate([[True], np.any(p[1:] != p[:-1], axis=1)]))  # rotations repeat a point
        q = p[moved]
        radius = self.station.collision_radius
        keep_in = self.station.keep_in
        step = np.concatenate([[0.0], np.linalg.norm(np.diff(q, axis=0), axis=1)])
        arc = np.cumsum(step)
        heads = np.arange(0, len(q), _CHECK_STRIDE)
        block_end = np.minimum(heads + _CHECK_STRIDE, len(q) - 1)
        reach = arc[block_end] - arc[heads]                  # path length covered by each head
        head_clearance = keep_in.clearance(q[heads], cap=radius + 0.1)
        suspect = heads[head_clearance < radius + reach]
        if len(suspect) == 0:
            return
        idx = np.unique(np.concatenate([np.arange(h, min(h + _CHECK_STRIDE + 1, len(q))) for h in suspect]))
        clearance = keep_in.clearance(q[idx], cap=radius + 0.01)
        bad = np.flatnonzero(clearance < radius - 1e-9)
        if len(bad):
            i = moved[idx[bad[0]]]
            raise KeepInViolation(float(times[i]), p[i], float(clearance[bad[0]]), radius)

    def _log_rest(self, times: np.ndarray) -> None:
        n = len(times)
        cap = np.full(n, self.station.classify(self._position[None])[0])
        self._log.append(times, np.tile(self._position, (n, 1)), np.tile(self._attitude, (n, 1)), cap,
                         np.zeros((n, 3)), np.zeros((n, 3)))
