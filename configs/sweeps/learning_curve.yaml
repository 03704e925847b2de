# Learning curve: accuracy against the share of the training data used.
# Run: dcg sweep configs/sweeps/learning_curve.yaml [--workers N] [--backend ray [--address ...]] [--resume]
# Quick look: --set trial.corpus.tags=[paper] --set evaluation.folds=2   (the paper's 14 examples)
name: learning_curve
description: >-
  corpus.train_fraction from 0.1 to 1.0 of each cross-validation fold's training part
  (a seeded subsample, so each seed sees different examples); the test folds stay whole.
base_config: ../default.yaml
grid:
  corpus.train_fraction: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
evaluation: {method: cv, folds: 5}
metrics: [root_accuracy, tree_accuracy, macro_f1, latency_p50_ms, latency_p95_ms, train_seconds]
seeds: [0, 1, 2]
output_dir: runs/sweeps/learning_curve
