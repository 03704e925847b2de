"""Property tests: random small specs against the explicit-state solver of synth_helpers."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.synthesis import GR1Spec, synthesize
from pipeline.synthesis.counterstrategy import EnvironmentWinningSet
from pipeline.synthesis.fixpoint import solve_counter, solve_gr1
from pipeline.synthesis.game import build_game
from synth_helpers import ExplicitGame, check_strategy_graph, explore_controller

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def formulas(variables: list[str], max_leaves: int = 6):
    """Random prefix formulas over ``variables``."""
    leaves = st.sampled_from(variables + ["1", "0"]) if variables else st.sampled_from(["1", "0"])

    def extend(children):
        return st.one_of(
            children.map(lambda a: f"! {a}"),
            st.tuples(st.sampled_from("&|^"), children, children).map(lambda t: f"{t[0]} {t[1]} {t[2]}"),
        )
    return st.recursive(leaves, extend, max_leaves=max_leaves)


@st.composite
def specs(draw, max_inputs: int = 2, max_outputs: int = 2) -> GR1Spec:
    n_in = draw(st.integers(1, max_inputs))
    n_out = draw(st.integers(1, max_outputs))
    xs = [f"x{i}" for i in range(n_in)]
    ys = [f"y{i}" for i in range(n_out)]
    xp = [v + "'" for v in xs]
    yp = [v + "'" for v in ys]
    section = lambda variables, lo, hi: st.lists(formulas(variables), min_size=lo, max_size=hi)  # noqa: E731
    return GR1Spec(
        inputs=tuple(xs), outputs=tuple(ys),
        env_init=tuple(draw(section(xs, 0, 1))),
        sys_init=tuple(draw(section(xs + ys, 0, 1))),
        env_trans=tuple(draw(section(xs + ys + xp, 0, 2))),
        sys_trans=tuple(draw(section(xs + ys + xp + yp, 0, 2))),
        env_liveness=tuple(draw(section(xs + ys + xp + yp, 0, 2))),
        sys_liveness=tuple(draw(section(xs + ys + xp + yp, 0, 2))),
    )


def bdd_positions(game, u) -> set:
    """Positions of a BDD over x, y as (input index, output index) as ExplicitGame numbers them."""
    out = set()
    for values in EnvironmentWinningSet(game, u):
        xi = sum(1 << (len(game.x) - 1 - k) for k, v in enumerate(game.x) if values[v])
        yi = sum(1 << (len(game.y) - 1 - k) for k, v in enumerate(game.y) if values[v])
        out.add((xi, yi))
    return out


@SETTINGS
@given(specs())
def test_winning_positions_match_explicit_solver(spec):
    explicit = ExplicitGame(spec)
    sys_win = explicit.system_winning()
    game = build_game(spec)
    assert bdd_positions(game, game.cox(game.mgr.true)) == explicit.cox(lambda p, q: True)
    solution = solve_gr1(game, recycle=True)
    assert bdd_positions(game, solution.winning) == sys_win
    assert solve_gr1(game, recycle=False).winning == solution.winning
    env_win = explicit.environment_winning()
    counter = solve_counter(game)
    assert bdd_positions(game, counter.winning) == env_win
    # determinacy: the environment wins exactly where the system does not
    assert env_win == set(explicit.positions) - sys_win
    for robotics in (False, True):
        result = synthesize(spec, robotics_init=robotics)
        assert result.realizable == explicit.realizable(sys_win, robotics)


@SETTINGS
@given(specs())
def test_strategies_win(spec):
    for kwargs in (dict(), dict(robotics_init=True), dict(cooperative=True),
                   dict(cooperative=True, robotics_init=True)):
        result = synthesize(spec, explicit_strategy=True, **kwargs)
        if not result.realizable:
            continue
        robotics = kwargs.get("robotics_init", False)
        states, succ, initial = explore_controller(result.controller, spec)
        check_strategy_graph(spec, states, succ, initial, robotics=robotics)
        nodes = result.explicit["nodes"]
        names = result.explicit["variables"]
        states = [dict(zip(names, map(bool, nodes[str(i)]["state"]))) for i in range(len(nodes))]
        succ = {i: nodes[str(i)]["trans"] for i in range(len(nodes))}
        n_init = len(list(EnvironmentWinningSet(result.game, result.controller.initial)))
        check_strategy_graph(spec, states, succ, list(range(n_init)), robotics=robotics)
        from synth_helpers import slugs_explicit_reference
        assert result.explicit == slugs_explicit_reference(result.controller)


@SETTINGS
@given(specs())
def test_cooperative_matches_explicit_solver(spec):
    """slugs' cooperative fixpoint, explicitly; its winning positions win the ordinary game."""
    from pipeline.synthesis.fixpoint import solve_cooperative
    explicit = ExplicitGame(spec)
    game = build_game(spec)
    coop = solve_cooperative(game).winning
    expected = explicit.cooperative_winning()
    assert bdd_positions(game, coop) == expected
    assert expected <= explicit.system_winning()
    for robotics in (False, True):
        result = synthesize(spec, robotics_init=robotics, cooperative=True)
        assert result.realizable == explicit.realizable(expected, robotics)


@SETTINGS
@given(specs())
def test_counterstrategy_beats_every_system_answer(spec):
    """Explicit counterstrategy: from its initial nodes, every system answer stays in the
    environment winning region and no fair-for-the-system cycle exists."""
    result = synthesize(spec, counterstrategy=True, explicit_strategy=True)
    if result.realizable:
        return
    explicit = ExplicitGame(spec)
    env_win = explicit.environment_winning()
    assert bdd_positions(result.game, result.env_winning.bdd) == env_win
    cs = result.counterstrategy
    assert cs is not None
    graph = result.explicit
    names = graph["variables"]
    nodes = graph["nodes"]
    from synth_helpers import holds, primed
    from pipeline.synthesis.formula import parse_prefix, truth_value
    states = [dict(zip(names, map(bool, nodes[str(i)]["state"]))) for i in range(len(nodes))]
    for i, s in enumerate(states):
        assert cs.layer(s) is not None, "counterstrategy node outside the environment winning region"
        for t in nodes[str(i)]["trans"]:
            tv = {**s, **primed(states[t])}
            assert holds(spec.env_trans, tv), "counterstrategy violates ENV_TRANS"
            assert holds(spec.sys_trans, tv)
    # Every play of the graph is won by the environment: no cycle avoids an assumption
    # A_i, and no strongly connected part meets every system goal G_j.
    from synth_helpers import _sccs
    succ = {i: nodes[str(i)]["trans"] for i in range(len(nodes))}
    label = lambda f, n, t: truth_value(parse_prefix(f), {**states[n], **primed(states[t])})  # noqa: E731
    everything = list(range(len(states)))
    for a in list(spec.env_liveness) or ["1"]:
        avoiding = {n: [t for t in succ[n] if not label(a, n, t)] for n in everything}
        for comp in _sccs(everything, avoiding):
            assert not any(t in comp for n in comp for t in avoiding[n]), f"cycle avoids assumption {a}"
    for comp in _sccs(everything, succ):
        inner = [(n, t) for n in comp for t in succ[n] if t in set(comp)]
        if inner:
            assert not all(any(label(g, n, t) for n, t in inner) for g in list(spec.sys_liveness) or ["1"]), \
                "the system meets all its goals on a cycle"


@SETTINGS
@given(specs())
def test_entry_list_equals_positional_strategy_bdd(spec):
    """The controller's first-covering-entry choice equals slugs' positional strategy S_j."""
    result = synthesize(spec, cooperative=False)
    if not result.realizable:
        return
    ctl = result.controller
    game = result.game
    mgr = game.mgr
    for j, relation in enumerate(ctl.strategies):
        for state in EnvironmentWinningSet(game, game.mgr.true):
            expected = mgr.restrict(relation & game.sys_trans, state)
            assert ctl.moves_from(j, state) == expected
