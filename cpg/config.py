"""Configuration of the CPG network: joints, the Fig. 7 wiring table and `CPGConfig`.

Sign conventions (body frame, independent of any URDF): every joint has a flexor cell F and an
extensor cell E; the network's joint *activity* is positive when F dominates.

- hip pitch: + = flexion (thigh forward);  knee: + = flexion (bending);
- ankle pitch: + = dorsiflexion (toes up);  shoulder pitch: + = flexion (arm forward);
- hip roll and ankle roll: + = "towards this leg's side" (the pelvis sways over this leg for the
  hip; the ankle roll follows its hip roll, so with the right `flexion_sign` it keeps the sole
  flat).

`CPGConfig.flexion_sign` maps each activity to the robot's joint axis (+1 or -1 per joint).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, fields
from typing import Tuple, Union

import numpy as np

import checks
from cpg.rg import linear_part_stable

JOINTS: Tuple[str, ...] = (
    "l_hip_roll",
    "l_hip_pitch",
    "l_knee",
    "l_ankle_pitch",
    "l_ankle_roll",
    "r_hip_roll",
    "r_hip_pitch",
    "r_knee",
    "r_ankle_pitch",
    "r_ankle_roll",
    "l_shoulder_pitch",
    "r_shoulder_pitch",
)
N_JOINTS = len(JOINTS)
CELLS: Tuple[str, ...] = ("F", "E")
N_NEURONS = 2 * N_JOINTS
ROLL_JOINTS: Tuple[str, ...] = ("l_hip_roll", "l_ankle_roll", "r_hip_roll", "r_ankle_roll")
ANKLE_PITCH_JOINTS: Tuple[str, ...] = ("l_ankle_pitch", "r_ankle_pitch")


def neuron_index(joint: str, cell: str) -> int:
    """Index of RG neuron (joint, cell) in the network's state vectors: 2 * joint + cell."""
    return 2 * _joint_index(joint) + _cell_index(cell)


def _joint_index(joint: str) -> int:
    if joint not in JOINTS:
        raise ValueError(f"unknown joint {joint!r}; expected one of {list(JOINTS)}")
    return JOINTS.index(joint)


def _cell_index(cell: str) -> int:
    if cell not in CELLS:
        raise ValueError(f"unknown cell {cell!r}; expected one of {list(CELLS)}")
    return CELLS.index(cell)


@dataclass(frozen=True)
class Synapse:
    """One RG -> RG connection: source neuron drives target neuron through tanh(V_source).

    sign +1 = excitation, -1 = inhibition; weight >= 0. The synaptic current enters eq. (7) as an
    extra injected current: tau_m dV/dt = -(fast(V) + q - i_inj - sum_j sign_j w_j tanh(V_j)).
    """

    source: Tuple[str, str]
    target: Tuple[str, str]
    sign: int
    weight: float

    def __post_init__(self) -> None:
        neuron_index(*self.source)
        neuron_index(*self.target)
        if self.source == self.target:
            raise ValueError(f"self-connection {self.source} is not allowed")
        if self.sign not in (-1, 1):
            raise ValueError(f"sign must be +1 or -1, got {self.sign!r}")
        _check_finite_range("weight", self.weight, 0.0, 5.0)


def _side_wiring(side: str, other: str, w_inter: float) -> list:
    """The Fig. 7 connections that start on one side (mirrored for the other side)."""
    hp, hr, kn = f"{side}_hip_pitch", f"{side}_hip_roll", f"{side}_knee"
    ap, ar, sh = f"{side}_ankle_pitch", f"{side}_ankle_roll", f"{side}_shoulder_pitch"
    return [
        # Stated in the paper (§III, Fig. 7): LH-P E excites RH-P F, inhibits LH-R E and LS-P E.
        Synapse((hp, "E"), (f"{other}_hip_pitch", "F"), +1, w_inter),
        Synapse((hp, "E"), (hr, "E"), -1, w_inter),
        Synapse((hp, "E"), (sh, "E"), -1, w_inter),
        # Our reading of the rest of Fig. 7 (the figure is not in the text), chosen for the gait:
        # knee flexes while the hip is not extending (swing),
        Synapse((hp, "E"), (kn, "F"), -1, w_inter),
        # ankle dorsiflexes while the hip extends (the sole stays flat in stance),
        Synapse((hp, "E"), (ap, "F"), +1, w_inter),
        # ankle roll follows its hip roll,
        Synapse((hr, "F"), (ar, "F"), +1, w_inter),
        # the pelvis sways over one leg at a time: the two hip rolls alternate.
        Synapse((hr, "F"), (f"{other}_hip_roll", "F"), -1, w_inter),
    ]


def default_wiring(w_intra: float = 0.5, w_inter: float = 0.3) -> Tuple[Synapse, ...]:
    """Fig. 7 coupling: mutual F<->E inhibition in every joint plus the inter-joint table."""
    intra = []
    for joint in JOINTS:
        intra.append(Synapse((joint, "F"), (joint, "E"), -1, w_intra))
        intra.append(Synapse((joint, "E"), (joint, "F"), -1, w_intra))
    inter = _side_wiring("l", "r", w_inter) + _side_wiring("r", "l", w_inter)
    return tuple(intra + inter)


def _check_finite_range(name: str, value, low: float, high: float) -> None:
    checks.number(name, value, low, high)


def _valid_pf_source(value) -> bool:
    if isinstance(value, str):
        return value in PF_SOURCES
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, (bool, np.bool_))
        and math.isfinite(value)
        and -180.0 <= value <= 180.0
    )


def pf_mix_angle(source) -> float:
    """The V/q mixing angle (rad) of a pf_source entry: "V" -> 0, "q" -> pi/2, phi deg -> phi."""
    if source == "V":
        return 0.0
    if source == "q":
        return math.pi / 2.0
    return math.radians(float(source))


def _per_joint(value: float) -> Tuple[float, ...]:
    return tuple(float(value) for _ in JOINTS)


# Defaults per joint, in JOINTS order.
_DEFAULT_AMPLITUDE = (0.10, 0.30, 0.35, 0.20, 0.08, 0.10, 0.30, 0.35, 0.20, 0.08, 0.30, 0.30)
_DEFAULT_RG_TO_PF = _per_joint(1.0)
# Which RG variable feeds each joint's PF layer: the slow current q lags V by ~90 deg, so hip pitch,
# ankle pitch and shoulders driven by q put knee flexion at mid-swing and the lateral sway (driven
# by V) over the stance leg at mid-stance.
_DEFAULT_PF_SOURCE = ("V", "q", "V", "q", "V", "V", "q", "V", "q", "V", "q", "q")
PF_SOURCES = ("V", "q")

# Ranges accepted by validation (generous, to keep all learner ranges inside).
SCALAR_RANGES = {
    "tau_m": (1e-3, 1.0),
    "tau_s": (1e-2, 20.0),
    "A_f": (0.05, 10.0),
    "sigma_f": (0.0, 10.0),
    "sigma_s": (0.0, 50.0),
    "E_s": (-10.0, 10.0),
    "i_inj": (-10.0, 10.0),
    "max_substep": (1e-4, 0.01),
    "q_to_pf_scale": (0.0, 100.0),
    "pf_alpha": (0.0, 100.0),
    "pf_theta": (-10.0, 10.0),
    "mn_alpha": (0.0, 100.0),
    "mn_theta": (-10.0, 10.0),
    "mn_gain_pitch": (0.0, 10.0),
    "mn_gain_roll": (0.0, 10.0),
    "fall_alpha": (0.0, 1e4),
    "fall_threshold": (0.0, 1.0),
    "fall_ankle_gain": (0.0, 10.0),
    "fall_hip_gain": (0.0, 10.0),
    "lateral_fall_gain": (0.0, 10.0),
    "es_alpha": (0.0, 1e3),
    "es_threshold": (0.0, 3.0),
    "es_gain": (0.0, 10.0),
    "as_threshold": (-3.0, 3.0),
    "as_release": (-3.0, 3.0),
    "as_gain": (0.0, 10.0),
    "target_torso_pitch": (-1.5, 1.5),
    "ankle_pitch_kp": (0.0, 10.0),
    "ankle_pitch_ki": (0.0, 100.0),
    "ankle_offset_max": (0.0, 1.5),
    "sway_entrainment_gain": (-500.0, 500.0),
    "sway_half_spacing_m": (0.0, 1.0),
}


@dataclass(frozen=True)
class CPGConfig:
    """All parameters of the network. Build variants with `dataclasses.replace(cfg, ...)`.

    Per-joint tuples are in `JOINTS` order. Angles in rad, times in s, CoM offsets in m.
    A sensory feedback is switched off by setting its gain to 0.
    """

    # Rhythm generator, eqs. (7)-(8); tau_s / tau_m = 20 as in the paper.
    tau_m: float = 0.05
    tau_s: float = 1.0
    A_f: float = 1.0
    sigma_f: float = 1.5
    sigma_s: float = 4.0
    E_s: float = 0.0
    i_inj: float = 0.0
    wiring: Tuple[Synapse, ...] = field(default_factory=default_wiring)
    max_substep: float = 1.0 / 480.0  # internal integration step bound (s), see cpg.rg
    # Pattern formation (report §2.1.2): PF = sigmoid(pf_alpha (w_RG->PF V + sensory - pf_theta)).
    pf_alpha: float = 2.0
    pf_theta: float = 0.0
    rg_to_pf: Tuple[float, ...] = _DEFAULT_RG_TO_PF
    # PF input per joint: "V" -> w V;  "q" -> w q_to_pf_scale q / sqrt(sigma_s);  a number phi
    # (degrees, -180..180) -> w (cos(phi) V + sin(phi) q_scaled): a phase lag of about phi between
    # the two (q lags V by ~85 deg), e.g. to tune when the sway or the knee lift happens (hip
    # rolls at -30 put the sway ~12 deg before mid-stance instead of ~28 deg after it).
    # The sqrt(sigma_s) normalisation is empirical: the limit-cycle swing of q grows like
    # sqrt(sigma_s) (sigma_f 1.5, A_f 1: ptp(q)/sqrt(sigma_s) = 0.43 +- 0.03 for sigma_s 1-16)
    # while V's stays ~1.87, so with the default scale both sources give a PF input of the same
    # size at every sigma_s and the MN gains stay the amplitude knobs. A documented departure:
    # the report feeds V only (pf_source all "V" reproduces that).
    pf_source: Tuple[Union[str, float], ...] = _DEFAULT_PF_SOURCE
    q_to_pf_scale: float = 4.3
    # Motor neurons (report §2.1.3): MN = sigmoid(mn_alpha (PF + sensory - mn_theta)).
    mn_alpha: float = 4.0
    mn_theta: float = 0.5
    mn_gain_pitch: float = 1.0  # paper's "motor neuron gain in pitch"
    mn_gain_roll: float = 1.0  # paper's "motor neuron gain in roll"
    # Joint command = stance + flexion_sign * (amplitude * activity [+ ankle offset]).
    amplitude: Tuple[float, ...] = _DEFAULT_AMPLITUDE  # rad per unit activity
    stance: Tuple[float, ...] = _per_joint(0.0)  # rad, robot-specific (robot side supplies it)
    flexion_sign: Tuple[int, ...] = tuple(1 for _ in JOINTS)
    # Fall forward / back (FF/FB) from com_x; fall left / right from com_y (report §2.1.4, PF).
    fall_alpha: float = 200.0  # 1/m, slope of the fall sensory neurons
    fall_threshold: float = 0.02  # m, |CoM offset| at which a fall neuron is half active
    fall_ankle_gain: float = 1.0
    fall_hip_gain: float = 0.0
    lateral_fall_gain: float = 0.0
    # Extensor / flexor sensory neurons ES/FS per joint (report §2.1.4, MN).
    es_alpha: float = 20.0  # 1/rad
    es_threshold: float = 0.4  # rad from stance (flexion-signed) at half activation
    es_gain: float = 0.3
    # Anterior extreme AS: hip flexion beyond as_threshold latches the knee-extension reflex until
    # the hip flexion falls below as_release (report §2.1.4).
    as_threshold: float = 0.25
    as_release: float = 0.0
    as_gain: float = 0.0
    # Inertial adjustment of the ankles' centre of oscillation (paper §V-VI): keeps the torso pitch
    # near target_torso_pitch: offset (dorsiflexion, rad) = -(kp e + ki integral e),
    # e = torso_pitch - target_torso_pitch, clipped to +-ankle_offset_max.
    target_torso_pitch: float = 0.0
    ankle_pitch_kp: float = 0.0
    ankle_pitch_ki: float = 0.0
    ankle_offset_max: float = 0.3
    # Phase entrainment to the lateral sway (a departure from the seeds, default off; see
    # feasibility checks: a compliant body walked only with its rhythm locked to its sway).
    # The lateral CoM offset y (m, + left) is injected as a current into the hip-roll RG neurons,
    # an extra term of eq. (7):  i_l_hip_roll,F = -i_l_hip_roll,E = +g y,
    # i_r_hip_roll,F = -i_r_hip_roll,E = -g y  (g = sway_entrainment_gain; 0 = off, either sign:
    # the sign sets whether the rhythm leads or lags the sway).  With sway_half_spacing_m > 0 and
    # contacts reported, y is referred to the feet's midpoint (the sensors give com_y against the
    # support centre, which jumps to a foot in single support): y = com_y -/+ half spacing.
    sway_entrainment_gain: float = 0.0
    sway_half_spacing_m: float = 0.0

    def __post_init__(self) -> None:
        for name, (low, high) in SCALAR_RANGES.items():
            _check_finite_range(name, getattr(self, name), low, high)
        self._check_per_joint("rg_to_pf", 0.0, 10.0)
        self._check_per_joint("amplitude", 0.0, 3.0)
        self._check_per_joint("stance", -math.pi, math.pi)
        if len(self.flexion_sign) != N_JOINTS or any(s not in (-1, 1) for s in self.flexion_sign):
            raise ValueError(
                f"flexion_sign must be {N_JOINTS} values of +1/-1, got {self.flexion_sign!r}"
            )
        if len(self.pf_source) != N_JOINTS or not all(map(_valid_pf_source, self.pf_source)):
            raise ValueError(
                f"pf_source must be {N_JOINTS} values, each one of "
                f"{list(PF_SOURCES)} or a phase in degrees in [-180, 180], "
                f"got {self.pf_source!r}"
            )
        if not all(isinstance(s, Synapse) for s in self.wiring):
            raise ValueError("wiring must be a tuple of Synapse")
        if not linear_part_stable(self.max_substep, self.tau_m, self.tau_s, self.sigma_s):
            raise ValueError(
                f"max_substep={self.max_substep} is too large for tau_m={self.tau_m}, "
                f"tau_s={self.tau_s}, sigma_s={self.sigma_s}: the integrator's linear "
                "part would be unstable (see cpg.rg); use a smaller max_substep"
            )
        if self.as_release > self.as_threshold:
            raise ValueError(
                f"as_release ({self.as_release}) must not exceed as_threshold ({self.as_threshold})"
            )
        # Coerce to plain floats and tuples so configs stay hashable, immutable and JSON-able.
        for name in SCALAR_RANGES:
            object.__setattr__(self, name, float(getattr(self, name)))
        for name in ("rg_to_pf", "amplitude", "stance"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        object.__setattr__(self, "flexion_sign", tuple(int(v) for v in self.flexion_sign))
        object.__setattr__(
            self, "pf_source", tuple(v if isinstance(v, str) else float(v) for v in self.pf_source)
        )
        object.__setattr__(self, "wiring", tuple(self.wiring))

    def _check_per_joint(self, name: str, low: float, high: float) -> None:
        values = getattr(self, name)
        try:
            values = tuple(values)
        except TypeError:
            raise ValueError(f"{name} must be a sequence of {N_JOINTS} numbers, got {values!r}")
        if len(values) != N_JOINTS:
            raise ValueError(
                f"{name} must have {N_JOINTS} values (one per joint in JOINTS), got {len(values)}"
            )
        for joint, v in zip(JOINTS, values):
            _check_finite_range(f"{name}[{joint}]", v, low, high)

    def per_joint(self, name: str) -> dict:
        """A per-joint tuple field as a {joint: value} dict (for reading configs)."""
        if name not in {f.name for f in fields(self)} or len(getattr(self, name)) != N_JOINTS:
            raise ValueError(f"{name!r} is not a per-joint field")
        return dict(zip(JOINTS, getattr(self, name)))

    def with_joint_values(self, name: str, **values: float) -> "CPGConfig":
        """Copy with some joints of a per-joint field replaced, e.g. stance, by joint name."""
        current = self.per_joint(name)
        for joint in values:
            _joint_index(joint)
        current.update(values)
        from dataclasses import replace

        return replace(self, **{name: tuple(current[j] for j in JOINTS)})
