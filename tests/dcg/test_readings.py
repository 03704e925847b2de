"""One reading, one notation: numbered object names, pronouns that name nothing, equivalent roots
written one way (dcg.kinds.canonical_root), embedded questions never acted on (dcg.coverage), and
"stay out of X" scored the same in either notation (eval.outcomes)."""

import pytest

from dcg.chunker import find_mentions
from dcg.coverage import uncovered
from dcg.kinds import Kind, canonical_root, classify_root
from dcg.lexicon import numbered_names
from dcg.symbols import parse_symbol as s
from dcg.tasks import Task
from dcg.text import tokenize
from dcg.world import world_from_dict
from eval.outcomes import Outcome, outcome_of


@pytest.fixture(scope="module")
def two_drills():
    return world_from_dict({
        "name": "two_drills", "robot": "astrobee",
        "objects": [
            {"id": "lab", "type": "capsule", "names": ["lab"], "position": [0, 0, 0]},
            {"id": "ihab", "type": "capsule", "names": ["i hab", "ihab"], "position": [5, 0, 0]},
            {"id": "astrobee", "type": "robot", "in": "lab", "position": [0, 0, 0]},
            {"id": "drill_1", "type": "drill", "in": "lab", "position": [0, 1, 0]},
            {"id": "drill_2", "type": "drill", "in": "lab", "position": [0, -1, 0]},
        ],
        "connections": [["lab", "ihab"]]})


def mentions(text, world):
    toks = tokenize(text)
    return [(" ".join(toks[m.start:m.end]), sorted(m.ids)) for m in find_mentions(toks, world)]


def test_numbered_names_follow_the_id_and_nothing_else():
    assert numbered_names("drill_2", "drill") == (
        "drill 2", "drill two", "drill number 2", "drill number two", "drill #2", "second drill", "2nd drill")
    assert numbered_names("node1", "capsule") == ()
    assert numbered_names("drill_a", "drill") == ()
    assert numbered_names("laptop_1", "drill") == ()     # the id's stem must be its type


@pytest.mark.parametrize("text, ids", [
    ("fetch drill number one", ["drill_1"]), ("grab drill 2", ["drill_2"]), ("get the second drill", ["drill_2"]),
    ("drill two please", ["drill_2"]), ("the drill", ["drill_1", "drill_2"])])
def test_a_numbered_mention_picks_out_its_object(two_drills, text, ids):
    assert [m for m in mentions(text, two_drills) if m[1] != ["astrobee"]][0][1] == ids


def test_a_pronoun_is_no_part_of_a_name(two_drills):
    # "i" of "i hab" and "us" of "us lab" name nothing on their own
    assert mentions("i need you in the lab", two_drills) == [("you", ["astrobee"]), ("lab", ["lab"])]
    assert mentions("i hab please", two_drills) == [("i hab", ["ihab"])]


def test_equivalent_readings_are_written_one_way():
    nav = s("action(navigate,ihab)")
    assert canonical_root((s("visit(ihab)"), nav)) == (nav,)
    assert classify_root(canonical_root((s("visit(ihab)"), nav)))[0] == Kind.ACTION
    # a lone visit may be a partial reading of a task: it stays as grounded (not understood)
    assert canonical_root((s("visit(ihab)"),)) == (s("visit(ihab)"),)
    assert classify_root((s("visit(ihab)"),))[0] == Kind.UNKNOWN
    assert canonical_root((s("avoid(ihab)"), s("negated(navigate,ihab)"))) == (s("avoid(ihab)"),)
    # readings that differ are left for the policy to refuse
    mixed = (s("visit(lab)"), s("action(navigate,ihab)"))
    assert canonical_root(mixed) == mixed
    assert canonical_root((s("avoid(lab)"), s("negated(navigate,ihab)"))) == (s("avoid(lab)"), s("negated(navigate,ihab)"))


@pytest.mark.parametrize("text", ["confirm whether the lab connects to i hab",
                                  "check if the lab is connected to i hab", "Verify whether drill 1 is in the lab"])
def test_an_embedded_question_is_never_acted_on(two_drills, text):
    fact = (s("connected(ihab,lab)"),)
    assert uncovered(tokenize(text), two_drills, fact, Kind.DECLARATIVE, None) is not None
    assert uncovered(tokenize("the lab is connected to i hab"), two_drills, fact, Kind.DECLARATIVE, None) is None


def test_stay_out_is_one_meaning_in_two_notations():
    negated = s("negated(navigate,ihab)")
    avoid = Task(avoid=("ihab",))
    assert outcome_of(negated, False, (s("avoid(ihab)"),), Kind.TASK) == Outcome.ANSWERED_RIGHT
    assert outcome_of(avoid, True, (negated,), Kind.NEGATED) == Outcome.RIGHT
    assert outcome_of(avoid, True, (s("avoid(ihab)"),), Kind.TASK) == Outcome.RIGHT
    # another capsule, or an avoidance with a goal, is still acted on wrongly
    assert outcome_of(negated, False, (s("avoid(lab)"),), Kind.TASK) == Outcome.ACTED_WRONGLY
    assert outcome_of(negated, False, (s("avoid(ihab)"), s("visit(lab)")), Kind.TASK) == Outcome.ACTED_WRONGLY


@pytest.mark.parametrize("text, acts", [
    ("does your graph have an edge between the lab and i hab", False),
    ("is the lab joined to i hab", False), ("has drill 1 been moved to the lab", False),
    ("is it possible for you to go to i hab", True), ("astrobee, can you go to i hab", True)])
def test_a_yes_no_question_about_the_world_is_not_a_request(two_drills, text, acts):
    nav = (s("action(navigate,ihab)"),)
    assert (uncovered(tokenize(text), two_drills, nav, Kind.ACTION, None) is None) == acts


def test_contracted_question_words_open_a_question():
    from dcg.lexicon import pos_of
    assert pos_of("what've") == "WP" and pos_of("where'd") == "WRB"


@pytest.mark.parametrize("text, acts", [
    ("could you tell me where drill 1 has got to", False), ("do you know what's in the lab", False),
    ("i don't know where it is, could you fetch drill 1", True), ("fetch drill 1 please", True)])
def test_an_embedded_wh_question_is_not_a_request(two_drills, text, acts):
    get = (s("action(pickup,drill_1)"),)
    assert (uncovered(tokenize(text), two_drills, get, Kind.ACTION, None) is None) == acts


def test_a_denied_place_is_never_declared(two_drills):
    in_lab, in_ihab = (s("located(drill_1,lab)"),), (s("located(drill_1,ihab)"),)
    said = tokenize("drill 1 is not in the lab, i put it in i hab")
    assert uncovered(said, two_drills, in_lab, Kind.DECLARATIVE, None) is not None
    assert uncovered(said, two_drills, in_ihab, Kind.DECLARATIVE, None) is None
    assert uncovered(tokenize("drill 1 is in i hab now, not in the lab"), two_drills, in_lab,
                     Kind.DECLARATIVE, None) is not None


def test_a_clipped_module_name_is_that_module_and_a_clipped_word_is_nothing():
    from dcg.world import resolve_world

    iss = resolve_world("iss")
    assert mentions("go tranq", iss) == [("tranq", ["node3"])]
    assert mentions("head to colum", iss) == [("colum", ["columbus"])]
    assert mentions("note the laptop", iss) == [("laptop", ["laptop"])]   # "note" is no clipped "notebook"
