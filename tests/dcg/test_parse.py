"""The utterance parser: tokens, trees, unknown words, fallbacks, persistence, F1."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from dcg.errors import DCGError, ModelError
from dcg.parse import (UtteranceParser, bracket_f1, brackets, corpus_bracket_f1, is_cardinal,
                       normalize_tokens)
from dcg.tree import Phrase, Word, parse_tree

ROOT = Path(__file__).resolve().parents[2]

TREES = [parse_tree(t) for t in [
    "(VP (VB go) (PP (TO to) (NP (DT the) (NN harmony) (NN capsule))))",
    "(VP (VB go) (PP (TO to) (NP (DT the) (NN columbus) (NN capsule))))",
    "(VP (VB go) (PP (TO to) (NP (DT the) (NN jem) (NN capsule))))",
    "(VP (UH please) (VB go) (PP (TO to) (NP (DT the) (NN jem))))",
    "(VP (VB fly) (PP (IN into) (NP (NN node) (CD two))))",
    "(VP (VB get) (NP (DT the) (NN laptop)))",
    "(VP (VB get) (NP (DT the) (NN drill)))",
    "(VP (VB get) (NP (DT the) (NN camera)))",
    "(NP (NP (DT the) (NN drill)) (PP (TO to) (NP (NP (DT the) (NN left)) (PP (IN of) (NP (DT the) (NN laptop))))))",
    "(NP (NP (DT the) (NN camera)) (PP (TO to) (NP (NP (DT the) (NN right)) (PP (IN of) (NP (DT the) (NN laptop))))))",
    "(S (NP (DT the) (NN harmony) (NN capsule)) (VP (VBZ is) (VP (VBN connected) (PP (TO to) (NP (DT the) (NN columbus) (NN capsule))))))",
    "(S (NP (DT the) (NN jem) (NN capsule)) (VP (VBZ is) (VP (VBN connected) (PP (TO to) (NP (DT the) (NN harmony) (NN capsule))))))",
    "(VP (VB get) (NP (NP (DT the) (NN drill)) (PP (TO to) (NP (NP (DT the) (NN left)) (PP (IN of) (NP (DT the) (NN laptop)))))))",
]]


@pytest.fixture(scope="module")
def parser() -> UtteranceParser:
    return UtteranceParser().fit(TREES)


def unannotated_leaves(tree: Phrase) -> bool:
    return all(p.groundings is None for p in tree.postorder())


# --- tokens ----------------------------------------------------------------------------
@pytest.mark.parametrize("text,tokens", [
    ("Astrobee, go to the JEM.", ["astrobee", "go", "to", "the", "jem"]),
    ("please  get the drill!", ["please", "get", "the", "drill"]),
    ("go to node 2", ["go", "to", "node", "2"]),
    ("Go to node two?", ["go", "to", "node", "two"]),
    ("the robot's left", ["the", "robot's", "left"]),
])
def test_tokens_are_the_corpus_tokens(text, tokens):
    assert normalize_tokens(text) == tokens


def test_cardinals():
    assert is_cardinal("2") and is_cardinal("two") and is_cardinal("3.5")
    assert not is_cardinal("second") and not is_cardinal("node")


# --- parsing training utterances --------------------------------------------------------
def test_recovers_training_trees(parser):
    pairs = [(t, parser.parse(" ".join(t.tokens()))) for t in TREES]
    assert corpus_bracket_f1(pairs)["f1"] == 1.0
    for _, pred in pairs:
        assert unannotated_leaves(pred)


def test_leaves_are_the_tokens_with_case_and_punctuation_normalised(parser):
    tree = parser.parse("Get the LAPTOP.")
    assert tree.tokens() == ["get", "the", "laptop"]
    assert tree.to_string() == "(VP (VB get) (NP (DT the) (NN laptop)))"


def test_new_combination_of_known_words(parser):
    tree = parser.parse("the laptop to the left of the camera")
    assert tree.to_string().startswith("(NP (NP (DT the) (NN laptop)) (PP (TO to)")


def test_politeness_and_address_stay_leaves(parser):
    tree = parser.parse("Astrobee, please go to the columbus capsule")
    assert tree.tokens() == ["astrobee", "please", "go", "to", "the", "columbus", "capsule"]
    pp = [p for p in tree.postorder() if p.label == "PP"]
    assert pp and pp[0].tokens() == ["to", "the", "columbus", "capsule"]


def test_digits_and_number_words(parser):
    a = parser.parse("fly into node 2")
    b = parser.parse("fly into node two")
    assert a.to_string() == "(VP (VB fly) (PP (IN into) (NP (NN node) (CD 2))))"
    assert b.to_string() == "(VP (VB fly) (PP (IN into) (NP (NN node) (CD two))))"


def test_unknown_word_gets_a_pos_and_parses(parser):
    assert not parser.is_known("wrench")
    tree = parser.parse("get the wrench")
    assert tree.to_string() == "(VP (VB get) (NP (DT the) (NN wrench)))"
    cands = parser.tag_candidates(["get", "the", "wrench"], 2)
    assert max(cands, key=cands.get) == "NN"


def test_uncoverable_input_gets_a_fallback_tree(parser):
    for text in ["capsule the the go", "xyzzy", "of of of of"]:
        tree = parser.parse(text)
        assert isinstance(tree, Phrase)
        assert tree.tokens() == normalize_tokens(text)
    assert parser.stats["fallback"] >= 1


def test_empty_utterance_is_a_clear_error(parser):
    with pytest.raises(DCGError, match="no words"):
        parser.parse(" ,. !")
    with pytest.raises(DCGError):
        parser.parse_tokens([])


def test_unfitted_parser_is_a_clear_error():
    with pytest.raises(ModelError, match="not fitted"):
        UtteranceParser().parse("go")
    with pytest.raises(DCGError):
        UtteranceParser().fit([])


def test_long_input_does_not_blow_up(parser):
    tree = parser.parse(" ".join(["go to the jem"] * 20))
    assert len(tree.tokens()) == 80


def test_cache_returns_the_same_tree(parser):
    a = parser.parse("get the camera")
    hits = parser.stats["cache_hits"]
    assert parser.parse("Get the camera!") is a
    assert parser.stats["cache_hits"] == hits + 1


@pytest.mark.perf
def test_parse_is_fast(parser):
    utts = ["go to the harmony capsule", "the drill to the left of the laptop",
            "the jem capsule is connected to the harmony capsule"]
    times = []
    for _ in range(30):
        for u in utts:
            parser.clear_cache()
            t0 = time.perf_counter()
            parser.parse(u)
            times.append(time.perf_counter() - t0)
    times.sort()
    assert times[len(times) // 2] < 0.005   # measured ~0.1 ms; generous for slow CI machines


def test_matches_nltk_viterbi(parser):
    from nltk import ViterbiParser

    vp = ViterbiParser(parser.grammar)
    for t in TREES[:6] + TREES[8:11]:
        best = next(iter(vp.parse(t.tokens())))
        best.un_chomsky_normal_form()
        assert Phrase.from_nltk(best[0]) == parser.parse_tokens(t.tokens())


# --- persistence -------------------------------------------------------------------------
def test_save_load_round_trip(parser, tmp_path):
    parser.save(tmp_path / "parser")
    data = json.loads((tmp_path / "parser" / "parser.json").read_text())
    assert data["format"] == "dcg-pcfg-parser"
    assert (tmp_path / "parser" / "grammar.pcfg").is_file()
    loaded = UtteranceParser.load(tmp_path / "parser")
    for text in ["get the wrench", "go to node 2", "astrobee, please go to the jem",
                 "the camera to the right of the drill", "capsule the the go"]:
        assert loaded.parse(text) == parser.parse(text)


def test_load_errors(tmp_path):
    with pytest.raises(ModelError, match="no parser model"):
        UtteranceParser.load(tmp_path)
    (tmp_path / "parser.json").write_text("{not json")
    with pytest.raises(ModelError, match="cannot read"):
        UtteranceParser.load(tmp_path)
    (tmp_path / "parser.json").write_text('{"format": "other"}')
    with pytest.raises(ModelError, match="not a dcg-pcfg-parser"):
        UtteranceParser.load(tmp_path)


# --- bracket F1 --------------------------------------------------------------------------
def test_bracket_f1():
    gold = TREES[8]
    assert bracket_f1(gold, gold) == 1.0
    flat = Phrase("NP", tuple(Word(w.pos, w.text) for w in gold.leaves()))
    assert brackets(flat) == {("NP", 0, 8): 1}
    f = bracket_f1(gold, flat)
    assert 0 < f < 1 and f == pytest.approx(2 * 1 / (len(list(gold.postorder())) + 1))
    res = corpus_bracket_f1([(gold, gold), (gold, flat)])
    assert res["exact"] == 0.5 and res["trees"] == 2 and res["recall"] < res["precision"]


def test_groundings_are_ignored_by_f1():
    gold = parse_tree("(VP {action(pickup,drill)} (VB get) (NP {object(drill)} (DT the) (NN drill)))")
    assert bracket_f1(gold, gold.strip()) == 1.0


@pytest.mark.skipif(not (ROOT / "data" / "corpus" / "train.jsonl").is_file(), reason="no corpus")
def test_corpus_training_trees_parse_back():
    from dcg.corpus import load_corpus

    # the controlled fragment's trees (the written examples are chunked, dcg.chunker)
    corpus = [e for e in load_corpus(ROOT / "data" / "corpus" / "train.jsonl") if "written" not in e.tags]
    trees = [e.tree for e in corpus]
    p = UtteranceParser().fit(trees)
    res = corpus_bracket_f1((e.tree, p.parse(e.utterance)) for e in corpus)
    assert res["f1"] > 0.97
