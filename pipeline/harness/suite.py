"""Seeded scenario suites beyond the paper: generated stations, unknown hatches, an honest oracle.

Each scenario of a suite:

1. a station of ``capsules`` modules laid out on a grid (a random spanning
   tree of grid cells, plus extra grid edges that make cycles), with box
   geometry the simulator can fly (each module a box, each hatch a corridor);
   sometimes one hatch is *sealed* (absent from the true station), which can
   make a module truly unreachable;
2. the robot knows only part of the true hatches (``unknown_fraction`` of them
   are missing from its world model);
3. the operator's words are held-out corpus utterances (the ``utterance_split``,
   never training ones) re-targeted to the station: the capsule names in them
   are replaced by the generated modules' names, which no training world has;
4. sometimes the operator first declares a true hatch the robot does not know;
5. the robot answers; when it asks a repair question an oracle answers
   truthfully from the true station; a plan is flown in the simulator.

Metrics: task-success rate (of tasks achievable in the true station), false
successes (success claimed but not reached on the simulator's true state;
must be 0), correct refusals (unrealizable exactly when the target is
unreachable with what the robot knows), repairs asked and whether the answers
fixed the spec, grounding accuracy, per-stage latency percentiles.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dcg.config import validate
from dcg.graph import adjacency, reachable
from dcg.layout import grow_frontier, numpy_draw
from dcg.symbols import Symbol
from dcg.text import tokenize
from dcg.world import World, atomic_write_text, world_from_dict
from pipeline.control.session import Session, SimulationOptions, Turn
from pipeline.sim.geometry import Station

from .scenario import load_or_train_grounder, tracked_run

SUITE_SCHEMA: dict[str, Any] = {
    "n": 100,
    "seed": 0,
    "capsules": [3, 30],             # min and max modules per station
    "cycle_fraction": 0.3,           # share of extra grid edges (cycles) added to the spanning tree
    "unknown_fraction": 0.25,        # share of true hatches the robot does not know
    "sealed_probability": 0.2,       # chance that one spanning-tree hatch does not exist at all
    "declare_probability": 0.3,      # chance the operator first declares a true unknown hatch
    "pickup_probability": 0.2,       # chance the task is a pick-up instead of a navigation
    "max_questions": 4,              # repair questions the oracle answers before giving up
    "corpus": "data/corpus",
    "utterance_split": "test",
    "save_missions": 3,              # keep trajectories and plots of the first N flights
}

#: Module names no corpus world uses (so every suite tests names the model never trained on).
MODULE_NAMES = (
    "altair", "vega", "deneb", "rigel", "sirius", "polaris", "antares", "castor", "pollux", "mira",
    "lyra", "orion", "draco", "cygnus", "aquila", "hydra", "perseus", "pegasus", "phoenix", "carina",
    "vela", "puppis", "fornax", "corvus", "lepus", "pavo", "tucana", "indus", "grus", "volans",
    "dorado", "mensa", "norma", "lupus", "musca", "sagitta", "serpens", "scutum", "octans", "pyxis",
)
PICKUP_TYPES = ("drill", "laptop", "camera", "screwdriver")
SPACING_M = 5.0          # grid pitch between module centres
HALF_SIZE = (1.5, 1.5, 1.0)
CORRIDOR_HALF_WIDTH = 0.6


# --- stations ----------------------------------------------------------------------------
@dataclass(frozen=True)
class GeneratedStation:
    names: tuple[str, ...]
    cells: tuple[tuple[int, int], ...]
    true_edges: frozenset[tuple[str, str]]

    def mapping(self, dock_capsule: str) -> dict[str, Any]:
        """The station in the simulator's YAML shape (see configs/station/iss.yaml)."""
        centre = {n: np.array([c[0] * SPACING_M, c[1] * SPACING_M, 0.0]) for n, c in zip(self.names, self.cells)}
        half = np.array(HALF_SIZE)
        boxes: dict[str, list[list[float]]] = {n: [[*(centre[n] - half), *(centre[n] + half)]] for n in self.names}
        hatches = []
        for a, b in sorted(self.true_edges):
            axis = 0 if self.cells[self.names.index(a)][0] != self.cells[self.names.index(b)][0] else 1
            lo_name, hi_name = (a, b) if centre[a][axis] < centre[b][axis] else (b, a)
            mid = (centre[a] + centre[b]) / 2.0
            w = np.full(3, CORRIDOR_HALF_WIDTH)
            for name, start, end in ((lo_name, centre[lo_name][axis] + half[axis], mid[axis]),
                                     (hi_name, mid[axis], centre[hi_name][axis] - half[axis])):
                lo, hi = mid - w, mid + w
                lo[axis], hi[axis] = start, end
                boxes[name].append([*lo, *hi])
            hatches.append({"between": [a, b], "centre": [float(v) for v in mid],
                            "axis": "xy"[axis], "positive": hi_name})
        dock = centre[dock_capsule]
        return {
            "name": "generated",
            "collision_radius": 0.25,
            "capsules": {n: {"name": n, "centre": [float(v) for v in centre[n]], "boxes": boxes[n]}
                         for n in self.names},
            "hatches": hatches,
            "dock": {"position": [float(dock[0] - 0.8), float(dock[1]), float(dock[2])],
                     "start": [float(dock[0] - 0.5), float(dock[1]), float(dock[2])],
                     "approach": [float(v) for v in dock]},
        }


def generate_station(rng: np.random.Generator, n: int, cycle_fraction: float) -> GeneratedStation:
    """A random connected layout of ``n`` modules on a grid: spanning tree plus cycle edges.

    The tree is :func:`dcg.layout.grow_frontier` (randomised Prim's growth on
    a grid of side ``ceil(sqrt(n)) + 1``); ``cycle_fraction`` of the other
    grid-adjacent pairs become hatches too.
    """
    side = int(np.ceil(np.sqrt(n))) + 1
    layout = grow_frontier(n, numpy_draw(rng), side)
    cells = layout.cells
    tree = {frozenset((cells[a], cells[b])) for a, b in layout.tree}
    extra = [frozenset((cells[i], cells[j])) for i, j in sorted(tuple(sorted(p)) for p in layout.cycle_candidates())]
    k = int(round(cycle_fraction * len(extra)))
    chosen = [extra[i] for i in rng.permutation(len(extra))[:k]] if extra else []
    names = tuple(str(x) for x in rng.choice(MODULE_NAMES, size=n, replace=False))
    index = {c: names[i] for i, c in enumerate(cells)}
    true_edges = frozenset(tuple(sorted(index[c] for c in e)) for e in list(tree) + chosen)
    return GeneratedStation(names, cells, true_edges)  # type: ignore[arg-type]


# --- utterances ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Template:
    """A held-out utterance with the name spans to replace."""

    tokens: tuple[str, ...]
    kind: str                       # navigate | connected | pickup
    slots: tuple[tuple[int, int], ...]   # token spans of capsule names (navigate: 1, connected: 2)
    object_type: str | None = None


def _name_span(tokens: Sequence[str], names: Sequence[str]) -> tuple[int, int] | None:
    best = None
    for name in names:
        words = name.split()
        for i in range(len(tokens) - len(words) + 1):
            if list(tokens[i:i + len(words)]) == words and (best is None or len(words) > best[1] - best[0]):
                best = (i, i + len(words))
    return best


def templates_from_corpus(examples: Sequence[Any]) -> list[Template]:
    """Navigation, connection and simple pick-up utterances whose names can be re-targeted."""
    out: list[Template] = []
    for ex in examples:
        root: tuple[Symbol, ...] = ex.tree.groundings or ()
        tokens = tuple(tokenize(ex.utterance))
        if len(root) != 1:
            continue
        sym = root[0]
        w = ex.world
        if sym.cls == "action" and sym.args[0] == "navigate":
            span = _name_span(tokens, w[sym.args[1]].all_names())
            if span:
                out.append(Template(tokens, "navigate", (span,)))
        elif sym.cls == "connected":
            found = [s for s in (_name_span(tokens, w[c].all_names()) for c in sym.args) if s is not None]
            if len(found) == len(sym.args) and found[0] != found[1]:
                first, second = sorted(found)
                if first[1] <= second[0]:
                    out.append(Template(tokens, "connected", (first, second)))
        elif sym.cls == "action" and sym.args[0] == "pickup":
            obj = w[sym.args[1]]
            # Only "get the drill"-like commands: no other object named, so the generated world
            # (one object of each type, nothing else) means the same thing.
            other_words = {word for o in w.objects if o.id != obj.id and not o.is_capsule
                           for word in (o.type, *" ".join(o.all_names()).split())}
            if obj.type in PICKUP_TYPES and obj.type in tokens and not other_words & set(tokens):
                # "grab the drill in the us lab": the capsule named is re-targeted to where the object is.
                home = w.capsule_of(obj.id)
                spans = [_name_span(tokens, c.all_names()) for c in w.capsules]
                named = [(sp, c.id) for sp, c in zip(spans, w.capsules) if sp]
                if all(cid == home for _, cid in named) and len(named) <= 1:
                    out.append(Template(tokens, "pickup", tuple(sp for sp, _ in named), obj.type))
    return out


def fill(template: Template, names: Sequence[str]) -> str:
    tokens = list(template.tokens)
    for (i, j), name in sorted(zip(template.slots, names), reverse=True):
        tokens[i:j] = name.split()
    return " ".join(tokens)


# --- scenarios -----------------------------------------------------------------------------
@dataclass
class SuiteScenario:
    index: int
    world: World
    station: GeneratedStation
    utterances: list[str]
    intended: list[Symbol]            # the root symbol each utterance should ground to
    target_capsule: str
    goal: Symbol
    declared: tuple[str, str] | None


def make_scenario(index: int, rng: np.random.Generator, params: Mapping[str, Any],
                  templates: Mapping[str, list[Template]]) -> SuiteScenario:
    lo, hi = params["capsules"]
    n = int(rng.integers(lo, hi + 1))
    station = generate_station(rng, n, params["cycle_fraction"])
    true_edges = set(station.true_edges)
    names = list(station.names)
    if rng.random() < params["sealed_probability"] and len(true_edges) > 1:
        sealed = sorted(true_edges)[int(rng.integers(len(true_edges)))]
        true_edges.discard(sealed)     # the hatch is sealed: it does not exist
    edges = sorted(true_edges)
    n_unknown = int(round(params["unknown_fraction"] * len(edges)))
    unknown = {edges[i] for i in rng.permutation(len(edges))[:n_unknown]}
    known = [e for e in edges if e not in unknown]
    start = names[int(rng.integers(n))]
    objects: list[dict[str, Any]] = [{"id": c, "type": "capsule", "names": [c],
                                      "position": [station.cells[i][0] * SPACING_M, station.cells[i][1] * SPACING_M,
                                                   0.0]}
                                     for i, c in enumerate(names)]
    objects.append({"id": "astrobee", "type": "robot", "names": ["astrobee", "robot"], "in": start})
    pickup = rng.random() < params["pickup_probability"] and templates["pickup"]
    utterances: list[str] = []
    intended: list[Symbol] = []
    declared = None
    if pickup:
        tpl = templates["pickup"][int(rng.integers(len(templates["pickup"])))]
        where = names[int(rng.integers(n))]
        objects.append({"id": tpl.object_type, "type": tpl.object_type, "in": where})
        if tpl.object_type is None:
            raise AssertionError("a pickup template names its object type")
        goal = Symbol.make("action", "pickup", tpl.object_type)
        target = where
        command = fill(tpl, [where] * len(tpl.slots))
    else:
        tpl = templates["navigate"][int(rng.integers(len(templates["navigate"])))]
        target = names[int(rng.choice([i for i in range(n) if names[i] != start]))] if n > 1 else start
        goal = Symbol.make("action", "navigate", target)
        command = fill(tpl, [target])
    if unknown and templates["connected"] and rng.random() < params["declare_probability"]:
        a, b = sorted(unknown)[int(rng.integers(len(unknown)))]
        if rng.random() < 0.5:
            a, b = b, a
        dtpl = templates["connected"][int(rng.integers(len(templates["connected"])))]
        utterances.append(fill(dtpl, [a, b]))
        intended.append(Symbol.make("connected", a, b))
        declared = (a, b)
    utterances.append(command)
    intended.append(goal)
    world = world_from_dict({"name": f"suite-{index:03d}", "robot": "astrobee", "objects": objects,
                             "connections": [list(e) for e in known]}, source=f"<suite scenario {index}>")
    gen = GeneratedStation(station.names, station.cells, frozenset(true_edges))
    return SuiteScenario(index, world, gen, utterances, intended, target, goal, declared)


@dataclass
class SuiteOutcome:
    index: int
    capsules: int
    achievable: bool                 # target reachable in the true station
    known_reachable: bool            # reachable with what the robot knew when commanded
    first_realizable: bool | None
    success: bool
    false_success: bool
    questions: int
    repaired: bool
    grounded_right: bool
    final_reply: str
    utterances: list[str]
    turns: list[dict[str, Any]] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)


def _oracle(question: str | None, station: GeneratedStation, world: World) -> bool | None:
    """Answer "Is A connected to B?" from the true station; None for other questions."""
    if not question or not question.lower().startswith("is "):
        return None
    words = tokenize(question)
    mentioned = [c for c in station.names if c in words]
    if len(mentioned) != 2 or "connected" not in words:
        return None
    return tuple(sorted(mentioned)) in station.true_edges


def run_one(sc: SuiteScenario, grounder: Any, params: Mapping[str, Any], run_dir: Path | None,
            save: bool, encoding: str = "auto") -> SuiteOutcome:
    start = sc.world.robot_capsule
    if start is None:
        raise AssertionError("a suite world places the robot in a capsule")
    station = Station.from_mapping(sc.station.mapping(start), source=f"<suite {sc.index}>")
    session = Session(grounder, sc.world, run_dir=run_dir if save else None,
                      simulation=SimulationOptions(station=station), save_missions=save, encoding=encoding)
    turns: list[Turn] = []
    grounded_right = True
    first_realizable: bool | None = None
    known_reachable = False
    for utt, want in zip(sc.utterances, sc.intended):
        if want.cls == "action":
            known_reachable = sc.target_capsule in session.world.reachable_from(start)
        t = session.handle(utt)
        turns.append(t)
        grounded_right &= tuple(t.symbols) == (want.text,)
        if want.cls == "action" and t.realizable is not None and first_realizable is None:
            first_realizable = t.realizable
    questions = 0
    while session.controller.pending_question is not None and questions < params["max_questions"]:
        answer = _oracle(turns[-1].question, sc.station, session.world)
        if answer is None:
            break
        questions += 1
        turns.append(session.handle("yes" if answer else "no"))
    achievable = sc.target_capsule in reachable(adjacency(sc.station.true_edges), start)
    flown = [t for t in turns if t.mission is not None]
    success = bool(flown and flown[-1].success)
    false_success = False
    last_mission = flown[-1].mission if flown else None
    if last_mission is not None:
        final = last_mission.final_state
        truly = final.capsule == sc.target_capsule and (
            sc.goal.args[0] != "pickup" or sc.goal.args[1] in final.holding)
        false_success = success and not truly
    repaired = questions > 0 and success
    timings: dict[str, float] = {}
    for t in turns:
        for k, v in t.timings.items():
            timings[k] = timings.get(k, 0.0) + float(v)
    return SuiteOutcome(sc.index, len(sc.station.names), achievable, known_reachable, first_realizable,
                        success, false_success, questions, repaired, grounded_right,
                        turns[-1].reply if turns else "", list(sc.utterances),
                        [t.to_json() for t in turns], timings)


def _pct(values: Sequence[float]) -> dict[str, float]:
    if not values:
        return {}
    a = np.asarray(values, dtype=float)
    return {"p50": round(float(np.percentile(a, 50)), 3), "p95": round(float(np.percentile(a, 95)), 3),
            "max": round(float(a.max()), 3)}


def summarise(outcomes: Sequence[SuiteOutcome], wall_s: float) -> dict[str, Any]:
    n = len(outcomes)
    achievable = [o for o in outcomes if o.achievable]
    decided = [o for o in outcomes if o.first_realizable is not None]
    unreachable_known = [o for o in decided if not o.known_reachable]
    asked = [o for o in outcomes if o.questions > 0]
    stages = sorted({k for o in outcomes for k in o.timings})
    return {
        "scenarios": n,
        "wall_s": round(wall_s, 2),
        "achievable": len(achievable),
        "task_success_rate": round(sum(o.success for o in achievable) / len(achievable), 4) if achievable else None,
        "successes": sum(o.success for o in outcomes),
        "false_successes": sum(o.false_success for o in outcomes),
        "success_on_unachievable": sum(o.success for o in outcomes if not o.achievable),
        "realizability_matches_knowledge": round(sum(o.first_realizable == o.known_reachable for o in decided)
                                                 / len(decided), 4) if decided else None,
        "correct_refusals": sum(o.first_realizable is False for o in unreachable_known),
        "refusals_due": len(unreachable_known),
        "repairs_asked": len(asked),
        "questions_asked": sum(o.questions for o in outcomes),
        "repairs_fixed": sum(o.repaired for o in asked),
        "grounding_accuracy": round(sum(o.grounded_right for o in outcomes) / n, 4) if n else None,
        "latency_ms": {k: _pct([o.timings[k] for o in outcomes if k in o.timings]) for k in stages},
    }


def run_suite_file(cfg: Mapping[str, Any], *, use_mlflow: bool = True, log: Callable[[str], None] = print,
                   progress: bool = True) -> dict[str, Any]:
    from dcg.corpus import load_corpus
    from train.config import resolve_path

    params = validate(cfg["suite"], SUITE_SCHEMA, f"{cfg.get('_source', 'suite')}: suite")
    if len(params["capsules"]) != 2 or not 2 <= params["capsules"][0] <= params["capsules"][1] <= len(MODULE_NAMES):
        raise ValueError(f"suite.capsules must be [min, max] with 2 <= min <= max <= {len(MODULE_NAMES)}")
    corpus = load_corpus(resolve_path(params["corpus"]))
    held_out = corpus.split(params["utterance_split"])
    all_t = templates_from_corpus(held_out)
    templates = {k: [t for t in all_t if t.kind == k] for k in ("navigate", "connected", "pickup")}
    if not templates["navigate"]:
        raise ValueError(f"no re-targetable navigation utterances in split {params['utterance_split']!r}")
    rng = np.random.default_rng(params["seed"])
    scenarios = [make_scenario(i, rng, params, templates) for i in range(params["n"])]
    out = Path(cfg["output_dir"]) / time.strftime("%Y%m%d-%H%M%S")

    def body() -> dict[str, Any]:
        from tqdm import tqdm

        grounder = load_or_train_grounder(cfg, log)
        t0 = time.perf_counter()
        outcomes = []
        for sc in tqdm(scenarios, desc="suite", unit="scenario", disable=not progress):
            outcomes.append(run_one(sc, grounder, params, out / f"{sc.index:03d}",
                                    save=sc.index < params["save_missions"], encoding=cfg["encoding"]))
        report = summarise(outcomes, time.perf_counter() - t0)
        report["params"] = params
        report["templates"] = {k: len(v) for k, v in templates.items()}
        atomic_write_text(out / "outcomes.jsonl", "".join(json.dumps(o.__dict__, default=str) + "\n" for o in outcomes))
        atomic_write_text(out / "report.json", json.dumps(report, indent=2))
        report["output_dir"] = str(out)
        return report

    if not use_mlflow:
        return body()
    import mlflow

    from . import tracking

    with tracked_run(cfg, f"suite:{cfg['name'] or 'suite'}", "scenario-suite", "suite.yaml"):
        report = body()
        flat = {k: float(v) for k, v in report.items() if isinstance(v, (int, float)) and v is not None}
        for stage, pct in report["latency_ms"].items():
            flat.update({f"{stage}.{q}": v for q, v in pct.items()})
        mlflow.log_metrics(flat)
        tracking.log_dir(out, artifact_path="suite")
    return report


def format_suite_report(report: Mapping[str, Any]) -> str:
    lines = [f"{report['scenarios']} scenarios in {report['wall_s']} s",
             f"  task success rate (achievable tasks): {report['task_success_rate']} of {report['achievable']}",
             f"  false successes: {report['false_successes']}",
             f"  realizability matches the robot's knowledge: {report['realizability_matches_knowledge']}",
             f"  correct refusals: {report['correct_refusals']} of {report['refusals_due']}",
             f"  repair dialogues: {report['repairs_asked']} ({report['questions_asked']} questions), "
             f"fixed: {report['repairs_fixed']}",
             f"  grounding accuracy (root symbols): {report['grounding_accuracy']}",
             "  latency (per scenario, summed over turns): stage p50 / p95 / max"]
    for stage, pct in report["latency_ms"].items():
        if pct:
            lines.append(f"    {stage:<18} {pct['p50']} / {pct['p95']} / {pct['max']}")
    return "\n".join(lines)
