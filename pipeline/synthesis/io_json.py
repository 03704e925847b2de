"""slugs' JSON strategy text.

``write_atomic`` is :func:`dcg.world.atomic_write_text` (the project's one
atomic file write), under the name ``dcg synth`` imports it by.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import NotRequired, TypedDict

from dcg.world import atomic_write_text as write_atomic

__all__ = ["CounterNode", "ExplicitStrategy", "StrategyNode", "dumps_strategy", "write_atomic"]


class StrategyNode(TypedDict):
    """A node of an explicit strategy: its goal counter, its position's bits and its successors."""

    rank: int
    state: list[int]
    trans: list[int]


class CounterNode(StrategyNode):
    """A node of an explicit counterstrategy: ``rank`` is the assumption the environment pursues,
    ``goal`` the system goal it blocks and ``layer`` the position's layer of ``mu Z``."""

    goal: int
    layer: int


class ExplicitStrategy(TypedDict):
    """slugs' ``--explicitStrategy --jsonOutput`` document (``counterstrategy`` only in one)."""

    version: int
    slugs: str
    counterstrategy: NotRequired[bool]
    variables: list[str]
    nodes: Mapping[str, StrategyNode]


def dumps_strategy(strategy: ExplicitStrategy) -> str:
    """The explicit strategy as text laid out like slugs' ``--jsonOutput``.

    (``json.loads`` of the result gives back ``strategy``.)
    """
    head = {k: v for k, v in strategy.items() if k not in ("variables", "nodes")}
    parts = ["{" + ",\n ".join(f"{json.dumps(k)}: {json.dumps(v)}" for k, v in head.items()) + ",\n\n"]
    parts.append(f" \"variables\": {json.dumps(strategy['variables'])},\n\n \"nodes\": {{\n")
    items = list(strategy["nodes"].items())
    for n, (key, node) in enumerate(items):
        fields = ",\n".join(f"\t{json.dumps(k)}: {json.dumps(v)}" for k, v in node.items())
        parts.append(f"{json.dumps(key)}: {{\n{fields}\n}}")
        parts.append(",\n\n" if n + 1 < len(items) else "\n\n")
    parts.append("}}\n")
    return "".join(parts)
