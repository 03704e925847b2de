"""The Kripke structure and the GR(1) specification written from the world model."""

from __future__ import annotations

import statistics
import time
from dataclasses import replace

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from dcg.symbols import Symbol, parse_symbol
from dcg.layout import random_station
from pipeline.control.spec import (BINARY, ONE_HOT, CommandError, build_kripke,
                                 display_name, write_spec)
from pipeline.synthesis import load_spec, parse_slugsin, parse_structuredslugs, synthesize, write_slugsin
from pipeline.synthesis.bdd import get_manager
from pipeline.synthesis.game import build_game, formula_bdd, spec_variables
from pipeline.synthesis.spec import check_spec

NAV_COLUMBUS = parse_symbol("action(navigate,columbus)")
PICK_DRILL = parse_symbol("action(pickup,drill)")
SECTIONS = ("inputs", "outputs", "env_init", "sys_init", "env_trans", "sys_trans", "env_liveness",
            "sys_liveness")


def same_spec(a, b) -> bool:
    return all(getattr(a, k) == getattr(b, k) for k in SECTIONS)


def same_game(a, b) -> bool:
    """Both specs have the same BDD in every section (built on one manager)."""
    assert a.inputs == b.inputs and a.outputs == b.outputs
    mgr = get_manager(spec_variables(a), fresh=True)
    ca, cb = check_spec(a), check_spec(b)
    for section in SECTIONS[2:]:
        fa = [formula_bdd(mgr, f) for f in ca.formulas[section]]
        fb = [formula_bdd(mgr, f) for f in cb.formulas[section]]
        if section.endswith("liveness"):
            if fa != fb:
                return False
        else:
            ua, ub = mgr.true, mgr.true
            for u in fa:
                ua &= u
            for u in fb:
                ub &= u
            if ua != ub:
                return False
    return True


# --- the Kripke structure -------------------------------------------------------------------

def test_kripke_structure_of_the_paper_world(paper_full):
    K = build_kripke(paper_full)
    assert K.states == ("jem", "harmony", "columbus")
    assert K.initial == ("jem",)
    assert K.successors == {"jem": ("jem", "harmony"), "harmony": ("jem", "harmony", "columbus"),
                            "columbus": ("harmony", "columbus")}
    assert K.labels["harmony"] == frozenset({"in_harmony", "go_harmony"})
    assert ("harmony", "columbus") in K.transitions and ("jem", "columbus") not in K.transitions


def test_kripke_structure_of_partial_knowledge_isolates_columbus(paper_partial):
    K = build_kripke(paper_partial)
    assert K.successors["columbus"] == ("columbus",)
    assert K.successors["harmony"] == ("jem", "harmony")


def unplaced(world, object_id):
    """The world with ``object_id``'s location unknown."""
    objs = tuple(replace(o, inside=None) if o.id == object_id else o for o in world.objects)
    return replace(world, objects=objs)


def test_kripke_without_a_known_robot_capsule_starts_anywhere(paper_full):
    robotless = unplaced(paper_full, "astrobee")
    K = build_kripke(robotless)
    assert K.initial == K.states
    spec = write_spec(robotless, NAV_COLUMBUS)
    assert synthesize(spec.gr1, robotics_init=True, cooperative=True).realizable


# --- exact formulas for the paper's 3 capsules ------------------------------------------------

def test_one_hot_formulas_for_the_three_capsules(paper_full):
    spec = write_spec(paper_full, NAV_COLUMBUS).gr1
    assert spec.inputs == ("in_jem", "in_harmony", "in_columbus")
    assert spec.outputs == ("go_jem", "go_harmony", "go_columbus")
    assert spec.env_init == ("& & in_jem ! in_harmony ! in_columbus",)
    assert spec.sys_init == ("& & go_jem ! go_harmony ! go_columbus",)
    assert spec.env_trans == (
        "& & & | | in_jem' in_harmony' in_columbus' ! & in_jem' in_harmony' ! & in_jem' in_columbus' "
        "! & in_harmony' in_columbus'",
        "| ! in_jem' | in_jem go_jem",
        "| ! in_harmony' | in_harmony go_harmony",
        "| ! in_columbus' | in_columbus go_columbus",
    )
    assert spec.sys_trans == (
        "& & & | | go_jem' go_harmony' go_columbus' ! & go_jem' go_harmony' ! & go_jem' go_columbus' "
        "! & go_harmony' go_columbus'",
        "| ! in_jem' | go_jem' go_harmony'",
        "| ! in_harmony' | | go_jem' go_harmony' go_columbus'",
        "| ! in_columbus' | go_harmony' go_columbus'",
        "| ! in_columbus' go_columbus'",
    )
    assert spec.env_liveness == ("| | & go_jem in_jem' & go_harmony in_harmony' & go_columbus in_columbus'",)
    assert spec.sys_liveness == ("in_columbus",)


def test_structured_text_is_readable_infix(paper_full):
    text = write_spec(paper_full, NAV_COLUMBUS).structuredslugs
    assert "in_harmony' -> go_jem' | go_harmony' | go_columbus'" in text
    assert "go_jem & in_jem' | go_harmony & in_harmony' | go_columbus & in_columbus'" in text
    assert "[SYS_LIVENESS]\nin_columbus" in text


def test_binary_structured_declares_integers(paper_full):
    spec = write_spec(paper_full, NAV_COLUMBUS, encoding=BINARY)
    text = spec.structuredslugs
    assert "[INPUT]\nloc:0...2" in text and "[OUTPUT]\ngo:0...2" in text
    assert "loc' = loc | loc' = go" in text
    assert "(loc' = 1) -> go' = 0 | go' = 1 | go' = 2" in text
    assert "[SYS_LIVENESS]\nloc = 2" in text
    assert spec.gr1.inputs == ("loc@0.0.2", "loc@1")      # slugs' compiler bit names
    assert spec.gr1.outputs == ("go@0.0.2", "go@1")


def test_pickup_adds_holding_and_pickup_propositions(paper_full):
    spec = write_spec(paper_full, PICK_DRILL)
    g = spec.gr1
    assert g.inputs[-1] == "holding_drill" and g.outputs[-1] == "pickup_drill"
    text = spec.structuredslugs
    assert "holding_drill' -> holding_drill | pickup_drill & in_jem" in text
    assert "pickup_drill' -> in_jem' & go_jem'" in text
    assert "!pickup_drill | !in_jem | holding_drill'" in text
    assert g.sys_liveness == ("& in_jem holding_drill",)


# --- round trips and agreement with the synthesiser's parsers --------------------------------

@pytest.mark.parametrize("encoding", [ONE_HOT, BINARY])
@pytest.mark.parametrize("command", [NAV_COLUMBUS, PICK_DRILL])
def test_written_slugsin_parses_back_to_the_same_spec(paper_full, tmp_path, encoding, command):
    spec = write_spec(paper_full, command, encoding=encoding)
    assert same_spec(parse_slugsin(write_slugsin(spec.gr1)), spec.gr1)
    paths = spec.write(tmp_path, "spec")
    assert same_spec(load_spec(paths["slugsin"]), spec.gr1)   # the file on disk, with its comments


@pytest.mark.parametrize("encoding", [ONE_HOT, BINARY])
@pytest.mark.parametrize("world_name,command", [("paper_full", NAV_COLUMBUS), ("paper_partial", NAV_COLUMBUS),
                                                ("paper_full", PICK_DRILL), ("iss", parse_symbol(
                                                    "action(pickup,screwdriver)"))])
def test_structuredslugs_compiles_to_the_same_game(request, world_name, command, encoding):
    """The .structuredslugs compiles (slugs' compiler rules) to the same BDDs as the .slugsin."""
    world = request.getfixturevalue({"paper_full": "paper_full", "paper_partial": "paper_partial",
                                     "iss": "iss_world"}[world_name])
    spec = write_spec(world, command, encoding=encoding)
    compiled = parse_structuredslugs(spec.structuredslugs)
    assert compiled.inputs == spec.gr1.inputs and compiled.outputs == spec.gr1.outputs
    assert same_game(spec.gr1, compiled)


@pytest.mark.parametrize("encoding", [ONE_HOT, BINARY])
def test_large_station_specs_round_trip_and_compile(encoding):
    world = random_station(40, seed=3)
    spec = write_spec(world, Symbol.make("action", "navigate", "c39"), encoding=encoding)
    assert same_spec(parse_slugsin(write_slugsin(spec.gr1)), spec.gr1)
    compiled = parse_structuredslugs(spec.structuredslugs)   # deep formulas go as prefix lines
    assert same_game(spec.gr1, compiled)


def test_one_hot_liveness_chain_equals_flat_disjunction_under_one_hot_sensors():
    world = random_station(12, seed=1)
    spec = write_spec(world, Symbol.make("action", "navigate", "c5"))
    g = build_game(spec.gr1)
    bdd = g.mgr.bdd
    ins = [f"in_{c}" for c in spec.capsules]
    flat = bdd.false
    for c in spec.capsules:
        flat |= bdd.var(f"go_{c}") & bdd.var(f"in_{c}'")
    assert (g.env_trans & g.env_liveness[0]) == (g.env_trans & flat)
    assert len(g.env_liveness[0]) < 4 * len(ins)     # linear, not 2^N


# --- synthesis of the demonstrations ----------------------------------------------------------

@pytest.mark.parametrize("encoding", [ONE_HOT, BINARY])
def test_realizability_of_the_three_demonstrations(paper_full, paper_partial, encoding):
    def real(world):
        spec = write_spec(world, NAV_COLUMBUS, encoding=encoding)
        return synthesize(spec.gr1, robotics_init=True, cooperative=True).realizable
    assert real(paper_full)
    assert not real(paper_partial)
    assert real(paper_partial.with_connection("columbus", "harmony"))


@pytest.mark.parametrize("encoding", [ONE_HOT, BINARY])
def test_controller_against_the_simple_environment_visits_jem_harmony_columbus(paper_full, encoding):
    spec = write_spec(paper_full, NAV_COLUMBUS, encoding=encoding)
    ctl = synthesize(spec.gr1, robotics_init=True, cooperative=True).controller
    enc = spec.encoding
    here = "jem"
    visited = [here]
    out = ctl.reset(enc.inputs_for(here))
    for _ in range(8):
        cmd = enc.command_from_outputs(out)
        here = cmd.move_to                     # sensors follow the commanded move
        if here != visited[-1]:
            visited.append(here)
        out = ctl.step(enc.inputs_for(here))
    assert visited == ["jem", "harmony", "columbus"]
    assert enc.command_from_outputs(out).move_to == "columbus"   # and it stays


def test_pickup_controller_picks_up_and_stays(paper_full):
    spec = write_spec(paper_full, parse_symbol("action(pickup,camera)"))
    ctl = synthesize(spec.gr1, robotics_init=True, cooperative=True).controller
    enc = spec.encoding
    holding: set[str] = set()
    out = ctl.reset(enc.inputs_for("jem"))
    cmds = []
    for _ in range(5):
        cmd = enc.command_from_outputs(out)
        cmds.append(cmd)
        if cmd.pickup:
            holding.add(cmd.pickup)
        out = ctl.step(enc.inputs_for(cmd.move_to, holding))
    assert holding == {"camera"} and all(c.move_to == "jem" for c in cmds)


def test_unknown_object_location_gives_an_unrealizable_pickup(paper_full):
    spec = write_spec(unplaced(paper_full, "drill"), PICK_DRILL)
    assert "! pickup_drill'" in spec.gr1.sys_trans
    assert not synthesize(spec.gr1, robotics_init=True, cooperative=True).realizable


# --- encodings for the executive --------------------------------------------------------------

def test_one_hot_encoding_is_the_executives(paper_full):
    from pipeline.control.spec.encoding import OneHotEncoding
    spec = write_spec(paper_full, PICK_DRILL)
    enc = spec.encoding
    assert isinstance(enc, OneHotEncoding) and enc == OneHotEncoding(("jem", "harmony", "columbus"), ("drill",))
    assert enc.capsules == ("jem", "harmony", "columbus") and enc.objects == ("drill",)
    assert enc.inputs == spec.gr1.inputs and enc.outputs == spec.gr1.outputs


def test_binary_encoding_maps_sensors_and_commands(paper_full):
    from pipeline.control.spec.encoding import Command, EncodingError
    from pipeline.sim.sensors import SensorReading
    spec = write_spec(paper_full, PICK_DRILL, encoding=BINARY)
    enc = spec.encoding
    reading = SensorReading(time_s=0.0, in_capsule={"jem": False, "harmony": False, "columbus": True},
                            capsule_available=True, position=(0.0, 0.0, 0.0), attitude=(0, 0, 0, 1),
                            yaw_rad=0.0, holding=frozenset({"drill"}))
    assert enc.inputs_from_sensors(reading) == {"loc@0.0.2": False, "loc@1": True, "holding_drill": True}
    cmd = enc.command_from_outputs({"go@0.0.2": True, "go@1": False, "pickup_drill": True})
    assert isinstance(cmd, Command) and cmd == Command(move_to="harmony", pickup="drill")
    with pytest.raises(EncodingError):
        enc.command_from_outputs({"go@0.0.2": True, "go@1": True, "pickup_drill": False})  # index 3


def test_mission_goal(paper_full):
    assert write_spec(paper_full, NAV_COLUMBUS).mission_goal() == "columbus"
    assert write_spec(paper_full, PICK_DRILL).mission_goal() == {"capsule": "jem", "holding": ["drill"]}


# --- names and bad commands ---------------------------------------------------------------------

def test_display_names(iss_world):
    assert [display_name(iss_world, c) for c in ("jem", "harmony", "us_lab", "node1", "cupola")] == \
        ["JEM", "Harmony", "US Lab", "Unity", "Cupola"]


@pytest.mark.parametrize("text,words", [
    ("action(navigate,node9)", "don't know any capsule called 'node9'"),
    ("action(navigate,drill)", "only navigate to capsules"),
    ("action(pickup,jem)", "it is a capsule"),
    ("action(pickup,astrobee)", "cannot pick myself up"),
    ("action(dance,jem)", "don't know how to dance"),
    ("action(pickup,wrench)", "don't know any object called 'wrench'"),
])
def test_bad_commands_are_refused_clearly(paper_full, text, words):
    with pytest.raises(CommandError, match=words):
        write_spec(paper_full, parse_symbol(text))


# --- speed ----------------------------------------------------------------------------------------

def _median_ms(world, symbol, encoding, runs=7):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        write_spec(world, symbol, encoding=encoding)
        times.append((time.perf_counter() - t0) * 1000)
    return statistics.median(times)


@pytest.mark.perf
@pytest.mark.parametrize("encoding", [ONE_HOT, BINARY])
def test_spec_writing_is_fast(paper_full, encoding):
    assert _median_ms(paper_full, NAV_COLUMBUS, encoding) < 5.0            # paper: 2.0 s
    big = random_station(100, seed=0)
    assert _median_ms(big, Symbol.make("action", "navigate", "c99"), encoding, runs=3) < 100.0


# --- properties over random stations ----------------------------------------------------------------

@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 12), seed=st.integers(0, 1000), encoding=st.sampled_from([ONE_HOT, BINARY]),
       pickup=st.booleans())
def test_random_stations_round_trip_and_structured_agrees(n, seed, encoding, pickup):
    world = random_station(n, seed=seed, objects=1)
    cmd = Symbol.make("action", "pickup", "tool0") if pickup else Symbol.make("action", "navigate", f"c{n - 1}")
    spec = write_spec(world, cmd, encoding=encoding)
    assert same_spec(parse_slugsin(write_slugsin(spec.gr1)), spec.gr1)
    assert same_game(spec.gr1, parse_structuredslugs(spec.structuredslugs))
    # only the operators every slugs version reads
    for section in SECTIONS[2:]:
        for line in getattr(spec.gr1, section):
            assert not set(line.split()) & {"^", "$", "?"}
    # connected stations: every command is realizable
    assert synthesize(spec.gr1, robotics_init=True, cooperative=True).realizable


# --- the environment liveness under cooperative semantics ------------------------------------------

def test_environment_can_always_satisfy_its_liveness(paper_full):
    """From every position the robot can be in, some allowed environment move satisfies the
    assumption: the system can never force a violation (no vacuous realizability)."""
    spec = write_spec(paper_full, PICK_DRILL)
    game = build_game(spec.gr1, fresh_manager=True)
    mgr = game.mgr
    K = spec.kripke
    for c in K.states:
        for d in K.successors[c]:          # sensed in c, commanding a move to d (or staying)
            for holding in (False, True):
                for pick in (False, True):
                    pos = {f"in_{e}": e == c for e in K.states}
                    pos.update({f"go_{e}": e == d for e in K.states})
                    pos.update({"holding_drill": holding, "pickup_drill": pick})
                    cube = mgr.restrict(game.env_trans, pos)
                    for a in game.env_liveness:
                        assert mgr.restrict(game.env_trans & a, pos) != mgr.false, (c, d, holding, pick)
                    assert cube != mgr.false


def test_the_liveness_assumption_is_needed(paper_full):
    """Without it the environment may hold the robot in JEM forever: unrealizable."""
    spec = write_spec(paper_full, NAV_COLUMBUS).gr1
    assert synthesize(spec, robotics_init=True, cooperative=True).realizable
    assert not synthesize(spec.with_formulas(env_liveness=()), robotics_init=True, cooperative=True).realizable
