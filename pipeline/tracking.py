"""mlflow tracking on embedded defaults.

Without ``MLFLOW_TRACKING_URI`` (or a config's ``mlflow.tracking_uri``), runs
go to a local SQLite store inside the checkout, ``mlruns/mlflow.db``, with
artifacts under ``mlruns/artifacts``: no server. ``mlflow ui --backend-store-uri
sqlite:///mlruns/mlflow.db`` opens it. A run whose body raises is ended with
status FAILED (mlflow's context manager does this), so a crash never leaves a
run looking finished.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from pathlib import Path
from typing import Any, Iterator, Mapping

from dcg.world import repo_root


def default_tracking_uri() -> str:
    store = repo_root() / "mlruns"
    store.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{store / 'mlflow.db'}"


def resolve_tracking_uri(configured: str | None = None) -> str:
    return os.environ.get("MLFLOW_TRACKING_URI") or configured or default_tracking_uri()


def _quiet_mlflow() -> None:
    for name in ("mlflow", "alembic", "mlflow.store.db.utils"):
        logging.getLogger(name).setLevel(logging.WARNING)


def setup(experiment: str, tracking_uri: str | None = None):
    """Point mlflow at the store and experiment; returns the mlflow module."""
    import mlflow

    _quiet_mlflow()
    uri = resolve_tracking_uri(tracking_uri)
    mlflow.set_tracking_uri(uri)
    if mlflow.get_experiment_by_name(experiment) is None:
        artifact_location = None
        if uri.startswith("sqlite:///") and "MLFLOW_TRACKING_URI" not in os.environ:
            artifact_location = (Path(uri[len("sqlite:///"):]).parent / "artifacts" / experiment).as_uri()
        try:
            mlflow.create_experiment(experiment, artifact_location=artifact_location)
        except Exception:  # created concurrently by another worker
            if mlflow.get_experiment_by_name(experiment) is None:
                raise
    mlflow.set_experiment(experiment)
    return mlflow


@contextlib.contextmanager
def run(experiment: str, run_name: str | None = None, tracking_uri: str | None = None,
        nested: bool = False, tags: Mapping[str, str] | None = None,
        parent_run_id: str | None = None) -> Iterator[Any]:
    """An mlflow run; marked FAILED if the body raises, FINISHED otherwise."""
    mlflow = setup(experiment, tracking_uri)
    kwargs: dict[str, Any] = {"run_name": run_name, "nested": nested, "tags": dict(tags or {})}
    if parent_run_id is not None:
        kwargs["parent_run_id"] = parent_run_id
    with mlflow.start_run(**kwargs) as active:
        yield active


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
