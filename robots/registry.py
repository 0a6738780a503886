"""Robots by name.  Entries are zero-argument factories so heavy/optional models load lazily;
each robot carries its default task (``task_defaults``)."""

from __future__ import annotations

from typing import Callable

from robots.base import RobotModel, TaskDefaults


def _nao() -> RobotModel:
    from robots.nao import NAO

    return NAO()


def _compliant() -> RobotModel:
    from robots.compliant import CompliantHumanoid

    return CompliantHumanoid()


def _compliant_damped() -> RobotModel:
    from robots.compliant import DAMPED_KD, CompliantHumanoid, ImpedanceConfig

    return CompliantHumanoid(ImpedanceConfig(kd=DAMPED_KD), name="compliant_damped")


def _compliant_ground() -> RobotModel:
    from robots.compliant import DAMPED_KD, CompliantHumanoid, ImpedanceConfig
    from robots.compliant.gait import GROUND_PITCH_FILTER_S, ReflexConfig

    return CompliantHumanoid(
        ImpedanceConfig(kd=DAMPED_KD),
        ReflexConfig(ground_pitch_filter_s=GROUND_PITCH_FILTER_S),
        name="compliant_ground",
    )


ROBOTS: dict[str, Callable[[], RobotModel]] = {
    "nao": _nao,
    "compliant": _compliant,
    "compliant_damped": _compliant_damped,
    "compliant_ground": _compliant_ground,
}


def make_robot(name: str) -> RobotModel:
    """Instantiate the robot registered as ``name``; ValueError lists the valid names."""
    try:
        factory = ROBOTS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown robot {name!r}; valid robots: {sorted(ROBOTS)}") from None
    return factory()


def task_defaults(name: str) -> TaskDefaults:
    """The default task (parameter space, target, lane) of the robot registered as ``name``."""
    return make_robot(name).task
