"""Per-space tables: everything about a symbol space that does not depend on the phrase.

Built once per (featurizer, space) and kept in :attr:`dcg.space.SymbolSpace.cache`,
so grounding an utterance costs only the phrase-dependent array operations.

Symbols are read generically: class name, positional arguments (named by the
class's roles when it is registered in :data:`dcg.symbols.SYMBOL_CLASSES`,
``arg0``, ``arg1``... otherwise), keyword attributes and nested symbols (their
values get a dotted path such as ``arg1:object.arg0``). A string value is an
*object* when its role is ``object``/``place`` of a registered class, or, for
unregistered classes (h2sl's), when it is the id of a world object.
"""

from __future__ import annotations

import weakref
from collections.abc import Hashable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dcg.lexicon import NOT_NAME_PARTS, TYPE_SYNONYMS, numbered_names, pos_of
from dcg.space import CONTAINER_TYPES, SymbolSpace
from dcg.symbols import SYMBOL_CLASSES, Symbol
from dcg.world import World

from .geometry import RelationTables, relation_tables
from .selection import (
    SelectionTables,
    SetDescriber,
    build_selection,
    colour_of,
    is_observed,
    set_description_atoms,
)
from .templates import FUNCTION_WORDS, stem, stems
from .vocab import AtomVocab

#: Roles whose values are world objects (the task classes' capsule roles included, dcg.symbols).
OBJECT_ROLES = frozenset({"object", "place", "next", "until", "after", "goal", "hatch", "trigger"})
#: The groups that need :class:`features.selection.SelectionTables`.
SELECTION_GROUPS = ("selection", "containers", "numbers", "colours")


def flat_values(sym: Symbol, world: World, prefix: str = "") -> Iterator[tuple[str, str, bool]]:
    """(role path, string value, is an object id) for every value, nested ones included."""
    registered = sym.cls in SYMBOL_CLASSES
    for role, value in sym.role_values():
        path = prefix + role
        if isinstance(value, Symbol):
            yield from flat_values(value, world, f"{path}:{value.cls}.")
        else:
            is_obj = (role in OBJECT_ROLES) if registered else (value in world)
            yield path, value, is_obj and value in world


def object_kind(world: World, object_id: str) -> str:
    """capsule, robot, container or item. A container type counts as a container only in
    a world where something is inside something: in a world without containment (h2sl's
    tabletops and rooms) a box is one more object to walk to, and calling it a container
    would only keep it from sharing the weights learned for the other objects."""
    o = world[object_id]
    if o.is_capsule:
        return "capsule"
    if o.id == world.robot or o.type == "robot":
        return "robot"
    if o.type in CONTAINER_TYPES and _has_containment(world):
        return "container"
    return "item"


def _has_containment(world: World) -> bool:
    hit = _CONTAINMENT.get(id(world))
    if hit is None or hit[0] is not world:
        hit = _CONTAINMENT[id(world)] = (world, any(o.inside is not None for o in world.objects))
        if len(_CONTAINMENT) > 4096:
            _CONTAINMENT.pop(next(iter(_CONTAINMENT)))
    return hit[1]


_CONTAINMENT: dict[int, tuple[World, bool]] = {}


class _SymbolReader:
    """Reads symbols' values and atoms for one world, remembering what repeats.

    A space's symbols share most of their parts: the nested symbols of a generated h2sl space
    are the same objects in thousands of parents, and an argument's atoms depend only on
    (class, role path, value). Reading each part once is what keeps building the tables of a
    35,000-symbol space well under a second; the values and atoms are exactly those of
    :func:`flat_values` and of reading each symbol afresh.
    """

    def __init__(self, world: World, attributes: bool, sets: bool = False,
                 colours: Mapping[str, str] | None = None):
        self.world = world
        self.attributes = attributes
        self.colours = colours or {}
        self.sets = SetDescriber(world) if sets else None
        self._nested: dict[tuple[int, str], list[tuple[str, str, bool]]] = {}
        self._pieces: dict[tuple[str, str, str, bool], list[tuple[str, bool]]] = {}
        self._piece_ids: dict[tuple[str, str, str, bool], tuple[list[int], list[bool]]] = {}
        self._class_ids: dict[str, int] = {}

    def values(self, sym: Symbol) -> list[tuple[str, str, bool]]:
        """``list(flat_values(sym, world))``, nested symbols read once per (object, role)."""
        world = self.world
        registered = sym.cls in SYMBOL_CLASSES
        out: list[tuple[str, str, bool]] = []
        for role, value in sym.role_values():
            if isinstance(value, Symbol):
                # keyed by identity: the nested symbol is alive (held by the space) meanwhile
                key = (id(value), role)
                hit = self._nested.get(key)
                if hit is None:
                    hit = self._nested[key] = list(flat_values(value, world, f"{role}:{value.cls}."))
                out += hit
            else:
                is_obj = (role in OBJECT_ROLES) if registered else (value in world)
                out.append((role, value, is_obj and value in world))
        return out

    def _piece(self, cls: str, path: str, value: str, is_obj: bool) -> list[tuple[str, bool]]:
        key = (cls, path, value, is_obj)
        hit = self._pieces.get(key)
        if hit is not None:
            return hit
        world = self.world
        out: list[tuple[str, bool]] = []
        described = self.sets.describe(value) if self.sets is not None and not is_obj else None
        if described is not None:
            out = set_description_atoms(cls, path, described)
        elif is_obj:
            if self.colours:
                out.append((f"{cls}|{path}.color={self.colours.get(value, 'none')}", False))
            # The kind (capsule, robot, container, item) is what transfers to object
            # types no training world had; the type itself is what words name.
            out.append((f"{cls}|{path}.kind={object_kind(world, value)}", True))
            out.append((f"{cls}|{path}.type={world[value].type}", False))
        else:
            out.append((f"{cls}|{path}={value}", True))
        self._pieces[key] = out
        return out

    def atoms(self, cls: str, values: list[tuple[str, str, bool]]) -> tuple[list[str], list[bool]]:
        """Symbol atoms and, for each, whether it is a context atom (not an object type).
        With ``sets``, an object-set value gets the atoms of
        :func:`features.selection.set_atoms` instead of its world-specific literal; with
        ``colours``, an object value gets its colour."""
        atoms = [f"cls={cls}"]
        flags = [True]
        if self.attributes:
            for path, value, is_obj in values:
                for a, f in self._piece(cls, path, value, is_obj):
                    atoms.append(a)
                    flags.append(f)
        if len(set(atoms)) < len(atoms):       # a repeated value (e.g. two objects of one type)
            seen: set[str] = set()
            keep = [not (a in seen or seen.add(a)) for a in atoms]  # type: ignore[func-returns-value]
            atoms = [a for a, k in zip(atoms, keep) if k]
            flags = [f for f, k in zip(flags, keep) if k]
        return atoms, flags


    def atom_ids(self, cls: str, values: list[tuple[str, str, bool]],
                 vocab: AtomVocab) -> tuple[list[int], list[bool]]:
        """The ids in ``vocab`` of :meth:`atoms` (-1: unknown to a frozen vocabulary), and the
        flags. A growing vocabulary numbers new atoms in the same order as numbering the atoms
        of every symbol in turn would: an argument's atoms are numbered when they are first
        read, which is the first time they occur."""
        cid = self._class_ids.get(cls)
        if cid is None:
            cid = self._class_ids[cls] = vocab.id(f"cls={cls}")
        ids = [cid]
        flags = [True]
        if self.attributes:
            for path, value, is_obj in values:
                key = (cls, path, value, is_obj)
                hit = self._piece_ids.get(key)
                if hit is None:
                    piece = self._piece(cls, path, value, is_obj)
                    hit = self._piece_ids[key] = ([vocab.id(a) for a, _ in piece], [f for _, f in piece])
                ids += hit[0]
                flags += hit[1]
        if len(set(ids)) < len(ids):
            # a repeated value (e.g. two objects of one type): as :meth:`atoms` (two unknown
            # atoms are both -1 here, and dropped as unknown anyway)
            seen: set[int] = set()
            keep = [not (a in seen or seen.add(a)) for a in ids]  # type: ignore[func-returns-value]
            ids = [a for a, k in zip(ids, keep) if k]
            flags = [f for f, k in zip(flags, keep) if k]
        return ids, flags


def _atoms_with_flags(sym: Symbol, world: World, attributes: bool,
                      values: list[tuple[str, str, bool]], sets: bool = False,
                      colours: Mapping[str, str] | None = None) -> tuple[list[str], list[bool]]:
    """Symbol atoms of one symbol and, for each, whether it is a context atom (see
    :meth:`_SymbolReader.atoms`)."""
    return _SymbolReader(world, attributes, sets, colours).atoms(sym.cls, values)


def symbol_atoms(sym: Symbol, world: World, attributes: bool, object_types: bool = True) -> list[str]:
    """Symbol-side atoms: the class, and per argument its value or its object's kind and type.

    The context templates (T_WS, T_CS) use the atoms without object types
    (``object_types=False``): "a child names the candidate's object" must carry the
    same weight for a wrench as for a drill, or it would not transfer to object types
    no training world had.
    """
    atoms, flags = _atoms_with_flags(sym, world, attributes, list(flat_values(sym, world)))
    return atoms if object_types else [a for a, f in zip(atoms, flags) if f]


@dataclass
class SpaceTables:
    """Symbol-side arrays of one space under one featurizer's atom vocabulary.

    The tables live in their space's :attr:`~dcg.space.SymbolSpace.cache` and refer back to it
    weakly: a strong reference would make a cycle, which only the cyclic collector frees, so a
    long chat session (a new space after each change of the world) would keep every dropped
    space's tables and score caches until a full collection, rare in a large process."""

    space_ref: weakref.ReferenceType[SymbolSpace]
    # symbol atoms as CSR: row r has atoms sym_atoms[sym_indptr[r]:sym_indptr[r+1]]
    sym_indptr: np.ndarray
    sym_atoms: np.ndarray
    sym_row: np.ndarray          # the row of each entry of sym_atoms
    uniq_atoms: np.ndarray       # distinct symbol atoms of the space
    sym_local: np.ndarray        # position of each entry of sym_atoms in uniq_atoms
    # the same without object-type atoms (crossed with world-name and child atoms)
    ctx_indptr: np.ndarray
    ctx_atoms: np.ndarray
    object_index: dict[str, int]
    row_object: np.ndarray       # first object argument of each row (index into world.objects), -1: none
    # (row, role) of every object-valued argument, grouped by object (CSR over objects)
    obj_indptr: np.ndarray
    obj_entry_row: np.ndarray
    obj_entry_role: list[str]
    name_index: dict[str, list[tuple[tuple[str, ...], int]]]   # first stem -> (name stems, object)
    part_index: dict[str, set[int]]                            # content stem of a name -> objects
    type_index: dict[str, set[int]]                            # stem of an object type -> objects
    # first stem -> (stems, object) of a type said in several words ("medical kit" is the medkit)
    type_phrase_index: dict[str, list[tuple[tuple[str, ...], int]]]
    clip_words: tuple[str, ...]                                # name stems of modules, which people clip
    type_value_rows: dict[str, list[int]]                      # stem of a type value -> rows (object_type(T))
    word_value_rows: dict[str, list[int]]                      # stem of another one-word value -> rows
    value_rows: dict[str, list[tuple[int, str, int, bool]]]    # value -> (row, role path, position, is object)
    n_object_values: np.ndarray  # object-valued argument positions of each row
    n_values: np.ndarray         # argument positions (values, nested ones included) of each row
    relations: RelationTables
    sym_sig: np.ndarray | None = None   # each row's symbol-atom signature id (the featurizer's)
    #: ranks, object sets, numbers and colours (h2sl spaces with a selection group on; else None)
    selection: SelectionTables | None = None
    #: one-word name and type stems of 5+ letters, and the typos already resolved to them
    fuzzy_words: tuple[str, ...] = ()
    fuzzy: dict[str, str] = field(default_factory=dict)
    #: the same words as written (surface, stem): a typo is one edit from the word people
    #: meant, not always from its stem ("harmoney" is harmony, two edits from "harmoni")
    fuzzy_surface: tuple[tuple[str, str], ...] = ()
    #: a type's other names as stem sequences -> the type's own stems, for the types of this
    #: world ("medical kit" -> "medkit"), so a synonym names objects as the type word does
    synonym_index: dict[str, list[tuple[tuple[str, ...], tuple[str, ...]]]] = field(default_factory=dict)
    #: per-space caches of the featurizer: a child row -> its four entry arrays; a tagged tuple
    #: (("contexts",), ("linear", id), ...) -> that cache's value
    child_cache: dict[Hashable, Any] = field(default_factory=dict)
    atom_cache: dict[str, int] = field(default_factory=dict)

    @property
    def space(self) -> SymbolSpace:
        space = self.space_ref()
        if space is None:   # the tables are reached through their space, so it is alive while used
            raise RuntimeError("these feature tables outlived their symbol space; get them again "
                               "from the space with Featurizer.tables(space)")
        return space

    @property
    def n(self) -> int:
        return len(self.space)

    def atom(self, vocab: AtomVocab, name: str) -> int:
        i = self.atom_cache.get(name)
        if i is None:
            i = vocab.id(name)
            if i >= 0 or vocab.frozen:
                self.atom_cache[name] = i
        return i


def build_tables(space: SymbolSpace, vocab: AtomVocab, groups: Mapping[str, bool]) -> SpaceTables:
    world = space.world
    n = len(space)
    attributes = groups["symbol_attributes"]
    observed = is_observed(space)
    sets = observed and groups.get("containers", False)
    colours = colour_of(world) if observed and groups.get("colours", False) else {}
    atom_ids: list[int] = []
    atom_counts: list[int] = []
    atom_is_ctx: list[bool] = []
    object_index = {o.id: i for i, o in enumerate(world.objects)}
    per_object: list[list[tuple[int, str]]] = [[] for _ in world.objects]
    value_rows: dict[str, list[tuple[int, str, int, bool]]] = {}
    type_value_rows: dict[str, list[int]] = {}
    word_value_rows: dict[str, list[int]] = {}
    # per row, as Python lists while reading (numpy scalar writes cost more than the reading)
    first_object: list[int] = [-1] * n
    object_values: list[int] = [0] * n
    value_counts: list[int] = [0] * n
    reader = _SymbolReader(world, attributes, sets, colours)
    value_stems: dict[str, tuple[str, ...]] = {}
    for r, sym in enumerate(space.symbols):
        values = reader.values(sym)
        row_ids, flags = reader.atom_ids(sym.cls, values, vocab)
        atom_ids += row_ids
        atom_is_ctx += flags
        atom_counts.append(len(row_ids))
        value_counts[r] = min(len(values), 64)
        for k, (path, value, is_obj) in enumerate(values):
            value_rows.setdefault(value, []).append((r, path, k, is_obj))
            if is_obj:
                object_values[r] += 1
                oi = object_index[value]
                per_object[oi].append((r, path))
                if first_object[r] < 0:
                    first_object[r] = oi
                continue
            if path.endswith("type"):
                seq = value_stems.get(value)
                if seq is None:
                    seq = value_stems[value] = stems(value)
                type_value_rows.setdefault(" ".join(seq), []).append(r)
                continue
            if "," in value:
                continue    # an object set ("cone0,cone1") is no word (a stem keeps the comma)
            seq = value_stems.get(value)
            if seq is None:
                seq = value_stems[value] = stems(value)
            if len(seq) == 1 and seq[0].isalpha():
                rows_of_word = word_value_rows.setdefault(seq[0], [])
                if not rows_of_word or rows_of_word[-1] != r:
                    rows_of_word.append(r)
    row_object = np.array(first_object, dtype=np.int64)
    n_object_values = np.array(object_values, dtype=np.int64)
    n_values = np.array(value_counts, dtype=np.int64)
    # Unknown atoms of a frozen vocabulary are -1: dropped here.
    ids = np.array(atom_ids, dtype=np.int64)
    known = ids >= 0
    rows_of = np.repeat(np.arange(n, dtype=np.int64), atom_counts)
    is_ctx = np.array(atom_is_ctx, dtype=bool)
    sym_atoms = ids[known]
    sym_row = rows_of[known]
    sym_indptr = np.concatenate([[0], np.cumsum(np.bincount(sym_row, minlength=n))]).astype(np.int64)
    uniq, local = np.unique(sym_atoms, return_inverse=True)
    ctx_atoms = ids[known & is_ctx]
    ctx_indptr = np.concatenate([[0], np.cumsum(np.bincount(rows_of[known & is_ctx], minlength=n))]).astype(np.int64)

    obj_counts = np.array([len(e) for e in per_object], dtype=np.int64)
    obj_indptr = np.concatenate([[0], np.cumsum(obj_counts)]).astype(np.int64)
    obj_entry_row = np.array([r for e in per_object for r, _ in e], dtype=np.int64)
    obj_entry_role = [role for e in per_object for _, role in e]

    name_index: dict[str, list[tuple[tuple[str, ...], int]]] = {}
    part_index: dict[str, set[int]] = {}
    type_index: dict[str, set[int]] = {}
    type_phrase_index: dict[str, list[tuple[tuple[str, ...], int]]] = {}
    synonyms: dict[tuple[str, ...], set[tuple[str, ...]]] = {}
    surface: set[tuple[str, str]] = set()
    for i, o in enumerate(world.objects):
        for name in o.all_names():
            seq = stems(name)
            if seq:
                name_index.setdefault(seq[0], []).append((seq, i))
                for s in seq:
                    # a number alone ("the one", "2") or a pronoun ("i" of "i hab") names no object in part
                    if s not in FUNCTION_WORDS and len(seq) > 1 and len(s) > 1 and pos_of(s) not in NOT_NAME_PARTS:
                        part_index.setdefault(s, set()).add(i)
        for name in numbered_names(o.id, o.type):         # "drill two" is drill_2 (whole names only)
            seq = stems(name)
            name_index.setdefault(seq[0], []).append((seq, i))
        for said in (o.type.replace("_", " "), *TYPE_SYNONYMS.get(o.type, ())):   # "the torch" is the flashlight
            seq = stems(said)
            type_index.setdefault(" ".join(seq), set()).add(i)
            if len(seq) > 1:
                type_phrase_index.setdefault(seq[0], []).append((seq, i))
            if said != o.type.replace("_", " "):
                synonyms.setdefault(seq, set()).add(stems(o.type.replace("_", " ")))
    for name in {n for o in world.objects for n in o.all_names()} | {o.type for o in world.objects}:
        for word in name.lower().replace("_", " ").split():
            if len(word) >= 5 and word not in FUNCTION_WORDS:
                surface.add((word, stem(word)))
    synonym_index: dict[str, list[tuple[tuple[str, ...], tuple[str, ...]]]] = {}
    for seq, types in synonyms.items():
        if len(types) == 1 and seq not in types:    # a synonym of two of the world's types names neither
            synonym_index.setdefault(seq[0], []).append((seq, next(iter(types))))
    return SpaceTables(
        space_ref=weakref.ref(space), sym_indptr=sym_indptr, sym_atoms=sym_atoms, sym_row=sym_row,
        uniq_atoms=uniq.astype(np.int64), sym_local=local.astype(np.int64).ravel(),
        ctx_indptr=ctx_indptr, ctx_atoms=ctx_atoms,
        object_index=object_index, row_object=row_object, obj_indptr=obj_indptr,
        obj_entry_row=obj_entry_row, obj_entry_role=obj_entry_role, name_index=name_index,
        part_index=part_index, type_index=type_index, type_phrase_index=type_phrase_index,
        fuzzy_words=tuple(sorted(w for w in set(part_index) | set(type_index)
                                 | {seq[0] for entries in name_index.values() for seq, _ in entries
                                    if len(seq) == 1}
                                 if len(w) >= 5)),
        fuzzy_surface=tuple(sorted(surface)), synonym_index=synonym_index,
        clip_words=tuple(sorted({s for o in world.objects if o.is_capsule for n in o.all_names()
                                 for s in stems(n) if len(s) >= 5 and s not in FUNCTION_WORDS})),
        type_value_rows=type_value_rows,
        word_value_rows=word_value_rows,
        value_rows=value_rows, n_object_values=n_object_values,
        n_values=n_values, relations=relation_tables(world),
        selection=build_selection(space, value_rows, row_object, n_values, colours)
        if observed and any(groups.get(g, False) for g in SELECTION_GROUPS) else None)
