"""``dcg corpus validate|stats|synth|annotate|add|import-h2sl|export-h2sl``."""

from __future__ import annotations

import argparse
import importlib
import json
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("corpus", help="validate, describe and grow annotated corpora",
                       description="Validate, describe and grow annotated corpora.")
    csub = p.add_subparsers(dest="corpus_command", metavar="ACTION", required=True)
    v = csub.add_parser("validate", help="check every example of a corpus; non-zero exit on any problem")
    v.add_argument("path", help="a corpus directory or one split file (*.jsonl)")
    v.set_defaults(func=run_validate)
    s = csub.add_parser("stats", help="examples, phrases, unique words, worlds per split")
    s.add_argument("path", help="a corpus directory or one split file")
    s.add_argument("--json", action="store_true", help="print the same figures as JSON")
    s.set_defaults(func=run_stats)
    for name in ACTION_MODULES:
        try:
            module = importlib.import_module(f"pipeline.commands.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"pipeline.commands.{name}":
                continue
            raise
        module.register_actions(csub)


#: Modules that add more corpus actions with ``register_actions(subparsers)``.
ACTION_MODULES = ("corpus_synth", "corpus_annotate", "corpus_h2sl")


def report_validation(path) -> int:
    """Validate a corpus, print every problem (file:line) to stderr; 0 if valid, else 1."""
    from dcg.corpus import validate_corpus
    from pipeline.harness.progress import stage

    with stage(f"validating {path}"):
        corpus, problems = validate_corpus(path)
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        print(f"{path}: {len(problems)} problem(s); {len(corpus)} valid example(s)", file=sys.stderr)
        return 1
    print(f"{path}: {len(corpus)} examples OK ({', '.join(corpus.splits)})")
    return 0


def run_validate(args: argparse.Namespace) -> int:
    return report_validation(args.path)


def stats_table(corpus) -> dict:
    from dcg.corpus import corpus_stats

    table = {split: corpus_stats(corpus.split(split), corpus.space) for split in corpus.splits}
    table["all"] = corpus_stats(corpus.examples, corpus.space)
    for tag in sorted({t for e in corpus for t in e.tags}):
        table[f"tag:{tag}"] = corpus_stats(corpus.tagged(tag), corpus.space)
    return table


def run_stats(args: argparse.Namespace) -> int:
    from dcg.corpus import load_corpus
    from pipeline.harness.progress import stage

    with stage(f"reading and counting {args.path}"):
        corpus = load_corpus(args.path)
        table = stats_table(corpus)
    if args.json:
        print(json.dumps(table, indent=2))
        return 0
    cols = ["examples", "phrases", "unique_words", "worlds", "objects_per_world_min",
            "objects_per_world_max", "symbols_per_example_mean"]
    heads = ["split", "examples", "phrases", "unique words", "worlds", "objects/world", "symbols/example"]
    rows = [[name] + [str(v[c]) for c in cols[:4]]
            + [f"{v['objects_per_world_min']}-{v['objects_per_world_max']}", str(v[cols[6]])]
            for name, v in table.items()]
    print("| " + " | ".join(heads) + " |")
    print("|" + "|".join("---" for _ in heads) + "|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    return 0
