"""Fixtures shared by the test packages (the plain helpers are in fault_helpers.py)."""

import subprocess
import sys

import pytest

from tests.fault_helpers import checkout_env


@pytest.fixture
def cli(tmp_path):
    """cli(module, *args) -> CompletedProcess of ``python -m module args`` run in tmp_path with
    this checkout's packages first on the path."""

    def run(module, *args, timeout=300, env=None):
        return subprocess.run(
            [sys.executable, "-m", module, *map(str, args)],
            cwd=tmp_path,
            env=env or checkout_env(),
            capture_output=True,
            text=True,
            timeout=timeout,
        )

    return run
