import json
import shutil

import pytest

from dcg.corpus import load_corpus, validate_corpus
from dcg.errors import CorpusError
from pipeline.cli import main

GOOD = {"id": "x1", "utterance": "go to the harmony capsule", "world": "paper_full",
        "tree": "(VP {action(navigate,harmony)} (VB go) (PP {object(harmony)} (TO to) "
                "(NP {object(harmony)} (DT the) (NN harmony) (NN capsule))))"}


def _corpus(tmp_path, *records):
    d = tmp_path / "corpus"
    d.mkdir()
    lines = [r if isinstance(r, str) else json.dumps(r) for r in records]
    (d / "train.jsonl").write_text("\n".join(lines) + "\n")
    return d


def test_shipped_corpus_validates(root):
    corpus, problems = validate_corpus(root / "data" / "corpus")
    assert problems == []
    paper = corpus.tagged("paper")
    assert len(paper) == 14
    from dcg.corpus import corpus_stats
    stats = corpus_stats(paper, corpus.space)
    assert stats["phrases"] == 69 and stats["unique_words"] == 16      # the paper's figures
    assert stats["objects_per_world_min"] == 4 and stats["objects_per_world_max"] == 7


@pytest.mark.parametrize("change,pattern", [
    ({"utterance": "go to harmony"}, "differ from the utterance"),
    ({"tree": GOOD["tree"].replace("object(harmony)} (TO", "object(zvezda)} (TO")},
     r"symbol object\(zvezda\) .* is not in the symbol space"),
    ({"tree": GOOD["tree"].replace("(PP {", "(QQ {")}, "unknown phrase label 'QQ'"),
    ({"tree": GOOD["tree"].replace("(TO to)", "(ZZ to)")}, "unknown part-of-speech tag 'ZZ'"),
    ({"tree": GOOD["tree"].replace("(PP {object(harmony)}", "(PP")}, "has no grounding set"),
    ({"tree": "(VP (VB go)"}, "tree: unclosed"),
    ({"world": "nowhere"}, "world 'nowhere' not found"),
    ({"colour": "red"}, "unknown key 'colour'"),
])
def test_each_problem_is_reported_with_file_and_line(tmp_path, change, pattern):
    bad = dict(GOOD, id="x2", **change)
    d = _corpus(tmp_path, GOOD, bad)
    corpus, problems = validate_corpus(d)
    assert len(corpus) == 1
    assert len(problems) >= 1
    assert all(p.path.endswith("train.jsonl") and p.line == 2 for p in problems)
    assert any(__import__("re").search(pattern, p.message) for p in problems), problems
    with pytest.raises(CorpusError):
        load_corpus(d)


def test_not_json_and_duplicates(tmp_path):
    d = _corpus(tmp_path, GOOD, "{not json", GOOD)
    _, problems = validate_corpus(d)
    msgs = [(p.line, p.message) for p in problems]
    assert msgs[0][0] == 2 and "not valid JSON" in msgs[0][1]
    assert msgs[1][0] == 3 and "duplicate id 'x1'" in msgs[1][1]


def test_cli_validate_and_stats(tmp_path, root, capsys):
    assert main(["corpus", "validate", str(root / "data" / "corpus")]) == 0
    d = _corpus(tmp_path, GOOD, dict(GOOD, id="x2", utterance="go there"))
    assert main(["corpus", "validate", str(d)]) == 1
    err = capsys.readouterr().err
    assert "train.jsonl:2" in err and "differ" in err
    assert main(["corpus", "stats", str(root / "data" / "corpus"), "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert stats["tag:paper"]["examples"] == 14
    assert main(["corpus", "stats", str(tmp_path / "missing")]) == 2


def test_cli_world_show(capsys):
    assert main(["world", "show", "paper_full"]) == 0
    out = capsys.readouterr().out
    assert "symbol space: 189 symbols" in out and "connected" in out   # 133 + 56 task symbols (dcg.space.task_space_symbols)
    assert main(["world", "show", "nowhere"]) == 2
