"""One policy for utterance kinds (dcg.kinds), the meaning notation and meaning sets (dcg.meanings).
The outcome rates are tested in tests/eval/test_outcomes.py."""

import json

import pytest

from dcg.errors import DCGError
from dcg.kinds import Kind, classify_root
from dcg.meanings import load_meaning_set, meaning_symbol
from dcg.symbols import parse_symbol as s


def test_classify_root_kinds():
    assert classify_root((s("action(navigate,jem)"),)) == (Kind.ACTION, None)
    assert classify_root((s("connected(harmony,jem)"),))[0] == Kind.DECLARATIVE
    kind, reason = classify_root((s("connected(harmony,jem)"), s("located(drill,jem)")))
    assert kind == Kind.UNKNOWN and "several facts" in reason
    # a declaration with one command: the controller applies the fact, then plans the command
    assert classify_root((s("action(navigate,jem)"), s("connected(harmony,jem)")))[0] == Kind.ACTION
    assert classify_root((s("ask_where(drill)"),))[0] == Kind.QUESTION
    assert classify_root((s("negated(navigate,jem)"),))[0] == Kind.NEGATED
    assert classify_root((s("speech_act(stop)"),))[0] == Kind.STOP
    assert classify_root((s("speech_act(unsupported)"),))[0] == Kind.UNSUPPORTED
    assert classify_root((s("object(drill)"),))[0] == Kind.CONCEPT
    assert classify_root(())[0] == Kind.UNKNOWN
    kind, reason = classify_root((s("action(navigate,jem)"), s("action(pickup,drill)")))
    assert kind == Kind.UNKNOWN and "several commands" in reason
    # something to do mixed with a question or a negation is never acted on
    assert classify_root((s("action(navigate,jem)"), s("ask_route(jem)")))[0] == Kind.UNKNOWN
    assert classify_root((s("located(drill,jem)"), s("negated(pickup,drill)")))[0] == Kind.UNKNOWN
    assert Kind.ACTION.acts and Kind.DECLARATIVE.acts and not Kind.QUESTION.acts and Kind.STOP == "stop"


def test_meaning_notation():
    assert meaning_symbol("navigate columbus") == s("action(navigate,columbus)")
    assert meaning_symbol("not_pickup drill") == s("negated(pickup,drill)")
    assert meaning_symbol("connected jem harmony") == s("connected(harmony,jem)")
    assert meaning_symbol("ask_capabilities") == s("ask_capabilities()")
    assert meaning_symbol("unclear") is None
    with pytest.raises(ValueError, match="unknown meaning"):
        meaning_symbol("teleport jem")
    with pytest.raises(ValueError):
        meaning_symbol("navigate")


def test_meaning_set_errors_name_file_and_line(tmp_path):
    good = {"id": "a", "utterance": "go to kibo", "world": "iss", "meaning": "navigate jem"}
    path = tmp_path / "set.jsonl"
    path.write_text(json.dumps(good) + "\n" + json.dumps({**good, "id": "b", "meaning": "navigate mars"}) + "\n")
    with pytest.raises(DCGError, match=r"set.jsonl:2: .*'mars'"):
        load_meaning_set(path)
    path.write_text(json.dumps(good) + "\n" + json.dumps(good) + "\n")
    with pytest.raises(DCGError, match=r":2: duplicate id"):
        load_meaning_set(path)
    path.write_text(json.dumps(good) + "\n")
    (ex,) = load_meaning_set(path)
    assert ex.in_scope and ex.meaning == s("action(navigate,jem)")
