"""The world-aware chunk parser and the meaning-guided annotator (dcg.chunker)."""

import pytest

from dcg.chunker import annotate_meaning, chunk_parse, find_mentions
from dcg.fragment import AnnotationError
from dcg.meanings import meaning_symbol
from dcg.symbols import parse_symbol
from dcg.text import tokenize, within_one_edit
from dcg.world import resolve_world


@pytest.fixture(scope="module")
def iss():
    return resolve_world("iss")


def mentions(text, world):
    toks = tokenize(text)
    return [(" ".join(toks[m.start:m.end]), sorted(m.ids)) for m in find_mentions(toks, world)]


def test_names_aliases_parts_typos_and_numbers(iss):
    assert mentions("go to the japanese module", iss) == [("japanese module", ["jem"])]
    assert mentions("fly to node3", iss) == [("node 3", ["node3"])]
    assert mentions("head to node three", iss) == [("node three", ["node3"])]
    assert mentions("go to hamrony", iss) == [("hamrony", ["harmony"])]
    assert mentions("kibo's docked to harmony", iss) == [("kibo's", ["jem"]), ("harmony", ["harmony"])]
    assert mentions("I need you in the lab", iss) == [("you", ["astrobee"])]   # "lab" is not unique


def test_tokenizer_splits_hyphens_and_letter_digit_runs():
    assert tokenize("Fly to I-Hab -- node3, right-hand!") == ["fly", "to", "i", "hab", "node", "3", "right", "hand"]
    assert within_one_edit("colombus", "columbus") and not within_one_edit("lab", "lap")


def test_fragment_utterances_keep_the_fragment_tree(iss):
    tree = annotate_meaning("go to the columbus capsule", iss, parse_symbol("action(navigate,columbus)"))
    assert tree.to_string(groundings=False) == chunk_parse("go to the columbus capsule", iss).to_string()
    assert tree.label == "VP" and tree.groundings == (parse_symbol("action(navigate,columbus)"),)


def test_free_phrasing_is_chunked_with_groundings(iss):
    tree = annotate_meaning("I need you in the us lab", iss, meaning_symbol("navigate us_lab"))
    assert tree.label == "S" and tree.groundings == (parse_symbol("action(navigate,us_lab)"),)
    pp = [p for p in tree.phrases if p.label == "PP"][0]
    assert pp.groundings == (parse_symbol("region(inside,us_lab)"),)
    you = [p for p in tree.phrases if p.label == "NP"][0]
    assert you.groundings == (parse_symbol("object(astrobee)"),)


def test_spatial_modifier_selects_by_geometry():
    world = resolve_world("jem_two_drills", ["data/corpus/worlds"])
    tree = annotate_meaning("hand me the drill to the right of the laptop", world, meaning_symbol("pickup drill_2"))
    np_ = [p for p in tree.phrases if p.label == "NP"][0]
    assert np_.groundings == (parse_symbol("object(drill_2)"),)
    # an ambiguous pick-up cannot be annotated as a command, only as "unclear"
    with pytest.raises(AnnotationError):
        annotate_meaning("grab the drill", world, meaning_symbol("pickup drill_1"))
    assert annotate_meaning("grab the drill", world, None).groundings == ()


def test_a_correction_retracts_what_came_before(iss):
    tree = annotate_meaning("go to columbus, correction, harmony", iss, meaning_symbol("navigate harmony"))
    frag = [p for p in tree.phrases if p.label == "FRAG"]
    assert len(frag) == 1 and frag[0].groundings == () and "columbus" in frag[0].tokens()


def test_a_question_mark_makes_a_statement_a_question(iss):
    tree = chunk_parse("the drill is in the jem?", iss)
    assert tree.label == "SQ"
    assert chunk_parse("the drill is in the jem", iss).label == "S"


def test_meaning_needs_its_mentions(iss):
    with pytest.raises(AnnotationError, match="needs a mention of 'cupola'"):
        annotate_meaning("go over there", iss, meaning_symbol("navigate cupola"))
    with pytest.raises(AnnotationError):
        chunk_parse("", iss)
