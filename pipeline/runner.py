"""The main job: train, evaluate, and fly the paper's scenarios, on embedded defaults.

``dcg run configs/pipeline.yaml`` (the README's first quick-start command):

1. train the grounder from ``train_config`` and write it to ``model_dir``;
2. evaluate it first on the blind meaning sets of ``evaluate.meaning_sets``
   (``data/corpus/free/``: raw text written by writers who never saw the corpus;
   right / not understood / acted on wrongly, :mod:`eval.outcomes`), then on each
   of ``evaluate.splits``, on the annotated trees and on parsed raw text (root and
   complete-tree accuracy with 95% intervals, latency);
3. run the scenario file (the paper's three demonstrations) with that model;
4. print the summary tables.

Everything is one mlflow parent run with a child run per stage (local sqlite
store unless ``MLFLOW_TRACKING_URI`` says otherwise); a stage that fails marks
its run and the parent FAILED.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Callable, Mapping

from dcg.config import load_config
from dcg.world import atomic_write_text, repo_root

PIPELINE_SCHEMA: dict[str, Any] = {
    "description": "",
    "train_config": "configs/default.yaml",
    "train_overrides": [],
    "model_dir": "runs/models/default",
    "evaluate": {"meaning_sets": ["free"], "splits": ["test", "novel"], "parsed": True},
    "scenarios": "configs/scenarios/paper.yaml",
    "output_dir": "runs/pipeline",
    "mlflow": {"experiment": "dcg-pipeline", "tracking_uri": None},
}


def load_pipeline_config(path: str | Path | None, overrides=()) -> dict[str, Any]:
    return load_config(path, PIPELINE_SCHEMA, overrides)


def _in_repo(path: str) -> Path:
    p = Path(path)
    return p if p.is_absolute() else repo_root() / p


def run_pipeline(cfg: Mapping[str, Any], log: Callable[[str], None] = print) -> dict[str, Any]:
    import mlflow

    from dcg.corpus import load_corpus
    from eval.metrics import flat_metrics, summarize
    from train.config import load_train_config, resolve_path
    from train.fit import select_examples, train_grounder, training_accuracy

    from . import tracking
    from .commands.evaluate import evaluate_examples, evaluate_meanings, overlap_report
    from .scenario import format_table, load_scenario_config, run_scenario_file

    tcfg = load_train_config(resolve_path(cfg["train_config"]), cfg["train_overrides"])
    model_dir = _in_repo(cfg["model_dir"])
    out = _in_repo(cfg["output_dir"]) / time.strftime("%Y%m%d-%H%M%S")
    report: dict[str, Any] = {"model_dir": str(model_dir), "output_dir": str(out)}
    uri = cfg["mlflow"]["tracking_uri"]
    with tracking.run(cfg["mlflow"]["experiment"], run_name="pipeline", tracking_uri=uri,
                      tags={"command": "run"}) as parent:
        tracking.log_config(cfg, "pipeline.yaml")
        corpus = load_corpus(resolve_path(tcfg["corpus"]["path"]))
        # 1. train
        with tracking.run(cfg["mlflow"]["experiment"], run_name="train", tracking_uri=uri, nested=True):
            tracking.log_config(tcfg)
            examples = select_examples(corpus, tcfg["corpus"]["train_splits"], tcfg["corpus"], tcfg["seed"],
                                       tcfg["corpus"]["train_fraction"])
            grounder, tr = train_grounder(tcfg, corpus, examples, log=log)
            acc, _ = training_accuracy(grounder, examples, tcfg["evaluation"]["train_accuracy_limit"], tcfg["seed"])
            grounder.metadata["train_root_accuracy"] = acc
            grounder.save(model_dir)
            mlflow.log_metrics({"train_time_s": tr.train_s, "n_examples": tr.n_examples,
                                "n_features": tr.n_features, "train_root_accuracy": acc})
            tracking.log_dir(model_dir, artifact_path="model")
        report["train"] = {"examples": tr.n_examples, "phrases": tr.n_phrases, "features": tr.n_features,
                           "train_time_s": round(tr.train_s, 3), "train_root_accuracy": round(acc, 4)}
        log(f"trained on {tr.n_examples} examples in {tr.train_s:.2f} s -> {model_dir}")
        # 2. evaluate: the blind sets first, then the corpus splits
        from dcg.meanings import load_meaning_set
        from eval.outcomes import rates

        report["free"] = {}
        for name in cfg["evaluate"]["meaning_sets"]:
            path = resolve_path(tcfg["corpus"]["path"]) / "free" / f"{name}.jsonl"
            with tracking.run(cfg["mlflow"]["experiment"], run_name=f"evaluate:{name}", tracking_uri=uri,
                              nested=True):
                mexs = load_meaning_set(path)
                recs = evaluate_meanings(grounder, mexs)
                summary = rates(recs)
                summary["overlap"] = overlap_report(mexs, recs, examples)
                mlflow.log_params({"split": name, "parsed": True})
                mlflow.log_metrics({k: v["value"] for k, v in summary.items()
                                    if isinstance(v, dict) and "value" in v})
                tracking.log_json(summary, "evaluation.json")
            report["free"][name] = summary
            log(f"{name}: commands/facts right {summary['in_scope_right']['value']:.3f}, other talk not acted on "
                f"{summary['out_of_scope_not_acted']['value']:.3f}, acted on wrongly "
                f"{summary['acted_wrongly']['value']:.3f} ({summary['n']} utterances)")
        report["evaluation"] = {}
        for split in cfg["evaluate"]["splits"]:
            exs = select_examples(corpus, [split], tcfg["corpus"], tcfg["seed"])
            for e in exs:
                grounder.use_space(e.world, corpus.space(e.world))
            for parsed in ([False, True] if cfg["evaluate"]["parsed"] else [False]):
                name = f"{split}{' (parsed)' if parsed else ''}"
                with tracking.run(cfg["mlflow"]["experiment"], run_name=f"evaluate:{name}", tracking_uri=uri,
                                  nested=True):
                    records, _ = evaluate_examples(grounder, exs, parse=parsed)
                    summary = summarize(records, seed=tcfg["seed"])
                    mlflow.log_params({"split": split, "parsed": parsed})
                    mlflow.log_metrics(flat_metrics(summary))
                    tracking.log_json(summary, "evaluation.json")
                report["evaluation"][name] = summary
                ra, ta = summary["root_accuracy"], summary["tree_accuracy"]
                log(f"{name}: root {ra['value']:.3f} [{ra['low']:.3f}, {ra['high']:.3f}], "
                    f"tree {ta['value']:.3f}, p50 {summary['latency']['p50_ms']['value']:.3f} ms")
        # 3. scenarios
        scfg = load_scenario_config(resolve_path(cfg["scenarios"]),
                                    [f"model.dir={model_dir}", f"output_dir={out / 'scenarios'}",
                                     f"mlflow.experiment={cfg['mlflow']['experiment']}"])
        with tracking.run(cfg["mlflow"]["experiment"], run_name="scenarios", tracking_uri=uri, nested=True):
            tracking.log_config({k: v for k, v in scfg.items() if not k.startswith("_")}, "scenario.yaml")
            results = run_scenario_file(scfg, use_mlflow=False, log=log)
            for r in results:
                mlflow.log_metrics({f"{r.name}.{k}": float(v) for k, v in r.timings.items()})
                mlflow.log_metric(f"{r.name}.success", float(r.success))
            tracking.log_dir(out / "scenarios", artifact_path="scenarios")
        report["scenarios"] = [r.to_json() for r in results]
        report["scenario_table"] = format_table(results)
        report["all_as_expected"] = all(r.as_expected is not False for r in results)
        mlflow.log_metric("scenarios_as_expected", float(report["all_as_expected"]))
        report["mlflow_run_id"] = parent.info.run_id
        atomic_write_text(out / "report.json", json.dumps(report, indent=2, default=str))
        tracking.log_json(report, "report.json")
    return report


def format_report(report: Mapping[str, Any]) -> str:
    lines = ["## Grounding: blind sets (raw text)", "",
             "| set | utterances | commands/facts right | not understood | acted on wrongly (all) | "
             "other talk not acted on |", "|---|---|---|---|---|---|"]
    for name, s in report.get("free", {}).items():
        def c(key: str) -> str:
            v = s[key]
            return f"{v['value']:.3f} [{v['low']:.3f}, {v['high']:.3f}]"
        lines.append(f"| {name} | {s['n']} | {c('in_scope_right')} | {c('in_scope_not_understood')} | "
                     f"{c('acted_wrongly')} | {c('out_of_scope_not_acted')} |")
    lines += ["", "## Grounding: corpus splits", "", "| split | examples | root accuracy (95% CI) | complete-tree accuracy (95% CI) | latency p50 / p95 ms |",
             "|---|---|---|---|---|"]
    for name, s in report["evaluation"].items():
        ra, ta, lat = s["root_accuracy"], s["tree_accuracy"], s["latency"]
        lines.append(f"| {name} | {s['n']} | {ra['value']:.3f} [{ra['low']:.3f}, {ra['high']:.3f}] | "
                     f"{ta['value']:.3f} [{ta['low']:.3f}, {ta['high']:.3f}] | "
                     f"{lat['p50_ms']['value']:.3f} / {lat['p95_ms']['value']:.3f} |")
    t = report["train"]
    lines += ["", f"Trained on {t['examples']} examples ({t['phrases']} phrases, {t['features']} features) "
                  f"in {t['train_time_s']:.2f} s; training root accuracy {t['train_root_accuracy']:.3f}.",
              "", "## The paper's scenarios", "", report["scenario_table"], ""]
    for s in report["scenarios"]:
        lines.append(f"- {s['name']}: " + " / ".join(f"\"{t['utterance']}\" -> {t['reply']}" for t in s["turns"]))
    lines += ["", f"Model: {report['model_dir']}; results: {report['output_dir']}; "
                  f"mlflow run {report['mlflow_run_id']} "
                  f"(open with: mlflow ui --backend-store-uri sqlite:///mlruns/mlflow.db)"]
    return "\n".join(lines)
