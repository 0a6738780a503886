"""A NAO H25-proportioned humanoid from primitive shapes, position servos with NAO's motor limits.

Source table (all numbers in one place, ``NAO_TABLE``), Aldebaran/SoftBank NAO H25 documentation:

- Links (H25 V3.3/V4 "Links"): HipOffsetZ 85 mm, HipOffsetY 50 mm, ThighLength 100 mm,
  TibiaLength 102.9 mm, FootHeight 45.19 mm, ShoulderOffsetY 98 mm, ShoulderOffsetZ 100 mm,
  NeckOffsetZ 126.5 mm; arm length UpperArm 105 + LowerArm 55.95 + HandOffsetX 57.75 mm.
- Height 573.2 mm (sole to head top, H25 V4 datasheet); the head solid is sized to reach it.
- Masses (H25 V4 "Masses", kg): Torso 1.0496, Neck 0.07842, Head 0.60533, Shoulder 0.09304,
  Biceps 0.15777, Elbow 0.06483, ForeArm 0.07761, Hand 0.18533, Pelvis 0.07118, Hip 0.13053,
  Thigh 0.38976, Tibia 0.29163, Ankle 0.13415, Foot 0.16171 -> 5.248 kg in total.  Joints we do
  not model are frozen into their parent: neck, head and both pelvis (HipYawPitch) links into the
  torso; shoulder, biceps, elbow, forearm and hand into one arm link per side.
- Joint ranges (H25 V3.3/V4 "Joints", deg): HipRoll L -21.74..45.29 (R mirrored), HipPitch
  -88.00..27.73, KneePitch -5.29..121.04, AnklePitch -68.15..52.86, AnkleRoll L -22.79..44.06
  (R mirrored), ShoulderPitch -119.5..119.5.
- Motors (H25 V3.2/V3.3 "Motors"): legs Maxon RE-max 24 (no-load 8 000 rpm, stall 59.5 mNm),
  arms Maxon RE-max 17 (11 900 rpm, 15.1 mNm).  Reductions: HipRoll and AnkleRoll type A 201.3,
  HipPitch, KneePitch, AnklePitch type B 130.85, ShoulderPitch (RE-max 17) type A 150.27.
  Joint velocity limit = no-load speed / reduction (4.16, 6.40, 8.27 rad/s, the documented
  238.45, 366.83, 473.72 deg/s); joint torque limit = stall torque x reduction (11.97, 7.78,
  2.27 Nm, the documented values "without the ratio efficiency").
- Motor electrical constants: the documentation gives no-load speed w0 and stall torque Ts only.
  For an ideal DC motor k_t = U/w0 and R = U·k_t/Ts; we take the 12 V winding (U = 12 V).  The
  copper loss R·I² = R·(τ_m/k_t)² = τ_m²·w0/Ts does not depend on U, so E_e (eqs. 10-11) only
  depends on published numbers.

Frames: x forward, y left, z up; pitch axes +y (positive pitch swings a hanging limb backwards:
knee flexion > 0, hip flexion < 0, toe-up ankle < 0; shoulder pitch 0 = arm forward, +pi/2 = arm
down), roll axes +x.  The root link is the torso with its origin at NAO's "Torso" point (85 mm
above the hip joints).

Control law (see :meth:`NAO.command`), a model of NAO's motor board driving a DC motor:
    u    = clip(Kp · (q_target − q), −1, 1)       normalised motor voltage (PWM duty), Kp in 1/rad
    τ    = τ_stall · (u − qd / w0)                the DC motor's speed-torque line at that voltage
implemented with PyBullet VELOCITY_CONTROL (target velocity w0·u, where the motor torque vanishes,
force bound τ_stall·|u − qd/w0|), which the constraint solver integrates implicitly.  So a joint
never exceeds NAO's no-load speed, loses torque as it speeds up, and has the finite static
stiffness τ_stall·Kp (Nm/rad) and the velocity time constant 1/(w0·Kp), both independent of dt
(unlike the default POSITION_CONTROL servo, whose stiffness scales with positionGain/dt).
Measured (knee, 0.2 Nm static load): 63 / 81 / 78 Nm/rad at dt 1/240, 1/500, 1/1000 against the
design τ_stall·Kp = 77.8 Nm/rad; PyBullet's default servo at the same torque bound is effectively
rigid (2.7e4-7e4 Nm/rad, varying with dt).  Weakness: at rest the velocity constraint chatters
(std 0.13 Nm around a 0.21 Nm load at 1/240, 0.01 at 1/1000), which inflates the copper-loss
energy of a standing robot by up to ~40 % at 1/240.

Control (sensing, CPG, commands) runs every round(10 ms / dt) physics steps (``control_period_s``;
the paper's NAO receives joint commands every 10 ms): 8.3 ms at dt 1/240, 10 ms at 1/500.
While walking, the copper-loss power is 20-35 W, most of it in the ankle pitch motors, which
oscillate under the inertial (torso pitch -> ankle) feedback; lower gains cut it to ~15 W but
lost the walkers.  Gait: ``NAO_GAIT`` (stance, amplitudes, sensory gains) and the
flat-foot reflex (:meth:`NAO.reflexes`) are robot-side settings found by search, see there;
``NAOSettings(gait="stepping")`` swaps in ``NAO_STEPPING_GAIT`` and its weight-shift reflex,
``NAOSettings(gait="balanced")`` ``NAO_BALANCED_GAIT`` and the compliant robot's balance
reflexes (foot placement).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from robots.base import JOINT_ORDER, JointSpec, MotorSpec, RobotModel, TaskDefaults
from robots.sensing import plain_floats
from robots.spec import MIN_DT_S
from robots.urdf import Joint, Link, Robot, Solid, link_indices, load_urdf

RPM = 2 * math.pi / 60
SUPPLY_V = 12.0


def _dc_motor(no_load_rpm: float, stall_torque_nm: float, gear: float) -> MotorSpec:
    w0 = no_load_rpm * RPM
    k_t = SUPPLY_V / w0
    return MotorSpec(
        resistance_ohm=SUPPLY_V * k_t / stall_torque_nm,
        torque_constant_nm_per_a=k_t,
        gear_ratio=gear,
    )


NAO_TABLE = {
    "height_m": 0.5732,
    "length_m": {
        "hip_offset_z": 0.085,
        "hip_offset_y": 0.050,
        "thigh": 0.100,
        "tibia": 0.1029,
        "foot_height": 0.04519,
        "shoulder_offset_y": 0.098,
        "shoulder_offset_z": 0.100,
        "neck_offset_z": 0.1265,
        "arm": 0.105 + 0.05595 + 0.05775,
    },
    "mass_kg": {
        "torso": 1.0496,
        "neck": 0.07842,
        "head": 0.60533,
        "pelvis": 0.07118,
        "shoulder": 0.09304,
        "biceps": 0.15777,
        "elbow": 0.06483,
        "forearm": 0.07761,
        "hand": 0.18533,
        "hip": 0.13053,
        "thigh": 0.38976,
        "tibia": 0.29163,
        "ankle": 0.13415,
        "foot": 0.16171,
    },
    "range_deg": {
        "l_hip_roll": (-21.74, 45.29),
        "hip_pitch": (-88.00, 27.73),
        "knee": (-5.29, 121.04),
        "ankle_pitch": (-68.15, 52.86),
        "l_ankle_roll": (-22.79, 44.06),
        "shoulder_pitch": (-119.5, 119.5),
    },
    "motor": {"RE-max 24": (8000.0, 0.0595), "RE-max 17": (11900.0, 0.0151)},  # rpm, Nm
    "drive": {
        "hip_roll": ("RE-max 24", 201.3),
        "hip_pitch": ("RE-max 24", 130.85),
        "knee": ("RE-max 24", 130.85),
        "ankle_pitch": ("RE-max 24", 130.85),
        "ankle_roll": ("RE-max 24", 201.3),
        "shoulder_pitch": ("RE-max 17", 150.27),
    },
    # primitive solids (our choice, sized to NAO's outline): box sizes x, y, z in m
    "foot_box": (0.16, 0.08, 0.02),
    "foot_centre_x": 0.02,
    "thigh_box": (0.055, 0.055, 0.08),
    "tibia_box": (0.05, 0.05, 0.085),
    "torso_box": (0.09, 0.13, 0.16),
    "torso_box_z": 0.03,
    "arm_box": (0.045, 0.04, 0.20),
}


def _joint_range(name: str) -> tuple[float, float]:
    side, kind = name[0], name[2:]
    table = NAO_TABLE["range_deg"]
    if kind in ("hip_roll", "ankle_roll"):
        lo, hi = table[f"l_{kind}"]
        if side == "r":
            lo, hi = -hi, -lo
    else:
        lo, hi = table[kind]
    return math.radians(lo), math.radians(hi)


def _joint_spec(name: str) -> JointSpec:
    motor_name, gear = NAO_TABLE["drive"][name[2:]]
    rpm, stall = NAO_TABLE["motor"][motor_name]
    lo, hi = _joint_range(name)
    return JointSpec(
        name=name,
        lower=lo,
        upper=hi,
        effort=stall * gear,
        velocity=rpm * RPM / gear,
        motor=_dc_motor(rpm, stall, gear),
    )


NAO_JOINTS: tuple[JointSpec, ...] = tuple(_joint_spec(n) for n in JOINT_ORDER)

# The NAO gait: robot-side CPG settings (amplitudes in rad per unit activity, sensory gains) and
# the stance, found by a CMA-ES search over these settings jointly with the paper's 3 parameters
# (score: survival + distance of 20 s trials on flat ground; see the robots report).  Not from
# the paper, which gives none of these numbers for its NAO.
NAO_GAIT = {
    "stance_hip_pitch": -0.278,
    "stance_knee": 0.798,
    "stance_lean": 0.076,  # rad
    "amplitude": {
        "hip_roll": 0.024,
        "hip_pitch": 0.084,
        "knee": 0.055,
        "ankle_pitch": 0.0,
        "ankle_roll": 0.024,
        "shoulder_pitch": 0.0,
    },
    "fall_ankle_gain": 0.675,
    "lateral_fall_gain": 2.653,
    "ankle_pitch_kp": 2.902,
    "ankle_pitch_ki": 1.292,
    "target_torso_pitch": 0.05,
}

# A stepping gait (NAOSettings(gait="stepping"); a departure from the model above, off by default).
# NAO_GAIT walks by the inertial ankle loop's limit cycle: its ankle pitch command swings ±0.3 rad
# (ankle_offset_max) at 4 Hz while the CPG's hip pitch moves 0.03 rad, and the feet are off the
# ground 40 % of the time; with ankle_pitch_kp 1.5 or less its walker stands still.  Its hip roll
# moves at most ±0.04 rad anywhere in the paper box, while unloading one foot takes about 0.2 rad
# (measured: both hip rolls shifted by 0.2 rad put the CoM over one sole), and the CPG's ankle roll
# lags its hip roll by about 70°, tilting the soles.  This gait adds the weight-shift reflex
# (weight_shift_gain, NAO.reflexes): both hip rolls shift the pelvis over the stance leg by
# weight_shift_gain × half the difference of the knees' CPG flexions, and each ankle roll mirrors
# its hip roll (soles flat in roll).  Hip and ankle pitch read the RG at pitch_pf_phase_deg
# (cpg.config.CPGConfig.pf_source) and the soles resist spinning (foot_spinning_friction, PyBullet's
# spinningFriction).  The numbers are one CMA-ES search's point (18 settings with the paper's 3
# parameters, 30 s trials on flat ground; docs/measurements.md, "NAO, 120 s"); STEPPING_PROVENANCE names
# the repository's search around them (python -m studies.nao_gait).
NAO_STEPPING_GAIT = {
    "stance_hip_pitch": -0.49273313184398626,
    "stance_knee": 1.0668760489818805,
    "stance_lean": -0.04999826362439158,
    "amplitude": {
        "hip_roll": 0.0008640329409191601,
        "hip_pitch": 0.13811314549064593,
        "knee": 0.30119670649399694,
        "ankle_pitch": 0.058455708044806244,
        "ankle_roll": 0.0,
        "shoulder_pitch": 0.0,
    },
    "fall_ankle_gain": 0.9809979958992536,
    "lateral_fall_gain": 1.6137315219189736,
    "ankle_pitch_kp": 0.007224178726137545,
    "ankle_pitch_ki": 0.34336109067978,
    "target_torso_pitch": -0.03571458391262224,
    "weight_shift_gain": 2.1748467551714725,
    "pitch_pf_phase_deg": 77.67233152732099,
    "foot_spinning_friction": 0.015543809782936626,
}
# the stepping gait's walker: the paper's 3 parameters (unit box of robots.spec's "paper" space)
NAO_STEPPING_WALKER = (0.014801299800051536, 0.9838578079034339, 0.10436957623681176)
# Where NAO_STEPPING_GAIT and its walker come from, and the repository's search around them.  The
# numbers are a scratch search's point (not reproducible from the repository); the study below is
# the reproducible search of the box around them for steady strides of 5 cm or more (the
# robots.strides rule).  It found none and they were kept (adopted: False); its best gait (trial
# 204: regular 2.2 cm strides in its 30 s walks) walked 120 s up and in the lane but not steadily
# (last 10 strides: CVs 1.38 / 1.25), nor does this walker (2.4 cm strides, CVs 0.043 / 0.18).
STEPPING_PROVENANCE = {
    "found_by": "scratch CMA-ES (18 settings with the 3 parameters, 400 trials of 30 s, survival)",
    "command": "python -m studies.nao_gait --budget 360 --seed 1 --n-jobs 1",
    "seed": 1,
    "adopted": False,
    "result": "no steady 120 s walk: 305 of 360 gaits held both 30 s walks, none steady",
    "version": "0.3.2: its objective had no alternation term (the study scores it since 0.3.4)",
}
# A balanced gait (NAOSettings(gait="balanced"); a departure from the model above, off by
# default): NAO_GAIT's CPG with the compliant robot's balance reflexes (robots.compliant.gait's
# BalanceReflexes: SIMBICON-style sagittal and lateral foot placement from the CoM's offset and
# speed, torso pitch and roll -> hips, a load-gated knee, sole levelling and steering) acting on
# its joint targets before the flat-foot reflex (the search drove the hip-roll amplitude to 0:
# the reflexes' lateral foot placement does the weight shift).  Why: the default gait's README walker
# holds 5 of 20 walks of 20 s from 0.01 rad of initial joint noise (this gait's walker: 20 of 20),
# because nothing in it places a foot where the CoM is going; foot placement is what keeps a
# perturbed biped up.  "reflex" holds ReflexConfig's fields.  The numbers are one CMA-ES search's
# point (BALANCED_PROVENANCE) with its hip-pitch and knee amplitudes multiplied by 6: at the
# search's amplitudes 57 of 60 uniform draws of the paper box succeed (the reflexes, not the
# parameters, carry the walk; x3: 29 of 60), at 6x 11 of 60, a narrow region to learn whose
# successes hold 46 of 55 noisy walks.  It does not step: both feet lift and land together about
# every 0.26 s (the ankle loop's bounce; robots.strides' alternation 0), so no walk of it is
# steady, nor one of 240 gaits around it (python -m studies.nao_gait --gait balanced).
# docs/measurements.md, "NAO, balanced gait".
NAO_BALANCED_GAIT = {
    "stance_hip_pitch": -0.5,
    "stance_knee": 1.1239771838784973,
    "stance_lean": 0.02176360766305553,
    "amplitude": {
        "hip_roll": 0.0,
        "hip_pitch": 0.14161953954898698,  # 6 x the search's, see above
        "knee": 0.3136429084964319,  # 6 x the search's
        "ankle_pitch": 0.0,
        "ankle_roll": 0.0,
        "shoulder_pitch": 0.0,
    },
    "fall_ankle_gain": 1.5,
    "lateral_fall_gain": 1.0179931113831586,
    "ankle_pitch_kp": 3.3718435959772304,
    "ankle_pitch_ki": 2.0,
    "target_torso_pitch": -0.00871817654839123,
    "reflex": {
        "torso_hip_gain": 0.06399847254741786,
        "target_torso_pitch": -0.00871817654839123,
        "torso_roll_gain": 0.0,
        "placement_pos_gain": 0.4792918126515678,
        "placement_vel_gain": 0.16178252114238784,
        "lateral_pos_gain": 0.07094756053860266,
        "lateral_vel_gain": 2.0,
        "target_speed": 0.08496800614825331,
        "heading_gain": 0.5169052823255579,
        "lane_gain": 0.3,
        "speed_filter_s": 0.05,
        "modulation_ramp_s": 0.0,
        "knee_gate_share": 0.9705249519330407,
        "foot_half_spacing_m": 0.05,
        "sole_levelling": True,
    },
}
# the balanced gait's walker: the paper's 3 parameters (unit box of robots.spec's "paper" space)
NAO_BALANCED_WALKER = (0.01453628036381327, 0.9332239002254337, 0.08582579108682997)
BALANCED_PROVENANCE = {
    "found_by": "scratch CMA-ES (pycma, 25 numbers: 12 NAO_GAIT settings, 9 reflex gains, the "
    "sway gain and the 3 parameters; 31 generations of 14 gaits scored by three 20 s walks, "
    "then 11 generations of 12 scored by six walks with 0.01 rad initial joint noise; this "
    "table is the last CMA-ES mean, then hip pitch and knee amplitudes x 6; the mean's sway "
    "gain (-2.47) was dropped: with a hip-roll amplitude of 0 it moves no joint, and the "
    "walker's 20 s walk is the same without it)",
    "walker": "the first of the 11 successes of 60 uniform draws (numpy default_rng(5)) that "
    "held the perturbation set 10/10",
    "adopted": False,
    "why_not": "the paper studies' numbers are measured on the default gait; the balanced gait "
    "is an opt-in model (python -m studies.nao / studies.slopes --gait balanced; "
    'docs/measurements.md, "NAO, balanced gait")',
}
NAO_GAITS = {"default": NAO_GAIT, "stepping": NAO_STEPPING_GAIT, "balanced": NAO_BALANCED_GAIT}


def _stance(gait: dict) -> dict[str, float]:
    """Crouch with the soles parallel to the torso's transverse plane, leaned by stance_lean."""
    hip, knee, lean = gait["stance_hip_pitch"], gait["stance_knee"], gait["stance_lean"]
    legs = {
        "hip_roll": 0.0,
        "hip_pitch": hip,
        "knee": knee,
        "ankle_pitch": -(hip + knee) + lean,
        "ankle_roll": 0.0,
    }
    stance = {f"{side}_{k}": v for side in "lr" for k, v in legs.items()}
    stance.update(l_shoulder_pitch=1.40, r_shoulder_pitch=1.40)  # arms hanging, slightly forward
    return {n: stance[n] for n in JOINT_ORDER}


def _head_radius() -> float:
    L = NAO_TABLE["length_m"]
    sole_to_torso = L["hip_offset_z"] + L["thigh"] + L["tibia"] + L["foot_height"]
    top = NAO_TABLE["height_m"] - sole_to_torso  # head top above the torso origin
    # the head sphere sits on the neck: centre at neck + r, top at neck + 2r
    return (top - L["neck_offset_z"]) / 2


def nao_robot_description(prefix: str = "") -> Robot:
    """The NAO link/joint tree (urdf.Robot) generated from NAO_TABLE and NAO_JOINTS."""
    L, M, T = NAO_TABLE["length_m"], NAO_TABLE["mass_kg"], NAO_TABLE
    r_head = _head_radius()
    torso_mass = M["torso"] + M["neck"] + M["head"] + 2 * M["pelvis"]
    torso = Link(
        "torso",
        torso_mass,
        (
            Solid("box", T["torso_box"], (0.0, 0.0, T["torso_box_z"]), mass=M["torso"]),
            Solid(
                "sphere",
                (r_head,),
                (0.0, 0.0, L["neck_offset_z"] + r_head),
                mass=M["neck"] + M["head"],
            ),
            Solid(
                "box",
                (0.05, 0.12, 0.03),
                (0.0, 0.0, -L["hip_offset_z"] + 0.02),
                collide=False,
                mass=2 * M["pelvis"],
            ),
        ),
        rgba=(0.9, 0.9, 0.92, 1),
    )
    links, joints = [torso], []
    specs = {j.name: j for j in NAO_JOINTS}

    def joint(name, parent, child, xyz, axis):
        s = specs[name]
        joints.append(Joint(name, parent, child, xyz, axis, s.lower, s.upper, s.effort, s.velocity))

    arm_mass = M["shoulder"] + M["biceps"] + M["elbow"] + M["forearm"] + M["hand"]
    ax, ay, az = T["arm_box"]
    for side, sign in (("l", 1.0), ("r", -1.0)):
        arm = f"{side}_arm"
        links.append(
            Link(
                arm,
                arm_mass,
                (Solid("box", (az, ay, ax), (az / 2, 0.0, 0.0)),),
                rgba=(0.9, 0.9, 0.92, 1),
            )
        )
        joint(
            f"{side}_shoulder_pitch",
            "torso",
            arm,
            (0.0, sign * L["shoulder_offset_y"], L["shoulder_offset_z"]),
            (0, 1, 0),
        )
        hip, thigh, tibia, ankle, foot = (
            f"{side}_{n}" for n in ("hip", "thigh", "tibia", "ankle", "foot")
        )
        tiny = lambda: (Solid("sphere", (0.015,), collide=False),)  # noqa: E731 - inertia carrier
        links += [
            Link(hip, M["hip"], tiny(), rgba=(0.3, 0.3, 0.35, 1)),
            Link(thigh, M["thigh"], (Solid("box", T["thigh_box"], (0.0, 0.0, -L["thigh"] / 2)),)),
            Link(tibia, M["tibia"], (Solid("box", T["tibia_box"], (0.0, 0.0, -L["tibia"] / 2)),)),
            Link(ankle, M["ankle"], tiny(), rgba=(0.3, 0.3, 0.35, 1)),
            Link(
                foot,
                M["foot"],
                (
                    Solid(
                        "box",
                        T["foot_box"],
                        (T["foot_centre_x"], 0.0, -L["foot_height"] + T["foot_box"][2] / 2),
                    ),
                ),
                rgba=(0.25, 0.3, 0.7, 1),
            ),
        ]
        joint(
            f"{side}_hip_roll",
            "torso",
            hip,
            (0.0, sign * L["hip_offset_y"], -L["hip_offset_z"]),
            (1, 0, 0),
        )
        joint(f"{side}_hip_pitch", hip, thigh, (0.0, 0.0, 0.0), (0, 1, 0))
        joint(f"{side}_knee", thigh, tibia, (0.0, 0.0, -L["thigh"]), (0, 1, 0))
        joint(f"{side}_ankle_pitch", tibia, ankle, (0.0, 0.0, -L["tibia"]), (0, 1, 0))
        joint(f"{side}_ankle_roll", ankle, foot, (0.0, 0.0, 0.0), (1, 0, 0))
    return Robot(prefix + "nao_h25", tuple(links), tuple(joints))


@functools.cache
def nao_urdf() -> str:
    """The URDF text of ``nao_robot_description()``, made once per process (every NAO model
    loads the same body; building the text costs ~4 ms a trial)."""
    return nao_robot_description().to_urdf()


SERVOS = ("dc_motor", "pybullet")


@dataclass(frozen=True)
class NAOSettings:
    """Tunable, validated settings of the NAO model (defaults are the documented model)."""

    dt: float = 1.0 / 240.0
    position_gain_per_rad: float = 10.0  # Kp of the motor board: full voltage at 0.1 rad error
    speed_torque_limit: bool = True  # False: torque bound τ_stall at any speed
    servo: str = "dc_motor"  # "dc_motor" (above) | "pybullet" (default POSITION_CONTROL,
    # forces = τ_stall, no speed limit; for comparison only)
    self_collision: bool = True  # between the legs (arms never collide with legs)
    foot_flat: bool = True  # the flat-foot reflex (NAO.reflexes)
    gait: str = "default"  # robot-side gait table: "default" (NAO_GAIT) | "stepping"
    # (NAO_STEPPING_GAIT: the weight-shift reflex, flat soles in roll, sole spin friction) |
    # "balanced" (NAO_BALANCED_GAIT: the balance reflexes: foot placement, torso feedback)
    foot_friction: float = 1.0  # multiplied by the ground friction in PyBullet
    torso_fall_height_m: float = 0.22  # torso CoM above the ground (standing ≈ 0.395)
    max_tilt_rad: float = 0.8

    def __post_init__(self) -> None:
        for name in (
            "dt",
            "position_gain_per_rad",
            "foot_friction",
            "torso_fall_height_m",
            "max_tilt_rad",
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"NAOSettings.{name} must be a finite number > 0, got {v!r}")
        if self.gait not in NAO_GAITS:
            raise ValueError(f"NAOSettings.gait {self.gait!r} unknown; valid: {list(NAO_GAITS)}")
        if self.servo not in SERVOS:
            raise ValueError(f"NAOSettings.servo {self.servo!r} unknown; valid: {list(SERVOS)}")
        if not MIN_DT_S <= self.dt <= 0.02:
            raise ValueError(f"NAOSettings.dt must be in [{MIN_DT_S:g}, 0.02] s, got {self.dt!r}")


class NAO(RobotModel):
    """NAO H25 proportions, position-controlled through NAO's speed/torque limits."""

    name = "nao"
    task = TaskDefaults(space="paper", target_m=1.5, lane_m=0.5)  # the paper's task
    foot_links = ("l_foot", "r_foot")
    applied_torque_readback = True
    control_period_s = 0.01  # paper §IV: joint commands are sent to NAO's motor boards every 10 ms

    def __init__(self, settings: NAOSettings | None = None, gait: dict | None = None) -> None:
        """``gait``: a robot-side gait table to run instead of ``NAO_GAITS[settings.gait]`` (the
        same keys; ``studies.nao_gait`` searches the stepping gait's this way)."""
        self.settings = settings or NAOSettings()
        self._gait_table = gait
        self.mass_kg = nao_robot_description().total_mass()
        self.height_m = NAO_TABLE["height_m"]
        self.dt = self.settings.dt
        self.joints = NAO_JOINTS
        self.gait = NAO_GAITS[self.settings.gait] if gait is None else gait
        self.stance = _stance(self.gait)
        self.torso_fall_height_m = self.settings.torso_fall_height_m
        self.max_tilt_rad = self.settings.max_tilt_rad
        self._stall = np.array([j.effort for j in self.joints])
        self._w_max = np.array([j.velocity for j in self.joints])
        self._inv_w_max = 1.0 / self._w_max
        self._stall_list, self._w_max_list = self._stall.tolist(), self._w_max.tolist()
        self._inv_w_list = self._inv_w_max.tolist()
        self._stance_vec = self.stance_vector()
        names = list(JOINT_ORDER)  # index arrays: numpy converts an index list on every use
        self._hip_idx = np.array([names.index("l_hip_pitch"), names.index("r_hip_pitch")])
        self._knee_idx = np.array([names.index("l_knee"), names.index("r_knee")])
        self._ankle_idx = np.array([names.index("l_ankle_pitch"), names.index("r_ankle_pitch")])
        self._hip_roll_idx = np.array([names.index("l_hip_roll"), names.index("r_hip_roll")])
        self._ankle_roll_idx = np.array([names.index("l_ankle_roll"), names.index("r_ankle_roll")])
        self._legs = list(
            zip(*(i.tolist() for i in (self._hip_idx, self._knee_idx, self._ankle_idx)))
        )
        self._stance_list = self._stance_vec.tolist()
        self._balance = self._balance_reflexes()
        self.validate()

    def _balance_reflexes(self):
        """The balance reflexes of a gait table with a "reflex" entry (the balanced gait)."""
        reflex = self.gait.get("reflex")
        if reflex is None:
            return None
        from robots.compliant.gait import BalanceReflexes, ReflexConfig

        control_dt = max(1, round(self.control_period_s / self.dt)) * self.dt
        return BalanceReflexes(ReflexConfig(**reflex), control_dt, self._stance_vec)

    def with_dt(self, dt: float) -> "NAO":
        return NAO(replace(self.settings, dt=dt), self._gait_table)

    def urdf(self) -> str:
        return nao_urdf()

    def load(self, client, position, orientation) -> int:
        flags = client.URDF_USE_INERTIA_FROM_FILE
        if self.settings.self_collision:
            flags |= (
                client.URDF_USE_SELF_COLLISION | client.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS
            )
        body = load_urdf(client, self.urdf(), "nao_", position, orientation, flags)
        self._configure_links(client, body)
        return body

    def _configure_links(self, client, body: int) -> None:
        names = link_indices(client, body)
        for link in names.values():
            client.changeDynamics(body, link, lateralFriction=self.settings.foot_friction)
        client.changeDynamics(body, -1, lateralFriction=self.settings.foot_friction)
        spin = self.gait.get("foot_spinning_friction")
        if spin:
            for foot in self.foot_links:
                client.changeDynamics(body, names[foot], spinningFriction=spin)
        if self.settings.self_collision:  # legs collide with each other, never with the arms
            legs = [i for n, i in names.items() if not n.endswith("_arm")]
            for arm in (names["l_arm"], names["r_arm"]):
                for leg in legs:
                    client.setCollisionFilterPair(body, body, arm, leg, 0)

    def prepare(self, client, body, joint_ids) -> None:
        # the trial resets joints to the stance; velocity servos need nothing else
        if self._balance is not None:
            self._balance.reset()

    def cpg_config(self):
        import cpg

        return nao_cpg_config(cpg, self.stance, self.gait)

    def reflexes(self, sensors, q_target: np.ndarray) -> np.ndarray:
        """Flat-foot reflex: each ankle pitch also cancels its hip and knee deviation from the
        stance, so the sole stays parallel to the torso's transverse plane (which the CPG's
        inertial adjustment keeps near level); the CPG's own ankle term (its inertial offset and
        any ankle rhythm) is kept on top.  Off with NAOSettings(foot_flat=False).  The stepping
        gait adds the weight-shift reflex (:meth:`shift_weight`); the balanced gait's balance
        reflexes (robots.compliant.gait.BalanceReflexes) act first, so the flat-foot reflex also
        levels a sole placed by them."""
        if self._balance is not None:
            q_target = self._balance(sensors, q_target)
        out = self._flat_foot(q_target) if self.settings.foot_flat else q_target
        gain = self.gait.get("weight_shift_gain")
        return self.shift_weight(out, q_target, gain) if gain else out

    def _flat_foot(self, q_target: np.ndarray) -> np.ndarray:
        out, stance = plain_floats(q_target), self._stance_list  # cheaper than 6 numpy calls
        for hip, knee, ankle in self._legs:
            out[ankle] -= (out[hip] - stance[hip]) + (out[knee] - stance[knee])
        return np.array(out)

    def shift_weight(self, out: np.ndarray, q_cpg: np.ndarray, gain: float) -> np.ndarray:
        """Weight-shift reflex: both hip rolls move the pelvis over the stance leg by gain × half
        the difference of the knees' CPG flexions (left knee lifted -> pelvis to the right), and
        each ankle roll mirrors its hip roll, so the soles stay flat in roll."""
        out = np.array(out, dtype=float)
        knee = np.subtract(q_cpg, self._stance_vec)[self._knee_idx]
        out[self._hip_roll_idx] += gain * (knee[0] - knee[1]) / 2
        hip_roll = out[self._hip_roll_idx] - self._stance_vec[self._hip_roll_idx]
        out[self._ankle_roll_idx] = self._stance_vec[self._ankle_roll_idx] - hip_roll
        return out

    def motor_voltage(self, q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Normalised voltage u in [-1, 1] from the board's proportional position loop."""
        return np.array(self._voltages(plain_floats(q_target), plain_floats(q)))

    def _voltages(self, q_target: list[float], q: list[float]) -> list[float]:
        """``motor_voltage`` as plain floats: the same IEEE operations as numpy's elementwise
        ones, in the same order, cheaper at 12 joints (NaN passes the clip, as in np.minimum)."""
        kp, u = self.settings.position_gain_per_rad, []
        for target, angle in zip(q_target, q, strict=True):
            v = (target - angle) * kp
            u.append(1.0 if v > 1.0 else -1.0 if v < -1.0 else v)
        return u

    def command(self, client, body, joint_ids, q_target, q, qd) -> np.ndarray:
        """Apply the DC motor law τ = τ_stall·(u − qd/w0); returns the torque bounds used.

        The joint torques actually applied (the solver may use less than the bound) are read back
        by the trial after the step (``applied_torque_readback``); those enter the energy.
        """
        if self.settings.servo == "pybullet":
            client.setJointMotorControlArray(
                body,
                joint_ids,
                client.POSITION_CONTROL,
                targetPositions=q_target,
                forces=self._stall,
            )
            return self._stall
        u = self._voltages(plain_floats(q_target), plain_floats(q))
        if self.settings.speed_torque_limit:
            bound = [
                stall * abs(v - speed * inv)
                for stall, v, speed, inv in zip(
                    self._stall_list, u, plain_floats(qd), self._inv_w_list
                )
            ]
        else:
            bound = self._stall_list
        client.setJointMotorControlArray(
            body,
            joint_ids,
            client.VELOCITY_CONTROL,
            targetVelocities=[w * v for w, v in zip(self._w_max_list, u)],
            forces=bound,
        )
        return np.array(bound)


# cpg activity (+ = flexion, see cpg.config) -> NAO joint axis: hip pitch, ankle pitch and shoulder
# flex towards negative angles.  Rolls: cpg.config reads a positive hip-roll activity as "the pelvis
# sways over this leg"; with cpg's default wiring that activity peaks while this leg *swings*
# (measured: at the left leg's mid-swing the left roll activity is positive), so we map it the
# other way round, abduction positive (left +, right −), which sways the pelvis over the stance leg;
# each ankle roll mirrors its hip roll to keep the sole flat.  (Both mappings were searched; only
# this one walked.)
NAO_FLEXION_SIGN: dict[str, int] = {
    "l_hip_roll": 1,
    "l_hip_pitch": -1,
    "l_knee": 1,
    "l_ankle_pitch": -1,
    "l_ankle_roll": -1,
    "r_hip_roll": -1,
    "r_hip_pitch": -1,
    "r_knee": 1,
    "r_ankle_pitch": -1,
    "r_ankle_roll": 1,
    "l_shoulder_pitch": -1,
    "r_shoulder_pitch": -1,
}


def nao_cpg_config(cpg_module, stance: dict[str, float], gait: dict | None = None):
    """The NAO's base CPG configuration: stance, axis signs, amplitudes and sensory gains."""
    gait = NAO_GAIT if gait is None else gait
    joints = cpg_module.JOINTS
    from cpg.config import CPGConfig

    config = CPGConfig(
        stance=tuple(stance[n] for n in joints),
        flexion_sign=tuple(NAO_FLEXION_SIGN[n] for n in joints),
        amplitude=tuple(gait["amplitude"][n[2:]] for n in joints),
        fall_ankle_gain=gait["fall_ankle_gain"],
        lateral_fall_gain=gait["lateral_fall_gain"],
        ankle_pitch_kp=gait["ankle_pitch_kp"],
        ankle_pitch_ki=gait["ankle_pitch_ki"],
        target_torso_pitch=gait["target_torso_pitch"],
    )
    phase = gait.get("pitch_pf_phase_deg")
    if phase is None:
        return config
    pitches = ("hip_pitch", "ankle_pitch")
    source = tuple(phase if n[2:] in pitches else s for n, s in zip(joints, config.pf_source))
    return replace(config, pf_source=source)
