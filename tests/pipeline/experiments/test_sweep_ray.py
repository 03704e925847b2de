"""``dcg sweep --backend ray`` against a local Ray instance started here with small resources."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

pytestmark = pytest.mark.ray

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_cli_sweep_on_ray_records_results_and_failures(tmp_path, local_ray):
    from mlflow.tracking import MlflowClient


    sweep = ROOT / "configs" / "sweeps" / "model_kind.yaml"
    address = local_ray.get_runtime_context().gcs_address
    # a separate driver process joins the instance started above with --address
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "sweep", str(sweep), "--backend", "ray", "--address", address,
         "--no-progress", "--set", "trial.corpus.tags=[paper]", "--set", "evaluation.folds=2", "--set", "seeds=[0]",
         "--set", "variations=[{name: loglinear}, {name: no-examples, corpus.tags: [no-such-tag]}]",
         "--set", f"output_dir={tmp_path}"],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert f"on ray ({address})" in proc.stderr
    assert "| loglinear | 1/1 |" in proc.stdout
    results = {r["variant"]: r for r in map(json.loads, (tmp_path / "trials.jsonl").read_text().splitlines())}
    assert results["loglinear"]["status"] == "finished"
    assert results["loglinear"]["metrics"]["test_examples"] == 7.0
    assert results["no-examples"]["status"] == "failed"
    assert "cross-validation needs at least 2 examples, the selection has 0" in results["no-examples"]["error"]

    state = json.loads((tmp_path / "sweep.json").read_text())
    client = MlflowClient(os.environ["MLFLOW_TRACKING_URI"])   # the store the driver process wrote
    parent = client.get_run(state["parent_run_id"])
    children = client.search_runs([parent.info.experiment_id],
                                  f"tags.mlflow.parentRunId = '{state['parent_run_id']}'")
    status = {c.data.tags["trial.variant"]: c.info.status for c in children}
    assert status["loglinear"] == "FINISHED" and status["no-examples"] == "FAILED"
