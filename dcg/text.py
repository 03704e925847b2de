"""Tokenisation shared by the corpus, the parser and the features."""

from __future__ import annotations

import re

_PUNCT = re.compile(r"[.,!?;:\"()\[\]]")


def tokenize(utterance: str) -> list[str]:
    """Lower-cased word tokens; sentence punctuation dropped, apostrophes kept.

    "Astrobee, go to the JEM." -> ["astrobee", "go", "to", "the", "jem"]
    """
    return _PUNCT.sub(" ", utterance.lower()).split()
