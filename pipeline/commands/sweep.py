"""``dcg sweep SWEEP.yaml``: train and score many configs, in parallel, tracked in mlflow.

See :mod:`pipeline.experiments` and ``configs/sweeps/``. ``--set KEY=VALUE``
sets a key of the sweep file (``seeds=[0]``, ``evaluation.folds=2``,
``grid.model.C=[1,10]``, ``output_dir=...``: where the report goes);
``--set trial.KEY=VALUE`` sets every trial's training config
(``trial.corpus.tags=[paper]``). A key given in the other form is an error
naming both. ``seed=N`` (or ``trial.seed=N``) runs the trials with that one
seed, as ``seeds=[N]``. Hydra-style positionals (``dcg sweep FILE
trial.seed=1``) are read as ``--set``.
"""

from __future__ import annotations

import argparse
import sys

from pipeline.commands import add_overrides


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep", help="run a sweep of training configs (grid/variations x seeds) and report",
        description="Run every trial of a sweep file (each variant's training config with each seed), "
                    "in parallel on local processes or a Ray cluster; log one mlflow child run per trial "
                    "under a parent run; write a comparison table and plots to the sweep's output_dir.")
    p.add_argument("sweep", help="a sweep YAML file (see configs/sweeps/)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="parallel trials (default: the number of CPUs, at most the number of trials)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local processes (default) or Ray")
    p.add_argument("--address", default=None,
                   help="with --backend ray: the cluster to join (e.g. auto or ray://host:10001); "
                        "default: start a local Ray instance")
    p.add_argument("--resume", action="store_true",
                   help="skip the trials this output_dir already finished (same config and seed)")
    add_overrides(p, "override a key of the sweep file (seeds=[0,1], evaluation.folds=2, output_dir=DIR: "
                     "where the report goes); trial.KEY=VALUE overrides every trial's training config "
                     "instead (trial.corpus.tags=[paper]); seed=N runs the trials with that one seed "
                     "(repeatable)")
    p.add_argument("--only", action="append", default=[], metavar="VARIANT",
                   help="run only this variant (repeatable; names as --dry-run lists them)")
    p.add_argument("--dry-run", action="store_true", help="validate and list the trials; run nothing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (--quiet: none either)")
    p.add_argument("--strict", action="store_true", help="exit 1 when any trial failed")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import os

    from dcg.readers import check_output_dir
    from pipeline.experiments import make_backend, run_sweep
    from pipeline.experiments.dcg_trial import DCGTrial, check_metrics, load_dcg_sweep

    spec = load_dcg_sweep(args.sweep, args.overrides)
    check_metrics(spec)
    check_output_dir(spec.output_dir, "output_dir (where the sweep's report goes)")
    for note in spec.notes:
        print(note, file=sys.stderr)
    if args.only:
        spec.select(args.only)
    trials = spec.trials()
    if args.dry_run:
        print(f"sweep {spec.name}: {len(spec.variants)} variant(s) x {len(spec.seeds)} seed(s) = "
              f"{len(trials)} trial(s); {spec.evaluation.describe()}; report in {spec.output_dir} "
              "(the sweep's output_dir)")
        for t in trials:
            over = ", ".join(f"{k}={v}" for k, v in t.overrides) or "-"
            print(f"  {t.id}  {t.name:<40} {over}")
        return 0
    workers = args.workers or max(1, min(os.cpu_count() or 1, len(trials)))
    backend = make_backend(args.backend, workers, args.address)
    print(f"sweep {spec.name}: {len(trials)} trial(s) on {backend.describe()}; "
          f"{spec.evaluation.describe()}", file=sys.stderr)
    out = run_sweep(spec, DCGTrial(spec.evaluation), backend, resume=args.resume,
                    progress=not (args.no_progress or args.quiet))
    print((out.out_dir / "summary.md").read_text(encoding="utf-8"))
    print(f"{len(out.finished)} finished, {len(out.failed)} failed"
          + (f", {out.skipped} from an earlier run" if out.skipped else "")
          + f"; report in {out.out_dir}; mlflow parent run {out.parent_run_id} "
          f"(experiment {spec.experiment})", file=sys.stderr)
    return 1 if args.strict and out.failed else 0
