"""Selection features for worlds of placed, typed objects in groups (h2sl's corpora).

"The second chair from the left", "the leftmost block", "the two closest chairs",
"the row of four barrels", "the red chair": the referent is picked by its *order*
along an axis within a set of objects, by an extreme, by counting, by the shape
and size of a group, or by colour. The tables here are computed once per space,
vectorised with numpy over all objects and all object-set values:

* ranks (:class:`ObjectRanks`): for each direction (left, right, front, back,
  near, far, center), every object's 1-based rank among the objects of its type
  (near/far: distance to the robot; center: distance to the middle of the type's
  extent along left-right);
* object sets (:class:`SetTables`): every value of the space that is a
  comma-joined set of world object ids (h2sl's ``container(object_ids=...)``), as a
  boolean member matrix (sets x objects), with each set's size, member type,
  whether it holds every object of that type, its shape (row: spread along
  left-right; column: along front-back) and, per direction, its members' ranks
  within the set;
* word lexicons: ordinal and cardinal number words and superlatives mapped to the
  space's literal values ("second" -> 2, "leftmost" -> left, "closest" -> near).

Which features use them (the groups of :data:`features.templates.GROUPS`):
``selection`` (order and extremes), ``containers`` (set shape and membership),
``numbers`` (number words and set sizes), ``colours``. They fire only in spaces
built from an h2sl symbol dictionary (:data:`dcg.h2sl_space.OBSERVED_SPACE_KEY`),
so the Astrobee spaces' features are exactly those of before.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from dcg.errors import DCGError
from dcg.h2sl_space import OBSERVED_SPACE_KEY, object_colors
from dcg.lexicon import NUMBER_WORDS, ORDINAL_WORDS, short_ordinal
from dcg.space import SymbolSpace
from dcg.world import World

if TYPE_CHECKING:
    from .tables import SpaceTables
    from .vocab import AtomVocab

#: Directions an object can be ranked along: (axis of the (front, left, up) frame, sign);
#: near/far rank by distance to the robot, center by closeness to the middle of the extent.
AXES: dict[str, tuple[int, int]] = {"left": (1, +1), "right": (1, -1), "front": (0, +1), "back": (0, -1)}
DIRECTIONS = tuple(AXES) + ("near", "far", "center")

#: Superlatives and direction adjectives -> the direction they rank by.
SUPERLATIVES: dict[str, str] = {
    "leftmost": "left", "rightmost": "right", "frontmost": "front", "foremost": "front",
    "backmost": "back", "rearmost": "back", "hindmost": "back",
    "nearest": "near", "closest": "near", "farthest": "far", "furthest": "far",
    "middle": "center", "center": "center", "centre": "center", "central": "center", "mid": "center",
}
#: Plain direction words (a rank needs an ordinal with them: "the second from the left").
DIRECTION_WORDS: dict[str, str] = {
    "left": "left", "right": "right", "front": "front", "back": "back", "rear": "back",
    "near": "near", "close": "near", "closer": "near", "far": "far", "farther": "far",
    "further": "far", "behind": "back",
}
#: Ordinal words -> rank (-1: the last).
ORDINALS: dict[str, int] = {w: i + 1 for i, w in enumerate(ORDINAL_WORDS)} | {"last": -1, "final": -1}
ORDINALS |= {short_ordinal(i): i for i in range(1, 11)}
#: Cardinal words -> number ("pair" and "both": two).
CARDINALS: dict[str, int] = {w: i for i, w in enumerate(NUMBER_WORDS[1:11], 1)} | {"pair": 2, "both": 2, "couple": 2}

#: Rank buckets the atoms tell apart: 1..MAX_RANK, and the last of the set.
MAX_RANK = 4


def is_observed(space: SymbolSpace) -> bool:
    """Whether the space was built from an h2sl symbol dictionary (the only spaces these features see)."""
    return bool(space.cache.get(OBSERVED_SPACE_KEY))


def number_of(word: str) -> int | None:
    """The number a word says, as a cardinal or an ordinal ("5", "five", "fifth", "5th"); None if none."""
    w = word.lower()
    if w.isdigit():
        return int(w)
    return CARDINALS.get(w, ORDINALS.get(w) if ORDINALS.get(w, -1) > 0 else None)


@lru_cache(maxsize=4096)
def split_set(value: str) -> tuple[str, ...]:
    return tuple(value.split(",")) if "," in value else ()


@dataclass(frozen=True)
class ObjectRanks:
    """rank[d, i]: 1-based rank of object i along direction d among the objects of its type
    (0: no position); count[i]: how many objects of its type have one."""

    rank: np.ndarray     # (len(DIRECTIONS), n_objects) int
    count: np.ndarray    # (n_objects,) int


def _scores(world: World) -> tuple[np.ndarray, np.ndarray]:
    """(len(DIRECTIONS), n) scores, larger = more so (more left, nearer ...), and the known mask."""
    pos, known = world.positions()
    n = len(world.objects)
    robot = world.robot if world.robot in world else next(
        (o.id for o in world.objects if o.type == "robot"), None)
    origin = pos[world.objects.index(world[robot])] if robot is not None else np.zeros(3)
    dist = np.linalg.norm((pos - origin)[:, :2], axis=1)
    scores = np.zeros((len(DIRECTIONS), n))
    for d, (axis, sign) in enumerate(AXES.values()):
        scores[d] = sign * pos[:, axis]
    scores[DIRECTIONS.index("near")] = -dist
    scores[DIRECTIONS.index("far")] = dist
    return scores, known


def _rank_in(scores: np.ndarray, members: np.ndarray) -> np.ndarray:
    """1-based rank of each member (by descending score) within ``members`` (bool, n); 0 elsewhere.
    center: by closeness of the left-right coordinate to the members' middle."""
    out = np.zeros(scores.shape, dtype=np.int64)
    idx = np.flatnonzero(members)
    if idx.size == 0:
        return out
    s = scores[:, idx].copy()
    left = s[DIRECTIONS.index("left")]
    c = DIRECTIONS.index("center")
    s[c] = -np.abs(left - (left.max() + left.min()) / 2)
    order = np.argsort(-s, axis=1, kind="stable")
    ranks = np.empty_like(order)
    np.put_along_axis(ranks, order, np.arange(1, idx.size + 1)[None, :].repeat(len(DIRECTIONS), 0), axis=1)
    out[:, idx] = ranks
    return out


def ranks_in_sets(scores: np.ndarray, members: np.ndarray, chunk_cells: int = 1 << 22) -> np.ndarray:
    """:func:`_rank_in` of every row of ``members`` (n_sets, n) at once: (n_sets, len(DIRECTIONS), n).

    A member's rank is one more than the number of members before it in the stable order of
    descending scores (a larger score, or an equal one at a lower index), which is counted
    for all sets with array comparisons instead of one argsort per set. The scores compared
    are computed as in :func:`_rank_in`, so the ranks are the same. ``chunk_cells`` bounds
    the comparison tensor's size (sets x directions x n x n) of one step."""
    n_sets, n = members.shape
    n_dir = len(DIRECTIONS)
    out = np.zeros((n_sets, n_dir, n), dtype=np.int64)
    if n_sets == 0 or n == 0:
        return out
    c, li = DIRECTIONS.index("center"), DIRECTIONS.index("left")
    left = scores[li]
    lower = np.arange(n)[None, :] < np.arange(n)[:, None]      # [i, j]: j is before i in index order
    step = max(1, chunk_cells // (n_dir * n * n))
    for a in range(0, n_sets, step):
        m = members[a:a + step]
        neg = np.broadcast_to(-scores, (m.shape[0], n_dir, n)).copy()
        # center: closeness to the middle of the set's own left-right extent
        placed = m.any(axis=1)
        lo = np.where(m, left[None, :], np.inf).min(axis=1, initial=np.inf)
        hi = np.where(m, left[None, :], -np.inf).max(axis=1, initial=-np.inf)
        mid = (np.where(placed, hi, 0.0) + np.where(placed, lo, 0.0)) / 2      # an empty set: no ranks
        neg[:, c] = np.abs(left[None, :] - mid[:, None])   # -(-|..|), exactly
        # before[k, d, i, j]: member j comes before i along d
        before = (neg[:, :, None, :] < neg[:, :, :, None]) | (
            (neg[:, :, None, :] == neg[:, :, :, None]) & lower[None, None])
        before &= m[:, None, None, :]
        out[a:a + step] = np.where(m[:, None, :], before.sum(axis=3) + 1, 0)
    return out


def object_ranks(world: World) -> ObjectRanks:
    scores, known = _scores(world)
    types = np.array([o.type for o in world.objects])
    rank = np.zeros((len(DIRECTIONS), len(types)), dtype=np.int64)
    count = np.zeros(len(types), dtype=np.int64)
    for t in np.unique(types):
        members = (types == t) & known
        rank += _rank_in(scores, members)
        count[members] = members.sum()
    return ObjectRanks(rank, count)


@dataclass(frozen=True)
class SetTables:
    """The object-set values of a space (h2sl's containers)."""

    values: tuple[str, ...]           # the set values, as written (sorted ids)
    members: np.ndarray               # (n_sets, n_objects) bool
    size: np.ndarray                  # (n_sets,)
    member_type: tuple[str, ...]      # the members' type ("mixed" if several)
    whole_type: np.ndarray            # (n_sets,) bool: the set holds every object of its type
    shape: tuple[str, ...]            # "row" (spread along left-right), "column" (front-back), "point"
    rank: np.ndarray                  # (n_sets, len(DIRECTIONS), n_objects): members' rank in the set
    top: np.ndarray                   # (len(DIRECTIONS), n_sets) bool: the set is its type's first |S| along d
    value_index: dict[str, int]

    @property
    def n(self) -> int:
        return len(self.values)


def set_tables(space: SymbolSpace, values: list[str]) -> SetTables:
    world = space.world
    n_obj = len(world.objects)
    index = {o.id: i for i, o in enumerate(world.objects)}
    types = np.array([o.type for o in world.objects])
    members = np.zeros((len(values), n_obj), dtype=bool)
    for k, v in enumerate(values):
        members[k, [index[i] for i in split_set(v)]] = True
    size = members.sum(axis=1)
    pos, known = world.positions()
    scores, _ = _scores(world)
    ranks = object_ranks(world)
    # the members' type: the one type all members have, else "mixed"
    type_names, type_of = np.unique(types, return_inverse=True)
    type_of = type_of.ravel()
    per_type = members.astype(np.int64) @ np.eye(len(type_names), dtype=np.int64)[type_of]
    single = (per_type > 0).sum(axis=1) == 1
    first_type = per_type.argmax(axis=1) if len(type_names) else np.zeros(len(values), dtype=np.int64)
    member_type = [str(type_names[i]) if one else "mixed" for i, one in zip(first_type.tolist(), single.tolist())]
    type_count = np.bincount(type_of, minlength=len(type_names))
    whole = single & (np.array(member_type) != "mixed") & (
        size == (type_count[first_type] if len(type_names) else 0))
    # shape: spread along left-right (row) or front-back (column) of the members with a position
    placed = members & known[None, :]
    has_place = placed.any(axis=1)
    hi = np.where(placed[:, :, None], pos[None, :, :], -np.inf).max(axis=1)
    lo = np.where(placed[:, :, None], pos[None, :, :], np.inf).min(axis=1)
    extent = np.where(has_place[:, None], hi - lo, 0.0) if len(values) else np.zeros((0, 3))
    shape = np.where(~extent[:, :2].any(axis=1), "point",
                     np.where(extent[:, 1] >= extent[:, 0], "row", "column")).tolist()
    rank = ranks_in_sets(scores, placed)
    # the set is the first |S| of its type along d ("the two closest chairs")
    in_top = (ranks.rank[:, None, :] >= 1) & (ranks.rank[:, None, :] <= size[None, :, None])
    top = ~(members[None, :, :] & ~in_top).any(axis=2)
    return SetTables(tuple(values), members, size, tuple(member_type), whole, tuple(shape), rank, top,
                     {v: k for k, v in enumerate(values)})


@dataclass(frozen=True)
class SetDescription:
    """What the symbol atoms say of an object-set value instead of its ids."""

    member_type: str    # the members' type ("mixed" if several)
    size: int
    whole: bool         # the set holds every object of its type
    shape: str          # "row" (spread along left-right), "column" (front-back), "point"


class SetDescriber:
    """Descriptions of a world's object-set values, each computed once: a space holds the same
    set in thousands of symbols (region_container(container(...), ...)), and the positions,
    type counts and id -> object lookups are the same for all of them."""

    def __init__(self, world: World):
        self.world = world
        self._pos, self._known = world.positions()
        self._row = {o.id: i for i, o in enumerate(world.objects)}
        self._type_count: dict[str, int] = {}
        for o in world.objects:
            self._type_count[o.type] = self._type_count.get(o.type, 0) + 1
        self._memo: dict[str, SetDescription | None] = {}

    def describe(self, value: str) -> SetDescription | None:
        """The description of ``value`` if it is a comma-joined set of this world's ids, else None."""
        try:
            return self._memo[value]
        except KeyError:
            pass
        ids = split_set(value)
        out = None
        if ids and all(i in self._row for i in ids):
            objects = self.world.objects
            rows = [self._row[i] for i in ids]
            types = {objects[r].type for r in rows}
            t = types.pop() if len(types) == 1 else "mixed"
            p = self._pos[rows][self._known[rows]]
            extent = p.max(axis=0) - p.min(axis=0) if len(p) else np.zeros(3)
            shape = "point" if not extent[:2].any() else "row" if extent[1] >= extent[0] else "column"
            out = SetDescription(t, len(ids), len(ids) == self._type_count.get(t, 0), shape)
        self._memo[value] = out
        return out


def set_description_atoms(cls: str, path: str, d: SetDescription) -> list[tuple[str, bool]]:
    """The symbol atoms of a described set value, each with whether it is a context atom."""
    base = f"{cls}|{path}.set"
    return [(f"{base}.type={d.member_type}", False), (f"{base}.size={min(d.size, 9)}", False),
            (f"{base}.whole={'yes' if d.whole else 'no'}", True), (f"{base}.shape={d.shape}", True)]


def set_atoms(cls: str, path: str, value: str, world: World) -> list[tuple[str, bool]]:
    """Symbol atoms of an object-set value (replacing its world-specific literal), each with
    whether it is a context atom: the members' type and the set's size (words name them:
    "cones", "four"), whether it holds every object of the type, and its shape."""
    d = SetDescriber(world).describe(value)
    if d is None:
        raise DCGError(f"{value!r} is not a comma-joined set of world {world.name!r}'s object ids")
    return set_description_atoms(cls, path, d)


def colour_of(world: World) -> dict[str, str]:
    """Object id -> colour, for worlds whose corpus recorded colours (else empty)."""
    try:
        colours = object_colors(world)
    except DCGError:  # a world outside a corpus directory, or one without a sidecar
        return {}
    return {k: v for k, v in colours.items() if v and v != "na"}


@dataclass
class SelectionTables:
    """What the selection, container, number and colour features need of one space."""

    ranks: ObjectRanks
    sets: SetTables
    row_set: np.ndarray                  # (n_rows,) set index of the row's set value, -1: none
    set_rows: list[np.ndarray]           # set index -> rows that hold it
    number_rows: dict[int, np.ndarray]   # literal number value -> rows that take it
    colour: np.ndarray                   # (n_objects,) colour of each object ("" if none)
    types: np.ndarray                    # (n_objects,) object types
    object_rows: np.ndarray              # rows whose only argument is an object
    object_of_row: np.ndarray            # their (first) object
    #: role name -> value -> rows with an object-set value that take that value in that role
    set_row_roles: dict[str, dict[str, np.ndarray]]


def build_selection(space: SymbolSpace, value_rows: dict, row_object: np.ndarray, n_values: np.ndarray,
                    colours: dict[str, str]) -> SelectionTables:
    world = space.world
    ids = set(world.ids)
    set_values = sorted(v for v in value_rows if split_set(v) and all(i in ids for i in split_set(v)))
    sets = set_tables(space, set_values)
    row_set = np.full(len(space), -1, dtype=np.int64)
    set_rows = []
    for k, v in enumerate(set_values):
        rows = np.array(sorted({r for r, _, _, _ in value_rows[v]}), dtype=np.int64)
        row_set[rows] = np.where(row_set[rows] < 0, k, row_set[rows])
        set_rows.append(rows)
    numbers: dict[int, set[int]] = {}
    for v, entries in value_rows.items():
        if v.isdigit():
            numbers.setdefault(int(v), set()).update(r for r, _, _, is_obj in entries if not is_obj)
    has_object = (row_object >= 0) & (n_values == 1)    # object(o): the symbols a selection picks
    roles: dict[str, dict[str, set[int]]] = {}
    for v, entries in value_rows.items():
        for r, path, _, is_obj in entries:
            # top-level roles only: a set nested in another symbol (region_container) is not it
            if not is_obj and row_set[r] >= 0 and v not in sets.value_index and ":" not in path:
                roles.setdefault(path.rsplit(".", 1)[-1], {}).setdefault(v, set()).add(r)
    return SelectionTables(
        ranks=object_ranks(world), sets=sets, row_set=row_set, set_rows=set_rows,
        number_rows={n: np.array(sorted(r), dtype=np.int64) for n, r in numbers.items() if r},
        colour=np.array([colours.get(o.id, "") for o in world.objects], dtype=object),
        types=np.array([o.type for o in world.objects]),
        object_rows=np.flatnonzero(has_object), object_of_row=row_object[has_object],
        set_row_roles={k: {v: np.array(sorted(r), dtype=np.int64) for v, r in vs.items()}
                       for k, vs in roles.items()})


# --- the entries the featurizer adds (rows, atom ids) ------------------------------------
_NONE = np.zeros(0, dtype=np.int64)


class _Entries:
    def __init__(self, t: SpaceTables, vocab: AtomVocab):
        self.t, self.vocab = t, vocab
        self.rows: list[np.ndarray] = []
        self.atoms: list[np.ndarray] = []

    def add(self, rows: np.ndarray, name: str) -> None:
        if rows.size:
            self.rows.append(rows.astype(np.int64, copy=False))
            self.atoms.append(np.full(rows.size, self.t.atom(self.vocab, name), dtype=np.int64))

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        if not self.rows:
            return _NONE, _NONE
        rows, atoms = np.concatenate(self.rows), np.concatenate(self.atoms)
        keep = atoms >= 0
        return rows[keep], atoms[keep]


def _set_rows_of(sel: SelectionTables, which: np.ndarray) -> np.ndarray:
    """The rows holding any of the sets ``which`` (bool over sets)."""
    if not which.any():
        return _NONE
    return np.flatnonzero((sel.row_set >= 0) & which[np.maximum(sel.row_set, 0)])


def _pick(rank: np.ndarray, count: np.ndarray, k: int | None, n: int | None) -> np.ndarray:
    """Which ranked objects a selection picks: the k-th (-1: the last) or the first n."""
    if n is not None:
        return (rank >= 1) & (rank <= n)
    return rank == (count if k == -1 else (k or 1))


def world_selection_entries(t: SpaceTables, vocab: AtomVocab, groups, words: list[str],
                            own_stems: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Entries from the phrase's own words: numbers (numword, setsize), colours (colword,
    colword:set) and superlatives with an optional ordinal or count ("the second leftmost
    barrel", "the two closest chairs": sel:hit / sel:miss on objects, sel:top on sets)."""
    sel = t.selection
    assert sel is not None   # the featurizer calls this only on spaces with selection tables
    out = _Entries(t, vocab)
    sets = sel.sets
    if groups["numbers"]:
        for n in sorted({num for w in words if (num := number_of(w)) is not None}):
            rows = sel.number_rows.get(n)
            if rows is not None:
                out.add(rows, "numword")
            out.add(_set_rows_of(sel, sets.size == n), "setsize")
    if groups["containers"] and sets.n:
        # the phrase names the set's member type ("four barrels", "the row of cones")
        typed = sorted({o for s in own_stems for o in t.type_index.get(s, ())})
        if typed:
            named: np.ndarray = np.zeros(len(sel.types), dtype=np.bool_)
            named[typed] = True
            out.add(_set_rows_of(sel, ~(sets.members & ~named[None, :]).any(axis=1)), "settype")
    if groups["colours"]:
        for c in sorted(set(words) & set(sel.colour.tolist()) - {""}):
            has = sel.colour == c
            out.add(sel.object_rows[has[sel.object_of_row]], "colword")
            if sets.n:
                out.add(_set_rows_of(sel, ~(sets.members & ~has[None, :]).any(axis=1)), "colword:set")
    if groups["selection"]:
        dirs = [SUPERLATIVES[w] for w in words if w in SUPERLATIVES]
        ords = [ORDINALS[w] for w in words if w in ORDINALS]
        counts = [CARDINALS[w] for w in words if w in CARDINALS] + [int(w) for w in words if w.isdigit()]
        if not dirs and ords:
            dirs = [DIRECTION_WORDS[w] for w in words if w in DIRECTION_WORDS]
        if dirs:
            own_types = {o for s in own_stems for o in t.type_index.get(s, ())}
            allowed = np.zeros(len(sel.types), dtype=np.bool_)
            allowed[list(own_types) if own_types else slice(None)] = True
            obj = sel.object_of_row
            k = ords[0] if ords else None
            first_n = counts[0] if counts and not ords else None
            for d in dict.fromkeys(dirs):
                rank = sel.ranks.rank[DIRECTIONS.index(d)]
                ranked = (rank > 0) & allowed
                hit = _pick(rank, sel.ranks.count, k, first_n)
                out.add(sel.object_rows[(ranked & hit)[obj]], "sel:hit")
                out.add(sel.object_rows[(ranked & ~hit)[obj]], "sel:miss")
                if sets.n:
                    out.add(_set_rows_of(sel, sets.top[DIRECTIONS.index(d)]), "sel:top")
    return out.result()


def context_selection_entries(t: SpaceTables, vocab: AtomVocab, groups,
                              context) -> tuple[np.ndarray, np.ndarray]:
    """Entries from the children's groundings: membership in a child's object set (mem:in,
    mem:sub, mem:sup; mem:eq when the set is exactly a child's objects), and the candidate
    object's rank along a direction a child grounds (spatial_relation(left)), within a child's
    set if one holds it, else among its type: crank=<r>, crank=last, and with a child's index
    (index(2)) csel:hit / csel:miss."""
    from .tables import flat_values

    sel = t.selection
    assert sel is not None   # the featurizer calls this only on spaces with selection tables
    sets = sel.sets
    space = t.space
    world = space.world
    types_in_world = set(sel.types.tolist())
    dirs: list[str] = []
    indices: list[int] = []
    set_ids: list[int] = []
    named_types: set[str] = set()
    child_objects: list[np.ndarray] = []
    role_values: set[tuple[str, str]] = set()
    regions: list[tuple[int, int]] = []         # (relation index, reference object) of child regions
    for child in context:
        objs = np.zeros(len(sel.types), dtype=np.bool_)
        for g in child:
            sym = space.symbols[g]
            values = list(flat_values(sym, world))
            rel = [t.relations.relation_index(v) for _, v, o in values if not o]
            refs = [t.object_index[v] for _, v, o in values if o]
            if sym.cls != "object" and len(values) == 2 and len(refs) == 1 and max(rel, default=-1) >= 0:
                regions.append((max(rel), refs[0]))
            if not any(v in sets.value_index for _, v, _ in values):
                # an attribute symbol (a class named by its role: container_type(container_type=row))
                role_values.update((sym.cls, v) for p, v, o in values if not o and p.rsplit(".", 1)[-1] == sym.cls)
            for path, value, is_obj in values:
                if is_obj:
                    if sym.cls == "object":
                        objs[t.object_index[value]] = True
                elif value in sets.value_index:
                    set_ids.append(sets.value_index[value])
                elif value in DIRECTIONS:
                    dirs.append(value)
                elif value.isdigit() and (sym.cls == "index" or path.endswith("index")):
                    indices.append(int(value))
                elif value in types_in_world:
                    named_types.add(value)
        if objs.sum() > 1:
            child_objects.append(objs)
    out = _Entries(t, vocab)
    obj = sel.object_of_row
    set_ids = sorted(set(set_ids))
    if groups["containers"] and sets.n:
        for s in set_ids:
            m = sets.members[s]
            out.add(sel.object_rows[m[obj]], "mem:in")
            inside = ~(sets.members & ~m[None, :]).any(axis=1)
            covers = ~(m[None, :] & ~sets.members).any(axis=1)
            # (sub)sets one member smaller or larger only: all subsets would mark most set rows
            out.add(_set_rows_of(sel, inside & (sets.size == sets.size[s] - 1)), "mem:sub")
            out.add(_set_rows_of(sel, covers & (sets.size == sets.size[s] + 1)), "mem:sup")
        for objs in child_objects:
            out.add(_set_rows_of(sel, (sets.members == objs[None, :]).all(axis=1)), "mem:eq")
        # a child says a role's value ("the row of cones": container_type row) and the candidate
        # set takes it in that role: marks the agreeing sets (fewer rows than the others)
        for role, value in sorted(role_values):
            rows = sel.set_row_roles.get(role, {}).get(value)
            if rows is not None:
                out.add(rows, "mem:agree")
        # every member of the set stands in a child region's relation to its reference
        for r, y in regions:
            holds = t.relations.holds[r][:, y]
            all_in = ~(sets.members & ~holds[None, :]).any(axis=1)
            out.add(_set_rows_of(sel, all_in), "mem:geo_all")
    if groups["selection"] and dirs:
        allowed = np.isin(sel.types, sorted(named_types)) if named_types else np.ones(len(sel.types), np.bool_)
        k = indices[0] if indices else None
        for d in dict.fromkeys(dirs):
            di = DIRECTIONS.index(d)
            # rank within the child's set that holds the object, else among its type
            rank = np.where(allowed, sel.ranks.rank[di], 0)
            count = sel.ranks.count.copy()
            for s in set_ids:
                m = sets.members[s]
                rank = np.where(m, sets.rank[s, di], rank)
                count = np.where(m, sets.size[s], count)
            ranked = rank[obj] > 0
            r_obj = rank[obj]
            for r in range(1, MAX_RANK + 1):
                out.add(sel.object_rows[ranked & (r_obj == r)], f"crank={r}")
            out.add(sel.object_rows[ranked & (r_obj == count[obj])], "crank=last")
            if k is not None:
                hit = r_obj == k
                out.add(sel.object_rows[ranked & hit], "csel:hit")
                out.add(sel.object_rows[ranked & ~hit], "csel:miss")
    return out.result()
