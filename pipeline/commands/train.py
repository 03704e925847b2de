"""``dcg train [CONFIG] [--set key=value ...]``: fit a grounder and write its model directory."""

from __future__ import annotations

import argparse

from pipeline.commands import add_overrides


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train the DCG factor model and write a model directory",
                       description="Train the DCG grounding model from a training config "
                                   "(default configs/default.yaml) and write it to output_dir.")
    p.add_argument("config", nargs="?", default=None, help="training config YAML (default: configs/default.yaml)")
    add_overrides(p, "override a config key, e.g. --set model.C=1.0 (repeatable)")
    p.add_argument("--no-mlflow", action="store_true", help="do not log the run to mlflow")
    p.add_argument("--register", metavar="NAME", default=None,
                   help="register the logged model in the mlflow model registry under NAME "
                        "(a new version each time)")
    p.add_argument("--quiet", action="store_true", help="print only the model directory (and no progress lines)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from dcg.corpus import load_corpus
    from dcg.readers import check_output_dir
    from pipeline.harness.progress import stage
    from train.config import DEFAULT_CONFIG, load_train_config, resolve_path
    from train.fit import select_examples, train_grounder, training_accuracy

    cfg = load_train_config(args.config, args.overrides)
    check_output_dir(cfg["output_dir"], "output_dir (the model directory)")   # before 30 s of training
    say = (lambda s: None) if args.quiet else print
    with stage(f"reading the corpus {cfg['corpus']['path']}"):
        corpus = load_corpus(resolve_path(cfg["corpus"]["path"]))
        examples = select_examples(corpus, cfg["corpus"]["train_splits"], cfg["corpus"], cfg["seed"],
                                   cfg["corpus"]["train_fraction"])
    out = Path(cfg["output_dir"])

    def body() -> dict:
        t0 = time.perf_counter()
        with stage(f"training on {len(examples)} examples: featurising, then fitting"):
            grounder, report = train_grounder(cfg, corpus, examples, log=say)
        limit = cfg["evaluation"]["train_accuracy_limit"]
        with stage(f"scoring the training accuracy on {min(limit, len(examples))} examples"):
            acc, n_acc = training_accuracy(grounder, examples, limit, cfg["seed"])
        grounder.metadata["train_root_accuracy"] = acc
        with stage(f"writing the model to {out}"):
            grounder.save(out)
        metrics = {"train_time_s": report.train_s, "featurize_time_s": report.featurize_s,
                   "fit_time_s": report.fit_s, "n_examples": report.n_examples, "n_phrases": report.n_phrases,
                   "n_rows": report.n_rows, "n_unique_rows": report.n_unique_rows,
                   "n_features": report.n_features, "train_root_accuracy": acc,
                   "train_accuracy_examples": n_acc, "total_time_s": time.perf_counter() - t0}
        return {"report": report, "metrics": metrics}

    run_id = version = url = ui = None
    if args.register and args.no_mlflow:
        from dcg.errors import ConfigError

        raise ConfigError("--register needs mlflow: drop --no-mlflow")
    if args.no_mlflow:
        result = body()
    else:
        from pipeline.harness import tracking

        source = args.config or str(DEFAULT_CONFIG)
        with tracking.run(cfg["mlflow"]["experiment"], run_name=f"train:{out.name}",
                          tracking_uri=cfg["mlflow"]["tracking_uri"], tags={"command": "train"},
                          config=source, overrides=args.overrides, corpus=resolve_path(cfg["corpus"]["path"]),
                          description=f"dcg train: the DCG grounder on {len(examples)} examples (splits "
                                      f"{', '.join(cfg['corpus']['train_splits'])}), written to {out} and "
                                      f"logged as the pyfunc model 'grounder'"
                                      + (f", registered as {args.register}." if args.register else ".")) as active:
            run_id = active.info.run_id
            tracking.log_config(cfg)
            result = body()
            import mlflow

            from pipeline.harness.mlflow_model import log_grounder

            mlflow.log_metrics({k: float(v) for k, v in result["metrics"].items()})
            mlflow.set_tags({"corpus_hash": result["report"].corpus_hash,
                             "dcg.corpus.hash": result["report"].corpus_hash, "dcg.model_dir": str(out)})
            info = log_grounder(out, registered_model_name=args.register,
                                metadata={"dcg.corpus.hash": result["report"].corpus_hash,
                                          "dcg.config": tracking.display_path(source),
                                          "dcg.git.commit": (tracking.git_commit() or ("",))[0]})
            version = getattr(info, "registered_model_version", None)
            url = tracking.ui_url(run_id)
            ui = tracking.ui_command(cfg["mlflow"]["tracking_uri"])
    m = result["metrics"]
    if args.quiet:
        print(out)
        return 0
    print(f"trained on {m['n_examples']} examples ({m['n_phrases']} phrases, {m['n_unique_rows']} distinct "
          f"rows of {m['n_rows']}), {m['n_features']} features, in {m['train_time_s']:.2f}s")
    print(f"train root accuracy {m['train_root_accuracy']:.3f} on {m['train_accuracy_examples']} examples")
    print(f"model written to {out}")
    if run_id is not None:
        print(f"mlflow run {run_id} (experiment {cfg['mlflow']['experiment']}); "
              f"model runs:/{run_id}/grounder" + (f", registered as models:/{args.register}/{version}"
                                                   if args.register else ""))
        print(f"open with: {ui}, then {url}")
    return 0
