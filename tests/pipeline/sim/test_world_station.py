"""pipeline.sim.derive_station.station_from_world: a flyable station from any world file."""

from __future__ import annotations

import pytest

from dcg.world import world_from_dict
from pipeline.control.executive import RouteController, run_mission
from pipeline.control.spec.encoding import OneHotEncoding
from pipeline.sim import Simulator
from pipeline.sim.derive_station import DEFAULT_CAPSULE_SIZE_M, WorldGeometryError, station_from_world


def _world(capsules, connections, robot_in=None, robot_at=None):
    objects = [{"id": cid, "type": "capsule", "position": list(pos), **({"size": list(size)} if size else {})}
               for cid, pos, size in capsules]
    robot = {"id": "robot", "type": "robot", "in": robot_in or capsules[0][0]}
    if robot_at is not None:
        robot["position"] = list(robot_at)
    return world_from_dict({"name": "t", "objects": objects + [robot], "connections": [list(c) for c in connections]})


RING = [("a", (0, 0, 0), None), ("b", (6, 0, 0), None), ("c", (6, 6, 0), None), ("d", (0, 6, 0), None)]
RING_EDGES = [("a", "b"), ("b", "c"), ("c", "d"), ("d", "a")]


def test_each_connection_is_a_hatch_and_the_ring_flies_both_ways():
    st = station_from_world(_world(RING, RING_EDGES))
    assert set(st.capsule_ids) == {"a", "b", "c", "d"}
    assert {h.capsules for h in st.hatches} == {frozenset(e) for e in RING_EDGES}
    assert st.hatch_between("a", "b").centre == pytest.approx((3.0, 0.0, 0.0))
    assert st.hatch_between("a", "c") is None
    for route in (["a", "b", "c", "d"], ["a", "d", "c"]):
        sim = Simulator(st, start_position=st.centre("a"), docked=False)
        r = run_mission(RouteController(route, st.capsule_ids), OneHotEncoding(st.capsule_ids), sim, route[-1],
                        max_steps=20)
        assert r.success, r.failure_reason
        assert r.path == route


def test_boxes_that_meet_get_a_hatch_where_they_meet():
    st = station_from_world(_world([("a", (0, 0, 0), (4, 2, 2)), ("b", (3, 0, 0), (2, 2, 2))], [("a", "b")]))
    h = st.hatch_between("a", "b")
    assert h.centre == pytest.approx((2.0, 0.0, 0.0)) and h.positive == "b"
    assert all(len(c.boxes) == 1 for c in st.capsules.values())   # no corridor
    sim = Simulator(st, start_position=st.centre("a"), docked=False)
    assert sim.move_to("b").ok and sim.state.capsule == "b"


def test_default_size_and_robot_start():
    st = station_from_world(_world(RING, RING_EDGES, robot_in="b", robot_at=(6.3, 0.2, 0.0)))
    box = st.capsules["a"].boxes[0]
    assert tuple(h - l for l, h in zip(box.lo, box.hi)) == pytest.approx(DEFAULT_CAPSULE_SIZE_M)
    assert st.dock.start == pytest.approx((6.3, 0.2, 0.0)) and st.capsule_of(st.dock.start) == "b"
    st2 = station_from_world(_world(RING, RING_EDGES, robot_in="b", robot_at=(7.2, 0.0, 0.0)))  # too near a wall
    assert st2.dock.start == pytest.approx((6.0, 0.0, 0.0))


@pytest.mark.parametrize("capsules,edges,words", [
    ([("a", (0, 0, 0), None), ("b", (1, 0, 0), None)], [], "capsules a and b collide"),
    ([("a", (0, 0, 0), (4, 4, 4)), ("b", (1, 0, 0), None)], [("a", "b")], "capsules a and b collide"),
    ([("a", (0, 0, 0), None), ("b", (6, 6, 0), None)], [("a", "b")], "between a and b cannot be flown"),
    ([("a", (0, 0, 0), None), ("b", (6, 2.2, 0), None)], [("a", "b")], "do not face each other"),
    ([("a", (0, 0, 0), None), ("m", (5, 0, 0), None), ("b", (10, 0, 0), None)], [("a", "b")],
     "passes through capsule m"),
    ([("a", (0, 0, 0), (0.5, 2, 2)), ("b", (6, 0, 0), None)], [("a", "b")], "a is too small"),
])
def test_worlds_that_cannot_be_flown_name_the_capsules(capsules, edges, words):
    with pytest.raises(WorldGeometryError, match=words):
        station_from_world(_world(capsules, edges))


def test_a_capsule_without_a_position_is_named():
    w = world_from_dict({"name": "t", "objects": [{"id": "a", "type": "capsule", "position": [0, 0, 0]},
                                                  {"id": "b", "type": "capsule"},
                                                  {"id": "r", "type": "robot", "in": "a"}]})
    with pytest.raises(WorldGeometryError, match="b have no position"):
        station_from_world(w)


def test_a_world_may_name_its_station_file(tmp_path):
    from pipeline.control.session import station_for
    from pipeline.sim.geometry import DEFAULT_STATION_PATH

    (tmp_path / "w.yaml").write_text(
        f"name: named\nstation: {DEFAULT_STATION_PATH}\nobjects:\n"
        "  - {id: jem, type: capsule, position: [10.93, -7.295, 4.851]}\n  - {id: r, type: robot, in: jem}\n")
    from dcg.world import load_world
    w = load_world(tmp_path / "w.yaml")
    assert w.station == str(DEFAULT_STATION_PATH) and station_for(w).name == "iss"
    w.save(tmp_path / "again.yaml")
    assert load_world(tmp_path / "again.yaml").station == w.station
