"""Feature templates of the DCG factor (language x symbol x children/world conjunctions)."""

from .featurizer import Featurizer
from .templates import GROUPS

__all__ = ["Featurizer", "GROUPS"]
