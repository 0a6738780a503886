"""The experiment runner: one loop that drives any optimizer against any trial function.

It knows nothing of robots: a trial is a picklable callable ``trial(x, seed) -> hybrid.Outcome``
(a module-level function or a ``functools.partial`` of one), ``x`` in the optimizer's physical
units.

    from hybrid.runner import run, RunConfig
    result = run(hybrid.make("random", bounds, seed=0), trial,
                 RunConfig(budget=300, batch_size=8, n_jobs=-1, seed=0, out_dir="runs/a",
                           timeout_s=120))

The loop: tell the optimizer the plan (``opt.configure(budget=, batch_size=)``, before its first
ask), ask it for a batch of ``batch_size`` points (fewer for the last batch), run the trials in
parallel, tell the outcomes in trial order, log and checkpoint, repeat until
``budget`` trials are done or the optimizer stops.

Determinism. The seed of trial ``i`` is drawn from ``SeedSequence([config.seed, i])`` only, and
the batch size is a run setting independent of ``n_jobs`` and of the backend, so the same
optimizer and run seed give the same trial sequence in one process or on a cluster.

A log record (one JSON line per trial): ``index``, ``batch``, ``seed``, ``x`` (the optimizer's
physical units), ``unit`` (``opt.to_unit(x)``), ``physical`` (``physical(x)`` or None),
``success``, ``reward``, ``metrics``, ``status`` (ok | error | timeout | nonfinite |
worker-died), ``error`` (the reason, or None), ``phase`` / ``vigilance`` / ``opt_status`` (from
``opt.status()`` right after the ask that proposed the point), ``worker`` (pid, host; None when
the worker died) and ``wall_s`` (the trial's time in its worker). Only ``worker`` and ``wall_s``
differ between executions of the same run.

Run directory (``out_dir``; None = no files): see ``hybrid.runner.store``. ``resume=True``
continues after the last complete batch: the optimizer is restored from the checkpoint, a batch
logged after the checkpoint (the runner was killed between the two writes) is re-asked, checked
point by point against the log and told the logged outcomes without running it again, and an
incomplete batch or a torn last line is cut off and run again (a whole last record that lost only
its newline is kept). A log edited before the checkpoint (a trial's success or reward changed:
the optimizer state holds the original ones) is refused, naming the batches where it first
differs, by the checkpoint's digest of the log (``hybrid.runner.logdigest``). A resume whose identity
(budget, batch size, seed, timeout, optimizer name/bounds/seed/options, trial and ``physical``
names, a dataclass trial's fields, ``describe``) differs from the stored one is refused with
``RunDirectoryError`` (a trial field declared with ``added_field`` is left out of the identity
while it holds its default, so folders written before it existed resume); a new run
into a directory that holds a run is refused too. Nothing is ever overwritten. ``n_jobs``,
``backend`` and ``scheduler`` may differ between sessions of the same run. ``resume=True`` on an
empty or missing directory starts the run. The run holds the directory's lock from start to end
(``hybrid.runner.store.FolderLock``): a second process on it gets ``FolderLockedError`` naming the
holder's PID. A damaged checkpoint, log line or manifest raises ``RunDirectoryError`` naming the
file and the remedy (a garbage checkpoint: delete it, the log replays the run).

Signals. While ``run`` runs, SIGTERM raises ``RunTerminated`` in it, so the executor is closed
with its workers killed before the exception leaves ``run`` (the log and checkpoint are consistent
at every instant, so the run resumes). Loky and local Dask workers also exit within a second of
their runner's death (``hybrid.runner.worker.watch_runner``), e.g. after a SIGKILL.

Crash policy. A trial that raises (``error``), returns a non-finite value or builds an Outcome
with one (``nonfinite``), exceeds ``timeout_s`` (``timeout``) or kills its worker process
(``worker-died``) is logged with that status and the reason, and told to the optimizer as a
failure with zero reward, ``Outcome(False, 0.0, {"status": status})``. The run goes on; a dead
worker is replaced by the backend. See ``hybrid.runner.executors`` for how a crash is attributed to
its trial and ``hybrid.runner.worker`` for the timeout layers. Non-finite floats in metrics are
logged (and told) as ``None``.

Pointing a study at a cluster. Start a Dask scheduler and workers (one thread per worker
process, so the per-trial timeout can use signals and one trial holds one core)::

    dask scheduler --port 8786                        # on the head node
    dask worker tcp://head:8786 --nworkers 16 --nthreads 1   # on each compute node

and pass ``RunConfig(..., backend="dask", scheduler="tcp://head:8786")``. Workers need the
project installed (``pip install -e .[dask]``) so they can import the trial function; set
``distributed.scheduler.allowed-failures: 0`` in the cluster's dask config so a segfaulting
trial kills one worker, not four. With ``scheduler=None`` the run starts a private
``LocalCluster`` of ``n_jobs`` processes on loopback (allowed-failures 0), so the calling script
needs the ``if __name__ == "__main__":`` guard. Trials go to the dask client as one future per
trial rather than through joblib's dask backend, which never reports a task whose worker died
(see ``hybrid.runner.executors.DaskExecutor``). Ray: ``backend="ray"`` through ``ray.util.joblib``
(``scheduler`` = the Ray address, e.g. ``"ray://head:10001"``; needs ``pip install ray``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import math
import os
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import numpy as np

import checks

from ..base import Optimizer, Outcome
from ..declaration import previous_values
from .executors import BACKENDS, open_executor
from .logdigest import line_start
from .progress import Progress
from .store import (  # noqa: F401  (public: a study folder's lock)
    CHECKPOINT_REMEDY,
    LOCK,
    LOG_REMEDY,
    FolderLock,
    FolderLockedError,
    RunDirectoryError,
    RunStore,
    read_log,
    read_log_data,
    read_log_lines,
)
from .worker import STATUSES, to_json_value

__all__ = [
    "RunConfig",
    "RunResult",
    "RunDirectoryError",
    "FolderLockedError",
    "RunTerminated",
    "run",
    "trial_seed",
    "read_log",
    "record_outcome",
    "added_field",
    "stored_optimizer_options",
    "BACKENDS",
    "STATUSES",
    "max_n_jobs",
]


class RunTerminated(BaseException):
    """SIGTERM reached the runner: raised in its main thread so the workers are shut down (a
    BaseException, like KeyboardInterrupt, so no ``except Exception`` swallows it)."""


def _quiet_pool_threads() -> None:
    """Drop exceptions of loky's executor-manager thread from here on: killing a pool with
    queued tasks races in loky (its manager thread raises a KeyError for a cancelled task) and
    would print a traceback after the run's one line; the process is ending anyway."""
    previous = threading.excepthook

    def hook(args):
        if args.thread is None or args.thread.name != "ExecutorManagerThread":
            previous(args)

    threading.excepthook = hook


@contextlib.contextmanager
def terminate_on_sigterm():
    """Turn SIGTERM into ``RunTerminated`` while the block runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        _quiet_pool_threads()
        raise RunTerminated(f"terminated by signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _positive_int(name: str, value) -> None:
    checks.integer(f"RunConfig.{name}", value, 1)


def max_n_jobs() -> int:
    """The most parallel workers a run on this machine accepts (not ray, not a dask scheduler):
    4 x its cores; more only queue up, and results do not depend on ``n_jobs``."""
    return 4 * (os.cpu_count() or 1)


@dataclass(frozen=True)
class RunConfig:
    """How a run is executed and where it is stored.

    budget        number of trials of the run
    batch_size    points asked per batch (a run setting, independent of n_jobs: determinism)
    n_jobs        parallel workers, -1 = all cores (for dask with scheduler=None: the number of
                  LocalCluster worker processes; with a scheduler: ignored, the cluster decides)
    seed          run seed; trial i gets trial_seed(seed, i)
    out_dir       run directory, or None for no files (and no resume)
    timeout_s     per-trial timeout in seconds, or None (no limit: a trial that never returns
                  stalls the run)
    backend       "loky" | "dask" | "ray" | "threading" | "sequential"
    scheduler     dask scheduler address ("tcp://host:8786") or Ray address; None = local
    describe      JSON-able identity of the study (its own config); a resume must match it
    kill_grace_s  seconds after timeout_s before the watchdog ends a worker whose trial ignores
                  the timeout (signals blocked, stuck in C code)
    progress_every  batches between plain progress lines when stderr is not a terminal
                  (None: about 20 lines per run)
    """

    budget: int
    batch_size: int = 8
    n_jobs: int = -1
    seed: int = 0
    out_dir: Path | None = None
    timeout_s: float | None = None
    backend: str = "loky"
    scheduler: str | None = None
    describe: Mapping[str, Any] = field(default_factory=dict)
    kill_grace_s: float = 5.0
    progress_every: int | None = None

    def __post_init__(self):
        _positive_int("budget", self.budget)
        _positive_int("batch_size", self.batch_size)
        if (
            not isinstance(self.n_jobs, (int, np.integer))
            or isinstance(self.n_jobs, bool)
            or not (self.n_jobs == -1 or self.n_jobs >= 1)
        ):
            raise ValueError(
                f"RunConfig.n_jobs must be -1 (all cores) or a positive int, got {self.n_jobs!r}"
            )
        if self.n_jobs > max_n_jobs() and self.backend != "ray" and self.scheduler is None:
            raise ValueError(
                f"RunConfig.n_jobs={self.n_jobs}: expected at most {max_n_jobs()} "
                "(4 x this machine's cores; -1 = all cores)"
            )
        if (
            not isinstance(self.seed, (int, np.integer))
            or isinstance(self.seed, bool)
            or self.seed < 0
        ):
            raise ValueError(f"RunConfig.seed must be a non-negative int, got {self.seed!r}")
        if self.out_dir is not None:
            if not isinstance(self.out_dir, (str, Path)):
                raise ValueError(f"RunConfig.out_dir must be a path or None, got {self.out_dir!r}")
            object.__setattr__(self, "out_dir", Path(self.out_dir))
        self._check_seconds("timeout_s", self.timeout_s, allow_none=True)
        self._check_seconds("kill_grace_s", self.kill_grace_s, allow_none=False)
        if self.backend not in BACKENDS:
            raise ValueError(
                f"RunConfig.backend: unknown backend {self.backend!r}; valid: {', '.join(BACKENDS)}"
            )
        if self.scheduler is not None and (
            not isinstance(self.scheduler, str) or not self.scheduler
        ):
            raise ValueError(
                f"RunConfig.scheduler must be an address string or None, got {self.scheduler!r}"
            )
        if self.scheduler is not None and self.backend not in ("dask", "ray"):
            raise ValueError(
                f"RunConfig.scheduler is only used by backend 'dask' or 'ray', "
                f"got backend {self.backend!r}"
            )
        if self.progress_every is not None:
            _positive_int("progress_every", self.progress_every)
        object.__setattr__(self, "describe", MappingProxyType(self._json_describe()))

    @staticmethod
    def _check_seconds(name: str, value, *, allow_none: bool) -> None:
        checks.positive(f"RunConfig.{name}", value, none=allow_none)

    def _json_describe(self) -> dict:
        if not isinstance(self.describe, Mapping):
            raise ValueError(f"RunConfig.describe must be a mapping, got {self.describe!r}")
        try:
            return json.loads(json.dumps(dict(self.describe), allow_nan=False))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"RunConfig.describe must be JSON-serialisable: {exc}") from None


@dataclass
class RunResult:
    """What ``run`` returns. ``records`` are the log's trial records (all sessions)."""

    optimizer: Optimizer
    records: list[dict]
    out_dir: Path | None
    wall_s: float
    counts: dict
    ended_by: str  # "budget" | "optimizer-stopped"
    batch_wall_s: list[float] = field(default_factory=list)  # this session's batches

    def __repr__(self) -> str:
        """One short line: the counts, the best success's reward and the folder (``records``
        holds every trial)."""
        best = max((r["reward"] for r in self.records if r["success"]), default=None)
        out_dir = None if self.out_dir is None else str(self.out_dir)
        return (
            f"{type(self).__name__}(trials={len(self.records)}, "
            f"successes={self.counts['successes']}, failures={self.counts['failures']}, "
            f"best_reward={best!r}, ended_by={self.ended_by!r}, out_dir={out_dir!r}, "
            f"wall_s={self.wall_s:.1f})"
        )


def trial_seed(run_seed: int, index: int) -> int:
    """The seed of trial ``index``: a function of the run seed and the index only."""
    return int(np.random.SeedSequence([int(run_seed), int(index)]).generate_state(1)[0])


def record_outcome(record: Mapping) -> Outcome:
    """The Outcome told to the optimizer for a logged trial (the crash policy for non-ok ones)."""
    if record["status"] == "ok":
        return Outcome(
            bool(record["success"]), float(record["reward"]), dict(record.get("metrics") or {})
        )
    return Outcome(False, 0.0, {"status": record["status"]})


def count_records(records: list[dict]) -> dict:
    counts = {
        "trials": len(records),
        "successes": sum(1 for r in records if r["success"]),
        "failures": sum(1 for r in records if not r["success"]),
    }
    counts.update({s: sum(1 for r in records if r["status"] == s) for s in STATUSES})
    return counts


# ----- identity -----------------------------------------------------------------------------
def _json_or_type(value):
    try:
        return to_json_value(value)
    except TypeError:
        return f"<{type(value).__module__}.{type(value).__qualname__}>"


ADDED_LATER = "hybrid.runner.added_later"  # dataclass field metadata key, see added_field


def added_field(default):
    """A trial dataclass field added after run folders were written: while it holds its
    ``default`` it is left out of the run's identity (``describe_callable``), so those folders
    still resume; any other value is part of the identity like every other field."""
    return field(default=default, metadata={ADDED_LATER: True})


def _drop_unchanged_additions(obj, fields: dict) -> dict:
    """``fields`` (``dataclasses.asdict(obj)``) without ``added_field`` fields at their default,
    at any depth of nested dataclasses."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if f.metadata.get(ADDED_LATER) and value == f.default:
            fields.pop(f.name, None)
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            _drop_unchanged_additions(value, fields[f.name])
    return fields


def describe_callable(fn) -> Any:
    """A stable JSON description of a trial callable (never a memory address)."""
    if fn is None:
        return None
    if isinstance(fn, functools.partial):
        return {
            "function": describe_callable(fn.func),
            "args": [_json_or_type(a) for a in fn.args],
            "kwargs": {k: _json_or_type(v) for k, v in sorted(fn.keywords.items())},
        }
    if hasattr(fn, "__qualname__") and hasattr(fn, "__module__"):
        return f"{fn.__module__}.{fn.__qualname__}"
    kind = f"{type(fn).__module__}.{type(fn).__qualname__}"
    if dataclasses.is_dataclass(fn):
        fields = _drop_unchanged_additions(fn, dataclasses.asdict(fn))
        return {"object": kind, "fields": _json_or_type(fields)}
    return kind


def optimizer_identity(opt: Optimizer) -> dict:
    """The optimizer's part of a run's identity; an option added later (declared with
    ``previous``) is left out while it holds its previous value, so a folder written before the
    option existed still matches an optimizer made with that value."""
    state = opt.state_dict()
    previous = previous_values(type(opt))
    options = {k: v for k, v in state["options"].items() if k not in previous or v != previous[k]}
    return {
        "class": f"{type(opt).__module__}.{type(opt).__qualname__}",
        "name": state["name"],
        "bounds": state["bounds"],
        "seed": state["seed"],
        "options": options,
    }


def stored_optimizer_options(out_dir) -> dict | None:
    """The optimizer options in the identity of the run stored in ``out_dir`` (None without a
    readable manifest: resuming it then names the problem)."""
    try:
        manifest = json.loads((RunStore(out_dir).manifest_path).read_text(encoding="utf-8"))
        options = manifest["identity"]["optimizer"]["options"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return options if isinstance(options, dict) else None


def run_identity(config: RunConfig, opt: Optimizer, trial, physical) -> dict:
    identity = {
        "budget": config.budget,
        "batch_size": config.batch_size,
        "seed": config.seed,
        "timeout_s": config.timeout_s,
        "describe": dict(config.describe),
        "optimizer": optimizer_identity(opt),
        "trial": describe_callable(trial),
        "physical": describe_callable(physical),
    }
    return json.loads(json.dumps(identity))


# ----- the loop -----------------------------------------------------------------------------
def _as_optimizer(optimizer_or_factory) -> Optimizer:
    opt = optimizer_or_factory
    if not isinstance(opt, Optimizer) and callable(opt):
        opt = opt()
    if not isinstance(opt, Optimizer):
        raise TypeError(
            f"run: expected a hybrid.Optimizer or a callable returning one, "
            f"got {optimizer_or_factory!r}"
        )
    return opt


def _physical_of(physical: Callable | None, x: np.ndarray) -> dict | None:
    if physical is None:
        return None
    value = physical(x)
    if not isinstance(value, Mapping):
        raise TypeError(f"physical(x) must return a dict of named parameters, got {value!r}")
    return to_json_value(value, "physical(x)")


class _Run:
    """The state of one run across its batches."""

    def __init__(self, opt: Optimizer, trial, config: RunConfig, physical, store):
        self.opt, self.trial, self.config, self.physical = opt, trial, config, physical
        self.store: RunStore | None = store
        self.records: list[dict] = []
        self.batches_done = 0

    def next_batch_size(self) -> int:
        return min(self.config.batch_size, self.config.budget - len(self.records))

    def finished(self) -> bool:
        return len(self.records) >= self.config.budget or self.opt.stopped

    def ask(self, n: int) -> tuple[np.ndarray, list[dict]]:
        """Ask n points; return them and their records, without the trial results yet."""
        X = self.opt.ask(n)
        status = {k: to_json_value(v, "status()") for k, v in self.opt.status().items()}
        U = self.opt.to_unit(X)
        first = len(self.records)
        pending = [
            {
                "index": first + i,
                "batch": self.batches_done,
                "seed": trial_seed(self.config.seed, first + i),
                "x": X[i].tolist(),
                "unit": U[i].tolist(),
                "physical": _physical_of(self.physical, X[i]),
                "phase": status.get("phase"),
                "vigilance": status.get("vigilance"),
                "opt_status": status,
            }
            for i in range(n)
        ]
        return X, pending

    def complete(self, X: np.ndarray, batch: list[dict]) -> None:
        """Tell a finished batch, then log it and checkpoint (in that order on disk)."""
        self.opt.tell(X, [record_outcome(r) for r in batch])
        self.records.extend(batch)
        self.batches_done += 1
        if self.store is not None:
            self.store.append_batch(batch)
            self.checkpoint()

    def checkpoint(self) -> None:
        self.store.write_checkpoint(
            {
                "trials_done": len(self.records),
                "batches_done": self.batches_done,
                "optimizer": self.opt.state_dict(),
                "log": self.store.digest.as_dict(),
            }
        )

    def tasks(self, pending: list[dict]) -> list[tuple]:
        """The executor tasks of asked records: (trial, x, trial seed)."""
        return [(self.trial, r["x"], r["seed"]) for r in pending]

    def finish(self, X: np.ndarray, pending: list[dict], results: list[dict]) -> None:
        """Merge the executor's results into the asked records, then ``complete`` the batch."""
        batch = []
        for record, result in zip(pending, results):
            merged = {
                **record,
                "success": bool(result["success"]),
                "reward": float(result["reward"]),
                "metrics": result["metrics"],
                "status": result["status"],
                "error": result["error"],
                "worker": result["worker"],
                "wall_s": result["wall_s"],
            }
            batch.append(_ordered(merged))
        self.complete(X, batch)

    def run_batch(self, executor) -> None:
        X, pending = self.ask(self.next_batch_size())
        self.finish(X, pending, executor.run_batch(self.tasks(pending)))

    def best_reward(self) -> float | None:
        best = self.opt.best
        return None if best is None else best[1]

    def progress_fields(self) -> dict:
        crashes = sum(1 for r in self.records if r["status"] != "ok")
        phase = self.records[-1]["phase"] if self.records else self.opt.status().get("phase")
        return {
            "done": len(self.records),
            "successes": sum(r["success"] for r in self.records),
            "failures": sum(not r["success"] for r in self.records),
            "crashes": crashes,
            "phase": str(phase),
            "best": self.best_reward(),
        }


_KEY_ORDER = (
    "index",
    "batch",
    "seed",
    "x",
    "unit",
    "physical",
    "success",
    "reward",
    "metrics",
    "status",
    "error",
    "phase",
    "vigilance",
    "opt_status",
    "worker",
    "wall_s",
)


def _ordered(record: dict) -> dict:
    return {k: record[k] for k in _KEY_ORDER}


# ----- resume -------------------------------------------------------------------------------
def _resume(state: _Run, identity: dict) -> None:
    """Restore the optimizer and the records of a run directory (see the module docstring)."""
    store, opt = state.store, state.opt
    store.check_identity(identity)
    checkpoint = store.read_checkpoint()
    done = 0
    if checkpoint is not None:
        done, state.batches_done = _load_checkpoint(store, opt, checkpoint)
    data, records, ends = read_log_data(store.log_path)
    for i, r in enumerate(records):
        _check_record(store, i, r)
    if len(records) < done:
        raise RunDirectoryError(
            f"{store.log_path} holds {len(records)} trials, expected at least {done} "
            f"({store.checkpoint_path.name}'s trials_done): it lost trials the optimizer state "
            "holds (cut back, restored, or copied while the run wrote): restore the log, "
            f"or delete {store.checkpoint_path.name} to resume from the log's trials"
        )
    store.check_digest(checkpoint, data, ends, records[:done])
    state.records = records[:done]
    while not state.finished():
        n, first = state.next_batch_size(), len(state.records)
        logged = records[first : first + n]
        if len(logged) < n:
            break
        _replay(state, logged, data[line_start(ends, first) : ends[first + n - 1]], checkpoint)
    _cut_log(store, line_start(ends, len(state.records)))


def _cut_log(store: RunStore, kept: int) -> None:
    """Keep the log's first ``kept`` bytes: cut off an incomplete batch or a torn line (they run
    again), or write back the newline of a whole last record that lost only it."""
    if not store.log_path.exists():  # killed between the manifest and the log's creation
        return
    size = store.log_path.stat().st_size
    if kept == size + 1:
        store.restore_newline()
    elif size != kept:
        store.truncate_log(kept)


def _load_checkpoint(store: RunStore, opt: Optimizer, checkpoint: dict) -> tuple[int, int]:
    """Load the optimizer from a checkpoint; anything malformed names the file and the remedy."""
    where = store.checkpoint_path
    try:
        done, batches = checkpoint["trials_done"], checkpoint["batches_done"]
        if type(done) is not int or type(batches) is not int or done < 0 or batches < 0:
            raise ValueError(f"trials_done={done!r}, batches_done={batches!r}: expected ints >= 0")
        opt.load_state_dict(checkpoint["optimizer"])
    except KeyError as exc:
        raise RunDirectoryError(f"{where}: field {exc} is missing; {CHECKPOINT_REMEDY}") from None
    except (TypeError, ValueError) as exc:
        raise RunDirectoryError(f"{where}: {exc}; {CHECKPOINT_REMEDY}") from None
    if opt.n_told != done:
        raise RunDirectoryError(
            f"{where}: the optimizer was told {opt.n_told} trials but "
            f"trials_done is {done}; {CHECKPOINT_REMEDY}"
        )
    return done, batches


_RECORD_TYPES = {
    "index": int,
    "batch": int,
    "seed": int,
    "x": list,
    "success": bool,
    "reward": (int, float),
    "status": str,
}


def _check_record(store: RunStore, i: int, record: dict) -> None:
    """A logged trial the resume can replay: consecutive index, the fields it reads."""
    fix = LOG_REMEDY
    if record.get("index") != i:
        raise RunDirectoryError(
            f"{store.log_path}: record {i} has index {record.get('index')!r}; "
            f"the log is not consecutive: {fix}"
        )
    for key, kind in _RECORD_TYPES.items():
        if not isinstance(record.get(key), kind) or (kind is int and isinstance(record[key], bool)):
            raise RunDirectoryError(
                f"{store.log_path}: record {i} has {key}={record.get(key)!r:.60}; {fix}"
            )
    if record["status"] not in STATUSES:
        raise RunDirectoryError(
            f"{store.log_path}: record {i} has status {record['status']!r:.60}; {fix}"
        )
    bad = (
        ("reward", not _finite(record["reward"])),
        ("x", not _numbers(record["x"])),
        ("unit", "unit" in record and not _numbers(record["unit"], len(record["x"]))),
        ("metrics", not isinstance(record.get("metrics", {}), dict)),
    )
    for key, wrong in bad:
        if wrong:
            raise RunDirectoryError(
                f"{store.log_path}: record {i} has {key}={record.get(key)!r:.60}; {fix}"
            )


def _finite(value) -> bool:
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for a float
        return False


def _numbers(values, length: int | None = None) -> bool:
    """A list of numbers (of ``length`` of them, if given)."""
    return (
        isinstance(values, list)
        and (length is None or len(values) == length)
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    )


def _replay(state: _Run, logged: list[dict], data: bytes, checkpoint: dict | None) -> None:
    """Tell a batch that was logged after the checkpoint (its log bytes: ``data``), after
    checking it re-asks the same."""
    X, pending = state.ask(len(logged))
    found = _replay_difference(state, X, pending, logged)
    if found is not None:
        index, differs = found
        store, kept = state.store, 0 if checkpoint is None else checkpoint["trials_done"]
        since = (
            "the log's start (no checkpoint)"
            if checkpoint is None
            else f"{store.checkpoint_path.name}'s {kept} trials"
        )
        raise RunDirectoryError(
            f"{store.log_path}: {differs} (line {index + 1}, batch "
            f"{state.batches_done}, replayed from {since}): a trial logged since was edited, or "
            "the optimizer does not continue exactly from its state_dict; restore the log, or "
            f"cut it back before line {kept + 1} to run again from there"
        )
    state.opt.tell(X, [record_outcome(r) for r in logged])
    state.records.extend(logged)
    state.batches_done += 1
    state.store.digest.add(data, len(logged))
    state.checkpoint()


def _replay_difference(
    state: _Run, X, pending: list[dict], logged: list[dict]
) -> tuple[int, str] | None:
    """The first logged record of a replayed batch that holds other than the optimizer asks:
    (its index, what differs)."""
    for x, p, r in zip(X, pending, logged):
        i = r["index"]
        if r["batch"] != state.batches_done:
            return i, f"trial {i} has batch {r['batch']}, expected {state.batches_done}"
        if r["seed"] != p["seed"]:
            return i, f"trial {i} has seed {r['seed']}, expected {p['seed']}"
        logged_x = np.asarray(r["x"], dtype=float)
        if logged_x.shape != x.shape:
            return i, f"trial {i} has {logged_x.size} coordinates, expected {x.size}"
        for j in np.flatnonzero(logged_x != x)[:1]:
            return i, (
                f"trial {i} has x[{j}]={float(logged_x[j])!r}, the optimizer asks {float(x[j])!r}"
            )
    return None


# ----- entry point --------------------------------------------------------------------------
def _start(state: _Run, identity: dict, resume: bool) -> None:
    store, config = state.store, state.config
    if store is None:
        if resume:
            raise ValueError("run(resume=True) needs RunConfig.out_dir")
        return
    if resume and store.holds_a_run():
        _resume(state, identity)
        return
    store.create(
        {
            "identity": identity,
            "execution": {
                "n_jobs": config.n_jobs,
                "backend": config.backend,
                "scheduler": config.scheduler,
            },
        }
    )
    state.checkpoint()


def _run_batches(state: _Run, progress: bool) -> list[float]:
    config = state.config
    n_batches = math.ceil(config.budget / config.batch_size)
    bar = Progress(
        config.budget,
        enabled=progress,
        every=config.progress_every or max(1, round(n_batches / 20)),
    )
    bar.begin(len(state.records))
    batch_wall_s: list[float] = []
    if state.finished():
        return batch_wall_s
    with open_executor(config) as executor:  # an interrupted run ends its workers with it
        while not state.finished():
            batch_start = time.perf_counter()
            state.run_batch(executor)
            batch_wall_s.append(time.perf_counter() - batch_start)
            bar.update(final=state.finished(), **state.progress_fields())
    return batch_wall_s


def evaluate(
    tasks: Sequence[tuple[Callable, Any, int]],
    *,
    backend: str = "loky",
    n_jobs: int = 1,
    scheduler: str | None = None,
    timeout_s: float | None = None,
    kill_grace_s: float = 5.0,
) -> list[dict]:
    """Run fixed ``(trial, x, seed)`` tasks under the runner's execution policy (the backend,
    crash isolation, timeouts, workers that end with the runner) without an optimizer: one
    result dict per task, in order (``status``, ``success``, ``reward``, ``metrics``, ``error``).
    A study evaluating chosen points (map neurons, switching walks) goes through here."""
    config = RunConfig(
        budget=max(1, len(tasks)),
        backend=backend,
        n_jobs=n_jobs,
        scheduler=scheduler,
        timeout_s=timeout_s,
        kill_grace_s=kill_grace_s,
    )
    with open_executor(config) as executor, terminate_on_sigterm():
        return (
            executor.run_batch(
                [(trial, np.asarray(x, dtype=float), int(seed)) for trial, x, seed in tasks]
            )
            if tasks
            else []
        )


def holds_a_run(out_dir) -> bool:
    """Whether ``out_dir`` holds a run's log or checkpoint (what ``resume=True`` continues)."""
    return RunStore(out_dir).holds_a_run()


def run(
    optimizer,
    trial: Callable,
    config: RunConfig,
    *,
    resume: bool = False,
    progress: bool = True,
    physical: Callable | None = None,
) -> RunResult:
    """Run trials proposed by ``optimizer`` until ``config.budget`` is spent or it stops.

    optimizer  a hybrid.Optimizer, or a zero-argument callable returning a fresh one. To resume,
               pass a fresh optimizer made like the original; its state comes from the checkpoint.
    trial      picklable ``trial(x: ndarray (dim,), seed: int) -> Outcome``
    physical   optional ``physical(x) -> dict`` of named physical parameters for the log
    """
    if not isinstance(config, RunConfig):
        raise TypeError(f"run: config must be a RunConfig, got {config!r}")
    if not callable(trial):
        raise TypeError(f"run: trial must be callable, got {trial!r}")
    started = time.perf_counter()
    opt = _as_optimizer(optimizer)
    opt.configure(budget=config.budget, batch_size=config.batch_size)
    store = None if config.out_dir is None else RunStore(config.out_dir)
    lock = contextlib.nullcontext() if store is None else store.lock()
    with lock, terminate_on_sigterm():
        state = _Run(opt, trial, config, physical, store)
        _start(state, run_identity(config, opt, trial, physical), resume)
        batch_wall_s = _run_batches(state, progress)
    ended_by = "budget" if len(state.records) >= config.budget else "optimizer-stopped"
    return RunResult(
        optimizer=opt,
        records=state.records,
        out_dir=config.out_dir,
        wall_s=time.perf_counter() - started,
        counts=count_records(state.records),
        ended_by=ended_by,
        batch_wall_s=batch_wall_s,
    )
