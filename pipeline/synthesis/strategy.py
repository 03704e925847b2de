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
"""

from __future__ import annotations

from typing import Iterator, Mapping

from .errors import SynthesisError
from .fixpoint import GR1Solution, winning_initial_positions
from .game import Game


def positional_strategies(game: Game, solution: GR1Solution) -> list:
    """``S_j`` for every goal of the goal counter (module docstring), *without* the
    common factor ``rho_s``: the strategy relation of goal ``j`` is ``rho_s /\\ S_j``."""
    mgr = game.mgr
    result = []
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


def determinize(mgr, u, variables) -> dict[str, bool]:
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


def enumerate_assignments(mgr, u, variables) -> Iterator[dict[str, bool]]:
    """All assignments of ``variables`` in ``u`` (``u`` must depend on no others), in slugs' order."""
    while u != mgr.false:
        values = determinize(mgr, u, variables)
        yield values
        u = u & ~mgr.bdd.cube(values)


def next_goal(mgr, goals: list, goal: int, transition: dict[str, bool]) -> int:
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
        self.strategies = positional_strategies(game, solution)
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
        mgr = self.mgr
        x = self._values(inputs, primed=False)
        if mgr.restrict(self.game.env_init, x) == mgr.false:
            raise SynthesisError(f"initial inputs {format_values(x)} violate the environment "
                                 f"initial condition [ENV_INIT]")
        u = mgr.restrict(self.initial, x)
        if u == mgr.false:
            raise SynthesisError(f"no winning initial outputs satisfy [SYS_INIT] for initial "
                                 f"inputs {format_values(x)}")
        y = determinize(mgr, u, self.outputs)
        self._state = {**x, **y}
        self._goal = 0
        return dict(y)

    def step(self, inputs: Mapping[str, bool]) -> dict[str, bool]:
        """Next outputs for next ``inputs``; advances the position and the goal counter."""
        if self._state is None:
            raise SynthesisError("step() before reset(): call reset(initial_inputs) first")
        mgr = self.mgr
        xp = self._values(inputs, primed=True)
        here = {**self._state, **xp}
        if mgr.restrict(self.game.env_trans, here) == mgr.false:
            raise SynthesisError(f"inputs {format_values(inputs)} violate the environment safety "
                                 f"assumption [ENV_TRANS] from {format_values(self._state)}")
        u = mgr.restrict(self.strategies[self._goal], here) & mgr.restrict(self.game.sys_trans, here)
        if u == mgr.false:
            raise SynthesisError(f"the strategy has no move from {format_values(self._state)} on inputs "
                                 f"{format_values(inputs)} (position not winning?)")
        yp = determinize(mgr, u, self.game.yp)
        transition = {**here, **yp}
        self._goal = next_goal(mgr, self.goals, self._goal, transition)
        outputs = {v: yp[v + "'"] for v in self.outputs}
        self._state = {**{v: xp[v + "'"] for v in self.inputs}, **outputs}
        return outputs

    # -- helpers ------------------------------------------------------------
    def restore(self, state: Mapping[str, bool], goal: int) -> None:
        """Continue from ``state`` (all inputs and outputs) with goal counter ``goal``."""
        missing = [v for v in self.inputs + self.outputs if v not in state]
        if missing:
            raise SynthesisError(f"state lacks values for {', '.join(missing)}")
        if not 0 <= goal < len(self.goals):
            raise SynthesisError(f"goal index {goal} out of range 0..{len(self.goals) - 1}")
        self._state = {v: bool(state[v]) for v in self.inputs + self.outputs}
        self._goal = goal

    def moves(self, state: Mapping[str, bool], goal: int, inputs: Mapping[str, bool]):
        """The BDD (over ``y'``) of the outputs the strategy allows here."""
        assignment = dict(state)
        assignment.update({v + "'": bool(b) for v, b in inputs.items()})
        return self.mgr.restrict(self.strategies[goal], assignment) & \
            self.mgr.restrict(self.game.sys_trans, assignment)

    def explicit(self) -> dict:
        """The explicit-state strategy in slugs' JSON format (:func:`explicit_strategy`)."""
        return explicit_strategy(self)


def format_values(values: Mapping[str, bool]) -> str:
    return "{" + ", ".join(f"{k}={int(bool(v))}" for k, v in values.items()) + "}"


def explicit_strategy(strategy: SymbolicStrategy) -> dict:
    """Enumerate the strategy as slugs' ``--explicitStrategy --jsonOutput`` does.

    Nodes are (position, goal) pairs; the initial nodes are all positions of
    ``W /\\ theta_s /\\ theta_e`` with goal 0, numbered first; each node has one
    successor per next input allowed by ``rho_e`` (outputs chosen by
    :func:`determinize`, preferring FALSE), nodes numbered in BFS order.
    """
    game = strategy.game
    mgr = game.mgr
    pre = game.x + game.y
    post = game.xp + game.yp
    lookup: dict[tuple[tuple[bool, ...], int], int] = {}
    states: list[tuple[bool, ...]] = []
    goals_of: list[int] = []
    todo: list[int] = []
    for values in enumerate_assignments(mgr, strategy.initial, pre):
        key = (tuple(values[v] for v in pre), 0)
        lookup[key] = len(states)
        states.append(key[0])
        goals_of.append(0)
        todo.append(len(states) - 1)
    nodes: dict[str, dict] = {}
    head = 0
    while head < len(todo):
        num = todo[head]
        head += 1
        state = states[num]
        goal = goals_of[num]
        here = dict(zip(pre, state))
        remaining = mgr.restrict(strategy.strategies[goal], here) & mgr.restrict(game.env_trans, here) \
            & mgr.restrict(game.sys_trans, here)
        trans: list[int] = []
        while remaining != mgr.false:
            choice = determinize(mgr, remaining, post)
            nxt_goal = next_goal(mgr, strategy.goals, goal, {**here, **choice})
            captured = {v: choice[v] for v in game.xp}
            remaining = remaining & ~mgr.bdd.cube(captured)
            key = (tuple(choice[v + "'"] for v in pre), nxt_goal)
            target = lookup.get(key)
            if target is None:
                target = lookup[key] = len(states)
                states.append(key[0])
                goals_of.append(nxt_goal)
                todo.append(target)
            trans.append(target)
        nodes[str(num)] = {"rank": goal, "state": [int(b) for b in state], "trans": trans}
    return {"version": 0, "slugs": "0.0.1", "variables": list(pre),
            "nodes": {str(i): nodes[str(i)] for i in range(len(states))}}
