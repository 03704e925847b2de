"""Log-linear against neural factor model: accuracy, training time and grounding latency.

    .venv/bin/python bench/bench_models.py             # full: train split -> test and novel
    .venv/bin/python bench/bench_models.py --quick     # < 60 s: a quarter of train, fewer epochs
    .venv/bin/python bench/bench_models.py --kinds loglinear
    .venv/bin/python bench/bench_models.py --seeds 0 1 2    # the neural model over three seeds

For each factor model kind (``configs/default.yaml`` and ``configs/neural.yaml``,
same features, beam search and seed) a Grounder is trained with
``train.fit.train_grounder`` on the configured training split and grounds every
example of ``test`` and ``novel`` on its gold phrase tree (as ``dcg evaluate``
does), reporting

* root accuracy (the root's grounding set is exactly right) and complete-tree
  accuracy (every phrase's set is), with 95% Wilson intervals;
* training time (featurising + fitting; the parser is not fitted) and the fit alone;
* grounding latency: the median per utterance on each split (spaces and feature
  tables warm, as in a running system), and on the paper's 14 examples in their
  paper-size worlds (4-7 objects, ~75 symbols), the figure the 1 ms budget is for;
  wall clock and the thread's CPU time (which a busy machine does not inflate).

Torch runs on one thread (the neural model sets it for its forward passes).
Prints a markdown table; writes CSV to ``bench/results/bench_models_<stamp>.csv``
and ``bench_models_latest.csv``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
RESULTS = Path(os.environ.get("DCG_BENCH_OUT") or ROOT / "bench" / "results")

CONFIGS = {"loglinear": ROOT / "configs" / "default.yaml", "neural": ROOT / "configs" / "neural.yaml"}
SPLITS = ("test", "novel")
BUDGET_MS = 1.0


def _ground_all(grounder, examples, repeats: int = 1):
    """Records (first pass), and each example's median wall and CPU latency (ms) over ``repeats``."""
    from eval.metrics import Record

    records, lat, cpu = [], [[] for _ in examples], [[] for _ in examples]
    for rep in range(repeats):
        for i, ex in enumerate(examples):
            t0, c0 = time.perf_counter(), time.thread_time()
            g = grounder.ground_tree(ex.tree, ex.world, ex.utterance)
            cpu[i].append((time.thread_time() - c0) * 1e3)
            lat[i].append((time.perf_counter() - t0) * 1e3)
            if rep == 0:
                records.append(Record(ex.id, ex.tree, g.tree, g.latency_ms, g.kind))
    return records, [statistics.median(x) for x in lat], [statistics.median(x) for x in cpu]


def bench_kind(kind: str, corpus, quick: bool, limit: int | None, seed: int = 0) -> dict:
    from eval.metrics import root_accuracy, tree_accuracy
    from train.config import load_train_config
    from train.fit import select_examples, train_grounder

    overrides = [f"seed={seed}"]
    if quick:
        overrides += ["corpus.train_fraction=0.25"]
        if kind == "neural":
            overrides += ["model.neural.epochs=1"]
    cfg = load_train_config(CONFIGS[kind], overrides)
    examples = select_examples(corpus, cfg["corpus"]["train_splits"], cfg["corpus"], cfg["seed"],
                               cfg["corpus"]["train_fraction"])
    t0 = time.perf_counter()
    grounder, report = train_grounder(cfg, corpus, examples, fit_parser=False)
    train_s = time.perf_counter() - t0
    row = {"model": kind, "seed": seed, "train_examples": report.n_examples, "features": report.n_features,
           "train_s": round(train_s, 2), "fit_s": round(report.fit_s, 2),
           "epochs_or_iters": report.optimizer_iterations}
    for split in SPLITS:
        exs = select_examples(corpus, [split], cfg["corpus"], cfg["seed"])
        if limit:
            exs = exs[:limit]
        for ex in exs:
            grounder.use_space(ex.world, corpus.space(ex.world))
        _ground_all(grounder, exs[:5])                  # warm the spaces' feature tables
        records, lat, cpu = _ground_all(grounder, exs)
        ra, ta = root_accuracy(records), tree_accuracy(records)
        row.update({f"{split}_n": len(records), f"{split}_root": round(ra.value, 4),
                    f"{split}_root_low": round(ra.low, 4), f"{split}_root_high": round(ra.high, 4),
                    f"{split}_tree": round(ta.value, 4), f"{split}_tree_low": round(ta.low, 4),
                    f"{split}_tree_high": round(ta.high, 4),
                    f"{split}_latency_ms_p50": round(statistics.median(lat), 3),
                    f"{split}_cpu_ms_p50": round(statistics.median(cpu), 3)})
    paper = [e for e in corpus.examples if "paper" in e.tags]
    for ex in paper:
        grounder.use_space(ex.world, corpus.space(ex.world))
    _ground_all(grounder, paper)
    _, lat, cpu = _ground_all(grounder, paper, repeats=3 if quick else 7)
    row["paper_n"] = len(paper)
    row["paper_latency_ms_p50"] = round(statistics.median(lat), 3)
    row["paper_cpu_ms_p50"] = round(statistics.median(cpu), 3)
    row["within_1ms_budget"] = row["paper_latency_ms_p50"] <= BUDGET_MS
    row["load_avg_1min"] = round(os.getloadavg()[0], 2)
    return row


def markdown(rows: list[dict]) -> str:
    def acc(r, split, key):
        return f"{r[f'{split}_{key}']:.3f} [{r[f'{split}_{key}_low']:.2f}, {r[f'{split}_{key}_high']:.2f}]"

    out = ["| model | test root | test tree | novel root | novel tree | train s (fit s) | "
           "latency p50 ms: test / novel / paper world | CPU ms p50: test / novel / paper world |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        name = r["model"] if len({x["seed"] for x in rows}) == 1 else f"{r['model']} (seed {r['seed']})"
        out.append(f"| {name} | {acc(r, 'test', 'root')} | {acc(r, 'test', 'tree')} | "
                   f"{acc(r, 'novel', 'root')} | {acc(r, 'novel', 'tree')} | "
                   f"{r['train_s']:.1f} ({r['fit_s']:.1f}) | {r['test_latency_ms_p50']:.2f} / "
                   f"{r['novel_latency_ms_p50']:.2f} / {r['paper_latency_ms_p50']:.2f}"
                   f" | {r['test_cpu_ms_p50']:.2f} / {r['novel_cpu_ms_p50']:.2f} / "
                   f"{r['paper_cpu_ms_p50']:.2f}{'' if r['within_1ms_budget'] else ' (over 1 ms)'} |")
    r0 = rows[0]
    out.append("")
    out.append(f"Trained on {r0['train_examples']} examples of `train`; test n={r0['test_n']}, "
               f"novel n={r0['novel_n']}, paper-world latency over {r0['paper_n']} examples; "
               "95% Wilson intervals; latency = median per utterance (wall clock; CPU = this thread's "
               "CPU time, robust to a busy machine), gold trees, warm spaces; 1-min load average "
               + ", ".join(str(r["load_avg_1min"]) for r in rows) + ".")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="under a minute: 25%% of the training split, 4 neural epochs, 30 examples per split")
    ap.add_argument("--kinds", nargs="+", default=list(CONFIGS), choices=list(CONFIGS))
    ap.add_argument("--limit", type=int, default=None, help="at most this many examples per split")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0],
                    help="training seeds (the neural model's initialisation and batch order depend on it)")
    args = ap.parse_args(argv)
    from bench.common import write_csv
    from dcg.corpus import load_corpus

    import train  # noqa: F401  (registers the neural kind)

    corpus = load_corpus(ROOT / "data" / "corpus")
    limit = args.limit if args.limit is not None else (15 if args.quick else None)
    rows = []
    for kind in args.kinds:
        if kind == "neural":
            try:
                import torch
            except ImportError:
                print("neural: skipped (torch is not installed; pip install .[neural])", file=sys.stderr)
                continue
            torch.set_num_threads(1)
        for seed in (args.seeds if kind == "neural" else args.seeds[:1]):
            print(f"== {kind} seed {seed}", file=sys.stderr, flush=True)
            rows.append(bench_kind(kind, corpus, args.quick, limit, seed))
    if not rows:
        return 1
    print(f"### Factor models{' (quick)' if args.quick else ''}\n")
    print(markdown(rows))
    RESULTS.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    fields = list(dict.fromkeys(k for r in rows for k in r))
    name = "bench_models_quick" if args.quick else "bench_models"
    for target in (RESULTS / f"{name}_{stamp}.csv", RESULTS / f"{name}_latest.csv"):
        write_csv(target, rows, fields)
    print(f"\nCSV: {RESULTS / f'{name}_{stamp}.csv'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
