"""Test helpers: an explicit-state GR(1) solver and strategy-graph checks.

Everything here works on explicit positions (dicts of bits) and evaluates
formulas with a plain truth-value evaluator -- no BDDs -- so it checks the
symbolic implementation independently.
"""

from __future__ import annotations

import csv
import functools
import itertools
from pathlib import Path
from typing import Callable, Iterable, Mapping

from pipeline.synthesis.formula import parse_prefix, truth_value
from pipeline.synthesis.spec import GR1Spec

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures" / "gr1"
SHARED = Path(__file__).resolve().parents[3].parent / "shared" / "reference" / "gr1"   # as tests/conftest.py


def expected_rows(path: Path = FIXTURES / "expected.tsv") -> list[dict]:
    with open(path) as fh:
        return list(csv.DictReader(fh, delimiter="\t"))


@functools.lru_cache(maxsize=None)
def compiled(text: str) -> Callable[[Mapping[str, bool]], bool]:
    """A straight-line Python function evaluating prefix formula ``text`` (fast, no BDDs)."""
    from pipeline.synthesis import formula as F
    prog = parse_prefix(text).program
    lines, stack, memories, n = [], [], [], 0

    def new(expr):
        nonlocal n
        lines.append(f"    t{n} = {expr}")
        stack.append(f"t{n}")
        n += 1
    for ins in prog:
        code = ins[0]
        if code == F.VAR:
            new(f"v[{ins[1]!r}]")
        elif code == F.CONST:
            new(repr(ins[1]))
        elif code == F.NOT:
            new(f"not {stack.pop()}")
        elif code in (F.AND, F.OR, F.XOR):
            b, a = stack.pop(), stack.pop()
            new({F.AND: f"{a} and {b}", F.OR: f"{a} or {b}", F.XOR: f"{a} != {b}"}[code])
        elif code == F.MEM_BEGIN:
            memories.append([])
        elif code == F.STORE:
            memories[-1].append(stack.pop())
        elif code == F.MEM_END:
            stack.append(memories.pop()[-1])
        elif code == F.RECALL:
            stack.append(memories[-1][ins[1]])
    src = "def f(v):\n" + "\n".join(lines) + f"\n    return {stack.pop()}\n"
    env: dict = {}
    exec(src, env)
    return env["f"]


def holds(texts: Iterable[str], assignment: Mapping[str, bool]) -> bool:
    return all(compiled(t)(assignment) for t in texts)


def value(text: str, assignment: Mapping[str, bool]) -> bool:
    return compiled(text)(assignment)


def assignments(names: tuple[str, ...]) -> list[dict[str, bool]]:
    return [dict(zip(names, bits)) for bits in itertools.product((False, True), repeat=len(names))]


def primed(values: Mapping[str, bool]) -> dict[str, bool]:
    return {k + "'": v for k, v in values.items()}


def fixpoint(start: set, step: Callable[[set], set]) -> set:
    """Apply ``step`` from ``start`` until it gives back its argument: the loop of every mu (start
    empty) and nu (start full) fixpoint of the explicit solver below, written once."""
    current = start
    while True:
        following = step(current)
        if following == current:
            return current
        current = following


# ---------------------------------------------------------------------------
# Explicit GR(1) solver (the same fixpoints as slugs, over explicit sets)
# ---------------------------------------------------------------------------

class ExplicitGame:
    """All positions and moves of a small spec, enumerated."""

    def __init__(self, spec: GR1Spec):
        self.spec = spec
        self.xs = assignments(spec.inputs)
        self.ys = assignments(spec.outputs)
        self.positions = [(i, j) for i in range(len(self.xs)) for j in range(len(self.ys))]
        self.values = {p: {**self.xs[p[0]], **self.ys[p[1]]} for p in self.positions}
        # env_ok[p][i']: rho_e(p, x'); sys_ok[p][i'][j']: rho_s(p, x', y')
        self.env_ok = {}
        self.trans_values = {}
        self.sys_ok = {}
        for p in self.positions:
            for q in self.positions:
                self.trans_values[p, q] = {**self.values[p], **primed(self.values[q])}
            for xi in range(len(self.xs)):
                self.env_ok[p, xi] = holds(spec.env_trans, self.trans_values[p, (xi, 0)])
                for yj in range(len(self.ys)):
                    self.sys_ok[p, (xi, yj)] = holds(spec.sys_trans, self.trans_values[p, (xi, yj)])
        self.env_live = [self._pred(a) for a in spec.env_liveness] or [lambda p, q: True]
        self.sys_live = [self._pred(g) for g in spec.sys_liveness] or [lambda p, q: True]
        self.env_init = {p for p in self.positions if holds(spec.env_init, self.values[p])}
        self.sys_init = {p for p in self.positions if holds(spec.sys_init, self.values[p])}

    def _pred(self, text: str) -> Callable:
        f = parse_prefix(text)
        cache: dict = {}

        def pred(p, q):
            key = (p, q)
            if key not in cache:
                cache[key] = truth_value(f, self.trans_values[p, q])
            return cache[key]
        return pred

    def cox(self, target: Callable) -> set:
        """Positions where for all x' allowed by rho_e some y' has rho_s and target."""
        out = set()
        for p in self.positions:
            if all(any(self.sys_ok[p, (xi, yj)] and target(p, (xi, yj)) for yj in range(len(self.ys)))
                   for xi in range(len(self.xs)) if self.env_ok[p, xi]):
                out.add(p)
        return out

    def system_winning(self) -> set:
        """nu Z. AND_j mu Y. OR_i nu X. cox((G_j & Z') | Y' | (!A_i & X'))."""
        every = set(self.positions)

        def nu_x(g: Callable, a: Callable, z: set, y: set) -> set:
            return fixpoint(every, lambda x: self.cox(lambda p, q: (g(p, q) and q in z) or q in y
                                                      or (not a(p, q) and q in x)))

        def mu_y(g: Callable, z: set) -> set:
            return fixpoint(set(), lambda y: y.union(*(nu_x(g, a, z, y) for a in self.env_live)))

        return fixpoint(every, lambda z: every.intersection(*(mu_y(g, z) for g in self.sys_live)))

    def environment_winning(self) -> set:
        """Positions where the environment can force: rho_s violated, or all A_i inf. often
        and some G_j finitely often (computed as the complement of a direct explicit attractor
        formulation: mu Z. OR_j nu Y. AND_i mu X. epre((!G_j | Z') & Y' & (X' | A_i)))."""
        every = set(self.positions)

        def epre(target: Callable) -> set:
            out = set()
            for p in self.positions:
                if any(self.env_ok[p, xi] and all((not self.sys_ok[p, (xi, yj)]) or target(p, (xi, yj))
                                                  for yj in range(len(self.ys)))
                       for xi in range(len(self.xs))):
                    out.add(p)
            return out

        def mu_x(g: Callable, a: Callable, z: set, y: set) -> set:
            return fixpoint(set(), lambda x: epre(lambda p, q: (not g(p, q) or q in z) and q in y
                                                  and (q in x or a(p, q))))

        def nu_y(g: Callable, z: set) -> set:
            return fixpoint(every, lambda y: y.intersection(*(mu_x(g, a, z, y) for a in self.env_live)))

        return fixpoint(set(), lambda z: set().union(*(nu_y(g, z) for g in self.sys_live)))

    def cooperative_winning(self) -> set:
        """slugs' --cooperativeGR1Strategy fixpoint, on explicit sets of transitions (p, q)."""
        P = self.positions
        nx, ny = len(self.xs), len(self.ys)
        env = lambda p, q: self.env_ok[p, q[0]]  # noqa: E731
        not_dead = {q for q in P if any(self.env_ok[q, xi] for xi in range(nx))}
        safe = {(p, q) for p in P for q in P if env(p, q) and self.sys_ok[p, q] and q in not_dead}
        pairs = [(p, q) for p in P for q in P]

        def cox(found: set) -> set:
            return {p for p in P if all(any((p, (xi, yj)) in found for yj in range(ny))
                                        for xi in range(nx) if self.env_ok[p, xi])}

        def found(live: set, x: set, a: Callable) -> set:
            """The safe transitions into ``live``, or into X through C avoiding A_i (mu C)."""
            def into(c: set) -> set:
                return {t for t in safe if t in live or (t[1] in x and t[1] in c and not a(*t))}
            return into(fixpoint(set(), lambda c: {p for p, _ in into(c)}))

        def mu_y(g: Callable, z: set) -> set:
            to_goal = {(p, q) for p, q in pairs if g(p, q) and q in z}

            def y_step(y: set) -> set:
                live = to_goal | {(p, q) for p, q in pairs if q in y}
                return y.union(*(fixpoint(set(P), lambda x: cox(found(live, x, a))) for a in self.env_live))
            return fixpoint(set(), y_step)

        def meets(a: Callable, z: set) -> set:
            """The positions of ``z`` from which a safe run inside ``z`` takes an A_i transition."""
            taking = {p for p, q in safe if a(p, q) and p in z and q in z}
            return fixpoint(set(), lambda r: taking | {p for p, q in safe if q in r and p in z})

        def z_step(z: set) -> set:
            next_z = set(P).intersection(*(mu_y(g, z) for g in self.sys_live))
            for a in self.env_live:          # one after the other: each A_i narrows what the next sees
                next_z &= meets(a, next_z)
            return next_z
        return fixpoint(set(P), z_step)

    def realizable(self, winning: set, robotics: bool) -> bool:
        if robotics:
            return (self.env_init & self.sys_init) <= winning
        for xi in range(len(self.xs)):
            if (xi, 0) in self.env_init:
                if not any((xi, yj) in self.sys_init and (xi, yj) in winning for yj in range(len(self.ys))):
                    return False
        return True


# ---------------------------------------------------------------------------
# Strategy checks
# ---------------------------------------------------------------------------

def _sccs(nodes: list[int], succ: Mapping[int, list[int]]) -> list[list[int]]:
    """Tarjan's algorithm, iterative."""
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    on_stack: set[int] = set()
    stack: list[int] = []
    out: list[list[int]] = []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(succ.get(root, ())))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(succ.get(w, ()))))
                    advanced = True
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                out.append(comp)
    return out


def check_strategy_graph(spec: GR1Spec, states: list[dict[str, bool]], succ: Mapping[int, list[int]],
                         initial: list[int], *, robotics: bool, goals: list[str] | None = None) -> None:
    """Assert that a strategy graph (nodes = positions) wins the GR(1) game of ``spec``.

    * initial nodes satisfy ENV_INIT and SYS_INIT and cover every initial
      input (default) or every initial position (robotics semantics);
    * every edge obeys ENV_TRANS and SYS_TRANS; every node has a successor for
      every next input ENV_TRANS allows;
    * no cycle avoids some system goal while satisfying every environment
      liveness assumption.
    """
    names = spec.inputs + spec.outputs
    key = lambda d: tuple(d[v] for v in names)  # noqa: E731
    init_keys = set()
    for n in initial:
        s = states[n]
        assert holds(spec.env_init, s) and holds(spec.sys_init, s), f"initial node {n} violates init"
        init_keys.add(key(s))
    for x in assignments(spec.inputs):
        if not holds(spec.env_init, x):
            continue
        if robotics:
            for y in assignments(spec.outputs):
                if holds(spec.sys_init, {**x, **y}):
                    assert key({**x, **y}) in init_keys, f"initial position {x, y} not covered"
        else:
            assert any(all(states[n][v] == x[v] for v in spec.inputs) for n in initial), \
                f"initial inputs {x} not covered"
    for n, targets in succ.items():
        s = states[n]
        seen_inputs = set()
        for t in targets:
            tv = {**s, **primed(states[t])}
            assert holds(spec.env_trans, tv), f"edge {n}->{t} violates ENV_TRANS"
            assert holds(spec.sys_trans, tv), f"edge {n}->{t} violates SYS_TRANS"
            seen_inputs.add(tuple(states[t][v] for v in spec.inputs))
        for x in assignments(spec.inputs):
            if holds(spec.env_trans, {**s, **primed(x)}):
                assert tuple(x[v] for v in spec.inputs) in seen_inputs, \
                    f"node {n} has no successor for next inputs {x}"
    env_live = list(spec.env_liveness) or ["1"]
    sys_live = list(spec.sys_liveness) or ["1"]
    nodes = list(range(len(states)))
    for g in sys_live:
        sub = {n: [t for t in succ.get(n, ()) if not value(g, {**states[n], **primed(states[t])})]
               for n in nodes}
        for comp in _sccs(nodes, sub):
            members = set(comp)
            inner = [(n, t) for n in comp for t in sub[n] if t in members]
            if not inner:
                continue
            fair = all(any(value(a, {**states[n], **primed(states[t])}) for n, t in inner)
                       for a in env_live)
            assert not fair, f"a fair cycle through nodes {sorted(members)[:10]} never satisfies goal {g!r}"


def explore_controller(ctl, spec: GR1Spec, max_nodes: int = 200_000):
    """Enumerate the graph a symbolic controller induces: nodes (position, goal)."""
    names = spec.inputs + spec.outputs
    states: list[dict[str, bool]] = []
    index: dict[tuple, int] = {}
    succ: dict[int, list[int]] = {}
    initial: list[int] = []

    def node(state, goal):
        k = (tuple(state[v] for v in names), goal)
        if k not in index:
            index[k] = len(states)
            states.append(dict(state))
            goals.append(goal)
        return index[k]
    goals: list[int] = []
    for x in assignments(spec.inputs):
        if not holds(spec.env_init, x):
            continue
        if getattr(ctl, "robotics_init", False):
            ys = [y for y in assignments(spec.outputs) if holds(spec.sys_init, {**x, **y})]
            for y in ys:
                initial.append(node({**x, **y}, 0))
        else:
            y = ctl.reset(x)
            initial.append(node({**x, **y}, ctl.goal_index))
    todo = list(dict.fromkeys(initial))
    done = set()
    while todo:
        n = todo.pop()
        if n in done:
            continue
        done.add(n)
        assert len(states) <= max_nodes
        succ[n] = []
        for xp in assignments(spec.inputs):
            if not holds(spec.env_trans, {**states[n], **primed(xp)}):
                continue
            ctl.restore(states[n], goals[n])
            y = ctl.step(xp)
            t = node({**xp, **y}, ctl.goal_index)
            succ[n].append(t)
            if t not in done:
                todo.append(t)
    return states, succ, initial


def slugs_explicit_reference(strategy) -> dict:
    """slugs' explicit-strategy loop, literally (determinize = restrict one variable at a time,
    remove the captured input, repeat); slow, for comparing with the fast extraction."""
    from pipeline.synthesis.strategy import determinize, enumerate_assignments, next_goal
    game = strategy.game
    mgr = game.mgr
    pre = game.x + game.y
    post = game.xp + game.yp
    lookup, states, goals_of = {}, [], []
    for values in enumerate_assignments(mgr, strategy.initial, pre):
        lookup[(tuple(values[v] for v in pre), 0)] = len(states)
        states.append(tuple(values[v] for v in pre))
        goals_of.append(0)
    nodes = {}
    num = 0
    while num < len(states):
        here = dict(zip(pre, states[num]))
        goal = goals_of[num]
        remaining = strategy.moves_from(goal, here) & mgr.restrict(game.env_trans, here)
        trans = []
        while remaining != mgr.false:
            choice = determinize(mgr, remaining, post)
            nxt = next_goal(mgr, strategy.goals, goal, {**here, **choice})
            remaining = remaining & ~mgr.bdd.cube({v: choice[v] for v in game.xp})
            key = (tuple(choice[v + "'"] for v in pre), nxt)
            if key not in lookup:
                lookup[key] = len(states)
                states.append(key[0])
                goals_of.append(nxt)
            trans.append(lookup[key])
        nodes[str(num)] = {"rank": goal, "state": [int(b) for b in states[num]], "trans": trans}
        num += 1
    return {"version": 0, "slugs": "0.0.1", "variables": list(pre), "nodes": nodes}
