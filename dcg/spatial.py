"""What the spatial words mean when the corpus is written: relations, thresholds, truth.

The one definition of the spatial relations for *annotation*: the relation
names (the paper's S), the words the controlled fragment's bracketer
(:mod:`dcg.fragment`) reads as each relation, and :func:`relation_holds`, which
decides with fixed thresholds whether an object stands in a relation to a
landmark. The bracketer grounds "the drill to the left of the laptop" to the
drills for which it holds; the synthetic corpus generator
(:mod:`dcg.corpora.synth`) describes an object only by relations that hold
for it alone, and places objects along one axis of an anchor (0.5, 0.6, 0.8
or 1.4 m away), so that each clearly is in that direction and clearly is near
or not; the corpus checks (``data/corpus/authoring/check_corpus.py``) hold
the written examples' spatial groundings to the same test. So a spatial
grounding in the corpus is a fact of its world, true by construction.

Definitions, in the world's (front, left, up) frame (:meth:`World.positions`):

* ``near``: the centres are at most :data:`NEAR_DISTANCE` (1 m) apart;
* ``front``/``back``/``left``/``right``/``above``/``below``: the offset along
  the relation's axis is at least :data:`DIRECTIONAL_MIN` and at least
  :data:`DOMINANCE` times each other component (a diagonal neighbour is in
  neither direction), and the objects are at most
  :data:`DIRECTIONAL_MAX_DISTANCE` apart ("to the left of the laptop" means
  close by);
* ``inside``: the landmark is on the object's containment chain (``in:``);
* ``connected``: a hatch joins the two capsules.

Where the features differ, and why. The grounder's geometry features
(``features/geometry.py``) are evidence for a learnt model, not truth, and are
*relative*: ``near`` there is "within ``NEAR_FACTOR`` (2) times the distance
from the landmark to the nearest object of the same type", and a direction is
"the displacement's largest component points that way", with no minimum
offset and no distance limit, plus a ranking ("the leftmost drill"). Relative
definitions carry over from a tabletop to modules metres apart and from the
worlds the model was trained on to new ones, and the model learns from the
annotated corpus how much to trust each table. The annotation instead needs a
yes or no that depends on the two objects only, so that a corpus example stays
true when other objects are added, can be re-checked at any time, and lets the
generator place objects to make a description true. Consequences: every pair
the annotation calls ``left`` (or any direction) the features call ``left``
too, not the other way round; ``near`` can disagree both ways (an object 0.9 m
away is near in the annotation but not in the features when another object of
its type is 0.3 m from the landmark; the nearest object of a type is always
near in the features, even 5 m away). ``inside`` and ``connected`` are the same
in both, and so is :func:`extreme` ("the left drill" of two drills), which the
annotation and the features' ``extreme:`` atom both call.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .world import World

__all__ = [
    "CONNECTED",
    "DIRECTIONAL_MAX_DISTANCE",
    "DIRECTIONAL_MIN",
    "DIRECTIONS",
    "DOMINANCE",
    "INSIDE",
    "NEAR",
    "NEAR_ADJ",
    "NEAR_DISTANCE",
    "SIMPLE_SPATIAL",
    "SPATIAL_RELATIONS",
    "DIRECTION_ADJECTIVES",
    "DIRECTION_SUFFIXES",
    "extreme",
    "relation_holds",
]

# --- relation names ------------------------------------------------------------------
#: Spatial relations (the paper's S), in the order of the symbol space. ``connected`` is
#: the paper's relation of capsules joined by a hatch: "is connected to the columbus
#: capsule" grounds to ``region(connected,columbus)``, which the sentence turns into a
#: declaration.
SPATIAL_RELATIONS: tuple[str, ...] = (
    "left", "right", "front", "back", "above", "below", "near", "inside", "connected",
)
NEAR = "near"
INSIDE = "inside"
CONNECTED = "connected"
#: Directional relation -> (axis in the world's (front, left, up) frame, sign).
DIRECTIONS: dict[str, tuple[int, int]] = {
    "front": (0, 1), "back": (0, -1), "left": (1, 1), "right": (1, -1),
    "above": (2, 1), "below": (2, -1),
}
assert set(SPATIAL_RELATIONS) == set(DIRECTIONS) | {NEAR, INSIDE, CONNECTED}

# --- thresholds (metres) ---------------------------------------------------------------
#: "near" / "next to" / "beside": centres at most this far apart.
NEAR_DISTANCE = 1.0
#: left/right/front/back/above/below: the offset along the relation's axis must be at
#: least DIRECTIONAL_MIN, at least DOMINANCE times each of the other two components
#: (a diagonal neighbour is neither), and the objects at most DIRECTIONAL_MAX_DISTANCE
#: apart ("to the left of the laptop" means close by).
DIRECTIONAL_MIN = 0.15
DOMINANCE = 1.5
DIRECTIONAL_MAX_DISTANCE = 2.5

# --- the bracketer's words ---------------------------------------------------------------
#: Single-word prepositions that carry their relation: word -> relation. (The fragment's
#: phrases "to/on the left/right of", "in front of" and "next/close to" name theirs.)
SIMPLE_SPATIAL: dict[str, str] = {
    "behind": "back", "above": "above", "below": "below", "under": "below",
    "beneath": "below", "underneath": "below", "near": "near", "beside": "near",
    "in": "inside", "inside": "inside", "within": "inside",
}
#: "next to" / "close to": (JJ next) (PP to NP), the relation ``near``.
NEAR_ADJ: tuple[str, ...] = ("next", "close")
#: Adjectives that pick, of several objects of one kind, the one farthest in a direction ("the
#: left drill", "the right-hand one", "the top camera"): word -> directional relation.
DIRECTION_ADJECTIVES: dict[str, str] = {
    "left": "left", "leftmost": "left", "right": "right", "rightmost": "right",
    "top": "above", "upper": "above", "uppermost": "above", "topmost": "above", "higher": "above",
    "bottom": "below", "lower": "below", "lowest": "below", "bottommost": "below",
    "front": "front", "forward": "front", "frontmost": "front",
    "rear": "back", "aft": "back", "back": "back", "hindmost": "back",
}
#: Words that may follow such an adjective without changing it ("the left hand drill").
DIRECTION_SUFFIXES = frozenset({"hand", "side", "most"})


# --- truth -----------------------------------------------------------------------------
def _frame_positions(world: World) -> dict[str, np.ndarray]:
    """Known positions in the (front, left, up) frame, computed once per world."""
    cache = getattr(world, "_synth_positions", None)
    if cache is None:
        pos, known = world.positions()
        cache = {o.id: pos[i] for i, o in enumerate(world.objects) if known[i]}
        object.__setattr__(world, "_synth_positions", cache)
    return cache


def _is_within(world: World, obj: str, place: str) -> bool:
    """Whether ``obj`` is (transitively) inside ``place`` according to the world's ``in`` facts."""
    cur = world[obj].inside
    seen = set()
    while cur is not None and cur not in seen:
        if cur == place:
            return True
        seen.add(cur)
        cur = world[cur].inside
    return False


def relation_holds(world: World, relation: str, obj: str, landmark: str) -> bool:
    """Whether ``obj`` stands in ``relation`` to ``landmark`` in ``world`` (see the module text).

    Unknown positions make the geometric relations false; nothing stands in a
    relation to itself.
    """
    if obj == landmark:
        return False
    if relation == INSIDE:
        return _is_within(world, obj, landmark)
    if relation == CONNECTED:
        return world.is_connected(obj, landmark)
    pos = _frame_positions(world)
    if obj not in pos or landmark not in pos:
        return False
    d = pos[obj] - pos[landmark]
    dist = float(np.linalg.norm(d))
    if relation == NEAR:
        return dist <= NEAR_DISTANCE
    axis, sign = DIRECTIONS[relation]
    comp = sign * d[axis]
    other = max(abs(d[k]) for k in range(3) if k != axis)
    return bool(comp >= DIRECTIONAL_MIN and comp >= DOMINANCE * other
                and dist <= DIRECTIONAL_MAX_DISTANCE)


def extreme(world: World, ids: Iterable[str], relation: str) -> str | None:
    """The one of ``ids`` farthest in the direction of ``relation`` ("left", "above", ...): it
    must lead every other by at least :data:`DIRECTIONAL_MIN` along that axis ("the left drill"
    of two drills side by side), else None (fewer than two with known positions, or a tie)."""
    axis, sign = DIRECTIONS[relation]
    pos = _frame_positions(world)
    placed = sorted(((sign * float(pos[o][axis]), o) for o in set(ids) if o in pos), reverse=True)
    if len(placed) < 2 or placed[0][0] - placed[1][0] < DIRECTIONAL_MIN:
        return None
    return placed[0][1]
