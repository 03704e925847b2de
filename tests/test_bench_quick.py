"""The benchmark suite's quick mode runs end to end, so the scripts cannot rot.

Runs ``python -m bench --quick --out <tmp>`` once (every stage as its own
subprocess) and checks that it exits 0, that the report has every stage's
section with a table, and that each stage wrote its CSV with rows. Stages that
honour ``$DCG_BENCH_OUT`` write into the temporary folder; the others write
their (gitignored) CSV into ``bench/results/``, so both places are looked at,
for files newer than the run's start.
"""

from __future__ import annotations

import csv
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"

# stage -> CSV files it must write (glob patterns)
CSVS = {
    "grounding": ["grounding.quick.csv", "grounding_symbols.quick.csv", "grounding_length.quick.csv",
                  "training_corpus_size.quick.csv"],
    "free": ["free.quick.csv"],
    "h2sl": ["h2sl_cv_*.quick.csv"],
    "models": ["bench_models_quick_latest.csv"],
    "simulation": ["bench_simulation_quick_latest.csv"],
    "specwriting": ["specwriting_latest.csv"],
    "synthesis": ["bench_synthesis_latest.csv"],
}
PLOTS = {
    "grounding": ["grounding_symbols.quick.png", "grounding_length.quick.png", "training_time.quick.png",
                  "training_memory.quick.png"],
    "simulation": ["bench_simulation_quick.png"],
    "specwriting": ["specwriting.quick.png"],
}


def _stages() -> list[str]:
    return sorted(p.stem[len("bench_"):] for p in (ROOT / "bench").glob("bench_*.py"))


def _dirty_results() -> set[str] | None:
    """``git status`` lines under bench/results (None outside a git checkout)."""
    try:
        proc = subprocess.run(["git", "status", "--porcelain", "--", "bench/results"], cwd=ROOT,
                              capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return set(proc.stdout.splitlines()) if proc.returncode == 0 else None


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench_quick")
    started = time.time() - 1.0
    before = _dirty_results()
    # 240 s: the suite takes under a minute on an idle 2-core machine; leave room for a loaded one
    proc = subprocess.run([sys.executable, "-m", "bench", "--quick", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=240)
    after = _dirty_results()
    proc.dirtied = None if before is None or after is None else sorted(after - before)
    return proc, out, started


def _fresh(pattern: str, out: Path, started: float) -> list[Path]:
    return [p for base in (out, RESULTS) for p in base.glob(pattern) if p.stat().st_mtime >= started]


def test_quick_suite_exits_zero(quick_run):
    proc, _, _ = quick_run
    assert proc.returncode == 0, proc.stderr[-3000:]


def test_report_has_every_stage_with_a_table(quick_run):
    _, out, _ = quick_run
    report = (out / "REPORT.quick.md").read_text()
    assert "Machine:" in report
    sections = dict(re.findall(r"^## (\w+) \(([^)]*)\)$", report, flags=re.M))
    for stage in _stages():
        assert stage in sections, f"no section for {stage}"
        assert "FAILED" not in sections[stage], f"{stage} failed"
        body = report.split(f"## {stage} (", 1)[1].split("\n## ", 1)[0]
        assert re.search(r"^\|.*\|$", body, flags=re.M), f"{stage}: no markdown table"


@pytest.mark.parametrize("stage", sorted(CSVS))
def test_stage_wrote_csv_with_rows(quick_run, stage):
    _, out, started = quick_run
    if stage not in _stages():
        pytest.skip(f"no bench_{stage}.py")
    for pattern in CSVS[stage]:
        found = _fresh(pattern, out, started)
        assert found, f"{stage}: no fresh {pattern} in {out} or {RESULTS}"
        with open(found[0], newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert rows, f"{found[0]} has no rows"
    for pattern in PLOTS.get(stage, []):
        assert _fresh(pattern, out, started), f"{stage}: no plot {pattern}"


def test_quick_run_leaves_tracked_results_alone(quick_run):
    """Quick outputs go to the temporary folder or are gitignored: the run dirties nothing under
    bench/results (compared with before the run, so others' full runs do not count)."""
    proc, _, _ = quick_run
    if proc.dirtied is None:
        pytest.skip("not a git checkout")
    assert proc.dirtied == [], proc.dirtied
