"""TrialSpec, Perturbations and TrialResult: the validated inputs and the JSON-able output of a trial."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import checks
from cpg.spaces import SPACES as CPG_SPACES
from robots.terrain import Terrain, make_terrain

SPACES = tuple(CPG_SPACES)  # the cpg parameter spaces' names
SPACE_DIMS = {name: space.dim for name, space in CPG_SPACES.items()}


MIN_DT_S = 1e-4  # the shortest physics step a trial takes (a 20 s trial: 200 000 steps)
MAX_DURATION_S = 3600.0  # the longest trial
MAX_TARGET_M = 1000.0  # the farthest target


@dataclass(frozen=True)
class Perturbations:
    """The re-runs of a robust trial; success only if the nominal run and all of these succeed.

    The default set, run in this order (cheap and likely failures first):

    - ``friction_scales``: ground friction x0.8 and x1.2;
    - ``n_jitter`` (2) parameter vectors jittered by a Gaussian of std ``jitter_sigma`` (0.005)
      in normalised units, clipped to [0, 1];
    - ``n_init_noise`` (2) starts with Gaussian joint noise of std ``init_noise_rad`` (0.01 rad)
      on the initial posture;
    - ``push_mps`` (0.1): a lateral (+y) push on the torso that changes the whole robot's speed by
      0.1 m/s over 0.1 s (a force of mass x 1 m/s^2), at ``push_at`` (0.25) of the trial duration
      (a pushed run goes on past the target until 5 s after the push: ``TrialSpec.push_mps``);
    - ``dts``: other physics steps (1/1000 s: half the compliant robot's 1/500, a quarter of the
      NAO's 1/240);
    - ``slopes_deg`` (none by default): the ground tilted by each angle (``Terrain.tilted``);
    - ``torso_mass_scales`` (none by default): the torso's mass times each (a payload or a
      lighter torso; ``TrialSpec.torso_mass_scale``);
    - ``walk_factor`` (3): a walk of 3x the trial duration that must not stop at the target and
      must stay up, in the lane, to its end (``settle_s`` = its duration).

    Random draws are seeded by the trial seed. ``stop_at_failure``: stop at the first failing
    run (the nominal one included), as a robust study does to save simulations; the report then
    lists only the runs made. 0 / empty / None switches a kind off.
    """

    jitter_sigma: float = 0.005
    n_jitter: int = 2
    dts: tuple[float, ...] = (1.0 / 1000.0,)
    friction_scales: tuple[float, ...] = (0.8, 1.2)
    init_noise_rad: float = 0.01
    n_init_noise: int = 2
    push_mps: float = 0.1
    push_at: float = 0.25
    slopes_deg: tuple[float, ...] = ()
    torso_mass_scales: tuple[float, ...] = ()
    walk_factor: float | None = 3.0
    stop_at_failure: bool = False

    def __post_init__(self) -> None:
        if not (isinstance(self.jitter_sigma, (int, float)) and 0 <= self.jitter_sigma <= 0.5):
            raise ValueError(f"jitter_sigma must be in [0, 0.5], got {self.jitter_sigma!r}")
        for name in ("n_jitter", "n_init_noise"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be an int >= 0, got {value!r}")
        for name, low, high in (
            ("dts", MIN_DT_S, 0.02),
            ("friction_scales", 0.0, 10.0),
            ("slopes_deg", -20.0, 20.0),
            ("torso_mass_scales", 0.0, 10.0),
        ):
            values = checks.numbers_tuple(
                f"Perturbations.{name}", getattr(self, name), low, high, low_open=low == 0.0
            )
            object.__setattr__(self, name, values)
        if not (isinstance(self.init_noise_rad, (int, float)) and 0 <= self.init_noise_rad <= 0.2):
            raise ValueError(f"init_noise_rad must be in [0, 0.2], got {self.init_noise_rad!r}")
        if (
            isinstance(self.push_mps, bool)
            or not isinstance(self.push_mps, (int, float))
            or not -5.0 <= self.push_mps <= 5.0
        ):
            raise ValueError(f"push_mps must be a number in [-5, 5] m/s, got {self.push_mps!r}")
        if not (isinstance(self.push_at, (int, float)) and 0 <= self.push_at < 1):
            raise ValueError(
                f"push_at must be a fraction of the duration in [0, 1), got {self.push_at!r}"
            )
        if self.walk_factor is not None:
            checks.positive("walk_factor", self.walk_factor, 100.0)
        if not isinstance(self.stop_at_failure, bool):
            raise ValueError(f"stop_at_failure must be True or False, got {self.stop_at_failure!r}")

    def count(self) -> int:
        """The number of perturbed runs (the nominal run not included)."""
        return (
            len(self.friction_scales)
            + self.n_jitter
            + (self.n_init_noise if self.init_noise_rad > 0 else 0)
            + (1 if self.push_mps else 0)
            + len(self.dts)
            + len(self.slopes_deg)
            + len(self.torso_mass_scales)
            + (1 if self.walk_factor else 0)
        )


@dataclass(frozen=True)
class TrialSpec:
    """One trial.  ``params`` are normalised to [0, 1] in the chosen CPG parameter space.

    lane_m is the half-width of the lateral lane (|y| <= lane_m); friction None = the terrain's;
    dt None = the robot's default; seed drives the robust jitter draws and the optional initial
    joint noise (``init_noise_rad``); the nominal run is deterministic.  ``startup_ramp_s``: the walk
    starts from standing, the CPG output blended in linearly from the stance over startup_ramp_s seconds
    (the seeds do not say how a trial starts; 0 = the CPG's output from the first step).
    ``stop_at_target`` (default): the trial ends at the finish line, as the paper's (T in eq. 11),
    so a success's ``survival_s`` equals its ``time_to_target_s``; False runs on to ``duration_s``
    (a later fall is then reported in ``fell`` but does not undo the success).
    ``settle_s``: the robot must still be up and in the lane this long after crossing the finish
    line (or until ``duration_s``), so a lunge that crosses the line while falling is a failure,
    not a success; 0 = the line alone decides (the paper's finish line, §IV-B); settle_s >=
    duration_s = no fall within the trial time (the Atlas study's default).
    """

    robot: str = "nao"
    terrain: "str | Terrain" = "flat"
    params: tuple[float, ...] = (0.5, 0.5, 0.5)
    space: str = "paper"
    duration_s: float = 20.0
    target_m: float = 1.5
    lane_m: float = 0.5
    seed: int = 0
    friction: float | None = None
    dt: float | None = None
    robust: Perturbations | None = None
    record: bool = False
    render: str | None = None
    animate: str | None = None  # an animated GIF of the walk, camera following the torso
    stop_at_target: bool = True
    init_noise_rad: float = 0.0
    startup_ramp_s: float = 1.0  # the CPG's swing is blended in from the stance over this time
    settle_s: float = 1.0  # still standing this long after the finish line
    push_mps: float = 0.0  # lateral (+y) push on the torso: velocity change of the whole
    push_at_s: float = 5.0  # robot's mass, applied over 0.1 s from push_at_s (0 = none); a
    # pushed trial runs on past the target until robots.trial.PUSH_RECOVERY_S (5 s) after the
    # push and succeeds only if up and in the lane until then (or to duration_s)
    # the torso (root link) mass and inertia times this: a payload (> 1) or a lighter torso;
    # the energy and the efficiency still use the robot's nominal mass (a push's force is the
    # whole robot's mass as loaded times its velocity change)
    torso_mass_scale: float = 1.0

    def __post_init__(self) -> None:
        from robots.registry import ROBOTS

        if self.robot not in ROBOTS:
            raise ValueError(f"unknown robot {self.robot!r}; valid robots: {sorted(ROBOTS)}")
        make_terrain(self.terrain)  # raises with the valid names
        if self.space not in SPACES:
            raise ValueError(f"unknown space {self.space!r}; valid spaces: {list(SPACES)}")
        object.__setattr__(self, "params", validate_params(self.params, SPACE_DIMS[self.space]))
        checks.positive("duration_s", self.duration_s, MAX_DURATION_S)
        checks.positive("target_m", self.target_m, MAX_TARGET_M)
        checks.positive("lane_m", self.lane_m, 1000.0)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an int >= 0, got {self.seed!r}")
        if self.friction is not None:
            checks.positive("friction", self.friction, 10.0)
        if self.dt is not None:
            checks.number("dt", self.dt, MIN_DT_S, 0.02)
        if self.robust is not None and not isinstance(self.robust, Perturbations):
            raise ValueError(f"robust must be None or a Perturbations, got {self.robust!r}")
        checks.number("startup_ramp_s", self.startup_ramp_s, 0.0, 60.0)
        checks.number("settle_s", self.settle_s, 0.0, 3600.0)
        checks.number("push_mps", self.push_mps, -5.0, 5.0)
        checks.number("push_at_s", self.push_at_s, 0.0, 3600.0)
        if self.push_mps and self.push_at_s >= self.duration_s:
            raise ValueError(
                f"push_at_s={self.push_at_s!r}: the push would come at or after the trial's end "
                f"(duration_s={self.duration_s!r}) and never happen; expected a time before it"
            )
        checks.positive("torso_mass_scale", self.torso_mass_scale, 10.0)
        if not (isinstance(self.init_noise_rad, (int, float)) and 0 <= self.init_noise_rad <= 0.2):
            raise ValueError(f"init_noise_rad must be in [0, 0.2], got {self.init_noise_rad!r}")

    def resolved_terrain(self) -> Terrain:
        return make_terrain(self.terrain)


def validate_params(params: Any, dim: int) -> tuple[float, ...]:
    """A tuple of ``dim`` finite floats in [0, 1], or ValueError naming the bad value."""
    try:
        values = tuple(float(v) for v in params)
    except (TypeError, ValueError):
        raise ValueError(
            f"params must be a sequence of {dim} numbers in [0, 1], got {params!r}"
        ) from None
    if len(values) != dim:
        raise ValueError(
            f"params must have {dim} values for this space, got {len(values)}: {values}"
        )
    for i, v in enumerate(values):
        if not math.isfinite(v) or not 0.0 <= v <= 1.0:
            raise ValueError(f"params[{i}] = {v!r} is outside the normalised box [0, 1]")
    return values


@dataclass(frozen=True)
class TrialResult:
    """What happened.  ``time_to_target_s`` is None unless the target was reached.

    Energy and efficiency (paper eqs. 10-13) cover the trial from its start to the finish line
    (T in eq. 11) when reached, else to the end of the trial; v_a = distance / that time.
    """

    success: bool
    fell: bool
    fall_reason: str  # "" | "torso_height" | "tilt" | "contact:<link>" | "unstable"
    failure_reason: str  # "" | "fell" | "unstable" | "left_lane" | "short"
    survival_s: float
    distance_m: float  # along the surface in the walking direction (+x)
    time_to_target_s: float | None
    speed_mps: float
    lateral_m: float  # final y offset from the start (+ left)
    max_lateral_m: float
    heading_rad: float  # final yaw change (+ left turn)
    energy_J: float  # E_e, eqs. (10)-(11)
    kinetic_J: float  # E_k, eq. (12)
    efficiency: float  # eta, eq. (13)
    robot: str
    terrain: str
    params: tuple[float, ...]
    space: str
    seed: int
    dt: float
    steps: int
    wall_s: float  # the simulation loop's wall time
    steps_per_s: float  # steps / wall_s
    cpu_s: float  # the loop's CPU time in this process (robust to other load)
    robust_success: bool | None = None
    robust_passed: int | None = None
    robust_total: int | None = None
    robust_runs: tuple[dict, ...] | None = None
    trace: dict | None = field(default=None, repr=False)
    # the walk's strides from foot touch-downs and the steadiness judgement (robots.strides)
    n_strides: int = 0
    stride_times_s: tuple[float, ...] = field(default=(), repr=False)
    stride_lengths_m: tuple[float, ...] = field(default=(), repr=False)
    stride_feet: tuple[int, ...] = field(default=(), repr=False)  # 0 left, 1 right
    stride_end_s: tuple[float, ...] = field(default=(), repr=False)
    stride_time_cv: float | None = None  # over the last robots.strides.STEADY_STRIDES
    stride_length_cv: float | None = None
    stride_time_mean_s: float | None = None
    stride_length_mean_m: float | None = None
    stride_alternation: float | None = None  # share of those strides the other foot split
    stance_slip_share: float | None = None  # of the feet's travel, the share made while loaded
    steady: bool = False
    simulations: int = 1  # simulations run for this result (1 + robust re-runs)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["params"] = list(self.params)
        if self.robust_runs is not None:
            d["robust_runs"] = [dict(r) for r in self.robust_runs]
        return d
