"""The state controller's decision loop: the paper's three demonstrations, repairs, bad input."""

from __future__ import annotations

from dataclasses import dataclass, replace

import pytest

from dcg.kinds import Kind, classify_root
from dcg.symbols import Symbol, parse_symbol
from dcg.tree import Phrase
from train.grounder import Grounding
from pipeline.control.repair import CONFIRM_MOVE, CONNECTION, LOCATION, OPEN
from pipeline.control.state_controller import (ACKNOWLEDGED, CANCELLED, INFO, NOT_UNDERSTOOD, PLAN, QUESTION,
                                       REFUSED, StateController)
from pipeline.control.spec import BINARY
from pipeline.synthesis import load_spec


def FakeGrounding(root: tuple, kind: str, reason: str | None = None, latency_ms: float = 12.5) -> Grounding:
    """A real :class:`train.grounder.Grounding` with this root and kind (as a trained grounder makes it)."""
    return Grounding("", Phrase("S", (), tuple(root)), tuple(root), Kind(kind), (), reason, latency_ms, 0.0)


def G(*texts: str, kind: str | None = None) -> Grounding:
    """The grounding of a root, its kind by the one policy unless given."""
    syms = tuple(parse_symbol(t) for t in texts)
    return FakeGrounding(syms, kind or classify_root(syms)[0].value)


GO_COLUMBUS = G("action(navigate,columbus)")


def step_route(reply, world, steps=8):
    """Step the reply's controller against sensors that follow the commanded move."""
    enc = reply.spec.encoding
    here = world.robot_capsule
    visited = [here]
    out = reply.controller.reset(enc.inputs_for(here))
    for _ in range(steps):
        here = enc.command_from_outputs(out).move_to
        if here != visited[-1]:
            visited.append(here)
        out = reply.controller.step(enc.inputs_for(here))
    return visited


# --- the paper's demonstrations ---------------------------------------------------------------

def test_demo1_full_knowledge_is_realizable_and_flies_jem_harmony_columbus(paper_full, tmp_path):
    sc = StateController(paper_full, run_dir=tmp_path)
    r = sc.handle(GO_COLUMBUS)
    assert r.kind == PLAN and r.realizable is True
    assert r.route == ("jem", "harmony", "columbus")
    assert "Route: JEM → Harmony → Columbus" in r.text
    assert step_route(r, paper_full) == ["jem", "harmony", "columbus"]
    # the spec is kept with the run, and parses back to what was synthesised
    assert set(r.spec_paths) == {"slugsin", "structuredslugs"}
    assert r.spec_paths["slugsin"].parent == tmp_path / "specs"
    assert load_spec(r.spec_paths["slugsin"]).sys_trans == r.spec.gr1.sys_trans
    assert load_spec(r.spec_paths["structuredslugs"]).inputs == r.spec.gr1.inputs
    # every stage is timed
    for key in ("grounding_ms", "spec_ms", "realizability_ms", "strategy_ms", "synthesis_ms", "total_ms"):
        assert key in r.timings
    assert r.timings["grounding_ms"] == 12.5


def test_demo2_partial_knowledge_is_unrealizable_with_explanation_and_question(paper_partial):
    sc = StateController(paper_partial)
    r = sc.handle(GO_COLUMBUS)
    assert r.kind == QUESTION and r.realizable is False
    assert "I cannot reach Columbus: I know of no connection into Columbus from the capsules I can " \
           "reach (JEM, Harmony)." in r.text
    assert r.question.kind == CONNECTION
    assert r.question.text == "Is Harmony connected to Columbus?"
    assert r.question.fact == Symbol.make("connected", "harmony", "columbus")
    assert sc.pending_question is r.question
    assert sc.world is paper_partial                       # nothing learnt yet
    assert "repair_ms" in r.timings


def test_demo3_partial_knowledge_plus_declaration_is_realizable(paper_partial):
    sc = StateController(paper_partial)
    ack = sc.handle(G("connected(columbus,harmony)"))
    assert ack.kind == ACKNOWLEDGED and ack.world_changed
    assert ack.text == "Understood: Harmony is connected to Columbus."
    assert "spec_ms" not in ack.timings and ack.realizable is None    # no synthesis
    assert sc.world.is_connected("harmony", "columbus")
    r = sc.handle(GO_COLUMBUS)
    assert r.kind == PLAN and r.realizable
    assert step_route(r, sc.world) == ["jem", "harmony", "columbus"]


def test_yes_to_the_repair_question_updates_the_world_and_resynthesises(paper_partial):
    sc = StateController(paper_partial)
    sc.handle(GO_COLUMBUS)
    r = sc.answer(True)
    assert r.kind == PLAN and r.realizable and r.world_changed
    assert r.text.startswith("Thank you: Harmony is connected to Columbus.")
    assert sc.world.is_connected("harmony", "columbus") and sc.pending_question is None
    assert r.route == ("jem", "harmony", "columbus")


def test_a_declaration_answers_the_pending_repair(paper_partial):
    sc = StateController(paper_partial)
    sc.handle(GO_COLUMBUS)
    r = sc.handle(G("connected(columbus,harmony)"))
    assert r.kind == PLAN and r.realizable and r.text.startswith("Understood: Harmony is connected to Columbus.")


def test_declaration_and_command_in_one_utterance(paper_partial):
    sc = StateController(paper_partial)
    r = sc.handle(G("connected(columbus,harmony)", "action(navigate,columbus)"))
    assert r.kind == PLAN and r.world_changed


@pytest.mark.parametrize("encoding", ["onehot", BINARY])
def test_binary_encoding_runs_the_same_dialogue(paper_partial, encoding):
    sc = StateController(paper_partial, encoding=encoding)
    assert sc.handle(GO_COLUMBUS).question.text == "Is Harmony connected to Columbus?"
    r = sc.answer(True)
    assert r.kind == PLAN and r.route == ("jem", "harmony", "columbus")


# --- repairs -------------------------------------------------------------------------------------

@pytest.fixture
def iss_cut(iss_world):
    """ISS without Harmony-US Lab and US Lab-Unity: Tranquility needs two new facts."""
    return iss_world.without_connection("harmony", "us_lab").without_connection("us_lab", "node1")


def test_repair_that_needs_two_facts(iss_cut):
    sc = StateController(iss_cut)
    r = sc.handle(G("action(navigate,node3)"))
    assert r.kind == QUESTION and r.repair.size == 2
    assert "If Harmony is connected to US Lab and US Lab is connected to Unity, I could go to Tranquility." \
        in r.text
    assert r.question.text == "Is Harmony connected to US Lab?"
    r = sc.answer(True)
    assert r.kind == QUESTION and r.question.text == "Is US Lab connected to Unity?"
    r = sc.answer(True)
    assert r.kind == PLAN and r.route == ("jem", "harmony", "us_lab", "node1", "node3")


def ring_world():
    """Four modules on a square, 6 m sides: the robot in A, only A-B known, target D.

    Plausible hatches are the square's sides (its diagonals pass through the centre
    of the circle on them, so they are no Gabriel edges): D is reached by A-D or B-C + C-D.
    """
    from dcg.world import World, WorldObject, validate_world
    caps = [("a", (0.0, 0.0, 0.0)), ("b", (6.0, 0.0, 0.0)), ("c", (6.0, 6.0, 0.0)), ("d", (0.0, 6.1, 0.0))]
    objs = [WorldObject(id=i, type="capsule", names=(f"module {i}",), position=p) for i, p in caps]
    objs.append(WorldObject(id="astrobee", type="robot", inside="a"))
    return validate_world(World(name="ring", objects=tuple(objs), connections=frozenset({("a", "b")}),
                                robot="astrobee"))


def test_no_rules_the_candidate_out_and_the_next_is_asked():
    world = ring_world()
    sc = StateController(world)
    r = sc.handle(G("action(navigate,d)"))
    assert r.question.text == "Is Module A connected to Module D?"
    r = sc.answer(False)
    assert r.kind == QUESTION and r.text.startswith("All right: Module A is not connected to Module D.")
    assert "If Module B is connected to Module C and Module C is connected to Module D, I could go to " \
           "Module D." in r.text
    assert r.question.text == "Is Module B connected to Module C?"
    assert sc.world is world
    assert sc.answer(True).question.text == "Is Module C connected to Module D?"
    r = sc.answer(True)
    assert r.kind == PLAN and r.route == ("a", "b", "c", "d")


def test_no_on_the_iss_asks_the_next_plausible_hatch(iss_cut):
    from pipeline.control.repair import best_repair
    sc = StateController(iss_cut)
    assert sc.handle(G("action(navigate,node3)")).question.text == "Is Harmony connected to US Lab?"
    r = sc.answer(True)
    assert r.question.text == "Is US Lab connected to Unity?"
    r = sc.answer(False)
    expected = best_repair(sc.world, sc.pending_goal, {Symbol.make("connected", "node1", "us_lab")})
    assert r.kind == QUESTION and r.question.fact == expected.facts[0]
    assert r.question.fact != Symbol.make("connected", "node1", "us_lab")


def test_running_out_of_candidates_asks_an_open_question(paper_partial):
    sc = StateController(paper_partial)
    sc.handle(GO_COLUMBUS)
    r = sc.answer(False)          # Harmony-Columbus was the only plausible hatch
    assert r.kind == QUESTION and r.question.kind == OPEN
    assert r.question.text == "I don't know how to get to Columbus. Which capsule connects to it?"
    # the operator declares the connection after all: the command goes through
    r = sc.handle(G("connected(columbus,harmony)"))
    assert r.kind == PLAN and r.realizable


def test_no_to_the_open_question_cancels_the_command(paper_partial):
    sc = StateController(paper_partial)
    sc.handle(GO_COLUMBUS)
    sc.answer(False)
    r = sc.answer(False)
    assert r.kind == CANCELLED and sc.pending_question is None and sc.pending_goal is None
    assert sc.answer(True).kind == INFO          # nothing pending any more


def test_a_ruled_out_fact_is_not_asked_again_for_a_later_command(paper_partial):
    sc = StateController(paper_partial)
    sc.handle(GO_COLUMBUS)
    sc.answer(False)
    r = sc.handle(GO_COLUMBUS)
    assert r.question.kind == OPEN


def test_unknown_object_location_is_asked_nearest_capsule_first(paper_full):
    objs = tuple(replace(o, inside=None) if o.id == "drill" else o for o in paper_full.objects)
    sc = StateController(replace(paper_full, objects=objs))
    r = sc.handle(G("action(pickup,drill)"))
    assert r.kind == QUESTION and r.text.startswith("I cannot pick up the drill: I don't know where it is.")
    assert r.question.kind == LOCATION and r.question.text == "Is the drill in JEM?"
    r = sc.answer(False)
    assert r.question.text == "Is the drill in Harmony?"
    r = sc.answer(True)
    assert r.kind == PLAN and sc.world.capsule_of("drill") == "harmony"
    assert r.route == ("jem", "harmony")


def test_object_in_an_unreachable_capsule(paper_partial):
    world = paper_partial.with_location("camera", "columbus")
    sc = StateController(world)
    r = sc.handle(G("action(pickup,camera)"))
    assert r.text.startswith("I cannot pick up the camera: it is in Columbus, and I know of no connection "
                             "into Columbus")
    assert r.question.text == "Is Harmony connected to Columbus?"
    assert sc.answer(True).kind == PLAN


@pytest.mark.perf
def test_repair_on_a_30_capsule_station_is_fast():
    from dcg.layout import random_station
    world = random_station(30, seed=7, extra_edges=0.0)
    far = world.reachable_from("c0")[-1]
    # cut the tree edge into the far capsule
    cut = next((a, b) for a, b in world.connections if far in (a, b))
    broken = world.without_connection(*cut)
    sc = StateController(broken, encoding=BINARY)
    r = sc.handle(G(f"action(navigate,{far})"))
    assert r.kind == QUESTION and r.question.kind == CONNECTION
    assert r.timings["repair_ms"] < 2000
    for _ in range(5):
        if r.kind != QUESTION:
            break
        r = sc.answer(True)
    assert r.kind == PLAN and r.route[-1] == far


@pytest.mark.perf
def test_one_hot_repair_on_a_30_capsule_station_verifies_in_the_binary_encoding():
    from dcg.layout import random_station
    world = random_station(30, seed=5, extra_edges=0.0)
    far = world.reachable_from("c0")[-1]
    cut = next((a, b) for a, b in world.connections if far in (a, b))
    seen = []

    def synth(spec, **kw):
        from pipeline.synthesis import synthesize
        seen.append(bool(spec.integers))
        return synthesize(spec, **kw)
    sc = StateController(world.without_connection(*cut), synthesize=synth)
    r = sc.handle(G(f"action(navigate,{far})"))
    assert r.kind == QUESTION and seen == [False, True]        # the command one-hot, the check binary
    assert r.timings["repair_ms"] < 2000


def test_warm_up(paper_full):
    sc = StateController(paper_full)
    assert sc.warm_up() > 0
    assert sc.handle(GO_COLUMBUS).kind == PLAN


# --- bad input ------------------------------------------------------------------------------------

@pytest.mark.parametrize("text,words", [
    ("action(navigate,node9)", "don't know any capsule called 'node9'"),
    ("action(navigate,drill)", "I can only navigate to capsules, and the drill is a drill. It is in JEM."),
    ("action(pickup,jem)", "I cannot pick up JEM: it is a capsule."),
    ("action(pickup,astrobee)", "I cannot pick myself up."),
    ("action(fly,jem)", "I don't know how to fly"),
    ("connected(jem,jem)", "A capsule cannot be connected to itself"),
    ("connected(jem,laptop)", "The laptop is a laptop, not a capsule; only capsules are connected."),
    ("connected(jem,node9)", "I don't know anything called 'node9'"),
    ("located(wrench,jem)", "I don't know anything called 'wrench'"),
    ("located(drill,laptop)", "The laptop is neither a capsule nor a container"),
    ("located(jem,harmony)", "JEM is a capsule; capsules are not inside anything."),
    ("located(astrobee,harmony)", "I know which capsule I am in from my own sensors"),
    ("located(drill,drill)", "cannot be inside itself"),
])
def test_bad_input_gets_a_clear_reply_and_leaves_the_world_unchanged(paper_full, text, words):
    sc = StateController(paper_full)
    r = sc.handle(G(text))
    assert r.kind == REFUSED and words in r.text
    assert sc.world is paper_full and not r.world_changed and r.realizable is None


def test_located_for_an_object_placed_elsewhere_is_asked_not_applied(paper_full):
    sc = StateController(paper_full)
    r = sc.handle(G("located(drill,harmony)"))
    assert r.kind == QUESTION and r.question.kind == CONFIRM_MOVE
    assert r.question.text == "I thought the drill was in JEM. Has it moved to Harmony?"
    assert sc.world is paper_full
    r = sc.answer(False)
    assert r.kind == ACKNOWLEDGED and sc.world.capsule_of("drill") == "jem"
    sc.handle(G("located(drill,harmony)"))
    r = sc.answer(True)
    assert r.world_changed and sc.world.capsule_of("drill") == "harmony"


def test_containment_cycles_are_refused(iss_world):
    sc = StateController(iss_world)
    r = sc.handle(G("located(toolbox,screwdriver)"))
    assert r.kind == REFUSED and sc.world is iss_world


def test_known_facts_are_acknowledged_without_change(paper_full):
    sc = StateController(paper_full)
    r = sc.handle(G("connected(harmony,jem)"))
    assert r.kind == ACKNOWLEDGED and not r.world_changed
    assert r.text == "I already knew that JEM is connected to Harmony."
    r = sc.handle(G("located(drill,jem)"))
    assert r.text == "I already knew that the drill is in JEM." and sc.world is paper_full


def test_a_new_object_location_is_learnt(paper_full):
    objs = tuple(replace(o, inside=None) if o.id == "laptop" else o for o in paper_full.objects)
    sc = StateController(replace(paper_full, objects=objs))
    r = sc.handle(G("located(laptop,columbus)"))
    assert r.kind == ACKNOWLEDGED and r.world_changed and r.text == "Understood: the laptop is in Columbus."
    assert sc.world.capsule_of("laptop") == "columbus"


def test_nothing_grounded_or_no_command_or_fact(paper_full):
    sc = StateController(paper_full)
    r = sc.handle(FakeGrounding((), "unknown", reason="no phrase grounded"))
    assert r.kind == NOT_UNDERSTOOD and "no phrase grounded" in r.text
    r = sc.handle(G("object(drill)"))
    assert r.kind == NOT_UNDERSTOOD and "I understood 'the drill' but not what to do with it." in r.text
    r = sc.handle(G("action(navigate,harmony)", "action(navigate,columbus)"))
    assert r.kind == REFUSED and "one command at a time" in r.text
    assert sc.world is paper_full


def test_refused_input_reminds_of_the_pending_question(paper_partial):
    sc = StateController(paper_partial)
    sc.handle(GO_COLUMBUS)
    r = sc.handle(G("connected(jem,jem)"))
    assert r.kind == REFUSED and r.text.endswith("I still need to know: Is Harmony connected to Columbus?")
    assert sc.pending_question is not None


def test_bare_symbols_are_accepted(paper_full):
    sc = StateController(paper_full)
    assert sc.handle(parse_symbol("action(navigate,harmony)")).kind == PLAN
    assert sc.handle((parse_symbol("action(navigate,harmony)"),)).kind == PLAN


def test_already_there(paper_full):
    sc = StateController(paper_full)
    r = sc.handle(G("action(navigate,jem)"))
    assert r.kind == PLAN and r.text == "I am already in JEM."


def test_robot_moved_updates_the_start_of_the_next_spec(paper_full):
    sc = StateController(paper_full)
    sc.robot_moved("columbus")
    r = sc.handle(G("action(navigate,jem)"))
    assert r.route == ("columbus", "harmony", "jem")


def test_unknown_robot_capsule(paper_partial):
    objs = tuple(replace(o, inside=None) if o.id == "astrobee" else o for o in paper_partial.objects)
    sc = StateController(replace(paper_partial, objects=objs))
    r = sc.handle(GO_COLUMBUS)
    assert r.kind == QUESTION and "I don't know which capsule I am in" in r.text
    r = sc.handle(G("located(astrobee,jem)"))
    assert r.world_changed and r.text.startswith("Understood: I am in JEM.")
    assert r.question.text == "Is Harmony connected to Columbus?"       # the command is replanned
    assert sc.handle(G("located(astrobee,harmony)")).kind == REFUSED     # now the sensors know


def test_unknown_robot_capsule_in_a_connected_station_is_realizable_from_anywhere(paper_full):
    objs = tuple(replace(o, inside=None) if o.id == "astrobee" else o for o in paper_full.objects)
    r = StateController(replace(paper_full, objects=objs)).handle(GO_COLUMBUS)
    assert r.kind == PLAN and r.route == ()


def test_auto_encoding_picks_binary_for_big_stations(paper_full, tmp_path):
    from dcg.layout import random_station
    assert StateController(paper_full, encoding="auto").handle(GO_COLUMBUS).spec.encoding_name == "onehot"
    big = random_station(20, seed=2)
    r = StateController(big, encoding="auto", run_dir=tmp_path).handle(G("action(navigate,c19)"))
    assert r.kind == PLAN and r.spec.encoding_name == "binary"
    assert r.spec_paths["slugsin"].name == "001_navigate_c19_binary.slugsin"


def test_a_confirmation_sets_the_repair_question_aside(paper_partial):
    sc = StateController(paper_partial)
    sc.handle(GO_COLUMBUS)
    r = sc.handle(G("located(drill,harmony)"))
    assert r.question.kind == CONFIRM_MOVE
    r = sc.answer(False)
    assert r.text.endswith("I still need to know: Is Harmony connected to Columbus?")
    assert sc.answer(True).kind == PLAN


def test_stay_out_is_answered_like_dont_go_and_flies_nothing(iss_world):
    sc = StateController(iss_world)
    start = iss_world.robot_capsule
    for said in (G("avoid(columbus)", "avoid(harmony)"), G("negated(navigate,columbus)"),
                 (parse_symbol("avoid(cupola)"), parse_symbol("negated(navigate,cupola)"))):   # bare symbols
        reply = sc.handle(said)
        assert reply.kind == ACKNOWLEDGED and reply.text.startswith("OK, I will not go to")
        assert sc.world.robot_capsule == start and not reply.route
    assert "Columbus or go to Harmony" in sc.history[0].text


def test_a_single_visit_said_twice_is_the_command(iss_world):
    # bare symbols are written one way as the grounder writes its roots (dcg.kinds.canonical_root)
    reply = StateController(iss_world).handle((parse_symbol("visit(harmony)"), parse_symbol("action(navigate,harmony)")))
    assert reply.kind == PLAN and reply.route[-1] == "harmony"
    assert StateController(iss_world).handle((parse_symbol("visit(harmony)"),)).kind != PLAN   # a lone visit: no


def test_stop_forgets_an_impossible_task(iss_world):
    sc = StateController(iss_world)
    first = sc.handle(G("visit(columbus)", "avoid(harmony)"))
    assert first.kind == QUESTION          # harmony is the only way: may I pass through it?
    sc.handle(G("speech_act(stop)"))
    # a later fact that would have made the stopped task possible only teaches the fact
    assert sc.handle(G("connected(jem,columbus)")).kind == ACKNOWLEDGED
