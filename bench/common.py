"""Helpers shared by the benchmark scripts: output folder, machine description, CSV, plots.

Every ``bench/bench_<stage>.py`` writes its CSV and plots into :func:`results_dir`:
``bench/results/`` by default, or the folder named by the ``DCG_BENCH_OUT``
environment variable (``python -m bench --out DIR`` sets it for every stage; the
quick-mode test uses it to keep the working tree clean). A ``--quick`` run
writes only files whose names carry a ``.quick`` or ``_quick`` marker
(:func:`quick_name`), so it never overwrites a full run's CSV or plots.

Plots (:func:`save_plot`, :func:`save_bars`, :func:`save_bar_panels`) label log
axes in plain decimals, draw budgets and published figures as dashed reference
lines and carry a caption line saying what the points and bars are.
"""

from __future__ import annotations

import csv
import io
import os
import platform
import statistics
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from dcg.world import atomic_write_bytes, atomic_write_text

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


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    return plt


def _refs(ax, refs, axis: str) -> None:
    """Dashed budget / published-figure lines: dicts with ``value``, ``label`` and optionally
    ``style`` (matplotlib line keywords) or ``point`` (an (x, y) marker instead of a line)."""
    from pipeline.harness.plotstyle import REF_STYLE, reference_line

    for r in refs or ():
        if "point" in r:
            x, y = r["point"]
            ax.plot([x], [y], linestyle="none", marker=r.get("marker", "X"), markersize=8,
                    color=r.get("style", {}).get("color", REF_STYLE["color"]), label=r["label"])
        else:
            reference_line(ax, r["value"], r["label"], axis=r.get("axis", axis), **r.get("style", {}))


def make_plot(series, *, xlabel: str, ylabel: str, title: str, logx: bool = False, logy: bool = False,
              refs=None, caption: str = "", xticks="auto"):
    """A line-plot figure of ``series``: dicts with ``label``, ``x``, ``y``, optionally ``lo``/``hi``
    (drawn as error bars) and ``style`` (matplotlib keywords, e.g. a lighter secondary series).

    Log axes get plain decimal tick labels (0.3, 1, 1,000; never 3×10⁰); ``xticks="data"`` puts
    the x ticks at the measured x values. ``refs``: dashed budget / reference lines (see
    :func:`_refs`, horizontal by default); ``caption``: a line under the axes saying what the
    points and bars are. Returns the figure, or None without matplotlib."""
    plt = _pyplot()
    if plt is None:
        return None
    from pipeline.harness.plotstyle import caption as write_caption, plain_log_axis

    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=90)
    xs_all = []
    drawn = 0
    for s in series:
        x, y = list(s["x"]), list(s["y"])
        if not x:
            continue
        xs_all += x
        drawn += 1
        style = {"marker": "o", **s.get("style", {})}
        if "lo" in s and "hi" in s:
            lo = [max(0.0, yy - ll) for yy, ll in zip(y, s["lo"])]
            hi = [max(0.0, hh - yy) for yy, hh in zip(y, s["hi"])]
            ax.errorbar(x, y, yerr=[lo, hi], capsize=3, label=s["label"], **style)
        else:
            ax.plot(x, y, label=s["label"], **style)
    _refs(ax, refs, "y")
    if logx:
        plain_log_axis(ax, "x", ticks=xs_all if xticks == "data" else None)
    elif xticks == "data" and xs_all:
        ax.set_xticks(sorted(set(xs_all)))
    if logy:
        plain_log_axis(ax, "y")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3, which="both")
    if drawn > 1 or refs:
        ax.legend(fontsize=8)
    share = write_caption(fig, caption)
    # a fixed layout: tight_layout costs ~0.3 s a plot
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.12 + share, top=0.92)
    return fig


def save_plot(path: Path, series, *, xlabel: str, ylabel: str, title: str,
              logx: bool = False, logy: bool = False, refs=None, caption: str = "",
              xticks="auto") -> Path | None:
    """Write :func:`make_plot`'s figure as a PNG. Returns the path, or None without matplotlib."""
    fig = make_plot(series, xlabel=xlabel, ylabel=ylabel, title=title, logx=logx, logy=logy,
                    refs=refs, caption=caption, xticks=xticks)
    return _write(fig, path)


def _write(fig, path: Path) -> Path | None:
    if fig is None:
        return None
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    # the fixed margins of make_plot clip a y label beside wide tick labels ("100,000"): the saved
    # area grows to what is drawn; written whole or not at all (a killed benchmark leaves the old plot)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight", pad_inches=0.08)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return path


def make_bars(labels, panels, *, title: str, caption: str = ""):
    """Horizontal bar charts side by side, one bar per label in each panel. A panel is a dict:
    ``values``, ``xlabel``, optionally ``lo``/``hi`` (a range per bar), ``logx``, ``refs``
    (vertical reference lines, :func:`_refs`), ``marks`` ({"label", "values"}: a short dashed
    mark per bar, e.g. a per-row budget), ``points`` ({"label", "values"}: a marker per bar)
    ``annotate`` (a text per bar, at its end) and ``legend`` (its location; default above the axes). Returns the figure, or None without matplotlib."""
    plt = _pyplot()
    if plt is None:
        return None
    from pipeline.harness.plotstyle import REF_STYLE, caption as write_caption, plain_log_axis

    labels = list(labels)
    n = len(labels)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 + 3.4 * len(panels), max(3.4, 0.45 * n + 2.2)), dpi=100,
                             sharey=True, squeeze=False)
    for ax, panel in zip(axes[0], panels):
        values = list(panel["values"])
        err = None
        if panel.get("lo") is not None and panel.get("hi") is not None:
            err = [[max(0.0, v - a) for v, a in zip(values, panel["lo"])],
                   [max(0.0, b - v) for v, b in zip(values, panel["hi"])]]
        ax.barh(range(n), values, xerr=err, capsize=3, color=panel.get("color", "tab:blue"),
                label=panel.get("label"))
        marks = panel.get("marks")
        if marks:
            first = True
            for i, v in enumerate(marks["values"]):
                if v is None or v != v:
                    continue
                ax.vlines(v, i - 0.42, i + 0.42, label=marks["label"] if first else None, **REF_STYLE)
                first = False
        pts = panel.get("points")
        if pts:
            ys = [i for i, v in enumerate(pts["values"]) if v is not None and v == v]
            ax.plot([pts["values"][i] for i in ys], ys, linestyle="none", marker=pts.get("marker", "D"),
                    markersize=5, color=pts.get("color", "tab:green"), label=pts["label"])
        _refs(ax, panel.get("refs"), "x")
        ends = values if err is None else [v + e for v, e in zip(values, err[1])]
        for i, text in enumerate(panel.get("annotate") or ()):
            if text:
                ax.annotate(text, (ends[i], i), textcoords="offset points", xytext=(4, 0), va="center",
                            fontsize=7, color="0.25")
        if panel.get("logx"):
            plain_log_axis(ax, "x")
        ax.set_xlabel(panel["xlabel"], fontsize=8)
        ax.grid(True, axis="x", alpha=0.3, which="both")
        ax.set_axisbelow(True)
        if panel.get("refs") or marks or pts or panel.get("label"):
            where = panel.get("legend", "above")
            if where == "above":   # between the title and the axes: never over a bar or its label
                ax.legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
            else:
                ax.legend(fontsize=7, loc=where)
    axes[0][0].set_yticks(range(n))
    axes[0][0].set_yticklabels(labels, fontsize=8)
    axes[0][0].invert_yaxis()
    fig.suptitle(title, fontsize=10)
    share = write_caption(fig, caption)
    fig.tight_layout(rect=(0, share, 1, 1))
    return fig


def save_bars(path: Path, labels, values, *, xlabel: str, title: str, lo=None, hi=None,
              logx: bool = False, refs=None, caption: str = "") -> Path | None:
    """Write a horizontal bar chart (PNG); ``lo``/``hi`` draw a range per bar, ``refs`` dashed
    vertical reference lines."""
    return _write(make_bars(labels, [{"values": values, "xlabel": xlabel, "lo": lo, "hi": hi, "logx": logx,
                                      "refs": refs}], title=title, caption=caption), path)


def save_bar_panels(path: Path, labels, panels, *, title: str, caption: str = "") -> Path | None:
    """Write :func:`make_bars`'s figure (several panels side by side) as a PNG."""
    return _write(make_bars(labels, panels, title=title, caption=caption), path)


def quick_name(name: str, quick: bool) -> str:
    """A result file's name, marked for a ``--quick`` run so that it never overwrites the full
    run's figures: ``grounding.csv`` -> ``grounding.quick.csv``, ``bench_models`` -> ``bench_models_quick``."""
    if not quick:
        return name
    stem, dot, ext = name.partition(".")
    return f"{stem}.quick.{ext}" if dot else f"{name}_quick"
