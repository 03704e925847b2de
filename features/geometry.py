"""Spatial and topological relations between world objects, as boolean tables.

Positions come from :meth:`dcg.world.World.positions` in the robot-centred
(front, left, up) frame, so "left" means the same whatever axes a world file
uses. Definitions (x stands in relation r to the reference y):

* ``front/back/left/right/above/below``: the displacement x - y is largest
  along that axis (dominant axis) and points in that direction. Dominant axis
  rather than "any positive component" because people say "the drill to the
  left of the laptop" for a drill mostly to its left, not for one that is a
  little left and far ahead.
* ``near``: x is within ``NEAR_FACTOR`` times the distance from y to the
  nearest object of x's type: relative, so it works for tabletops and for
  modules metres apart alike, and per type, so clutter of other objects
  around y does not make "the drill next to the laptop" false.
* ``inside``: y is on x's containment chain (its container, the capsule that
  holds the container...), from ``in:`` in the world file.
* ``connected``: x and y are capsules joined by a hatch.

``best[r, x, y]``: x satisfies r with respect to y more than any other object
of x's type ("the leftmost drill"); ``nearest`` / ``farthest`` rank distances
to y among objects of x's type. Objects without a position satisfy no
geometric relation. The tables are n_objects x n_objects per relation:
computed once per world, a few hundred kilobytes for a hundred objects.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcg.world import World

#: (axis in the (front, left, up) frame, sign) of each directional relation.
DIRECTIONS: dict[str, tuple[int, int]] = {
    "front": (0, +1), "back": (0, -1), "behind": (0, -1),
    "left": (1, +1), "right": (1, -1),
    "above": (2, +1), "below": (2, -1), "over": (2, +1), "under": (2, -1),
}
PROXIMITY = ("near",)
CONTAINMENT = ("inside", "in", "connected")
NEAR_FACTOR = 2.0


@dataclass(frozen=True)
class RelationTables:
    """Which object pairs stand in which relation, per relation name."""

    relations: tuple[str, ...]
    holds: np.ndarray      # bool (n_relations, n_objects, n_objects)
    best: np.ndarray       # bool (n_relations, n_objects, n_objects)
    nearest: np.ndarray    # bool (n_objects, n_objects)
    farthest: np.ndarray   # bool (n_objects, n_objects)
    geometric: np.ndarray  # bool (n_relations,): from positions (else containment/topology)

    def relation_index(self, name: str) -> int:
        try:
            return self.relations.index(name)
        except ValueError:
            return -1


def _rank_within_types(score: np.ndarray, valid: np.ndarray, types: np.ndarray) -> np.ndarray:
    """best[x, y]: valid[x, y] and score[x, y] is the maximum over valid x' of x's type."""
    best = np.zeros_like(valid)
    masked = np.where(valid, score, -np.inf)
    for t in np.unique(types):
        members = types == t
        top = masked[members].max(axis=0)                       # (n_objects,) per reference y
        best[members] = valid[members] & (masked[members] >= top[None, :]) & np.isfinite(top)[None, :]
    return best


def relation_tables(world: World) -> RelationTables:
    objs = world.objects
    n = len(objs)
    pos, known = world.positions()
    ids = {o.id: i for i, o in enumerate(objs)}
    types = np.array([o.type for o in objs])
    disp = pos[:, None, :] - pos[None, :, :]                     # x - y, (n, n, 3)
    dist = np.linalg.norm(disp, axis=2)
    pair_known = known[:, None] & known[None, :] & ~np.eye(n, dtype=bool)
    dominant = np.argmax(np.abs(disp), axis=2)

    names = tuple(DIRECTIONS) + PROXIMITY + CONTAINMENT
    holds = np.zeros((len(names), n, n), dtype=bool)
    best = np.zeros_like(holds)
    geometric = np.zeros(len(names), dtype=bool)
    for r, name in enumerate(names):
        if name in DIRECTIONS:
            axis, sign = DIRECTIONS[name]
            score = sign * disp[:, :, axis]
            holds[r] = pair_known & (dominant == axis) & (score > 0)
            best[r] = _rank_within_types(score, holds[r], types)
            geometric[r] = True
        elif name in PROXIMITY:
            d = np.where(pair_known, dist, np.inf)
            closest = np.empty_like(d)                            # per (type of x, reference y)
            for t in np.unique(types):
                members = types == t
                closest[members] = d[members].min(axis=0)[None, :]
            holds[r] = pair_known & (d <= NEAR_FACTOR * closest)
            best[r] = _rank_within_types(-d, holds[r], types)
            geometric[r] = True
        elif name in ("inside", "in"):
            for i, o in enumerate(objs):
                cur, seen = o.inside, set()
                while cur is not None and cur not in seen:
                    seen.add(cur)
                    holds[r, i, ids[cur]] = True
                    cur = world[cur].inside
            best[r] = holds[r]
        else:  # connected
            for a, b in world.connections:
                holds[r, ids[a], ids[b]] = holds[r, ids[b], ids[a]] = True
            best[r] = holds[r]
    d = np.where(pair_known, dist, np.inf)
    nearest = _rank_within_types(-d, pair_known, types)
    farthest = _rank_within_types(np.where(pair_known, dist, -np.inf), pair_known, types)
    return RelationTables(names, holds, best, nearest, farthest, geometric)
