"""Training on the paper corpus, determinism, model files and the Grounder API."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dcg.errors import DCGError, ModelError
from dcg.symbols import parse_symbol
from dcg.tree import parse_tree
from dcg.world import resolve_world, world_from_dict
from train import Grounder, Grounding
from train.dataset import build_training_rows
from train.fit import train_grounder
from features.featurizer import Featurizer


def test_reaches_100_percent_on_the_paper_examples(grounder, paper_examples):
    for ex in paper_examples:
        g = grounder.ground_tree(ex.tree, ex.world, ex.utterance)
        assert g.root == ex.tree.groundings, ex.id
        assert [p.groundings for p in g.tree.postorder()] == [p.groundings for p in ex.tree.postorder()], ex.id
        assert g.kind in ("action", "declarative", "concept")
        assert isinstance(g, Grounding) and g.latency_ms > 0
        assert all(0.5 < p <= 1 for ph in g.phrases for p in ph.probabilities)


def test_kinds_of_the_paper_examples(grounder, paper_examples):
    kinds = {ex.id: grounder.ground_tree(ex.tree, ex.world).kind for ex in paper_examples}
    assert kinds["paper-01"] == "action"
    assert kinds["paper-09"] == "declarative"
    assert kinds["paper-07"] == "concept"


def test_training_is_deterministic(corpus, paper_examples, paper_config, trained):
    again, report = train_grounder(paper_config, corpus, paper_examples, fit_parser=False)
    first, first_report = trained
    assert report.corpus_hash == first_report.corpus_hash
    assert np.array_equal(again.featurizer.index.keys, first.featurizer.index.keys)
    assert np.array_equal(again.model.coef_, first.model.coef_)


def test_duplicate_rows_are_merged_with_their_counts(corpus, paper_examples):
    rows = build_training_rows(Featurizer(), paper_examples, corpus.space)
    assert rows.n_unique_rows < rows.n_rows
    assert rows.weight.sum() == rows.n_rows
    positives = sum(len(p.groundings) for e in paper_examples for p in e.tree.postorder())
    assert rows.weight[rows.y].sum() == positives


def test_names_unseen_in_training_still_ground(grounder, paper_full):
    d = paper_full.to_dict()
    for o in d["objects"]:
        if o["id"] == "columbus":
            o["id"], o["names"] = "esprit", ["esprit", "esprit module"]
    d["connections"] = [["jem", "harmony"], ["harmony", "esprit"]]
    world = world_from_dict(d)
    tree = parse_tree("(VP (VB go) (PP (TO to) (NP (DT the) (NN esprit) (NN capsule))))")
    g = grounder.ground_tree(tree, world)
    assert g.kind == "action" and g.root == (parse_symbol("action(navigate,esprit)"),)


def test_save_load_round_trip_gives_identical_predictions(grounder, paper_examples, tmp_path):
    grounder.save(tmp_path / "m")
    loaded = Grounder.load(tmp_path / "m")
    assert loaded.beam_width == grounder.beam_width
    for ex in paper_examples:
        a = grounder.ground_tree(ex.tree, ex.world)
        b = loaded.ground_tree(ex.tree, ex.world)
        assert a.tree == b.tree and a.score == b.score
        assert [p.probabilities for p in a.phrases] == [p.probabilities for p in b.phrases]
    doc = json.loads((tmp_path / "m" / "model.json").read_text())
    assert doc["format"] == "dcg-grounder" and doc["format_version"] == 1
    assert len(doc["metadata"]["corpus_hash"]) == 64
    assert doc["config"]["model"]["kind"] == "loglinear"
    # overwriting is atomic and leaves no temporary directories behind
    grounder.save(tmp_path / "m")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m"]


def _saved(grounder, tmp_path):
    d = tmp_path / "m"
    grounder.save(d)
    return d


def test_damaged_weights_are_a_model_error(grounder, tmp_path):
    d = _saved(grounder, tmp_path)
    data = bytearray((d / "weights.npz").read_bytes())
    data[len(data) // 2] ^= 0xFF
    (d / "weights.npz").write_bytes(bytes(data))
    with pytest.raises(ModelError, match="damaged"):
        Grounder.load(d)


def test_missing_and_broken_model_files_are_model_errors(grounder, tmp_path):
    with pytest.raises(ModelError, match="no model here"):
        Grounder.load(tmp_path / "nothing")
    d = _saved(grounder, tmp_path)
    (d / "features.npz").unlink()
    with pytest.raises(ModelError, match="missing"):
        Grounder.load(d)
    d = _saved(grounder, tmp_path)
    (d / "model.json").write_text("{not json")
    with pytest.raises(ModelError, match="damaged"):
        Grounder.load(d)


def test_incompatible_format_version_is_a_model_error(grounder, tmp_path):
    d = _saved(grounder, tmp_path)
    doc = json.loads((d / "model.json").read_text())
    doc["format_version"] = 99
    (d / "model.json").write_text(json.dumps(doc))
    with pytest.raises(ModelError, match="version 99"):
        Grounder.load(d)
    doc["format_version"], doc["format"] = 1, "something-else"
    (d / "model.json").write_text(json.dumps(doc))
    with pytest.raises(ModelError, match="not a DCG grounder"):
        Grounder.load(d)


def test_refuses_to_overwrite_a_directory_that_is_not_a_model(grounder, tmp_path):
    (tmp_path / "precious").mkdir()
    (tmp_path / "precious" / "thesis.tex").write_text("...")
    with pytest.raises(ModelError, match="refusing"):
        grounder.save(tmp_path / "precious")
    assert (tmp_path / "precious" / "thesis.tex").exists()


def test_bad_text_gets_unknown_not_an_exception(grounder, paper_full):
    for text in ("", "   ", "?!"):
        g = grounder.ground(text, paper_full)
        assert g.kind == "unknown" and g.reason == "empty utterance" and g.root == ()
    g = grounder.ground("florp blarg zzz", paper_full)
    assert g.kind == "unknown" and "seen in training" in g.reason


def test_ground_without_a_parser_says_so(grounder, paper_full):
    if grounder.parser is not None:
        pytest.skip("this grounder has a parser")
    parsing = grounder.parsing
    grounder.parsing = "pcfg"
    try:
        with pytest.raises(DCGError, match="no parser"):
            grounder.ground("go to the jem capsule", paper_full)
    finally:
        grounder.parsing = parsing
    # the world-aware chunk parser needs no trained parser
    grounder.parsing = "chunk"
    try:
        assert grounder.ground("go to the jem capsule", paper_full).tree.label == "VP"
    finally:
        grounder.parsing = parsing


def test_bigger_world_grounds_the_same_command(grounder):
    iss = resolve_world("iss")
    tree = parse_tree("(VP (VB go) (PP (TO to) (NP (DT the) (NN columbus) (NN capsule))))")
    g = grounder.ground_tree(tree, iss)
    assert g.root == (parse_symbol("action(navigate,columbus)"),)


def test_fast_linear_scoring_equals_the_feature_matrix_path(grounder, paper_examples):
    """The factored linear scorer and the generic matrix path (a neural model's) agree."""
    try:
        for ex in paper_examples:
            grounder.fast_linear = True
            a = grounder.ground_tree(ex.tree, ex.world)
            grounder.fast_linear = False
            b = grounder.ground_tree(ex.tree, ex.world)
            assert a.tree == b.tree
            assert np.isclose(a.score, b.score, rtol=0, atol=1e-9)
            assert np.allclose([p for ph in a.phrases for p in ph.probabilities],
                               [p for ph in b.phrases for p in ph.probabilities], rtol=0, atol=1e-12)
    finally:
        grounder.fast_linear = True


def test_featurizer_linear_logits_match_matrix_product(grounder, corpus, paper_examples):
    f = grounder.featurizer
    coef, b = grounder.model.linear_weights()
    for ex in paper_examples:
        space = corpus.space(ex.world)
        sets: dict[int, tuple[int, ...]] = {}
        for p in ex.tree.postorder():
            sets[id(p)] = tuple(sorted(space.index[s] for s in p.groundings))
            contexts = [tuple(sets[id(c)] for c in p.phrases), tuple(() for _ in p.phrases)]
            z = f.linear_logits(p, space, contexts, coef, b)
            X = f.phrase_matrix(p, space, contexts)
            assert np.allclose(z.ravel(), X @ coef + b, rtol=0, atol=1e-9)
