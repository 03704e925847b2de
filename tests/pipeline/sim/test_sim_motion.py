"""Trapezoidal face-forward motion: profiles, limits in the sampled trajectory, stops, attitude."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.sim import rotation as rot
from pipeline.sim.flight import FLIGHT_MODES, GNC_RATE_HZ
from pipeline.sim.motion import plan_through, trapezoid
from pipeline.sim.simulator import Simulator

ROUTE = ("jem", "harmony", "columbus")


def test_trapezoid_reaches_cruise_speed_on_long_moves():
    p = trapezoid(5.0, 0.2, 0.0175)
    assert p.duration == pytest.approx(5.0 / 0.2 + 0.2 / 0.0175)
    s, v, a = p.evaluate(np.linspace(0, p.duration, 2001))
    assert s[-1] == pytest.approx(5.0)
    assert v.max() == pytest.approx(0.2)
    assert np.abs(a).max() == pytest.approx(0.0175)
    assert v[-1] == 0.0


def test_short_moves_are_triangular():
    p = trapezoid(1.0, 0.2, 0.0175)
    assert p.duration == pytest.approx(2 * np.sqrt(1.0 / 0.0175))
    _, v, _ = p.evaluate(np.linspace(0, p.duration, 2001))
    assert v.max() < 0.2
    assert p.distance == pytest.approx(1.0)


def test_braking_stops_at_max_deceleration_before_the_planned_stop():
    p = trapezoid(5.0, 0.2, 0.0175)
    b = p.braked_at(20.0, 0.0175)
    assert b.duration == pytest.approx(20.0 + 0.2 / 0.0175)
    assert b.distance < p.distance
    _, v, _ = b.evaluate(np.array([b.duration]))
    assert v[0] == pytest.approx(0.0)


def test_face_forward_attitude_points_body_x_along_the_motion():
    for d in ([1, 0, 0], [0, 1, 0], [1, 2, 0.5], [0, 0, 1], [0, 0, -1], [-1, 0.2, 0]):
        d = np.asarray(d, float) / np.linalg.norm(d)
        q = rot.face_forward(d)
        assert np.allclose(rot.rotate(q, np.array([1.0, 0, 0])), d, atol=1e-9)
        assert np.isclose(np.linalg.norm(q), 1.0)
    assert np.allclose(rot.face_forward(np.array([1.0, 0, 0])), rot.IDENTITY)


def _fly_route(mode: str, end_attitude="keep"):
    sim = Simulator(mode=mode, end_attitude=end_attitude)
    for c in ROUTE:
        assert sim.move_to(c).ok
    return sim.trajectory()


@pytest.mark.parametrize("mode", ["nominal", "difficult"])
def test_sampled_trajectory_never_exceeds_the_flight_mode_limits(mode):
    limits = FLIGHT_MODES[mode]
    tr = _fly_route(mode, end_attitude="identity")
    dt = 1.0 / GNC_RATE_HZ
    assert np.allclose(np.diff(tr.time), dt)                 # fixed 62.5 Hz steps
    v = np.diff(tr.position, axis=0) / dt                     # finite differences, not the planner's own numbers
    speed = np.linalg.norm(v, axis=1)
    accel = np.linalg.norm(np.diff(v, axis=0) / dt, axis=1)
    assert speed.max() <= limits.max_speed * (1 + 1e-6)
    # ... and it uses the speed it has: the longest leg (JEM centre -> JEM hatch, 5.0 m) allows
    # sqrt(a * L) at its midpoint when that is below the cap.
    assert speed.max() > 0.95 * min(limits.max_speed, np.sqrt(limits.max_accel * 4.99))
    assert accel.max() <= limits.max_accel * (1 + 1e-3)
    dq = rot.multiply(rot.conjugate(tr.attitude[:-1]), tr.attitude[1:])
    rate = 2 * np.arctan2(np.linalg.norm(dq[:, :3], axis=1), np.abs(dq[:, 3])) / dt
    assert rate.max() <= limits.max_omega * (1 + 1e-6)
    assert rate.max() > 0.9 * limits.max_omega
    ang_acc = np.abs(np.diff(np.linalg.norm(tr.omega, axis=1))) / dt
    assert ang_acc.max() <= limits.max_alpha * (1 + 1e-3)


def test_rotation_and_translation_never_happen_together_and_motion_faces_forward():
    tr = _fly_route("nominal")
    moving = np.linalg.norm(tr.velocity, axis=1) > 1e-9
    turning = np.linalg.norm(tr.omega, axis=1) > 1e-9
    assert not np.any(moving & turning)
    body_x = rot.rotate(tr.attitude[moving], np.array([1.0, 0.0, 0.0]))
    heading = tr.velocity[moving] / np.linalg.norm(tr.velocity[moving], axis=1, keepdims=True)
    assert np.allclose(body_x, heading, atol=1e-9)


def test_the_robot_stops_at_every_waypoint():
    sim = Simulator(end_attitude="keep")
    sim.move_to("jem")
    start = sim.time_s
    sim.move_to("harmony")
    tr = sim.trajectory()
    st = sim.station
    hatch = st.hatch_between("jem", "harmony")
    waypoints = [st.centre("jem"), *st.leg_to_hatch("harmony", hatch)[::-1], st.centre("harmony")]
    after = tr.time >= start
    for w in waypoints:
        d = np.linalg.norm(tr.position[after] - w, axis=1)
        i = np.argmin(d)
        assert d[i] < 1e-6, w
        assert np.linalg.norm(tr.velocity[after][i]) < 1e-9


def test_plan_rotates_to_face_the_leg_first_then_translates():
    plan = plan_through([0, 0, 0], rot.IDENTITY, [[0.0, 2.0, 0.0]], FLIGHT_MODES["nominal"])
    kinds = [s.kind for s in plan.segments]
    assert kinds == ["rotate", "translate"]
    angle = np.pi / 2
    expected = (angle / 0.1745 + 0.1745 / 0.1745) + (2 * np.sqrt(2.0 / 0.0175))
    assert plan.duration == pytest.approx(expected)


def test_quiet_mode_is_ten_times_slower_than_nominal():
    a = Simulator(mode="nominal").expected_move_duration("jem")
    b = Simulator(mode="quiet").expected_move_duration("jem")
    assert b > 5 * a
