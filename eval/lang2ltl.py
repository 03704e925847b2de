"""Lang2LTL's symbolic utterances as an external test of the task language: LTL, compared by meaning.

The Lang2LTL dataset (Liu et al., "Lang2LTL: Translating natural language
commands to temporal robot task specification", CoRL 2023; repository
``h2r/Lang2LTL``) pairs 1,156 utterances over placeholder propositions
``a, b, c, d, h`` with LTL formulas of 15 specification patterns (Menghi et
al., "Specification patterns for robotic missions", 2019). This module holds
what scoring the task language against it needs; it imports only :mod:`dcg`.

**Formulas.** The dataset writes formulas in Spot's prefix (LBT) syntax, as
its ``formula_sampler.py`` generates them and its ``eval.py`` reads them with
``spot.formula``: ``! X F G`` (unary), ``& |``, ``i`` (implies), ``e``
(equivalent, "iff"), ``U`` (strong until) and ``M`` (Spot's strong release:
``f M g`` = ``g U (f & g)``), each operator before its operands. Spot's ``W``
(weak until), ``V`` (release) and the constants ``t``/``f`` are read too.
:func:`parse_prefix` turns a formula into the small typed AST below
(:class:`Atom`, :class:`Const`, :class:`Unary`, :class:`Binary`, operators
:class:`Op`); the props of a formula can never be called ``i``, ``e``, ``t``,
``f`` or an upper-case operator, which is why the dataset's fifth prop is ``h``.
With ``M`` so read, the "exactly n times" formula equals the conjunction of the
dataset's own "at least n" and "at most n" formulas (the tests check it), as its
name says; a visit is a stay, however many steps it lasts.

**Semantics.** Formulas are evaluated on lasso-shaped traces ``u v^omega``
(:class:`Lasso`: a finite prefix, then a loop repeated forever), the standard
finite representation of the ultimately periodic words on which two LTL
formulas that differ always differ somewhere. :func:`holds` is the
textbook recursive semantics (the reference); :class:`TraceSpace` evaluates a
formula on every lasso of a given length at once (numpy, one bit per trace).

**The restriction that matters for a robot.** The props are capsules, and the
robot is in exactly one capsule at a time: on every step *at most one location
prop holds* (none of them holding means the robot is in some capsule the
formula does not name). Traces are therefore sequences of single locations
(:class:`Alphabet`: the named capsules plus "elsewhere"); environment inputs
that a task may react to (a crew call, a hatch found closed) are separate
props, free on every step. Two formulas that only differ on traces where the
robot would be in two capsules at once (``F a & F b`` vs ``F (a & b) | ...``)
mean the same task, and are compared as such. Connectivity is not modelled:
the dataset names no hatches, so any capsule may follow any other.

**Meaning, not strings.** :func:`equivalent` decides whether two formulas agree
on every single-location lasso ``u v^omega`` with ``|u| + |v| <= N``. Lassos of
total length exactly ``N`` suffice, since moving the loop's first letter into
the prefix lengthens a lasso by one without changing its word; so one
:class:`TraceSpace` of ``N * s^N`` traces (``s`` letters) covers every shorter
lasso too. The bound (:func:`default_bound`) is the longest ``N`` with
``N * s^N <= 2 * 10^7`` traces: 19 steps over one capsule (``s = 2``), 12
over two, 10 over three, 9 over four, 8 over five (``s = 6``). Why it suffices
for these patterns: each of them is decided by the order of the first entries
into its <= 5 capsules, by one re-entry of a capsule (the "strictly ordered"
and avoidance patterns) or by an immediate successor (``X``), and, for the
counting patterns, which name one capsule, by up to six separate visits of it
(``a . a . a . a . a . a``: 11 steps, within the 19 of ``s = 2``). The
shortest disagreeing lasso between any two of the dataset's 48 formula shapes
over the same capsules, and between each shape's Task and the Task
translations one edit away (:func:`task_neighbours`: the other order, a
missing or extra visit, a dropped field, a swapped pair, a prompt reaction for
a delayed one), is measured by :func:`shortest_witness` (the tests, and
``bench/bench_lang2ltl.py --witnesses``): at most 7 steps over five capsules
(ordered vs strictly ordered visits: ``(a . a b c d h)^w``) and 9 over one
capsule ("at most four" vs "at most five times"), below the bound in every
case. This is a bound fitted to these formulas, not a decision
procedure for LTL: formulas needing longer witnesses would need a larger ``N``
(pass ``bound=``) or an automaton-based check.

**Tasks.** :func:`task_formula` translates a :class:`dcg.tasks.Task` into the same
AST, one conjunct per field as the task interface defines it:

========================  ==========================================================
``visits``, ANY           ``F v1 & F v2 & ...``
``visits``, SEQUENCE      ``F (v1 & F (v2 & F ...))``
``patrol``                ``G F v1 & G F v2 & ...`` (SEQUENCE: ``G F (v1 & F (v2 & ...))``, the same)
``avoid``                 ``G ! a``
``avoid_until (a, b)``    ``! a U b``
``avoid_after (a, b)``    ``G (a -> X G ! b)``
VISITED reaction          ``G (a -> F g)``; prompt: ``G (a -> X g)``
CREW_CALL reaction        ``G (crew_call -> F g)`` (``crew_call`` an environment prop)
HATCH_CLOSED reaction     ``G (h -> F G g) & (F h | <the visits>)``: once the hatch is
                          found closed, go to ``g`` and wait there instead of the visits
========================  ==========================================================

:func:`formula_task` goes the other way for a dataset formula (the meaning of a
training example in the 5-fold setting): it matches the formula's conjuncts
to Task fields and keeps the task only if its translation is
:func:`equivalent` to the formula. :data:`PATTERNS` says per pattern whether
GR(1) can express it and whether the Task interface captures it, and why not.
"""

from __future__ import annotations

import ast
import csv
import functools
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeGuard

import numpy as np

from dcg.errors import DCGError

if TYPE_CHECKING:  # the task language (dcg/tasks.py) is imported where it is used
    from dcg.tasks import Task


class LTLSyntaxError(DCGError):
    """A prefix formula that does not parse."""


class Lang2LTLError(DCGError):
    """A bad Lang2LTL CSV file (names the file and line)."""


# --- the AST --------------------------------------------------------------------------------
class Op(str, Enum):
    """LTL operators, valued by their Spot prefix (LBT) spelling."""

    NOT = "!"
    NEXT = "X"
    EVENTUALLY = "F"
    ALWAYS = "G"
    AND = "&"
    OR = "|"
    IMPLIES = "i"
    IFF = "e"
    UNTIL = "U"
    STRONG_RELEASE = "M"    # f M g = g U (f & g)
    WEAK_UNTIL = "W"        # f W g = (f U g) | G f
    RELEASE = "V"           # f V g = !(!f U !g)

    def __str__(self) -> str:
        return self.value


UNARY_OPS = frozenset({Op.NOT, Op.NEXT, Op.EVENTUALLY, Op.ALWAYS})
BINARY_OPS = frozenset(set(Op) - UNARY_OPS)
_BY_TOKEN = {op.value: op for op in Op}
_CONSTS = {"t": True, "f": False, "true": True, "false": False}
_INFIX = {Op.AND: "&", Op.OR: "|", Op.IMPLIES: "->", Op.IFF: "<->", Op.UNTIL: "U",
          Op.STRONG_RELEASE: "M", Op.WEAK_UNTIL: "W", Op.RELEASE: "R"}


@dataclass(frozen=True)
class Atom:
    """A proposition: a capsule (a location, at most one true per step) or an environment input."""

    name: str
    event: bool = False


@dataclass(frozen=True)
class Const:
    value: bool


@dataclass(frozen=True)
class Unary:
    op: Op
    arg: Formula


@dataclass(frozen=True)
class Binary:
    op: Op
    left: Formula
    right: Formula


Formula = Atom | Const | Unary | Binary
TRUE, FALSE = Const(True), Const(False)


def neg(f: Formula) -> Formula:
    return Unary(Op.NOT, f)


def nxt(f: Formula) -> Formula:
    return Unary(Op.NEXT, f)


def eventually(f: Formula) -> Formula:
    return Unary(Op.EVENTUALLY, f)


def always(f: Formula) -> Formula:
    return Unary(Op.ALWAYS, f)


def until(f: Formula, g: Formula) -> Formula:
    return Binary(Op.UNTIL, f, g)


def implies(f: Formula, g: Formula) -> Formula:
    return Binary(Op.IMPLIES, f, g)


def iff(f: Formula, g: Formula) -> Formula:
    return Binary(Op.IFF, f, g)


def _nested(op: Op, unit: Const, fs: tuple[Formula, ...]) -> Formula:
    """``f1 op (f2 op ...)``, right-nested as the dataset writes it, with ``unit`` (the operator's
    identity) left out; ``unit`` itself for none."""
    fs = tuple(f for f in fs if f != unit)
    if not fs:
        return unit
    out = fs[-1]
    for f in reversed(fs[:-1]):
        out = Binary(op, f, out)
    return out


def conj(*fs: Formula) -> Formula:
    """``f1 & f2 & ...``; ``t`` for none."""
    return _nested(Op.AND, TRUE, fs)


def disj(*fs: Formula) -> Formula:
    """``f1 | f2 | ...``; ``f`` for none."""
    return _nested(Op.OR, FALSE, fs)


def _valid_prop(tok: str) -> bool:
    return (tok not in _BY_TOKEN and tok not in _CONSTS and tok[0].isalpha() and tok[0].islower()
            and all(c.isalnum() or c in "_.-()," for c in tok))


def parse_prefix(text: str) -> Formula:
    """A Spot prefix (LBT) formula -> AST: ``"& F a F b"`` -> ``F a & F b``.

    Tokens are separated by blanks. Raises :class:`LTLSyntaxError` naming the token
    (and its position) at which the formula is wrong, incomplete or too long.
    """
    tokens = text.split()
    if not tokens:
        raise LTLSyntaxError("empty formula")
    # an explicit stack instead of recursion: the dataset's longest formulas nest ~40 deep
    out: list[Formula] = []
    for i in range(len(tokens) - 1, -1, -1):   # prefix read backwards is postfix
        tok = tokens[i]
        op = _BY_TOKEN.get(tok)
        if op is not None:
            arity = 1 if op in UNARY_OPS else 2
            if len(out) < arity:
                raise LTLSyntaxError(f"formula {text!r}: operator {tok!r} (token {i + 1}) lacks "
                                     f"{arity - len(out)} operand(s)")
            if arity == 1:
                out.append(Unary(op, out.pop()))
            else:
                left = out.pop()
                right = out.pop()
                out.append(Binary(op, left, right))
        elif tok in _CONSTS:
            out.append(Const(_CONSTS[tok]))
        elif _valid_prop(tok):
            out.append(Atom(tok))
        else:
            raise LTLSyntaxError(f"formula {text!r}: token {i + 1} {tok!r} is neither an operator "
                                 f"({' '.join(_BY_TOKEN)}) nor a proposition (lower-case name)")
    if len(out) != 1:
        raise LTLSyntaxError(f"formula {text!r}: {len(out)} formulas side by side, expected one "
                             "(an operator is missing)")
    return out[0]


def to_prefix(f: Formula) -> str:
    """The AST in the dataset's prefix syntax (:func:`parse_prefix`'s inverse)."""
    parts: list[str] = []
    stack: list[Formula] = [f]
    while stack:
        g = stack.pop()
        if isinstance(g, Atom):
            parts.append(g.name)
        elif isinstance(g, Const):
            parts.append("t" if g.value else "f")
        elif isinstance(g, Unary):
            parts.append(g.op.value)
            stack.append(g.arg)
        else:
            parts.append(g.op.value)
            stack.extend((g.right, g.left))
    return " ".join(parts)


def to_infix(f: Formula) -> str:
    """A readable infix form (``->``, ``<->``, ``U``...), fully parenthesised below the top."""
    if isinstance(f, Atom):
        return f.name
    if isinstance(f, Const):
        return "true" if f.value else "false"
    if isinstance(f, Unary):
        inner = to_infix(f.arg)
        inner = inner if isinstance(f.arg, (Atom, Const, Unary)) else f"({inner})"
        return f"{f.op.value}{inner}" if f.op is Op.NOT else f"{f.op.value} {inner}"
    left, right = (to_infix(x) if isinstance(x, (Atom, Const, Unary)) else f"({to_infix(x)})"
                   for x in (f.left, f.right))
    return f"{left} {_INFIX[f.op]} {right}"


def subformulas(f: Formula) -> Iterator[Formula]:
    """Every node of ``f``, children before parents."""
    if isinstance(f, Unary):
        yield from subformulas(f.arg)
    elif isinstance(f, Binary):
        yield from subformulas(f.left)
        yield from subformulas(f.right)
    yield f


def atoms(f: Formula) -> frozenset[Atom]:
    return frozenset(g for g in subformulas(f) if isinstance(g, Atom))


def rename(f: Formula, mapping: Mapping[str, str]) -> Formula:
    """``f`` with its location props renamed (``{"a": "jem"}``); others kept."""
    if isinstance(f, Atom):
        return Atom(mapping.get(f.name, f.name), f.event) if not f.event else f
    if isinstance(f, Const):
        return f
    if isinstance(f, Unary):
        return Unary(f.op, rename(f.arg, mapping))
    return Binary(f.op, rename(f.left, mapping), rename(f.right, mapping))


# --- traces and the reference semantics ----------------------------------------------------------
Letter = frozenset  # the props true at one step


@dataclass(frozen=True)
class Lasso:
    """The ultimately periodic trace ``prefix loop loop loop ...`` (``loop`` non-empty)."""

    prefix: tuple[frozenset[str], ...]
    loop: tuple[frozenset[str], ...]

    def __post_init__(self) -> None:
        if not self.loop:
            raise ValueError("a lasso needs a non-empty loop")

    @classmethod
    def of(cls, prefix: Sequence[str | None | Iterable[str]], loop: Sequence[str | None | Iterable[str]]
           ) -> Lasso:
        """From steps written as a location name, ``None`` (elsewhere) or a set of props:
        ``Lasso.of(["a", None], ["b"])`` is ``a . b b b ...``."""
        def letter(s: str | None | Iterable[str]) -> frozenset[str]:
            if s is None:
                return frozenset()
            if isinstance(s, str):
                return frozenset({s})
            return frozenset(s)

        return cls(tuple(letter(s) for s in prefix), tuple(letter(s) for s in loop))

    def __len__(self) -> int:
        return len(self.prefix) + len(self.loop)

    def step(self, i: int) -> frozenset[str]:
        if i < len(self.prefix):
            return self.prefix[i]
        return self.loop[(i - len(self.prefix)) % len(self.loop)]

    def successor(self, i: int) -> int:
        """The position after ``i`` among the lasso's ``len(self)`` distinct positions."""
        return i + 1 if i + 1 < len(self) else len(self.prefix)

    def single_location(self, locations: Iterable[str]) -> bool:
        """Whether at most one of ``locations`` holds on every step (the robot's restriction)."""
        locs = set(locations)
        return all(len(s & locs) <= 1 for s in self.prefix + self.loop)

    def __str__(self) -> str:
        def show(s: frozenset[str]) -> str:
            return "+".join(sorted(s)) if s else "."
        loop = "(" + " ".join(map(show, self.loop)) + ")^w"
        return " ".join([*map(show, self.prefix), loop])


def holds(f: Formula, trace: Lasso, position: int = 0) -> bool:
    """Whether ``f`` holds at ``position`` of ``trace``: the textbook semantics, on the lasso's
    finitely many distinct positions (a fixpoint for U and its relatives). The reference the
    vectorised :class:`TraceSpace` is tested against; for sets of traces use that."""
    n = len(trace)
    memo: dict[Formula, list[bool]] = {}

    def ev(g: Formula) -> list[bool]:
        hit = memo.get(g)
        if hit is not None:
            return hit
        if isinstance(g, Atom):
            out = [g.name in trace.step(i) for i in range(n)]
        elif isinstance(g, Const):
            out = [g.value] * n
        elif isinstance(g, Unary):
            a = ev(g.arg)
            if g.op is Op.NOT:
                out = [not x for x in a]
            elif g.op is Op.NEXT:
                out = [a[trace.successor(i)] for i in range(n)]
            elif g.op is Op.EVENTUALLY:
                out = _fix(n, trace, lambda i, nx: a[i] or nx, least=True)
            else:
                out = _fix(n, trace, lambda i, nx: a[i] and nx, least=False)
        else:
            a, b = ev(g.left), ev(g.right)
            if g.op is Op.AND:
                out = [x and y for x, y in zip(a, b)]
            elif g.op is Op.OR:
                out = [x or y for x, y in zip(a, b)]
            elif g.op is Op.IMPLIES:
                out = [(not x) or y for x, y in zip(a, b)]
            elif g.op is Op.IFF:
                out = [x == y for x, y in zip(a, b)]
            elif g.op is Op.UNTIL:
                out = _fix(n, trace, lambda i, nx: b[i] or (a[i] and nx), least=True)
            elif g.op is Op.STRONG_RELEASE:
                out = _fix(n, trace, lambda i, nx: b[i] and (a[i] or nx), least=True)
            elif g.op is Op.WEAK_UNTIL:
                out = _fix(n, trace, lambda i, nx: b[i] or (a[i] and nx), least=False)
            else:  # RELEASE
                out = _fix(n, trace, lambda i, nx: b[i] and (a[i] or nx), least=False)
        memo[g] = out
        return out

    return ev(f)[position]


def _fix(n: int, trace: Lasso, step, least: bool) -> list[bool]:
    """The least (greatest) solution of ``x[i] = step(i, x[succ(i)])`` on a lasso: start from
    all-false (all-true) and sweep backwards until nothing changes (at most n + 1 sweeps)."""
    x = [not least] * n
    for _ in range(n + 1):
        changed = False
        for i in range(n - 1, -1, -1):
            v = bool(step(i, x[trace.successor(i)]))
            if v != x[i]:
                x[i], changed = v, True
        if not changed:
            break
    return x


# --- all single-location lassos at once ------------------------------------------------------------
@dataclass(frozen=True)
class Alphabet:
    """The letters of single-location traces: in exactly one of ``locations`` or elsewhere (none),
    times every valuation of the environment inputs ``events``."""

    locations: tuple[str, ...]
    events: tuple[str, ...] = ()

    @classmethod
    def of(cls, *formulas: Formula, extra_locations: Iterable[str] = ()) -> Alphabet:
        """The alphabet of the props the formulas name (sorted, so it is canonical)."""
        locs = set(extra_locations)
        evs: set[str] = set()
        for f in formulas:
            for a in atoms(f):
                (evs if a.event else locs).add(a.name)
        clash = locs & evs
        if clash:
            raise ValueError(f"props {sorted(clash)} are both locations and environment inputs")
        return cls(tuple(sorted(locs)), tuple(sorted(evs)))

    @property
    def size(self) -> int:
        return (len(self.locations) + 1) << len(self.events)

    def letter(self, index: int) -> frozenset[str]:
        """Letter ``index``: location ``index >> len(events)`` (0 = elsewhere), events its low bits."""
        loc, bits = divmod(index, 1 << len(self.events))
        props = {e for k, e in enumerate(self.events) if bits >> k & 1}
        if loc:
            props.add(self.locations[loc - 1])
        return frozenset(props)


TRACE_BUDGET = 20_000_000


def default_bound(alphabet: Alphabet, budget: int = TRACE_BUDGET) -> int:
    """The longest lasso length ``N`` with ``N * s^N <= budget`` traces (``s`` = alphabet size):
    19 for one location, 12 for two, 10 for three, 9 for four, 8 for five (module docstring)."""
    s = alphabet.size
    if s == 1:
        return 1
    n = 1
    while (n + 1) * s ** (n + 1) <= budget:
        n += 1
    return n


class TraceSpace:
    """Every lasso of total length ``length`` over ``alphabet``: ``length`` loop starts times all
    ``s^length`` words, one bit per trace (``np.packbits``), so a formula's truth on all of them
    is a few thousand bitwise numpy operations."""

    def __init__(self, alphabet: Alphabet, length: int):
        if length < 1:
            raise ValueError("a lasso has at least one step")
        self.alphabet, self.length = alphabet, length
        s = alphabet.size
        self.n_words = s ** length
        words = np.arange(self.n_words, dtype=np.int64)
        n_ev = len(alphabet.events)
        self._atoms: dict[Atom, np.ndarray] = {}
        letters = np.empty((length, self.n_words), dtype=np.int64)
        for p in range(length):           # position p is digit p (most significant first)
            letters[p] = (words // s ** (length - 1 - p)) % s
        for j, name in enumerate(alphabet.locations, 1):
            self._atoms[Atom(name)] = np.packbits(letters >> n_ev == j, axis=1)
        for k, name in enumerate(alphabet.events):
            self._atoms[Atom(name, event=True)] = np.packbits((letters >> k) & 1 == 1, axis=1)
        self._ones = np.packbits(np.ones((length, self.n_words), dtype=bool), axis=1)
        self._zeros = np.zeros_like(self._ones)
        self._valid = np.packbits(np.ones(self.n_words, dtype=bool))

    @property
    def n_traces(self) -> int:
        return self.length * self.n_words

    def truth(self, f: Formula) -> np.ndarray:
        """Packed bits, one row per loop start: bit ``w`` of row ``l`` says whether ``f`` holds on
        word ``w`` looped back to position ``l``. Padding bits are zero."""
        missing = {a for a in atoms(f) if a not in self._atoms}
        if missing:
            raise ValueError(f"props {sorted(a.name for a in missing)} are not in the alphabet "
                             f"{self.alphabet}")
        rows = np.empty((self.length, self._valid.size), dtype=np.uint8)
        for loop in range(self.length):
            rows[loop] = self._eval(f, loop)[0] & self._valid
        return rows

    def lasso(self, loop: int, word: int) -> Lasso:
        """The lasso of bit ``word`` of row ``loop``."""
        s, n = self.alphabet.size, self.length
        letters = [self.alphabet.letter((word // s ** (n - 1 - p)) % s) for p in range(n)]
        return Lasso(tuple(letters[:loop]), tuple(letters[loop:]))

    def first_difference(self, a: np.ndarray, b: np.ndarray) -> Lasso | None:
        diff = np.unpackbits(a ^ b, axis=1, count=self.n_words)
        hits = np.argwhere(diff)
        if not hits.size:
            return None
        loop, word = hits[0]
        return self.lasso(int(loop), int(word))

    def _eval(self, f: Formula, loop: int) -> np.ndarray:
        """(length, bytes) packed truth of ``f`` at every position, for loop start ``loop``."""
        if isinstance(f, Atom):
            return self._atoms[f]
        if isinstance(f, Const):
            return self._ones if f.value else self._zeros
        if isinstance(f, Unary):
            a = self._eval(f.arg, loop)
            if f.op is Op.NOT:
                return ~a
            if f.op is Op.NEXT:
                out = np.empty_like(a)
                out[:-1] = a[1:]
                out[-1] = a[loop]
                return out
            if f.op is Op.EVENTUALLY:
                return self._fix(loop, lambda i, nx: a[i] | nx, least=True)
            return self._fix(loop, lambda i, nx: a[i] & nx, least=False)
        a = self._eval(f.left, loop)
        b = self._eval(f.right, loop)
        if f.op is Op.AND:
            return a & b
        if f.op is Op.OR:
            return a | b
        if f.op is Op.IMPLIES:
            return ~a | b
        if f.op is Op.IFF:
            return ~(a ^ b)
        if f.op is Op.UNTIL:
            return self._fix(loop, lambda i, nx: b[i] | (a[i] & nx), least=True)
        if f.op is Op.STRONG_RELEASE:
            return self._fix(loop, lambda i, nx: b[i] & (a[i] | nx), least=True)
        if f.op is Op.WEAK_UNTIL:
            return self._fix(loop, lambda i, nx: b[i] | (a[i] & nx), least=False)
        return self._fix(loop, lambda i, nx: b[i] & (a[i] | nx), least=False)   # RELEASE

    def _fix(self, loop: int, step, least: bool) -> np.ndarray:
        """``x[i] = step(i, x[succ i])``, least or greatest solution. Two backward sweeps are
        exact: after the first, ``x[loop]`` is right (its path covers the whole loop before
        coming back), so the second sweep computes every position from a right successor."""
        x = (self._zeros if least else self._ones).copy()
        n = self.length
        for _sweep in range(2):
            for i in range(n - 1, -1, -1):
                x[i] = step(i, x[i + 1] if i + 1 < n else x[loop])
        return x


@functools.lru_cache(maxsize=16)
def trace_space(alphabet: Alphabet, length: int) -> TraceSpace:
    """A cached :class:`TraceSpace` (building one costs as much as evaluating a formula)."""
    return TraceSpace(alphabet, length)


@dataclass(frozen=True)
class Verdict:
    """The outcome of :func:`equivalent`: a counterexample lasso when the formulas differ."""

    equivalent: bool
    bound: int
    alphabet: Alphabet
    counterexample: Lasso | None = None
    left_holds: bool | None = None   # on the counterexample

    def __bool__(self) -> bool:
        return self.equivalent


_TRUTHS: dict[tuple[Formula, Alphabet, int], np.ndarray] = {}
_TRUTHS_BYTES = [0]
TRUTH_CACHE_BYTES = 256 << 20
QUICK_BUDGET = 200_000


def truth_table(f: Formula, alphabet: Alphabet, length: int) -> np.ndarray:
    """:meth:`TraceSpace.truth`, cached per (formula, alphabet, length) up to 256 MiB."""
    key = (f, alphabet, length)
    hit = _TRUTHS.get(key)
    if hit is None:
        hit = trace_space(alphabet, length).truth(f)
        if _TRUTHS_BYTES[0] + hit.nbytes > TRUTH_CACHE_BYTES:
            _TRUTHS.clear()
            _TRUTHS_BYTES[0] = 0
        _TRUTHS[key] = hit
        _TRUTHS_BYTES[0] += hit.nbytes
    return hit


def canonical_pair(f: Formula, g: Formula) -> tuple[Formula, Formula, dict[str, str]]:
    """``f`` and ``g`` with their locations renamed ``l0, l1, ...`` in order of first appearance
    (``f`` first) and their conjunctions and disjunctions sorted (:func:`normalise`), so that
    the same comparison under another naming of the capsules hits the caches. Returns the
    renaming too (original -> canonical)."""
    order: dict[str, str] = {}
    for h in (f, g):
        for node in _preorder(h):
            if isinstance(node, Atom) and not node.event and node.name not in order:
                order[node.name] = f"l{len(order)}"
    return normalise(rename(f, order)), normalise(rename(g, order)), order


def normalise(f: Formula) -> Formula:
    """``f`` with every chain of ``&`` (of ``|``) flattened and its operands sorted: the same
    meaning (both are associative and commutative), one spelling for every order."""
    if isinstance(f, Unary):
        return Unary(f.op, normalise(f.arg))
    if not isinstance(f, Binary):
        return f
    if f.op in (Op.AND, Op.OR):
        flat: list[Formula] = []
        stack: list[Formula] = [f]
        while stack:
            h = stack.pop()
            if isinstance(h, Binary) and h.op is f.op:
                stack.extend((h.right, h.left))
            else:
                flat.append(normalise(h))
        flat = sorted(set(flat), key=to_prefix)
        return conj(*flat) if f.op is Op.AND else disj(*flat)
    return Binary(f.op, normalise(f.left), normalise(f.right))


def _preorder(f: Formula) -> Iterator[Formula]:
    stack = [f]
    while stack:
        h = stack.pop()
        yield h
        if isinstance(h, Unary):
            stack.append(h.arg)
        elif isinstance(h, Binary):
            stack.extend((h.right, h.left))


def equivalent(f: Formula, g: Formula, *, alphabet: Alphabet | None = None,
               bound: int | None = None) -> Verdict:
    """Whether ``f`` and ``g`` agree on every single-location lasso of length <= ``bound``
    (default :func:`default_bound`) over ``alphabet`` (default: the props they name).

    A cheap pass over short lassos runs first (almost every difference shows there). Without
    an ``alphabet``, the capsules are renamed canonically first (:func:`canonical_pair`), so
    the truth tables are shared by every naming; the counterexample then names the originals."""
    if f == g:
        return Verdict(True, bound or 0, alphabet or Alphabet.of(f))
    if alphabet is None:
        cf, cg, order = canonical_pair(f, g)
        v = equivalent(cf, cg, alphabet=Alphabet.of(cf, cg), bound=bound)
        back = {c: o for o, c in order.items()}
        cex = v.counterexample
        if cex is not None:
            cex = Lasso(tuple(frozenset(back.get(x, x) for x in s) for s in cex.prefix),
                        tuple(frozenset(back.get(x, x) for x in s) for s in cex.loop))
        return Verdict(v.equivalent, v.bound, Alphabet.of(f, g), cex, v.left_holds)
    bound = bound or default_bound(alphabet)
    lengths = [bound]
    quick = default_bound(alphabet, QUICK_BUDGET)
    if quick < bound:
        lengths.insert(0, quick)
    for n in lengths:
        ta, tb = truth_table(f, alphabet, n), truth_table(g, alphabet, n)
        if not np.array_equal(ta, tb):
            # the shortest counterexample reads best; shorter lengths are cheap to try
            cex = shortest_witness(f, g, alphabet=alphabet, bound=n)
            return Verdict(False, bound, alphabet, cex, holds(f, cex) if cex is not None else None)
    return Verdict(True, bound, alphabet)


def shortest_witness(f: Formula, g: Formula, *, alphabet: Alphabet | None = None,
                     bound: int | None = None) -> Lasso | None:
    """The shortest single-location lasso on which ``f`` and ``g`` differ (None: none up to the
    bound). Lengths are tried in turn; each covers all shorter lassos, so the first hit is minimal."""
    alphabet = alphabet or Alphabet.of(f, g)
    bound = bound or default_bound(alphabet)
    for n in range(1, bound + 1):
        ta, tb = truth_table(f, alphabet, n), truth_table(g, alphabet, n)
        if not np.array_equal(ta, tb):
            return trace_space(alphabet, n).first_difference(ta, tb)
    return None


# --- tasks -> LTL ------------------------------------------------------------------------------------
CREW_CALL_PROP = "crew_call"


def _seq(vs: Sequence[str]) -> Formula:
    out: Formula = eventually(Atom(vs[-1]))
    for v in reversed(vs[:-1]):
        out = eventually(conj(Atom(v), out))
    return out


def _event_prop(event: Any) -> Formula:
    kind = getattr(event.kind, "value", event.kind)
    caps = tuple(event.capsules)
    if kind == "visited":
        if len(caps) != 1:
            raise ValueError(f"a VISITED event names one capsule, got {caps}")
        return Atom(caps[0])
    if kind == "crew_call":
        return Atom(CREW_CALL_PROP + ("@" + "_".join(caps) if caps else ""), event=True)
    if kind == "hatch_closed":
        if len(caps) != 2:
            raise ValueError(f"a HATCH_CLOSED event names the two capsules of a hatch, got {caps}")
        a, b = sorted(caps)
        return Atom(f"hatch_closed({a},{b})", event=True)
    raise ValueError(f"unknown event kind {kind!r}")


def task_formula(task: Task) -> Formula:
    """The LTL of a :class:`dcg.tasks.Task`, field by field (the table in the module docstring).

    Read through the interface's field names and enum values only, so any object with them works.
    """
    order = getattr(task.order, "value", task.order)
    visits = tuple(task.visits)
    if task.patrol and visits:
        goal = (always(_seq(visits)) if order == "sequence" and len(visits) > 1
                else conj(*(always(eventually(Atom(v))) for v in visits)))
    elif visits:
        goal = _seq(visits) if order == "sequence" else conj(*(eventually(Atom(v)) for v in visits))
    else:
        goal = TRUE
    parts: list[Formula] = []
    parts += [always(neg(Atom(a))) for a in task.avoid]
    parts += [until(neg(Atom(a)), Atom(b)) for a, b in task.avoid_until]
    parts += [always(implies(Atom(a), nxt(always(neg(Atom(b)))))) for a, b in task.avoid_after]
    hatch_alternatives: list[Formula] = []
    for r in task.reactions:
        kind = getattr(r.event.kind, "value", r.event.kind)
        trigger = _event_prop(r.event)
        g = Atom(r.goal)
        if kind == "hatch_closed":
            parts.append(always(implies(trigger, eventually(always(g)))))
            hatch_alternatives.append(eventually(trigger))
        elif r.prompt:
            if kind != "visited":
                raise ValueError("a prompt reaction needs a VISITED event")
            parts.append(always(implies(trigger, nxt(g))))
        else:
            parts.append(always(implies(trigger, eventually(g))))
    if hatch_alternatives:
        goal = disj(*hatch_alternatives, goal)
    return conj(goal, *parts)


# --- the patterns: what GR(1) expresses and what Task captures -----------------------------------------
class GR1(str, Enum):
    """How a GR(1) specification over the capsule variables expresses a pattern."""

    NATIVE = "native"          # one-step safety (current/next) and G F liveness only
    MEMORY = "memory"          # plus a few monitor bits (visited / pending / phase flags)
    COUNTER = "counter"        # plus a counter of separate visits (log2(n+2) bits)


@dataclass(frozen=True)
class PatternReach:
    pattern: str
    formula: str                        # the shape, infix, for 2 props (or n visits of one)
    gr1: GR1
    task_field: str | None              # the Task field(s) that capture it; None: no field
    why: str = ""
    task_props: tuple[int, ...] = ()    # prop counts Task captures when only some are (else all)

    def captured(self, n_props: int) -> bool:
        if self.task_field is None:
            return False
        return not self.task_props or n_props in self.task_props


#: Every pattern of the dataset: all 15 are GR(1)-expressible once the specification may carry
#: monitor bits (each is recognised by a deterministic Buchi automaton, whose state becomes
#: system variables and whose accepting set a G F goal); Task captures nine of them, and the
#: "at least n times" pattern for n = 1 (F a, a plain visit).
PATTERNS: dict[str, PatternReach] = {p.pattern: p for p in (
    PatternReach("visit", "F a & F b ...", GR1.MEMORY, "visits (any order)",
                 "a visited-flag per capsule, G F over the conjunction"),
    PatternReach("sequenced_visit", "F (a & F (b & ...))", GR1.MEMORY, "visits, order=SEQUENCE",
                 "a phase counter over the capsules in order"),
    PatternReach("ordered_visit", "(!b U a) & (!c U b) & F c", GR1.MEMORY,
                 "visits SEQUENCE + avoid_until (b, a), (c, b), ...",
                 "phase bits; b forbidden until a's flag is set"),
    PatternReach("strictly_ordered_visit", "ordered & !a U (a U (!a U b))", GR1.MEMORY, None,
                 "each capsule entered once before the next (no re-entry of a after leaving it, until b): "
                 "a 'left a' bit per capsule in GR(1); Task has no 'do not re-enter' field"),
    PatternReach("patrolling", "G F a & G F b ...", GR1.NATIVE, "visits + patrol"),
    PatternReach("global_avoidance", "G !a & G !b ...", GR1.NATIVE, "avoid"),
    PatternReach("past_avoidance", "!a U b", GR1.MEMORY, "avoid_until (a, b)",
                 "a b-visited bit; a forbidden until it is set, then G F (flag)"),
    PatternReach("future_avoidance", "G (a -> X G !b)", GR1.MEMORY, "avoid_after (a, b)",
                 "an a-visited bit; b forbidden once it is set"),
    PatternReach("upper_restricted_avoidance", "!(visited a n+1 times)", GR1.COUNTER, None,
                 "'at most n times' needs a counter of separate visits (n+1 states); Task cannot count"),
    PatternReach("lower_restricted_avoidance", "F (a & a U (!a & !a U F a)) ...", GR1.COUNTER,
                 "visits (1 prop: F a)",
                 "'at least n times' needs a counter for n >= 2; n = 1 is F a, a plain visit",
                 task_props=(1,)),
    PatternReach("exact_restricted_avoidance", "a M (...): exactly n separate visits", GR1.COUNTER, None,
                 "'exactly n times' needs a counter (n+2 states; 'exactly once' a visited and a "
                 "left bit); Task cannot count"),
    PatternReach("delayed_reaction", "G (a -> F b)", GR1.MEMORY, "reactions: VISITED(a) -> b",
                 "a pending bit set by a, cleared by b, G F !pending"),
    PatternReach("prompt_reaction", "G (a -> X b)", GR1.NATIVE, "reactions: VISITED(a) -> b, prompt",
                 "one-step safety a -> b'"),
    PatternReach("bound_delay", "G (a <-> X b)", GR1.NATIVE, None,
                 "an 'iff' over the next step: besides a -> X b (a prompt reaction) it forbids entering b "
                 "except straight from a (b' -> a); one-step safety in GR(1), but Task has no field for "
                 "the converse"),
    PatternReach("wait", "a U b", GR1.MEMORY, None,
                 "'stay in a until b': the robot must stay put (a safety with a b-visited bit, plus F b); "
                 "Task has avoid_until (!a U b) but no 'stay in a until' field"),
)}


def pattern_reach(pattern: str) -> PatternReach:
    try:
        return PATTERNS[pattern]
    except KeyError:
        raise Lang2LTLError(f"unknown Lang2LTL pattern {pattern!r}; known: {', '.join(PATTERNS)}") from None


# --- formulas -> tasks ---------------------------------------------------------------------------------
@dataclass
class _Fields:
    visits_any: list[str] = field(default_factory=list)
    sequences: list[tuple[str, ...]] = field(default_factory=list)
    patrol: list[str] = field(default_factory=list)
    avoid: list[str] = field(default_factory=list)
    avoid_until: list[tuple[str, str]] = field(default_factory=list)
    avoid_after: list[tuple[str, str]] = field(default_factory=list)
    reactions: list[tuple[str, str, bool]] = field(default_factory=list)


def _conjuncts(f: Formula) -> list[Formula]:
    if isinstance(f, Binary) and f.op is Op.AND:
        return _conjuncts(f.left) + _conjuncts(f.right)
    return [f]


def _loc(f: Formula) -> TypeGuard[Atom]:
    """A location atom (named, not an event)."""
    return isinstance(f, Atom) and not f.event and bool(f.name)


def _sequence(f: Formula) -> tuple[str, ...] | None:
    """``F (a & F (b & F c))`` -> (a, b, c); ``F a`` -> (a,)."""
    if not (isinstance(f, Unary) and f.op is Op.EVENTUALLY):
        return None
    if _loc(f.arg):
        return (f.arg.name,)
    if isinstance(f.arg, Binary) and f.arg.op is Op.AND and _loc(f.arg.left):
        rest = _sequence(f.arg.right)
        return None if rest is None else (f.arg.left.name, *rest)
    return None


def _match(c: Formula, out: _Fields) -> bool:
    """Record conjunct ``c`` as a Task field; False when no field has its shape."""
    seq = _sequence(c)
    if seq is not None:
        (out.visits_any.append(seq[0]) if len(seq) == 1 else out.sequences.append(seq))
        return True
    if isinstance(c, Unary) and c.op is Op.ALWAYS:
        g = c.arg
        if isinstance(g, Unary) and g.op is Op.EVENTUALLY and _loc(g.arg):
            out.patrol.append(g.arg.name)
            return True
        if isinstance(g, Unary) and g.op is Op.NOT and _loc(g.arg):
            out.avoid.append(g.arg.name)
            return True
        if isinstance(g, Binary) and g.op is Op.IMPLIES and _loc(g.left):
            a, r = g.left.name, g.right
            if isinstance(r, Unary) and r.op in (Op.EVENTUALLY, Op.NEXT) and _loc(r.arg):
                out.reactions.append((a, r.arg.name, r.op is Op.NEXT))
                return True
            if (isinstance(r, Unary) and r.op is Op.NEXT and isinstance(r.arg, Unary) and r.arg.op is Op.ALWAYS
                    and isinstance(r.arg.arg, Unary) and r.arg.arg.op is Op.NOT and _loc(r.arg.arg.arg)):
                out.avoid_after.append((a, r.arg.arg.arg.name))
                return True
        return False
    if (isinstance(c, Binary) and c.op is Op.UNTIL and isinstance(c.left, Unary) and c.left.op is Op.NOT
            and _loc(c.left.arg) and _loc(c.right)):
        out.avoid_until.append((c.left.arg.name, c.right.name))
        return True
    return False


def _chain(pairs: Sequence[tuple[str, str]], last: str) -> tuple[str, ...] | None:
    """The order ``x1 .. xk last`` of avoid_until pairs (x2, x1), (x3, x2), ... ending at ``last``."""
    before = {a: b for a, b in pairs}          # a not entered until b: b comes before a
    if len(before) != len(pairs):
        return None
    order = [last]
    while order[0] in before and len(order) <= len(pairs):
        order.insert(0, before[order[0]])
    return tuple(order) if len(order) == len(pairs) + 1 else None


def formula_task(f: Formula) -> Task | None:
    """The :class:`dcg.tasks.Task` whose translation means ``f`` (None: no Task does).

    Conjuncts are matched to fields by shape; an ordered visit ``(!b U a) & (!c U b) & F c``
    becomes the sequence a, b, c with its avoid_until pairs. The result is kept only if
    :func:`task_formula` of it is :func:`equivalent` to ``f``.
    """
    from dcg.tasks import Event, EventKind, Order, Reaction, TaskError, make_task

    fields = _Fields()
    if not all(_match(c, fields) for c in _conjuncts(f)):
        return None
    if fields.patrol and (fields.visits_any or fields.sequences):
        return None
    if len(fields.sequences) > 1 or (fields.sequences and fields.visits_any):
        return None
    visits: tuple[str, ...] = tuple(fields.patrol) or tuple(fields.visits_any)
    order = Order.ANY
    if fields.sequences:
        visits, order = fields.sequences[0], Order.SEQUENCE
    elif fields.avoid_until and len(fields.visits_any) == 1:
        chain = _chain(fields.avoid_until, fields.visits_any[0])
        if chain is not None:                  # ordered visit: the sequence the pairs spell
            visits, order = chain, Order.SEQUENCE
    try:
        task = make_task(visits, order, fields.avoid, fields.avoid_until, fields.avoid_after,
                         bool(fields.patrol),
                         [Reaction(Event(EventKind.VISITED, (a,)), g, prompt) for a, g, prompt in fields.reactions])
    except TaskError:
        return None
    return task if equivalent(f, task_formula(task)) else None


def rename_task(task: Task, mapping: Mapping[str, str]) -> Task:
    """``task`` with its capsules renamed (``{"a": "jem"}``), made canonical again
    (:func:`dcg.tasks.make_task`); the meaning is renamed with it, so no check is needed."""
    from dcg.tasks import Event, Reaction, make_task

    def m(c: str) -> str:
        return mapping.get(c, c)

    return make_task(tuple(map(m, task.visits)), task.order, tuple(map(m, task.avoid)),
                     [(m(x), m(y)) for x, y in task.avoid_until], [(m(x), m(y)) for x, y in task.avoid_after],
                     task.patrol, [Reaction(Event(r.event.kind, tuple(map(m, r.event.capsules))), m(r.goal), r.prompt)
                                   for r in task.reactions])


def task_neighbours(task: Task, extra: str = "x") -> list[Task]:
    """Tasks one edit away from ``task``: the other order, a reversed or shortened visit list, one
    more capsule (``extra``), a field dropped, a pair swapped, a prompt flag or patrol toggled,
    an avoidance of another kind. What a grounder that almost understood would produce; the
    witness survey (module docstring) measures how long a lasso tells them apart."""
    from dataclasses import replace

    from dcg.tasks import Order

    out: list = []
    v = tuple(task.visits)
    if len(v) > 1:
        out.append(replace(task, order=Order.ANY if task.order == Order.SEQUENCE else Order.SEQUENCE))
        out.append(replace(task, visits=v[::-1]))
        out += [replace(task, visits=v[:i] + v[i + 1:]) for i in range(len(v))]
        out += [replace(task, visits=v[:i] + (v[i + 1], v[i]) + v[i + 2:]) for i in range(len(v) - 1)]
    if v:
        out.append(replace(task, visits=v + (extra,)))
        out.append(replace(task, patrol=not task.patrol))
    for name in ("avoid", "avoid_until", "avoid_after", "reactions"):
        items = tuple(getattr(task, name))
        for i in range(len(items)):
            dropped: dict[str, Any] = {name: items[:i] + items[i + 1:]}
            out.append(replace(task, **dropped))
    for i, (a, b) in enumerate(task.avoid_until):
        out.append(replace(task, avoid_until=task.avoid_until[:i] + ((b, a),) + task.avoid_until[i + 1:]))
        out.append(replace(task, avoid_until=task.avoid_until[:i] + task.avoid_until[i + 1:],
                           avoid_after=tuple(task.avoid_after) + ((a, b),)))
    for i, (a, b) in enumerate(task.avoid_after):
        out.append(replace(task, avoid_after=task.avoid_after[:i] + ((b, a),) + task.avoid_after[i + 1:]))
        out.append(replace(task, avoid_after=task.avoid_after[:i] + task.avoid_after[i + 1:],
                           avoid_until=tuple(task.avoid_until) + ((a, b),)))
    for i, r in enumerate(task.reactions):
        rest = task.reactions[:i] + task.reactions[i + 1:]
        out.append(replace(task, reactions=rest + (replace(r, prompt=not r.prompt),)))
        if r.event.capsules:
            swapped = replace(r, event=replace(r.event, capsules=(r.goal,)), goal=r.event.capsules[0])
            out.append(replace(task, reactions=rest + (swapped,)))
    if task.avoid:
        out.append(replace(task, avoid=tuple(task.avoid) + (extra,)))
    return [t for t in out if t != task]


def task_meaning(task: Task) -> str:
    """A Task in the task meaning notation (dcg/meanings.py): clauses joined by ``" ; "``
    (:attr:`dcg.tasks.Task.text` where the task has it, so there is one spelling).

    A single visit and nothing else is ``navigate X`` (it grounds to ``action(navigate,X)``)."""
    text = getattr(task, "text", None)
    if isinstance(text, str):
        return text
    order = getattr(task.order, "value", task.order)
    clauses: list[str] = []
    only_visit = (len(task.visits) == 1 and not (task.avoid or task.avoid_until or task.avoid_after
                                                 or task.patrol or task.reactions))
    if only_visit:
        return f"navigate {task.visits[0]}"
    if task.visits:
        head = "patrol" if task.patrol else ("sequence" if order == "sequence" else "visit")
        clauses.append(" ".join((head, *task.visits)))
    if task.avoid:
        clauses.append(" ".join(("avoid", *task.avoid)))
    clauses += [f"avoid_until {a} {b}" for a, b in task.avoid_until]
    clauses += [f"avoid_after {a} {b}" for a, b in task.avoid_after]
    for r in task.reactions:
        kind = getattr(r.event.kind, "value", r.event.kind)
        caps = " ".join(r.event.capsules)
        if kind == "visited":
            clauses.append(f"on {'visit_next' if r.prompt else 'visit'} {caps} {r.goal}")
        else:
            clauses.append(" ".join(x for x in ("on", kind, caps, r.goal) if x))
    return " ; ".join(clauses)


# --- the CSV ---------------------------------------------------------------------------------------
COLUMNS = ("pattern_type", "props", "utterance", "ltl_formula")


@dataclass(frozen=True)
class Lang2LTLRow:
    """One utterance of the dataset, its formula parsed."""

    line: int
    pattern: str
    props: tuple[str, ...]       # as the row lists them (the counting patterns repeat one prop)
    utterance: str
    formula: Formula
    formula_text: str

    @property
    def n_props(self) -> int:
        """How many props the pattern is instantiated with (visits counted for one repeated prop)."""
        return len(self.props)

    @property
    def locations(self) -> tuple[str, ...]:
        """The distinct props, in order of appearance."""
        return tuple(dict.fromkeys(self.props))

    @property
    def reach(self) -> PatternReach:
        return PATTERNS[self.pattern]

    @property
    def in_task_reach(self) -> bool:
        return self.reach.captured(self.n_props)


def load_lang2ltl(path: str | Path) -> list[Lang2LTLRow]:
    """Read a Lang2LTL symbolic CSV (columns ``pattern_type, props, utterance, ltl_formula``).

    Every problem raises :class:`Lang2LTLError` naming ``file:line``: a missing column, a
    props cell that is not a list of names, an unknown pattern, a formula that does not
    parse or names a prop the row does not list.
    """
    p = Path(path)
    if not p.is_file():
        raise Lang2LTLError(f"{p}: no such Lang2LTL CSV (the dataset's symbolic_batch12_noperm.csv)")
    rows: list[Lang2LTLRow] = []
    with p.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise Lang2LTLError(f"{p}: empty file, expected a header {','.join(COLUMNS)}") from None
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise Lang2LTLError(f"{p}:1: missing column(s) {missing}; the header must name {', '.join(COLUMNS)}")
        idx = {c: header.index(c) for c in COLUMNS}
        for rec in reader:
            line = reader.line_num
            where = f"{p}:{line}"
            if not any(x.strip() for x in rec):
                continue
            if len(rec) != len(header):
                raise Lang2LTLError(f"{where}: {len(rec)} fields, the header has {len(header)} "
                                    "(quote a field that holds a comma)")
            pattern, props_text, utt, text = (rec[idx[c]].strip() for c in COLUMNS)
            if pattern not in PATTERNS:
                raise Lang2LTLError(f"{where}: unknown pattern_type {pattern!r}; known: {', '.join(PATTERNS)}")
            try:
                props = ast.literal_eval(props_text)
            except (ValueError, SyntaxError):
                props = None
            if (not isinstance(props, list) or not props
                    or not all(isinstance(x, str) and _valid_prop(x) for x in props)):
                raise Lang2LTLError(f"{where}: props {props_text!r} is not a list of prop names such as ['a', 'b']")
            if not utt:
                raise Lang2LTLError(f"{where}: empty utterance")
            try:
                formula = parse_prefix(text)
            except LTLSyntaxError as e:
                raise Lang2LTLError(f"{where}: {e}") from None
            named = {a.name for a in atoms(formula)}
            if not named <= set(props):
                raise Lang2LTLError(f"{where}: the formula names {sorted(named - set(props))}, "
                                    f"which the row's props {props} do not list")
            rows.append(Lang2LTLRow(line, pattern, tuple(props), utt, formula, text))
    if not rows:
        raise Lang2LTLError(f"{p}: no rows")
    return rows


def format_rate(k: int, n: int) -> str:
    """``k/n = 0.912 [0.85, 0.95]`` with the 95% Wilson interval; ``-`` for n = 0."""
    from .metrics import wilson

    if n == 0:
        return "-"
    w = wilson(k, n)
    return f"{k}/{n} = {w.value:.3f} [{w.low:.3f}, {w.high:.3f}]"


# --- scoring a grounding ----------------------------------------------------------------------------
class Outcome(str, Enum):
    """What the robot would do with a Lang2LTL utterance."""

    RIGHT = "right"                      # a task that means the row's formula
    NOT_UNDERSTOOD = "not_understood"    # no task (and nothing else acted on)
    ACTED_WRONGLY = "acted_wrongly"      # a different task, or another action or fact


def grounded_task(root: Sequence[Any], kind: Any, world: Any) -> Task | None:
    """The task a root grounding set asks for: :func:`dcg.tasks.task_of` for a task root, the
    single ``action(navigate,c)`` as ``Task(visits=(c,))``; None for anything else (or a task
    root that :class:`dcg.tasks.TaskError` rejects)."""
    from dcg.tasks import TaskError, make_task, task_of

    kind = getattr(kind, "value", kind)
    if kind == "task":
        try:
            return task_of(root, world)
        except TaskError:
            return None
    if kind == "action" and len(root) == 1 and root[0].cls == "action" and root[0].args[0] == "navigate":
        return make_task((str(root[0].args[1]),))
    return None


def score(task: Task | None, acted: bool, formula: Formula) -> tuple[Outcome, Verdict | None]:
    """Right when ``task``'s LTL is :func:`equivalent` to ``formula``; not understood when there
    is no task and nothing was acted on; acted on wrongly otherwise."""
    if task is None:
        return (Outcome.ACTED_WRONGLY if acted else Outcome.NOT_UNDERSTOOD), None
    v = equivalent(formula, task_formula(task))    # the row's formula first: its naming is canonical
    return (Outcome.RIGHT if v.equivalent else Outcome.ACTED_WRONGLY), v
