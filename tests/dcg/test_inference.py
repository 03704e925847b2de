"""k-best set enumeration and the beam search."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dcg.inference import beam_search, k_best_sets
from dcg.tree import parse_tree


def brute_force(lt, lf, k):
    scored = []
    for bits in itertools.product([False, True], repeat=len(lt)):
        mask = np.array(bits, dtype=bool)
        scored.append(float(np.where(mask, lt, lf).sum()))
    return sorted(scored, reverse=True)[:k]


@pytest.mark.parametrize("seed", range(30))
def test_k_best_sets_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    k = int(rng.integers(1, 12))
    p = rng.uniform(0.01, 0.99, size=n)
    lt, lf = np.log(p), np.log1p(-p)
    got = k_best_sets(lt, lf, k)
    assert len(got) == min(k, 2 ** n)
    assert np.allclose([s for _, s in got], brute_force(lt, lf, k))
    for mask, score in got:   # each score is the mask's own log-probability
        assert np.isclose(np.where(mask, lt, lf).sum(), score)
    assert len({m.tobytes() for m, _ in got}) == len(got)   # distinct sets
    assert np.array_equal(got[0][0], p > 0.5)


def test_k_best_sets_validates_k():
    with pytest.raises(ValueError):
        k_best_sets(np.zeros(2), np.zeros(2), 0)


TREE = parse_tree("(VP (VB go) (NP (NN it)))")


def _scorer(calls):
    """Child (NP): p(symbol 0) = 0.6. Parent (VP): confident only when the child's set is empty."""
    def scorer(i, phrase, contexts):
        calls.append((phrase.label, list(contexts)))
        out = []
        for ctx in contexts:
            if phrase.label == "NP":
                p = np.array([0.6, 0.1])
            elif ctx[0] == ():
                p = np.array([0.01, 0.99])
            else:
                p = np.array([0.5, 0.5])
            out.append(np.stack([np.log1p(-p), np.log(p)], axis=1))
        return np.array(out)
    return scorer


def test_beam_changes_the_answer_against_greedy():
    greedy = beam_search(TREE, _scorer([]), beam_width=1)
    beam = beam_search(TREE, _scorer([]), beam_width=4)
    np_greedy, vp_greedy = greedy.solutions
    np_beam, vp_beam = beam.solutions
    assert np_greedy.rows == (0,) and vp_greedy.rows == ()
    # the beam keeps the child's second-best set {} and the parent is then sure of symbol 1
    assert np_beam.rows == () and vp_beam.rows == (1,)
    assert beam.score > greedy.score
    expected = np.log(0.4) + np.log(0.9) + np.log(0.99) + np.log(0.99)
    assert np.isclose(beam.score, expected)
    assert np.isclose(vp_beam.probabilities[0], 0.99)


def test_beam_scores_each_kept_child_solution_as_a_context():
    calls = []
    beam_search(TREE, _scorer(calls), beam_width=3)
    (np_label, np_ctx), (vp_label, vp_ctx) = calls
    assert np_label == "NP" and np_ctx == [()]
    assert vp_label == "VP" and len(vp_ctx) == 3
    assert vp_ctx[0] == ((0,),) and ((),) in vp_ctx


def test_prune_margin_drops_hopeless_alternatives():
    calls = []
    beam_search(TREE, _scorer(calls), beam_width=4, prune_margin=0.5)
    # NP's second set {} is log(.4/.6) = 0.41 nats worse: kept; {0, 1} is 2.2 nats worse: pruned
    assert len(calls[1][1]) == 2
    with pytest.raises(ValueError):
        beam_search(TREE, _scorer([]), prune_margin=0)
    with pytest.raises(ValueError):
        beam_search(TREE, _scorer([]), beam_width=0)


def test_grounder_beam_width_one_is_greedy(grounder, paper_examples):
    ex = paper_examples[11]   # get the drill to the left of the laptop
    old = grounder.beam_width
    try:
        grounder.beam_width = 1
        g1 = grounder.ground_tree(ex.tree, ex.world)
        grounder.beam_width = 4
        g4 = grounder.ground_tree(ex.tree, ex.world)
    finally:
        grounder.beam_width = old
    assert g4.score >= g1.score - 1e-9
    assert g4.root == ex.tree.groundings
