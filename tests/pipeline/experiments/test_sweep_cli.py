"""``dcg sweep`` end to end with the real trainer, on the paper's 14 examples with 2 folds."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from dcg.model import model_kinds
from pipeline.cli import main

ROOT = Path(__file__).resolve().parents[3]
SHIPPED = sorted((ROOT / "configs" / "sweeps").glob("*.yaml"))
QUICK = ["--set", "trial.corpus.tags=[paper]", "--set", "evaluation.folds=2", "--set", "seeds=[0]",
         "--no-progress"]


# one mlflow store per module (tests/pipeline/experiments/conftest.py)
pytestmark = pytest.mark.usefixtures("module_mlflow_store")


def first_variants(path: Path, n: int = 2) -> list[str]:
    from pipeline.experiments.dcg_trial import load_dcg_sweep

    return [v.name for v in load_dcg_sweep(path).variants[:n]]


def test_sweeps_are_shipped():
    assert {p.stem for p in SHIPPED} >= {"ablation_features", "learning_curve", "regularisation",
                                         "beam_width", "model_kind"}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_sweep_validates_every_variant(path, capsys):
    assert main(["sweep", str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"sweep {path.stem}: ")
    assert "5-fold cross-validation on the training split" in out


def test_every_shipped_sweep_runs_from_the_cli(tmp_path, capsys):
    # one test for all five: they share one throwaway mlflow store (creating one takes seconds)
    for path in SHIPPED:
        out_dir = tmp_path / path.stem
        only = [a for name in first_variants(path) for a in ("--only", name)]
        strict = ["--strict"] if path.stem == "model_kind" else []
        code = main(["sweep", str(path), *QUICK, "--workers", "1", "--set", f"output_dir={out_dir}",
                     *only, *strict])
        if strict and "neural" not in model_kinds():
            assert code == 1, "--strict: a failed trial exits 1"
        else:
            assert code == 0, path.stem
        out = capsys.readouterr().out
        assert "| variant | trials ok | root_accuracy | tree_accuracy |" in out, path.stem
        rows = list(csv.DictReader((out_dir / "trials.csv").open()))
        assert len(rows) == 2, path.stem
        for r in rows:
            if r["variant"] == "neural" and r["status"] == "failed":
                assert "neural" in r["error"]   # the kind is not installed: recorded, not fatal
                continue
            assert r["status"] == "finished", (path.stem, r)
            assert 0.0 <= float(r["root_accuracy"]) <= 1.0
            assert float(r["test_examples"]) == 7.0
            if "train_fraction" not in r["variant"]:
                assert float(r["train_examples"]) == 7.0
        for name in ("summary.md", "summary.csv", f"{path.stem}.png", "latency.png", "sweep.yaml", "sweep.json"):
            assert (out_dir / name).is_file(), (path.stem, name)
        assert not (out_dir / "ablation.png").exists() or path.stem == "ablation", path.stem
    assert (tmp_path / "learning_curve" / "learning_curve.png").is_file()


def test_process_pool_determinism_and_resume(tmp_path, capsys):
    sweep = ROOT / "configs" / "sweeps" / "learning_curve.yaml"
    args = ["sweep", str(sweep), *QUICK, "--set", "grid.corpus.train_fraction=[0.5,1.0]",
            "--set", f"output_dir={tmp_path}", "--workers", "2"]
    assert main(args) == 0
    first = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert len(first) == 2 and all(r["status"] == "finished" for r in first)
    assert (tmp_path / "learning_curve.png").is_file()
    capsys.readouterr()
    # the same config and seed give the same model: identical accuracy on a rerun
    assert main(args + ["--set", f"output_dir={tmp_path / 'again'}", "--workers", "1"]) == 0
    again = {r["trial_id"]: r for r in map(json.loads, (tmp_path / "again" / "trials.jsonl").read_text().splitlines())}
    for r in first:
        for m in ("root_accuracy", "tree_accuracy", "macro_f1", "n_features"):
            assert again[r["trial_id"]]["metrics"][m] == r["metrics"][m]
    capsys.readouterr()
    assert main(args + ["--resume"]) == 0
    err = capsys.readouterr().err
    assert "resume: 2 of 2 trials already finished, 0 to run" in err
    assert len((tmp_path / "trials.jsonl").read_text().splitlines()) == 2


def test_bad_sweep_file_is_a_clear_error(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text(f"base_config: {ROOT / 'configs' / 'default.yaml'}\ngrid: {{model.CC: [1.0]}}\n")
    assert main(["sweep", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}: variant 'CC=1.0': unknown key 'model.CC'; did you mean 'model.C'" in err
    p.write_text(f"base_config: {ROOT / 'configs' / 'default.yaml'}\nmetrics: [root_acc]\n")
    assert main(["sweep", str(p)]) == 2
    assert "metrics: unknown metric 'root_acc'; did you mean 'root_accuracy'" in capsys.readouterr().err
    p.write_text(f"base_config: {ROOT / 'configs' / 'default.yaml'}\ngrid: {{model.C: [-1.0]}}\n")
    assert main(["sweep", str(p)]) == 2
    assert "variant 'C=-1.0': model.C: must be a number > 0" in capsys.readouterr().err


def test_unavailable_model_kind_is_a_clearly_failed_trial(tmp_path, capsys, monkeypatch):
    from mlflow.tracking import MlflowClient

    import train.neural
    from dcg.errors import ModelError

    def no_torch():   # what train.neural says on a machine without the neural extra
        raise ModelError(f"the neural factor model needs torch (No module named 'torch'); "
                         f"{train.neural.INSTALL_HINT}")

    monkeypatch.setattr(train.neural, "_torch", no_torch)
    sweep = ROOT / "configs" / "sweeps" / "model_kind.yaml"
    code = main(["sweep", str(sweep), *QUICK, "--set", f"output_dir={tmp_path}", "--workers", "1",
                 "--strict"])
    assert code == 1
    captured = capsys.readouterr()
    assert "| loglinear | 1/1 |" in captured.out and "| neural | 0/1 | — |" in captured.out
    assert "- neural/seed=0: ModelError: the neural factor model needs torch" in captured.out
    assert "1 finished, 1 failed" in captured.err
    state = json.loads((tmp_path / "sweep.json").read_text())
    client = MlflowClient()
    exp = client.get_run(state["parent_run_id"]).info.experiment_id
    (child,) = client.search_runs([exp], f"tags.mlflow.parentRunId = '{state['parent_run_id']}' "
                                         "and tags.`trial.variant` = 'neural'")
    assert child.info.status == "FAILED"
    assert "needs torch" in child.data.tags["trial.error"]


def test_set_seed_names_and_tags_the_trials(tmp_path, capsys):
    from mlflow.tracking import MlflowClient

    sweep = ROOT / "configs" / "sweeps" / "beam_width.yaml"
    quick = ["trial.corpus.tags=[paper]", "evaluation.folds=2", "--no-progress"]   # Hydra style
    code = main(["sweep", str(sweep), "--set", "seed=3", "--only", "beam_width=1", "--workers", "1",
                 "--set", f"output_dir={tmp_path}", *quick])
    assert code == 0
    captured = capsys.readouterr()
    assert "--set seed=3: the trials' seed" in captured.err
    assert f"--set output_dir={tmp_path}: the sweep file's output_dir (where the report is written)" in captured.err
    (row,) = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert row["status"] == "finished"
    rows = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert [(r["variant"], r["seed"]) for r in rows] == [("beam_width=1", "3")]
    state = json.loads((tmp_path / "sweep.json").read_text())
    client = MlflowClient()
    exp = client.get_run(state["parent_run_id"]).info.experiment_id
    (child,) = client.search_runs([exp], f"tags.mlflow.parentRunId = '{state['parent_run_id']}'")
    assert child.data.tags["mlflow.runName"] == "beam_width=1/seed=3"
    assert child.data.tags["trial.seed"] == "3"


def test_hydra_style_positional_overrides_and_their_usage_line(tmp_path, capsys):
    sweep = ROOT / "configs" / "sweeps" / "beam_width.yaml"
    assert main(["sweep", str(sweep), "trial.seed=1", "trial.corpus.tags=[paper]", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "beam_width=1/seed=1" in out and "seed=0" not in out
    with pytest.raises(SystemExit) as e:
        main(["sweep", str(sweep), "--dry-run", "not-an-override"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: dcg sweep ") and "dcg sweep: error: unrecognized arguments: not-an-override" in err
    # a key of the trials' config in the sweep file's form: the error names both forms
    assert main(["sweep", str(sweep), "corpus.tags=[paper]", "--dry-run"]) == 2
    assert "write --set trial.corpus.tags=[paper]" in capsys.readouterr().err
