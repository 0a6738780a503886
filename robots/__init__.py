"""PyBullet robots (a NAO H25-sized humanoid, a compliant Atlas-sized one), terrains and the trial.

    from robots import TrialSpec, run_trial
    res = run_trial(TrialSpec(robot="nao", terrain="flat", params=(0.5, 0.3, 0.8)))
    res.success, res.distance_m, res.energy_J, res.to_dict()

Importing this package does not import pybullet; a trial does.
"""

from robots.base import JointSpec, MotorSpec, RobotModel
from robots.registry import ROBOTS, make_robot
from robots.spec import Perturbations, TrialResult, TrialSpec
from robots.terrain import TERRAINS, Terrain, make_terrain
from robots.trial import run_trial

__all__ = [
    "JointSpec",
    "MotorSpec",
    "RobotModel",
    "ROBOTS",
    "make_robot",
    "Perturbations",
    "TrialResult",
    "TrialSpec",
    "TERRAINS",
    "Terrain",
    "make_terrain",
    "run_trial",
]
