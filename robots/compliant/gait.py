"""The compliant humanoid's base CPG configuration and its robot-side balance reflexes.

The CPG (``cpg``) supplies the rhythm and the seeds' sensory feedback: FF/FB from the CoM against
the support polygon (report §2.1.4), ES/FS (§2.1.4) and the inertial torso-pitch → ankle adjustment
(paper §V-VI).  A torque-controlled 150 kg robot on Atlas-sized feet needs more than that to walk
(feasibility checks: the open-loop CPG never walked; walking appeared only with foot placement
and torso feedback added).  Those extra reflexes act on the CPG's joint targets, robot-side, in
:class:`BalanceReflexes`; each is documented where it is computed.

The resulting dynamics are chaotic, as the feasibility study found: a trial is deterministic, but
changing a base amplitude by 0.02 rad, rounding a reflex gain or perturbing a learned weight by
1e-3 changes individual trials from 20 s of stepping to a fall within seconds (measured); only
statistics over many draws (median survival, success share) are stable.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

import checks
from cpg.config import SCALAR_RANGES
from robots.base import JOINT_ORDER
from robots.sensing import plain_floats

if TYPE_CHECKING:  # pragma: no cover - typing only
    from cpg.config import CPGConfig

_IDX = {name: i for i, name in enumerate(JOINT_ORDER)}
_SAGITTAL_CHAIN = ("hip_pitch", "knee", "ankle_pitch")  # torso to sole, all about +y

# Joint-axis sign of each CPG activity (cpg.config conventions) for this URDF, where every pitch
# axis is +y (hip flexion < 0, knee flexion > 0, toe-up < 0, arm forward < 0) and every roll axis +x
# (the left hip rolls the pelvis over the left leg with a negative angle, the right with a
# positive one; the ankle roll is opposite to its hip roll so the sole stays parallel).
FLEXION_SIGN = {
    "l_hip_roll": -1,
    "l_hip_pitch": -1,
    "l_knee": 1,
    "l_ankle_pitch": -1,
    "l_ankle_roll": 1,
    "r_hip_roll": 1,
    "r_hip_pitch": -1,
    "r_knee": 1,
    "r_ankle_pitch": -1,
    "r_ankle_roll": -1,
    "l_shoulder_pitch": -1,
    "r_shoulder_pitch": -1,
}


@dataclass(frozen=True)
class ReflexConfig:
    """Gains of the robot-side reflexes (0 switches one off).  Angles rad, distances m, speeds m/s.

    torso_hip_gain      torso pitch error → both hip pitches (stance: torque on the torso; swing:
                        the swing thigh is placed relative to the vertical, not to the torso)
    torso_roll_gain     torso roll (+ left) → both hip rolls, the coronal twin of torso_hip_gain
    placement_pos_gain  CoM offset ahead of the support centre → swing hip flexion (rad/m)
    placement_vel_gain  CoM forward speed → swing hip flexion (rad/(m/s))
    lateral_pos_gain, lateral_vel_gain   the same across the walking direction → swing hip roll
    target_speed        the forward speed the velocity term regulates to (m/s)
    speed_filter_s      time constant of the CoM-velocity estimate (s)
    knee_gate_share     load-gated knee: a knee flexes beyond the stance only once the other foot
                        carries more than this share of the weight (fully when it carries all),
                        and never extends below the stance; 1 = off.  The design search put it
                        at ≈ 1: a knee lifts only when the other foot carries all the weight
    foot_half_spacing_m lateral distance of each foot from the feet's midpoint (load-share estimate)
    sole_levelling      ankle rolls keep the soles parallel to the ground (replaces the CPG's
                        ankle-roll rhythm)
    heading_gain        heading error → swing hip flexion, opposite on the two legs (rad/rad): the
                        outer leg steps further, so the walk turns back to its start direction
    lane_gain           lateral offset → the heading aimed at (rad/m): a walk that drifted left
                        aims right of its start direction until it is back on its line
    ground_pitch_filter_s  0 = off (the default).  Else the ankles follow the ground's pitch:
                        the pitch of the ground under a foot that carries the weight alone is
                        read from the sole (torso pitch + hip + knee + ankle pitch, against the
                        stance), low-passed with this time constant (s of single support), and
                        both ankles' targets are tilted by it (toes up on an uphill), as the
                        initial posture tilts them for the slope the robot starts on
                        (``robots.world.initial_posture``; the estimate starts there).  Without
                        it the ankles return to their flat-ground stance on any slope
    modulation_ramp_s              start-up: the CPG's modulation around the stance is faded in linearly over
                        this time (a 150 kg body thrown into a full-amplitude square wave at t = 0
                        is kicked off its feet); 0 = no ramp
    """

    torso_hip_gain: float = 3.612
    target_torso_pitch: float = -0.029996
    torso_roll_gain: float = 0.72636
    placement_pos_gain: float = 0.9717
    placement_vel_gain: float = 0.23735
    lateral_pos_gain: float = 0.64366
    lateral_vel_gain: float = 1.0243
    target_speed: float = 0.40726
    heading_gain: float = 1.0
    lane_gain: float = 0.3
    speed_filter_s: float = 0.05
    modulation_ramp_s: float = 2.0
    knee_gate_share: float = 0.9999
    foot_half_spacing_m: float = 0.089
    sole_levelling: bool = True
    ground_pitch_filter_s: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "torso_hip_gain",
            "torso_roll_gain",
            "placement_pos_gain",
            "placement_vel_gain",
            "lateral_pos_gain",
            "lateral_vel_gain",
            "heading_gain",
            "lane_gain",
        ):
            checks.number(f"ReflexConfig.{name}", getattr(self, name), 0.0, 20.0)
        checks.number("ReflexConfig.target_torso_pitch", self.target_torso_pitch, -0.5, 0.5)
        checks.number("ReflexConfig.target_speed", self.target_speed, -2.0, 2.0)
        checks.number("ReflexConfig.speed_filter_s", self.speed_filter_s, 1e-3, 1.0)
        checks.number("ReflexConfig.modulation_ramp_s", self.modulation_ramp_s, 0.0, 20.0)
        checks.number("ReflexConfig.ground_pitch_filter_s", self.ground_pitch_filter_s, 0.0, 60.0)
        checks.number("ReflexConfig.knee_gate_share", self.knee_gate_share, 0.0, 1.0)
        checks.number("ReflexConfig.foot_half_spacing_m", self.foot_half_spacing_m, 0.01, 1.0)
        if not isinstance(self.sole_levelling, bool):
            raise ValueError(
                f"ReflexConfig.sole_levelling must be a bool, got {self.sole_levelling!r}"
            )


# The time constant of robots.registry's "compliant_ground" robot (ReflexConfig's
# ground_pitch_filter_s): about two strides of single support, so the estimate follows a change of
# slope within a few steps while a single scuffed stance barely moves it.
GROUND_PITCH_FILTER_S = 1.0
# The ground-pitch estimate reads a stance sole only while its ground contacts span more than this
# share of its length: a sole rocked onto its heel or toe reads the rocking, not the ground, and
# tilting the ankles by that reading rocks it further (a fast gait on 1 deg downhill: the estimate
# ran to its +0.2 rad bound within 1.5 s, the robot fell backwards).  A box sole on a plane
# touches at its corners, spanning all of its length or none of it.
FLAT_SOLE_SPAN = 0.5


class BalanceReflexes:
    """Stateful robot-side reflexes for one trial; ``reset()`` before each trial.

    Needs only :class:`cpg.Sensors`: the CoM velocity is estimated by differentiating the CoM offset
    from the support centre, skipping the jumps that happen when the support polygon changes.
    """

    _JUMP_SPEED = 3.0  # m/s: a larger apparent CoM speed is a support change, not motion
    _MAX_GROUND_PITCH = 0.2  # rad: the estimate's bound (a foot rolled onto an edge reads more)

    def __init__(self, config: ReflexConfig, dt: float, stance: np.ndarray) -> None:
        self.config = config
        self.dt = dt
        self.stance = np.asarray(stance, dtype=float)
        self._stance = self.stance.tolist()
        self.reset()

    def reset(self) -> None:
        """A new trial (on flat ground until ``start_on`` says otherwise)."""
        self._last: tuple[float, float] | None = None
        self._velocity = [0.0, 0.0]
        self._time = 0.0
        self.ground_pitch = 0.0

    def start_on(self, ground_pitch_rad: float) -> None:
        """The ground-pitch estimate starts at the slope the robot is placed on (+ uphill)."""
        bound = self._MAX_GROUND_PITCH  # the estimate's bound holds from the start too
        self.ground_pitch = min(bound, max(-bound, float(ground_pitch_rad)))

    def _track_ground_pitch(self, sensors, q: list) -> None:
        """``ground_pitch_filter_s``: update the estimate from a foot that carries the weight alone
        with its sole flat on the ground (``FLAT_SOLE_SPAN``; in double support one sole may be on
        its heel or toe), then tilt both ankles' targets by it."""
        left = (sensors.left_contact or 0.0) > 0.0
        right = (sensors.right_contact or 0.0) > 0.0
        span = sensors.left_sole_span if left else sensors.right_sole_span
        flat = span is None or span > FLAT_SOLE_SPAN  # None: not measured, read it as flat
        if (
            left != right
            and flat
            and sensors.torso_pitch is not None
            and sensors.joint_angles is not None
        ):
            side = "l" if left else "r"
            angles, stance = sensors.joint_angles, self._stance
            bend = sum(
                angles[i] - stance[i] for i in (_IDX[f"{side}_{j}"] for j in _SAGITTAL_CHAIN)
            )
            sole = -(sensors.torso_pitch + bend)  # +y pitch axes: toes up < 0
            alpha = self.dt / (self.config.ground_pitch_filter_s + self.dt)
            bound = self._MAX_GROUND_PITCH
            estimate = self.ground_pitch + alpha * (sole - self.ground_pitch)
            self.ground_pitch = min(bound, max(-bound, estimate))
        q[_IDX["l_ankle_pitch"]] -= self.ground_pitch
        q[_IDX["r_ankle_pitch"]] -= self.ground_pitch

    def _ramped(self, q_target: np.ndarray) -> list[float]:
        """stance + fade (q_target - stance), per joint in plain floats (numpy's operations)."""
        ramp = self.config.modulation_ramp_s
        fade = 1.0 if ramp <= 0.0 else min(1.0, self._time / ramp)
        self._time += self.dt
        return [
            s + fade * (q - s) for s, q in zip(self._stance, plain_floats(q_target), strict=True)
        ]

    def _update_velocity(self, com: tuple[float, float]) -> None:
        if self._last is not None:
            raw = [(now - last) / self.dt for now, last in zip(com, self._last)]
            if all(abs(v) < self._JUMP_SPEED for v in raw):
                alpha = self.dt / (self.config.speed_filter_s + self.dt)
                self._velocity = [v + alpha * (r - v) for v, r in zip(self._velocity, raw)]
        self._last = com

    def _left_load_share(self, sensors, com_y: float) -> float:
        """Static share of the weight on the left foot (0..1): where the CoM sits between the two
        feet, each taken at its nominal place ±foot_half_spacing_m from the midpoint.

        The trial's com_y is measured from the centre of the loaded feet, so it is first referred
        to the midpoint.  In single support this keeps the other leg 'needed' while the CoM has
        not reached the stance foot (a lifted foot must come back down instead of latching up).
        """
        half = self.config.foot_half_spacing_m
        left = (sensors.left_contact or 0.0) > 0.0
        right = (sensors.right_contact or 0.0) > 0.0
        y_mid = com_y
        if left and not right:
            y_mid = com_y + half
        elif right and not left:
            y_mid = com_y - half
        return min(1.0, max(0.0, 0.5 + y_mid / (2.0 * half)))

    def __call__(self, sensors, q_target: np.ndarray) -> np.ndarray:
        c = self.config
        q, stance = self._ramped(q_target), self._stance
        if sensors.com_x is None or sensors.com_y is None:
            if c.ground_pitch_filter_s:  # the slope's ankle tilt does not need the CoM
                self._track_ground_pitch(sensors, q)
            return np.array(q)
        # plain floats from here: the same arithmetic, cheaper than numpy scalars one by one
        com = (sensors.com_x, sensors.com_y)
        self._update_velocity(com)
        share_l = self._left_load_share(sensors, com[1])
        # swing weight: 0 while a leg carries at least half the weight, 1 when it carries none
        swing_l = min(1.0, max(0.0, 1.0 - 2.0 * share_l))
        swing_r = min(1.0, max(0.0, 2.0 * share_l - 1.0))
        # Load-gated knee: the CPG's knee rhythm acts only as flexion (a foot lift) and only once
        # the other leg carries the weight.  Lifting a loaded leg drops the pelvis onto its side,
        # and an extension below the stance lengthens one leg of a 0.18 m wide base: both roll
        # the 150 kg body sideways off its feet.
        if c.knee_gate_share < 1.0:
            width = 1.0 - c.knee_gate_share
            for side, share in (("l", share_l), ("r", 1.0 - share_l)):
                knee = _IDX[f"{side}_knee"]
                flexion = max(0.0, q[knee] - stance[knee])
                gate = min(1.0, max(0.0, (1.0 - share - c.knee_gate_share) / width))
                q[knee] = stance[knee] + gate * flexion
        # Torso pitch → hips: leaning forward (+) extends both hips (+ on this robot's axis).
        if sensors.torso_pitch is not None:
            correction = c.torso_hip_gain * (sensors.torso_pitch - c.target_torso_pitch)
            q[_IDX["l_hip_pitch"]] += correction
            q[_IDX["r_hip_pitch"]] += correction
        # Torso roll → hips: leaning left (+) lowers both hip rolls (a smaller hip roll tilts the
        # pelvis right over a planted leg, and keeps a swinging leg's world orientation).
        if sensors.torso_roll is not None:
            roll_correction = c.torso_roll_gain * sensors.torso_roll
            q[_IDX["l_hip_roll"]] -= roll_correction
            q[_IDX["r_hip_roll"]] -= roll_correction
        # Sagittal foot placement (SIMBICON-style): CoM ahead or fast → swing foot further forward.
        forward = c.placement_pos_gain * com[0] + c.placement_vel_gain * (
            self._velocity[0] - c.target_speed
        )
        q[_IDX["l_hip_pitch"]] -= swing_l * forward
        q[_IDX["r_hip_pitch"]] -= swing_r * forward
        # Steering: turned left of the heading aimed at (+) → the left swing foot steps further
        # and the right one shorter, which turns the walk right (no hip yaw on this robot).
        if c.heading_gain and sensors.heading is not None:
            aim = -c.lane_gain * (sensors.lateral or 0.0)
            steer = c.heading_gain * (sensors.heading - aim)
            q[_IDX["l_hip_pitch"]] -= swing_l * steer
            q[_IDX["r_hip_pitch"]] += swing_r * steer
        # Lateral foot placement: CoM drifting left → left swing foot further left (+ roll on the
        # left hip moves its foot to +y), right swing foot less far right (also + roll).
        lateral = c.lateral_pos_gain * com[1] + c.lateral_vel_gain * self._velocity[1]
        q[_IDX["l_hip_roll"]] += swing_l * lateral
        q[_IDX["r_hip_roll"]] += swing_r * lateral
        q[_IDX["l_ankle_roll"]] -= swing_l * lateral
        q[_IDX["r_ankle_roll"]] -= swing_r * lateral
        # Sole levelling: each ankle roll undoes its hip roll, so a foot stays parallel to the
        # pelvis whatever hip-roll amplitude the learner chose (the CPG's own ankle-roll rhythm
        # follows the hip roll through a fixed synapse and cannot match every amplitude).  A swing
        # foot also undoes the torso roll so that it lands flat; a loaded foot must not (on the
        # ground that term would lean the leg further the way the torso leans: positive feedback).
        if c.sole_levelling:
            tilt = 0.0 if sensors.torso_roll is None else sensors.torso_roll
            for side, swing in (("l", swing_l), ("r", swing_r)):
                hip, ankle = _IDX[f"{side}_hip_roll"], _IDX[f"{side}_ankle_roll"]
                q[ankle] = stance[ankle] - (q[hip] - stance[hip]) + swing * tilt
        if c.ground_pitch_filter_s:
            self._track_ground_pitch(sensors, q)
        return np.array(q)


# The base rhythm and amplitudes (rad per unit activity), with the ReflexConfig defaults and
# ImpedanceConfig.kp: the robot's design constants.  Their provenance (DESIGN_PROVENANCE):
#
# - They were first chosen by outer CMA-ES runs over these 18 numbers (frequency, amplitudes, sway
#   entrainment gain, hip bias, fall/ankle gains, reflex gains, Kp) in a feasibility script that
#   is not part of the repository.  A design was scored by six 20 s trials at and around one
#   REPORT_SPACE point and by standing still at zero modulation.  That search found a steady walk:
#   quick short steps (sigma_s 6.5) at ~0.2 m/s, the CoM kept between the 0.13 m wide feet, the
#   hip-roll rhythm entrained to the lateral CoM sway (a negative gain) and a slight hip extension
#   bias.  With the found walk's amplitudes 43 of 100 uniform draws of the weights walked: the
#   balance reflexes, not the learned weights, carried the walk, and the box had no narrow
#   success region.  The amplitudes below are therefore twice the found walk's (a box from no
#   rhythm to about twice the walking one), so most of the box falls: 1 of 200 uniform draws
#   succeeds, median survival 3.3 s (measured).  The ankle-pitch amplitude stays tiny (the search
#   drove it to 0.003 rad; larger values cost survival), so REPORT_SPACE's ankle-pitch weight
#   has little effect on this robot: the ankles follow the inertial torso-pitch adjustment.
# - The reproducible design search is ``python -m studies.design`` (those 18 numbers, the two
#   steering gains and, since version 0.3.7, the joint damping ImpedanceConfig.kd; the project's
#   cmaes and runner, its objective in studies/design.py).  DESIGN_PROVENANCE names the run that validated the constants below and what it found.
# - The steering gains (ReflexConfig.heading_gain, lane_gain) came later, chosen by hand from
#   the 60 s walks of learned gaits (DESIGN_PROVENANCE["steering"]).
# the gains GaitConstants hands on to CPGConfig as they are (cpg_config): CPGConfig's ranges
CPG_GAINS = ("sway_entrainment_gain", "fall_ankle_gain", "ankle_pitch_kp")


def _amplitude_fields(constants) -> list[str]:
    """The learnt amplitudes (``amp_*`` fields) of GaitConstants, in their order."""
    return [f.name for f in fields(constants) if f.name.startswith("amp_")]


@dataclass(frozen=True)
class GaitConstants:
    """The CPG side of the design: base rhythm, amplitudes (rad per unit activity) and gains.

    sigma_s                the CPG's slow time constant (cpg eq. (7)): the stepping frequency
    amp_*                  per-joint amplitude of the rhythm (rad per unit activity)
    hip_flexion_bias       rad added to the CPG's hip-pitch stance (flexion)
    sway_entrainment_gain  current per metre of lateral CoM offset (cpg eq. (7) input)
    fall_ankle_gain        FF/FB → ankles (report §2.1.4)
    ankle_pitch_kp         inertial torso pitch → ankle centre (paper §V-VI)
    """

    sigma_s: float = 6.5177
    amp_hip_roll: float = 0.14256
    amp_hip_pitch: float = 0.16639
    amp_knee: float = 0.58999
    amp_ankle_pitch: float = 0.0064723
    hip_flexion_bias: float = -0.040022
    sway_entrainment_gain: float = -86.744
    fall_ankle_gain: float = 1.5609
    ankle_pitch_kp: float = 0.75224

    def __post_init__(self) -> None:
        ranges = {
            "sigma_s": (0.1, 50.0),
            **dict.fromkeys(_amplitude_fields(self), (0.0, 2.0)),
            "hip_flexion_bias": (-0.5, 0.5),
            **{name: SCALAR_RANGES[name] for name in CPG_GAINS},
        }
        for name, (low, high) in ranges.items():
            checks.number(f"GaitConstants.{name}", getattr(self, name), low, high)

    def amplitude(self, kind: str) -> float:
        """Amplitude of a joint kind ('knee', 'ankle_roll', ...); ankle roll and arms are fixed."""
        if kind in FIXED_AMPLITUDE:
            return FIXED_AMPLITUDE[kind]
        return getattr(self, f"amp_{kind}")


FIXED_AMPLITUDE = {"ankle_roll": 0.06, "shoulder_pitch": 0.15}  # not part of the design


# Which run produced or validated the design constants (GaitConstants, ReflexConfig and
# ImpedanceConfig.kp defaults); written by the session that last changed or validated them.
DESIGN_PROVENANCE = {
    "origin": "a feasibility CMA-ES search outside the repository (the comment above); it cannot "
    "be re-run",
    "validated_by": {
        "command": "python -m studies.design --budget 16 --n-jobs 2",
        "seed": 0,
        "result": "version 0.3.7, 21 constants (the joint damping kd added): the current "
        "constants (the box centre) succeed: 9/9 of the perturbation set at the reference gait, "
        "the 60 s walk steady, 0.178 m/s, reward 1.678 (the same as the 20- and 18-constant "
        "runs before); 12 of 16 designs in the ±25 % box succeed; the best (trial 11, reward "
        "1.713, kd 99.5) also holds 9/9 and walks steadily, and is faster (0.213 m/s); 176 "
        "simulations, 3 min 0 s",
        "adopted": False,
        "why_not": "the objective at the reference gait is saturated (robustness 9/9 for most "
        "designs, the best wins on speed alone), while the flagship's fragility lies "
        "at its learned gaits; adopting it changes every flagship trial and was not "
        "measured over seeds",
    },
    "damping": {
        "constants": "ImpedanceConfig.kd = 100 N m s/rad, set by hand and never searched before "
        "version 0.3.7 (studies.design searches it since); the robot registered as "
        "compliant_damped has DAMPED_KD = 200",
        "chosen_by": "measured in version 0.3.6-0.3.7 (scratch scripts; docs/measurements.md, "
        "'Joint damping'): the successes of a seed-0 flagship run at kd 100 re-run at kd 100, "
        "150, 200 and 300 under perturbations outside the perturbation set; the five seeds' "
        "best trials and recommendations re-run at 200; the flagship learning at 200 and 300",
        "result": "every 6th of seed 0's 193 successes (33) at kd 100 / 200: ground tilted -2 "
        "deg held 0 / 31 (kd 150: 2), a -0.1 m/s push at 10 s 1 / 33, +0.1 m/s at 12 s 7 / 31, "
        "friction x0.6 10 / 33, a 0.02 rad start 24 / 33; seeds 0-4's best trials and "
        "recommendations at kd 200: 10/10 of the set each, 10-11 of 11 held out. Learning at "
        "kd 200 (seeds 0-4) found 9-14 of 100 uniform draws succeeding instead of 0, faster "
        "gaits (best reward 0.361 against 0.274 by median) and spent the margin on speed: "
        "its recommendations held 9, 10, 8, 9, 7 of 10 and 9, 9, 9, 9, 7 of 11. At kd 300 the "
        "best gait fell to 0.179",
        "adopted": False,
        "why_not": "as the default it widens the success region the flagship is about and its "
        "recommendations then hold the set in fewer seeds (median 9/10 against 10/10); "
        "kept as a registered robot to deploy learned gaits on",
    },
    "steering": {
        "constants": "ReflexConfig.heading_gain = 1.0, lane_gain = 0.3 (the design search "
        "above then validated them with the other 18, until 0.3.7)",
        "chosen_by": "hand, from 60 s walks (no stop at the target, 3 m task, ±1 m lane) of 16 "
        "region-phase successes of a seed-0 flagship run before the reflex (a scratch "
        "variant of the region phase), every 12th after trial 60",
        "result": "without steering 1 of 16 walked the 60 s (11 fell at 23-43 s, 4 left the "
        "lane); heading_gain 0.5: 13 of 16; 1.0: 14 of 16. The test "
        "tests/robots/test_compliant.py::test_steering_keeps_a_learned_gait_walking_for_60_s "
        "keeps two of them",
    },
}


def base_cpg_config(robot) -> "CPGConfig":
    """The CPG configuration the compliant robot walks from (parameter spaces map into it)."""
    from cpg.config import JOINTS, CPGConfig

    gait = robot.gait
    stance = [
        v - gait.hip_flexion_bias if j.endswith("hip_pitch") else v  # flexion sign -1
        for j, v in zip(JOINTS, robot.stance_vector())
    ]
    return CPGConfig(
        sigma_s=gait.sigma_s,
        stance=tuple(stance),
        flexion_sign=tuple(FLEXION_SIGN[j] for j in JOINTS),
        amplitude=tuple(gait.amplitude(j[2:]) for j in JOINTS),
        # arms held (no RG→PF drive); the ankle rolls are levelled robot-side (BalanceReflexes)
        rg_to_pf=tuple(0.0 if ("shoulder" in j or "ankle_roll" in j) else 1.0 for j in JOINTS),
        fall_ankle_gain=gait.fall_ankle_gain,
        ankle_pitch_kp=gait.ankle_pitch_kp,
        ankle_pitch_ki=0.5,
        target_torso_pitch=robot.reflex.target_torso_pitch,
        sway_entrainment_gain=gait.sway_entrainment_gain,  # hip-roll rhythm locked to the sway
        sway_half_spacing_m=robot.reflex.foot_half_spacing_m,
    )
