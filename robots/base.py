"""The robot contract: what a trial needs to know about, and do with, one robot model.

A :class:`RobotModel` describes one robot (tables of joints and motors, the stance posture, the
fall thresholds) and knows how to build itself into a PyBullet client and how to turn joint
position targets into actuator commands.  It holds no client, so it is picklable and can be sent
to joblib workers; the trial (``robots.trial``) owns the client and everything else.

Contract extensions over docs/ARCHITECTURE.md (additive, with defaults):
``foot_links`` (link names allowed to touch the ground), ``prepare`` (one-time per-body setup after
``load``, e.g. disabling PyBullet's default velocity motors for torque control),
``applied_torque_readback`` (True: the trial takes the torques for the energy from the joint
states read back after each step instead of ``command``'s return value, for motor-driven joints),
``control_period_s`` (the controller's period, a multiple of dt; sensing, CPG and reflexes run
at this rate, physics and energy at dt), ``command_every_step`` (True: ``command`` is also called
at every physics step between control steps with the latest joint targets and fresh joint
states, for a joint-level law such as an impedance that must run at the physics rate), ``with_dt`` (a copy at another physics step, for the robust re-runs), ``joint_names``,
``stance_vector`` and ``validate`` (checks a model's tables against ``cpg.JOINTS``).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

import checks
from cpg.config import JOINTS

if TYPE_CHECKING:  # pragma: no cover - typing only
    import cpg

# The 12 actuated joints, in the CPG's order (one list: cpg.config.JOINTS).
JOINT_ORDER: tuple[str, ...] = JOINTS


def _require_positive(owner: str, field: str, value: float) -> None:
    checks.positive(f"{owner}.{field}", value)


@dataclass(frozen=True)
class TaskDefaults:
    """A robot's default walking task: its CPG parameter space (a ``cpg.get_space`` name), the
    target distance and the lane half-width (m)."""

    space: str
    target_m: float
    lane_m: float


@dataclass(frozen=True)
class MotorSpec:
    """A DC motor behind a gearbox, for E_e = ∫ Σ R_i·I_i² dt (paper eqs. 10-11).

    The winding current of a joint torque τ is I = τ / (k_t · gear) (no gearbox losses).
    """

    resistance_ohm: float
    torque_constant_nm_per_a: float
    gear_ratio: float

    def __post_init__(self) -> None:
        for name in ("resistance_ohm", "torque_constant_nm_per_a", "gear_ratio"):
            _require_positive("MotorSpec", name, getattr(self, name))

    def current_a(self, joint_torque_nm: np.ndarray | float) -> np.ndarray | float:
        return np.asarray(joint_torque_nm) / (self.torque_constant_nm_per_a * self.gear_ratio)

    def copper_power_w(self, joint_torque_nm: np.ndarray | float) -> np.ndarray | float:
        """R·I² for the torque at the joint (eq. 10, one motor)."""
        current = self.current_a(joint_torque_nm)
        return self.resistance_ohm * np.square(current)


@dataclass(frozen=True)
class JointSpec:
    """One actuated revolute joint: limits at the joint side and the motor driving it."""

    name: str  # one of cpg.JOINTS
    lower: float  # rad
    upper: float  # rad
    effort: float  # Nm at the joint
    velocity: float  # rad/s at the joint
    motor: MotorSpec

    def __post_init__(self) -> None:
        if self.name not in JOINT_ORDER:
            raise ValueError(
                f"JointSpec.name {self.name!r} is not a CPG joint; valid: {JOINT_ORDER}"
            )
        if not (
            math.isfinite(self.lower) and math.isfinite(self.upper) and self.lower < self.upper
        ):
            raise ValueError(
                f"JointSpec {self.name!r}: need finite lower < upper, got {self.lower!r}, {self.upper!r}"
            )
        _require_positive(f"JointSpec[{self.name}]", "effort", self.effort)
        _require_positive(f"JointSpec[{self.name}]", "velocity", self.velocity)
        if not isinstance(self.motor, MotorSpec):
            raise ValueError(
                f"JointSpec {self.name!r}: motor must be a MotorSpec, got {self.motor!r}"
            )


class RobotModel(abc.ABC):
    """One robot.  Subclasses set the class/instance attributes below and implement the methods.

    Attributes
    ----------
    name, mass_kg, height_m
        Identification and the documented total mass and standing height.
    dt
        Physics step = control step (s).
    joints
        ``JointSpec`` for all 12 joints, in ``cpg.JOINTS`` order.
    stance
        rad per joint name, the posture at zero CPG modulation.
    torso_fall_height_m, max_tilt_rad
        The trial calls it a fall when the torso's centre of mass (PyBullet's base position) is
        below this height above the ground under it, or the torso's tilt from the vertical exceeds
        this.
    foot_links
        Names of the links allowed to touch the ground; any other link touching it is a fall.
    sole_length_m
        None, or the length of a foot's sole: the trial then measures how much of each sole rests
        on the ground (``cpg.Sensors.left_sole_span``) for a robot whose reflexes read it.

    The URDF's root link is the torso: the trial reads the torso pose from the base.
    """

    name: str
    mass_kg: float
    height_m: float
    dt: float
    joints: tuple[JointSpec, ...]
    stance: dict[str, float]
    torso_fall_height_m: float
    max_tilt_rad: float
    foot_links: tuple[str, ...] = ("l_foot", "r_foot")
    sole_length_m: float | None = None
    applied_torque_readback: bool = False
    control_period_s: float | None = None  # None: control at every physics step
    command_every_step: bool = False  # re-run command() each physics step (joint-level law)
    task: ClassVar[TaskDefaults]  # the default task (robots.registry.task_defaults)

    @abc.abstractmethod
    def load(
        self,
        client: Any,
        position: tuple[float, float, float],
        orientation: tuple[float, float, float, float],
    ) -> int:
        """Build the URDF from the model's own table, load it into ``client``, return the body id.

        ``position``/``orientation`` are those of the URDF root link frame (not its CoM frame).
        """

    @abc.abstractmethod
    def cpg_config(self) -> "cpg.CPGConfig":
        """The robot's base CPG configuration (parameter spaces map into it)."""

    @abc.abstractmethod
    def command(
        self,
        client: Any,
        body: int,
        joint_ids: list[int],
        q_target: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
    ) -> np.ndarray:
        """Apply this step's commands; return the joint torques (Nm), shape (12,), JOINTS order.

        For torque control return the torques commanded; for position control the applied torques
        read back from the simulator.
        """

    def prepare(self, client: Any, body: int, joint_ids: list[int]) -> None:
        """One-time setup after ``load`` and before the first step (default: nothing)."""

    def start_on(self, ground_pitch_rad: float) -> None:
        """Told after ``prepare``: the slope of the ground the robot starts on (rad, + uphill),
        the one ``robots.world.initial_posture`` set its soles flat on (default: ignored)."""

    def reflexes(self, sensors: "cpg.Sensors", q_target: np.ndarray) -> np.ndarray:
        """Optional robot-side feedback on top of the CPG output; default: none."""
        return q_target

    def with_dt(self, dt: float) -> "RobotModel":
        """A copy of this model at physics step ``dt`` (default: a shallow copy with dt replaced)."""
        import copy

        clone = copy.copy(self)
        clone.dt = float(dt)
        return clone

    # -- helpers shared by all models ------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def stance_vector(self) -> np.ndarray:
        """The stance posture as an array in JOINTS order."""
        return np.array([self.stance[n] for n in self.joint_names], dtype=float)

    def validate(self) -> None:
        """Raise ValueError if the tables break the contract."""
        if self.joint_names != JOINT_ORDER:
            raise ValueError(
                f"{type(self).__name__}.joints must be in cpg.JOINTS order "
                f"{JOINT_ORDER}, got {self.joint_names}"
            )
        missing = set(JOINT_ORDER) - set(self.stance)
        if missing:
            raise ValueError(f"{type(self).__name__}.stance lacks joints {sorted(missing)}")
        for j in self.joints:
            if not j.lower <= self.stance[j.name] <= j.upper:
                raise ValueError(
                    f"stance {j.name}={self.stance[j.name]!r} outside [{j.lower}, {j.upper}]"
                )
        for field in ("mass_kg", "height_m", "dt", "torso_fall_height_m", "max_tilt_rad"):
            _require_positive(type(self).__name__, field, getattr(self, field))
        if self.sole_length_m is not None:
            _require_positive(type(self).__name__, "sole_length_m", self.sole_length_m)
        if not self.foot_links:
            raise ValueError(f"{type(self).__name__}.foot_links must name at least one link")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, mass_kg={self.mass_kg}, dt={self.dt})"
