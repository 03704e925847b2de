"""mlflow tracking on embedded defaults.

Without ``MLFLOW_TRACKING_URI`` (or a config's ``mlflow.tracking_uri``), runs
go to a local SQLite store inside the checkout, ``mlruns/mlflow.db``, with
artifacts under ``mlruns/artifacts`` (for any sqlite store, an ``artifacts``
folder beside its database file): no server. ``dcg ui`` (:mod:`pipeline.commands.ui`)
opens it, as ``mlflow ui --backend-store-uri sqlite:///mlruns/mlflow.db`` does. A run
whose body raises is ended with status FAILED (mlflow's context manager does this), so a crash never leaves a
run looking finished.

Every experiment this module creates or first uses is tagged
``mlflow.experimentKind=custom_model_development`` (:data:`EXPERIMENT_KIND`), the
experiment type "Machine learning" of mlflow 3 (its kind selector reads and writes
this tag). mlflow 3.18's UI does not read the tag to choose a view, though: its
workflow navigation is always on, and the view comes from the page address's
``workflowType`` (``machine_learning`` or ``genai``), else from the browser's own
switch at the top of the sidebar ("GenAI" / "Model training", kept in the browser's
local storage as ``mlflow.workflowType_v1``), else GenAI. So every address
:func:`ui_url` makes (the ones ``dcg train`` and ``dcg run`` print) carries
``?workflowType=machine_learning`` (:data:`UI_VIEW`), which opens an experiment on its
runs and a run on its page, whatever the browser's switch says. No server-side setting,
environment variable or flag changes the first choice (the page is a static bundle with GenAI
as its default), so ``dcg ui`` prints these addresses. (Checked in the UI's own code,
``mlflow/server/js/build``, and in a headless Chromium against ``dcg ui``; the README's
"Looking at runs in the mlflow UI" says how to look.)

Every run gets the standard tags of :func:`run_tags` (``dcg.kind``, ``dcg.config``,
``dcg.corpus``, ``dcg.corpus.version``, the git commit as
``mlflow.source.git.commit``) and a description (``mlflow.note.content``, the
run page's "Description"); :func:`defaults` supplies them to runs started by code
that does not know them (``dcg scenario`` sets the config name for the scenario
runner). Nothing here imports mlflow until a run is started.

Every run also records the process that writes it (:func:`process_tags`:
``dcg.process.host``, ``.pid``, ``.start_ticks``, ``.boot_id``, ``.start_time``).
A process killed outright (``kill -9``, a crash of the interpreter, a power cut)
cannot end its run, so the first :func:`setup` of a store in each process closes
the runs left RUNNING by a process of this host that is gone, or whose pid now
belongs to another process (:func:`close_orphaned_runs`): status FAILED, tag
``dcg.end_reason`` (``process_gone``, ``pid_reused``, ``host_rebooted``) and
``dcg.end_reason.detail``. Runs of other hosts are left alone. A run ended by
SIGINT or SIGTERM (:mod:`pipeline.harness.interrupts`) is FAILED with
``dcg.end_reason=signal:SIGINT`` / ``signal:SIGTERM``.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import hashlib
import json
import logging
import os
import subprocess
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from dcg import processes
from dcg.world import repo_root

#: the experiment tag the mlflow 3 UI reads for an experiment's type
EXPERIMENT_KIND_TAG = "mlflow.experimentKind"
#: its value for model training ("Machine learning" in the UI; "genai_development" is the GenAI view)
EXPERIMENT_KIND = "custom_model_development"
#: the address query that opens the mlflow 3.18 UI in its model-training view (see the module docstring)
UI_VIEW = "workflowType=machine_learning"
#: the run and experiment tag the UI shows as the description
NOTE_TAG = "mlflow.note.content"
GIT_COMMIT_TAG = "mlflow.source.git.commit"
EXPERIMENT_DESCRIPTIONS = {
    "dcg-pipeline": "`dcg run`: train, evaluate (blind sets, corpus splits), the paper's scenarios. "
                    "One parent run per job; the summary tables are its summary.md and tables/*.csv.",
    "dcg-train": "`dcg train` runs (the grounder is logged as the pyfunc model 'grounder') and "
                 "`dcg evaluate` runs of the models they wrote.",
    "dcg-scenarios": "`dcg scenario` runs: words -> grounding -> GR(1) -> flight.",
}


def _default_store() -> Path:
    return repo_root() / "mlruns" / "mlflow.db"


def default_tracking_uri() -> str:
    _default_store().parent.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{_default_store()}"


def resolve_tracking_uri(configured: str | None = None) -> str:
    return os.environ.get("MLFLOW_TRACKING_URI") or configured or default_tracking_uri()


def named_tracking_uri(configured: str | None = None) -> str:
    """:func:`resolve_tracking_uri` without creating the default store's folder (to name or read a
    store, not to write one)."""
    return os.environ.get("MLFLOW_TRACKING_URI") or configured or f"sqlite:///{_default_store()}"


def _quiet_mlflow() -> None:
    for name in ("mlflow", "alembic", "mlflow.store.db.utils"):
        logging.getLogger(name).setLevel(logging.WARNING)


def setup(experiment: str, tracking_uri: str | None = None):
    """Point mlflow at the store and experiment; returns the mlflow module.

    A new experiment is created marked as model training (:data:`EXPERIMENT_KIND`);
    an existing one without a kind gets it now (a kind chosen in the UI is kept).
    """
    from .progress import stage

    uri = resolve_tracking_uri(tracking_uri)
    with stage(f"opening the mlflow store {uri}"):     # importing mlflow and a new store's schema: seconds
        return _setup(experiment, uri)


def _setup(experiment: str, uri: str):
    import mlflow

    _quiet_mlflow()
    mlflow.set_tracking_uri(uri)
    if uri not in _OPENED:
        _OPENED.append(uri)
        try:
            close_orphaned_runs()
        except Exception as e:  # noqa: BLE001 - a store that cannot be searched still takes new runs
            import sys

            print(f"warning: could not check {uri} for runs left RUNNING by killed processes: "
                  f"{type(e).__name__}: {e}", file=sys.stderr)
    found = mlflow.get_experiment_by_name(experiment)
    if found is None:
        # artifacts beside a sqlite store (mlflow's default would be ./mlruns under the cwd)
        artifact_location = None
        if uri.startswith("sqlite:///"):
            artifact_location = (Path(uri[len("sqlite:///"):]).parent / "artifacts" / experiment).as_uri()
        tags = {EXPERIMENT_KIND_TAG: EXPERIMENT_KIND}
        if experiment in EXPERIMENT_DESCRIPTIONS:
            tags[NOTE_TAG] = EXPERIMENT_DESCRIPTIONS[experiment]
        try:
            mlflow.create_experiment(experiment, artifact_location=artifact_location, tags=tags)
        except Exception:  # created concurrently by another worker
            found = mlflow.get_experiment_by_name(experiment)
            if found is None:
                raise
    if found is not None and EXPERIMENT_KIND_TAG not in found.tags:
        mlflow.MlflowClient().set_experiment_tag(found.experiment_id, EXPERIMENT_KIND_TAG, EXPERIMENT_KIND)
    mlflow.set_experiment(experiment)
    return mlflow


def model_training_url(base: str, experiment_id: str | None, run_id: str | None = None) -> str:
    """The UI address of an experiment (or one of its runs; with no experiment, the list) in
    the model-training view."""
    where = "experiments" + (f"/{experiment_id}" if experiment_id is not None else "") \
        + (f"/runs/{run_id}" if run_id else "")
    return f"{base.rstrip('/')}/#/{where}?{UI_VIEW}"


def ui_url(run_id: str | None = None, experiment: str | None = None, host: str = "http://127.0.0.1:5000") -> str:
    """The mlflow UI's address of a run (or an experiment), in its model-training view."""
    import mlflow

    if run_id is not None:
        return model_training_url(host, mlflow.get_run(run_id).info.experiment_id, run_id)
    exp = mlflow.get_experiment_by_name(experiment or "")
    return model_training_url(host, exp.experiment_id if exp is not None else None)


def ui_command(tracking_uri: str | None = None) -> str:
    """The shell command that opens this store in the mlflow UI (``dcg ui``, which starts
    ``mlflow server`` on it at port 5000 and prints the model-training addresses)."""
    uri = named_tracking_uri(tracking_uri)
    return "dcg ui" if uri == f"sqlite:///{_default_store()}" else f"dcg ui --set mlflow.tracking_uri={uri}"


# --- standard run tags -------------------------------------------------------------------

_DEFAULTS: contextvars.ContextVar[Mapping[str, Any] | None] = contextvars.ContextVar("dcg_tracking_defaults",
                                                                                     default=None)


@contextlib.contextmanager
def defaults(**values: Any) -> Iterator[None]:
    """Defaults for :func:`run`'s ``kind``, ``config``, ``overrides``, ``corpus`` and
    ``description`` inside the block (for runs started by code that does not know them)."""
    token = _DEFAULTS.set({**(_DEFAULTS.get() or {}), **{k: v for k, v in values.items() if v is not None}})
    try:
        yield
    finally:
        _DEFAULTS.reset(token)


def display_path(path: str | os.PathLike) -> str:
    p = Path(path)
    try:
        return str(p.resolve().relative_to(repo_root()))
    except (ValueError, OSError):
        return str(path)


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=repo_root(), capture_output=True, text=True, timeout=10,
                             check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


@functools.cache
def git_commit() -> tuple[str, bool] | None:
    """(HEAD's commit, whether tracked files differ from it) of the checkout, or None outside git."""
    commit = _git("rev-parse", "HEAD")
    if not commit:
        return None
    status = _git("status", "--porcelain", "--untracked-files=no")
    return commit, bool(status)


@functools.lru_cache(maxsize=32)
def _corpus_version(root: str, stamp: tuple) -> str:
    h = hashlib.sha256()
    for f in _corpus_files(Path(root)):
        h.update(str(f.relative_to(root)).encode("utf-8") + b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:12]


def _corpus_files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    files = sorted(path.glob("*.jsonl")) + sorted(path.glob("corpus.yaml"))
    files += sorted(p for p in (path / "worlds").rglob("*.y*ml") if p.is_file()) if (path / "worlds").is_dir() else []
    return files


def corpus_version(path: str | os.PathLike) -> str | None:
    """The corpus's content version: the first 12 hex digits of the sha256 of its split files,
    its manifest and its worlds (any edited example or world changes it); None if absent."""
    p = Path(path).resolve()
    if not p.exists():
        return None
    files = _corpus_files(p)
    stamp = tuple((str(f), f.stat().st_mtime_ns, f.stat().st_size) for f in files)
    return _corpus_version(str(p), stamp)


def run_tags(kind: str | None = None, *, config: str | os.PathLike | None = None,
             overrides: Sequence[str] = (), corpus: str | os.PathLike | None = None,
             corpus_hash: str | None = None) -> dict[str, str]:
    """The standard tags of a run: what it is, its config, its corpus, the code's commit and
    the process writing it (:func:`process_tags`)."""
    tags: dict[str, str] = process_tags()
    if kind:
        tags["dcg.kind"] = str(kind)
    if config:
        tags["dcg.config"] = display_path(config)
    if overrides:
        tags["dcg.config.overrides"] = " ".join(str(o) for o in overrides)[:4900]
    if corpus:
        tags["dcg.corpus"] = display_path(corpus)
        version = corpus_version(corpus)
        if version:
            tags["dcg.corpus.version"] = version
    if corpus_hash:
        tags["dcg.corpus.hash"] = str(corpus_hash)
    git = git_commit()
    if git is not None:
        tags[GIT_COMMIT_TAG] = git[0]
        tags["dcg.git.commit"] = git[0]
        tags["dcg.git.dirty"] = "true" if git[1] else "false"
    return tags


def describe(kind: str | None, tags: Mapping[str, str], what: str | None = None) -> str:
    """A run's description from its standard tags (``what``: a sentence saying what it did)."""
    parts = [what or f"dcg {kind or 'run'}."]
    if "dcg.config" in tags:
        parts.append(f"Config: {tags['dcg.config']}"
                     + (f" with {tags['dcg.config.overrides']}" if "dcg.config.overrides" in tags else "") + ".")
    if "dcg.corpus" in tags:
        parts.append(f"Corpus: {tags['dcg.corpus']}"
                     + (f" (version {tags['dcg.corpus.version']})" if "dcg.corpus.version" in tags else "") + ".")
    if "dcg.git.commit" in tags:
        parts.append(f"Code: commit {tags['dcg.git.commit'][:10]}"
                     + (" with uncommitted changes" if tags.get("dcg.git.dirty") == "true" else "") + ".")
    return " ".join(parts)


@contextlib.contextmanager
def run(experiment: str, run_name: str | None = None, tracking_uri: str | None = None,
        nested: bool = False, tags: Mapping[str, str] | None = None,
        parent_run_id: str | None = None, *, kind: str | None = None,
        config: str | os.PathLike | None = None, overrides: Iterable[str] = (),
        corpus: str | os.PathLike | None = None, description: str | None = None) -> Iterator[Any]:
    """An mlflow run; marked FAILED if the body raises, FINISHED otherwise.

    Tagged with :func:`run_tags` (``kind`` defaults to the ``command`` tag; unset
    arguments come from :func:`defaults`; explicit ``tags`` win over the standard
    ones) and described by ``description`` (default: the kind and run name) followed
    by the config, corpus and commit (:func:`describe`).
    """
    given = _DEFAULTS.get() or {}
    kind = kind or (tags or {}).get("command") or given.get("kind")
    config = config or given.get("config")
    overrides = list(overrides) or list(given.get("overrides", ()))
    corpus = corpus or given.get("corpus")
    all_tags = run_tags(kind, config=config, overrides=overrides, corpus=corpus)
    all_tags.update({k: str(v) for k, v in (tags or {}).items()})
    mlflow = setup(experiment, tracking_uri)
    what = description or given.get("description") or (f"dcg {kind or 'run'}: {run_name}." if run_name else None)
    kwargs: dict[str, Any] = {"run_name": run_name, "nested": nested, "tags": all_tags,
                              "description": describe(kind, all_tags, what)}
    if parent_run_id is not None:
        kwargs["parent_run_id"] = parent_run_id
    with mlflow.start_run(**kwargs) as active:
        yield active


# --- runs whose process is gone ----------------------------------------------------------

#: why a run was ended by someone other than its own code (``process_gone``, ``pid_reused``,
#: ``host_rebooted``, ``signal:SIGTERM``, ``signal:SIGINT``); a sentence in END_REASON_DETAIL_TAG
END_REASON_TAG = "dcg.end_reason"
END_REASON_DETAIL_TAG = "dcg.end_reason.detail"
PROCESS_TAGS = {"host": "dcg.process.host", "pid": "dcg.process.pid", "start_ticks": "dcg.process.start_ticks",
                "boot_id": "dcg.process.boot_id", "start_time": "dcg.process.start_time"}
#: the stores this process opened (closed runs of this process after a signal are looked for there)
_OPENED: list[str] = []


def process_tags(identity: processes.ProcessIdentity | None = None) -> dict[str, str]:
    """The tags that tell a later process whether this run's writer still runs."""
    p = identity or processes.current()
    values = {"host": p.host, "pid": p.pid, "start_ticks": p.start_ticks, "boot_id": p.boot_id,
              "start_time": None if p.start_time is None else f"{p.start_time:.2f}"}
    return {PROCESS_TAGS[k]: str(v) for k, v in values.items() if v is not None}


def recorded_process(tags: Mapping[str, str]) -> processes.ProcessIdentity | None:
    """The process a run's tags name, or None for a run without them (or with damaged ones)."""
    try:
        host, pid = tags[PROCESS_TAGS["host"]], int(tags[PROCESS_TAGS["pid"]])
        ticks = tags.get(PROCESS_TAGS["start_ticks"])
        start = tags.get(PROCESS_TAGS["start_time"])
        return processes.ProcessIdentity(host, pid, int(ticks) if ticks else None,
                                         tags.get(PROCESS_TAGS["boot_id"]) or None,
                                         float(start) if start else None)
    except (KeyError, ValueError):
        return None


def _runs(client: Any, filter_string: str) -> Iterator[Any]:
    """Every run of every live experiment of the client's store that matches ``filter_string``."""
    from mlflow.entities import ViewType

    ids: list[str] = []
    token = None
    while True:
        page = client.search_experiments(view_type=ViewType.ACTIVE_ONLY, max_results=1000, page_token=token)
        ids += [e.experiment_id for e in page]
        token = page.token
        if not token:
            break
    for i in range(0, len(ids), 100):
        token = None
        while True:
            page = client.search_runs(ids[i:i + 100], filter_string=filter_string, run_view_type=ViewType.ALL,
                                      max_results=1000, page_token=token)
            yield from page
            token = page.token
            if not token:
                break


def _filter_quote(value: str) -> str:
    return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"


def _end(client: Any, run: Any, reason: str, detail: str, end_ms: int | None = None) -> None:
    client.set_tag(run.info.run_id, END_REASON_TAG, reason)
    client.set_tag(run.info.run_id, END_REASON_DETAIL_TAG, detail[:4900])
    if run.info.status in ("RUNNING", "SCHEDULED") or reason.startswith("signal:"):
        client.set_terminated(run.info.run_id, status="FAILED", end_time=end_ms)


def close_orphaned_runs(echo: bool = True) -> list[str]:
    """Close as FAILED the runs of the current store left RUNNING by a process of this host that
    no longer runs (or whose pid was reused, or that ran before the host's last boot); returns
    their run ids. Runs of other hosts, and runs that do not record their process, are left alone."""
    import sys
    import time

    from mlflow.tracking import MlflowClient

    client = MlflowClient()
    me = processes.current()
    closed: list[str] = []
    found = _runs(client, f"attributes.status = 'RUNNING' and tags.`{PROCESS_TAGS['host']}` = "
                          f"{_filter_quote(me.host)}")
    for run in found:
        recorded = recorded_process(run.data.tags)
        if recorded is None:
            continue
        state = processes.liveness(recorded)
        if state in (processes.Liveness.ALIVE, processes.Liveness.UNKNOWN):
            continue
        why = {processes.Liveness.GONE: f"its process (pid {recorded.pid} on {recorded.host}) ended without "
                                        "ending the run (killed with SIGKILL, or crashed)",
               processes.Liveness.PID_REUSED: f"its process (pid {recorded.pid} on {recorded.host}) is gone; "
                                              "the pid now belongs to another process",
               processes.Liveness.REBOOTED: f"its process (pid {recorded.pid}) ran before {recorded.host} "
                                            "last booted"}[state]
        _end(client, run, state.value, f"Closed as FAILED by pid {me.pid} at "
             f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}: {why}.")
        closed.append(run.info.run_id)
        if echo:
            print(f"mlflow run {run.info.run_id} ({run.info.run_name or 'unnamed'}) was left RUNNING: {why}; "
                  "marked FAILED", file=sys.stderr)
    return closed


def close_runs_of_this_process(reason: str, detail: str, since: float) -> list[str]:
    """After a signal at unix time ``since``: every run of this process, in the stores it opened,
    that was still running then ends FAILED, tagged with ``reason`` (``signal:SIGTERM``)."""
    from mlflow.tracking import MlflowClient

    me = processes.current()
    closed: list[str] = []
    query = (f"tags.`{PROCESS_TAGS['host']}` = {_filter_quote(me.host)} and "
             f"tags.`{PROCESS_TAGS['pid']}` = '{me.pid}'")
    for uri in list(_OPENED):
        client = MlflowClient(tracking_uri=uri)
        for run in _runs(client, query):
            recorded = recorded_process(run.data.tags)
            if recorded is None or recorded.start_ticks != me.start_ticks:
                continue   # an earlier process that had this pid
            # mlflow's times are whole milliseconds, truncated: unwinding may end a run in the
            # millisecond the signal came
            since_ms = int(since * 1000)
            started, ended = run.info.start_time or 0, run.info.end_time
            running_then = run.info.status == "RUNNING" or (ended is not None and ended >= since_ms)
            if started > since_ms or not running_then:
                continue
            _end(client, run, reason, detail, end_ms=ended if run.info.status != "RUNNING" else None)
            closed.append(run.info.run_id)
    return closed


def log_config(cfg: Mapping[str, Any], name: str = "config.yaml") -> None:
    """Log the resolved config as flattened params and as a YAML artifact."""
    import mlflow
    import yaml

    flat = flatten(cfg)
    # mlflow params are limited to 6000 chars each and must be strings.
    mlflow.log_params({k: str(v)[:500] for k, v in flat.items()})
    mlflow.log_text(yaml.safe_dump(dict(cfg), sort_keys=False), name)


def log_json(obj: Any, name: str) -> None:
    import mlflow

    mlflow.log_text(json.dumps(obj, indent=2, default=str), name)


def log_dir(path: str | os.PathLike, artifact_path: str | None = None) -> None:
    import mlflow

    mlflow.log_artifacts(str(path), artifact_path=artifact_path)


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and v:
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out
