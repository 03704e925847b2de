"""The sweep runner against a tiny fake trial function: parallel trials, mlflow, failures, resume, report."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

from dcg.config import Choice, Open
from pipeline.experiments import (LocalBackend, SerialBackend, TrialOutput, TrialStore, load_sweep,
                                  make_backend, run_sweep)
from pipeline.experiments.stats import metric_bounds, t_interval

SCHEMA = {
    "seed": 0,
    "corpus": {"train_fraction": 1.0},
    "model": {"kind": Choice("loglinear", ("loglinear", "neural")), "C": 1.0},
    "features": {"groups": Open({"words": True}, value=True)},
}


# one mlflow store per module (tests/pipeline/experiments/conftest.py)
pytestmark = pytest.mark.usefixtures("module_mlflow_store")


def fake_trial(config: dict, seed: int) -> TrialOutput:
    """Deterministic metrics from the config; the neural kind is 'unavailable'."""
    calls = os.environ.get("FAKE_TRIAL_CALLS")
    if calls:
        with open(calls, "a") as f:
            f.write(f"{config['model']['C']}:{seed}\n")
    if config["model"]["kind"] == "neural":
        raise RuntimeError("model kind 'neural' is not available in this build")
    frac = config["corpus"]["train_fraction"]
    folds = [min(1.0, 0.5 * frac + 0.1 * k + 0.01 * seed) for k in range(2)]
    return TrialOutput(
        metrics={"root_accuracy": sum(folds) / 2, "complete_accuracy": sum(folds) / 4,
                 "latency_p50_ms": 1.0 + seed, "train_examples": 10.0 * frac},
        samples={"root_accuracy": folds, "latency_ms": [1.0, 2.0, 3.0 + seed]})


def write_sweep(tmp_path: Path, body: str) -> Path:
    (tmp_path / "default.yaml").write_text("model: {C: 1.0}\n")
    p = tmp_path / "sweep.yaml"
    p.write_text("base_config: default.yaml\n"
                 f"output_dir: {tmp_path / 'out'}\n"
                 "metrics: [root_accuracy, complete_accuracy, latency_p50_ms]\n" + body)
    return p


def runs_of(parent_run_id: str):
    from mlflow.tracking import MlflowClient

    client = MlflowClient()
    parent = client.get_run(parent_run_id)
    children = client.search_runs([parent.info.experiment_id],
                                  f"tags.mlflow.parentRunId = '{parent_run_id}'")
    return client, parent, children


def test_t_interval():
    iv = t_interval([1.0, 2.0, 3.0])
    assert iv.mean == 2.0 and iv.n == 3
    assert iv.high - iv.mean == pytest.approx(4.302652729911275 * 1.0 / math.sqrt(3))
    one = t_interval([5.0])
    assert one.mean == 5.0 and math.isnan(one.low)
    assert t_interval([]).n == 0
    clipped = t_interval([0.9, 1.0], bounds=metric_bounds("root_accuracy"))
    assert clipped.high == 1.0 and clipped.low < 0.9
    assert metric_bounds("latency_p95_ms") == (0.0, math.inf)


def test_failed_trial_is_recorded_and_the_sweep_goes_on(tmp_path):
    p = write_sweep(tmp_path, "variations:\n  - {name: loglinear}\n  - {name: neural, model.kind: neural}\n"
                              "seeds: [0, 1]\n")
    spec = load_sweep(p, SCHEMA)
    out = run_sweep(spec, fake_trial, SerialBackend(), progress=False)
    assert len(out.finished) == 2 and len(out.failed) == 2
    assert all("not available" in r.error for r in out.failed)

    client, parent, children = runs_of(out.parent_run_id)
    assert parent.info.status == "FINISHED"
    assert parent.data.tags["sweep.failed"] == "2"
    status = {c.data.tags["trial.variant"] + "/" + c.data.tags["trial.seed"]: c for c in children}
    assert sorted(status) == ["loglinear/0", "loglinear/1", "neural/0", "neural/1"]
    failed = status["neural/0"]
    assert failed.info.status == "FAILED"
    assert "RuntimeError: model kind 'neural' is not available" in failed.data.tags["trial.error"]
    ok = status["loglinear/1"]
    assert ok.info.status == "FINISHED"
    assert ok.data.metrics["root_accuracy"] == pytest.approx(0.56)
    assert ok.data.params["model.kind"] == "loglinear" and ok.data.params["seed"] == "1"
    arts = {a.path for a in client.list_artifacts(ok.info.run_id)}
    assert {"config.yaml", "samples.json"} <= arts
    assert "error.txt" in {a.path for a in client.list_artifacts(failed.info.run_id)}
    parent_arts = {a.path for a in client.list_artifacts(out.parent_run_id, "report")}
    # the sweep's plot is named after the sweep (the file's stem here)
    assert {"report/summary.md", "report/summary.csv", "report/trials.csv", "report/sweep.png",
            "report/latency.png"} <= parent_arts
    assert "sweep.yaml" in {a.path for a in client.list_artifacts(out.parent_run_id)}

    md = (tmp_path / "out" / "summary.md").read_text()
    assert "| neural | 0/2 | — | — | — |" in md
    assert "Failed trials (2):" in md and "neural/seed=0: RuntimeError" in md
    # the loglinear root accuracy pools 2 folds x 2 seeds
    row = next(line for line in md.splitlines() if line.startswith("| loglinear"))
    iv = t_interval([0.5, 0.6, 0.51, 0.61])
    assert row.split(" | ")[2] == f"{iv.mean:.3f} [{iv.low:.3f}, {iv.high:.3f}]"


def test_resume_skips_finished_trials_and_reruns_failed(tmp_path, monkeypatch):
    calls = tmp_path / "calls.txt"
    monkeypatch.setenv("FAKE_TRIAL_CALLS", str(calls))
    p = write_sweep(tmp_path, "grid: {model.C: [0.1, 1.0]}\nseeds: [0, 1]\n")
    spec = load_sweep(p, SCHEMA)
    first = run_sweep(spec, fake_trial, SerialBackend(), progress=False)
    assert len(calls.read_text().splitlines()) == 4
    # simulate a crash that lost the last trial and made another fail
    store = TrialStore(tmp_path / "out" / "trials.jsonl")
    lines = store.path.read_text().splitlines()
    failed = json.loads(lines[1])
    failed.update(status="failed", error="RuntimeError: boom", metrics={})
    store.path.write_text("\n".join([lines[0], json.dumps(failed)]) + "\n")
    calls.write_text("")

    again = run_sweep(load_sweep(p, SCHEMA), fake_trial, SerialBackend(), resume=True, progress=False)
    assert again.skipped == 1
    assert len(calls.read_text().splitlines()) == 3
    assert again.parent_run_id == first.parent_run_id
    assert len(again.finished) == 4 and not again.failed
    _, parent, children = runs_of(first.parent_run_id)
    assert parent.info.status == "FINISHED"
    assert len(children) == 4 + 3   # first pass + the three rerun
    # with everything finished a resume runs nothing
    calls.write_text("")
    third = run_sweep(load_sweep(p, SCHEMA), fake_trial, SerialBackend(), resume=True, progress=False)
    assert third.skipped == 4 and calls.read_text() == ""


def test_local_process_pool_gives_the_serial_results(tmp_path):
    p = write_sweep(tmp_path, "grid: {corpus.train_fraction: [0.2, 0.6, 1.0]}\nseeds: [0, 1]\n")
    spec = load_sweep(p, SCHEMA)
    par = run_sweep(spec, fake_trial, LocalBackend(workers=2), progress=False)
    assert len(par.finished) == 6
    workers = {r.worker for r in par.results.values()}
    assert all(w.split(":")[1] != str(os.getpid()) for w in workers)
    ser = run_sweep(load_sweep(p, SCHEMA, [f"output_dir={tmp_path / 'serial'}"]), fake_trial,
                    SerialBackend(), progress=False)
    assert {k: r.metrics for k, r in par.results.items()} == {k: r.metrics for k, r in ser.results.items()}
    # the report is a function of the results: identical tables and figures
    for name in ("summary.md", "summary.csv", "sweep.png", "latency.png"):
        assert (tmp_path / "out" / name).read_bytes() == (tmp_path / "serial" / name).read_bytes(), name
    lc = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    assert lc[0] == "variant,metric,n,mean,std,ci95_low,ci95_high,trials,finished"


def test_non_numeric_metric_fails_the_trial(tmp_path):
    p = write_sweep(tmp_path, "seeds: [0]\n")
    out = run_sweep(load_sweep(p, SCHEMA), lambda c, s: {"root_accuracy": "high"}, SerialBackend(),
                    progress=False)
    assert out.failed and "metric 'root_accuracy' must be a number" in out.failed[0].error


def test_make_backend():
    assert isinstance(make_backend("local", 1), SerialBackend)
    assert isinstance(make_backend("local", 3), LocalBackend)
    assert make_backend("ray", 2, "auto").address == "auto"
    from dcg.errors import DCGError

    with pytest.raises(DCGError, match="--address is for --backend ray"):
        make_backend("local", 2, "auto")
    with pytest.raises(DCGError, match="--workers must be at least 1"):
        make_backend("local", 0)
