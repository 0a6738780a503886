"""python -m studies.design — the compliant humanoid's design search, reproducible.

The compliant robot walks from 21 design constants (``robots.compliant.gait.GaitConstants``, the
gains of ``ReflexConfig`` and ``ImpedanceConfig.kp`` and ``kd``; ``DESIGN`` below). This study searches them
with the project's ``cmaes`` (``hybrid.make``) through the project's runner
(``hybrid.runner.run``): every design is one runner trial, logged in ``trials.jsonl`` with its
constants.

The box: each constant in [c (1 - span), c (1 + span)] (by |c| for a negative one) around the
robot's current constants c (``--span``, default 0.25), so the current design is the box centre
and CMA-ES starts there (``x0="center"``). The search refines and validates the current design;
it is not a search from scratch (the first search of these constants was a feasibility script
outside the repository, see ``robots/compliant/gait.py``).

OBJECTIVE (one design = one trial; every simulation is counted):

1. *stand*: zero CPG modulation (all weights 0) for the trial length: the robot must stay up.
2. *walk*: the reference gait (``REFERENCE_GAIT``, REPORT_SPACE unit point: the regression
   walker of tests/robots/test_compliant.py) with the flagship's task: 3 m inside a ±1 m lane,
   no fall for the whole 20 s trial.
3. only if both succeed, the reference gait under the whole perturbation set
   (``robots.spec.Perturbations()``: friction x0.8 / x1.2, 2 parameter jitters, 2 noisy starts,
   a 0.1 m/s lateral push, dt 1/1000 s, a walk of 3x the trial length), its random draws seeded
   by the runner's trial seed.

A design succeeds when 1 and 2 succeed; its reward is then

    held / n  +  0.5 · steady(3x walk)  +  v

(held / n: share of the perturbation set held; steady: ``robots.strides`` rule on the long walk;
v: the nominal walk's speed in m/s, a tie-break); robustness dominates, then steadiness, then
speed. A failed design's reward is its mean survival share (stand and walk) in [0, 1]; ``cmaes``
ranks every success above every failure.

At the end the current design (the box centre) and the best design are scored again with the
same seed (the run seed), and ``design.json`` holds the objective, the command, both scores,
the best design's constants by group and ``better``: whether the best design scored above the
current one. ``--quick`` is a smoke run (2 designs of 2 s trials, no perturbation set).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields, replace

import numpy as np

from hybrid import Outcome
from robots.compliant import CompliantHumanoid, ImpedanceConfig
from robots.compliant.gait import GaitConstants, ReflexConfig
from robots.spec import Perturbations, TrialSpec
from robots.strides import RULE, check_rule
from robots.trial import run_trial
from studies.lib import common, robustness
from studies.lib.learning import LearningRun, best_record
from studies.lib.search_study import SearchStudy, main_of

# (group, field) of every design constant; group is the dataclass holding it on the robot.
DESIGN: tuple[tuple[str, str], ...] = (
    *(("gait", f.name) for f in fields(GaitConstants)),
    *(
        ("reflex", name)
        for name in (
            "torso_hip_gain",
            "target_torso_pitch",
            "torso_roll_gain",
            "placement_pos_gain",
            "placement_vel_gain",
            "lateral_pos_gain",
            "lateral_vel_gain",
            "target_speed",
            "heading_gain",
            "lane_gain",
        )
    ),
    ("impedance", "kp"),
    ("impedance", "kd"),
)
REFERENCE_GAIT = (
    0.16817794095601424,
    0.09467207905932151,
    0.26307656905915433,
    0.17081585541086208,
)
STAND = (0.0, 0.0, 0.0, 0.0)
STEADY_WEIGHT = 0.5
GROUPS = {"gait": GaitConstants, "reflex": ReflexConfig, "impedance": ImpedanceConfig}


def current_constants() -> dict[str, dict[str, float]]:
    """The robot's design constants now, by group."""
    defaults = {g: cls() for g, cls in GROUPS.items()}
    out: dict[str, dict[str, float]] = {g: {} for g in GROUPS}
    for group, name in DESIGN:
        out[group][name] = float(getattr(defaults[group], name))
    return out


def constants_of(unit, span: float) -> dict[str, dict[str, float]]:
    """The design constants of a unit-box point (0.5 = the current constants)."""
    unit = np.asarray(unit, dtype=float)
    if unit.shape != (len(DESIGN),) or not np.all((unit >= 0) & (unit <= 1)):
        raise ValueError(f"a design is {len(DESIGN)} numbers in [0, 1], got {unit.tolist()!r}")
    base = current_constants()
    out: dict[str, dict[str, float]] = {g: {} for g in GROUPS}
    for (group, name), u in zip(DESIGN, unit):
        c = base[group][name]
        out[group][name] = c + (2.0 * u - 1.0) * span * abs(c)
    return out


def robot_of(constants: dict[str, dict[str, float]]) -> CompliantHumanoid:
    return CompliantHumanoid(
        impedance=replace(ImpedanceConfig(), **constants["impedance"]),
        reflex=replace(ReflexConfig(), **constants["reflex"]),
        gait=replace(GaitConstants(), **constants["gait"]),
    )


@dataclass(frozen=True)
class DesignTrial:
    """The runner's trial over the design box: ``trial(unit, seed) -> Outcome`` (picklable)."""

    span: float = 0.25
    duration_s: float = 20.0
    target_m: float = 3.0
    lane_m: float = 1.0
    perturb: bool = True

    def __post_init__(self):
        if not (
            isinstance(self.span, (int, float))
            and math.isfinite(self.span)
            and 0.0 < self.span < 1.0
        ):
            raise ValueError(f"span must be a number in (0, 1), got {self.span!r}")

    def spec(self, params, seed: int, robust: Perturbations | None = None) -> TrialSpec:
        return TrialSpec(
            robot="compliant",
            space="report",
            params=tuple(params),
            duration_s=self.duration_s,
            target_m=self.target_m,
            lane_m=self.lane_m,
            seed=int(seed),
            settle_s=self.duration_s,
            robust=robust,
        )

    def physical(self, unit) -> dict:
        c = constants_of(unit, self.span)
        return {name: c[group][name] for group, name in DESIGN}

    def __call__(self, unit, seed: int) -> Outcome:
        robot = robot_of(constants_of(unit, self.span))
        stand = run_trial(replace(self.spec(STAND, seed), target_m=1e-3, lane_m=self.lane_m), robot)
        walk = run_trial(self.spec(REFERENCE_GAIT, seed), robot)
        metrics = {
            "stand_survival_s": stand.survival_s,
            "stand_fell": stand.fell,
            "walk_success": walk.success,
            "walk_survival_s": walk.survival_s,
            "distance_m": walk.distance_m,
            "speed_mps": walk.speed_mps,
            "walk_steady": walk.steady,
            "simulations": 2,
        }
        if stand.fell or not walk.success:
            reward = (stand.survival_s + walk.survival_s) / (2.0 * self.duration_s)
            return Outcome(success=False, reward=float(reward), metrics=metrics)
        return Outcome(
            success=True, reward=self._robust_reward(robot, seed, walk, metrics), metrics=metrics
        )

    def _robust_reward(self, robot, seed: int, walk, metrics: dict) -> float:
        reward = float(walk.speed_mps)
        if not self.perturb:
            return reward
        res = run_trial(self.spec(REFERENCE_GAIT, seed, robust=Perturbations()), robot)
        perturbed = res.robust_runs[1:]
        held = sum(r["success"] for r in perturbed)
        long_walk = next((r for r in perturbed if r["variant"].startswith("walk x")), None)
        steady = bool(long_walk and long_walk["success"] and long_walk["steady"])
        metrics.update(
            held=f"{held}/{len(perturbed)}",
            long_walk_steady=steady,
            failed=[r["variant"] for r in perturbed if not r["success"]],
            simulations=metrics["simulations"] + len(res.robust_runs),
        )
        return held / len(perturbed) + STEADY_WEIGHT * steady + reward


def build_parser():
    parser = common.study_parser("python -m studies.design", __doc__.splitlines()[0], budget=48)
    parser.add_argument(
        "--span",
        type=common.finite_float,
        default=0.25,
        help="relative half-width of the box around the current constants, in (0, 1)",
    )
    common.add_batch_size_option(parser, 8, "designs per CMA-ES batch")
    return parser


def settings(args) -> dict:
    quick = common.quick_values(args, args.quick, budget=2, batch_size=2)
    budget, batch = quick["budget"], quick["batch_size"]
    duration = 2.0 if args.quick else 20.0
    return {
        "study": "design",
        "budget": budget,
        "seed": args.seed,
        "span": args.span,
        "duration_s": duration,
        "target_m": 3.0 if not args.quick else 0.05,
        "batch_size": batch,
        "perturb": not args.quick,
        "quick": bool(args.quick),
        "optimizer": "cmaes",
        "optimizer_options": {"x0": "center"},
        "stride_rule": RULE,  # the reward reads steady: older rules' folders are refused
    }


def make_trial(cfg: dict) -> DesignTrial:
    return DesignTrial(
        span=cfg["span"],
        duration_s=cfg["duration_s"],
        target_m=cfg["target_m"],
        perturb=cfg["perturb"],
    )


def plan_of(cfg: dict) -> LearningRun:
    return LearningRun(
        optimizer=cfg["optimizer"],
        dim=len(DESIGN),
        budget=cfg["budget"],
        seed=cfg["seed"],
        batch_size=cfg["batch_size"],
        options=cfg["optimizer_options"],
        timeout_s=1200.0,
    )


def check_settings(cfg: dict) -> None:
    check_rule(cfg.get("stride_rule"))
    make_trial(cfg)
    plan_of(cfg).make_optimizer()


def scored(trial: DesignTrial, unit, seed: int) -> dict:
    """A design scored once more (the validation of the run's best against the current one)."""
    out = trial(np.asarray(unit, dtype=float), seed)
    return {
        "success": out.success,
        "reward": out.reward,
        "metrics": dict(out.metrics),
        "constants": constants_of(unit, trial.span),
    }


def summarise(cfg: dict, result, trial: DesignTrial, command: str) -> dict:
    records = result.records
    successes = [r for r in records if r["success"]]
    best = best_record(records)
    baseline = scored(trial, np.full(len(DESIGN), 0.5), cfg["seed"])
    best_score = scored(trial, best["unit"], cfg["seed"])
    simulations = robustness.simulations(records)
    simulations += int(baseline["metrics"]["simulations"]) + int(
        best_score["metrics"]["simulations"]
    )
    return {
        "objective": OBJECTIVE,
        "command": command,
        "seed": cfg["seed"],
        "span": cfg["span"],
        "reference_gait": list(REFERENCE_GAIT),
        "trials": len(records),
        "successes": len(successes),
        "simulations": simulations,
        "best_trial": int(best["index"]),
        "best": best_score,
        "current": baseline,
        "better": bool(best_score["success"] and best_score["reward"] > baseline["reward"]),
    }


OBJECTIVE = (
    "success = stands still 20 s at zero modulation and the reference gait walks 3 m "
    "in a ±1 m lane without a fall for 20 s; reward = share of the perturbation set held "
    "at the reference gait + 0.5·(3x walk steady) + speed (m/s); a failure's reward is "
    "its mean survival share (stand, walk)"
)


def _banner(cfg: dict, trial: DesignTrial, out) -> str:
    return (
        f"design study: {len(DESIGN)} constants, ±{cfg['span']:g} around the current "
        f"ones, cmaes, budget {cfg['budget']}, seed {cfg['seed']} -> {out}"
    )


def report(summary: dict) -> str:
    rows = [
        (
            name,
            s["success"],
            s["reward"],
            s["metrics"].get("held", "-"),
            s["metrics"].get("long_walk_steady", "-"),
            s["metrics"]["speed_mps"],
        )
        for name, s in (
            ("current", summary["current"]),
            (f"best (trial {summary['best_trial']})", summary["best"]),
        )
    ]
    table = common.format_table(
        ("design", "success", "reward", "held", "3x walk steady", "speed m/s"), rows
    )
    verdict = "better than" if summary["better"] else "not better than"
    return (
        f"{table}\n{summary['successes']} of {summary['trials']} designs succeeded, "
        f"{summary['simulations']} simulations; the best design is {verdict} the current one"
    )


STUDY = SearchStudy(
    name="design",
    prog="python -m studies.design",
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
    # run the imported module, so the trial class in the run's identity is studies.design.*
    # whether the study was started with python -m or from Python (a resume then matches)
    from studies import design as _study  # noqa: PLW0406

    sys.exit(_study.main())
