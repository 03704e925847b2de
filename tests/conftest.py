"""Shared fixtures: paths, the paper's worlds, an isolated mlflow store, the paper's 14 examples and
models trained on them (used by tests/dcg, tests/features, tests/train and the robustness tests)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = Path(__file__).resolve().parent / "fixtures"
#: The read-only reference material beside the checkout (``../shared/reference``); a user's clone
#: has none, so tests that read it skip, saying so (``DCG_REFERENCE`` points elsewhere).
REFERENCE = Path(os.environ.get("DCG_REFERENCE", ROOT.parent / "shared" / "reference"))


def reference_path(*parts: str) -> Path:
    """A file or folder of the reference material, or a skip with the reason."""
    path = REFERENCE.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"reference material {path} is not here (only beside the project's own checkout)")
    return path


@pytest.fixture(scope="session")
def reference():
    """``reference("h2sl", "example_corpus")``: a reference path, or the test skips with a reason."""
    return reference_path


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


@pytest.fixture
def dcg_logs_in_tmp(tmp_path, monkeypatch):
    """The last-resort handler's logs go to the test's folder, not ~/.cache."""
    monkeypatch.setenv("DCG_LOG_DIR", str(tmp_path / "dcg-logs"))


# --- the paper's 14 examples and models trained on them -----------------------------------------
@pytest.fixture(scope="session")
def corpus():
    from dcg.corpus import load_corpus

    return load_corpus(ROOT / "data" / "corpus" / "train.jsonl")


@pytest.fixture(scope="session")
def paper_examples(corpus):
    """The seed paper's 14 examples (tagged 'paper'; the file may hold more)."""
    examples = corpus.tagged("paper")
    assert len(examples) == 14
    return examples


@pytest.fixture(scope="session")
def paper_config():
    from train.config import load_train_config

    return load_train_config(None, ["corpus.tags=[paper]", "corpus.path=data/corpus/train.jsonl"])


@pytest.fixture(scope="session")
def trained(corpus, paper_examples, paper_config):
    """(Grounder, TrainReport) fitted on the paper examples (no parser, so tests are independent of it)."""
    from train.fit import train_grounder

    return train_grounder(paper_config, corpus, paper_examples, fit_parser=False)


@pytest.fixture(scope="session")
def grounder(trained):
    return trained[0]


@pytest.fixture(scope="session")
def tiny_model(tmp_path_factory) -> Path:
    """A model trained on the paper's 14 examples (no parser), saved once per session."""
    from dcg.corpus import load_corpus
    from train.config import load_train_config
    from train.fit import train_grounder

    # not strict: the 14 paper examples are all this needs, whatever else the file holds
    corpus = load_corpus(ROOT / "data" / "corpus" / "train.jsonl", strict=False)
    cfg = load_train_config(None, ["corpus.tags=[paper]", "corpus.path=data/corpus/train.jsonl"])
    grounder, _ = train_grounder(cfg, corpus, corpus.tagged("paper"), fit_parser=False)
    out = tmp_path_factory.mktemp("model") / "tiny"
    grounder.save(out)
    return out
