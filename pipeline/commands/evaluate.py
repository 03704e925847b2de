"""``dcg evaluate [CONFIG] --model DIR [--split test] [--json]``: accuracy, per-class scores, latency."""

from __future__ import annotations

import argparse
import json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evaluate", help="evaluate a trained model on a corpus split",
                       description="Ground every example of a split (on its annotated tree's structure, "
                                   "or parsed from text with --parse) and report root and complete-tree "
                                   "accuracy, per-class precision/recall/F1 and latency, with 95%% "
                                   "confidence intervals; logged to mlflow.")
    p.add_argument("config", nargs="?", default=None,
                   help="config naming the corpus (default: the config the model was trained with)")
    p.add_argument("--model", required=True, help="model directory written by `dcg train`")
    p.add_argument("--split", default=None, help="corpus split (default: the config's corpus.eval_split)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key (repeatable)")
    p.add_argument("--parse", action="store_true", help="parse the utterances with the model's parser "
                                                        "instead of using the annotated tree structure")
    p.add_argument("--beam", type=int, default=None, help="beam width (default: the model's)")
    p.add_argument("--json", action="store_true", help="print the full summary as JSON")
    p.add_argument("--no-mlflow", action="store_true", help="do not log to mlflow")
    p.set_defaults(func=run)


def evaluate_examples(grounder, examples, parse: bool = False):
    """Ground each example; returns eval Records and the Groundings."""
    from eval.metrics import Record

    records, groundings = [], []
    for ex in examples:
        g = grounder.ground(ex.utterance, ex.world) if parse else grounder.ground_tree(ex.tree, ex.world, ex.utterance)
        records.append(Record(ex.id, ex.tree, g.tree, g.latency_ms, g.kind))
        groundings.append(g)
    return records, groundings


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dcg.config import validate
    from dcg.corpus import load_corpus
    from dcg.errors import DCGError
    from eval.metrics import flat_metrics, summarize
    from pipeline.commands.ground import load_grounder
    from train.config import TRAIN_SCHEMA, check_train_config, load_train_config, resolve_path
    from train.fit import select_examples

    grounder = load_grounder(args.model, args.beam)
    if args.config is not None or not grounder.config:
        cfg = load_train_config(args.config, args.overrides)
    else:
        from dcg.config import parse_override, set_path

        cfg = dict(grounder.config)
        for ov in args.overrides:
            keys, value = parse_override(ov)
            set_path(cfg, keys, value)
        cfg = check_train_config(validate(cfg, TRAIN_SCHEMA, f"{args.model} (model config)"))
    split = args.split or cfg["corpus"]["eval_split"]
    corpus = load_corpus(resolve_path(cfg["corpus"]["path"]))
    examples = select_examples(corpus, [split], cfg["corpus"], cfg["seed"])
    if not examples:
        raise DCGError(f"split {split!r} has no examples after the tag filters")
    if args.parse and grounder.parser is None:
        raise DCGError("--parse: this model has no parser")
    for ex in examples:
        grounder.use_space(ex.world, corpus.space(ex.world))
    records, groundings = evaluate_examples(grounder, examples, args.parse)
    summary = summarize(records, seed=cfg["seed"])
    summary.update({"split": split, "model": str(args.model), "parsed": bool(args.parse),
                    "beam_width": grounder.beam_width})
    if not args.no_mlflow:
        from pipeline import tracking

        with tracking.run(cfg["mlflow"]["experiment"], run_name=f"evaluate:{Path(args.model).name}:{split}",
                          tracking_uri=cfg["mlflow"]["tracking_uri"], tags={"command": "evaluate"}):
            import mlflow

            mlflow.log_params({"model": str(args.model), "split": split, "parsed": args.parse,
                               "beam_width": grounder.beam_width,
                               "corpus_hash": grounder.metadata.get("corpus_hash", "")})
            mlflow.log_metrics(flat_metrics(summary))
            tracking.log_json(summary, "evaluation.json")
            mlflow.log_text("".join(json.dumps({"id": r.id, **g.to_json()}) + "\n"
                                    for r, g in zip(records, groundings)), "predictions.jsonl")
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    ra, ta, lat = summary["root_accuracy"], summary["tree_accuracy"], summary["latency"]
    print(f"{split}: {summary['n']} examples ({'parsed' if args.parse else 'annotated trees'}), beam {grounder.beam_width}")
    print(f"  root accuracy          {ra['value']:.3f}  95% CI [{ra['low']:.3f}, {ra['high']:.3f}]  ({ra['k']}/{ra['n']})")
    print(f"  complete-tree accuracy {ta['value']:.3f}  95% CI [{ta['low']:.3f}, {ta['high']:.3f}]  ({ta['k']}/{ta['n']})")
    print(f"  latency ms: p50 {lat['p50_ms']['value']:.3f} [{lat['p50_ms']['low']:.3f}, {lat['p50_ms']['high']:.3f}]"
          f"  p95 {lat['p95_ms']['value']:.3f}  max {lat['max_ms']:.3f}")
    print("  per class (all phrases): precision / recall / F1")
    for cls, sc in summary["per_class"].items():
        print(f"    {cls:<18} {sc['precision']['value']:.3f} / {sc['recall']['value']:.3f} / "
              f"{sc['f1']['value']:.3f}  (support {sc['support']})")
    if summary["errors"]:
        print(f"  root errors ({len(summary['errors'])}): {' '.join(summary['errors'][:20])}"
              + (" ..." if len(summary["errors"]) > 20 else ""))
    return 0
