"""Parallel efficiency of the runner on a CPU-bound trial of about 0.5 s.

    python tests/hybrid/runner_efficiency.py [--budget 32] [--batch-size 8] [--trial-s 0.5]
                                             [--repeats 2]

efficiency = (trials/s with n_jobs=2) / (2 x trials/s with n_jobs=1), same run (same optimizer,
seed, batch size, loky backend). Printed twice: over the whole run (worker start-up included)
and over the batches after the first (steady state, from RunResult.batch_wall_s). Timing is
only meaningful on an otherwise idle machine; on a shared one, ``utilisation_steady`` (time the
workers spent inside trials / (n_jobs x batch wall time)) still isolates the runner's own
overhead, since a trial slowed down by other processes counts as busy time.
"""

import argparse
import functools
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout: tests.hybrid

from hybrid.runner import RunConfig, run  # noqa: E402
from tests.hybrid import runner_helpers as h  # noqa: E402


def calibrate(trial_s: float) -> int:
    """The cpu_trial size n that takes about trial_s seconds here (median of 3)."""
    n = 100_000
    times = []
    for _ in range(3):
        start = time.perf_counter()
        h.cpu_trial([0.5, 1.0, 15.0], 0, n)
        times.append(time.perf_counter() - start)
    return max(1, int(n * trial_s / sorted(times)[1]))


def measure(n_jobs: int, n: int, budget: int, batch_size: int) -> dict:
    trial = functools.partial(h.cpu_trial, n=n)
    config = RunConfig(budget=budget, batch_size=batch_size, n_jobs=n_jobs, seed=0, backend="loky")
    result = run(h.make_optimizer(0), trial, config, progress=False)
    steady = [r for r in result.records if r["batch"] > 0]
    return {
        "n_jobs": n_jobs,
        "wall_s": result.wall_s,
        "rate": budget / result.wall_s,
        "steady_rate": len(steady) / sum(result.batch_wall_s[1:]),
        "mean_trial_s": sum(r["wall_s"] for r in result.records) / budget,
        "utilisation_steady": sum(r["wall_s"] for r in steady)
        / (n_jobs * sum(result.batch_wall_s[1:])),
    }


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=32)
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--trial-s", type=float, default=0.5)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    n = calibrate(args.trial_s)
    runs = []
    for _ in range(args.repeats):  # alternate, so drifting load hits both alike
        for n_jobs in (1, 2):
            runs.append(measure(n_jobs, n, args.budget, args.batch_size))
    best = {j: max((r for r in runs if r["n_jobs"] == j), key=lambda r: r["rate"]) for j in (1, 2)}
    report = {
        "cpu_trial_n": n,
        "runs": runs,
        "efficiency_whole_run": best[2]["rate"] / (2 * best[1]["rate"]),
        "efficiency_steady": best[2]["steady_rate"] / (2 * best[1]["steady_rate"]),
        "utilisation_steady_n_jobs_2": best[2]["utilisation_steady"],
    }
    print(json.dumps(report, indent=1))
    return report


if __name__ == "__main__":
    main()
