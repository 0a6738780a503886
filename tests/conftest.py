"""Fixtures shared by the test packages: running a command line of this checkout in its own
process, and waiting for a condition with a deadline."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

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


@pytest.fixture
def cli(tmp_path):
    """cli(module, *args, **popen) -> CompletedProcess of ``python -m module args`` (cwd tmp_path)."""
    def run(module, *args, timeout=300, env=None, **kwargs):
        return subprocess.run([sys.executable, "-m", module, *map(str, args)], cwd=tmp_path,
                              env=env or checkout_env(), capture_output=True, text=True,
                              timeout=timeout, **kwargs)
    return run


@pytest.fixture
def spawn(tmp_path):
    """spawn(module, *args) -> Popen in its own session; every one still running at the end of
    the test is SIGKILLed with its process group."""
    started = []

    def start(module, *args, **kwargs):
        proc = subprocess.Popen([sys.executable, "-m", module, *map(str, args)], cwd=tmp_path,
                                env=kwargs.pop("env", None) or checkout_env(),
                                start_new_session=True, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, **kwargs)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        for pid in process_group(proc.pid):
            try:
                os.kill(pid, 9)
            except ProcessLookupError:
                pass
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
