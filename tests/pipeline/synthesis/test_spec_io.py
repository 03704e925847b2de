"""Reading, writing and checking specs; error messages."""

from __future__ import annotations

import re

import pytest

from pipeline.synthesis import (GR1Spec, SpecError, load_spec, parse_slugsin, parse_structuredslugs,
                                synthesize, write_slugsin, write_structuredslugs)
from pipeline.synthesis.formula import FormulaSyntaxError, parse_prefix, to_infix, truth_value
from synth_helpers import assignments

BASIC = """\
# comment
[INPUT]
a
b

[OUTPUT]
x

[ENV_INIT]
! a

[SYS_INIT]
| a x

[ENV_TRANS]
| ! a ! a'

[SYS_TRANS]
^ x' a'

[ENV_LIVENESS]
b'

[SYS_LIVENESS]
& x ! x'
"""


def test_parse_slugsin_sections_and_lines():
    spec = parse_slugsin(BASIC, source="basic.slugsin")
    assert spec.inputs == ("a", "b") and spec.outputs == ("x",)
    assert spec.env_init == ("! a",) and spec.sys_trans == ("^ x' a'",)
    assert spec.line_of("sys_trans", 0) == 19
    assert spec.source == "basic.slugsin"


def test_write_slugsin_round_trip():
    spec = parse_slugsin(BASIC)
    again = parse_slugsin(write_slugsin(spec))
    assert again == spec


def test_write_structuredslugs_round_trip_is_equivalent():
    spec = parse_slugsin(BASIC)
    text = write_structuredslugs(spec)
    assert "x' ^ a'" in text or "x' ^ a'" in text.replace("(", "").replace(")", "")
    again = parse_structuredslugs(text)
    for section in ("env_init", "sys_init", "env_trans", "sys_trans", "env_liveness", "sys_liveness"):
        for f, g in zip(getattr(spec, section), getattr(again, section)):
            pf, pg = parse_prefix(f), parse_prefix(g)
            names = sorted(pf.variables | pg.variables)
            for values in assignments(tuple(names)):
                assert truth_value(pf, values) == truth_value(pg, values), (section, f, g)


def test_structured_integers_metadata(fixtures):
    spec = load_spec(fixtures / "water_reservoir.structuredslugs")
    (level,) = spec.integers
    assert (level.name, level.minimum, level.maximum) == ("level", 3, 107)
    assert level.bits[0] == "level@0.3.107" and level.bits[1:] == tuple(f"level@{i}" for i in range(1, 7))
    assert level.decode({**level.encode(10)}) == 10
    with pytest.raises(SpecError):
        write_structuredslugs(spec)


def test_memory_operators():
    f = parse_prefix("$ 3 & a b | ? 0 c ! ? 1")
    for values in assignments(("a", "b", "c")):
        assert truth_value(f, values) == (not ((values["a"] and values["b"]) or values["c"]))
    assert to_infix(parse_prefix("| & a b ! c")) == "a & b | !c"


@pytest.mark.parametrize("text,message", [
    ("& a", "premature end of line"),
    ("a b", "stray characters"),
    ("? 0", "outside of a '$'"),
    ("$ 2 a ? 1", "has not been stored"),
    ("$ x a", "number of memory elements"),
])
def test_formula_syntax_errors(text, message):
    with pytest.raises(FormulaSyntaxError, match=re.escape(message)):
        parse_prefix(text)


def _replace(text, old, new):
    assert old in text
    return text.replace(old, new, 1)


def test_malformed_formula_names_file_and_line():
    with pytest.raises(SpecError) as e:
        parse_slugsin(_replace(BASIC, "^ x' a'", "^ x' "), source="bad.slugsin")
    msg = str(e.value)
    assert msg.startswith("bad.slugsin:19: section [SYS_TRANS]: malformed formula")
    assert "premature end of line" in msg
    assert e.value.line == 19 and e.value.section == "[SYS_TRANS]"


@pytest.mark.parametrize("section_text,replacement,variable,line,header", [
    ("! a\n", "! x\n", "x", 10, "[ENV_INIT]"),                 # outputs not in ENV_INIT
    ("| a x\n", "| a' x\n", "a'", 13, "[SYS_INIT]"),          # no next values in SYS_INIT
    ("| ! a ! a'\n", "| ! a ! x'\n", "x'", 16, "[ENV_TRANS]"),  # no next outputs in ENV_TRANS
])
def test_variable_not_allowed_in_section(section_text, replacement, variable, line, header):
    with pytest.raises(SpecError) as e:
        parse_slugsin(_replace(BASIC, section_text, replacement), source="s.slugsin")
    msg = str(e.value)
    assert msg.startswith(f"s.slugsin:{line}: section {header}: variable {variable} ")
    assert "is not allowed" in msg
    assert e.value.variable == variable


def test_liveness_sections_may_use_everything():
    spec = parse_slugsin(_replace(BASIC, "b'\n", "& b' x'\n"))
    assert spec.env_liveness == ("& b' x'",)


def test_unknown_variable():
    with pytest.raises(SpecError) as e:
        parse_slugsin(_replace(BASIC, "^ x' a'", "^ x' c'"), source="u.slugsin")
    assert "u.slugsin:19: section [SYS_TRANS]: unknown variable c': not declared" in str(e.value)


def test_unknown_section_and_stray_line():
    with pytest.raises(SpecError, match=r"x.slugsin:2: unknown section '\[FOO\]'"):
        parse_slugsin("[INPUT]\n[FOO]\n", source="x.slugsin")
    with pytest.raises(SpecError, match=r"x.slugsin:1: line 'a' is not inside a \[SECTION\]"):
        parse_slugsin("a\n[INPUT]\n", source="x.slugsin")


def test_duplicate_variable():
    with pytest.raises(SpecError, match="declared twice"):
        parse_slugsin("[INPUT]\na\n[OUTPUT]\na\n")


def test_structured_errors():
    with pytest.raises(SpecError) as e:
        parse_structuredslugs("[INPUT]\nx:0...3\n[OUTPUT]\ny\n[SYS_TRANS]\ny -> z' = 2\n", source="t.structuredslugs")
    assert str(e.value).startswith("t.structuredslugs:6: section [SYS_TRANS]: cannot parse formula")
    assert "unknown variable" in str(e.value) and "z'" in str(e.value)
    with pytest.raises(SpecError, match="t.structuredslugs:2: .*min...max"):
        parse_structuredslugs("[INPUT]\nx:0..3\n", source="t.structuredslugs")
    with pytest.raises(SpecError) as e:
        parse_structuredslugs("[INPUT]\nx:0...2\n[OUTPUT]\ny\n[ENV_TRANS]\ny' | x = 1\n", source="t.structuredslugs")
    assert "variable y' (next outputs) is not allowed" in str(e.value)
    assert "[ENV_TRANS]" in str(e.value)
    with pytest.raises(SpecError, match="subtraction"):
        parse_structuredslugs("[OUTPUT]\nx:0...3\n[SYS_TRANS]\nx' = x - 1\n")


def test_structured_integer_semantics():
    """x:2...6 with x' = x + 1: check the encoding by enumeration."""
    spec = parse_structuredslugs("[OUTPUT]\nx:2...6\n[SYS_TRANS]\nx' = x+1\nx' != 4\n")
    (x,) = spec.integers
    assert len(x.bits) == 3
    from synth_helpers import holds, primed
    for old in range(2, 7):
        for new in range(2, 7):
            values = {**x.encode(old), **primed(x.encode(new))}
            assert holds(spec.sys_trans, values) == (new == old + 1 and new != 4)
    # the range constraint is in SYS_INIT and (primed) SYS_TRANS
    assert any("x@2" in f for f in spec.sys_init)


def test_load_spec_errors(tmp_path):
    with pytest.raises(SpecError, match="cannot read spec"):
        load_spec(tmp_path / "missing.slugsin")
    other = tmp_path / "spec.txt"
    other.write_text("[INPUT]\n")
    with pytest.raises(SpecError, match="unknown spec format"):
        load_spec(other)


def test_gr1spec_built_in_memory_is_checked():
    spec = GR1Spec(inputs=("a",), outputs=("x",), env_trans=("x'",))
    with pytest.raises(SpecError, match=r"<memory>: section \[ENV_TRANS\]: variable x' \(next outputs\) is not allowed"):
        synthesize(spec)


def test_backends_agree(fixtures):
    for name, explicit in (("simple1.slugsin", True), ("unrealizable1.slugsin", True),
                           ("semantics_diference.slugsin", True), ("robot_3capsules.slugsin", True),
                           ("water_reservoir.structuredslugs", False)):
        spec = load_spec(fixtures / name)
        for kwargs in (dict(), dict(robotics_init=True), dict(cooperative=True)):
            a = synthesize(spec, backend="cudd", explicit_strategy=explicit, **kwargs)
            b = synthesize(spec, backend="autoref", explicit_strategy=explicit, **kwargs)
            assert a.game.mgr.backend == "cudd" and b.game.mgr.backend == "autoref"
            assert a.realizable == b.realizable
            assert a.explicit == b.explicit
            if a.realizable:
                ctl_a, ctl_b = a.controller, b.controller
                x0 = {v: False for v in spec.inputs}
                if name == "robot_3capsules.slugsin":
                    x0["in_a"] = True
                if spec.env_init and name != "robot_3capsules.slugsin":
                    continue
                assert ctl_a.reset(x0) == ctl_b.reset(x0)


def test_backend_env_var(monkeypatch, fixtures):
    from pipeline.synthesis.bdd import resolve_backend
    monkeypatch.setenv("DCG_BDD_BACKEND", "autoref")
    assert resolve_backend() == "autoref"
    assert synthesize(load_spec(fixtures / "simple1.slugsin")).game.mgr.backend == "autoref"
    monkeypatch.setenv("DCG_BDD_BACKEND", "nonsense")
    from pipeline.synthesis import SynthesisError
    with pytest.raises(SynthesisError, match="unknown BDD backend"):
        resolve_backend()


def test_integer_variable_named_in_section_error():
    with pytest.raises(SpecError) as e:
        parse_structuredslugs("[INPUT]\na\n[OUTPUT]\nc:0...3\n[ENV_TRANS]\na' | c' = 1\n", source="i.structuredslugs")
    msg = str(e.value)
    assert msg.startswith("i.structuredslugs:6: section [ENV_TRANS]: variable c' (bit c@")
    assert "(next outputs) is not allowed in [ENV_TRANS]" in msg


def test_single_value_integer_has_no_bits():
    spec = parse_structuredslugs("[OUTPUT]\nk:5...5\nb\n[SYS_TRANS]\nb' <-> k = 5\n")
    (k,) = spec.integers
    assert k.bits == () and spec.outputs == ("b",)
    assert synthesize(spec).realizable


def test_dumps_strategy_round_trip(fixtures):
    import json
    from pipeline.synthesis.io_json import dumps_strategy
    result = synthesize(load_spec(fixtures / "simple2.slugsin"), explicit_strategy=True)
    text = dumps_strategy(result.explicit)
    assert text.startswith('{"version": 0,\n "slugs": "0.0.1",\n\n "variables": [')
    assert json.loads(text) == result.explicit


def test_write_atomic_replaces_file(tmp_path):
    from pipeline.synthesis.io_json import write_atomic
    target = tmp_path / "out.json"
    target.write_text("old")
    write_atomic(target, "new")
    assert target.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]
