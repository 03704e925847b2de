"""GR(1) synthesis as slugs does it: specs, realizability, strategies, counterstrategies.

Typical use::

    from pipeline.synthesis import load_spec, synthesize
    result = synthesize(load_spec("robot.slugsin"), robotics_init=True, cooperative=True)
    if result.realizable:
        ctl = result.controller
        outputs = ctl.reset({"in_a": True, "in_b": False})
        outputs = ctl.step({"in_a": False, "in_b": True})

Modules: :mod:`.formula` (prefix formulas), :mod:`.spec` (``.slugsin``,
checks), :mod:`.structured` (``.structuredslugs``), :mod:`.bdd` (backends),
:mod:`.game` (BDDs of a spec), :mod:`.fixpoint` (the games),
:mod:`.strategy`, :mod:`.counterstrategy`, :mod:`.io_json`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .controller import Controller
from .counterstrategy import CounterStrategy, EnvironmentWinningSet
from .errors import SpecError, SynthesisError
from .fixpoint import GR1Solution
from .game import Game
from .spec import GR1Spec, IntegerVariable, check_spec, load_spec, parse_slugsin, write_slugsin, write_structuredslugs
from .strategy import SymbolicStrategy
from .structured import parse_structuredslugs

if TYPE_CHECKING:    # io_json reads dcg.world: not imported for a type alone
    from .io_json import ExplicitStrategy

__all__ = [
    "Controller", "CounterStrategy", "EnvironmentWinningSet", "GR1Spec", "IntegerVariable",
    "SpecError", "SymbolicStrategy", "SynthesisError", "SynthesisResult", "check_spec", "load_spec",
    "parse_slugsin", "parse_structuredslugs", "synthesize", "write_slugsin", "write_structuredslugs",
]


@dataclass
class SynthesisResult:
    """What :func:`synthesize` found.

    ``controller`` (realizable) is a :class:`Controller` (a
    :class:`~.strategy.SymbolicStrategy`); ``explicit`` is slugs' JSON strategy
    (or, for an unrealizable spec with ``counterstrategy=True``, the explicit
    counterstrategy); ``env_winning`` (unrealizable) the positions the system
    cannot win from, an :class:`~.counterstrategy.EnvironmentWinningSet`;
    ``counterstrategy`` a :class:`~.counterstrategy.CounterStrategy` (``None`` if
    the environment cannot win the ordinary game, e.g. a spec unrealizable only
    in cooperative mode). ``timings`` in seconds.
    """

    realizable: bool
    controller: Controller | None = None
    explicit: ExplicitStrategy | None = None
    counterstrategy: CounterStrategy | None = None
    env_winning: EnvironmentWinningSet | None = None
    timings: dict[str, float] = field(default_factory=dict)
    sizes: dict[str, int] = field(default_factory=dict)
    game: Game | None = field(default=None, repr=False)
    solution: GR1Solution | None = field(default=None, repr=False)

    @property
    def message(self) -> str:
        """slugs' result line."""
        return "RESULT: Specification is realizable." if self.realizable \
            else "RESULT: Specification is unrealizable."


def synthesize(spec: GR1Spec, *, robotics_init: bool = False, cooperative: bool = False,
               explicit_strategy: bool = False, counterstrategy: bool = False,
               backend: str | None = None, recycle: bool = True,
               fresh_manager: bool = False) -> SynthesisResult:
    """Solve the GR(1) game of ``spec`` and extract a strategy or counterstrategy.

    ``robotics_init`` selects slugs' ``--sysInitRoboticsSemantics``,
    ``cooperative`` slugs' ``--cooperativeGR1Strategy``; ``backend`` is
    ``"cudd"`` or ``"autoref"`` (default: :func:`.bdd.resolve_backend`).
    """
    from .fixpoint import initially_winning, solve_cooperative, solve_counter, solve_gr1
    from .game import build_game

    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    checked = check_spec(spec)
    t1 = time.perf_counter()
    timings["parse"] = t1 - t0
    game = build_game(checked, backend, fresh_manager=fresh_manager)
    t2 = time.perf_counter()
    timings["build"] = t2 - t1
    solution = solve_cooperative(game) if cooperative else solve_gr1(game, recycle=recycle)
    realizable = initially_winning(game, solution.winning, robotics_init)
    t3 = time.perf_counter()
    timings["realizability"] = t3 - t2
    result = SynthesisResult(realizable=realizable, timings=timings, game=game, solution=solution)
    result.sizes["winning_nodes"] = len(solution.winning)
    if realizable:
        ctl = SymbolicStrategy(game, solution, robotics_init=robotics_init)
        result.controller = ctl
        result.sizes["strategy_entries"] = sum(len(e) for e in ctl.entries)
        if explicit_strategy:
            result.explicit = ctl.explicit()
            result.sizes["explicit_nodes"] = len(result.explicit["nodes"])
    else:
        result.env_winning = EnvironmentWinningSet(game, ~solution.winning)
        if counterstrategy:
            counter = solve_counter(game)
            cs = CounterStrategy(game, counter, robotics_init=robotics_init)
            if cs.initial != game.mgr.false:
                result.counterstrategy = cs
                if explicit_strategy:
                    result.explicit = cs.explicit()
                    result.sizes["explicit_nodes"] = len(result.explicit["nodes"])
    timings["strategy"] = time.perf_counter() - t3
    timings["total"] = time.perf_counter() - t0
    result.sizes["manager_nodes"] = game.mgr.node_count()
    result.sizes["bits"] = len(game.x) + len(game.y)
    return result
