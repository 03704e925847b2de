"""Grounding and training figures of the DCG (latency, training time and memory, accuracy).

    .venv/bin/python bench/bench_grounding.py            # full figures (a few minutes)
    .venv/bin/python bench/bench_grounding.py --quick    # small sizes, few repeats

Measures, on one core:

* grounding latency per utterance (median over utterances of each one's median
  over repeats, p95, max), warm (the world's tables cached, as in a session),
  from the annotated tree and, when the model has a parser, from raw text
  (parse included, the parser's cache cleared before every repeat), for
  paper-size worlds (77-98 symbols, 5-7 phrases; the paper: 444 ms per command,
  634 ms per declaration; h2sl 1.75 s per example) and for a world of 1,000+
  symbols (the test trees grounded in their world grown with extra objects);
* training time on the paper's 14 examples, on the corpus's train split and on
  a 10,000-example synthetic corpus (``pipeline.synth_corpus.generate``), the
  last in a subprocess so its peak memory (max RSS) is its own;
* root and complete-tree accuracy with 95% Wilson intervals on dev/test/novel.

Wall-clock and CPU (process) time are both reported: on a shared machine the
CPU time is the figure that does not depend on other processes. Prints a
markdown table and writes ``bench/results/grounding.csv``.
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

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

RESULTS = HERE / "results"


def _quiet_threads() -> None:
    # One core, as the figures promise (numpy/BLAS threads off).
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def timed(fn, *args, **kwargs):
    w, c = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, (time.perf_counter() - w), (time.process_time() - c)


def quantiles(xs):
    xs = sorted(xs)
    if not xs:
        return float("nan"), float("nan"), float("nan")
    p95 = xs[min(len(xs) - 1, int(round(0.95 * (len(xs) - 1))))]
    return statistics.median(xs), p95, xs[-1]


def big_world(world, min_symbols: int):
    """``world`` plus generic cargo objects spread over its capsules until the space has
    ``min_symbols`` symbols; their names ('payload 7') match no word of the test utterances."""
    from dcg.space import build_symbol_space
    from dcg.world import WorldObject

    caps = list(world.capsules) or [None]
    i = 0
    w = world
    while len(build_symbol_space(w)) < min_symbols:
        for _ in range(8):
            cap = caps[i % len(caps)]
            base = cap.position if cap is not None and cap.position else (0.0, 0.0, 0.0)
            pos = (base[0] + 0.3 * (i % 5), base[1] + 0.25 * ((i // 5) % 5), base[2] + 0.2 * (i % 3))
            w = w.with_object(WorldObject(id=f"payload_{i}", type="payload", names=(f"payload {i}",),
                                          position=pos, inside=cap.id if cap is not None else None))
            i += 1
    return w


def latency(grounder, examples, repeats: int, parse: bool, world_of=lambda e: e.world):
    """Per-utterance median latencies (wall ms, CPU ms) and the number right at the root."""
    walls, cpus, right = [], [], 0
    parser = grounder.parser
    for ex in examples:
        world = world_of(ex)
        run = (lambda: grounder.ground(ex.utterance, world)) if parse else (
            lambda: grounder.ground_tree(ex.tree, world, ex.utterance))
        g = run()   # warm: the world's space and tables are built once per session
        right += tuple(g.root) == tuple(ex.tree.groundings)
        w_s, c_s = [], []
        for _ in range(repeats):
            if parse and hasattr(parser, "clear_cache"):
                parser.clear_cache()
            _, w, c = timed(run)
            w_s.append(w * 1e3)
            c_s.append(c * 1e3)
        walls.append(statistics.median(w_s))
        cpus.append(statistics.median(c_s))
    return walls, cpus, right


def synthetic_worker(n: int, seed: int) -> None:
    """Train on n synthetic examples; print one JSON line with times and peak memory."""
    _quiet_threads()
    from pipeline.synth_corpus import generate
    from train.config import load_train_config
    from train.fit import train_grounder

    t0 = time.perf_counter()
    examples = generate(n, seed)
    gen_s = time.perf_counter() - t0
    cfg = load_train_config()
    (_, report), wall, cpu = timed(train_grounder, cfg, None, examples, fit_parser=True)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps({"n": n, "generate_s": gen_s, "train_wall_s": wall, "train_cpu_s": cpu,
                      "featurize_s": report.featurize_s, "fit_s": report.fit_s, "parser_s": report.parser_s,
                      "rows": report.n_rows, "unique_rows": report.n_unique_rows,
                      "features": report.n_features, "max_rss_mb": rss}))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes, few repeats")
    ap.add_argument("--repeats", type=int, default=None, help="timed repeats per utterance")
    ap.add_argument("--synthetic", type=int, default=None, help="synthetic corpus size (default 10000)")
    ap.add_argument("--synthetic-worker", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.synthetic_worker is not None:
        synthetic_worker(args.synthetic_worker, 0)
        return 0
    _quiet_threads()
    from dcg.corpus import load_corpus
    from eval.metrics import Record, root_accuracy, tree_accuracy
    from train.config import load_train_config
    from train.fit import select_examples, train_grounder

    repeats = args.repeats or (3 if args.quick else 15)
    n_synth = args.synthetic if args.synthetic is not None else (1000 if args.quick else 10000)
    rows: list[dict] = []

    def add(measure, value, unit, n="", note=""):
        rows.append({"measure": measure, "value": value, "unit": unit, "n": n, "note": note})

    corpus = load_corpus(ROOT / "data" / "corpus")
    cfg = load_train_config()
    # --- training: paper scale ---------------------------------------------------------
    paper = corpus.tagged("paper")
    times = [timed(train_grounder, cfg, corpus, paper)[1:] for _ in range(1 if args.quick else 5)]
    add("train paper corpus (14 examples, parser incl.)", statistics.median(t[0] for t in times), "s wall",
        len(paper), f"CPU {statistics.median(t[1] for t in times):.3f} s; median of {len(times)}")
    # --- training: the corpus's train split -----------------------------------------------
    train_ex = select_examples(corpus, cfg["corpus"]["train_splits"], cfg["corpus"], cfg["seed"])
    (grounder, report), wall, cpu = timed(train_grounder, cfg, corpus, train_ex)
    add("train corpus train split", wall, "s wall", len(train_ex),
        f"CPU {cpu:.2f} s; {report.n_features} features, {report.n_unique_rows}/{report.n_rows} distinct rows")
    # --- latency -----------------------------------------------------------------------
    test = corpus.split("test") if "test" in corpus.splits else train_ex
    sizes = {id(e): (len(corpus.space(e.world)), len(e.tree)) for e in test}
    paper_size = [e for e in test if 77 <= sizes[id(e)][0] <= 98 and 5 <= sizes[id(e)][1] <= 7]
    if not paper_size:
        paper_size = test
    for e in test:
        grounder.use_space(e.world, corpus.space(e.world))
    syms = statistics.mean(sizes[id(e)][0] for e in paper_size)
    phr = statistics.mean(sizes[id(e)][1] for e in paper_size)
    walls, cpus, right = latency(grounder, paper_size, repeats, parse=False)
    p50, p95, mx = quantiles(walls)
    add("ground tree, paper-size world: p50", p50, "ms wall", len(paper_size),
        f"CPU p50 {quantiles(cpus)[0]:.3f} ms; p95 {p95:.3f}, max {mx:.3f} ms wall; "
        f"{syms:.0f} symbols, {phr:.1f} phrases on average")
    if grounder.parser is not None:
        walls, cpus, _ = latency(grounder, paper_size, repeats, parse=True)
        p50, p95, mx = quantiles(walls)
        add("ground text (parse incl.), paper-size world: p50", p50, "ms wall", len(paper_size),
            f"CPU p50 {quantiles(cpus)[0]:.3f} ms; p95 {p95:.3f}, max {mx:.3f} ms wall")
    bigs = {}
    for e in test:
        if id(e.world) not in bigs:
            bigs[id(e.world)] = big_world(e.world, 1000)
    big_sizes = [len(grounder.space(bigs[id(e.world)])) for e in test]
    walls, cpus, right_big = latency(grounder, test, max(2, repeats // 3), parse=False,
                                     world_of=lambda e: bigs[id(e.world)])
    p50, p95, mx = quantiles(walls)
    add("ground tree, 1000+ symbol world: p50", p50, "ms wall", len(test),
        f"CPU p50 {quantiles(cpus)[0]:.3f} ms; p95 {p95:.3f}, max {mx:.3f} ms; "
        f"{min(big_sizes)}-{max(big_sizes)} symbols; root right {right_big}/{len(test)}")
    # --- accuracy ----------------------------------------------------------------------
    for split in ("dev", "test", "novel"):
        if split not in corpus.splits:
            continue
        exs = corpus.split(split)
        records = []
        for e in exs:
            grounder.use_space(e.world, corpus.space(e.world))
            g = grounder.ground_tree(e.tree, e.world, e.utterance)
            records.append(Record(e.id, e.tree, g.tree, g.latency_ms, g.kind))
        ra, ta = root_accuracy(records), tree_accuracy(records)
        add(f"root accuracy, {split}", ra.value, "fraction", ra.n,
            f"95% Wilson CI [{ra.low:.3f}, {ra.high:.3f}]; complete tree {ta.value:.3f} [{ta.low:.3f}, {ta.high:.3f}]")
        if grounder.parser is not None:
            records = []
            for e in exs:
                g = grounder.ground(e.utterance, e.world)
                records.append(Record(e.id, e.tree, g.tree, g.latency_ms, g.kind))
            ra = root_accuracy(records)
            add(f"root accuracy from text (parsed), {split}", ra.value, "fraction", ra.n,
                f"95% Wilson CI [{ra.low:.3f}, {ra.high:.3f}]")
    # --- training: synthetic 10k in its own process ------------------------------------------
    proc = subprocess.run([sys.executable, __file__, "--synthetic-worker", str(n_synth)],
                          capture_output=True, text=True, cwd=ROOT)
    if proc.returncode == 0:
        s = json.loads(proc.stdout.strip().splitlines()[-1])
        add(f"train synthetic corpus ({n_synth} examples, parser incl.)", s["train_wall_s"], "s wall", n_synth,
            f"CPU {s['train_cpu_s']:.1f} s (featurise {s['featurize_s']:.1f}, fit {s['fit_s']:.1f}, "
            f"parser {s['parser_s']:.1f} s wall); {s['features']} features, "
            f"{s['unique_rows']}/{s['rows']} distinct rows")
        add(f"train synthetic corpus ({n_synth} examples): peak memory", s["max_rss_mb"], "MB max RSS", n_synth,
            "whole process, corpus generation included")
    else:
        add(f"train synthetic corpus ({n_synth} examples)", float("nan"), "s", n_synth,
            "failed: " + proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed")
    # --- report ------------------------------------------------------------------------
    load = os.getloadavg()
    print(f"### DCG grounding ({'quick' if args.quick else 'full'}; load average {load[0]:.1f} "
          f"on {os.cpu_count()} cores)\n")
    print("| measure | value | unit | n | note |")
    print("|---|---|---|---|---|")
    for r in rows:
        v = r["value"]
        print(f"| {r['measure']} | {v:.4g} | {r['unit']} | {r['n']} | {r['note']} |")
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / ("grounding.quick.csv" if args.quick else "grounding.csv")
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["measure", "value", "unit", "n", "note"])
        w.writeheader()
        w.writerows(rows)
    print(f"\nwritten {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
