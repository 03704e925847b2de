"""Station geometry: the committed YAML, region membership at and between hatches, keep-in clearance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pipeline.sim.geometry import CAPSULE_IDS, Box, derive_hatches, load_station, union_centroid

EXPECTED_HATCHES = {frozenset(p) for p in [("jem", "harmony"), ("harmony", "columbus"), ("harmony", "us_lab"),
                                           ("us_lab", "node1"), ("node1", "node3"), ("node3", "cupola")]}


@pytest.fixture(scope="module")
def station():
    return load_station()


def test_station_has_the_project_capsules_and_the_six_hatches(station):
    assert station.capsule_ids == CAPSULE_IDS
    assert {h.capsules for h in station.hatches} == EXPECTED_HATCHES
    assert sum(len(c.boxes) for c in station.capsules.values()) == 26


def test_yaml_centres_and_hatches_match_a_fresh_derivation_from_its_boxes(station):
    for c in station.capsules.values():
        centre, volume = union_centroid(c.boxes)
        assert np.allclose(centre, c.centre, atol=1e-6), c.id
        assert volume > 1.0
    derived = {h.capsules: h for h in derive_hatches({c.id: c.boxes for c in station.capsules.values()})}
    for h in station.hatches:
        d = derived[h.capsules]
        assert np.allclose(d.centre, h.centre, atol=1e-6)
        assert (d.axis, d.positive) == (h.axis, h.positive)


def test_yaml_boxes_are_astrobees_keepin_boxes(station, reference):
    KEEPIN_JSON = reference("astrobee", "keepin.json")
    sequence = json.loads(KEEPIN_JSON.read_text())["sequence"]
    ours = sorted(b.bounds for c in station.capsules.values() for b in c.boxes)
    assert np.allclose(ours, sorted(sequence), atol=1e-6)


def test_union_centroid_counts_overlaps_once():
    a = Box((0, 0, 0), (2, 1, 1))
    b = Box((1, 0, 0), (3, 1, 1))   # overlaps a in [1, 2]
    centre, volume = union_centroid([a, b])
    assert volume == pytest.approx(3.0)
    assert np.allclose(centre, [1.5, 0.5, 0.5])


def test_hatch_axes_point_from_one_capsule_into_the_other(station):
    axes = {h.capsules: ("xyz"[h.axis], h.positive) for h in station.hatches}
    assert axes[frozenset(("jem", "harmony"))] == ("y", "harmony")       # JEM is to port of Harmony
    assert axes[frozenset(("harmony", "columbus"))] == ("y", "columbus")  # Columbus to starboard
    assert axes[frozenset(("harmony", "us_lab"))] == ("x", "harmony")     # Harmony forward of the Lab
    assert axes[frozenset(("node3", "cupola"))] == ("z", "cupola")        # Cupola is nadir of Node 3


def test_each_capsule_centre_is_in_its_capsule(station):
    for cid in CAPSULE_IDS:
        assert station.capsule_of(station.centre(cid)) == cid


@pytest.mark.parametrize("point,capsule", [
    ((11.0, -9.0, 4.8), "jem"), ((8.5, 0.0, 4.8), "harmony"), ((10.9, 6.0, 4.8), "columbus"),
    ((2.0, 0.0, 4.8), "us_lab"), ((-6.0, 0.0, 4.8), "node1"), ((-4.5, -4.5, 4.8), "node3"),
    ((-4.45, -6.8, 7.6), "cupola"),
])
def test_points_inside_one_module_only(station, point, capsule):
    assert station.membership(np.array([point])).sum() == 1
    assert station.capsule_of(point) == capsule


def test_overlap_zone_at_a_hatch_is_split_by_the_hatch_plane(station):
    for h in station.hatches:
        axis = np.eye(3)[h.axis]
        centre = np.array(h.centre)
        before, after = centre - 0.02 * axis, centre + 0.02 * axis   # inside the thinnest overlap (7 cm)
        assert station.membership(np.array([before, after])).sum(axis=1).tolist() == [2, 2], h.name
        assert station.capsule_of(before) == h.negative
        assert station.capsule_of(after) == h.positive
        assert station.capsule_of(centre) == h.positive   # on the plane: the positive side, by rule


def test_every_point_in_the_keep_in_is_in_exactly_one_capsule_whose_box_contains_it(station):
    rng = np.random.default_rng(0)
    lo = np.min([b.lo for c in station.capsules.values() for b in c.boxes], axis=0)
    hi = np.max([b.hi for c in station.capsules.values() for b in c.boxes], axis=0)
    pts = rng.uniform(lo, hi, size=(20000, 3))
    inside = station.keep_in.contains(pts)
    labels = station.classify(pts)
    member = station.membership(pts)
    assert np.all((labels >= 0) == inside)
    assert np.all(member[inside, labels[inside]])
    assert inside.sum() > 1000


@pytest.mark.parametrize("point", [(0.0, 5.0, 4.8), (11.0, -1.0, 2.0), (20.0, 0.0, 4.8), (2.0, 0.0, 6.5)])
def test_points_outside_every_box_are_in_no_capsule(station, point):
    assert station.capsule_of(point) is None
    assert station.keep_in.clearance(np.array([point]))[0] == 0.0


def test_clearance_is_the_distance_to_the_nearest_wall(station):
    # US Lab main box: y from -1.0449 to 1.0852, z from 3.7925 to 5.9157, long in x.
    p = np.array([[2.0, 0.0, 4.8], [2.0, 0.9, 4.8], [2.0, 0.0, 5.8]])
    c = station.keep_in.clearance(p, cap=5.0)
    assert c[0] == pytest.approx(min(1.0449, 1.0852, 4.8 - 3.7925, 5.9157 - 4.8), abs=1e-4)
    assert c[1] == pytest.approx(1.0852 - 0.9, abs=1e-4)
    assert c[2] == pytest.approx(5.9157 - 5.8, abs=1e-4)


def test_clearance_never_exceeds_the_distance_to_sampled_outside_points(station):
    # Brute force: for points in the station, no outside point may be closer than the clearance.
    rng = np.random.default_rng(1)
    pts = np.array([station.centre(c) for c in CAPSULE_IDS] + [h.centre for h in station.hatches])
    c = station.keep_in.clearance(pts, cap=3.0)
    dirs = rng.normal(size=(4000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    for p, cp in zip(pts, c):
        probe = p + dirs * (cp - 1e-6)
        assert station.keep_in.contains(probe).all()    # the open ball of that radius is inside
        further = p + dirs * (cp + 0.02)
        assert not station.keep_in.contains(further).all() or cp == 3.0


def test_segment_clear_detects_a_leg_that_clips_a_corner(station):
    # The straight line from the docked start to the JEM centre passes 0.19 m from the
    # JEM's aft corner at y = -9.24 (box 7 is wider than box 6): fine for a point, not for the robot.
    start, jem = station.dock.start, station.centre("jem")
    assert station.segment_clear(start, jem, radius=0.0)
    assert not station.segment_clear(start, jem)
    assert station.segment_clear(station.dock.approach, jem)


def test_legs_to_hatches_keep_the_robot_inside(station):
    for h in station.hatches:
        for c in (h.a, h.b):
            leg = station.leg_to_hatch(c, h)
            assert np.allclose(leg[-1], h.centre)
            points = [station.centre(c)] + leg
            for a, b in zip(points[:-1], points[1:]):
                assert station.segment_clear(a, b)


def test_grid_membership_matches_a_test_against_every_box_including_points_on_faces(station):
    rng = np.random.default_rng(2)
    boxes = [b for c in station.capsules.values() for b in c.boxes]
    lo = np.min([b.lo for b in boxes], axis=0) - 0.5
    hi = np.max([b.hi for b in boxes], axis=0) + 0.5
    pts = [rng.uniform(lo, hi, size=(5000, 3))]
    for b in boxes:   # corners and face centres: on the faces the cell table cannot decide alone
        pts.append(np.array([b.lo, b.hi, [b.lo[0], *(np.add(b.lo[1:], b.hi[1:]) / 2)]]))
    pts = np.vstack(pts)
    assert np.array_equal(station.membership(pts), station._membership_by_box(pts))


def test_committed_station_yaml_is_exactly_what_the_derivation_writes(reference):
    KEEPIN_JSON = reference("astrobee", "keepin.json")
    from pipeline.sim.derive_station import station_yaml
    from pipeline.sim.geometry import DEFAULT_STATION_PATH

    assert station_yaml(json.loads(KEEPIN_JSON.read_text()), KEEPIN_JSON.name) == DEFAULT_STATION_PATH.read_text()


def test_malformed_station_data_is_a_station_error(tmp_path):
    from pipeline.sim.geometry import StationError

    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ncapsules: {a: {boxes: [[0, 0, 0, 1, 1]], centre: [0, 0, 0]}}\n")
    with pytest.raises(StationError, match="6 numbers"):
        load_station(bad)
    bad.write_text("name: x\ncapsules: {}\n")
    with pytest.raises(StationError, match="malformed"):
        load_station(bad)
    with pytest.raises(StationError, match="cannot read"):
        load_station(tmp_path / "missing.yaml")


def test_cube_dilation_matches_the_27_neighbourhood():
    from pipeline.sim.geometry import _dilate_cube

    rng = np.random.default_rng(3)
    mask = rng.random((9, 8, 7)) > 0.93
    padded = np.pad(mask, 1)
    expected = np.zeros_like(mask)
    for dx in range(3):
        for dy in range(3):
            for dz in range(3):
                expected |= padded[dx:dx + 9, dy:dy + 8, dz:dz + 7]
    assert np.array_equal(_dilate_cube(mask), expected)
