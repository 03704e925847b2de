"""The simulator: keep-in on every adjacent move, violations, sensors, each fault, speed and fidelity."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pipeline.sim import FaultScenario, KeepInViolation, ScenarioError, Simulator, load_station
from pipeline.sim.simulator import HATCH_STANDOFF_M

PAPER_RUN_S = (204.088 + 204.312) / 2   # the seed paper's JEM -> Harmony -> Columbus, full Astrobee simulator


@pytest.fixture(scope="module")
def station():
    return load_station()


def _at_centre(station, capsule: str, **kwargs) -> Simulator:
    return Simulator(station, start_position=station.centre(capsule), docked=False, **kwargs)


@pytest.mark.parametrize("pair", [(h.a, h.b) for h in load_station().hatches]
                         + [(h.b, h.a) for h in load_station().hatches], ids=lambda p: f"{p[0]}->{p[1]}")
def test_every_adjacent_move_keeps_the_collision_sphere_inside(station, pair):
    a, b = pair
    sim = _at_centre(station, a)
    outcome = sim.move_to(b)
    assert outcome.ok and outcome.capsule == b
    tr = sim.trajectory()
    clearance = station.keep_in.clearance(tr.position, cap=0.3)
    assert clearance.min() >= station.collision_radius
    assert np.allclose(tr.position[-1], station.centre(b))
    assert tr.capsule_path() == [a, b]      # the region changes once, at the hatch


def test_commanding_the_robot_out_of_the_station_raises_and_commits_nothing(station):
    sim = _at_centre(station, "us_lab")
    before = sim.state
    with pytest.raises(KeepInViolation) as err:
        sim.fly_to([2.35, 3.0, 4.85])          # straight through the Lab's starboard wall
    assert err.value.clearance < station.collision_radius
    # caught at the first 62.5 Hz step where the sphere reaches the wall (y = 1.0852), not clipped
    assert err.value.position[1] == pytest.approx(1.0852 - station.collision_radius, abs=0.004)
    assert sim.state == before
    assert len(sim.trajectory()) == 1


def test_a_leg_that_only_the_sphere_would_leave_is_also_a_violation(station):
    sim = Simulator(station)                   # docked start; straight at the JEM centre clips a corner
    with pytest.raises(KeepInViolation):
        sim.fly_to(station.centre("jem"))


def test_docked_robot_undocks_to_the_approach_point_first(station):
    sim = Simulator(station)
    assert sim.state.docked and sim.state.capsule == "jem"
    sim.move_to("jem")
    tr = sim.trajectory()
    assert np.min(np.linalg.norm(tr.position - station.dock.approach, axis=1)) < 1e-9
    assert not sim.state.docked
    assert np.allclose(sim.state.position, station.centre("jem"))


def test_moving_to_a_capsule_without_a_hatch_to_it_does_not_move(station):
    sim = _at_centre(station, "jem")
    outcome = sim.move_to("columbus")
    assert outcome.status == "not_adjacent"
    assert sim.time_s == 0.0


def test_sensors_report_exactly_one_capsule_and_the_pose(station):
    sim = _at_centre(station, "harmony")
    r = sim.read_sensors()
    assert r.capsule_available and r.capsule == "harmony"
    assert sum(r.in_capsule.values()) == 1 and set(r.in_capsule) == set(station.capsule_ids)
    assert np.allclose(r.position, station.centre("harmony"))
    assert np.isclose(np.linalg.norm(r.attitude), 1.0) and r.yaw_rad == pytest.approx(0.0)


def test_closed_hatch_stops_the_robot_before_the_hatch_in_its_own_capsule(station):
    sim = _at_centre(station, "jem", faults={"closed_hatches": [["jem", "harmony"]]})
    outcome = sim.move_to("harmony")
    assert outcome.status == "blocked" and outcome.hatch == "jem-harmony"
    hatch = np.array(station.hatch_between("jem", "harmony").centre)
    assert np.linalg.norm(np.array(sim.state.position) - hatch) == pytest.approx(HATCH_STANDOFF_M)
    assert sim.state.capsule == "jem" and sim.read_sensors().capsule == "jem"
    assert np.linalg.norm(sim.trajectory().velocity[-1]) == 0.0


def test_closed_hatch_standoffs_are_on_the_near_side_for_every_hatch(station):
    for h in station.hatches:
        for a in (h.a, h.b):
            sim = _at_centre(station, a, faults={"closed_hatches": [[h.a, h.b]]})
            assert sim.move_to(h.other(a)).status == "blocked"
            assert sim.state.capsule == a, (a, h.name)


def test_position_noise_is_seeded_and_has_the_configured_spread(station):
    def readings(seed):
        sim = _at_centre(station, "us_lab", faults={"seed": seed, "position_noise_std_m": 0.05})
        return np.array([sim.read_sensors().position for _ in range(600)])
    a, b, c = readings(3), readings(3), readings(4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    err = a - station.centre("us_lab")
    assert np.std(err, axis=0) == pytest.approx([0.05] * 3, rel=0.1)
    assert np.abs(err.mean(axis=0)).max() < 0.01


def test_sensor_dropout_hides_the_capsule_only_inside_its_window(station):
    sim = _at_centre(station, "jem", faults={"sensor_dropouts": [{"start_s": 5.0, "end_s": 8.0}]})
    assert sim.read_sensors().capsule_available
    sim.hold(6.0)
    r = sim.read_sensors()
    assert not r.capsule_available and not any(r.in_capsule.values()) and r.capsule is None
    assert np.allclose(r.position, station.centre("jem"))     # the pose is still sensed
    sim.hold(3.0)
    assert sim.read_sensors().capsule == "jem"


def test_thruster_failure_slows_the_robot_but_it_still_arrives(station):
    healthy = _at_centre(station, "jem").move_to("harmony")
    weak = _at_centre(station, "jem", faults={"thruster_failure": {"scale": 0.5}}).move_to("harmony")
    assert weak.ok and weak.capsule == "harmony"
    assert weak.duration_s > 1.4 * healthy.duration_s    # between sqrt(2)x (short legs) and 2x (long)
    assert weak.expected_s == pytest.approx(healthy.expected_s)   # the expectation is for a healthy robot


def test_thruster_failure_starting_later_only_affects_later_moves(station):
    faults = {"thruster_failure": {"scale": 0.5, "start_s": 10.0}}
    sim = _at_centre(station, "jem", faults=faults)
    first = sim.move_to("harmony")
    second = sim.move_to("jem")
    assert first.duration_s == pytest.approx(first.expected_s, abs=0.02)
    assert second.duration_s > 1.4 * second.expected_s


def test_timeout_brakes_to_rest_on_the_planned_path(station):
    sim = _at_centre(station, "jem", faults={"thruster_failure": {"scale": 0.3}})
    outcome = sim.move_to("harmony", timeout_s=60.0)
    assert outcome.status == "timeout"
    tr = sim.trajectory()
    assert np.linalg.norm(tr.velocity[-1]) == 0.0
    assert 60.0 <= outcome.duration_s <= 60.0 + 0.06 / (0.0175 * 0.3) + 0.05   # braking from at most 0.06 m/s
    assert station.keep_in.clearance(tr.position, cap=0.3).min() >= station.collision_radius


def test_bad_fault_configs_are_rejected(station):
    with pytest.raises(ScenarioError):
        FaultScenario.from_config({"hatch_closed": []})
    with pytest.raises(ScenarioError):
        FaultScenario.from_config({"closed_hatches": [["jem", "mars"]]}, station.capsule_ids)
    with pytest.raises(ScenarioError):
        FaultScenario.from_config({"thruster_failure": {"scale": 1.5}})
    with pytest.raises(ScenarioError):
        FaultScenario.from_config({"sensor_dropouts": [{"start_s": 5, "end_s": 1}]})


def _paper_run(end_attitude: str = "keep") -> Simulator:
    sim = Simulator(end_attitude=end_attitude)
    for capsule in ("jem", "harmony", "columbus"):
        assert sim.move_to(capsule).ok
    return sim


def test_paper_run_takes_within_25_percent_of_the_full_simulator():
    for end_attitude in ("keep", "identity"):
        sim = _paper_run(end_attitude)
        assert sim.trajectory().capsule_path() == ["jem", "harmony", "columbus"]
        assert abs(sim.time_s - PAPER_RUN_S) / PAPER_RUN_S < 0.25, (end_attitude, sim.time_s)


@pytest.mark.perf
def test_paper_run_is_at_least_1000_times_faster_than_real_time():
    _paper_run()   # warm caches (station legs, keep-in walls)
    walls = []
    for _ in range(3):
        start = time.perf_counter()
        sim = _paper_run()
        walls.append(time.perf_counter() - start)
    assert sim.time_s / min(walls) >= 1000


def test_after_stopping_at_a_closed_hatch_the_robot_can_fly_elsewhere(station):
    # Blocked on Harmony's side of the JEM hatch, the straight line back to Harmony's
    # centre would clip a corner; the route goes back along the hatch leg instead.
    sim = _at_centre(station, "harmony", faults={"closed_hatches": [["jem", "harmony"]]})
    assert sim.move_to("jem").status == "blocked"
    assert not station.segment_clear(sim.state.position, station.centre("harmony"))
    outcome = sim.move_to("columbus")
    assert outcome.ok and outcome.capsule == "columbus"
    assert station.keep_in.clearance(sim.trajectory().position, cap=0.3).min() >= station.collision_radius


def test_after_a_timeout_the_robot_can_resume(station):
    sim = _at_centre(station, "harmony", faults={"thruster_failure": {"scale": 0.5}})
    assert sim.move_to("jem", timeout_s=40.0).status == "timeout"
    assert sim.move_to(sim.state.capsule).ok
    assert sim.move_to("columbus").ok


def test_a_random_walk_through_the_whole_station_stays_inside_and_senses_right(station):
    rng = np.random.default_rng(5)
    sim = Simulator(station, faults={"seed": 5, "position_noise_std_m": 0.02})
    visited = ["jem"]
    for _ in range(25):
        here = sim.state.capsule
        target = rng.choice(station.neighbours(here))
        outcome = sim.move_to(str(target))
        assert outcome.ok and outcome.capsule == target
        assert sim.read_sensors().capsule == target
        visited.append(str(target))
    tr = sim.trajectory()
    assert station.keep_in.clearance(tr.position, cap=0.3).min() >= station.collision_radius
    assert tr.capsule_path() == [c for i, c in enumerate(visited) if i == 0 or c != visited[i - 1]]
    assert len(set(visited)) >= 5


def test_fault_scenarios_round_trip_through_their_config():
    config = {"seed": 4, "closed_hatches": [["columbus", "harmony"]], "position_noise_std_m": 0.02,
              "sensor_dropouts": [{"start_s": 1.0, "end_s": 2.0}], "thruster_failure": {"scale": 0.5, "start_s": 3.0}}
    scenario = FaultScenario.from_config(config)
    assert FaultScenario.from_config(scenario.as_config()) == scenario
    assert scenario.hatch_closed("harmony", "columbus") and scenario.thrust_scale(2.9) == 1.0


def test_end_attitude_must_be_a_known_word_or_a_unit_quaternion(station):
    with pytest.raises(ValueError):
        Simulator(station, end_attitude="north")
    with pytest.raises(ValueError):
        Simulator(station, end_attitude=(0, 0, 0, 2))
    sim = _at_centre(station, "jem", end_attitude=(0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)))
    sim.move_to("harmony")
    assert sim.read_sensors().yaw_rad == pytest.approx(np.pi / 2)
