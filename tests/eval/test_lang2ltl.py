"""eval/lang2ltl.py: the prefix parser, lasso semantics, meaning equivalence, Task -> LTL.

Runs on the fixture tests/fixtures/lang2ltl/sample.csv (one row of each of the dataset's 48
formula shapes, all 15 patterns), without /work/shared.
"""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

from dcg.tasks import Event, EventKind, Order, Reaction, Task, make_task
from eval.lang2ltl import (PATTERNS, Alphabet, Atom, Lang2LTLError, Lasso, LTLSyntaxError, Op, Outcome,
                           TraceSpace, Unary, always, conj, default_bound, equivalent, eventually, formula_task,
                           grounded_task, holds, implies, load_lang2ltl, neg, nxt, parse_prefix, rename,
                           score, shortest_witness, task_formula, task_meaning, task_neighbours, to_infix,
                           to_prefix, until)
from robustness_helpers import assert_refused

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "lang2ltl" / "sample.csv"
a, b, c = Atom("a"), Atom("b"), Atom("c")
P = parse_prefix


@pytest.fixture(scope="module")
def rows():
    return load_lang2ltl(FIXTURE)


def shape(rows, pattern, n):
    return next(r.formula for r in rows if r.pattern == pattern and r.n_props == n)


# --- the CSV and the parser ------------------------------------------------------------------
def test_fixture_covers_every_pattern_and_shape(rows):
    assert {r.pattern for r in rows} == set(PATTERNS)
    assert len({(r.pattern, r.n_props) for r in rows}) == len(rows) == 48


def test_every_fixture_formula_parses_and_prints_back(rows):
    for r in rows:
        assert to_prefix(r.formula) == " ".join(r.formula_text.split()), r.line
        assert parse_prefix(to_prefix(r.formula)) == r.formula
        assert {x.name for x in _atoms(r.formula)} <= set(r.props)


def _atoms(f):
    from eval.lang2ltl import atoms
    return atoms(f)


def test_parser_shapes():
    assert P("& F a F b") == conj(eventually(a), eventually(b))
    assert P("G i a X G ! b") == always(implies(a, nxt(always(neg(b)))))
    assert P("U ! a b") == until(neg(a), b)
    f = P("M a | ! a G | a G ! a")
    assert f.op is Op.STRONG_RELEASE and f.left == a
    assert P("G e a X b").arg.op is Op.IFF
    assert to_infix(P("G i a F b")) == "G (a -> F b)"


@pytest.mark.parametrize("text, words", [
    ("", "empty"), ("& a", "lacks 1 operand"), ("a b", "2 formulas side by side"),
    ("F A", "neither an operator"), ("& F a F", "lacks"), ("G i a X", "lacks")])
def test_parser_errors_say_what_is_wrong(text, words):
    with pytest.raises(LTLSyntaxError, match=words):
        P(text)


def test_csv_errors_name_the_line(tmp_path):
    head = "pattern_type,props,utterance,ltl_formula\n"
    cases = {
        "visit,['a'],go to a,& F a\n": r":2: formula '& F a'",
        "visit,['a'],go to a,F b\n": r":2: the formula names \['b'\]",
        "nope,['a'],go to a,F a\n": r":2: unknown pattern_type 'nope'",
        "visit,a,go to a,F a\n": r":2: props 'a' is not a list",
        "visit,['a'],,F a\n": r":2: empty utterance",
    }
    for body, msg in cases.items():
        assert_refused(load_lang2ltl, tmp_path / "bad.csv", head + body, Lang2LTLError, msg)
    assert_refused(load_lang2ltl, tmp_path / "nohead.csv", "pattern,props\nvisit,['a']\n", Lang2LTLError,
                   r":1: missing column")
    assert_refused(load_lang2ltl, tmp_path / "absent.csv", None, Lang2LTLError, "no such Lang2LTL CSV")


# --- semantics on hand-checked lassos ---------------------------------------------------------
L = Lasso.of


@pytest.mark.parametrize("formula, trace, expected", [
    ("F a", L([None, None], ["a"]), True),
    ("F a", L(["a"], [None]), True),
    ("G F a", L(["a"], [None]), False),           # a only once: not infinitely often
    ("G F a", L([], [None, "a"]), True),
    ("F & a F b", L(["b", "a"], [None]), False),  # b before a, never after
    ("F & a F b", L(["a", None], ["b"]), True),
    ("U ! a b", L(["a", "b"], [None]), False),    # a entered before b
    ("U ! a b", L([None], ["b", "a"]), True),
    ("U ! a b", L([], [None]), False),            # strong until: b must come
    ("U a b", L(["a", "a"], ["b"]), True),
    ("U a b", L(["a", None], ["b"]), False),      # left a before b
    ("G i a X b", L(["a", "b", "a"], ["b"]), True),
    ("G i a X b", L(["a", None], ["b"]), False),
    ("G i a X G ! b", L(["b", "a"], [None]), True),  # b before a is allowed
    ("G i a X G ! b", L(["a", None], ["b"]), False),
    ("G e a X b", L([None, "b"], [None]), False),  # b without a right before
    ("G e a X b", L(["a", "b"], [None]), True),
    ("G e a X b", L(["a"], ["b", None]), False),  # the loop's b comes after '.', not after a
    ("G i a F b", L([], ["a", None, "b"]), True),
    ("G i a F b", L(["b"], ["a", None]), False),
    # counting, one capsule: "at least twice" needs two separate visits
    ("F & a U a & ! a U ! a F a", L(["a", "a"], [None]), False),
    ("F & a U a & ! a U ! a F a", L(["a", None], ["a"]), True),
    # exactly once (strong release M): one stay in a, however long
    ("M a | ! a G | a G ! a", L([None, "a", "a"], [None]), True),
    ("M a | ! a G | a G ! a", L(["a", None, "a"], [None]), False),
    ("M a | ! a G | a G ! a", L([], [None]), False),
])
def test_holds_on_hand_checked_lassos(formula, trace, expected):
    assert holds(P(formula), trace) is expected
    space = TraceSpace(Alphabet(("a", "b")), len(trace))
    # the same lasso inside the vectorised space
    idx = _index(space, trace)
    bits = np.unpackbits(space.truth(P(formula)), axis=1, count=space.n_words)
    assert bool(bits[len(trace.prefix), idx]) is expected


def _index(space: TraceSpace, trace: Lasso) -> int:
    letters = {space.alphabet.letter(i): i for i in range(space.alphabet.size)}
    w = 0
    for step in trace.prefix + trace.loop:
        w = w * space.alphabet.size + letters[step]
    return w


def test_vectorised_agrees_with_the_reference_on_random_lassos(rows):
    rng = random.Random(0)
    space = TraceSpace(Alphabet(("a", "b", "c")), 5)
    for r in rows:
        if r.n_props > 3:
            continue
        bits = np.unpackbits(space.truth(r.formula), axis=1, count=space.n_words)
        for _ in range(25):
            loop, word = rng.randrange(space.length), rng.randrange(space.n_words)
            assert bool(bits[loop, word]) is holds(r.formula, space.lasso(loop, word)), (r.formula_text, loop, word)


def test_single_location_restriction():
    # traces hold at most one capsule per step ...
    space = TraceSpace(Alphabet(("a", "b")), 3)
    for loop in range(3):
        for w in range(space.n_words):
            assert space.lasso(loop, w).single_location(("a", "b"))
    assert not L([{"a", "b"}], [None]).single_location(("a", "b"))
    # ... so "a and b at once" is impossible, and formulas that differ only there are equivalent
    assert equivalent(P("F & a b"), P("f"))
    assert equivalent(P("G ! & a b"), P("t"))
    assert not equivalent(P("F a"), P("f"))
    # "a then b" and "a, later b" coincide for one robot: it cannot be in both at once
    assert equivalent(P("F & a F b"), P("F & a X F b"))
    # environment inputs are free: a crew call can come while the robot is anywhere
    call = Atom("crew_call", event=True)
    assert not equivalent(eventually(conj(call, a)), P("f"))


# --- equivalence ----------------------------------------------------------------------------
def test_equal_formulas_agree_and_different_ones_do_not(rows):
    for r in rows:
        assert equivalent(r.formula, r.formula)
        if len(r.locations) <= 3:      # the same meaning written otherwise: the semantic path
            assert equivalent(r.formula, neg(neg(r.formula)))
            assert equivalent(r.formula, conj(r.formula, P("t")))
    v = equivalent(P("& F a F b"), P("F & a F b"))
    assert not v and v.counterexample is not None
    assert holds(P("& F a F b"), v.counterexample) is v.left_holds is True
    assert not holds(P("F & a F b"), v.counterexample)
    assert equivalent(P("& F a F b"), P("& F b F a"))             # conjunction commutes
    assert equivalent(P("& G F a G F b"), P("G F & a F b"))       # sequenced patrol = patrol
    assert equivalent(P("! G ! a"), P("F a"))
    assert not equivalent(P("U ! a b"), P("G ! a"))


def test_exactly_n_is_at_least_and_at_most_n(rows):
    """The reading of M as Spot's strong release makes the dataset's 'exactly n times' the
    patterns paper's: at least n and at most n."""
    for n in range(1, 6):
        exact = shape(rows, "exact_restricted_avoidance", n)
        both = conj(shape(rows, "lower_restricted_avoidance", n), shape(rows, "upper_restricted_avoidance", n))
        assert equivalent(exact, both), n


def test_bound_and_witnesses():
    assert [default_bound(Alphabet(tuple("abcde"[:k]))) for k in range(1, 6)] == [19, 12, 10, 9, 8]
    w = shortest_witness(P("& U ! b a F b"), P("& & U ! b a F b U ! a U a U ! a b"))
    assert w is not None and len(w) == 4            # a . a b: a re-entered before b
    assert shortest_witness(P("F a"), P("! G ! a")) is None


def test_witnesses_of_the_fixture_stay_under_the_bound(rows):
    """The survey behind the bound (module docstring), on the shapes over at most three props."""
    shapes = {(r.pattern, r.n_props): r.formula for r in rows if len(r.locations) <= 3}
    items = sorted(shapes.items())
    longest = 0
    for i, (_k, f) in enumerate(items):
        for _k2, g in items[i + 1:]:
            if Alphabet.of(f) == Alphabet.of(g):
                w = shortest_witness(f, g)
                if w is not None:
                    assert len(w) < default_bound(Alphabet.of(f, g))
                    longest = max(longest, len(w))
        t = formula_task(f)
        for t2 in (task_neighbours(t) if t is not None else ()):
            g = task_formula(t2)
            w = shortest_witness(f, g)
            if w is not None:
                assert len(w) < default_bound(Alphabet.of(f, g))
    assert longest == 9     # at most four vs at most five visits of one capsule


def test_counterexamples_name_the_original_capsules():
    v = equivalent(P("F & jem F columbus"), P("& F jem F columbus"))
    names = set().union(*v.counterexample.prefix, *v.counterexample.loop)
    assert names <= {"jem", "columbus"}


# --- Task -> LTL, per field --------------------------------------------------------------------
VISITED = EventKind.VISITED


@pytest.mark.parametrize("task, formula", [
    (Task(visits=("a", "b")), "& F a F b"),
    (Task(visits=("a", "b", "c"), order=Order.SEQUENCE), "F & a F & b F c"),
    (Task(visits=("a", "b"), patrol=True), "& G F a G F b"),
    (Task(visits=("a", "b", "c"), order=Order.SEQUENCE, patrol=True), "& G F a & G F b G F c"),
    (Task(avoid=("a", "b")), "& G ! a G ! b"),
    (Task(avoid_until=(("a", "b"),)), "U ! a b"),
    (Task(avoid_after=(("a", "b"),)), "G i a X G ! b"),
    (Task(reactions=(Reaction(Event(VISITED, ("a",)), "b"),)), "G i a F b"),
    (Task(reactions=(Reaction(Event(VISITED, ("a",)), "b", prompt=True),)), "G i a X b"),
    (Task(visits=("a",), avoid=("b",)), "& F a G ! b"),
    (Task(), "t"),
])
def test_task_formula_per_field(task, formula):
    assert equivalent(task_formula(task), P(formula)), to_infix(task_formula(task))


def test_task_formula_environment_reactions():
    call = Task(reactions=(Reaction(Event(EventKind.CREW_CALL), "a"),))
    f = task_formula(call)
    ev = next(x for x in _atoms(f) if x.event)
    assert f == always(implies(ev, eventually(a)))
    hatch = Task(visits=("a",), reactions=(Reaction(Event(EventKind.HATCH_CLOSED, ("a", "b")), "b"),))
    h = next(x for x in _atoms(task_formula(hatch)) if x.event)
    # hatch never found closed: visit a; found closed: end up waiting in b for good
    assert holds(task_formula(hatch), L([None], ["a"]))
    assert not holds(task_formula(hatch), L([None], [None]))
    assert holds(task_formula(hatch), L([{h.name}], ["b"]))
    assert not holds(task_formula(hatch), L([{h.name}, "a"], [None]))


def test_formula_task_converts_the_captured_shapes_and_only_those(rows):
    for r in rows:
        t = formula_task(r.formula)
        assert (t is not None) == r.in_task_reach, (r.pattern, r.n_props)
        if t is not None:
            assert equivalent(task_formula(t), r.formula)
    ordered = formula_task(shape(rows, "ordered_visit", 3))
    assert ordered.order == Order.SEQUENCE and ordered.visits == ("a", "b", "c")
    assert set(ordered.avoid_until) == {("b", "a"), ("c", "b")}


def test_task_meanings_parse_back_to_the_same_task(rows):
    from dcg.meanings import parse_meaning

    for r in rows:
        t = formula_task(r.formula)
        if t is None:
            continue
        back = parse_meaning(task_meaning(t))
        if isinstance(back, Task):
            assert equivalent(task_formula(back), r.formula)
        else:                                   # "navigate a": a single visit is a command
            assert back.text == "action(navigate,a)"


def test_grounded_task_and_score():
    from dcg.symbols import Symbol
    from dcg.world import resolve_world

    world = resolve_world("iss")
    nav = (Symbol.make("action", "navigate", "jem"),)
    t = grounded_task(nav, "action", world)
    assert t == make_task(("jem",))
    assert score(t, True, P("F jem"))[0] is Outcome.RIGHT
    assert score(t, True, P("G F jem"))[0] is Outcome.ACTED_WRONGLY
    assert score(None, False, P("F jem"))[0] is Outcome.NOT_UNDERSTOOD
    assert score(None, True, P("F jem"))[0] is Outcome.ACTED_WRONGLY
    seq = (Symbol.make("visit", "jem"), Symbol.make("visit", "harmony"), Symbol.make("sequence", "jem", "harmony"))
    task = grounded_task(seq, "task", world)
    assert score(task, True, P("F & jem F harmony"))[0] is Outcome.RIGHT
    assert score(task, True, P("F & harmony F jem"))[0] is Outcome.ACTED_WRONGLY
    assert grounded_task((Symbol.make("visit", "nowhere"), Symbol.make("visit", "jem")), "task", world) is None


def test_rename_keeps_events():
    ev = Atom("crew_call", event=True)
    f = conj(eventually(a), always(implies(ev, eventually(b))))
    g = rename(f, {"a": "jem", "b": "cupola", "crew_call": "x"})
    assert isinstance(g, type(f)) and ev in _atoms(g) and Atom("jem") in _atoms(g)


def test_pattern_table_says_why_for_every_uncaptured_pattern():
    for p in PATTERNS.values():
        if p.task_field is None or p.task_props:
            assert p.why, p.pattern
    assert not PATTERNS["bound_delay"].captured(2) and PATTERNS["lower_restricted_avoidance"].captured(1)
    assert not PATTERNS["lower_restricted_avoidance"].captured(2)
    assert isinstance(Unary(Op.NOT, a), Unary)
