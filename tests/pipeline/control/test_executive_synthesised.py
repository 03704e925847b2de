"""The executive with a real synthesised controller (spec writer + GR(1) synthesis), when they are installed."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.control.executive import run_mission
from pipeline.sim import Simulator

ROOT = Path(__file__).resolve().parents[3]
from pipeline.control import spec as specwriter
synthesis = pytest.importorskip("pipeline.synthesis")
world_module = pytest.importorskip("dcg.world")


@pytest.fixture(scope="module")
def paper_world():
    path = ROOT / "configs" / "worlds" / "paper_full.yaml"
    if not path.exists():
        pytest.skip("paper world not available")
    return world_module.load_world(path)


def _synthesised_mission(world, goal, faults=None):
    spec = specwriter.write_spec(world, goal)
    result = synthesis.synthesize(spec.gr1)
    assert result.realizable
    objects = {o: world.capsule_of(o) for o in spec.pickup}
    sim = Simulator(faults=faults, objects=objects)
    return run_mission(result.controller, spec.encoding, sim, spec.mission_goal(), max_steps=50)


def test_synthesised_controller_flies_jem_to_columbus_like_the_paper(paper_world):
    r = _synthesised_mission(paper_world, specwriter.Goal("navigate", "columbus"))
    assert r.success, r.failure_reason
    assert r.path == ["jem", "harmony", "columbus"]
    assert [m.target for m in r.moves] == ["jem", "harmony", "columbus"]   # JEM centroid first (Fig. 3)


def test_synthesised_pickup_controller_picks_the_laptop_in_the_jem(paper_world):
    r = _synthesised_mission(paper_world, specwriter.Goal("pickup", "laptop"))
    assert r.success, r.failure_reason
    assert "laptop" in r.final_state.holding and r.final_state.capsule == "jem"


def test_synthesised_controller_is_stopped_at_a_closed_hatch(paper_world):
    r = _synthesised_mission(paper_world, specwriter.Goal("navigate", "columbus"),
                             faults={"closed_hatches": [["harmony", "columbus"]]})
    assert not r.success and r.failure_reason.startswith("blocked")
    assert r.final_state.capsule == "harmony"
