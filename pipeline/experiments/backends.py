"""Where trials run: in-process, on local worker processes, or on a Ray cluster.

A backend takes the pending trials and the trial function and yields one
:class:`~pipeline.experiments.results.TrialResult` per trial, in completion
order. Workers only compute: they return results to the driver, which alone
writes to mlflow and to ``trials.jsonl`` (one writer, so no store contention
and no half-written records from a dying worker).

* ``serial``: in the driver's process (``--workers 1``).
* ``local``: a ``concurrent.futures.ProcessPoolExecutor`` with ``workers``
  processes, started with ``spawn`` (the driver holds sqlite/mlflow state and
  threads that ``fork`` would copy). Workers die with the driver, even when it
  is killed with SIGKILL (:func:`pipeline.harness.interrupts.die_with_parent`:
  the kernel's parent-death signal on Linux, a watchdog thread elsewhere), and
  ignore Ctrl-C: on SIGINT or SIGTERM (or any error) the driver terminates them
  instead of waiting for the trials they run.
* ``ray``: ``ray.init(address=...)`` joins a running cluster; with no address,
  a local instance with ``workers`` CPUs is started (or the one already
  initialised in this process is reused). Each trial is a task of 1 CPU with no
  retries (a failure is recorded, not hidden). Workers of a remote cluster must
  have this package installed. The processes of a local instance this backend
  started end with the driver, even when it is killed with SIGKILL
  (:mod:`pipeline.harness.reaper`; Ray's own agents would wait about a minute).
"""

from __future__ import annotations

import multiprocessing
import os
import subprocess
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Protocol

from dcg.errors import DCGError
from pipeline.harness import reaper
from pipeline.harness.interrupts import die_with_parent

from .results import TrialFunction, TrialResult, execute_trial
from .spec import Trial

BACKENDS = ("local", "ray")


class Backend(Protocol):
    """Runs trials somewhere and yields their results as they complete."""

    name: str

    def run(self, trials: Sequence[Trial], fn: TrialFunction) -> Iterator[TrialResult]: ...

    def describe(self) -> str: ...


@dataclass
class SerialBackend:
    """Trials one after another in this process."""

    name: str = "serial"

    def run(self, trials: Sequence[Trial], fn: TrialFunction) -> Iterator[TrialResult]:
        for t in trials:
            yield execute_trial(fn, t)

    def describe(self) -> str:
        return "serial (in-process)"


@dataclass
class LocalBackend:
    """Trials in parallel on ``workers`` local processes."""

    workers: int = 2
    name: str = "local"

    def run(self, trials: Sequence[Trial], fn: TrialFunction) -> Iterator[TrialResult]:
        if not trials:
            return
        ctx = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(max_workers=min(self.workers, len(trials)), mp_context=ctx,
                                   initializer=die_with_parent, initargs=(os.getpid(),))
        pending: dict[Future, Trial] = {}
        try:
            pending.update({pool.submit(execute_trial, fn, t): t for t in trials})
            while pending:
                done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
                for fut in done:
                    trial = pending.pop(fut)
                    try:
                        yield fut.result()
                    except Exception as e:  # noqa: BLE001 - the worker died (all pending trials
                        # of a broken pool fail with it; --resume runs them again) or could not unpickle
                        yield TrialResult.failure(trial, f"worker process failed: {type(e).__name__}: {e}")
        except BaseException:
            # SIGINT, SIGTERM (pipeline.harness.interrupts), the consumer closing the generator or
            # an error: stop the running trials now rather than after they finish
            terminate_workers(pool)
            raise
        finally:
            pool.shutdown(wait=not pending, cancel_futures=True)

    def describe(self) -> str:
        return f"local ({self.workers} worker processes)"


def terminate_workers(pool: ProcessPoolExecutor, grace_s: float = 5.0) -> None:
    """SIGTERM every worker process of ``pool``, then SIGKILL those still alive after ``grace_s``."""
    # ProcessPoolExecutor has no public way to do this before Python 3.14 (terminate_workers)
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(grace_s)
        if p.is_alive():
            p.kill()
            p.join(grace_s)


#: the watchers of the local Ray instances started here (kept: they outlive this process's end)
_reapers: list[subprocess.Popen[bytes]] = []


@dataclass
class RayBackend:
    """Trials as Ray tasks on a cluster (``address``) or a local Ray instance."""

    address: str | None = None
    workers: int = 2
    name: str = "ray"

    def _init(self):
        try:
            import ray
        except ImportError:
            raise DCGError("--backend ray needs Ray: pip install 'ray>=2.9' "
                           "(or pip install -e '.[ray]')") from None
        if not ray.is_initialized():
            try:
                if self.address:
                    ray.init(address=self.address, log_to_driver=False)
                else:
                    before = reaper.children_of(os.getpid())
                    ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
                    # the instance's processes (GCS, raylet, monitors) are this process's new children
                    watcher = reaper.start_reaper(sorted(reaper.children_of(os.getpid()) - before))
                    if watcher is not None:
                        _reapers.append(watcher)
            except ConnectionError as e:
                raise DCGError(f"--address {self.address}: cannot reach a Ray cluster there: {e}") from None
        return ray

    def run(self, trials: Sequence[Trial], fn: TrialFunction) -> Iterator[TrialResult]:
        if not trials:
            return
        ray = self._init()
        task = ray.remote(num_cpus=1, max_retries=0)(execute_trial)
        fn_ref = ray.put(fn)
        pending = {task.remote(fn_ref, t): t for t in trials}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    trial = pending.pop(ref)
                    try:
                        yield ray.get(ref)
                    except Exception as e:  # noqa: BLE001 - worker crash, unpickling, node loss
                        yield TrialResult.failure(trial, _ray_error(e), str(e))
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def describe(self) -> str:
        return f"ray ({self.address or 'local instance'})"


def _ray_error(e: BaseException) -> str:
    """One line for a Ray task failure: the underlying cause, not Ray's banner."""
    cause = getattr(e, "cause", None) or e
    lines = [ln.strip() for ln in str(cause).strip().splitlines() if ln.strip()]
    last = lines[-1] if lines else ""
    return f"ray task failed: {type(cause).__name__}: {last}"[:2000]


def make_backend(name: str, workers: int = 1, address: str | None = None) -> Backend:
    """The backend for ``--backend NAME --workers N [--address ...]``."""
    if workers < 1:
        raise DCGError(f"--workers must be at least 1, got {workers}")
    if name == "ray":
        return RayBackend(address=address, workers=workers)
    if address:
        raise DCGError("--address is for --backend ray")
    if name == "local":
        return SerialBackend() if workers == 1 else LocalBackend(workers=workers)
    raise DCGError(f"unknown backend {name!r}; choose one of {list(BACKENDS)}")
