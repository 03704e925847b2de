"""Atomic saves keep file modes and clean up the temporaries a killed process left."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dcg import processes
from dcg.world import STALE_TEMPORARY_AGE_S, atomic_directory, atomic_write_bytes, atomic_write_text, \
    remove_stale_temporaries


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    try:
        yield
    finally:
        os.umask(old)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def dead_pid() -> int:
    """The pid of a process that has exited and been reaped."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_new_files_get_the_umask_mode_not_mkstemps(tmp_path, umask_022):
    f = atomic_write_text(tmp_path / "new.txt", "x")
    assert mode(f) == 0o644
    os.umask(0o077)
    assert mode(atomic_write_bytes(tmp_path / "private.bin", b"x")) == 0o600
    with atomic_directory(tmp_path / "d") as d:
        (d / "a").write_text("1")
    assert mode(tmp_path / "d") == 0o700


@pytest.mark.parametrize("kept", [0o600, 0o640, 0o664, 0o755])
def test_an_existing_files_mode_is_kept(tmp_path, umask_022, kept):
    f = tmp_path / "f.txt"
    f.write_text("old")
    f.chmod(kept)
    atomic_write_text(f, "new")
    assert f.read_text() == "new" and mode(f) == kept
    atomic_write_text(f, "mode given", mode=0o444)
    assert mode(f) == 0o444


def test_an_existing_directorys_mode_is_kept(tmp_path, umask_022):
    target = tmp_path / "model"
    with atomic_directory(target) as d:
        (d / "a").write_text("1")
    assert mode(target) == 0o755
    target.chmod(0o750)
    with atomic_directory(target) as d:
        (d / "b").write_text("2")
    assert mode(target) == 0o750 and [p.name for p in target.iterdir()] == ["b"]


def test_corpus_add_keeps_the_corpus_files_mode(tmp_path, umask_022):
    from pipeline.cli import main

    corpus = tmp_path / "corpus"
    corpus.mkdir()
    train = corpus / "train.jsonl"
    train.write_text('{"id": "a-1", "utterance": "get the laptop", "world": "paper_table", "tree": '
                     '"(VP {action(pickup,laptop)} (VB get) (NP {object(laptop)} (DT the) (NN laptop)))"}\n')
    assert mode(train) == 0o644
    draft = tmp_path / "draft.jsonl"
    draft.write_text('{"id": "new-1", "utterance": "Get the camera.", "world": "paper_table", "tree": '
                     '"(VP {action(pickup,camera)} (VB get) (NP {object(camera)} (DT the) (NN camera)))"}\n')
    assert main(["corpus", "add", str(draft), "--corpus", str(corpus), "--split", "train"]) == 0
    assert train.read_text().count("\n") == 2
    assert mode(train) == 0o644
    train.chmod(0o664)   # a group-writable corpus stays group-writable
    draft.write_text(draft.read_text().replace("new-1", "new-2"))
    assert main(["corpus", "add", str(draft), "--corpus", str(corpus), "--split", "train"]) == 0
    assert mode(train) == 0o664
    assert sorted(p.name for p in corpus.iterdir()) == ["train.jsonl"]


def test_a_killed_saves_temporaries_are_removed_by_the_next_save(tmp_path):
    me, dead = processes.host_tag(), dead_pid()
    target = tmp_path / "model"
    old = time.time() - STALE_TEMPORARY_AGE_S - 60
    names = {
        "dead": f".model.tmp-{dead}-{me}-0123abcd",                   # its process is gone
        "dead_old": f".model.old-{dead}-{me}-4567abcd",               # renamed aside, then killed
        "live": f".model.tmp-{os.getpid()}-{me}-89abcdef",            # a save in progress here
        "other_host": ".model.tmp-1-00000000-0123abcd",                # another host's, recent
        "other_host_old": ".model.tmp-2-00000000-4567abcd",            # another host's, a day old
        "legacy": ".model.tmp-0123abcd",                               # unnamed owner, recent
        "legacy_old": ".model.tmp-89abcdef",                           # unnamed owner, a day old
        "not_ours": ".modelx.tmp-1-00000000-0123abcd",                 # another target's
    }
    for key, name in names.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "half-written").write_text("x")
        if key.endswith("_old"):
            os.utime(tmp_path / name, (old, old))
    with atomic_directory(target) as d:
        (d / "model.json").write_text("{}")
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted(["model", names["live"], names["other_host"], names["legacy"], names["not_ours"]])
    # the running save's own temporary is never taken
    with atomic_directory(target) as d:
        assert d.exists() and not remove_stale_temporaries(target)
        assert d.exists()


def test_a_killed_writes_temporary_file_is_removed_by_the_next_write(tmp_path):
    me = processes.host_tag()
    target = tmp_path / "train.jsonl"
    stale = tmp_path / f".train.jsonl.{dead_pid()}-{me}-0123abcd.tmp"
    live = tmp_path / f".train.jsonl.{os.getpid()}-{me}-0123abcd.tmp"
    mkstemp_old = tmp_path / ".train.jsonl.k2_9xq0a.tmp"
    for p in (stale, live, mkstemp_old):
        p.write_text("half")
    old = time.time() - STALE_TEMPORARY_AGE_S - 60
    os.utime(mkstemp_old, (old, old))
    atomic_write_text(target, "whole\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([target.name, live.name])


LINUX_PROC = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="process start times come from /proc")


@LINUX_PROC
def test_a_reused_pid_does_not_keep_a_temporary(tmp_path):
    """The pid in the name is alive, but its process started after the temporary was written."""
    me = processes.host_tag()
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        time.sleep(0.2)
        stale = tmp_path / f".m.tmp-{child.pid}-{me}-0123abcd"
        stale.mkdir()
        before = time.time() - 3600
        os.utime(stale, (before, before))            # written an hour before that process started
        fresh = tmp_path / f".m.tmp-{child.pid}-{me}-4567abcd"
        fresh.mkdir()                                 # written by it (alive): kept
        assert remove_stale_temporaries(tmp_path / "m") == [stale]
        assert fresh.exists()
    finally:
        child.kill()
        child.wait()


def test_liveness_of_recorded_processes():
    me = processes.current()
    assert processes.liveness(me) is processes.Liveness.ALIVE
    assert processes.liveness(processes.ProcessIdentity(me.host, dead_pid())) is processes.Liveness.GONE
    assert processes.liveness(processes.ProcessIdentity("another-host", 1)) is processes.Liveness.UNKNOWN
    if me.start_ticks is not None:   # Linux: the start time tells a reused pid
        reused = processes.ProcessIdentity(me.host, me.pid, me.start_ticks - 1, me.boot_id, me.start_time)
        assert processes.liveness(reused) is processes.Liveness.PID_REUSED
        earlier_boot = processes.ProcessIdentity(me.host, me.pid, me.start_ticks, "another-boot",
                                                 processes.boot_time() - 60)
        assert processes.liveness(earlier_boot) is processes.Liveness.REBOOTED
        namesake = processes.ProcessIdentity(me.host, me.pid, me.start_ticks, "another-boot", time.time())
        assert processes.liveness(namesake) is processes.Liveness.UNKNOWN


@LINUX_PROC
def test_a_zombie_is_not_alive():
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    try:
        deadline = time.time() + 10
        while processes.identity_of(child.pid) is not None and time.time() < deadline:
            time.sleep(0.05)   # exited, not yet waited for: a zombie
        assert processes.identity_of(child.pid) is None
    finally:
        child.wait()
