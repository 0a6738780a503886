"""Robot trials as the runner sees them: ``trial(x, seed) -> hybrid.Outcome``.

This is the one place where the robot side (``robots.run_trial``) meets the learner side
(``hybrid.Outcome``). The policy, as in the Atlas report §3.5.1.2:

- a failure's reward is its survival time in seconds (how long it stayed up), chosen by name
  (``FAILURE_REWARDS``): ``"survival"`` is the report's; ``"survival_progress"`` (a documented
  departure) adds, for a failure that stayed up for the whole trial without reaching the
  target, its progress towards the target (distance / target, in [0, 1], i.e. at most one
  second's worth).  Survival time still dominates, so a lunge that falls early gains nothing
  (the report's reason to leave distance out), but among robots that stood or stepped for the
  whole trial one that walked 2 m ranks above one that stood still; with survival alone all of
  them tie at the trial's duration and standing still is as good as walking.
- a success's reward is its quality, chosen by name (``QUALITIES``).
- a robust trial (``spec.robust``, a study's ``--robust``) whose nominal run succeeded but a
  perturbed run failed is a failure rewarded above every nominal failure: its nominal reward as
  a failure, plus 1, plus the share of perturbed runs it held (``robust_failure_bonus``).
  Without it a walk that holds 9 of 10 runs ranks below a robot that stood for the whole trial
  and stepped 2 m (the survival-progress reward), and the learner walks away from the region.
  A documented departure (the seeds have no robust trials).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from hybrid import Outcome
from robots.registry import make_robot
from robots.spec import TrialResult, TrialSpec
from robots.trial import run_trial

GRAVITY = 9.81


def _cost_of_transport(res: TrialResult, mass_kg: float) -> float:
    """Electrical cost of transport E_e / (m g d): dimensionless energy per metre and newton."""
    return res.energy_J / (mass_kg * GRAVITY * max(res.distance_m, 1e-9))


def quality_speed(res: TrialResult, mass_kg: float) -> float:
    return res.speed_mps


def quality_efficiency(res: TrialResult, mass_kg: float) -> float:
    """The paper's walking efficiency eta = E_k / E_e (eq. 13)."""
    return res.efficiency


def quality_speed_energy(res: TrialResult, mass_kg: float) -> float:
    """The report's success reward "speed ... with an energy term": v_a / (1 + CoT).

    Monotone in speed and decreasing in the electrical cost of transport, so a faster walk
    wins unless it pays for its speed with disproportionate energy.
    """
    return res.speed_mps / (1.0 + _cost_of_transport(res, mass_kg))


QUALITIES: dict[str, Callable[[TrialResult, float], float]] = {
    "speed": quality_speed,
    "efficiency": quality_efficiency,
    "speed_energy": quality_speed_energy,
}


def failure_survival(res: TrialResult, target_m: float) -> float:
    """The report's failure reward: seconds the robot stayed up."""
    return res.survival_s


def failure_survival_progress(res: TrialResult, target_m: float) -> float:
    """Survival time, plus progress towards the target for a robot up for the whole trial."""
    bonus = 0.0
    if res.failure_reason == "short":
        bonus = min(1.0, max(0.0, res.distance_m) / target_m)
    return res.survival_s + bonus


FAILURE_REWARDS: dict[str, Callable[[TrialResult, float], float]] = {
    "survival": failure_survival,
    "survival_progress": failure_survival_progress,
}

# Keys of TrialResult copied into the trial log as metrics.
METRIC_KEYS = (
    "success",
    "fell",
    "fall_reason",
    "failure_reason",
    "survival_s",
    "distance_m",
    "time_to_target_s",
    "speed_mps",
    "lateral_m",
    "max_lateral_m",
    "heading_rad",
    "energy_J",
    "kinetic_J",
    "efficiency",
    "steps",
    "wall_s",
    "cpu_s",
    "robust_success",
    "robust_passed",
    "robust_total",
    "simulations",
    "n_strides",
    "steady",
)


def robust_failure_bonus(res: TrialResult, spec: TrialSpec) -> float:
    """1 + the share of perturbed runs held, for a robust failure whose nominal run succeeded
    (it then ranks above every nominal failure); 0 otherwise."""
    if not res.success or res.robust_passed is None or spec.robust is None:
        return 0.0
    return 1.0 + (res.robust_passed - 1) / max(1, spec.robust.count())


@dataclass(frozen=True)
class RobotTrial:
    """A picklable trial function over the normalised parameter box of ``spec.space``.

    ``spec`` fixes everything but the parameters and the seed; ``quality`` names the success
    reward (``QUALITIES``), ``failure_reward`` the failure reward (``FAILURE_REWARDS``).
    """

    spec: TrialSpec
    quality: str = "speed_energy"
    failure_reward: str = "survival"

    def __post_init__(self):
        if self.quality not in QUALITIES:
            raise ValueError(f"unknown quality {self.quality!r}; valid: {', '.join(QUALITIES)}")
        if self.failure_reward not in FAILURE_REWARDS:
            raise ValueError(
                f"unknown failure_reward {self.failure_reward!r}; valid: "
                f"{', '.join(FAILURE_REWARDS)}"
            )

    @functools.cached_property
    def mass_kg(self) -> float:
        """The robot's mass, read once per process (a frozen dataclass caches it in __dict__)."""
        return make_robot(self.spec.robot).mass_kg

    def robot_model(self):
        """The robot model to run; None: the robot registered as ``spec.robot``."""
        return None

    def result(self, x, seed: int, **changes) -> TrialResult:
        params = tuple(float(v) for v in np.asarray(x, dtype=float))
        spec = replace(self.spec, params=params, seed=int(seed), **changes)
        return run_trial(spec, self.robot_model())

    def outcome(self, res: TrialResult) -> Outcome:
        success = bool(res.robust_success if res.robust_success is not None else res.success)
        quality = QUALITIES[self.quality](res, self.mass_kg) if success or res.success else None
        if success:
            reward = quality
        else:
            reward = FAILURE_REWARDS[self.failure_reward](res, self.spec.target_m)
            reward += robust_failure_bonus(res, self.spec)
        if not math.isfinite(reward):
            raise ValueError(f"trial gave a non-finite reward {reward!r} for {res.params}")
        data = res.to_dict()
        metrics = {k: data[k] for k in METRIC_KEYS if k in data}
        metrics["quality"] = quality if res.success else None
        if res.success and not success:  # the nominal run walked, a perturbed one did not
            failed = next((r for r in res.robust_runs or () if not r["success"]), None)
            metrics["failure_reason"] = (
                "robust"
                if failed is None
                else f"robust: {failed['variant']} {failed['failure_reason']}"
            )
        return Outcome(success=success, reward=float(reward), metrics=metrics)

    def __call__(self, x, seed: int) -> Outcome:
        return self.outcome(self.result(x, seed))


@dataclass(frozen=True)
class NAOGaitTrial(RobotTrial):
    """A ``RobotTrial`` of the NAO walking with another robot-side gait table
    (``robots.nao.NAO_GAITS``, e.g. "balanced"); a separate class so that the identity of a
    study with the default gait (a plain ``RobotTrial``) is the one its folder stored."""

    gait: str = "balanced"

    def __post_init__(self):
        super().__post_init__()
        from robots.nao import NAO_GAITS

        if self.spec.robot != "nao":
            raise ValueError(f"a gait table is the NAO's, not robot {self.spec.robot!r}'s")
        if self.gait not in NAO_GAITS:
            raise ValueError(f"unknown NAO gait {self.gait!r}; valid: {', '.join(NAO_GAITS)}")

    def robot_model(self):
        from robots.nao import NAO, NAOSettings

        return NAO(NAOSettings(gait=self.gait))


def paper_trial(spec: TrialSpec, gait: str = "default", **options) -> RobotTrial:
    """The trial of a NAO study: a ``RobotTrial``, or a ``NAOGaitTrial`` for another gait."""
    if gait == "default":
        return RobotTrial(spec=spec, **options)
    return NAOGaitTrial(spec=spec, gait=gait, **options)
