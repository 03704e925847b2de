"""BDD backend selection and managers.

``dd.cudd`` (CUDD, with dynamic variable reordering) is used when it imports;
otherwise, or when asked for, the pure-Python ``dd.autoref``. The backend is
chosen by the ``backend`` argument, else the environment variable
``DCG_BDD_BACKEND`` (``cudd`` or ``autoref``), else ``cudd`` if available.

Managers are cheap to get: a manager of a small spec is kept per (backend,
variable list) and handed out again for a spec over the same variables (the
path the robot executive takes: the same inputs/outputs, re-synthesised often);
large specs get a fresh manager, so their nodes are freed with the result.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from types import ModuleType
from typing import Protocol, Self, cast

from .errors import SynthesisError

BACKENDS = ("cudd", "autoref")
ENV_VAR = "DCG_BDD_BACKEND"


class BDDNode(Protocol):
    """A BDD of either backend (``dd.autoref.Function``, ``dd.cudd.Function``): the operations the
    games and strategies use. Nodes only meet nodes of their own manager."""

    def __and__(self, other: Self, /) -> Self: ...

    def __or__(self, other: Self, /) -> Self: ...

    def __invert__(self) -> Self: ...

    def __eq__(self, other: object, /) -> bool: ...

    def __ne__(self, other: object, /) -> bool: ...

    def __hash__(self) -> int: ...

    def __len__(self) -> int: ...

    @property
    def level(self) -> int: ...

    @property
    def var(self) -> str | None:
        """The variable a non-terminal node tests (``None`` at a terminal)."""

    @property
    def low(self) -> Self | None:
        """The else-branch of a non-terminal node, before :attr:`negated` (``None`` at a terminal)."""

    @property
    def high(self) -> Self | None: ...

    @property
    def negated(self) -> bool: ...


class BDDBackend(Protocol):
    """A backend's manager (``dd.autoref.BDD``, ``dd.cudd.BDD``) as :class:`Manager` uses it."""

    @property
    def true(self) -> BDDNode: ...

    @property
    def false(self) -> BDDNode: ...

    def declare(self, *variables: str) -> None: ...

    def configure(self, *, reordering: bool) -> object: ...

    def var(self, name: str, /) -> BDDNode: ...

    def level_of_var(self, name: str, /) -> int: ...

    def exist(self, qvars: Iterable[str], u: BDDNode, /) -> BDDNode: ...

    def forall(self, qvars: Iterable[str], u: BDDNode, /) -> BDDNode: ...

    def let(self, definitions: Mapping[str, str] | Mapping[str, bool], u: BDDNode, /) -> BDDNode: ...

    def apply(self, op: str, u: BDDNode, v: BDDNode, /) -> BDDNode: ...

    def cube(self, dvars: Mapping[str, bool], /) -> BDDNode: ...

    def count(self, u: BDDNode, /, nvars: int) -> int: ...

    def __len__(self) -> int: ...


#: ``\E qvars: u /\ v`` or ``\A qvars: u \/ v``, with the quantified variables last (as CUDD's).
Quantified = Callable[[BDDNode, BDDNode, Iterable[str]], BDDNode]

_cudd_module: ModuleType | None = None
_cudd_checked = False


def _cudd() -> ModuleType | None:
    """The ``dd.cudd`` module, or ``None`` if it cannot be imported."""
    global _cudd_module, _cudd_checked
    if not _cudd_checked:
        _cudd_checked = True
        try:
            import dd.cudd as m
            _cudd_module = m
        except ImportError:
            _cudd_module = None
    return _cudd_module


def resolve_backend(backend: str | None = None) -> str:
    """The backend to use: ``backend``, ``$DCG_BDD_BACKEND`` or the best available."""
    name = backend or os.environ.get(ENV_VAR) or ("cudd" if _cudd() is not None else "autoref")
    name = name.strip().lower()
    if name not in BACKENDS:
        raise SynthesisError(f"unknown BDD backend {name!r}; choose one of {', '.join(BACKENDS)}")
    if name == "cudd" and _cudd() is None:
        if backend == "cudd":
            raise SynthesisError("BDD backend 'cudd' requested but dd.cudd cannot be imported")
        name = "autoref"
    return name


@dataclass
class Manager:
    """A BDD manager with the operations the games need, for either backend.

    Variables are declared in the order ``x1 x1' x2 x2' ... y1 y1' ...``
    (each variable next to its primed copy, as slugs declares them).
    """

    backend: str
    bdd: BDDBackend
    variables: tuple[str, ...]
    #: Cache of formula text -> BDD (formulas of specs solved on this manager).
    formula_cache: dict[str, BDDNode] = field(default_factory=dict)
    _and_exists: Quantified = field(init=False, repr=False)
    _or_forall: Quantified = field(init=False, repr=False)

    def __post_init__(self) -> None:
        m = _cudd() if self.backend == "cudd" else None
        if m is not None:
            self._and_exists = m.and_exists
            self._or_forall = m.or_forall
        else:
            bdd = self.bdd
            self._and_exists = lambda u, v, qvars: bdd.exist(qvars, u & v)
            self._or_forall = lambda u, v, qvars: bdd.forall(qvars, u | v)

    @property
    def true(self) -> BDDNode:
        return self.bdd.true

    @property
    def false(self) -> BDDNode:
        return self.bdd.false

    def var(self, name: str) -> BDDNode:
        return self.bdd.var(name)

    def exist(self, qvars: Iterable[str], u: BDDNode) -> BDDNode:
        """``\\E qvars: u``."""
        return self.bdd.exist(qvars, u)

    def forall(self, qvars: Iterable[str], u: BDDNode) -> BDDNode:
        """``\\A qvars: u``."""
        return self.bdd.forall(qvars, u)

    def and_exists(self, u: BDDNode, v: BDDNode, qvars: Iterable[str]) -> BDDNode:
        """``\\E qvars: u /\\ v`` (relational product, without building ``u /\\ v``)."""
        return self._and_exists(u, v, qvars)

    def or_forall(self, u: BDDNode, v: BDDNode, qvars: Iterable[str]) -> BDDNode:
        """``\\A qvars: u \\/ v``."""
        return self._or_forall(u, v, qvars)

    def rename(self, u: BDDNode, mapping: dict[str, str]) -> BDDNode:
        """Substitute variables for variables (e.g. priming ``x -> x'``)."""
        return self.bdd.let(mapping, u)

    def restrict(self, u: BDDNode, values: dict[str, bool]) -> BDDNode:
        """Cofactor ``u`` by a partial assignment."""
        return self.bdd.let(values, u)

    def cube(self, values: dict[str, bool]) -> BDDNode:
        """The conjunction of the literals of a partial assignment."""
        return self.bdd.cube(values)

    def xor(self, u: BDDNode, v: BDDNode) -> BDDNode:
        return self.bdd.apply("xor", u, v)

    def count(self, u: BDDNode, nvars: int) -> int:
        """The number of assignments of ``nvars`` variables that satisfy ``u``."""
        return int(self.bdd.count(u, nvars=nvars))

    def level_of_var(self, name: str) -> int:
        return self.bdd.level_of_var(name)

    def copy_to(self, u: BDDNode, target: Manager, cache: dict[int, BDDNode]) -> BDDNode:
        """``u`` in ``target``'s BDD (``cache`` shares the copied nodes between calls)."""
        return _copy_bdd(u, target.bdd, cache)

    def set_reordering(self, enabled: bool) -> None:
        self.bdd.configure(reordering=enabled)

    def node_count(self) -> int:
        return len(self.bdd)


_SMALL_VARS = 24  # at most this many (primed and unprimed) bits: a small manager
_CACHED_VARS = 64  # managers of at most this many bits are kept for reuse (large ones are not)
_CACHE_SIZE = 16
_managers: OrderedDict[tuple[str, tuple[str, ...]], Manager] = OrderedDict()


def _copy_function() -> Callable[[BDDNode, BDDBackend, dict[int, BDDNode]], BDDNode]:
    """``dd._copy.copy_bdd``, typed as used here: it walks a node's ``low``/``high``/``var``/``negated``
    and calls the target's ``var``/``ite``/``true``/``false``, which both backends have; dd types its
    arguments with protocols of its own, which this module's do not claim to be."""
    from dd._copy import copy_bdd

    return cast(Callable[[BDDNode, BDDBackend, dict[int, BDDNode]], BDDNode], copy_bdd)


def _copy_bdd(u: BDDNode, target: BDDBackend, cache: dict[int, BDDNode]) -> BDDNode:
    return _copy_function()(u, target, cache)


def get_manager(variables: tuple[str, ...], backend: str | None = None, *, fresh: bool = False,
                reordering: bool = True, group_pairs: bool = True) -> Manager:
    """A manager with ``variables`` declared in this order (reused unless ``fresh``).

    ``group_pairs``: for CUDD and larger specs, make each (bit, primed bit) pair
    a reordering group, so sifting moves them together.
    """
    name = resolve_backend(backend)
    key = (name, variables)
    fresh = fresh or len(variables) > _CACHED_VARS
    if not fresh and key in _managers:
        _managers.move_to_end(key)
        return _managers[key]
    m = _cudd() if name == "cudd" else None
    bdd: BDDBackend
    if m is not None:
        cudd_bdd = m.BDD(memory_estimate=2 ** 24, initial_cache_size=2 ** 12) if len(variables) <= _SMALL_VARS \
            else m.BDD()
        cudd_bdd.declare(*variables)
        if group_pairs and len(variables) > _SMALL_VARS and len(variables) % 2 == 0:
            # Keep every bit next to its primed copy during reordering (CUDD group sifting):
            # halves the sifting work and keeps the interleaved order that renaming likes.
            cudd_bdd.group({v: 2 for v in variables[::2]})
        if len(variables) > _SMALL_VARS:
            # Sifting may grow the BDDs by at most 10% while moving a variable (CUDD's
            # default is 20%); slugs' manager takes this "reorderingMaxBlowup" parameter
            # too. Halves the reordering time on AMBA 4/5 and lowers the peak node count.
            cudd_bdd.configure(max_growth=1.1)
        bdd = cudd_bdd
    else:
        import dd.autoref as autoref
        # autoref's methods take its own Function, the protocol any BDDNode: the manager only ever
        # hands a backend the nodes that backend made
        bdd = cast(BDDBackend, autoref.BDD())
        bdd.declare(*variables)
    bdd.configure(reordering=reordering)
    mgr = Manager(name, bdd, variables)
    if not fresh:
        _managers[key] = mgr
        while len(_managers) > _CACHE_SIZE:
            _managers.popitem(last=False)
    return mgr


def clear_manager_cache() -> None:
    """Forget the reusable managers (their BDDs stay valid while referenced)."""
    _managers.clear()
