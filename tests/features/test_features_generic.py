"""The generic templates for symbols of any class (h2sl-style keyword symbols): tied child
values, value coverage, value words, containment-free kinds, and the non-empty inference."""

from __future__ import annotations

import numpy as np
import pytest

from dcg.h2sl_space import generate_space, scrape_dictionary, share_values
from dcg.inference import beam_search
from dcg.space import SymbolSpace
from dcg.symbols import Symbol, parse_symbol
from dcg.tree import parse_tree
from dcg.world import world_from_dict
from features.featurizer import Featurizer
from features.tables import object_kind
from features.templates import T_CS, T_WS
from features.vocab import unpack

C = "constraint(constraint_type=inside,payload=o0,reference={ref},reference_relation={rel})"


@pytest.fixture()
def world():
    return world_from_dict({"name": "room", "objects": [
        {"id": "o0", "type": "robot"}, {"id": "o1", "type": "box"},
        {"id": "o2", "type": "table"}, {"id": "o3", "type": "chair"}]})


@pytest.fixture()
def space(world):
    syms = [parse_symbol(C.format(ref=r, rel=rel)) for r in ("o1", "o2", "o3")
            for rel in ("na", "back", "left")]
    syms += [Symbol.make("region", rel, o) for rel in ("back", "left") for o in ("o1", "o2", "o3")]
    syms += [Symbol.make("object", o) for o in ("o1", "o2", "o3")]
    syms += [Symbol.make("spatial_relation", r) for r in ("back", "left")]
    return SymbolSpace.from_symbols(world, syms)


def atoms_by_row(f, space, phrase_text, context_syms=()):
    phrase = parse_tree(phrase_text)
    context = tuple(tuple(space.index[parse_symbol(s)] for s in child) for child in context_syms)
    rows, keys = f.phrase_keys(phrase, space, context)
    t, a, b, c = unpack(keys)
    names = f.vocab.atoms
    out = {s.text: set() for s in space.symbols}
    for r, ti, ai, bi, ci in zip(rows, t, a, b, c):
        out[space.symbols[r].text].add((int(ti), names[ai], names[bi], names[ci]))
    return out


def fires(row_atoms, template, atom):
    return any(t == template and atom in (a, c) for t, a, b, c in row_atoms)


def fires_prefix(row_atoms, template, prefix):
    return any(t == template and (a.startswith(prefix) or c.startswith(prefix)) for t, a, b, c in row_atoms)


VP = "(VP (VB walk) (PP (IN behind) (NP (DT the) (NN table))))"
TIE = "tie:region.relation>reference_relation&object>reference"


def test_tie_binds_the_relation_and_the_object_of_one_child(space):
    rows = atoms_by_row(Featurizer({"child_ties": True}), space, VP, [["region(back,o2)"]])
    assert fires(rows[C.format(ref="o2", rel="back")], T_CS, TIE)
    # one of the two values only: no tie
    assert not fires_prefix(rows[C.format(ref="o2", rel="na")], T_CS, "tie:")
    assert not fires_prefix(rows[C.format(ref="o1", rel="back")], T_CS, "tie:")
    # the child itself is "same", not a tie
    assert not fires_prefix(rows["region(back,o2)"], T_CS, "tie:")


def test_ties_switch_off(space):
    rows = atoms_by_row(Featurizer({"child_ties": False}), space, VP, [["region(back,o2)"]])
    assert not any(fires_prefix(r, T_CS, "tie:") for r in rows.values())


def test_value_cover_all_needs_every_value_from_the_children(space):
    np_ = "(NP (NP (DT the) (NN back)) (PP (IN of) (NP (DT the) (NN table))))"
    rows = atoms_by_row(Featurizer(), space, np_, [["spatial_relation(back)"], ["object(o2)"]])
    assert fires(rows["region(back,o2)"], T_CS, "vcover:all")
    assert fires(rows["region(back,o1)"], T_CS, "vcover:part")
    assert not fires(rows["region(back,o1)"], T_CS, "vcover:all")
    assert not fires(rows["region(left,o1)"], T_CS, "vcover:part")
    off = atoms_by_row(Featurizer({"value_cover": False}), space, np_,
                       [["spatial_relation(back)"], ["object(o2)"]])
    assert not any(fires_prefix(r, T_CS, "vcover:") for r in off.values())


def test_value_words_name_literal_values_not_objects(space):
    rows = atoms_by_row(Featurizer(), space, "(NP (DT the) (NN back))")
    assert fires(rows["spatial_relation(back)"], T_WS, "valword")
    assert fires(rows["region(back,o3)"], T_WS, "valword")
    assert not fires(rows["spatial_relation(left)"], T_WS, "valword")
    assert not fires(rows["object(o2)"], T_WS, "valword")
    off = atoms_by_row(Featurizer({"value_words": False}), space, "(NP (DT the) (NN back))")
    assert not fires(off["spatial_relation(back)"], T_WS, "valword")


def test_inference_rows_match_training_keys_with_the_new_groups(space):
    """The inference path builds the same tie/vcover features as the training path."""
    f = Featurizer({"child_ties": True})
    phrase = parse_tree("(NP (NP (DT the) (NN back)) (PP (IN of) (NP (DT the) (NN table))))")
    context = ((space.index[parse_symbol("spatial_relation(back)")],),
               (space.index[parse_symbol("region(back,o2)")], space.index[parse_symbol("object(o2)")]))
    rows, keys = f.phrase_keys(phrase, space, context)
    f.freeze_with(np.unique(keys))
    cols = f.index.lookup(keys)
    expected = set(zip(rows.tolist(), cols.tolist()))
    r2, c2, _ = f.phrase_rows(phrase, space, [context])
    assert set(zip(r2.tolist(), c2.tolist())) == expected
    coef = np.linspace(-1, 1, f.n_features)
    z = f.linear_logits(phrase, space, [context], coef, 0.5)[0]
    want = np.bincount(r2, weights=coef[c2], minlength=len(space)) + 0.5
    assert np.allclose(z, want)


def test_container_kind_only_in_worlds_with_containment(world):
    assert object_kind(world, "o1") == "item"      # nothing is inside anything here
    bag = world_from_dict({"name": "b", "objects": [
        {"id": "o1", "type": "box"}, {"id": "w", "type": "wrench", "in": "o1"}]})
    assert object_kind(bag, "o1") == "container"


def test_share_values_merges_overlapping_value_sets(world):
    tree = parse_tree("(NP (DT the) (NN left))")
    a = tree.with_groundings({0: (Symbol.make("spatial_relation", "near"),)})
    b = tree.with_groundings({0: (Symbol.make("region", "left", "o2"),)})
    c = tree.with_groundings({0: (Symbol.make("spatial_relation", "left"),)})
    d = scrape_dictionary([(world, a), (world, b), (world, c)])
    merged = share_values(d)
    region = merged["classes"]["region"][0]["slots"][0]
    assert region["values"] == ["left", "near"]
    assert d["classes"]["region"][0]["slots"][0]["values"] == ["left"]   # input untouched
    assert Symbol.make("region", "near", "o3") in generate_space(world, merged)


def test_nonempty_beam_never_keeps_the_empty_set():
    tree = parse_tree("(NP (DT the) (NN thing))")

    def scorer(i, phrase, contexts):
        return np.full((len(contexts), 3), -20.0) + np.array([0.0, 3.0, 0.0])

    assert beam_search(tree, scorer).solutions[-1].rows == ()
    result = beam_search(tree, scorer, nonempty=True, prune_margin=5.0)
    assert result.solutions[-1].rows == (1,)
    assert all(s.rows for s in result.root_beam)
    greedy = beam_search(tree, scorer, beam_width=1, nonempty=True)
    assert greedy.solutions[-1].rows == (1,)


def test_version_1_feature_state_loads_with_the_new_groups_off():
    f = Featurizer()
    f.freeze_with(np.zeros(0, dtype=np.int64))
    meta, arrays = f.to_state()
    assert meta["version"] == 4
    newer = ("child_ties", "value_cover", "value_words", "word_classes", "selection", "containers",
             "numbers", "colours")
    old = dict(meta, version=1, groups={k: v for k, v in meta["groups"].items() if k not in newer})
    g = Featurizer.from_state(old, arrays)
    assert not any(g.groups[k] for k in newer)
    v3 = dict(meta, version=3, groups={k: v for k, v in meta["groups"].items() if k not in newer[4:]})
    assert not any(Featurizer.from_state(v3, arrays).groups[k] for k in newer[4:])
    assert Featurizer.from_state(meta, arrays).groups["value_cover"]


def test_nonempty_auto_follows_the_training_corpus(trained, tmp_path):
    from train.grounder import Grounder

    grounder, _ = trained
    examples_have_empty = False      # the paper's 14 examples: every phrase grounds to something
    assert grounder.nonempty is not examples_have_empty
    grounder.save(tmp_path / "m")
    assert Grounder.load(tmp_path / "m").nonempty == grounder.nonempty
