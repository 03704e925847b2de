"""Boolean formulas in slugs' prefix (Polish) notation.

Grammar of one formula line (tokens separated by white space)::

    f ::= "1" | "0" | VAR | VAR' | "!" f | "&" f f | "|" f f | "^" f f
        | "$" N f_0 ... f_{N-1}        (memory: value is f_{N-1})
        | "?" i                        (recall f_i of the innermost "$")

A parsed :class:`Formula` keeps its tokens (so it prints back verbatim) and a
*postfix program* for a small stack machine, so that evaluating a formula --
into a BDD, into infix text or into a truth value -- never recurses (compiled
integer formulas are thousands of tokens deep).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Final, Generic, Literal, ParamSpec, TypeAlias, TypeVar

T = TypeVar("T")
_P = ParamSpec("_P")

#: Instruction codes of the postfix program (each its own literal type, so that an instruction's
#: code tells the type checker what its operand is).
VAR: Final = 0
CONST: Final = 1
NOT: Final = 2
AND: Final = 3
OR: Final = 4
XOR: Final = 5
MEM_BEGIN: Final = 6
STORE: Final = 7
MEM_END: Final = 8
RECALL: Final = 9

_Operator: TypeAlias = Literal[2, 3, 4, 5]            # NOT AND OR XOR
#: One instruction: ``(VAR, name)``, ``(CONST, value)``, ``(RECALL, index)`` or a bare code.
Instruction: TypeAlias = (tuple[Literal[0], str] | tuple[Literal[1], bool] | tuple[Literal[9], int]
                          | tuple[Literal[2, 3, 4, 5, 6, 7, 8]])
Program: TypeAlias = tuple[Instruction, ...]

_BINARY: dict[str, _Operator] = {"&": AND, "|": OR, "^": XOR}


@dataclass
class _Frame:
    """An operator still waiting for operands while parsing (``$`` counts the elements it stored)."""

    kind: Literal[2, 3, 4, 5, 6]                        # an operator or MEM_BEGIN
    remaining: int
    stored: int = 0


class FormulaSyntaxError(ValueError):
    """A prefix formula that is not well formed; ``token`` is the offending token, if any."""

    def __init__(self, message: str, token: str | None = None):
        super().__init__(message)
        self.token = token


@dataclass(frozen=True)
class Formula:
    """A parsed prefix formula: its text, postfix program and the variables it names."""

    text: str
    program: Program
    variables: frozenset[str]

    def evaluate(self, algebra: Algebra[T]) -> T:
        """Fold the formula bottom-up with the operations of ``algebra``."""
        return run(self.program, algebra)

    def __str__(self) -> str:
        return self.text


@dataclass(frozen=True)
class Algebra(Generic[T]):
    """The operations a formula is folded with (BDDs, text, truth values, ...)."""

    var: Callable[[str], T]
    const: Callable[[bool], T]
    neg: Callable[[T], T]
    conj: Callable[[T, T], T]
    disj: Callable[[T, T], T]
    xor: Callable[[T, T], T]


def run(program: Program, a: Algebra[T]) -> T:
    """Execute a postfix ``program`` on a value stack (and a stack of memories for ``$``)."""
    stack: list[T] = []
    memories: list[list[T]] = []
    push = stack.append
    pop = stack.pop
    for ins in program:
        # ins[0] compared each time (not once into a local): that is what narrows ins to its operand
        if ins[0] == VAR:
            push(a.var(ins[1]))
        elif ins[0] == NOT:
            push(a.neg(pop()))
        elif ins[0] == AND:
            r = pop()
            push(a.conj(pop(), r))
        elif ins[0] == OR:
            r = pop()
            push(a.disj(pop(), r))
        elif ins[0] == XOR:
            r = pop()
            push(a.xor(pop(), r))
        elif ins[0] == CONST:
            push(a.const(ins[1]))
        elif ins[0] == RECALL:
            push(memories[-1][ins[1]])
        elif ins[0] == STORE:
            memories[-1].append(pop())
        elif ins[0] == MEM_BEGIN:
            memories.append([])
        elif ins[0] == MEM_END:
            push(memories.pop()[-1])
    assert len(stack) == 1 and not memories
    return stack[0]


@functools.lru_cache(maxsize=8192)
def parse_prefix(text: str) -> Formula:
    """Parse one line of slugs prefix notation.

    Raises :class:`FormulaSyntaxError` for a premature end of line, stray
    tokens after a complete formula, bad memory counts or recalls.
    """
    tokens = text.split()
    if not tokens:
        raise FormulaSyntaxError("empty formula")
    program: list[Instruction] = []
    emit = program.append
    frames: list[_Frame] = []
    variables: set[str] = set()
    pos = 0
    n = len(tokens)
    done = False
    while pos < n:
        if done:
            raise FormulaSyntaxError(
                f"there are stray characters after the formula: '{' '.join(tokens[pos:])}'",
                tokens[pos])
        tok = tokens[pos]
        pos += 1
        value_complete = False
        if tok in _BINARY:
            frames.append(_Frame(_BINARY[tok], 2))
        elif tok == "!":
            frames.append(_Frame(NOT, 1))
        elif tok == "1" or tok == "0":
            emit((CONST, tok == "1"))
            value_complete = True
        elif tok == "$":
            if pos >= n:
                raise FormulaSyntaxError("expected number of memory elements after '$'", tok)
            count = tokens[pos]
            pos += 1
            if not count.isdigit() or int(count) == 0:
                raise FormulaSyntaxError(
                    f"expected a positive number of memory elements after '$', found '{count}'", count)
            emit((MEM_BEGIN,))
            frames.append(_Frame(MEM_BEGIN, int(count)))
        elif tok == "?":
            if pos >= n:
                raise FormulaSyntaxError("expected number after memory recall operator '?'", tok)
            idx = tokens[pos]
            pos += 1
            if not idx.isdigit():
                raise FormulaSyntaxError(
                    f"expected number after memory recall operator '?', found '{idx}'", idx)
            mem = next((f for f in reversed(frames) if f.kind == MEM_BEGIN), None)
            if mem is None:
                raise FormulaSyntaxError(f"memory recall '? {idx}' outside of a '$' memory", idx)
            if int(idx) >= mem.stored:
                raise FormulaSyntaxError(
                    f"trying to recall memory element {idx} that has not been stored (yet)", idx)
            emit((RECALL, int(idx)))
            value_complete = True
        else:
            if any(c in tok for c in "()[]&|!^$?") or tok[0].isdigit():
                raise FormulaSyntaxError(f"malformed token '{tok}'", tok)
            emit((VAR, tok))
            variables.add(tok)
            value_complete = True
        while value_complete:
            if not frames:
                done = True
                break
            top = frames[-1]
            if top.kind == MEM_BEGIN:
                emit((STORE,))
                top.stored += 1
            top.remaining -= 1
            if top.remaining > 0:
                break
            frames.pop()
            emit((MEM_END,) if top.kind == MEM_BEGIN else (top.kind,))
    if not done:
        raise FormulaSyntaxError("premature end of line (an operator lacks operands)")
    return Formula(" ".join(tokens), tuple(program), frozenset(variables))


# ---------------------------------------------------------------------------
# Printing
# ---------------------------------------------------------------------------

# Infix precedence (higher binds tighter), as in slugs' structured grammar:
# ! > & > | > ^ > -> > <->
_PREC = {"atom": 9, "!": 8, "&": 4, "|": 3, "^": 2}


#: Infix text with the precedence of its outermost operator.
_Infix: TypeAlias = tuple[int, str]


def _paren(item: _Infix, prec: int) -> str:
    p, s = item
    return s if p >= prec else f"({s})"


_INFIX: Algebra[_Infix] = Algebra(
    var=lambda v: (9, v),
    const=lambda b: (9, "TRUE" if b else "FALSE"),
    neg=lambda a: (8, "!" + _paren(a, 8)),
    conj=lambda a, b: (4, f"{_paren(a, 4)} & {_paren(b, 5)}"),
    disj=lambda a, b: (3, f"{_paren(a, 3)} | {_paren(b, 4)}"),
    xor=lambda a, b: (2, f"{_paren(a, 2)} ^ {_paren(b, 3)}"),
)


def to_infix(formula: Formula, max_length: int = 200_000) -> str:
    """Render ``formula`` in slugs' structured (infix) syntax.

    Memory recalls are expanded; raises :class:`FormulaSyntaxError` if the
    expansion would exceed ``max_length`` characters.
    """
    def guard(op: Callable[_P, _Infix]) -> Callable[_P, _Infix]:
        def wrapped(*args: _P.args, **kwargs: _P.kwargs) -> _Infix:
            res = op(*args, **kwargs)
            if len(res[1]) > max_length:
                raise FormulaSyntaxError("formula too large to print in infix form")
            return res
        return wrapped
    alg = Algebra(_INFIX.var, _INFIX.const, guard(_INFIX.neg), guard(_INFIX.conj),
                  guard(_INFIX.disj), guard(_INFIX.xor))
    return formula.evaluate(alg)[1]


def truth_value(formula: Formula, assignment: Mapping[str, bool]) -> bool:
    """Evaluate ``formula`` under a total ``assignment`` of its variables."""
    alg: Algebra[bool] = Algebra(
        var=assignment.__getitem__, const=bool, neg=lambda a: not a,
        conj=lambda a, b: a and b, disj=lambda a, b: a or b, xor=lambda a, b: a != b)
    return formula.evaluate(alg)


def conjunction_text(parts: list[str]) -> str:
    """The prefix text of the conjunction of prefix formulas ``parts`` (``1`` if empty)."""
    if not parts:
        return "1"
    return "& " * (len(parts) - 1) + " ".join(parts)
