"""The neural factor model (train/neural.py): accuracy, determinism, model files, CLI, torch stays lazy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from dcg.corpus import load_corpus  # noqa: E402
from dcg.errors import ConfigError, ModelError  # noqa: E402
from dcg.model import load_model, make_model, model_kinds, save_model  # noqa: E402
from train import Grounder  # noqa: E402
from train.config import load_train_config  # noqa: E402
from train.fit import select_examples, train_grounder, training_accuracy  # noqa: E402
from train.neural import NeuralFactorModel, validation_rows  # noqa: E402

pytestmark = pytest.mark.neural

ROOT = Path(__file__).resolve().parents[2]
NEURAL_CONFIG = ROOT / "configs" / "neural.yaml"
# Small and quick on the 14 paper examples (1,386 distinct rows): more, smaller batches.
QUICK = ["corpus.tags=[paper]", "model.neural.batch_size=64", "model.neural.epochs=20",
         "model.neural.hidden=[32]"]


@pytest.fixture(scope="module")
def corpus():
    return load_corpus(ROOT / "data" / "corpus")


@pytest.fixture(scope="module")
def paper(corpus):
    cfg = load_train_config(NEURAL_CONFIG, QUICK)
    examples = select_examples(corpus, cfg["corpus"]["train_splits"], cfg["corpus"], cfg["seed"])
    assert len(examples) == 14
    return cfg, examples


@pytest.fixture(scope="module")
def trained(corpus, paper):
    cfg, examples = paper
    grounder, report = train_grounder(cfg, corpus, examples, fit_parser=False)
    return grounder, report


def _root_sets(grounder, examples):
    return [tuple(s.text for s in grounder.ground_tree(e.tree, e.world, e.utterance).root) for e in examples]


def test_registered_and_configurable():
    assert "neural" in model_kinds()
    cfg = load_train_config(NEURAL_CONFIG)
    assert cfg["model"]["kind"] == "neural" and cfg["model"]["neural"]["hidden"] == [64]
    model = make_model("neural", cfg["model"], seed=3)
    assert isinstance(model, NeuralFactorModel) and model.seed == 3
    with pytest.raises(ConfigError, match="hidden"):
        make_model("neural", {"neural": {"hidden": [0]}}, 0)
    with pytest.raises(ConfigError, match="dropout"):
        make_model("neural", {"neural": {"dropout": 1.5}}, 0)
    with pytest.raises(ConfigError, match="unknown"):
        load_train_config(NEURAL_CONFIG, ["model.neural.hiden=[8]"])


def test_paper_examples_root_accuracy(trained, paper, corpus):
    grounder, report = trained
    cfg, examples = paper
    assert grounder.model.kind == "neural" and report.n_examples == 14
    acc, n = training_accuracy(grounder, examples, 100, 0)
    # The log-linear factor reaches 14/14 on these; the neural one must too.
    assert n == 14 and acc == 1.0
    probs = grounder.model.predict_proba(grounder.featurizer.phrase_matrix(
        examples[0].tree, corpus.space(examples[0].world), [()] * 1))
    assert np.all((probs >= 0) & (probs <= 1))


def test_fast_path_equals_matrix_path(trained, paper, corpus):
    grounder, _ = trained
    _, examples = paper
    f, m = grounder.featurizer, grounder.model
    e = examples[3]
    space = corpus.space(e.world)
    for phrase in e.tree.postorder():
        contexts = [tuple(() for _ in phrase.phrases)] * 2
        rows, cols, n_rows = f.phrase_rows(phrase, space, contexts)
        fast = m.log_proba_rows(rows, cols, n_rows)
        slow = m.log_proba(f.phrase_matrix(phrase, space, contexts))
        np.testing.assert_allclose(fast, slow, rtol=1e-6, atol=1e-6)


def test_deterministic_training(trained, paper, corpus):
    """Same seed -> bit-identical weights and predictions; another seed -> other weights."""
    cfg, examples = paper
    a, _ = trained
    b, _ = train_grounder(cfg, corpus, examples, fit_parser=False)
    sa, sb = a.model.net.state_dict(), b.model.net.state_dict()
    assert sa.keys() == sb.keys()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert a.model.history_ == b.model.history_
    assert _root_sets(a, examples) == _root_sets(b, examples)
    # The global torch state is left as it was.
    assert not torch.are_deterministic_algorithms_enabled()


def test_other_seed_differs(paper, corpus):
    cfg, examples = paper
    cfg = load_train_config(NEURAL_CONFIG, QUICK + ["seed=1", "model.neural.epochs=1"])
    g1, _ = train_grounder(cfg, corpus, examples, fit_parser=False)
    cfg0 = load_train_config(NEURAL_CONFIG, QUICK + ["model.neural.epochs=1"])
    g0, _ = train_grounder(cfg0, corpus, examples, fit_parser=False)
    assert not torch.equal(g0.model.net.state_dict()["embed.weight"], g1.model.net.state_dict()["embed.weight"])


def test_save_load_round_trip(trained, paper, corpus, tmp_path):
    grounder, _ = trained
    _, examples = paper
    grounder.save(tmp_path / "m")
    files = sorted(p.name for p in (tmp_path / "m").iterdir())
    assert {"neural.pt", "neural.json", "factor.json", "model.json", "features.npz"} <= set(files)
    # The weights file is a plain state_dict: loadable with weights_only=True.
    state = torch.load(tmp_path / "m" / "neural.pt", weights_only=True)
    assert "embed.weight" in state
    loaded = Grounder.load(tmp_path / "m")
    assert loaded.model.kind == "neural"
    for e in examples:
        for space in (corpus.space(e.world),):
            grounder.use_space(e.world, space)
            loaded.use_space(e.world, space)
        ga = grounder.ground_tree(e.tree, e.world, e.utterance)
        gb = loaded.ground_tree(e.tree, e.world, e.utterance)
        assert ga.root == gb.root and ga.tree.to_string() == gb.tree.to_string()
        assert ga.score == gb.score
        assert [p.probabilities for p in ga.phrases] == [p.probabilities for p in gb.phrases]


def test_damaged_weights(trained, tmp_path):
    grounder, _ = trained
    save_model(grounder.model, tmp_path / "f")
    (tmp_path / "f" / "neural.pt").write_bytes(b"not a torch file")
    with pytest.raises(ModelError, match="neural model's weights"):
        load_model(tmp_path / "f")


def test_explicit_validation_rows(paper, corpus):
    """A dev split in the frozen featurizer's columns can drive early stopping."""
    from features.featurizer import Featurizer
    from train.dataset import build_training_rows

    cfg, examples = paper
    f = Featurizer(cfg["features"]["groups"])
    rows = build_training_rows(f, examples[:10], corpus.space)
    f.freeze_with(rows.feature_keys)
    Xv, yv, wv = validation_rows(f, examples[10:], corpus.space)
    assert Xv.shape[1] == f.n_features == rows.X.shape[1] and yv.size == wv.size == Xv.shape[0]
    model = make_model("neural", {**cfg["model"], "neural": {**cfg["model"]["neural"], "epochs": 2}}, 0)
    model.fit(rows.X, rows.y, rows.weight, validation=(Xv, yv, wv))
    assert len(model.history_) == 2 and "val_error" in model.history_[0]
    assert model.log_proba(Xv).shape == (Xv.shape[0], 2)


@pytest.mark.parametrize("options", [{"refit": True, "epochs": 3}, {"monitor": "loss", "epochs": 3, "patience": 1},
                                     {"validation_fraction": 0.0, "epochs": 2, "wide": False, "hidden": [8, 4],
                                      "feature_dropout": 0.2}])
def test_training_variants(paper, corpus, options):
    from features.featurizer import Featurizer
    from train.dataset import build_training_rows

    cfg, examples = paper
    rows = build_training_rows(Featurizer(cfg["features"]["groups"]), examples, corpus.space)
    model = make_model("neural", {**cfg["model"], "neural": {**cfg["model"]["neural"], **options}}, 0)
    model.fit(rows.X, rows.y, rows.weight)
    assert 1 <= model.n_iter_ <= options["epochs"] and len(model.history_) <= options["epochs"]
    assert ("val_loss" in model.history_[0]) == (options.get("validation_fraction", 0.1) > 0)
    p = model.predict_proba(rows.X)
    assert p.shape == (rows.X.shape[0],) and np.all(np.isfinite(p))


def test_cli_train_evaluate_ground(tmp_path, capsys):
    from pipeline.cli import main

    out = tmp_path / "neural-model"
    argv = ["train", str(NEURAL_CONFIG), "--quiet", "--set", f"output_dir={out}"]
    for o in QUICK + ["model.neural.epochs=3"]:
        argv += ["--set", o]
    assert main(argv) == 0     # logs to the test's own mlflow store (conftest)
    assert capsys.readouterr().out.strip() == str(out)
    doc = json.loads((out / "model.json").read_text())
    assert doc["factor_kind"] == "neural" and 0.0 <= doc["metadata"]["train_root_accuracy"] <= 1.0
    assert doc["config"]["model"]["neural"]["hidden"] == [32]
    assert doc["metadata"]["training"]["optimizer_iterations"] == 3
    assert main(["evaluate", "--model", str(out), "--split", "train", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n"] == 14 and summary["root_accuracy"]["n"] == 14
    assert main(["ground", "--model", str(out), "--world", "paper_full", "--json",
                 "--tree", "(VP (VB go) (PP (TO to) (NP (DT the) (NN jem))))"]) == 0
    g = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert "symbols" in g and "latency_ms" in g


def _run(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


def test_loglinear_path_never_imports_torch(tmp_path):
    r = _run(f"""
        import sys
        import train, dcg.model, features
        from dcg.corpus import load_corpus
        from train import Grounder
        from train.config import load_train_config
        from train.fit import select_examples, train_grounder
        cfg = load_train_config(None, ["corpus.tags=[paper]"])
        corpus = load_corpus("data/corpus")
        ex = select_examples(corpus, ["train"], cfg["corpus"], 0)
        g, _ = train_grounder(cfg, corpus, ex, fit_parser=False)
        g.save({str(tmp_path / 'll')!r})
        g2 = Grounder.load({str(tmp_path / 'll')!r})
        g2.ground_tree(ex[0].tree, ex[0].world)
        assert "neural" in dcg.model.model_kinds()
        assert "torch" not in sys.modules, "the log-linear path imported torch"
        print("ok")
    """)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().endswith("ok")


def test_without_torch_clear_errors(trained, tmp_path):
    grounder, _ = trained
    grounder.save(tmp_path / "m")
    r = _run(f"""
        import importlib.abc, sys

        class NoTorch(importlib.abc.MetaPathFinder):      # as if torch were not installed
            def find_spec(self, name, path=None, target=None):
                if name == "torch" or name.startswith("torch."):
                    raise ModuleNotFoundError("No module named 'torch'", name="torch")
                return None

        sys.meta_path.insert(0, NoTorch())
        from dcg.errors import ConfigError, ModelError
        from dcg.model import make_model
        from train import Grounder
        try:
            Grounder.load({str(tmp_path / 'm')!r})
        except ModelError as e:
            print("load:", e)
        try:
            make_model("neural", {{}}, 0)
        except ConfigError as e:
            print("make:", e)
    """)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert any(l.startswith("load:") and "pip install .[neural]" in l for l in lines), r.stdout
    assert any(l.startswith("make:") and "pip install .[neural]" in l for l in lines), r.stdout
