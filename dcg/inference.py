"""Bottom-up beam search over a phrase tree (the DCG's inference, as in h2sl).

Phrases are visited children first. A *solution* of a phrase is a set of true
symbols of the space together with one kept solution of each child phrase; its
score is the joint log-probability of the subtree,

    score = sum over children of their solution's score
          + sum over symbols j of log p(phi_ij | children's sets),

with log p(true) for symbols in the set and log p(false) for the others: the
factors of Eq. 9 are independent given the children, so the subtree's
probability is their product.

For one child context the best set is {j : p_j > 0.5}; every other set costs
the sum of |logit_j| of the symbols it flips. The k best sets are therefore
the k smallest subset sums of those costs, enumerated exactly with a heap over
the k-1 cheapest flips (a set in the top k never flips a symbol outside them):
O(n + k log k) per context instead of 2^n. A phrase's child contexts differ in a few
child symbols, so their logits differ in a few symbols: only the first context is
worked out over the whole space, the others where they differ from it.

The scorer is any callable mapping (phrase index, phrase, contexts) to
log-probabilities; this module knows nothing of features or weights.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .tree import Phrase

#: For each child phrase, the rows (symbol indices) of one of its kept solutions.
Context = tuple[tuple[int, ...], ...]


class PhraseScorer(Protocol):
    def __call__(self, index: int, phrase: Phrase, contexts: Sequence[Context], /) -> np.ndarray:
        """Either log-probabilities (len(contexts), n_symbols, 2), [..., 0] false and
        [..., 1] true, or logits log p(true) - log p(false), (len(contexts), n_symbols)."""
        ...


@dataclass(frozen=True)
class Solution:
    rows: tuple[int, ...]            # true symbols of the phrase, ascending
    probabilities: tuple[float, ...]  # p(true) of each of ``rows``
    score: float                     # joint log-probability of the subtree
    local: float                     # this phrase's own log-probability
    children: tuple[int, ...]        # index into each child's beam


@dataclass(frozen=True)
class BeamResult:
    phrases: tuple[Phrase, ...]                 # post-order, root last
    solutions: tuple[Solution, ...]             # the best joint solution's choice per phrase
    root_beam: tuple[Solution, ...]             # the root's kept alternatives, best first

    @property
    def score(self) -> float:
        return self.solutions[-1].score


def _cheapest_flip_sets(costs: Sequence[float], k: int) -> list[tuple[float, tuple[int, ...]]]:
    """The k cheapest subsets (empty one first) of items with sorted non-negative ``costs``.

    Heap over subsets as index tuples: from a subset ending at i, either add
    i+1 or move its last element to i+1. Every subset is reached exactly once
    and popped in nondecreasing total cost.
    """
    out: list[tuple[float, tuple[int, ...]]] = [(0.0, ())]
    m = len(costs)
    if m == 0 or k <= 1:
        return out
    heap: list[tuple[float, tuple[int, ...]]] = [(costs[0], (0,))]
    while heap and len(out) < k:
        total, subset = heapq.heappop(heap)
        out.append((total, subset))
        i = subset[-1]
        if i + 1 < m:
            heapq.heappush(heap, (total + costs[i + 1], subset + (i + 1,)))
            heapq.heappush(heap, (total - costs[i] + costs[i + 1], subset[:-1] + (i + 1,)))
    return out


def _flip_candidates(log_true: np.ndarray, log_false: np.ndarray, k: int
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For each row (context): best mask, its log-probability, and the k-1 cheapest
    flips (symbol indices and costs, ascending)."""
    best = log_true > log_false
    base = np.where(best, log_true, log_false).sum(axis=-1)
    cost = np.abs(log_true - log_false)
    m = min(k - 1, cost.shape[-1])
    if m <= 0:
        empty = np.zeros(cost.shape[:-1] + (0,), dtype=np.int64)
        return best, base, empty, empty.astype(float)
    flat = cost.reshape(-1, cost.shape[-1])
    if m < flat.shape[1]:
        cheap = np.argpartition(flat, m - 1, axis=1)[:, :m]
    else:
        cheap = np.broadcast_to(np.arange(m), (flat.shape[0], m))
    rows = np.arange(flat.shape[0])[:, None]
    c = flat[rows, cheap]
    order = np.argsort(c, axis=1, kind="stable")
    cheap, c = cheap[rows, order], c[rows, order]
    shape = cost.shape[:-1] + (m,)
    return best, base, cheap.reshape(shape), c.reshape(shape)


def log_sigmoid_abs(z: np.ndarray) -> np.ndarray:
    """log sigmoid(|z|) = -log1p(exp(-|z|)): the log-probability of a symbol's likelier value.

    With x = exp(-|z|), -log1p(x) = -x + x^2/2 - x^3/3 + ..., and where |z| > 12 (x < 6.2e-6:
    nearly every symbol of a large h2sl space) the dropped terms are under half an ulp, so
    only the others call numpy's log1p, which is not vectorised (0.5 ms per 35,000 symbols).
    """
    x = np.exp(-np.abs(z))
    out: np.ndarray = x * (x * (0.5 - x / 3.0) - 1.0)
    near = np.flatnonzero(x > _SERIES_MAX_X)
    out.flat[near] = -np.log1p(x.flat[near])
    return out


#: log1p(x) is summed from its series below this x, |z| above this cost (see :func:`log_sigmoid_abs`).
_SERIES_MAX_X = 6.2e-6
_SERIES_MIN_COST = 12.0


def _sum_log_sigmoid(cost: np.ndarray) -> float:
    """sum over symbols of log sigmoid(|z|), from their costs |z|: the likeliest set's
    log-probability in the first context of a phrase.

    It is a constant of the phrase (every solution's score contains it, the other contexts'
    differences are added to it in float64), so its rounding moves the reported
    log-probability, not the search. Where |z| > 12 (x = exp(-|z|) < 6.2e-6) the terms are
    -x + x^2/2 (the next, x^3/3, is under 4e-11 of x), from float32 exponentials (4x faster
    than float64 here; under 4e-12 off per symbol, at most 1.4e-7 in all on 35,000 symbols)
    summed in float64; the other symbols are summed exactly.
    """
    x = np.empty(cost.shape, dtype=np.float32)
    np.negative(cost, out=x, casting="same_kind")
    np.maximum(x, -80.0, out=x)     # float32 exp(-87) is subnormal (slow); such terms are < 2e-38
    np.exp(x, out=x)
    near = np.flatnonzero(cost <= _SERIES_MIN_COST)
    x[near] = 0.0
    series = -float(x.sum(dtype=np.float64)) + 0.5 * float(np.dot(x, x))
    return series - float(np.log1p(np.exp(-cost[near])).sum())


def _cheapest(cost: np.ndarray, m: int, idx: np.ndarray | None = None) -> np.ndarray:
    """The (at most) m cheapest symbols by ``cost``, ordered by cost, equal costs by index
    (symbols with the same features tie exactly): of all symbols, or of the candidates
    ``idx`` (ascending) when given, ``cost`` then being theirs."""
    if m <= 0 or cost.size == 0:
        return np.zeros(0, dtype=np.int64)
    if cost.size > m:
        kth = np.partition(cost, m - 1)[m - 1]
        below = np.flatnonzero(cost < kth)
        pick = np.concatenate((below, np.flatnonzero(cost == kth)[:m - below.size]))
        pick = pick[np.lexsort((pick, cost[pick]))]
    else:
        pick = np.argsort(cost, kind="stable")
    return pick if idx is None else idx[pick]


def _patch(symbols: np.ndarray, changed: np.ndarray, now: np.ndarray) -> np.ndarray:
    """``symbols`` (ascending) with those in ``changed`` (ascending) replaced by ``now`` (the
    ones of ``changed`` that qualify in this context), ascending."""
    if not changed.size:
        return symbols
    at = np.searchsorted(changed, symbols)
    kept = symbols[changed[np.minimum(at, changed.size - 1)] != symbols]
    return np.sort(np.concatenate((kept, now))) if kept.size else now


@dataclass(frozen=True)
class _ContextSets:
    """What one child context's set enumeration needs: its likeliest set and the flips to try."""
    best: float            # log-probability of the likeliest set
    rows: np.ndarray       # the likeliest set: symbols with logit > 0, ascending
    flips: np.ndarray      # the cheapest symbols to flip, ascending by cost |logit|
    n_sets: int            # how many sets to enumerate


def _whole_row_sets(zk: np.ndarray, best: float, n_sets: int, margin: float, nonempty: bool) -> _ContextSets:
    """One context's :class:`_ContextSets` worked out over every symbol (logits ``zk``)."""
    rows = np.flatnonzero(zk > 0)
    empty_best = nonempty and rows.size == 0
    m = n_sets if empty_best else n_sets - 1
    cost = np.abs(zk)
    if margin == float("inf") or empty_best:
        return _ContextSets(best, rows, _cheapest(cost, m), m + 1)
    pool = np.flatnonzero(cost <= margin)
    return _ContextSets(best, rows, _cheapest(cost[pool], m, pool), m + 1)


#: Spaces up to this many symbols have each context worked out whole (see :func:`_context_sets`).
_PATCH_MIN_SYMBOLS = 4096


def _context_sets(scores: np.ndarray, n_sets: int, margin: float, nonempty: bool
                  ) -> tuple[np.ndarray, list[_ContextSets]]:
    """The logits and each context's :class:`_ContextSets` from a scorer's output (see
    :class:`PhraseScorer`): ``n_sets`` sets are enumerated per context.

    A phrase's contexts differ in a few child symbols, so over a 35,000-symbol space their
    logits differ in a few dozen symbols: context 0 is worked out over the whole space and
    every other context from it, patched where its logits differ (D_k):

        best_k = best_0 + sum over j in D_k of (log sigmoid(|z_kj|) - log sigmoid(|z_0j|))

    (the same sum as over every symbol, rounded differently; contexts with the same logits
    get the same sum, so their ties still go to the better children). A flip dearer than ``margin``
    cannot come within the margin of the best, so only cheaper ones are candidates; when
    ``nonempty`` and the likeliest set is empty, its alternatives are needed whatever they
    cost, and one more set is enumerated (the empty one is never kept).
    """
    # log-probabilities: the best sets' sums need no log-sigmoid, every context is summed whole
    dense_best = np.maximum(scores[..., 1], scores[..., 0]).sum(axis=-1) if scores.ndim == 3 else None
    z = scores[..., 1] - scores[..., 0] if scores.ndim == 3 else scores
    z0, n_ctx = z[0], z.shape[0]
    if z0.size <= _PATCH_MIN_SYMBOLS:
        # small spaces: a few operations over each whole row cost less than patching
        best = dense_best if dense_best is not None else -np.logaddexp(0.0, -np.abs(z)).sum(axis=-1)
        return z, [_whole_row_sets(z[k], float(best[k]), n_sets, margin, nonempty) for k in range(n_ctx)]
    cost0 = np.abs(z0)
    best0 = _sum_log_sigmoid(cost0) if dense_best is None else 0.0
    rows0 = np.flatnonzero(z0 > 0)
    near0 = np.flatnonzero(cost0 <= margin) if margin != float("inf") else None
    ranking0 = np.zeros(0, dtype=np.int64)    # context 0's symbols by cost, as far as needed
    out: list[_ContextSets] = []
    previous = (rows0[:0], z0[:0])
    for k in range(n_ctx):
        # row by row: each comparison stays in cache, where all rows at once did not
        d = np.flatnonzero(z[k] != z0) if k else rows0[:0]
        zd = z[k, d]
        if k and np.array_equal(d, previous[0]) and np.array_equal(zd, previous[1]):
            out.append(out[-1])      # the same logits as the context before: the same sets
            continue
        if dense_best is not None:
            best_k = float(dense_best[k])
        else:
            best_k = best0 + float((log_sigmoid_abs(zd) - log_sigmoid_abs(z0[d])).sum()) if d.size else best0
        previous = (d, zd)
        if d.size * 2 > z0.size:       # most of the row differs: it is worked out whole
            out.append(_whole_row_sets(z[k], best_k, n_sets, margin, nonempty))
            continue
        rows = _patch(rows0, d, d[zd > 0])
        empty_best = nonempty and rows.size == 0
        m = n_sets if empty_best else n_sets - 1
        if near0 is not None and not empty_best:
            pool = _patch(near0, d, d[np.abs(zd) <= margin])
        else:
            # every symbol is a candidate: the m cheapest are among the m cheapest outside D_k
            # (in context 0's order, which they keep) and the m cheapest of D_k
            length = 2 * m
            while True:
                if ranking0.size < min(length, z0.size):
                    ranking0 = _cheapest(cost0, max(length, 2 * ranking0.size))
                head = ranking0[:length]
                outside = head if not d.size else head[d[np.minimum(np.searchsorted(d, head), d.size - 1)] != head]
                if outside.size >= m or length >= z0.size:
                    break
                length *= 2
            pool = np.sort(np.concatenate((outside[:m], _cheapest(np.abs(zd), m, d))))
        flips = _cheapest(np.abs(z[k, pool]), m, pool)
        out.append(_ContextSets(best_k, rows, flips, m + 1))
    return z, out


def k_best_sets(log_true: np.ndarray, log_false: np.ndarray, k: int) -> list[tuple[np.ndarray, float]]:
    """The k most probable truth assignments of independent binary symbols.

    Returns (boolean mask of true symbols, log-probability) pairs, best first.
    A set in the top k never flips a symbol outside the k-1 cheapest flips,
    so only those are enumerated.
    """
    if k < 1:
        raise ValueError("k must be at least 1")
    best, base, cheap, cost = _flip_candidates(np.asarray(log_true, float), np.asarray(log_false, float), k)
    out = []
    for total, subset in _cheapest_flip_sets(cost.tolist(), k):
        mask = best.copy()
        mask[cheap[list(subset)]] ^= True
        out.append((mask, float(base) - total))
    return out


def _child_combinations(beams: Sequence[Sequence[Solution]], limit: int) -> list[tuple[float, tuple[int, ...]]]:
    """The ``limit`` best combinations of one solution per child, by summed score."""
    combos: list[tuple[float, tuple[int, ...]]] = [(0.0, ())]
    for beam in beams:
        merged = [(s + sol.score, ch + (j,)) for s, ch in combos for j, sol in enumerate(beam)]
        merged.sort(key=lambda t: -t[0])
        combos = merged[:limit]
    return combos


def beam_search(tree: Phrase, scorer: PhraseScorer, beam_width: int = 4,
                max_contexts: int = 16, prune_margin: float = float("inf"),
                nonempty: bool = False) -> BeamResult:
    """Ground every phrase of ``tree``; ``beam_width`` 1 is greedy inference.

    ``max_contexts`` caps the child-solution combinations scored per phrase;
    ``prune_margin`` drops kept solutions whose joint log-probability is more
    than that below the phrase's best (they would need to gain that much
    higher up to win), which saves scoring hopeless child contexts.
    ``nonempty`` keeps only non-empty sets (corpora whose every phrase grounds
    to something, as h2sl's): a phrase whose likeliest set is empty takes its
    likeliest non-empty one, however unlikely.
    """
    if beam_width < 1 or max_contexts < 1:
        raise ValueError("beam_width and max_contexts must be at least 1")
    if not prune_margin > 0:
        raise ValueError("prune_margin must be positive (inf: no pruning)")
    phrases = list(tree.postorder())
    position = {id(p): i for i, p in enumerate(phrases)}
    children = [[position[id(c)] for c in p.phrases] for p in phrases]
    beams: list[list[Solution]] = []
    for i, phrase in enumerate(phrases):
        combos = _child_combinations([beams[c] for c in children[i]], max_contexts)
        contexts = [tuple(beams[c][j].rows for c, j in zip(children[i], choice)) for _, choice in combos]
        z, sets = _context_sets(np.asarray(scorer(i, phrase, contexts), dtype=float),
                                beam_width, prune_margin, nonempty)
        # (joint score, context, counter, flip subset): only the kept ones become Solutions
        ranked: list[tuple[float, int, int, tuple[int, ...]]] = []
        for k, (child_score, _) in enumerate(combos):
            c = sets[k]
            top = child_score + c.best
            for total, subset in _cheapest_flip_sets(np.abs(z[k, c.flips]).tolist(), c.n_sets):
                ranked.append((top - total, k, len(ranked), subset))
        # Ties keep enumeration order (better children first), hence the counter.
        ranked.sort(key=lambda t: (-t[0], t[2]))
        kept: list[Solution] = []
        # nonempty skips empty sets, unless nothing else exists (an empty space)
        skip_empty = nonempty and z.shape[-1] > 0
        for score, k, _, subset in ranked:
            if len(kept) >= beam_width or (kept and score < kept[0].score - prune_margin):
                break
            c = sets[k]
            rows = c.rows.tolist()
            if subset:
                rows = sorted(set(rows) ^ {int(c.flips[j]) for j in subset})
            if skip_empty and not rows:
                continue
            p_true = 1.0 / (1.0 + np.exp(-z[k, rows]))
            kept.append(Solution(rows=tuple(rows), probabilities=tuple(p_true.tolist()),
                                 score=score, local=score - combos[k][0], children=combos[k][1]))
        beams.append(kept)
    chosen: list[Solution | None] = [None] * len(phrases)

    def assign(i: int, sol: Solution) -> None:
        chosen[i] = sol
        for c, j in zip(children[i], sol.children):
            assign(c, beams[c][j])

    assign(len(phrases) - 1, beams[-1][0])
    # assign() has filled every slot of `chosen` (the root's subtree is the whole tree)
    return BeamResult(tuple(phrases), tuple(chosen), tuple(beams[-1]))  # type: ignore[arg-type]
