import pytest


@pytest.fixture(scope="module")
def _module_mlflow_store(tmp_path_factory):
    return tmp_path_factory.mktemp("mlruns") / "mlflow.db"


@pytest.fixture
def module_mlflow_store(_module_mlflow_store, monkeypatch):
    """One throwaway store per test module (instead of conftest's per-test one: creating a
    sqlite store takes seconds); never the checkout's. Use with
    ``pytestmark = pytest.mark.usefixtures("module_mlflow_store")``."""
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{_module_mlflow_store}")
