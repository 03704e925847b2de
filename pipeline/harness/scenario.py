"""End-to-end scenarios: typed utterances -> grounding -> GR(1) -> flown mission, measured.

A scenario file (``configs/scenarios/paper.yaml``) names a model (trained
from ``model.train_config`` if its directory is missing), simulation options
and a list of scenarios, each a world and the utterances the operator types::

    scenarios:
      - name: full_knowledge
        world: paper_full
        utterances: ["go to the columbus capsule"]
        expect: {realizable: true, success: true, path: [jem, harmony, columbus]}

A scenario may add ``true_world`` (a world name or file): the station as it truly
is, which the simulator flies while the robot plans on ``world`` (its belief);
hatches the true world lacks are closed, and the robot replans when it finds them.

A suite file has a ``suite:`` section instead (see :mod:`pipeline.harness.suite`).
Results: a table on the terminal, JSON, and an mlflow run with the metrics and
the specs, strategies' summaries and trajectory plots as artifacts.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dcg.config import Choice, NonEmpty, Open, load_config
from dcg.errors import ConfigError
from dcg.world import World, atomic_write_text, repo_root, resolve_world
from pipeline.control.session import Session, SimulationOptions, Turn

SCENARIO_SCHEMA: dict[str, Any] = {
    "name": "",
    "description": "",
    "seed": 0,
    "model": {"dir": "runs/models/default", "train_config": "configs/default.yaml",
              "train_if_missing": True},
    "simulation": {"enabled": True,
                   "flight_mode": Choice("nominal", ("nominal", "quiet", "difficult", "precision")),
                   "faults": Open({}), "station": None},
    "encoding": Choice("onehot", ("onehot", "binary", "auto")),
    "output_dir": NonEmpty("runs/scenarios/default"),
    "mlflow": {"experiment": NonEmpty("dcg-scenarios"), "tracking_uri": None},
    "scenarios": [],
    "suite": Open({}),
}
_SCENARIO_KEYS = {"name", "world", "true_world", "utterances", "expect", "faults", "description"}
_EXPECT_KEYS = {"realizable", "success", "path", "question", "reply_contains", "replans", "failure"}


@dataclass(frozen=True)
class ScenarioSpec:
    """One scenario: a world and what the operator types."""

    name: str
    world: World
    utterances: tuple[str, ...]
    expect: Mapping[str, Any] = field(default_factory=dict)
    faults: Mapping[str, Any] | None = None
    true_world: World | None = None


@dataclass
class ScenarioResult:
    """What happened in one scenario (the paper's Sec. 5 figures)."""

    name: str
    world: str
    turns: list[Turn]
    realizable: bool | None
    success: bool
    path: list[str]
    timings: dict[str, float]
    expected: Mapping[str, Any]
    as_expected: bool | None
    mismatches: list[str]
    run_dir: str
    #: replanning steps over all turns (each a fact a flight taught the robot)
    replans: int = 0
    #: turns that claimed success the true state contradicts (must be 0)
    false_successes: int = 0
    #: the last flight's failure category (``blocked``, ``sensor_dropout``, ...), None on success
    failure: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "world": self.world, "realizable": self.realizable,
                "success": self.success, "path": self.path, "timings": self.timings,
                "replans": self.replans, "false_successes": self.false_successes, "failure": self.failure,
                "expected": dict(self.expected), "as_expected": self.as_expected,
                "mismatches": self.mismatches, "run_dir": self.run_dir,
                "turns": [t.to_json() for t in self.turns]}


def load_scenario_config(path: str | Path, overrides: Sequence[str] = ()) -> dict[str, Any]:
    cfg = load_config(path, SCENARIO_SCHEMA, overrides)
    cfg["_source"] = str(path)
    if not cfg["scenarios"] and not cfg["suite"]:
        raise ConfigError(f"{path}: needs a 'scenarios' list or a 'suite' section")
    _check_faults(cfg["simulation"]["faults"], f"{path}: simulation.faults")
    return cfg


def _check_faults(faults: Any, where: str) -> None:
    """Fault settings are checked when the config is read, not when the first mission flies."""
    from pipeline.sim.faults import FaultScenario, ScenarioError

    try:
        FaultScenario.from_config(faults or None)
    except ScenarioError as e:
        raise ConfigError(f"{where}: {str(e).removeprefix('faults: ')}") from None


def parse_scenarios(cfg: Mapping[str, Any]) -> list[ScenarioSpec]:
    """Validate the ``scenarios`` list (key paths in every error)."""
    source = cfg.get("_source", "scenario config")
    out: list[ScenarioSpec] = []
    names: set[str] = set()
    if not isinstance(cfg["scenarios"], list):
        raise ConfigError(f"{source}: scenarios: must be a list")
    for i, entry in enumerate(cfg["scenarios"]):
        key = f"scenarios[{i}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{source}: {key}: must be a mapping with name, world, utterances")
        unknown = sorted(set(entry) - _SCENARIO_KEYS)
        if unknown:
            raise ConfigError(f"{source}: {key}.{unknown[0]}: unknown key; allowed: {sorted(_SCENARIO_KEYS)}")
        for req in ("name", "world", "utterances"):
            if req not in entry:
                raise ConfigError(f"{source}: {key}.{req}: is required")
        name = str(entry["name"])
        if name in names:
            raise ConfigError(f"{source}: {key}.name: duplicate scenario name {name!r}")
        names.add(name)
        utts = entry["utterances"]
        if isinstance(utts, str):
            utts = [utts]
        if not isinstance(utts, list) or not utts or not all(isinstance(u, str) for u in utts):
            raise ConfigError(f"{source}: {key}.utterances: must be a non-empty list of strings")
        expect = entry.get("expect", {}) or {}
        if not isinstance(expect, Mapping) or set(expect) - _EXPECT_KEYS:
            bad = sorted(set(expect) - _EXPECT_KEYS) if isinstance(expect, Mapping) else ["<not a mapping>"]
            raise ConfigError(f"{source}: {key}.expect.{bad[0]}: unknown; allowed: {sorted(_EXPECT_KEYS)}")
        try:
            world = resolve_world(entry["world"], [Path(source).parent])
        except Exception as e:
            raise ConfigError(f"{source}: {key}.world: {e}") from None
        true_world = None
        if entry.get("true_world") is not None:
            try:
                true_world = resolve_world(entry["true_world"], [Path(source).parent])
            except Exception as e:
                raise ConfigError(f"{source}: {key}.true_world: {e}") from None
        if entry.get("faults") is not None:
            _check_faults(entry["faults"], f"{source}: {key}.faults")
        out.append(ScenarioSpec(name, world, tuple(utts), dict(expect), entry.get("faults"), true_world))
    return out


def load_or_train_grounder(cfg: Mapping[str, Any], log: Callable[[str], None] = print):
    """The scenario's model: loaded from ``model.dir``, or trained there first if missing."""
    from train.config import load_train_config, resolve_path
    from train.grounder import Grounder

    model_dir = resolve_path(cfg["model"]["dir"])
    if not model_dir.is_absolute() and not model_dir.exists():
        model_dir = repo_root() / model_dir      # a model to train goes into the checkout
    if (model_dir / "model.json").exists() or not cfg["model"]["train_if_missing"]:
        return Grounder.load(model_dir)
    from train.fit import train_grounder

    tcfg = load_train_config(resolve_path(cfg["model"]["train_config"]))
    log(f"no model in {model_dir}: training one from {cfg['model']['train_config']}")
    grounder, _ = train_grounder(tcfg)
    grounder.save(model_dir)
    return grounder


def _simulation(cfg: Mapping[str, Any], faults: Mapping[str, Any] | None) -> SimulationOptions:
    from pipeline.sim.geometry import load_station

    sim = cfg["simulation"]
    station = load_station(sim["station"]) if sim["station"] else None
    return SimulationOptions(enabled=bool(sim["enabled"]), flight_mode=sim["flight_mode"],
                             faults=dict(faults if faults is not None else sim["faults"]) or None,
                             station=station)


def false_successes(turns: Sequence[Turn], world: World) -> int:
    """Turns whose claimed success the simulator's true state contradicts: a navigation that did
    not end in its capsule, a pickup whose object is not truly held. A turn that flew nothing ("I
    am already in Columbus") is judged on the true state the last flight left (or the start)."""
    state_capsule = world.robot_capsule
    held: frozenset[str] = frozenset(o.id for o in world.objects if world.robot and o.inside == world.robot)
    bad = 0
    for t in turns:
        if t.mission is not None:
            state_capsule, held = t.mission.final_state.capsule, t.mission.final_state.holding
        if t.success is not True or t.goal is None:
            continue
        action, target = t.goal
        truly = state_capsule == target if action == "navigate" else target in held
        bad += not truly
    return bad


def check_expectations(result: ScenarioResult) -> list[str]:
    exp = result.expected
    bad = []
    if "replans" in exp and result.replans != int(exp["replans"]):
        bad.append(f"replans {result.replans} != expected {exp['replans']}")
    if "failure" in exp and result.failure != exp["failure"]:
        bad.append(f"failure {result.failure} != expected {exp['failure']}")
    if result.false_successes:
        bad.append(f"{result.false_successes} false success(es): claimed, not reached on the true state")
    if "realizable" in exp and result.realizable != exp["realizable"]:
        bad.append(f"realizable {result.realizable} != expected {exp['realizable']}")
    if "success" in exp and result.success != exp["success"]:
        bad.append(f"success {result.success} != expected {exp['success']}")
    if "path" in exp and list(result.path) != list(exp["path"]):
        bad.append(f"path {result.path} != expected {list(exp['path'])}")
    if "question" in exp:
        asked = [t.question for t in result.turns if t.question]
        want = str(exp["question"]).lower()
        if not any(want in (q or "").lower() for q in asked):
            bad.append(f"no question containing {exp['question']!r} (asked: {asked})")
    if "reply_contains" in exp:
        text = " ".join(t.reply for t in result.turns).lower()
        if str(exp["reply_contains"]).lower() not in text:
            bad.append(f"no reply contains {exp['reply_contains']!r}")
    return bad


STAGES = ("grounding_ms", "spec_ms", "realizability_ms", "strategy_ms", "flight_sim_s", "wall_ms")


def run_scenario(spec: ScenarioSpec, grounder: Any, cfg: Mapping[str, Any], run_dir: Path) -> ScenarioResult:
    session = Session(grounder, spec.world, run_dir=run_dir, simulation=_simulation(cfg, spec.faults),
                      encoding=cfg["encoding"], true_world=spec.true_world)
    turns = [session.handle(u) for u in spec.utterances]
    commands = [t for t in turns if t.realizable is not None]
    last = commands[-1] if commands else None
    flown = [t for t in turns if t.mission is not None]
    timings: dict[str, float] = {}
    for key in STAGES:
        vals = [t.timings[key] for t in turns if key in t.timings]
        if vals:
            timings[key] = round(sum(vals), 4)
    timings["startup_ms"] = session.startup_ms
    result = ScenarioResult(
        name=spec.name, world=spec.world.name, turns=turns,
        realizable=last.realizable if last is not None else None,
        success=bool(last is not None and last.success),
        path=list(flown[-1].path) if flown else [],
        timings=timings, expected=spec.expect, as_expected=None, mismatches=[], run_dir=str(run_dir),
        replans=sum(len(t.replans) for t in turns),
        false_successes=false_successes(turns, spec.true_world or spec.world),
        failure=(flown[-1].failure_reason or "").split(":", 1)[0] or None if flown else None)
    if spec.expect:
        result.mismatches = check_expectations(result)
        result.as_expected = not result.mismatches
    atomic_write_text(run_dir / "result.json", json.dumps(result.to_json(), indent=2))
    return result


def format_table(results: Sequence[ScenarioResult]) -> str:
    heads = ["scenario", "realizable", "success", "replans", "false successes", "failure", "path",
             "ground ms", "spec ms", "realiz. ms", "strategy ms", "flight s", "wall ms", "as expected"]
    rows = []
    for r in results:
        t = r.timings
        rows.append([r.name, str(r.realizable), str(r.success), str(r.replans), str(r.false_successes),
                     r.failure or "-", " > ".join(r.path) or "-",
                     f"{t.get('grounding_ms', 0):.2f}", f"{t.get('spec_ms', 0):.2f}",
                     f"{t.get('realizability_ms', 0):.2f}", f"{t.get('strategy_ms', 0):.2f}",
                     f"{t.get('flight_sim_s', 0):.1f}", f"{t.get('wall_ms', 0):.0f}",
                     "-" if r.as_expected is None else ("yes" if r.as_expected else "NO")])
    lines = ["| " + " | ".join(heads) + " |", "|" + "|".join("---" for _ in heads) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def format_dialogue(result: ScenarioResult) -> str:
    lines = [f"## {result.name} ({result.world})"]
    for t in result.turns:
        lines.append(f"  operator: {t.utterance}")
        lines.append(f"  grounded: {' '.join(t.symbols) or '-'} ({t.kind})")
        lines.append(f"  robot:    {t.reply}")
    return "\n".join(lines)


def logged_config(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """A scenario config as it is logged to mlflow: without the loader's own keys (``_source``)."""
    return {k: v for k, v in cfg.items() if not k.startswith("_")}


@contextlib.contextmanager
def tracked_run(cfg: Mapping[str, Any], run_name: str, command: str, config_artifact: str) -> Iterator[None]:
    """The mlflow run of ``dcg scenario`` (a scenario file or a generated suite): in the config's
    experiment and store, tagged with ``command``, the config logged as params and as the artifact
    ``config_artifact``."""
    from . import tracking

    with tracking.run(cfg["mlflow"]["experiment"], run_name=run_name, tracking_uri=cfg["mlflow"]["tracking_uri"],
                      tags={"command": command}):
        tracking.log_config(logged_config(cfg), config_artifact)
        yield


def run_scenario_file(cfg: Mapping[str, Any], *, use_mlflow: bool = True,
                      log: Callable[[str], None] = print) -> list[ScenarioResult]:
    """Run every scenario of a config; log to mlflow; write results under output_dir."""
    specs = parse_scenarios(cfg)
    out = Path(cfg["output_dir"])
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = out / stamp

    def body() -> list[ScenarioResult]:
        grounder = load_or_train_grounder(cfg, log)
        results = [run_scenario(s, grounder, cfg, base / s.name) for s in specs]
        summary = [r.to_json() for r in results]
        atomic_write_text(base / "results.json", json.dumps(summary, indent=2))
        atomic_write_text(base / "table.md", format_table(results) + "\n")
        return results

    if not use_mlflow:
        return body()
    import mlflow

    from . import tracking

    with tracked_run(cfg, f"scenario:{cfg['name'] or Path(cfg['_source']).stem}", "scenario", "scenario.yaml"):
        results = body()
        for r in results:
            metrics = {f"{r.name}.{k}": float(v) for k, v in r.timings.items()}
            metrics[f"{r.name}.success"] = float(r.success)
            metrics[f"{r.name}.replans"] = float(r.replans)
            metrics[f"{r.name}.false_successes"] = float(r.false_successes)
            if r.realizable is not None:
                metrics[f"{r.name}.realizable"] = float(r.realizable)
            if r.as_expected is not None:
                metrics[f"{r.name}.as_expected"] = float(r.as_expected)
            mlflow.log_metrics(metrics)
        mlflow.log_metric("as_expected_all", float(all(r.as_expected is not False for r in results)))
        mlflow.log_metrics({"false_successes": float(sum(r.false_successes for r in results)),
                            "replans": float(sum(r.replans for r in results)),
                            "task_success_rate": sum(r.success for r in results) / max(1, len(results))})
        tracking.log_dir(base, artifact_path="scenarios")
    return results
