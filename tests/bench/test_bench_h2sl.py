"""bench/bench_h2sl.py's cross-validation: the fold rule and the CV JSON on three h2sl fixtures."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "h2sl"


def test_fold_rule():
    from bench.bench_h2sl import folds_of

    class E:
        def __init__(self, i):
            self.id = i

    ex = [E(f"example_{i:04d}") for i in (7, 3, 0, 5, 1, 2, 6, 4)]
    folds, ordered = folds_of(ex, 5)
    assert [e.id for e in ordered] == [f"example_{i:04d}" for i in range(8)]
    assert [[e.id[-1] for e in f] for f in folds] == [["0", "5"], ["1", "6"], ["2", "7"], ["3"], ["4"]]
    with pytest.raises(ValueError):
        folds_of(ex, 1)


def test_cv_json_shape(tmp_path, capsys, monkeypatch):
    from bench.bench_h2sl import main

    src = tmp_path / "xml"
    src.mkdir()
    for name in ("ex_0001.xml", "ex_0002.xml", "ex_0004.xml"):
        shutil.copy(FIXTURES / name, src / name)
    monkeypatch.setenv("DCG_BENCH_OUT", str(tmp_path / "out"))
    assert main([str(src), "--folds", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["k"] == 3 and [f["fold"] for f in result["folds"]] == [0, 1, 2]
    for fr in result["folds"]:
        assert fr["test_examples"] == 1 and fr["train_examples"] == 2
        assert {"complete", "root", "train_s", "mean_ms_per_example"} <= set(fr)
        assert 0.0 <= fr["complete_ci"]["low"] <= fr["complete_ci"]["value"] <= fr["complete_ci"]["high"] <= 1.0
    t = result["total"]
    assert t["examples"] == 3 and t["complete_ci"]["n"] == 3 and t["root_ci"]["k"] == t["root"]
    assert [e["id"] for e in result["examples"]] == ["ex_0001", "ex_0002", "ex_0004"]
    assert all(isinstance(e["wrong_phrases"], list) for e in result["examples"])
