"""Start-up: whole-process wall and CPU time of the commands a user types most.

    python bench/bench_startup.py [--model DIR] [--world iss] [--repeats 11] [--quick] [--json]

Each command runs as its own process, as from a shell (the venv's ``dcg`` script), once to
warm the page cache and then ``--repeats`` times; a row reports the median, minimum and
maximum wall time, the median CPU time (user + system of the child, which a loaded machine
changes much less than wall time), the load average when the row started, and the issue's
budget: ``dcg --help`` at most 0.3 s, ``dcg ground --model M --world W "go to the columbus
capsule"`` at most 1.0 s of wall time. ``python -c pass`` is the interpreter's own floor.

The model is ``--model DIR`` (default ``runs/models/default``, what ``dcg train`` writes);
its size matters (loading its weights is part of the start-up), so the CSV names it and its
size. ``--quick`` (2 runs, no warm-up) without ``--model`` trains a throwaway model on the paper's
14 examples.
Writes ``startup.csv`` (``startup.quick.csv`` with ``--quick``) to the results folder.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.common import machine_line, quick_name, results_dir, write_csv  # noqa: E402

UTTERANCE = "go to the columbus capsule"
#: the issue's budgets, seconds of wall time for the whole process
HELP_BUDGET_S = 0.3
GROUND_BUDGET_S = 1.0
DEFAULT_MODEL = ROOT / "runs" / "models" / "default"


@dataclass(frozen=True)
class Row:
    command: str
    repeats: int
    wall_median_s: float
    wall_min_s: float
    wall_max_s: float
    cpu_median_s: float
    budget_s: float | None
    within_budget: bool | None
    load_1min: float
    model: str
    model_mb: float | None


def dcg_command() -> list[str]:
    """The venv's ``dcg`` script (what a user runs), else the module."""
    script = Path(sys.executable).parent / "dcg"
    return [str(script)] if script.exists() else [sys.executable, "-m", "pipeline.cli"]


def time_once(cmd: list[str]) -> tuple[float, float]:
    """Wall and CPU (user + system) seconds of one run of ``cmd``; a failure is an error."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, stdin=subprocess.DEVNULL, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()[-800:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def measure(label: str, cmd: list[str], repeats: int, budget: float | None, model: Path | None,
            warm_up: bool = True) -> Row:
    if warm_up:
        time_once(cmd)                               # warm the page cache
    load = os.getloadavg()[0]
    walls, cpus = zip(*(time_once(cmd) for _ in range(repeats)))
    median = statistics.median(walls)
    size = None if model is None else sum(p.stat().st_size for p in model.rglob("*") if p.is_file()) / 1e6
    return Row(label, repeats, round(median, 3), round(min(walls), 3), round(max(walls), 3),
               round(statistics.median(cpus), 3), budget, None if budget is None else median <= budget,
               round(load, 2), "" if model is None else str(model), None if size is None else round(size, 1))


def _throwaway_model(where: Path) -> Path:
    out = where / "paper_model"
    subprocess.run(dcg_command() + ["train", "--no-mlflow", "--quiet", "--set", "corpus.tags=[paper]",
                                    "--set", "corpus.path=data/corpus/train.jsonl", "--set", f"output_dir={out}"],
                   cwd=ROOT, check=True, capture_output=True, stdin=subprocess.DEVNULL)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=Path, default=None,
                    help=f"the model dcg ground loads (default {DEFAULT_MODEL.relative_to(ROOT)})")
    ap.add_argument("--world", default="iss", help="the world dcg ground uses (default iss)")
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--quick", action="store_true",
                    help="2 repeats, no warm-up; a throwaway model if none is given")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = ap.parse_args(argv)
    repeats = 2 if args.quick else args.repeats
    warm = not args.quick            # a smoke run: no warm-up (the suite's quick test has a time limit)
    with tempfile.TemporaryDirectory(prefix="bench_startup_") as tmp:
        model = args.model
        if model is None:
            if args.quick:
                model = _throwaway_model(Path(tmp))
            elif (DEFAULT_MODEL / "model.json").is_file():
                model = DEFAULT_MODEL
            else:
                ap.error(f"no model at {DEFAULT_MODEL}: train one (dcg train) or pass --model DIR")
        if not (model / "model.json").is_file():
            ap.error(f"--model {model}: not a model directory (no model.json); dcg train writes one")
        dcg = dcg_command()
        rows = [measure("python -c pass", [sys.executable, "-c", "pass"], repeats, None, None, warm),
                measure("dcg --help", dcg + ["--help"], repeats, HELP_BUDGET_S, None, warm),
                measure(f'dcg ground --model M --world {args.world} "{UTTERANCE}"',
                        dcg + ["ground", "--model", str(model), "--world", args.world, UTTERANCE],
                        repeats, GROUND_BUDGET_S, model, warm)]
    write_csv(results_dir() / quick_name("startup.csv", args.quick), [asdict(r) for r in rows])
    if args.json:
        print(json.dumps([asdict(r) for r in rows], indent=1))
        return 0
    print(f"{machine_line()}\n")
    print(f"Whole-process start-up, {repeats} runs{' after one warm-up' if warm else ''}; model "
          f"{rows[-1].model} ({rows[-1].model_mb} MB).\n")
    print("| command | wall median s (min-max) | CPU median s | budget s | met | load (1 min) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        met = "" if r.within_budget is None else ("yes" if r.within_budget else "**no**")
        print(f"| `{r.command}` | {r.wall_median_s:.3f} ({r.wall_min_s:.3f}-{r.wall_max_s:.3f}) | "
              f"{r.cpu_median_s:.3f} | {'' if r.budget_s is None else r.budget_s} | {met} | {r.load_1min} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
