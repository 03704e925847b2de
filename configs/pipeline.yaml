# The main job (`dcg run`, the README's first quick-start command): train the
# default model, evaluate it on the held-out splits, fly the paper's scenarios.
description: train, evaluate and run the paper's scenarios
train_config: configs/default.yaml
model_dir: runs/models/default
evaluate:
  meaning_sets: [free]  # blind sets in data/corpus/free/, raw text with intended meanings
  splits: [test, novel]
  parsed: true          # also ground parsed raw text, not only the annotated trees
scenarios: configs/scenarios/paper.yaml
output_dir: runs/pipeline
mlflow:
  experiment: dcg-pipeline
