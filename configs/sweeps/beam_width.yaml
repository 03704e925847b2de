# Beam width of the DCG's bottom-up search (1 = greedy).
# Run: dcg sweep configs/sweeps/beam_width.yaml [--workers N] [--backend ray [--address ...]] [--resume]
# Quick look: --set trial.corpus.tags=[paper] --set evaluation.folds=2   (the paper's 14 examples)
name: beam_width
description: >-
  inference.beam_width from greedy to 16: accuracy against grounding latency,
  scored by cross-validation on the training split.
base_config: ../default.yaml
grid:
  inference.beam_width: [1, 2, 4, 8, 16]
evaluation: {method: cv, folds: 5}
metrics: [root_accuracy, tree_accuracy, macro_f1, latency_p50_ms, latency_p95_ms, train_seconds]
seeds: [0]   # the log-linear fit is deterministic: intervals over the folds
output_dir: runs/sweeps/beam_width
