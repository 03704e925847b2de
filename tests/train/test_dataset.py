"""Training rows: merging, the factored feature matrix, its products and duplicate columns."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

import train.dataset as dataset
from dcg.model import LogLinearFactorModel
from features.featurizer import Featurizer
from train.dataset import build_training_rows, row_hashes, unique_inverse


@pytest.fixture(scope="module")
def examples(corpus):
    """The paper's examples and 60 more of the corpus (several worlds, child contexts, names)."""
    return corpus.tagged("paper") + corpus.examples[:60]


@pytest.fixture(scope="module")
def rows(corpus, examples):
    return build_training_rows(Featurizer(), examples, corpus.space)


def _row_multiset(indptr, indices, labels, weights) -> Counter:
    h = row_hashes(indptr.astype(np.int64), indices.astype(np.int64), labels.astype(np.uint64))
    out: Counter = Counter()
    for key, w in zip(h.tolist(), weights.tolist()):
        out[key] += w
    return out


def test_merged_matrix_holds_every_row_with_its_count(corpus, examples, rows):
    """Every (phrase, symbol) row built on its own, columns looked up in the merged rows'
    keys, is one of the merged rows, as often as that row's weight says."""
    f = Featurizer()
    indptr, indices, labels = [0], [], []
    for ex in examples:
        space = corpus.space(ex.world)
        gold_of: dict[int, tuple[int, ...]] = {}
        for phrase in ex.tree.postorder():
            gold = tuple(sorted(space.index[s] for s in (phrase.groundings or ())))
            gold_of[id(phrase)] = gold
            r, k = f.phrase_keys(phrase, space, tuple(gold_of[id(c)] for c in phrase.phrases))
            cols = np.searchsorted(rows.feature_keys, k)
            assert np.array_equal(rows.feature_keys[cols], k)
            order = np.lexsort((cols, r))
            r, cols = r[order], cols[order]
            counts = np.bincount(r, minlength=len(space))
            indices += cols.tolist()
            indptr += (indptr[-1] + np.cumsum(counts)).tolist()
            y = np.zeros(len(space), dtype=bool)
            y[list(gold)] = True
            labels += y.tolist()
    unmerged = _row_multiset(np.array(indptr), np.array(indices), np.array(labels), np.ones(len(labels)))
    X = rows.X
    assert np.all(X.data == 1) and X.has_sorted_indices
    assert all(np.all(np.diff(X.indices[a:b]) > 0) for a, b in zip(X.indptr[:-1], X.indptr[1:]))
    assert _row_multiset(X.indptr, X.indices, rows.y, rows.weight) == unmerged
    assert sum(unmerged.values()) == rows.n_rows == rows.weight.sum()


def test_products_are_the_matrix_products(rows):
    assert rows.rows.factored
    rng = np.random.default_rng(3)
    w = rng.normal(size=rows.n_features)
    g = rng.normal(size=rows.n_unique_rows)
    assert np.allclose(rows.rows.matvec(w), rows.X @ w, rtol=1e-12, atol=1e-10)
    assert np.allclose(rows.rows.rmatvec(g), rows.X.T @ g, rtol=1e-12, atol=1e-10)


def test_duplicate_column_groups_hold_identical_columns(rows):
    group, n_groups = rows.rows.duplicate_columns()
    assert group.shape == (rows.n_features,) and n_groups == int(group.max()) + 1 < rows.n_features
    Xc = rows.X.tocsc()
    columns = [tuple(Xc.indices[Xc.indptr[j]:Xc.indptr[j + 1]]) for j in range(Xc.shape[1])]
    first: dict[int, tuple] = {}
    for j, grp in enumerate(group.tolist()):
        assert first.setdefault(grp, columns[j]) == columns[j]
    # and identical columns are nearly all found (the T_LS ones by atom, the sparse ones by hash)
    assert n_groups <= 1.1 * len(set(columns))


def test_without_the_cell_table_the_matrix_is_the_same(corpus, examples, rows, monkeypatch):
    monkeypatch.setattr(dataset, "_MAX_TABLE_CELLS", 0)
    small = build_training_rows(Featurizer(), examples, corpus.space)
    assert not small.rows.factored
    assert np.array_equal(small.feature_keys, rows.feature_keys)
    for a, b in ((small.X.indptr, rows.X.indptr), (small.X.indices, rows.X.indices), (small.weight, rows.weight)):
        assert np.array_equal(a, b)
    w = np.random.default_rng(4).normal(size=rows.n_features)
    assert np.array_equal(small.rows.matvec(w), rows.X @ w)


@pytest.mark.parametrize("width", [12, 20])
def test_unique_inverse_is_numpy_unique(width):
    """Narrow fields take the packed sort, wide ones numpy's own unique; the answers agree."""
    rng = np.random.default_rng(width)
    n = 200_000
    keys = ((rng.integers(1, 4, n) << 60) | (rng.integers(0, 1 << width, n) << 40)
            | (rng.integers(0, 1 << width, n) << 20) | rng.integers(0, 1 << width, n)).astype(np.int64)
    keys[: n // 2] = keys[n // 2:]          # duplicates
    uniq, inverse = unique_inverse(keys)
    ref, ref_inverse = np.unique(keys, return_inverse=True)
    assert np.array_equal(uniq, ref) and np.array_equal(inverse, ref_inverse.ravel())


def test_loglinear_fit_on_the_rows_is_the_matrix_fit(rows):
    """The fit on the factored rows (duplicate columns sharing a weight) reaches scikit-learn's
    optimum on the matrix: the same scores to optimiser tolerance."""
    on_rows = LogLinearFactorModel(C=10.0).fit(rows.rows, rows.y, sample_weight=rows.weight)
    on_matrix = LogLinearFactorModel(C=10.0).fit(rows.X, rows.y, sample_weight=rows.weight)
    assert on_rows.converged_ and on_matrix.converged_
    z_rows, z_matrix = on_rows.decision_function(rows.X), on_matrix.decision_function(rows.X)
    assert np.abs(z_rows - z_matrix).max() < 1e-2 * max(1.0, np.abs(z_matrix).max())
    assert np.array_equal(z_rows > 0, z_matrix > 0)
    group, _ = rows.rows.duplicate_columns()
    # identical columns get identical weights
    high = np.full(group.max() + 1, -np.inf)
    np.maximum.at(high, group, on_rows.coef_)
    low = np.full(group.max() + 1, np.inf)
    np.minimum.at(low, group, on_rows.coef_)
    assert np.array_equal(high, low)


def test_merging_in_small_chunks_gives_the_same_rows(corpus, examples, rows):
    small = build_training_rows(Featurizer(), examples, corpus.space, chunk_keys=2_000)
    for a, b in ((small.X.indptr, rows.X.indptr), (small.X.indices, rows.X.indices), (small.y, rows.y),
                 (small.weight, rows.weight), (small.feature_keys, rows.feature_keys)):
        assert np.array_equal(a, b)
