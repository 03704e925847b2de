"""SIGTERM, SIGINT and kill -9 of real ``dcg`` processes: no run left RUNNING, no orphan worker.

The subprocesses share one sqlite store per module (creating one takes seconds)
and run in a session of their own, so every process they start is found by its
process group after they are killed.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from robustness_helpers import group_members

from dcg import processes
from pipeline.harness import reaper

ROOT = Path(__file__).resolve().parents[3]
DCG = [sys.executable, "-m", "pipeline.cli"]
TINY_TRAIN = ["train", "--set", "corpus.tags=[paper]", "--set", "corpus.path=data/corpus/train.jsonl"]
TINY_SWEEP = ["sweep", "configs/sweeps/ablation_features.yaml", "--set", "trial.corpus.tags=[paper]",
              "--set", "evaluation.folds=2", "--set", "seeds=[0]", "--only", "all", "--only", "no-bias",
              "--workers", "2", "--no-progress"]
LINUX = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")


@pytest.fixture(scope="module")
def _module_store(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("mlruns") / "mlflow.db"


@pytest.fixture
def store(_module_store, monkeypatch) -> Path:
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{_module_store}")
    return _module_store


def start(args: list[str], tmp_path: Path, name: str) -> subprocess.Popen:
    log = (tmp_path / f"{name}.log").open("w")
    return subprocess.Popen(DCG + args, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})


def log_of(tmp_path: Path, name: str) -> str:
    return (tmp_path / f"{name}.log").read_text()


def runs(db: Path) -> dict[str, dict[str, str]]:
    """run id -> {status, name, and every tag} straight from the sqlite store."""
    if not db.exists():
        return {}
    with sqlite3.connect(db, timeout=30) as con:
        try:
            rows = con.execute("select run_uuid, status, name from runs").fetchall()
            tags = con.execute("select run_uuid, key, value from tags").fetchall()
        except sqlite3.OperationalError:   # the store is being created
            return {}
    out = {rid: {"status": status, "name": name or ""} for rid, status, name in rows}
    for rid, key, value in tags:
        if rid in out:
            out[rid][key] = value
    return out


def runs_of(db: Path, pid: int) -> dict[str, dict[str, str]]:
    return {k: v for k, v in runs(db).items() if v.get("dcg.process.pid") == str(pid)}


def wait_for(predicate, timeout: float, what: str, proc: subprocess.Popen | None = None, poll: float = 0.1):
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"{what}: the process ended first (exit {proc.returncode})")
        time.sleep(poll)
    pytest.fail(f"{what}: not within {timeout:.0f}s")


def children_of(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                text = (entry / "stat").read_text()
            except OSError:
                continue
            if int(text[text.rfind(")") + 2:].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def kill_9(proc: subprocess.Popen) -> None:
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait(30) == -signal.SIGKILL


@LINUX
def test_kill_9_then_sigterm_of_dcg_train(store, tmp_path):
    """kill -9 leaves the run RUNNING; the next ``dcg train`` closes it as FAILED when it opens
    the store. SIGTERM of that one ends its run FAILED, tagged, exit 143, temporaries removed."""
    first = start(TINY_TRAIN + ["--set", f"output_dir={tmp_path / 'm1'}"], tmp_path, "first")
    try:
        wait_for(lambda: any(r["status"] == "RUNNING" for r in runs_of(store, first.pid).values()),
                 120, "the first train run RUNNING", first, poll=0.05)
    finally:
        kill_9(first)
    killed = runs_of(store, first.pid)
    assert [r["status"] for r in killed.values()] == ["RUNNING"], "SIGKILL cannot end a run"
    (killed_id, _), = killed.items()
    assert group_members(first.pid) == []

    second = start(TINY_TRAIN + ["--set", f"output_dir={tmp_path / 'm2'}"], tmp_path, "second")
    try:
        wait_for(lambda: any(r["status"] == "RUNNING" for r in runs_of(store, second.pid).values()),
                 120, "the second train run RUNNING", second, poll=0.05)
        closed = runs(store)[killed_id]
        assert closed["status"] == "FAILED"
        assert closed["dcg.end_reason"] == "process_gone"
        assert f"pid {first.pid}" in closed["dcg.end_reason.detail"]
        assert f"was left RUNNING" in log_of(tmp_path, "second")
        second.send_signal(signal.SIGTERM)
        assert second.wait(60) == 143, log_of(tmp_path, "second")
    finally:
        if second.poll() is None:
            kill_9(second)
    assert "terminated by SIGTERM" in log_of(tmp_path, "second")
    assert "Traceback" not in log_of(tmp_path, "second")
    (mine,) = runs_of(store, second.pid).values()
    assert mine["status"] == "FAILED" and mine["dcg.end_reason"] == "signal:SIGTERM"
    assert "received SIGTERM" in mine["dcg.end_reason.detail"]
    assert not [r for r in runs(store).values() if r["status"] == "RUNNING"]
    assert not list(tmp_path.glob(".m2.*")), "a temporary of the interrupted save was left"
    assert group_members(second.pid) == []


@LINUX
def test_kill_9_of_a_sweep_leaves_no_worker_and_resume_closes_its_runs(store, tmp_path):
    out = tmp_path / "sweep"
    args = TINY_SWEEP + ["--set", f"output_dir={out}"]
    driver = start(args, tmp_path, "sweep")
    try:
        wait_for(lambda: any(r["status"] == "RUNNING" for r in runs_of(store, driver.pid).values()),
                 120, "the sweep's parent run RUNNING", driver)
        workers = wait_for(lambda: (lambda c: c if len(c) >= 2 else None)(
            [p for p in children_of(driver.pid) if "multiprocessing" in Path(f"/proc/{p}/cmdline").read_text()
             and "resource_tracker" not in Path(f"/proc/{p}/cmdline").read_text()]),
            60, "two worker processes", driver)
        time.sleep(1.0)   # past their initializer: the parent-death signal is armed
        assert not (out / "trials.jsonl").exists() or not (out / "trials.jsonl").read_text().strip(), \
            "the trials finished before the driver was killed: make them longer"
    finally:
        kill_9(driver)
    # the kernel ends the workers (and with them the resource tracker) once the driver is gone
    wait_for(lambda: not group_members(driver.pid), 20, "the sweep's processes to end")
    assert all(processes.identity_of(w) is None for w in workers)
    parent_id, = [k for k, r in runs_of(store, driver.pid).items() if r["status"] == "RUNNING"]

    # a child run the driver had created but not ended when it was killed (the window is short,
    # so it is made here the way the driver makes them: tagged with the killed driver's process)
    from mlflow.tracking import MlflowClient

    from pipeline.harness import tracking

    recorded = tracking.recorded_process(runs(store)[parent_id])
    client = MlflowClient(tracking_uri=f"sqlite:///{store}")   # not tracking.setup: --resume is to close them
    child = client.create_run(client.get_run(parent_id).info.experiment_id, run_name="all/seed=0",
                              tags={**tracking.process_tags(recorded), "mlflow.parentRunId": parent_id,
                                    "dcg.kind": "trial"}).info.run_id
    assert client.get_run(child).info.status == "RUNNING"

    # in the driver's process (--workers 1): no worker start-up, the test stays quick
    resumed = subprocess.run(DCG + args + ["--resume", "--workers", "1"], cwd=ROOT, capture_output=True,
                             text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"mlflow run {parent_id} (sweep:ablation_features) was left RUNNING" in resumed.stderr
    assert f"mlflow run {child} (all/seed=0) was left RUNNING" in resumed.stderr
    assert "0 of 2 trials already finished, 2 to run" in resumed.stderr
    assert "2 finished, 0 failed" in resumed.stderr
    after = runs(store)
    assert after[child]["status"] == "FAILED" and after[child]["dcg.end_reason"] == "process_gone"
    assert after[parent_id]["status"] == "FINISHED"               # reopened by --resume, then ended
    assert after[parent_id]["dcg.process.pid"] != str(driver.pid)  # owned by the resuming process
    assert not [r for r in after.values() if r["status"] == "RUNNING"]
    trials = [r for r in after.values() if r.get("dcg.kind") == "trial" and r["status"] == "FINISHED"]
    assert len(trials) == 2


def test_only_runs_of_gone_processes_of_this_host_are_closed(store):
    """close_orphaned_runs on runs tagged as they would be: alive, gone, pid reused, another
    host, untagged; only the gone and the reused one are closed."""
    from mlflow.tracking import MlflowClient

    from pipeline.harness import tracking

    tracking.setup("dcg-orphans")
    client = MlflowClient()
    exp = client.get_experiment_by_name("dcg-orphans").experiment_id
    me = processes.current()
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    cases = {"alive": tracking.process_tags(),
             "gone": tracking.process_tags(processes.ProcessIdentity(me.host, gone.pid, 1, me.boot_id)),
             "other_host": tracking.process_tags(processes.ProcessIdentity("elsewhere", gone.pid)),
             "untagged": {}}
    if me.start_ticks is not None:
        cases["pid_reused"] = tracking.process_tags(
            processes.ProcessIdentity(me.host, me.pid, me.start_ticks + 1, me.boot_id))
    ids = {name: client.create_run(exp, tags=tags, run_name=name).info.run_id for name, tags in cases.items()}
    closed = set(tracking.close_orphaned_runs(echo=False))
    assert {ids["gone"], ids.get("pid_reused")} - {None} <= closed
    status = {name: client.get_run(rid) for name, rid in ids.items()}
    assert status["gone"].info.status == "FAILED" and status["gone"].data.tags["dcg.end_reason"] == "process_gone"
    if "pid_reused" in status:
        assert status["pid_reused"].info.status == "FAILED"
        assert status["pid_reused"].data.tags["dcg.end_reason"] == "pid_reused"
    for name in ("alive", "other_host", "untagged"):
        assert status[name].info.status == "RUNNING", name
        assert ids[name] not in closed
        client.set_terminated(ids[name])


def _grandchild_script(fallback: bool) -> str:
    """A shell whose child python arms die_with_parent, prints its pid, then sleeps."""
    py = ("import os, sys, time; from pipeline.harness import interrupts; "
          + ("interrupts._prctl_pdeathsig = lambda s: False; " if fallback else "")
          + "interrupts.die_with_parent(os.getppid()); print(os.getpid(), flush=True); time.sleep(60)")
    return f"{sys.executable} -c '{py}' & wait"


@pytest.mark.parametrize("fallback", [False, True], ids=["prctl", "watchdog"])
@LINUX
def test_a_worker_dies_when_its_parent_is_killed(fallback):
    shell = subprocess.Popen(["sh", "-c", _grandchild_script(fallback)], cwd=ROOT, stdout=subprocess.PIPE,
                             text=True, start_new_session=True)
    worker = int(shell.stdout.readline())
    try:
        assert processes.identity_of(worker) is not None
        kill_9(shell)
        wait_for(lambda: processes.identity_of(worker) is None, 10, "the worker to end")
    finally:
        if processes.identity_of(worker) is not None:
            os.kill(worker, signal.SIGKILL)


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_a_save_removes_its_temporary(tmp_path, sig, status):
    """The real handler (pipeline.cli's main installs it): a save interrupted by SIGTERM or SIGINT
    leaves the old directory whole and no temporary; exit status 128 + the signal."""
    target = tmp_path / "model"
    target.mkdir()
    (target / "model.json").write_text("old")
    # the child starts with SIGINT as a terminal gives it: a background job (`make test &`) inherits
    # SIGINT ignored, which the handler rightly leaves alone
    script = f"""
import os, signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)
from dcg.world import atomic_directory
from pipeline.commands import install_signal_handlers
install_signal_handlers()
try:
    with atomic_directory({str(target)!r}) as tmp:
        (tmp / "model.json").write_text("half")
        os.kill(os.getpid(), {int(sig)})
        time.sleep(30)
except KeyboardInterrupt:
    sys.exit(130)
"""
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == status, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model"]
    assert (target / "model.json").read_text() == "old"


def descendants_of(pid: int) -> dict[int, processes.ProcessIdentity]:
    """Every live process under ``pid`` now, with its identity (to tell a reused pid later)."""
    found: dict[int, processes.ProcessIdentity] = {}
    todo = [pid]
    while todo:
        for child in children_of(todo.pop()):
            who = processes.identity_of(child)
            if who is not None and child not in found:
                found[child] = who
                todo.append(child)
    return found


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


@pytest.mark.slow
@pytest.mark.ray
@LINUX
def test_kill_9_of_a_ray_sweep_leaves_no_ray_process_and_the_next_command_closes_its_run(store, tmp_path):
    """``dcg sweep --backend ray`` starts a local Ray instance (GCS, raylet, agents, workers); kill -9
    of the driver mid-sweep ends all of them within a few seconds (Ray's agents alone would wait
    about a minute for the dead GCS), the next command that opens the store closes the sweep's run
    as FAILED, and the output folder holds no half-written file."""
    pytest.importorskip("ray")
    out = tmp_path / "sweep"
    driver = start(TINY_SWEEP + ["--backend", "ray", "--set", f"output_dir={out}"], tmp_path, "ray-sweep")
    try:
        wait_for(lambda: any(r["status"] == "RUNNING" for r in runs_of(store, driver.pid).values()),
                 180, "the sweep's parent run RUNNING", driver)
        wait_for(lambda: len([p for p in descendants_of(driver.pid) if "execute_trial" in _cmdline(p)]) >= 2,
                 180, "two Ray workers running trials", driver)
        time.sleep(1.0)   # the reaper records the trees every 0.25 s
        trials_before_kill = (out / "trials.jsonl").read_text() if (out / "trials.jsonl").exists() else ""
    finally:
        ray_processes = descendants_of(driver.pid)
        names = " | ".join(_cmdline(p) for p in ray_processes)
        kill_9(driver)
    try:
        wait_for(lambda: all(processes.liveness(w) is not processes.Liveness.ALIVE for w in ray_processes.values()),
                 20, "every process of the sweep's Ray instance to end")
    finally:   # never leave one behind, even when the test fails
        for pid, who in ray_processes.items():
            if processes.liveness(who) is processes.Liveness.ALIVE:
                os.kill(pid, signal.SIGKILL)
    assert "raylet" in names and "gcs_server" in names and "ray::" in names, names
    assert not trials_before_kill.strip(), "the trials finished before the driver was killed: make them longer"

    # no half-written file: every file whole, no temporary of an atomic write
    files = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert set(files) <= {"sweep.yaml", "sweep.json", "trials.jsonl"}, files
    import yaml

    assert yaml.safe_load((out / "sweep.yaml").read_text())["name"] == "ablation_features"
    state = json.loads((out / "sweep.json").read_text())
    for line in (out / "trials.jsonl").read_text().splitlines() if (out / "trials.jsonl").exists() else ():
        json.loads(line)
    (parent_id, parent), = runs_of(store, driver.pid).items()
    assert parent["status"] == "RUNNING" and state["parent_run_id"] == parent_id

    after = start(TINY_TRAIN + ["--set", f"output_dir={tmp_path / 'm'}"], tmp_path, "next")
    try:
        assert after.wait(300) == 0, log_of(tmp_path, "next")
    finally:
        if after.poll() is None:
            kill_9(after)
    assert f"mlflow run {parent_id} (sweep:ablation_features) was left RUNNING" in log_of(tmp_path, "next")
    closed = runs(store)[parent_id]
    assert closed["status"] == "FAILED" and closed["dcg.end_reason"] == "process_gone"
    assert f"pid {driver.pid}" in closed["dcg.end_reason.detail"]
    assert not [r for r in runs(store).values() if r["status"] == "RUNNING"]


_DRIVER_WITH_REAPER = """
import subprocess, sys, time
from pipeline.harness import reaper
# a tree as a library would start one: a root with children, one of which ignores SIGTERM
tree = subprocess.Popen(["sh", "-c", "sleep 60 & (trap '' TERM; sleep 60) & wait"])
bystander = subprocess.Popen(["sleep", "60"])      # started by the driver, not under the roots
time.sleep(0.3)
reaper.start_reaper([tree.pid])
print(tree.pid, bystander.pid, flush=True)
time.sleep(60)
"""


@LINUX
def test_the_reaper_ends_the_trees_of_a_killed_driver_and_nothing_else():
    driver = subprocess.Popen([sys.executable, "-c", _DRIVER_WITH_REAPER], cwd=ROOT, stdout=subprocess.PIPE,
                              text=True, start_new_session=True)
    root, bystander = map(int, driver.stdout.readline().split())
    tree = descendants_of(root)
    tree[root] = processes.identity_of(root)
    spared = processes.identity_of(bystander)
    try:
        assert len(tree) >= 3, tree
        time.sleep(1.0)   # the reaper records the trees every 0.25 s
        kill_9(driver)
        # SIGTERM, then SIGKILL after the grace for the one that ignores SIGTERM
        wait_for(lambda: all(processes.liveness(w) is not processes.Liveness.ALIVE for w in tree.values()),
                 reaper.GRACE_S + 10, "the tree under the root to end")
        time.sleep(0.5)
        assert processes.liveness(spared) is processes.Liveness.ALIVE, "the reaper ended a process not under its roots"
        wait_for(lambda: not [p for p in group_members(driver.pid) if p != bystander], 10, "the reaper to exit")
    finally:
        for pid, who in [*tree.items(), (bystander, spared)]:
            if who is not None and processes.liveness(who) is processes.Liveness.ALIVE:
                os.kill(pid, signal.SIGKILL)
