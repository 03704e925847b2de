# Log-linear against neural factor model (model.kind).
# Run: dcg sweep configs/sweeps/model_kind.yaml [--workers N] [--backend ray [--address ...]] [--resume]
# Quick look: --set trial.corpus.tags=[paper] --set evaluation.folds=2   (the paper's 14 examples)
name: model_kind
description: >-
  The DCG's log-linear factor against the neural factor, same features and search,
  scored by cross-validation on the training split. Where the neural kind is
  not installed its trials are recorded as failed (mlflow status FAILED, with the error).
base_config: ../default.yaml
variations:
  - {name: loglinear, model.kind: loglinear}
  - {name: neural, model.kind: neural}
evaluation: {method: cv, folds: 5}
metrics: [root_accuracy, tree_accuracy, macro_f1, latency_p50_ms, latency_p95_ms, train_seconds]
seeds: [0, 1, 2]   # the neural model's initialisation depends on the seed
output_dir: runs/sweeps/model_kind
