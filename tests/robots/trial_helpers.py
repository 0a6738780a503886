"""Helpers of the trial tests (shared by tests/robots and tests/studies): the keys of a result,
the compliant robot's default task as a TrialSpec, and a made-up TrialResult for judging a
result without simulating one."""

from dataclasses import asdict

from robots.registry import task_defaults
from robots.spec import TrialResult, TrialSpec

# keys every trial result's JSON holds (robots.spec.TrialResult.to_dict, the CLI's output)
RESULT_KEYS = (
    "success",
    "fell",
    "survival_s",
    "distance_m",
    "time_to_target_s",
    "speed_mps",
    "energy_J",
    "efficiency",
)

# a compliant walk that stood its 20 s trial and fell short of the 3 m target
SHORT_WALK = dict(
    success=False,
    fell=False,
    fall_reason="",
    failure_reason="short",
    survival_s=20.0,
    distance_m=1.5,
    time_to_target_s=None,
    speed_mps=0.075,
    lateral_m=0.0,
    max_lateral_m=0.0,
    heading_rad=0.0,
    energy_J=100.0,
    kinetic_J=1.0,
    efficiency=0.01,
    robot="compliant",
    terrain="flat",
    params=(0.5,) * 4,
    space="report",
    seed=0,
    dt=0.002,
    steps=10_000,
    wall_s=1.0,
    cpu_s=1.0,
    steps_per_s=10_000.0,
)


def fake_result(**changes) -> TrialResult:
    """``SHORT_WALK`` with ``changes``."""
    return TrialResult(**{**SHORT_WALK, **changes})


def compliant_spec(**fields) -> TrialSpec:
    """A trial in the compliant robot's default task (space, target, lane) with ``fields`` (the
    robot too: one built on the compliant one)."""
    return TrialSpec(**{"robot": "compliant", **asdict(task_defaults("compliant")), **fields})
