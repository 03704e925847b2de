"""Helpers shared by the benchmark scripts: output folder, machine description, CSV, plots.

Every ``bench/bench_<stage>.py`` writes its CSV and plots into :func:`results_dir`:
``bench/results/`` by default, or the folder named by the ``DCG_BENCH_OUT``
environment variable (``python -m bench --out DIR`` sets it for every stage; the
quick-mode test uses it to keep the working tree clean).
"""

from __future__ import annotations

import csv
import io
import os
import platform
import statistics
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from dcg.world import atomic_write_text

HERE = Path(__file__).resolve().parent
DEFAULT_RESULTS = HERE / "results"
OUT_ENV = "DCG_BENCH_OUT"

PACKAGES = ("numpy", "scipy", "scikit-learn", "nltk", "dd", "mlflow", "torch", "omega", "matplotlib")


def results_dir() -> Path:
    """Where CSV and plots go: ``$DCG_BENCH_OUT`` or ``bench/results/`` (created)."""
    out = Path(os.environ.get(OUT_ENV) or DEFAULT_RESULTS)
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_csv(path: Path, rows: Sequence[Mapping], fieldnames: Iterable[str] | None = None) -> Path | None:
    """Write ``rows`` as CSV, atomically (:func:`dcg.world.atomic_write_text`); nothing if no rows.

    Columns: ``fieldnames``, or every key of the rows in the order they first appear.
    """
    if not rows:
        return None
    fields = list(fieldnames) if fieldnames is not None else list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=fields)
    w.writeheader()
    w.writerows(rows)
    return atomic_write_text(path, buf.getvalue())


def machine_description() -> str:
    """CPU model, cores, Python, OS and the versions of the packages the figures depend on."""
    import importlib.metadata as md

    try:
        cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                    if line.startswith("model name")), platform.processor())
    except OSError:
        cpu = platform.processor()
    versions = []
    for pkg in PACKAGES:
        try:
            versions.append(f"{pkg} {md.version(pkg)}")
        except md.PackageNotFoundError:
            pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()} {platform.release()}; " + ", ".join(versions))


def machine_line() -> str:
    """One markdown line naming the machine, the versions and the current load, for under a table."""
    try:
        load = f"; 1-min load average {os.getloadavg()[0]:.1f}"
    except OSError:
        load = ""
    return f"Machine: {machine_description()}{load}."


def spread(xs) -> tuple[float, float, float]:
    """(median, min, max) of ``xs``; NaNs if empty."""
    xs = [x for x in xs if x == x]
    if not xs:
        nan = float("nan")
        return nan, nan, nan
    return statistics.median(xs), min(xs), max(xs)


def save_plot(path: Path, series, *, xlabel: str, ylabel: str, title: str,
              logx: bool = False, logy: bool = False) -> Path | None:
    """Write a line plot (PNG, matplotlib Agg) of ``series``: dicts with ``label``, ``x``, ``y``
    and optionally ``lo``/``hi`` (drawn as error bars). Returns the path, or None without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, ax = plt.subplots(figsize=(6.0, 4.0), dpi=90)
    fig.subplots_adjust(left=0.15, right=0.97, bottom=0.13, top=0.92)   # tight_layout costs ~0.3 s a plot
    for s in series:
        x, y = list(s["x"]), list(s["y"])
        if not x:
            continue
        if "lo" in s and "hi" in s:
            lo = [max(0.0, yy - ll) for yy, ll in zip(y, s["lo"])]
            hi = [max(0.0, hh - yy) for yy, hh in zip(y, s["hi"])]
            ax.errorbar(x, y, yerr=[lo, hi], marker="o", capsize=3, label=s["label"])
        else:
            ax.plot(x, y, marker="o", label=s["label"])
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3, which="both")
    if len(series) > 1:
        ax.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def save_bars(path: Path, labels, values, *, xlabel: str, title: str, lo=None, hi=None,
              logx: bool = False) -> Path | None:
    """Write a horizontal bar chart (PNG, matplotlib Agg); ``lo``/``hi`` draw a range per bar."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    labels, values = list(labels), list(values)
    fig, ax = plt.subplots(figsize=(7.0, 0.45 * len(labels) + 1.2), dpi=100)
    err = None
    if lo is not None and hi is not None:
        err = [[max(0.0, v - a) for v, a in zip(values, lo)], [max(0.0, b - v) for v, b in zip(values, hi)]]
    ax.barh(range(len(labels)), values, xerr=err, capsize=3, color="tab:blue")
    ax.set_yticks(range(len(labels)))
    ax.set_yticklabels(labels, fontsize=8)
    ax.invert_yaxis()
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
