"""mlflow as its users expect: model-training experiments, standard run tags, lazy imports."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from pipeline.harness import tracking

ROOT = tracking.repo_root()


def _experiment(name):
    import mlflow

    return mlflow.MlflowClient().get_experiment_by_name(name)


@pytest.mark.parametrize("name", ["dcg-pipeline", "dcg-train"])
def test_experiments_the_framework_creates_are_marked_as_model_training(name):
    tracking.setup(name)
    exp = _experiment(name)
    # the tag mlflow 3's UI reads for an experiment's type: "Machine learning", not the GenAI view
    assert exp.tags["mlflow.experimentKind"] == "custom_model_development"
    assert exp.tags[tracking.NOTE_TAG]          # and the experiment says what its runs are


def test_an_existing_experiment_gets_the_kind_when_first_used_and_a_chosen_kind_is_kept():
    import mlflow

    mlflow.set_tracking_uri(os.environ["MLFLOW_TRACKING_URI"])
    mlflow.create_experiment("made-elsewhere")
    mlflow.create_experiment("chosen-in-the-ui", tags={"mlflow.experimentKind": "finetuning"})
    with tracking.run("made-elsewhere", run_name="r"):
        pass
    tracking.setup("chosen-in-the-ui")
    assert _experiment("made-elsewhere").tags["mlflow.experimentKind"] == "custom_model_development"
    assert _experiment("chosen-in-the-ui").tags["mlflow.experimentKind"] == "finetuning"


def test_a_run_has_the_standard_tags_and_a_description():
    import mlflow

    with tracking.run("dcg-train", run_name="tagged", tags={"command": "train"},
                      config=ROOT / "configs" / "default.yaml", overrides=["model.C=1.0"],
                      corpus=ROOT / "data" / "corpus", description="Fit a model.") as active:
        pass
    run = mlflow.get_run(active.info.run_id)
    tags = run.data.tags
    assert tags["dcg.kind"] == "train" and tags["command"] == "train"
    assert tags["dcg.config"] == "configs/default.yaml" and tags["dcg.config.overrides"] == "model.C=1.0"
    assert tags["dcg.corpus"] == "data/corpus" and re.fullmatch(r"[0-9a-f]{12}", tags["dcg.corpus.version"])
    assert tags["dcg.corpus.version"] == tracking.corpus_version(ROOT / "data" / "corpus")
    note = tags["mlflow.note.content"]          # the run page's description
    assert note.startswith("Fit a model.") and "configs/default.yaml" in note and tags["dcg.corpus.version"] in note
    if tracking.git_commit() is not None:
        assert re.fullmatch(r"[0-9a-f]{40}", tags["mlflow.source.git.commit"])
        assert tags["dcg.git.commit"] == tags["mlflow.source.git.commit"]
        assert tags["dcg.git.dirty"] in ("true", "false") and tags["mlflow.source.git.commit"][:10] in note


def test_defaults_tag_runs_started_by_code_that_does_not_know_the_config():
    import mlflow

    with tracking.defaults(config="configs/scenarios/paper.yaml", overrides=["simulation.seed=1"]), \
            tracking.run("dcg-scenarios", run_name="scenario:paper", tags={"command": "scenario"}) as active:
        pass
    with tracking.run("dcg-scenarios", run_name="plain") as plain:
        pass
    tags = mlflow.get_run(active.info.run_id).data.tags
    assert tags["dcg.kind"] == "scenario" and tags["dcg.config"] == "configs/scenarios/paper.yaml"
    assert tags["dcg.config.overrides"] == "simulation.seed=1"
    assert "scenario:paper" in tags["mlflow.note.content"]
    assert "dcg.config" not in mlflow.get_run(plain.info.run_id).data.tags


def test_the_corpus_version_follows_the_content(tmp_path):
    (tmp_path / "train.jsonl").write_text("{}\n")
    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds" / "w.yaml").write_text("a: 1\n")
    v1 = tracking.corpus_version(tmp_path)
    (tmp_path / "worlds" / "w.yaml").write_text("a: 2\n")
    v2 = tracking.corpus_version(tmp_path)
    assert v1 != v2 and tracking.corpus_version(tmp_path) == v2
    assert tracking.corpus_version(tmp_path / "nope") is None


def test_artifacts_of_a_sqlite_store_stay_beside_it(tmp_path, monkeypatch):
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'mlflow.db'}")
    tracking.setup("beside")
    assert _experiment("beside").artifact_location == (tmp_path / "artifacts" / "beside").as_uri()


def test_commands_that_log_nothing_do_not_import_mlflow(tmp_path):
    code = f"""
import sys
from pipeline.cli import main
assert main(["train", "--set", "corpus.tags=[paper]", "--set", "corpus.path=data/corpus/train.jsonl",
             "--set", "output_dir={tmp_path / 'm'}", "--no-mlflow", "--quiet"]) == 0
assert main(["ground", "--model", "{tmp_path / 'm'}", "--world", "paper_full", "go to the columbus capsule"]) == 0
assert "mlflow" not in sys.modules, "a command that logs nothing imported mlflow"
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "action(navigate,columbus)" in done.stdout
