"""Helpers of the fault-injection tests (shared by tests/hybrid and tests/studies; the fixtures
built on them are in tests/conftest.py): child processes that import this checkout, waiting with
a deadline, the processes left in a process group."""

import os
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def checkout_env(**extra) -> dict:
    """The environment of a child process that imports this checkout's packages first."""
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    env = {k: v for k, v in os.environ.items() if k != "HYBRID_DEBUG"}
    return {**env, "PYTHONPATH": path, **extra}


def wait_for(condition, timeout_s: float, what: str, every_s: float = 0.05):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(every_s)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def process_group(pgid: int) -> list[int]:
    """PIDs still alive in a process group (the study and the workers it started)."""
    out = subprocess.run(["pgrep", "-g", str(pgid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]
