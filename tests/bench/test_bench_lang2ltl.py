"""bench/bench_lang2ltl.py's parts that need no trained model: substitution, folds, annotation, tables."""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench.bench_lang2ltl import (FIXTURE, annotate, folds_of, instantiate, markdown, summarise,  # noqa: E402
                                  surface_names)
from dcg.world import resolve_world  # noqa: E402
from eval.lang2ltl import Atom, atoms, equivalent, load_lang2ltl, parse_prefix  # noqa: E402


@pytest.fixture(scope="module")
def world():
    return resolve_world("iss")


@pytest.fixture(scope="module")
def rows():
    return load_lang2ltl(FIXTURE)


def test_substitution_writes_capsule_names_for_the_props(world, rows):
    names = surface_names(world)
    assert "node 2" in names["harmony"] and "the node 2" not in names["harmony"]
    assert "the jem" in names["jem"] and "kibo" in names["jem"]
    for r in rows:
        inst = instantiate(r, world, names, 0, 0)
        mapping = dict(inst.mapping)
        assert set(mapping) == set(r.locations) and len(set(mapping.values())) == len(mapping)
        assert {a.name for a in atoms(inst.formula)} <= set(world.capsule_ids)
        assert not set(inst.utterance.split()) & (set(r.locations) - {"a"})   # b, c, d, h all replaced
        assert instantiate(r, world, names, 0, 0) == inst                     # seeded
    subs = {instantiate(rows[1], world, names, j, 0).mapping for j in range(6)}
    assert len(subs) > 1


def test_the_article_a_is_kept(world):
    from eval.lang2ltl import Lang2LTLRow

    names = surface_names(world)

    def row(u):
        return Lang2LTLRow(2, "visit", ("a",), u, parse_prefix("F a"), "F a")

    out = instantiate(row("make a single visit to a"), world, names, 0, 0).utterance
    assert out.startswith("make a single visit to ") and not out.endswith(" a")
    out = instantiate(row("visit a infinite times"), world, names, 0, 0).utterance
    assert not out.startswith("visit a ")          # here "a" is the prop
    out = instantiate(row("visit a a finite number of times"), world, names, 0, 0).utterance
    assert " a finite number" in out


def test_folds_are_stratified_seeded_and_balanced(rows):
    fold = folds_of(rows, 5, 0)
    assert fold == folds_of(rows, 5, 0) and fold != folds_of(rows, 5, 1)
    sizes = Counter(fold)
    assert max(sizes.values()) - min(sizes.values()) <= 1
    for p in {r.pattern for r in rows}:
        per = Counter(f for f, r in zip(fold, rows) if r.pattern == p)
        assert max(per.values()) - (min(per.values()) if len(per) == 5 else 0) <= 1


def test_annotation_grounds_the_task_meaning_at_the_root(world, rows):
    from dcg.meanings import meaning_symbols

    names = surface_names(world)
    seq = next(r for r in rows if r.pattern == "sequenced_visit" and r.n_props == 2)
    inst = instantiate(seq, world, names, 0, 0)
    ex, why = annotate(inst, world, "unsupported")
    if ex is None:
        pytest.skip(f"the annotator refused this phrasing: {why}")
    (x, y) = (dict(inst.mapping)[p] for p in ("a", "b"))
    assert set(ex.tree.groundings) == set(meaning_symbols(f"sequence {x} {y}"))
    counting = next(r for r in rows if r.pattern == "exact_restricted_avoidance")
    ex, why = annotate(instantiate(counting, world, names, 0, 0), world, "skip")
    assert ex is None and why == "skipped"


def test_summary_and_table(rows):
    recs = [{"pattern": r.pattern, "n_props": r.n_props, "in_task": r.in_task_reach,
             "outcome": "right" if i % 2 else "not_understood"} for i, r in enumerate(rows)]
    s = summarise(recs)
    assert s["all"]["n"] == len(rows) and s["all"]["right"]["k"] == len(rows) // 2
    assert s["task_captured"]["n"] + s["not_captured"]["n"] == len(rows)
    table = markdown(s, "zero-shot")
    assert "| bound_delay | native | no |" in table and "**captured by Task**" in table
    assert "| lower_restricted_avoidance (n=1) | counter | yes | 1 |" in table
    assert "| lower_restricted_avoidance (other n) | counter | no | 4 |" in table
    assert equivalent(parse_prefix("F a"), parse_prefix("F a")) and Atom("a")
