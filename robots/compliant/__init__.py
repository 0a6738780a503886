"""The compliant Atlas-sized humanoid: torque-controlled joint impedance, no position servo.

The body table (link sizes, masses, inertias) and its URDF generator live in
``robots.compliant.model``; this module holds the actuator tables, the impedance law and the
robot's CPG configuration.

Joint impedance (no position servo).  Every step each joint gets the explicit PD torque

    τ = clip(K_p·(q* − q) − K_d·q̇ + τ_g, −τ_max, τ_max)

sent with ``TORQUE_CONTROL`` after PyBullet's default velocity motors are switched off.  τ_g is an
optional gravity feed-forward (``gravity_compensation="stance"``: the static torques that hold the
stance posture with the weight shared 50/50 between the feet, computed once per trial).  Low-gain PD
on a floating humanoid chatters on the small links between coincident joints; the model adds an
"armature" (extra rotor-like inertia, kg·m², on the diagonal of the hip, ankle and foot links) as
PyBullet offers no armature of its own (measured in the project's feasibility checks).

Energy-equivalent motors.  Atlas is hydraulic: it has no winding resistance or torque constant.
For E_e = ∫ Σ R_i·I_i² dt (paper eqs. 10-11) each joint gets an equivalent electric drive: a
frameless brushless motor of the class used in electric humanoids (k_t = 0.14 N·m/A,
R = 0.19 Ω phase-to-phase) behind a harmonic/planetary reduction sized so that the joint's
effort limit needs ≈ 30 A of winding current (G = τ_max / (k_t · 30 A), rounded).  The energy then
scales as Σ R/(k_t·G)² · τ², i.e. it is a Joule-loss measure of the commanded torques; only ratios
between gaits are meaningful, not the absolute joules of the hydraulic original.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

import checks
from robots.base import JOINT_ORDER, JointSpec, MotorSpec, RobotModel, TaskDefaults
from robots.compliant import model as compliant_model
from robots.compliant.gait import (
    BalanceReflexes,
    GaitConstants,
    ReflexConfig,
    base_cpg_config,
)
from robots.sensing import plain_floats
from robots.spec import MIN_DT_S
from robots.urdf import link_indices, load_urdf

# Actuator table: (lower, upper, effort N·m, velocity rad/s) per joint kind.  Ranges follow the
# DRC-era Atlas leg (hip roll ±0.52, hip pitch −1.6..0.6, knee 0..2.4, ankle pitch −0.9..0.7,
# ankle roll ±0.44 rad); efforts are Atlas-class values, kept moderate so that a saturated joint
# still behaves like a soft one.
JOINT_TABLE: dict[str, tuple[float, float, float, float]] = {
    "hip_roll": (-0.52, 0.52, 300.0, 10.0),
    "hip_pitch": (-1.6, 0.6, 400.0, 10.0),
    "knee": (0.0, 2.4, 400.0, 10.0),
    "ankle_pitch": (-0.9, 0.7, 300.0, 10.0),
    "ankle_roll": (-0.44, 0.44, 200.0, 10.0),
    "shoulder_pitch": (-1.6, 1.6, 150.0, 10.0),
}
MOTOR_KT_NM_PER_A = 0.14
MOTOR_R_OHM = 0.19
MOTOR_CURRENT_AT_EFFORT_A = 30.0

# The stance found by the feasibility study: it puts the CoM over the feet.
STANCE_BY_KIND: dict[str, float] = {
    "hip_roll": 0.0,
    "hip_pitch": -0.32,
    "knee": 0.70,
    "ankle_pitch": -0.38,
    "ankle_roll": 0.0,
    "shoulder_pitch": 0.0,
}

GRAVITY_COMPENSATION = ("none", "stance")


def joint_kind(name: str) -> str:
    """'l_hip_pitch' -> 'hip_pitch'."""
    return name[2:]


def _motor_for(effort: float) -> MotorSpec:
    gear = float(round(effort / (MOTOR_KT_NM_PER_A * MOTOR_CURRENT_AT_EFFORT_A)))
    return MotorSpec(
        resistance_ohm=MOTOR_R_OHM, torque_constant_nm_per_a=MOTOR_KT_NM_PER_A, gear_ratio=gear
    )


def _joint_specs() -> tuple[JointSpec, ...]:
    specs = []
    for name in JOINT_ORDER:
        lo, hi, effort, vel = JOINT_TABLE[joint_kind(name)]
        specs.append(JointSpec(name, lo, hi, effort, vel, _motor_for(effort)))
    return tuple(specs)


DAMPED_KD = 200.0  # N·m·s/rad: the joint damping of the robot registered as compliant_damped


@dataclass(frozen=True)
class ImpedanceConfig:
    """Joint impedance (PD) gains and the simulation settings that keep low-gain PD stable.

    ``kp``/``kd`` apply to every leg joint; the arms use ``arm_gain_scale`` times them.
    ``foot_friction`` multiplies the terrain's friction (PyBullet multiplies the two bodies'
    coefficients).  ``foot_spinning_friction`` (m) is the torsional friction of a sole's contact
    patch: PyBullet's box-plane contact leaves a foot rolled onto an edge free to spin, and without
    it the 150 kg body yaws by 0.4-1 rad within a few steps (measured); 0.05 m is about a third of
    the sole's half-length, the order of a flat patch's torsional lever arm.

    ``kd`` damps the swing leg lightly: about its hip (thigh, shank and foot, ≈ 5.9 kg·m² with the
    armature) the damping ratio kd / (2 √(kp I)) is 0.32 at kd 100, a leg that rings, and 0.63 at
    ``DAMPED_KD`` = 200; the knee (shank and foot, ≈ 1.2 kg·m²) goes from 0.69 to 1.39.  The robot
    registered as ``compliant_damped`` is this robot with kd = ``DAMPED_KD``: the gaits learned on
    ``compliant`` hold far more perturbations on it (robots.compliant.gait.DESIGN_PROVENANCE
    ["damping"], which also says why 100 stays the default).
    """

    kp: float = 4_177.0  # N·m/rad
    kd: float = 100.0  # N·m·s/rad
    arm_gain_scale: float = 0.1
    dt: float = 1.0 / 500.0  # s, physics = control step
    armature_kgm2: float = 0.3  # extra inertia on the hip, ankle and foot links
    gravity_compensation: str = "none"
    foot_friction: float = 1.0
    foot_spinning_friction: float = 0.05

    def __post_init__(self) -> None:
        checks.positive("ImpedanceConfig.kp", self.kp)
        checks.number("ImpedanceConfig.kd", self.kd, 0.0)
        checks.positive("ImpedanceConfig.arm_gain_scale", self.arm_gain_scale)
        checks.number("ImpedanceConfig.dt", self.dt, MIN_DT_S)
        if self.dt > 0.01:
            raise ValueError(
                f"ImpedanceConfig.dt must be <= 0.01 s for a stable PD, got {self.dt!r}"
            )
        checks.number("ImpedanceConfig.armature_kgm2", self.armature_kgm2, 0.0)
        checks.positive("ImpedanceConfig.foot_friction", self.foot_friction)
        checks.number("ImpedanceConfig.foot_spinning_friction", self.foot_spinning_friction, 0.0)
        if self.gravity_compensation not in GRAVITY_COMPENSATION:
            raise ValueError(
                f"ImpedanceConfig.gravity_compensation must be one of "
                f"{GRAVITY_COMPENSATION}, got {self.gravity_compensation!r}"
            )


class CompliantHumanoid(RobotModel):
    """Atlas-proportioned (1.83 m, 150 kg) humanoid under torque-controlled joint impedance."""

    name = "compliant"
    task = TaskDefaults(space="report", target_m=3.0, lane_m=1.0)  # the Atlas report's task
    foot_links = ("l_foot", "r_foot")
    # Two rates, as on a real torque-controlled humanoid: the joint impedance runs at every physics
    # step (a torque command lasts one step, and low-gain PD needs the fast loop), while sensing,
    # the CPG and the balance reflexes update the joint targets every 10 ms, the NAO's command
    # period (paper §IV).  Running them at 500 Hz cost ~55 % of the trial's time (measured).
    control_period_s = 0.01
    command_every_step = True

    def __init__(
        self,
        impedance: ImpedanceConfig | None = None,
        reflex: ReflexConfig | None = None,
        gait: GaitConstants | None = None,
        name: str = "compliant",
    ) -> None:
        if not isinstance(name, str) or not name:
            raise ValueError(f"name must be a non-empty string, got {name!r}")
        self.name = name  # the registry's name of this variant
        self.impedance = impedance if impedance is not None else ImpedanceConfig()
        if not isinstance(self.impedance, ImpedanceConfig):
            raise ValueError(f"impedance must be an ImpedanceConfig, got {self.impedance!r}")
        self.reflex = reflex if reflex is not None else ReflexConfig()
        if not isinstance(self.reflex, ReflexConfig):
            raise ValueError(f"reflex must be a ReflexConfig, got {self.reflex!r}")
        self.gait = gait if gait is not None else GaitConstants()
        if not isinstance(self.gait, GaitConstants):
            raise ValueError(f"gait must be a GaitConstants, got {self.gait!r}")
        self.mass_kg = compliant_model.total_mass()
        self.height_m = compliant_model.HEIGHT_M
        self.dt = self.impedance.dt
        self.joints = _joint_specs()
        self.stance = {n: STANCE_BY_KIND[joint_kind(n)] for n in JOINT_ORDER}
        # The trial compares the torso *CoM* height (≈ 1.17 m at stance) with this.
        self.torso_fall_height_m = 0.8
        self.max_tilt_rad = math.radians(40.0)
        # the ground-pitch estimate reads only a flat stance sole (gait.FLAT_SOLE_SPAN)
        tracks = self.reflex.ground_pitch_filter_s > 0
        self.sole_length_m = compliant_model.FOOT_SIZE[0] if tracks else None
        self._effort = np.array([j.effort for j in self.joints])
        arm = np.array([joint_kind(n) == "shoulder_pitch" for n in JOINT_ORDER])
        scale = np.where(arm, self.impedance.arm_gain_scale, 1.0)
        self._kp = self.impedance.kp * scale
        self._kd = self.impedance.kd * scale
        self._low, self._high = -self._effort, self._effort.copy()
        self._set_feedforward(np.zeros(len(JOINT_ORDER)))
        self.validate()
        control_dt = max(1, round(self.control_period_s / self.dt)) * self.dt
        self._reflexes = BalanceReflexes(self.reflex, control_dt, self.stance_vector())

    def with_dt(self, dt: float) -> "CompliantHumanoid":
        """The same robot simulated with another physics/control step."""
        return CompliantHumanoid(replace(self.impedance, dt=dt), self.reflex, self.gait, self.name)

    # -- building ---------------------------------------------------------------------------------
    def urdf(self) -> str:
        limits = {j.name: (j.lower, j.upper, j.effort, j.velocity) for j in self.joints}
        return compliant_model.urdf_text(limits, self.impedance.armature_kgm2)

    def load(self, client: Any, position, orientation) -> int:
        import pybullet  # the trial owns the client; only constants are needed here

        body = load_urdf(
            client,
            self.urdf(),
            "compliant_",
            position,
            orientation,
            pybullet.URDF_USE_INERTIA_FROM_FILE,
        )
        for link in range(-1, client.getNumJoints(body)):
            client.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0)
        links = link_indices(client, body)
        for name in self.foot_links:
            client.changeDynamics(
                body,
                links[name],
                lateralFriction=self.impedance.foot_friction,
                spinningFriction=self.impedance.foot_spinning_friction,
            )
        return body

    def prepare(self, client: Any, body: int, joint_ids: list[int]) -> None:
        """Switch off the default velocity motors (torque control needs them at zero force),
        compute the optional gravity feed-forward and reset the reflexes' state."""
        import pybullet

        self._reflexes.reset()

        client.setJointMotorControlArray(
            body, joint_ids, pybullet.VELOCITY_CONTROL, forces=[0.0] * len(joint_ids)
        )
        if self.impedance.gravity_compensation == "stance":
            self._set_feedforward(stance_gravity_torques(client, body, joint_ids, self))
        else:
            self._set_feedforward(np.zeros(len(joint_ids)))

    def _set_feedforward(self, tau_ff: np.ndarray) -> None:
        """τ_g, and the impedance law's per-joint constants (K_p, K_d, τ_g, −τ_max, τ_max) as
        plain floats for ``_torques``."""
        self._tau_ff = tau_ff
        columns = (self._kp, self._kd, tau_ff, self._low, self._high)
        self._law = list(zip(*(np.asarray(col, dtype=float).tolist() for col in columns)))

    # -- control ----------------------------------------------------------------------------------
    def impedance_torques(self, q_target: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The joint impedance law τ = clip(K_p (q* − q) − K_d q̇ + τ_g, ±τ_max)."""
        return np.array(self._torques(q_target, q, qd))

    def _torques(self, q_target, q, qd) -> list[float]:
        """``impedance_torques`` as a list of floats: per joint the same IEEE operations in the
        same order as numpy's elementwise ones, ~3x cheaper at 12 joints; NaN passes the clip as
        through np.minimum/np.maximum."""
        tau = []
        for (kp, kd, ff, low, high), target, angle, speed in zip(
            self._law, plain_floats(q_target), plain_floats(q), plain_floats(qd), strict=True
        ):
            t = kp * (target - angle) - kd * speed + ff
            tau.append(high if t > high else low if t < low else t)
        return tau

    def command(
        self,
        client: Any,
        body: int,
        joint_ids: list[int],
        q_target: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
    ) -> np.ndarray:
        tau = self._torques(q_target, q, qd)
        client.setJointMotorControlArray(
            body, joint_ids, client.TORQUE_CONTROL, forces=tau
        )  # pybullet reads a list of floats faster than an array
        return np.array(tau)

    def cpg_config(self):
        return base_cpg_config(self)

    def start_on(self, ground_pitch_rad: float) -> None:
        """The reflexes' ground-pitch estimate starts at the slope the robot is placed on."""
        self._reflexes.start_on(ground_pitch_rad)

    def reflexes(self, sensors, q_target: np.ndarray) -> np.ndarray:
        """Robot-side balance reflexes on top of the CPG (see ``robots.compliant.gait``)."""
        return self._reflexes(sensors, q_target)


def stance_gravity_torques(
    client: Any, body: int, joint_ids: list[int], robot: CompliantHumanoid
) -> np.ndarray:
    """Static joint torques holding the current posture with each foot carrying half the weight.

    τ = Σ_links J_com,iᵀ m_i g − Σ_feet J_footᵀ F_foot (joint rows only), with F_foot = (0, 0, M g/2)
    applied at each foot's CoM; a fixed 50/50 share (a measured per-step share destabilised the
    robot in the feasibility study).  Call it with the robot standing in its stance posture.
    """
    gravity = 9.81
    n = client.getNumJoints(body)
    q = [s[0] for s in client.getJointStates(body, list(range(n)))]
    zeros = [0.0] * n
    tau_full = np.zeros(n)
    for link in range(n):
        mass = client.getDynamicsInfo(body, link)[0]
        local_com = client.getDynamicsInfo(body, link)[3]
        jac_t, _ = client.calculateJacobian(body, link, list(local_com), q, zeros, zeros)
        joint_rows = np.asarray(jac_t)[:, -n:]
        tau_full += joint_rows.T @ np.array([0.0, 0.0, mass * gravity])
    links = link_indices(client, body)
    feet = [links[name] for name in robot.foot_links]
    for link in feet:
        local_com = client.getDynamicsInfo(body, link)[3]
        jac_t, _ = client.calculateJacobian(body, link, list(local_com), q, zeros, zeros)
        joint_rows = np.asarray(jac_t)[:, -n:]
        tau_full -= joint_rows.T @ np.array([0.0, 0.0, robot.mass_kg * gravity / len(feet)])
    return tau_full[list(joint_ids)]
