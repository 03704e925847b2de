"""Run every stage's benchmark and collect their tables in one report.

    python -m bench            # full figures (minutes)
    python -m bench --quick    # under a minute: small sizes, few repeats
    python -m bench --only grounding synthesis

Each ``bench/bench_<stage>.py`` is a standalone script that prints markdown
tables and writes CSV (and plots) to ``bench/results/`` (or ``--out DIR``, passed
to every stage as ``$DCG_BENCH_OUT``). They run one after another as separate
processes so one stage's memory and BDD managers never skew another's figures.
The combined output goes to ``REPORT.md`` (``REPORT.quick.md``) in that folder,
with the machine and software versions. A ``--quick`` run writes only files
marked ``.quick`` / ``_quick``, so it never overwrites the full run's CSV and plots.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from bench.common import OUT_ENV, machine_description, results_dir  # noqa: E402,F401  (re-exported)

RESULTS = HERE / "results"


def stages() -> dict[str, Path]:
    return {p.stem[len("bench_"):]: p for p in sorted(HERE.glob("bench_*.py"))}


def main(argv: list[str] | None = None) -> int:
    available = stages()
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes and few repeats (under a minute)")
    ap.add_argument("--only", nargs="+", choices=sorted(available), help="run only these stages")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per stage (default: none, 120 with --quick)")
    ap.add_argument("--out", type=Path, default=None,
                    help=f"folder for CSV, plots and the report (default bench/results/ or ${OUT_ENV})")
    args = ap.parse_args(argv)
    env = dict(os.environ)
    if args.out is not None:
        env[OUT_ENV] = str(args.out.resolve())
        os.environ[OUT_ENV] = env[OUT_ENV]
    out_dir = results_dir()
    t_start = time.perf_counter()
    chosen = args.only or list(available)
    timeout = args.timeout or (120.0 if args.quick else None)
    sections = [f"# Benchmark report{' (quick)' if args.quick else ''}\n",
                f"Machine: {machine_description()}\n"]
    failures = 0
    for name in chosen:
        cmd = [sys.executable, str(available[name])] + (["--quick"] if args.quick else [])
        print(f"== {name}: {' '.join(cmd[1:])}", flush=True)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=HERE.parent, env=env)
            out, rc = proc.stdout, proc.returncode
            err = proc.stderr
        except subprocess.TimeoutExpired as e:
            out, rc, err = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or ""), -1, "timed out"
        elapsed = time.perf_counter() - t0
        print(out, end="" if out.endswith("\n") else "\n")
        if rc != 0:
            failures += 1
            print(f"!! {name} failed (exit {rc}): {err.strip()[-2000:]}", file=sys.stderr)
        sections.append(f"## {name} ({elapsed:.1f} s{', FAILED' if rc else ''})\n\n{out}\n")
    total = time.perf_counter() - t_start
    sections.insert(2, f"Total {total:.1f} s for {len(chosen)} stages.\n")
    report = out_dir / ("REPORT.quick.md" if args.quick else "REPORT.md")
    report.write_text("\n".join(sections))
    print(f"== total {total:.1f} s; report {report}", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
