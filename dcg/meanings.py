"""Intended meanings written as short notations, and held-out sets of (utterance, meaning).

Writers who annotate utterances (the blind ``free`` sets, the written
training examples) give the meaning of the whole utterance, not a tree::

    navigate columbus         -> action(navigate,columbus)
    pickup drill_1            -> action(pickup,drill_1)
    connected harmony jem     -> connected(harmony,jem)
    located wrench ihab       -> located(wrench,ihab)
    ask_where drill           -> ask_where(drill)      (also ask_connected, ask_located,
                                                        ask_route, ask_contents, ask_capabilities)
    not_navigate columbus     -> negated(navigate,columbus)   (not_pickup likewise)
    social | stop | unsupported -> speech_act(social) ...
    unclear                   -> nothing (the root grounds no symbol)

A *meaning set* is a JSONL file of ``{"id", "utterance", "world", "meaning",
"voice", "writer"}`` lines: raw text and its intended meaning only, the way a
user would type it, evaluated from raw text (:mod:`eval.outcomes`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

from .errors import DCGError, SymbolSyntaxError
from .symbols import ACTION, DECLARATIVE, Symbol
from .world import World, resolve_world

#: The notation's heads -> (symbol class, fixed leading arguments).
MEANING_FORMS: dict[str, tuple[str, ...]] = {
    "navigate": ("action", "navigate"), "pickup": ("action", "pickup"),
    "connected": ("connected",), "located": ("located",),
    "ask_where": ("ask_where",), "ask_connected": ("ask_connected",),
    "ask_located": ("ask_located",), "ask_route": ("ask_route",),
    "ask_contents": ("ask_contents",), "ask_capabilities": ("ask_capabilities",),
    "not_navigate": ("negated", "navigate"), "not_pickup": ("negated", "pickup"),
    "social": ("speech_act", "social"), "stop": ("speech_act", "stop"),
    "unsupported": ("speech_act", "unsupported"),
}
UNCLEAR = "unclear"
#: Where a corpus keeps its meaning sets: ``<corpus dir>/free/<name>.jsonl``.
MEANING_SET_DIR = "free"
_KEYS = {"id", "utterance", "world", "meaning", "voice", "writer", "note"}


def meaning_symbol(text: str) -> Symbol | None:
    """``"navigate columbus"`` -> ``action(navigate,columbus)``; ``"unclear"`` -> None.

    Raises ValueError for an unknown head or a wrong number of arguments.
    """
    parts = text.split()
    if not parts:
        raise ValueError("empty meaning")
    head, args = parts[0], parts[1:]
    if head == UNCLEAR and not args:
        return None
    if head not in MEANING_FORMS:
        raise ValueError(f"unknown meaning {head!r}; known: {', '.join(sorted(MEANING_FORMS) + [UNCLEAR])}")
    cls, *fixed = MEANING_FORMS[head]
    try:
        return Symbol.make(cls, *fixed, *args)
    except SymbolSyntaxError as e:
        raise ValueError(f"meaning {text!r}: {e}") from None


@dataclass(frozen=True)
class MeaningExample:
    """One utterance of a meaning set with its intended meaning (None: not understandable)."""

    id: str
    utterance: str
    world: World
    meaning: Symbol | None
    voice: str = ""
    writer: str = ""
    world_ref: str = ""

    @property
    def in_scope(self) -> bool:
        """Whether the robot should act on it (a command or a fact)."""
        return self.meaning is not None and self.meaning.kind in (ACTION, DECLARATIVE)


def meaning_set_path(corpus_dir: str | os.PathLike, name: str) -> Path:
    """The file of the meaning set ``name`` of the corpus in ``corpus_dir`` (it may not exist)."""
    return Path(corpus_dir) / MEANING_SET_DIR / f"{name}.jsonl"


def load_meaning_set(path: str | os.PathLike, world_dirs: tuple[str | os.PathLike, ...] = ()
                     ) -> list[MeaningExample]:
    """Read a meaning set; every problem raises :class:`DCGError` naming file:line."""
    p = Path(path)
    if not p.is_file():
        raise DCGError(f"{p}: no such meaning set")
    search = [p.parent, p.parent.parent / "worlds", *world_dirs]
    worlds: dict[str, World] = {}
    out: list[MeaningExample] = []
    ids: set[str] = set()
    for lineno, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        where = f"{p}:{lineno}"
        try:
            d = json.loads(line)
        except ValueError as e:
            raise DCGError(f"{where}: not valid JSON ({e})") from None
        if not isinstance(d, dict):
            raise DCGError(f"{where}: expected a JSON object")
        missing = {"id", "utterance", "world", "meaning"} - set(d)
        if missing:
            raise DCGError(f"{where}: missing key(s) {sorted(missing)}")
        extra = set(d) - _KEYS
        if extra:
            raise DCGError(f"{where}: unknown key(s) {sorted(extra)}; allowed: {sorted(_KEYS)}")
        if d["id"] in ids:
            raise DCGError(f"{where}: duplicate id {d['id']!r}")
        ids.add(d["id"])
        ref = d["world"]
        if ref not in worlds:
            try:
                worlds[ref] = resolve_world(ref, search)
            except DCGError as e:
                raise DCGError(f"{where}: world {ref!r}: {e}") from None
        try:
            meaning = meaning_symbol(str(d["meaning"]))
        except ValueError as e:
            raise DCGError(f"{where}: {e}") from None
        world = worlds[ref]
        if meaning is not None:
            unknown = [a for a in meaning.args if isinstance(a, str) and a not in world
                       and a not in MEANING_FORMS.get(str(d["meaning"]).split()[0], ())]
            if unknown:
                raise DCGError(f"{where}: meaning {d['meaning']!r} names {unknown[0]!r}, which world "
                               f"{ref!r} does not have")
        out.append(MeaningExample(d["id"], d["utterance"], world, meaning, d.get("voice", ""),
                                  d.get("writer", ""), ref))
    return out
