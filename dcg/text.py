"""Text shared by the corpus, the parser, the features and the replies: tokenisation, and a
list of words joined as a phrase ("a, b and c")."""

from __future__ import annotations

import re
from collections.abc import Sequence

_PUNCT = re.compile(r"[.,!?;:\"()\[\]/]|(?<=\w)-+(?=\w)|(?<!\w)-+|-+(?!\w)")
#: A letter next to a digit: "node3" is "node 3", as people also write it.
_ALNUM = re.compile(r"(?<=[a-z])(?=\d)|(?<=\d)(?=[a-z])")


def tokenize(utterance: str) -> list[str]:
    """Lower-cased word tokens; sentence punctuation and hyphens dropped, apostrophes kept.

    "Astrobee, go to the JEM." -> ["astrobee", "go", "to", "the", "jem"]
    """
    return _ALNUM.sub(" ", _PUNCT.sub(" ", utterance.lower())).split()


def within_one_edit(a: str, b: str, min_length: int = 5) -> bool:
    """Whether ``a`` and ``b`` differ by at most one insertion, deletion, substitution or
    swap of neighbours; words shorter than ``min_length`` must match exactly (a typo of a
    long name is still the name, "hamrony" is harmony; "lab" is not "lap")."""
    if a == b:
        return True
    if abs(len(a) - len(b)) > 1 or min(len(a), len(b)) < min_length:
        return False
    if len(a) == len(b):
        diff = [i for i in range(len(a)) if a[i] != b[i]]
        return len(diff) == 1 or (len(diff) == 2 and diff[1] == diff[0] + 1
                                  and a[diff[0]] == b[diff[1]] and a[diff[1]] == b[diff[0]])
    if len(a) > len(b):
        a, b = b, a
    return any(b[:i] + b[i + 1:] == a for i in range(len(b)))


def list_phrase(items: Sequence[str], conjunction: str = "and") -> str:
    """``a, b and c``."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + f" {conjunction} " + items[-1]
