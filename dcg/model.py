"""The factor model interface: p(phi_ij = true | features of phrase i, symbol j, children, world).

Inference and training see a factor model only through :class:`FactorModel`:
it is fitted on a sparse binary feature matrix (one row per (phrase, symbol)
example, optionally weighted) and returns log-probabilities of "true" and
"false" for new rows. The features come from :mod:`features`; the model does
not know what they mean, so any binary classifier over sparse rows fits:
the log-linear model here (the DCG's), or a neural model registered as
``neural`` by another module with :func:`register_model_kind`.

A model saves itself into a directory it owns (``save(dir)``; only arrays and
JSON, no pickles) and is rebuilt by its class's ``load(dir)``; :func:`load_model`
dispatches on the ``kind`` recorded there.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from .errors import ConfigError, ModelError
from .readers import load_json_file, load_npz

if TYPE_CHECKING:   # scipy.sparse is imported where a matrix is made: about 0.2 s of every start-up
    from scipy import sparse

FACTOR_FILE = "factor.json"


@runtime_checkable
class FactorModel(Protocol):
    """A binary classifier over sparse feature rows.

    * ``fit(X, y, sample_weight=None) -> self``: X is (n_rows, n_features)
      scipy CSR with 0/1 entries, y booleans, weights non-negative (identical
      training rows are merged into one with their count as weight).
    * ``log_proba(X) -> ndarray (n_rows, 2)``: columns log p(false), log p(true).
    * ``predict_proba(X) -> ndarray (n_rows,)``: p(true).
    * ``save(directory)`` / ``load(directory)`` (classmethod): files inside
      ``directory`` plus a ``factor.json`` naming the kind (written by
      :func:`save_model`).
    * ``kind``: the registry name; ``n_features``: the width it was fitted on.
    """

    kind: str

    @property
    def n_features(self) -> int: ...

    def fit(self, X: sparse.csr_matrix, y: np.ndarray,
            sample_weight: np.ndarray | None = None) -> FactorModel: ...

    def log_proba(self, X: sparse.csr_matrix) -> np.ndarray: ...

    def predict_proba(self, X: sparse.csr_matrix) -> np.ndarray: ...

    def save(self, directory: str | os.PathLike[str]) -> None: ...

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> FactorModel: ...


@runtime_checkable
class RowScoringModel(Protocol):
    """Optional fast path: ``log_proba_rows(rows, cols, n_rows)`` equals
    ``log_proba(X)`` for the binary matrix X whose nonzeros are (rows[i], cols[i])
    (pairs unique). Lets inference skip building a CSR matrix per phrase."""

    def log_proba_rows(self, rows: np.ndarray, cols: np.ndarray, n_rows: int) -> np.ndarray: ...


@runtime_checkable
class LinearRows(Protocol):
    """A feature matrix known by its products, for a linear model to fit on without the
    matrix itself: ``shape`` (rows, features), ``matvec(w)`` = X @ w, ``rmatvec(g)`` = X.T @ g
    (:class:`train.dataset.FactoredRows`: training rows factored by phrase and symbol).
    Optionally ``duplicate_columns()`` -> (group of each column, number of groups), columns
    of one group being identical: the fit then optimises one weight per group."""

    shape: tuple[int, int]

    def matvec(self, w: np.ndarray) -> np.ndarray: ...

    def rmatvec(self, g: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class LinearFactor(Protocol):
    """Optional: a model whose logit is ``X @ coef + intercept``; ``linear_weights()`` returns
    (coef, intercept). Inference then scores phrases from factored features without
    building matrices (:meth:`features.featurizer.Featurizer.linear_logits`)."""

    def linear_weights(self) -> tuple[np.ndarray, float]: ...


#: kind -> factory taking the config's ``model`` section (a mapping) and the seed.
_FACTORIES: dict[str, Callable[[Mapping[str, Any], int], FactorModel]] = {}
#: kind -> class with ``load``.
_CLASSES: dict[str, type[FactorModel]] = {}


def register_model_kind(kind: str, cls: type[FactorModel],
                        factory: Callable[[Mapping[str, Any], int], FactorModel]) -> None:
    """Make ``model.kind: <kind>`` buildable and loadable (another module registers ``neural``)."""
    _FACTORIES[kind] = factory
    _CLASSES[kind] = cls


def model_kinds() -> list[str]:
    return sorted(_FACTORIES)


def make_model(kind: str, params: Mapping[str, Any], seed: int = 0) -> FactorModel:
    """A new, unfitted factor model of ``kind`` configured from the ``model`` config section."""
    factory = _FACTORIES.get(kind)
    if factory is None:
        raise ConfigError(f"model.kind: no factor model {kind!r} is available; "
                          f"available: {model_kinds()}")
    return factory(params, seed)


def save_model(model: FactorModel, directory: str | os.PathLike[str]) -> None:
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    model.save(d)
    (d / FACTOR_FILE).write_text(json.dumps({"kind": model.kind, "n_features": model.n_features}),
                                 encoding="utf-8")


def load_model(directory: str | os.PathLike[str]) -> FactorModel:
    d = Path(directory)
    meta = load_json_file(d / FACTOR_FILE, what="factor model", error=ModelError)
    kind = meta.get("kind") if isinstance(meta, dict) else None
    if not isinstance(kind, str):
        raise ModelError(f"{d / FACTOR_FILE}: damaged: it must be a JSON object naming the factor "
                         "model kind; retrain the model")
    cls = _CLASSES.get(kind)
    if cls is None:
        raise ModelError(f"{d}: factor model kind {kind!r} is not available here "
                         f"(available: {model_kinds()}); install its extra")
    model = cls.load(d)
    if model.n_features != meta.get("n_features"):
        raise ModelError(f"{d}: factor model has {model.n_features} features, "
                         f"{FACTOR_FILE} says {meta.get('n_features')}")
    return model


def log_sigmoid_pair(z: np.ndarray) -> np.ndarray:
    """(n, 2) array of log(1 - sigmoid(z)), log sigmoid(z), computed stably."""
    out = np.empty((z.shape[0], 2))
    out[:, 0] = -np.logaddexp(0.0, z)
    out[:, 1] = -np.logaddexp(0.0, -z)
    return out


def class_sample_weights(y: np.ndarray, sample_weight: np.ndarray | None, class_weight: str,
                         positive_weight: float) -> np.ndarray:
    """Per-row weights: ``sample_weight`` (default 1), re-balanced so each class carries half the
    total weight when ``class_weight == "balanced"``, true rows then scaled by ``positive_weight``."""
    w = np.ones(y.shape[0]) if sample_weight is None else np.asarray(sample_weight, dtype=float).copy()
    if w.shape != y.shape or (w < 0).any():
        raise ValueError("sample_weight must be non-negative, one per row")
    if class_weight == "balanced":
        total, pos = w.sum(), w[y].sum()
        neg = total - pos
        if pos > 0 and neg > 0:
            w[y] *= total / (2 * pos)
            w[~y] *= total / (2 * neg)
    w[y] *= positive_weight
    return w


class LogLinearFactorModel:
    """The DCG's log-linear factor: p(true) = sigmoid(w . f + b) over binary features f.

    Fitted by L2-regularised conditional log-likelihood with scikit-learn's
    L-BFGS logistic regression on a sparse matrix, or, on :class:`LinearRows`, with the
    same objective and the same L-BFGS-B settings on the rows' products (the training
    rows' factored form: several times faster per iteration than the matrix).
    Parameters (the config's ``model`` section):

    * ``C`` (> 0): inverse regularisation strength, as in scikit-learn;
    * ``class_weight``: ``none`` or ``balanced`` (weights computed from the
      *weighted* counts, since merged duplicate rows carry counts);
    * ``positive_weight`` (> 0): extra weight on true examples (most symbols
      of a space are false for a phrase);
    * ``max_iter``, ``tol``: optimiser budget and tolerance;
    * ``n_threads``: threads the optimiser may use (1 by default).
    """

    kind = "loglinear"
    WEIGHTS_FILE = "weights.npz"
    fits_linear_rows = True     # :meth:`fit` takes :class:`LinearRows` too

    def __init__(self, C: float = 10.0, class_weight: str = "none", positive_weight: float = 1.0,
                 max_iter: int = 1000, tol: float = 1e-6, n_threads: int = 1):
        if not (isinstance(C, (int, float)) and C > 0):
            raise ConfigError(f"model.C must be a positive number, got {C!r}")
        if class_weight not in ("none", "balanced"):
            raise ConfigError(f"model.class_weight must be 'none' or 'balanced', got {class_weight!r}")
        if not (isinstance(positive_weight, (int, float)) and positive_weight > 0):
            raise ConfigError(f"model.positive_weight must be a positive number, got {positive_weight!r}")
        if not (isinstance(max_iter, int) and max_iter > 0):
            raise ConfigError(f"model.max_iter must be a positive integer, got {max_iter!r}")
        self.C = float(C)
        self.class_weight = class_weight
        self.positive_weight = float(positive_weight)
        self.max_iter = max_iter
        if not (isinstance(tol, (int, float)) and not isinstance(tol, bool) and 0 < tol < float("inf")):
            raise ConfigError(f"model.tol must be a positive number, got {tol!r}")
        self.tol = float(tol)
        if not (isinstance(n_threads, int) and n_threads > 0):
            raise ConfigError(f"model.n_threads must be a positive integer, got {n_threads!r}")
        self.n_threads = n_threads
        self.coef_: np.ndarray | None = None
        self.intercept_: float = 0.0
        self.n_iter_: int = 0
        self.converged_: bool = True

    @property
    def n_features(self) -> int:
        return 0 if self.coef_ is None else int(self.coef_.size)

    def get_params(self) -> dict[str, Any]:
        return {"C": self.C, "class_weight": self.class_weight, "positive_weight": self.positive_weight,
                "max_iter": self.max_iter, "tol": self.tol, "n_threads": self.n_threads}

    def fit(self, X: sparse.csr_matrix | LinearRows, y: np.ndarray,
            sample_weight: np.ndarray | None = None) -> LogLinearFactorModel:
        import warnings

        from sklearn.exceptions import ConvergenceWarning
        from sklearn.linear_model import LogisticRegression

        y = np.asarray(y, dtype=bool)
        if X.shape[0] != y.shape[0]:
            raise ValueError(f"X has {X.shape[0]} rows but y has {y.shape[0]}")
        w = class_sample_weights(y, sample_weight, self.class_weight, self.positive_weight)
        n_features = X.shape[1]
        if y.all() or not y.any():
            # One class only: no decision boundary to learn; predict the constant.
            self.coef_ = np.zeros(n_features)
            self.intercept_ = 30.0 if y.all() else -30.0
            return self
        from scipy import sparse
        from threadpoolctl import threadpool_limits

        if not sparse.issparse(X) and isinstance(X, LinearRows):
            with threadpool_limits(self.n_threads):
                return self._fit_rows(X, y, w)
        clf = LogisticRegression(C=self.C, solver="lbfgs", max_iter=self.max_iter, tol=self.tol)
        # One thread: the problem is small per iteration, and OpenMP threads fighting other
        # processes for cores made fitting 10x slower in wall time on a busy machine.
        with warnings.catch_warnings(record=True) as caught, threadpool_limits(self.n_threads):
            warnings.simplefilter("always", ConvergenceWarning)
            clf.fit(X, y, sample_weight=w)
        self.converged_ = not any(issubclass(c.category, ConvergenceWarning) for c in caught)
        self.coef_ = clf.coef_.ravel().astype(np.float64)
        self.intercept_ = float(clf.intercept_[0])
        self.n_iter_ = int(np.max(clf.n_iter_))
        return self

    def _fit_rows(self, X: LinearRows, y: np.ndarray, w: np.ndarray) -> LogLinearFactorModel:
        """scikit-learn's binary L-BFGS fit (``_logistic_regression_path``) on X's products:
        the mean weighted log-loss plus ||coef||^2 / (2 C sum(w)), intercept unpenalised,
        from zeros, with its L-BFGS-B options.

        Identical columns (``X.duplicate_columns()``) share one parameter u per group of k
        columns, each column's weight being u / sqrt(k): their scores sum to sqrt(k) u and
        their penalty to u^2, and the L2 optimum gives identical columns equal weights, so
        this is the same optimum with fewer variables (L-BFGS-B's own work is linear in them)."""
        from scipy import optimize
        from scipy.special import expit

        n_features = X.shape[1]
        duplicates = getattr(X, "duplicate_columns", None)
        if callable(duplicates):
            group, n_params = duplicates()
            factor = (1.0 / np.sqrt(np.bincount(group, minlength=n_params)))[group]
        else:
            group, n_params, factor = np.arange(n_features), n_features, np.ones(n_features)
        target = y.astype(np.float64)
        sw_sum = float(w.sum())
        l2 = 1.0 / (self.C * sw_sum)
        scaled = w / sw_sum

        def loss_gradient(coef: np.ndarray) -> tuple[float, np.ndarray]:
            weights = coef[:n_params]
            z = X.matvec(weights[group] * factor) + coef[-1]
            loss = float(scaled @ (np.logaddexp(0.0, z) - target * z)) + 0.5 * l2 * float(weights @ weights)
            pointwise = scaled * (expit(z) - target)
            grad = np.empty_like(coef)
            grad[:n_params] = np.bincount(group, weights=X.rmatvec(pointwise) * factor,
                                          minlength=n_params) + l2 * weights
            grad[-1] = pointwise.sum()
            return loss, grad

        result = optimize.minimize(loss_gradient, np.zeros(n_params + 1), method="L-BFGS-B", jac=True,
                                   options={"maxiter": self.max_iter, "maxls": 50, "gtol": self.tol,
                                            "ftol": 64 * np.finfo(float).eps})
        self.converged_ = result.status == 0
        self.coef_ = np.asarray(result.x[:n_params][group] * factor, dtype=np.float64)
        self.intercept_ = float(result.x[-1])
        self.n_iter_ = int(min(result.nit, self.max_iter))
        return self

    def _check(self, X: sparse.spmatrix) -> None:
        if self.coef_ is None:
            raise ModelError("the factor model is not fitted")
        if X.shape[1] != self.coef_.size:
            raise ModelError(f"feature matrix has {X.shape[1]} columns; the model has {self.coef_.size}")

    def decision_function(self, X: sparse.csr_matrix) -> np.ndarray:
        self._check(X)
        z: np.ndarray = X @ self.coef_ + self.intercept_
        return z

    def log_proba(self, X: sparse.csr_matrix) -> np.ndarray:
        return log_sigmoid_pair(self.decision_function(X))

    def predict_proba(self, X: sparse.csr_matrix) -> np.ndarray:
        p: np.ndarray = np.exp(self.log_proba(X)[:, 1])
        return p

    def linear_weights(self) -> tuple[np.ndarray, float]:
        """:class:`LinearFactor`: the weight vector and the intercept."""
        if self.coef_ is None:
            raise ModelError("the factor model is not fitted")
        return self.coef_, self.intercept_

    def log_proba_rows(self, rows: np.ndarray, cols: np.ndarray, n_rows: int) -> np.ndarray:
        """:class:`RowScoringModel` fast path: a sparse dot product as one bincount."""
        if self.coef_ is None:
            raise ModelError("the factor model is not fitted")
        z = np.bincount(rows, weights=self.coef_[cols], minlength=n_rows) + self.intercept_
        return log_sigmoid_pair(z)

    def save(self, directory: str | os.PathLike[str]) -> None:
        if self.coef_ is None:
            raise ModelError("cannot save an unfitted factor model")
        d = Path(directory)
        np.savez(d / self.WEIGHTS_FILE, coef=self.coef_, intercept=np.array([self.intercept_]))
        (d / "loglinear.json").write_text(json.dumps(self.get_params()), encoding="utf-8")

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> LogLinearFactorModel:
        d = Path(directory)
        params = load_json_file(d / "loglinear.json", what="log-linear parameters", error=ModelError)
        z = load_npz(d / cls.WEIGHTS_FILE, what="log-linear weights", error=ModelError)
        try:
            coef = np.asarray(z["coef"], dtype=np.float64)
            intercept = float(np.asarray(z["intercept"]).ravel()[0])
        except (ValueError, KeyError, TypeError, IndexError) as e:
            raise ModelError(f"{d}: cannot read the log-linear weights: {type(e).__name__}: {e}") from None
        if not isinstance(params, dict) or set(params) - {"C", "class_weight", "positive_weight",
                                                          "max_iter", "tol", "n_threads"}:
            raise ModelError(f"{d / 'loglinear.json'}: damaged: not the log-linear model's parameters")
        if coef.ndim != 1 or not np.all(np.isfinite(coef)) or not np.isfinite(intercept):
            raise ModelError(f"{d}: log-linear weights are damaged (not a finite 1-d vector)")
        try:
            model = cls(**params)
        except ConfigError as e:
            raise ModelError(f"{d / 'loglinear.json'}: damaged parameters: {e}; retrain the model") from None
        model.coef_, model.intercept_ = coef, intercept
        return model


def _loglinear_factory(params: Mapping[str, Any], seed: int) -> FactorModel:
    # L-BFGS on a convex objective is deterministic: the seed is not needed.
    keys = ("C", "class_weight", "positive_weight", "max_iter", "tol", "n_threads")
    return LogLinearFactorModel(**{k: params[k] for k in keys if k in params})


register_model_kind("loglinear", LogLinearFactorModel, _loglinear_factory)
