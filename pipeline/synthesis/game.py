"""The symbolic game of a GR(1) spec: BDDs of its sections over ``x, y, x', y'``.

Positions are valuations of the current variables ``(x, y)``; a move of the
environment picks ``x'``, then the system picks ``y'``. The controllable
predecessor of a set of *transitions* ``T`` (slugs' ``cox``) is::

    cox(T) = \\A x'. \\E y'. (rho_e -> T)
           = \\A x'. (~rho_e \\/ \\E y'. T)          (rho_e does not mention y')

computed with a relational product for ``\\E y'`` and ``or_forall`` for ``\\A x'``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .bdd import BDDBackend, BDDNode, Manager, get_manager
from .formula import Algebra, Formula
from .spec import CheckedSpec, GR1Spec, check_spec


def spec_variables(spec: GR1Spec) -> tuple[str, ...]:
    """BDD variable order: every bit next to its primed copy, inputs first (as slugs)."""
    out: list[str] = []
    for name in spec.inputs + spec.outputs:
        out.append(name)
        out.append(name + "'")
    return tuple(out)


@dataclass
class Game:
    """BDDs of a spec's sections and the variable sets of the game."""

    mgr: Manager
    spec: GR1Spec
    x: tuple[str, ...]
    y: tuple[str, ...]
    xp: tuple[str, ...]
    yp: tuple[str, ...]
    env_init: BDDNode
    sys_init: BDDNode
    env_trans: BDDNode
    sys_trans: BDDNode
    #: ``A_i`` (``[1]`` if the spec has none, as slugs adds TRUE).
    env_liveness: list[BDDNode]
    #: ``G_j`` (``[1]`` if the spec has none).
    sys_liveness: list[BDDNode]
    #: ``~rho_e`` (computed from ``env_trans``).
    not_env_trans: BDDNode = field(init=False)
    prime_map: dict[str, str] = field(default_factory=dict)
    unprime_map: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.not_env_trans = ~self.env_trans
        self.prime_map = {v: v + "'" for v in self.x + self.y}
        self.unprime_map = {v + "'": v for v in self.x + self.y}

    @property
    def bdd(self) -> BDDBackend:
        return self.mgr.bdd

    @property
    def pre(self) -> tuple[str, ...]:
        return self.x + self.y

    @property
    def post(self) -> tuple[str, ...]:
        return self.xp + self.yp

    def prime(self, u: BDDNode) -> BDDNode:
        """``u[x, y := x', y']`` (a set of positions as a set of targets)."""
        return self.mgr.rename(u, self.prime_map)

    def unprime(self, u: BDDNode) -> BDDNode:
        """``u[x', y' := x, y]``."""
        return self.mgr.rename(u, self.unprime_map)

    def cox(self, targets: BDDNode) -> BDDNode:
        """``\\A x'. \\E y'. (rho_e -> rho_s /\\ targets)``: positions from which the
        system can force a transition in ``rho_s /\\ targets`` (or ``rho_e`` fails)."""
        w = self.mgr.and_exists(self.sys_trans, targets, self.yp)
        return self.mgr.or_forall(self.not_env_trans, w, self.xp)

    def cox_of_system_moves(self, moves: BDDNode) -> BDDNode:
        """``\\A x'. (rho_e -> \\E y'. moves)`` for ``moves`` that already include ``rho_s``."""
        return self.mgr.or_forall(self.not_env_trans, self.mgr.exist(self.yp, moves), self.xp)


def _bdd_algebra(mgr: Manager) -> Algebra[BDDNode]:
    return Algebra(var=mgr.var, const=lambda b: mgr.true if b else mgr.false,
                   neg=lambda a: ~a, conj=lambda a, b: a & b, disj=lambda a, b: a | b, xor=mgr.xor)


def formula_bdd(mgr: Manager, f: Formula) -> BDDNode:
    """The BDD of formula ``f`` on ``mgr`` (cached per manager)."""
    cache = mgr.formula_cache
    u = cache.get(f.text)
    if u is None:
        u = f.evaluate(_bdd_algebra(mgr))
        if len(cache) > 4096:
            cache.clear()
        cache[f.text] = u
    return u


def build_game(spec: GR1Spec | CheckedSpec, backend: str | None = None, *,
               fresh_manager: bool = False, reordering: bool = True) -> Game:
    """Check ``spec`` and build its game on a (possibly reused) manager."""
    checked = spec if isinstance(spec, CheckedSpec) else check_spec(spec)
    spec = checked.spec
    mgr = get_manager(spec_variables(spec), backend, fresh=fresh_manager, reordering=reordering)
    f = checked.formulas

    def conj(section: str) -> BDDNode:
        u = mgr.true
        for g in f[section]:
            u = u & formula_bdd(mgr, g)
        return u

    env_live = [formula_bdd(mgr, g) for g in f["env_liveness"]] or [mgr.true]
    sys_live = [formula_bdd(mgr, g) for g in f["sys_liveness"]] or [mgr.true]
    return Game(mgr=mgr, spec=spec, x=spec.inputs, y=spec.outputs,
                xp=tuple(v + "'" for v in spec.inputs), yp=tuple(v + "'" for v in spec.outputs),
                env_init=conj("env_init"), sys_init=conj("sys_init"),
                env_trans=conj("env_trans"), sys_trans=conj("sys_trans"),
                env_liveness=env_live, sys_liveness=sys_live)
