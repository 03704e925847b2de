"""Tests of the corpus conventions' reference annotator and the synthetic corpus generator."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from dcg.chunker import annotate_meaning

from dcg.corpus import load_corpus
from dcg.world import load_world, resolve_world
from dcg.corpora import synth as sc

REPO = Path(__file__).resolve().parents[3]
CORPUS = REPO / "data" / "corpus"


def _lines(examples):
    return [json.dumps(e.to_json(), sort_keys=True) for e in examples]


# --- generator -----------------------------------------------------------------------------
def test_generate_is_deterministic_for_a_seed():
    a = sc.generate(300, seed=3)
    b = sc.generate(300, seed=3)
    assert _lines(a) == _lines(b)
    c = sc.generate(300, seed=4)
    assert _lines(a) != _lines(c)


def test_generate_sizes_and_ranges():
    assert sc.generate(0, seed=0) == []
    ex = sc.generate(400, seed=1, n_capsules=(3, 5), n_objects=(2, 4))
    assert len(ex) == 400
    assert len({e.id for e in ex}) == 400
    for w in {id(e.world): e.world for e in ex}.values():
        assert 3 <= len(w.capsule_ids) <= 5
        things = [o for o in w.objects if not o.is_capsule and o.id != w.robot]
        assert 2 <= len(things) <= 4


def test_generate_rejects_bad_ranges():
    with pytest.raises(sc.DCGError):
        sc.generate(10, seed=0, n_capsules=(5, 3))
    with pytest.raises(sc.DCGError):
        sc.generate(-1, seed=0)


def test_generate_covers_every_kind():
    ex = sc.generate(600, seed=2)
    kinds = {e.tags[0] for e in ex}
    assert kinds == {"navigate", "pickup", "declaration", "np"}
    roots = {e.tree.groundings[0].cls for e in ex}
    assert roots == {"action", "connected", "located", "object"}
    assert any(s.cls == "region" and s.args[0] not in ("inside", "connected")
               for e in ex for p in e.tree.postorder() for s in p.groundings)


def test_written_file_validates(tmp_path):
    ex = sc.generate(500, seed=5)
    out = tmp_path / "synth.jsonl"
    sc.write(out, ex)
    corpus = load_corpus(out)          # strict: raises on any problem
    assert len(corpus) == 500
    assert [e.tree.to_string() for e in corpus] == [e.tree.to_string() for e in ex]
    assert [e.utterance for e in corpus] == [e.utterance for e in ex]


def test_main_synth_writes_file(tmp_path, capsys):
    out = tmp_path / "s.jsonl"
    sc.main_synth(50, 0, out)
    assert len(out.read_text().splitlines()) == 50
    assert "50 synthetic examples" in capsys.readouterr().out


def test_synth_pools_avoid_novel_split_names_and_types():
    names, types = set(), set()
    for f in sorted((CORPUS / "worlds").glob("novel_*.yaml")):
        w = load_world(f)
        names |= {n for o in w.capsules for n in o.all_names()}
        types |= {o.type for o in w.objects if not o.is_capsule and o.id != w.robot}
    assert names and types
    pool_names = {n for _, ns in sc.CAPSULE_POOL for n in ns}
    assert not pool_names & names
    assert not (set(sc.OBJECT_POOL) | set(sc.CONTAINER_POOL)) & types


@pytest.mark.perf
@pytest.mark.slow
def test_ten_thousand_examples_are_fast(tmp_path):
    t0 = time.perf_counter()
    ex = sc.generate(10_000, seed=0)
    sc.write(tmp_path / "s.jsonl", ex)
    assert len(ex) == 10_000
    assert time.perf_counter() - t0 < 30


# --- annotator -----------------------------------------------------------------------------
def test_annotate_reproduces_the_paper_examples():
    lines = (CORPUS / "train.jsonl").read_text().splitlines()[:14]
    for line in lines:
        d = json.loads(line)
        assert "paper" in d["tags"]
        tree = sc.annotate(d["utterance"], resolve_world(d["world"], [CORPUS / "worlds"]))
        assert tree.to_string() == d["tree"], d["id"]


def test_annotate_grounds_ambiguous_np_to_all_and_modified_np_to_the_one():
    w = resolve_world("jem_two_drills", [CORPUS / "worlds"])
    t = sc.annotate("the drill", w)
    assert [s.text for s in t.groundings] == ["object(drill_1)", "object(drill_2)"]
    t = sc.annotate("get the drill to the right of the laptop", w)
    assert [s.text for s in t.groundings] == ["action(pickup,drill_2)"]
    with pytest.raises(sc.AnnotationError):
        sc.annotate("get the drill", w)           # ambiguous command
    with pytest.raises(sc.AnnotationError):
        sc.annotate("get the drill above the laptop", w)   # false in this world


def test_annotate_wrappers_and_declarations():
    w = resolve_world("iss")
    t = sc.annotate("Astrobee, can you please fly over to node 2?", w)
    assert t.label == "S" and t.phrases[1].label == "SQ"
    assert [s.text for s in t.groundings] == ["action(navigate,harmony)"]
    t = sc.annotate("there is a hatch between unity and destiny", w)
    assert [s.text for s in t.groundings] == ["connected(node1,us_lab)"]
    t = sc.annotate("the screwdriver can be found in the toolbox", w)
    assert [s.text for s in t.groundings] == ["located(screwdriver,toolbox)"]


def test_relation_holds_uses_the_world_frame():
    table = resolve_world("paper_table")       # REP 103: left is +y
    iss = resolve_world("paper_full")          # ISS frame: left is -y
    for w in (table, iss):
        assert sc.relation_holds(w, "left", "drill", "laptop")
        assert not sc.relation_holds(w, "right", "drill", "laptop")
        assert sc.relation_holds(w, "right", "camera", "laptop")
        assert sc.relation_holds(w, "near", "drill", "laptop")
    assert sc.relation_holds(iss, "inside", "drill", "jem")
    assert not sc.relation_holds(iss, "inside", "drill", "harmony")


def test_hand_checked_corpus_follows_the_annotator():
    corpus = load_corpus(CORPUS)
    for e in corpus:
        if "written" in e.tags:
            # written by other writers: bracketed from its meaning (the root) by dcg.chunker
            meaning = tuple(e.tree.groundings or ())   # one symbol, or a task's clauses
            assert annotate_meaning(e.utterance, e.world, meaning).to_string() == e.tree.to_string(), e.id
        else:
            assert sc.annotate(e.utterance, e.world).to_string() == e.tree.to_string(), e.id


def test_parsing_brackets_every_corpus_utterance_as_its_tree():
    """The chunk parser (the grounder's default) meets exactly the trees it was trained on."""
    from dcg.chunker import chunk_parse

    corpus = load_corpus(CORPUS)
    for e in corpus.split("train") + corpus.split("dev"):
        assert chunk_parse(e.utterance, e.world).to_string() == e.tree.strip().to_string(), e.id
