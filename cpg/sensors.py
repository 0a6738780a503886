"""Sensor readings handed to `CPGNetwork.step` by the robot side: plain numbers, no pybullet."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from cpg.config import JOINTS, N_JOINTS


def _optional_finite(name: str, value) -> Optional[float]:
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return float(value)
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or None, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


_NUMBER_FIELDS = (
    "com_x",
    "com_y",
    "torso_pitch",
    "torso_roll",
    "left_contact",
    "right_contact",
    "heading",
    "lateral",
    "left_sole_span",
    "right_sole_span",
)


@dataclass(frozen=True)
class Sensors:
    """One control step's sensor readings; every field defaults to None = "not measured".

    `Sensors()` therefore means "no feedback": the network runs open loop.

    joint_angles   (12,) measured joint angles in rad, in JOINTS order, in the robot's own joint
                   convention (the same one as the commands) -> ES/FS and AS neurons
    com_x, com_y   ground projection of the centre of mass minus the support-polygon centre, m;
                   x along the walking direction (+ forward), y across it (+ left)
                   -> fall-forward/back (FF/FB) and fall-left/right neurons
    torso_pitch    rad, + = leaning forward -> inertial adjustment of the ankles' centre
    torso_roll     rad, + = leaning left (recorded; not read by the current network)
    left_contact, right_contact   bool or normal force -> single-support reference of the sway
                   entrainment (CPGConfig.sway_half_spacing_m); otherwise only recorded
    heading        rad, the torso's yaw since the start (+ = turned left); not read by the network
    lateral        m, the torso's sideways offset from where it started (+ = left); not read by
                   the network (a robot's own reflexes may steer with both)
    left_sole_span, right_sole_span   share of the sole's length that its loaded ground contacts
                   span, heel to toe (1: the sole lies flat, near 0: it rests on an edge, 0: no
                   load); not read by the network (a robot's reflexes may read the ground from a
                   flat sole only)
    """

    joint_angles: Optional[np.ndarray] = None
    com_x: Optional[float] = None
    com_y: Optional[float] = None
    torso_pitch: Optional[float] = None
    torso_roll: Optional[float] = None
    left_contact: Optional[float] = None
    right_contact: Optional[float] = None
    heading: Optional[float] = None
    lateral: Optional[float] = None
    left_sole_span: Optional[float] = None
    right_sole_span: Optional[float] = None

    def __post_init__(self) -> None:
        fields = self.__dict__  # cheaper than getattr, read once per control step
        for name in _NUMBER_FIELDS:
            value = fields[name]
            # the usual reading, None or a finite float, is what _optional_finite would return
            if value is not None and (type(value) is not float or not math.isfinite(value)):
                object.__setattr__(self, name, _optional_finite(name, value))
        if self.joint_angles is not None:
            angles = np.array(self.joint_angles, dtype=float)
            if angles.ndim != 1:
                angles = angles.reshape(-1)
            if angles.shape != (N_JOINTS,):
                raise ValueError(
                    f"joint_angles must have {N_JOINTS} values in order {JOINTS}, "
                    f"got shape {np.shape(self.joint_angles)}"
                )
            # any NaN/inf (or overflow) -> reject; 12 floats sum faster in Python than in numpy
            if not math.isfinite(sum(angles.tolist())):
                raise ValueError(f"joint_angles must be finite, got {angles.tolist()}")
            angles.setflags(write=False)
            object.__setattr__(self, "joint_angles", angles)


NO_FEEDBACK = Sensors()
