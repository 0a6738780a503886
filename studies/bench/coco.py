"""COCO's bbob-constrained suite as success/failure problems (``--suite coco``).

Each evaluation of a COCO problem is one trial: success = every constraint g_i(x) <= 0, a
success's reward is -log10(1 + f(x) - f_opt) (higher is better, 0 at the optimum), a failure's
reward is -log10(1 + sum_i max(0, g_i(x))) (how close to feasible: the analogue of a robot's
survival time). The problems are those of the chosen dimensions and instances whose feasible
region is narrow: fewer than ``narrow_fraction`` of ``narrow_samples`` uniform samples in the box
are feasible; ``problems_per_dim`` of them (spread evenly over the functions) are run.

Opponents, all counted alike (every evaluated point is a trial, a failure is an infeasible
evaluation): every registered optimizer named in ``optimizers`` (through ``hybrid.make`` and the
project's runner, batches of ``batch_size``), and ``pycma_penalty``: pycma as a user would write
it for this problem, minimising f + 1e6 sum max(0, g) with box bounds, x0 uniform in the box,
sigma0 = 2 (a fifth of the box) and restarts from a new uniform x0 whenever pycma stops.

f_opt is not an attribute of a COCO problem: ``problem._best_parameter("print")`` writes x_opt to
a file in the working directory, so it is read in a temporary folder and f_opt = f(x_opt).

Per run: first success (1-based; censored at budget + 1), failure share, best log10(f - f_opt)
over the feasible evaluations (floored at -8, i.e. COCO's final target 1e-8; None without a
success). Summaries per (optimizer, dim): median first success, mean failure share, median best
log10(f - f_opt) of the runs with a success, and the runs with no success.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

import checks
import hybrid
from hybrid import Outcome
from studies.lib.common import censored_median

BASELINE = "pycma_penalty"
SUITE_NAME = "bbob-constrained"
PENALTY = 1e6
LOG_FLOOR = -8.0  # COCO's final target f - f_opt = 1e-8
DEFAULT_COCO_OPTIMIZERS = ("hybrid", "cmaes", "qarl", "random", BASELINE)


def default_coco_optimizers() -> tuple[str, ...]:
    """The built-ins, pycma with a penalty (the baseline a user would write) and every
    installed peer."""
    return DEFAULT_COCO_OPTIMIZERS + tuple(hybrid.peers.installed())


def coco_available() -> bool:
    try:
        import cocoex  # noqa: F401
    except ImportError:
        return False
    return True


def _positive_int(name, value) -> None:
    checks.integer(f"CocoConfig.{name}", value, 1)


@dataclass(frozen=True)
class CocoConfig:
    """The COCO benchmark's settings.

    dims              problem dimensions (bbob-constrained has 2, 3, 5, 10, 20, 40)
    instances         COCO instance ids
    problems_per_dim  narrow problems run per dimension, spread evenly over the functions
    narrow_fraction   a problem is narrow when fewer than this share of the samples is feasible
    narrow_samples    uniform samples per problem for that test
    optimizers        registered optimizer names and/or "pycma_penalty"
    seeds, budget, batch_size, seed, n_jobs   as in the learning suite
    """

    dims: tuple[int, ...] = (2, 3, 5, 10)
    instances: tuple[int, ...] = (2, 3, 4, 5, 6)
    problems_per_dim: int = 15
    narrow_fraction: float = 0.05
    narrow_samples: int = 10_000
    optimizers: tuple[str, ...] = DEFAULT_COCO_OPTIMIZERS
    seeds: int = 3
    budget: int = 300
    batch_size: int = 8
    seed: int = 0
    n_jobs: int = -1

    def __post_init__(self):
        for name in ("dims", "instances", "optimizers"):
            values = tuple(getattr(self, name))
            if not values:
                raise ValueError(f"CocoConfig.{name}: expected at least one value, got {values!r}")
            object.__setattr__(self, name, values)
        for d in self.dims:
            if d not in (2, 3, 5, 10, 20, 40):
                raise ValueError(
                    f"CocoConfig.dims: {d!r} is not a bbob-constrained dimension "
                    "(2, 3, 5, 10, 20, 40)"
                )
        for i in self.instances:
            if isinstance(i, bool) or not isinstance(i, int) or not 1 <= i <= 15:
                raise ValueError(f"CocoConfig.instances: {i!r} is not a COCO instance (1-15)")
        valid = set(hybrid.available()) | {BASELINE}
        for o in self.optimizers:
            if o not in valid:
                raise ValueError(
                    f"CocoConfig.optimizers: unknown name {o!r}; valid: {', '.join(sorted(valid))}"
                )
        for name in ("problems_per_dim", "narrow_samples", "seeds", "budget", "batch_size"):
            _positive_int(name, getattr(self, name))
        if not 0.0 < self.narrow_fraction <= 1.0:
            raise ValueError(
                f"CocoConfig.narrow_fraction={self.narrow_fraction!r}: expected a number in (0, 1]"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"CocoConfig.seed={self.seed!r}: expected an int >= 0")
        if not (self.n_jobs == -1 or (isinstance(self.n_jobs, int) and self.n_jobs >= 1)):
            raise ValueError(f"CocoConfig.n_jobs={self.n_jobs!r}: expected -1 or an int >= 1")

    @classmethod
    def full(cls, **changes) -> "CocoConfig":
        return cls(**changes)

    @classmethod
    def quick(cls, **changes) -> "CocoConfig":
        base = dict(
            dims=(2, 3), instances=(2,), problems_per_dim=2, seeds=1, budget=40, narrow_samples=2000
        )
        return cls(**{**base, **changes})


def _suite(dims, instances):
    import cocoex

    return cocoex.Suite(
        SUITE_NAME,
        f"instances: {','.join(str(i) for i in instances)}",
        f"dimensions: {','.join(str(d) for d in dims)}",
    )


@lru_cache(maxsize=None)
def _problem(problem_id: str):
    """A COCO problem by its id (cached per process: cocoex problems cannot be pickled)."""
    import cocoex

    parts = {p[0]: int(p[1:]) for p in problem_id.split("_")[1:]}  # f001, i02, d03
    suite = cocoex.Suite(
        SUITE_NAME,
        f"instances: {parts['i']}",
        f"dimensions: {parts['d']} function_indices: {parts['f']}",
    )
    return suite.get_problem(problem_id)


def best_value(problem) -> float:
    """f_opt = f(x_opt), x_opt read from the file COCO writes in a temporary folder."""
    here = os.getcwd()
    with tempfile.TemporaryDirectory() as folder:
        os.chdir(folder)
        try:
            problem._best_parameter("print")
            x_opt = np.atleast_1d(np.loadtxt("._bbob_problem_best_parameter.txt"))
        finally:
            os.chdir(here)
    return float(problem(x_opt))


def feasible_fraction(problem, samples: int, seed: int = 0) -> float:
    rng = np.random.default_rng([seed, problem.index])
    X = rng.uniform(problem.lower_bounds, problem.upper_bounds, (samples, problem.dimension))
    return float(np.mean([np.all(np.asarray(problem.constraint(x)) <= 0.0) for x in X]))


@dataclass(frozen=True)
class CocoTrial:
    """One COCO problem as a picklable trial ``trial(x, seed) -> Outcome``."""

    problem_id: str
    f_opt: float

    def __call__(self, x, seed: int = 0) -> Outcome:
        problem = _problem(self.problem_id)
        x = np.asarray(x, dtype=float)
        g = np.asarray(problem.constraint(x), dtype=float)
        violation = float(np.sum(np.maximum(0.0, g)))
        if violation > 0.0:
            return Outcome(False, -math.log10(1.0 + violation), {"violation": violation})
        gap = max(0.0, float(problem(x)) - self.f_opt)
        return Outcome(True, -math.log10(1.0 + gap), {"f_gap": gap})


def narrow_problems(config: CocoConfig) -> list[CocoTrial]:
    """The narrow problems of the configured dims and instances, ``problems_per_dim`` per dim."""
    chosen: list[CocoTrial] = []
    for dim in config.dims:
        suite = _suite((dim,), config.instances)
        narrow = [
            p.id
            for p in suite
            if feasible_fraction(p, config.narrow_samples) < config.narrow_fraction
        ]
        if not narrow:
            continue
        picks = np.unique(np.linspace(0, len(narrow) - 1, config.problems_per_dim).round())
        for k in picks.astype(int):
            chosen.append(CocoTrial(narrow[k], best_value(_problem(narrow[k]))))
    return chosen


@dataclass(frozen=True)
class CocoRun:
    optimizer: str
    problem: str
    dim: int
    seed: int
    trials: int
    failures: int
    first_success: int | None
    best_log10_gap: float | None
    wall_s: float = field(default=0.0, compare=False)


def _log_gap(reward: float) -> float:
    """log10(f - f_opt) from a success reward -log10(1 + f - f_opt), floored at 1e-8."""
    gap = 10.0 ** (-reward) - 1.0
    return max(LOG_FLOOR, math.log10(gap)) if gap > 0 else LOG_FLOOR


def _summarise_outcomes(optimizer, trial, dim, seed, outcomes, start) -> CocoRun:
    first = next((i + 1 for i, o in enumerate(outcomes) if o.success), None)
    rewards = [o.reward for o in outcomes if o.success]
    best = _log_gap(max(rewards)) if rewards else None
    return CocoRun(
        optimizer,
        trial.problem_id,
        dim,
        seed,
        len(outcomes),
        sum(not o.success for o in outcomes),
        first,
        best,
        time.perf_counter() - start,
    )


def pycma_penalty_outcomes(trial: CocoTrial, budget: int, seed: int) -> list[Outcome]:
    """pycma on f + 1e6 sum max(0, g), box bounds, uniform x0, sigma0 = 2, restarts."""
    import cma

    problem = _problem(trial.problem_id)
    lo, hi = problem.lower_bounds, problem.upper_bounds
    rng = np.random.default_rng([seed, 0xC0C0])
    outcomes: list[Outcome] = []
    while len(outcomes) < budget:
        es = cma.CMAEvolutionStrategy(
            rng.uniform(lo, hi),
            2.0,
            {
                "bounds": [list(lo), list(hi)],
                "verbose": -9,
                "seed": int(rng.integers(1, 2**31)),
                "verb_log": 0,
            },
        )
        while not es.stop() and len(outcomes) < budget:
            X = es.ask()[: budget - len(outcomes)]
            costs = []
            for x in X:
                outcome = trial(x)
                outcomes.append(outcome)
                violation = outcome.metrics.get("violation", 0.0)
                costs.append(float(problem(x)) + PENALTY * violation)
            if len(X) < es.popsize:
                break
            es.tell(X, costs)
    return outcomes


def registered_outcomes(
    name: str, trial: CocoTrial, budget: int, batch_size: int, seed: int
) -> list[Outcome]:
    from hybrid.runner import RunConfig, run

    problem = _problem(trial.problem_id)
    bounds = list(zip(problem.lower_bounds, problem.upper_bounds))
    optimizer = hybrid.make(name, bounds=bounds, seed=seed)
    config = RunConfig(
        budget=budget,
        batch_size=batch_size,
        n_jobs=1,
        seed=seed,
        out_dir=None,
        timeout_s=None,
        backend="sequential",
    )
    records = run(optimizer, trial, config, progress=False).records
    return [Outcome(r["success"], r["reward"]) for r in records]


def coco_run(name: str, trial: CocoTrial, dim: int, seed: int, config: CocoConfig) -> CocoRun:
    start = time.perf_counter()
    if name == BASELINE:
        outcomes = pycma_penalty_outcomes(trial, config.budget, seed)
    else:
        outcomes = registered_outcomes(name, trial, config.budget, config.batch_size, seed)
    return _summarise_outcomes(name, trial, dim, seed, outcomes, start)


def coco_benchmarks(config: CocoConfig) -> dict:
    import joblib

    problems = narrow_problems(config)
    tasks = [
        (name, trial, _problem(trial.problem_id).dimension, config.seed + s)
        for name in config.optimizers
        for trial in problems
        for s in range(config.seeds)
    ]
    runs = joblib.Parallel(n_jobs=config.n_jobs)(
        joblib.delayed(coco_run)(name, trial, dim, seed, config) for name, trial, dim, seed in tasks
    )
    return {
        "coco": summarise_coco(runs),
        "coco_problems": [t.problem_id for t in problems],
        "coco_runs": [r.__dict__ for r in runs],
    }


def summarise_coco(runs: list[CocoRun]) -> dict:
    """{optimizer: {str(dim): {first_success_median, failure_share, best_log10_gap_median,
    no_success_runs, runs}}}."""
    out: dict = {}
    for r in runs:
        out.setdefault(r.optimizer, {}).setdefault(str(r.dim), []).append(r)
    table: dict = {}
    for name, by_dim in out.items():
        table[name] = {}
        for dim, rs in sorted(by_dim.items(), key=lambda kv: int(kv[0])):
            median_first = censored_median([r.first_success for r in rs])
            gaps = [r.best_log10_gap for r in rs if r.best_log10_gap is not None]
            table[name][dim] = {
                "first_success_median": median_first,
                "failure_share": float(np.mean([r.failures / r.trials for r in rs])),
                "best_log10_gap_median": float(np.median(gaps)) if gaps else None,
                "no_success_runs": sum(r.first_success is None for r in rs),
                "runs": len(rs),
            }
    return table


def render_coco(table: dict) -> str:
    lines = [
        "COCO bbob-constrained, narrow problems (feasible = success): median first success "
        "| mean failure share | median best log10(f - f_opt) | runs without success",
        f"{'optimizer':>16} {'dim':>4} {'first':>7} {'fail':>6} {'best':>7} {'none':>9}",
    ]
    for name, by_dim in table.items():
        for dim, s in by_dim.items():
            first = (
                "none" if s["first_success_median"] is None else f"{s['first_success_median']:g}"
            )
            best = (
                "-" if s["best_log10_gap_median"] is None else f"{s['best_log10_gap_median']:.2f}"
            )
            lines.append(
                f"{name:>16} {dim:>4} {first:>7} {s['failure_share']:6.3f} {best:>7} "
                f"{s['no_success_runs']:>4}/{s['runs']}"
            )
    return "\n".join(lines)


def plot_coco(table: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (
        ("failure_share", "failure share"),
        ("first_success_median", "first success"),
        ("best_log10_gap_median", "best log10(f - f_opt)"),
    )
    fig, axes = plt.subplots(1, 3, figsize=(12.6, 3.6))
    for ax, (key, label) in zip(axes, panels):
        for name, by_dim in table.items():
            dims = sorted(int(d) for d in by_dim)
            values = [by_dim[str(d)][key] for d in dims]
            ax.plot(dims, [np.nan if v is None else v for v in values], marker="o", label=name)
        ax.set_xlabel("dimension")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("COCO bbob-constrained, narrow problems", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
