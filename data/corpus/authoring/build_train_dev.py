"""Author the train and dev splits compositionally (seeded; rerun to regenerate).

For each training world this script enumerates meanings (navigate to each
capsule, pick up each object by a uniquely identifying description, declare a
true connection or location, describe an object) and realises each as an
utterance by combining varied verb, wrapper and noun-phrase templates. Each
utterance is then bracketed and grounded by the conventions' reference
implementation, :func:`dcg.corpora.synth.annotate`, and kept only if the
root grounding equals the meaning the template intended. The 14 paper lines
are copied verbatim to the top of train.jsonl. Utterances that also occur in
the hand-written test or novel files (in any world) are not used.

    .venv/bin/python data/corpus/authoring/build_train_dev.py
"""

from __future__ import annotations

import json
import random
import sys
from collections import Counter

from common import CORPUS, HERE, dev_split  # first: puts this checkout on sys.path

from dcg.symbols import parse_symbols  # noqa: E402
from dcg.text import tokenize  # noqa: E402
from dcg.world import atomic_write_text, resolve_world  # noqa: E402
from dcg.corpora.synth import annotate, descriptions  # noqa: E402

SEED = 20261213
DEV_FRACTION = 0.16

#: Training worlds and how many examples of each kind to draw from each.
#: (navigate, pickup, connection, location, noun phrase)
WORLDS = {
    "paper_full":        (10, 6, 3, 3, 3),
    "paper_partial":     (6, 3, 4, 2, 2),
    "paper_table":       (0, 8, 0, 0, 6),
    "iss":               (16, 6, 6, 5, 3),
    "iss_columbus":      (14, 13, 4, 5, 5),
    "iss_uslab":         (14, 15, 3, 6, 6),
    "jem_two_drills":    (9, 11, 3, 3, 5),
    "jem_stack":         (12, 13, 3, 3, 6),
    "station_partial":   (10, 2, 12, 10, 1),
    "node_hub":          (14, 10, 3, 5, 5),
    "lab_bench":         (0, 14, 0, 5, 6),
    "table_four_drills": (0, 16, 0, 0, 9),
}

#: The station's real hatches (true facts to declare in any world holding both capsules).
TRUE_CONNECTIONS = [("jem", "harmony"), ("harmony", "columbus"), ("harmony", "us_lab"),
                    ("us_lab", "node1"), ("node1", "node3"), ("node3", "cupola")]
#: True places of objects whose place a world leaves unknown (station_partial).
TRUE_PLACES = {"station_partial": {"laptop": ["us_lab"], "camera": ["columbus"],
                                   "screwdriver": ["toolbox", "us_lab"], "bag": ["node1"]}}

# --- realisation ----------------------------------------------------------------------
NAV = [("go", "to"), ("go", "into"), ("fly", "to"), ("fly", "into"), ("move", "to"),
       ("move", "into"), ("navigate", "to"), ("head", "to"), ("travel", "to"), ("return", "to"),
       ("proceed", "to"), ("float", "to"), ("head over", "to"), ("fly over", "to"),
       ("go over", "to"), ("go back", "to"), ("head back", "to"), ("enter", None)]
PICK = ["get", "grab", "fetch", "retrieve", "take", "pick up", "pick up", "collect", "bring",
        "pick ... up"]
WRAP = ["", "", "", "", "please ", "astrobee, ", "astrobee, please ", "can you ", "could you ",
        "can you please ", "would you ", "will you ", "astrobee, can you ", "robot, ", "POST"]
REL_WORDS = {
    "left": ["to the left of", "to the left of", "on the left of"],
    "right": ["to the right of", "to the right of", "on the right of"],
    "front": ["in front of"],
    "back": ["behind"],
    "above": ["above"],
    "below": ["below", "below", "under", "beneath"],
    "near": ["near", "next to", "beside", "close to"],
    "inside": ["in", "in", "inside"],
}
REL_PREFIX = ["", "", "", "that is ", "which is ", "located "]
CONN = ["{a} is connected to {b}", "{a} is connected to {b}", "{a} connects to {b}",
        "{a} is attached to {b}", "{a} and {b} are connected", "{a} and {b} are connected",
        "{a} is joined to {b}", "there is a hatch between {a} and {b}",
        "there is a hatch between {a} and {b}", "{a} and {b} are attached",
        "{a} is connected with {b}", "{a} connects with {b}", "{a} connects to {b}"]
LOC = ["{o} is in {p}", "{o} is in {p}", "{o} is inside {p}", "{o} is located in {p}",
       "{o} is stored in {p}", "{o} can be found in {p}", "{o} is kept in {p}"]


def capsule_forms(alias: str) -> list[str]:
    toks = alias.split()
    if toks[0] == "node":
        return [alias]
    if len(toks) > 1:
        return [f"the {alias}"]
    forms = [alias, f"the {alias} capsule", f"the {alias} module"]
    if alias in ("jem", "cupola"):      # names that also take a bare article
        forms.append(f"the {alias}")
    return forms


def say_capsule(world, cid, rng) -> str:
    alias = rng.choice(world[cid].all_names())
    return rng.choice(capsule_forms(alias))


def say_object(world, oid, rng, force_mod=False):
    head = "the " + world[oid].type.replace("_", " ")
    n_same = sum(1 for o in world.objects if o.type == world[oid].type)
    desc = descriptions(world, oid)
    if n_same == 1 and (not desc or (not force_mod and rng.random() < 0.55)):
        return head, False
    if not desc:
        return None, False
    # Choose the relation first (containment is down-weighted: it is frequent anyway
    # through location declarations), then a landmark for it.
    # To balance the relations and their wordings, prefer the least used so far.
    rels = sorted({r for r, _ in desc})
    rel = least_used(rels, rng, "relation")
    lid = rng.choice([l for r, l in desc if r == rel])
    lm = say_capsule(world, lid, rng) if world[lid].is_capsule else \
        "the " + world[lid].type.replace("_", " ")
    words = least_used(sorted(set(REL_WORDS[rel])), rng, "wording")
    return f"{head} {rng.choice(REL_PREFIX)}{words} {lm}", True


USED: Counter = Counter()


def least_used(options, rng, what):
    low = min(USED[what, o] for o in options)
    pick = rng.choice([o for o in options if USED[what, o] == low])
    USED[what, pick] += 1
    return pick


def finish(text: str, rng, question=False) -> str:
    if rng.random() < 0.3:
        text = text[0].upper() + text[1:]
    r = rng.random()
    if question:
        return text + ("?" if r < 0.7 else "")
    return text + ("." if r < 0.25 else "!" if r < 0.3 else "")


def wrap_command(core: str, rng) -> tuple[str, bool]:
    w = rng.choice(WRAP)
    if w == "POST":
        return core + " please", False
    return w + core, w.startswith(("can", "could", "would", "will")) or ", can" in w


def make_nav(world, rng):
    cid = rng.choice(world.capsule_ids)
    verb, prep = rng.choice(NAV)
    cap = say_capsule(world, cid, rng)
    core = f"{verb} {cap}" if prep is None else f"{verb} {prep} {cap}"
    text, q = wrap_command(core, rng)
    return finish(text, rng, q), {f"action(navigate,{cid})"}, ["navigate"]


def make_pick(world, rng):
    cands = [o.id for o in world.objects if o.can_be_picked]
    oid = rng.choice(cands)
    np_, mod = say_object(world, oid, rng)
    if np_ is None:
        return None
    verb = rng.choice(PICK)
    core = f"pick {np_} up" if verb == "pick ... up" else f"{verb} {np_}"
    text, q = wrap_command(core, rng)
    return finish(text, rng, q), {f"action(pickup,{oid})"}, ["pickup"] + (["spatial"] if mod else [])


def make_conn(world, rng):
    pairs = [p for p in TRUE_CONNECTIONS if p[0] in world and p[1] in world]
    if not pairs:
        return None
    a, b = rng.choice(pairs)
    if rng.random() < 0.5:
        a, b = b, a
    text = rng.choice(CONN).format(a=say_capsule(world, a, rng), b=say_capsule(world, b, rng))
    x, y = sorted((a, b))
    return finish(text, rng), {f"connected({x},{y})"}, ["declaration", "connection"]


def make_loc(world, rng):
    facts = []
    for o in world.objects:
        if o.is_capsule or o.id == world.robot:
            continue
        if sum(1 for p in world.objects if p.type == o.type) != 1:
            continue
        places = list(TRUE_PLACES.get(world.name, {}).get(o.id, []))
        if o.inside:
            places.append(o.inside)
            cap = world.capsule_of(o.id)
            if cap and cap != o.inside:
                places.append(cap)
        for p in places:
            if world[p].is_capsule or sum(1 for q in world.objects if q.type == world[p].type) == 1:
                facts.append((o.id, p))
    if not facts:
        return None
    oid, pid = rng.choice(facts)
    p = say_capsule(world, pid, rng) if world[pid].is_capsule else "the " + world[pid].type
    text = rng.choice(LOC).format(o="the " + world[oid].type, p=p)
    return finish(text, rng), {f"located({oid},{pid})"}, ["declaration", "location"]


def make_np(world, rng):
    cands = [o.id for o in world.objects if not o.is_capsule and o.id != world.robot]
    oid = rng.choice(cands)
    np_, mod = say_object(world, oid, rng, force_mod=True)
    if np_ is None:
        return None
    return np_, {f"object({oid})"}, ["np"] + (["spatial"] if mod else [])


MAKERS = (make_nav, make_pick, make_conn, make_loc, make_np)


def read_handwritten_keys() -> set[tuple[str, ...]]:
    keys = set()
    for name in ("test.txt", "novel.txt"):
        path = HERE / name
        if not path.is_file():
            continue
        for line in path.read_text(encoding="utf-8").splitlines():
            if not line.strip() or line.startswith("#") or "|" not in line:
                continue
            utt = line.split("|")[1].strip()
            keys.add(tuple(tokenize(utt)))
    return keys


def main() -> None:
    rng = random.Random(SEED)
    paper_lines = [l for l in (CORPUS / "train.jsonl").read_text(encoding="utf-8").splitlines()
                   if '"paper"' in l][:14]
    assert len(paper_lines) == 14 and all(json.loads(l)["id"] == f"paper-{i + 1:02d}"
                                          for i, l in enumerate(paper_lines))
    seen = {(json.loads(l)["world"], tuple(tokenize(json.loads(l)["utterance"]))) for l in paper_lines}
    held_out = read_handwritten_keys()   # utterances of test/novel, in any world
    rows = []
    for wname, counts in WORLDS.items():
        world = resolve_world(wname, [CORPUS / "worlds"])
        for maker, count in zip(MAKERS, counts):
            made, tries = 0, 0
            while made < count and tries < count * 40:
                tries += 1
                r = maker(world, rng)
                if r is None:
                    continue
                utt, meaning, tags = r
                key = (wname, tuple(tokenize(utt)))
                if key in seen or key[1] in held_out:
                    continue
                tree = annotate(utt, world)
                got = {s.text for s in tree.groundings}
                want = {s.text for s in parse_symbols(meaning)}
                if got != want:
                    raise SystemExit(f"{wname}: {utt!r}: root {got} != intended {want}")
                seen.add(key)
                rows.append({"utterance": utt, "world": wname, "tree": tree.to_string(),
                             "tags": tags + ["template"]})
                made += 1
            if made < count:
                print(f"warning: {wname} {maker.__name__}: only {made}/{count}", file=sys.stderr)
    dev, train = dev_split(rows, DEV_FRACTION, rng)

    def dump(split, items, prefix):
        lines = []
        for i, r in enumerate(items, 1):
            lines.append(json.dumps({"id": f"{prefix}-{i:03d}", **r}, ensure_ascii=False))
        return lines

    train_lines = paper_lines + dump("train", train, "train")
    atomic_write_text(CORPUS / "train.jsonl", "\n".join(train_lines) + "\n")
    atomic_write_text(CORPUS / "dev.jsonl", "\n".join(dump("dev", dev, "dev")) + "\n")
    print(f"train: {len(train_lines)} (14 paper + {len(train)} template), dev: {len(dev)}")


if __name__ == "__main__":
    main()
