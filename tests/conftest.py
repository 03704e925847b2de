"""Shared fixtures: paths, the paper's worlds, and an isolated mlflow store."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = Path(__file__).resolve().parent / "fixtures"
SHARED = ROOT.parent / "shared"


@pytest.fixture(autouse=True)
def _isolated_mlflow(tmp_path_factory, monkeypatch):
    """Every test logs to its own throwaway sqlite store, never the checkout's."""
    store = tmp_path_factory.mktemp("mlruns")
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{store / 'mlflow.db'}")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def paper_full():
    from dcg.world import load_world

    return load_world(ROOT / "configs" / "worlds" / "paper_full.yaml")


@pytest.fixture(scope="session")
def paper_partial():
    from dcg.world import load_world

    return load_world(ROOT / "configs" / "worlds" / "paper_partial.yaml")


@pytest.fixture(scope="session")
def iss_world():
    from dcg.world import load_world

    return load_world(ROOT / "configs" / "worlds" / "iss.yaml")
