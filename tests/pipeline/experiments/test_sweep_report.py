"""The sweep report's plots read at a glance: numeric sweeps on numeric axes (log for C), learning
curves on the real training sizes, intervals explained, one plot named after the sweep.

The figures are built from hand-made results (no trial runs, no mlflow) and inspected as
matplotlib figures."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from dcg.config import Choice
from pipeline.experiments import load_sweep
from pipeline.experiments.report import (LATENCY_PLOT, interval_caption, numeric_axis, plot_name, sweep_figure,
                                         write_report)
from pipeline.experiments.results import TrialResult

SCHEMA = {
    "seed": 0,
    "corpus": {"train_fraction": 1.0},
    "model": {"kind": Choice("loglinear", ("loglinear", "neural")), "C": 1.0},
    "inference": {"beam_width": 4},
}
TRAIN_POOL = 7     # training examples per fold before the fraction (the paper's 14, 2 folds)


def spec_of(tmp_path: Path, body: str, name: str = "sweep", folds: int = 2):
    (tmp_path / "default.yaml").write_text("model: {C: 1.0}\n")
    p = tmp_path / f"{name}.yaml"
    p.write_text("base_config: default.yaml\n"
                 f"output_dir: {tmp_path / 'out'}\n"
                 f"evaluation: {{method: cv, folds: {folds}}}\n"
                 "metrics: [root_accuracy, tree_accuracy, latency_p50_ms]\n" + body)
    return load_sweep(p, SCHEMA)


def results_of(spec, folds: int = 2):
    """Per-fold results as a DCG trial reports them: accuracy rising with C and with the number of
    training examples (the fraction rounded up, as the trial's subsample is)."""
    trials = spec.trials()
    out = {}
    for t in trials:
        if t.config["model"]["kind"] == "neural":
            out[t.id] = TrialResult.failure(t, RuntimeError("neural is not installed"))
            continue
        n = math.ceil(t.config["corpus"]["train_fraction"] * TRAIN_POOL)
        c = t.config["model"]["C"]
        root = [min(1.0, 0.1 * n + 0.05 * math.log10(c) + 0.02 * k) for k in range(folds)]
        tree = [r * 0.9 for r in root]
        samples = {"root_accuracy": root, "tree_accuracy": tree, "train_examples": [float(n)] * folds,
                   "latency_ms": [0.4, 0.8, 1.3]}
        metrics = {m: sum(v) / len(v) for m, v in samples.items() if m != "latency_ms"}
        metrics["latency_p50_ms"] = 0.8
        out[t.id] = TrialResult(t.id, t.variant, t.seed, "finished", metrics=metrics, samples=samples)
    return trials, out


def _tick_texts(axis) -> list[str]:
    return [t.get_text() for t in axis.get_ticklabels() if t.get_text()]


def _series(ax, label: str):
    """The data line of the error-bar series labelled ``label``."""
    return next(c.lines[0] for c in ax.containers if c.get_label() == label)


def _caption(fig) -> str:
    return " ".join(t.get_text().replace("\n", " ") for t in fig.texts)


def test_regularisation_sweep_is_a_log_axis_of_C_named_after_the_sweep(tmp_path):
    spec = spec_of(tmp_path, "grid: {model.C: [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0]}\n", name="regularisation")
    trials, results = results_of(spec)
    axis = numeric_axis(spec)
    assert axis is not None and axis.key == "model.C"
    fig = sweep_figure(spec, trials, results)
    fig.canvas.draw()
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"
    assert _tick_texts(ax.xaxis) == ["0.1", "0.3", "1", "3", "10", "30", "100"]   # plain decimals
    assert "model.C (log scale)" == ax.get_xlabel()
    assert list(_series(ax, "root_accuracy").get_xdata()) == [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0]
    assert plot_name(spec) == "regularisation.png"

    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "ablation.png").write_bytes(b"stale")    # an earlier version's plot
    written = {p.name for p in write_report(spec, trials, results, tmp_path / "out")}
    assert {"regularisation.png", LATENCY_PLOT} <= written
    assert not (tmp_path / "out" / "ablation.png").exists()
    assert not (tmp_path / "out" / "learning_curve.png").exists()


def test_a_grid_within_a_decade_is_a_linear_numeric_axis(tmp_path):
    spec = spec_of(tmp_path, "grid: {inference.beam_width: [1, 2, 4, 8]}\n", name="beam_width")
    fig = sweep_figure(spec, *results_of(spec))
    fig.canvas.draw()
    ax = fig.axes[0]
    assert ax.get_xscale() == "linear"
    assert _tick_texts(ax.xaxis) == ["1", "2", "4", "8"]
    # 1..16 spans more than a decade: log, ticks at the widths
    spec = spec_of(tmp_path, "grid: {inference.beam_width: [1, 2, 4, 8, 16]}\n", name="beam_width")
    fig = sweep_figure(spec, *results_of(spec))
    fig.canvas.draw()
    assert fig.axes[0].get_xscale() == "log"
    assert _tick_texts(fig.axes[0].xaxis) == ["1", "2", "4", "8", "16"]


def test_learning_curve_is_on_the_training_sizes_and_merges_fractions_that_collapse(tmp_path):
    spec = spec_of(tmp_path, "grid: {corpus.train_fraction: [0.1, 0.2, 0.3, 0.4, 0.5, 0.9, 1.0]}\n",
                   name="learning_curve")
    trials, results = results_of(spec)
    fig = sweep_figure(spec, trials, results)
    ax = fig.axes[0]
    root = _series(ax, "root_accuracy")
    # ceil(f * 7): 1, 2, 3, 3, 4, 7, 7 -> one point per distinct size
    assert list(root.get_xdata()) == [1.0, 2.0, 3.0, 4.0, 7.0]
    assert ax.get_xlabel().startswith("training examples per fit")
    top = ax.child_axes[0]   # the fractions along the top (a secondary x axis)
    fig.canvas.draw()
    assert _tick_texts(top.xaxis) == ["0.1", "0.2", "0.3, 0.4", "0.5", "0.9, 1"]
    cap = _caption(fig)
    assert "0.3 = 0.4 (3 examples)" in cap and "0.9 = 1 (7 examples)" in cap
    assert plot_name(spec) == "learning_curve.png"


def test_two_folds_are_said_to_be_uninformative(tmp_path):
    spec = spec_of(tmp_path, "grid: {model.C: [0.1, 1.0, 10.0]}\n", folds=2)
    fig = sweep_figure(spec, *results_of(spec, folds=2))
    cap = _caption(fig)
    assert "95% Student t-interval over the per-fold values of every seed (2 folds x 1 seed" in cap
    assert "only 2 folds the interval is uninformative" in cap and "t = 12.7" in cap

    spec5 = spec_of(tmp_path, "grid: {model.C: [0.1, 1.0, 10.0]}\n", folds=5)
    cap5 = _caption(sweep_figure(spec5, *results_of(spec5, folds=5)))
    assert "5 folds x 1 seed: 5 values per point" in cap5
    assert "uninformative" not in cap5


def test_interval_caption_on_a_split_counts_seeds(tmp_path):
    (tmp_path / "default.yaml").write_text("model: {C: 1.0}\n")
    p = tmp_path / "split.yaml"
    p.write_text("base_config: default.yaml\nevaluation: {method: split, split: dev}\nseeds: [0, 1]\n"
                 "metrics: [root_accuracy]\n")
    spec = load_sweep(p, SCHEMA)
    text = interval_caption(spec, [2, 2])
    assert "one value per seed (2 per point, scored on the dev split)" in text
    assert "use at least 3 seeds" in text


def test_categorical_sweep_is_bars_named_after_the_sweep(tmp_path):
    spec = spec_of(tmp_path, "variations:\n  - {name: loglinear}\n  - {name: neural, model.kind: neural}\n",
                   name="model_kind", folds=5)
    assert numeric_axis(spec) is None
    trials, results = results_of(spec, folds=5)
    fig = sweep_figure(spec, trials, results)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["loglinear", "neural"]
    assert "5 folds x 1 seed" in _caption(fig)
    written = {p.name for p in write_report(spec, trials, results, tmp_path / "out")}
    assert "model_kind.png" in written and "ablation.png" not in written


@pytest.mark.parametrize("name,expected", [("regularisation", "regularisation.png"),
                                           ("my sweep/1", "my_sweep_1.png"),
                                           ("latency", "latency_sweep.png")])
def test_plot_name(tmp_path, name, expected):
    spec = spec_of(tmp_path, "grid: {model.C: [1.0]}\n")
    spec.name = name
    assert plot_name(spec) == expected
