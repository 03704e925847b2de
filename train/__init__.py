"""Training the DCG factor model and grounding with it (:class:`Grounder`)."""

from .grounder import Grounder, Grounding, PhraseGrounding, classify_root

__all__ = ["Grounder", "Grounding", "PhraseGrounding", "classify_root"]

# Registers ``model.kind: neural`` and the ``model.neural`` config section (torch is imported only
# when a neural model is built, fitted or loaded; see train/neural.py).
from . import neural as _neural  # noqa: E402,F401
