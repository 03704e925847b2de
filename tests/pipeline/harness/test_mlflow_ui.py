"""What the installed mlflow UI reads to open our experiments as model training, checked without a
browser: the experiment's kind tag, and the ``workflowType`` of every address ``dcg`` prints (the
one mlflow 3.18's UI goes by; see :mod:`pipeline.harness.tracking`). The screenshots that showed
it are described in the README's "Looking at runs in the mlflow UI"."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.harness import tracking


def _ui_code() -> str:
    """The installed mlflow UI's main bundle (the code that picks the view), or a skip."""
    import mlflow

    found = sorted((Path(mlflow.__file__).parent / "server" / "js" / "build" / "static" / "js").glob("main.*.js"))
    if not found:
        pytest.skip("this mlflow has no UI build")
    return found[0].read_text(encoding="utf-8", errors="replace")


def test_the_experiment_kind_and_the_view_are_the_installed_uis_own_model_training_values():
    import mlflow

    tracking.setup("dcg-pipeline")
    kind = mlflow.MlflowClient().get_experiment_by_name("dcg-pipeline").tags[tracking.EXPERIMENT_KIND_TAG]
    code = _ui_code()
    # the UI's name for the "Machine learning" experiment type, and its model-training view
    assert f'CUSTOM_MODEL_DEVELOPMENT="{kind}"' in code
    view = tracking.UI_VIEW.split("=")
    assert view[0] == "workflowType" and f'MACHINE_LEARNING="{view[1]}"' in code
    assert f'get("{view[0]}")' in code           # read from the page address


def test_the_addresses_dcg_prints_open_the_model_training_view(tmp_path, capsys):
    import mlflow

    assert main(["train", "--set", "corpus.tags=[paper]", "--set", "corpus.path=data/corpus/train.jsonl",
                 "--set", f"output_dir={tmp_path / 'model'}"]) == 0
    printed = capsys.readouterr().out
    exp = mlflow.get_experiment_by_name("dcg-train")
    assert exp.tags[tracking.EXPERIMENT_KIND_TAG] == tracking.EXPERIMENT_KIND
    url = re.search(r"then (\S+)", printed).group(1)
    run_id = re.search(r"mlflow run ([0-9a-f]{32})", printed).group(1)
    assert url == f"http://127.0.0.1:5000/#/experiments/{exp.experiment_id}/runs/{run_id}?workflowType=machine_learning"
    assert tracking.ui_url(experiment="dcg-train").endswith(
        f"/#/experiments/{exp.experiment_id}?workflowType=machine_learning")


def test_dcg_runs_evaluate_stages_log_their_figures(tmp_path, capsys):
    import mlflow

    assert main(["run", "configs/pipeline.yaml",
                 "--set", 'train_overrides=["corpus.tags=[paper]", "corpus.path=data/corpus/train.jsonl"]',
                 "--set", f"model_dir={tmp_path / 'model'}", "--set", f"output_dir={tmp_path / 'out'}",
                 "--set", "evaluate.meaning_sets=[]", "--set", "evaluate.splits=[train]",
                 "--set", "evaluate.parsed=false"]) == 0
    assert "?workflowType=machine_learning" in capsys.readouterr().out
    exp = mlflow.get_experiment_by_name("dcg-pipeline")
    (run,) = mlflow.search_runs([exp.experiment_id], filter_string="tags.`mlflow.runName` = 'evaluate:train'",
                                output_format="list")
    figures = {a.path for a in mlflow.MlflowClient().list_artifacts(run.info.run_id, "figures")}
    assert figures == {"figures/kinds_confusion.png", "figures/latency.png"}
