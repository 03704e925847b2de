"""The ``dcg`` command line's argument handling: Hydra-style ``KEY=VALUE`` positionals read as
``--set``, and leftovers refused with the subcommand's own usage line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline.cli import build_parser, main, parse_args

ROOT = Path(__file__).resolve().parents[2]
SWEEP = str(ROOT / "configs" / "sweeps" / "beam_width.yaml")


@pytest.mark.parametrize("argv,file_arg,overrides", [
    (["train", "configs/default.yaml", "model.C=0.5"], "configs/default.yaml", ["model.C=0.5"]),
    (["train", "model.C=0.5"], None, ["model.C=0.5"]),                     # the default config
    (["train", "model.C=0.5", "configs/default.yaml"], "configs/default.yaml", ["model.C=0.5"]),
    (["train", "configs/default.yaml", "--set", "seed=1", "--quiet", "model.C=0.5"],
     "configs/default.yaml", ["seed=1", "model.C=0.5"]),                    # after the --set ones
    (["evaluate", "--model", "M", "corpus.eval_split=novel"], None, ["corpus.eval_split=novel"]),
    (["scenario", "configs/scenarios/paper.yaml", "simulation.flight_mode=difficult"],
     "configs/scenarios/paper.yaml", ["simulation.flight_mode=difficult"]),
    (["run", "evaluation.parse=false"], "configs/pipeline.yaml", ["evaluation.parse=false"]),
    (["sweep", SWEEP, "trial.seed=1", "--dry-run", "evaluation.folds=2"], SWEEP,
     ["trial.seed=1", "evaluation.folds=2"]),
])
def test_positional_key_value_is_an_override(argv, file_arg, overrides):
    args = parse_args(build_parser(), argv)
    assert args.overrides == overrides
    assert getattr(args, "sweep", getattr(args, "config", None)) == file_arg
    assert not hasattr(args, "positional_overrides")


@pytest.mark.parametrize("argv,command,message", [
    (["train", "configs/default.yaml", "stray.yaml"], "train", "unrecognized arguments: stray.yaml"),
    (["train", "configs/default.yaml", "--bogus"], "train", "unrecognized arguments: --bogus"),
    (["evaluate", "--model", "M", "configs/default.yaml", "x"], "evaluate", "unrecognized arguments: x"),
    (["scenario", "model.dir=x"], "scenario",
     "'model.dir=x' looks like a KEY=VALUE override; the config argument must come first"),
    (["sweep", "trial.seed=1"], "sweep", "'trial.seed=1' looks like a KEY=VALUE override; the sweep argument must come first"),
    (["run", "configs/pipeline.yaml", "extra"], "run", "unrecognized arguments: extra"),
    (["ground", "--model", "M", "--world", "iss", "--bogus"], "ground", "unrecognized arguments: --bogus"),
    (["synth", "spec.slugsin", "--bogus"], "synth", "unrecognized arguments: --bogus"),
    (["corpus", "stats", "data/corpus", "extra"], "corpus stats", "unrecognized arguments: extra"),
])
def test_leftovers_are_refused_with_the_subcommands_usage(argv, command, message, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"usage: dcg {command} "), err      # not the top-level "usage: dcg [-h]"
    assert f"dcg {command}: error: {message}" in err


def test_train_with_hydra_style_overrides(tmp_path):
    out = tmp_path / "model"
    assert main(["train", "configs/default.yaml", "corpus.tags=[paper]", "model.C=0.5",
                 f"output_dir={out}", "--no-mlflow", "--quiet"]) == 0
    assert json.loads((out / "loglinear.json").read_text())["C"] == 0.5


def test_help_shows_the_positional_overrides():
    sub = build_parser()._subparsers._group_actions[0].choices
    for name in ("train", "evaluate", "scenario", "run", "sweep"):
        assert "[KEY=VALUE ...]" in sub[name].format_usage(), name
    assert "KEY=VALUE" not in sub["ground"].format_usage()


def _help(*command: str) -> str:
    parser = build_parser()
    for name in command:
        parser = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices[name]
    return parser.format_help()


def test_help_texts_are_plain_text():
    text = _help("evaluate")
    assert "with 95% confidence" in " ".join(text.split()) and "%%" not in text
    chat = _help("chat")
    description = chat.split("\n\n", 2)[1]                 # after the usage block
    assert description.startswith("dcg chat --model DIR --world WORLD: ")
    for name in (("chat",), ("corpus", "synth"), ("sweep",), ("synth",)):
        text = _help(*name)
        assert "``" not in text and ":mod:" not in text, name
