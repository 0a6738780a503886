"""A trial whose walking pattern switches mid-walk, on an inertial cue (the paper, §V-VI, Fig. 13).

A *pattern* is what a terrain's success map gives the robot: a CPG parameter vector (normalised,
in the trial's space) and the ankle-pitch posture it was learnt with.  The paper (§V) initialises
"only the ankle pitch joint ... from stance position" on a slope; here a pattern's
``ankle_offset_rad`` is added to both ankle pitch joints of the robot's stance (negative = toes
up, the posture for an uphill slope; ``slope_ankle_offset(deg)`` gives the offset that keeps the
soles parallel to a slope with the legs and the torso as in the flat stance).  A pattern's
``torso_lean_rad`` (a departure, off by default: 0) is added to the torso pitch the CPG's inertial
ankle controller holds (``CPGConfig.target_torso_pitch``), + forward: ``slope_torso_lean(deg,
share)`` leans the torso into a slope by ``share`` of its angle, forward on an uphill and back on
a downhill, as a walker leans into a hill.

The trial walks with pattern A until the detector fires (``PitchDetector``: a signal, low-pass
filtered, beyond a threshold for a hold time), then blends linearly to pattern B
over ``switch_ramp_s`` (paper §VI: "switching occurs gradually").  During the ramp the CPG is rebuilt
from the blended parameters at each of ``blend_steps`` increments; its state (RG V and q, and
the integrators of its reflexes) carries over, so the rhythm continues through the switch.
Without ``after`` the trial is pattern A throughout, with its ankle posture (the slope studies
learn that way).

The detector's signal (``DetectorConfig.signal``): ``"torso_pitch"`` is the paper's inertial cue
(§VI: "when the torso pitch angle reaches a predefined threshold"). ``"ankle_correction"`` (a
departure, issue #17) is the slow (integral) part of the inertial ankle controller's output, the
shift of the ankles' centre of oscillation it applies to hold the torso pitch
(``ankle_correction``): that controller holds the torso near its target on any slope, so the
pitch shows a slope change only as a brief dip, while the correction's integral part moves by
about the slope angle and stays there.

It runs the same simulation loop as ``robots.trial.run_trial`` (by import: the world building,
the loop, the fall checks and the result are robots.trial's), with the switching controller in
place of the CPG network.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace

import numpy as np

import checks
from robots.registry import make_robot
from robots.spec import SPACE_DIMS, TrialResult, TrialSpec, validate_params
from robots.trial import simulate

DIRECTIONS = ("below", "above")  # of one threshold; a detector may also fire "outside" a band
DETECTOR_DIRECTIONS = DIRECTIONS + ("outside",)
SIGNALS = ("torso_pitch", "ankle_correction")
ANKLE_PITCH = ("l_ankle_pitch", "r_ankle_pitch")
MAX_ANKLE_OFFSET_RAD = 0.6
MAX_TORSO_LEAN_RAD = 0.5


def slope_ankle_offset(slope_deg: float) -> float:
    """Ankle-pitch offset (rad) that keeps the sole parallel to a slope of ``slope_deg``.

    NAO's ankle pitch axis is +y, toes up is negative: an uphill (+) slope needs toes up.
    """
    if (
        isinstance(slope_deg, bool)
        or not isinstance(slope_deg, (int, float))
        or not math.isfinite(slope_deg)
        or abs(slope_deg) >= 45
    ):
        raise ValueError(f"slope_deg must be a finite number in (-45, 45), got {slope_deg!r}")
    return -math.radians(slope_deg)


def slope_torso_lean(slope_deg: float, share: float) -> float:
    """Torso lean (rad, + forward) into a slope of ``slope_deg``: ``share`` (in [0, 1]) of its
    angle, forward on an uphill (+), back on a downhill (-); 0 on flat ground."""
    slope_ankle_offset(slope_deg)  # validates the slope
    checks.number("share", share, 0.0, 1.0)
    lean = float(share) * math.radians(slope_deg)
    if abs(lean) > MAX_TORSO_LEAN_RAD:
        raise ValueError(
            f"share={share!r} of a {slope_deg!r} deg slope leans {lean:.3f} rad: expected at "
            f"most {MAX_TORSO_LEAN_RAD} rad"
        )
    return lean


# ---------------------------------------------------------------------------------- detector
MAX_RAMP_S = 60.0  # the longest blend from one pattern to the next (switch_ramp_s)


@dataclass(frozen=True)
class DetectorConfig:
    """The terrain-change detector on ``signal`` (rad): the torso pitch (+ forward, the
    paper's) or the ankle controller's correction (+ dorsiflexion, ``ankle_correction``).

    Fires once the low-pass filtered signal (first order, time constant ``filter_s``) has
    stayed ``direction`` the ``threshold_rad`` for ``hold_s``; samples before ``arm_after_s``
    (the start-up transient) are ignored.  ``direction="outside"`` fires when the filtered
    signal has stayed outside the band [``lower_rad``, ``threshold_rad``] for ``hold_s``, either
    way: the pattern's walk has left the regime it knows, whichever way the new terrain moves
    the signal (``lower_rad`` is used only then).
    """

    threshold_rad: float = -0.12
    direction: str = "below"
    filter_s: float = 0.3
    hold_s: float = 0.2
    arm_after_s: float = 1.5
    signal: str = "torso_pitch"
    lower_rad: float | None = None

    def __post_init__(self):
        checks.number("threshold_rad", self.threshold_rad, -math.pi / 2, math.pi / 2)
        if self.direction not in DETECTOR_DIRECTIONS:
            raise ValueError(
                f"direction={self.direction!r} is not valid; expected one of "
                f"{list(DETECTOR_DIRECTIONS)}"
            )
        if self.direction == "outside":
            checks.number("lower_rad", self.lower_rad, -math.pi / 2, self.threshold_rad)
        elif self.lower_rad is not None:
            raise ValueError(
                f"lower_rad={self.lower_rad!r}: expected None unless direction='outside'"
            )
        checks.choice("signal", self.signal, SIGNALS)
        checks.number("filter_s", self.filter_s, 0.0, 10.0)
        checks.number("hold_s", self.hold_s, 0.0, 10.0)
        checks.number("arm_after_s", self.arm_after_s, 0.0, 3600.0)


class PitchDetector:
    """Runtime state of a ``DetectorConfig``: feed it (t, pitch) samples, read ``fired_at``."""

    def __init__(self, config: DetectorConfig):
        if not isinstance(config, DetectorConfig):
            raise ValueError(f"config must be a DetectorConfig, got {type(config).__name__}")
        self.config = config
        self.filtered: float | None = None
        self.fired_at: float | None = None
        self._beyond_since: float | None = None
        self._last_t: float | None = None

    def _beyond(self, value: float) -> bool:
        c = self.config
        if c.direction == "outside":
            return value < c.lower_rad or value > c.threshold_rad
        return value < c.threshold_rad if c.direction == "below" else value > c.threshold_rad

    def update(self, t: float, pitch: float) -> bool:
        """Feed one sample; True from the sample at which the detector fires on (the filter
        keeps running after it has fired: ``filtered`` stays the pitch one reads)."""
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        if self.filtered is None:
            self.filtered = float(pitch)
        else:
            tau = self.config.filter_s
            self.filtered += (dt / (tau + dt) if tau + dt > 0 else 1.0) * (pitch - self.filtered)
        if self.fired_at is not None:
            return True
        if t < self.config.arm_after_s or not self._beyond(self.filtered):
            self._beyond_since = None
            return False
        if self._beyond_since is None:
            self._beyond_since = t
        if t - self._beyond_since >= self.config.hold_s:
            self.fired_at = t
            return True
        return False


def filtered_extreme(
    trace: dict, direction: str, arm_after_s: float, until_s: float | None = None
) -> float | None:
    """The filtered pitch's extreme towards ``direction`` (its min for "below", max for "above")
    over the armed samples of a controller trace up to ``until_s``; None without any."""
    if direction not in DIRECTIONS:
        raise ValueError(
            f"direction={direction!r} is not valid; expected one of {list(DIRECTIONS)}"
        )
    values = [
        f
        for t, f in zip(trace["t"], trace["filtered"])
        if f is not None and t >= arm_after_s and (until_s is None or t <= until_s)
    ]
    if not values:
        return None
    return min(values) if direction == "below" else max(values)


def blend_weight(
    t: float, switch_t: float | None, switch_ramp_s: float, steps: int | None = None
) -> float:
    """Share of pattern B at time t: 0 before the switch, linear to 1 over switch_ramp_s after it
    (in ``steps`` equal increments when given: the CPG is rebuilt only when the share moves)."""
    if switch_t is None or t < switch_t:
        return 0.0
    if switch_ramp_s <= 0:
        return 1.0
    w = min(1.0, (t - switch_t) / switch_ramp_s)
    return w if steps is None else math.floor(w * steps + 1e-9) / steps


def blend(a, b, w: float) -> np.ndarray:
    """(1 - w) a + w b, elementwise."""
    return (1.0 - w) * np.asarray(a, dtype=float) + w * np.asarray(b, dtype=float)


# ------------------------------------------------------------------------------------- spec
@dataclass(frozen=True)
class Pattern:
    """A walking pattern: normalised CPG parameters, the ankle-pitch posture offset (rad) and the
    torso lean added to the ankle controller's torso-pitch target (rad, + forward)."""

    params: tuple[float, ...]
    ankle_offset_rad: float = 0.0
    torso_lean_rad: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "params", tuple(float(v) for v in self.params))
        validate_params(self.params, len(self.params))
        checks.number(
            "ankle_offset_rad", self.ankle_offset_rad, -MAX_ANKLE_OFFSET_RAD, MAX_ANKLE_OFFSET_RAD
        )
        checks.number(
            "torso_lean_rad", self.torso_lean_rad, -MAX_TORSO_LEAN_RAD, MAX_TORSO_LEAN_RAD
        )


@dataclass(frozen=True)
class SwitchingSpec:
    """``trial`` fixes robot, terrain, duration, target, seed, noise; its ``params`` are ignored
    in favour of ``before``'s.  ``after`` None: no switching (pattern ``before`` throughout)."""

    trial: TrialSpec
    before: Pattern
    after: Pattern | None = None
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    switch_ramp_s: float = 1.0
    blend_steps: int = 50  # increments of the linear blend over switch_ramp_s
    gait: str | None = None  # the NAO's gait table (robots.nao.NAO_GAITS); None: the registered

    def __post_init__(self):
        if not isinstance(self.trial, TrialSpec):
            raise ValueError(f"trial must be a TrialSpec, got {type(self.trial).__name__}")
        if self.gait is not None:
            from robots.nao import NAO_GAITS

            if self.gait not in NAO_GAITS or self.trial.robot != "nao":
                raise ValueError(
                    f"gait {self.gait!r}: expected one of {list(NAO_GAITS)} for robot 'nao', "
                    f"got robot {self.trial.robot!r}"
                )
        if self.trial.robust is not None:
            raise ValueError("a switching trial has no robust re-runs: set trial.robust=None")
        dim = SPACE_DIMS[self.trial.space]
        for name in ("before", "after"):
            pattern = getattr(self, name)
            if pattern is None and name == "after":
                continue
            if not isinstance(pattern, Pattern):
                raise ValueError(f"{name} must be a Pattern, got {pattern!r}")
            validate_params(pattern.params, dim)
        if not isinstance(self.detector, DetectorConfig):
            raise ValueError(f"detector must be a DetectorConfig, got {self.detector!r}")
        checks.number("switch_ramp_s", self.switch_ramp_s, 0.0, MAX_RAMP_S)
        if (
            isinstance(self.blend_steps, bool)
            or not isinstance(self.blend_steps, int)
            or not 1 <= self.blend_steps <= 10_000
        ):
            raise ValueError(f"blend_steps must be an int in [1, 10000], got {self.blend_steps!r}")


@dataclass(frozen=True)
class SwitchingResult:
    """The robot's TrialResult, the switch time (None: never switched) and the controller trace:
    t, pitch (sensor, rad), the ankle correction (rad), the detector's filtered signal, weight
    of pattern B, per control step."""

    result: TrialResult
    switch_time_s: float | None
    trace: dict = field(repr=False)

    def to_dict(self) -> dict:
        return {
            "result": self.result.to_dict(),
            "switch_time_s": self.switch_time_s,
            "trace": self.trace,
        }


# ------------------------------------------------------------------------------- controller
def ankle_correction(network) -> float:
    """The slow part of the inertial ankle controller's correction (rad, + dorsiflexion): the
    integral term of its PI on the torso pitch error (``cpg.network``: offset = -(kp e + ki
    integral of e)), i.e. the shift of the ankles' centre of oscillation it has learnt to hold
    the torso on this terrain. The proportional part follows every step's sway; the integral
    part averages it out and, on a new slope, moves by about the change in ankle angle the
    slope needs and stays there."""
    return -float(network.config.ankle_pitch_ki) * network.ankle_integral


def with_ankle_offset(robot, offset_rad: float):
    """A copy of ``robot`` whose stance has ``offset_rad`` added to both ankle pitch joints."""
    clone = copy.copy(robot)
    stance = dict(robot.stance)
    for name in ANKLE_PITCH:
        stance[name] = stance[name] + offset_rad
    clone.stance = stance
    clone.validate()
    return clone


class SwitchingController:
    """Stands in for the CPG network in the trial loop: ``step(dt, sensors) -> joint targets``."""

    def __init__(self, robot, space: str, spec: SwitchingSpec):
        from cpg.network import CPGNetwork
        from cpg.spaces import get_space

        self._network_class, self._space = CPGNetwork, get_space(space)
        self._base = robot.cpg_config()  # the robot with pattern A's ankle posture
        self._base_ankle = np.array([robot.stance[n] for n in ANKLE_PITCH])
        self._base_target = float(self._base.target_torso_pitch)
        self.before, self.after, self.switch_ramp_s = spec.before, spec.after, spec.switch_ramp_s
        self.blend_steps = spec.blend_steps
        self.detector = PitchDetector(spec.detector)
        self.network = self._network_for(0.0)
        self.weight = 0.0
        self.time = 0.0
        self.trace = {"t": [], "pitch": [], "correction": [], "filtered": [], "weight": []}

    @property
    def switch_time_s(self) -> float | None:
        return self.detector.fired_at if self.after is not None else None

    def _network_for(self, w: float):
        params = (
            self.before.params
            if self.after is None
            else blend(self.before.params, self.after.params, w)
        )
        config = self._space.to_config(np.clip(params, 0.0, 1.0), self._base)
        if self.after is not None and w > 0:
            shift = w * (self.after.ankle_offset_rad - self.before.ankle_offset_rad)
            ankles = self._base_ankle + shift
            config = config.with_joint_values("stance", **dict(zip(ANKLE_PITCH, ankles.tolist())))
        lean = self.before.torso_lean_rad
        if self.after is not None:
            lean += w * (self.after.torso_lean_rad - self.before.torso_lean_rad)
        if lean:
            config = replace(config, target_torso_pitch=self._base_target + lean)
        return self._network_class(config)

    def step(self, dt: float, sensors) -> np.ndarray:
        pitch = sensors.torso_pitch
        correction = ankle_correction(self.network)  # as of the last control step
        cue = pitch if self.detector.config.signal == "torso_pitch" else correction
        if cue is not None:
            self.detector.update(self.time, cue)
        if self.after is not None:
            w = blend_weight(
                self.time, self.detector.fired_at, self.switch_ramp_s, self.blend_steps
            )
            if w != self.weight:
                network = self._network_for(w)
                network.load_state_dict(self.network.state_dict())  # the rhythm carries on
                self.network, self.weight = network, w
        q = self.network.step(dt, sensors)
        values = (self.time, pitch, correction, self.detector.filtered, self.weight)
        for key, value in zip(self.trace, values):
            self.trace[key].append(None if value is None else float(value))
        self.time += dt
        return q


# ------------------------------------------------------------------------------------ trial
def _nao_with_gait(gait: str):
    from robots.nao import NAO, NAOSettings

    return NAO(NAOSettings(gait=gait))


def run_switching_trial(spec: SwitchingSpec) -> SwitchingResult:
    """Run ``spec`` with robots.trial's loop and return what happened, with the switch trace."""
    if not isinstance(spec, SwitchingSpec):
        raise ValueError(f"run_switching_trial needs a SwitchingSpec, got {type(spec).__name__}")
    base = replace(spec.trial, params=spec.before.params)
    robot = make_robot(base.robot) if spec.gait is None else _nao_with_gait(spec.gait)
    if base.dt is not None:
        robot = robot.with_dt(base.dt)
    robot = with_ankle_offset(robot, spec.before.ankle_offset_rad)
    controller = SwitchingController(robot, base.space, spec)
    # The pattern's posture, not robots.trial.initial_posture: the pattern sets the ankles.
    result = simulate(base, robot, controller, robot.stance_vector())
    return SwitchingResult(
        result=result, switch_time_s=controller.switch_time_s, trace=controller.trace
    )
