"""Names of world objects in plain words, for replies and spec comments."""

from __future__ import annotations

from collections.abc import Sequence

# list_phrase lives in dcg.text, where the task wording (dcg.tasks) uses it too
from dcg.text import list_phrase as list_phrase
from dcg.world import World

_SMALL_WORDS = {"a", "an", "of", "the", "to", "in", "on", "at", "and", "or"}


def _is_acronym(word: str, names: Sequence[str]) -> bool:
    """``jem`` for "japanese experiment module": a word spelled by another name's initials."""
    if len(word) < 2 or not word.isalpha():
        return False
    for n in names:
        parts = n.split()
        if len(parts) == len(word) and "".join(p[0] for p in parts) == word:
            return True
    return False


def display_name(world: World, object_id: str) -> str:
    """Plain-words name: the first alias, title-cased sensibly ("JEM", "US Lab", "Node 2")."""
    if object_id not in world:
        return object_id
    obj = world[object_id]
    names = obj.all_names()
    first = names[0]
    words: list[str] = []
    parts = first.split()
    for i, w in enumerate(parts):
        inner = 0 < i < len(parts) - 1
        if w in _SMALL_WORDS and inner:
            words.append(w)
        elif _is_acronym(w, names[1:]) or (len(w) <= 2 and w.isalpha()):
            words.append(w.upper())
        else:
            words.append(w[:1].upper() + w[1:])
    return " ".join(words)


def object_phrase(world: World, object_id: str) -> str:
    """E.g. "the drill"; capsules are named without an article ("Harmony")."""
    if object_id in world and world[object_id].is_capsule:
        return display_name(world, object_id)
    if object_id in world:
        return "the " + world[object_id].all_names()[0]
    return object_id
