"""python -m studies.atlas — the flagship study (the Atlas report, seed 001).

CMA-ES searches the compliant humanoid's narrow success region while the failure map learns from
survival time; once successes are found CMA-ES is switched off for good and pure QARL optimises
speed and energy inside the region (report §3.5). The report's 4 parameters: the RG->PF weights of
hip roll, hip pitch, knee and ankle pitch (report §3.5.1.3).

Seeds: --seed alone, or --seeds A-B|A,B,C; the first seed is the main run, with the figures and
the checks, and the optimizer, and with --compare every compared one, runs at each further seed
(summary.json 'seeds' and the printed table: each one's median and range over the seeds).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import cpg
import hybrid
from robots.registry import ROBOTS, task_defaults
from robots.spec import TrialSpec
from studies.lib import common, figures, robustness
from studies.lib.learning import (
    LearningRun,
    best_success,
    checked_options,
    compared_optimizers,
    execute,
    first_success,
    handoff_trial,
    option_arg,
    phase_records,
    physical_of,
    success_maps,
)
from studies.lib.trials import FAILURE_REWARDS, QUALITIES, RobotTrial

DESCRIPTION = __doc__.split("\n\n")[0] + (
    " Writes trials.jsonl, summary.json and PNG figures to --out and prints a table."
)

RECOMMENDATIONS = ("medoid", "deepest", "best")
DEFAULT_RECOMMENDATION = "medoid"
DEFAULT_HANDOFF = 1  # --handoff-successes: the hybrid's own default
DEFAULT_SUCCESS_RATIO = 4.0  # --success-ratio (docs/measurements.md)
DEFAULT_X0 = "random"  # --x0: the start plain cmaes draws from the same seed
HYBRIDS = ("hybrid", "hybrid_regions")  # the optimizers --x0 and --success-ratio set
RESUMABLE = ("check_robot",)  # options a --resume may give anew (the final check's robots)


def build_parser():
    parser = common.study_parser(
        "python -m studies.atlas", DESCRIPTION, budget=300, resume_may_change=RESUMABLE
    )
    parser.add_argument(
        "--robot",
        choices=sorted(ROBOTS),
        default="compliant",
        help="the compliant Atlas-sized humanoid (the report), its variants compliant_damped "
        "(twice the joint damping) and compliant_ground (damped, ankles following the ground's "
        "pitch), or the NAO",
    )
    parser.add_argument(
        "--optimizer", default="hybrid", help="optimizer from the registry (see hybrid.available())"
    )
    parser.add_argument(
        "--optimizer-option",
        type=option_arg,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an option of --optimizer (repeatable), VALUE a JSON literal "
        "(0.3, true, null) or a string, e.g. --optimizer nevergrad "
        "--optimizer-option optimizer=CMA; checked against the optimizer's "
        "declared options",
    )
    common.add_batch_size_option(
        parser,
        8,
        "trials asked and run per batch (the optimizer is told the budget "
        "and this batch size before its first ask)",
    )
    parser.add_argument(
        "--compare",
        action="store_true",
        help="also run hybrid, cmaes, qarl, random and every installed peer "
        "(optuna_tpe, optuna_cmaes, nevergrad: pip install "
        '"hybrid-qarl[peers]") with the same budget and seed, with their '
        "default options; curves side by side and a comparison table",
    )
    common.add_seeds_option(parser, None)
    parser.add_argument(
        "--compare-with",
        default=None,
        metavar="NAMES",
        help="comma-separated optimizers --compare runs beside --optimizer "
        "(default: hybrid, cmaes, qarl, random and every installed peer)",
    )
    parser.add_argument(
        "--probe",
        type=common.non_negative_int,
        default=100,
        help="uniform random parameter vectors tried to measure the share of the "
        "box that succeeds (0 = skip)",
    )
    parser.add_argument(
        "--target",
        type=common.finite_float,
        default=None,
        help="success distance in m (default 3 for compliant, 1.5 for nao)",
    )
    common.add_duration_option(parser)
    parser.add_argument(
        "--settle",
        type=common.finite_float,
        default=None,
        help="a success must still be up this many s after the finish line "
        "(default: to the end of the trial, i.e. no fall within the trial "
        "time; a walk that crosses the line in a forward runaway and falls "
        "later is a failure)",
    )
    parser.add_argument(
        "--quality",
        choices=sorted(QUALITIES),
        default="speed_energy",
        help="success reward: speed, efficiency (eq. 13) or speed with an energy term, v/(1+CoT)",
    )
    parser.add_argument(
        "--failure-reward",
        choices=sorted(FAILURE_REWARDS),
        default="survival_progress",
        help="failure reward: survival time (the report) or survival time plus, "
        "for a robot up for the whole trial, its progress towards the "
        "target in [0, 1] (so walking ranks above standing still; default)",
    )
    parser.add_argument(
        "--handoff-successes",
        type=common.positive_int,
        default=DEFAULT_HANDOFF,
        help="successes after which the hybrid's search phase ends and its region phase "
        "begins (1: the hybrid's own default; the report let CMA-ES run on for 'some "
        "amount of successful trials', 3 in --optimizer-option preset=paper)",
    )
    parser.add_argument(
        "--x0",
        choices=hybrid.X0_CHOICES,
        default=DEFAULT_X0,
        help="where the hybrids' search phase starts (hybrid, hybrid_regions: their x0 and "
        "evaluate_x0 options; the other optimizers start as they do): random, the uniform "
        "start plain cmaes draws from the same seed (the hybrid then asks cmaes's trials "
        "until its first success, so the two differ by the region phase alone), or center, "
        "the hybrid's own default, the box centre as the first trial (the study's default "
        "before version 0.3.10)",
    )
    parser.add_argument(
        "--success-ratio",
        type=common.finite_float,
        default=DEFAULT_SUCCESS_RATIO,
        help="the hybrids' region-phase target N_s / N_f (their target_success_ratio; the "
        "optimizer's own default is 6): a robot's fastest gait lies just short of a fall, "
        "and 4 spends the falls the flagship's goal (0.6 x CMA-ES's) leaves on the best gait "
        "(docs/measurements.md, 'The robot study's success ratio'; the study's default "
        "before version 0.3.11 was 6)",
    )
    parser.add_argument(
        "--recommendation",
        choices=RECOMMENDATIONS,
        default=DEFAULT_RECOMMENDATION,
        help="what recommend() of qarl / hybrid returns: the most central told "
        "success (medoid) or the one farthest from every failure "
        "(deepest) -- departures from the seeds, for a gait that survives "
        "perturbations -- or the paper's Sec. II-F neuron nearest the best "
        "trial (best); see hybrid/optimizers/qarl.py",
    )
    parser.add_argument(
        "--validate",
        type=common.non_negative_int,
        default=4,
        metavar="K",
        help="test the recommendation before trusting it: up to K candidates "
        "(recommendations(K) of the optimizer: for the medoid, the most central "
        "success, then in turn the successes farthest from every failure and the "
        "most central success of each other part of a k-means partition of the "
        "successes) re-run "
        "under the perturbation set with other random draws than the final check's; "
        "the first that holds every run is recommended, else the one that held most "
        "(0: the optimizer's recommend(); costs up to 10 K simulations)",
    )
    parser.add_argument(
        "--check-robot",
        default=None,
        metavar="NAMES",
        help="comma-separated registered robots on which the final check also re-runs the "
        "best trial and the recommendation (both sets), e.g. compliant_ground: the "
        "learned gaits taken to another robot; each must share --robot's parameter space",
    )
    robustness.add_option(parser)
    return parser


def settings(args) -> dict:
    """The study's identity: what a resume must match."""
    _check_flags(args)
    task = task_defaults(args.robot)
    space, target, lane = task.space, task.target_m, task.lane_m
    quick = common.quick_values(args, args.quick, budget=8, duration=3.0, probe=4)
    budget, duration, probe = quick["budget"], quick["duration"], quick["probe"]
    seeds = args.seeds or [args.seed]
    return {
        "study": "atlas",
        "robot": args.robot,
        "space": space,
        "target_m": args.target if args.target is not None else target,
        "lane_m": lane,
        "duration_s": duration,
        "budget": budget,
        "seed": seeds[0],
        "seeds": seeds,
        "probe": probe,
        "compare_with": _names(args.compare_with),
        "settle_s": duration if args.settle is None else args.settle,
        "optimizer": args.optimizer,
        "quality": args.quality,
        "compare": bool(args.compare),
        "optimizer_options": checked_options(
            args.optimizer, args.optimizer_option, len(_space({"space": space}).names)
        ),
        "batch_size": args.batch_size,
        "failure_reward": args.failure_reward,
        "handoff_successes": args.handoff_successes,
        "x0": args.x0,
        "success_ratio": args.success_ratio,
        "quick": bool(args.quick),
        "robust": bool(args.robust),
        "recommendation": args.recommendation,
        "validate": args.validate,
        "check_robots": _check_robots(args.check_robot, args.robot, space),
    }


def _check_flags(args) -> None:
    """Refuse a flag that no run of the study would use, or that --optimizer-option contradicts
    (a new study only: a stored one keeps the settings it ran with)."""
    if args.compare_with is not None and not args.compare:
        raise ValueError(f"--compare-with {args.compare_with!r}: needs --compare")
    runs = run_names(
        {
            "optimizer": args.optimizer,
            "compare": bool(args.compare),
            "compare_with": _names(args.compare_with),
        }
    )
    given = dict(args.optimizer_option or ())
    for flag, key, default, users in (
        ("--handoff-successes", "handoff_successes", DEFAULT_HANDOFF, ("hybrid",)),
        ("--recommendation", "recommendation", DEFAULT_RECOMMENDATION, ("hybrid", "qarl")),
        ("--success-ratio", "success_ratio", DEFAULT_SUCCESS_RATIO, HYBRIDS),
        ("--x0", "x0", DEFAULT_X0, HYBRIDS),
    ):
        value = getattr(args, key)
        if value == default:
            continue
        if not set(users) & set(runs):
            raise ValueError(
                f"{flag} {value}: no run of this study takes it (it sets {', '.join(users)})"
            )
        if key in given and given[key] != value and args.optimizer in users:
            raise ValueError(
                f"{flag} {value} and --optimizer-option {key}={given[key]!r}: give one of them"
            )
    if not args.success_ratio > 0:
        raise ValueError(f"--success-ratio {args.success_ratio:g}: expected a number > 0")
    ratio = given.get("target_success_ratio")
    if (
        ratio is not None
        and args.success_ratio != DEFAULT_SUCCESS_RATIO
        and ratio != args.success_ratio
    ):
        raise ValueError(
            f"--success-ratio {args.success_ratio:g} and --optimizer-option "
            f"target_success_ratio={ratio!r}: give one"
        )


def _check_robots(text: str | None, robot: str, space: str) -> list[str]:
    """``--check-robot``: registered robots other than ``robot`` with its parameter space (each
    once, in the order given)."""
    names = [] if text is None else _names(text, "--check-robot", "robot names")
    valid = [n for n in sorted(ROBOTS) if n != robot and task_defaults(n).space == space]
    for name in names:
        if name not in valid:
            expected = f"one of {valid}" if valid else "nothing: no other robot has that space"
            raise ValueError(
                f"--check-robot {name!r}: expected {expected} (the registered robots other "
                f"than --robot {robot} with its parameter space {space!r})"
            )
    return list(dict.fromkeys(names))


def _names(
    text: str | None, option: str = "--compare-with", noun: str = "optimizer names"
) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ValueError(f"{option} {text!r}: expected comma-separated {noun}")
    return names


def run_names(cfg: dict) -> list[str]:
    """The optimizers the study runs: --optimizer, then (with --compare) the compared ones."""
    if not cfg["compare"]:
        return [cfg["optimizer"]]
    if cfg.get("compare_with"):
        return list(dict.fromkeys([cfg["optimizer"], *cfg["compare_with"]]))
    return compared_optimizers(cfg["optimizer"])


def check_settings(cfg: dict) -> None:
    """A dry build of everything the study will run: its trial and its optimizers (raises
    ValueError naming a bad value), so bad settings fail before the folder is written."""
    for key, kind in (("optimizer_options", dict), ("check_robots", list)):
        if not isinstance(cfg.get(key, kind()), kind):
            raise ValueError(f"{key}={cfg[key]!r}: expected a {kind.__name__}")
    make_trial(cfg)
    names = [*run_names(cfg), "random"]
    for name in names:
        plan = LearningRun(
            optimizer=name,
            dim=_dim(cfg),
            budget=cfg["budget"],
            seed=cfg["seed"],
            options=optimizer_options(name, cfg),
        )
        plan.make_optimizer()


def make_trial(cfg: dict) -> RobotTrial:
    spec = TrialSpec(
        robot=cfg["robot"],
        terrain="flat",
        params=(0.5,) * _dim(cfg),
        space=cfg["space"],
        duration_s=cfg["duration_s"],
        target_m=cfg["target_m"],
        lane_m=cfg["lane_m"],
        seed=0,
        settle_s=cfg["settle_s"],
        robust=robustness.perturbations(cfg.get("robust", False)),
    )
    return RobotTrial(spec=spec, quality=cfg["quality"], failure_reward=cfg["failure_reward"])


def _dim(cfg: dict) -> int:
    return len(_space(cfg).names)


def _space(cfg: dict):
    return cpg.get_space(cfg["space"])


def optimizer_options(name: str, cfg: dict) -> dict:
    """``--handoff-successes`` and ``--recommendation`` for the hybrid (the recommendation for
    qarl too), ``search_candidates=1``, ``--x0`` and ``--success-ratio`` for every optimizer
    that has the option (the hybrids), then ``--optimizer-option`` for --optimizer."""
    # a study stored before --recommendation existed used the paper's recommendation
    options = (
        {"recommendation": cfg.get("recommendation", "best")} if name in ("hybrid", "qarl") else {}
    )
    if name == "hybrid":
        options["handoff_successes"] = cfg["handoff_successes"]
    if any(info.name == "search_candidates" for info in hybrid.options(name)):
        # survival time ranks the gaits that stand highest among the failures, away from the
        # walking gaits beside the falls: pre-selecting by it fell more often (docs/measurements.md)
        options["search_candidates"] = 1
    # --x0 for the hybrids (a study stored before it has no "x0": the hybrids' own start, the
    # box centre); an x0 of --optimizer-option is a start as --x0 gives it, with its evaluate_x0
    if "x0" in cfg and "search_candidates" in options:
        start = cfg["x0"]
        if name == cfg["optimizer"]:
            start = (cfg.get("optimizer_options") or {}).get("x0", start)
        options.update(x0=start, evaluate_x0=start == "center")
    # --success-ratio for the hybrids (a study stored before it has none: the optimizer's 6;
    # a preset of --optimizer-option sets its own ratio, e.g. the paper's 1)
    preset = (cfg.get("optimizer_options") or {}).get("preset", "default")
    if "success_ratio" in cfg and "search_candidates" in options:
        if name != cfg["optimizer"] or preset == "default":
            options["target_success_ratio"] = cfg["success_ratio"]
    if name == cfg["optimizer"]:
        options.update(cfg.get("optimizer_options") or {})
    return options


def run_one(name: str, cfg: dict, trial: RobotTrial, out: Path, args, resume: bool):
    plan = LearningRun(
        optimizer=name,
        dim=_dim(cfg),
        budget=cfg["budget"],
        seed=cfg["seed"],
        batch_size=cfg.get("batch_size", 8),
        options=optimizer_options(name, cfg),
    )
    describe = {**_learning_settings(cfg), "run_optimizer": name}
    return execute(
        plan, trial, out, args, describe=describe, resume=resume, physical=physical_of(cfg)
    )


def _learning_settings(cfg: dict) -> dict:
    """The settings that decide the trials (a run's stored description): not the final check's
    other robots, which ``--resume`` may change."""
    return {k: v for k, v in cfg.items() if k != "check_robots"}


def probe_share(cfg: dict, trial: RobotTrial, out: Path, args, resume: bool):
    """Uniform random draws: the measured share of the box that succeeds."""
    plan = LearningRun(
        optimizer="random", dim=_dim(cfg), budget=cfg["probe"], seed=cfg["seed"] + 10_000
    )
    result = execute(
        plan,
        trial,
        out,
        args,
        describe={**_learning_settings(cfg), "run_optimizer": "probe"},
        resume=resume,
        physical=physical_of(cfg),
    )
    n = len(result.records)
    successes = sum(r["success"] for r in result.records)
    return {
        "draws": n,
        "successes": successes,
        "share": successes / n if n else None,
        "simulations": robustness.simulations(result.records),
    }


def best_gait(trial: RobotTrial, record: dict, out: Path) -> dict:
    """Re-run the best success with a trace, a filmstrip (the report's Fig. 13, forward), an
    animated GIF with the camera following the robot and a stride plot."""
    from robots.strides import plot_strides

    filmstrip, gif = out / "best_gait_filmstrip.png", out / "best_gait.gif"
    res = trial.result(
        record["x"], seed=0, record=True, render=str(filmstrip), animate=str(gif), robust=None
    )
    figures.torso_trajectory(
        res.trace,
        out / "best_gait_torso.png",
        title=f"best gait: {res.distance_m:.2f} m at {res.speed_mps:.2f} m/s",
    )
    plot_strides(
        res,
        str(out / "best_gait_strides.png"),
        title=f"best gait (trial {record['index']}): strides",
    )
    return {
        "reproduced": bool(res.success),
        "filmstrip": str(filmstrip),
        "torso": str(out / "best_gait_torso.png"),
        "animation": str(gif),
        "strides": str(out / "best_gait_strides.png"),
        "n_strides": res.n_strides,
        "stride_time_cv": res.stride_time_cv,
        "stride_length_cv": res.stride_length_cv,
        "steady": res.steady,
        "stance_slip_share": res.stance_slip_share,
    }


def summarise(name: str, cfg: dict, result, space) -> dict:
    records = result.records
    best = best_success(records)
    handoff = handoff_trial(records)
    summary = {
        "robot": cfg["robot"],
        "optimizer": name,
        # what the optimizer ran with: the flags, a preset and --optimizer-option resolved
        "options": result.optimizer.options(),
        "trials": len(records),
        "simulations": robustness.simulations(records),
        "successes": sum(r["success"] for r in records),
        "failures": sum(not r["success"] for r in records),
        "crashed": sum(r.get("status", "ok") != "ok" for r in records),
        "first_success_trial": first_success(records),
        "handoff_trial": handoff,
        "wall_s": result.wall_s,
        "best": None,
        "recommendation": None,
        "furthest_m": max((r["metrics"].get("distance_m") or 0.0 for r in records), default=None),
        "longest_survival_s": max(
            (r["metrics"].get("survival_s") or 0.0 for r in records), default=None
        ),
    }
    if best is not None:
        m = best["metrics"]
        summary["best"] = {
            "trial": best["index"],
            "params": best["x"],
            "physical": best.get("physical"),
            "reward": best["reward"],
            "distance_m": m.get("distance_m"),
            "speed_mps": m.get("speed_mps"),
            "energy_J": m.get("energy_J"),
            "efficiency": m.get("efficiency"),
            "survival_s": m.get("survival_s"),
            "time_to_target_s": m.get("time_to_target_s"),
        }
    rec = result.optimizer.recommend()
    if rec is not None:
        summary["recommendation"] = [float(v) for v in rec]
    undone = result.optimizer.status().get("handoffs_undone")
    if undone:
        summary["handoffs_undone"] = undone
    if handoff is not None or undone:
        summary["phases"] = {
            phase: _phase_summary(phase_records(records, phase))
            for phase in ("cmaes", "qarl", "region")
            if phase_records(records, phase)
        }
    return summary


def _phase_summary(records) -> dict:
    best = best_success(records)
    return {
        "trials": len(records),
        "successes": sum(r["success"] for r in records),
        "failure_share": (
            sum(not r["success"] for r in records) / len(records) if records else None
        ),
        "best_reward": None if best is None else best["reward"],
        "best_speed_mps": None if best is None else best["metrics"].get("speed_mps"),
        "best_efficiency": None if best is None else best["metrics"].get("efficiency"),
    }


def draw(name: str, cfg: dict, result, out: Path, space) -> list[Path]:
    records = result.records
    handoff = handoff_trial(records)
    title = f"{cfg['robot']} / {name}"
    paths = [
        figures.reward_per_trial(
            records,
            out / "reward_per_trial.png",
            handoff_trial=handoff,
            title=f"{title}: reward per trial (report Fig. 12)",
            success_label=f"success reward ({cfg['quality']})",
        ),
        figures.cumulative_counts(
            records,
            out / "successes_failures.png",
            handoff_trial=handoff,
            title=f"{title}: successes, failures, N_s/N_f",
        ),
    ]
    if any(r.get("vigilance") is not None for r in records):
        paths.append(
            figures.vigilance_trace(
                records,
                out / "vigilance.png",
                handoff_trial=handoff,
                title=f"{title}: vigilance threshold",
            )
        )
    s_w, f_w = success_maps(result.optimizer)
    if s_w is not None:
        paths.append(
            figures.map_projections(
                records,
                s_w,
                f_w,
                space.names,
                out / "maps.png",
                title=f"{title}: success and failure maps",
            )
        )
    return paths


def main(argv=None) -> int:
    return common.run_study(_main, argv, "python -m studies.atlas")


def _main(argv=None) -> int:
    args, out, cfg, resume, watch = common.begin_study(
        build_parser(), argv, "atlas", settings, check=check_settings, resume_may_change=RESUMABLE
    )
    if resume and args.check_robot is not None:  # a resume may check on other robots
        cfg["check_robots"] = _check_robots(args.check_robot, cfg["robot"], cfg["space"])
        common.store_resume_settings(out, {"check_robots": cfg["check_robots"]}, args, RESUMABLE)
    trial = make_trial(cfg)
    space = _space(cfg)
    common.say(
        f"atlas study: {cfg['robot']} robot, {cfg['optimizer']}, budget {cfg['budget']}, "
        f"target {cfg['target_m']} m in {cfg['duration_s']} s -> {out}"
    )

    result = run_one(cfg["optimizer"], cfg, trial, out, args, resume)
    summary = summarise(cfg["optimizer"], cfg, result, space)
    figs = draw(cfg["optimizer"], cfg, result, out, space)
    best = best_success(result.records)
    if best is not None:
        summary["best_gait"] = best_gait(trial, best, out)
        figs += [
            Path(summary["best_gait"][k]) for k in ("filmstrip", "torso", "animation", "strides")
        ]

    if cfg["probe"]:
        summary["random_probe"] = probe_share(cfg, trial, out / "probe", args, resume)

    if cfg["compare"]:
        summary["compare"] = compare(cfg, trial, out, args, resume, result)
        figs.append(out / "compare.png")

    if len(cfg["seeds"]) > 1:
        summary["seeds"] = over_seeds(cfg, trial, out, args, resume, summary)

    summary["validation"] = validate_recommendation(
        trial, result.optimizer, cfg, summary, result.records
    )
    summary["robustness"] = check_robustness(trial, summary)
    for name in cfg.get("check_robots") or []:  # a study stored before 0.3.7 checked none
        summary["robustness"].setdefault("robots", {})[name] = check_on_robot(cfg, name, summary)
    summary["simulations_total"] = total_simulations(summary)
    summary["wall_s"] = watch.elapsed
    summary["figures"] = [str(p) for p in figs]
    summary["environment"] = common.summary_environment(out)
    common.write_json(out / "summary.json", summary)
    common.say()
    common.say(report(summary))
    common.say(f"\nfigures, trials.jsonl and summary.json are in {out}/")
    return 0


def validate_recommendation(
    trial: RobotTrial, optimizer, cfg: dict, summary: dict, records: list | None = None
):
    """``--validate K``: the recommendation chosen among the optimizer's K candidates by the
    perturbation set (``robustness.validate``); it replaces ``summary["recommendation"]``.
    With the run's ``records`` each candidate also gets its ``clearance``, its unit-box distance
    to the nearest failed trial (the deepest successes have the most). None (nothing run) with
    K = 0 or fewer than two candidates."""
    k = cfg.get("validate", 0)  # a study stored before --validate existed did not validate
    candidates = optimizer.recommendations(k) if k and summary["recommendation"] else []
    if len(candidates) < 2:
        return None
    common.say(f"validating the recommendation: up to {len(candidates)} candidates")
    validation = robustness.validate(trial, candidates)
    failed = [r["unit"] for r in records or [] if not r.get("success")]
    for c in validation["candidates"] if failed else []:
        unit = optimizer.to_unit(np.asarray([c["params"]], dtype=float))[0]
        c["clearance"] = float(np.min(np.linalg.norm(np.asarray(failed) - unit, axis=1)))
    summary["recommendation"] = validation["candidates"][validation["chosen"]]["params"]
    return validation


def check_robustness(trial: RobotTrial, summary: dict) -> dict:
    """The best trial and the recommendation re-run under the whole perturbation set, then under
    the held-out set (``robustness.HELDOUT_SET``)."""
    points = _check_points(summary)
    robustness.announce(points, say=common.say)
    return robustness.check(trial, points)


def check_on_robot(cfg: dict, robot: str, summary: dict) -> dict:
    """``check_robustness`` with the same points and the same draws on another robot."""
    points = _check_points(summary)
    if all(x is None for x in points.values()):
        common.say(f"nothing to re-run on robot {robot}: no success and no recommendation")
    else:
        common.say(f"re-running them on robot {robot}")
    return robustness.check(make_trial({**cfg, "robot": robot}), points)


def _check_points(summary: dict) -> dict:
    """The points the final check re-runs: the best trial and the recommendation (or None)."""
    best = summary["best"]["params"] if summary["best"] else None
    return {"best": best, "recommendation": summary["recommendation"]}


def total_simulations(summary: dict) -> int:
    """Every simulation the study ran: learning trials (with their robust re-runs), the random
    probe, the compared optimizers, the further seeds, the best-gait re-run, the validation of
    the recommendation and the robustness check (both sets, on every checked robot)."""
    total = summary["simulations"] + summary["robustness"]["simulations"]
    total += sum(r["simulations"] for r in summary["robustness"].get("robots", {}).values())
    total += (summary.get("validation") or {}).get("simulations", 0)
    total += 1 if "best_gait" in summary else 0
    total += (summary.get("random_probe") or {}).get("simulations", 0)
    total += sum(
        c.get("simulations", 0)
        for n, c in (summary.get("compare") or {}).items()
        if n != summary["optimizer"]
    )
    seeds = summary.get("seeds") or {"seeds": [], "per_seed": {}}
    total += sum(
        row["simulations"]
        for rows in seeds["per_seed"].values()
        for seed, row in rows.items()
        if seed != str(seeds["seeds"][0])
    )
    return total


def compare(cfg, trial, out: Path, args, resume: bool, main_result) -> dict:
    runs = {cfg["optimizer"]: main_result.records}
    rows = {cfg["optimizer"]: summarise(cfg["optimizer"], cfg, main_result, _space(cfg))}
    for name in run_names(cfg)[1:]:
        result = run_one(name, cfg, trial, out / "compare" / name, args, resume)
        runs[name] = result.records
        rows[name] = summarise(name, cfg, result, _space(cfg))
    figures.comparison_curves(
        runs, out / "compare.png", title=f"{cfg['robot']}: optimizers at budget {cfg['budget']}"
    )
    return {name: _row(s) for name, s in rows.items()}


SEED_FIELDS = ("first_success_trial", "successes", "failures", "best_speed_mps")


def _row(s: dict) -> dict:
    return {
        "first_success_trial": s["first_success_trial"],
        "successes": s["successes"],
        "failures": s["failures"],
        "simulations": s["simulations"],
        "best_speed_mps": s["best"]["speed_mps"] if s["best"] else None,
        "best_reward": s["best"]["reward"] if s["best"] else None,
    }


def over_seeds(cfg, trial, out: Path, args, resume: bool, summary: dict) -> dict:
    """Every run optimizer at every further seed, and each one's median and range over all."""
    first = summary.get("compare") or {cfg["optimizer"]: _row(summary)}
    per_seed = {name: {str(cfg["seed"]): first[name]} for name in run_names(cfg)}
    for seed in cfg["seeds"][1:]:
        seeded = {**cfg, "seed": seed}
        for name in run_names(cfg):
            common.say(f"[seeds] {name} at seed {seed}")
            result = run_one(
                name, seeded, trial, out / "seeds" / f"seed_{seed}" / name, args, resume
            )
            per_seed[name][str(seed)] = _row(summarise(name, seeded, result, _space(cfg)))
    return {
        "seeds": cfg["seeds"],
        "per_seed": per_seed,
        "spread": {name: seed_spread(rows, cfg["budget"]) for name, rows in per_seed.items()},
    }


def seed_spread(rows: dict, budget: int) -> dict:
    """Median, min and max over seeds; a run without a success counts its first success as
    budget + 1, censored: the median is None when half the runs or more found none (it would
    then lie at or beyond a value nobody measured, e.g. the mean of 4 and "none")."""
    out = {}
    for field in SEED_FIELDS:
        values = [r[field] for r in rows.values()]
        if field == "first_success_trial":
            median = common.censored_median(values)
            values = [budget + 1 if v is None else v for v in values]
        else:
            values = [v for v in values if v is not None]
            median = float(np.median(values)) if values else None
        out[field] = {
            "median": median,
            "min": min(values, default=None),
            "max": max(values, default=None),
        }
        if field == "first_success_trial":
            out[field]["censored_at"] = budget + 1  # min / max of a run without a success
    out["runs_without_success"] = sum(r["first_success_trial"] is None for r in rows.values())
    return out


def report(summary: dict) -> str:
    best = summary.get("best") or {}
    rows = [
        ("robot", summary["robot"]),
        ("optimizer", summary["optimizer"]),
        ("trials", summary["trials"]),
        ("simulations of those trials", summary["simulations"]),
        (
            "simulations in all (probe, re-runs, validation, check)",
            summary.get("simulations_total"),
        ),
        ("successes", summary["successes"]),
        ("failures", summary["failures"]),
        ("first success (trial)", summary["first_success_trial"]),
        ("handoff (trial)", summary["handoff_trial"]),
        ("best reward", best.get("reward")),
        ("best distance (m)", best.get("distance_m")),
        ("best speed (m/s)", best.get("speed_mps")),
        ("best energy E_e (J)", best.get("energy_J")),
        ("best efficiency (eq. 13)", best.get("efficiency")),
        ("furthest any trial got (m)", summary["furthest_m"]),
        ("longest survival (s)", summary["longest_survival_s"]),
        ("wall time of this session (s)", summary["wall_s"]),  # a resume: its own
    ]
    if summary.get("handoffs_undone"):
        rows.append(("handoffs taken back (isolated successes)", summary["handoffs_undone"]))
    probe = summary.get("random_probe")
    if probe:
        rows.append(("random draws that succeed", f"{probe['successes']}/{probe['draws']}"))
    for phase, p in (summary.get("phases") or {}).items():
        rows.append(
            (
                f"{phase} phase: trials / successes / best reward",
                f"{p['trials']} / {p['successes']} / {common._cell(p['best_reward'])}",
            )
        )
    text = common.format_table(("quantity", "value"), rows)
    rob = summary.get("robustness")
    if rob and rob["runs"]:
        text += "\n\n" + robustness.report(rob)
    for name, other in (rob or {}).get("robots", {}).items():
        if other["runs"]:
            text += "\n\n" + robustness.report(
                other, f"on robot {name}", f"on robot {name}, {robustness.HELDOUT_TITLE}"
            )
        else:
            text += f"\n\non robot {name}: nothing to re-run (no success, no recommendation)"
    validation = summary.get("validation")
    if validation:
        text += "\n\nvalidation of the recommendation (other random draws than the check's)\n"
        text += common.format_table(
            ("candidate", "held", "failed runs", "clearance", "chosen"),
            [
                (
                    i,
                    c["held"],
                    ", ".join(c["failed"]) or "-",
                    common._cell(c.get("clearance")),
                    "yes" if i == validation["chosen"] else "",
                )
                for i, c in enumerate(validation["candidates"])
            ],
        )
    if "compare" in summary:
        comp = [
            (n, c["first_success_trial"], c["successes"], c["failures"], c["best_speed_mps"])
            for n, c in summary["compare"].items()
        ]
        text += "\n\n" + common.format_table(
            ("optimizer", "first success", "successes", "failures", "best speed (m/s)"), comp
        )
    if "seeds" in summary:
        text += "\n\n" + seeds_table(summary["seeds"])
    return text


def seeds_table(seeds: dict) -> str:
    def cell(v):
        def shown(x):  # a run without a success: its censored first success, shown as such
            return "none" if x is not None and x == v.get("censored_at") else common._cell(x)

        if v["median"] is None and v["max"] is not None:
            if v["min"] == v.get("censored_at"):
                return "none in budget"
            return f"none in budget [{shown(v['min'])}, {shown(v['max'])}]"
        return f"{common._cell(v['median'])} [{shown(v['min'])}, {shown(v['max'])}]"

    rows = [
        (name, *(cell(sp[f]) for f in SEED_FIELDS), sp["runs_without_success"])
        for name, sp in seeds["spread"].items()
    ]
    title = f"over seeds {seeds['seeds']}: median [min, max]\n"
    return title + common.format_table(
        (
            "optimizer",
            "first success",
            "successes",
            "failures",
            "best speed (m/s)",
            "runs without success",
        ),
        rows,
    )


if __name__ == "__main__":
    # run the imported module, so classes stored in a run's identity are named studies.atlas.*
    # whether the study was started with python -m or from Python (a resume then matches)
    from studies import atlas as _study

    sys.exit(_study.main())
