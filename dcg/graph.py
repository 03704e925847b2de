"""Search in a capsule graph: the one definition of "reachable" and of a route.

A graph is an adjacency mapping ``node -> neighbours`` (:func:`adjacency`
builds one from undirected edges, neighbours sorted, so every search breaks
ties the same way). :func:`reachable` is breadth-first order from a start;
:func:`route` a fewest-edge path. :meth:`dcg.world.World.reachable_from` and
:meth:`dcg.world.World.route` apply them to a world's known connections; the
evaluation suite applies them to a generated station's true hatches, the
repair search to the robot's knowledge.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping, Sequence

Adjacency = Mapping[str, Sequence[str]]


def adjacency(edges: Iterable[tuple[str, str]], nodes: Iterable[str] = ()) -> dict[str, list[str]]:
    """``node -> sorted neighbours`` of undirected ``edges``; ``nodes`` adds ones without edges."""
    adj: dict[str, set[str]] = {n: set() for n in nodes}
    for a, b in edges:
        adj.setdefault(a, set()).add(b)
        adj.setdefault(b, set()).add(a)
    return {n: sorted(nbrs) for n, nbrs in adj.items()}


def _parents(adj: Adjacency, start: str, goal: str | None = None) -> dict[str, str | None]:
    """Breadth-first parents from ``start``, in visiting order; stops once ``goal`` is seen."""
    parent: dict[str, str | None] = {start: None}
    queue = deque([start])
    while queue:
        here = queue.popleft()
        for nxt in adj.get(here, ()):
            if nxt not in parent:
                parent[nxt] = here
                if nxt == goal:
                    return parent
                queue.append(nxt)
    return parent


def reachable(adj: Adjacency, start: str) -> tuple[str, ...]:
    """The nodes reachable from ``start`` (itself first), in breadth-first order."""
    return tuple(_parents(adj, start))


def route(adj: Adjacency, start: str, goal: str) -> tuple[str, ...]:
    """A fewest-edge path ``start ... goal``; ``(start,)`` if they are the same, ``()`` if none."""
    if start == goal:
        return (start,)
    parent = _parents(adj, start, goal)
    if goal not in parent:
        return ()
    path = [goal]
    while (up := parent[path[-1]]) is not None:
        path.append(up)
    return tuple(reversed(path))
