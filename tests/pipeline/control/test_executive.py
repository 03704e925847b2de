"""The executive running a controller (scripted, implementing the Controller protocol) on the simulator."""

from __future__ import annotations

import json
from typing import Mapping

import numpy as np
import pytest

from pipeline.control.executive import Controller, ExecutiveConfig, MissionResult, RouteController, as_goal, run_mission
from pipeline.control.spec.encoding import CapsuleEncoding, Command, EncodingError, OneHotEncoding
from pipeline.sim import CAPSULE_IDS, Simulator

ROUTE = ("jem", "harmony", "columbus")
ENCODING = OneHotEncoding(CAPSULE_IDS)


def _mission(faults=None, route=ROUTE, goal="columbus", max_steps=20, config=None, **sim_kwargs) -> MissionResult:
    sim = Simulator(faults=faults, **sim_kwargs)
    return run_mission(RouteController(route, CAPSULE_IDS), ENCODING, sim, goal, max_steps=max_steps, config=config)


def test_route_controller_and_encoding_satisfy_the_protocols():
    assert isinstance(RouteController(ROUTE, CAPSULE_IDS), Controller)
    assert isinstance(ENCODING, CapsuleEncoding)


def test_full_jem_to_columbus_run_reaches_the_goal():
    r = _mission()
    assert r.success and r.failure_reason is None
    assert r.path == ["jem", "harmony", "columbus"]
    assert r.final_state.capsule == "columbus"
    assert [m.target for m in r.moves] == ["jem", "harmony", "columbus"]   # JEM centre first, as in the paper
    assert r.steps == 3          # one step after each of the three moves
    assert r.events[-1].kind == "goal_reached"
    assert 150 < r.sim_time_s < 260
    assert r.trajectory.time[-1] == pytest.approx(r.sim_time_s)


def test_closed_hatch_stops_the_mission_at_the_hatch_and_reports_it():
    r = _mission({"closed_hatches": [["harmony", "columbus"]]})
    assert not r.success
    assert r.failure_reason.startswith("blocked") and "harmony-columbus" in r.failure_reason
    assert r.final_state.capsule == "harmony"
    assert r.path == ["jem", "harmony"]
    assert any(e.kind == "blocked" for e in r.events)


def test_short_sensor_dropout_is_waited_out():
    healthy = _mission()
    r = _mission({"sensor_dropouts": [{"start_s": 40.0, "end_s": 70.0}]})
    assert r.success and r.path == list(ROUTE)
    kinds = [e.kind for e in r.events]
    assert "sensor_dropout" in kinds and "sensor_restored" in kinds
    assert r.sim_time_s > healthy.sim_time_s + 15       # it held position until the sensor came back


def test_long_sensor_dropout_aborts_without_feeding_the_controller_blind_readings():
    class Strict(RouteController):
        def step(self, inputs: Mapping[str, bool]) -> dict[str, bool]:
            assert sum(inputs.values()) == 1, "executive passed an unavailable reading"
            return super().step(inputs)

    sim = Simulator(faults={"sensor_dropouts": [{"start_s": 40.0, "end_s": 1000.0}]})
    r = run_mission(Strict(ROUTE, CAPSULE_IDS), ENCODING, sim, "columbus",
                    config=ExecutiveConfig(dropout_patience_s=30.0))
    assert not r.success and r.failure_reason.startswith("sensor_dropout")
    assert r.final_state.capsule == "jem"
    assert r.sim_time_s < 40.0 + 100.0


def test_position_noise_does_not_change_the_outcome_and_success_uses_the_true_state():
    r = _mission({"seed": 11, "position_noise_std_m": 0.05})
    assert r.success and r.path == list(ROUTE)
    assert np.allclose(r.final_state.position, Simulator().station.centre("columbus"))


def test_mild_thruster_failure_arrives_late():
    healthy = _mission()
    r = _mission({"thruster_failure": {"scale": 0.8}})
    assert r.success
    assert r.sim_time_s > 1.1 * healthy.sim_time_s


def test_severe_thruster_failure_stretches_the_deadlines_and_arrives_late():
    # the propulsion's reported health stretches each deadline by 1/thrust
    healthy = _mission()
    r = _mission({"thruster_failure": {"scale": 0.3}})
    assert r.success and r.sim_time_s > 2 * healthy.sim_time_s


def test_a_move_that_misses_its_deadline_times_out_and_reports():
    r = _mission(config=ExecutiveConfig(timeout_factor=0.5, timeout_margin_s=0.0))
    assert not r.success and r.failure_reason.startswith("timeout")
    move = r.moves[-1]
    assert move.status == "timeout"
    assert move.duration_s == pytest.approx(0.5 * move.expected_s, abs=12.0)   # deadline + braking


def test_thrust_below_the_minimum_stops_the_robot_where_it_is():
    r = _mission({"thruster_failure": {"scale": 0.1, "start_s": 60.0}})
    assert not r.success and r.failure_reason.startswith("thruster_failure")
    assert r.final_state.capsule != "columbus" and r.path[0] == "jem"


def test_controller_commanding_a_non_adjacent_capsule_is_reported():
    r = _mission(route=("jem", "columbus"))
    assert not r.success and r.failure_reason.startswith("not_adjacent")
    assert r.final_state.capsule == "jem"


def test_ambiguous_outputs_are_a_command_error():
    with pytest.raises(EncodingError):
        ENCODING.command_from_outputs({"go_jem": True, "go_harmony": True})

    class TwoAtOnce(RouteController):
        def step(self, inputs):
            return {f"go_{c}": c in ("jem", "harmony") for c in CAPSULE_IDS}

    r = run_mission(TwoAtOnce(ROUTE, CAPSULE_IDS), ENCODING, Simulator(), "columbus")
    assert not r.success and r.failure_reason.startswith("command_error")


def test_a_controller_that_raises_is_reported_not_propagated():
    class Broken(RouteController):
        def step(self, inputs):
            raise RuntimeError("no successor state")

    r = run_mission(Broken(ROUTE, CAPSULE_IDS), ENCODING, Simulator(), "columbus")
    assert not r.success and "controller_error" in r.failure_reason and "no successor" in r.failure_reason


def test_a_controller_that_never_moves_stalls_and_the_run_is_bounded():
    r = _mission(route=("jem",), config=ExecutiveConfig(max_idle_steps=5), max_steps=1000)
    assert not r.success and r.failure_reason.startswith("stalled")
    assert r.steps <= 7
    r = _mission(route=("jem",), max_steps=3)
    assert not r.success and r.failure_reason.startswith("max_steps") and r.steps == 3


def test_goal_already_true_needs_no_motion():
    r = _mission(goal="jem")
    assert r.success and r.sim_time_s == 0.0 and r.steps == 0


def test_pickup_succeeds_only_in_the_objects_capsule():
    ENC = OneHotEncoding(CAPSULE_IDS, objects=("laptop",))

    class Fetch:
        """Go to Columbus, picking up the laptop on the way through Harmony."""

        inputs = ENC.inputs
        outputs = ENC.outputs
        goal_index = 0

        def reset(self, inputs):
            return self._decide(inputs)

        def step(self, inputs):
            return self._decide(inputs)

        def _decide(self, inputs):
            out = {name: False for name in self.outputs}
            if inputs["in_jem"]:
                out["go_harmony"] = True
            elif inputs["in_harmony"] and not inputs["holding_laptop"]:
                out["pickup_laptop"] = True
                out["go_harmony"] = True
            elif inputs["in_harmony"]:
                out["go_columbus"] = True
            else:
                out["go_columbus"] = True
            return out

    sim = Simulator(start_position=Simulator().station.centre("jem"), docked=False, objects={"laptop": "harmony"})
    assert not sim.pickup("laptop")                      # not in the laptop's capsule
    r = run_mission(Fetch(), ENC, sim, {"capsule": "columbus", "holding": ["laptop"]})
    assert r.success and r.final_state.holding == {"laptop"}
    assert [e.kind for e in r.events].count("pickup") == 1
    assert ENC.command_from_outputs({"pickup_laptop": True}) == Command(None, "laptop")


def test_goal_specs():
    from pipeline.sim.simulator import RobotState
    s = RobotState(0.0, (0, 0, 0), (0, 0, 0, 1), "columbus", False, frozenset({"laptop"}))
    assert as_goal("columbus")(s) and not as_goal("jem")(s)
    assert as_goal({"capsule": "columbus", "holding": ["laptop"]})(s)
    assert not as_goal({"holding": ["drill"]})(s)
    with pytest.raises(ValueError):
        as_goal({"room": "columbus"})


def test_save_writes_trajectory_summary_and_plot(tmp_path):
    r = _mission()
    files = r.save(tmp_path / "run")
    assert set(files) == {"trajectory", "summary", "plot"}
    summary = json.loads(files["summary"].read_text())
    assert summary["success"] is True and summary["path"] == list(ROUTE)
    lines = files["trajectory"].read_text().splitlines()
    assert lines[0].startswith("time_s,x_m,y_m,z_m,qx,qy,qz,qw,yaw_rad,capsule")
    assert len(lines) == len(r.trajectory) + 1 and lines[-1].endswith(",columbus")
    assert files["plot"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list((tmp_path / "run").glob("*.tmp"))


def test_save_logs_files_and_metrics_when_an_mlflow_run_is_active(tmp_path, monkeypatch):
    class FakeMlflow:
        def __init__(self):
            self.artifacts, self.metrics = [], {}

        def active_run(self):
            return object()

        def log_artifact(self, path, artifact_path=None):
            self.artifacts.append((artifact_path, path))

        def log_metrics(self, metrics):
            self.metrics.update(metrics)

    fake = FakeMlflow()
    monkeypatch.setitem(__import__("sys").modules, "mlflow", fake)
    r = _mission()
    r.save(tmp_path)
    assert sorted(p.rsplit("/", 1)[-1] for _, p in fake.artifacts) == ["path.png", "summary.json", "trajectory.csv"]
    assert fake.metrics == {"sim_time_s": r.sim_time_s, "wall_time_s": r.wall_time_s, "success": 1.0}


@pytest.mark.slow
def test_save_logs_to_a_real_active_mlflow_run(tmp_path):
    mlflow = pytest.importorskip("mlflow")
    mlflow.set_tracking_uri(f"sqlite:///{tmp_path / 'mlflow.db'}")
    mlflow.set_experiment("sim-test")
    r = _mission()
    with mlflow.start_run() as run:
        r.save(tmp_path / "run")
    logged = mlflow.get_run(run.info.run_id)
    assert logged.data.metrics["success"] == 1.0
    assert logged.data.metrics["sim_time_s"] == pytest.approx(r.sim_time_s)
    names = {a.path for a in mlflow.MlflowClient().list_artifacts(run.info.run_id, "mission")}
    assert names == {"mission/trajectory.csv", "mission/summary.json", "mission/path.png"}


def test_success_is_judged_on_the_true_state_not_on_what_the_controller_believes():
    class Deluded(OneHotEncoding):
        """Reports Columbus as soon as the robot is anywhere but the JEM."""

        def inputs_from_sensors(self, reading):
            inputs = super().inputs_from_sensors(reading)
            if not inputs["in_jem"]:
                inputs = {k: k == "in_columbus" for k in inputs}
            return inputs

    class SettlesWhenItBelievesItArrived(RouteController):
        def step(self, inputs):
            if inputs["in_columbus"]:
                return {name: False for name in self.outputs}   # no command: hover
            return super().step(inputs)

    r = run_mission(SettlesWhenItBelievesItArrived(ROUTE, CAPSULE_IDS), Deluded(CAPSULE_IDS), Simulator(),
                    "columbus", config=ExecutiveConfig(max_idle_steps=3))
    assert not r.success
    assert r.final_state.capsule == "harmony"
    assert r.failure_reason.startswith("stalled")


def test_a_command_to_a_capsule_the_station_lacks_is_reported():
    class Lost(RouteController):
        def step(self, inputs):
            return {"go_mars": True}

    enc = OneHotEncoding(CAPSULE_IDS + ("mars",))
    r = run_mission(Lost(ROUTE, CAPSULE_IDS), enc, Simulator(), "columbus")
    assert not r.success and r.failure_reason.startswith("command_error") and "mars" in r.failure_reason


def test_an_encoding_that_raises_is_reported():
    class Picky(OneHotEncoding):
        def inputs_from_sensors(self, reading):
            raise KeyError("no such sensor")

    r = run_mission(RouteController(ROUTE, CAPSULE_IDS), Picky(CAPSULE_IDS), Simulator(), "columbus")
    assert not r.success and r.failure_reason.startswith("encoding_error") and r.sim_time_s == 0.0


def test_an_arrival_report_the_true_state_contradicts_stops_the_run():
    class Boastful(Simulator):
        def move_to(self, target, timeout_s=None):
            real = super().move_to("jem", timeout_s)   # goes nowhere new, claims the target
            return type(real)("arrived", target, real.start_s, real.end_s, real.expected_s, real.capsule)

    r = run_mission(RouteController(ROUTE, CAPSULE_IDS), ENCODING, Boastful(), "columbus")
    assert not r.success and r.failure_reason.startswith("arrival_mismatch")
    assert r.final_state.capsule == "jem"
