"""The Controller a synthesis returns (pipeline/synthesis/controller.py): the protocol, a run, errors, speed."""

from __future__ import annotations

import time

import pytest

from pipeline.synthesis import Controller, GR1Spec, SynthesisError, load_spec, synthesize
from synth_helpers import FIXTURES

ROBOT = FIXTURES / "robot_3capsules.slugsin"
AT = {c: {f"in_{d}": c == d for d in "abc"} for c in "abc"}


def test_controller_protocol_and_run():
    result = synthesize(load_spec(ROBOT), robotics_init=True, cooperative=True)
    ctl = result.controller
    assert isinstance(ctl, Controller)
    assert ctl.inputs == ("in_a", "in_b", "in_c") and ctl.outputs == ("go_a", "go_b", "go_c")
    out = ctl.reset(AT["a"])
    assert out == {"go_a": True, "go_b": False, "go_c": False}
    visited = []
    where = "a"
    for _ in range(12):
        where = next(c for c in "abc" if out[f"go_{c}"])
        out = ctl.step(AT[where])
        visited.append(where)
        assert sum(out.values()) == 1
    assert "c" in visited and visited.count("a") >= 2  # patrols a <-> c


def test_controller_errors():
    ctl = synthesize(load_spec(ROBOT), robotics_init=True).controller
    with pytest.raises(SynthesisError, match="before reset"):
        ctl.step(AT["a"])
    with pytest.raises(SynthesisError, match=r"violate the environment initial condition \[ENV_INIT\]"):
        ctl.reset(AT["b"])
    with pytest.raises(SynthesisError, match="missing input values for in_c"):
        ctl.reset({"in_a": True, "in_b": False})
    ctl.reset(AT["a"])
    with pytest.raises(SynthesisError, match=r"violate the environment safety assumption \[ENV_TRANS\]"):
        ctl.step(AT["c"])  # commanded go_a: the robot must stay in a


@pytest.mark.perf
def test_robot_spec_is_fast():
    """Paper-size robot spec: solve + strategy well under 5 ms when warm (in process)."""
    spec = load_spec(ROBOT)
    synthesize(spec, robotics_init=True, cooperative=True)
    times = []
    for _ in range(20):
        fresh = GR1Spec(**{k: getattr(spec, k) for k in ("inputs", "outputs", "env_init", "sys_init",
                                                         "env_trans", "sys_trans", "env_liveness",
                                                         "sys_liveness")})
        t = time.perf_counter()
        result = synthesize(fresh, robotics_init=True, cooperative=True)
        times.append(time.perf_counter() - t)
        assert result.realizable
    times.sort()
    assert times[len(times) // 2] < 0.005
