"""Same answers as slugs on the reference specs, under each semantics of expected.tsv."""

from __future__ import annotations

import pytest

from pipeline.synthesis import load_spec, parse_slugsin, synthesize
from pipeline.synthesis.spec import FORMULA_SECTIONS
from synth_helpers import FIXTURES, SHARED, check_strategy_graph, expected_rows, explore_controller

ROWS = expected_rows()
SEMANTICS = {
    "default": dict(),
    "robotics_init": dict(robotics_init=True),
    "cooperative": dict(cooperative=True),
}


def _cases():
    for row in ROWS:
        for column, kwargs in SEMANTICS.items():
            yield pytest.param(row["spec"], column, kwargs, row[column], id=f"{row['spec']}-{column}")


@pytest.mark.parametrize("name,column,kwargs,expected", list(_cases()))
def test_same_answer_as_slugs(name, column, kwargs, expected):
    result = synthesize(load_spec(FIXTURES / name), **kwargs)
    assert result.message == ("RESULT: Specification is realizable." if expected == "realizable"
                              else "RESULT: Specification is unrealizable.")
    assert (result.controller is not None) == (expected == "realizable")
    assert (result.env_winning is not None) == (expected != "realizable")


def _slow_cases():
    import csv
    path = SHARED / "expected.tsv"
    if not path.exists():
        return []
    with open(path) as fh:
        rows = [r for r in csv.DictReader(fh, delimiter="\t")
                if ("amba_3" in r["spec"] or "amba_4" in r["spec"] or "amba_5" in r["spec"]
                    or "basicEvasion" in r["spec"])]
    out = []
    for row in rows:
        for column, kwargs in SEMANTICS.items():
            if row[column]:
                out.append(pytest.param(row["spec"], kwargs, row[column], id=f"{row['spec']}-{column}"))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name,kwargs,expected", _slow_cases())
def test_same_answer_as_slugs_large(name, kwargs, expected):
    result = synthesize(load_spec(SHARED / name), **kwargs)
    assert result.realizable == (expected == "realizable")


STRUCTURED = sorted(p.name for p in FIXTURES.glob("*.structuredslugs"))


@pytest.mark.parametrize("name", STRUCTURED)
def test_structured_compiles_like_slugs(name):
    """Our compilation of .structuredslugs gives slugs' .compiled.slugsin, token for token."""
    ours = load_spec(FIXTURES / name)
    theirs = parse_slugsin((FIXTURES / name.replace(".structuredslugs", ".compiled.slugsin")).read_text())
    assert ours.inputs == theirs.inputs
    assert ours.outputs == theirs.outputs
    for section in FORMULA_SECTIONS:
        assert [f.split() for f in getattr(ours, section)] == [f.split() for f in getattr(theirs, section)], section


#: Strategy checks that take seconds: run with -m slow (their default-semantics case runs always).
_SLOW_STRATEGY_CHECKS = {"multi_robot_scenario.compiled.slugsin", "error_resilience_exampleB.compiled.slugsin"}


def _small_realizable():
    for row in ROWS:
        for column, kwargs in SEMANTICS.items():
            if row[column] == "realizable" and row["spec"] != "fastslow_ICRA.slugsin":
                slow = row["spec"] == "amba_2.slugsin" or (row["spec"] in _SLOW_STRATEGY_CHECKS
                                                         and column != "default")
                marks = [pytest.mark.slow] if slow else []
                yield pytest.param(row["spec"], kwargs, id=f"{row['spec']}-{column}", marks=marks)


def _json_graph(explicit):
    names = explicit["variables"]
    nodes = explicit["nodes"]
    states = [dict(zip(names, map(bool, nodes[str(i)]["state"]))) for i in range(len(nodes))]
    succ = {i: list(nodes[str(i)]["trans"]) for i in range(len(nodes))}
    return states, succ


@pytest.mark.parametrize("name,kwargs", list(_small_realizable()))
def test_explicit_strategy_wins(name, kwargs):
    spec = load_spec(FIXTURES / name)
    if len(spec.inputs) + len(spec.outputs) > 22:
        pytest.skip("too many bits for the explicit check")
    result = synthesize(spec, explicit_strategy=True, **kwargs)
    explicit = result.explicit
    assert explicit["version"] == 0 and explicit["variables"] == list(spec.inputs + spec.outputs)
    states, succ = _json_graph(explicit)
    from synth_helpers import holds
    initial = []
    for i, s in enumerate(states):
        if explicit["nodes"][str(i)]["rank"] == 0 and holds(spec.env_init, s) and holds(spec.sys_init, s):
            initial.append(i)
        else:
            break
    assert initial, "no initial nodes"
    check_strategy_graph(spec, states, succ, initial, robotics=kwargs.get("robotics_init", False))
    if len(explicit["nodes"]) <= 1000:
        from synth_helpers import slugs_explicit_reference
        assert explicit == slugs_explicit_reference(result.controller)


@pytest.mark.parametrize("name,kwargs", list(_small_realizable()))
def test_symbolic_controller_wins(name, kwargs):
    spec = load_spec(FIXTURES / name)
    if len(spec.inputs) + len(spec.outputs) > 22:
        pytest.skip("too many bits for the explicit check")
    ctl = synthesize(spec, **kwargs).controller
    states, succ, initial = explore_controller(ctl, spec)
    check_strategy_graph(spec, states, succ, initial, robotics=kwargs.get("robotics_init", False))
