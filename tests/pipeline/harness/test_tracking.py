import pytest

from pipeline.harness import tracking


def test_a_run_that_crashes_is_marked_failed_and_one_that_ends_finished():
    import mlflow

    with pytest.raises(RuntimeError):
        with tracking.run("crash-test", run_name="boom"):
            mlflow.log_metric("x", 1.0)
            raise RuntimeError("boom")
    with tracking.run("crash-test", run_name="fine"):
        tracking.log_config({"a": {"b": 1}})
    runs = mlflow.search_runs(experiment_names=["crash-test"])
    status = dict(zip(runs["tags.mlflow.runName"], runs["status"]))
    assert status == {"boom": "FAILED", "fine": "FINISHED"}
    assert runs[runs["tags.mlflow.runName"] == "fine"]["params.a.b"].iloc[0] == "1"
