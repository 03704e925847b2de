"""The neural factor model (``model.kind: neural``): a wide-and-deep MLP over the DCG's sparse features.

Same inputs and interface as :class:`dcg.model.LogLinearFactorModel` (a
:class:`dcg.model.FactorModel` and :class:`dcg.model.RowScoringModel`), so
beam search, model directories, the CLI and mlflow work unchanged:

    logit(x) = w . x + b                                   (wide: the log-linear term)
             + MLP(relu(E^T x + c))                        (deep: learnt feature embeddings)

``E^T x`` is an ``EmbeddingBag(mode="sum")`` over the row's active feature
columns (never a dense matrix), then ``len(hidden)`` ReLU layers with dropout
and a linear output whose bias starts at the training rows' prior log-odds of
"true" (so a row unlike any seen in training, e.g. a phrase of unknown words,
stays near that strongly negative prior). Trained on the weighted binary log-likelihood (merged
duplicate rows carry their count as weight; ``model.class_weight`` and
``model.positive_weight`` as for the log-linear model) with mini-batches in a
seeded order: SparseAdam for the two embedding tables (sparse gradients: a
step touches only the batch's features) with a lazy L2 penalty ``table_l2`` on
the table rows each batch touches, Adam with ``weight_decay`` for the dense
layers. The table penalty matters: without it the model memorises word x symbol
conjunctions and, in worlds with names never seen in training (the ``novel``
split), misses objects named only through the world-name features (complete-tree
accuracy 0.57-0.72 over three seeds without it, 0.93-1.00 with 1e-5).

Early stopping watches a validation set after every epoch: the rows passed as
``fit(..., validation=(X, y, w))`` (e.g. a dev split featurised with the frozen
featurizer, :func:`validation_rows`) or, when none is given, a seeded
``validation_fraction`` of the training rows *before merging* (each merged row's
count is split binomially, see :meth:`NeuralFactorModel._holdout`). The score
is ``monitor: error`` (weighted misclassification rate; among epochs with the
best rate the latest is kept: more confidence on held-out rows that no model
predicts raises the loss but changes no decision) or ``loss`` (weighted
log-loss); the best epoch's weights are kept, and training stops after
``patience`` epochs without a strict improvement. With
``refit: true`` the model is then retrained on all rows for the best number of
epochs, so no row is lost to the hold-out (twice the time).

Training is deterministic on the CPU: ``torch.manual_seed`` (inside a forked
RNG state, so the caller's global RNG is untouched), a seeded
``torch.Generator`` for the batch order, ``torch.use_deterministic_algorithms``
and one intra-op thread while fitting (both restored afterwards).

Files in a model directory: ``neural.pt`` (a ``state_dict`` of tensors only, read
back with ``torch.load(weights_only=True)``) and ``neural.json`` (parameters,
architecture, training history).

Importing this module does not import torch: it registers the ``neural`` kind
with :func:`dcg.model.register_model_kind` and the ``model.neural`` config
section with :func:`train.config.register_model_schema`; torch is imported when
a neural model is built, fitted or loaded. Without torch those raise
:class:`~dcg.errors.ConfigError` / :class:`~dcg.errors.ModelError` naming the
extra to install.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dcg.config import Choice, Range, defaults
from dcg.errors import ConfigError, ModelError
from dcg.model import class_sample_weights, log_sigmoid_pair, register_model_kind

from .config import register_model_schema

if TYPE_CHECKING:   # scipy.sparse is imported where a matrix is made: about 0.2 s of every start-up
    from scipy import sparse

KIND = "neural"
INSTALL_HINT = "install the neural extra: pip install .[neural]"
WEIGHTS_FILE = "neural.pt"
META_FILE = "neural.json"
META_VERSION = 1

#: ``model.neural.*`` config keys and defaults (registered into TRAIN_SCHEMA).
NEURAL_SCHEMA: dict[str, Any] = {
    "hidden": [64],                 # sizes of the hidden layers (the first is the feature embedding)
    "wide": True,                   # add the log-linear term w . x
    "lr": Range(0.01, gt=0),        # Adam learning rate
    "epochs": 30,                   # maximum epochs
    "patience": 5,                  # stop after this many epochs without a better validation score
    "monitor": Choice("error", ("error", "loss")),  # validation score (see the module doc)
    "batch_size": 256,              # distinct rows per mini-batch
    "weight_decay": Range(1.0e-6, ge=0),   # Adam L2 penalty on the dense layers (not the sparse embedding tables)
    "dropout": 0.1,                 # after each hidden layer
    "table_l2": Range(1.0e-5, ge=0),       # L2 on the embedding-table rows a batch touches (lazy, sparse)
    "feature_dropout": 0.0,         # drop this share of a row's active features while training
    "validation_fraction": 0.1,     # hold-out share of the training rows when no validation set is given
    "refit": False,                 # then retrain on all rows for the best epoch count (doubles the time)
    "threads": 1,                   # torch intra-op threads while fitting (1: bit-for-bit reproducible)
}


def _torch():
    """Import torch, or say which extra to install."""
    try:
        import torch
    except ImportError as e:
        raise ModelError(f"the neural factor model needs torch ({e}); {INSTALL_HINT}") from None
    return torch


def _check_params(p: Mapping[str, Any]) -> dict[str, Any]:
    def bad(key: str, msg: str) -> ConfigError:
        return ConfigError(f"model.neural.{key}: {msg}, got {p[key]!r}")

    out = defaults(NEURAL_SCHEMA)
    unknown = set(p) - set(NEURAL_SCHEMA)
    if unknown:
        raise ConfigError(f"model.neural: unknown keys {sorted(unknown)}; known: {sorted(NEURAL_SCHEMA)}")
    out.update(p)
    p = out
    hidden = p["hidden"]
    if isinstance(hidden, int):
        hidden = [hidden]
    if (not isinstance(hidden, (list, tuple)) or not hidden
            or not all(isinstance(h, int) and not isinstance(h, bool) and h > 0 for h in hidden)):
        raise bad("hidden", "must be a non-empty list of positive integers")
    p["hidden"] = [int(h) for h in hidden]
    for key in ("epochs", "batch_size", "threads"):
        if not (isinstance(p[key], int) and not isinstance(p[key], bool) and p[key] >= 1):
            raise bad(key, "must be a positive integer")
    if not (isinstance(p["patience"], int) and not isinstance(p["patience"], bool) and p["patience"] >= 1):
        raise bad("patience", "must be a positive integer")
    if not (isinstance(p["lr"], (int, float)) and p["lr"] > 0):
        raise bad("lr", "must be positive")
    for key in ("weight_decay", "table_l2"):
        if not (isinstance(p[key], (int, float)) and not isinstance(p[key], bool) and p[key] >= 0):
            raise bad(key, "must be non-negative")
        p[key] = float(p[key])
    for key in ("dropout", "feature_dropout"):
        if not (isinstance(p[key], (int, float)) and not isinstance(p[key], bool) and 0 <= p[key] < 1):
            raise bad(key, "must be in [0, 1)")
        p[key] = float(p[key])
    if not (isinstance(p["validation_fraction"], (int, float)) and 0 <= p["validation_fraction"] < 1):
        raise bad("validation_fraction", "must be in [0, 1) (0: no early stopping)")
    if p["monitor"] not in ("error", "loss"):
        raise bad("monitor", "must be 'error' or 'loss'")
    for key in ("wide", "refit"):
        if not isinstance(p[key], bool):
            raise bad(key, "must be true or false")
    p["lr"] = float(p["lr"])
    p["validation_fraction"] = float(p["validation_fraction"])
    return p


def _build_net(torch, n_features: int, hidden: Sequence[int], wide: bool, dropout: float):
    nn: Any = torch.nn   # a base class below: a variable, not a module name, to the type checker

    class WideDeep(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.embed = nn.EmbeddingBag(max(n_features, 1), hidden[0], mode="sum", sparse=True)
            self.embed_bias = nn.Parameter(torch.zeros(hidden[0]))
            layers: list[Any] = [nn.ReLU(), nn.Dropout(dropout)]
            for a, b in zip(hidden[:-1], hidden[1:]):
                layers += [nn.Linear(a, b), nn.ReLU(), nn.Dropout(dropout)]
            layers.append(nn.Linear(hidden[-1], 1))
            self.mlp = nn.Sequential(*layers)
            self.wide = nn.EmbeddingBag(max(n_features, 1), 1, mode="sum", sparse=True) if wide else None
            with torch.no_grad():
                self.embed.weight.normal_(0.0, 1.0 / math.sqrt(hidden[0]))
                if self.wide is not None:
                    self.wide.weight.zero_()

        def forward(self, cols, offsets, keep=None):
            # ``keep``: per-feature weights (feature dropout while training), None: all 1.
            h = self.embed(cols, offsets, per_sample_weights=keep) + self.embed_bias
            z = self.mlp(h).squeeze(-1)
            if self.wide is not None:
                z = z + self.wide(cols, offsets, per_sample_weights=keep).squeeze(-1)
            return z

    return WideDeep()


class _Deterministic:
    """Seeded, deterministic, single-threaded torch for the duration of a fit (state restored)."""

    def __init__(self, torch, seed: int, threads: int):
        self.torch, self.seed, self.threads = torch, seed, threads

    def __enter__(self):
        t = self.torch
        self._threads = t.get_num_threads()
        self._det = t.are_deterministic_algorithms_enabled()
        self._warn = t.is_deterministic_algorithms_warn_only_enabled()
        self._rng = t.random.fork_rng(devices=[])
        self._rng.__enter__()
        t.manual_seed(self.seed)
        t.set_num_threads(self.threads)
        t.use_deterministic_algorithms(True)
        return self

    def __exit__(self, *exc):
        t = self.torch
        t.use_deterministic_algorithms(self._det, warn_only=self._warn)
        t.set_num_threads(self._threads)
        self._rng.__exit__(*exc)
        return False


class NeuralFactorModel:
    """p(true) = sigmoid(wide-and-deep MLP over the sparse binary feature row); see the module doc."""

    kind = KIND
    #: ``fit`` accepts ``validation=(X, y, weight)`` rows (e.g. :func:`validation_rows` of a dev split).
    uses_validation = True

    def __init__(self, hidden: Sequence[int] | int = (64,), wide: bool = True, lr: float = 0.01,
                 epochs: int = 30, patience: int = 5, monitor: str = "error", batch_size: int = 256,
                 weight_decay: float = 1e-6, table_l2: float = 1e-5, dropout: float = 0.1,
                 feature_dropout: float = 0.0,
                 validation_fraction: float = 0.1, refit: bool = False, threads: int = 1,
                 class_weight: str = "none", positive_weight: float = 1.0,
                 seed: int = 0):
        p = _check_params({"hidden": list(hidden) if not isinstance(hidden, int) else hidden, "wide": wide,
                           "lr": lr, "epochs": epochs, "patience": patience, "monitor": monitor,
                           "batch_size": batch_size,
                           "weight_decay": weight_decay, "table_l2": table_l2, "dropout": dropout,
                           "feature_dropout": feature_dropout,
                           "validation_fraction": validation_fraction, "refit": refit, "threads": threads})
        if class_weight not in ("none", "balanced"):
            raise ConfigError(f"model.class_weight must be 'none' or 'balanced', got {class_weight!r}")
        if not (isinstance(positive_weight, (int, float)) and positive_weight > 0):
            raise ConfigError(f"model.positive_weight must be a positive number, got {positive_weight!r}")
        self.params = p
        self.class_weight = class_weight
        self.positive_weight = float(positive_weight)
        self.seed = int(seed)
        self.net: Any = None
        self._n_features = 0
        self.n_iter_ = 0                 # epochs of the final training run
        self.converged_ = True           # early stopping triggered or the validation loss still improving
        self.best_epoch_ = 0
        self.history_: list[dict[str, float]] = []

    # --- interface ----------------------------------------------------------------------
    @property
    def n_features(self) -> int:
        return self._n_features

    def get_params(self) -> dict[str, Any]:
        return {**self.params, "class_weight": self.class_weight, "positive_weight": self.positive_weight,
                "seed": self.seed}

    def _weights(self, y: np.ndarray, sample_weight: np.ndarray | None) -> np.ndarray:
        return class_sample_weights(y, sample_weight, self.class_weight, self.positive_weight)

    def fit(self, X: sparse.csr_matrix, y: np.ndarray, sample_weight: np.ndarray | None = None,
            validation: tuple[sparse.csr_matrix, np.ndarray, np.ndarray | None] | None = None
            ) -> NeuralFactorModel:
        """Fit on (X, y, sample_weight); early stopping on ``validation`` or a seeded hold-out."""
        from scipy import sparse

        torch = _torch()
        X = sparse.csr_matrix(X)
        y = np.asarray(y, dtype=bool)
        if X.shape[0] != y.shape[0]:
            raise ValueError(f"X has {X.shape[0]} rows but y has {y.shape[0]}")
        counts = np.ones(y.size) if sample_weight is None else np.asarray(sample_weight, dtype=float)
        w_full = self._weights(y, counts)
        self._n_features = int(X.shape[1])
        p = self.params
        rng = np.random.default_rng(self.seed)
        val = None
        tr, w = np.arange(X.shape[0]), w_full
        if validation is not None:
            Xv, yv, wv = validation
            Xv = sparse.csr_matrix(Xv)
            if Xv.shape[1] != X.shape[1]:
                raise ModelError(f"validation rows have {Xv.shape[1]} columns, training rows {X.shape[1]}")
            yv = np.asarray(yv, dtype=bool)
            val = (Xv, yv, self._weights(yv, None if wv is None else np.asarray(wv, dtype=float)))
        elif p["validation_fraction"] > 0 and X.shape[0] >= 10:
            c_tr, c_val = self._holdout(counts, p["validation_fraction"], rng)
            tr, held = np.flatnonzero(c_tr > 0), np.flatnonzero(c_val > 0)
            w = self._weights(y, c_tr)
            val = (X[held], y[held], self._weights(y, c_val)[held])
        refit = p["refit"] and validation is None and val is not None
        with _Deterministic(torch, self.seed, p["threads"]):
            net, history, best_epoch, stopped = self._train(torch, X[tr], y[tr], w[tr], val, p["epochs"])
            if refit:
                torch.manual_seed(self.seed)
                net, _, _, _ = self._train(torch, X, y, w_full, None, max(best_epoch, 1))
        self.net = net.eval()
        self.history_ = history
        self.best_epoch_ = best_epoch
        self.n_iter_ = max(best_epoch, 1) if refit else len(history)
        self.converged_ = stopped or val is None
        return self

    @staticmethod
    def _holdout(counts: np.ndarray, fraction: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """(train, held-out) weights: a seeded ``fraction`` of the row *occurrences*.

        A merged row of count c stands for c (phrase, symbol) rows; each goes to the hold-out
        with probability ``fraction`` (a binomial split of c; non-integer weights are split
        in proportion). This is the hold-out of the unmerged rows, so the validation rows
        follow the training distribution: frequent patterns are in both, rare ones mostly
        in one (the phrases themselves are merged away before the model sees them)."""
        c = np.asarray(counts, dtype=float)
        whole = np.floor(c)
        held = rng.binomial(whole.astype(np.int64), fraction).astype(float)
        frac = c - whole
        held += np.where(rng.random(c.size) < fraction, frac, 0.0)
        return c - held, held

    def _train(self, torch, X, y, w, val, epochs: int):
        p = self.params
        net = _build_net(torch, self._n_features, p["hidden"], p["wide"], p["dropout"])
        # Start from the prior log-odds of "true" (most symbols are false for a phrase): a row
        # unlike any seen in training then stays near the prior instead of wherever the initial
        # weights put it.
        pos = float(w[y].sum()) / max(float(w.sum()), 1e-12)
        with torch.no_grad():
            net.mlp[-1].bias.fill_(math.log(max(pos, 1e-6) / max(1.0 - pos, 1e-6)))
        # Embedding tables get sparse gradients (only the batch's feature rows are touched):
        # SparseAdam for them, Adam with the L2 penalty for the dense layers.
        tables = [m.weight for m in (net.embed, net.wide) if m is not None]
        dense = [q for q in net.parameters() if all(q is not t for t in tables)]
        opts = [torch.optim.SparseAdam(tables, lr=p["lr"]),
                torch.optim.Adam(dense, lr=p["lr"], weight_decay=p["weight_decay"])]
        gen = torch.Generator().manual_seed(self.seed)
        cols_all = torch.from_numpy(X.indices.astype(np.int64))
        indptr = X.indptr.astype(np.int64)
        yt = torch.from_numpy(y.astype(np.float32))
        wt = torch.from_numpy(w.astype(np.float32))
        n = X.shape[0]
        # Batch losses are sum(w * bce) / (batch rows * mean weight): unbiased for the full objective.
        norm = float(w.sum()) / max(n, 1)
        bs = p["batch_size"]
        fdrop = p["feature_dropout"]
        table_l2 = p["table_l2"]
        lengths = np.diff(indptr)
        val_t = self._tensors(torch, *val[:2]) + (torch.from_numpy(val[2].astype(np.float64)),) if val else None
        history: list[dict[str, float]] = []
        best, best_epoch, best_state, bad, stopped = math.inf, 0, None, 0, False
        for epoch in range(1, epochs + 1):
            net.train()
            order = torch.randperm(n, generator=gen).numpy()
            total = 0.0
            for start in range(0, n, bs):
                b = order[start:start + bs]
                cols = _gather(cols_all, indptr, lengths, b)
                offsets = torch.from_numpy(np.concatenate([[0], np.cumsum(lengths[b])[:-1]]).astype(np.int64))
                bt = torch.from_numpy(b)
                keep = None
                if fdrop > 0:
                    keep = torch.bernoulli(torch.full((cols.numel(),), 1.0 - fdrop), generator=gen) / (1.0 - fdrop)
                z = net(cols, offsets, keep)
                loss = (torch.nn.functional.binary_cross_entropy_with_logits(z, yt[bt], reduction="none")
                        * wt[bt]).sum() / (len(b) * norm)
                if table_l2 > 0:
                    # Lazy L2 on the embedding tables: the rows this batch touches, so the
                    # penalty (like the gradients) stays sparse.
                    touched = torch.unique(cols)
                    emb = torch.nn.functional.embedding
                    pen = emb(touched, net.embed.weight, sparse=True).pow(2).sum()
                    if net.wide is not None:
                        pen = pen + emb(touched, net.wide.weight, sparse=True).pow(2).sum()
                    loss = loss + table_l2 * pen
                for opt in opts:
                    opt.zero_grad(set_to_none=True)
                loss.backward()
                for opt in opts:
                    opt.step()
                total += float(loss.detach()) * len(b)
            record = {"epoch": float(epoch), "train_loss": total / max(n, 1)}
            if val_t is not None:
                vloss, verr = self._val_loss(torch, net, val_t)
                record["val_loss"], record["val_error"] = vloss, verr
                # 'error': the weighted share of misclassified rows, ties going to the later epoch
                # (growing confidence on held-out rows no model predicts raises the loss but
                # changes no decision); 'loss': the weighted log-loss must improve.
                # Patience counts the epochs without a strict improvement either way.
                score = verr if p["monitor"] == "error" else vloss
                tol = 1e-12 if p["monitor"] == "error" else 1e-4 * best
                strict = score < best if math.isinf(best) else score < best - tol
                if strict or (p["monitor"] == "error" and score <= best + 1e-12):
                    best_epoch = epoch
                    best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
                bad = 0 if strict else bad + 1
                best = min(best, score)
            history.append(record)
            if val_t is not None and bad >= p["patience"]:
                stopped = True
                break
        if best_state is not None:
            net.load_state_dict(best_state)
        else:
            best_epoch = len(history)
        return net, history, best_epoch, stopped

    @staticmethod
    def _tensors(torch, X, y):
        from scipy import sparse

        X = sparse.csr_matrix(X)
        cols = torch.from_numpy(X.indices.astype(np.int64))
        offsets = torch.from_numpy(X.indptr[:-1].astype(np.int64))
        return cols, offsets, torch.from_numpy(np.asarray(y, dtype=np.float64))

    @staticmethod
    def _val_loss(torch, net, val_t) -> tuple[float, float]:
        """(weighted log-loss, weighted error rate) on the validation rows."""
        cols, offsets, yv, wv = val_t
        net.eval()
        with torch.no_grad():
            z = net(cols, offsets).double()
            loss = torch.nn.functional.binary_cross_entropy_with_logits(z, yv, reduction="none")
            total = wv.sum().clamp_min(1e-12)
            wrong = ((z > 0).double() != yv).double()
            return float((loss * wv).sum() / total), float((wrong * wv).sum() / total)

    # --- scoring ------------------------------------------------------------------------
    def _require(self) -> None:
        if self.net is None:
            raise ModelError("the factor model is not fitted")

    def decision_function(self, X: sparse.csr_matrix) -> np.ndarray:
        from scipy import sparse

        self._require()
        X = sparse.csr_matrix(X)
        if X.shape[1] != self._n_features:
            raise ModelError(f"feature matrix has {X.shape[1]} columns; the model has {self._n_features}")
        return self._logits(X.indices, X.indptr[:-1])

    def _logits(self, cols: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        import torch

        # One thread: a phrase's forward pass is too small to split, and idle OpenMP workers
        # spinning on a busy machine cost several times the work (the caller's setting is restored).
        threads = torch.get_num_threads()
        if threads != 1:
            torch.set_num_threads(1)
        try:
            with torch.inference_mode():
                z = self.net(torch.from_numpy(np.asarray(cols, dtype=np.int64)),
                             torch.from_numpy(np.asarray(offsets, dtype=np.int64)))
        finally:
            if threads != 1:
                torch.set_num_threads(threads)
        return z.numpy().astype(np.float64)

    def log_proba(self, X: sparse.csr_matrix) -> np.ndarray:
        return log_sigmoid_pair(self.decision_function(X))

    def predict_proba(self, X: sparse.csr_matrix) -> np.ndarray:
        return np.exp(self.log_proba(X)[:, 1])

    def log_proba_rows(self, rows: np.ndarray, cols: np.ndarray, n_rows: int) -> np.ndarray:
        """:class:`dcg.model.RowScoringModel` fast path: the nonzeros grouped by row, one forward pass."""
        self._require()
        rows = np.asarray(rows, dtype=np.int64)
        order = np.argsort(rows, kind="stable")
        counts = np.bincount(rows, minlength=n_rows)
        offsets = np.zeros(n_rows, dtype=np.int64)
        np.cumsum(counts[:-1], out=offsets[1:])
        return log_sigmoid_pair(self._logits(np.asarray(cols)[order], offsets))

    # --- persistence --------------------------------------------------------------------
    def save(self, directory: str | os.PathLike[str]) -> None:
        if self.net is None:
            raise ModelError("cannot save an unfitted factor model")
        torch = _torch()
        d = Path(directory)
        state = {k: v.detach().cpu().contiguous() for k, v in self.net.state_dict().items()}
        torch.save(state, d / WEIGHTS_FILE)
        meta = {"version": META_VERSION, "kind": KIND, "n_features": self._n_features,
                "params": self.get_params(), "best_epoch": self.best_epoch_, "n_iter": self.n_iter_,
                "converged": self.converged_, "history": self.history_,
                "torch_version": str(torch.__version__)}
        (d / META_FILE).write_text(json.dumps(meta, indent=1), encoding="utf-8")

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> NeuralFactorModel:
        d = Path(directory)
        from dcg.readers import load_json_file

        meta = load_json_file(d / META_FILE, what="neural model metadata", error=ModelError)
        if not isinstance(meta, dict) or meta.get("version") != META_VERSION:
            version = meta.get("version") if isinstance(meta, dict) else None
            raise ModelError(f"{d}: neural model metadata version {version!r}"
                             f" is not {META_VERSION}; retrain the model")
        torch = _torch()
        try:
            params = dict(meta["params"])
            model = cls(**params)
            model._n_features = int(meta["n_features"])
            model.best_epoch_ = int(meta.get("best_epoch", 0))
            model.n_iter_ = int(meta.get("n_iter", 0))
            model.converged_ = bool(meta.get("converged", True))
            model.history_ = list(meta.get("history", []))
            state = torch.load(d / WEIGHTS_FILE, map_location="cpu", weights_only=True)
            net = _build_net(torch, model._n_features, model.params["hidden"], model.params["wide"],
                             model.params["dropout"])
            net.load_state_dict(state, strict=True)
        except ConfigError as e:
            raise ModelError(f"{d}: neural model parameters are invalid: {e}") from None
        except Exception as e:  # torch.load raises UnpicklingError, RuntimeError, EOFError, ... on bad files
            first = str(e).strip().splitlines()[0] if str(e).strip() else ""
            raise ModelError(f"{d}: cannot read the neural model's weights: {type(e).__name__}: {first}") from None
        for name, v in state.items():
            if not torch.isfinite(v).all():
                raise ModelError(f"{d}: neural model weights are damaged ({name} is not finite)")
        model.net = net.eval()
        return model


def _gather(cols_all, indptr: np.ndarray, lengths: np.ndarray, b: np.ndarray):
    """Concatenated column indices of rows ``b`` (CSR segments, in that order) as a tensor."""
    import torch

    total = int(lengths[b].sum())
    starts = indptr[b]
    offs = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(lengths[b]) - lengths[b], lengths[b])
    return cols_all[torch.from_numpy(np.repeat(starts, lengths[b]) + offs)]


def make_neural_model(params: Mapping[str, Any], seed: int) -> NeuralFactorModel:
    """The registry factory: ``params`` is the config's ``model`` section."""
    try:
        import torch  # noqa: F401
    except ImportError as e:
        raise ConfigError(f"model.kind: neural needs torch ({e}); {INSTALL_HINT}") from None
    neural = dict(params.get("neural") or {})
    return NeuralFactorModel(**_check_params(neural), class_weight=params.get("class_weight", "none"),
                             positive_weight=params.get("positive_weight", 1.0), seed=seed)


def validation_rows(featurizer: Any, examples: Iterable[Any], space_of: Callable[[Any], Any]
                    ) -> tuple[sparse.csr_matrix, np.ndarray, np.ndarray]:
    """(X, y, weight) of ``examples`` (e.g. the dev split) in a *frozen* featurizer's columns,
    merged like the training rows; features the featurizer never saw are dropped.
    Pass it as ``NeuralFactorModel.fit(..., validation=...)``."""
    from scipy import sparse

    from .dataset import build_training_rows

    if not featurizer.fitted:
        raise ModelError("validation_rows needs a fitted (frozen) featurizer")
    rows = build_training_rows(featurizer, examples, space_of)
    col_of = featurizer.index.lookup(rows.feature_keys)
    X = rows.X.tocoo()
    keep = col_of[X.col] >= 0
    Xv = sparse.csr_matrix((X.data[keep], (X.row[keep], col_of[X.col[keep]])),
                           shape=(X.shape[0], featurizer.n_features))
    Xv.sum_duplicates()
    Xv.sort_indices()
    return Xv, rows.y, rows.weight


register_model_schema(KIND, NEURAL_SCHEMA)
register_model_kind(KIND, NeuralFactorModel, make_neural_model)
