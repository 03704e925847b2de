"""The GR(1) fixpoints, computed as slugs computes them (transition-based liveness).

Notation: ``rho_e``/``rho_s`` the safety relations, ``A_i`` the environment
liveness assumptions, ``G_j`` the system liveness guarantees, ``P'`` the set
``P`` over the primed (next-state) variables, and ``cox`` the controllable
predecessor of a set of transitions (:meth:`Game.cox`)::

    cox(T) = \\A x'. \\E y'. (rho_e -> rho_s /\\ T)

System winning positions (Bloem, Jobstmann, Piterman, Pnueli, Sa'ar 2012,
transition-based as in slugs)::

    W = nu Z. AND_j mu Y. OR_i nu X. cox( (G_j /\\ Z') \\/ Y' \\/ (~A_i /\\ X') )

Environment winning positions (slugs' ``--counterStrategy``)::

    W_env = mu Z. OR_j nu Y. AND_i mu X.
            \\A y'. (rho_e /\\ (rho_s -> ((~G_j \\/ Z') /\\ Y' /\\ (X' \\/ A_i))))  projected \\E x'

Realizability, for the chosen initial-state semantics::

    default (slugs):      \\A x. theta_e -> \\E y. (theta_s /\\ W)
    robotics (slugs
    --sysInitRoboticsSemantics):  \\A x, y. (theta_e /\\ theta_s) -> W
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .bdd import BDDNode
from .game import Game


@dataclass
class StrategyEntry:
    """One element of slugs' ``strategyDumpingData``: transitions preferred for goal ``goal``.

    The transitions are ``rho_s /\\ targets`` (``targets`` over ``x y x' y'``;
    ``rho_s`` is left implicit so that it is not conjoined per entry). ``cases``
    is ``\\E y'. rho_s /\\ targets``: where the entry offers a move (``None``
    until needed).
    """

    goal: int
    targets: BDDNode
    cases: BDDNode | None = None

    def moves_available(self, game: Game) -> BDDNode:
        if self.cases is None:
            self.cases = game.mgr.and_exists(game.sys_trans, self.targets, game.yp)
        return self.cases


@dataclass
class GR1Solution:
    """Winning positions of the system and the data to extract a strategy from."""

    winning: BDDNode
    entries: list[StrategyEntry]
    #: Goals cycled through by the strategy's goal counter (``G_j``; in cooperative
    #: mode followed by the modified environment liveness assumptions).
    goals: list[BDDNode]
    iterations: dict[str, int] = field(default_factory=dict)


def solve_gr1(game: Game, *, recycle: bool = True, split_cases: bool = False) -> GR1Solution:
    """Greatest fixpoint ``Z`` of the GR(1) game (see the module docstring).

    With ``recycle`` the innermost ``nu X`` starts from its value in the previous
    iteration of ``Z`` (same ``j``, ``Y``-iteration and ``i``) instead of TRUE; as
    ``Z`` only shrinks, that value is an upper bound of the new fixpoint, so the
    result is the same (slugs' ``--fixedPointRecycling``).

    With ``split_cases`` the relational product is distributed over the targets::

        \\E y'. rho_s /\\ (L \\/ (X' /\\ ~A_i))
          = (\\E y'. rho_s /\\ L) \\/ (\\E y'. (rho_s /\\ ~A_i) /\\ X')

    so the part for ``L`` is computed once per ``Y``-iteration (more memory, about
    the same time on AMBA; off by default).
    """
    mgr = game.mgr
    true, false = mgr.true, mgr.false
    not_a = [~a for a in game.env_liveness]
    split = split_cases
    sys_not_a = [game.sys_trans & na for na in not_a] if split else []
    goals = game.sys_liveness
    z = true
    # X values of the previous iteration of Z, by (j, Y-iteration k, i); and the
    # number of Y-iterations goal j took then.
    previous: dict[tuple[int, int, int], BDDNode] = {}
    previous_rounds: dict[int, int] = {}
    counts = {"Z": 0, "Y": 0, "X": 0}
    yp, xp, not_e = game.yp, game.xp, game.not_env_trans
    while True:
        counts["Z"] += 1
        entries: list[StrategyEntry] = []
        current: dict[tuple[int, int, int], BDDNode] = {}
        rounds: dict[int, int] = {}
        next_z = true
        z_primed = game.prime(z)
        for j, g in enumerate(goals):
            live = g & z_primed
            live_cases = mgr.and_exists(game.sys_trans, live, yp) if split else false   # read only if split
            y = false
            k = 0
            while True:
                counts["Y"] += 1
                if k > 0:
                    y_primed = game.prime(y)
                    live = live | y_primed
                    if split:
                        live_cases = live_cases | mgr.and_exists(game.sys_trans, y_primed, yp)
                good = y
                for i, na in enumerate(not_a):
                    x = true
                    if recycle and j in previous_rounds:
                        # Y_k(new) <= Y_k(old), and beyond the old rounds <= Y(old)
                        x = previous[(j, min(k, previous_rounds[j] - 1), i)]
                    while True:
                        counts["X"] += 1
                        # X := cox(live \/ (X' /\ ~A_i)), i.e. \A x'. (~rho_e \/ cases) with
                        # cases = \E y'. rho_s /\ (live \/ (X' /\ ~A_i)) (kept for the strategy)
                        x_primed = game.prime(x)
                        if split:
                            cases = live_cases | mgr.and_exists(sys_not_a[i], x_primed, yp)
                        else:
                            cases = mgr.and_exists(game.sys_trans, live | (x_primed & na), yp)
                        new_x = mgr.or_forall(not_e, cases, xp)
                        if new_x == x:
                            break
                        x = new_x
                    if recycle:
                        current[(j, k, i)] = x
                    good = good | x
                    entries.append(StrategyEntry(j, live | (x_primed & na), cases))
                k += 1
                if good == y:
                    break
                y = good
            rounds[j] = k
            next_z = next_z & y
        if next_z == z:
            break
        z = next_z
        previous, previous_rounds = current, rounds
    return GR1Solution(z, entries, list(goals), counts)


def solve_cooperative(game: Game) -> GR1Solution:
    """slugs' ``--cooperativeGR1Strategy`` (Ehlers, Koenighofer, Bloem, IROS 2015).

    Like :func:`solve_gr1`, but (1) the system may only take transitions into
    positions that are not dead ends of the environment::

        rho_s^nd = rho_s /\\ (\\E x' y'. rho_e)'

    (2) inside ``nu X`` it only counts on staying outside ``A_i`` where the
    environment *can* still reach a live transition (cooperation)::

        X := cox( rho_e /\\ rho_s^nd /\\ (live \\/ ((X /\\ C)' /\\ ~A_i)) )
             with C = mu C. \\E x' y'. (rho_e /\\ rho_s^nd /\\ (live \\/ ((X /\\ C)' /\\ ~A_i)))

    and (3) every environment liveness assumption ``A_a`` must be reachable
    cooperatively, with the system able to stay winning, from every position::

        Z := Z_goals /\\ AND_a mu R. \\E x' y'. T_a,
        T_a = mu T. (A_a \\/ R') /\\ rho_e /\\ rho_s^nd /\\ Z_goals /\\ Z_goals'

    The assumptions become extra goals ``A_a \\/ ~T_a`` of the strategy's goal
    counter, so the strategy offers the environment a way to satisfy them.
    """
    mgr = game.mgr
    true, false = mgr.true, mgr.false
    post = game.post
    e = game.env_trans
    non_dead_end = game.sys_trans & game.prime(mgr.exist(post, e))
    safe = non_dead_end & e
    assumptions = game.env_liveness
    not_a = [~a for a in assumptions]
    goals = game.sys_liveness
    n_goals = len(goals)
    counts = {"Z": 0, "Y": 0, "X": 0, "C": 0}
    z = true
    towards: list[BDDNode] = [false] * len(assumptions)
    while True:
        counts["Z"] += 1
        entries: list[StrategyEntry] = []
        next_z = true
        z_primed = game.prime(z)
        for j, g in enumerate(goals):
            live = g & z_primed
            y = false
            while True:
                counts["Y"] += 1
                live = live | game.prime(y)
                good = y
                for na in not_a:
                    x = true
                    while True:
                        counts["X"] += 1
                        c = false
                        progress = [live]
                        while True:
                            counts["C"] += 1
                            found = (live | (game.prime(x & c) & na)) & safe
                            progress.append(found)
                            new_c = mgr.exist(post, found)
                            if new_c == c:
                                break
                            c = new_c
                        new_x = game.cox_of_system_moves(found)
                        if new_x == x:
                            break
                        x = new_x
                    good = good | x
                    for p in progress:
                        entries.append(StrategyEntry(j, found & p))
                if good == y:
                    break
                y = good
            next_z = next_z & y
        for a, assumption in enumerate(assumptions):
            j = n_goals + a
            r = false
            good = assumption & safe & next_z & game.prime(next_z)
            while True:
                entries.append(StrategyEntry(j, good))
                reached = mgr.exist(post, good)
                good = good | (game.prime(reached) & safe & next_z)
                new_r = reached | r
                if new_r == r:
                    break
                r = new_r
            next_z = next_z & r
            towards[a] = good
            entries.append(StrategyEntry(j, non_dead_end & z_primed))
        if next_z == z:
            break
        z = next_z
    extended = list(goals) + [a | ~t for a, t in zip(assumptions, towards)]
    return GR1Solution(z, entries, extended, counts)


def initially_winning(game: Game, winning: BDDNode, robotics: bool) -> bool:
    """The realizability condition on the initial positions (module docstring)."""
    mgr = game.mgr
    if robotics:
        bad = game.env_init & game.sys_init & ~winning
        return bad == mgr.false
    good = mgr.and_exists(winning, game.sys_init, game.y)
    return (game.env_init & ~good) == mgr.false


def winning_initial_positions(game: Game, winning: BDDNode, robotics: bool) -> BDDNode:
    """Initial positions the strategy starts from: ``W /\\ theta_s /\\ theta_e`` (as slugs)."""
    return winning & game.sys_init & game.env_init


@dataclass
class CounterSolution:
    """Environment winning positions with the layers the counterstrategy follows.

    ``levels[r]`` is ``Z_r`` (the ``r``-th iterate of ``mu Z``); for each ``r`` and
    ``j``, ``y_sets[r][j]`` is ``nu Y`` and ``moves[r][j][i]`` the list of
    environment move sets (over ``x y x'``) of the iterations of ``mu X``.
    """

    winning: BDDNode
    levels: list[BDDNode]
    y_sets: list[list[BDDNode]]
    moves: list[list[list[list[BDDNode]]]]


def solve_counter(game: Game, keep_moves: bool = True) -> CounterSolution:
    """Least fixpoint of the environment (module docstring), with strategy layers."""
    mgr = game.mgr
    true, false = mgr.true, mgr.false
    s, e = game.sys_trans, game.env_trans
    not_s = ~s
    z = false
    levels: list[BDDNode] = []
    y_sets: list[list[BDDNode]] = []
    all_moves: list[list[list[list[BDDNode]]]] = []
    while True:
        next_z = false
        z_primed = game.prime(z)
        ys: list[BDDNode] = []
        moves_r: list[list[list[BDDNode]]] = []
        for g in game.sys_liveness:
            live = ~g | z_primed
            y = true
            while True:
                live_y = live & game.prime(y)
                good = y
                moves_j: list[list[BDDNode]] = []
                for a in game.env_liveness:
                    x = false
                    moves_i: list[BDDNode] = []
                    while True:
                        target = live_y & (game.prime(x) | a)
                        found = e & mgr.forall(game.yp, not_s | target)
                        if keep_moves:
                            moves_i.append(found)
                        new_x = mgr.exist(game.xp, found)
                        if new_x == x:
                            break
                        x = new_x
                    good = good & x
                    moves_j.append(moves_i)
                if good == y:
                    break
                y = good
            ys.append(y)
            moves_r.append(moves_j)
            next_z = next_z | y
        if next_z == z:
            break
        z = next_z
        levels.append(z)
        y_sets.append(ys)
        all_moves.append(moves_r)
    return CounterSolution(z, levels, y_sets, all_moves)
