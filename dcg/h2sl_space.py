"""The ``observed`` symbol space: symbols built from a world and a corpus's symbol dictionary.

This is how h2sl builds its search spaces: a *symbol dictionary* scraped from
the annotated groundings records, for every symbol class, the shape of its
symbols (positional arguments, keyword attributes, nested symbols) and the
values each slot took; ``fill_search_space`` then combines the world's objects
with those value sets. Concretely, for each class and each observed shape
(a *schema*), the space holds the cartesian product of its slots:

* ``value`` slots range over the literal values observed in the corpus
  (``spatial_relation_type=left``, ``index=2``, ``container_type=row``);
* ``object`` slots range over the world's object ids (plus any observed
  literal such as ``na``): ``object(o3)``, ``region(left,o3)``,
  ``constraint(payload=o0,reference=o3,...)`` with payload != reference; a
  slot whose objects were all of one type in the corpus, at least
  :data:`MIN_TYPE_EVIDENCE` times (a constraint's ``payload``: always the
  robot), ranges over the objects of that type, as
  h2sl's ``Constraint::fill_search_space`` keeps payloads and references to
  the object types its dictionary observed;
* ``objects`` slots (h2sl's containers, ``object_ids="cone0,cone1"``) range, as
  in h2sl's ``Container::fill_search_space``, over the sets of two or more
  objects of one type whose size was observed or that hold every object of the
  type; ids are sorted (h2sl compares containers as sets);
* ``symbol:<class>`` slots (a nested symbol, e.g. the container of a
  ``region_container``) range over that class's symbols in this world.

Nothing is copied from an example's gold groundings: only value sets and
shapes are corpus-wide. An imported corpus says ``symbol_space: observed`` in
its ``corpus.yaml`` and keeps the dictionary, and the world attributes the
world YAML cannot hold (colours, orientations), in ``h2sl.yaml`` beside it.
"""

from __future__ import annotations

import itertools
import os
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import DCGError, SymbolSyntaxError
from .space import SymbolSpace
from .symbols import SYMBOL_CLASSES, Symbol
from .tree import Phrase
from .world import World

SIDECAR = "h2sl.yaml"
#: An object slot seen at least this often, always with objects of one type, keeps to that type.
MIN_TYPE_EVIDENCE = 5
#: Largest number of same-type objects whose subsets are enumerated exhaustively.
MAX_SET_OBJECTS = 16
#: Key of ``SymbolSpace.cache`` that marks a space built from a symbol dictionary: the
#: selection, container, number and colour features (features.selection) fire only there.
OBSERVED_SPACE_KEY = "dcg.h2sl_space.observed"


def _slots(sym: Symbol) -> list[tuple[str, bool, Any]]:
    """(key, positional?, value) for each argument and attribute of a symbol."""
    info = SYMBOL_CLASSES.get(sym.cls)
    keys = info.roles if info is not None else tuple(f"arg{i}" for i in range(len(sym.args)))
    return [(k, True, v) for k, v in zip(keys, sym.args)] + [(k, False, v) for k, v in sym.attrs]


def _value_kind(value: Any, ids: set[str]) -> str:
    if isinstance(value, Symbol):
        return f"symbol:{value.cls}"
    if value in ids:
        return "object"
    if "," in value and all(p in ids for p in value.split(",")):
        return "objects"
    return "value"


#: A symbol schema: (class, ((slot key, positional?), ...)).
_Schema = tuple[str, tuple[tuple[str, bool], ...]]


def scrape_dictionary(examples: Iterable[tuple[World, Phrase]]) -> dict[str, Any]:
    """The symbol dictionary of annotated examples: per class, its schemas and value sets."""
    # (cls, schema) -> slot index -> Counter of kinds, set of literal values, sizes
    kinds: dict[_Schema, list[Counter[str]]] = {}
    values: dict[_Schema, list[set[str]]] = {}
    sizes: dict[_Schema, list[set[int]]] = {}
    types: dict[_Schema, list[set[str]]] = {}

    def visit(sym: Symbol, ids: set[str], world: World) -> None:
        slots = _slots(sym)
        schema: _Schema = (sym.cls, tuple((k, pos) for k, pos, _ in slots))
        if schema not in kinds:
            kinds[schema] = [Counter() for _ in slots]
            values[schema] = [set() for _ in slots]
            sizes[schema] = [set() for _ in slots]
            types[schema] = [set() for _ in slots]
        for i, (_, _, v) in enumerate(slots):
            kind = _value_kind(v, ids)
            kinds[schema][i][kind] += 1
            if kind == "value":
                values[schema][i].add(v)
            elif kind == "object":
                types[schema][i].add(world[v].type)
            elif kind == "objects":
                sizes[schema][i].add(len(v.split(",")))
            elif kind.startswith("symbol:"):
                visit(v, ids, world)

    for world, tree in examples:
        ids = set(world.ids)
        for p in tree.postorder():
            for s in p.groundings or ():
                visit(s, ids, world)
    classes: defaultdict[str, list[dict[str, Any]]] = defaultdict(list)
    for schema in sorted(kinds, key=lambda s: (s[0], str(s[1]))):
        cls, keys = schema
        slots = []
        for i, (key, pos) in enumerate(keys):
            c = kinds[schema][i]
            sym_kinds = [k for k in c if k.startswith("symbol:")]
            if sym_kinds:
                kind = sym_kinds[0]
            elif c["objects"] and c["objects"] >= c["value"]:
                kind = "objects"
            elif c["object"] and c["object"] >= c["value"]:
                kind = "object"
            else:
                kind = "value"
            slot: dict[str, Any] = {"key": key, "positional": pos, "kind": kind,
                                    "values": sorted(values[schema][i], key=_natural)}
            if kind == "objects":
                slot["sizes"] = sorted(sizes[schema][i])
            if kind == "object":
                slot["types"] = sorted(types[schema][i])
                slot["count"] = c["object"]
            slots.append(slot)
        classes[cls].append({"slots": slots})
    return {"classes": dict(classes)}


def share_values(dictionary: Mapping[str, Any]) -> dict[str, Any]:
    """The dictionary with overlapping value sets merged: two ``value`` slots (of any classes)
    whose observed values overlap in at least half of the smaller set (and at least one value)
    range over their union, transitively. The relation of spatial_relation(R), region(R,Y) and a
    constraint's reference_relation are three slots over one vocabulary, so a relation seen in
    one of them (spatial_relation(near) in "the second nearest chair") becomes a candidate in the
    others (region(near,o2) for "walk near the table"), which a dictionary scraped from a few
    training examples would otherwise miss. Purely from the value sets: no class names."""
    slots = [s for schemas in dictionary["classes"].values() for sch in schemas
             for s in sch["slots"] if s["kind"] == "value" and s["values"]]
    parent = list(range(len(slots)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    sets = [set(s["values"]) for s in slots]
    for i in range(len(slots)):
        for j in range(i + 1, len(slots)):
            common = len(sets[i] & sets[j])
            if common and common * 2 >= min(len(sets[i]), len(sets[j])):
                parent[find(i)] = find(j)
    union: defaultdict[int, set[str]] = defaultdict(set)
    for i, vs in enumerate(sets):
        union[find(i)] |= vs
    out = {"classes": {cls: [{**sch, "slots": [dict(s) for s in sch["slots"]]} for sch in schemas]
                       for cls, schemas in dictionary["classes"].items()}}
    k = 0
    for schemas in out["classes"].values():
        for sch in schemas:
            for s in sch["slots"]:
                if s["kind"] == "value" and s["values"]:
                    s["values"] = sorted(union[find(k)], key=_natural)
                    k += 1
    return out


def _natural(v: str) -> tuple[int, int, str]:
    return (0, int(v), v) if v.isdigit() else (1, 0, v)


def merge_dictionaries(dicts: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """Union of several symbol dictionaries (same schemas merge their value sets)."""
    out: dict[tuple[str, tuple[tuple[str, bool, str], ...]], dict[str, Any]] = {}
    for d in dicts:
        for cls, schemas in d["classes"].items():
            for sch in schemas:
                key = (cls, tuple((s["key"], s["positional"], s["kind"]) for s in sch["slots"]))
                if key not in out:
                    out[key] = {"slots": [dict(s, values=list(s["values"]),
                                               **({"sizes": list(s["sizes"])} if "sizes" in s else {}),
                                               **({"types": list(s["types"])} if "types" in s else {}))
                                          for s in sch["slots"]]}
                else:
                    for a, b in zip(out[key]["slots"], sch["slots"]):
                        a["values"] = sorted(set(a["values"]) | set(b["values"]), key=_natural)
                        for k in ("sizes", "types"):
                            if k in b:
                                a[k] = sorted(set(a.get(k, ())) | set(b[k]))
                        if "count" in b:
                            a["count"] = a.get("count", 0) + b["count"]
    classes: defaultdict[str, list[dict[str, Any]]] = defaultdict(list)
    for (cls, _), sch in sorted(out.items(), key=lambda kv: (kv[0][0], str(kv[0][1]))):
        classes[cls].append(sch)
    return {"classes": dict(classes)}


def _object_sets(world: World, sizes: Iterable[int]) -> list[str]:
    by_type: dict[str, list[str]] = defaultdict(list)
    for o in world.objects:
        by_type[o.type].append(o.id)
    sizes = set(sizes)
    out: list[str] = []
    for ids in by_type.values():
        ids = sorted(ids)
        n = len(ids)
        if n < 2:
            continue
        ks = {k for k in sizes if 2 <= k <= n} | {n}
        if n > MAX_SET_OBJECTS:
            ks = {k for k in ks if k <= 3 or k == n}
        for k in sorted(ks):
            out.extend(",".join(c) for c in itertools.combinations(ids, k))
    return out


def generate_space(world: World, dictionary: Mapping[str, Any]) -> SymbolSpace:
    """Every symbol the dictionary's schemas allow in this world."""
    classes = dictionary["classes"]
    ids = [o.id for o in world.objects]
    memo: dict[str, list[Symbol]] = {}

    def gen(cls: str, stack: tuple[str, ...] = ()) -> list[Symbol]:
        if cls in memo:
            return memo[cls]
        if cls in stack:
            raise DCGError(f"symbol dictionary: class {cls!r} nests itself")
        out: list[Symbol] = []
        for sch in classes.get(cls, ()):
            domains = []
            for s in sch["slots"]:
                kind = s["kind"]
                if kind == "value":
                    dom = list(s["values"])
                elif kind == "object":
                    types: Sequence[str] = s.get("types") or ()
                    one_type = len(types) == 1 and s.get("count", 0) >= MIN_TYPE_EVIDENCE
                    objs = [o.id for o in world.objects if o.type == types[0]] if one_type else ids
                    dom = objs + [v for v in s["values"] if v not in ids]
                elif kind == "objects":
                    dom = _object_sets(world, s.get("sizes", ()))
                elif kind.startswith("symbol:"):
                    dom = gen(kind.split(":", 1)[1], stack + (cls,))
                else:
                    raise DCGError(f"symbol dictionary: unknown slot kind {kind!r} in class {cls!r}")
                domains.append(dom)
            obj_slots = [i for i, s in enumerate(sch["slots"]) if s["kind"] == "object"]
            positional = [i for i, s in enumerate(sch["slots"]) if s["positional"]]
            # attribute slots by key, as Symbol.make orders them (a key twice: the last slot's value)
            keyed = {s["key"]: i for i, s in enumerate(sch["slots"]) if not s["positional"]}
            by_key = sorted(keyed.items())
            # what Symbol.make checks and canonicalises concerns registered classes only: the
            # others (h2sl's) are built directly, the same symbols without the per-symbol checks
            direct = (cls not in SYMBOL_CLASSES and _valid_class_name(cls)
                      and all(isinstance(v, (str, Symbol)) for i in positional for v in domains[i]))
            for combo in itertools.product(*domains):
                # two object slots of one symbol name two different objects (payload != reference)
                if len(obj_slots) > 1 and len({combo[i] for i in obj_slots}) < len(obj_slots):
                    continue
                if direct:
                    out.append(Symbol(cls, tuple(combo[i] for i in positional),
                                      tuple((k, combo[i]) for k, i in by_key)))
                else:
                    out.append(Symbol.make(cls, *(combo[i] for i in positional),
                                           **{k: combo[i] for k, i in by_key}))
        memo[cls] = out
        return out

    syms: list[Symbol] = []
    for cls in classes:
        syms.extend(gen(cls))
    space = _ordered_space(world, syms)
    space.cache[OBSERVED_SPACE_KEY] = True
    return space


def _valid_class_name(cls: str) -> bool:
    try:
        Symbol.make(cls)
    except SymbolSyntaxError:
        return False    # Symbol.make says why, for each symbol, as before
    return True


def _ordered_space(world: World, symbols: list[Symbol]) -> SymbolSpace:
    """``SymbolSpace.from_symbols(world, symbols)``, faster for a generated space: symbols order
    by (class, text), so duplicates are found and sorted by that key (strings hash and compare
    once) instead of by hashing and comparing the nested symbols; two different symbols with
    one text, were there any, would leave the order to ``from_symbols``."""
    by_key: dict[tuple[str, str], Symbol] = {}
    for sym in symbols:
        seen = by_key.setdefault((sym.cls, sym.text), sym)
        if seen is not sym and seen != sym:
            return SymbolSpace.from_symbols(world, symbols)
    ordered = tuple(by_key[k] for k in sorted(by_key))
    return SymbolSpace(world, ordered, {s: i for i, s in enumerate(ordered)})


# --- the sidecar of an imported corpus ------------------------------------------------
_SIDECARS: dict[Path, tuple[float, dict[str, Any]]] = {}


def corpus_root_of(world: World) -> Path | None:
    """The corpus directory a world file belongs to (``<root>/worlds/<name>.yaml``)."""
    src = world.source
    if not src or src.startswith("<"):
        return None
    p = Path(src).resolve().parent
    return p.parent if p.name == "worlds" else p


def load_sidecar(root: str | os.PathLike[str]) -> dict[str, Any]:
    """The ``h2sl.yaml`` of an imported corpus (cached; reread when it changes)."""
    path = Path(root) / SIDECAR
    try:
        mtime = path.stat().st_mtime
    except FileNotFoundError:
        raise DCGError(f"{path}: missing; a corpus with 'symbol_space: observed' keeps its symbol "
                       f"dictionary there (written by 'dcg corpus import-h2sl')") from None
    hit = _SIDECARS.get(path)
    if hit is None or hit[0] != mtime:
        from .readers import load_yaml_file

        data = load_yaml_file(path, what="h2sl sidecar", error=DCGError) or {}
        if not isinstance(data, dict) or "dictionary" not in data:
            raise DCGError(f"{path}: has no 'dictionary' of symbol classes")
        hit = (mtime, data)
        _SIDECARS[path] = hit
    return hit[1]


def build_observed_space(world: World) -> SymbolSpace:
    """The registered ``observed`` builder: the world's corpus dictionary applied to it."""
    root = corpus_root_of(world)
    if root is None:
        raise DCGError(f"world {world.name!r} is not a file of a corpus directory; the 'observed' "
                       "symbol space needs the corpus's h2sl.yaml")
    return generate_space(world, load_sidecar(root)["dictionary"])


def object_colors(world: World) -> dict[str, str]:
    """Colours of the world's objects, as h2sl recorded them (``na`` when none)."""
    root = corpus_root_of(world)
    if root is None:
        return {}
    info = load_sidecar(root).get("worlds", {}).get(world.name, {})
    return {oid: attrs.get("object_color", "na") for oid, attrs in info.get("objects", {}).items()}
