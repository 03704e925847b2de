"""``dcg run [CONFIG]``: the main job (train, evaluate, the paper's scenarios), logged to mlflow."""

from __future__ import annotations

import argparse

from pipeline.commands import add_overrides


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="the main job: train, evaluate, run the paper's scenarios",
                       description="Train the default model, evaluate it on the held-out splits (annotated "
                                   "and parsed), and run the paper's three scenarios; one mlflow parent run "
                                   "with a child per stage; ends with the summary tables (also the parent run's "
                                   "summary.md and tables/*.csv).")
    p.add_argument("config", nargs="?", default="configs/pipeline.yaml", help="pipeline config YAML")
    add_overrides(p)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from pipeline.harness.runner import format_report, load_pipeline_config, run_pipeline
    from train.config import resolve_path

    source = resolve_path(args.config)
    cfg = load_pipeline_config(source, args.overrides)
    report = run_pipeline(cfg, log=(lambda s: print(s, file=sys.stderr)) if args.json else print,
                          source=source, overrides=args.overrides)
    print(json.dumps(report, indent=2, default=str) if args.json else "\n" + format_report(report))
    return 0 if report["all_as_expected"] else 1
