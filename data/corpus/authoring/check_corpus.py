"""Check the corpus beyond ``validate_corpus``; exit status 1 on any error.

0. every corpus world makes true the spatial facts it was laid out for (WORLD_FACTS);
1. every split validates (dcg.corpus.validate_corpus);
2. train.jsonl starts with the 14 paper examples (paper-01..14, tag "paper");
3. every tree (the paper's included) is exactly what the conventions' reference
   implementation (dcg.corpora.synth.annotate) produces for its utterance;
4. compositional consistency: within one world, a phrase with the same label,
   the same own words and the same children's groundings always has the same
   grounding, across all splits;
5. spatial truth, re-checked independently of the annotator: every modified NP
   (NP {sel} (NP {head}) MOD{region(r,L)}) has sel = the head's objects that
   stand in r to L by the geometry of dcg/world.py positions (see
   relation_holds), and every located(O,P) declaration agrees with the world
   when the world knows O's place;
6. novel split: its worlds' capsule names and object types occur in no
   train/dev/test world, and no train/dev/test world holds its types;
7. no (world, utterance) pair occurs twice; reports words of dev/test/novel
   unseen in train.

    .venv/bin/python data/corpus/authoring/check_corpus.py
"""

from __future__ import annotations

import json
import sys
from collections import Counter, defaultdict

from common import CORPUS  # first: puts this checkout on sys.path

from dcg.corpus import corpus_stats, validate_corpus  # noqa: E402
from dcg.world import resolve_world  # noqa: E402
from dcg.chunker import annotate_meaning  # noqa: E402
from dcg.corpora.synth import annotate, relation_holds  # noqa: E402


#: The spatial facts each corpus world was laid out to make true (its header comment),
#: and facts that must be false so that the spatial twins are told apart.
WORLD_FACTS = {
    "paper_table": ["left drill laptop", "right camera laptop", "!left camera laptop"],
    "paper_full": ["left drill laptop", "right camera laptop", "inside drill jem"],
    "iss_columbus": ["left drill_1 laptop", "!left drill_2 laptop", "right drill_2 laptop",
                     "!right drill_1 laptop", "above camera laptop", "inside screwdriver toolbox",
                     "inside screwdriver us_lab", "inside bag node3"],
    "iss_uslab": ["front camera_1 laptop", "!front camera_2 laptop", "back camera_2 laptop",
                  "!back camera_1 laptop", "below screwdriver_2 laptop", "!below screwdriver_1 laptop",
                  "right toolbox laptop", "!near toolbox laptop", "inside screwdriver_1 toolbox",
                  "!inside screwdriver_2 toolbox", "inside drill bag", "inside drill node1"],
    "jem_two_drills": ["left drill_1 laptop", "right drill_2 laptop", "!left drill_2 laptop",
                       "front camera laptop", "inside screwdriver toolbox", "inside screwdriver columbus"],
    "jem_stack": ["above camera_1 laptop", "below camera_2 laptop", "!above camera_2 laptop",
                  "back drill laptop", "inside screwdriver bag", "inside screwdriver harmony"],
    "node_hub": ["left camera_1 laptop", "!left camera_2 laptop", "right toolbox laptop",
                 "inside camera_2 cupola", "inside camera_1 node3", "inside screwdriver toolbox"],
    "lab_bench": ["left screwdriver_2 laptop", "near screwdriver_2 laptop", "!near screwdriver_1 laptop",
                  "right toolbox laptop", "inside screwdriver_1 toolbox", "above drill laptop",
                  "inside camera bag"],
    "table_four_drills": ["left drill_1 laptop", "right drill_2 laptop", "front drill_3 laptop",
                          "back drill_4 laptop", "!front drill_1 laptop", "!left drill_3 laptop",
                          "above camera_1 laptop", "below camera_2 laptop"],
    "novel_russian": ["left wrench_1 tablet", "right wrench_2 tablet", "!left wrench_2 tablet",
                      "above hammer tablet", "inside flashlight crate", "inside flashlight rassvet"],
    "novel_airlocks": ["front flashlight_1 multimeter", "back flashlight_2 multimeter",
                       "!front flashlight_2 multimeter", "below scanner multimeter"],
    "novel_gateway": ["left hammer_1 tablet", "near hammer_1 tablet", "!near hammer_2 tablet",
                      "above wrench tablet", "inside hammer_2 ihab", "inside multimeter crate"],
}


def check_world_facts(errors: list[str]) -> None:
    for name, facts in WORLD_FACTS.items():
        w = resolve_world(name, [CORPUS / "worlds"])
        for f in facts:
            neg = f.startswith("!")
            rel, a, b = f.lstrip("!").split()
            if relation_holds(w, rel, a, b) == neg:
                errors.append(f"world {name}: intended fact {f!r} does not hold")


def main() -> int:
    errors: list[str] = []
    check_world_facts(errors)
    corpus, problems = validate_corpus(CORPUS)
    errors += [f"validate: {p}" for p in problems]
    # 2. paper lines first
    train_lines = (CORPUS / "train.jsonl").read_text(encoding="utf-8").splitlines()
    for i in range(14):
        d = json.loads(train_lines[i])
        if d["id"] != f"paper-{i + 1:02d}" or d.get("tags") != ["paper"]:
            errors.append(f"train.jsonl line {i + 1} is not paper-{i + 1:02d}")
    # 3. re-annotation: written examples by the chunker from their meaning (the root), the
    #    others by the fragment's annotator (as tests/dcg/corpora/test_synth_corpus.py checks)
    for e in corpus:
        if "written" in e.tags:
            t = annotate_meaning(e.utterance, e.world, tuple(e.tree.groundings or ()))
        else:
            t = annotate(e.utterance, e.world)
        if t.to_string() != e.tree.to_string():
            errors.append(f"{e.source}: {e.id}: tree differs from annotate():\n  file: "
                          f"{e.tree.to_string()}\n  annotate: {t.to_string()}")
    # 4. consistency
    table: dict[tuple, dict[tuple, str]] = defaultdict(dict)
    # (written examples are bracketed in context by the chunker, where the same words may rightly
    # ground differently: "above the laptop" is a region as a modifier and the laptop as a goal)
    for e in corpus:
        if "written" in e.tags:
            continue
        for p in e.tree.postorder():
            key = (p.label, tuple((w.pos, w.text) for w in p.words),
                   tuple(tuple(s.text for s in c.groundings) for c in p.phrases))
            val = tuple(s.text for s in p.groundings)
            prev = table[e.world.name].setdefault(key, (val, e.id))
            if prev[0] != val:
                errors.append(f"{e.id}: inconsistent grounding of ({p.label} {' '.join(p.tokens())}) "
                              f"in world {e.world.name}: {val} here, {prev[0]} in {prev[1]}")
    # 5. spatial truth
    for e in corpus:
        w = e.world
        for p in e.tree.postorder():
            kids = p.phrases
            if (p.label == "NP" and len(kids) == 2 and kids[0].label == "NP"
                    and kids[1].label in ("PP", "SBAR", "VP")):
                regs = [s for s in kids[1].groundings if s.cls == "region"]
                if len(regs) != 1:
                    continue
                rel, lid = regs[0].args
                head = {str(s.args[0]) for s in kids[0].groundings}
                want = {o for o in head if relation_holds(w, rel, o, lid)}
                got = {str(s.args[0]) for s in p.groundings}
                if got != want:
                    errors.append(f"{e.id}: ({' '.join(p.tokens())}) grounds {got}, geometry says {want}")
        root = e.tree.groundings
        for s in root:
            if s.cls == "located":
                o, place = s.args
                if w[o].inside is not None and not relation_holds(w, "inside", o, place):
                    errors.append(f"{e.id}: declares {s} but world {w.name} has {o} in {w[o].inside}")
    # 6. novel disjointness
    def names_types(worlds):
        names, types = set(), set()
        for w in worlds:
            for o in w.objects:
                if o.is_capsule:
                    names |= set(o.all_names())
                elif o.id != w.robot:
                    types.add(o.type)
        return names, types

    known_worlds = {e.world.name: e.world for e in corpus if e.split != "novel"}
    novel_worlds = {e.world.name: e.world for e in corpus if e.split == "novel"}
    kn, kt = names_types(known_worlds.values())
    nn, nt = names_types(novel_worlds.values())
    if set(known_worlds) & set(novel_worlds):
        errors.append(f"novel worlds also used elsewhere: {set(known_worlds) & set(novel_worlds)}")
    if kn & nn:
        errors.append(f"novel capsule names also in known worlds: {kn & nn}")
    if kt & nt:
        errors.append(f"novel object types also in known worlds: {kt & nt}")
    # 7. duplicates and vocabulary
    # the same words in the same world in two splits would leak a held-out example into training
    splits: dict[tuple, set[str]] = defaultdict(set)
    for e in corpus:
        splits[(e.world.name, tuple(e.tree.tokens()))].add(e.split)
    errors += [f"example in several splits {k}: {sorted(v)}" for k, v in splits.items() if len(v) > 1]
    train_words = Counter(w for e in corpus.split("train") for w in e.tree.tokens())
    report = {}
    for split in corpus.splits:
        exs = corpus.split(split)
        words = Counter(w for e in exs for w in e.tree.tokens())
        report[split] = corpus_stats(exs, corpus.space)
        if split != "train":
            unseen = sorted(w for w in words if w not in train_words)
            toks = sum(words.values())
            report[split]["unseen_in_train"] = (
                f"{len(unseen)} types, {sum(words[w] for w in unseen)}/{toks} tokens: {' '.join(unseen)}")
        rare = sorted(w for w in words if train_words[w] == 1)
        if split == "test":
            report[split]["seen_once_in_train"] = " ".join(rare)
    same_utt = {tuple(e.tree.tokens()) for e in corpus.split("train")}
    for split in ("dev", "test", "novel"):
        n = sum(1 for e in corpus.split(split) if tuple(e.tree.tokens()) in same_utt)
        report[split]["utterances_also_in_train_other_world"] = n
    for split, r in report.items():
        print(split, json.dumps(r, indent=1))
    kinds = Counter((e.split, e.tags[0]) for e in corpus)
    print("kinds:", dict(sorted(kinds.items())))
    for err in errors:
        print("ERROR", err)
    print(f"{len(corpus)} examples, {len(errors)} error(s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
