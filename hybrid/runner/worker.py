"""What runs inside a worker: one trial under a deadline, its result reduced to plain data.

``execute_trial`` never raises for anything the trial does: an exception, a non-finite value, a
wrong return type or a timeout all become a result dict with a ``status`` and an ``error`` text.
Only the death of the whole process (a segfault, or the hard watchdog below) escapes it, and the
runner attributes that from the outside.

Two layers enforce the per-trial timeout here (the runner adds a third, see ``hybrid.runner.executors``):

1. ``SIGALRM`` through ``signal.setitimer`` when the trial runs in the main thread of its process
   (loky workers, the sequential backend): the trial is interrupted with ``TrialTimeout``, the
   worker survives and is reused.
2. In a worker process (never in the runner's own process), ``faulthandler``'s C watchdog thread
   ends the process ``grace_s`` after the deadline. It works even when the trial blocks signals or
   holds the GIL in C code; it dumps the trial's traceback to the worker's stderr first.
"""

from __future__ import annotations

import contextlib
import faulthandler
import math
import os
import signal
import socket
import sys
import threading
import time
from typing import Any, Callable, Mapping

import numpy as np

from ..base import Outcome

STATUSES = ("ok", "error", "timeout", "nonfinite", "worker-died")


class TrialTimeout(BaseException):
    """Raised in the trial by SIGALRM; a BaseException, so ``except Exception`` cannot catch it."""


def worker_identity() -> dict:
    return {"pid": os.getpid(), "host": socket.gethostname()}


def to_json_value(value: Any, where: str = "metrics"):
    """A JSON-able copy of ``value``: numpy scalars/arrays to Python, tuples to lists.

    Non-finite floats become ``None`` so the log stays strict JSON. Anything else that JSON cannot
    hold raises ``TypeError`` naming where it was found.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, Mapping):
        return {str(k): to_json_value(v, f"{where}[{k!r}]") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json_value(v, f"{where}[{i}]") for i, v in enumerate(value)]
    raise TypeError(f"{where}: {type(value).__name__} value {value!r} is not JSON-serialisable")


def _raise_timeout(signum, frame):
    raise TrialTimeout()


@contextlib.contextmanager
def _alarm(timeout_s: float | None):
    """Interrupt the block with TrialTimeout after timeout_s, where SIGALRM can be used."""
    usable = (
        timeout_s is not None
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    if not usable:
        yield False
        return
    previous = signal.signal(signal.SIGALRM, _raise_timeout)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        yield True
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@contextlib.contextmanager
def _hard_watchdog(kill_after_s: float | None):
    """End this process after kill_after_s unless the block finishes first (C thread, GIL-free)."""
    if kill_after_s is None or not _arm_watchdog(kill_after_s):
        yield
        return
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


def _arm_watchdog(kill_after_s: float) -> bool:
    """Arm faulthandler's exit timer; False where no stderr file descriptor exists for it."""
    for stream in (sys.stderr, sys.__stderr__):
        try:
            faulthandler.dump_traceback_later(kill_after_s, repeat=False, file=stream, exit=True)
            return True
        except (AttributeError, ValueError, OSError, RuntimeError):
            continue  # e.g. a stderr replaced by an object without fileno()
    return False


_watched_runner: int | None = None


def _runner_alive(pid: int, parent_at_start: int) -> bool:
    if parent_at_start == pid:  # loky: the runner is this worker's parent
        return os.getppid() == pid
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def watch_runner(pid: int, every_s: float = 0.5) -> None:
    """End this worker process (exit status 1) within ``every_s`` of the runner's death.

    Without it, loky workers of a SIGKILLed runner wait for their next task until the pool's idle
    timeout and go on with a running trial meanwhile. Started once per worker process; nothing
    in the runner's own process."""
    global _watched_runner
    if _watched_runner == pid or pid == os.getpid():
        return
    _watched_runner = pid
    parent_at_start = os.getppid()

    def watch():
        while _runner_alive(pid, parent_at_start):
            time.sleep(every_s)
        os._exit(1)

    threading.Thread(target=watch, name="hybrid-runner-watch", daemon=True).start()


def watched(fn: Callable, runner_pid: int, *args):
    """``fn(*args)`` in a worker that ends with the process ``runner_pid`` (for joblib jobs a
    study runs outside the runner: ``delayed(watched)(fn, os.getpid(), ...)``)."""
    watch_runner(runner_pid)
    return fn(*args)


def _raised_by_outcome_validation(exc: BaseException) -> bool:
    """True when the trial tried to build an Outcome with a non-finite reward."""
    if not isinstance(exc, ValueError):
        return False
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    return tb is not None and tb.tb_frame.f_code is Outcome.__post_init__.__code__


def _failure(status: str, error: str) -> dict:
    return {"status": status, "success": False, "reward": 0.0, "metrics": {}, "error": error}


def _from_value(value) -> dict:
    if isinstance(value, Outcome):
        try:
            metrics = to_json_value(dict(value.metrics))
        except TypeError as exc:
            return _failure("error", f"TypeError: {exc}")
        return {
            "status": "ok",
            "success": value.success,
            "reward": value.reward,
            "metrics": metrics,
            "error": None,
        }
    if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
        if not math.isfinite(float(value)):
            return _failure("nonfinite", f"trial returned {value!r}")
    return _failure(
        "error", f"trial returned {type(value).__name__} {value!r:.200}, expected a hybrid.Outcome"
    )


def execute_trial(
    trial: Callable,
    x,
    seed: int,
    timeout_s: float | None = None,
    kill_after_s: float | None = None,
    runner: tuple | None = None,
) -> dict:
    """Run ``trial(x, seed)`` and return a plain result dict (status, success, reward, metrics,
    error, worker, wall_s).

    ``runner`` is the (host, pid) of the runner process: the hard watchdog is armed only in
    another process, so it can never end the run itself.
    """
    worker = worker_identity()
    in_runner = runner is None or (worker["host"], worker["pid"]) == tuple(runner)
    if not in_runner and worker["host"] == runner[0]:
        watch_runner(int(runner[1]))
    start = time.perf_counter()
    try:
        with _hard_watchdog(None if in_runner else kill_after_s):
            with _alarm(timeout_s):
                value = trial(np.array(x, dtype=float), int(seed))
        result = _from_value(value)
    except TrialTimeout:
        result = _failure("timeout", f"trial exceeded the timeout of {timeout_s} s")
    except (Exception, SystemExit) as exc:  # the trial's own failure; KeyboardInterrupt goes up
        status = "nonfinite" if _raised_by_outcome_validation(exc) else "error"
        result = _failure(status, f"{type(exc).__name__}: {exc}")
    result["worker"] = worker
    result["wall_s"] = time.perf_counter() - start
    return result


def execute_indexed(
    position: int, trial: Callable, x, seed: int, timeout_s, kill_after_s, runner
) -> tuple[int, dict]:
    """``execute_trial`` tagged with the trial's position in its batch (for unordered results)."""
    return position, execute_trial(trial, x, seed, timeout_s, kill_after_s, runner)
