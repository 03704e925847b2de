"""The corpus's annotation conventions as code, and a seeded synthetic corpus generator.

Two parts:

* :func:`annotate` turns an utterance of the corpus's controlled fragment of
  English and a world into a grounded phrase tree that follows the annotation
  conventions of ``data/corpus/README.md`` (and reproduces the paper's 14
  examples exactly). The hand-checked corpus's authoring scripts
  (``data/corpus/authoring/``) use it to bracket and ground utterances whose
  meaning was written down separately, and check that the root grounding
  equals that meaning. Spatial groundings are computed from the world's
  geometry (:func:`dcg.spatial.relation_holds`), so they are true by construction.

* :func:`generate` builds random stations (``n_capsules`` capsules joined by a
  random tree of hatches, ``n_objects`` objects placed in them, some with
  spatial twins, containers holding objects, some facts left unknown) and
  random utterances of every kind in the corpus (navigation, pick-up with
  spatial disambiguation, connection and location declarations, noun
  phrases), annotates them with :func:`annotate` and returns
  :class:`dcg.corpus.Example` objects with inline worlds. It is deterministic
  for a seed. :func:`write` / :func:`main_synth` write JSONL (``dcg corpus
  synth``). Synthetic data is for scale only; it is never mixed into the
  hand-checked splits.
"""

from __future__ import annotations

import random
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcg.corpus import Example, write_split
from dcg.errors import DCGError
from dcg.fragment import MODALS, NAV_VERBS, PICK_VERBS, AnnotationError, annotate
from dcg.layout import grow_docked
from dcg.space import CONTAINER_TYPES
from dcg.spatial import (
    CONNECTED,
    DIRECTIONAL_MAX_DISTANCE,
    DIRECTIONAL_MIN,
    DIRECTIONS,
    DOMINANCE,
    INSIDE,
    NEAR,
    NEAR_DISTANCE,
    SPATIAL_RELATIONS,
    relation_holds,
)
from dcg.text import tokenize
from dcg.world import World, world_from_dict

__all__ = [
    "AnnotationError", "annotate", "relation_holds", "descriptions", "unique_landmarks", "generate", "write",
    "main_synth",
    "NAV_VERBS", "PICK_VERBS", "NEAR_DISTANCE", "DIRECTIONAL_MIN", "DOMINANCE",
    "DIRECTIONAL_MAX_DISTANCE",
]


# --- synthetic stations ---------------------------------------------------------------------
#: (id, names) of capsules the generator draws from. The capsule names and object types
#: of the hand-checked corpus's novel split (data/corpus/worlds/novel_*.yaml) are left
#: out on purpose, so that synthetic data can be added to training without leaking them.
CAPSULE_POOL: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("jem", ("jem", "kibo", "japanese experiment module")),
    ("harmony", ("harmony", "node 2", "node two")),
    ("columbus", ("columbus", "european laboratory", "european lab")),
    ("us_lab", ("us lab", "destiny", "us laboratory", "american laboratory")),
    ("node1", ("unity", "node 1", "node one")),
    ("node3", ("tranquility", "node 3", "node three")),
    ("cupola", ("cupola",)),
    ("node4", ("node 4", "node four")),
    ("nauka", ("nauka", "multipurpose laboratory module")),
    ("pirs", ("pirs", "docking compartment")),
    ("tianhe", ("tianhe", "core module")),
    ("wentian", ("wentian",)),
    ("mengtian", ("mengtian",)),
    ("axiom", ("axiom", "axiom module")),
    ("starlab", ("starlab",)),
    ("haven", ("haven",)),
    ("aurora", ("aurora",)),
    ("orion", ("orion",)),
    ("vega", ("vega",)),
    ("lyra", ("lyra",)),
    ("atlas", ("atlas",)),
    ("hermes", ("hermes",)),
    ("polaris", ("polaris",)),
    ("sirius", ("sirius",)),
)
#: Object types (``_`` in a type is a space in its name).
OBJECT_POOL: tuple[str, ...] = (
    "laptop", "drill", "camera", "screwdriver", "sensor", "battery", "cable", "glove", "helmet",
    "mirror", "notebook", "pen", "thermometer", "syringe", "charger", "torch", "clamp",
    "fire_extinguisher", "tape_measure", "sample", "probe", "keyboard",
)
CONTAINER_POOL: tuple[str, ...] = ("toolbox", "bag", "box", "locker", "drawer", "cabinet")
#: Metres between the centres of neighbouring capsules.
CAPSULE_SPACING = 7.0
_FRAMES = ({"front": "+x", "left": "+y", "up": "+z"}, {"front": "+x", "left": "-y", "up": "-z"})


def _axis_vector(frame: dict[str, str], which: str, sign: int) -> np.ndarray:
    ax = frame[which]
    v = np.zeros(3)
    v["xyz".index(ax[1])] = (1 if ax[0] == "+" else -1) * sign
    return v


def _world_vector(frame: dict[str, str], rel: str) -> np.ndarray:
    axis, sign = DIRECTIONS[rel]
    return _axis_vector(frame, ("front", "left", "up")[axis], sign)


@dataclass
class _Station:
    world: World
    true_connections: list[tuple[str, str]]
    true_places: dict[str, list[str]]


def _r(v: np.ndarray) -> list[float]:
    return [round(float(x), 3) for x in v]


def random_station(rng: random.Random, name: str, n_capsules: tuple[int, int] = (3, 12),
                   n_objects: tuple[int, int] = (2, 10)) -> _Station:
    """A random station: capsules on a tree of hatches, objects placed around anchors.

    The capsules' layout is :func:`dcg.layout.grow_docked` (at most 50 draws per capsule),
    :data:`CAPSULE_SPACING` apart.
    """
    frame = dict(rng.choice(_FRAMES))
    nc = rng.randint(*n_capsules)
    pool = list(CAPSULE_POOL)
    rng.shuffle(pool)
    caps = pool[:min(nc, len(pool))]
    layout = grow_docked(len(caps), rng.randrange, max_tries=50)
    centres = {cid: np.array(cell, float) * CAPSULE_SPACING for (cid, _), cell in zip(caps, layout.cells)}
    edges = [(caps[a][0], caps[b][0]) for a, b in layout.tree]
    partial = rng.random() < 0.35
    known = [e for e in edges if not partial or rng.random() < 0.5]
    objects: list[dict[str, Any]] = [
        {"id": cid, "type": "capsule", "names": list(names), "position": _r(centres[cid])}
        for cid, names in caps]
    cap_ids = [c for c, _ in caps]
    robot_cap = rng.choice(cap_ids)
    objects.append({"id": "astrobee", "type": "robot", "names": ["astrobee", "robot"], "in": robot_cap,
                    "position": _r(centres[robot_cap] + _world_vector(frame, "back") * 2.0
                                   + _world_vector(frame, "below") * 1.2)})
    no = rng.randint(*n_objects)
    types = list(OBJECT_POOL)
    rng.shuffle(types)
    chosen: list[str] = []
    while len(chosen) < no:
        r = rng.random()
        if r < 0.15:
            chosen.append(rng.choice(CONTAINER_POOL))
        elif r < 0.45 and chosen:
            chosen.append(rng.choice(chosen))   # a twin: same type as an earlier object
        else:
            chosen.append(types.pop() if types else rng.choice(OBJECT_POOL))
    counts: dict[str, int] = {}
    for t in chosen:
        counts[t] = counts.get(t, 0) + 1
    serial: dict[str, int] = {}
    anchors: dict[str, tuple[np.ndarray, list[str]]] = {}   # capsule -> (anchor pos, free spokes)
    containers: list[tuple[str, str, np.ndarray]] = []
    true_places: dict[str, list[str]] = {}
    for t in chosen:
        serial[t] = serial.get(t, 0) + 1
        oid = t if counts[t] == 1 else f"{t}_{serial[t]}"
        obj: dict[str, Any] = {"id": oid, "type": t}
        if containers and t not in CONTAINER_POOL and rng.random() < 0.25:
            cont, cap, pos = rng.choice(containers)
            obj["in"], obj["position"] = cont, _r(pos)
            place = [cont, cap]
        else:
            cap = rng.choice(cap_ids)
            if cap not in anchors:
                anchors[cap] = (centres[cap] + _world_vector(frame, "front") * 0.5,
                                list(DIRECTIONS))
                pos = anchors[cap][0]
            else:
                anchor, free = anchors[cap]
                if free:
                    rel = free.pop(rng.randrange(len(free)))
                    pos = anchor + _world_vector(frame, rel) * rng.choice((0.5, 0.6, 0.8, 1.4))
                else:
                    pos = anchor + _world_vector(frame, "back") * 2.4 + _world_vector(frame, "left") * 0.3
            obj["in"], obj["position"] = cap, _r(pos)
            place = [cap]
            if t in CONTAINER_POOL:
                containers.append((oid, cap, pos))
        if rng.random() < 0.12:   # the robot does not know where it is
            del obj["in"]
            if rng.random() < 0.5:
                del obj["position"]
        true_places[oid] = place
        objects.append(obj)
    data = {"name": name, "frame": frame, "robot": "astrobee", "objects": objects,
            "connections": [list(e) for e in known]}
    return _Station(world_from_dict(data, source=f"<synth {name}>"), edges, true_places)


# --- utterances -------------------------------------------------------------------------------
_NAV = [("go", "to"), ("go", "into"), ("fly", "to"), ("move", "to"), ("navigate", "to"),
        ("head", "to"), ("travel", "to"), ("return", "to"), ("proceed", "to"), ("float", "to"),
        ("head over", "to"), ("fly over", "to"), ("go back", "to"), ("fly", "into"), ("enter", None)]
_PICK = ["get", "grab", "fetch", "retrieve", "take", "pick up", "collect", "bring", "pick ... up"]
_WRAP = ["", "", "", "please ", "astrobee, ", "astrobee, please ", "can you ", "could you ",
         "would you ", "will you ", "can you please ", "robot, ", "POST"]
_REL_WORDS = {"left": ["to the left of", "on the left of"], "right": ["to the right of", "on the right of"],
              "front": ["in front of"], "back": ["behind"], "above": ["above"],
              "below": ["below", "under", "beneath", "underneath"],
              "near": ["near", "next to", "beside", "close to"], "inside": ["in", "inside", "within"]}
#: The relations an object is described by (every spatial relation but the capsules' ``connected``).
DESCRIBING_RELATIONS = tuple(r for r in SPATIAL_RELATIONS if r != CONNECTED)
assert set(_REL_WORDS) == set(DESCRIBING_RELATIONS)
_REL_PREFIX = ["", "", "", "that is ", "which is ", "located "]
_CONN = ["{a} is connected to {b}", "{a} connects to {b}", "{a} is attached to {b}",
         "{a} and {b} are connected", "{a} is joined to {b}", "there is a hatch between {a} and {b}",
         "{a} is linked to {b}", "{a} leads to {b}", "{a} is connected with {b}", "{a} and {b} are linked"]
_LOC = ["{o} is in {p}", "{o} is inside {p}", "{o} is located in {p}", "{o} is stored in {p}",
        "{o} can be found in {p}", "{o} is kept in {p}", "{o} is located inside {p}"]


def _say_capsule(world: World, cid: str, rng: random.Random) -> str:
    alias = rng.choice(world[cid].all_names())
    toks = alias.split()
    if toks[0] == "node":
        return alias
    if len(toks) > 1:
        return f"the {alias}"
    return rng.choice([alias, f"the {alias} capsule", f"the {alias} module"])


def _type_words(t: str) -> str:
    return t.replace("_", " ")


def unique_landmarks(world: World) -> list[str]:
    """What a description may name as its landmark: the objects (not the robot) that are the only
    one of their type, then the capsules."""
    by_type: dict[str, list[str]] = {}
    for o in world.objects:
        if not o.is_capsule and o.id != world.robot:
            by_type.setdefault(o.type, []).append(o.id)
    return [ids[0] for ids in by_type.values() if len(ids) == 1] + list(world.capsule_ids)


def descriptions(world: World, oid: str) -> list[tuple[str, str]]:
    """The ``(relation, landmark)`` pairs that pick out ``oid`` among the objects of its type (the
    relation holds for it and for no other), in landmark order, relations in the space's order.
    Capsules are landmarks of ``inside`` only, containers of every relation. The generator here and
    the hand-checked corpus's template script (``data/corpus/authoring/build_train_dev.py``)
    describe objects with them."""
    same = [o.id for o in world.objects if o.type == world[oid].type]
    out = []
    for lid in unique_landmarks(world):
        if lid == oid:
            continue
        lm = world[lid]
        for rel in DESCRIBING_RELATIONS:
            if rel == INSIDE:
                if not (lm.is_capsule or lm.type in CONTAINER_TYPES):
                    continue
            elif lm.is_capsule:
                continue
            if rel == NEAR and relation_holds(world, INSIDE, oid, lid):
                continue   # "the pen near the bag" for a pen in the bag: true but odd
            if [o for o in same if relation_holds(world, rel, o, lid)] == [oid]:
                out.append((rel, lid))
    return out


def _say_object(world: World, oid: str, rng: random.Random, force_mod: bool = False) -> str | None:
    head = "the " + _type_words(world[oid].type)
    unique = sum(1 for o in world.objects if o.type == world[oid].type) == 1
    if unique and (not force_mod and rng.random() < 0.5):
        return head
    desc = descriptions(world, oid)
    if not desc:
        return head if unique else None
    rels = sorted({r for r, _ in desc})
    rel = rng.choice(rels)
    lid = rng.choice([l for r, l in desc if r == rel])
    lm = _say_capsule(world, lid, rng) if world[lid].is_capsule else "the " + _type_words(world[lid].type)
    return f"{head} {rng.choice(_REL_PREFIX)}{rng.choice(_REL_WORDS[rel])} {lm}"


def _wrap(core: str, rng: random.Random) -> str:
    w = rng.choice(_WRAP)
    text = core + " please" if w == "POST" else w + core
    if rng.random() < 0.3:
        text = text[0].upper() + text[1:]
    if rng.random() < 0.3:
        text += "?" if w.startswith(MODALS) or ", can" in w else "."
    return text


def _utterance(st: _Station, kind: str, rng: random.Random) -> tuple[str, str, list[str]] | None:
    w = st.world
    if kind == "navigate":
        cid = rng.choice(w.capsule_ids)
        verb, prep = rng.choice(_NAV)
        cap = _say_capsule(w, cid, rng)
        return (_wrap(f"{verb} {cap}" if prep is None else f"{verb} {prep} {cap}", rng),
                f"action(navigate,{cid})", ["navigate"])
    if kind == "pickup":
        cands = [o.id for o in w.objects if o.can_be_picked]
        if not cands:
            return None
        oid = rng.choice(cands)
        np_ = _say_object(w, oid, rng)
        if np_ is None:
            return None
        verb = rng.choice(_PICK)
        core = f"pick {np_} up" if verb == "pick ... up" else f"{verb} {np_}"
        return _wrap(core, rng), f"action(pickup,{oid})", ["pickup"]
    if kind == "connection":
        if not st.true_connections:
            return None
        a, b = rng.choice(st.true_connections)
        if rng.random() < 0.5:
            a, b = b, a
        text = rng.choice(_CONN).format(a=_say_capsule(w, a, rng), b=_say_capsule(w, b, rng))
        x, y = sorted((a, b))
        return text, f"connected({x},{y})", ["declaration", "connection"]
    if kind == "location":
        facts = []
        for oid, places in st.true_places.items():
            if sum(1 for o in w.objects if o.type == w[oid].type) != 1:
                continue
            for p in places:
                if w[p].is_capsule or sum(1 for o in w.objects if o.type == w[p].type) == 1:
                    facts.append((oid, p))
        if not facts:
            return None
        oid, pid = rng.choice(facts)
        p = _say_capsule(w, pid, rng) if w[pid].is_capsule else "the " + _type_words(w[pid].type)
        text = rng.choice(_LOC).format(o="the " + _type_words(w[oid].type), p=p)
        return text, f"located({oid},{pid})", ["declaration", "location"]
    # noun phrase
    cands = [o.id for o in w.objects if not o.is_capsule and o.id != w.robot]
    if not cands:
        return None
    oid = rng.choice(cands)
    np_ = _say_object(w, oid, rng, force_mod=True)
    if np_ is None:
        return None
    return np_, f"object({oid})", ["np"]


_KINDS = ("navigate", "pickup", "connection", "location", "np")
_KIND_WEIGHTS = (0.3, 0.3, 0.14, 0.12, 0.14)


def generate(n: int, seed: int, n_capsules: tuple[int, int] = (3, 12),
             n_objects: tuple[int, int] = (2, 10), per_world: int = 20) -> list[Example]:
    """``n`` synthetic annotated examples over random stations; deterministic for ``seed``.

    Each random station serves about ``per_world`` examples. Worlds are
    inline (``Example.world_ref`` is empty), so :func:`write` stores them in
    the JSONL file. Every example's root grounding is checked against the
    meaning it was generated from.
    """
    if n < 0:
        raise DCGError(f"n must be >= 0, got {n}")
    for name, (lo, hi) in (("n_capsules", n_capsules), ("n_objects", n_objects)):
        if lo < 1 or hi < lo:
            raise DCGError(f"{name} must be (min, max) with 1 <= min <= max, got {(lo, hi)}")
    if n_capsules[1] > len(CAPSULE_POOL):
        raise DCGError(f"n_capsules: at most {len(CAPSULE_POOL)} capsules (the name pool), "
                       f"got {n_capsules[1]}")
    rng = random.Random(seed)
    out: list[Example] = []
    station: _Station | None = None
    used = 0
    failures = 0
    while len(out) < n:
        if station is None or used >= per_world:
            station = random_station(rng, f"synth_{seed}_{len(out)}", n_capsules, n_objects)
            used = 0
            seen: set[str] = set()
        used += 1
        kind = rng.choices(_KINDS, weights=_KIND_WEIGHTS)[0]
        made = _utterance(station, kind, rng)
        if made is None:
            continue
        utt, meaning, tags = made
        key = " ".join(tokenize(utt))
        if key in seen:
            continue
        try:
            tree = annotate(utt, station.world)
        except AnnotationError:
            failures += 1
            if failures > n + 100:
                raise
            continue
        if " ".join(s.text for s in tree.groundings or ()) != meaning:
            raise AssertionError(f"synth: {utt!r} grounds {tree.groundings}, meant {meaning}")
        seen.add(key)
        out.append(Example(id=f"synth-{seed}-{len(out) + 1:06d}", utterance=utt, world=station.world,
                           tree=tree, split="synth", tags=tuple(tags) + ("synthetic",)))
    return out


def write(path: str | Path, examples: Sequence[Example]) -> None:
    """Write examples (with inline worlds) as one JSONL file, atomically."""
    write_split(path, examples)


def main_synth(n: int, seed: int, out: str | Path) -> None:
    """``dcg corpus synth --n N --seed S -o OUT.jsonl``."""
    t0 = time.perf_counter()
    examples = generate(n, seed)
    write(out, examples)
    worlds = len({id(e.world) for e in examples})
    print(f"wrote {len(examples)} synthetic examples over {worlds} random stations to {out} "
          f"in {time.perf_counter() - t0:.1f} s")
