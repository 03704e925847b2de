"""Progress lines on stderr for the stages of a command that take over a second.

A command's slow steps are stages::

    with progress.stage("training the grounder on 4233 examples"):
        ...
    for ex in progress.each("grounding the test split", examples, unit="examples"):
        ...

A stage quicker than :data:`DELAY_S` prints nothing; a longer one prints one
line when it has run that long and then one every :data:`EVERY_S` seconds, or
a quarter of the stage's age when that is longer (a two-minute fit writes about
ten lines, not two dozen): ``dcg evaluate: grounding the test split: 120/480
examples (3 s)``. A log never floods. Only the innermost running stage is reported. The lines are
whole lines, never a bar redrawn with ``\\r``: the commands print their own
results while a stage runs, and a log file or pipe stays readable.

Nothing is printed unless :func:`reporting` is active: :func:`pipeline.cli.main`
turns it on for the subcommands of ``pipeline.commands.PROGRESS_COMMANDS``,
off with ``--quiet`` or ``--json`` (stdout JSON only, stderr silent).
Library code (tests, sweep workers, notebooks) calling a stage outside
:func:`reporting` gets no output and no thread. A single daemon thread per
:func:`reporting` block writes the lines, so a stage that is one long call
(scikit-learn's fit) is reported as well as a loop.
"""

from __future__ import annotations

import contextlib
import contextvars
import sys
import threading
import time
from collections.abc import Iterable, Iterator, Sized
from dataclasses import dataclass, field
from typing import TypeVar

#: a stage that ends sooner prints nothing
DELAY_S = 1.0
#: seconds between two lines about the same stage (at least; a quarter of the stage's age if longer)
EVERY_S = 5.0
#: how often the reporting thread looks at the running stage
_POLL_S = 0.1

T = TypeVar("T")


@dataclass
class Stage:
    """One step of a command: what it does, and how far it is when it has counts."""

    what: str
    total: int | None = None
    unit: str = ""
    done: int = 0
    started: float = field(default_factory=time.monotonic)

    def advance(self, n: int = 1) -> None:
        self.done += n

    def line(self, command: str, now: float | None = None) -> str:
        elapsed = (time.monotonic() if now is None else now) - self.started
        counts = ""
        if self.total is not None:
            counts = f": {self.done}/{self.total}" + (f" {self.unit}" if self.unit else "")
        return f"{command}: {self.what}{counts} ({elapsed:.0f} s)"


class Reporter:
    """Writes the progress lines of one command (see the module docstring)."""

    def __init__(self, command: str):
        self.command = command
        self._stages: list[Stage] = []
        self._printed: dict[int, float] = {}     # id(stage) -> when its last line was written
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def push(self, stage: Stage) -> None:
        with self._lock:
            self._stages.append(stage)
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="dcg-progress", daemon=True)
                self._thread.start()

    def pop(self, stage: Stage) -> None:
        with self._lock:
            if stage in self._stages:
                self._stages.remove(stage)
            self._printed.pop(id(stage), None)

    def due(self, now: float) -> str | None:
        """The line to write at ``now``, if the innermost stage has one due."""
        with self._lock:
            if not self._stages:
                return None
            stage = self._stages[-1]
            if now - stage.started < DELAY_S:
                return None
            last = self._printed.get(id(stage))
            if last is not None and now - last < max(EVERY_S, (now - stage.started) / 4):
                return None
            self._printed[id(stage)] = now
            return stage.line(self.command, now)

    def _run(self) -> None:
        while not self._stop.wait(_POLL_S):
            text = self.due(time.monotonic())
            if text is not None:
                try:   # sys.stderr looked up each time: a test's capture, a redirected stream
                    sys.stderr.write(text + "\n")
                    sys.stderr.flush()
                except (OSError, ValueError):   # stderr closed (a pipe gone): progress is not worth an error
                    return

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)


_CURRENT: contextvars.ContextVar[Reporter | None] = contextvars.ContextVar("dcg_progress", default=None)


@contextlib.contextmanager
def reporting(command: str, enabled: bool = True) -> Iterator[None]:
    """Progress lines for the stages run inside the block, named ``command`` (``dcg train``)."""
    if not enabled:
        token = _CURRENT.set(None)
        try:
            yield
        finally:
            _CURRENT.reset(token)
        return
    reporter = Reporter(command)
    token = _CURRENT.set(reporter)
    try:
        yield
    finally:
        _CURRENT.reset(token)
        reporter.close()


@contextlib.contextmanager
def stage(what: str, total: int | None = None, unit: str = "") -> Iterator[Stage]:
    """A stage of the running command; ``advance()`` the yielded :class:`Stage` when it has counts."""
    current = Stage(what, total, unit)
    reporter = _CURRENT.get()
    if reporter is None:
        yield current
        return
    reporter.push(current)
    try:
        yield current
    finally:
        reporter.pop(current)


def each(what: str, items: Iterable[T], unit: str = "", total: int | None = None) -> Iterator[T]:
    """``items`` one by one inside a stage that counts them (``total``: ``len(items)`` if it has one)."""
    if total is None and isinstance(items, Sized):
        total = len(items)
    with stage(what, total, unit) as current:
        for item in items:
            yield item
            current.advance()
