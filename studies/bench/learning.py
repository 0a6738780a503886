"""Learning efficiency on the toy landscapes: trials to first success, failure share, quality.

Each (optimizer, landscape, dim, seed) is one run of ``budget`` trials through the project's
runner (``hybrid.runner.run``, backend "sequential": a toy trial takes microseconds, so worker
processes would only add overhead), in batches of ``batch_size``. Per run:

* first success: the 1-based number of the trial that first succeeded; a run without one is
  censored at budget + 1 (its median is then reported as None: "not within the budget");
* failure share: failures / trials;
* best quality: the best success reward over the landscape's best quality, 0 without a success;
* recommendation quality: ``optimizer.recommend()`` evaluated on the landscape, over the best
  quality (0 if it fails or there is no recommendation);
* best region: whether the best success lies in the region holding the landscape's optimum
  (on "islands": the best of its islands; on one-region landscapes: whether there is a success).

Summaries pool the landscapes and seeds of an (optimizer, dim): medians of first success, best
and recommendation quality; failure share = all failures / all trials.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import hybrid
from hybrid.landscapes import make_landscape
from hybrid.runner import RunConfig, run
from studies.bench.config import LearningConfig
from studies.lib.common import censored_median


@dataclass(frozen=True)
class RunSummary:
    optimizer: str
    landscape: str
    dim: int
    seed: int
    trials: int
    failures: int
    first_success: int | None
    best_quality: float
    recommendation_quality: float
    best_region: bool = False
    wall_s: float = field(default=0.0, compare=False)  # the run's wall time (not a result)


def relative_quality(landscape, x) -> float:
    if x is None:
        return 0.0
    outcome = landscape(np.asarray(x, dtype=float))
    return outcome.reward / landscape.best_quality if outcome.success else 0.0


def learning_run(
    optimizer: str, landscape_name: str, dim: int, seed: int, config: LearningConfig
) -> RunSummary:
    start = time.perf_counter()
    landscape = make_landscape(landscape_name, dim, seed=seed)
    opt = hybrid.make(optimizer, bounds=landscape.bounds, seed=seed)
    run_config = RunConfig(
        budget=config.budget,
        batch_size=config.batch_size,
        n_jobs=1,
        seed=seed,
        out_dir=None,
        timeout_s=None,
        backend="sequential",
    )
    result = run(opt, landscape, run_config, progress=False)
    records = result.records
    first = next((r["index"] + 1 for r in records if r["success"]), None)
    successes = [r for r in records if r["success"]]
    best_record = max(successes, key=lambda r: r["reward"], default=None)
    best = best_record["reward"] / landscape.best_quality if best_record else 0.0
    in_best_region = (
        best_record is not None
        and int(landscape.region_index(np.asarray(best_record["x"], dtype=float))[0])
        == landscape.best_region
    )
    return RunSummary(
        optimizer,
        landscape_name,
        dim,
        seed,
        len(records),
        sum(not r["success"] for r in records),
        first,
        best,
        relative_quality(landscape, result.optimizer.recommend()),
        in_best_region,
        time.perf_counter() - start,
    )


def all_runs(config: LearningConfig) -> list[RunSummary]:
    """Every run, in a fixed order; independent runs are spread over ``config.n_jobs`` processes
    (each run is seeded on its own, so the results do not depend on n_jobs)."""
    import joblib

    tasks = [
        (opt, land, dim, config.seed + s)
        for opt in config.optimizers
        for land in config.landscapes
        for dim in config.dims
        for s in range(config.seeds)
    ]
    return joblib.Parallel(n_jobs=config.n_jobs)(
        joblib.delayed(learning_run)(*task, config) for task in tasks
    )


def summarise(runs: list[RunSummary]) -> dict:
    """{"first_success_median", "failure_share", "best_quality_median", ...} of a group of runs."""
    return {
        "first_success_median": censored_median([r.first_success for r in runs]),
        "failure_share": sum(r.failures for r in runs) / sum(r.trials for r in runs),
        "best_quality_median": float(np.median([r.best_quality for r in runs])),
        "recommendation_quality_median": float(np.median([r.recommendation_quality for r in runs])),
        "success_rate": sum(r.first_success is not None for r in runs) / len(runs),
        "best_region_runs": sum(r.best_region for r in runs),
        "runs": len(runs),
        "wall_s_per_run_median": float(np.median([r.wall_s for r in runs])),
    }


def group(runs: list[RunSummary], by_landscape: bool) -> dict:
    """{optimizer: {str(dim): summary}} or {landscape: {optimizer: {str(dim): summary}}}."""

    def table(subset):
        out: dict = {}
        for r in subset:
            out.setdefault(r.optimizer, {}).setdefault(str(r.dim), []).append(r)
        return {o: {d: summarise(rs) for d, rs in dims.items()} for o, dims in out.items()}

    if not by_landscape:
        return table(runs)
    names = dict.fromkeys(r.landscape for r in runs)
    return {name: table([r for r in runs if r.landscape == name]) for name in names}


def learning_benchmarks(config: LearningConfig) -> dict:
    runs = all_runs(config)
    return {
        "learning": group(runs, by_landscape=False),
        "learning_by_landscape": group(runs, by_landscape=True),
        "learning_runs": [r.__dict__ for r in runs],
    }


def plot_learning(learning: dict, config: LearningConfig, path: Path) -> Path:
    """Failure share, median trials to first success and median best quality against dim."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (
        ("failure_share", "failure share (failures / trials)"),
        ("first_success_median", "trials to first success (median)"),
        ("best_quality_median", "best quality / optimum (median)"),
    )
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6))
    for ax, (key, label) in zip(axes, panels):
        for opt, by_dim in learning.items():
            dims = [d for d in config.dims if str(d) in by_dim]
            values = [by_dim[str(d)][key] for d in dims]
            (line,) = ax.plot(
                dims, [np.nan if v is None else v for v in values], marker="o", label=opt
            )
            censored = [d for d, v in zip(dims, values) if v is None]
            if censored:  # median first success not within the budget: open marker on the line
                ax.plot(
                    censored,
                    [config.budget] * len(censored),
                    ls="none",
                    marker="o",
                    mfc="none",
                    color=line.get_color(),
                )
        if key == "first_success_median":
            ax.axhline(config.budget, color="grey", lw=0.8, ls="--")
            ax.text(
                config.dims[0],
                config.budget,
                " budget (open: none within it)",
                va="bottom",
                fontsize=7,
            )
        ax.set_xlabel("dimension")
        ax.set_ylabel(label)
        ax.set_xticks(config.dims)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"{', '.join(config.landscapes)}; {config.seeds} seeds, budget {config.budget}", fontsize=9
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
