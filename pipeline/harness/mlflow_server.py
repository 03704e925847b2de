"""The mlflow server behind ``dcg ui`` (:mod:`pipeline.commands.ui`): started on a store in its own
process group, asked over its REST API for each experiment's model-training address and latest
top-level run, and stopped with everything it started.

mlflow 3.18's UI picks its GenAI or model-training view from the address's ``?workflowType=``,
else from the browser's own switch (local storage), else GenAI; no server setting reaches that
choice (see :mod:`pipeline.harness.tracking`), so the addresses made here carry
:data:`pipeline.harness.tracking.UI_VIEW`. Kept apart from the command so that ``dcg --help``,
which imports every command module, does not pay for these imports and classes.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.harness.tracking import model_training_url

if TYPE_CHECKING:
    import subprocess

#: how long the server may take to answer /health (importing mlflow and opening a store: seconds,
#: much longer on a loaded machine)
START_TIMEOUT_S = 180.0
#: how long the server has to exit after SIGTERM before its process group is killed
STOP_GRACE_S = 10.0


@dataclass(frozen=True)
class RunAddress:
    name: str
    run_id: str
    status: str
    url: str


@dataclass(frozen=True)
class ExperimentAddress:
    name: str
    experiment_id: str
    url: str
    latest_run: RunAddress | None        # the latest run without a parent


class UIError(Exception):
    """The server could not be started or asked (the message says why and what to do)."""


def _rest(base: str, endpoint: str, body: dict | None = None, timeout: float = 30.0) -> dict:
    """One call to the server's REST API (POST with a JSON body, else GET)."""
    import json
    import urllib.error
    import urllib.request

    url = f"{base.rstrip('/')}/api/2.0/mlflow/{endpoint}"
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=timeout) as response:
            return json.loads(response.read().decode() or "{}")
    except (urllib.error.URLError, OSError, ValueError) as e:
        raise UIError(f"the mlflow server at {base} did not answer {endpoint}: {e}") from None


def experiment_addresses(base: str, first: str) -> list[ExperimentAddress]:
    """Every experiment of the server at ``base`` with its model-training address and latest
    top-level run, ``first`` first (if it exists), the rest by name."""
    found: list[dict] = []
    token = None
    while True:
        page = _rest(base, "experiments/search",
                     {"max_results": 1000, **({"page_token": token} if token else {})})
        found += page.get("experiments", [])
        token = page.get("next_page_token")
        if not token:
            break
    out = []
    for exp in sorted(found, key=lambda e: (e["name"] != first, e["name"])):
        if exp.get("lifecycle_stage", "active") != "active":
            continue
        out.append(ExperimentAddress(exp["name"], exp["experiment_id"],
                                     model_training_url(base, exp["experiment_id"]),
                                     _latest_top_level_run(base, exp["experiment_id"])))
    return out


def _latest_top_level_run(base: str, experiment_id: str) -> RunAddress | None:
    runs = _rest(base, "runs/search", {"experiment_ids": [experiment_id], "max_results": 200,
                                       "order_by": ["attributes.start_time DESC"]}).get("runs", [])
    for run in runs:
        tags = {t["key"]: t.get("value", "") for t in run.get("data", {}).get("tags", [])}
        if "mlflow.parentRunId" in tags:
            continue
        info = run["info"]
        return RunAddress(info.get("run_name") or tags.get("mlflow.runName", ""), info["run_id"],
                          info.get("status", ""), model_training_url(base, experiment_id, info["run_id"]))
    return None


def free_port(host: str) -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def port_taken(host: str, port: int) -> bool:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return True
    return False


def sqlite_path(uri: str) -> Path | None:
    return Path(uri[len("sqlite:///"):]) if uri.startswith("sqlite:///") else None


def server_command(uri: str, host: str, port: int) -> list[str]:
    """``mlflow server`` on ``uri``: one worker (the machine is shared), new experiments' artifacts
    beside a sqlite store as :func:`pipeline.harness.tracking.setup` puts them."""
    cmd = [sys.executable, "-m", "mlflow", "server", "--backend-store-uri", uri,
           "--host", host, "--port", str(port), "--workers", "1"]
    db = sqlite_path(uri)
    if db is not None:
        cmd += ["--default-artifact-root", (db.parent / "artifacts").as_uri()]
    return cmd


def start_server(uri: str, host: str, port: int, log: Path) -> subprocess.Popen[bytes]:
    """Start the server in its own process group (so it and its uvicorn child stop together),
    its output to ``log``; no job runner (it serves GenAI judges, which dcg does not use)."""
    import subprocess

    env = dict(os.environ, MLFLOW_SERVER_ENABLE_JOB_EXECUTION="false")
    with open(log, "wb") as out:
        return subprocess.Popen(server_command(uri, host, port), stdin=subprocess.DEVNULL, stdout=out,
                                stderr=subprocess.STDOUT, env=env, start_new_session=True)


def log_tail(log: Path, lines: int = 15) -> str:
    try:
        return "\n".join(log.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def wait_until_up(base: str, server: subprocess.Popen[bytes], log: Path,
                  timeout_s: float = START_TIMEOUT_S) -> None:
    import time
    import urllib.error
    import urllib.request

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if server.poll() is not None:
            raise UIError(f"mlflow server exited with status {server.returncode} before it answered; "
                          f"its log ({log}) ends:\n{log_tail(log)}")
        with contextlib.suppress(urllib.error.URLError, OSError), \
                urllib.request.urlopen(f"{base}/health", timeout=2) as response:
            if response.status == 200:
                return
        time.sleep(0.5)
    raise UIError(f"mlflow server did not answer {base}/health within {timeout_s:.0f} s; its log ({log}) "
                  f"ends:\n{log_tail(log)}")


def stop_server(server: subprocess.Popen[bytes]) -> None:
    """SIGTERM to the server's process group, SIGKILL after :data:`STOP_GRACE_S`."""
    import signal
    import subprocess

    if server.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(server.pid, signal.SIGTERM)
        with contextlib.suppress(subprocess.TimeoutExpired):
            server.wait(STOP_GRACE_S)
    # the group may outlive its leader (uvicorn's worker): end whatever is left of it
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(server.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        server.wait(STOP_GRACE_S)
