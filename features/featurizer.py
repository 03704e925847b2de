"""The featurizer: a phrase, its world's symbol space and its children's groundings
to a sparse binary feature matrix with one row per symbol.

Work is split by what it depends on, so inference redoes as little as possible:

* per space (once, cached in ``space.cache``): symbol atoms, objects of each
  row, name and value indexes, relation tables (:mod:`features.tables`);
* per phrase: language atoms, crossed with every row's symbol atoms (T_LS),
  and the world-name matches (T_WS);
* per child context (one per combination of the children's kept solutions):
  child atoms, cached per child symbol, crossed with the symbol atoms and the
  context language atoms (T_CS).

Each step is a handful of numpy operations over the whole space; no Python
loop visits every symbol. Three outputs share this machinery:

* :meth:`Featurizer.phrase_parts` / :meth:`~Featurizer.phrase_keys`: packed
  feature keys while fitting (the vocabulary grows);
* :meth:`Featurizer.phrase_rows` / :meth:`~Featurizer.phrase_matrix`: the
  fitted feature matrix (any factor model, e.g. the neural one);
* :meth:`Featurizer.linear_logits`: a linear model's scores straight from
  cached per-atom score vectors, the same numbers without a matrix (the
  log-linear model's fast path).
"""

from __future__ import annotations

import uuid
from collections import OrderedDict
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from dcg.errors import ModelError
from dcg.lexicon import GENERIC_NAME_WORDS, is_english_word
from dcg.space import SymbolSpace
from dcg.spatial import DIRECTION_ADJECTIVES, extreme
from dcg.text import within_one_edit
from dcg.tree import Phrase, Word

from .selection import context_selection_entries, world_selection_entries
from .tables import SpaceTables, build_tables, flat_values
from .templates import (
    GROUPS_SINCE_V2,
    GROUPS_SINCE_V3,
    GROUPS_SINCE_V4,
    T_CS,
    T_LS,
    T_WS,
    language_atoms,
    resolve_groups,
    stem,
)
from .vocab import ATOM_BITS, MAX_ATOMS, AtomVocab, FeatureIndex, pack

if TYPE_CHECKING:   # scipy.sparse is imported where a matrix is made: about 0.2 s of every start-up
    from scipy import sparse

#: A child context: for each child phrase, the rows (symbol indices) of its grounding set.
ChildContext = Sequence[Sequence[int]]

_EMPTY = np.zeros(0, dtype=np.int64)
_WORLD_KINDS = ("name", "name_sub", "name_part", "type")
_LANGUAGE_MEMO_SIZE = 8192   # phrase surfaces whose language atom ids are kept
_CONTEXT_CACHE_SIZE = 4096   # child-symbol sets per space whose entries are kept
_MERGE_MIN_ENTRIES = 4096    # child entries from which a context's are merged from sorted parts, not sorted
_MAX_POSITIONS = 64   # argument positions per symbol told apart by the coverage atoms


@dataclass
class PhraseBase:
    """The context-independent part of a phrase's feature matrix (T_LS and T_WS columns)."""

    rows: np.ndarray
    values: np.ndarray          # feature columns
    context_atoms: np.ndarray   # language atoms crossed with child/world atoms
    # child symbol -> codes (row * n_features + column) of the T_CS features it adds here
    child_codes: dict[int, np.ndarray] = field(default_factory=dict)


def _cross(t: SpaceTables, rows: np.ndarray, atoms: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pair each (row, atom) entry with every context symbol atom of its row (no object
    types, see :func:`features.tables.symbol_atoms`): (rows, symbol atoms, atoms)."""
    if rows.size == 0:
        return _EMPTY, _EMPTY, _EMPTY
    start = t.ctx_indptr[rows]
    counts = t.ctx_indptr[rows + 1] - start
    total = int(counts.sum())
    entry = np.repeat(np.arange(rows.size), counts)
    offset = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    return rows[entry], t.ctx_atoms[start[entry] + offset], atoms[entry]


def sorted_unique(a: np.ndarray) -> np.ndarray:
    """np.unique for small int arrays (sort + mask: several times faster than np.unique here)."""
    if a.size <= 1:
        return a
    b = np.sort(a)
    keep = np.empty(b.size, dtype=bool)
    keep[0] = True
    np.not_equal(b[1:], b[:-1], out=keep[1:])
    return b[keep]


def _merge_unique(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The sorted union of two sorted unique arrays, in O(len(a) + len(b) log len(a)) (no sort)."""
    if a.size < b.size:
        a, b = b, a
    if b.size == 0:
        return a
    pos = np.searchsorted(a, b)
    new = a[np.minimum(pos, a.size - 1)] != b
    b, pos = b[new], pos[new]
    out = np.empty(a.size + b.size, dtype=np.int64)
    at_b = pos + np.arange(b.size)
    from_a = np.ones(out.size, dtype=bool)
    from_a[at_b] = False
    out[at_b] = b
    out[from_a] = a
    return out


def union_sorted(arrays: Sequence[np.ndarray]) -> np.ndarray:
    """The sorted union of sorted unique int64 arrays: the largest is merged with the sorted
    union of the others (a context's entries are mostly one child symbol's, cached sorted)."""
    arrays = sorted((a for a in arrays if a.size), key=len)
    if not arrays:
        return _EMPTY
    if len(arrays) == 1:
        return arrays[0]
    rest = sorted_unique(np.concatenate(arrays[:-1])) if len(arrays) > 2 else arrays[0]
    return _merge_unique(arrays[-1], rest)


def _entry_codes(rows: np.ndarray, atoms: np.ndarray) -> np.ndarray:
    """Sorted unique codes row * MAX_ATOMS + atom of the (row, atom) entries with a known atom."""
    keep = atoms >= 0
    return sorted_unique(rows[keep] * MAX_ATOMS + atoms[keep])


def _lru_get(cache: OrderedDict[Any, Any], key: Hashable) -> Any:
    """The cached value (now the most recent), or None."""
    hit = cache.get(key)
    if hit is not None:
        cache.move_to_end(key)
    return hit


def _lru_put(cache: OrderedDict[Any, Any], key: Hashable, value: Any) -> None:
    """Cache ``value``, dropping the least recent entries beyond :data:`_CONTEXT_CACHE_SIZE`."""
    cache[key] = value
    while len(cache) > _CONTEXT_CACHE_SIZE:
        cache.popitem(last=False)


def _unique_entries(rows: np.ndarray, atoms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    keep = atoms >= 0
    code = sorted_unique(rows[keep] * MAX_ATOMS + atoms[keep])
    return code >> ATOM_BITS, code & (MAX_ATOMS - 1)     # codes are >= 0


def _match_names(seq: Sequence[str], index: Mapping[str, list[tuple[tuple[str, ...], int]]]) -> set[int]:
    """Objects one of whose names occurs as a contiguous stem sequence in ``seq``."""
    found: set[int] = set()
    for i, s in enumerate(seq):
        for name, obj in index.get(s, ()):
            if tuple(seq[i:i + len(name)]) == name:
                found.add(obj)
    return found


def _extremes(phrase: Phrase, t: SpaceTables, candidates: set[int]) -> list[int]:
    """Of several objects the phrase names, the one a direction adjective of its own picks out
    ("the left drill", "the top camera"), by the annotation's own definition
    (:func:`dcg.spatial.extreme`)."""
    if len(candidates) < 2:
        return []
    world = t.space.world
    ids = [world.objects[o].id for o in candidates]
    out: list[int] = []
    for w in phrase.words:
        relation = DIRECTION_ADJECTIVES.get(w.text.lower())
        picked = extreme(world, ids, relation) if relation else None
        if picked is not None and t.object_index[picked] not in out:
            out.append(t.object_index[picked])
    return out


#: stems of name words too generic to tell objects apart ("module" of "japanese experiment module")
_GENERIC_STEMS = frozenset(stem(w) for w in GENERIC_NAME_WORDS)


def _best_parts(seq: Sequence[str], index: Mapping[str, set[int]]) -> set[int]:
    """Objects named in part by the most distinct words of ``seq``, generic words ("module",
    "lab") only breaking ties: "the european module" is Columbus, not the Japanese module."""
    counts: dict[int, float] = {}
    for s in dict.fromkeys(seq):
        for o in index.get(s, ()):
            counts[o] = counts.get(o, 0) + (0.01 if s in _GENERIC_STEMS else 1)
    if not counts:
        return set()
    best = max(counts.values())
    return {o for o, c in counts.items() if c == best}


def _name_stem(s: str, t: SpaceTables, word: str) -> str:
    """``s``, or the one-word name stem of the world it is a typo of ("hamroni" -> "harmoni",
    "harmoney" -> "harmoni"); English words the lexicon knows are never typos ("right" is not
    "light")."""
    if len(s) < 5 or s in t.part_index or s in t.name_index or s in t.type_index or is_english_word(word):
        return s
    hit = t.fuzzy.get(word)
    if hit is None:
        # a typo of the stem or of the word as written, or a name clipped to its first
        # letters ("tranq" for tranquility)
        close = {w for w in t.fuzzy_words if within_one_edit(s, w)}
        close |= {ws for surface, ws in t.fuzzy_surface if within_one_edit(word, surface)}
        if not close:
            close = {w for w in t.clip_words if len(w) > len(s) and w.startswith(s)}
        hit = t.fuzzy[word] = next(iter(close)) if len(close) == 1 else s
    return hit


def _id_parts(word: str) -> list[str]:
    """A lower-cased word, an id typed as it is ("wrench_2") split into the words of its name."""
    return [part for part in word.lower().split("_") if part]


def _canonical_types(seq: list[str], t: SpaceTables) -> list[str]:
    """``seq`` with each other name of a type of the world replaced by the type's own stems
    ("the medical kit" -> "the medkit"): a synonym then names objects exactly as the type word
    does (whole name, part of a name), which the corpus teaches for every type word."""
    if not t.synonym_index or not any(s in t.synonym_index for s in seq):
        return seq
    out: list[str] = []
    i = 0
    while i < len(seq):
        for said, canonical in sorted(t.synonym_index.get(seq[i], ()), key=lambda e: -len(e[0])):
            if tuple(seq[i:i + len(said)]) == said:
                out += canonical
                i += len(said)
                break
        else:
            out.append(seq[i])
            i += 1
    return out


@dataclass
class PhraseParts:
    """A phrase's training features in factored form (see :meth:`Featurizer.phrase_parts`)."""

    language: int               # id of the phrase's language-atom tuple
    signatures: np.ndarray      # (n_symbols,) signature id of each row
    sparse_rows: np.ndarray     # rows of the T_WS / T_CS keys, ascending
    sparse_keys: np.ndarray


def _merge_sorted_runs(rows_a: np.ndarray, vals_a: np.ndarray, rows_b: np.ndarray, vals_b: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Merge two (rows ascending, values) runs into one, rows ascending, in O(n) (no sort)."""
    if rows_b.size == 0:
        return rows_a, vals_a
    if rows_a.size == 0:
        return rows_b, vals_b
    pos_a = np.arange(rows_a.size) + np.searchsorted(rows_b, rows_a, side="left")
    pos_b = np.arange(rows_b.size) + np.searchsorted(rows_a, rows_b, side="right")
    rows = np.empty(rows_a.size + rows_b.size, dtype=np.int64)
    vals = np.empty_like(rows)
    rows[pos_a], rows[pos_b] = rows_a, rows_b
    vals[pos_a], vals[pos_b] = vals_a, vals_b
    return rows, vals


@dataclass(frozen=True)
class RowSignatures:
    """The rows of a space grouped by their exact atom sequence (a CSR of atoms per row):
    rows with the same sequence get the same sums of per-atom weights, summed in that order."""

    local: np.ndarray        # (n_rows,) each row's signature
    entry_sig: np.ndarray    # the signature of each entry of the signatures' atom sequences
    uniq: np.ndarray         # the distinct atoms of those sequences
    uniq_local: np.ndarray   # each entry's position in ``uniq``
    n: int                   # the number of signatures


@dataclass(frozen=True)
class SpaceSignatures:
    sym: RowSignatures       # by symbol atoms (the T_LS features)
    ctx: RowSignatures       # by context atoms (the T_WS and T_CS features)


@dataclass(frozen=True)
class ContextPlan:
    """A child context's entries as :meth:`Featurizer.linear_logits` scores them: an entry's score
    depends only on its atom and its row's context signature."""

    rows: np.ndarray            # each entry's row (ascending, as :meth:`Featurizer._context_entries`)
    atoms: np.ndarray           # the distinct atoms of the entries
    local: np.ndarray           # each entry's position in ``atoms``
    sig: np.ndarray             # each entry's row's context signature


def context_plan(rows: np.ndarray, atoms: np.ndarray, n_atoms: int, ctx_sig_of_row: np.ndarray) -> ContextPlan:
    """The plan of a context's unique (row, atom) entries (atom ids below ``n_atoms``)."""
    if rows.size == 0:
        return ContextPlan(_EMPTY, _EMPTY, _EMPTY, _EMPTY)
    if atoms.size * 16 >= n_atoms:
        # many entries: the distinct atoms and each entry's position among them by counting
        present = np.bincount(atoms, minlength=n_atoms) > 0
        distinct = np.flatnonzero(present)
        position = (np.cumsum(present) - 1)[atoms]
    else:
        distinct = sorted_unique(atoms)
        position = np.searchsorted(distinct, atoms)
    return ContextPlan(rows, distinct, position, ctx_sig_of_row[rows])


def _row_signatures(indptr: np.ndarray, atoms: np.ndarray, first: np.ndarray, local: np.ndarray) -> RowSignatures:
    """RowSignatures from each signature's first row and each row's signature."""
    start = indptr[first]
    counts = indptr[first + 1] - start
    total = int(counts.sum())
    entry_sig = np.repeat(np.arange(first.size, dtype=np.int64), counts)
    offset = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    flat = atoms[np.repeat(start, counts) + offset]
    uniq, uniq_local = np.unique(flat, return_inverse=True)
    return RowSignatures(local.astype(np.int64).ravel(), entry_sig, uniq.astype(np.int64),
                         uniq_local.astype(np.int64).ravel(), int(first.size))


def _distinct_rows(indptr: np.ndarray, atoms: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first row of each distinct atom sequence among ``rows``, each of ``rows``' sequence)."""
    counts = indptr[rows + 1] - indptr[rows]
    width = int(counts.max()) if counts.size else 0
    if rows.size == 0 or width == 0:       # no rows, or all without atoms (one signature)
        return rows[:1], np.zeros(rows.size, dtype=np.int64)
    padded = np.full((rows.size, width), -1, dtype=np.int64)     # atoms are >= 0: -1 pads
    sel = np.repeat(np.arange(rows.size), counts)
    offset = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    padded[sel, offset] = atoms[indptr[rows][sel] + offset]
    _, first, inverse = np.unique(padded, axis=0, return_index=True, return_inverse=True)
    return rows[first], inverse.ravel()


def space_signatures(t: SpaceTables) -> SpaceSignatures:
    """Signatures of the space's rows by symbol atoms (``t.sym_sig``, interned by exact
    sequence) and by context atoms. A row's context atoms are the ones of its symbol atoms
    that are not object types, so rows of one symbol signature nearly always share them:
    that is checked entry by entry, and only the signatures' first rows are compared
    (else every row is)."""
    n = t.n
    if t.sym_sig is None:
        raise ModelError("the space's tables have no symbol signatures (build them with Featurizer.tables)")
    _, sym_first, sym_local = np.unique(t.sym_sig, return_index=True, return_inverse=True)
    sym_local = sym_local.ravel()
    sym = _row_signatures(t.sym_indptr, t.sym_atoms, sym_first, sym_local)
    ip, ca = t.ctx_indptr, t.ctx_atoms
    rep = sym_first[sym_local]                       # each row's symbol-signature representative
    counts = np.diff(ip)
    same = bool(np.array_equal(counts, counts[rep]))
    if same and ca.size:
        row_of = np.repeat(np.arange(n), counts)
        offset = np.arange(ca.size) - ip[row_of]
        same = bool(np.array_equal(ca, ca[ip[rep[row_of]] + offset]))
    if same:
        first_rep, rep_local = _distinct_rows(ip, ca, sym_first)
        ctx = _row_signatures(ip, ca, first_rep, rep_local[sym_local])
    else:
        first, local = _distinct_rows(ip, ca, np.arange(n, dtype=np.int64))
        ctx = _row_signatures(ip, ca, first, local)
    return SpaceSignatures(sym, ctx)


class _Interner:
    """Distinct int arrays numbered densely; ``flat()`` gives them as one CSR-like table."""

    def __init__(self) -> None:
        self._ids: dict[bytes, int] = {}
        self._arrays: list[np.ndarray] = []

    def __len__(self) -> int:
        return len(self._arrays)

    def id(self, atoms: np.ndarray) -> int:
        atoms = np.ascontiguousarray(atoms, dtype=np.int64)
        key = atoms.tobytes()
        i = self._ids.get(key)
        if i is None:
            i = self._ids[key] = len(self._arrays)
            self._arrays.append(atoms)
        return i

    def atoms(self, i: int) -> np.ndarray:
        return self._arrays[i]

    def flat(self) -> tuple[np.ndarray, np.ndarray]:
        sizes = np.array([a.size for a in self._arrays], dtype=np.int64)
        indptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        flat = np.concatenate(self._arrays) if self._arrays else np.zeros(0, dtype=np.int64)
        return indptr, flat


class Featurizer:
    """Feature templates of the DCG factor, switched on and off by group.

    ``fit``-time (growing) featurizers number every new atom; after
    :meth:`freeze_with` they map phrases to the fitted feature columns and
    ignore atoms and features they never saw.
    """

    STATE_VERSION = 4   # 2: child_ties, value_cover, value_words; 3: word_classes; 4: selection,
    # containers, numbers, colours (older: off)

    def __init__(self, groups: Mapping[str, bool] | None = None):
        self.groups = resolve_groups(groups)
        self.vocab = AtomVocab()
        self.index: FeatureIndex | None = None
        self.known_words: set[str] = set()
        # Distinct symbol-atom rows ("signatures") and language-atom tuples seen while fitting:
        # training rows are identified by (language, signature, sparse part, label).
        self.signatures = _Interner()
        self.languages = _Interner()
        self._language_memo: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self._token = uuid.uuid4().hex     # tells this featurizer's cached tables from others'

    # --- state -----------------------------------------------------------------------
    @property
    def fitted(self) -> bool:
        return self.index is not None

    @property
    def n_features(self) -> int:
        return len(self.index) if self.index is not None else 0

    def freeze_with(self, keys: np.ndarray) -> Featurizer:
        """Fix the vocabulary and the feature columns (``keys`` sorted, unique)."""
        self.vocab.freeze()
        self.index = FeatureIndex(keys)
        # Tables built while growing stay valid: atom ids never change, and
        # features outside the index are dropped at lookup.
        return self

    def to_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(JSON-able metadata, arrays) from which :meth:`from_state` rebuilds it exactly."""
        if self.index is None:
            raise ModelError("the featurizer is not fitted")
        meta = {"version": self.STATE_VERSION, "groups": self.groups, "atoms": self.vocab.atoms[1:],
                "known_words": sorted(self.known_words)}
        return meta, {"feature_keys": self.index.keys}

    @classmethod
    def from_state(cls, meta: Mapping[str, Any], arrays: Mapping[str, np.ndarray]) -> Featurizer:
        version = meta.get("version")
        if version not in (1, 2, 3, cls.STATE_VERSION):
            raise ModelError(f"feature state version {version!r} is not "
                             f"{cls.STATE_VERSION}; retrain the model")
        groups = dict(meta["groups"])
        # fitted before these groups existed: their features are not in it
        newer = ((GROUPS_SINCE_V2 if version == 1 else ()) + (GROUPS_SINCE_V3 if version in (1, 2) else ())
                 + (GROUPS_SINCE_V4 if version in (1, 2, 3) else ()))
        groups.update({g: False for g in newer if g not in groups})
        f = cls(groups)
        f.vocab = AtomVocab(meta["atoms"])
        f.known_words = set(meta["known_words"])
        return f.freeze_with(np.asarray(arrays["feature_keys"], dtype=np.int64))

    # --- per space -------------------------------------------------------------------
    def tables(self, space: SymbolSpace) -> SpaceTables:
        key = ("features.tables", self._token)
        t = space.cache.get(key)
        if t is None:
            t = build_tables(space, self.vocab, self.groups)
            t.sym_sig = self._signature_ids(t)
            space.cache[key] = t
        return t

    def _signature_ids(self, t: SpaceTables) -> np.ndarray:
        """Signature id of each row: its symbol atoms, interned (only distinct rows visit Python)."""
        counts = np.diff(t.sym_indptr)
        width = int(counts.max()) if counts.size else 0
        padded = np.full((t.n, width), -1, dtype=np.int64)
        padded[t.sym_row, np.arange(t.sym_atoms.size) - np.repeat(t.sym_indptr[:-1], counts)] = t.sym_atoms
        distinct, inverse = np.unique(padded, axis=0, return_inverse=True)
        ids = np.array([self.signatures.id(row[row >= 0]) for row in distinct], dtype=np.int64)
        return ids[inverse.ravel()]

    # --- per phrase ------------------------------------------------------------------
    def _language(self, phrase: Phrase) -> tuple[np.ndarray, np.ndarray]:
        """Ids of the phrase's language atoms (all, and those crossed with child atoms)."""
        if not self.vocab.frozen:
            full, context = language_atoms(phrase, self.groups)
            self.known_words.update(w.text.lower() for w in phrase.words)
            return self.vocab.ids(full), self.vocab.ids(context)
        # Frozen: the atoms depend only on the phrase's surface (label, own words and tags,
        # child labels), which recurs across utterances ("the drill"): memoised, bounded.
        key = (phrase.label, tuple((c.pos, c.text) if isinstance(c, Word) else c.label
                                   for c in phrase.children))
        hit = self._language_memo.get(key)
        if hit is None:
            full, context = language_atoms(phrase, self.groups)
            hit = (self.vocab.ids(full), self.vocab.ids(context))
            if len(self._language_memo) >= _LANGUAGE_MEMO_SIZE:
                self._language_memo.pop(next(iter(self._language_memo)))
            self._language_memo[key] = hit
        return hit

    def _world_entries(self, phrase: Phrase, t: SpaceTables) -> tuple[np.ndarray, np.ndarray]:
        """(row, atom) pairs saying the phrase names the row's object (or its type)."""
        if not self.groups["world_names"]:
            return _EMPTY, _EMPTY
        own = _canonical_types([_name_stem(stem(part), t, part) for w in phrase.words
                                for part in _id_parts(w.text)], t)
        if not own:
            return _EMPTY, _EMPTY
        named = _match_names(own, t.name_index)
        subtree = _match_names(_canonical_types([stem(part) for w in phrase.tokens() for part in _id_parts(w)], t),
                               t.name_index) - named
        # words that spell one object's whole name do not also name others in part
        # ("mini research module 1" is not "mini research module 2"); of the objects named in
        # part, those that most of the words name ("the american lab" is the US lab, though
        # "lab" alone is also part of "european lab")
        parts = set() if named else _best_parts(own, t.part_index)
        typed = {o for s in own for o in t.type_index.get(s, ())} | _match_names(own, t.type_phrase_index)
        if named:   # nor by their type ("drill two" is not drill_1)
            typed &= named
        rows: list[np.ndarray] = []
        atoms: list[np.ndarray] = []
        objects = [(kind, o) for kind, objs in zip(_WORLD_KINDS, (named, subtree, parts, typed)) for o in sorted(objs)]
        if self.groups["geometry"]:
            objects += [("extreme", o) for o in _extremes(phrase, t, named | parts | typed)]
        for kind, o in objects:
            r, a = self._object_entries(t, kind, o)
            rows.append(r)
            atoms.append(a)
        type_rows = [self._rows_array(t, "typeval", t.type_value_rows, s) for s in own if s in t.type_value_rows]
        if type_rows:
            rows.append(np.concatenate(type_rows) if len(type_rows) > 1 else type_rows[0])
            atoms.append(np.full(rows[-1].size, t.atom(self.vocab, "typeval"), dtype=np.int64))
        if self.groups["value_words"]:
            # valword: one of the phrase's own words is (the stem of) one of the candidate's
            # literal values ("the back" -> spatial_relation(back), "near" -> region(near,o2)):
            # what is learned for "left" transfers to values whose word was never seen.
            value_rows = [self._rows_array(t, "valword", t.word_value_rows, s)
                          for s in dict.fromkeys(own)
                          if s in t.word_value_rows]
            if value_rows:
                rows.append(np.concatenate(value_rows) if len(value_rows) > 1 else value_rows[0])
                atoms.append(np.full(rows[-1].size, t.atom(self.vocab, "valword"), dtype=np.int64))
        if t.selection is not None:
            r, a = world_selection_entries(t, self.vocab, self.groups, [w.text.lower() for w in phrase.words], own)
            if r.size:
                rows.append(r)
                atoms.append(a)
        if not rows:
            return _EMPTY, _EMPTY
        if len(rows) == 1:
            keep = atoms[0] >= 0
            r, a = rows[0][keep], atoms[0][keep]
            if r.size > 1 and (r[1:] <= r[:-1]).any():
                # value rows of several words come unordered (or repeated); callers merge runs by row
                return _unique_entries(r, a)
            return r, a
        if sum(r.size for r in rows) < _MERGE_MIN_ENTRIES:
            return _unique_entries(np.concatenate(rows), np.concatenate(atoms))
        # many entries (a type word in a large space): the objects' entries are cached as sorted
        # codes and merged, the same entries in the same order as sorting them all
        codes = [self._object_codes(t, kind, o) for kind, o in objects]
        codes += [_entry_codes(r, a) for r, a in zip(rows[len(objects):], atoms[len(objects):])]
        merged = union_sorted(codes)
        return merged >> ATOM_BITS, merged & (MAX_ATOMS - 1)

    @staticmethod
    def _rows_array(t: SpaceTables, tag: str, table: Mapping[str, list[int]], word: str) -> np.ndarray:
        """``table[word]`` (a list of rows of ``t``) as an array, cached under ``(tag, word)``."""
        key = (tag, word)
        cached = t.child_cache.get(key)
        if cached is None:
            cached = t.child_cache[key] = np.array(table[word], dtype=np.int64)
        return cached

    def _object_codes(self, t: SpaceTables, kind: str, obj: int) -> np.ndarray:
        """:func:`_entry_codes` of :meth:`_object_entries`, cached."""
        key = ("world_codes", kind, obj)
        cached = t.child_cache.get(key)
        if cached is None:
            cached = t.child_cache[key] = _entry_codes(*self._object_entries(t, kind, obj))
        return cached

    def _object_entries(self, t: SpaceTables, kind: str, obj: int) -> tuple[np.ndarray, np.ndarray]:
        """(rows, atoms ``<kind>:<role>``) of the rows that hold object ``obj``, cached."""
        key = ("world", kind, obj)
        cached = t.child_cache.get(key)
        if cached is None:
            sel = np.arange(t.obj_indptr[obj], t.obj_indptr[obj + 1])
            cached = (t.obj_entry_row[sel], self._entry_atoms(t, kind)[sel])
            t.child_cache[key] = cached
        return cached

    def _entry_atoms(self, t: SpaceTables, kind: str) -> np.ndarray:
        """Atom ids ``<kind>:<role>`` for every (object, row, role) entry of the space."""
        key = ("entry_atoms", kind)
        cached = t.child_cache.get(key)
        if cached is None:
            cached = np.array([t.atom(self.vocab, f"{kind}:{role}") for role in t.obj_entry_role],
                              dtype=np.int64)
            t.child_cache[key] = cached
        return cached

    def _child_entries(self, t: SpaceTables, g: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What a child grounding symbol ``g`` (a row of the space) says about candidate rows:
        (rows, atoms) pairs, ``coverage`` codes row * 64 + position of each candidate
        object argument whose object ``g`` also names (for the ``cover:`` atoms), and the
        same codes for every argument (object or not) that takes one of ``g``'s values
        (for the ``vcover:`` atoms, group ``value_cover``)."""
        cached = t.child_cache.get(g)
        if cached is not None:
            return cached
        sym = t.space.symbols[g]
        world = t.space.world
        vocab = self.vocab
        rows: list[int] = []
        atoms: list[int] = []
        coverage: list[int] = []
        vcoverage: list[int] = []
        values = list(flat_values(sym, world))
        if self.groups["value_cover"]:
            for _, value, _ in values:
                for r, _, pos, _ in t.value_rows.get(value, ()):
                    if r != g:
                        vcoverage.append(r * _MAX_POSITIONS + min(pos, _MAX_POSITIONS - 1))
        if self.groups["child_ties"] and len(values) > 1:
            self._tie_entries(t, sym.cls, values, g, rows, atoms)
        if self.groups["children"]:
            rows.append(g)
            atoms.append(t.atom(vocab, "same"))
            attrs = [f"{p}={v}" for p, v, is_obj in values if not is_obj]
            for path, value, value_is_obj in values:
                for r, role, pos, is_obj in t.value_rows.get(value, ()):
                    base = f"sh:{sym.cls}.{path}>{role}"
                    rows.append(r)
                    atoms.append(t.atom(vocab, base))
                    for a in attrs:
                        if a != f"{path}={value}":
                            rows.append(r)
                            atoms.append(t.atom(vocab, f"{base}|{a}"))
                    if is_obj and value_is_obj:
                        coverage.append(r * _MAX_POSITIONS + min(pos, _MAX_POSITIONS - 1))
        out_rows = [np.array(rows, dtype=np.int64)]
        out_atoms = [np.array(atoms, dtype=np.int64)]
        rel = t.relations
        relations = [rel.relation_index(v) for _, v, is_obj in values if not is_obj]
        relations = [r for r in relations if r >= 0]
        refs = [t.object_index[v] for _, v, is_obj in values if is_obj]
        has_object = t.row_object >= 0
        cand_rows = np.flatnonzero(has_object)
        cand_obj = t.row_object[has_object]
        for y in refs if relations else ():
            for r in relations:
                group, prefix = ("geometry", "geo") if rel.geometric[r] else ("containment", "topo")
                if not self.groups[group]:
                    continue
                for name, table in (("holds", rel.holds[r]), ("best", rel.best[r])):
                    hit = cand_rows[table[cand_obj, y]]
                    out_rows.append(hit)
                    out_atoms.append(np.full(hit.size, t.atom(vocab, f"{prefix}:{name}"), dtype=np.int64))
            if self.groups["geometry"]:
                for name, table in (("nearest", rel.nearest), ("farthest", rel.farthest)):
                    hit = cand_rows[table[cand_obj, y]]
                    out_rows.append(hit)
                    out_atoms.append(np.full(hit.size, t.atom(vocab, f"geo:{name}"), dtype=np.int64))
        result = (np.concatenate(out_rows), np.concatenate(out_atoms),
                  sorted_unique(np.array(coverage, dtype=np.int64)),
                  sorted_unique(np.array(vcoverage, dtype=np.int64)))
        if vocab.frozen or not (result[1] < 0).any():
            t.child_cache[g] = result
        return result

    def _tie_entries(self, t: SpaceTables, cls: str, values: Sequence[tuple[str, str, bool]], g: int,
                     rows: list[int], atoms: list[int]) -> None:
        """Tied values (group ``child_ties``): the candidate takes *two* of the child's values
        at once, value i in its argument A and value j in its argument B (A != B):
        ``tie:<child class>.<path i>><A>&<path j>><B>``. A child region(back,o2) thus tells
        constraint(reference=o2,reference_relation=back) from the candidates that take only
        one of them, which per-value atoms cannot do in a linear model. Generic over classes
        and attribute names; the value pairs of a symbol are few (its arguments), so this is
        a join of the value index on the row, once per child symbol and space."""
        by_value = [t.value_rows.get(v, ()) for _, v, _ in values]
        for i in range(len(values)):
            if not by_value[i]:
                continue
            for j in range(i + 1, len(values)):
                if not by_value[j] or values[i][1] == values[j][1]:
                    continue
                at_j: dict[int, list[tuple[str, int]]] = {}
                for r, role, pos, _ in by_value[j]:
                    at_j.setdefault(r, []).append((role, pos))
                for r, role_i, pos_i, _ in by_value[i]:
                    if r == g:
                        continue
                    for role_j, pos_j in at_j.get(r, ()):
                        if pos_j != pos_i:
                            rows.append(r)
                            atoms.append(t.atom(self.vocab, f"tie:{cls}.{values[i][0]}>{role_i}"
                                                            f"&{values[j][0]}>{role_j}"))

    def _context_entries(self, t: SpaceTables, context: ChildContext) -> tuple[np.ndarray, np.ndarray]:
        """Unique (row, atom) pairs of one child context.

        They depend only on the set of child symbols, so they are cached per space (the
        same objects are mentioned again and again in a session); the cache is bounded.
        """
        symbols = tuple(sorted({g for child in context for g in child}))
        if not symbols:
            return _EMPTY, _EMPTY
        key = tuple(tuple(child) for child in context)
        cache = t.child_cache.setdefault(("contexts",), OrderedDict())
        hit = _lru_get(cache, key)
        if hit is not None:
            return hit
        parts = [self._child_entries(t, g) for g in symbols]
        extra = [self._coverage_entries(t, parts)]
        if self.groups["value_cover"]:
            extra.append(_cover_atoms(t, self.vocab, [p[3] for p in parts], t.n_values, "vcover"))
        if self.groups["children"]:
            extra.append(self._ambiguity_entries(t, context))
        if t.selection is not None:
            extra.append(context_selection_entries(t, self.vocab, self.groups, context))
        if sum(p[0].size for p in parts) < _MERGE_MIN_ENTRIES:
            result = _unique_entries(np.concatenate([p[0] for p in parts] + [r for r, _ in extra]),
                                     np.concatenate([p[1] for p in parts] + [a for _, a in extra]))
        else:
            # entry codes row * MAX_ATOMS + atom, each part sorted and unique (a child symbol's
            # cached), merged: the same entries, in the same order, as sorting them all
            codes = [self._child_codes(t, g, p) for g, p in zip(symbols, parts)]
            codes += [_entry_codes(r, a) for r, a in extra]
            merged = union_sorted(codes)
            result = (merged >> ATOM_BITS, merged & (MAX_ATOMS - 1))    # codes are >= 0
        if self.vocab.frozen:      # while fitting, atoms are still being numbered
            _lru_put(cache, key, result)
        return result

    def _child_codes(self, t: SpaceTables, g: int,
                     entries: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
        """:func:`_entry_codes` of a child symbol's entries, cached with them."""
        key = ("child_codes", g)
        hit = t.child_cache.get(key)
        if hit is None:
            hit = _entry_codes(entries[0], entries[1])
            if t.child_cache.get(g) is entries:     # cached entries: their codes are final too
                t.child_cache[key] = hit
        return hit

    def _ambiguity_entries(self, t: SpaceTables, context: ChildContext) -> tuple[np.ndarray, np.ndarray]:
        """amb -- the candidate takes an object that one child grounds *together with
        others* ("the drill" when there are two): a command on it would be a guess, which
        the shared-value atoms alone cannot tell from a child that names it alone."""
        symbols = t.space.symbols
        hit: list[int] = []
        for child in context:
            objs = [g for g in child if symbols[g].cls == "object"]
            if len(objs) > 1:
                for g in objs:
                    hit += [r for r, _, _, is_obj in t.value_rows.get(str(symbols[g].args[0]), ())
                            if is_obj]
        if not hit:
            return _EMPTY, _EMPTY
        rows = sorted_unique(np.array(hit, dtype=np.int64))
        return rows, np.full(rows.size, t.atom(self.vocab, "amb"), dtype=np.int64)

    def _coverage_entries(self, t: SpaceTables,
                          parts: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
                          ) -> tuple[np.ndarray, np.ndarray]:
        """cover:all -- every object argument of the candidate is named by some child
        grounding (connected(harmony,jem) from "node 2 and jem"); cover:part -- some are."""
        if not self.groups["children"] or not parts:
            return _EMPTY, _EMPTY
        return _cover_atoms(t, self.vocab, [p[2] for p in parts], t.n_object_values, "cover")

    # --- keys (fitting) ----------------------------------------------------------------
    def phrase_parts(self, phrase: Phrase, space: SymbolSpace, context: ChildContext) -> PhraseParts:
        """A phrase's features in factored form (grows the vocabulary while fitting).

        Row j's features are the T_LS keys of (language atoms) x (row j's symbol atoms),
        which depend only on the phrase's language id and row j's signature id, plus the
        few rows' sparse T_WS/T_CS keys. Training merges identical rows on this form
        before materialising any T_LS key.
        """
        t = self.tables(space)
        full, ctx = self._language(phrase)
        w_rows, w_atoms = self._world_entries(phrase, t)
        r_w, s, a = _cross(t, w_rows, w_atoms)
        k_w = pack(T_WS, a, s)
        c_rows, c_atoms = self._context_entries(t, context)
        r_c, s, a = _cross(t, c_rows, c_atoms)
        k_c = pack(T_CS, ctx[None, :], s[:, None], a[:, None]).ravel()
        rows, keys = _merge_sorted_runs(r_w, k_w, np.repeat(r_c, ctx.size), k_c)
        return PhraseParts(language=self.languages.id(full), signatures=t.sym_sig,  # type: ignore[arg-type]
                           sparse_rows=rows, sparse_keys=keys)

    def phrase_keys(self, phrase: Phrase, space: SymbolSpace,
                    context: ChildContext) -> tuple[np.ndarray, np.ndarray]:
        """(rows, packed feature keys) of a phrase in one child context; grows the vocabulary."""
        parts = self.phrase_parts(phrase, space, context)
        t = self.tables(space)
        lang = self.languages.atoms(parts.language)
        rows = [np.tile(t.sym_row, lang.size), parts.sparse_rows]
        keys = [pack(T_LS, lang[:, None], t.sym_atoms[None, :]).ravel(), parts.sparse_keys]
        return np.concatenate(rows), np.concatenate(keys)

    # --- matrices (inference) ------------------------------------------------------------
    def phrase_base(self, phrase: Phrase, space: SymbolSpace) -> PhraseBase:
        """Columns of the context-independent features (T_LS, T_WS) of a phrase."""
        index = self._require_index()
        t = self.tables(space)
        full, ctx = self._language(phrase)
        cols = index.lookup(pack(T_LS, full[:, None], t.uniq_atoms[None, :]))[:, t.sym_local].ravel()
        rows = np.tile(t.sym_row, full.size)
        w_rows, w_atoms = self._world_entries(phrase, t)
        r, s, a = _cross(t, w_rows, w_atoms)
        rows = np.concatenate([rows, r])
        cols = np.concatenate([cols, index.lookup(pack(T_WS, a, s))])
        keep = cols >= 0
        return PhraseBase(rows[keep], cols[keep], ctx)

    def _cs_codes(self, t: SpaceTables, base: PhraseBase, rows: np.ndarray, atoms: np.ndarray,
                  shift: np.ndarray | None = None) -> np.ndarray:
        """Codes row * n_features + column (+ ``shift`` per entry) of the T_CS features
        of (row, child atom) entries."""
        index = self._require_index()
        keep = atoms >= 0
        r, s, e = _cross(t, rows[keep], np.flatnonzero(keep))
        ctx = base.context_atoms
        cols = index.lookup(pack(T_CS, ctx[None, :], s[:, None], atoms[e][:, None])).ravel()
        codes = np.repeat(r if shift is None else r + shift[e] // len(index), ctx.size) * len(index) + cols
        return codes[cols >= 0]

    def phrase_rows(self, phrase: Phrase, space: SymbolSpace, contexts: Sequence[ChildContext],
                    base: PhraseBase | None = None) -> tuple[np.ndarray, np.ndarray, int]:
        """Nonzeros (rows, columns) of the phrase's feature matrix for several child contexts,
        stacked: row ``k * len(space) + j`` is symbol j under context k. Returns the row count too.

        The features a child symbol adds depend only on the phrase and that symbol, so they are
        computed once per phrase and symbol (``base.child_codes``) and shared by every context
        that contains it; a context's features are the union (binary features) of its symbols'.
        All contexts are then merged with a few array operations, whatever their number.
        """
        base = base if base is not None else self.phrase_base(phrase, space)
        t = self.tables(space)
        n = len(space)
        n_ctx = len(contexts)
        n_features = self.n_features
        parts: list[np.ndarray] = []
        part_ctx: list[int] = []
        cover: list[np.ndarray] = []
        cover_ctx: list[int] = []
        vcover: list[np.ndarray] = []
        vcover_ctx: list[int] = []
        for k, context in enumerate(contexts):
            for child in context:
                for g in child:
                    codes = base.child_codes.get(g)
                    entry = self._child_entries(t, g)
                    if codes is None:
                        codes = base.child_codes[g] = self._cs_codes(t, base, entry[0], entry[1])
                    parts.append(codes)
                    part_ctx.append(k)
                    if entry[2].size:
                        cover.append(entry[2])
                        cover_ctx.append(k)
                    if entry[3].size:
                        vcover.append(entry[3])
                        vcover_ctx.append(k)
        for on, cov, cov_ctx, totals, prefix in (
                (self.groups["children"], cover, cover_ctx, t.n_object_values, "cover"),
                (self.groups["value_cover"], vcover, vcover_ctx, t.n_values, "vcover")):
            if not (cov and on):
                continue
            # Coverage (<prefix>:all / :part) of all contexts at once: code k*n*64 + row*64 + position.
            codes = sorted_unique(np.concatenate(cov) + np.repeat(
                np.array(cov_ctx, dtype=np.int64) * (n * _MAX_POSITIONS), [c.size for c in cov]))
            covered = codes // _MAX_POSITIONS                      # k * n + row, sorted
            starts = np.flatnonzero(np.concatenate(([True], covered[1:] != covered[:-1])))
            covered = covered[starts]
            counts = np.diff(np.append(starts, codes.size))
            full = counts >= totals[covered % n]
            atoms = np.where(full, t.atom(self.vocab, f"{prefix}:all"), t.atom(self.vocab, f"{prefix}:part"))
            parts.append(self._cs_codes(t, base, covered % n, atoms, (covered // n) * n * n_features))
            part_ctx.append(0)    # the shift is already in the codes
        if t.selection is not None:
            for k, context in enumerate(contexts):
                sel_rows, sel_atoms = context_selection_entries(t, self.vocab, self.groups, context)
                if sel_rows.size:
                    parts.append(self._cs_codes(t, base, sel_rows, sel_atoms))
                    part_ctx.append(k)
        if self.groups["children"]:
            # amb: a child that grounds several objects at once (as training's context entries)
            for k, context in enumerate(contexts):
                amb_rows, amb_atoms = self._ambiguity_entries(t, context)
                if amb_rows.size:
                    parts.append(self._cs_codes(t, base, amb_rows, amb_atoms))
                    part_ctx.append(k)
        rows = [(base.rows[None, :] + (np.arange(n_ctx, dtype=np.int64) * n)[:, None]).ravel()]
        cols = [np.tile(base.values, n_ctx)]
        if parts:
            shifts = np.repeat(np.array(part_ctx, dtype=np.int64) * (n * n_features), [p.size for p in parts])
            codes = sorted_unique(np.concatenate(parts) + shifts)
            rows.append(codes // n_features)
            cols.append(codes % n_features)
        return np.concatenate(rows), np.concatenate(cols), n_ctx * n

    def phrase_matrix(self, phrase: Phrase, space: SymbolSpace,
                      contexts: Sequence[ChildContext], base: PhraseBase | None = None) -> sparse.csr_matrix:
        """The stacked feature matrix (see :meth:`phrase_rows`) as scipy CSR."""
        rows, cols, n_rows = self.phrase_rows(phrase, space, contexts, base)
        return rows_to_csr(rows, cols, n_rows, self.n_features)

    def linear_logits(self, phrase: Phrase, space: SymbolSpace, contexts: Sequence[ChildContext],
                      coef: np.ndarray, intercept: float) -> np.ndarray:
        """w . f + b of every symbol under every context, (len(contexts), n_symbols), without
        building the feature matrix: the same numbers as ``phrase_matrix(...) @ coef + b``.

        A linear score is a sum over features, and every feature is an atom conjunction, so
        the score splits into per-atom vectors that depend only on the space and the weights:
        ``ls[l]`` sums the weights of (language atom l) x (a row's symbol atoms), ``ws[a]`` of
        (world-name atom a) x (a row's context atoms), ``cs[l, a]`` of (context language atom
        l) x (a row's context atoms) x (child atom a). Rows with the same atoms get the same
        sums, so the vectors are kept per *signature* (a distinct atom sequence: a few hundred
        in a space of 35,000 h2sl symbols), computed on first use and cached with the space;
        a row's value is its signature's, summed in the same order as per row, so the numbers
        are the same to the last bit. A child context's entries are the union over its
        symbols (binary features), as in training (:meth:`phrase_parts`) and in
        :meth:`phrase_rows`, and what scoring them needs that
        does not depend on the phrase (each entry's atom and its row's signature) is kept per
        context (:meth:`_context_plan`): a phrase then costs a few dict lookups, one gather
        per entry and one ``bincount`` per context.
        """
        index = self._require_index()
        t = self.tables(space)
        sig = self._signatures(t)
        cache = self._linear_cache(t, coef)
        n = len(space)
        n_ctx = len(contexts)
        full, ctx = self._language(phrase)
        ls = cache["ls"]
        vectors = []
        for l in full.tolist():
            v = ls.get(l)
            if v is None:
                # look up each distinct atom of the signatures once, then spread to the entries
                cols = index.lookup_or_end(pack(T_LS, l, sig.sym.uniq))[sig.sym.uniq_local]
                v = ls[l] = np.bincount(sig.sym.entry_sig, weights=cache["w"][cols], minlength=sig.sym.n)
            vectors.append(v)
        base = (np.add.reduce(vectors) if vectors else np.zeros(sig.sym.n))[sig.sym.local]
        base += intercept
        w_rows, w_atoms = self._world_entries(phrase, t)
        if w_rows.size:
            distinct = sorted_unique(w_atoms)
            table = self._atom_table(t, sig, cache, "ws", distinct, ())
            base += np.bincount(w_rows, weights=table[np.searchsorted(distinct, w_atoms), sig.ctx.local[w_rows]],
                                minlength=n)
        plans = [self._context_plan(t, sig, context) for context in contexts]
        if not any(plan.rows.size for plan in plans):
            return np.broadcast_to(base, (n_ctx, n)).copy()
        union = sorted_unique(np.concatenate([plan.atoms for plan in plans]))
        table = self._atom_table(t, sig, cache, "cs", union, ctx.tolist())
        n_sig = sig.ctx.n
        if n_ctx * n <= 1 << 16:
            # small: all contexts' entries at once, row k * n + r of context k (fewer calls)
            live = [(k, plan) for k, plan in enumerate(plans) if plan.rows.size]
            rows_k = np.concatenate([plan.rows + k * n if k else plan.rows for k, plan in live])
            cells = np.concatenate([np.searchsorted(union, plan.atoms)[plan.local] for _, plan in live])
            cells *= n_sig
            cells += np.concatenate([plan.sig for _, plan in live])
            stacked = np.bincount(rows_k, weights=table.ravel()[cells], minlength=n_ctx * n).reshape(n_ctx, n)
            stacked += base
            return stacked
        scores = np.empty((n_ctx, n))
        # Large: one context at a time, each entry the cell of its atom (in its context's own
        # rows of the table) and its row's signature: arrays that stay in cache, where all
        # contexts' entries at once were tens of MB on 35,000-symbol spaces (the same sums).
        # Contexts with the same entries (their other child symbols add none) are scored once.
        scored: dict[tuple[int, int], list[int]] = {}
        for k, plan in enumerate(plans):
            if not plan.rows.size:
                scores[k] = base
                continue
            same = scored.setdefault((plan.rows.size, plan.atoms.size), [])
            j = next((j for j in same if np.array_equal(plan.rows, plans[j].rows)
                      and np.array_equal(plan.atoms, plans[j].atoms)
                      and np.array_equal(plan.local, plans[j].local)), None)
            if j is not None:
                scores[k] = scores[j]
                continue
            same.append(k)
            own = table[np.searchsorted(union, plan.atoms)].ravel()
            np.add(np.bincount(plan.rows, weights=own[plan.local * n_sig + plan.sig], minlength=n), base,
                   out=scores[k])
        return scores

    def _linear_cache(self, t: SpaceTables, coef: np.ndarray) -> dict:
        """Per-space score vectors of one weight vector (see :meth:`linear_logits`)."""
        key = ("linear", id(coef))
        cache = t.child_cache.get(key)
        if cache is None or cache["coef"] is not coef:
            cache = {"coef": coef, "w": np.append(coef, 0.0), "ls": {}, "ws": {}, "cs": {}}
            t.child_cache[key] = cache
        return cache

    def _atom_table(self, t: SpaceTables, sig: SpaceSignatures, cache: dict, kind: str,
                    distinct: np.ndarray, ctx: Sequence[int]) -> np.ndarray:
        """(len(distinct), context signatures): the world-name (``ws``) or child (``cs``, summed
        over the context language atoms ``ctx``) score vector of each atom in ``distinct``."""
        index = self._require_index()
        store = cache[kind]
        n_sig = sig.ctx.n
        stack = []
        for a in distinct.tolist():
            if kind == "ws":
                v = store.get(a)
                if v is None:
                    cols = index.lookup_or_end(pack(T_WS, a, sig.ctx.uniq))[sig.ctx.uniq_local]
                    v = store[a] = np.bincount(sig.ctx.entry_sig, weights=cache["w"][cols], minlength=n_sig)
                stack.append(v)
                continue
            parts = []
            for l in ctx:
                v = store.get((l, a))
                if v is None:
                    cols = index.lookup_or_end(pack(T_CS, l, sig.ctx.uniq, a))[sig.ctx.uniq_local]
                    v = store[(l, a)] = np.bincount(sig.ctx.entry_sig, weights=cache["w"][cols], minlength=n_sig)
                parts.append(v)
            stack.append(np.add.reduce(parts) if parts else np.zeros(n_sig))
        return np.stack(stack) if stack else np.zeros((0, n_sig))

    def _signatures(self, t: SpaceTables) -> SpaceSignatures:
        """The space's rows grouped by symbol atoms and by context atoms (cached)."""
        hit = t.child_cache.get(("signatures",))
        if hit is None:
            hit = t.child_cache[("signatures",)] = space_signatures(t)
        return hit

    def _context_plan(self, t: SpaceTables, sig: SpaceSignatures, context: ChildContext) -> ContextPlan:
        """What scoring one child context's entries needs of the context alone (cached with
        the context's entries, and bounded like them)."""
        key = tuple(tuple(child) for child in context)
        cache = t.child_cache.setdefault(("context_plans",), OrderedDict())
        hit = _lru_get(cache, key)
        if hit is not None:
            return hit
        rows, atoms = self._context_entries(t, context)
        plan = context_plan(rows, atoms, len(self.vocab), sig.ctx.local)
        if self.vocab.frozen:      # while fitting, atoms are still being numbered
            _lru_put(cache, key, plan)
        return plan

    def _require_index(self) -> FeatureIndex:
        if self.index is None:
            raise ModelError("the featurizer is not fitted; train a model first")
        return self.index


def _cover_atoms(t: SpaceTables, vocab: AtomVocab, code_lists: Sequence[np.ndarray], totals: np.ndarray,
                 prefix: str) -> tuple[np.ndarray, np.ndarray]:
    """(rows, ``<prefix>:all`` / ``<prefix>:part`` atoms) from coverage codes row * 64 + position:
    all -- as many distinct positions of the row are covered as it has (``totals``)."""
    code_lists = [c for c in code_lists if c.size]
    if not code_lists:
        return _EMPTY, _EMPTY
    # each list is sorted and unique: merged when large, else sorted together (fewer calls)
    big = sum(c.size for c in code_lists) >= _MERGE_MIN_ENTRIES
    codes = union_sorted(code_lists) if big else sorted_unique(np.concatenate(code_lists))
    covered = codes // _MAX_POSITIONS          # sorted, since codes are
    starts = np.flatnonzero(np.concatenate(([True], covered[1:] != covered[:-1])))
    covered_rows = covered[starts]
    counts = np.diff(np.append(starts, covered.size))
    full = counts >= totals[covered_rows]
    return covered_rows, np.where(full, t.atom(vocab, f"{prefix}:all"), t.atom(vocab, f"{prefix}:part"))


def rows_to_csr(rows: np.ndarray, cols: np.ndarray, n_rows: int, n_cols: int) -> sparse.csr_matrix:
    """A binary CSR matrix from (row, column) pairs that are already unique."""
    order = np.argsort(rows, kind="stable")
    indptr = np.zeros(n_rows + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n_rows), out=indptr[1:])
    indices = cols[order].astype(np.int32 if n_cols < 2**31 else np.int64)
    from scipy import sparse

    return sparse.csr_matrix((np.ones(indices.size), indices, indptr), shape=(n_rows, n_cols))
