"""The four capsules the replanning and task tests fly: Leonardo, Unity, Tranquility and Destiny at
the corners of a 7 m square, joined in a ring, as the text of a world file."""

from __future__ import annotations

from collections.abc import Collection

RING_HATCHES = (("leonardo", "unity"), ("unity", "tranquility"), ("tranquility", "destiny"), ("destiny", "leonardo"))

_OBJECTS = """objects:
  - {id: leonardo, type: capsule, names: [leonardo], position: [0.0, 0.0, 0.0]}
  - {id: unity, type: capsule, names: [unity, node one], position: [7.0, 0.0, 0.0]}
  - {id: tranquility, type: capsule, names: [tranquility, node three], position: [7.0, 7.0, 0.0]}
  - {id: destiny, type: capsule, names: [destiny, us lab], position: [0.0, 7.0, 0.0]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: leonardo}
"""


def ring_world(name: str, closed: Collection[tuple[str, str]] = ()) -> str:
    """The ring world named ``name``, without the hatches in ``closed`` (each as in RING_HATCHES)."""
    unknown = set(closed) - set(RING_HATCHES)
    if unknown:
        raise ValueError(f"not a hatch of the ring: {sorted(unknown)}")
    connections = "".join(f"  - [{a}, {b}]\n" for a, b in RING_HATCHES if (a, b) not in closed)
    return f"name: {name}\nrobot: astrobee\n{_OBJECTS}connections:\n{connections}"
