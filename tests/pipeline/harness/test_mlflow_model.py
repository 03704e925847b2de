"""The trained grounder as an mlflow model: `dcg train` logs it with a pyfunc flavour,
`--register NAME` puts it in the model registry, and mlflow.pyfunc.load_model grounds with it."""

from __future__ import annotations

import json
import re

import pytest

from pipeline.cli import main
from pipeline.harness.tracking import repo_root

ROOT = repo_root()
NAME = "dcg-grounder-test"


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """`dcg train` on the paper's 14 examples, registered; (store uri, model dir, stdout)."""
    import io
    from contextlib import redirect_stdout

    root = tmp_path_factory.mktemp("pyfunc")
    uri = f"sqlite:///{root / 'mlflow.db'}"
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, redirect_stdout(out):
        mp.setenv("MLFLOW_TRACKING_URI", uri)
        rc = main(["train", "configs/default.yaml", "--set", "corpus.tags=[paper]",
                   "--set", "corpus.path=data/corpus/train.jsonl", "--set", f"output_dir={root / 'model'}",
                   "--register", NAME])
    assert rc == 0, out.getvalue()
    return uri, root / "model", out.getvalue()


@pytest.fixture
def store(trained, monkeypatch):
    import mlflow

    monkeypatch.setenv("MLFLOW_TRACKING_URI", trained[0])
    mlflow.set_tracking_uri(trained[0])
    return trained


def _run_id(stdout: str) -> str:
    m = re.search(r"^mlflow run ([0-9a-f]{32})\b", stdout, re.MULTILINE)
    assert m, f"dcg train did not print its run id:\n{stdout}"
    return m.group(1)


def test_train_prints_its_run_id_and_tags_and_describes_the_run(store):
    import mlflow

    _, model_dir, stdout = store
    run = mlflow.get_run(_run_id(stdout))
    tags = run.data.tags
    doc = json.loads((model_dir / "model.json").read_text())
    assert tags["dcg.kind"] == "train" and tags["dcg.config"] == "configs/default.yaml"
    assert "corpus.tags=[paper]" in tags["dcg.config.overrides"]
    assert tags["dcg.corpus"] == "data/corpus/train.jsonl" and len(tags["dcg.corpus.version"]) == 12
    assert tags["dcg.corpus.hash"] == doc["metadata"]["corpus_hash"]
    assert "14 examples" in tags["mlflow.note.content"] and NAME in tags["mlflow.note.content"]
    exp = mlflow.get_experiment(run.info.experiment_id)
    assert exp.name == "dcg-train" and exp.tags["mlflow.experimentKind"] == "custom_model_development"
    assert f"models:/{NAME}/1" in stdout


def test_the_model_is_an_mlflow_model_with_a_pyfunc_flavour(store):
    import mlflow

    _, model_dir, stdout = store
    info = mlflow.models.get_model_info(f"runs:/{_run_id(stdout)}/grounder")
    assert "python_function" in info.flavors
    assert [c["name"] for c in json.loads(info.signature.to_dict()["inputs"])] == ["utterance", "world"]
    version = mlflow.MlflowClient().get_model_version(NAME, "1")
    assert version.run_id == _run_id(stdout)
    # the model directory is the model's artifact, byte for byte
    local = mlflow.artifacts.download_artifacts(f"models:/{NAME}/1")
    from pathlib import Path

    copied = Path(local) / "artifacts" / model_dir.name
    assert (copied / "model.json").read_bytes() == (model_dir / "model.json").read_bytes()


def test_the_registered_model_loads_back_and_grounds(store):
    import mlflow
    import pandas as pd

    model = mlflow.pyfunc.load_model(f"models:/{NAME}/1")
    world_file = str(ROOT / "configs" / "worlds" / "paper_full.yaml")
    out = model.predict(pd.DataFrame({"utterance": ["go to the columbus capsule", "go to the columbus capsule"],
                                      "world": ["paper_full", world_file]}))
    assert list(out.columns) == ["kind", "symbols", "confidence"] and len(out) == 2
    for _, row in out.iterrows():
        assert row["kind"] == "action" and list(row["symbols"]) == ["action(navigate,columbus)"]
        assert 0.5 < row["confidence"] <= 1.0


def test_the_model_by_run_uri_refuses_input_without_the_columns(store):
    import mlflow
    import pandas as pd

    model = mlflow.pyfunc.load_model(f"runs:/{_run_id(store[2])}/grounder")
    with pytest.raises(Exception, match="world"):
        model.predict(pd.DataFrame({"utterance": ["go to the columbus capsule"]}))


def test_register_needs_mlflow(tmp_path, capsys):
    assert main(["train", "--set", "corpus.tags=[paper]", "--set", f"output_dir={tmp_path / 'x'}",
                 "--no-mlflow", "--register", NAME]) == 2
    assert "--register" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
