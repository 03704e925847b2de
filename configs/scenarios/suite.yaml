# A seeded suite of 100 generated scenarios: stations of 3-30 modules (trees
# and graphs with cycles), a quarter of the hatches unknown to the robot, some
# hatches sealed, commands and declarations from the held-out test split
# re-targeted to the generated modules (names no training world has), an
# oracle that answers repair questions truthfully.
name: suite
model:
  dir: runs/models/default
  train_config: configs/default.yaml
# one-hot for small stations, the binary location encoding for large ones
encoding: auto
output_dir: runs/scenarios/suite
mlflow:
  experiment: dcg-scenarios
suite:
  n: 100
  seed: 0
  capsules: [3, 30]
  cycle_fraction: 0.3
  unknown_fraction: 0.25
  sealed_probability: 0.2
  declare_probability: 0.3
  pickup_probability: 0.2
  max_questions: 4
  utterance_split: test
