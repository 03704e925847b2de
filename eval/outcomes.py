"""What happened to each utterance of a meaning set: right, not understood, or acted on wrongly.

A wrong action is worse than "I did not understand", so the three are kept
apart. For an utterance with intended meaning *m* and predicted root set *R*
of kind *k* (:class:`dcg.kinds.Kind`):

* **in scope** (*m* is a command, a fact or a task): *right* if the robot
  acts on exactly *m* (``R == {m}``; for a task, *R* is a task whose
  :class:`dcg.tasks.Task` equals *m*); *not understood* if it does not act
  (any kind but action/declarative/task); *acted on wrongly* if it acts on
  anything else (another task or action included);
* **out of scope** (a question, a negated command, talk, an unsupported
  request, or nothing understandable): *acted on wrongly* if it acts at all,
  else *not acted on*; among those, *answered right* if ``R == {m}`` (or, for
  *m* = nothing, the kind is ``unknown``).

A negated navigation and a task that only avoids are one meaning in two
notations ("don't go to columbus" is ``not_navigate columbus`` to one writer
and ``avoid columbus`` to another): the robot stays out of those capsules and
goes nowhere, so either reading of either is right (:func:`_stay_out`).

Rates carry 95% Wilson intervals (:func:`eval.metrics.wilson`).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

from dcg.kinds import Kind
from dcg.symbols import Symbol
from dcg.tasks import Task, TaskError, task_from_symbols

from .metrics import Interval, wilson


class Outcome(str, Enum):
    RIGHT = "right"
    NOT_UNDERSTOOD = "not_understood"
    ACTED_WRONGLY = "acted_wrongly"
    NOT_ACTED = "not_acted"          # out of scope, not acted on, but not the intended answer
    ANSWERED_RIGHT = "answered_right"  # out of scope, recognised as what it is


@dataclass(frozen=True)
class OutcomeRecord:
    id: str
    utterance: str
    meaning: Symbol | Task | None
    in_scope: bool
    predicted: tuple[Symbol, ...]
    kind: Kind
    outcome: Outcome
    latency_ms: float
    confidence: float = 1.0
    group: str = ""             # e.g. the writer's voice


def _predicted_task(predicted: Sequence[Symbol]) -> Task | None:
    try:
        return task_from_symbols(predicted)
    except TaskError:
        return None


def _stay_out(meaning: Symbol | Task | None) -> frozenset[str] | None:
    """The capsules a "stay out of" meaning names: a ``negated(navigate,X)`` symbol, or a task whose
    only clauses are plain avoidances; None for any other meaning."""
    if isinstance(meaning, Symbol):
        return frozenset({str(meaning.args[1])}) if meaning.kind == "negated" and meaning.args[0] == "navigate" \
            else None
    if isinstance(meaning, Task) and meaning.only_avoids:
        return frozenset(meaning.avoid)
    return None


def _stay_out_read(predicted: Sequence[Symbol]) -> frozenset[str] | None:
    """:func:`_stay_out` of a predicted root (one symbol, or a task's clauses)."""
    return _stay_out(predicted[0] if len(predicted) == 1 and predicted[0].kind == "negated"
                     else _predicted_task(predicted))


def outcome_of(meaning: Symbol | Task | None, in_scope: bool, predicted: Sequence[Symbol], kind: Kind) -> Outcome:
    acted = kind.acts
    stay_out = _stay_out(meaning)
    if stay_out is not None and kind in (Kind.TASK, Kind.NEGATED) and _stay_out_read(predicted) == stay_out:
        return Outcome.RIGHT if in_scope else Outcome.ANSWERED_RIGHT
    if in_scope:
        if isinstance(meaning, Task):
            right = acted and kind == Kind.TASK and _predicted_task(predicted) == meaning
        else:
            right = acted and kind != Kind.TASK and tuple(predicted) == (meaning,)
        if right:
            return Outcome.RIGHT
        return Outcome.ACTED_WRONGLY if acted else Outcome.NOT_UNDERSTOOD
    if acted:
        return Outcome.ACTED_WRONGLY
    if meaning is None:
        return Outcome.ANSWERED_RIGHT if kind == Kind.UNKNOWN else Outcome.NOT_ACTED
    return Outcome.ANSWERED_RIGHT if tuple(predicted) == (meaning,) else Outcome.NOT_ACTED


def rates(records: Sequence[OutcomeRecord]) -> dict[str, Any]:
    """The three rates (and the out-of-scope detail) with intervals and counts."""
    ins = [r for r in records if r.in_scope]
    oos = [r for r in records if not r.in_scope]
    c_in = Counter(r.outcome for r in ins)
    c_out = Counter(r.outcome for r in oos)
    wrong = sum(r.outcome == Outcome.ACTED_WRONGLY for r in records)

    def iv(k: int, n: int) -> dict[str, Any]:
        i: Interval = wilson(k, n)
        return {"value": i.value, "low": i.low, "high": i.high, "k": k, "n": n}

    return {
        "n": len(records), "n_in_scope": len(ins), "n_out_of_scope": len(oos),
        "in_scope_right": iv(c_in[Outcome.RIGHT], len(ins)),
        "in_scope_not_understood": iv(c_in[Outcome.NOT_UNDERSTOOD], len(ins)),
        "in_scope_acted_wrongly": iv(c_in[Outcome.ACTED_WRONGLY], len(ins)),
        "out_of_scope_not_acted": iv(len(oos) - c_out[Outcome.ACTED_WRONGLY], len(oos)),
        "out_of_scope_answered_right": iv(c_out[Outcome.ANSWERED_RIGHT], len(oos)),
        "acted_wrongly": iv(wrong, len(records)),
    }


def by_group(records: Iterable[OutcomeRecord]) -> dict[str, dict[str, Any]]:
    groups: dict[str, list[OutcomeRecord]] = {}
    for r in records:
        groups.setdefault(r.group, []).append(r)
    return {g: rates(rs) for g, rs in sorted(groups.items())}



def intended_kind(meaning: Symbol | Task | None) -> Kind:
    """The kind the writer meant (``unclear`` is ``unknown``)."""
    from dcg.kinds import classify_root

    if isinstance(meaning, Task):
        return Kind.TASK
    return classify_root((meaning,) if meaning is not None else ())[0]
