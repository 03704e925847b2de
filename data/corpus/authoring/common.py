"""What the corpus authoring scripts share: where the corpus is, and the seeded dev split.

Each script here imports this module first (a script's own folder is on ``sys.path`` when it
is run), which puts this checkout first on ``sys.path``: the scripts then use this
checkout's ``dcg`` even when the venv's editable install points at another one.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path
from typing import TypeVar

HERE = Path(__file__).resolve().parent    # data/corpus/authoring
CORPUS = HERE.parent                       # data/corpus
REPO = CORPUS.parent.parent
sys.path.insert(0, str(REPO))

Row = TypeVar("Row")


def dev_split(rows: list[Row], fraction: float, rng: random.Random) -> tuple[list[Row], list[Row]]:
    """``(dev, train)``: ``rows`` shuffled in place with ``rng``, the first ``round(fraction * n)`` to dev."""
    rng.shuffle(rows)
    n_dev = round(fraction * len(rows))
    return rows[:n_dev], rows[n_dev:]
