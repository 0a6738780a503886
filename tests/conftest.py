"""Fixtures shared by the test packages (the plain helpers are in fault_helpers.py)."""

import os
import subprocess
import sys

import pytest
from hypothesis import settings

from tests.fault_helpers import checkout_env

# The property tests draw the same examples on every run, so a clean checkout's suite passes or
# fails the same way each time; HYPOTHESIS_PROFILE=explore draws new ones (and more of them) to
# hunt for bugs, as it found the subnormal range of som.AdaptiveReward.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=1000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))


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
