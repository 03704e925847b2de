"""The benchmark suite's quick mode runs end to end, so the scripts cannot rot.

Runs ``python -m bench --quick --out <tmp>`` once (every stage as its own
subprocess) and checks that it exits 0, that the report has every stage's
section with a table, that each stage wrote its CSV with rows and its plots,
and that every file it wrote carries a ``.quick``/``_quick`` marker (a quick
run never overwrites the full figures). Every stage honours ``$DCG_BENCH_OUT``
and writes into the temporary folder; ``bench/results/`` is looked at too, for
files newer than the run's start. The plots' helpers (plain decimal ticks on
log axes, budget lines, captions) are tested on their own, without a run.
"""

from __future__ import annotations

import csv
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "bench" / "results"

# stage -> (CSV files, plots) it must write (glob patterns)
OUTPUTS: dict[str, tuple[list[str], list[str]]] = {
    "grounding": (["grounding.quick.csv", "grounding_symbols.quick.csv", "grounding_length.quick.csv",
                   "training_corpus_size.quick.csv"],
                  ["grounding_symbols.quick.png", "grounding_length.quick.png", "training_time.quick.png",
                   "training_memory.quick.png"]),
    "free": (["free.quick.csv"], []),
    "h2sl": (["h2sl_cv_*.quick.csv"], []),
    "models": (["bench_models_quick_latest.csv"], []),
    "simulation": (["bench_simulation_quick_latest.csv"], ["bench_simulation_quick.png"]),
    "specwriting": (["specwriting_quick_latest.csv"], ["specwriting.quick.png"]),
    "startup": (["startup.quick.csv"], []),
    "synthesis": (["bench_synthesis_quick_latest.csv"], ["bench_synthesis_quick.png"]),
}
#: What marks a quick run's file (so it never overwrites a full run's).
QUICK_MARKERS = (".quick", "_quick")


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


@pytest.mark.parametrize("stage", sorted(OUTPUTS))
def test_stage_wrote_csv_with_rows(quick_run, stage):
    _, out, started = quick_run
    if stage not in _stages():
        pytest.skip(f"no bench_{stage}.py")
    csvs, plots = OUTPUTS[stage]
    for pattern in csvs:
        found = _fresh(pattern, out, started)
        assert found, f"{stage}: no fresh {pattern} in {out} or {RESULTS}"
        with open(found[0], newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert rows, f"{found[0]} has no rows"
    for pattern in plots:
        assert _fresh(pattern, out, started), f"{stage}: no plot {pattern}"


def test_quick_run_leaves_tracked_results_alone(quick_run):
    """Quick outputs go to the temporary folder or are gitignored: the run dirties nothing under
    bench/results (compared with before the run, so others' full runs do not count)."""
    proc, _, _ = quick_run
    if proc.dirtied is None:
        pytest.skip("not a git checkout")
    assert proc.dirtied == [], proc.dirtied


def test_quick_run_writes_only_marked_files(quick_run):
    """Every file a --quick run writes carries a .quick / _quick marker: the full run's CSV and
    plots (the README's figures) are never overwritten by a smoke run."""
    _, out, _ = quick_run
    # every stage honours $DCG_BENCH_OUT, so the temporary folder holds all the run wrote (the
    # checkout's bench/results may get files from someone else's full run meanwhile)
    fresh = [p for p in out.rglob("*") if p.is_file()]
    assert len(fresh) >= len(OUTPUTS)
    unmarked = [str(p) for p in fresh if not any(m in p.name for m in QUICK_MARKERS)]
    assert unmarked == [], unmarked


# --- the plots' helpers (no benchmark run needed) ----------------------------------------
def _labels(axis) -> list[str]:
    return [t.get_text() for t in axis.get_ticklabels(minor=False) + axis.get_ticklabels(minor=True)
            if t.get_text()]


def test_log_axes_have_plain_decimal_ticks():
    sys.path.insert(0, str(ROOT))
    from bench.common import make_plot

    fig = make_plot([{"label": "CPU", "x": [95, 500, 5000], "y": [0.6, 0.9, 2.5]}], xlabel="symbols",
                    ylabel="ms", title="t", logx=True, logy=True)
    fig.canvas.draw()
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    ys, xs = _labels(ax.yaxis), _labels(ax.xaxis)
    for text in ys + xs:
        assert "times" not in text and "^" not in text and "e" not in text, text
    assert "1" in ys and "2" in ys           # within a decade: the ticks between are labelled too
    assert "1,000" in xs or "1000" in xs


def test_ticks_at_the_data_on_a_log_axis():
    sys.path.insert(0, str(ROOT))
    from bench.common import make_plot

    fig = make_plot([{"label": "s", "x": [3, 10, 30], "y": [0.3, 1.0, 5.0]}], xlabel="capsules", ylabel="ms",
                    title="t", logx=True, logy=True, xticks="data")
    fig.canvas.draw()
    assert _labels(fig.axes[0].xaxis) == ["3", "10", "30"]


def test_budget_line_and_caption():
    sys.path.insert(0, str(ROOT))
    from bench.common import make_plot

    fig = make_plot([{"label": "CPU", "x": [2, 4, 8], "y": [0.3, 0.6, 1.2]}], xlabel="words", ylabel="ms",
                    title="t", logy=True, refs=[{"value": 1.0, "label": "budget 1 ms per utterance"}],
                    caption="Per utterance the median of 3 repeats.")
    ax = fig.axes[0]
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 1 and list(dashed[0].get_ydata()) == [1.0, 1.0]
    assert dashed[0].get_label() == "budget 1 ms per utterance"
    assert "budget 1 ms per utterance" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("median of 3 repeats" in t.get_text() for t in fig.texts)


def test_bars_with_per_row_marks_and_a_reference_line():
    sys.path.insert(0, str(ROOT))
    from bench.common import make_bars

    fig = make_bars(["amba_2", "amba_3"], [
        {"values": [0.11, 1.6], "xlabel": "s", "logx": True, "marks": {"label": "slugs", "values": [0.4, 5.23]}},
        {"values": [192.5, 230.5], "xlabel": "simulated s",
         "refs": [{"value": 204.1, "label": "paper 204.1 s"}]}], title="t", caption="what the bars are")
    left, right = fig.axes
    assert left.get_xscale() == "log"
    assert [c.get_label() for c in left.collections if c.get_label() == "slugs"]
    assert any(ln.get_linestyle() == "--" and list(ln.get_xdata()) == [204.1, 204.1] for ln in right.get_lines())


def test_quick_name():
    sys.path.insert(0, str(ROOT))
    from bench.common import quick_name

    assert quick_name("grounding.csv", True) == "grounding.quick.csv"
    assert quick_name("bench_models", True) == "bench_models_quick"
    assert quick_name("grounding.csv", False) == "grounding.csv"
