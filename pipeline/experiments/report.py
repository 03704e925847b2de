"""The sweep's comparison table and plots.

Written to the sweep's output directory (and logged to the parent mlflow run):

* ``summary.md`` / ``summary.csv``: per variant and metric, the mean and the 95%
  Student t-interval (:mod:`pipeline.experiments.stats`) over the observations:
  the per-fold values of every seed under cross-validation, one value per seed
  on a held-out split;
* ``trials.csv``: one row per trial (variant, seed, status, metrics, error);
* ``learning_curve.png``: accuracy against training-set size, when the variants
  differ in ``corpus.train_fraction``;
* ``ablation.png``: the non-timing metrics per variant, bars with intervals;
* ``latency.png``: the distribution of per-example grounding latency per variant.

Everything is a pure function of the results: the same results give the same
files, byte for byte.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from dcg.config import get_path
from dcg.errors import ConfigError

from .results import TrialResult
from .spec import SweepSpec, Trial
from .stats import CONFIDENCE, Interval, metric_bounds, t_interval

#: The training-config key a learning-curve sweep varies.
LEARNING_CURVE_KEY = "corpus.train_fraction"
#: The per-example latency sample a trial may report (milliseconds).
LATENCY_SAMPLE = "latency_ms"
#: A trial metric with the number of training examples (mean over folds), for the x axis.
TRAIN_SIZE_METRIC = "train_examples"


def is_timing(metric: str) -> bool:
    return "latency" in metric or "seconds" in metric or metric.endswith(("_ms", "_s"))


@dataclass(frozen=True)
class SummaryRow:
    variant: str
    metric: str
    interval: Interval
    trials: int
    finished: int


def observations(results: Sequence[TrialResult], metric: str) -> list[float]:
    """A metric's observations over finished trials: per-fold samples if given, else the value."""
    out: list[float] = []
    for r in results:
        if not r.ok:
            continue
        if r.samples.get(metric):
            out += r.samples[metric]
        elif metric in r.metrics:
            out.append(r.metrics[metric])
    return out


def summarize(spec: SweepSpec, trials: Sequence[Trial],
              results: Mapping[str, TrialResult]) -> list[SummaryRow]:
    rows = []
    for v in spec.variants:
        vt = [t for t in trials if t.variant == v.name]
        vr = [results[t.id] for t in vt if t.id in results]
        finished = sum(r.ok for r in vr)
        for m in spec.metrics:
            rows.append(SummaryRow(v.name, m, t_interval(observations(vr, m), bounds=metric_bounds(m)),
                                   len(vt), finished))
    return rows


def fmt(x: float) -> str:
    if not math.isfinite(x):
        return "—"
    a = abs(x)
    if a >= 100:
        return f"{x:.0f}"
    if a >= 10:
        return f"{x:.1f}"
    if a > 1:
        return f"{x:.2f}"
    return f"{x:.3f}"


def fmt_interval(iv: Interval) -> str:
    if iv.n == 0:
        return "—"
    if not math.isfinite(iv.low):
        return f"{fmt(iv.mean)} (n=1)"
    return f"{fmt(iv.mean)} [{fmt(iv.low)}, {fmt(iv.high)}]"


def markdown_table(spec: SweepSpec, rows: Sequence[SummaryRow],
                   results: Mapping[str, TrialResult], trials: Sequence[Trial]) -> str:
    by = {(r.variant, r.metric): r for r in rows}
    head = ["variant", "trials ok"] + list(spec.metrics)
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] * 2 + ["--:"] * len(spec.metrics)) + "|"]
    for v in spec.variants:
        first = by.get((v.name, spec.metrics[0])) if spec.metrics else None
        n_t = first.trials if first else sum(t.variant == v.name for t in trials)
        n_ok = first.finished if first else sum(
            results[t.id].ok for t in trials if t.variant == v.name and t.id in results)
        cells = [v.name, f"{n_ok}/{n_t}"] + [fmt_interval(by[(v.name, m)].interval) for m in spec.metrics]
        lines.append("| " + " | ".join(cells) + " |")
    pct = int(round(CONFIDENCE * 100))
    obs = ("per-fold values of every seed" if spec.evaluation.method == "cv"
           else "one value per seed")
    notes = [f"Mean [{pct}% Student t-interval] over the {obs}; "
             f"{spec.evaluation.describe()}; seeds {spec.seeds}."]
    failed = [(t, results[t.id]) for t in trials if t.id in results and not results[t.id].ok]
    missing = [t for t in trials if t.id not in results]
    if failed:
        notes.append("")
        notes.append(f"Failed trials ({len(failed)}):")
        notes += [f"- {t.name}: {r.error}" for t, r in failed]
    if missing:
        notes.append("")
        notes.append(f"Not run ({len(missing)}): " + ", ".join(t.name for t in missing))
    unreported = [m for m in spec.metrics if not any(r.metric == m and r.interval.n for r in rows)]
    if unreported and any(r.ok for r in results.values()):
        notes.append("")
        notes.append("No finished trial reported: " + ", ".join(unreported))
    return "\n".join(lines) + "\n\n" + "\n".join(notes) + "\n"


def summary_csv(rows: Sequence[SummaryRow]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["variant", "metric", "n", "mean", "std", "ci95_low", "ci95_high", "trials", "finished"])
    for r in rows:
        iv = r.interval
        w.writerow([r.variant, r.metric, iv.n] + [("" if not math.isfinite(x) else repr(round(x, 10)))
                                                  for x in (iv.mean, iv.std, iv.low, iv.high)]
                   + [r.trials, r.finished])
    return buf.getvalue()


def trials_csv(spec: SweepSpec, trials: Sequence[Trial], results: Mapping[str, TrialResult]) -> str:
    metric_names = list(dict.fromkeys(list(spec.metrics) + sorted(
        {m for r in results.values() for m in r.metrics})))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["trial_id", "variant", "seed", "status", "duration_s"] + metric_names + ["error"])
    for t in trials:
        r = results.get(t.id)
        if r is None:
            w.writerow([t.id, t.variant, t.seed, "not run", ""] + [""] * len(metric_names) + [""])
            continue
        w.writerow([t.id, t.variant, t.seed, r.status, f"{r.duration_s:.3f}"]
                   + [repr(round(r.metrics[m], 10)) if m in r.metrics else "" for m in metric_names]
                   + [r.error])
    return buf.getvalue()


# --- plots -----------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 100, "savefig.dpi": 100, "font.size": 9,
                         "svg.hashsalt": "dcg"})
    return plt


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def _ticks(ax, names: Sequence[str]) -> None:
    slanted = len(names) > 3 or max(map(len, names), default=0) > 12
    ax.set_xticklabels(names, rotation=30 if slanted else 0, ha="right" if slanted else "center",
                       fontsize=8)


def _err(iv: Interval) -> tuple[float, float]:
    """(below, above) the mean: error-bar lengths of an interval (clipped ones are asymmetric)."""
    if not (iv.n and math.isfinite(iv.low)):
        return (0.0, 0.0)
    return (iv.mean - iv.low, iv.high - iv.mean)


def _yerr(errs: Sequence[tuple[float, float]]) -> list[list[float]]:
    return [[e[0] for e in errs], [e[1] for e in errs]]


def learning_curve(spec: SweepSpec, trials: Sequence[Trial], results: Mapping[str, TrialResult],
                   path: Path) -> Path | None:
    """Accuracy against training-set size, one line per metric and other-overrides group."""
    points: dict[str, list[tuple[float, str]]] = {}
    for v in spec.variants:
        try:
            frac = float(get_path(v.config, LEARNING_CURVE_KEY))
        except (ConfigError, TypeError, ValueError):
            return None
        group = ", ".join(f"{k}={val}" for k, val in v.overrides
                          if k != LEARNING_CURVE_KEY and (k, val) not in spec.common_overrides)
        points.setdefault(group, []).append((frac, v.name))
    if len({f for pts in points.values() for f, _ in pts}) < 2:
        return None
    metrics = [m for m in spec.metrics if not is_timing(m)]
    if not metrics:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    size_known = True
    for group, pts in points.items():
        pts.sort()
        for m in metrics:
            xs, ys, es = [], [], []
            for frac, name in pts:
                vr = [results[t.id] for t in trials if t.variant == name and t.id in results]
                iv = t_interval(observations(vr, m), bounds=metric_bounds(m))
                if not iv.n:
                    continue
                sizes = observations(vr, TRAIN_SIZE_METRIC)
                if sizes:
                    xs.append(sum(sizes) / len(sizes))
                else:
                    size_known = False
                    xs.append(frac)
                ys.append(iv.mean)
                es.append(_err(iv))
            if not xs:
                continue
            label = m + (f" ({group})" if group else "")
            ax.errorbar(xs, ys, yerr=_yerr(es), marker="o", capsize=3, label=label)
    ax.set_xlabel("training examples" if size_known else f"training fraction ({LEARNING_CURVE_KEY})")
    ax.set_ylabel("score")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{spec.name}: learning curve ({int(CONFIDENCE * 100)}% t-intervals)")
    return _save(fig, path)


def ablation_bars(spec: SweepSpec, rows: Sequence[SummaryRow], path: Path) -> Path | None:
    """Grouped bars of the non-timing metrics per variant, with interval error bars."""
    metrics = [m for m in spec.metrics if not is_timing(m)]
    if not metrics or not spec.variants:
        return None
    by = {(r.variant, r.metric): r.interval for r in rows}
    plt = _plt()
    names = [v.name for v in spec.variants]
    width = 0.8 / len(metrics)
    fig, ax = plt.subplots(figsize=(min(12.0, max(5.0, 1.5 + 0.28 * len(names) * len(metrics))), 4.5))
    for i, m in enumerate(metrics):
        ivs = [by[(n, m)] for n in names]
        xs = [j + (i - (len(metrics) - 1) / 2) * width for j in range(len(names))]
        ax.bar(xs, [iv.mean if iv.n else 0.0 for iv in ivs], width,
               yerr=_yerr([_err(iv) for iv in ivs]), capsize=3, label=m)
        for x, iv in zip(xs, ivs):
            if not iv.n:
                ax.text(x, 0.02, "failed", rotation=90, ha="center", va="bottom", fontsize=7)
    ax.set_xticks(range(len(names)))
    _ticks(ax, names)
    ax.set_ylim(0, 1.15)
    ax.set_yticks([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax.set_ylabel("score")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, ncol=len(metrics), loc="upper center", frameon=False)
    ax.set_title(f"{spec.name} ({int(CONFIDENCE * 100)}% t-intervals)")
    return _save(fig, path)


def latency_plot(spec: SweepSpec, trials: Sequence[Trial], results: Mapping[str, TrialResult],
                 path: Path) -> Path | None:
    """Box plot of per-example grounding latency per variant (all seeds and folds pooled)."""
    data, names = [], []
    for v in spec.variants:
        xs: list[float] = []
        for t in trials:
            r = results.get(t.id)
            if t.variant == v.name and r is not None and r.ok:
                xs += r.samples.get(LATENCY_SAMPLE, [])
        if xs:
            data.append(xs)
            names.append(v.name)
    if not data:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(min(12.0, max(5.0, 0.6 * len(names) + 2)), 4.5))
    ax.boxplot(data, whis=(5, 95), showfliers=True, flierprops={"markersize": 2})
    ax.set_xticks(range(1, len(names) + 1))
    _ticks(ax, names)
    ax.set_ylabel("grounding latency per example (ms)")
    ax.set_yscale("log")
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(f"{spec.name}: latency (box: quartiles, whiskers: p5-p95)")
    return _save(fig, path)


def write_report(spec: SweepSpec, trials: Sequence[Trial], results: Mapping[str, TrialResult],
                 out_dir: Path) -> list[Path]:
    """Write every report file to ``out_dir``; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = summarize(spec, trials, results)
    written = []
    md = (f"# Sweep {spec.name}\n\n" + (spec.description.strip() + "\n\n" if spec.description else "")
          + markdown_table(spec, rows, results, trials))
    for name, text in (("summary.md", md), ("summary.csv", summary_csv(rows)),
                       ("trials.csv", trials_csv(spec, trials, results))):
        p = out_dir / name
        p.write_text(text, encoding="utf-8")
        written.append(p)
    plots = {
        "learning_curve.png": lambda p: learning_curve(spec, trials, results, p),
        "ablation.png": lambda p: ablation_bars(spec, rows, p),
        "latency.png": lambda p: latency_plot(spec, trials, results, p),
    }
    for name, make in plots.items():
        target = out_dir / name
        if target.exists():
            target.unlink()  # never leave a stale plot of an earlier run beside this report
        if make(target) is not None:
            written.append(target)
    return written


def summary_metrics(rows: Sequence[SummaryRow]) -> dict[str, Any]:
    """Flat ``variant/metric_mean`` values for the parent run."""
    out: dict[str, float] = {}
    for r in rows:
        if r.interval.n:
            key = "".join(c if c.isalnum() or c in "._-/ " else "_" for c in f"{r.variant}/{r.metric}")
            out[key + "_mean"] = r.interval.mean
    return out
