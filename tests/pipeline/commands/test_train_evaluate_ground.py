"""`dcg train`, `dcg evaluate` and `dcg ground` in-process, bad input included."""

from __future__ import annotations

import json

import pytest

from pipeline.cli import main

TREE = "(VP (VB go) (PP (TO to) (NP (DT the) (NN columbus) (NN capsule))))"


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{root / 'mlflow.db'}")
        rc = main(["train", "configs/default.yaml", "--set", "corpus.tags=[paper]",
                   "--set", "corpus.path=data/corpus/train.jsonl",
                   "--set", f"output_dir={root / 'model'}", "--set", "mlflow.experiment=test-train"])
    assert rc == 0
    return root / "model"


def run_json(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr().out
    return rc, [json.loads(line) for line in out.splitlines() if line.strip()]


def test_train_writes_a_model_and_logs_to_mlflow(model_dir, tmp_path):
    assert (model_dir / "model.json").is_file() and (model_dir / "weights.npz").is_file()
    import mlflow

    mlflow.set_tracking_uri(f"sqlite:///{model_dir.parent / 'mlflow.db'}")
    runs = mlflow.search_runs(experiment_names=["test-train"])
    assert len(runs) == 1
    row = runs.iloc[0]
    assert row["status"] == "FINISHED"
    assert row["metrics.train_root_accuracy"] == 1.0 and row["metrics.n_examples"] == 14
    assert row["params.model.kind"] == "loglinear"


def test_ground_a_tree_as_json(model_dir, capsys):
    rc, out = run_json(capsys, ["ground", "--model", str(model_dir), "--world", "paper_full", "--json",
                                "--tree", TREE])
    assert rc == 0 and len(out) == 1
    assert out[0]["kind"] == "action" and out[0]["symbols"] == ["action(navigate,columbus)"]
    assert out[0]["latency_ms"] > 0 and out[0]["utterance"] == "go to the columbus capsule"


def test_ground_text_output(model_dir, capsys):
    assert main(["ground", "--model", str(model_dir), "--world", "paper_full", "--tree", TREE]) == 0
    out = capsys.readouterr().out
    assert "action(navigate,columbus)" in out and "ms" in out and "(NP the columbus capsule)" in out


def test_empty_and_unknown_utterances_get_unknown(model_dir, capsys, tmp_path):
    f = tmp_path / "in.txt"
    f.write_text("florp blarg\n\n")
    rc, out = run_json(capsys, ["ground", "--model", str(model_dir), "--world", "paper_full", "--json", ""])
    assert rc == 0 and out[0]["kind"] == "unknown" and out[0]["reason"] == "empty utterance"
    rc, out = run_json(capsys, ["ground", "--model", str(model_dir), "--world", "paper_full", "--json",
                                "--input", str(f)])
    assert rc == 0 and len(out) == 1 and out[0]["kind"] == "unknown" and "seen in training" in out[0]["reason"]


def test_unknown_world_objects_and_unknown_worlds(model_dir, capsys):
    # an object the world does not have: grounded against what the world has, no traceback
    rc, out = run_json(capsys, ["ground", "--model", str(model_dir), "--world", "paper_full", "--json", "--tree",
                                "(VP (VB go) (PP (TO to) (NP (DT the) (NN zvezda) (NN module))))"])
    assert rc == 0 and out[0]["kind"] in ("action", "concept", "declarative", "unknown")
    assert all("zvezda" not in s for s in out[0]["symbols"])
    rc = main(["ground", "--model", str(model_dir), "--world", "no_such_world", "--tree", TREE])
    err = capsys.readouterr().err
    assert rc == 2 and "no_such_world" in err and "Traceback" not in err


def test_bad_tree_and_missing_model_are_clear_errors(model_dir, capsys, tmp_path):
    assert main(["ground", "--model", str(model_dir), "--world", "paper_full", "--tree", "(VP (VB go"]) == 2
    assert "character" in capsys.readouterr().err
    assert main(["ground", "--model", str(tmp_path / "none"), "--world", "paper_full", "--tree", TREE]) == 2
    assert "no model here" in capsys.readouterr().err


def test_damaged_model_via_cli(model_dir, capsys, tmp_path):
    import shutil

    broken = tmp_path / "broken"
    shutil.copytree(model_dir, broken)
    (broken / "weights.npz").write_bytes(b"garbage")
    assert main(["ground", "--model", str(broken), "--world", "paper_full", "--tree", TREE]) == 2
    assert "damaged" in capsys.readouterr().err


def test_evaluate_reports_accuracy_with_intervals(model_dir, capsys):
    rc = main(["evaluate", "--model", str(model_dir), "--split", "train", "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n"] == 14 and summary["root_accuracy"]["value"] == 1.0
    assert summary["root_accuracy"]["low"] < 1.0
    assert summary["tree_accuracy"]["value"] == 1.0
    assert set(summary["per_class"]) >= {"action", "object", "connected"}
    assert summary["latency"]["p50_ms"]["value"] > 0


def test_evaluate_unknown_split_is_a_clear_error(model_dir, capsys):
    assert main(["evaluate", "--model", str(model_dir), "--split", "nope", "--no-mlflow"]) == 2
    assert "no split 'nope'" in capsys.readouterr().err


def test_train_config_errors(capsys, tmp_path):
    assert main(["train", "--set", "model.C=-1", "--set", f"output_dir={tmp_path / 'x'}", "--no-mlflow"]) == 2
    assert "model.C" in capsys.readouterr().err
    assert main(["train", "--set", "features.groups.colour=true", "--no-mlflow"]) == 2
    assert "colour" in capsys.readouterr().err
