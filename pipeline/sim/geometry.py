"""Station geometry: capsules as unions of keep-in boxes, hatches between them.

Frame: the ISS analysis frame of Astrobee's simulator (+x forward, +y
starboard, +z nadir), metres. The numbers live in ``configs/station/iss.yaml``
(derived from Astrobee's keep-in zones by :mod:`pipeline.sim.derive_station`);
this module loads them and answers the geometric questions the simulator asks:

* which capsule a point is in (:meth:`Station.classify`), with a deterministic
  rule where the boxes of two modules overlap at a hatch;
* how far a point is from leaving the keep-in volume
  (:meth:`KeepInVolume.clearance`), so a robot of radius r can be checked.

Region rule. A point inside the boxes of exactly one capsule is in that
capsule. A point inside the boxes of two capsules joined by a hatch (the
overlap zone at the hatch) is in the capsule on its side of the *hatch plane*:
the plane through the hatch centre normal to the hatch axis; a point exactly on
the plane belongs to the capsule on the positive side of the axis. So crossing
the hatch centre is what moves the robot into the next capsule. Any other
overlap (none in the ISS data) goes to the nearest capsule centre, ties to the
capsule listed first. Points in no box are outside (index -1).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from dcg.errors import DCGError
from dcg.readers import load_yaml_file

#: A point in the station's frame: any three numbers (a tuple, a list or a numpy array of shape (3,)).
Point = Sequence[float] | np.ndarray

#: The capsule ids the whole project uses, in the order the station lists them.
CAPSULE_IDS = ("jem", "harmony", "columbus", "us_lab", "node1", "node3", "cupola")
AXIS_NAMES = ("x", "y", "z")
DEFAULT_STATION_PATH = Path(__file__).resolve().parents[2] / "configs" / "station" / "iss.yaml"

#: Distances from a hatch centre, along its axis, tried for the point a leg
#: detours through when the straight leg from a capsule centre to the hatch
#: would bring the robot's collision sphere out of the keep-in volume.
LEG_DETOUR_OFFSETS_M = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0)

# Two boxes whose faces are closer than this count as touching (hatch faces in
# keepin.json meet with a few millimetres of overlap or gap from rounding).
_TOUCH_TOLERANCE_M = 1e-6


class StationError(DCGError):
    """A station file that is missing, malformed or inconsistent."""


@dataclass(frozen=True)
class Box:
    """An axis-aligned box [lo, hi] (closed), metres."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    @classmethod
    def from_bounds(cls, bounds: Sequence[float]) -> Box:
        """From keepin.json's order ``[xmin, ymin, zmin, xmax, ymax, zmax]``."""
        if len(bounds) != 6:
            raise StationError(f"a box needs 6 numbers [xmin, ymin, zmin, xmax, ymax, zmax], got {list(bounds)}")
        lo = tuple(_number(v) for v in bounds[:3])
        hi = tuple(_number(v) for v in bounds[3:])
        if any(h <= l for l, h in zip(lo, hi)):
            raise StationError(f"box {list(bounds)} has a max not above its min")
        return cls(lo, hi)  # type: ignore[arg-type]

    @property
    def bounds(self) -> list[float]:
        return [*self.lo, *self.hi]

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Which of the (N, 3) points lie in the closed box."""
        p = np.asarray(points, dtype=float)
        inside: np.ndarray = np.all((p >= self.lo) & (p <= self.hi), axis=-1)
        return inside

    def intersection(self, other: Box, tolerance: float = _TOUCH_TOLERANCE_M) -> tuple[np.ndarray, np.ndarray] | None:
        """The overlap [lo, hi] of two boxes (possibly flat when faces touch), or None."""
        lo = np.maximum(self.lo, other.lo)
        hi = np.minimum(self.hi, other.hi)
        if np.any(hi < lo - tolerance):
            return None
        return lo, np.maximum(hi, lo)


@dataclass(frozen=True)
class Capsule:
    """A station module: the union of its keep-in boxes, and its centre (a waypoint)."""

    id: str
    name: str
    boxes: tuple[Box, ...]
    centre: tuple[float, float, float]


@dataclass(frozen=True)
class Hatch:
    """The passage between two adjacent capsules.

    ``centre`` is the centre of the region where the two capsules' boxes
    overlap or touch; ``axis`` (0, 1, 2 for x, y, z) is the direction one
    crosses it in, and ``positive`` the capsule on the +axis side.
    """

    a: str
    b: str
    centre: tuple[float, float, float]
    axis: int
    positive: str

    @property
    def capsules(self) -> frozenset[str]:
        return frozenset((self.a, self.b))

    @property
    def negative(self) -> str:
        return self.b if self.positive == self.a else self.a

    @property
    def name(self) -> str:
        return f"{self.a}-{self.b}"

    def other(self, capsule: str) -> str:
        if capsule not in (self.a, self.b):
            raise ValueError(f"hatch {self.name} does not open into {capsule!r}")
        return self.b if capsule == self.a else self.a

    def side_of(self, points: np.ndarray) -> np.ndarray:
        """For each point, whether it is on the positive capsule's side of the hatch plane (on it counts)."""
        return np.asarray(points, dtype=float)[..., self.axis] >= self.centre[self.axis]


@dataclass(frozen=True)
class Dock:
    """Astrobee's dock and the docked start pose (berth 1) with its undock approach point."""

    position: tuple[float, float, float]
    start: tuple[float, float, float]
    approach: tuple[float, float, float]


def union_centroid(boxes: Sequence[Box]) -> tuple[np.ndarray, float]:
    """Volume centroid and volume of a union of (possibly overlapping) boxes.

    Exact: the box faces cut space into a rectilinear grid of cells, each wholly
    inside or outside the union, so overlaps are counted once.
    """
    cells = _CellGrid([b for b in boxes])
    inside = cells.inside
    volume = cells.volumes[inside]
    centres = cells.centres[inside]
    total = float(volume.sum())
    return (centres * volume[:, None]).sum(axis=0) / total, total


def derive_hatches(capsules: Mapping[str, Sequence[Box]]) -> list[Hatch]:
    """Hatches between every pair of capsules whose boxes overlap or touch.

    The hatch centre is the centre of the bounding box of all pairwise box
    intersections of the two capsules. The axis is the one along which one
    capsule extends beyond the overlap on one side only and the other capsule
    on the other side only (the direction you pass through the hatch).
    """
    ids = list(capsules)
    extents = {c: (np.min([b.lo for b in capsules[c]], axis=0), np.max([b.hi for b in capsules[c]], axis=0))
               for c in ids}
    centres = {c: union_centroid(capsules[c])[0] for c in ids}
    hatches: list[Hatch] = []
    for i, a in enumerate(ids):
        for b in ids[i + 1:]:
            overlaps = [o for ba in capsules[a] for bb in capsules[b] if (o := ba.intersection(bb)) is not None]
            if not overlaps:
                continue
            lo = np.min([o[0] for o in overlaps], axis=0)
            hi = np.max([o[1] for o in overlaps], axis=0)
            axis, positive = _hatch_axis(a, b, lo, hi, extents, centres)
            hatches.append(Hatch(a, b, tuple(float(v) for v in (lo + hi) / 2), axis, positive))  # type: ignore[arg-type]
    return hatches


def _hatch_axis(a: str, b: str, lo: np.ndarray, hi: np.ndarray,
                extents: Mapping[str, tuple[np.ndarray, np.ndarray]],
                centres: Mapping[str, np.ndarray]) -> tuple[int, str]:
    tol = 1e-3
    candidates: list[tuple[float, int, str]] = []
    for k in range(3):
        below = {c: extents[c][0][k] < lo[k] - tol for c in (a, b)}
        above = {c: extents[c][1][k] > hi[k] + tol for c in (a, b)}
        separation = abs(centres[b][k] - centres[a][k])
        if below[a] and not above[a] and above[b] and not below[b]:
            candidates.append((separation, k, b))
        elif below[b] and not above[b] and above[a] and not below[a]:
            candidates.append((separation, k, a))
    if candidates:
        _, k, positive = max(candidates)
        return k, positive
    # No clean separating axis: cross along the largest centre offset.
    k = int(np.argmax(np.abs(centres[b] - centres[a])))
    return k, b if centres[b][k] >= centres[a][k] else a


class _CellGrid:
    """The rectilinear cells cut by the faces of a set of boxes (plus a margin layer)."""

    def __init__(self, boxes: Sequence[Box], margin: float = 0.0):
        lo = np.array([b.lo for b in boxes])
        hi = np.array([b.hi for b in boxes])
        self.edges = []
        for k in range(3):
            coords = np.unique(np.concatenate([lo[:, k], hi[:, k]]))
            if margin > 0:
                coords = np.concatenate([[coords[0] - margin], coords, [coords[-1] + margin]])
            self.edges.append(coords)
        mids = [(e[1:] + e[:-1]) / 2 for e in self.edges]
        grid = np.stack(np.meshgrid(*mids, indexing="ij"), axis=-1)
        self.shape = grid.shape[:3]
        self.centres = grid.reshape(-1, 3)
        widths = [np.diff(e) for e in self.edges]
        self.volumes = np.einsum("i,j,k->ijk", *widths).reshape(-1)
        inside = np.zeros(len(self.centres), dtype=bool)
        for b in boxes:
            inside |= b.contains(self.centres)
        self.inside = inside

    def cell_bounds(self, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        idx = np.argwhere(mask.reshape(self.shape))
        lo = np.stack([self.edges[k][idx[:, k]] for k in range(3)], axis=1)
        hi = np.stack([self.edges[k][idx[:, k] + 1] for k in range(3)], axis=1)
        return lo, hi


def _dilate_cube(mask: np.ndarray) -> np.ndarray:
    """Cells within one step (faces, edges, corners: the 3x3x3 cube) of a true cell.

    The cube is separable, so three one-axis dilations do it (and spare the
    simulator scipy's import time).
    """
    out = mask.copy()
    for axis in range(out.ndim):
        grown = out.copy()
        lead = [slice(None)] * out.ndim
        trail = [slice(None)] * out.ndim
        lead[axis], trail[axis] = slice(1, None), slice(None, -1)
        grown[tuple(lead)] |= out[tuple(trail)]
        grown[tuple(trail)] |= out[tuple(lead)]
        out = grown
    return out


class KeepInVolume:
    """The free-flight volume (union of all keep-in boxes) and exact clearance queries.

    Clearance of a point = its distance to the nearest point outside the union
    (0 outside). The nearest outside point lies on a cell that is outside the
    union but touches an inside cell, so only those "wall cells" are searched.
    """

    def __init__(self, boxes: Sequence[Box]):
        self.boxes = tuple(boxes)
        self._lo = np.array([b.lo for b in boxes])
        self._hi = np.array([b.hi for b in boxes])
        grid = _CellGrid(boxes, margin=1.0)
        inside = grid.inside.reshape(grid.shape)
        touching = _dilate_cube(inside)
        self.wall_lo, self.wall_hi = grid.cell_bounds(touching & ~inside)

    def _walls_near(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        near = np.all((self.wall_lo <= hi) & (self.wall_hi >= lo), axis=1)
        return self.wall_lo[near], self.wall_hi[near]

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Which of the (N, 3) points are inside some keep-in box."""
        p = np.asarray(points, dtype=float).reshape(-1, 1, 3)
        inside: np.ndarray = np.any(np.all((p >= self._lo) & (p <= self._hi), axis=-1), axis=1)
        return inside

    def clearance(self, points: np.ndarray, cap: float = 1.0, chunk: int = 128) -> np.ndarray:
        """Distance from each point to the outside of the keep-in volume, capped at ``cap``.

        Exact up to the cap (0 for points outside). Points are processed in
        consecutive chunks so each chunk only meets the wall cells near it.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(p) > 1:   # trajectories repeat a point while rotating in place: compute it once
            fresh = np.concatenate([[True], np.any(p[1:] != p[:-1], axis=1)])
            if not fresh.all():
                repeated: np.ndarray = self.clearance(p[fresh], cap, chunk)[np.cumsum(fresh) - 1]
                return repeated
        out = np.full(len(p), float(cap))
        if len(p) == 0:
            return out
        wall_lo, wall_hi = self._walls_near(p.min(axis=0) - cap, p.max(axis=0) + cap)
        for start in range(0, len(p), chunk):
            block = p[start:start + chunk]
            near = np.all((wall_lo <= block.max(axis=0) + cap) & (wall_hi >= block.min(axis=0) - cap), axis=1)
            if not near.any():
                continue
            lo, hi = wall_lo[near], wall_hi[near]
            gap = np.maximum(np.maximum(lo - block[:, None, :], block[:, None, :] - hi), 0.0)
            out[start:start + chunk] = np.minimum(np.sqrt((gap * gap).sum(axis=-1)).min(axis=1), cap)
        out[~self.contains(p)] = 0.0
        return out


@dataclass(frozen=True)
class Station:
    """The ISS as the simulator sees it: capsules, hatches, dock."""

    name: str
    capsules: Mapping[str, Capsule]
    hatches: tuple[Hatch, ...]
    dock: Dock
    collision_radius: float

    @property
    def capsule_ids(self) -> tuple[str, ...]:
        return tuple(self.capsules)

    @cached_property
    def keep_in(self) -> KeepInVolume:
        return KeepInVolume([b for c in self.capsules.values() for b in c.boxes])

    @cached_property
    def _membership_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        lo = np.array([b.lo for c in self.capsules.values() for b in c.boxes])
        hi = np.array([b.hi for c in self.capsules.values() for b in c.boxes])
        owner = np.array([i for i, c in enumerate(self.capsules.values()) for _ in c.boxes])
        return lo, hi, owner

    @cached_property
    def centres(self) -> np.ndarray:
        return np.array([c.centre for c in self.capsules.values()])

    def centre(self, capsule: str) -> np.ndarray:
        return np.array(self.capsules[capsule].centre)

    def hatch_between(self, a: str, b: str) -> Hatch | None:
        for h in self.hatches:
            if h.capsules == {a, b}:
                return h
        return None

    def neighbours(self, capsule: str) -> tuple[str, ...]:
        return tuple(h.other(capsule) for h in self.hatches if capsule in h.capsules)

    @cached_property
    def _membership_grid(self) -> tuple[list[np.ndarray], np.ndarray]:
        # Cells cut by all box faces are wholly inside or outside each box, so a
        # point's membership is its cell's: a table lookup instead of a test per box.
        boxes = [b for c in self.capsules.values() for b in c.boxes]
        grid = _CellGrid(boxes)
        _, _, owner = self._membership_boxes
        table = np.zeros((len(grid.centres), len(self.capsules)), dtype=bool)
        for b, i in zip(boxes, owner):
            table[:, i] |= b.contains(grid.centres)
        return grid.edges, table.reshape(*grid.shape, len(self.capsules))

    def membership(self, points: np.ndarray) -> np.ndarray:
        """(N, capsules) bool: which capsules' (closed) boxes contain each point."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        edges, table = self._membership_grid
        index, in_range, on_face = [], np.ones(len(p), dtype=bool), np.zeros(len(p), dtype=bool)
        for k in range(3):
            i = np.searchsorted(edges[k], p[:, k], side="right") - 1   # edges[i] <= p < edges[i + 1]
            in_range &= (i >= 0) & (i < len(edges[k]) - 1)
            on_face |= edges[k][np.clip(i, 0, len(edges[k]) - 1)] == p[:, k]
            index.append(np.clip(i, 0, len(edges[k]) - 2))
        member = table[index[0], index[1], index[2]] & in_range[:, None]
        if on_face.any():   # a point on a face belongs to every box that face bounds: test those directly
            member[on_face] = self._membership_by_box(p[on_face])
        return member

    def _membership_by_box(self, p: np.ndarray) -> np.ndarray:
        lo, hi, owner = self._membership_boxes
        in_box = np.all((p[:, None, :] >= lo) & (p[:, None, :] <= hi), axis=-1)
        owner_matrix = owner[:, None] == np.arange(len(self.capsules))[None, :]
        member: np.ndarray = (in_box.astype(np.uint8) @ owner_matrix.astype(np.uint8)) > 0
        return member

    def classify(self, points: np.ndarray) -> np.ndarray:
        """Index (into :attr:`capsule_ids`) of the capsule each point is in; -1 outside."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        member = self.membership(p)
        count = member.sum(axis=1)
        result = np.where(count == 1, np.argmax(member, axis=1), -1)
        unresolved = count >= 2
        index = {c: i for i, c in enumerate(self.capsules)}
        for h in self.hatches:
            ia, ib = index[h.a], index[h.b]
            at_hatch = unresolved & (count == 2) & member[:, ia] & member[:, ib]
            if at_hatch.any():
                positive = h.side_of(p[at_hatch])
                result[at_hatch] = np.where(positive, index[h.positive], index[h.negative])
                unresolved &= ~at_hatch
        if unresolved.any():
            d = np.linalg.norm(p[unresolved, None, :] - self.centres[None], axis=-1)
            d[~member[unresolved]] = np.inf
            result[unresolved] = np.argmin(d, axis=1)  # argmin takes the first of equal distances
        return result

    def capsule_of(self, point: Point) -> str | None:
        """The capsule a single point is in, or None outside the station."""
        i = int(self.classify(np.asarray(point, dtype=float)[None])[0])
        return None if i < 0 else self.capsule_ids[i]

    def nearest_capsule(self, point: Point) -> str:
        """The capsule whose boxes are nearest to a point (for points just outside the station)."""
        p = np.asarray(point, dtype=float)
        lo, hi, owner = self._membership_boxes
        gap = np.maximum(np.maximum(lo - p, p - hi), 0.0)
        return self.capsule_ids[int(owner[np.argmin(np.linalg.norm(gap, axis=1))])]

    # ---- routing ---------------------------------------------------------

    def segment_clear(self, a: Point, b: Point, radius: float | None = None,
                      step: float = 0.01) -> bool:
        """Whether a sphere (default: the collision radius) moved along a -> b stays in the keep-in.

        Checked every ``step`` metres; clearance is 1-Lipschitz, so between
        checks it is at most step/2 lower.
        """
        r = self.collision_radius if radius is None else radius
        pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        n = max(2, int(np.ceil(np.linalg.norm(pb - pa) / step)) + 1)
        pts = pa + (pb - pa) * np.linspace(0.0, 1.0, n)[:, None]
        return bool(self.keep_in.clearance(pts, cap=r + 0.01).min() >= r)

    @cached_property
    def _legs(self) -> dict[tuple[str, str], tuple[np.ndarray, ...]]:
        return {}

    def leg_to_hatch(self, capsule: str, hatch: Hatch) -> list[np.ndarray]:
        """Waypoints from ``capsule``'s centre to the hatch centre (the last one).

        The straight leg when the collision sphere stays inside the keep-in;
        otherwise via the nearest point on the hatch axis, on the capsule's
        side, from which both sub-legs are clear (entering the hatch square on).
        """
        key = (capsule, hatch.name)
        if key not in self._legs:
            self._legs[key] = tuple(self._derive_leg(capsule, hatch))
        return [p.copy() for p in self._legs[key]]

    def path_to_centre(self, capsule: str, point: Point) -> list[np.ndarray]:
        """Waypoints from a point in ``capsule`` to its centre (the last one) that keep the robot inside.

        Straight when clear; otherwise (e.g. stopped near a hatch) it joins
        the nearest clear point of one of the capsule's hatch legs and
        follows that leg back, choosing the shortest such path.
        """
        p, centre = np.asarray(point, dtype=float), self.centre(capsule)
        if self.segment_clear(p, centre):
            return [centre]
        best: tuple[float, list[np.ndarray]] | None = None
        for hatch in self.hatches:
            if capsule not in hatch.capsules:
                continue
            leg = [centre] + self.leg_to_hatch(capsule, hatch)
            for k in range(1, len(leg)):
                if not self.segment_clear(p, leg[k]):
                    continue
                back = leg[k::-1]   # leg[k], ..., centre
                length = float(np.linalg.norm(leg[k] - p)) + sum(
                    float(np.linalg.norm(a - b)) for a, b in zip(back[:-1], back[1:]))
                if best is None or length < best[0]:
                    best = (length, back)
        if best is None:
            raise StationError(f"no clear path from {tuple(np.round(p, 3))} to the centre of {capsule}")
        return [q.copy() for q in best[1]]

    def _derive_leg(self, capsule: str, hatch: Hatch) -> list[np.ndarray]:
        centre, h = self.centre(capsule), np.array(hatch.centre)
        if self.segment_clear(centre, h):
            return [h]
        sign = 1.0 if capsule == hatch.positive else -1.0
        for offset in LEG_DETOUR_OFFSETS_M:
            via = h.copy()
            via[hatch.axis] += sign * offset
            if self.capsule_of(via) == capsule and self.segment_clear(centre, via) and self.segment_clear(via, h):
                return [via, h]
        raise StationError(f"no clear leg from the centre of {capsule} to hatch {hatch.name} "
                           f"for a robot of radius {self.collision_radius} m")

    # ---- loading ---------------------------------------------------------

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], source: str = "<station>") -> Station:
        """The station of a parsed station file (``data`` as YAML gives it: checked here, each
        problem a :class:`StationError` naming ``source``)."""
        if not isinstance(data, Mapping):
            raise StationError(f"{source}: a station file is a mapping with capsules, hatches, dock "
                               f"and collision_radius, got {type(data).__name__}")
        try:
            capsules = {}
            for cid, entry in data["capsules"].items():
                boxes = tuple(Box.from_bounds(b) for b in entry["boxes"])
                capsules[cid] = Capsule(cid, str(entry.get("name", cid)), boxes, _vec3(entry["centre"]))
            axis_index = {n: i for i, n in enumerate(AXIS_NAMES)}
            hatches = []
            for entry in data["hatches"]:
                a, b = entry["between"]
                for c in (a, b, entry["positive"]):
                    if c not in capsules:
                        raise StationError(f"{source}: hatch {a}-{b} names unknown capsule {c!r}")
                hatches.append(Hatch(a, b, _vec3(entry["centre"]), axis_index[entry["axis"]], entry["positive"]))
            dock_entry = data["dock"]
            dock = Dock(_vec3(dock_entry["position"]), _vec3(dock_entry["start"]), _vec3(dock_entry["approach"]))
            radius = _number(data["collision_radius"])
            if radius <= 0:
                raise ValueError(f"collision_radius must be positive, got {radius}")
            return cls(str(data.get("name", "station")), capsules, tuple(hatches), dock, radius)
        except StationError as e:
            if str(e).startswith(source):
                raise
            raise StationError(f"{source}: {e}") from None
        except KeyError as e:
            raise StationError(f"{source}: malformed station data: missing key {e}") from None
        except (TypeError, ValueError, AttributeError) as e:
            raise StationError(f"{source}: malformed station data ({type(e).__name__}: {e})") from None


def _number(value: object) -> float:
    """A finite number from a station file (``True``, text, NaN and infinity refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise ValueError(f"expected a finite number, got {value!r}")
    return float(value)


def _vec3(values: Iterable[float]) -> tuple[float, float, float]:
    v = tuple(_number(x) for x in values)
    if len(v) != 3:
        raise ValueError(f"expected 3 coordinates, got {v}")
    return v


_STATION_CACHE: dict[Path, Station] = {}


def load_station(path: str | Path | None = None) -> Station:
    """Load a station YAML (default: ``configs/station/iss.yaml``); cached per path."""
    p = Path(path) if path is not None else DEFAULT_STATION_PATH
    key = p.resolve()
    if key not in _STATION_CACHE:
        data = load_yaml_file(p, what="station", error=StationError)
        _STATION_CACHE[key] = Station.from_mapping(data, source=str(p))
    return _STATION_CACHE[key]
