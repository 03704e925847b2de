"""Strategies of the system: symbolic (a :class:`Controller`) and explicit (slugs JSON).

From the preferred transitions of the last iteration of ``Z`` (slugs'
``strategyDumpingData``: pairs ``(j, T)`` in order) slugs builds, per goal
``j``, a positional strategy that uses the *first* listed transition set that
covers a position and next input::

    covered_0 = FALSE
    S_j       = OR_k  (T_k /\\ new_k),   new_k = (\\E y'. T_k) /\\ ~covered_{k-1}
    covered_k = covered_{k-1} \\/ new_k          (over the entries with goal j)

A run keeps a goal counter ``j``. After a transition ``t`` the counter jumps
forward past every goal that ``t`` satisfies ("stuttering avoidance")::

    while G_j(t): j := (j + 1) mod n      (at most one full round)

:class:`SymbolicStrategy` does not build ``S_j``: it keeps the entries
``(\\E y'. T_k, T_k)`` of each goal and, in a step from position ``(x, y)`` on
next input ``x'``, takes the first entry whose cases contain ``(x, y, x')`` --
the same choice, with no BDD operation at extraction time
(:func:`positional_strategies` builds ``S_j`` when a single BDD is wanted).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING

from .bdd import BDDNode, Manager
from .errors import SynthesisError
from .fixpoint import GR1Solution, winning_initial_positions
from .game import Game

if TYPE_CHECKING:    # io_json reads dcg.world: not imported for a type alone
    from .io_json import ExplicitStrategy, StrategyNode


def positional_strategies(game: Game, solution: GR1Solution) -> list[BDDNode]:
    """``S_j`` for every goal of the goal counter (module docstring), *without* the
    common factor ``rho_s``: the strategy relation of goal ``j`` is ``rho_s /\\ S_j``."""
    mgr = game.mgr
    result: list[BDDNode] = []
    for j in range(len(solution.goals)):
        covered = mgr.false
        strategy = mgr.false
        for entry in solution.entries:
            if entry.goal != j:
                continue
            new = entry.moves_available(game) & ~covered
            if new == mgr.false:
                continue
            strategy = strategy | (new & entry.targets)
            covered = covered | new
        result.append(strategy)
    return result


def determinize(mgr: Manager, u: BDDNode, variables: Sequence[str]) -> dict[str, bool]:
    """One assignment of ``variables`` in ``u``, preferring FALSE in order (slugs' ``determinize``)."""
    false = mgr.false
    values: dict[str, bool] = {}
    for v in variables:
        u0 = mgr.restrict(u, {v: False})
        if u0 != false:
            values[v] = False
            u = u0
        else:
            values[v] = True
            u = mgr.restrict(u, {v: True})
    return values


def enumerate_assignments(mgr: Manager, u: BDDNode, variables: Sequence[str]) -> Iterator[dict[str, bool]]:
    """All assignments of ``variables`` in ``u`` (``u`` must depend on no others), in slugs' order."""
    while u != mgr.false:
        values = determinize(mgr, u, variables)
        yield values
        u = u & ~mgr.cube(values)


def next_goal(mgr: Manager, goals: Sequence[BDDNode], goal: int, transition: dict[str, bool]) -> int:
    """Advance the goal counter past all goals satisfied by ``transition``."""
    n = len(goals)
    nxt = goal
    first = True
    while (nxt != goal or first) and mgr.restrict(goals[nxt], transition) != mgr.false:
        nxt = (nxt + 1) % n
        first = False
    return nxt


class SymbolicStrategy:
    """A winning strategy of the system as BDDs; steps without enumerating states.

    Implements :class:`pipeline.synthesis.controller.Controller`.
    """

    def __init__(self, game: Game, solution: GR1Solution, *, robotics_init: bool = False):
        self.game = game
        self.mgr = game.mgr
        self.inputs: tuple[str, ...] = game.x
        self.outputs: tuple[str, ...] = game.y
        self.goals = solution.goals
        self.winning = solution.winning
        self.robotics_init = robotics_init
        #: Per goal, the strategy entries ``(cases, targets)`` in slugs' order; the moves
        #: of an entry are ``rho_s /\\ targets``.
        self.entries: list[list[tuple[BDDNode, BDDNode]]] = [[] for _ in solution.goals]
        for entry in solution.entries:
            self.entries[entry.goal].append((entry.moves_available(game), entry.targets))
        self._solution = solution
        self._relations: list[BDDNode] | None = None
        self.initial = winning_initial_positions(game, solution.winning, robotics_init)
        self._state: dict[str, bool] | None = None
        self._goal = 0

    # -- Controller -------------------------------------------------------
    @property
    def goal_index(self) -> int:
        """Index of the goal the strategy currently works towards."""
        return self._goal

    @property
    def state(self) -> dict[str, bool] | None:
        """The current position (inputs and outputs), or ``None`` before :meth:`reset`."""
        return None if self._state is None else dict(self._state)

    def _values(self, inputs: Mapping[str, bool], primed: bool) -> dict[str, bool]:
        missing = [v for v in self.inputs if v not in inputs]
        if missing:
            raise SynthesisError(f"missing input values for {', '.join(missing)}")
        extra = [v for v in inputs if v not in self.inputs]
        if extra:
            raise SynthesisError(f"unknown inputs {', '.join(map(str, extra))}; "
                                 f"inputs are {', '.join(self.inputs)}")
        suffix = "'" if primed else ""
        return {v + suffix: bool(inputs[v]) for v in self.inputs}

    def reset(self, inputs: Mapping[str, bool]) -> dict[str, bool]:
        """Initial outputs for initial ``inputs`` (a position of ``W /\\ theta_e /\\ theta_s``)."""
        x = self._values(inputs, primed=False)
        self._restrict_or_refuse(self.game.env_init, x, lambda: f"initial inputs {format_values(x)} violate "
                                 "the environment initial condition [ENV_INIT]")
        u = self._restrict_or_refuse(self.initial, x, lambda: "no winning initial outputs satisfy [SYS_INIT] "
                                     f"for initial inputs {format_values(x)}")
        y = determinize(self.mgr, u, self.outputs)
        self._state = {**x, **y}
        self._goal = 0
        return dict(y)

    def step(self, inputs: Mapping[str, bool]) -> dict[str, bool]:
        """Next outputs for next ``inputs``; advances the position and the goal counter."""
        if self._state is None:
            raise SynthesisError("step() before reset(): call reset(initial_inputs) first")
        mgr, state = self.mgr, self._state
        xp = self._values(inputs, primed=True)
        here = {**state, **xp}
        self._restrict_or_refuse(self.game.env_trans, here, lambda: f"inputs {format_values(inputs)} violate "
                                 f"the environment safety assumption [ENV_TRANS] from {format_values(state)}")
        u = self._outputs_allowed(self._goal, here)
        if u == mgr.false:
            raise SynthesisError(f"the strategy has no move from {format_values(state)} on inputs "
                                 f"{format_values(inputs)} (position not winning?)")
        yp = determinize(mgr, u, self.game.yp)
        transition = {**here, **yp}
        self._goal = next_goal(mgr, self.goals, self._goal, transition)
        outputs = {v: yp[v + "'"] for v in self.outputs}
        self._state = {**{v: xp[v + "'"] for v in self.inputs}, **outputs}
        return outputs

    # -- helpers ------------------------------------------------------------
    def _restrict_or_refuse(self, u: BDDNode, values: dict[str, bool], refusal: Callable[[], str]) -> BDDNode:
        """``u`` restricted to ``values``; a :class:`SynthesisError` saying ``refusal()`` when that
        leaves nothing (the message is built only then: :meth:`step` runs every control cycle)."""
        restricted = self.mgr.restrict(u, values)
        if restricted == self.mgr.false:
            raise SynthesisError(refusal())
        return restricted

    def _outputs_allowed(self, goal: int, here: dict[str, bool]) -> BDDNode:
        """Next outputs (BDD over ``y'``) of the first entry of ``goal`` covering ``here``
        (a full assignment of ``x y x'``)."""
        mgr = self.mgr
        for cases, targets in self.entries[goal]:
            if mgr.restrict(cases, here) != mgr.false:
                return mgr.restrict(targets, here) & mgr.restrict(self.game.sys_trans, here)
        return mgr.false

    def moves_from(self, goal: int, state: Mapping[str, bool]) -> BDDNode:
        """The strategy's transitions from ``state`` (BDD over ``x' y'``), for every next input."""
        mgr = self.mgr
        here = {v: bool(state[v]) for v in self.inputs + self.outputs}
        covered = mgr.false
        moves = mgr.false
        for cases, targets in self.entries[goal]:
            new = mgr.restrict(cases, here) & ~covered
            if new == mgr.false:
                continue
            moves = moves | (new & mgr.restrict(targets, here))
            covered = covered | new
        return moves & mgr.restrict(self.game.sys_trans, here)

    @property
    def strategies(self) -> list[BDDNode]:
        """``S_j`` per goal as single BDDs (built on first use; the relation is ``rho_s /\\ S_j``)."""
        if self._relations is None:
            self._relations = positional_strategies(self.game, self._solution)
        return self._relations

    def restore(self, state: Mapping[str, bool], goal: int) -> None:
        """Continue from ``state`` (all inputs and outputs) with goal counter ``goal``."""
        missing = [v for v in self.inputs + self.outputs if v not in state]
        if missing:
            raise SynthesisError(f"state lacks values for {', '.join(missing)}")
        if not 0 <= goal < len(self.goals):
            raise SynthesisError(f"goal index {goal} out of range 0..{len(self.goals) - 1}")
        self._state = {v: bool(state[v]) for v in self.inputs + self.outputs}
        self._goal = goal

    def moves(self, state: Mapping[str, bool], goal: int, inputs: Mapping[str, bool]) -> BDDNode:
        """The BDD (over ``y'``) of the outputs the strategy allows here."""
        assignment = {v: bool(state[v]) for v in self.inputs + self.outputs}
        assignment.update({v + "'": bool(b) for v, b in inputs.items()})
        return self._outputs_allowed(goal, assignment)

    def explicit(self) -> ExplicitStrategy:
        """The explicit-state strategy in slugs' JSON format (:func:`explicit_strategy`)."""
        return explicit_strategy(self)


def format_values(values: Mapping[str, bool]) -> str:
    return "{" + ", ".join(f"{k}={int(bool(v))}" for k, v in values.items()) + "}"


class _StaticCopy:
    """The strategy's BDDs copied into a manager with the declaration order and no reordering.

    There, levels follow ``x1 x1' x2 x2' ... y1 y1' ...``, so slugs'
    ``determinize`` (FALSE first, in declaration order) is a walk down the BDD,
    and so is enumerating next inputs in the order slugs visits them.
    """

    def __init__(self, strategy: SymbolicStrategy):
        from .bdd import get_manager
        game = strategy.game
        self.mgr = get_manager(game.mgr.variables, game.mgr.backend, fresh=True, reordering=False,
                               group_pairs=False)
        cache: dict[int, BDDNode] = {}

        def cp(u: BDDNode) -> BDDNode:
            return game.mgr.copy_to(u, self.mgr, cache)
        self.env_trans = cp(game.env_trans)
        self.sys_trans = cp(game.sys_trans)
        self.goals = [cp(g) for g in strategy.goals]
        self.entries = [[(cp(c), cp(t)) for c, t in entries] for entries in strategy.entries]
        self.initial = cp(strategy.initial)
        self.xp = game.xp
        self.yp = game.yp

    def moves_from(self, goal: int, here: dict[str, bool]) -> BDDNode:
        """As :meth:`SymbolicStrategy.moves_from`, intersected with ``rho_e``."""
        mgr = self.mgr
        false = mgr.false
        covered = false
        moves = false
        for cases, targets in self.entries[goal]:
            new = mgr.restrict(cases, here) & ~covered
            if new == false:
                continue
            moves = moves | (new & mgr.restrict(targets, here))
            covered = covered | new
        return moves & mgr.restrict(self.sys_trans, here) & mgr.restrict(self.env_trans, here)

    def successors(self, moves: BDDNode) -> list[tuple[tuple[bool, ...], tuple[bool, ...]]]:
        """``(x', y')`` per next input ``x'`` with a move, ``x'`` in lexicographic order
        (FALSE first), ``y'`` the least allowed outputs -- slugs' repeated ``determinize``."""
        false, true = self.mgr.false, self.mgr.true
        xp, yp = self.xp, self.yp
        levels_x = [self.mgr.level_of_var(v) for v in xp]
        out: list[tuple[tuple[bool, ...], tuple[bool, ...]]] = []

        def least_outputs(u: BDDNode) -> tuple[bool, ...]:
            values = dict.fromkeys(yp, False)
            while u != true:
                lo, hi = _cofactors(u)
                if lo != false:
                    u = lo
                else:
                    values[_variable(u)] = True
                    u = hi
            return tuple(values[v] for v in yp)

        # depth-first over the next inputs, in their level order, low branch first
        stack: list[tuple[BDDNode, int, tuple[bool, ...]]] = [(moves, 0, ())]
        while stack:
            u, k, prefix = stack.pop()
            if u == false:
                continue
            if k == len(xp):
                out.append((prefix, least_outputs(u)))
                continue
            if u != true and u.level == levels_x[k]:
                lo, hi = _cofactors(u)
            else:
                lo = hi = u
            stack.append((hi, k + 1, prefix + (True,)))
            stack.append((lo, k + 1, prefix + (False,)))
        return out

    def satisfied(self, u: BDDNode, values: dict[str, bool]) -> bool:
        """``u`` under a total assignment (a walk down the BDD)."""
        true, false = self.mgr.true, self.mgr.false
        while u != true and u != false:
            lo, hi = _cofactors(u)
            u = hi if values[_variable(u)] else lo
        return u == true


def _cofactors(u: BDDNode) -> tuple[BDDNode, BDDNode]:
    """The (else, then) branches of a non-terminal node, its complement edge applied."""
    lo, hi = u.low, u.high
    if lo is None or hi is None:
        raise AssertionError("a terminal BDD node has no branches")
    return (~lo, ~hi) if u.negated else (lo, hi)


def _variable(u: BDDNode) -> str:
    """The variable a non-terminal node tests."""
    var = u.var
    if var is None:
        raise AssertionError("a terminal BDD node tests no variable")
    return var


def explicit_strategy(strategy: SymbolicStrategy, max_nodes: int | None = None) -> ExplicitStrategy:
    """Enumerate the strategy as slugs' ``--explicitStrategy --jsonOutput`` does.

    Nodes are (position, goal) pairs; the initial nodes are all positions of
    ``W /\\ theta_s /\\ theta_e`` with goal 0, numbered first; each node has one
    successor per next input allowed by ``rho_e`` (in lexicographic order, outputs
    chosen by :func:`determinize`, preferring FALSE), nodes numbered in BFS order.
    """
    game = strategy.game
    static = _StaticCopy(strategy)
    mgr = static.mgr
    pre = game.x + game.y
    lookup: dict[tuple[tuple[bool, ...], int], int] = {}
    states: list[tuple[bool, ...]] = []
    goals_of: list[int] = []
    for values in enumerate_assignments(mgr, static.initial, pre):
        key = (tuple(values[v] for v in pre), 0)
        lookup[key] = len(states)
        states.append(key[0])
        goals_of.append(0)
    n_goals = len(static.goals)
    nodes: dict[str, StrategyNode] = {}
    # successors depend on the moves and the goals restricted to the position only
    memo: dict[tuple[BDDNode, int, tuple[BDDNode, ...]], list[tuple[tuple[bool, ...], int]]] = {}
    num = 0
    while num < len(states):
        if max_nodes is not None and num >= max_nodes:
            raise SynthesisError(f"explicit strategy exceeds {max_nodes} nodes")
        state = states[num]
        goal = goals_of[num]
        here = dict(zip(pre, state))
        moves = static.moves_from(goal, here)
        goals_here = tuple(mgr.restrict(g, here) for g in static.goals)
        memo_key = (moves, goal, goals_here)
        succ = memo.get(memo_key)
        if succ is None:
            succ = []
            post_names = [v + "'" for v in pre]
            for x_next, y_next in static.successors(moves):
                values = dict(zip(post_names, x_next + y_next))
                nxt = goal
                first = True
                while (nxt != goal or first) and static.satisfied(goals_here[nxt], values):
                    nxt = (nxt + 1) % n_goals
                    first = False
                succ.append((x_next + y_next, nxt))
            memo[memo_key] = succ
        trans: list[int] = []
        for target_state, nxt in succ:
            k = (target_state, nxt)
            target = lookup.get(k)
            if target is None:
                target = lookup[k] = len(states)
                states.append(target_state)
                goals_of.append(nxt)
            trans.append(target)
        nodes[str(num)] = {"rank": goal, "state": [int(b) for b in state], "trans": trans}
        num += 1
    return {"version": 0, "slugs": "0.0.1", "variables": list(pre), "nodes": nodes}
