# Regularisation: the log-linear factor's inverse L2 strength model.C.
# Run: dcg sweep configs/sweeps/regularisation.yaml [--workers N] [--backend ray [--address ...]] [--resume]
# Quick look: --set trial.corpus.tags=[paper] --set evaluation.folds=2   (the paper's 14 examples)
name: regularisation
description: >-
  model.C (scikit-learn's inverse regularisation strength) over three decades,
  scored by cross-validation on the training split.
base_config: ../default.yaml
grid:
  model.C: [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0]
evaluation: {method: cv, folds: 5}
metrics: [root_accuracy, tree_accuracy, macro_f1, latency_p50_ms, latency_p95_ms, train_seconds]
seeds: [0]   # the log-linear fit is deterministic: intervals over the folds
output_dir: runs/sweeps/regularisation
