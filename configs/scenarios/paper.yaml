# The seed paper's three demonstrations (Sec. 4-5): Astrobee starts in the JEM
# near its dock and is told to go to Columbus, with full knowledge, with
# partial knowledge (no Harmony-Columbus connection), and with partial
# knowledge plus the declaration that closes the gap.
name: paper
description: the paper's three demonstrations
model:
  dir: runs/models/default            # trained from train_config if missing
  train_config: configs/default.yaml
simulation:
  flight_mode: nominal
output_dir: runs/scenarios/paper
mlflow:
  experiment: dcg-scenarios
scenarios:
  - name: full_knowledge
    world: paper_full
    utterances: ["go to the columbus capsule"]
    expect: {realizable: true, success: true, path: [jem, harmony, columbus]}
  - name: partial_knowledge
    world: paper_partial
    utterances: ["go to the columbus capsule"]
    expect: {realizable: false, success: false, question: "harmony connected to columbus"}
  - name: partial_plus_declaration
    world: paper_partial
    utterances:
      - "the columbus capsule is connected to the harmony capsule"
      - "go to the columbus capsule"
    expect: {realizable: true, success: true, path: [jem, harmony, columbus]}
