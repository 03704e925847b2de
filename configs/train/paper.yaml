# The seed paper's 14 examples only (tag 'paper'): trains in well under a second.
#   dcg train configs/train/paper.yaml
base: ../default.yaml
description: log-linear DCG factor on the paper's 14 examples
corpus:
  tags: [paper]
output_dir: runs/models/paper
