"""Evaluation metrics and their confidence intervals."""

from __future__ import annotations

import math

import pytest

from dcg.tree import parse_tree
from eval.metrics import (Record, flat_metrics, latency_summary, per_class_scores, quantile_interval,
                          root_accuracy, summarize, tree_accuracy, wilson)


def test_wilson_interval_known_values():
    iv = wilson(0, 10)
    assert iv.value == 0 and iv.low == 0 and math.isclose(iv.high, 0.2775, abs_tol=1e-3)
    iv = wilson(95, 100)
    assert math.isclose(iv.low, 0.888, abs_tol=1e-3) and math.isclose(iv.high, 0.978, abs_tol=1e-3)
    assert math.isnan(wilson(0, 0).value)


GOLD = parse_tree("(VP {action(navigate,jem)} (VB go) (PP {object(jem)} (TO to) (NP {object(jem)} (NN jem))))")
ROOT_WRONG = parse_tree("(VP {action(navigate,harmony)} (VB go) (PP {object(jem)} (TO to) (NP {object(jem)} (NN jem))))")
INNER_WRONG = parse_tree("(VP {action(navigate,jem)} (VB go) (PP {object(jem)} (TO to) (NP {} (NN jem))))")


def records():
    return [Record("a", GOLD, GOLD, 1.0), Record("b", GOLD, ROOT_WRONG, 2.0), Record("c", GOLD, INNER_WRONG, 3.0)]


def test_root_and_tree_accuracy():
    assert root_accuracy(records()).k == 2
    assert tree_accuracy(records()).k == 1


def test_per_class_precision_recall():
    scores = per_class_scores(records(), "all")
    obj = scores["object"]
    assert obj.precision.value == 1.0 and obj.recall.k == 5 and obj.recall.n == 6
    act = per_class_scores(records(), "root")["action"]
    assert act.precision.value == pytest.approx(2 / 3) and act.support == 3
    assert act.f1.low <= act.f1.value <= act.f1.high


def test_latency_quantiles():
    lat = latency_summary(records())
    assert lat.p50.value == 2.0 and lat.max == 3.0
    iv = quantile_interval(range(1, 101), 0.5)
    assert iv.low < 50.5 < iv.high


def test_summary_is_json_ready():
    s = summarize(records())
    assert s["errors"] == ["b"]
    m = flat_metrics(s)
    assert m["root_accuracy"] == pytest.approx(2 / 3) and "latency_p50_ms" in m
