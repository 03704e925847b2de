"""``dcg corpus annotate`` drafts and ``dcg corpus add``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from dcg.corpus import load_corpus
from dcg.errors import CorpusError, DCGError
from dcg.parse import UtteranceParser
from dcg.tree import parse_tree
from pipeline.cli import main
from pipeline.commands.corpus_annotate import add_drafts, check_drafts

TREES = [
    '{"id": "a-1", "utterance": "get the laptop", "world": "paper_table", "tree": "(VP {action(pickup,laptop)} (VB get) (NP {object(laptop)} (DT the) (NN laptop)))"}',
    '{"id": "a-2", "utterance": "get the drill", "world": "paper_table", "tree": "(VP {action(pickup,drill)} (VB get) (NP {object(drill)} (DT the) (NN drill)))"}',
    '{"id": "a-3", "utterance": "go to the harmony capsule", "world": "paper_full", "tree": "(VP {action(navigate,harmony)} (VB go) (PP {object(harmony)} (TO to) (NP {object(harmony)} (DT the) (NN harmony) (NN capsule))))"}',
]
GOOD = ('{"id": "new-1", "utterance": "Get the camera.", "world": "paper_table", '
        '"tree": "(VP {action(pickup,camera)} (VB get) (NP {object(camera)} (DT the) (NN camera)))", "tags": ["draft"]}')


@pytest.fixture
def corpus(tmp_path) -> Path:
    d = tmp_path / "corpus"
    d.mkdir()
    (d / "train.jsonl").write_text("\n".join(TREES) + "\n")
    return d


@pytest.fixture
def model_dir(tmp_path, corpus) -> Path:
    trees = [e.tree for e in load_corpus(corpus)]
    UtteranceParser().fit(trees).save(tmp_path / "model" / "parser")
    return tmp_path / "model"


def test_annotate_parse_only_writes_drafts(tmp_path, model_dir, capsys):
    out = tmp_path / "draft.jsonl"
    rc = main(["corpus", "annotate", "--model", str(model_dir), "--world", "paper_table",
               "get the camera", "Get the wrench, please.", "-o", str(out)])
    assert rc == 0
    lines = [json.loads(x) for x in out.read_text().splitlines()]
    assert [d["utterance"] for d in lines] == ["get the camera", "Get the wrench, please."]
    assert all(d["world"] == "paper_table" and d["tags"] == ["draft"] for d in lines)
    tree = parse_tree(lines[0]["tree"])
    assert tree.to_string() == "(VP {} (VB get) (NP {} (DT the) (NN camera)))"
    assert parse_tree(lines[1]["tree"]).tokens() == ["get", "the", "wrench", "please"]
    assert "parsed only" in capsys.readouterr().err
    assert len({d["id"] for d in lines}) == 2


def test_annotate_input_file_to_stdout(tmp_path, corpus, capsys):
    f = tmp_path / "utts.txt"
    f.write_text("# comment\nget the drill\n\ngo to the harmony capsule\n")
    assert main(["corpus", "annotate", "--corpus", str(corpus), "--world", "paper_full",
                 "--input", str(f)]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [d["utterance"] for d in lines] == ["get the drill", "go to the harmony capsule"]


def test_annotate_needs_a_parser_source(capsys):
    assert main(["corpus", "annotate", "--world", "paper_table", "get it"]) == 2
    assert "--model" in capsys.readouterr().err


def test_add_validates_and_appends(tmp_path, corpus):
    draft = tmp_path / "d.jsonl"
    draft.write_text(GOOD + "\n")
    before = (corpus / "train.jsonl").read_text()
    assert add_drafts(draft, corpus, "train") == 1
    after = (corpus / "train.jsonl").read_text()
    assert after.startswith(before) and after.count("\n") == 4
    c = load_corpus(corpus)
    new = next(e for e in c if e.id == "new-1")
    assert new.tags == ()           # the draft tag is dropped on the way in
    # adding it again: duplicate id, nothing written
    with pytest.raises(CorpusError, match="duplicate id 'new-1'"):
        add_drafts(draft, corpus, "train")
    assert (corpus / "train.jsonl").read_text() == after


def test_add_to_a_new_split(tmp_path, corpus):
    draft = tmp_path / "d.jsonl"
    draft.write_text(GOOD + "\n")
    assert main(["corpus", "add", str(draft), "--corpus", str(corpus), "--split", "dev"]) == 0
    assert load_corpus(corpus).splits == ["train", "dev"]


def test_bad_draft_rejected_with_file_line(tmp_path, corpus, capsys):
    draft = tmp_path / "bad.jsonl"
    bad_symbol = GOOD.replace("new-1", "new-2").replace("object(camera)}", "object(banana)}")
    bad_leaves = GOOD.replace("new-1", "new-3").replace("Get the camera.", "get a camera")
    not_json = "{oops"
    dup = GOOD.replace("new-1", "a-1")
    draft.write_text("\n".join([GOOD, bad_symbol, bad_leaves, not_json, dup, GOOD]) + "\n")
    before = (corpus / "train.jsonl").read_text()
    assert main(["corpus", "add", str(draft), "--corpus", str(corpus), "--split", "train"]) == 2
    err = capsys.readouterr().err
    assert f"{draft}:2:" in err and "banana" in err
    assert f"{draft}:3:" in err and "differ from the utterance" in err
    assert f"{draft}:4:" in err and "not valid JSON" in err
    assert f"{draft}:5:" in err and "duplicate id 'a-1'" in err
    assert f"{draft}:6:" in err and "duplicate id 'new-1'" in err
    assert "nothing was added" in err
    assert (corpus / "train.jsonl").read_text() == before


def test_add_refuses_a_broken_corpus_and_bad_split(tmp_path, corpus):
    draft = tmp_path / "d.jsonl"
    draft.write_text(GOOD + "\n")
    with pytest.raises(DCGError, match="split name"):
        check_drafts(draft, corpus, "../evil")
    (corpus / "dev.jsonl").write_text("{broken\n")
    with pytest.raises(DCGError, match="fix it first"):
        check_drafts(draft, corpus, "train")
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n")
    shutil.rmtree(corpus)
    corpus.mkdir()
    _, problems = check_drafts(empty, corpus, "train")
    assert problems and "no examples" in str(problems[0])


def test_annotate_with_a_trained_grounder(tmp_path, corpus, capsys):
    fit = pytest.importorskip("train.fit")
    from train.config import load_train_config

    c = load_corpus(corpus)
    grounder, _ = fit.train_grounder(load_train_config(), corpus=c, examples=c.examples)
    grounder.save(tmp_path / "m")
    assert main(["corpus", "annotate", "--model", str(tmp_path / "m"), "--world", "paper_table",
                 "get the laptop"]) == 0
    d = json.loads(capsys.readouterr().out)
    tree = parse_tree(d["tree"])
    assert tree.is_annotated and tree.tokens() == ["get", "the", "laptop"]
    assert [s.text for s in tree.groundings] == ["action(pickup,laptop)"]
    # the grounded draft is a valid example of the corpus once added
    draft = tmp_path / "d.jsonl"
    draft.write_text(json.dumps(d) + "\n")
    _, problems = check_drafts(draft, corpus, "train")
    assert problems == []
