"""An evaluate run logs what kind the robot took each utterance for, and the latency, as figures."""

from __future__ import annotations

import json

import pytest

from pipeline.cli import main
from pipeline.harness.tracking import repo_root

ROOT = repo_root()


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    root = tmp_path_factory.mktemp("evalfig")
    rc = main(["train", "configs/default.yaml", "--set", "corpus.tags=[paper]", "--no-mlflow",
               "--set", "corpus.path=data/corpus/train.jsonl", "--set", f"output_dir={root / 'model'}"])
    assert rc == 0
    return root


def _artifacts(uri: str, experiment: str) -> list[str]:
    import mlflow

    mlflow.set_tracking_uri(uri)
    client = mlflow.tracking.MlflowClient()
    exp = client.get_experiment_by_name(experiment)
    (run,) = client.search_runs([exp.experiment_id])
    return sorted(a.path for a in client.list_artifacts(run.info.run_id, "figures"))


def test_evaluate_on_a_meaning_set_logs_kind_confusion_and_latency(model, tmp_path, monkeypatch):
    world = "iss"
    lines = [{"id": "a", "utterance": "go to the columbus capsule", "world": world, "meaning": "navigate columbus"},
             {"id": "b", "utterance": "where is the drill?", "world": world, "meaning": "ask_where drill"},
             {"id": "c", "utterance": "xyzzy", "world": world, "meaning": "unclear"}]
    corpus = tmp_path / "corpus"
    (corpus / "free").mkdir(parents=True)
    (corpus / "free" / "mini.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    paper = (ROOT / "data" / "corpus" / "train.jsonl").read_text().splitlines()[:14]   # the paper's 14
    (corpus / "train.jsonl").write_text("\n".join(paper) + "\n")
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    rc = main(["evaluate", "--model", str(model / "model"), "--split", "mini", "--json",
               "--set", f"corpus.path={corpus}", "--set", "mlflow.experiment=evalfig"])
    assert rc == 0
    assert _artifacts(uri, "evalfig") == ["figures/kinds_confusion.png", "figures/latency.png"]


def test_evaluate_on_a_corpus_split_logs_the_figures_too(model, tmp_path, monkeypatch):
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    rc = main(["evaluate", "--model", str(model / "model"), "--split", "train", "--json",
               "--set", "corpus.path=data/corpus/train.jsonl", "--set", "corpus.tags=[paper]",
               "--set", "mlflow.experiment=evalfig2"])
    assert rc == 0
    assert _artifacts(uri, "evalfig2") == ["figures/kinds_confusion.png", "figures/latency.png"]
