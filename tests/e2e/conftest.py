import pytest


@pytest.fixture(scope="session")
def paper_model(tmp_path_factory):
    """A grounder trained on the paper's 14 examples (under a second), saved to a model dir."""
    from train.config import load_train_config
    from train.fit import train_grounder

    cfg = load_train_config(None, ["corpus.tags=[paper]"])
    grounder, _ = train_grounder(cfg)
    d = tmp_path_factory.mktemp("model") / "paper"
    grounder.save(d)
    return d


@pytest.fixture(scope="session")
def corpus_model(tmp_path_factory):
    """A grounder trained on the corpus's train split (a few seconds)."""
    from train.config import load_train_config
    from train.fit import train_grounder

    grounder, _ = train_grounder(load_train_config(None))
    d = tmp_path_factory.mktemp("model") / "train"
    grounder.save(d)
    return d
