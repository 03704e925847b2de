"""A small formula tree for GR(1) specs, printed as slugs prefix text or ``.structuredslugs`` infix.

Nodes are plain tuples (cheap to build, hashable, acyclic)::

    ("v", name)                    a proposition (``name'`` when primed)
    ("k", bool)                    TRUE / FALSE
    ("!", f)  ("&", fs)  ("|", fs)  ("->", a, b)
    ("=c", var, primed, value)     integer variable equals a constant (binary encoding)
    ("=v", a, pa, b, pb)           two integer variables are equal
    ("<c", var, primed, bound)     integer variable below a bound

:class:`Conjunct` is one line of a spec section: GR(1) sections are
conjunctions (safety) or lists of justice conditions (liveness).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

#: Up to this many variables "exactly one" is written pairwise (readable);
#: above it as a divide-and-conquer formula of size O(n log n).
PAIRWISE_LIMIT = 4

#: Up to this many capsules the one-hot move-completion assumption is written as the flat
#: disjunction OR_c (go_c & in_c'); above, as the equivalent if-then-else chain.
FLAT_LIVENESS_LIMIT = 8

#: Formulas nested deeper than this are written to ``.structuredslugs`` in prefix form,
#: which slugs' compiler copies unchanged (its recursive tree walk would exceed Python's
#: recursion limit on deep infix formulas).
STRUCTURED_DEPTH_LIMIT = 24

#: A formula node (see the module docstring): a tag and its operands (names, constants, nodes).
Node = tuple[Any, ...]

SECTIONS = ("env_init", "sys_init", "env_trans", "sys_trans", "env_liveness", "sys_liveness")


@dataclass(frozen=True)
class IntVar:
    """An integer variable of the binary encoding and its little-endian bits."""

    name: str
    maximum: int          # declared range 0...maximum
    bits: tuple[str, ...]
    size: int             # number of legal values (capsules): 0...size-1

    @classmethod
    def make(cls, name: str, size: int) -> IntVar:
        maximum = max(size - 1, 1)
        n = max(1, math.ceil(math.log2(maximum + 1)))
        bits = tuple(f"{name}@0.0.{maximum}" if k == 0 else f"{name}@{k}" for k in range(n))
        return cls(name, maximum, bits, size)

    @property
    def needs_range(self) -> bool:
        return (1 << len(self.bits)) != self.size

    @property
    def compiler_adds_range(self) -> bool:
        """slugs' compiler adds ``x < max+1`` itself unless ``max+1`` is a power of two."""
        return (1 << len(self.bits)) != self.maximum + 1

    def assignment(self, value: int) -> dict[str, bool]:
        """The bits of ``value`` (little-endian)."""
        return {b: bool(value >> k & 1) for k, b in enumerate(self.bits)}

    def value(self, bits: Mapping[str, bool] | Iterable[tuple[str, bool]]) -> int:
        """The integer the true bits encode."""
        on = dict(bits)
        return sum(1 << k for k, b in enumerate(self.bits) if on.get(b))


@dataclass(frozen=True)
class Conjunct:
    """One formula of a spec section: its section, the tree, a comment."""

    section: str
    node: Node
    comment: str = ""
    structured: bool = True     # False: slugs' compiler adds it from the integer declaration
    deep: bool = False          # nested too deeply for infix: written in prefix form

    def __post_init__(self) -> None:
        if self.section not in SECTIONS:
            raise ValueError(f"unknown spec section {self.section!r}; use one of {', '.join(SECTIONS)}")


def V(name: str, primed: bool = False) -> Node:
    return ("v", name + "'" if primed else name)


TRUE: Node = ("k", True)
FALSE: Node = ("k", False)


def Not(f: Node) -> Node:
    if f[0] == "k":
        return ("k", not f[1])
    return ("!", f)


def _flat(kind: str, fs: Iterable[Node]) -> list[Node]:
    out: list[Node] = []
    for f in fs:
        if f[0] == kind:
            out.extend(f[1])
        else:
            out.append(f)
    return out


def _junction(kind: str, unit: Node, zero: Node, fs: Iterable[Node]) -> Node:
    """``fs`` joined by ``kind`` (``&`` or ``|``), nested ones flattened: the operator's ``unit``
    (TRUE for ``&``) left out, its ``zero`` (FALSE for ``&``) absorbing the rest, a single operand
    returned as it is and none giving ``unit``."""
    items = [f for f in _flat(kind, fs) if f != unit]
    if any(f == zero for f in items):
        return zero
    if not items:
        return unit
    return items[0] if len(items) == 1 else (kind, tuple(items))


def And(*fs: Node) -> Node:
    return _junction("&", TRUE, FALSE, fs)


def Or(*fs: Node) -> Node:
    return _junction("|", FALSE, TRUE, fs)


def Implies(a: Node, b: Node) -> Node:
    return ("->", a, b)


def Iff(a: Node, b: Node) -> Node:
    return And(Implies(a, b), Implies(b, a))


def at_most_one(vs: Sequence[Node]) -> Node:
    """Pairwise for few variables, else (none(L) | none(R)) & amo(L) & amo(R): O(n log n)."""
    n = len(vs)
    if n <= 1:
        return TRUE
    if n <= PAIRWISE_LIMIT:
        return And(*(Not(And(vs[i], vs[j])) for i in range(n) for j in range(i + 1, n)))
    left, right = vs[: n // 2], vs[n // 2:]
    none_left = And(*(Not(v) for v in left))
    none_right = And(*(Not(v) for v in right))
    return And(Or(none_left, none_right), at_most_one(left), at_most_one(right))


def exactly_one(vs: Sequence[Node]) -> Node:
    return And(Or(*vs), at_most_one(vs))


def completed_move(sensed_next: Sequence[Node], commanded: Sequence[Node]) -> Node:
    """``OR_c (go_c & in_c')``, as an if-then-else chain for many capsules.

    The BDD variable order puts every input (``in_c``, ``in_c'``) before every
    output (``go_c``), so the flat disjunction, which must remember *which*
    ``in_c'`` are true, has 2^N nodes. Given that exactly one ``in_c'`` holds
    (an environment safety assumption), it equals "if in_1' then go_1 else if
    in_2' then go_2 ... else false", whose BDD has O(N) nodes.
    """
    n = len(sensed_next)
    if n <= FLAT_LIVENESS_LIMIT:
        return Or(*(And(g, s) for s, g in zip(sensed_next, commanded)))
    node = And(sensed_next[-1], commanded[-1])
    for s, g in zip(reversed(sensed_next[:-1]), reversed(commanded[:-1])):
        node = Or(And(s, g), And(Not(s), node))
    return node


def depth(f: Node) -> int:
    """Nesting depth of ``f`` (iterative)."""
    best = 0
    stack = [(f, 1)]
    while stack:
        g, d = stack.pop()
        best = max(best, d)
        kind = g[0]
        if kind == "!":
            stack.append((g[1], d + 1))
        elif kind in ("&", "|"):
            stack.extend((h, d + 1) for h in g[1])
        elif kind == "->":
            stack.extend(((g[1], d + 1), (g[2], d + 1)))
    return best


def _bit(var: IntVar, k: int, primed: bool) -> str:
    return var.bits[k] + ("'" if primed else "")


def prefix(f: Node) -> str:
    """slugs prefix (Polish) text of ``f``."""
    out: list[str] = []
    _prefix(f, out)
    return " ".join(out)


def _prefix(root: Node, out: list[str]) -> None:
    """Prefix tokens of ``root`` (iterative: the if-then-else chains are N levels deep)."""
    stack: list[Node] = [root]
    push = stack.append
    emit = out.append
    while stack:
        f = stack.pop()
        kind = f[0]
        if kind == "v":
            emit(f[1])
        elif kind == "k":
            emit("1" if f[1] else "0")
        elif kind == "!":
            emit("!")
            push(f[1])
        elif kind in ("&", "|"):
            out.extend(kind * (len(f[1]) - 1))
            stack.extend(reversed(f[1]))
        elif kind == "->":
            out.extend(("|", "!"))
            push(f[2])
            push(f[1])
        elif kind == "=c":
            _, var, primed, value = f
            push(And(*((V(_bit(var, k, primed)) if value >> k & 1 else Not(V(_bit(var, k, primed))))
                       for k in range(len(var.bits)))))
        elif kind == "=v":
            _, a, pa, b, pb = f
            n = len(a.bits)
            out.extend("&" * (n - 1))
            for k in range(n):   # a <-> b as | & a b & ! a ! b (no '^': every slugs version reads it)
                x, y = _bit(a, k, pa), _bit(b, k, pb)
                out.extend(("|", "&", x, y, "&", "!", x, "!", y))
        elif kind == "<c":
            _, var, primed, bound = f
            # MSB first: bound bit 1 -> (!b | rest); bound bit 0 -> (!b & rest); base: 0 (strict)
            toks = ["0"]
            for k in range(len(var.bits)):
                toks = (["|", "!"] if bound >> k & 1 else ["&", "!"]) + [_bit(var, k, primed)] + toks
            out.extend(toks)
        else:  # pragma: no cover
            raise ValueError(f"unknown formula node {kind!r}")


_PREC = {"v": 9, "k": 9, "=c": 9, "=v": 9, "<c": 9, "!": 8, "&": 4, "|": 3, "->": 1}


def infix(f: Node) -> str:
    """slugs ``.structuredslugs`` (infix) text of ``f``."""
    kind = f[0]
    if kind == "v":
        return str(f[1])
    if kind == "k":
        return "TRUE" if f[1] else "FALSE"
    if kind == "=c":
        _, var, primed, value = f
        return f"{var.name}{chr(39) if primed else ''} = {value}"
    if kind == "=v":
        _, a, pa, b, pb = f
        return f"{a.name}{chr(39) if pa else ''} = {b.name}{chr(39) if pb else ''}"
    if kind == "<c":
        _, var, primed, bound = f
        return f"{var.name}{chr(39) if primed else ''} < {bound}"
    if kind == "!":
        g = f[1]
        if g[0] == "=c":   # comparisons cannot be bracketed; write !=
            _, var, primed, value = g
            return f"{var.name}{chr(39) if primed else ''} != {value}"
        return "!" + _wrap(g, 8)
    if kind in ("&", "|"):
        p = _PREC[kind]
        return f" {kind} ".join(_wrap(g, p + (1 if i else 0)) for i, g in enumerate(f[1]))
    if kind == "->":
        # A comparison before '->' is bracketed: "0 ->" would read as a subtraction to an
        # LR(1) parser (slugs' grammar has '-' for both).
        left = f[1]
        lhs = f"({infix(left)})" if left[0] not in ("v", "k", "!") or left[0] == "!" and \
            left[1][0] not in ("v", "k") else _wrap(left, 2)
        return f"{lhs} -> {_wrap(f[2], 2)}"
    raise ValueError(f"unknown formula node {kind!r}")  # pragma: no cover


def _wrap(f: Node, prec: int) -> str:
    s = infix(f)
    return s if _PREC[f[0]] >= prec else f"({s})"
