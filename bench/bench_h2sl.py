"""Cross-validated DCG grounding on h2sl corpora, next to h2sl's own figures.

    .venv/bin/python bench/bench_h2sl.py                       # example_corpus, 5 folds
    .venv/bin/python bench/bench_h2sl.py --corpus navigation_corpus/objects_in_groups --folds 5 --only-fold 0
    .venv/bin/python bench/bench_h2sl.py --parser              # also the parser's bracket F1 per corpus
    .venv/bin/python bench/bench_h2sl.py navigation_corpus/groups --json   # JSON on stdout
    .venv/bin/python bench/bench_h2sl.py navigation_corpus/objects_in_groups --fold 0 --misses
                                     # every wrong phrase: expected vs predicted set
    .venv/bin/python bench/bench_h2sl.py --share-values --set model.class_weight=balanced
                                     # a non-default setting (not chosen by nested CV: not a headline)
    .venv/bin/python bench/bench_h2sl.py --quick               # example_corpus, fold 0 of 5 only

Folds are fixed as h2sl's comparison needs them: the corpus's files sorted by
name, fold k = the examples whose index mod K == k. For each fold a Grounder is
trained (``train.fit.train_grounder``, the default config) on the other folds
and grounds every held-out example on its *gold* phrase tree (as h2sl's
figures do), reporting

* root accuracy: the root phrase's grounding set is exactly right;
* complete-tree accuracy: every phrase's set is exactly right;
* milliseconds per example (grounding only; median and 95th percentile, wall and CPU
  time, and the CPU time of the first grounding in each world, which builds its
  feature tables) and seconds per fold (training, wall and CPU). On a machine shared
  with other work the wall times count the others' load too; the CPU times do not.

The symbol dictionary that builds each world's space is scraped from the
training folds only (``--dictionary fold``, the default; ``corpus`` uses the
dictionary of the whole corpus, as ``dcg corpus validate`` does), so a test
example's value never seen in training cannot be predicted. With
``--end-to-end`` the held-out utterances are also parsed (parser fitted on the
training folds) and grounded from text; a complete tree then also needs the
parse to equal the gold tree.

h2sl's figures (measured on this kind of machine, same folds): example_corpus
14/34 complete trees (41%), 15/34 roots, 1.75 s per example;
navigation_corpus/objects_in_groups fold 0: 6/15 complete trees, ~200 s per
example, 385 s and 1.2 GB to train.

Prints a markdown table next to h2sl's recorded figures (with the ratio of the
seconds per example, and the machine and versions). ``--share-values`` merges
overlapping value sets of the fold's dictionary (:func:`dcg.h2sl_space.share_values`:
a relation seen only as spatial_relation(near) becomes a candidate for region(near,Y)
too). It helps example_corpus and blows up objects_in_groups' spaces (98 -> ~8,600
symbols), so it is off by default.

Results are written as JSON
to ``h2sl_cv_<corpus>[.quick].json`` and the folds as CSV to
``h2sl_cv_<corpus>[.quick].csv`` in ``bench/results/`` (or ``$DCG_BENCH_OUT``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench.common import machine_line, results_dir, write_csv  # noqa: E402

H2SL = {
    "example_corpus": {"examples": 34, "complete": 14, "root": 15, "s_per_example": 1.75},
    "navigation_corpus/objects_in_groups": {"fold": 0, "examples": 15, "complete": 6,
                                            "s_per_example": 200.0, "train_s": 385.0},
}


class FoldCorpus:
    """The two things ``train_grounder`` needs of a corpus, with a fold's own dictionary."""

    def __init__(self, symbol_space: str, space_of):
        self.symbol_space = symbol_space
        self.space = space_of


def folds_of(examples, k: int):
    """h2sl's fold rule: examples sorted by id (its file name), fold f = index mod k."""
    if k < 2:
        raise ValueError(f"--folds must be at least 2, got {k}")
    ordered = sorted(examples, key=lambda e: e.id)
    return [[e for i, e in enumerate(ordered) if i % k == f] for f in range(k)], ordered


def intervals(k_complete: int, k_root: int, n: int) -> dict:
    """Wilson 95% intervals of the complete-tree and root accuracies."""
    from eval.metrics import wilson

    return {"complete_ci": wilson(k_complete, n).as_dict(), "root_ci": wilson(k_root, n).as_dict()}


def latency(wall_ms: list[float], cpu_ms: list[float], cold_cpu_ms: list[float]) -> dict:
    """Median and 95th percentile of the grounding times (ms): wall, CPU, and the CPU time of the
    first grounding in each world (which builds the feature tables of its space)."""
    import numpy as np

    out = {}
    for name, xs in (("", wall_ms), ("cpu_", cpu_ms), ("cold_cpu_", cold_cpu_ms)):
        out[f"{name}median_ms"] = round(float(np.median(xs)), 3)
        out[f"{name}p95_ms"] = round(float(np.percentile(xs, 95)), 3)
    return out


def import_corpus(h2sl_root: Path, name: str, work: Path) -> Path:
    """Import ``name`` (a corpus under ``h2sl_root``, or a directory of h2sl XML files) into ``work``."""
    from dcg.corpora.h2sl import import_h2sl

    src = Path(name) if Path(name).is_dir() else h2sl_root / name
    if not src.is_dir():
        raise SystemExit(f"{src}: no such h2sl corpus directory (give one of example_corpus, "
                         "navigation_corpus/objects_in_groups, navigation_corpus/groups, "
                         "manipulation_corpus under --h2sl, or a directory of h2sl XML files)")
    out = work / (name.strip("/").replace("/", "__") or "corpus")
    import_h2sl(src, out, force=True)
    return out


def wrong_phrases(gold, pred, space) -> list[dict]:
    """Each phrase whose predicted set differs from the gold one: its words, the gold symbols it
    missed (marked when the fold's space cannot hold them) and the symbols it added."""
    out = []
    for g, p in zip(gold.postorder(), pred.postorder()):
        want, got = set(g.groundings or ()), set(p.groundings or ())
        if want != got:
            out.append({"label": g.label, "phrase": " ".join(g.tokens()),
                        "missing": sorted(s.text + ("" if s in space else " (not in space)") for s in want - got),
                        "extra": sorted(s.text for s in got - want)})
    return out


def exact_sets(gold, pred) -> tuple[bool, bool]:
    g = [p.groundings or () for p in gold.postorder()]
    p = [q.groundings or () for q in pred.postorder()]
    same_shape = gold.to_string(False) == pred.to_string(False)
    root = tuple(g[-1]) == tuple(p[-1])
    return root, same_shape and all(tuple(a) == tuple(b) for a, b in zip(g, p))


def run_cv(corpus_dir: Path, k: int, only_fold: int | None, dictionary: str, end_to_end: bool,
           overrides: list[str], log, shared_values: bool = False) -> dict:
    from dcg.corpus import load_corpus
    from dcg.h2sl_space import generate_space, scrape_dictionary, share_values
    from train.config import load_train_config
    from train.fit import train_grounder

    corpus = load_corpus(corpus_dir)
    folds, ordered = folds_of(corpus.examples, k)
    cfg = load_train_config(None, overrides)
    per_fold = []
    rows = []
    for f, test in enumerate(folds):
        if only_fold is not None and f != only_fold:
            continue
        train = [e for e in ordered if e not in test]
        if dictionary == "fold":
            d = scrape_dictionary((e.world, e.tree) for e in train)
            if shared_values:
                d = share_values(d)
            cache: dict = {}

            def space_of(world, d=d, cache=cache):
                hit = cache.get(id(world))
                if hit is None or hit[0] is not world:
                    hit = cache[id(world)] = (world, generate_space(world, d))
                return hit[1]

            fc = FoldCorpus(corpus.symbol_space, space_of)
        else:
            fc = corpus
        # wall and CPU time both: the machine may be shared, and wall time then counts the others
        t0, c0 = time.perf_counter(), time.process_time()
        grounder, report = train_grounder(cfg, corpus=fc, examples=train, fit_parser=end_to_end)
        train_s, train_cpu_s = time.perf_counter() - t0, time.process_time() - c0
        space_ms, cold_ms = {}, {}
        for e in test:
            t1 = time.process_time()
            sp = fc.space(e.world)
            space_ms[e.id] = (time.process_time() - t1) * 1e3
            grounder.use_space(e.world, sp)
        # first grounding in each new world: builds the feature tables of its space (CPU time)
        for e in test:
            t1 = time.process_time()
            grounder.ground_tree(e.tree.strip(), e.world, e.utterance)
            cold_ms[e.id] = (time.process_time() - t1) * 1e3
        n_root = n_complete = n_e2e_root = n_e2e_complete = 0
        times, cpu_times, e2e_times = [], [], []
        for e in test:
            missing = sum(1 for p in e.tree.postorder() for s in p.groundings if s not in fc.space(e.world))
            t1, c1 = time.perf_counter(), time.process_time()
            res = grounder.ground_tree(e.tree.strip(), e.world, e.utterance)
            times.append(time.perf_counter() - t1)
            cpu_times.append(time.process_time() - c1)
            root, complete = exact_sets(e.tree, res.tree)
            n_root += root
            n_complete += complete
            row = {"id": e.id, "fold": f, "root": root, "complete": complete,
                   "ms": round(times[-1] * 1e3, 3), "cpu_ms": round(cpu_times[-1] * 1e3, 3),
                   "cold_cpu_ms": round(cold_ms[e.id], 3), "space_cpu_ms": round(space_ms[e.id], 3),
                   "symbols": len(fc.space(e.world)), "gold_symbols_outside_space": missing,
                   "predicted_root": [s.text for s in res.root],
                   "gold_root": [s.text for s in e.tree.groundings],
                   "wrong_phrases": [] if complete else wrong_phrases(e.tree, res.tree, fc.space(e.world))}
            if end_to_end:
                t1 = time.perf_counter()
                res2 = grounder.ground(e.utterance, e.world)
                e2e_times.append(time.perf_counter() - t1)
                r2, c2 = exact_sets(e.tree, res2.tree)
                n_e2e_root += r2
                n_e2e_complete += c2
                row.update(e2e_root=r2, e2e_complete=c2, e2e_ms=round(e2e_times[-1] * 1e3, 3))
            rows.append(row)
        fr = {"fold": f, "train_examples": len(train), "test_examples": len(test), "root": n_root,
              "complete": n_complete, **intervals(n_complete, n_root, len(test)), "train_s": round(train_s, 3),
              "train_cpu_s": round(train_cpu_s, 3), "featurize_s": round(report.featurize_s, 3),
              "fit_s": round(report.fit_s, 3),
              "median_ms_per_example": round(statistics.median(times) * 1e3, 3),
              "mean_ms_per_example": round(statistics.mean(times) * 1e3, 3),
              **latency([t * 1e3 for t in times], [c * 1e3 for c in cpu_times], list(cold_ms.values()))}
        if end_to_end:
            fr.update(e2e_root=n_e2e_root, e2e_complete=n_e2e_complete,
                      e2e_median_ms=round(statistics.median(e2e_times) * 1e3, 3))
        per_fold.append(fr)
        log(f"fold {f}: {n_complete}/{len(test)} complete, {n_root}/{len(test)} root, "
            f"train {train_s:.2f}s ({train_cpu_s:.2f}s CPU), {fr['median_ms_per_example']:.2f} ms/example "
            f"(p95 {fr['p95_ms']:.2f}; CPU median {fr['cpu_median_ms']:.2f}, p95 {fr['cpu_p95_ms']:.2f})"
            + (f"; end-to-end {n_e2e_complete} complete, {n_e2e_root} root" if end_to_end else ""))
    n = sum(fr["test_examples"] for fr in per_fold)
    total = {"examples": n, "root": sum(fr["root"] for fr in per_fold),
             "complete": sum(fr["complete"] for fr in per_fold),
             "train_s_mean": round(statistics.mean(fr["train_s"] for fr in per_fold), 3),
             "train_cpu_s_mean": round(statistics.mean(fr["train_cpu_s"] for fr in per_fold), 3),
             "train_cpu_s_max": round(max(fr["train_cpu_s"] for fr in per_fold), 3),
             **latency([r["ms"] for r in rows], [r["cpu_ms"] for r in rows], [r["cold_cpu_ms"] for r in rows]),
             "ms_per_example_median": round(statistics.median(r["ms"] for r in rows), 3),
             "ms_per_example_mean": round(statistics.mean(r["ms"] for r in rows), 3),
             "cpu_ms_per_example_median": round(statistics.median(r["cpu_ms"] for r in rows), 3),
             "cold_cpu_ms_per_example_median": round(statistics.median(r["cold_cpu_ms"] for r in rows), 3),
             "space_cpu_ms_per_example_median": round(statistics.median(r["space_cpu_ms"] for r in rows), 3)}
    total["root_acc"] = round(total["root"] / n, 4)
    total["complete_acc"] = round(total["complete"] / n, 4)
    total.update(intervals(total["complete"], total["root"], n))
    total["train_s_max"] = round(max(fr["train_s"] for fr in per_fold), 3)
    total["ms_per_example_max_fold_mean"] = round(max(fr["mean_ms_per_example"] for fr in per_fold), 3)
    if end_to_end:
        total["e2e_root"] = sum(fr["e2e_root"] for fr in per_fold)
        total["e2e_complete"] = sum(fr["e2e_complete"] for fr in per_fold)
    return {"folds": per_fold, "total": total, "examples": rows}


def parser_cv(corpus_dir: Path, k: int) -> dict:
    from dcg.corpus import load_corpus
    from dcg.parse import UtteranceParser, corpus_bracket_f1

    corpus = load_corpus(corpus_dir)
    folds, ordered = folds_of(corpus.examples, k)
    pairs, times, fallbacks = [], [], 0
    for test in folds:
        p = UtteranceParser().fit([e.tree for e in ordered if e not in test])
        for e in test:
            t0 = time.perf_counter()
            pairs.append((e.tree, p.parse(e.utterance)))
            times.append(time.perf_counter() - t0)
        fallbacks += p.stats["fallback"]
    r = corpus_bracket_f1(pairs)
    r["median_ms"] = statistics.median(times) * 1e3
    r["fallbacks"] = fallbacks
    return r


def markdown(args, t: dict, h: dict | None, folds_rows: list[dict]) -> str:
    folds = f"fold {args.only_fold} of {args.folds}" if args.only_fold is not None else f"{args.folds} folds"
    lines = [f"### DCG on h2sl's {args.corpus} ({folds}, gold trees, dictionary: {args.dictionary})", "",
             "| system | examples | complete trees | roots | ms per example (median) | train s per fold |",
             "|---|---:|---:|---:|---:|---:|",
             f"| DCG (ours, this run) | {t['examples']} | {t['complete']} ({t['complete_acc']:.0%}) | "
             f"{t['root']} ({t['root_acc']:.0%}) | {t['ms_per_example_median']:.2f} | {t['train_s_mean']:.2f} |"]
    ci = lambda c: f"[{c['low']:.2f}, {c['high']:.2f}]"  # noqa: E731
    lines[-1] += f"\n\ncomplete trees {ci(t['complete_ci'])}, roots {ci(t['root_ci'])} (Wilson 95%)"
    lines += ["", "| fold | examples | complete trees | roots | ms per example: median, p95 (CPU median, p95) "
              "| train s (CPU) |", "|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {fr['fold']} | {fr['test_examples']} | {fr['complete']} {ci(fr['complete_ci'])} | "
              f"{fr['root']} {ci(fr['root_ci'])} | {fr['median_ms']:.2f}, {fr['p95_ms']:.2f} "
              f"({fr['cpu_median_ms']:.2f}, {fr['cpu_p95_ms']:.2f}) | {fr['train_s']:.2f} ({fr['train_cpu_s']:.2f}) |"
              for fr in folds_rows]
    if h:
        lines.append(f"| h2sl (recorded, all {h['examples']} examples) | {h['examples']} | {h['complete']} | "
                     f"{h.get('root', '-')} | {h['s_per_example'] * 1e3:.0f} | {h.get('train_s', '-')} |")
        lines.append("")
        lines.append(f"h2sl / DCG time per example: {h['s_per_example'] * 1e3 / t['ms_per_example_median']:.0f}x "
                     "(h2sl's figures are recorded runs on this kind of machine, not re-run here).")
    lines += ["", machine_line()]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--h2sl", default="/work/shared/reference/h2sl", help="h2sl reference corpora root")
    ap.add_argument("corpus_dir", nargs="?", default=None, metavar="CORPUS",
                    help="a corpus under --h2sl (example_corpus, navigation_corpus/objects_in_groups, "
                         "navigation_corpus/groups, manipulation_corpus) or a directory of h2sl XML files")
    ap.add_argument("--corpus", default="example_corpus", help="the same as CORPUS (default example_corpus)")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--only-fold", "--fold", dest="only_fold", type=int, default=None,
                    help="run only fold K (0-based) of --folds")
    ap.add_argument("--misses", action="store_true",
                    help="print every wrong phrase of the held-out examples: expected vs predicted set")
    ap.add_argument("--json", action="store_true",
                    help="print the result (folds, totals with Wilson intervals, examples) as JSON on stdout")
    ap.add_argument("--dictionary", choices=("fold", "corpus"), default="fold")
    ap.add_argument("--share-values", action="store_true",
                    help="merge overlapping value sets of the fold's dictionary (dcg.h2sl_space.share_values)")
    ap.add_argument("--end-to-end", action="store_true", help="also parse and ground from the text")
    ap.add_argument("--parser", action="store_true", help="also report the parser's cross-validated bracket F1")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="training config override (as dcg train --set)")
    ap.add_argument("--out", default=None, help="JSON results file")
    ap.add_argument("--quick", action="store_true", help="fold 0 only (of --folds)")
    args = ap.parse_args(argv)
    if args.corpus_dir is not None:
        args.corpus = args.corpus_dir
    if args.quick and args.only_fold is None:
        args.only_fold = 0

    if args.only_fold is not None and not 0 <= args.only_fold < args.folds:
        ap.error(f"--fold {args.only_fold} is not in 0..{args.folds - 1}")

    def log(msg):
        print(msg, file=sys.stderr if args.json else sys.stdout, flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        cdir = import_corpus(Path(args.h2sl), args.corpus, Path(tmp))
        result = {"corpus": args.corpus, "k": args.folds, "only_fold": args.only_fold,
                  "fold_rule": "files sorted by name, fold = index mod k; symbol dictionary from the "
                               "training folds" if args.dictionary == "fold" else "whole corpus",
                  "dictionary": args.dictionary, "share_values": args.share_values,
                  "overrides": args.overrides,
                  "h2sl": H2SL.get(args.corpus)}
        if args.parser:
            result["parser"] = parser_cv(cdir, args.folds)
            r = result["parser"]
            log(f"parser: bracket F1 {r['f1']:.3f} (P {r['precision']:.3f} R {r['recall']:.3f}), exact "
                f"{r['exact']:.2f}, {r['fallbacks']} fallbacks, median {r['median_ms']:.3f} ms")
        result.update(run_cv(cdir, args.folds, args.only_fold, args.dictionary, args.end_to_end,
                             args.overrides, log, args.share_values))
    t = result["total"]
    log(f"{args.corpus}: DCG {t['complete']}/{t['examples']} complete trees ({t['complete_acc']:.0%}), "
        f"{t['root']}/{t['examples']} roots ({t['root_acc']:.0%}), {t['ms_per_example_median']:.2f} ms "
        f"median per example, p95 {t['p95_ms']:.2f} (CPU {t['cpu_ms_per_example_median']:.2f}, p95 "
        f"{t['cpu_p95_ms']:.2f}; first grounding in a new world {t['cold_cpu_ms_per_example_median']:.2f} ms CPU, "
        f"p95 {t['cold_cpu_p95_ms']:.2f}, building its space {t['space_cpu_ms_per_example_median']:.2f}), "
        f"{t['train_s_mean']:.2f} s per fold to train ({t['train_cpu_s_mean']:.2f} s CPU, max "
        f"{t['train_cpu_s_max']:.2f})")
    h = H2SL.get(args.corpus)
    if h:
        log(f"h2sl (same folds): {h['complete']}/{h['examples']} complete, "
            + (f"{h['root']}/{h['examples']} roots, " if "root" in h else "")
            + f"{h['s_per_example']} s per example")
    name = Path(args.corpus).name if Path(args.corpus).is_absolute() else args.corpus.replace("/", "__")
    stem = f"h2sl_cv_{name}{'.quick' if args.quick else ''}"
    out = Path(args.out) if args.out else results_dir() / f"{stem}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    from dcg.world import atomic_write_text

    atomic_write_text(out, json.dumps(result, indent=1) + "\n")
    write_csv(out.with_suffix(".csv"), [
        {**{k: v for k, v in fr.items() if not k.endswith("_ci")},
         **{f"{k[:-3]}_{b}": round(fr[k][b], 4) for k in ("complete_ci", "root_ci") for b in ("low", "high")}}
        for fr in result["folds"]])
    if args.misses:
        for r in result["examples"]:
            if r["wrong_phrases"]:
                log(f"=== fold {r['fold']} {r['id']}")
                for w in r["wrong_phrases"]:
                    log(f"  [{w['label']}] {w['phrase']!r}\n      missing: {w['missing']}\n      extra:   {w['extra']}")
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        print()
        print(markdown(args, t, h, result["folds"]))
    log(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
