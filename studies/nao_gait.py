"""python -m studies.nao_gait — a NAO gait's search for steady strides, reproducible.

The NAO's stepping gait (``robots.nao.NAO_STEPPING_GAIT``, ``NAOSettings(gait="stepping")``: the
weight-shift reflex) walks from 15 robot-side settings (``SETTINGS``: stance, CPG amplitudes,
sensory gains, the weight-shift gain, the pitch PF phase, sole spin friction) and the paper's 3
parameters (MN gain in pitch, in roll, sigma_s; ``robots.spec`` space "paper"). This study
searches all 18 with the project's ``cmaes`` (``hybrid.make``) through the project's runner
(``hybrid.runner.run``): every gait is one runner trial, logged in ``trials.jsonl`` with its
settings. ``--gait balanced`` searches the balanced gait's box instead (``NAO_BALANCED_GAIT``: 20
settings, ``BALANCED_SETTINGS``: its CPG and ankle-loop settings, the balance reflexes' gains and
the stepping gait's weight-shift reflex, absent (0) at the centre; 23 numbers with the paper's 3).
``--gait placed`` searches the stepping gait with the balance reflexes' sagittal foot placement
(``PLACED_BASE``: 20 settings, ``PLACED_SETTINGS``: the stepping gait's 15, the placement gains,
the target speed, torso feedback and steering; 23 numbers with the paper's 3).

The box (``BOXES``): each setting in [c - h, c + h] (its half-width h, clipped to ``LIMITS``)
around the gait's current value c, and each paper parameter in [p - 0.15, p + 0.15] (clipped to
[0, 1]) around the gait's walker (``robots.nao.NAO_STEPPING_WALKER``, ``NAO_BALANCED_WALKER``), so
the current gait is the box centre and CMA-ES starts there (``x0="center"``). ``--span`` scales
every h.

OBJECTIVE (one gait = ``WALKS`` walks on flat ground, no stop at the target; every simulation is
counted): the gait's paper parameters as they are, and jittered once by N(0, ``JITTER``) per
parameter (the perturbation set's jitter, drawn from the runner's trial seed), so a gait whose
walk breaks at a small change of its parameters scores low. A walk *holds* when it neither falls
nor leaves the ±0.5 m lane for its whole ``--duration``. A holding walk is scored on every
window of 10 consecutive strides (``robots.strides.STEADY_STRIDES``) ending after ``SKIP_S`` (the
walk's regime, not its start): what the stride verdict would be if the walk ended there. A
window's soft score is the product

    min(1, L / 0.06) × min(1, 0.08 / cv_T) × min(1, 0.12 / cv_L) × min(1, a / 0.9)   (in [0, 1])

(L: its mean stride length in m, cv_T / cv_L: the coefficients of variation of its stride times
and lengths, an undefined one scoring 0, a: the share of its strides the other foot's touch-down
splits, ``robots.strides.alternation``; the ``robots.strides`` rule asks for L >= 0.05, cv_T <=
0.10, cv_L <= 0.15, a >= 0.8, the terms saturate a margin inside it), and the walk's score is the
median window's soft score plus the share of its windows that pass the rule (in [0, 2]: a walk
whose verdict is steady wherever it ends scores 2). A product, not a sum (the objective before
version 0.3.5, ``OBJECTIVE_VERSION``): a sum let regular stepping in place score 3 of 4 with
strides of 5 mm, and the searches drifted there (measured: the placed box's best gaits after 48
trials); in a product no term can stand in for another. A gait succeeds when all its walks hold;
its reward is its walks' mean score. A failed gait's reward is its walks' mean survival share in
[0, 1]; ``cmaes`` ranks every success above every failure.

At the end the best gait (the best success, else the longest survivor) is walked once more for
the full ``--check-duration`` (120 s by default) at its parameters, and ``nao_gait.json`` holds the
objective, the command, the best trial, its gait table and parameters, that walk's stride report
(``steady`` by ``robots.strides``) and the box centre's score. ``--quick`` is a smoke run (2 gaits
of 2 s walks, a 2 s check).
"""

from __future__ import annotations

import copy
import math
import sys
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import checks
from hybrid import Outcome
from robots.nao import (
    NAO,
    NAO_BALANCED_GAIT,
    NAO_BALANCED_WALKER,
    NAO_STEPPING_GAIT,
    NAO_STEPPING_WALKER,
    NAOSettings,
)
from robots.spec import MAX_DURATION_S, TrialSpec
from robots.strides import (
    RULE,
    STEADY_STRIDES,
    check_rule,
    judge_window,
    touchdown_times,
)
from robots.trial import run_trial
from studies.lib import common, robustness
from studies.lib.learning import LearningRun, best_record
from studies.lib.search_study import SearchStudy, main_of

# (setting, half-width of its box): "amplitude.X" is the CPG amplitude of joint X.
SETTINGS: tuple[tuple[str, float], ...] = (
    ("stance_hip_pitch", 0.1),
    ("stance_knee", 0.15),
    ("stance_lean", 0.05),
    ("amplitude.hip_roll", 0.02),
    ("amplitude.hip_pitch", 0.15),
    ("amplitude.knee", 0.15),
    ("amplitude.ankle_pitch", 0.05),
    ("fall_ankle_gain", 0.4),
    ("lateral_fall_gain", 0.6),
    ("ankle_pitch_kp", 0.2),
    ("ankle_pitch_ki", 0.2),
    ("target_torso_pitch", 0.05),
    ("weight_shift_gain", 0.8),
    ("pitch_pf_phase_deg", 45.0),
    ("foot_spinning_friction", 0.01),
)
# the balanced gait's box (--gait balanced): its CPG settings, the inertial ankle loop whose limit
# cycle bounces both feet at about 4 Hz, the balance reflexes' gains, and the stepping gait's
# weight-shift reflex (weight_shift_gain), which the balanced table leaves out (0 at the centre)
BALANCED_SETTINGS: tuple[tuple[str, float], ...] = (
    ("stance_hip_pitch", 0.1),
    ("stance_knee", 0.15),
    ("stance_lean", 0.05),
    ("amplitude.hip_roll", 0.04),
    ("amplitude.hip_pitch", 0.1),
    ("amplitude.knee", 0.2),
    ("fall_ankle_gain", 0.5),
    ("lateral_fall_gain", 0.6),
    ("ankle_pitch_kp", 2.0),
    ("ankle_pitch_ki", 1.5),
    ("target_torso_pitch", 0.05),
    ("weight_shift_gain", 2.0),
    ("reflex.torso_hip_gain", 0.05),
    ("reflex.placement_pos_gain", 0.3),
    ("reflex.placement_vel_gain", 0.15),
    ("reflex.lateral_pos_gain", 0.07),
    ("reflex.lateral_vel_gain", 1.0),
    ("reflex.target_speed", 0.05),
    ("reflex.heading_gain", 0.5),
    ("reflex.knee_gate_share", 0.3),
)
# the placed gait's box (--gait placed): the stepping gait with the balance reflexes' sagittal
# foot placement (robots.compliant.gait.BalanceReflexes: a swing hip flexes further when the CoM is
# ahead of the support centre or faster than target_speed) and its hip-pitch amplitude x 1.5; every
# other reflex is off at the centre (steering and torso feedback are searched from 0).  The
# reflexes' torso-pitch target stays at the stepping gait's, while the box moves the ankle loop's
# (target_torso_pitch): torso_hip_gain then aims at a slightly different pitch than the ankles.  Why: in
# scratch walks of 30 s that gait alternated regularly (1.09 s, 3.5 cm strides, CVs 0.05 / 0.19)
# where the stepping gait's own 2.2-2.4 cm steps are the shortest of any NAO gait that steps.
SAGITTAL_REFLEX = {
    "torso_hip_gain": 0.0,
    "target_torso_pitch": NAO_STEPPING_GAIT["target_torso_pitch"],
    "torso_roll_gain": 0.0,
    "placement_pos_gain": 0.3,
    "placement_vel_gain": 0.0,
    "lateral_pos_gain": 0.0,
    "lateral_vel_gain": 0.0,
    "target_speed": 0.05,
    "heading_gain": 0.0,
    "lane_gain": 0.3,
    "speed_filter_s": 0.05,
    "modulation_ramp_s": 0.0,
    "knee_gate_share": 1.0,
    "foot_half_spacing_m": 0.05,
    "sole_levelling": False,
}
PLACED_BASE = {
    **NAO_STEPPING_GAIT,
    "amplitude": {
        **NAO_STEPPING_GAIT["amplitude"],
        "hip_pitch": 1.5 * NAO_STEPPING_GAIT["amplitude"]["hip_pitch"],
    },
    "reflex": SAGITTAL_REFLEX,
}
PLACED_SETTINGS: tuple[tuple[str, float], ...] = SETTINGS + (
    ("reflex.placement_pos_gain", 0.3),
    ("reflex.placement_vel_gain", 0.3),
    ("reflex.target_speed", 0.05),
    ("reflex.torso_hip_gain", 0.1),
    ("reflex.heading_gain", 0.5),
)
# hard limits of a setting (amplitudes, gains and friction are >= 0; the phase is in degrees)
LIMITS = {
    "amplitude.hip_roll": (0.0, 3.0),
    "amplitude.hip_pitch": (0.0, 3.0),
    "amplitude.knee": (0.0, 3.0),
    "amplitude.ankle_pitch": (0.0, 3.0),
    "fall_ankle_gain": (0.0, math.inf),
    "lateral_fall_gain": (0.0, math.inf),
    "ankle_pitch_kp": (0.0, math.inf),
    "ankle_pitch_ki": (0.0, math.inf),
    "weight_shift_gain": (0.0, math.inf),
    "pitch_pf_phase_deg": (-180.0, 180.0),
    "foot_spinning_friction": (0.0, math.inf),
    "reflex.torso_hip_gain": (0.0, math.inf),
    "reflex.placement_pos_gain": (0.0, math.inf),
    "reflex.placement_vel_gain": (0.0, math.inf),
    "reflex.lateral_pos_gain": (0.0, math.inf),
    "reflex.lateral_vel_gain": (0.0, math.inf),
    "reflex.target_speed": (0.0, math.inf),
    "reflex.heading_gain": (0.0, math.inf),
    "reflex.knee_gate_share": (0.0, 1.0),
}
PARAM_HALF_WIDTH = 0.15  # of each paper parameter's box (unit scale)


@dataclass(frozen=True)
class GaitBox:
    """One NAO gait's search box: the ``NAOSettings.gait`` it walks with, the table at its centre
    (``base``), the walker at its centre and the (setting, half-width) pairs searched."""

    gait: str
    base: dict
    walker: tuple[float, ...]
    settings: tuple[tuple[str, float], ...]

    @property
    def dim(self) -> int:
        return len(self.settings) + 3


BOXES = {
    "stepping": GaitBox("stepping", NAO_STEPPING_GAIT, NAO_STEPPING_WALKER, SETTINGS),
    "balanced": GaitBox(
        "balanced",
        {**NAO_BALANCED_GAIT, "weight_shift_gain": 0.0},
        NAO_BALANCED_WALKER,
        BALANCED_SETTINGS,
    ),
    "placed": GaitBox("stepping", PLACED_BASE, NAO_STEPPING_WALKER, PLACED_SETTINGS),
}
DIM = BOXES["stepping"].dim
JITTER = 0.005  # robots.spec.Perturbations' parameter jitter
WALKS = 2  # the parameters as they are, and jittered once
SKIP_S = 10.0
LENGTH_GOAL_M, TIME_CV_GOAL, LENGTH_CV_GOAL, ALTERNATION_GOAL = 0.06, 0.08, 0.12, 0.9
STEADY_WEIGHT = 1.0
# which objective scored a folder's gaits: a resume of a folder scored by another is refused
OBJECTIVE_VERSION = "0.3.5: the product of the window terms"


def _get(gait: dict, key: str) -> float:
    group, _, name = key.rpartition(".")
    return float((gait[group] if group else gait)[name])


def gait_of(
    unit, span: float = 1.0, box: GaitBox = BOXES["stepping"]
) -> tuple[dict, tuple[float, ...]]:
    """The gait table and paper parameters of a unit-box point (0.5 = the box's centre)."""
    unit = np.asarray(unit, dtype=float)
    if unit.shape != (box.dim,) or not np.all((unit >= 0) & (unit <= 1)):
        raise ValueError(f"a gait is {box.dim} numbers in [0, 1], got {unit.tolist()!r}")
    base = box.base
    gait = copy.deepcopy(base)
    for (key, half), u in zip(box.settings, unit):
        lo, hi = LIMITS.get(key, (-math.inf, math.inf))
        value = min(hi, max(lo, _get(base, key) + (2.0 * u - 1.0) * span * half))
        group, _, name = key.rpartition(".")
        (gait[group] if group else gait)[name] = value
    params = tuple(
        float(min(1.0, max(0.0, p + (2.0 * u - 1.0) * span * PARAM_HALF_WIDTH)))
        for p, u in zip(box.walker, unit[len(box.settings) :])
    )
    return gait, params


def stride_windows(result, skip_s: float = SKIP_S) -> list[dict]:
    """Every window of ``robots.strides.STEADY_STRIDES`` consecutive strides ending after
    ``skip_s``: its mean stride length (m), the CVs of its stride times and lengths (None when
    undefined) and ``steady``, the ``robots.strides`` rule on it (what the verdict would be if
    the walk ended there)."""
    n = STEADY_STRIDES
    strides = list(
        zip(result.stride_feet, result.stride_end_s, result.stride_times_s, result.stride_lengths_m)
    )
    touchdowns = touchdown_times(strides)
    out = []
    for k in range(n, len(strides) + 1):
        if strides[k - 1][1] <= skip_s:
            continue
        w = judge_window(strides[k - n : k], touchdowns)
        out.append(
            {
                "length_m": w["stride_length_mean_m"],
                "time_cv": w["stride_time_cv"],
                "length_cv": w["stride_length_cv"],
                "alternation": w["stride_alternation"],
                "steady": w["steady"],
            }
        )
    return out


def window_score(window: dict) -> float:
    """min(1, L / 0.06) × min(1, 0.08 / cv_T) × min(1, 0.12 / cv_L) × min(1, a / 0.9), in
    [0, 1] (an undefined CV scores 0)."""
    score = min(1.0, max(0.0, window["length_m"]) / LENGTH_GOAL_M)
    score *= min(1.0, window["alternation"] / ALTERNATION_GOAL)
    for key, goal in (("time_cv", TIME_CV_GOAL), ("length_cv", LENGTH_CV_GOAL)):
        cv = window[key]
        score *= 0.0 if cv is None else min(1.0, goal / max(cv, 1e-9))
    return float(score)


def walk_score(windows: list[dict]) -> float:
    """The objective's score of one holding walk, in [0, 2] (module docstring)."""
    if not windows:
        return 0.0
    median = float(np.median([window_score(w) for w in windows]))
    return median + STEADY_WEIGHT * float(np.mean([w["steady"] for w in windows]))


def _median(windows: list[dict], key: str) -> float | None:
    values = [w[key] for w in windows if w[key] is not None]
    return float(np.median(values)) if values else None


def _holds(result) -> bool:
    return not result.fell and result.failure_reason in ("", "short")


def walk_spec(params, duration_s: float, seed: int) -> TrialSpec:
    """The NAO's task walked for the whole ``duration_s`` (as ``python -m robots --whole``)."""
    return TrialSpec(
        robot="nao",
        params=tuple(float(p) for p in params),
        duration_s=duration_s,
        target_m=1.5,
        lane_m=0.5,
        settle_s=duration_s,
        stop_at_target=False,
        seed=int(seed),
    )


def walk(gait: dict, params, duration_s: float, seed: int = 0, name: str = "stepping"):
    """One walk of the NAO with the gait table ``gait`` (``name``: its NAOSettings.gait)."""
    return run_trial(walk_spec(params, duration_s, seed), NAO(NAOSettings(gait=name), gait))


@dataclass(frozen=True)
class GaitTrial:
    """The runner's trial over the gait box: ``trial(unit, seed) -> Outcome`` (picklable)."""

    span: float = 1.0
    duration_s: float = 30.0
    jitter: float = JITTER
    gait: ClassVar[str] = "stepping"  # the box searched (BOXES); a class per box keeps the
    # stepping study's stored identity unchanged

    @property
    def box(self) -> GaitBox:
        return BOXES[self.gait]

    def __post_init__(self):
        for name in ("span", "duration_s", "jitter"):
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and math.isfinite(v)
            if not ok or v < 0 or (v == 0 and name != "jitter"):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")

    def physical(self, unit) -> dict:
        gait, params = gait_of(unit, self.span, self.box)
        out = {key: _get(gait, key) for key, _ in self.box.settings}
        out.update(zip(("mn_gain_pitch_unit", "mn_gain_roll_unit", "sigma_s_unit"), params))
        return out

    def __call__(self, unit, seed: int) -> Outcome:
        gait, params = gait_of(unit, self.span, self.box)
        rng = np.random.default_rng(int(seed))
        jittered = np.clip(np.add(params, rng.normal(0.0, self.jitter, 3)), 0.0, 1.0)
        walks = [walk(gait, p, self.duration_s, seed, self.box.gait) for p in (params, jittered)]
        windows = [stride_windows(r) for r in walks]
        scores = [walk_score(w) for w in windows]
        metrics = {
            "survival_s": [r.survival_s for r in walks],
            "failure": [r.failure_reason for r in walks],
            "distance_m": [r.distance_m for r in walks],
            "n_strides": [r.n_strides for r in walks],
            "steady_windows": [
                float(np.mean([x["steady"] for x in w])) if w else 0.0 for w in windows
            ],
            "median_window_length_m": [_median(w, "length_m") for w in windows],
            "median_window_time_cv": [_median(w, "time_cv") for w in windows],
            "median_window_length_cv": [_median(w, "length_cv") for w in windows],
            "median_window_alternation": [_median(w, "alternation") for w in windows],
            "walk_scores": scores,
            "steady": [r.steady for r in walks],
            "simulations": len(walks),
        }
        if not all(_holds(r) for r in walks):
            share = np.mean([r.survival_s / self.duration_s for r in walks])
            return Outcome(success=False, reward=float(share), metrics=metrics)
        return Outcome(success=True, reward=float(np.mean(scores)), metrics=metrics)


@dataclass(frozen=True)
class BalancedGaitTrial(GaitTrial):
    """The runner's trial over the balanced gait's box (``--gait balanced``)."""

    gait: ClassVar[str] = "balanced"


@dataclass(frozen=True)
class PlacedGaitTrial(GaitTrial):
    """The runner's trial over the placed gait's box (``--gait placed``)."""

    gait: ClassVar[str] = "placed"


TRIALS = {"stepping": GaitTrial, "balanced": BalancedGaitTrial, "placed": PlacedGaitTrial}


def build_parser():
    parser = common.study_parser("python -m studies.nao_gait", __doc__.splitlines()[0], budget=240)
    parser.add_argument(
        "--span",
        type=common.finite_float,
        default=1.0,
        help="scale of every setting's box half-width (SETTINGS, BALANCED_SETTINGS, "
        "PLACED_SETTINGS), > 0",
    )
    parser.add_argument(
        "--gait",
        choices=tuple(BOXES),
        default="stepping",
        help="the NAO gait whose box is searched: its table and walker at the centre, its "
        "settings (SETTINGS, BALANCED_SETTINGS, PLACED_SETTINGS) around them",
    )
    parser.add_argument(
        "--duration",
        type=common.finite_float,
        default=30.0,
        help="length of each walk of a trial (s), > 0",
    )
    parser.add_argument(
        "--check-duration",
        type=common.finite_float,
        default=120.0,
        help="length of the best gait's final walk (s), > 0",
    )
    common.add_batch_size_option(parser, 12, "gaits per CMA-ES batch")
    return parser


def settings(args) -> dict:
    # a preset caps (min): a bad --duration is still refused; an option given keeps its value
    quick = common.quick_values(
        args, args.quick, budget=2, batch_size=2, duration=2.0, check_duration=2.0
    )
    budget, duration = quick["budget"], quick["duration"]
    check, batch = quick["check_duration"], quick["batch_size"]
    gait = {} if args.gait == "stepping" else {"gait": args.gait}  # older folders resume
    return {
        "study": "nao_gait",
        **gait,
        "budget": budget,
        "seed": args.seed,
        "span": args.span,
        "duration_s": duration,
        "check_duration_s": check,
        "batch_size": batch,
        "quick": bool(args.quick),
        "optimizer": "cmaes",
        "optimizer_options": {"x0": "center"},
        "stride_rule": RULE,  # the reward reads steady: older rules' folders are refused
        "objective_version": OBJECTIVE_VERSION,
    }


def make_trial(cfg: dict) -> GaitTrial:
    # a walk's own limit (TrialSpec.duration_s), refused before any trial runs
    checks.positive("--duration", cfg["duration_s"], MAX_DURATION_S)
    checks.positive("--check-duration", cfg["check_duration_s"], MAX_DURATION_S)
    return TRIALS[cfg.get("gait", "stepping")](span=cfg["span"], duration_s=cfg["duration_s"])


def plan_of(cfg: dict) -> LearningRun:
    return LearningRun(
        optimizer=cfg["optimizer"],
        dim=BOXES[cfg.get("gait", "stepping")].dim,
        budget=cfg["budget"],
        seed=cfg["seed"],
        batch_size=cfg["batch_size"],
        options=cfg["optimizer_options"],
        timeout_s=1200.0,
    )


def check_settings(cfg: dict) -> None:
    check_rule(cfg.get("stride_rule"))
    if cfg.get("objective_version") != OBJECTIVE_VERSION:
        raise ValueError(
            f"objective_version {cfg.get('objective_version')!r}: the folder's gaits were scored "
            f"by another objective; expected {OBJECTIVE_VERSION!r} (start the study in a new folder)"
        )
    make_trial(cfg)
    plan_of(cfg).make_optimizer()


def long_walk(gait: dict, params, duration_s: float, name: str = "stepping") -> dict:
    """The stride report of one walk of ``duration_s`` (the ``python -m robots --whole`` walk)."""
    r = walk(gait, params, duration_s, name=name)
    return {
        "survival_s": r.survival_s,
        "failure": r.failure_reason,
        "distance_m": r.distance_m,
        "max_lateral_m": r.max_lateral_m,
        "n_strides": r.n_strides,
        "stride_time_mean_s": r.stride_time_mean_s,
        "stride_length_mean_m": r.stride_length_mean_m,
        "stride_time_cv": r.stride_time_cv,
        "stride_length_cv": r.stride_length_cv,
        "stride_alternation": r.stride_alternation,
        "steady": r.steady,
    }


def summarise(cfg: dict, result, trial: GaitTrial, command: str) -> dict:
    records = result.records
    successes = [r for r in records if r["success"]]
    best = best_record(records)
    gait, params = gait_of(best["unit"], trial.span, trial.box)
    check = long_walk(gait, params, cfg["check_duration_s"], trial.box.gait)
    centre = trial(np.full(trial.box.dim, 0.5), cfg["seed"])
    simulations = robustness.simulations(records)
    return {
        "objective": OBJECTIVE,
        "command": command,
        "seed": cfg["seed"],
        "gait": trial.gait,
        "span": cfg["span"],
        "trials": len(records),
        "successes": len(successes),
        "simulations": simulations + 1 + int(centre.metrics["simulations"]),
        "best_trial": int(best["index"]),
        "best_reward": float(best["reward"]),
        "best_gait": gait,
        "best_params": list(params),
        "check": check,
        "centre": {"success": centre.success, "reward": centre.reward},
    }


OBJECTIVE = (
    "success = the gait's walks (its paper parameters, and jittered once by N(0, 0.005)) "
    "neither fall nor leave the ±0.5 m lane for the whole walk; reward = the walks' mean score: "
    "over the 10-stride windows ending after 10 s, the median of min(1, L/0.06) × "
    "min(1, 0.08/cv_T) × min(1, 0.12/cv_L) × min(1, alternation/0.9) plus the share of "
    "windows steady by the robots.strides rule; a failure's reward is its walks' mean survival "
    "share"
)


def _banner(cfg: dict, trial: GaitTrial, out) -> str:
    return (
        f"NAO gait study: {trial.box.dim} settings ({trial.gait} gait and paper parameters), "
        f"cmaes, budget {cfg['budget']}, seed {cfg['seed']}, {cfg['duration_s']:g} s walks "
        f"-> {out}"
    )


def report(summary: dict) -> str:
    c = summary["check"]
    rows = [
        (
            f"best (trial {summary['best_trial']})",
            summary["best_reward"],
            c["survival_s"],
            c["distance_m"],
            c["stride_length_mean_m"],
            c["stride_time_cv"],
            c["stride_length_cv"],
            c["stride_alternation"],
            c["steady"],
        )
    ]
    table = common.format_table(
        (
            "gait",
            "reward",
            "walked s",
            "distance m",
            "stride m",
            "time CV",
            "length CV",
            "alternation",
            "steady",
        ),
        rows,
    )
    return (
        f"{table}\n{summary['successes']} of {summary['trials']} gaits held both walks, "
        f"{summary['simulations']} simulations; params {summary['best_params']}"
    )


STUDY = SearchStudy(
    name="nao_gait",
    prog="python -m studies.nao_gait",
    build_parser=build_parser,
    settings=settings,
    check_settings=check_settings,
    make_trial=make_trial,
    plan_of=plan_of,
    banner=_banner,
    summarise=summarise,
    report=report,
)


def main(argv=None) -> int:
    return main_of(STUDY, argv)


if __name__ == "__main__":
    # run the imported module, so the trial class in the run's identity is studies.nao_gait.*
    from studies import nao_gait as _study  # noqa: PLW0406

    sys.exit(_study.main())
