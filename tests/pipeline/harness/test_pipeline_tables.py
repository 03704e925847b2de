"""`dcg run` keeps its summary tables as Markdown and CSV artifacts of the parent run, and
every run of the job has the standard tags and a description."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from pipeline.cli import main
from pipeline.harness.runner import report_tables


def _ci(value, k, n):
    return {"value": value, "low": value - 0.1, "high": min(1.0, value + 0.1), "k": k, "n": n}


def test_report_tables_rows():
    report = {
        "free": {"free": {"n": 10, "in_scope_right": _ci(0.8, 4, 5), "in_scope_not_understood": _ci(0.2, 1, 5),
                          "acted_wrongly": _ci(0.0, 0, 10), "out_of_scope_not_acted": _ci(1.0, 5, 5)}},
        "evaluation": {"test": {"n": 3, "root_accuracy": _ci(1.0, 3, 3), "tree_accuracy": _ci(0.5, 1, 2),
                                "latency": {"p50_ms": {"value": 1.5}, "p95_ms": {"value": 2.5}}}},
        "scenarios": [{"name": "s", "world": "w", "realizable": True, "success": True, "path": ["a", "b"],
                       "timings": {"grounding_ms": 1.0}, "as_expected": True}],
    }
    tables = report_tables(report)
    assert tables["tables/blind_sets.csv"][0]["in_scope_right"] == 0.8
    assert tables["tables/blind_sets.csv"][0]["out_of_scope_not_acted_n"] == 5
    assert tables["tables/corpus_splits.csv"][0] == {
        "split": "test", "examples": 3, "root_accuracy": 1.0, "root_accuracy_low": 0.9, "root_accuracy_high": 1.0,
        "root_accuracy_k": 3, "root_accuracy_n": 3, "tree_accuracy": 0.5, "tree_accuracy_low": 0.4,
        "tree_accuracy_high": 0.6, "tree_accuracy_k": 1, "tree_accuracy_n": 2,
        "latency_p50_ms": 1.5, "latency_p95_ms": 2.5}
    assert tables["tables/scenarios.csv"][0]["path"] == "a > b"


def test_dcg_run_logs_the_summary_tables_and_tags_every_run(tmp_path, capsys):
    import mlflow

    rc = main(["run", "configs/pipeline.yaml",
               "--set", 'train_overrides=["corpus.tags=[paper]", "corpus.path=data/corpus/train.jsonl"]',
               "--set", f"model_dir={tmp_path / 'model'}", "--set", f"output_dir={tmp_path / 'out'}",
               "--set", "evaluate.meaning_sets=[]", "--set", "evaluate.splits=[train]",
               "--set", "evaluate.parsed=false"])
    printed = capsys.readouterr().out
    assert rc == 0, printed
    exp = mlflow.get_experiment_by_name("dcg-pipeline")
    assert exp.tags["mlflow.experimentKind"] == "custom_model_development"
    runs = {r.data.tags["mlflow.runName"]: r for r in mlflow.search_runs([exp.experiment_id], output_format="list")}
    assert set(runs) == {"pipeline", "train", "evaluate:train", "scenarios"}
    for name, r in runs.items():
        tags = r.data.tags
        assert tags["dcg.kind"] and tags["mlflow.note.content"] and tags["dcg.config"], name
    assert runs["pipeline"].data.tags["dcg.config"] == "configs/pipeline.yaml"
    assert runs["train"].data.tags["dcg.config"] == "configs/default.yaml"
    assert runs["scenarios"].data.tags["dcg.config"] == "configs/scenarios/paper.yaml"
    assert runs["train"].data.tags["dcg.corpus"] == "data/corpus/train.jsonl"

    parent = runs["pipeline"].info.run_id
    client = mlflow.MlflowClient()
    assert {"summary.md", "report.json", "tables"} <= {a.path for a in client.list_artifacts(parent)}
    text = Path(client.download_artifacts(parent, "summary.md")).read_text(encoding="utf-8")
    assert text.strip() in printed and "## The paper's scenarios" in text and parent in text
    report = json.loads(Path(client.download_artifacts(parent, "report.json")).read_text(encoding="utf-8"))

    def rows(name):
        body = Path(client.download_artifacts(parent, f"tables/{name}")).read_text(encoding="utf-8")
        return list(csv.DictReader(io.StringIO(body)))

    splits = rows("corpus_splits.csv")
    assert [r["split"] for r in splits] == ["train"] and splits[0]["examples"] == "14"
    assert float(splits[0]["root_accuracy"]) == report["evaluation"]["train"]["root_accuracy"]["value"]
    scenarios = rows("scenarios.csv")
    assert [r["scenario"] for r in scenarios] == ["full_knowledge", "partial_knowledge", "partial_plus_declaration"]
    assert scenarios[0]["path"] == "jem > harmony > columbus" and scenarios[1]["realizable"] == "False"
    assert rows("blind_sets.csv") == []
    # the job's train run logged the grounder as a pyfunc model
    models = mlflow.search_logged_models(experiment_ids=[exp.experiment_id], output_format="list")
    assert [m.source_run_id for m in models] == [runs["train"].info.run_id]
    # and the same files are in the job's output directory
    out = tmp_path / "out"
    (stamp,) = out.iterdir()
    assert (stamp / "summary.md").read_text(encoding="utf-8") == text
    assert (stamp / "tables" / "scenarios.csv").is_file()
