"""Diagnosis and repair search: candidates from geometry, minimal sets, cost order, speed."""

from __future__ import annotations

import pytest

import itertools
import time

from hypothesis import HealthCheck, given, settings, strategies as st

from dcg.symbols import Symbol, parse_symbol
from pipeline.control.repair import (RepairSession, apply_facts, best_repair, diagnose, plausible_connections,
                             ranked_repairs)
from dcg.layout import random_station
from pipeline.control.spec import BINARY, Goal, write_spec
from pipeline.synthesis import synthesize


def nav(world, target):
    return Goal.from_symbol(Symbol.make("action", "navigate", target), world)


def test_gabriel_candidates_contain_the_real_hatches_and_no_long_shortcuts(iss_world):
    pairs = {frozenset((a, b)) for a, b, _ in plausible_connections(iss_world)}
    for a, b in iss_world.connections:
        assert frozenset((a, b)) in pairs
    assert frozenset(("jem", "columbus")) not in pairs          # Harmony lies between them
    assert frozenset(("harmony", "node1")) not in pairs          # through the US Lab
    assert len(pairs) <= 3 * len(iss_world.capsule_ids)


def test_paper_partial_single_repair(paper_partial):
    goal = nav(paper_partial, "columbus")
    reps = list(ranked_repairs(paper_partial, goal))
    assert [r.facts for r in reps] == [(Symbol.make("connected", "harmony", "columbus"),)]
    assert reps[0].steps == (("harmony", "columbus"),)


def test_two_fact_repairs_in_cost_order(iss_world):
    cut = iss_world.without_connection("harmony", "us_lab").without_connection("us_lab", "node1")
    reps = list(ranked_repairs(cut, nav(cut, "node3"), limit=5))
    assert all(r.size == 2 for r in reps)
    assert reps[0].facts == (Symbol.make("connected", "harmony", "us_lab"),
                             Symbol.make("connected", "node1", "us_lab"))
    costs = [r.cost for r in reps]
    assert costs == sorted(costs) and len({r.key for r in reps}) == len(reps)
    for r in reps:
        assert "node3" in apply_facts(cut, r.facts).reachable_from("jem")


def test_excluded_facts_are_never_proposed(iss_world):
    cut = iss_world.without_connection("harmony", "us_lab").without_connection("us_lab", "node1")
    banned = {Symbol.make("connected", "node1", "us_lab")}
    for r in ranked_repairs(cut, nav(cut, "node3"), banned, limit=10):
        assert not banned & set(r.facts)


def test_diagnosis_texts(paper_partial, iss_world):
    d = diagnose(paper_partial, nav(paper_partial, "columbus"))
    assert d.reason == "unreachable" and d.reachable == ("jem", "harmony")
    assert d.text == ("I cannot reach Columbus: I know of no connection into Columbus from the capsules "
                      "I can reach (JEM, Harmony).")
    lonely = paper_partial.without_connection("jem", "harmony")
    assert diagnose(lonely, nav(lonely, "columbus")).text == \
        "I cannot reach Columbus: I know of no connection out of JEM, where I am."
    cut = iss_world.without_connection("us_lab", "node1")
    assert "to Unity or the capsules connected to it (Tranquility, Cupola)" in \
        diagnose(cut, nav(cut, "node1")).text


def test_diagnosis_uses_the_environment_winning_states(paper_partial):
    goal = nav(paper_partial, "columbus")
    spec = write_spec(paper_partial, goal)
    result = synthesize(spec.gr1, robotics_init=True, cooperative=True)
    d = diagnose(paper_partial, goal, spec=spec, result=result)
    assert d.losing_states == ("jem", "harmony")          # Columbus itself is winning (it is the goal)


def test_session_verifies_each_repair_by_synthesis(paper_partial):
    calls = []

    def verify(world, goal):
        spec = write_spec(world, goal)
        ok = synthesize(spec.gr1, robotics_init=True, cooperative=True).realizable
        calls.append((world.is_connected("harmony", "columbus"), ok))
        return ok
    s = RepairSession(nav(paper_partial, "columbus"), verify)
    q = s.next_question(paper_partial)
    assert q.text == "Is Harmony connected to Columbus?" and calls == [(True, True)]


def test_session_skips_repairs_that_do_not_verify(paper_partial):
    s = RepairSession(nav(paper_partial, "columbus"), lambda world, goal: False)
    q = s.next_question(paper_partial)
    assert q.kind == "open" and len(s.rejected_repairs) == 1


@pytest.mark.perf
def test_search_is_fast_on_a_30_capsule_station():
    world = random_station(30, seed=11, extra_edges=0.0)
    far = world.reachable_from("c0")[-1]
    # remove three tree edges on the way to the far capsule: three components to bridge
    path_edges = []
    prev = {}
    for c in world.reachable_from("c0"):
        for a, b in world.connections:
            for u, v in ((a, b), (b, a)):
                if u == c and v not in prev and v != "c0":
                    prev[v] = u
    node = far
    while node != "c0":
        path_edges.append((prev[node], node))
        node = prev[node]
    broken = world
    for e in path_edges[:3]:
        broken = broken.without_connection(*e)
    goal = nav(broken, far)
    t0 = time.perf_counter()
    reps = list(ranked_repairs(broken, goal, limit=10))
    elapsed = time.perf_counter() - t0
    assert reps and elapsed < 0.5
    best = reps[0]
    assert far in apply_facts(broken, best.facts).reachable_from("c0")
    spec = write_spec(apply_facts(broken, best.facts), goal, encoding=BINARY)
    assert synthesize(spec.gr1, robotics_init=True, cooperative=True).realizable


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(4, 8), seed=st.integers(0, 10_000), cuts=st.integers(1, 3))
def test_best_repair_is_minimal_among_plausible_candidates(n, seed, cuts):
    """Brute force over small stations: no smaller candidate set reaches the target."""
    world = random_station(n, seed=seed, extra_edges=0.2, objects=0)
    edges = sorted(world.connections)
    for e in edges[:cuts]:
        world = world.without_connection(*e)
    reach = world.reachable_from("c0")
    targets = [c for c in world.capsule_ids if c not in reach]
    if not targets:
        return
    goal = nav(world, targets[-1])
    best = best_repair(world, goal)
    assert best is not None
    assert targets[-1] in apply_facts(world, best.facts).reachable_from("c0")
    cands = [Symbol.make("connected", a, b) for a, b, _ in plausible_connections(world)
             if not world.is_connected(a, b)]
    for k in range(best.size):
        for subset in itertools.combinations(cands, k):
            assert targets[-1] not in apply_facts(world, subset).reachable_from("c0")


def test_pickup_in_a_container_with_unknown_place(iss_world):
    from dataclasses import replace
    objs = tuple(replace(o, inside=None) if o.id == "toolbox" else o for o in iss_world.objects)
    world = replace(iss_world, objects=objs)
    goal = Goal.from_symbol(parse_symbol("action(pickup,screwdriver)"), world)
    d = diagnose(world, goal)
    assert d.text == ("I cannot pick up the screwdriver: it is in the toolbox, and I don't know where "
                      "the toolbox is.")
    rep = best_repair(world, goal)
    assert rep.facts == (Symbol.make("located", "toolbox", "us_lab"),)   # nearest to its position
