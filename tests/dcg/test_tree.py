import pytest

from dcg.errors import TreeSyntaxError
from dcg.symbols import parse_symbol
from dcg.tree import Phrase, Word, parse_tree

TREE = ("(VP {action(navigate,columbus)} (VB go) (PP {object(columbus)} (TO to) "
        "(NP {object(columbus)} (DT the) (NN columbus) (NN capsule))))")


def test_bracket_round_trip_and_structure():
    t = parse_tree(TREE)
    assert t.to_string() == TREE
    assert parse_tree(t.pretty()) == t
    assert t.tokens() == ["go", "to", "the", "columbus", "capsule"]
    assert [p.label for p in t.postorder()] == ["NP", "PP", "VP"]
    assert len(t) == 3 and t.is_annotated
    assert t.groundings == (parse_symbol("action(navigate,columbus)"),)
    assert t.words == (Word("VB", "go"),)


def test_strip_and_regrounding():
    t = parse_tree(TREE)
    bare = t.strip()
    assert not bare.is_annotated and bare.to_string().startswith("(VP (VB go)")
    sets = {0: (parse_symbol("object(jem)"),), 1: (), 2: (parse_symbol("action(navigate,jem)"),)}
    g = bare.with_groundings(sets)
    assert g.grounding_list() == [sets[0], (), sets[2]]


def test_empty_grounding_set_and_nltk():
    t = parse_tree("(NP {} (DT the) (NN thing))")
    assert t.groundings == ()
    nt = t.to_nltk()
    assert nt.label() == "NP" and nt.leaves() == ["the", "thing"]
    assert Phrase.from_nltk(nt) == t.strip()


@pytest.mark.parametrize("bad,pattern", [
    ("(VP (VB go)", "unclosed"),
    ("(VP {object(x)} (VB go)) extra", "trailing"),
    ("(VP {object(x) (VB go))", "grounding set"),
    ("(VP (VB {object(x)} go))", "cannot carry"),
    ("(VB go)", "single word"),
    ("(VP)", "empty phrase"),
    ("(VP (VB go to))", "exactly one word"),
    ("VP (VB go)", "expected '\\('"),
])
def test_malformed_trees(bad, pattern):
    with pytest.raises(TreeSyntaxError, match=pattern):
        parse_tree(bad)
