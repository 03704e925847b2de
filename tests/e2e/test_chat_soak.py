"""Issue 21: a long piped chat session never ends early, gives exactly one reply per line and does
not grow in memory (missions are on disk, not kept in the session)."""

from __future__ import annotations

import os
import random
import tracemalloc

import pytest

from dcg.world import World, resolve_world


def soak_lines(world: World, n: int, seed: int = 0) -> list[str]:
    """``n`` operator lines of every sort: commands, declarations (true, new, false, negated),
    questions, repeats, nonsense, negated commands, pickups of held objects, answers, bad input."""
    rng = random.Random(seed)
    caps = [world[c] for c in world.capsule_ids]
    objs = [o for o in world.objects if not o.is_capsule and o.id != world.robot]

    def name(o):
        return o.names[0] if o.names else o.id.replace("_", " ")

    # First a tour between the two capsules farthest apart and every pickup: the longest flights
    # (the largest transient allocations) happen before turn 100, so what grows after is growth.
    far = max(((a, b) for a in world.capsule_ids for b in world.capsule_ids),
              key=lambda ab: len(world.route(*ab) or ()))
    lines: list[str] = []
    for _ in range(2):
        lines += [f"go to the {name(world[far[0]])}", f"go to the {name(world[far[1]])}"]
    lines += [f"pick up the {name(o)}" for o in objs if o.can_be_picked]
    while len(lines) < n:
        c, d, o = rng.choice(caps), rng.choice(caps), rng.choice(objs)
        forms = [
            f"go to the {name(c)}", f"fly to {name(c)}", f"pick up the {name(o)}", f"get the {name(o)}",
            f"pick up the {name(o)}\npick up the {name(o)}",                     # a pickup of a held object
            f"the {name(c)} is connected to the {name(d)}",
            f"the {name(c)} is not connected to the {name(d)}",
            f"the {name(o)} is in the {name(c)}", f"the {name(o)} is not in the {name(c)}",
            f"where is the {name(o)}?", f"is the {name(c)} connected to the {name(d)}?",
            f"how do I get to the {name(c)}?", f"what is in the {name(c)}?",
            "yes", "no", "blorf the quux zibble", "thanks", "help", "stop", f"don't go to the {name(c)}",
            f"the {name(c)} is connected to the {name(c)}", "pick up the spanner", "go to the airlock",
            "", "\u00e9\u00e8 ??? !!!", "a" * 300,
        ]
        line = rng.choice(forms)
        if lines and rng.random() < 0.1:
            line = lines[-1]                                                     # a repeat
        lines.extend(x for x in line.split("\n") if x.strip())
    return lines[:n]


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def _soak(model_dir, tmp_path, n: int, limit_mb: float) -> dict:
    """How much the peak memory grows from turn 100 to turn ``n``: the peak of traced memory
    (Python objects and numpy arrays, :mod:`tracemalloc`) over turns 1..n against the peak over
    turns 1..100 (by then the session has flown, synthesised and asked: one turn's transient
    allocations are in both). RSS is recorded too (it also holds CUDD's node tables and what the
    allocator keeps, which come and go with each synthesis and flight)."""
    from pipeline.control.session import Session
    from train.grounder import Grounder

    world = resolve_world("iss")
    lines = soak_lines(world, n)
    session = Session(Grounder.load(model_dir), world, run_dir=tmp_path / "run")
    kinds: dict[str, int] = {}
    at_100 = 0.0
    rss = {}
    tracemalloc.start(1)
    try:
        for i, line in enumerate(lines, 1):
            turn = session.handle(line)
            assert turn.utterance == line and isinstance(turn.reply, str) and turn.reply.strip(), line
            kinds[turn.reply_kind] = kinds.get(turn.reply_kind, 0) + 1
            if i == 100:
                at_100 = tracemalloc.get_traced_memory()[1] / 2 ** 20
                rss[100] = _rss_mb()
        peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
        rss[n] = _rss_mb()
    finally:
        tracemalloc.stop()
    assert sum(kinds.values()) == len(lines)                 # exactly one reply per line
    assert kinds.get("error", 0) == 0, kinds                 # no internal error on any of them
    assert kinds.get("plan", 0) > n // 20 and kinds.get("question", 0) > 0, kinds   # it really flew and asked
    assert len(session.turns) <= 20 and len(session.controller.history) <= 50
    growth = peak - at_100
    print(f"soak {n} turns: traced peak {at_100:.1f} MB by turn 100, {peak:.1f} MB by turn {n}; RSS {rss}; {kinds}")
    assert growth <= limit_mb, f"peak memory grew {growth:.1f} MB from turn 100 to turn {n} (limit {limit_mb} MB)"
    return {"kinds": kinds, "growth_mb": growth}


# Slow (minutes): run it with -m slow. Inside the suite (after other tests) the traced peak once grew
# 127-141 MB from turn 100 to turn 300 while alone it grew 7.8 MB: garbage in reference cycles (each
# dropped symbol space with its feature tables, about 15 MB, and each mission's plot, about 0.7 MB)
# that only a full collection frees, rare in a process holding a suite's objects. The cycles are gone
# (features.tables.SpaceTables refers to its space weakly; pipeline.sim.output frees a plot's
# figure as it ends): alone and after 59 other tests the peak now grows 0.0 MB.
@pytest.mark.slow
def test_a_300_turn_session_keeps_going_and_does_not_grow(corpus_model, tmp_path):
    # The 2,000-turn limit (20 MB over 1,900 turns) scaled to 200 turns is 2.1 MB, below how much one
    # turn's transient allocations vary (a longer repair search, a longer flight: 6.8 MB measured at
    # 300 turns while RSS did not grow); 10 MB still catches a leak of 0.05 MB per turn.
    _soak(corpus_model, tmp_path, 300, 10)


@pytest.mark.slow
def test_a_2000_turn_session_keeps_going_and_does_not_grow(corpus_model, tmp_path):
    _soak(corpus_model, tmp_path, 2000, 20)


@pytest.mark.slow
@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="reads the peak RSS from /proc (Linux)")
def test_a_2000_turn_piped_dcg_chat_gives_one_reply_per_line_and_its_peak_rss_stays(corpus_model, tmp_path):
    """The issue's own form: 2,000 mixed lines piped into ``dcg chat --json`` as a user would; the
    process's peak RSS (VmHWM) after turn 100 and at the end differ by at most 20 MB."""
    import json
    import subprocess
    import sys
    import time

    lines = soak_lines(resolve_world("iss"), 2000)
    (tmp_path / "in.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    out_path = tmp_path / "out.jsonl"
    with open(tmp_path / "in.txt", "rb") as stdin, open(out_path, "wb") as stdout:
        proc = subprocess.Popen([sys.executable, "-m", "pipeline.cli", "chat", "--model", str(corpus_model),
                                 "--world", "iss", "--json", "--run-dir", str(tmp_path / "run")],
                                stdin=stdin, stdout=stdout, stderr=subprocess.PIPE)

        def peak_kb() -> int:
            with open(f"/proc/{proc.pid}/status", encoding="ascii") as f:
                return next(int(line.split()[1]) for line in f if line.startswith("VmHWM"))

        at_100 = last = 0
        while proc.poll() is None:
            try:
                n = out_path.read_bytes().count(b"\n")
                last = peak_kb()
            except (OSError, StopIteration):      # the process ended between the two reads
                break
            if not at_100 and n >= 100:
                at_100 = last
            time.sleep(0.5)
        _out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err.decode(errors="replace")[-2000:]
    replies = [json.loads(line) for line in out_path.read_text(encoding="utf-8").splitlines()]
    assert [r["utterance"] for r in replies] == lines                 # exactly one reply per line, in order
    assert not any(r["reply_kind"] == "error" for r in replies)
    assert sum(1 for r in replies if r.get("success")) > 100           # it really flew
    assert at_100 and (last - at_100) / 1024 <= 20, f"peak RSS grew {(last - at_100) / 1024:.1f} MB"
