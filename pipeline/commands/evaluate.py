"""``dcg evaluate [CONFIG] --model DIR [--split test] [--json]``: accuracy, per-class scores, latency."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pipeline.commands import add_overrides
from pipeline.harness.evaluation import evaluate_examples, evaluate_meanings, overlap_report


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evaluate", help="evaluate a trained model on a corpus split",
                       description="Ground every example of a split (on its annotated tree's structure, "
                                   "or parsed from text with --parse) and report root and complete-tree "
                                   "accuracy, per-class precision/recall/F1 and latency, with 95% "
                                   "confidence intervals; logged to mlflow.")
    p.add_argument("config", nargs="?", default=None,
                   help="config naming the corpus (default: the config the model was trained with)")
    p.add_argument("--model", required=True, help="model directory written by `dcg train`")
    p.add_argument("--split", default=None,
                   help="corpus split (default: the config's corpus.eval_split), or a meaning set in "
                        "<corpus>/free/ (free, free_dev): raw text with intended meanings, scored as "
                        "right / not understood / acted on wrongly")
    add_overrides(p, "override a config key (repeatable)")
    p.add_argument("--parse", action="store_true", help="parse the utterances with the model's parser "
                                                        "instead of using the annotated tree structure")
    p.add_argument("--beam", type=int, default=None, help="beam width (default: the model's)")
    p.add_argument("--json", action="store_true", help="print the full summary as JSON")
    p.add_argument("--no-mlflow", action="store_true", help="do not log to mlflow")
    p.set_defaults(func=run)


def _model_config(model_dir) -> str:
    """The config an evaluation without a config file uses: the model's own (its model.json)."""
    return str(Path(model_dir) / "model.json")


def _tags(args, grounder, split: str, parsed: bool) -> dict[str, str]:
    tags = {"command": "evaluate", "dcg.split": split, "dcg.parsed": str(bool(parsed)).lower(),
            "dcg.model_dir": str(args.model)}
    if grounder.metadata.get("corpus_hash"):
        tags["dcg.train.corpus.hash"] = str(grounder.metadata["corpus_hash"])
    return tags



def run(args: argparse.Namespace) -> int:
    from dcg.config import validate
    from dcg.corpus import load_corpus
    from dcg.errors import DCGError
    from eval.metrics import flat_metrics, summarize
    from pipeline.commands.ground import load_grounder
    from pipeline.harness.progress import each, stage
    from train.config import TRAIN_SCHEMA, check_train_config, load_train_config, resolve_path
    from train.fit import select_examples

    with stage(f"loading the model {args.model}"):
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
    from dcg.meanings import meaning_set_path

    meaning_set = meaning_set_path(resolve_path(cfg["corpus"]["path"]), split)
    if meaning_set.is_file():
        return run_meaning_set(args, grounder, cfg, meaning_set)
    with stage(f"reading the corpus {cfg['corpus']['path']}"):
        corpus = load_corpus(resolve_path(cfg["corpus"]["path"]))
        examples = select_examples(corpus, [split], cfg["corpus"], cfg["seed"])
    if not examples:
        raise DCGError(f"split {split!r} has no examples after the tag filters")
    if args.parse and grounder.parser is None:
        raise DCGError("--parse: this model has no parser")
    for ex in each("building the worlds' symbol spaces", examples, unit="examples"):
        grounder.use_space(ex.world, corpus.space(ex.world))
    records, groundings = evaluate_examples(
        grounder, each(f"grounding the {split} split{' (parsed)' if args.parse else ''}", examples,
                       unit="examples"), args.parse)
    with stage("computing the confidence intervals"):
        summary = summarize(records, seed=cfg["seed"])
    summary.update({"split": split, "model": str(args.model), "parsed": bool(args.parse),
                    "beam_width": grounder.beam_width})
    if not args.no_mlflow:
        from pipeline.harness import tracking

        with tracking.run(cfg["mlflow"]["experiment"], run_name=f"evaluate:{Path(args.model).name}:{split}",
                          tracking_uri=cfg["mlflow"]["tracking_uri"], tags=_tags(args, grounder, split, args.parse),
                          config=args.config or _model_config(args.model), overrides=args.overrides,
                          corpus=resolve_path(cfg["corpus"]["path"]),
                          description=f"dcg evaluate: the model {args.model} on the {split} split "
                                      f"({'parsed from raw text' if args.parse else 'annotated trees'}): "
                                      f"root and complete-tree accuracy, per-class scores, latency."), \
                stage("logging the results and figures to mlflow"):
            import mlflow

            mlflow.log_params({"model": str(args.model), "split": split, "parsed": args.parse,
                               "beam_width": grounder.beam_width,
                               "corpus_hash": grounder.metadata.get("corpus_hash", "")})
            mlflow.log_metrics(flat_metrics(summary))
            tracking.log_json(summary, "evaluation.json")
            mlflow.log_text("".join(json.dumps({"id": r.id, **g.to_json()}) + "\n"
                                    for r, g in zip(records, groundings)), "predictions.jsonl")
            from dcg.kinds import classify_root
            from pipeline.harness.evaluation_figures import log_evaluation_figures

            log_evaluation_figures(split, [classify_root(r.gold.groundings or ())[0].value for r in records],
                                   [g.kind.value for g in groundings], [r.latency_ms for r in records], 2.0)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    ra, ta, lat = summary["root_accuracy"], summary["tree_accuracy"], summary["latency"]
    print(f"{split}: {summary['n']} examples ({'parsed' if args.parse else 'annotated trees'}), "
          f"beam {grounder.beam_width}")
    print(f"  root accuracy          {ra['value']:.3f}  95% CI [{ra['low']:.3f}, {ra['high']:.3f}]  "
          f"({ra['k']}/{ra['n']})")
    print(f"  complete-tree accuracy {ta['value']:.3f}  95% CI [{ta['low']:.3f}, {ta['high']:.3f}]  "
          f"({ta['k']}/{ta['n']})")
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




def run_meaning_set(args, grounder, cfg, path) -> int:
    from dcg.corpus import load_corpus
    from dcg.meanings import load_meaning_set
    from eval.metrics import quantile_interval
    from eval.outcomes import by_group, rates
    from pipeline.harness.progress import each, stage
    from train.config import resolve_path
    from train.fit import select_examples

    examples = load_meaning_set(path)
    records = evaluate_meanings(grounder, each(f"grounding the meaning set {path.stem}", examples,
                                               unit="utterances"))
    summary = rates(records)
    lat = [r.latency_ms for r in records]
    summary["latency"] = {"p50_ms": quantile_interval(lat, 0.5).as_dict(), "max_ms": max(lat)}
    summary["by_voice"] = by_group(records)
    with stage("comparing with the training examples"):
        corpus = load_corpus(resolve_path(cfg["corpus"]["path"]))
        train = select_examples(corpus, cfg["corpus"]["train_splits"], cfg["corpus"], cfg["seed"])
        summary["overlap"] = overlap_report(examples, records, train)
    summary.update({"split": path.stem, "meaning_set": str(path), "model": str(args.model), "parsed": True})
    if not args.no_mlflow:
        from pipeline.harness import tracking

        with tracking.run(cfg["mlflow"]["experiment"], run_name=f"evaluate:{Path(args.model).name}:{path.stem}",
                          tracking_uri=cfg["mlflow"]["tracking_uri"], tags=_tags(args, grounder, path.stem, True),
                          config=args.config or _model_config(args.model), overrides=args.overrides,
                          corpus=resolve_path(cfg["corpus"]["path"]),
                          description=f"dcg evaluate: the model {args.model} on the blind meaning set "
                                      f"{path.stem} (raw text): right / not understood / acted on wrongly."), \
                stage("logging the results and figures to mlflow"):
            import mlflow

            mlflow.log_params({"model": str(args.model), "split": path.stem, "parsed": True})
            mlflow.log_metrics({k: v["value"] for k, v in summary.items()
                                if isinstance(v, dict) and "value" in v})
            tracking.log_json(summary, "evaluation.json")
            from eval.outcomes import intended_kind
            from pipeline.harness.evaluation_figures import log_evaluation_figures

            log_evaluation_figures(path.stem, [intended_kind(r.meaning).value for r in records],
                                   [r.kind.value for r in records], [r.latency_ms for r in records], 2.0)
            mlflow.log_text("".join(json.dumps({
                "id": r.id, "utterance": r.utterance, "meaning": r.meaning.text if r.meaning else None,
                "predicted": [s.text for s in r.predicted], "kind": r.kind.value,
                "outcome": r.outcome.value, "confidence": r.confidence}) + "\n" for r in records),
                "predictions.jsonl")
    if args.json:
        print(json.dumps(summary, indent=2, default=str))
        return 0
    print(f"{path.stem}: {summary['n']} utterances parsed from raw text "
          f"({summary['n_in_scope']} commands and facts, {summary['n_out_of_scope']} questions and other talk)")
    for key, label in (("in_scope_right", "commands/facts right"),
                       ("in_scope_not_understood", "commands/facts not understood"),
                       ("in_scope_acted_wrongly", "commands/facts acted on wrongly"),
                       ("out_of_scope_not_acted", "other talk not acted on"),
                       ("out_of_scope_answered_right", "other talk recognised"),
                       ("acted_wrongly", "all utterances acted on wrongly")):
        v = summary[key]
        print(f"  {label:<34} {v['value']:.3f}  95% CI [{v['low']:.3f}, {v['high']:.3f}]  ({v['k']}/{v['n']})")
    for name, g in summary["overlap"].items():
        acc = "n/a" if g["in_scope_right"] is None else f"{g['in_scope_right']:.3f}"
        print(f"  {name:<38} {g['n']:>4} utterances, commands/facts right {acc}")
    print(f"  latency ms: p50 {summary['latency']['p50_ms']['value']:.3f}, max {summary['latency']['max_ms']:.3f}")
    return 0
