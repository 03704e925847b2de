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


def _dense_context_sets(z, n_sets, margin, nonempty):
    """Each context worked out over the whole space, as the beam search did before patching."""
    out = []
    for zk in z:
        cost = np.abs(zk)
        rows = np.flatnonzero(zk > 0)
        empty_best = nonempty and rows.size == 0
        m = n_sets if empty_best else n_sets - 1
        pool = np.arange(zk.size) if empty_best else np.flatnonzero(cost <= margin)
        flips = pool[np.lexsort((pool, cost[pool]))][:m]
        out.append((float(-np.logaddexp(0.0, -cost).sum()), rows, flips, m + 1))
    return out


@pytest.mark.parametrize("patched", [True, False])
@pytest.mark.parametrize("seed", range(40))
def test_patched_contexts_equal_each_context_worked_out_whole(seed, patched, monkeypatch):
    """Contexts that share most logits with the first (as a phrase's child contexts do) get the
    same sets, flips and best log-probability as when each is worked out over every symbol;
    tied costs go to the lower index. ``patched``: the large spaces' path, on small ones."""
    from dcg import inference
    from dcg.inference import _context_sets

    if patched:
        monkeypatch.setattr(inference, "_PATCH_MIN_SYMBOLS", 0)
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    n_ctx = int(rng.integers(1, 9))
    z0 = np.round(rng.normal(-15, 12, n))     # rounded: exact ties, as same-feature symbols have
    z = np.tile(z0, (n_ctx, 1))
    for k in range(1, n_ctx):
        changed = rng.integers(0, n, int(rng.choice([0, 3, n // 2, n])))
        z[k, changed] = np.round(rng.normal(-3, 6, changed.size))
    if n_ctx > 2 and seed % 3 == 0:
        z[2] = z[1]                            # a context with the same logits as the one before
    margin = float(rng.choice([2.0, 5.0, np.inf]))
    nonempty = bool(seed % 2)
    width = int(rng.integers(1, 6))
    two_d = seed % 4 != 3
    scores = z if two_d else np.stack([-np.logaddexp(0.0, z), -np.logaddexp(0.0, -z)], axis=-1)
    logits, got = _context_sets(scores, width, margin, nonempty)
    assert np.allclose(logits, z, rtol=0, atol=1e-9)
    for g, (best, rows, flips, n_sets) in zip(got, _dense_context_sets(z, width, margin, nonempty), strict=True):
        assert np.isclose(g.best, best, rtol=0, atol=1e-9)
        assert g.rows.tolist() == rows.tolist()
        assert g.flips.tolist() == flips.tolist()
        assert g.n_sets == n_sets


def test_log_sigmoid_sums_are_accurate_over_the_whole_range():
    from dcg.inference import _sum_log_sigmoid, log_sigmoid_abs

    cost = np.concatenate([np.linspace(0, 40, 4001), [60.0, 100.0, 800.0, np.inf]])
    exact = -np.logaddexp(0.0, -cost)
    assert np.allclose(log_sigmoid_abs(cost), exact, rtol=1e-15, atol=0)
    assert np.allclose(log_sigmoid_abs(-cost), exact, rtol=1e-15, atol=0)
    assert abs(_sum_log_sigmoid(cost) - exact.sum()) < 1e-10
    assert _sum_log_sigmoid(np.zeros(0)) == 0.0
    # the float32 tail's worst case: every symbol just past the series' threshold
    tail = np.full(35_000, 12.001)
    assert abs(_sum_log_sigmoid(tail) + np.logaddexp(0.0, -tail).sum()) < 1.4e-7
