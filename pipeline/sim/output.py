"""Trajectory files and the top-down station plot, written atomically."""

from __future__ import annotations

import gc
import io
import json
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from dcg.world import atomic_write_bytes

from .geometry import Station
from .rotation import yaw
from .simulator import Trajectory

_CAPSULE_COLOURS = {
    "jem": "#4e79a7", "harmony": "#f28e2b", "columbus": "#59a14f", "us_lab": "#e15759",
    "node1": "#76b7b2", "node3": "#edc948", "cupola": "#b07aa1",
}


def trajectory_csv(trajectory: Trajectory) -> bytes:
    """CSV with one row per 62.5 Hz sample: time, position, attitude (x, y, z, w), yaw, capsule."""
    buf = io.StringIO()
    buf.write("time_s,x_m,y_m,z_m,qx,qy,qz,qw,yaw_rad,capsule\n")
    cols = np.column_stack([trajectory.time, trajectory.position, trajectory.attitude, yaw(trajectory.attitude)])
    names = np.array([c or "" for c in trajectory.capsule_names], dtype=object)
    rows = [",".join(f"{v:.6f}" for v in row) + "," + name for row, name in zip(cols.tolist(), names)]
    buf.write("\n".join(rows))
    buf.write("\n")
    return buf.getvalue().encode()


def write_json(path: Path, data: Mapping[str, Any]) -> Path:
    return atomic_write_bytes(path, (json.dumps(data, indent=2, sort_keys=False) + "\n").encode())


@contextmanager
def _young_garbage() -> Iterator[None]:
    """Free what the block allocated and dropped, reference cycles included, when it ends.

    A matplotlib figure is a web of reference cycles (about 0.7 MB per figure plus its line data)
    that only the cyclic collector frees. Drawn with the collector running, the figure lives
    through young collections and is promoted to the oldest generation, which a large process
    (a long chat session, a test suite) collects rarely: one figure per mission then piles up.
    With the collector paused, everything the block allocated is still in the youngest
    generation when it ends, so collecting that generation alone (milliseconds, whatever the
    size of the process) frees the figure."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
        gc.collect(0)


def station_plot_png(station: Station, trajectory: Trajectory | None = None, title: str = "") -> bytes:
    """Top-down (x-y) PNG of the module boxes, hatches, capsule centres and the robot's path
    (its figure freed before this returns: see :func:`_young_garbage`)."""
    with _young_garbage():
        return _station_plot_png(station, trajectory, title)


def _station_plot_png(station: Station, trajectory: Trajectory | None, title: str) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    fig = Figure(figsize=(9, 8.5), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for cid, capsule in station.capsules.items():
        colour = _CAPSULE_COLOURS.get(cid, "#bab0ac")
        for box in capsule.boxes:
            ax.add_patch(Rectangle(box.lo[:2], box.hi[0] - box.lo[0], box.hi[1] - box.lo[1],
                                   facecolor=colour, edgecolor=colour, alpha=0.25, lw=0.8))
        cx, cy, _ = capsule.centre
        ax.plot(cx, cy, "+", color=colour, ms=10, mew=2)
        ax.annotate(cid, (cx, cy), textcoords="offset points", xytext=(6, 6), fontsize=9, color="black")
    hatch_xy = np.array([h.centre[:2] for h in station.hatches])
    ax.plot(hatch_xy[:, 0], hatch_xy[:, 1], "s", color="black", ms=5, label="hatch centre")
    ax.plot(*station.dock.position[:2], "D", color="grey", ms=6, label="dock")
    if trajectory is not None and len(trajectory):
        p = trajectory.position
        ax.plot(p[:, 0], p[:, 1], "-", color="crimson", lw=1.6, label="path")
        ax.plot(p[0, 0], p[0, 1], "o", color="green", ms=8, label="start")
        ax.plot(p[-1, 0], p[-1, 1], "X", color="crimson", ms=10, label="end")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m, forward)")
    ax.set_ylabel("y (m, starboard)")
    ax.invert_yaxis()   # +z is nadir: looking down from zenith, starboard (+y) is drawn downwards
    ax.set_title(title or f"{station.name}: top view")
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(True, lw=0.3, alpha=0.5)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return buf.getvalue()
