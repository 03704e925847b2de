"""Progress lines: one per stage that runs over a second, then one every few seconds, the innermost
stage only, and nothing at all outside a command's ``reporting`` block."""

from __future__ import annotations

import threading
import time

from pipeline.harness import progress


def _progress_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "dcg-progress"]


def test_a_stage_is_reported_after_the_delay_then_at_most_every_few_seconds():
    reporter = progress.Reporter("dcg evaluate")
    stage = progress.Stage("grounding the test split", total=480, unit="examples", started=100.0)
    reporter.push(stage)
    try:
        assert reporter.due(100.0 + progress.DELAY_S / 2) is None          # quick stages say nothing
        stage.advance(120)
        assert reporter.due(100.0 + progress.DELAY_S) == \
            f"dcg evaluate: grounding the test split: 120/480 examples ({progress.DELAY_S:.0f} s)"
        assert reporter.due(100.0 + progress.DELAY_S + 0.5) is None        # not a flood
        later = 100.0 + progress.DELAY_S + progress.EVERY_S
        assert reporter.due(later) == f"dcg evaluate: grounding the test split: 120/480 examples ({later - 100:.0f} s)"
        # a long stage: the gap grows to a quarter of its age (50 s old: 12.5 s, not EVERY_S)
        assert reporter.due(140.0) is not None
        assert reporter.due(150.0) is None and reporter.due(154.0) is not None
    finally:
        reporter.pop(stage)
        reporter.close()


def test_only_the_innermost_stage_is_reported_and_a_finished_one_never_again():
    reporter = progress.Reporter("dcg run")
    outer = progress.Stage("training on 14 examples", started=0.0)
    inner = progress.Stage("opening the mlflow store sqlite:///x.db", started=0.0)
    reporter.push(outer)
    reporter.push(inner)
    assert reporter.due(2.0) == "dcg run: opening the mlflow store sqlite:///x.db (2 s)"
    reporter.pop(inner)
    assert reporter.due(2.5) == "dcg run: training on 14 examples (2 s)"
    reporter.pop(outer)
    assert reporter.due(100.0) is None
    reporter.close()


def test_outside_a_command_stages_print_nothing_and_start_no_thread(capsys):
    with progress.stage("slow library call") as s:
        s.advance(3)
    assert list(progress.each("items", [1, 2, 3])) == [1, 2, 3]
    assert s.done == 3 and not _progress_threads()
    with progress.reporting("dcg evaluate", enabled=False), progress.stage("quiet"):
        time.sleep(0.3)
    assert capsys.readouterr().err == "" and not _progress_threads()


def test_a_real_reporter_writes_whole_lines_at_a_bounded_rate(capsys, monkeypatch):
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    monkeypatch.setattr(progress, "EVERY_S", 0.4)
    with progress.reporting("dcg corpus validate"):
        seen = []
        for item in progress.each("validating", range(4), unit="files"):
            seen.append(item)
            time.sleep(0.3)
    assert seen == [0, 1, 2, 3] and not _progress_threads()    # the thread ends with the command
    lines = capsys.readouterr().err.splitlines()
    assert lines, "a 1.2 s stage wrote no progress line"
    assert len(lines) <= 1.2 / 0.4 + 1                         # at most one per EVERY_S
    assert all(line.startswith("dcg corpus validate: validating: ") and line.endswith(" s)") for line in lines)
    assert "\r" not in "".join(lines)
