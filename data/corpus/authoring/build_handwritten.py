"""Build test.jsonl and novel.jsonl from the hand-written lines of test.txt / novel.txt.

Each line of those files was written by hand: ``world | utterance | meaning``,
the meaning (the root's grounding set) worked out from the world file. This
script brackets and grounds each utterance with the conventions' reference
implementation (:func:`dcg.corpora.synth.annotate`) and stops with an
error if the root grounding differs from the hand-written meaning, or if the
utterance cannot be annotated (outside the fragment, ambiguous, or a spatial
phrase that is false in the world).

    .venv/bin/python data/corpus/authoring/build_handwritten.py
"""

from __future__ import annotations

import json

from common import CORPUS, HERE  # first: puts this checkout on sys.path

from dcg.symbols import parse_symbols, split_symbol_texts  # noqa: E402
from dcg.world import atomic_write_text, resolve_world  # noqa: E402
from dcg.corpora.synth import AnnotationError, annotate  # noqa: E402


def kind_tags(tree) -> list[str]:
    root = tree.groundings[0]
    if root.cls == "action":
        tags = [str(root.args[0])]
    elif root.cls == "connected":
        tags = ["declaration", "connection"]
    elif root.cls == "located":
        tags = ["declaration", "location"]
    else:
        tags = ["np"]
    if root.cls in ("action", "object") and any(
            s.cls == "region" for p in tree.postorder() for s in p.groundings):
        tags.append("spatial")
    return tags


def build(src: str, split: str, extra_tags: list[str]) -> int:
    rows, errors = [], []
    worlds = {}
    for lineno, line in enumerate((HERE / src).read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        parts = [x.strip() for x in line.split("|")]
        if len(parts) != 3:
            errors.append(f"{src}:{lineno}: expected 'world | utterance | meaning'")
            continue
        wname, utt, meaning = parts
        if wname not in worlds:
            worlds[wname] = resolve_world(wname, [CORPUS / "worlds"])
        try:
            tree = annotate(utt, worlds[wname])
        except AnnotationError as e:
            errors.append(f"{src}:{lineno}: {e}")
            continue
        want = set(parse_symbols(split_symbol_texts(meaning)))
        if set(tree.groundings) != want:
            errors.append(f"{src}:{lineno}: {utt!r}: root grounds "
                          f"{{{' '.join(s.text for s in tree.groundings)}}}, hand-written meaning is "
                          f"{{{' '.join(s.text for s in sorted(want))}}}")
            continue
        rows.append({"id": f"{split}-{len(rows) + 1:03d}", "utterance": utt, "world": wname,
                     "tree": tree.to_string(), "tags": kind_tags(tree) + extra_tags})
    if errors:
        raise SystemExit("\n".join(errors))
    atomic_write_text(CORPUS / f"{split}.jsonl", "".join(json.dumps(r, ensure_ascii=False) + "\n" for r in rows))
    return len(rows)


def main() -> None:
    n_test = build("test.txt", "test", ["handwritten"])
    n_novel = build("novel.txt", "novel", ["handwritten", "novel"])
    print(f"test: {n_test}, novel: {n_novel}")


if __name__ == "__main__":
    main()
