"""Add the examples written by other writers (``written/*.jsonl``) to train and dev.

``written/`` holds utterances written for the training worlds by eight writer
sessions that were given only ``written/BRIEF.md`` (the setting, the world
files and the meaning notation) and a part each: a phrasing family
(``navigation``: commands to fly, negated and look-alike requests;
``objects``: pick-ups, location facts, object questions;
``connections_talk``: connection facts, questions, social talk, stop,
unsupported and unclear talk) or a group of voices (``voices_ops``: crew on a
radio loop and ground controllers; ``voices_people``: new users, non-native
speakers, tired crew; ``verbs``: the widest range of verbs and frames;
``context``: reasons, times and preambles around the request; ``terse``:
clipped, checklist and radio style, abbreviations and typos). They never saw
the corpus, its templates, the code or the blind ``free`` sets. Each line is
``{"world", "utterance", "meaning"}`` in the notation of
:func:`dcg.meanings.meaning_symbols` (tasks included).

Every line is bracketed and grounded by
:func:`pipeline.meaning_annotator.annotate_meaning` from its meaning; lines it
refuses (a meaning whose object the words do not pick out, e.g. "the left
drill" with no landmark, which the symbol space cannot express) are left out
and counted. A seeded 15 % of the kept lines go to dev, the rest to train.
Earlier ``written`` examples in train.jsonl / dev.jsonl are replaced, every
other line is kept as it is; utterances that occur in test or novel (in any
world) are dropped. Run after build_handwritten.py and build_train_dev.py:

    .venv/bin/python data/corpus/authoring/build_written.py
"""

from __future__ import annotations

import json
import random
import sys
from collections import Counter

from common import CORPUS, HERE, dev_split  # first: puts this checkout on sys.path

from dcg.text import tokenize  # noqa: E402
from dcg.world import atomic_write_text, resolve_world  # noqa: E402
from dcg.meanings import is_task_meaning, meaning_symbols  # noqa: E402
from dcg.chunker import annotate_meaning  # noqa: E402
from dcg.fragment import AnnotationError  # noqa: E402

SEED = 20261216
DEV_FRACTION = 0.15
FAMILIES = ("navigation", "objects", "connections_talk", "voices_ops", "voices_people", "verbs",
            "context", "terse")
#: Parts written later, each split on its own (so the earlier parts keep their train/dev split):
#: ``tasks`` holds multi-step tasks (sequences, visits, avoidance, patrols, reactions; dcg.tasks),
#: from phrasing frames; ``tasks_order``, ``tasks_avoid`` and ``tasks_react`` were written by hand by
#: three writer sessions from the task brief (order and sets; avoidance and before/after; patrols
#: and reactions); ``phrasing2`` by two writer sessions from the brief plus a list of ways of
#: talking the dev sets showed missing (reasons after a command, idioms, numbered objects,
#: terse and radio questions, facts with a correction, negations with reasons); ``phrasing3`` by
#: two more from a second such list (commands inside longer turns, loose names, narrated facts).
#: A third round of 400 lines from a third list (what to do on arrival, fetching verbs inside
#: questions, facts with a contrast, purpose clauses, log-style talk) was measured worse on the
#: blind sets in aggregate (0.86/0.81/0.81 right against 0.88/0.83/0.83) and is not in the corpus.
#: ``phrasing4`` (picking one object out: "the one in i-hab", "the thing in the bag", sources,
#: typos of object words) and ``phrasing5`` (narrated facts of place and connection, corrections
#: and hesitations in flights, orders that are questions) were written by two writer sessions from
#: the brief plus lists drawn from free4 and free5's errors (both dev sets since); free6 was
#: written blind before either list and is not read.
LATER_FAMILIES = ("tasks", "tasks_order", "tasks_avoid", "tasks_react", "phrasing2", "phrasing3",
                  "phrasing4", "phrasing5")


def kind_tags(meaning: str) -> list[str]:
    if is_task_meaning(meaning):
        heads = [c.split()[0] for c in meaning.split(";")]
        heads = [" ".join(c.split()[:2]).replace(" ", "_") if c.split()[0] == "on" else h
                 for c, h in zip(meaning.split(";"), heads)]
        return ["task"] + sorted(set(heads))
    head = meaning.split()[0]
    if head in ("navigate", "pickup"):
        return [head]
    if head in ("connected", "located"):
        return ["declaration", "connection" if head == "connected" else "location"]
    if head.startswith("ask_"):
        return ["question"]
    if head.startswith("not_"):
        return ["negated"]
    return ["out_of_scope", head]


def main() -> int:
    held_out = set()
    for split in ("test", "novel"):
        for line in (CORPUS / f"{split}.jsonl").read_text(encoding="utf-8").splitlines():
            held_out.add(" ".join(tokenize(json.loads(line)["utterance"])))
    worlds: dict[str, object] = {}
    refused: Counter = Counter()
    seen: set[tuple[str, str]] = set()
    parts = {"dev": [], "train": []}
    for group in (FAMILIES,) + tuple((f,) for f in LATER_FAMILIES):
        rows = read_rows(group, held_out, worlds, refused, seen)
        dev, train = dev_split(rows, DEV_FRACTION, random.Random(SEED if group == FAMILIES else f"{SEED}-{group[0]}"))
        parts["dev"] += dev
        parts["train"] += train
    for split, new in parts.items():
        path = CORPUS / f"{split}.jsonl"
        kept = [line for line in path.read_text(encoding="utf-8").splitlines()
                if line.strip() and "written" not in json.loads(line).get("tags", [])]
        out = list(kept)
        for i, row in enumerate(new, 1):
            out.append(json.dumps({"id": f"{split}-w{i:04d}", **row}, ensure_ascii=False))
        atomic_write_text(path, "\n".join(out) + "\n")
        print(f"{split}: {len(kept)} kept + {len(new)} written = {len(out)}")
    print(f"left out: {sum(refused.values())} {dict(refused)}")
    return 0


def read_rows(families: tuple[str, ...], held_out: set[str], worlds: dict, refused: Counter,
              seen: set[tuple[str, str]]) -> list[dict]:
    """The annotated rows of some written parts (lines the annotator refuses are counted and left out)."""
    rows: list[dict] = []
    for family in families:
        path = HERE / "written" / f"{family}.jsonl"
        for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if not line.strip():
                continue
            d = json.loads(line)
            wname, utt, meaning = d["world"], d["utterance"], d["meaning"]
            key = (wname, " ".join(tokenize(utt)))
            if not key[1] or key in seen or key[1] in held_out:
                refused["duplicate, empty or in test/novel"] += 1
                continue
            seen.add(key)
            if wname not in worlds:
                worlds[wname] = resolve_world(wname, [CORPUS / "worlds"])
            try:
                tree = annotate_meaning(utt, worlds[wname], meaning_symbols(meaning))
            except (AnnotationError, ValueError) as e:
                refused["task" if is_task_meaning(meaning) else meaning.split()[0]] += 1
                print(f"left out {path.name}:{lineno}: {e}", file=sys.stderr)
                continue
            rows.append({"utterance": utt, "world": wname, "tree": tree.to_string(),
                         "tags": kind_tags(meaning) + ["written", family]})
    return rows


if __name__ == "__main__":
    sys.exit(main())
