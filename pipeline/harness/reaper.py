"""End the processes a driver started when the driver dies, however it dies (``kill -9`` too).

A pool worker can arm the kernel's parent-death signal itself
(:func:`pipeline.harness.interrupts.die_with_parent`); processes started by a
library cannot. A local Ray instance is one: its GCS server and raylet die with
the driver, but its dashboard and runtime-env agents wait for the dead GCS for
about a minute before they exit. :func:`start_reaper` starts a small watcher
process beside the driver: it records, every :data:`POLL_S`, the process trees
under the given roots, and once the driver is gone (its own parent changes) it
sends SIGTERM to every recorded process still running, then SIGKILL to those
alive after :data:`GRACE_S`. A process is only signalled while it is the one
recorded (same start time: :mod:`dcg.processes`), never a process that took
over a pid. The watcher ignores SIGINT and SIGTERM (a Ctrl-C or ``kill`` of the
process group reaches the driver, whose end is what the watcher waits for).

Run as ``python -m pipeline.harness.reaper DRIVER_PID ROOT_PID...``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

from dcg import processes

POLL_S = 0.25
GRACE_S = 3.0
_PROC = Path("/proc")


def _parents() -> dict[int, int]:
    """pid -> parent pid of every process (Linux ``/proc``)."""
    out: dict[int, int] = {}
    for entry in _PROC.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            text = (entry / "stat").read_text(encoding="ascii", errors="replace")
        except OSError:
            continue
        fields = text[text.rfind(")") + 2:].split()
        try:
            out[int(entry.name)] = int(fields[1])
        except (IndexError, ValueError):
            continue
    return out


def children_of(pid: int) -> set[int]:
    """The direct children of ``pid`` now (empty where there is no ``/proc``)."""
    if not _PROC.is_dir():
        return set()
    return {child for child, parent in _parents().items() if parent == pid}


def _trees(roots: Iterable[int]) -> set[int]:
    """``roots`` (those alive) and all their descendants."""
    parents = _parents()
    kids: dict[int, list[int]] = {}
    for child, parent in parents.items():
        kids.setdefault(parent, []).append(child)
    found: set[int] = set()
    todo = [r for r in roots if r in parents]
    while todo:
        pid = todo.pop()
        if pid not in found:
            found.add(pid)
            todo.extend(kids.get(pid, ()))
    return found


def _still(recorded: dict[int, processes.ProcessIdentity]) -> list[int]:
    """The recorded processes that still run (the same process: not a reused pid)."""
    return [pid for pid, who in recorded.items() if processes.liveness(who) is processes.Liveness.ALIVE]


def _signal_all(pids: Iterable[int], sig: int) -> None:
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):   # it ended meanwhile
            os.kill(pid, sig)


def watch(driver: int, roots: Sequence[int]) -> int:
    """The watcher's loop: record the trees under ``roots`` while ``driver`` (this process's
    parent) lives, then end what is left of them. Returns how many were still running."""
    recorded: dict[int, processes.ProcessIdentity] = {}

    def record() -> None:
        # the trees under every recorded process that still runs (the roots once recorded, so
        # that a pid they leave is not followed; a subtree whose parent died is not lost)
        for pid in _trees(_still(recorded) if recorded else roots):
            if pid not in recorded and pid != os.getpid():
                who = processes.identity_of(pid)
                if who is not None:
                    recorded[pid] = who

    while os.getppid() == driver:
        record()
        time.sleep(POLL_S)
    record()   # what was started in the last moments
    left = _still(recorded)
    _signal_all(left, signal.SIGTERM)
    deadline = time.monotonic() + GRACE_S
    while _still(recorded) and time.monotonic() < deadline:
        time.sleep(0.05)
    _signal_all(_still(recorded), signal.SIGKILL)
    return len(left)


def start_reaper(roots: Sequence[int]) -> subprocess.Popen[bytes] | None:
    """Start the watcher for this process and the process trees under ``roots`` (Linux only:
    elsewhere there is no ``/proc`` to follow the trees, and None is returned). The watcher
    exits by itself once this process has ended and its trees are gone."""
    if not roots or not _PROC.is_dir():
        return None
    return subprocess.Popen([sys.executable, "-m", "pipeline.harness.reaper", str(os.getpid()),
                             *map(str, roots)], stdin=subprocess.DEVNULL, close_fds=True)


def main(argv: Sequence[str]) -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    driver, *roots = (int(a) for a in argv)
    watch(driver, roots)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
