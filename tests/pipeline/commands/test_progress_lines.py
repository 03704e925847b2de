"""The long-running commands say what they are doing on stderr, and keep quiet with ``--quiet``
or ``--json`` (stdout stays one JSON document)."""

from __future__ import annotations

import json
import re

import pytest

from pipeline.cli import build_parser, main
from pipeline.harness import progress

LINE = re.compile(r"dcg evaluate: .+ \(\d+ s\)")


@pytest.fixture
def every_stage_reported(monkeypatch):
    """Every stage reported at once (a stage of the tiny model takes well under the real second)."""
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    monkeypatch.setattr(progress, "EVERY_S", 0.05)
    monkeypatch.setattr(progress, "_POLL_S", 0.01)


def _evaluate(model, *extra):
    return main(["evaluate", "--model", str(model), "--split", "train", "--no-mlflow", *extra])


@pytest.mark.usefixtures("every_stage_reported")
def test_evaluate_prints_its_stages_on_stderr_and_its_results_on_stdout(tiny_model, capsys):
    assert _evaluate(tiny_model) == 0
    out, err = capsys.readouterr()
    assert "root accuracy" in out and "dcg evaluate:" not in out
    lines = err.splitlines()
    assert lines and all(LINE.fullmatch(line) for line in lines), err
    assert any(line.startswith("dcg evaluate: reading the corpus data/corpus/train.jsonl") for line in lines)


@pytest.mark.usefixtures("every_stage_reported")
@pytest.mark.parametrize("flag", ["--json", "--quiet"])
def test_json_and_quiet_print_no_progress(tiny_model, capsys, flag):
    assert _evaluate(tiny_model, flag) == 0
    out, err = capsys.readouterr()
    assert "dcg evaluate:" not in err
    if flag == "--json":
        assert json.loads(out)["n"] == 14          # stdout is one JSON document, nothing else


def test_every_long_running_command_takes_quiet(tmp_path):
    parser = build_parser()
    out = str(tmp_path / "out")
    for argv in (["train"], ["evaluate", "--model", "m"], ["run"], ["scenario", "s.yaml"], ["sweep", "s.yaml"],
                 ["corpus", "validate", "c"], ["corpus", "stats", "c"], ["corpus", "synth", "-o", out],
                 ["corpus", "annotate", "--world", "iss", "go"], ["corpus", "add", "d", "--corpus", "c",
                                                                   "--split", "train"],
                 ["corpus", "import-h2sl", "src", out], ["corpus", "export-h2sl", "c", out]):
        assert parser.parse_args([*argv, "--quiet"]).quiet is True, argv
