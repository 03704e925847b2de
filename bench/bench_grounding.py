"""Grounding and training figures of the DCG (latency, training time and memory, accuracy).

    .venv/bin/python bench/bench_grounding.py            # full figures (a few minutes)
    .venv/bin/python bench/bench_grounding.py --quick    # small sizes, few repeats

Measures, on one core:

* grounding latency per utterance (median over utterances of each one's median
  over repeats, p95, max), warm (the world's tables cached, as in a session),
  from the annotated tree and, when the model has a parser, from raw text
  (parse included, the parser's cache cleared before every repeat), for
  paper-size worlds (77-98 symbols, 5-7 phrases; the paper: 444 ms per command,
  634 ms per declaration; h2sl 1.75 s per example);
* grounding latency against symbol-space size (``--symbols``, default 50 to
  5,000): the test utterances with the smallest worlds, each world grown with
  cargo objects to the size, so sizes differ only in the extra symbols;
* grounding latency against utterance length (words), on the test split;
* training time on the paper's 14 examples and on the corpus's train split;
* training time and peak memory (max RSS) against synthetic corpus size
  (``dcg.corpora.synth.generate``; ``--corpus-sizes``, default 100, 1,000,
  10,000), each run in its own child process so its peak memory is its own;
* root and complete-tree accuracy with 95% Wilson intervals on dev/test/novel
  (quick: test).

Wall-clock and CPU (process) time are both reported: on a shared machine the
CPU time is the figure that does not depend on other processes. Prints
markdown tables (with the machine and versions) and writes
``grounding[.quick].csv``, ``grounding_symbols``, ``grounding_length`` and
``training_corpus_size`` CSV and PNG plots into ``bench/results/`` (or
``$DCG_BENCH_OUT``).
"""

from __future__ import annotations

import argparse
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
#: The grounding budget per utterance (the paper-size world), drawn on the latency plots.
BUDGET_MS = 1.0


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
    ``min_symbols`` symbols; their names ('payload 7') match no word of the test utterances.
    Objects are added in batches sized from the symbols each one has added so far."""
    from dcg.space import build_symbol_space
    from dcg.world import WorldObject

    caps = list(world.capsules) or [None]
    i = sum(1 for o in world.objects if o.id.startswith("payload_"))   # growing an already grown world
    w = world
    have = len(build_symbol_space(w))
    per_object = 20.0
    while have < min_symbols:
        batch = max(1, int(0.95 * (min_symbols - have) / per_object))
        for _ in range(batch):
            cap = caps[i % len(caps)]
            base = cap.position if cap is not None and cap.position else (0.0, 0.0, 0.0)
            pos = (base[0] + 0.3 * (i % 5), base[1] + 0.25 * ((i // 5) % 5), base[2] + 0.2 * (i % 3))
            w = w.with_object(WorldObject(id=f"payload_{i}", type="payload", names=(f"payload {i}",),
                                          position=pos, inside=cap.id if cap is not None else None))
            i += 1
        now = len(build_symbol_space(w))
        per_object = max(1.0, (now - have) / batch)
        have = now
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


def train_synthetic(n: int, seed: int) -> dict:
    """Train on ``n`` synthetic examples: times, sizes and the process's peak memory (max RSS MB)."""
    from dcg.corpora.synth import generate
    from train.config import load_train_config
    from train.fit import train_grounder

    cfg = load_train_config()
    t0 = time.perf_counter()
    examples = generate(n, seed)
    gen_s = time.perf_counter() - t0
    (_, report), wall, cpu = timed(train_grounder, cfg, None, examples, fit_parser=True)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"n": n, "generate_s": gen_s, "train_wall_s": wall, "train_cpu_s": cpu,
            "featurize_s": report.featurize_s, "fit_s": report.fit_s, "parser_s": report.parser_s,
            "rows": report.n_rows, "unique_rows": report.n_unique_rows, "features": report.n_features,
            "max_rss_mb": rss}


def synthetic_worker(sizes: list[int], seed: int) -> None:
    """Subprocess entry: one JSON line per size (trained in turn, ascending)."""
    _quiet_threads()
    for n in sorted(sizes):
        print(json.dumps(train_synthetic(n, seed)), flush=True)


def _forked_run(n: int, seed: int, conn) -> None:
    try:
        out = train_synthetic(n, seed)
    except BaseException as e:  # noqa: BLE001  (reported, not raised, in the child)
        out = {"n": n, "error": f"{type(e).__name__}: {e}"}
    conn.send(out)
    conn.close()


def run_training(n: int, seed: int = 0) -> dict:
    """One training run on ``n`` synthetic examples in a child process, so its peak memory is its own.

    The child is forked from this process before it has loaded any data (only the libraries are
    imported, as a fresh interpreter would have them), which saves the ~3 s of imports a new
    interpreter pays; without ``fork`` it is a fresh ``--synthetic-worker`` subprocess."""
    import multiprocessing as mp

    if "fork" in mp.get_all_start_methods():
        ctx = mp.get_context("fork")
        parent, child = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_forked_run, args=(n, seed, child))
        proc.start()
        child.close()
        try:
            out = parent.recv()
        except EOFError:
            out = {"n": n, "error": "child died"}
        proc.join()
        if proc.exitcode not in (0, None) and "error" not in out:
            out["error"] = f"exit {proc.exitcode}"
        return out
    proc = subprocess.run([sys.executable, __file__, "--synthetic-worker", str(n)],
                          capture_output=True, text=True, cwd=ROOT)
    if proc.returncode != 0:
        err = proc.stderr.strip().splitlines()
        return {"n": n, "error": err[-1] if err else f"exit {proc.returncode}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def pick_examples(examples, space_size, k: int):
    """The ``k`` examples with the smallest spaces (ties by id): the sweep grows these same
    examples' worlds to every size, so sizes differ only in the extra symbols."""
    return sorted(examples, key=lambda e: (space_size[id(e)], e.id))[:k]


#: The wall-time series of a timing plot: grey and dotted, for reference beside the CPU time.
WALL_STYLE = {"color": "0.6", "linestyle": ":", "marker": "."}


def range_series(label: str, rows: list[dict], x: str, mid: str, low: str, high: str) -> dict:
    """A plotted series of the rows' ``mid`` values against ``x``, with ``low``-``high`` as its range."""
    return {"label": label, "x": [r[x] for r in rows], "y": [r[mid] for r in rows],
            "lo": [r[low] for r in rows], "hi": [r[high] for r in rows]}


def wall_series(rows: list[dict], x: str, wall: str) -> dict:
    """The median wall time of the rows against ``x`` (the reference line of a CPU-time plot)."""
    return {"label": "wall (median)", "x": [r[x] for r in rows], "y": [r[wall] for r in rows], "style": WALL_STYLE}


def md_table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---:" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes, few repeats")
    ap.add_argument("--repeats", type=int, default=None, help="timed repeats per utterance")
    ap.add_argument("--symbols", type=int, nargs="+", default=None,
                    help="symbol-space sizes of the latency sweep (default 50 100 200 500 1000 2000 5000)")
    ap.add_argument("--corpus-sizes", type=int, nargs="+", default=None,
                    help="synthetic corpus sizes of the training sweep (default 100 1000 10000)")
    ap.add_argument("--train-repeats", type=int, default=None,
                    help="training runs per corpus size, each in its own process (default 3; 1 quick)")
    ap.add_argument("--synthetic-worker", type=int, nargs="+", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.synthetic_worker is not None:
        synthetic_worker(args.synthetic_worker, 0)
        return 0
    _quiet_threads()
    from bench.common import machine_line, results_dir, save_plot, spread, write_csv
    from dcg.corpus import load_corpus
    from eval.metrics import Record, root_accuracy, tree_accuracy
    from train.config import load_train_config
    from train.fit import select_examples, train_grounder
    import dcg.corpora.synth  # noqa: F401  (imported before the training children are forked)

    quick = args.quick
    repeats = args.repeats or (3 if quick else 15)
    symbol_sizes = args.symbols or ([50, 500, 5000] if quick else [50, 100, 200, 500, 1000, 2000, 5000])
    per_size = 3 if quick else 20
    corpus_sizes = args.corpus_sizes or ([100, 300] if quick else [100, 1000, 10000])
    train_repeats = args.train_repeats or (1 if quick else 3)
    out_dir = results_dir()
    suffix = ".quick" if quick else ""
    rows: list[dict] = []

    def add(measure, value, unit, n="", note=""):
        rows.append({"measure": measure, "value": value, "unit": unit, "n": n, "note": note})

    # --- training time and peak memory against corpus size (child processes) ---------------------
    # First, while this process holds no data: each run in a child forked from it (see run_training).
    runs: dict[int, list[dict]] = {n: [] for n in corpus_sizes}
    for _ in range(train_repeats):
        for n in corpus_sizes:
            runs[n].append(run_training(n))
    train_rows = []
    for n in corpus_sizes:
        ok = [r for r in runs[n] if "error" not in r]
        if not ok:
            err = next((r["error"] for r in runs[n]), "no result")
            train_rows.append({"examples": n, "runs": 0, "error": err})
            add(f"train synthetic corpus ({n} examples)", float("nan"), "s wall", n, f"failed: {err}")
            continue
        wq, rq = spread(r["train_wall_s"] for r in ok), spread(r["max_rss_mb"] for r in ok)
        last = ok[-1]
        train_rows.append({"examples": n, "runs": len(ok), "train_wall_s_median": wq[0], "train_wall_s_min": wq[1],
                           "train_wall_s_max": wq[2],
                           "train_cpu_s_median": statistics.median(r["train_cpu_s"] for r in ok),
                           "train_cpu_s_min": min(r["train_cpu_s"] for r in ok),
                           "train_cpu_s_max": max(r["train_cpu_s"] for r in ok),
                           "featurize_s_median": statistics.median(r["featurize_s"] for r in ok),
                           "fit_s_median": statistics.median(r["fit_s"] for r in ok),
                           "parser_s_median": statistics.median(r["parser_s"] for r in ok),
                           "generate_s_median": statistics.median(r["generate_s"] for r in ok),
                           "max_rss_mb_median": rq[0], "max_rss_mb_min": rq[1], "max_rss_mb_max": rq[2],
                           "rows": last["rows"], "unique_rows": last["unique_rows"], "features": last["features"]})
    corpus = load_corpus(ROOT / "data" / "corpus")
    cfg = load_train_config()
    # --- training: paper scale ---------------------------------------------------------
    paper = corpus.tagged("paper")
    times = [timed(train_grounder, cfg, corpus, paper)[1:] for _ in range(1 if quick else 5)]
    tw = spread(t[0] for t in times)
    add("train paper corpus (14 examples, parser incl.)", tw[0], "s wall", len(paper),
        f"CPU {statistics.median(t[1] for t in times):.3f} s; median of {len(times)} "
        f"(range {tw[1]:.3f}-{tw[2]:.3f})")
    # --- training: the corpus's train split -----------------------------------------------
    train_ex = select_examples(corpus, cfg["corpus"]["train_splits"], cfg["corpus"], cfg["seed"])
    (grounder, report), wall, cpu = timed(train_grounder, cfg, corpus, train_ex)
    add("train corpus train split", wall, "s wall", len(train_ex),
        f"CPU {cpu:.2f} s; {report.n_features} features, {report.n_unique_rows}/{report.n_rows} distinct rows")
    # --- latency, paper-size worlds ------------------------------------------------------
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
    # --- latency against symbol-space size ------------------------------------------------
    space_size = {id(e): sizes[id(e)][0] for e in test}
    by_id = sorted(test, key=lambda e: e.id)
    sym_rows = []
    big_cache: dict = {}
    sweep_repeats = max(2, repeats // 3)
    sweep_ex = pick_examples(by_id, space_size, per_size)
    grown = {id(e.world): e.world for e in sweep_ex}     # each world grown from its previous size
    for target in sorted(symbol_sizes):
        worlds = {}
        for e in sweep_ex:
            key = (id(e.world), target)
            if key not in big_cache:
                big_cache[key] = grown[id(e.world)] = big_world(grown[id(e.world)], target)
            worlds[id(e)] = big_cache[key]
        actual = [len(grounder.space(worlds[id(e)])) for e in sweep_ex]
        walls, cpus, right = latency(grounder, sweep_ex, sweep_repeats, parse=False, world_of=lambda e: worlds[id(e)])
        wq = spread(walls)
        sym_rows.append({"target_symbols": target, "symbols_median": statistics.median(actual),
                         "symbols_min": min(actual), "symbols_max": max(actual), "utterances": len(sweep_ex),
                         "repeats": sweep_repeats, "wall_ms_p50": wq[0], "wall_ms_min": wq[1],
                         "wall_ms_max": wq[2], "wall_ms_p95": quantiles(walls)[1],
                         "cpu_ms_p50": statistics.median(cpus), "cpu_ms_min": min(cpus),
                         "cpu_ms_max": max(cpus), "root_right": right})
        if target >= 1000 and not any(r["measure"].startswith("ground tree, world grown to") for r in rows):
            add(f"ground tree, world grown to {target} symbols: p50", wq[0], "ms wall", len(sweep_ex),
                f"CPU p50 {statistics.median(cpus):.3f} ms; p95 {quantiles(walls)[1]:.3f}, max {wq[2]:.3f} ms; "
                f"{min(actual)}-{max(actual)} symbols; root right {right}/{len(sweep_ex)}")
    # --- latency against utterance length (own worlds) -------------------------------------
    walls, cpus, _ = latency(grounder, by_id, repeats, parse=False)
    buckets: dict[int, list] = {}
    for e, w, c in zip(by_id, walls, cpus):
        buckets.setdefault(len(e.utterance.split()), []).append((w, c, len(e.tree), sizes[id(e)][0]))
    len_rows = []
    for words in sorted(buckets):
        b = buckets[words]
        wq = spread(x[0] for x in b)
        len_rows.append({"words": words, "utterances": len(b), "phrases_mean": statistics.mean(x[2] for x in b),
                         "symbols_mean": statistics.mean(x[3] for x in b), "repeats": repeats,
                         "wall_ms_p50": wq[0], "wall_ms_min": wq[1], "wall_ms_max": wq[2],
                         "cpu_ms_p50": statistics.median(x[1] for x in b),
                         "cpu_ms_min": min(x[1] for x in b), "cpu_ms_max": max(x[1] for x in b)})
    # --- accuracy ----------------------------------------------------------------------
    for split in (("test",) if quick else ("dev", "test", "novel")):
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
    if train_rows and "error" not in train_rows[-1]:
        t = train_rows[-1]
        add(f"train synthetic corpus ({t['examples']} examples, parser incl.)", t["train_wall_s_median"],
            "s wall", t["examples"], f"CPU {t['train_cpu_s_median']:.1f} s; median of {t['runs']}; "
            f"{t['features']} features, {t['unique_rows']}/{t['rows']} distinct rows")
        add(f"train synthetic corpus ({t['examples']} examples): peak memory", t["max_rss_mb_median"],
            "MB max RSS", t["examples"], "whole process, corpus generation included")
    # --- report ------------------------------------------------------------------------
    load = os.getloadavg()
    print(f"### DCG grounding ({'quick' if quick else 'full'}; load average {load[0]:.1f} "
          f"on {os.cpu_count()} cores)\n")
    print(machine_line() + "\n")
    print("| measure | value | unit | n | note |")
    print("|---|---|---|---|---|")
    for r in rows:
        v = r["value"]
        print(f"| {r['measure']} | {v:.4g} | {r['unit']} | {r['n']} | {r['note']} |")
    print(f"\n### Grounding latency against symbol-space size (the {len(sweep_ex)} test utterances with the "
          f"smallest worlds, each world grown with cargo objects to the size; gold trees, warm tables; per "
          f"utterance the median of {sweep_repeats} repeats, then median and range over utterances)\n")
    print(md_table(["target", "symbols (median, range)", "utterances", "wall ms p50", "range ms", "p95 ms", "CPU ms p50",
                    "root right"],
                   [[r["target_symbols"], f"{r['symbols_median']:.0f} ({r['symbols_min']}-{r['symbols_max']})",
                     r["utterances"],
                     f"{r['wall_ms_p50']:.3f}", f"{r['wall_ms_min']:.3f}-{r['wall_ms_max']:.3f}",
                     f"{r['wall_ms_p95']:.3f}", f"{r['cpu_ms_p50']:.3f}", f"{r['root_right']}/{r['utterances']}"]
                    for r in sym_rows]))
    print(f"\n### Grounding latency against utterance length (test split, own worlds; median of {repeats} "
          "repeats per utterance)\n")
    print(md_table(["words", "utterances", "phrases (mean)", "symbols (mean)", "wall ms p50", "range ms",
                    "CPU ms p50"],
                   [[r["words"], r["utterances"], f"{r['phrases_mean']:.1f}", f"{r['symbols_mean']:.0f}",
                     f"{r['wall_ms_p50']:.3f}", f"{r['wall_ms_min']:.3f}-{r['wall_ms_max']:.3f}",
                     f"{r['cpu_ms_p50']:.3f}"] for r in len_rows]))
    how = ("each run in its own child process, forked before any data is loaded: max RSS is that run's "
           "own peak, the imported libraries included")
    print(f"\n### Training time and peak memory against synthetic corpus size "
          f"(`dcg.corpora.synth.generate`, parser included; median (range) of {train_repeats} run(s); {how})\n")
    print(md_table(["examples", "runs", "train wall s", "CPU s", "featurise / fit / parser s", "max RSS MB",
                    "features", "distinct rows"],
                   [[r["examples"], r["runs"], "failed: " + r["error"], "", "", "", "", ""] if "error" in r else
                    [r["examples"], r["runs"],
                     f"{r['train_wall_s_median']:.2f} ({r['train_wall_s_min']:.2f}-{r['train_wall_s_max']:.2f})",
                     f"{r['train_cpu_s_median']:.2f}",
                     f"{r['featurize_s_median']:.2f} / {r['fit_s_median']:.2f} / {r['parser_s_median']:.2f}",
                     f"{r['max_rss_mb_median']:.0f} ({r['max_rss_mb_min']:.0f}-{r['max_rss_mb_max']:.0f})",
                     r["features"], f"{r['unique_rows']}/{r['rows']}"] for r in train_rows]))
    out = out_dir / f"grounding{suffix}.csv"
    write_csv(out, rows)
    write_csv(out_dir / f"grounding_symbols{suffix}.csv", sym_rows)
    write_csv(out_dir / f"grounding_length{suffix}.csv", len_rows)
    write_csv(out_dir / f"training_corpus_size{suffix}.csv", train_rows)
    budget = [{"value": BUDGET_MS, "label": f"budget {BUDGET_MS:g} ms per utterance"}]
    plots = [
        save_plot(out_dir / f"grounding_symbols{suffix}.png",
                  [range_series("CPU (median over utterances, range)", sym_rows, "symbols_median", "cpu_ms_p50",
                                "cpu_ms_min", "cpu_ms_max"),
                   wall_series(sym_rows, "symbols_median", "wall_ms_p50")],
                  xlabel="symbols in the world's space", ylabel="grounding time per utterance (ms)",
                  title="DCG grounding time vs symbol-space size", logx=True, logy=True, refs=budget,
                  caption=f"Per utterance the median of {sweep_repeats} repeats (gold trees, warm tables), then "
                          f"the median and range over the {len(sweep_ex)} utterances. CPU time (this process) "
                          "is the figure a busy machine does not inflate; wall time for reference."),
        save_plot(out_dir / f"grounding_length{suffix}.png",
                  [range_series("CPU (median over utterances, range)", len_rows, "words", "cpu_ms_p50",
                                "cpu_ms_min", "cpu_ms_max"),
                   wall_series(len_rows, "words", "wall_ms_p50")],
                  xlabel="utterance length (words)", ylabel="grounding time per utterance (ms)",
                  title="DCG grounding time vs utterance length", logy=True, refs=budget,
                  caption=f"Test split in its own worlds; per utterance the median of {repeats} repeats, then "
                          "the median and range over the utterances of each length. CPU time plotted, wall "
                          "time for reference."),
    ]
    ok_train = [r for r in train_rows if "error" not in r]
    if ok_train:
        plots += [
            save_plot(out_dir / f"training_time{suffix}.png",
                      [range_series(f"CPU (median and range of {train_repeats} runs)" if train_repeats > 1
                                    else "CPU", ok_train, "examples", "train_cpu_s_median", "train_cpu_s_min",
                                    "train_cpu_s_max"),
                       wall_series(ok_train, "examples", "train_wall_s_median")],
                      xlabel="synthetic training examples", ylabel="training time (s)",
                      title="DCG training time vs corpus size", logx=True, logy=True, xticks="data",
                      caption="Featurising + fitting + the parser, each run in its own child process; CPU "
                              "time of that process plotted, wall time for reference."),
            save_plot(out_dir / f"training_memory{suffix}.png",
                      [range_series("max RSS", ok_train, "examples", "max_rss_mb_median", "max_rss_mb_min",
                                    "max_rss_mb_max")],
                      xlabel="synthetic training examples", ylabel="peak memory (MB, max RSS)",
                      title="DCG training peak memory vs corpus size", logx=True, xticks="data",
                      caption=f"Peak resident memory of each run's own process (libraries included); median "
                              f"and range of {train_repeats} run(s)."),
        ]
    print(f"\nwritten {out} (and grounding_symbols, grounding_length, training_corpus_size CSV; "
          f"{sum(p is not None for p in plots)} plots) in {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
