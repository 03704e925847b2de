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


@pytest.fixture(scope="module")
def two_wrenches():
    from dcg.world import world_from_dict

    return world_from_dict({
        "name": "two_wrenches", "robot": "astrobee",
        "objects": [
            {"id": "hub", "type": "capsule", "names": ["hub"], "position": [0, 0, 0]},
            {"id": "lab", "type": "capsule", "names": ["lab", "science lab"], "position": [5, 0, 0]},
            {"id": "astrobee", "type": "robot", "in": "hub", "position": [0.2, 0, 0]},
            {"id": "wrench_1", "type": "wrench", "in": "hub", "position": [0.5, 0.5, 0]},
            {"id": "wrench_2", "type": "wrench", "in": "lab", "position": [5.2, 0.3, 0]},
            {"id": "crate", "type": "crate", "in": "lab", "position": [5.0, -0.4, 0]},
            {"id": "hammer", "type": "hammer", "in": "crate", "position": [5.0, -0.4, 0]},
        ],
        "connections": [["hub", "lab"]],
    })


def _np_groundings(tree):
    return [(" ".join(p.tokens()), [str(g) for g in p.groundings or ()]) for p in tree.postorder() if p.label == "NP"]


def test_a_placeholder_noun_is_picked_out_by_its_modifier(two_wrenches):
    # "the thing in the crate": the only object in the crate
    tree = annotate_meaning("get the thing in the crate", two_wrenches, meaning_symbol("pickup hammer"))
    assert ("the thing in the crate", ["object(hammer)"]) in _np_groundings(tree)
    # "the one in the lab" right after "the other wrench" modifies it, as a relative clause
    # would: the wrench in the lab, not the crate also there
    tree = annotate_meaning("grab the other wrench, the one in the lab", two_wrenches, meaning_symbol("pickup wrench_2"))
    assert ("the other wrench the one in the lab", ["object(wrench_2)"]) in _np_groundings(tree)
    assert ("the other wrench", ["object(wrench_1)", "object(wrench_2)"]) in _np_groundings(tree)
    assert "(SBAR (DT the) (NN one) (PP (IN in)" in tree.to_string(groundings=False)
    assert "(NP (NN whatever)" in chunk_parse("grab whatever is in the crate", two_wrenches).to_string()
    # alone, a placeholder names nothing: "one more thing" is no object, nor is "the other one"
    assert "NP" not in chunk_parse("one more thing, go to the lab", two_wrenches).to_string().split("(PP")[0]
    with pytest.raises(AnnotationError):
        annotate_meaning("grab the other one", two_wrenches, meaning_symbol("pickup wrench_2"))


def test_a_module_before_an_object_says_where_it_is(two_wrenches):
    tree = annotate_meaning("bring me the lab wrench", two_wrenches, meaning_symbol("pickup wrench_2"))
    assert ("the lab wrench", ["object(wrench_2)"]) in _np_groundings(tree)
    tree = annotate_meaning("give me the wrench that is here with us in the hub", two_wrenches,
                            meaning_symbol("pickup wrench_1"))
    assert ("the wrench that is here with us in the hub", ["object(wrench_1)"]) in _np_groundings(tree)


def test_a_direction_adjective_picks_the_extreme_object():
    world = resolve_world("jem_two_drills", ["data/corpus/worlds"])     # drill_1 left of drill_2
    for text, drill in (("grab the left drill", "drill_1"), ("the right hand drill please", "drill_2"),
                        ("get the drill, the one on the left side of the laptop", "drill_1")):
        tree = annotate_meaning(text, world, meaning_symbol(f"pickup {drill}"))
        assert any(g == [f"object({drill})"] for _, g in _np_groundings(tree)), (text, _np_groundings(tree))
    # nothing is the "top" drill when the two are level
    with pytest.raises(AnnotationError):
        annotate_meaning("grab the top drill", world, meaning_symbol("pickup drill_1"))
    # "left" as a verb is no direction
    assert "(VBD left) (NP (DT the) (NN laptop))" in chunk_parse("I left the laptop in harmony", world).to_string()


def test_a_contracted_is_states_a_place_and_a_possessive_does_not(two_wrenches):
    # "hammer's in the crate" is the fact "the hammer is in the crate", not "the hammer in the crate"
    assert chunk_parse("hammer's in the crate", two_wrenches).to_string() == \
        "(S (NP (NN hammer's)) (PP (IN in) (NP (DT the) (NN crate))))"
    tree = annotate_meaning("the hammer's sitting in the crate", two_wrenches, meaning_symbol("located hammer crate"))
    assert ("the hammer's sitting in the crate", ["object(hammer)"]) not in _np_groundings(tree)
    assert "(NP (NP (DT the) (NN hammer)) (PP (IN in)" in chunk_parse("grab the hammer in the crate", two_wrenches).to_string()
