"""Test optimizer and trial functions for the runner tests (importable by worker processes).

The optimizer is registered under a test-only name so that ``hybrid.restore`` can rebuild it.
"""

from __future__ import annotations

import math
import os
import signal
import time
from typing import Mapping

import numpy as np

import hybrid
from hybrid.base import Optimizer, rng_from_state, rng_state
from hybrid.runner import RunConfig

TEST_OPTIMIZER = "test-runner-uniform"


class UniformTestOptimizer(Optimizer):
    """Uniform draws in the box; a phase and vigilance that change as it learns; optional stop."""

    def __init__(self, bounds, seed: int = 0, *, stop_after: int | None = None):
        super().__init__(bounds, seed)
        self.stop_after = stop_after
        self._rng = np.random.default_rng(seed)
        self._vigilance = 0.0
        self._n_success = 0

    def options(self) -> dict:
        return {"stop_after": self.stop_after}

    @property
    def stopped(self) -> bool:
        return self.stop_after is not None and self.n_told >= self.stop_after

    def status(self) -> dict:
        phase = "explore" if self.n_told < 8 else "exploit"
        return {"phase": phase, "vigilance": self._vigilance, "n_success": self._n_success}

    def _ask_unit(self, n: int) -> np.ndarray:
        return self._rng.random((n, self.dim))

    def _tell_unit(self, U, outcomes) -> None:
        for o in outcomes:
            self._n_success += int(o.success)
            self._vigilance += 0.01 if not o.success else -0.01

    def _state(self) -> dict:
        return {
            "rng": rng_state(self._rng),
            "vigilance": self._vigilance,
            "n_success": self._n_success,
        }

    def _load_state(self, state: Mapping) -> None:
        self._rng = rng_from_state(state["rng"])
        self._vigilance = float(state["vigilance"])
        self._n_success = int(state["n_success"])


if TEST_OPTIMIZER not in hybrid.available():
    hybrid.register(TEST_OPTIMIZER)(UniformTestOptimizer)

BOUNDS = [(-1.0, 1.0), (0.0, 2.0), (10.0, 20.0)]


def make_optimizer(seed: int = 0, **options) -> Optimizer:
    return hybrid.make(TEST_OPTIMIZER, BOUNDS, seed=seed, **options)


def config_for(out_dir, **overrides) -> RunConfig:
    """The run configuration of the runner's resume and fault tests: 20 trials in batches of 4,
    seed 7, sequential, into ``out_dir`` (``overrides`` change any of them)."""
    values = dict(
        budget=20,
        batch_size=4,
        seed=7,
        backend="sequential",
        out_dir=out_dir,
        describe={"script": "runner_script"},
    )
    values.update(overrides)
    return RunConfig(**values)


def pendulum_trial(x, seed: int, steps: int = 400) -> hybrid.Outcome:
    """A real (if small) simulation: a damped, driven pendulum; success = it stays upright-ish.

    x = (initial angle factor, damping, drive frequency); the seed perturbs the start slightly.
    """
    rng = np.random.default_rng(seed)
    theta = 0.5 * float(x[0]) + 1e-3 * rng.standard_normal()
    omega, damping, freq = 0.0, 0.1 * float(x[1]), float(x[2]) / 10.0
    dt, max_angle = 0.01, 0.0
    for k in range(steps):
        drive = 0.5 * math.sin(freq * k * dt)
        omega += dt * (-9.81 * math.sin(theta) - damping * omega + drive)
        theta += dt * omega
        max_angle = max(max_angle, abs(theta))
    success = max_angle < 0.4
    return hybrid.Outcome(
        success,
        float(-max_angle if not success else 1.0 - max_angle),
        {
            "max_angle": np.float64(max_angle),
            "steps": np.int64(steps),
            "final": np.array([theta, omega]),
            "never": float("inf"),
        },
    )


def faulty_trial(
    x,
    seed: int,
    *,
    raise_seeds=(),
    nan_seeds=(),
    nan_outcome_seeds=(),
    hang_seeds=(),
    blocked_hang_seeds=(),
    segfault_seeds=(),
    exit_seeds=(),
    wrong_type_seeds=(),
) -> hybrid.Outcome:
    """pendulum_trial, except on the chosen trial seeds, where it misbehaves as asked."""
    if seed in raise_seeds:
        raise RuntimeError(f"boom at seed {seed}")
    if seed in nan_seeds:
        return float("nan")
    if seed in nan_outcome_seeds:
        return hybrid.Outcome(True, float("nan"))
    if seed in hang_seeds:
        time.sleep(60)
    if seed in blocked_hang_seeds:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
        time.sleep(60)
    if seed in segfault_seeds:
        os.kill(os.getpid(), signal.SIGSEGV)
    if seed in exit_seeds:
        os._exit(3)
    if seed in wrong_type_seeds:
        return {"success": True}
    return pendulum_trial(x, seed, steps=50)


def slow_trial(x, seed: int, delay_s: float = 0.05) -> hybrid.Outcome:
    time.sleep(delay_s)
    return pendulum_trial(x, seed, steps=50)


def cpu_trial(x, seed: int, n: int = 200_000) -> hybrid.Outcome:
    """CPU-bound work (pure Python, holds the GIL) proportional to n."""
    acc = float(seed % 7)
    for k in range(n):
        acc = (acc * 1.000001 + k * 1e-9) % 1000.0
    return hybrid.Outcome(bool(x[0] > 0), float(acc % 1.0))


def physical_names(x) -> dict:
    return {"angle": float(x[0]), "damping": float(x[1]), "frequency": float(x[2])}


def object_metrics_trial(x, seed: int) -> hybrid.Outcome:
    return hybrid.Outcome(True, 1.0, {"model": object()})


def counting_trial(x, seed: int, calls_file: str) -> hybrid.Outcome:
    """pendulum_trial that appends its seed to calls_file (to count which trials really ran)."""
    with open(calls_file, "a") as f:
        f.write(f"{seed}\n")
    return pendulum_trial(x, seed, steps=50)
