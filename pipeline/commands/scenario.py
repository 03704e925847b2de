"""``dcg scenario CONFIG [--json]``: end-to-end scenarios or a generated suite."""

from __future__ import annotations

import argparse
import json

from pipeline.commands import add_overrides


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenario", help="run end-to-end scenarios: words -> grounding -> GR(1) -> flight",
                       description="Run the scenarios of a scenario file (configs/scenarios/paper.yaml: the "
                                   "paper's three demonstrations) or a generated suite "
                                   "(configs/scenarios/suite.yaml), logged to mlflow.")
    p.add_argument("config", help="scenario YAML file")
    add_overrides(p, "override a config key, e.g. --set simulation.flight_mode=difficult")
    p.add_argument("--json", action="store_true", help="print JSON (one object per scenario)")
    p.add_argument("--no-mlflow", action="store_true", help="do not log to mlflow")
    p.add_argument("--dialogue", action="store_true", help="also print each scenario's dialogue")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys

    from dcg.readers import check_output_dir
    from pipeline.harness import tracking
    from pipeline.harness.progress import stage
    from pipeline.harness.scenario import format_dialogue, format_table, load_scenario_config, run_scenario_file

    cfg = load_scenario_config(args.config, args.overrides)
    check_output_dir(cfg["output_dir"], "output_dir (where the scenario results go)")
    log = (lambda s: print(s, file=sys.stderr)) if args.json else print
    # the runs the scenario runner starts get the config's name as a tag (pipeline.harness.tracking)
    run_tags = tracking.defaults(config=args.config, overrides=args.overrides)
    if cfg["suite"]:
        from pipeline.harness.suite import format_suite_report, run_suite_file

        with run_tags:
            report = run_suite_file(cfg, use_mlflow=not args.no_mlflow, log=log,
                                    progress=not (args.json or args.quiet))
        if args.json:
            print(json.dumps(report, indent=2))
        else:
            print(format_suite_report(report))
        return 0 if report["false_successes"] == 0 else 1
    with run_tags, stage(f"running the scenarios of {args.config}"):
        results = run_scenario_file(cfg, use_mlflow=not args.no_mlflow, log=log)
    if args.json:
        for r in results:
            print(json.dumps(r.to_json()))
    else:
        if args.dialogue:
            for r in results:
                print(format_dialogue(r))
                print()
        print(format_table(results))
    failed = [r.name for r in results if r.as_expected is False or r.false_successes]
    if failed:
        for r in results:
            for m in r.mismatches:
                print(f"{r.name}: {m}", file=sys.stderr)
        return 1
    return 0
