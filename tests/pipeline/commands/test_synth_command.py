"""The ``dcg synth`` command (pipeline/commands/synth.py): output, flags and their slugs spellings,
errors. The Controller it returns is tested in tests/pipeline/synthesis/test_controller.py."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline.cli import main

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures" / "gr1"
ROBOT = FIXTURES / "robot_3capsules.slugsin"


def test_cli_single_realizable(capsys):
    assert main(["synth", str(FIXTURES / "simple1.slugsin")]) == 0
    captured = capsys.readouterr()
    assert captured.err.strip() == "RESULT: Specification is realizable."
    assert captured.out == ""


def test_cli_several_files_and_json(capsys):
    a, b = FIXTURES / "simple1.slugsin", FIXTURES / "unrealizable1.slugsin"
    assert main(["synth", str(a), str(b), "--json"]) == 0
    captured = capsys.readouterr()
    assert captured.err.splitlines() == [f"{a}: RESULT: Specification is realizable.",
                                         f"{b}: RESULT: Specification is unrealizable."]
    summary = json.loads(captured.out)
    assert [s["realizable"] for s in summary] == [True, False]
    assert set(summary[0]["timings"]) >= {"parse", "build", "realizability", "strategy"}
    assert summary[1]["env_winning_positions"] > 0


def test_cli_semantics_flags(capsys):
    spec = FIXTURES / "semantics_diference.slugsin"
    assert main(["synth", str(spec)]) == 0
    assert "is realizable" in capsys.readouterr().err
    assert main(["synth", str(spec), "--robotics-init"]) == 0
    assert "is unrealizable" in capsys.readouterr().err
    assert main(["synth", str(FIXTURES / "amba_2.slugsin"), "--cooperative"]) == 0
    assert "is unrealizable" in capsys.readouterr().err


def test_cli_explicit_strategy_to_file(tmp_path, capsys):
    out = tmp_path / "strategy.json"
    assert main(["synth", str(ROBOT), "--explicit-strategy", "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["version"] == 0 and data["variables"][:3] == ["in_a", "in_b", "in_c"]
    assert data["nodes"]["0"]["state"] == [1, 0, 0, 1, 0, 0]
    assert [p.name for p in tmp_path.iterdir()] == ["strategy.json"]  # no temp file left
    assert main(["synth", str(ROBOT), "--explicit-strategy"]) == 0
    assert json.loads(capsys.readouterr().out) == data


def test_cli_counterstrategy(capsys):
    assert main(["synth", str(FIXTURES / "unrealizable1.slugsin"), "--counterstrategy",
                 "--explicit-strategy"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["counterstrategy"] is True and len(data["nodes"]) > 0


def test_cli_errors(tmp_path, capsys):
    bad = tmp_path / "bad.slugsin"
    bad.write_text("[INPUT]\na\n[OUTPUT]\nx\n[ENV_INIT]\nx\n")
    assert main(["synth", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"error: {bad}:6: section [ENV_INIT]: variable x (current outputs) is not allowed" in err


@pytest.mark.parametrize("slugs_flag", ["--sysInitRoboticsSemantics", "--cooperativeGR1Strategy",
                                        "--explicitStrategy", "--counterStrategy"])
def test_cli_accepts_slugs_flag_spellings_as_aliases(slugs_flag):
    from pipeline.cli import build_parser
    from pipeline.commands.synth import SLUGS_ALIASES

    parse = build_parser().parse_args
    ours = SLUGS_ALIASES[slugs_flag]
    assert vars(parse(["synth", "x.slugsin", slugs_flag])) == vars(parse(["synth", "x.slugsin", ours]))
    assert vars(parse(["synth", "x.slugsin", ours]))[ours[2:].replace("-", "_")] is True


def test_cli_slugs_spellings_solve_like_ours(tmp_path, capsys):
    spec = FIXTURES / "semantics_diference.slugsin"
    assert main(["synth", str(spec), "--sysInitRoboticsSemantics"]) == 0
    assert "is unrealizable" in capsys.readouterr().err
    out = tmp_path / "strategy.json"
    assert main(["synth", str(ROBOT), "--explicitStrategy", "--jsonOutput", "-o", str(out)]) == 0
    assert json.loads(out.read_text())["variables"][:3] == ["in_a", "in_b", "in_c"]
    assert main(["synth", str(FIXTURES / "unrealizable1.slugsin"), "--counterStrategy",
                 "--explicitStrategy"]) == 0
    assert json.loads(capsys.readouterr().out)["counterstrategy"] is True
    assert main(["synth", str(ROBOT), "--onlyRealizability"]) == 0
    captured = capsys.readouterr()
    assert captured.err.strip() == "RESULT: Specification is realizable." and captured.out == ""
    assert main(["synth", str(ROBOT), "--onlyRealizability", "--explicitStrategy"]) == 2
    assert "exclude each other" in capsys.readouterr().err


def test_cli_help_lists_slugs_aliases_beside_our_options():
    from pipeline.cli import build_parser

    sub = build_parser()._subparsers._group_actions[0].choices["synth"]
    text = sub.format_help()
    for slugs_flag, ours in [("--sysInitRoboticsSemantics", "--robotics-init"),
                             ("--cooperativeGR1Strategy", "--cooperative"),
                             ("--explicitStrategy", "--explicit-strategy"),
                             ("--counterStrategy", "--counterstrategy")]:
        assert f"{ours}, {slugs_flag}" in text        # one option, its alias beside it
    assert "[--sysInitRoboticsSemantics]" not in text   # the usage line names each option once
