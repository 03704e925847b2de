"""Fixtures for the grounding tests: the paper's 14 examples and a model trained on them."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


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
