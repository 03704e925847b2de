# The neural factor model (train/neural.py): same features, beam search and model files as the
# log-linear DCG factor, scored by a wide-and-deep MLP over the sparse feature row.
# Needs the neural extra: pip install .[neural]
# e.g. dcg train configs/neural.yaml --set model.neural.hidden=[128] --set model.neural.epochs=20
base: default.yaml
description: neural (wide-and-deep MLP) DCG factor on the annotated corpus
corpus:
  dev_split: dev              # early stopping on the dev split (validation_fraction is then unused)
model:
  kind: neural
  neural:
    hidden: [64]              # hidden layer sizes; the first is the learnt feature embedding
    wide: true                # plus the log-linear term w . x
    lr: 0.01                  # Adam
    epochs: 30                # at most
    patience: 5               # early stopping: epochs without a better validation score
    monitor: error            # validation score: weighted error rate (ties: later epoch) or loss
    batch_size: 256           # distinct (merged) rows per mini-batch
    weight_decay: 1.0e-6      # L2 (Adam) on the dense layers
    table_l2: 1.0e-5          # L2 on the embedding-table rows each batch touches (sparse, lazy)
    dropout: 0.1              # after each hidden layer
    feature_dropout: 0.0      # drop this share of each row's active features while training
    validation_fraction: 0.1  # seeded hold-out of the (unmerged) training rows, for early stopping
    refit: false              # true: retrain on all rows for the best epoch count (twice the time)
    threads: 1                # torch threads while fitting (1: reproducible bit for bit)
output_dir: runs/models/neural
