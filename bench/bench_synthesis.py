#!/usr/bin/env python
"""Benchmark of the GR(1) synthesiser (pipeline.synthesis) next to slugs and omega.

Every (spec, engine) pair runs in its own subprocess so its peak memory
(``ru_maxrss``, which also counts CUDD's C allocations) is its own. Reported:
median and spread (min..max) of ``--repeats`` runs of

* ``ours``: parse + BDD build + realizability fixpoint (fresh BDD manager), wall
  and CPU time, and the same plus symbolic strategy extraction (``total``);
* ``omega``: ``omega.games.gr1`` on the same BDDs (``solve_streett_game`` +
  initial condition; Mealy, no strategy), where it finishes within the timeout;
* ``slugs``: its time and peak memory from ``expected.tsv`` (reference folder).

Usage::

    .venv/bin/python bench/bench_synthesis.py --quick        # small specs + amba_2
    .venv/bin/python bench/bench_synthesis.py                # + AMBA 3..5
    .venv/bin/python bench/bench_synthesis.py --specs amba_3 amba_4 --repeats 3

Writes a markdown table to stdout and, to ``bench/results/`` (or ``$DCG_BENCH_OUT``),
``bench_synthesis_<stamp>.csv``, ``bench_synthesis_latest.csv`` and the plot
``bench_synthesis.png``: our realizability CPU time per spec (median, range) as
bars against slugs' recorded time (a dashed mark per spec: the time to beat)
and omega's CPU time. A ``--quick`` run writes ``bench_synthesis_quick_*.csv``
and ``bench_synthesis_quick.png`` instead, never the full run's files.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = Path(os.environ.get("DCG_GR1_REFERENCE", ROOT.parent / "shared" / "reference" / "gr1"))
FIXTURES = ROOT / "tests" / "fixtures" / "gr1"
RESULTS = Path(os.environ.get("DCG_BENCH_OUT") or Path(__file__).resolve().parent / "results")

SMALL = ["baby_network.slugsin", "fastslow_ICRA.slugsin", "multi_robot_scenario.compiled.slugsin",
         "networks.slugsin", "water_reservoir.compiled.slugsin", "robot_3capsules.slugsin",
         "amba_2.slugsin"]
FULL = SMALL + ["amba_3.slugsin", "amba_4.slugsin", "amba_5.slugsin"]
#: --quick: one unrealizable spec, the paper-size robot spec and the smallest arbiter.
QUICK = ["baby_network.slugsin", "robot_3capsules.slugsin", "amba_2.slugsin"]


def spec_path(name: str) -> Path:
    for base in (REFERENCE / "slugs_examples", REFERENCE / "amba", FIXTURES):
        if (base / name).exists():
            return base / name
    raise SystemExit(f"spec {name} not found under {REFERENCE} or {FIXTURES}")


def slugs_reference() -> dict[str, tuple[float, float]]:
    path = REFERENCE / "expected.tsv"
    if not path.exists():
        return {}
    with open(path) as fh:
        return {Path(r["spec"]).name: (float(r["slugs_seconds"]), float(r["slugs_peak_MB"]))
                for r in csv.DictReader(fh, delimiter="\t")}


# ---------------------------------------------------------------------------
# Workers (run in a subprocess)
# ---------------------------------------------------------------------------

def _worker_ours(path: Path, repeats: int, cooperative: bool) -> dict:
    sys.path.insert(0, str(ROOT))
    from pipeline.synthesis import load_spec
    from pipeline.synthesis.fixpoint import initially_winning, solve_cooperative, solve_gr1
    from pipeline.synthesis.game import build_game
    from pipeline.synthesis.bdd import resolve_backend
    from pipeline.synthesis.strategy import SymbolicStrategy
    import pipeline.synthesis.structured  # noqa: F401  (imports outside the timing)
    resolve_backend()
    real, total, cpu, answer = [], [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        spec = load_spec(path)
        game = build_game(spec, fresh_manager=True)
        sol = solve_cooperative(game) if cooperative else solve_gr1(game)
        answer = initially_winning(game, sol.winning, False)
        t1, c1 = time.perf_counter(), time.process_time()
        if answer:
            SymbolicStrategy(game, sol)
        t2 = time.perf_counter()
        real.append(t1 - t0)
        cpu.append(c1 - c0)
        total.append(t2 - t0)
        del game, sol
    return {"realizable": answer, "realizability": real, "realizability_cpu": cpu, "total": total}


def _worker_omega(path: Path, repeats: int) -> dict:
    sys.path.insert(0, str(ROOT))
    from omega.games import gr1
    from omega.symbolic import temporal as trl

    from pipeline.synthesis import load_spec
    from pipeline.synthesis.formula import Algebra
    from pipeline.synthesis.spec import check_spec
    times, cpu, answer = [], [], None
    import dd.cudd  # noqa: F401  (imports outside the timing)
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        spec = load_spec(path)
        checked = check_spec(spec)
        aut = trl.Automaton()
        aut.declare_variables(**{v: "bool" for v in spec.inputs + spec.outputs})
        aut.varlist = {"env": list(spec.inputs), "sys": list(spec.outputs)}
        aut.prime_varlists()
        bdd = aut.bdd
        alg = Algebra(var=bdd.var, const=lambda b: bdd.true if b else bdd.false, neg=lambda a: ~a,
                      conj=lambda a, b: a & b, disj=lambda a, b: a | b,
                      xor=lambda a, b: bdd.apply("xor", a, b))

        def conj(section):
            u = bdd.true
            for f in checked.formulas[section]:
                u &= f.evaluate(alg)
            return u
        for section in ("env_liveness", "sys_liveness"):
            for f in checked.formulas[section]:
                if any(v.endswith("'") for v in f.variables):
                    return {"error": "transition-based liveness (not supported by omega's GR(1))"}
        aut.init["env"] = conj("env_init")
        aut.init["sys"] = conj("sys_init")
        aut.action["env"] = conj("env_trans")
        aut.action["sys"] = conj("sys_trans")
        aut.win["<>[]"] = [~f.evaluate(alg) for f in checked.formulas["env_liveness"]] or [bdd.false]
        aut.win["[]<>"] = [f.evaluate(alg) for f in checked.formulas["sys_liveness"]] or [bdd.true]
        aut.moore = False
        aut.plus_one = False
        aut.qinit = r"\A \E"
        z, _, _ = gr1.solve_streett_game(aut)
        answer = gr1.is_realizable(z, aut)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return {"realizable": bool(answer), "realizability": times, "realizability_cpu": cpu, "total": times}


def worker_main(args: argparse.Namespace) -> None:
    path = Path(args.worker)
    if args.engine == "ours":
        out = _worker_ours(path, args.repeats, args.cooperative)
    else:
        out = _worker_omega(path, args.repeats)
    out["peak_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps(out))


def run_worker(name: str, engine: str, repeats: int, timeout: float, cooperative: bool = False) -> dict:
    cmd = [sys.executable, __file__, "--worker", str(spec_path(name)), "--engine", engine,
           "--repeats", str(repeats)] + (["--cooperative"] if cooperative else [])
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout:.0f} s"}
    if proc.returncode != 0:
        return {"error": (proc.stderr.strip().splitlines() or ["failed"])[-1][:120]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------

def _fmt(values: list[float] | None) -> str:
    if not values:
        return "-"
    med = statistics.median(values)
    return f"{med:.3f} ({min(values):.3f}..{max(values):.3f})"


def plot(path: Path, plot_rows: list[dict], repeats: int) -> Path | None:
    """Our realizability CPU time per spec against slugs' recorded time (the dashed mark) and omega's."""
    sys.path.insert(0, str(ROOT))
    from bench.common import save_bar_panels

    timed = [r for r in plot_rows if r["cpu"]]
    if not timed:
        return None
    med = [statistics.median(r["cpu"]) for r in timed]
    ratios = [f"{m / r['slugs']:.2f}x slugs" if r["slugs"] else "" for m, r in zip(med, timed)]
    panel = {"values": med, "lo": [min(r["cpu"]) for r in timed], "hi": [max(r["cpu"]) for r in timed],
             "label": "ours, CPU (median, range)", "logx": True, "annotate": ratios,
             "xlabel": "realizability time (s; log scale)",
             "marks": {"label": "slugs (its recorded time): the time to beat",
                       "values": [r["slugs"] for r in timed]}}
    if any(r["omega"] for r in timed):
        panel["points"] = {"label": "omega, CPU (median)",
                           "values": [statistics.median(r["omega"]) if r["omega"] else None for r in timed]}
    labels = [r["spec"].replace(".slugsin", "") + ("" if r["realizable"] else " (unrealizable)") for r in timed]
    return save_bar_panels(path, labels, [panel], title="GR(1) realizability: ours against slugs" + (" and omega" if "points" in panel else ""),
                           caption=f"Ours: parse + BDD build + realizability fixpoint on a fresh BDD manager, CPU "
                                   f"time of its own process, median and range of {repeats} run(s); the label "
                                   "is ours / slugs. slugs: its time from the reference's expected.tsv (CPU, "
                                   "this kind of machine). The goal is 0.8x slugs' time.")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="baby_network, the 3-capsule robot spec and amba_2")
    ap.add_argument("--specs", nargs="*", help="spec names (substrings of the default list or file names)")
    ap.add_argument("--repeats", type=int, default=None, help="runs per spec (default 5 quick, 3 full)")
    ap.add_argument("--no-omega", action="store_true", help="skip omega")
    ap.add_argument("--omega-timeout", type=float, default=300.0,
                    help="seconds per omega spec (omega runs once on specs slugs needs > 5 s for)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="seconds per spec for ours")
    ap.add_argument("--cooperative", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--engine", choices=("ours", "omega"), default="ours", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        args.repeats = args.repeats or 1
        worker_main(args)
        return 0

    names = QUICK if args.quick else FULL
    if args.specs:
        names = [n for n in FULL if any(s in n for s in args.specs)] or list(args.specs)
    repeats = args.repeats or 3
    slugs = slugs_reference()
    try:
        import omega  # noqa: F401
        have_omega = not args.no_omega
    except ImportError:
        have_omega = False

    rows, plot_rows = [], []
    for name in names:
        ours = run_worker(name, "ours", repeats, args.timeout)
        s_time, s_mem = slugs.get(name, (None, None))
        # omega is much slower on the large specs: one run there
        om_repeats = 1 if (s_time or 0) > 5 else repeats
        om = run_worker(name, "omega", om_repeats, args.omega_timeout) if have_omega else {"error": "skipped"}
        med = statistics.median(ours["realizability_cpu"]) if "realizability_cpu" in ours else None
        row = {
            "spec": name,
            "realizable": ours.get("realizable"),
            "ours_realizability_s": _fmt(ours.get("realizability")),
            "ours_realizability_cpu_s": _fmt(ours.get("realizability_cpu")),
            "ours_total_s": _fmt(ours.get("total")),
            "ours_peak_MB": f"{ours['peak_MB']:.0f}" if "peak_MB" in ours else ours.get("error", "-"),
            "slugs_s": f"{s_time:.2f}" if s_time is not None else "-",
            "slugs_peak_MB": f"{s_mem:.0f}" if s_mem is not None else "-",
            "ratio_vs_slugs": f"{med / s_time:.2f}" if med is not None and s_time else "-",
            "omega_s": _fmt(om.get("realizability")) if "realizability" in om else om.get("error", "-"),
            "omega_cpu_s": _fmt(om.get("realizability_cpu")) if "realizability_cpu" in om else "-",
            "omega_peak_MB": f"{om['peak_MB']:.0f}" if "peak_MB" in om else "-",
            "omega_agrees": (om.get("realizable") == ours.get("realizable")) if "realizable" in om else "-",
        }
        rows.append(row)
        plot_rows.append({"spec": name, "cpu": ours.get("realizability_cpu") or [],
                          "wall": ours.get("realizability") or [], "slugs": s_time,
                          "omega": om.get("realizability_cpu") or [], "realizable": ours.get("realizable")})
        print(f"# {name}: ours {row['ours_realizability_s']} s, slugs {row['slugs_s']} s, "
              f"omega {row['omega_s']}", file=sys.stderr, flush=True)

    cols = list(rows[0])
    print(f"Repeats per spec: {repeats}; times in seconds, median (min..max); wall-clock and CPU "
          f"(process) time; ratio = ours realizability CPU median / slugs (slugs reports CPU time).\n")
    print("| " + " | ".join(cols) + " |")
    print("|" + "|".join("---" for _ in cols) + "|")
    for row in rows:
        print("| " + " | ".join(str(row[c]) for c in cols) + " |")
    RESULTS.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    stem = "bench_synthesis_quick" if args.quick else "bench_synthesis"
    for target in (RESULTS / f"{stem}_{stamp}.csv", RESULTS / f"{stem}_latest.csv"):
        with open(target, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols)
            w.writeheader()
            w.writerows(rows)
    plot(RESULTS / f"{stem}.png", plot_rows, repeats)
    print(f"\nCSV: {RESULTS / f'{stem}_{stamp}.csv'}; plot {RESULTS / f'{stem}.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
