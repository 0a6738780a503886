"""Running one batch of trials on a backend, with crash attribution.

Backends:

``loky`` (default)
    joblib's process pool. With ``n_jobs > 1`` the batch goes through ``joblib.Parallel``. joblib
    runs ``n_jobs=1`` in the calling process, where a segfault would end the run, so with one job
    the runner submits to joblib's loky executor directly: one worker process, one trial at a time.
``dask``
    one ``distributed`` future per trial (see ``DaskExecutor`` for why not joblib's dask
    backend), on the cluster at ``scheduler`` (an address such as ``"tcp://host:8786"``) or,
    with ``scheduler=None``, on an in-process ``LocalCluster`` of ``n_jobs`` worker processes
    with one thread each, on loopback, closed when the run ends (a script that uses it needs the
    ``if __name__ == "__main__":`` guard: the workers are spawned processes).
``ray``
    ``joblib.Parallel`` under ``ray.util.joblib`` (needs ``pip install ray``); ``scheduler`` is
    passed to ``ray.init(address=...)`` if Ray is not initialised yet (None = a local Ray).
``threading``
    joblib threads in the runner's process (for trials that release the GIL); no crash isolation,
    and a trial past its timeout cannot be stopped, only abandoned.
``sequential``
    a plain loop in the runner's process, for debugging; no crash isolation.

Crash attribution: trial exceptions never leave the worker (see ``hybrid.runner.worker``). What can fail
is the worker itself (segfault, the hard watchdog, a lost dask worker) or the runner's backstop
timeout. Then the results that did arrive are kept and the unfinished trials of the batch are run
again one per call, so the crash is attributed to the trial that causes it (trials are
deterministic: a rerun gives the result the first run would have given).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import re
import socket
import time
from concurrent.futures.process import BrokenProcessPool
from typing import Iterator, Sequence

import joblib
from joblib.externals.loky import ProcessPoolExecutor
from joblib.externals.loky.process_executor import TerminatedWorkerError

from .worker import execute_indexed, execute_trial

BACKENDS = ("loky", "dask", "ray", "threading", "sequential")
# A loky worker waiting this long for a task exits (respawned when needed). Workers also end
# within a second of their runner's death (``hybrid.runner.worker``); this covers one that never ran a
# trial, so no worker outlives a SIGKILLed runner by more than this.
WORKER_IDLE_TIMEOUT_S = 30

# A task: (trial, x as a list, trial seed).
Task = tuple


def _crash_types() -> tuple[type[BaseException], ...]:
    types = [TerminatedWorkerError, BrokenProcessPool, TimeoutError, multiprocessing.TimeoutError]
    try:
        from distributed.scheduler import KilledWorker

        types.append(KilledWorker)
    except ImportError:
        pass
    return tuple(types)


CRASHES = _crash_types()


class TrialLimits:
    """The three timeout layers derived from ``timeout_s`` and ``kill_grace_s``."""

    def __init__(self, timeout_s: float | None, kill_grace_s: float):
        self.timeout_s = timeout_s
        # in-worker hard watchdog (ends the worker process)
        self.kill_after_s = None if timeout_s is None else timeout_s + kill_grace_s
        # runner-side backstop: no trial of the batch completed for this long; generous, since
        # it also covers starting workers and importing the trial's modules in them
        self.backstop_s = None if timeout_s is None else self.kill_after_s + max(30.0, timeout_s)


def _exit_codes(exc: BaseException) -> set[str] | None:
    """The exit codes loky reports for dead workers ("EXIT(1)", "SIGSEGV(-11)"), if it does."""
    match = re.search(r"exit codes of the workers are \{([^}]*)\}", str(exc))
    return None if match is None else {c.strip() for c in match.group(1).split(",")}


def _ended_by_watchdog(exc: BaseException, elapsed: float, limits: TrialLimits) -> bool:
    """Whether the hard watchdog (``faulthandler``: exit status 1 after kill_after_s) ended it.

    The elapsed time seen from the runner includes starting a fresh worker, so it alone cannot
    tell a slow-to-start segfault from a watchdog kill; loky's exit codes can. Without them
    (dask's KilledWorker), the elapsed time decides.
    """
    if limits.kill_after_s is None or elapsed < 0.98 * limits.kill_after_s:
        return False
    codes = _exit_codes(exc)
    return codes is None or codes == {"EXIT(1)"}


def crash_result(exc: BaseException, elapsed: float, limits: TrialLimits) -> dict:
    """The record of a trial whose worker died or that outlived every timeout layer."""
    text = " ".join(str(exc).split())[:300] or type(exc).__name__
    if isinstance(exc, (TimeoutError, multiprocessing.TimeoutError)):
        status, error = (
            "timeout",
            (
                f"no result within the runner's backstop of "
                f"{limits.backstop_s:.3g} s; the trial ignored the in-worker "
                "timeout and was abandoned"
            ),
        )
    elif _ended_by_watchdog(exc, elapsed, limits):
        status, error = (
            "timeout",
            (
                f"the trial ignored the timeout of {limits.timeout_s} s "
                "(signals blocked or stuck in C code); the watchdog ended its "
                f"worker after {limits.kill_after_s:.3g} s"
            ),
        )
    else:
        codes = _exit_codes(exc)
        how = f"exit codes {', '.join(sorted(codes))}" if codes else f"{type(exc).__name__}: {text}"
        status, error = "worker-died", f"the worker process died ({how})"
    return {
        "status": status,
        "success": False,
        "reward": 0.0,
        "metrics": {},
        "error": error,
        "worker": {"pid": None, "host": None},
        "wall_s": elapsed,
    }


class BatchExecutor:
    """Runs batches of tasks and returns one result dict per task, in task order."""

    def __init__(self, limits: TrialLimits):
        self.limits = limits
        self.runner = (socket.gethostname(), os.getpid())

    def run_batch(self, tasks: Sequence[Task]) -> list[dict]:
        raise NotImplementedError

    def close(self, kill_workers: bool = False) -> None:
        """Release the backend; ``kill_workers`` (an interrupted run) ends running trials too."""

    def _args(self, task: Task) -> tuple:
        trial, x, seed = task
        return trial, x, seed, self.limits.timeout_s, self.limits.kill_after_s, self.runner


class SequentialExecutor(BatchExecutor):
    def run_batch(self, tasks):
        return [execute_trial(*self._args(t)) for t in tasks]


class SingleWorkerExecutor(BatchExecutor):
    """One loky worker process, one trial at a time: each crash is attributed directly.

    It owns a private loky executor (not the reusable one that joblib.Parallel shares), made
    again after a crash.
    """

    def __init__(self, limits: TrialLimits):
        super().__init__(limits)
        self._executor = None

    def run_batch(self, tasks):
        return [self._run_one(t) for t in tasks]

    def _run_one(self, task):
        if self._executor is None:
            self._executor = ProcessPoolExecutor(max_workers=1, timeout=WORKER_IDLE_TIMEOUT_S)
        start = time.perf_counter()
        future = self._executor.submit(execute_trial, *self._args(task))
        try:
            return future.result(timeout=self.limits.backstop_s)
        except CRASHES as exc:
            self.close()
            return crash_result(exc, time.perf_counter() - start, self.limits)

    def close(self, kill_workers: bool = True):
        if self._executor is not None:
            self._executor.shutdown(wait=False, kill_workers=True)
            self._executor = None


class JoblibExecutor(BatchExecutor):
    """``joblib.Parallel`` on a named backend; crashed batches are finished one trial per call."""

    def __init__(self, limits: TrialLimits, backend: str, n_jobs: int, backend_params=None):
        super().__init__(limits)
        self.backend = backend
        self.n_jobs = n_jobs
        self.backend_params = dict(backend_params or {})
        self.crashes = CRASHES

    def _parallel(self) -> joblib.Parallel:
        kwargs = {"timeout": self.limits.backstop_s} if self.limits.backstop_s else {}
        return joblib.Parallel(
            n_jobs=self.n_jobs,
            return_as="generator_unordered",
            batch_size=1,
            pre_dispatch="all",
            **kwargs,
        )

    def _run(self, tasks: Sequence[Task], positions: Sequence[int], done: dict) -> None:
        jobs = (joblib.delayed(execute_indexed)(p, *self._args(tasks[p])) for p in positions)
        with joblib.parallel_config(backend=self.backend, **self.backend_params):
            for position, result in self._parallel()(jobs):
                done[position] = result

    def run_batch(self, tasks):
        done: dict[int, dict] = {}
        try:
            self._run(tasks, range(len(tasks)), done)
        except self.crashes:
            unfinished = [p for p in range(len(tasks)) if p not in done]
            for position, result in zip(
                unfinished, self._run_isolated([tasks[p] for p in unfinished])
            ):
                done[position] = result
        return [done[p] for p in range(len(tasks))]

    def _run_isolated(self, tasks: Sequence[Task]) -> list[dict]:
        """Run tasks one per call, so a crash is attributed to its own trial."""
        results = []
        for task in tasks:
            done: dict[int, dict] = {}
            start = time.perf_counter()
            try:
                self._run([task], [0], done)
                results.append(done[0])
            except self.crashes as exc:
                results.append(crash_result(exc, time.perf_counter() - start, self.limits))
        return results


class LokyExecutor(JoblibExecutor):
    """joblib.Parallel on loky; a crashed batch is finished on one private worker process, so
    each further crash costs one worker restart, not a restart of the whole pool."""

    def __init__(self, limits: TrialLimits, n_jobs: int):
        super().__init__(
            limits,
            "loky",
            n_jobs,
            {"max_nbytes": None, "idle_worker_timeout": WORKER_IDLE_TIMEOUT_S},
        )
        self._single = SingleWorkerExecutor(limits)

    def _run_isolated(self, tasks):
        try:
            return self._single.run_batch(tasks)
        finally:
            self._single.close()

    def close(self, kill_workers: bool = False):
        """Kept for the next run of the process (joblib reuses its pool) unless interrupted:
        then the pool's workers are ended with their trials."""
        self._single.close()
        if kill_workers:
            from joblib.externals.loky import reusable_executor

            pool = reusable_executor._executor
            # joblib already ended the pool if the interruption came while it waited for results
            if pool is not None and not getattr(getattr(pool, "_flags", None), "shutdown", False):
                pool.shutdown(wait=False, kill_workers=True)


class DaskExecutor(BatchExecutor):
    """Trials submitted to a dask.distributed client, one future per trial.

    A departure from "through joblib's dask backend": that backend never reports a task whose
    worker died (its completion callback runs only on success), so one segfault would leave the
    run waiting forever (or for the backstop). Submitting to the client directly keeps the
    failure attached to its own future.
    """

    def __init__(self, limits: TrialLimits, n_jobs: int, scheduler: str | None):
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            raise ImportError(
                "backend='dask' needs dask.distributed: pip install 'hybrid-qarl[dask]'"
            ) from None
        super().__init__(limits)
        self.cluster = None
        if scheduler is None:
            # a task whose worker died is not retried elsewhere: the runner attributes it
            with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
                self.cluster = LocalCluster(
                    n_workers=joblib.cpu_count() if n_jobs == -1 else n_jobs,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                )
            self.client = Client(self.cluster, set_as_default=False)
        else:
            self.client = Client(scheduler, set_as_default=False)

    def _submit(self, tasks):
        return [self.client.submit(execute_trial, *self._args(t), pure=False) for t in tasks]

    def _collect(self, futures) -> tuple[dict, dict]:
        """Results by position, and the error of each position whose worker died or that got
        no result within the backstop."""
        from distributed.scheduler import KilledWorker

        results, failures, pending = {}, {}, dict(enumerate(futures))
        last_progress = time.monotonic()
        while pending:
            done = [p for p, f in pending.items() if f.done()]
            if not done:
                backstop = self.limits.backstop_s
                if backstop is not None and time.monotonic() - last_progress > backstop:
                    self.client.cancel(list(pending.values()))
                    failures.update({p: TimeoutError("backstop") for p in pending})
                    break
                time.sleep(0.005)
                continue
            last_progress = time.monotonic()
            for position in done:
                future = pending.pop(position)
                try:  # a result held by a worker that dies meanwhile is lost: KilledWorker too
                    results[position] = future.result()
                except KilledWorker as error:
                    failures[position] = error
        return results, failures

    def run_batch(self, tasks):
        results, failures = self._collect(self._submit(tasks))
        for position in sorted(failures):  # again, alone, so the elapsed time is the trial's
            start = time.perf_counter()
            again, failed = self._collect(self._submit([tasks[position]]))
            results[position] = (
                again[0]
                if not failed
                else crash_result(failed[0], time.perf_counter() - start, self.limits)
            )
        return [results[p] for p in range(len(tasks))]

    def close(self, kill_workers: bool = False):
        # a closed client releases its futures; a local cluster's close ends its workers
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _ray_backend(scheduler: str | None) -> tuple[type[BaseException], ...]:
    """Connect joblib to Ray; return Ray's worker-death exception types."""
    try:
        import ray
        from ray.util.joblib import register_ray
    except ImportError:
        raise ImportError("backend='ray' needs Ray: pip install 'ray[default]'") from None
    register_ray()
    if not ray.is_initialized():
        ray.init(address=scheduler)
    import ray.exceptions

    return tuple(
        getattr(ray.exceptions, name)
        for name in ("WorkerCrashedError", "NodeDiedError")
        if hasattr(ray.exceptions, name)
    )


def make_executor(
    backend: str, n_jobs: int, scheduler: str | None, limits: TrialLimits
) -> BatchExecutor:
    if backend == "sequential":
        return SequentialExecutor(limits)
    if backend == "threading":
        return JoblibExecutor(limits, "threading", n_jobs)
    if backend == "loky":
        if joblib.effective_n_jobs(n_jobs) == 1:
            return SingleWorkerExecutor(limits)
        return LokyExecutor(limits, n_jobs)
    if backend == "dask":
        return DaskExecutor(limits, n_jobs, scheduler)
    if backend == "ray":
        executor = JoblibExecutor(limits, "ray", n_jobs)
        executor.crashes = CRASHES + _ray_backend(scheduler)
        return executor
    raise ValueError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")


@contextlib.contextmanager
def open_executor(config) -> Iterator[BatchExecutor]:
    """The executor of a ``RunConfig``'s backend, jobs, scheduler and trial limits, closed when
    the block ends; a block that does not end normally (SIGTERM, Ctrl-C, an error) ends its
    workers with it."""
    executor = make_executor(
        config.backend,
        config.n_jobs,
        config.scheduler,
        TrialLimits(config.timeout_s, config.kill_grace_s),
    )
    ended = False
    try:
        yield executor
        ended = True
    finally:
        executor.close(kill_workers=not ended)
