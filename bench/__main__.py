"""Run every stage's benchmark and collect their tables in one report.

    python -m bench            # full figures (minutes)
    python -m bench --quick    # under a minute: small sizes, few repeats
    python -m bench --only grounding synthesis

Each ``bench/bench_<stage>.py`` is a standalone script that prints markdown
tables and writes CSV (and plots) to ``bench/results/``. They run as separate
processes so one stage's memory and BDD managers never skew another's figures.
The combined output goes to ``bench/results/REPORT.md`` with the machine and
software versions.
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"


def machine_description() -> str:
    import importlib.metadata as md

    try:
        cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                    if line.startswith("model name")), platform.processor())
    except OSError:
        cpu = platform.processor()
    import os

    versions = []
    for pkg in ("numpy", "scipy", "scikit-learn", "nltk", "dd", "mlflow", "torch", "omega"):
        try:
            versions.append(f"{pkg} {md.version(pkg)}")
        except md.PackageNotFoundError:
            pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()} {platform.release()}; " + ", ".join(versions))


def stages() -> dict[str, Path]:
    return {p.stem[len("bench_"):]: p for p in sorted(HERE.glob("bench_*.py"))}


def main(argv: list[str] | None = None) -> int:
    available = stages()
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes and few repeats (under a minute)")
    ap.add_argument("--only", nargs="+", choices=sorted(available), help="run only these stages")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per stage (default: none, 120 with --quick)")
    args = ap.parse_args(argv)
    RESULTS.mkdir(parents=True, exist_ok=True)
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
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=HERE.parent)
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
    (RESULTS / ("REPORT.quick.md" if args.quick else "REPORT.md")).write_text("\n".join(sections))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
