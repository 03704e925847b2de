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
its run and the parent FAILED. Every run carries the standard tags and a
description (:func:`pipeline.harness.tracking.run_tags`); the train run logs the grounder
as an mlflow pyfunc model (:mod:`pipeline.harness.mlflow_model`); the parent run keeps the
summary tables that ``dcg run`` prints as ``summary.md`` and ``tables/*.csv``
(:func:`write_tables`) beside ``report.json``.
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from dcg.config import NonEmpty, load_config
from dcg.world import atomic_write_text, repo_root

PIPELINE_SCHEMA: dict[str, Any] = {
    "description": "",
    "train_config": "configs/default.yaml",
    "train_overrides": [],
    "model_dir": "runs/models/default",
    "evaluate": {"meaning_sets": ["free"], "splits": ["test", "novel"], "parsed": True},
    "scenarios": "configs/scenarios/paper.yaml",
    "output_dir": NonEmpty("runs/pipeline"),
    "mlflow": {"experiment": NonEmpty("dcg-pipeline"), "tracking_uri": None},
}


def load_pipeline_config(path: str | Path | None, overrides=()) -> dict[str, Any]:
    return load_config(path, PIPELINE_SCHEMA, overrides)


def _in_repo(path: str) -> Path:
    p = Path(path)
    return p if p.is_absolute() else repo_root() / p


def run_pipeline(cfg: Mapping[str, Any], log: Callable[[str], None] = print, *,
                 source: str | Path | None = None, overrides: Sequence[str] = ()) -> dict[str, Any]:
    """Run the main job; ``source`` and ``overrides``: the pipeline config's file and ``--set``s (run tags)."""
    import mlflow

    from dcg.corpus import load_corpus
    from eval.metrics import flat_metrics, summarize
    from pipeline.harness.evaluation import evaluate_examples, evaluate_meanings, overlap_report
    from train.config import load_train_config, resolve_path
    from train.fit import select_examples, train_grounder, training_accuracy

    from . import progress, tracking
    from .evaluation_figures import log_evaluation_figures
    from .scenario import format_table, load_scenario_config, logged_config, run_scenario_file

    tcfg = load_train_config(resolve_path(cfg["train_config"]), cfg["train_overrides"])
    model_dir = _in_repo(cfg["model_dir"])
    out = _in_repo(cfg["output_dir"]) / time.strftime("%Y%m%d-%H%M%S")
    from dcg.readers import check_output_dir

    check_output_dir(model_dir, "model_dir")           # both before the first stage starts
    check_output_dir(out, "output_dir")
    report: dict[str, Any] = {"model_dir": str(model_dir), "output_dir": str(out)}
    uri = cfg["mlflow"]["tracking_uri"]
    corpus_path = resolve_path(tcfg["corpus"]["path"])
    train_source = resolve_path(cfg["train_config"])
    stage = {"config": train_source, "overrides": cfg["train_overrides"], "corpus": corpus_path}
    with tracking.run(cfg["mlflow"]["experiment"], run_name="pipeline", tracking_uri=uri,
                      tags={"command": "run"}, kind="pipeline", config=source, overrides=overrides,
                      corpus=corpus_path,
                      description=f"dcg run: {cfg['description'] or 'the main job'} (train the grounder, "
                                  f"evaluate it on the blind sets and the corpus splits, fly the paper's "
                                  f"scenarios); the summary tables are this run's summary.md and "
                                  f"tables/*.csv.") as parent:
        tracking.log_config(cfg, "pipeline.yaml")
        with progress.stage(f"reading the corpus {tcfg['corpus']['path']}"):
            corpus = load_corpus(corpus_path)
        # 1. train
        with tracking.run(cfg["mlflow"]["experiment"], run_name="train", tracking_uri=uri, nested=True,
                          kind="train", **stage,
                          description=f"Train the grounder; model {model_dir}, logged as the pyfunc "
                                      f"model 'grounder'."):
            tracking.log_config(tcfg)
            examples = select_examples(corpus, tcfg["corpus"]["train_splits"], tcfg["corpus"], tcfg["seed"],
                                       tcfg["corpus"]["train_fraction"])
            with progress.stage(f"training on {len(examples)} examples: featurising, then fitting"):
                grounder, tr = train_grounder(tcfg, corpus, examples, log=log)
            limit = tcfg["evaluation"]["train_accuracy_limit"]
            with progress.stage(f"scoring the training accuracy on {min(limit, len(examples))} examples"):
                acc, _ = training_accuracy(grounder, examples, limit, tcfg["seed"])
            grounder.metadata["train_root_accuracy"] = acc
            with progress.stage(f"writing the model to {model_dir}"):
                grounder.save(model_dir)
            mlflow.log_metrics({"train_time_s": tr.train_s, "n_examples": tr.n_examples,
                                "n_features": tr.n_features, "train_root_accuracy": acc})
            mlflow.set_tags({"dcg.corpus.hash": tr.corpus_hash, "corpus_hash": tr.corpus_hash,
                             "dcg.model_dir": str(model_dir)})
            from .mlflow_model import log_grounder

            log_grounder(model_dir, metadata={"dcg.corpus.hash": tr.corpus_hash,
                                              "dcg.config": tracking.display_path(train_source),
                                              "dcg.git.commit": (tracking.git_commit() or ("",))[0]})
        report["train"] = {"examples": tr.n_examples, "phrases": tr.n_phrases, "features": tr.n_features,
                           "train_time_s": round(tr.train_s, 3), "train_root_accuracy": round(acc, 4)}
        log(f"trained on {tr.n_examples} examples in {tr.train_s:.2f} s -> {model_dir}")
        # 2. evaluate: the blind sets first, then the corpus splits
        from dcg.meanings import load_meaning_set, meaning_set_path
        from eval.outcomes import rates

        report["free"] = {}
        for name in cfg["evaluate"]["meaning_sets"]:
            path = meaning_set_path(resolve_path(tcfg["corpus"]["path"]), name)
            with tracking.run(cfg["mlflow"]["experiment"], run_name=f"evaluate:{name}", tracking_uri=uri,
                              nested=True, kind="evaluate", **stage,
                              tags={"dcg.split": name, "dcg.parsed": "true"},
                              description=f"Evaluate the grounder on the blind meaning set {name} "
                                          f"(raw text): right / not understood / acted on wrongly."):
                mexs = load_meaning_set(path)
                recs = evaluate_meanings(grounder, progress.each(f"evaluating on the blind set {name}", mexs,
                                                        unit="utterances"))
                summary = rates(recs)
                summary["overlap"] = overlap_report(mexs, recs, examples)
                mlflow.log_params({"split": name, "parsed": True})
                mlflow.log_metrics({k: v["value"] for k, v in summary.items()
                                    if isinstance(v, dict) and "value" in v})
                tracking.log_json(summary, "evaluation.json")
                from eval.outcomes import intended_kind

                log_evaluation_figures(name, [intended_kind(r.meaning).value for r in recs],
                                       [r.kind.value for r in recs], [r.latency_ms for r in recs], 2.0)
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
                                  nested=True, kind="evaluate", **stage,
                                  tags={"dcg.split": split, "dcg.parsed": str(parsed).lower()},
                                  description=f"Evaluate the grounder on the {split} split "
                                              f"({'parsed from raw text' if parsed else 'annotated trees'}): "
                                              f"root and complete-tree accuracy, latency."):
                    records, groundings = evaluate_examples(
                        grounder, progress.each(f"evaluating on {name}", exs, unit="examples"), parse=parsed)
                    summary = summarize(records, seed=tcfg["seed"])
                    mlflow.log_params({"split": split, "parsed": parsed})
                    mlflow.log_metrics(flat_metrics(summary))
                    tracking.log_json(summary, "evaluation.json")
                    from dcg.kinds import classify_root

                    log_evaluation_figures(name, [classify_root(r.gold.groundings or ())[0].value for r in records],
                                           [g.kind.value for g in groundings], [r.latency_ms for r in records],
                                           2.0)
                report["evaluation"][name] = summary
                ra, ta = summary["root_accuracy"], summary["tree_accuracy"]
                log(f"{name}: root {ra['value']:.3f} [{ra['low']:.3f}, {ra['high']:.3f}], "
                    f"tree {ta['value']:.3f}, p50 {summary['latency']['p50_ms']['value']:.3f} ms")
        # 3. scenarios
        scfg = load_scenario_config(resolve_path(cfg["scenarios"]),
                                    [f"model.dir={model_dir}", f"output_dir={out / 'scenarios'}",
                                     f"mlflow.experiment={cfg['mlflow']['experiment']}"])
        with tracking.run(cfg["mlflow"]["experiment"], run_name="scenarios", tracking_uri=uri, nested=True,
                          kind="scenarios", config=resolve_path(cfg["scenarios"]),
                          description="The paper's three demonstrations flown with the trained model."):
            tracking.log_config(logged_config(scfg), "scenario.yaml")
            with progress.stage("flying the paper's scenarios"):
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
        report["mlflow_ui"] = {"command": tracking.ui_command(uri),
                               "url": tracking.ui_url(parent.info.run_id)}
        atomic_write_text(out / "report.json", json.dumps(report, indent=2, default=str))
        tracking.log_json(report, "report.json")
        for name in write_tables(report, out):
            mlflow.log_artifact(str(out / name), artifact_path=str(Path(name).parent) if "/" in name else None)
    return report


def report_tables(report: Mapping[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """The summary tables of :func:`format_report` as rows (one dict per row), by CSV file name."""
    def interval(prefix: str, v: Mapping[str, Any]) -> dict[str, Any]:
        return {prefix: v["value"], f"{prefix}_low": v["low"], f"{prefix}_high": v["high"],
                **({f"{prefix}_k": v["k"], f"{prefix}_n": v["n"]} if "k" in v else {})}

    blind = []
    for name, s in report.get("free", {}).items():
        row: dict[str, Any] = {"set": name, "utterances": s["n"]}
        for key in ("in_scope_right", "in_scope_not_understood", "in_scope_acted_wrongly",
                    "acted_wrongly", "out_of_scope_not_acted"):
            if key in s:
                row.update(interval(key, s[key]))
        blind.append(row)
    splits = []
    for name, s in report.get("evaluation", {}).items():
        lat = s["latency"]
        splits.append({"split": name, "examples": s["n"], **interval("root_accuracy", s["root_accuracy"]),
                       **interval("tree_accuracy", s["tree_accuracy"]),
                       "latency_p50_ms": lat["p50_ms"]["value"], "latency_p95_ms": lat["p95_ms"]["value"]})
    scenarios = []
    for sc in report.get("scenarios", []):
        scenarios.append({"scenario": sc["name"], "world": sc.get("world", ""), "realizable": sc["realizable"],
                          "success": sc["success"], "path": " > ".join(sc.get("path") or []),
                          **{k: v for k, v in (sc.get("timings") or {}).items()},
                          "as_expected": sc.get("as_expected")})
    return {"tables/blind_sets.csv": blind, "tables/corpus_splits.csv": splits, "tables/scenarios.csv": scenarios}


def _csv(rows: Sequence[Mapping[str, Any]]) -> str:
    columns: list[str] = []
    for r in rows:
        columns += [k for k in r if k not in columns]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def write_tables(report: Mapping[str, Any], out: Path) -> list[str]:
    """Write ``summary.md`` (what ``dcg run`` prints) and ``tables/*.csv`` under ``out``;
    returns their paths relative to ``out``."""
    written = ["summary.md"]
    atomic_write_text(out / "summary.md", format_report(report) + "\n")
    for name, rows in report_tables(report).items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / name, _csv(rows))
        written.append(name)
    return written


def format_report(report: Mapping[str, Any]) -> str:
    lines = ["## Grounding: blind sets (raw text)", "",
             "| set | utterances | commands/facts right | not understood | acted on wrongly (all) | "
             "other talk not acted on |", "|---|---|---|---|---|---|"]
    def c(s: Mapping[str, Any], key: str) -> str:
        v = s[key]
        return f"{v['value']:.3f} [{v['low']:.3f}, {v['high']:.3f}]"

    for name, s in report.get("free", {}).items():
        lines.append(f"| {name} | {s['n']} | {c(s, 'in_scope_right')} | {c(s, 'in_scope_not_understood')} | "
                     f"{c(s, 'acted_wrongly')} | {c(s, 'out_of_scope_not_acted')} |")
    lines += ["", "## Grounding: corpus splits", "",
              "| split | examples | root accuracy (95% CI) | complete-tree accuracy (95% CI) | latency p50 / p95 ms |",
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
    ui = report.get("mlflow_ui") or {"command": "dcg ui"}
    lines += ["", f"Model: {report['model_dir']}; results: {report['output_dir']}; "
                  f"mlflow run {report['mlflow_run_id']} (open with: {ui['command']}"
                  + (f", then {ui['url']}" if ui.get("url") else "") + ")"]
    return "\n".join(lines)
