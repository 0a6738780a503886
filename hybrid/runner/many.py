"""Several runs side by side: each learns after every one of its own batches, while the cores
run the batches of all of them at once.

``run`` parallelises one run over its batch: the optimizer learns only after ``batch_size``
trials. An algorithm that should learn after every trial (the QARL paper's loop, batch 1) has
nothing to parallelise within a run, but a study of several seeds or variants has several
independent runs. ``run_many`` steps them in lock-step: each round asks every unfinished run for
its next batch (of its own ``RunConfig.batch_size``), runs all those trials in one executor call
(so ``n_jobs`` cores are busy with trials of different runs), and tells each run its own
results, in trial order, before the next round.

Each run is exactly what ``run`` would do with the same optimizer, trial and ``RunConfig``: the
same asks, trial seeds (``trial_seed(config.seed, index)``), log, checkpoints and run directory,
so a run started here can be resumed here or by ``run`` and gives the same records in one
process or many. The execution settings (``n_jobs``, ``backend``, ``scheduler``) and the trial
limits (``timeout_s``, ``kill_grace_s``) are shared: they must be equal in every ``RunConfig``.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from . import (
    RunConfig,
    RunResult,
    _as_optimizer,
    _Run,
    _start,
    count_records,
    run_identity,
    terminate_on_sigterm,
)
from .executors import open_executor
from .progress import Progress
from .store import RunStore

SHARED = ("n_jobs", "backend", "scheduler", "timeout_s", "kill_grace_s")


@dataclass(frozen=True)
class RunJob:
    """One run of ``run_many``: ``run``'s arguments."""

    optimizer: object  # a hybrid.Optimizer or a zero-argument factory
    trial: Callable
    config: RunConfig
    physical: Callable | None = None
    resume: bool = False


def _check_jobs(jobs: Sequence[RunJob]) -> None:
    if not jobs:
        raise ValueError("run_many: expected at least one RunJob, got none")
    for i, job in enumerate(jobs):
        if not isinstance(job, RunJob):
            raise TypeError(f"run_many: job {i} must be a RunJob, got {job!r}")
        if not isinstance(job.config, RunConfig):
            raise TypeError(f"run_many: job {i}'s config must be a RunConfig, got {job.config!r}")
        if not callable(job.trial):
            raise TypeError(f"run_many: job {i}'s trial must be callable, got {job.trial!r}")
    first = jobs[0].config
    for i, job in enumerate(jobs[1:], start=1):
        for name in SHARED:
            if getattr(job.config, name) != getattr(first, name):
                raise ValueError(
                    f"run_many: job {i} has {name}={getattr(job.config, name)!r} "
                    f"but job 0 has {getattr(first, name)!r}; the runs share "
                    f"their execution settings ({', '.join(SHARED)})"
                )
    seen: dict[str, int] = {}
    for i, job in enumerate(jobs):
        if job.config.out_dir is None:
            continue
        real = os.path.realpath(job.config.out_dir)  # the folder, however it is spelt
        if real in seen:
            raise ValueError(
                f"run_many: jobs {seen[real]} and {i} write to the same out_dir, {real} (given "
                f"as {jobs[seen[real]].config.out_dir} and {job.config.out_dir}); give each run "
                "its own"
            )
        seen[real] = i


def _progress_fields(states: Sequence[_Run]) -> dict:
    fields = [s.progress_fields() for s in states]
    bests = [f["best"] for f in fields if f["best"] is not None]
    running = sum(not s.finished() for s in states)
    return {
        "done": sum(f["done"] for f in fields),
        "successes": sum(f["successes"] for f in fields),
        "failures": sum(f["failures"] for f in fields),
        "crashes": sum(f["crashes"] for f in fields),
        "phase": f"{running}/{len(states)} runs",
        "best": max(bests) if bests else None,
    }


def _round(states: Sequence[_Run], executor) -> None:
    """Ask every unfinished run for its next batch, run them all, tell each its results."""
    active = [s for s in states if not s.finished()]
    asked = [(s, *s.ask(s.next_batch_size())) for s in active]
    tasks = [task for s, _, pending in asked for task in s.tasks(pending)]
    results = executor.run_batch(tasks)
    start = 0
    for s, X, pending in asked:
        s.finish(X, pending, results[start : start + len(pending)])
        start += len(pending)


def _run_rounds(states: Sequence[_Run], config: RunConfig, progress: bool) -> None:
    total = sum(s.config.budget for s in states)
    rounds = max(math.ceil(s.config.budget / s.config.batch_size) for s in states)
    bar = Progress(
        total, enabled=progress, every=config.progress_every or max(1, round(rounds / 20))
    )
    bar.begin(sum(len(s.records) for s in states))
    if all(s.finished() for s in states):
        return
    with open_executor(config) as executor:
        while not all(s.finished() for s in states):
            _round(states, executor)
            bar.update(final=all(s.finished() for s in states), **_progress_fields(states))


def run_many(jobs: Sequence[RunJob], *, progress: bool = True) -> list[RunResult]:
    """Run every job to its budget (or until its optimizer stops), side by side; one
    ``RunResult`` per job, in job order (``wall_s`` is the whole call's, shared)."""
    jobs = list(jobs)
    _check_jobs(jobs)
    started = time.perf_counter()
    states = []
    with contextlib.ExitStack() as stack, terminate_on_sigterm():
        for job in jobs:
            opt = _as_optimizer(job.optimizer)
            opt.configure(budget=job.config.budget, batch_size=job.config.batch_size)
            store = None if job.config.out_dir is None else RunStore(job.config.out_dir)
            if store is not None:
                stack.enter_context(store.lock())
            state = _Run(opt, job.trial, job.config, job.physical, store)
            _start(state, run_identity(job.config, opt, job.trial, job.physical), job.resume)
            states.append(state)
        _run_rounds(states, jobs[0].config, progress)
    wall = time.perf_counter() - started
    return [
        RunResult(
            optimizer=s.opt,
            records=s.records,
            out_dir=s.config.out_dir,
            wall_s=wall,
            counts=count_records(s.records),
            ended_by="budget" if len(s.records) >= s.config.budget else "optimizer-stopped",
        )
        for s in states
    ]
