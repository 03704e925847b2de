# Feature-group ablation: the full feature set, then each group switched off alone.
# Run: dcg sweep configs/sweeps/ablation_features.yaml [--workers N] [--backend ray [--address ...]] [--resume]
# Quick look: --set trial.corpus.tags=[paper] --set evaluation.folds=2   (the paper's 14 examples)
name: ablation_features
description: >-
  Each feature group of features/templates.py switched off alone against the full set,
  scored by cross-validation on the training split.
base_config: ../default.yaml
variations:
  - {name: all}
  - {name: no-bias, features.groups.bias: false}
  - {name: no-words, features.groups.words: false}
  - {name: no-stems, features.groups.stems: false}
  - {name: no-word_pairs, features.groups.word_pairs: false}
  - {name: no-phrase_label, features.groups.phrase_label: false}
  - {name: no-pos_tags, features.groups.pos_tags: false}
  - {name: no-structure, features.groups.structure: false}
  - {name: no-symbol_attributes, features.groups.symbol_attributes: false}
  - {name: no-world_names, features.groups.world_names: false}
  - {name: no-children, features.groups.children: false}
  - {name: no-geometry, features.groups.geometry: false}
  - {name: no-containment, features.groups.containment: false}
  - {name: with-child_ties, features.groups.child_ties: true}   # off by default
  - {name: no-value_cover, features.groups.value_cover: false}
  - {name: no-value_words, features.groups.value_words: false}
evaluation: {method: cv, folds: 5}
metrics: [root_accuracy, tree_accuracy, macro_f1, latency_p50_ms, latency_p95_ms, train_seconds]
# The log-linear fit (L-BFGS on a convex objective) does not depend on the seed:
# the intervals are over the 5 folds. Add seeds for a model kind that does.
seeds: [0]
output_dir: runs/sweeps/ablation_features
