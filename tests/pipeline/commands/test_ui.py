"""``dcg ui``: starts the mlflow server on the configured store, prints the model-training addresses
of the experiments and their latest runs, serves them (page, REST API, artifacts), and stops
without leaving a process behind."""

from __future__ import annotations

import contextlib
import json
import os
import queue
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

import pytest
from robustness_helpers import group_members

from pipeline.cli import main
from pipeline.harness import mlflow_server, tracking

ROOT = Path(__file__).resolve().parents[3]


def test_the_addresses_carry_the_model_training_view():
    assert mlflow_server.model_training_url("http://h:1/", "7") == "http://h:1/#/experiments/7?workflowType=machine_learning"
    assert mlflow_server.model_training_url("http://h:1", "7", "abc") == \
        "http://h:1/#/experiments/7/runs/abc?workflowType=machine_learning"


def test_the_command_dcg_prints_after_a_run_is_dcg_ui_on_that_store(monkeypatch):
    monkeypatch.delenv("MLFLOW_TRACKING_URI")
    assert tracking.ui_command(None) == "dcg ui"
    assert tracking.ui_command("sqlite:////tmp/x.db") == "dcg ui --set mlflow.tracking_uri=sqlite:////tmp/x.db"


def test_a_missing_store_is_refused_before_any_server_starts(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("MLFLOW_TRACKING_URI")
    missing = tmp_path / "none.db"
    assert main(["ui", "--port", "0", "--set", f"mlflow.tracking_uri=sqlite:///{missing}"]) == 2
    err = capsys.readouterr().err
    assert f"no store at {missing}" in err and "dcg run" in err


def test_a_port_in_use_is_refused_with_the_way_out(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("MLFLOW_TRACKING_URI")
    db = tmp_path / "mlflow.db"
    db.write_bytes(b"")             # the port is checked before the store is opened
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["ui", "--port", str(port), "--set", f"mlflow.tracking_uri=sqlite:///{db}"]) == 2
    assert f"--port {port}: something already listens" in capsys.readouterr().err


def _lines(stream) -> queue.Queue:
    q: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [q.put(line) for line in iter(stream.readline, "")], daemon=True).start()
    return q


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="process groups are read from /proc")
def test_dcg_ui_serves_the_store_prints_its_model_training_addresses_and_stops_cleanly():
    import mlflow

    tracking.setup("dcg-pipeline")
    with mlflow.start_run(run_name="pipeline") as parent:
        mlflow.log_text("# Grounding\n\n| split | root accuracy |\n|---|--:|\n| test | 0.990 |\n", "summary.md")
        with mlflow.start_run(run_name="train", nested=True):
            pass
    exp = mlflow.get_experiment_by_name("dcg-pipeline")
    tracking.setup("dcg-train")                      # a second experiment, listed after dcg-pipeline

    proc = subprocess.Popen([sys.executable, "-m", "pipeline.cli", "ui", "--port", "0"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            env=dict(os.environ), start_new_session=True)
    server_pid = None
    try:
        lines = _lines(proc.stdout)
        printed: list[str] = []
        deadline = time.monotonic() + mlflow_server.START_TIMEOUT_S
        while not any(line.startswith("experiment dcg-train") for line in printed):
            assert time.monotonic() < deadline, f"dcg ui printed only {printed}"
            assert proc.poll() is None, f"dcg ui exited {proc.returncode}: {printed}"
            with contextlib.suppress(queue.Empty):
                printed.append(lines.get(timeout=1).rstrip("\n"))
        head = re.match(r"mlflow UI on \S+ at (http://127\.0\.0\.1:\d+) \(server pid (\d+)\)", printed[0])
        assert head, printed
        base, server_pid = head.group(1), int(head.group(2))
        # dcg-pipeline first, then its latest top-level run (not the child), in the model-training view
        assert printed[1] == f"experiment dcg-pipeline: {base}/#/experiments/{exp.experiment_id}" \
                             f"?workflowType=machine_learning"
        assert printed[2] == f"  its latest run, pipeline (finished): {base}/#/experiments/" \
                             f"{exp.experiment_id}/runs/{parent.info.run_id}?workflowType=machine_learning"

        with urllib.request.urlopen(f"{base}/", timeout=30) as page:
            assert "<title>MLflow</title>" in page.read().decode()
        with urllib.request.urlopen(f"{base}/api/2.0/mlflow/experiments/get-by-name"
                                    f"?experiment_name=dcg-pipeline", timeout=30) as answer:
            tags = {t["key"]: t["value"] for t in json.load(answer)["experiment"]["tags"]}
        assert tags[tracking.EXPERIMENT_KIND_TAG] == tracking.EXPERIMENT_KIND
        with urllib.request.urlopen(f"{base}/get-artifact?path=summary.md&run_uuid={parent.info.run_id}",
                                    timeout=30) as artifact:
            assert "| test | 0.990 |" in artifact.read().decode()
        assert group_members(server_pid), "the server's process group should be running"

        proc.send_signal(signal.SIGINT)                # Ctrl-C
        assert proc.wait(30) == 0
        log = Path(tempfile.gettempdir()) / f"dcg-ui-{base.rsplit(':', 1)[1]}.log"
        assert not log.exists(), "a clean stop removes the server's log"
        # the server, its uvicorn child and the kill -9 watcher all end
        deadline = time.monotonic() + 15
        while group_members(server_pid, proc.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert group_members(server_pid, proc.pid) == []
    finally:
        for pgid in {proc.pid, server_pid} - {None}:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(pgid, signal.SIGKILL)
        proc.wait(10)
