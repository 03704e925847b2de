"""Training rows of the DCG factor: every (annotated phrase, symbol of its space) pair.

For each phrase of each training tree, every symbol of the example's world
space is one example: true when it is in the phrase's annotated grounding set,
false otherwise, with the annotated children's sets as context (as in the DCG
and h2sl). Most rows repeat exactly (the same phrase over the same kind of
world), so identical (feature row, label) pairs are merged into one row whose
weight is their count: the weighted log-likelihood is the same function, and
a 10,000-example corpus fits in memory and trains in seconds.

Merging works on the featurizer's factored rows (:meth:`Featurizer.phrase_parts`):
a row's T_LS features are fixed by the phrase's language-atom tuple and the
row's symbol-atom signature, so most rows (those without world-name or child
features) are identified exactly by (language id, signature id, label) packed
in one int64; the few others add a 64-bit multiset hash of their sparse keys
(the sum of a splitmix64 mix of each key). No T_LS key is built before
merging, and the feature columns are fixed once, after it.

After merging, the T_LS part stays factored (:class:`FactoredRows`): its columns are
the (language atom, signature atom) cells that occur, numbered in key order from the
distinct (language, signature) pairs, and the log-linear fit computes X @ w and
X.T @ g from the factors (a few thousand languages and a few hundred signatures)
instead of the tens of T_LS entries of every row; the CSR matrix (``TrainingRows.X``,
for the other model kinds) is written straight in CSR order when asked for. On the
4,875-example corpus (measured side by side near idle) this took featurising from
30 s to 13 s, the fit from 28 s to 13 s and the peak memory from 6.7 GB to 1.8 GB
(the matrix has 83 million entries, three quarters of them T_LS), with the same
weights to 1e-8.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from dcg.corpus import Example
from dcg.space import SymbolSpace
from dcg.world import World
from features.featurizer import Featurizer

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64 finaliser, vectorised (uint64 arithmetic wraps)."""
    z = x.astype(np.uint64) + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def row_hashes(indptr: np.ndarray, keys: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """One uint64 per CSR row, equal for rows with the same key multiset and label."""
    n = indptr.size - 1
    sums = np.zeros(n, dtype=np.uint64)
    nonempty = np.flatnonzero(indptr[1:] > indptr[:-1])
    if nonempty.size:
        with np.errstate(over="ignore"):
            sums[nonempty] = np.add.reduceat(_mix(keys), indptr[nonempty])
    with np.errstate(over="ignore"):
        return _mix(sums + labels.astype(np.uint64))


@dataclass
class TrainingRows:
    """Merged training rows, ready for a factor model.

    ``rows`` is the feature matrix in factored form (:class:`FactoredRows`); ``X`` is the
    same matrix as scipy CSR, built on first use (the log-linear model fits on the factored
    form and never needs it)."""

    rows: FactoredRows
    y: np.ndarray
    weight: np.ndarray
    feature_keys: np.ndarray       # column j is feature_keys[j]
    n_examples: int
    n_phrases: int
    n_rows: int                    # before merging
    @property
    def n_unique_rows(self) -> int:
        return int(self.y.size)

    @property
    def n_features(self) -> int:
        return int(self.feature_keys.size)

    @property
    def X(self) -> sparse.csr_matrix:
        return self.rows.to_csr()


# A row's identity without its sparse part: language id, signature id, label in one int64.
_SIG_BITS = 26
_LANG_BITS = 36


def _dense_code(language: int, signatures: np.ndarray, labels: np.ndarray) -> np.ndarray:
    return ((np.int64(language) << np.int64(_SIG_BITS)) | signatures) << np.int64(1) | labels.astype(np.int64)


def _decode(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return codes >> np.int64(_SIG_BITS + 1), (codes >> np.int64(1)) & np.int64((1 << _SIG_BITS) - 1), codes & 1


class _Sparse:
    """Rows that have sparse (T_WS / T_CS) features, merged by hash within a chunk."""

    def __init__(self) -> None:
        self.hashes: list[np.ndarray] = []
        self.codes: list[np.ndarray] = []
        self.counts: list[np.ndarray] = []
        self.keys: list[np.ndarray] = []
        self.size = 0

    def add(self, codes: np.ndarray, rows: np.ndarray, keys: np.ndarray) -> None:
        """``codes`` of the rows that have sparse keys; (rows, keys) their keys, rows ascending."""
        counts = np.bincount(rows)
        counts = counts[counts > 0]
        indptr = np.concatenate([[0], np.cumsum(counts)])
        with np.errstate(over="ignore"):
            h = row_hashes(indptr, keys, np.zeros(counts.size, dtype=np.uint64)) + _mix(codes.astype(np.uint64))
        self.hashes.append(h)
        self.codes.append(codes)
        self.counts.append(counts)
        self.keys.append(keys)
        self.size += keys.size

    def merged(self, weights: np.ndarray | None = None) -> _Sparse:
        out = _Sparse()
        if not self.hashes:
            out.weights = np.zeros(0)  # type: ignore[attr-defined]
            return out
        hashes = np.concatenate(self.hashes)
        codes = np.concatenate(self.codes)
        counts = np.concatenate(self.counts)
        keys = np.concatenate(self.keys)
        w = np.ones(hashes.size) if weights is None else weights
        uniq, first, inverse = np.unique(hashes, return_index=True, return_inverse=True)
        indptr = np.concatenate([[0], np.cumsum(counts)])
        out.hashes, out.codes, out.counts = [uniq], [codes[first]], [counts[first]]
        out.keys = [_gather_rows(indptr, keys, first)]
        out.weights = np.bincount(inverse.ravel(), weights=w, minlength=uniq.size)  # type: ignore[attr-defined]
        out.size = out.keys[0].size
        return out


def _gather_rows(indptr: np.ndarray, values: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Concatenated CSR segments of ``rows`` (in that order)."""
    start = indptr[rows]
    counts = indptr[rows + 1] - start
    total = int(counts.sum())
    offset = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    return values[np.repeat(start, counts) + offset]


def _bits(n: int) -> int:
    """Bits that hold the numbers 0 .. n - 1."""
    return max(int(n - 1).bit_length(), 0)


def unique_inverse(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(keys, return_inverse=True)`` for packed feature keys (non-negative int64),
    without an argsort: each of the key's fields (template, three atoms; see
    :func:`features.vocab.pack`) is renumbered densely in the same order, and the renumbered
    key, with each entry's position in its low bits, fits one int64 that a plain sort orders
    (several times faster than the argsort np.unique uses). Keys whose fields do not fit fall
    back to np.unique."""
    from features.vocab import ATOM_BITS, MAX_ATOMS

    n = keys.size
    if n < 1 << 16:
        uniq, inverse = np.unique(keys, return_inverse=True)
        return uniq, inverse.ravel()
    code = np.zeros(n, dtype=np.int64)
    total_bits = _bits(n)
    for shift, size in ((3 * ATOM_BITS, 8), (2 * ATOM_BITS, MAX_ATOMS), (ATOM_BITS, MAX_ATOMS), (0, MAX_ATOMS)):
        value = (keys >> np.int64(shift)) & np.int64(size - 1)
        present = np.zeros(size, dtype=bool)
        present[value] = True
        rank = np.cumsum(present, dtype=np.int64) - 1
        bits = _bits(int(rank[-1]) + 1)
        total_bits += bits
        if total_bits > 63:
            uniq, inverse = np.unique(keys, return_inverse=True)
            return uniq, inverse.ravel()
        code <<= np.int64(bits)
        code |= rank[value]
    pos_bits = _bits(n)
    code <<= np.int64(pos_bits)
    code |= np.arange(n, dtype=np.int64)
    code.sort()
    position = code & np.int64((1 << pos_bits) - 1)
    code >>= np.int64(pos_bits)
    new = np.empty(n, dtype=bool)
    new[0] = True
    np.not_equal(code[1:], code[:-1], out=new[1:])
    inverse = np.empty(n, dtype=np.int64)
    inverse[position] = np.cumsum(new) - 1
    return keys[position[new]], inverse


def _sorted_within(groups: np.ndarray, values: np.ndarray, n_values: int) -> np.ndarray:
    """``values`` sorted within each run of equal ``groups`` (ascending, non-negative; values
    below ``n_values``), by one sort of packed int64 codes."""
    if values.size == 0:
        return values
    if (int(groups[-1]) + 1) * n_values >= 1 << 63:
        return values[np.lexsort((values, groups))]
    packed = groups * np.int64(n_values) + values
    packed.sort()
    packed %= np.int64(n_values)
    return packed


#: Cells (language atoms x signature atoms) up to which T_LS columns are looked up in a dense table.
_MAX_TABLE_CELLS = 1 << 24


def _segments(indptr: np.ndarray) -> np.ndarray:
    """The segment of each entry of a CSR-like table."""
    return np.repeat(np.arange(indptr.size - 1, dtype=np.int64), np.diff(indptr))


def _ranks(values: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """(the distinct values, sorted; each of ``size`` possible values' rank among them)."""
    present = np.zeros(size, dtype=bool)
    present[values] = True
    return np.flatnonzero(present), np.cumsum(present, dtype=np.int64) - 1


class _LSColumns:
    """The T_LS columns of rows given by (language id, signature id).

    Row r's T_LS features are (its language's atoms) x (its signature's atoms). Each
    interned language and signature is sorted once, so the cross product in language-major
    order is in key order. The (language atom, signature atom) cells that occur are found
    from the distinct (language, signature) pairs by two sparse products and numbered in key
    order (row-major over the sorted atoms): a row's columns are then look-ups in a dense
    cell table (a few thousand atoms of each kind), already sorted.
    """

    def __init__(self, featurizer: Featurizer, languages: np.ndarray, signatures: np.ndarray):
        from features.templates import T_LS
        from features.vocab import MAX_ATOMS, pack

        self.l_ptr, l_flat = featurizer.languages.flat()
        self.s_ptr, s_flat = featurizer.signatures.flat()
        self.n_lang, self.n_sig = self.l_ptr.size - 1, self.s_ptr.size - 1
        l_seg, s_seg = _segments(self.l_ptr), _segments(self.s_ptr)
        l_atoms = _sorted_within(l_seg, l_flat, MAX_ATOMS)
        s_atoms = _sorted_within(s_seg, s_flat, MAX_ATOMS)
        l_uniq, l_rank = _ranks(l_atoms, MAX_ATOMS)
        s_uniq, s_rank = _ranks(s_atoms, MAX_ATOMS)
        self.l_local, self.s_local = l_rank[l_atoms], s_rank[s_atoms]
        self.n_l, self.n_s = int(l_uniq.size), int(s_uniq.size)
        n_sig = max(self.n_sig, 1)
        pairs = np.unique(languages * np.int64(n_sig) + signatures)
        co = sparse.csr_matrix((np.ones(pairs.size), (pairs // n_sig, pairs % n_sig)), shape=(self.n_lang, self.n_sig))
        atoms_of_language = sparse.csr_matrix((np.ones(l_seg.size), (self.l_local, l_seg)),
                                              shape=(self.n_l, self.n_lang))
        atoms_of_signature = sparse.csr_matrix((np.ones(s_seg.size), (s_seg, self.s_local)),
                                               shape=(self.n_sig, self.n_s))
        present = (atoms_of_language @ co @ atoms_of_signature).tocsr()
        present.sort_indices()
        l_of = _segments(present.indptr.astype(np.int64))
        s_of = present.indices.astype(np.int64)
        #: the occurring cells l * n_s + s, ascending: cell k is T_LS column k
        self.cells = l_of * self.n_s + s_of
        self.keys = pack(T_LS, l_uniq[l_of], s_uniq[s_of])
        self.table: np.ndarray | None = None
        if self.n_l * self.n_s <= _MAX_TABLE_CELLS:
            self.table = np.full(self.n_l * self.n_s, -1, dtype=np.int64)
            self.table[self.cells] = np.arange(self.cells.size)

    def counts(self, languages: np.ndarray, signatures: np.ndarray) -> np.ndarray:
        """Each row's number of T_LS features."""
        n_language_atoms = self.l_ptr[languages + 1] - self.l_ptr[languages]
        return n_language_atoms * (self.s_ptr[signatures + 1] - self.s_ptr[signatures])

    def columns(self, languages: np.ndarray, signatures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(entry offset within its row, column) of every T_LS entry of the rows, row by row."""
        ns = self.s_ptr[signatures + 1] - self.s_ptr[signatures]
        per_row = self.counts(languages, signatures)
        offset = np.arange(int(per_row.sum())) - np.repeat(np.cumsum(per_row) - per_row, per_row)
        l_start = np.repeat(self.l_ptr[languages], per_row)
        s_start = np.repeat(self.s_ptr[signatures], per_row)
        ns_r = np.repeat(ns, per_row)
        cell = self.l_local[l_start + offset // ns_r] * self.n_s + self.s_local[s_start + offset % ns_r]
        return offset, (self.table[cell] if self.table is not None else np.searchsorted(self.cells, cell))


class FactoredRows:
    """The merged rows' binary feature matrix, factored (a :class:`dcg.model.LinearRows`).

    A row's T_LS features are its language's atoms x its signature's atoms, so its T_LS
    score is ``(A W B^T)[language, signature]``, with W the T_LS weights as a (language
    atom x signature atom) table, A the languages' atom incidence and B the signatures':
    one product over a few thousand languages and a few hundred signatures instead of a
    pass over every row's tens of T_LS entries (three quarters of the matrix). The rows'
    sparse (T_WS, T_CS) features are a CSR block. Columns: the T_LS features, then the
    sparse ones (``feature_keys`` order).
    """

    def __init__(self, ls: _LSColumns, languages: np.ndarray, signatures: np.ndarray,
                 sp_first: int, sp_matrix: sparse.csr_matrix):
        self.ls = ls
        self.languages, self.signatures = languages, signatures
        self.sp_first = sp_first
        self.sp_matrix = sp_matrix
        self.n_ls = ls.keys.size
        self.shape = (int(languages.size), self.n_ls + int(sp_matrix.shape[1]))
        self._products: tuple[sparse.csr_matrix, sparse.csr_matrix, np.ndarray] | None = None
        self._csr: sparse.csr_matrix | None = None

    @property
    def factored(self) -> bool:
        """Whether :meth:`matvec` / :meth:`rmatvec` work on the factors (else they need the CSR)."""
        return self.ls.table is not None and self.ls.n_lang * self.ls.n_sig <= _MAX_TABLE_CELLS

    def _factors(self) -> tuple[sparse.csr_matrix, sparse.csr_matrix, np.ndarray]:
        if self._products is None:
            ls = self.ls
            a = sparse.csr_matrix((np.ones(ls.l_local.size), (_segments(ls.l_ptr), ls.l_local)),
                                  shape=(ls.n_lang, ls.n_l))
            b = sparse.csr_matrix((np.ones(ls.s_local.size), (_segments(ls.s_ptr), ls.s_local)),
                                  shape=(ls.n_sig, ls.n_s))
            self._products = (a, b, self.signatures * np.int64(ls.n_lang) + self.languages)
        return self._products

    def duplicate_columns(self) -> tuple[np.ndarray, int]:
        """(group of each column, number of groups): the columns of a group are identical.

        T_LS column (l, s) holds the rows whose language has atom l and whose signature has
        atom s, so atoms that occur in exactly the same languages (a word and its stem, say)
        or the same signatures give identical columns; the groups are those of the atoms'
        incidence sets (found by hash, as rows are merged). Sparse columns are grouped by
        the hash of their rows."""
        ls = self.ls
        a, b, _ = self._factors()
        l_class = _set_classes(a.T.tocsr())
        s_class = _set_classes(b.T.tocsr())
        n_sc = int(s_class.max()) + 1 if s_class.size else 1
        ls_group = np.unique(l_class[ls.cells // ls.n_s] * np.int64(n_sc) + s_class[ls.cells % ls.n_s],
                             return_inverse=True)[1].ravel()
        n_ls_groups = int(ls_group.max()) + 1 if ls_group.size else 0
        sp_group = _set_classes(self.sp_matrix.T.tocsr())
        groups = np.concatenate([ls_group, sp_group + n_ls_groups])
        return groups, n_ls_groups + (int(sp_group.max()) + 1 if sp_group.size else 0)

    def matvec(self, w: np.ndarray) -> np.ndarray:
        """X @ w."""
        if not self.factored:
            z: np.ndarray = self.to_csr() @ w
            return z
        a, b, pair = self._factors()
        ls = self.ls
        table = np.zeros(ls.n_l * ls.n_s)
        table[ls.cells] = w[:self.n_ls]
        by_language = a @ table.reshape(ls.n_l, ls.n_s)            # (languages, signature atoms)
        scores = np.asarray(b @ by_language.T)                    # (signatures, languages)
        z = scores.ravel()[pair]
        z[self.sp_first:] += self.sp_matrix @ w[self.n_ls:]
        return z

    def rmatvec(self, g: np.ndarray) -> np.ndarray:
        """X.T @ g."""
        if not self.factored:
            out: np.ndarray = self.to_csr().T @ g
            return out
        a, b, pair = self._factors()
        ls = self.ls
        per_pair = np.bincount(pair, weights=g, minlength=ls.n_sig * ls.n_lang).reshape(ls.n_sig, ls.n_lang)
        by_atom = np.asarray(b.T @ per_pair)                      # (signature atoms, languages)
        table = np.asarray(a.T @ by_atom.T)                       # (language atoms, signature atoms)
        return np.concatenate([table.ravel()[ls.cells], self.sp_matrix.T @ g[self.sp_first:]])

    def to_csr(self) -> sparse.csr_matrix:
        """The same matrix as scipy CSR (sorted indices), written row block by row block; cached."""
        if self._csr is not None:
            return self._csr
        ls, n_rows, n_features = self.ls, self.shape[0], self.shape[1]
        ls_count = ls.counts(self.languages, self.signatures)
        sp = self.sp_matrix
        sp_counts = np.diff(sp.indptr).astype(np.int64)
        row_count = ls_count.copy()
        row_count[self.sp_first:] += sp_counts
        nnz = int(row_count.sum())
        index_dtype = np.int32 if max(nnz, n_features) < 2**31 else np.int64
        indptr = np.zeros(n_rows + 1, dtype=index_dtype)
        np.cumsum(row_count, out=indptr[1:])
        indices = np.empty(nnz, dtype=index_dtype)
        block = 1 << 15        # rows per block: bounded temporaries
        for lo in range(0, n_rows, block):
            hi = min(lo + block, n_rows)
            offset, cols = ls.columns(self.languages[lo:hi], self.signatures[lo:hi])
            indices[np.repeat(indptr[lo:hi].astype(np.int64), ls_count[lo:hi]) + offset] = cols
        if sp.nnz:     # a row's sparse columns come after its T_LS ones
            start = indptr[self.sp_first:n_rows].astype(np.int64) + ls_count[self.sp_first:]
            offset = np.arange(sp.nnz) - np.repeat(sp.indptr[:-1].astype(np.int64), sp_counts)
            indices[np.repeat(start, sp_counts) + offset] = sp.indices + self.n_ls
        X = sparse.csr_matrix((np.ones(nnz), indices, indptr), shape=(n_rows, n_features))
        X.has_sorted_indices = True
        self._csr = X
        return X


def _set_classes(m: sparse.csr_matrix) -> np.ndarray:
    """Dense class ids of the rows of ``m`` by their sets of column indices (by hash)."""
    h = row_hashes(m.indptr.astype(np.int64), m.indices.astype(np.int64), np.zeros(m.shape[0], dtype=np.uint64))
    return np.unique(h, return_inverse=True)[1].ravel().astype(np.int64)


def _factored_rows(featurizer: Featurizer, languages: np.ndarray, signatures: np.ndarray,
                   sp_first: int, sp_counts: np.ndarray, sp_keys: np.ndarray
                   ) -> tuple[FactoredRows, np.ndarray]:
    """The merged rows' feature matrix (factored) and its feature keys (sorted, unique).

    Rows ``sp_first`` onwards add their sparse keys (``sp_counts`` each) to their T_LS keys.
    T_LS keys sort before T_WS and T_CS keys (the template is in the top bits), so the
    T_LS columns come first and a row's columns are its T_LS columns, then its sparse
    columns. No row's T_LS keys are materialised or sorted.
    """
    ls = _LSColumns(featurizer, languages, signatures)
    sp_uniq, sp_inverse = unique_inverse(sp_keys)
    sp_row = np.repeat(np.arange(sp_counts.size, dtype=np.int64), sp_counts)
    sp_cols = _sorted_within(sp_row, sp_inverse, max(sp_uniq.size, 1))
    del sp_inverse, sp_row
    sp_indptr = np.concatenate([[0], np.cumsum(sp_counts)])
    sp_matrix = sparse.csr_matrix((np.ones(sp_cols.size), sp_cols, sp_indptr),
                                  shape=(sp_counts.size, sp_uniq.size))
    sp_matrix.has_sorted_indices = True
    return FactoredRows(ls, languages, signatures, sp_first, sp_matrix), np.concatenate([ls.keys, sp_uniq])


def build_training_rows(featurizer: Featurizer, examples: Iterable[Example],
                        space_of: Callable[[World], SymbolSpace],
                        chunk_keys: int = 2_000_000) -> TrainingRows:
    """Featurise every phrase of every example (growing ``featurizer``) and merge duplicates.

    Rows without sparse features are identified exactly by (language, signature, label);
    rows with them additionally by a hash of their sparse keys. Only the distinct rows'
    T_LS keys are ever built.
    """
    dense: list[np.ndarray] = []
    dense_size = 0
    merged_dense: list[tuple[np.ndarray, np.ndarray]] = []     # (distinct codes, counts) of earlier chunks
    sparse_parts: list[_Sparse] = []
    chunk = _Sparse()
    n_examples = n_phrases = n_rows = 0
    for ex in examples:
        space = space_of(ex.world)
        n = len(space)
        n_examples += 1
        rows_of: dict[int, tuple[int, ...]] = {}
        for phrase in ex.tree.postorder():
            gold = tuple(sorted(space.index[s] for s in (phrase.groundings or ())))
            rows_of[id(phrase)] = gold
            context = tuple(rows_of[id(c)] for c in phrase.phrases)
            parts = featurizer.phrase_parts(phrase, space, context)
            labels = np.zeros(n, dtype=bool)
            labels[list(gold)] = True
            codes = _dense_code(parts.language, parts.signatures, labels)
            has_sparse = np.zeros(n, dtype=bool)
            has_sparse[parts.sparse_rows] = True
            dense.append(codes[~has_sparse])
            dense_size += dense[-1].size
            if parts.sparse_rows.size:
                chunk.add(codes[has_sparse], parts.sparse_rows, parts.sparse_keys)
            n_phrases += 1
            n_rows += n
        if chunk.size >= chunk_keys:
            sparse_parts.append(chunk.merged())
            chunk = _Sparse()
        if dense_size >= chunk_keys:
            # most rows repeat: counting them per chunk keeps only the distinct ones in memory
            merged_dense.append(np.unique(np.concatenate(dense), return_counts=True))
            dense, dense_size = [], 0
    if n_rows == 0:
        raise ValueError("no training examples")
    sparse_parts.append(chunk.merged())
    if len(featurizer.languages) >= 1 << _LANG_BITS or len(featurizer.signatures) >= 1 << _SIG_BITS:
        raise ValueError("too many distinct phrases or symbol signatures to merge rows")
    # Dense rows: exact identity.
    if dense:
        merged_dense.append(np.unique(np.concatenate(dense), return_counts=True))
    dense_codes, inverse = np.unique(np.concatenate([c for c, _ in merged_dense]), return_inverse=True)
    dense_weight = np.bincount(inverse.ravel(), weights=np.concatenate([n for _, n in merged_dense]),
                               minlength=dense_codes.size)
    # Sparse rows: merge the chunks' merged rows once more.
    total = _Sparse()
    for part in sparse_parts:
        if part.hashes:
            total.hashes += part.hashes
            total.codes += part.codes
            total.counts += part.counts
            total.keys += part.keys
    weights = np.concatenate([p.weights for p in sparse_parts])  # type: ignore[attr-defined]
    merged = total.merged(weights) if total.hashes else None
    sp_codes = merged.codes[0] if merged else np.zeros(0, dtype=np.int64)
    sp_counts = merged.counts[0] if merged else np.zeros(0, dtype=np.int64)
    sp_keys = merged.keys[0] if merged else np.zeros(0, dtype=np.int64)
    sp_weight = merged.weights if merged else np.zeros(0)  # type: ignore[attr-defined]

    codes = np.concatenate([dense_codes, sp_codes])
    languages, signatures, labels = _decode(codes)
    factored, feature_keys = _factored_rows(featurizer, languages, signatures, dense_codes.size, sp_counts, sp_keys)
    weight = np.concatenate([dense_weight.astype(float), sp_weight])
    return TrainingRows(rows=factored, y=labels.astype(bool), weight=weight, feature_keys=feature_keys,
                        n_examples=n_examples, n_phrases=n_phrases, n_rows=n_rows)
