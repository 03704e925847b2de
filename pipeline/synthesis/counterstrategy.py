"""The environment's side of an unrealizable spec: winning positions and counterstrategy.

The environment wins from ``W_env = mu Z. OR_j nu Y. AND_i mu X. ...`` (see
:mod:`pipeline.synthesis.fixpoint`). Its strategy keeps a memory ``(j, i)``:
``j`` the system goal it blocks, ``i`` the assumption it fulfils next. In a
position of layer ``r`` (least ``r`` with the position in ``Z_r``) and in
``Y_{r,j}`` it plays the move of the least ``mu X`` iterate ``k`` covering the
position; that move leads into ``Z_{r-1}`` (a lower layer: choose ``j`` anew)
or avoids ``G_j``, stays in ``Y_{r,j}`` and gets closer to ``A_i`` (``X_{k-1}``)
or satisfies it (then ``i := i + 1 mod n``). So every run either descends the
layers finitely often and then blocks ``G_j`` forever while visiting every
``A_i``, or the system violates its safety guarantee.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING

from .bdd import BDDNode
from .errors import SynthesisError
from .fixpoint import CounterSolution
from .game import Game
from .strategy import determinize, enumerate_assignments, format_values

if TYPE_CHECKING:    # io_json reads dcg.world: not imported for a type alone
    from .io_json import CounterNode, ExplicitStrategy


class EnvironmentWinningSet:
    """The positions ``(x, y)`` from which the environment wins, as a BDD and enumerable."""

    def __init__(self, game: Game, bdd_node: BDDNode):
        self.game = game
        self.bdd = bdd_node
        self.variables = game.x + game.y

    def __contains__(self, position: Mapping[str, bool]) -> bool:
        return self.game.mgr.restrict(self.bdd, {v: bool(position[v]) for v in self.variables}) \
            != self.game.mgr.false

    def __iter__(self) -> Iterator[dict[str, bool]]:
        return enumerate_assignments(self.game.mgr, self.bdd, self.variables)

    def count(self) -> int:
        """Number of positions."""
        return self.game.mgr.count(self.bdd, len(self.variables))

    def __len__(self) -> int:
        return self.count()

    def is_empty(self) -> bool:
        return self.bdd == self.game.mgr.false


class CounterStrategy:
    """A winning strategy of the environment (symbolic), stepped against system outputs.

    ``reset()`` returns initial inputs; ``step(outputs)`` receives the outputs
    the system chose for the current inputs and returns the next inputs.
    """

    def __init__(self, game: Game, solution: CounterSolution, *, robotics_init: bool = False):
        self.game = game
        self.mgr = game.mgr
        self.solution = solution
        self.inputs = game.x
        self.outputs = game.y
        self.robotics_init = robotics_init
        mgr = self.mgr
        w = solution.winning
        if robotics_init:
            self.initial = game.env_init & game.sys_init & w
        else:
            self.initial = game.env_init & mgr.forall(game.y, ~game.sys_init | w)
        self._inputs: dict[str, bool] | None = None
        self._state: dict[str, bool] | None = None
        self._memory = (0, 0)
        self.initial_outputs: dict[str, bool] | None = None

    @property
    def memory(self) -> tuple[int, int]:
        """``(j, i)``: the blocked system goal and the assumption pursued next."""
        return self._memory

    def layer(self, position: Mapping[str, bool]) -> int | None:
        """Least ``r`` with ``position`` in ``Z_r`` (``None`` if not environment-winning)."""
        values = {v: bool(position[v]) for v in self.game.x + self.game.y}
        for r, level in enumerate(self.solution.levels):
            if self.mgr.restrict(level, values) != self.mgr.false:
                return r
        return None

    def _winning_layer(self, position: Mapping[str, bool]) -> int:
        """:meth:`layer` of a position the counterstrategy reached, which is environment-winning."""
        r = self.layer(position)
        if r is None:
            raise AssertionError("counterstrategy left the environment winning region")
        return r

    def reset(self) -> dict[str, bool]:
        """Initial inputs from which the system loses (robotics mode: also ``initial_outputs``)."""
        mgr = self.mgr
        if self.initial == mgr.false:
            raise SynthesisError("the environment has no winning initial position")
        if self.robotics_init:
            values = determinize(mgr, self.initial, self.game.x + self.game.y)
            self.initial_outputs = {v: values[v] for v in self.game.y}
        else:
            values = determinize(mgr, mgr.exist(self.game.y, self.initial), self.game.x)
        self._inputs = {v: values[v] for v in self.game.x}
        self._state = None
        return dict(self._inputs)

    def _choose_goal(self, r: int, here: dict[str, bool]) -> int:
        for j, y in enumerate(self.solution.y_sets[r]):
            if self.mgr.restrict(y, here) != self.mgr.false:
                return j
        raise AssertionError("position in layer but in no Y set")

    def step(self, outputs: Mapping[str, bool]) -> dict[str, bool]:
        """Next inputs after the system answered the current inputs with ``outputs``."""
        if self._inputs is None:
            raise SynthesisError("step() before reset()")
        mgr, game = self.mgr, self.game
        y = {v: bool(outputs[v]) for v in self.outputs}
        new_state = {**self._inputs, **y}
        if self._state is None:
            if mgr.restrict(game.sys_init, new_state) == mgr.false:
                raise SynthesisError(f"system outputs {format_values(y)} violate [SYS_INIT]: the environment has won")
            r = self.layer(new_state)
            if r is None:
                raise SynthesisError(f"position {format_values(new_state)} is not winning for the environment")
            self._memory = (self._choose_goal(r, new_state), 0)
        else:
            transition = {**self._state, **{v + "'": b for v, b in new_state.items()}}
            if mgr.restrict(game.sys_trans, transition) == mgr.false:
                raise SynthesisError(f"system outputs {format_values(y)} violate [SYS_TRANS]: the environment has won")
            r_old = self._winning_layer(self._state)
            r = self._winning_layer(new_state)
            j, i = self._memory
            if r < r_old:
                j = self._choose_goal(r, new_state)
                i = 0
            elif mgr.restrict(game.env_liveness[i], transition) != mgr.false:
                i = (i + 1) % len(game.env_liveness)
            self._memory = (j, i)
        self._state = new_state
        return self._move(r)

    def _move(self, r: int) -> dict[str, bool]:
        mgr = self.mgr
        j, i = self._memory
        if self._state is None:
            raise AssertionError("an environment move before the first position")
        for moves in self.solution.moves[r][j][i]:
            u = mgr.restrict(moves, self._state)
            if u != mgr.false:
                choice = determinize(mgr, u, self.game.xp)
                self._inputs = {v: choice[v + "'"] for v in self.inputs}
                return dict(self._inputs)
        raise AssertionError("no environment move in its winning region")

    def explicit(self, max_nodes: int = 100_000) -> ExplicitStrategy:
        """The counterstrategy as an explicit graph (JSON-able, like slugs' ``--counterStrategy``).

        Nodes are positions with the environment's memory; ``trans`` lists one
        successor for every system answer allowed by ``rho_s`` to the
        environment's chosen next input (no successors: the system is stuck).
        """
        game, mgr = self.game, self.mgr
        pre = game.x + game.y
        lookup: dict[tuple[tuple[bool, ...], tuple[int, int]], int] = {}
        records: list[tuple[dict[str, bool], tuple[int, int]]] = []
        initial = self.initial if self.robotics_init else self.initial & game.sys_init
        for values in enumerate_assignments(mgr, initial, pre):
            r = self._winning_layer(values)
            memory = (self._choose_goal(r, values), 0)
            lookup[(tuple(values[v] for v in pre), memory)] = len(records)
            records.append((values, memory))
        nodes: dict[str, CounterNode] = {}
        head = 0
        while head < len(records):
            if len(records) > max_nodes:
                raise SynthesisError(f"explicit counterstrategy exceeds {max_nodes} nodes")
            state, memory = records[head]
            self._state, self._memory = dict(state), memory
            r = self._winning_layer(state)
            x_next = self._move(r)
            xp = {v + "'": b for v, b in x_next.items()}
            answers = mgr.restrict(game.sys_trans, {**state, **xp})
            trans: list[int] = []
            for yp in enumerate_assignments(mgr, answers, game.yp):
                transition = {**state, **xp, **yp}
                target = {v[:-1]: b for v, b in {**xp, **yp}.items()}
                r2 = self._winning_layer(target)
                j, i = memory
                if r2 < r:
                    j, i = self._choose_goal(r2, target), 0
                elif mgr.restrict(game.env_liveness[i], transition) != mgr.false:
                    i = (i + 1) % len(game.env_liveness)
                key = (tuple(target[v] for v in pre), (j, i))
                t = lookup.get(key)
                if t is None:
                    t = lookup[key] = len(records)
                    records.append((target, (j, i)))
                trans.append(t)
            nodes[str(head)] = {"rank": memory[1], "goal": memory[0], "layer": r,
                                "state": [int(state[v]) for v in pre], "trans": trans}
            head += 1
        self._state = None
        return {"version": 0, "slugs": "0.0.1", "counterstrategy": True,
                "variables": list(pre), "nodes": nodes}
