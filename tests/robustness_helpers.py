"""Shared pieces of the tests of bad input (the robustness suite, tests/dcg/test_robustness_*.py and
tests/pipeline/commands/test_robustness.py, and the readers' own tests): run ``dcg`` in-process, bound
the time, write files, check a refusal; and the live members of a process group, which the
interrupt and ``dcg ui`` tests check are gone. The suite's fixtures (``tiny_model``,
``dcg_logs_in_tmp``) are in tests/conftest.py."""

from __future__ import annotations

import hashlib
import json
import signal
import textwrap
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: A small valid world; tests break one thing in it at a time.
WORLD = textwrap.dedent("""\
    name: tiny
    robot: astrobee
    objects:
      - {id: jem, type: capsule, position: [10.9, -6.0, 4.8]}
      - {id: harmony, type: capsule, position: [9.9, 0.0, 4.8]}
      - {id: astrobee, type: robot, in: jem, position: [9.8, -9.8, 4.3]}
      - {id: laptop, type: laptop, in: jem, position: [11.0, -5.0, 4.8]}
    connections:
      - [jem, harmony]
    """)


class Hang(BaseException):
    """A block ran over its time limit (a BaseException: no handler under test may swallow it)."""


@contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    """Fail (not hang) when the block runs longer than ``seconds`` (SIGALRM; main thread only)."""
    def expired(signum, frame):
        raise Hang(f"took longer than {seconds} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def run_dcg(argv: list[str], capsys, seconds: float = 20.0) -> tuple[int, str, str]:
    """``dcg ARGV`` in-process: (exit status, stdout, stderr); an argparse error is status 2."""
    from pipeline.cli import main

    capsys.readouterr()
    with time_limit(seconds):
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else 2
    out, err = capsys.readouterr()
    return rc, out, err


def assert_clean_error(rc: int, err: str, *names: str, status: int = 2) -> None:
    """The exit status, no traceback, no last-resort report, and every name in the message."""
    assert "Traceback" not in err, err
    assert "failed unexpectedly" not in err, err
    assert rc == status, (rc, err)
    for name in names:
        assert str(name) in err, (name, err)


def write(path: Path, content: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def assert_refused(read: Callable[[Path], object], path: Path, content: str | bytes | None,
                   error: type[Exception], match: str) -> None:
    """``read(path)`` raises ``error`` with a message matching ``match`` once ``path`` holds
    ``content`` (``None``: the file is absent)."""
    if content is None:
        assert not path.exists(), path
    else:
        write(path, content)
    with pytest.raises(error, match=match):
        read(path)


def nested_yaml(depth: int) -> str:
    """A flow-style value nested ``depth`` lists deep."""
    return "[" * depth + "1" + "]" * depth


def alias_bomb(levels: int = 9) -> str:
    """The "billion laughs" YAML: each level repeats the one before nine times."""
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def rechecksum(model_dir: Path) -> None:
    """Recompute model.json's checksums after a test damaged a file on purpose (so the damage
    reaches the reader behind the checksum check)."""
    doc_path = model_dir / "model.json"
    doc = json.loads(doc_path.read_text(encoding="utf-8"))
    doc["checksums"] = {name: hashlib.sha256((model_dir / name).read_bytes()).hexdigest()
                        for name in doc["checksums"]}
    doc_path.write_text(json.dumps(doc), encoding="utf-8")


def group_members(*pgids: int) -> list[int]:
    """Live processes (neither zombie nor dead) of the process groups ``pgids``, from /proc."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()   # after "(comm)": state, ppid, pgrp, ...
        if fields[0] not in "ZX" and int(fields[2]) in pgids:
            found.append(int(entry.name))
    return found
