"""slugs' ``.structuredslugs`` format: infix formulas and bounded integer variables.

This is a re-implementation of slugs' ``tools/StructuredSlugsParser/compiler.py``
that produces the same ``.slugsin`` text:

* an integer variable ``x:min...max`` becomes ``b = ceil(log2(max-min+1))``
  bits ``x@0.min.max, x@1, ..., x@(b-1)`` holding ``x - min`` little-endian;
* if ``max-min+1`` is not a power of two, the range constraint
  ``x - min < max-min+1`` is added to ``ENV_INIT``/``SYS_INIT`` (inputs/outputs)
  and its primed version to ``ENV_TRANS``/``SYS_TRANS``;
* comparisons ``e1 op e2`` (``= != < <= > >=``) of sums of variables and
  numerals become a ``$`` memory structure: ripple-carry adders, then a
  bit-wise comparison (every variable occurrence has its minimum added);
* lines that already are valid prefix formulas are copied unchanged.

A variable with a negative minimum (``x:-5...3``) adds a negative constant to
a comparison; slugs' encoding has no negative numbers, so the constants of
both sides are then moved to one side (``x - 5 < 2`` is compared as ``x < 7``,
which adding the same number to both sides keeps equivalent).

Limits, each refused with the line: formulas nested more than
:data:`MAX_FORMULA_DEPTH` deep, formulas whose prefix form would exceed
:data:`MAX_FORMULA_TOKENS` tokens (each ``<->`` doubles its operands), and
integer ranges of more than 2^:data:`MAX_INTEGER_BITS` values.

Infix grammar (lowest precedence first; binary operators left-associative)::

    <->   ->   ^   | (also ||, \\/)   & (also &&, /\\)   ! ~ X next (unary)
    atoms: TRUE FALSE name name' (f) [f]  n1 op n2
    numbers: n ::= m | m + n ;  m ::= name | name' | numeral | (n)
"""

from __future__ import annotations

import re
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Literal, NoReturn, TypeAlias

from .errors import SpecError
from .spec import FORMULA_SECTIONS, HEADERS, GR1Spec, IntegerVariable, check_spec, read_sections

_WORD = re.compile(r"[a-zA-Z_.'@]+[a-zA-Z0-9_.'@]*")
_NUM = re.compile(r"[0-9]+")
_KEYWORDS = {"X", "F", "G", "U", "W", "FALSE", "TRUE", "next"}
#: Deepest nesting of parentheses and unary operators in one formula.
MAX_FORMULA_DEPTH = 60
#: Longest prefix formula one line may compile to.
MAX_FORMULA_TOKENS = 1_000_000
#: Widest integer variable (bits of its binary encoding).
MAX_INTEGER_BITS = 32


class _ParseError(Exception):
    pass


def tokenize(text: str, boolean_aps: set[str]) -> list[tuple[str, str]]:
    """slugs' lexer: ``(kind, text)`` with kinds ``kw boolID numID numeral sym``."""
    res: list[tuple[str, str]] = []
    i = 0
    n = len(text)
    while i < n:
        c = text[i]
        if c.isspace():
            i += 1
            continue
        m = _WORD.match(text, i)
        if m:
            w = m.group(0)
            if w in _KEYWORDS:
                res.append(("kw", w))
            elif w in boolean_aps:
                res.append(("boolID", w))
            else:
                res.append(("numID", w))
            i = m.end()
            continue
        m = _NUM.match(text, i)
        if m:
            res.append(("numeral", m.group(0)))
            i = m.end()
            continue
        res.append(("sym", c))
        i += 1
    return res


# Parse trees of formulas and of the numbers compared in them.

@dataclass(frozen=True, slots=True)
class _Binary:
    kind: Literal["and", "or", "xor", "imp", "iff"]
    left: _Tree
    right: _Tree


@dataclass(frozen=True, slots=True)
class _Unary:
    kind: Literal["not", "next"]
    inner: _Tree


@dataclass(frozen=True, slots=True)
class _Name:
    name: str                                  # a Boolean variable in a formula, an integer one in a number


@dataclass(frozen=True, slots=True)
class _Const:
    value: bool


@dataclass(frozen=True, slots=True)
class _Compare:
    op: str                                    # = != < <= > >=
    left: _Number
    right: _Number


@dataclass(frozen=True, slots=True)
class _Add:
    left: _Number
    right: _Number


@dataclass(frozen=True, slots=True)
class _Numeral:
    value: int


_Tree: TypeAlias = _Binary | _Unary | _Name | _Const | _Compare
_Number: TypeAlias = _Add | _Numeral | _Name


class _Parser:
    def __init__(self, tokens: list[tuple[str, str]], integers: AbstractSet[str] = frozenset()):
        self.t = tokens
        self.i = 0
        self.integers = integers
        self.depth = 0

    def deeper(self) -> None:
        """One more level of nesting (a parenthesis or a unary operator)."""
        self.depth += 1
        if self.depth > MAX_FORMULA_DEPTH:
            raise _ParseError(f"the formula nests parentheses and unary operators more than "
                              f"{MAX_FORMULA_DEPTH} deep; split it into several lines")

    def peek(self, k: int = 0) -> tuple[str, str] | None:
        j = self.i + k
        return self.t[j] if j < len(self.t) else None

    def sym(self, *chars: str) -> bool:
        """Consume the symbol sequence ``chars`` if it comes next."""
        for k, c in enumerate(chars):
            tok = self.peek(k)
            if tok is None or tok != ("sym", c):
                return False
        self.i += len(chars)
        return True

    def fail(self, what: str) -> NoReturn:
        tok = self.peek()
        found = "end of line" if tok is None else repr(tok[1])
        raise _ParseError(f"expected {what}, found {found}")

    def parse(self) -> _Tree:
        tree = self.biimplication()
        if self.peek() is not None:
            self.fail("an operator or end of line")
        return tree

    def biimplication(self) -> _Tree:
        left = self.implication()
        while self.sym("<", "-", "-", ">") or self.sym("<", "-", ">"):
            left = _Binary("iff", left, self.implication())
        return left

    def implication(self) -> _Tree:
        left = self.xor()
        while self.sym("-", "-", ">") or self.sym("-", ">"):
            left = _Binary("imp", left, self.xor())
        return left

    def xor(self) -> _Tree:
        left = self.disjunction()
        while self.sym("^"):
            left = _Binary("xor", left, self.disjunction())
        return left

    def disjunction(self) -> _Tree:
        left = self.conjunction()
        while self.sym("|", "|") or self.sym("|") or self.sym("\\", "/"):
            left = _Binary("or", left, self.conjunction())
        return left

    def conjunction(self) -> _Tree:
        left = self.unary()
        while self.sym("&", "&") or self.sym("&") or self.sym("/", "\\"):
            left = _Binary("and", left, self.unary())
        return left

    def unary(self) -> _Tree:
        tok = self.peek()
        if tok is not None:
            if tok in (("sym", "!"), ("sym", "~")) and self.peek(1) != ("sym", "="):
                self.i += 1
                self.deeper()
                inner = self.unary()
                self.depth -= 1
                return _Unary("not", inner)
            if tok in (("kw", "X"), ("kw", "next")):
                self.i += 1
                self.deeper()
                inner = self.unary()
                self.depth -= 1
                return _Unary("next", inner)
            if tok[0] == "kw" and tok[1] in ("F", "G", "U", "W"):
                raise _ParseError(f"temporal operator {tok[1]!r} is not supported in GR(1) "
                                  f"formulas (sections already mean [] / []<>)")
        return self.atom()

    def atom(self) -> _Tree:
        tok = self.peek()
        if tok is None:
            self.fail("a formula")
        if tok == ("kw", "TRUE"):
            self.i += 1
            return _Const(True)
        if tok == ("kw", "FALSE"):
            self.i += 1
            return _Const(False)
        if tok[0] == "boolID":
            self.i += 1
            return _Name(tok[1])
        if tok[0] == "numID" and tok[1].rstrip("'") not in self.integers:
            raise _ParseError(f"unknown variable {tok[1]}: not declared in [INPUT] or [OUTPUT]")
        if tok in (("sym", "("), ("sym", "[")) or tok[0] in ("numID", "numeral"):
            start = self.i
            try:
                return self.calculation()
            except _ParseError as e:
                if tok[0] in ("numID", "numeral"):
                    raise e
                self.i = start
            close = ")" if tok[1] == "(" else "]"
            self.i += 1
            self.deeper()
            inner = self.biimplication()
            self.depth -= 1
            if not self.sym(close):
                self.fail(f"'{close}'")
            return inner
        self.fail("a variable, TRUE, FALSE or '('")

    _CMP = ((("!", "="), "!="), (("<", "="), "<="), ((">", "="), ">="),
            (("=",), "="), (("<",), "<"), ((">",), ">"))

    def calculation(self) -> _Compare:
        left = self.number()
        for chars, op in self._CMP:
            if op == "<" and self.peek(1) == ("sym", "-"):
                continue  # '<->' is a bi-implication
            if self.sym(*chars):
                return _Compare(op, left, self.number())
        self.fail("a comparison operator (= != < <= > >=)")

    def number(self) -> _Number:
        left = self.atomic_number()
        if self.sym("+"):
            return _Add(left, self.number())
        if self.peek() == ("sym", "-") and self.peek(1) != ("sym", ">") and self.peek(1) != ("sym", "-"):
            raise _ParseError("subtraction is not supported (as in slugs); move the term to the "
                              "other side of the comparison")
        if self.peek() == ("sym", "*"):
            raise _ParseError("multiplication is not supported")
        return left

    def atomic_number(self) -> _Number:
        tok = self.peek()
        if tok is None:
            self.fail("a number")
        if tok[0] == "numeral":
            self.i += 1
            return _Numeral(int(tok[1]))
        if tok[0] == "numID":
            self.i += 1
            return _Name(tok[1])
        if tok == ("sym", "("):
            self.i += 1
            self.deeper()
            inner = self.number()
            self.depth -= 1
            if not self.sym(")"):
                self.fail("')'")
            return inner
        self.fail("an integer variable, numeral or '('")


@dataclass
class _Compiler:
    """Translation of parse trees to slugs prefix tokens (mirrors slugs' compiler)."""

    integers: dict[str, IntegerVariable]

    def formula(self, tree: _Tree, primed: bool) -> list[str]:
        if isinstance(tree, _Binary):
            kind = tree.kind
            if kind == "iff":
                b1 = self.formula(tree.left, primed)
                b2 = self.formula(tree.right, primed)
                if 2 * (len(b1) + len(b2)) > MAX_FORMULA_TOKENS:
                    raise _ParseError(f"the formula's prefix form would have more than {MAX_FORMULA_TOKENS:,} "
                                      "tokens (every <-> writes both sides twice); split it into several lines")
                return ["|", "&", "!"] + b1 + ["!"] + b2 + ["&"] + b1 + b2
            if kind == "imp":
                return ["|", "!"] + self.formula(tree.left, primed) + self.formula(tree.right, primed)
            op = {"and": "&", "or": "|", "xor": "^"}[kind]
            parts = self._flatten(tree, kind)
            ret = self.formula(parts[0], primed)
            for a in parts[1:]:
                ret = [op] + ret + self.formula(a, primed)
            return ret
        if isinstance(tree, _Unary):
            if tree.kind == "not":
                return ["!"] + self.formula(tree.inner, primed)
            if primed:
                raise _ParseError("nested next operators are not allowed")
            return self.formula(tree.inner, True)
        if isinstance(tree, _Name):
            name = tree.name
            if primed:
                if name.endswith("'"):
                    raise _ParseError(f"variable {name} is both primed and in the scope of a next operator")
                name += "'"
            return [name]
        if isinstance(tree, _Const):
            return ["1" if tree.value else "0"]
        return self.calculation(tree, primed)

    @staticmethod
    def _flatten(tree: _Binary, kind: str) -> list[_Tree]:
        """The operands of a chain of ``kind`` operators, left to right."""
        stack: list[_Tree] = [tree]
        out: list[_Tree] = []
        while stack:
            t = stack.pop()
            if isinstance(t, _Binary) and t.kind == kind:
                stack.extend((t.right, t.left))
            else:
                out.append(t)
        return out

    def _with_minimum(self, tree: _Number) -> _Number:
        if isinstance(tree, _Name):
            name = tree.name[:-1] if tree.name.endswith("'") else tree.name
            iv = self.integers.get(name)
            if iv is None:
                raise _ParseError(f"unknown variable {tree.name}")
            return tree if iv.minimum == 0 else _Add(tree, _Numeral(iv.minimum))
        if isinstance(tree, _Add):
            return _Add(self._with_minimum(tree.left), self._with_minimum(tree.right))
        return tree

    def _number(self, tree: _Number, mem: list[list[str]], primed: bool) -> list[str]:
        if isinstance(tree, _Add):
            p1 = self._number(tree.left, mem, primed)
            p2 = self._number(tree.right, mem, primed)
            if not p1:
                return p2
            if not p2:
                return p1
            if len(p2) < len(p1):
                p1, p2 = p2, p1
            start = len(mem)
            mem.append(["^", p1[0], p2[0]])
            mem.append(["&", p1[0], p2[0]])
            for i in range(1, len(p1)):
                mem.append(["^ ^", p1[i], p2[i], "?", str(len(mem) - 1)])
                mem.append(["| | &", p1[i], p2[i], "& ?", str(len(mem) - 2), p1[i], "& ?",
                            str(len(mem) - 2), p2[i]])
            for i in range(len(p1), len(p2)):
                mem.append(["^", p2[i], "?", str(len(mem) - 1)])
                mem.append(["&", p2[i], "?", str(len(mem) - 2)])
            return ["? " + str(i * 2 + start) for i in range(len(p2))] + ["? " + str(len(mem) - 1)]
        if isinstance(tree, _Numeral):
            value = tree.value
            if value < 0:    # _balanced moves negative constants away; a loop on -1 otherwise
                raise AssertionError(f"negative constant {value} reached the adder")
            bits: list[str] = []
            while value:
                bits.append("1" if value % 2 else "0")
                value //= 2
            return bits
        name = tree.name
        local = name.endswith("'")
        if local and primed:
            raise _ParseError(f"variable {name} is used primed in the scope of a next operator")
        base = name[:-1] if local else name
        variable_bits = list(self.integers[base].bits)
        return [b + "'" for b in variable_bits] if (local or primed) else variable_bits

    def calculation(self, tree: _Compare, primed: bool) -> list[str]:
        op, left, right = tree.op, tree.left, tree.right
        mem: list[list[str]] = []
        left, right = self._with_minimum(left), self._with_minimum(right)
        if _has_negative(left) or _has_negative(right):
            left, right = _balanced(left, right)
        p1 = self._number(left, mem, primed)
        p2 = self._number(right, mem, primed)
        n1, n2 = len(p1), len(p2)
        if op in (">", ">="):
            parts = ["0"] if op == ">" else ["1"]
            for i in range(min(n1, n2)):
                parts = ["|", "&", p1[i], "!", p2[i], "& | !", p2[i], p1[i]] + parts
            for i in range(n1, n2):
                parts = ["& !", p2[i]] + parts
            for i in range(n2, n1):
                parts = ["|", p1[i]] + parts
        elif op in ("<", "<="):
            parts = ["0"] if op == "<" else ["1"]
            for i in range(min(n1, n2)):
                parts = ["|", "& !", p1[i], p2[i], "& |", p2[i], "!", p1[i]] + parts
            for i in range(n2, n1):
                parts = ["& !", p1[i]] + parts
            for i in range(n1, n2):
                parts = ["|", p2[i]] + parts
        else:
            parts = ["1"]
            for i in range(min(n1, n2)):
                parts = ["&", "! ^", p1[i], p2[i]] + parts
            for i in range(n2, n1):
                parts = ["& !", p1[i]] + parts
            for i in range(n1, n2):
                parts = ["& !", p2[i]] + parts
            if op == "!=":
                parts = ["!"] + parts
        mem.append(parts)
        return ["$", str(len(mem))] + [tok for part in mem for tok in part]


def _terms(tree: _Number) -> tuple[list[_Number], int]:
    """A sum as (its non-constant terms, the sum of its constants)."""
    terms: list[_Number] = []
    constant = 0
    stack = [tree]
    while stack:
        t = stack.pop()
        if isinstance(t, _Add):
            stack.extend((t.right, t.left))
        elif isinstance(t, _Numeral):
            constant += t.value
        else:
            terms.append(t)
    return terms, constant


def _has_negative(tree: _Number) -> bool:
    """Whether a numeral below zero is in the sum (a negative minimum added to a variable)."""
    if isinstance(tree, _Add):
        return _has_negative(tree.left) or _has_negative(tree.right)
    return isinstance(tree, _Numeral) and tree.value < 0


def _balanced(left: _Number, right: _Number) -> tuple[_Number, _Number]:
    """Both sides of a comparison with their constants moved so that none is negative
    (subtracting the smaller constant from both sides keeps every comparison's truth)."""
    (lt, lc), (rt, rc) = _terms(left), _terms(right)
    shift = min(lc, rc)

    def build(terms: list[_Number], constant: int) -> _Number:
        parts = terms + ([_Numeral(constant)] if constant or not terms else [])
        tree = parts[-1]
        for p in reversed(parts[:-1]):
            tree = _Add(p, tree)
        return tree

    return build(lt, lc - shift), build(rt, rc - shift)


def _is_prefix_formula(tokens: list[str], boolean_aps: set[str]) -> bool:
    """slugs' ``isValidRecursiveSlugsProperty``: does the line already read as prefix?"""
    tokens = [a for a in tokens if a]
    if "$" in tokens:
        return True
    stack = 0
    for tok in reversed(tokens):
        if tok in ("|", "&", "^"):
            if stack < 2:
                return False
            stack -= 1
        elif tok == "!":
            pass
        elif tok in ("0", "1"):
            stack += 1
        else:
            base = tok[:-1] if tok.endswith("'") else tok
            if base in boolean_aps:
                stack += 1
            else:
                return False
    return stack == 1


def _range_constraint(bits: list[str], size: int) -> str:
    """Prefix formula ``value(bits) < size`` as slugs' compiler writes it."""
    tokens = ["0"]
    for i, b in enumerate(bits):
        tokens = (["| !", b] if (1 << i) & size else ["& !", b]) + tokens
    return " ".join(tokens)


def _short(line: str) -> str:
    return repr(line) if len(line) <= 80 else repr(line[:77] + "...")


def parse_structuredslugs(text: str, source: str = "<memory>") -> GR1Spec:
    """Read a ``.structuredslugs`` file and compile it to a Boolean :class:`GR1Spec`."""
    sections = read_sections(text, source)

    booleans: set[str] = set()
    integers: dict[str, IntegerVariable] = {}
    names: dict[str, list[str]] = {"inputs": [], "outputs": []}
    extra: dict[str, list[tuple[int, str]]] = {s: [] for s in FORMULA_SECTIONS}
    for section in ("inputs", "outputs"):
        header = HEADERS[section]
        for number, line in sections[section]:
            for bad in ("'", "@"):
                if bad in line:
                    raise SpecError(f"variable name {line!r} must not contain {bad!r}",
                                    source=source, line=number, section=header, variable=line)
            if ":" not in line:
                names[section].append(line)
                booleans.add(line)
                continue
            parts = [a.strip() for a in line.split(":")]
            if len(parts) != 2:
                raise SpecError(f"too many ':' in {line!r}", source=source, line=number, section=header)
            bounds = parts[1].split("...")
            try:
                if len(bounds) != 2:
                    raise ValueError
                lo, hi = int(bounds[0]), int(bounds[1])
            except ValueError:
                raise SpecError(f"integer variable must read name:min...max, found {line!r}",
                                source=source, line=number, section=header, variable=parts[0]) from None
            if lo > hi:
                raise SpecError(f"minimum {lo} exceeds maximum {hi}", source=source, line=number,
                                section=header, variable=parts[0])
            if hi - lo + 1 > 2 ** MAX_INTEGER_BITS:
                raise SpecError(f"the range {lo}...{hi} has {hi - lo + 1} values, more than the "
                                f"{MAX_INTEGER_BITS}-bit limit (2^{MAX_INTEGER_BITS}); narrow it",
                                source=source, line=number, section=header, variable=parts[0])
            if not parts[0]:
                raise SpecError(f"integer variable {line!r} has no name", source=source, line=number,
                                section=header)
            name = parts[0]
            nbits = 0
            while 2 ** nbits <= hi - lo:
                nbits += 1
            bits = [f"{name}@{i}" + (f".{lo}.{hi}" if i == 0 else "") for i in range(nbits)]
            integers[name] = IntegerVariable(name, lo, hi, tuple(bits), section == "inputs")
            names[section].extend(bits)
            booleans.update(bits)
            size = hi - lo + 1
            if 2 ** nbits != size:
                who = "env" if section == "inputs" else "sys"
                extra[f"{who}_init"].append((number, _range_constraint(bits, size)))
                extra[f"{who}_trans"].append((number, _range_constraint([b + "'" for b in bits], size)))

    aps = booleans | {b + "'" for b in booleans}
    compiler = _Compiler(integers)
    formulas: dict[str, list[str]] = {}
    lines: dict[str, list[int]] = {}
    for section in FORMULA_SECTIONS:
        out, nums = [], []
        for number, line in sections[section]:
            if _is_prefix_formula(line.split(" "), booleans):
                out.append(line)
            else:
                try:
                    tree = _Parser(tokenize(line, aps), set(integers)).parse()
                    out.append(" ".join(compiler.formula(tree, False)))
                except _ParseError as e:
                    raise SpecError(f"cannot parse formula {_short(line)}: {e}", source=source,
                                    line=number, section=HEADERS[section]) from None
                except RecursionError:
                    # a long chain of binary operators (a -> b -> c ...) nests as deeply as it is long
                    raise SpecError(f"formula {_short(line)} is too long a chain of operators to "
                                    "compile; split it into several lines", source=source, line=number,
                                    section=HEADERS[section]) from None
            nums.append(number)
        for number, formula in extra[section]:
            out.append(formula)
            nums.append(number)
        formulas[section] = out
        lines[section] = nums
    spec = GR1Spec(inputs=tuple(names["inputs"]), outputs=tuple(names["outputs"]),
                   **{s: tuple(formulas[s]) for s in FORMULA_SECTIONS}, source=source,
                   line_numbers={**{s: tuple(lines[s]) for s in FORMULA_SECTIONS},
                                 "inputs": tuple(n for n, _ in sections["inputs"]),
                                 "outputs": tuple(n for n, _ in sections["outputs"])},
                   integers=tuple(integers.values()))
    check_spec(spec)
    return spec
