"""The settings of ``python -m studies.bench``: one frozen, validated dataclass per suite.

``SpeedConfig.full()`` / ``.quick()`` and ``LearningConfig.full()`` / ``.quick()`` are the two
presets of the command line: the full suites are sized to finish in under 10 minutes on 2 cores,
the quick ones (for CI) in well under a minute.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import checks

SUITES = ("speed", "learning", "all", "coco")

DEFAULT_ROBOTS = ("nao", "compliant")
DEFAULT_OPTIMIZERS = ("hybrid", "qarl", "cmaes", "random")


def default_optimizers() -> tuple[str, ...]:
    """The built-ins above, then every installed peer (``hybrid.peers``: optuna_tpe,
    optuna_cmaes, nevergrad once ``pip install "hybrid-qarl[peers]"``)."""
    import hybrid

    return DEFAULT_OPTIMIZERS + tuple(hybrid.peers.installed())


DEFAULT_LANDSCAPES = ("ball", "band", "ellipsoid", "islands")
DEFAULT_DIMS = (2, 3, 5, 10)


def _positive_int(owner: str, name: str, value) -> None:
    checks.integer(f"{owner}.{name}", value, 1)


def _non_negative_int(owner: str, name: str, value) -> None:
    checks.integer(f"{owner}.{name}", value, 0)


def _positive_float(owner: str, name: str, value) -> None:
    checks.positive(f"{owner}.{name}", value)


def _positive_ints(owner: str, name: str, values) -> tuple[int, ...]:
    values = tuple(values)
    if not values:
        raise ValueError(f"{owner}.{name}: expected at least one value, got {values!r}")
    for i, v in enumerate(values):
        _positive_int(owner, f"{name}[{i}]", v)
    return values


def _names(owner: str, name: str, values, valid) -> tuple[str, ...]:
    values = tuple(values)
    if not values:
        raise ValueError(f"{owner}.{name}: expected at least one name; valid: {', '.join(valid)}")
    for v in values:
        if v not in valid:
            raise ValueError(f"{owner}.{name}: unknown name {v!r}; valid: {', '.join(valid)}")
    if len(set(values)) != len(values):
        raise ValueError(f"{owner}.{name}: duplicate names in {values!r}")
    return values


def valid_robots() -> tuple[str, ...]:
    from robots.registry import ROBOTS

    return tuple(sorted(ROBOTS))


@dataclass(frozen=True)
class SpeedConfig:
    """Simulation and runtime benchmarks (``--suite speed``).

    robots            robots measured (robots.ROBOTS names)
    gait_draws        uniform parameter draws probed; the longest-surviving one is benchmarked
    probe_duration_s  length of each probe trial
    repeats           each judged figure (full trial / bare stepping, parallel efficiency) is
                      measured this many times: the median is judged, the spread (min-max)
                      printed; bare stepping and the full trial run in interleaved rounds
    physics_steps     bare stepping steps per round and hold mode
    trial_duration_s  length of each benchmarked trial (it may end earlier by a fall)
    trial_min_steps   trials are repeated within a round until this many steps are simulated
    cpg_steps         CPG network steps timed per robot
    parallel_trials   trials timed through the runner on one core and on all cores
    parallel_trial_wall_s  aimed wall time of one trial of the parallel benchmark
    decision_candidates    candidates screened by the reference decision measurement
                      (125 neurons, dim 3)
    scaling_candidates     candidates per row of the map-size and dimension scaling
    decision_repeats  repeats of each decision / SOM timing (the median is reported)
    map_sides         cubic map sides for the map-size scaling (3 -> 27 ... 10 -> 1000 neurons)
    decision_dims     dimensions for the dimension scaling (against a 5 x 5 x 5 map)
    som_updates       single-vector SOM updates timed per map size
    chain_links       revolute-chain lengths for the steps/s-against-joints scaling
    chain_steps       steps per chain measurement
    seed              seed of the gait draws, candidates and maps
    """

    robots: tuple[str, ...] = DEFAULT_ROBOTS
    gait_draws: int = 8
    probe_duration_s: float = 5.0
    repeats: int = 3
    physics_steps: int = 2000
    trial_duration_s: float = 8.0
    trial_min_steps: int = 2000
    cpg_steps: int = 3000
    parallel_trials: int = 8
    parallel_trial_wall_s: float = 0.5
    decision_candidates: int = 1_000_000
    scaling_candidates: int = 200_000
    decision_repeats: int = 3
    map_sides: tuple[int, ...] = (3, 5, 7, 10)
    decision_dims: tuple[int, ...] = DEFAULT_DIMS
    som_updates: int = 2000
    chain_links: tuple[int, ...] = (4, 8, 12, 24)
    chain_steps: int = 2000
    seed: int = 0

    def __post_init__(self):
        owner = "SpeedConfig"
        object.__setattr__(self, "robots", _names(owner, "robots", self.robots, valid_robots()))
        for name in (
            "gait_draws",
            "repeats",
            "physics_steps",
            "trial_min_steps",
            "cpg_steps",
            "parallel_trials",
            "decision_candidates",
            "scaling_candidates",
            "decision_repeats",
            "som_updates",
            "chain_steps",
        ):
            _positive_int(owner, name, getattr(self, name))
        for name in ("probe_duration_s", "trial_duration_s", "parallel_trial_wall_s"):
            _positive_float(owner, name, getattr(self, name))
        for name in ("map_sides", "decision_dims", "chain_links"):
            object.__setattr__(self, name, _positive_ints(owner, name, getattr(self, name)))
        _non_negative_int(owner, "seed", self.seed)

    @classmethod
    def full(cls, **changes) -> "SpeedConfig":
        return replace(cls(), **changes)

    @classmethod
    def quick(cls, **changes) -> "SpeedConfig":
        quick = cls(
            gait_draws=2,
            probe_duration_s=1.0,
            repeats=2,
            physics_steps=300,
            trial_duration_s=1.0,
            trial_min_steps=200,
            cpg_steps=300,
            parallel_trials=2,
            parallel_trial_wall_s=0.1,
            decision_candidates=20_000,
            scaling_candidates=5_000,
            decision_repeats=2,
            map_sides=(3, 5),
            decision_dims=(2, 3),
            som_updates=200,
            chain_links=(4, 8),
            chain_steps=200,
        )
        return replace(quick, **changes)


@dataclass(frozen=True)
class LearningConfig:
    """Learning-efficiency benchmarks on the toy landscapes (``--suite learning``).

    ``optimizers`` defaults to the built-ins and the installed peers. Every optimizer x
    landscape x dim x seed is one run of ``budget`` trials through the
    project's runner (backend "sequential", batches of ``batch_size``); run ``s`` uses seed
    ``seed + s`` for the optimizer, the run and the landscape's placement. ``n_jobs`` processes
    share the runs (-1 = all cores); the results do not depend on it.
    """

    optimizers: tuple[str, ...] = field(default_factory=default_optimizers)
    landscapes: tuple[str, ...] = DEFAULT_LANDSCAPES
    dims: tuple[int, ...] = DEFAULT_DIMS
    seeds: int = 10
    budget: int = 300
    batch_size: int = 8
    seed: int = 0
    n_jobs: int = 1

    def __post_init__(self):
        import hybrid
        from hybrid.landscapes import LANDSCAPES, MAX_DIM, MIN_DIM

        owner = "LearningConfig"
        object.__setattr__(
            self, "optimizers", _names(owner, "optimizers", self.optimizers, hybrid.available())
        )
        object.__setattr__(
            self, "landscapes", _names(owner, "landscapes", self.landscapes, sorted(LANDSCAPES))
        )
        dims = _positive_ints(owner, "dims", self.dims)
        for d in dims:
            if not MIN_DIM <= d <= MAX_DIM:
                raise ValueError(f"{owner}.dims: dim {d!r} outside [{MIN_DIM}, {MAX_DIM}]")
        object.__setattr__(self, "dims", dims)
        for name in ("seeds", "budget", "batch_size"):
            _positive_int(owner, name, getattr(self, name))
        _non_negative_int(owner, "seed", self.seed)
        if (
            isinstance(self.n_jobs, bool)
            or not isinstance(self.n_jobs, int)
            or not (self.n_jobs == -1 or self.n_jobs >= 1)
        ):
            raise ValueError(
                f"{owner}.n_jobs={self.n_jobs!r}: expected -1 (all cores) or an int >= 1"
            )

    @classmethod
    def full(cls, **changes) -> "LearningConfig":
        return replace(cls(), **changes)

    @classmethod
    def quick(cls, **changes) -> "LearningConfig":
        return replace(cls(landscapes=("band",), dims=(2, 3), seeds=2, budget=48), **changes)
