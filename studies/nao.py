"""python -m studies.nao — the QARL paper's flat-terrain study (§IV) on our NAO model.

Four learning runs of the paper's success-failure learning, same seed: QARL on or off (rho = 1)
times adaptive vigilance (Algorithm 1) or a fixed s_vig = -0.15; 3 parameters (MN gain in pitch,
MN gain in roll, sigma_s), 5x5x5 maps, success = 1.5 m, quality = efficiency eta (eqs. 10-13),
rho in [0.1, 2.5]. Then the success-map neurons of the fixed-vigilance runs are evaluated as
trials (the paper's +60 % / +40 %). Figures 8-10 and a table of our numbers beside the paper's.

Documented choices: trials run in batches of --batch-size (the paper is sequential, batch 1; the
maps learn after every batch); the neuron comparison uses the fixed-vigilance pair (the paper
reports it before introducing vigilance adaptation, with the +16 % "without the auto-adjustable
vigilance"); a neuron whose trial fails counts with efficiency 0 for the best and is left out of
the worst (counted apart); --neuron-eval nearest is the cheaper proxy (efficiency of the nearest
successful trial, no new trials).
"""
from __future__ import annotations

import sys
from pathlib import Path

from robots.spec import TrialSpec
from studies import common, figures, robustness
from studies import paper_runs as pr
from studies.learning import LearningRun, best_success, execute, physical_of, success_maps
from studies.trials import RobotTrial

DESCRIPTION = __doc__.split("\n\n")[0] + (
    " Writes one sub-folder per variant, summary.json and PNG figures to --out, prints a table.")

# name: (QARL on, adaptive vigilance)
VARIANTS = {
    "qarl_adaptive": (True, True),
    "qarl_fixed": (True, False),
    "noqarl_adaptive": (False, True),
    "noqarl_fixed": (False, False),
}
NEURON_PAIR = ("qarl_fixed", "noqarl_fixed")
NEURON_EVALS = ("trial", "nearest")
NAMES = pr.PAPER_NAMES
PAPER = {"best_gain": 0.60, "worst_gain": 0.40, "ratio_adaptive": 1.0, "ratio_fixed": 0.65,
         "success_gain_fixed": 0.16}


def build_parser():
    parser = common.study_parser("python -m studies.nao", DESCRIPTION, budget=500)
    pr.add_paper_trial_options(parser)
    parser.add_argument("--neuron-eval", choices=NEURON_EVALS, default="trial",
                        help="evaluate every success-map neuron as a trial, or take the "
                             "efficiency of the nearest successful trial (cheaper proxy; --quick "
                             "uses it)")
    robustness.add_option(parser)
    return parser


def settings(args) -> dict:
    budget, duration, neuron_eval = args.budget, args.duration, args.neuron_eval
    if args.quick:
        budget, duration, neuron_eval = min(budget, 6), min(duration, 3.0), "nearest"
    return {"study": "nao", "robot": "nao", "space": "paper", "terrain": "flat",
            "target_m": args.target, "lane_m": 0.5, "duration_s": duration, "budget": budget,
            "batch_size": args.batch_size, "seed": args.seed, "quality": "efficiency",
            "neuron_eval": neuron_eval, "quick": bool(args.quick), "robust": bool(args.robust)}


def check_settings(cfg: dict) -> None:
    """A dry build of the trial and of every variant's optimizer (ValueError names a bad value)."""
    make_trial(cfg)
    if cfg["neuron_eval"] not in NEURON_EVALS:
        raise ValueError(f"neuron_eval={cfg['neuron_eval']!r}; expected one of {NEURON_EVALS}")
    for qarl, adaptive in VARIANTS.values():
        LearningRun(optimizer="qarl", dim=pr.PAPER_DIM, budget=cfg["budget"], seed=cfg["seed"],
                    batch_size=cfg["batch_size"],
                    options=pr.qarl_options(adaptive_reward=qarl, adaptive_vigilance=adaptive)).make_optimizer()


def make_trial(cfg: dict) -> RobotTrial:
    spec = TrialSpec(robot="nao", terrain=cfg["terrain"], params=(0.5, 0.5, 0.5), space="paper",
                     duration_s=cfg["duration_s"], target_m=cfg["target_m"],
                     lane_m=cfg["lane_m"], seed=0,
                     robust=robustness.perturbations(cfg.get("robust", False)))
    return RobotTrial(spec=spec, quality="efficiency")


def run_variant(name: str, cfg: dict, trial, out: Path, args, resume: bool):
    qarl, adaptive = VARIANTS[name]
    plan = LearningRun(optimizer="qarl", dim=pr.PAPER_DIM, budget=cfg["budget"],
                       seed=cfg["seed"], batch_size=cfg["batch_size"],
                       options=pr.qarl_options(adaptive_reward=qarl, adaptive_vigilance=adaptive))
    common.say(f"[nao] variant {name}: QARL {'on' if qarl else 'off'}, "
               f"{'adaptive' if adaptive else 'fixed'} vigilance, {cfg['budget']} trials")
    return execute(plan, trial, out / name, args, describe={**cfg, "variant": name},
                   resume=resume, physical=physical_of(cfg))


def variant_summary(result) -> dict:
    records = result.records
    best = best_success(records)
    status = result.optimizer.status()
    rec = result.optimizer.recommend()
    return {**pr.ratio_stats(records), "wall_s": result.wall_s,
            "trials": len(records), "simulations": robustness.simulations(records),
            "final_vigilance": status.get("vigilance"), "saturations": status.get("saturations"),
            "best_efficiency": None if best is None else best["metrics"].get("efficiency"),
            "best_trial": None if best is None else best["index"],
            "recommendation": None if rec is None else [float(v) for v in rec]}


CHECKED = "qarl_adaptive"    # the variant whose best trial and recommendation are re-run


def check_robustness(trial, result) -> dict:
    """The best trial and the recommendation of the ``CHECKED`` run under the perturbation set."""
    return robustness.check_run(trial, result, CHECKED, say=lambda t: common.say(f"[nao] {t}"))


def neuron_study(cfg: dict, trial, results: dict, out: Path, args) -> dict:
    """Best and worst success-map neuron efficiency of the QARL / no-QARL fixed-vigilance maps."""
    stats = {}
    for name in NEURON_PAIR:
        weights, _ = success_maps(results[name].optimizer)
        if not any(r["success"] for r in results[name].records):
            # never moved from its uniform initialisation: nothing learnt to evaluate
            stats[name] = {**pr.neuron_efficiency([]), "skipped": "the map learnt no success"}
            continue
        if cfg["neuron_eval"] == "trial":
            common.say(f"[nao] evaluating the {len(weights)} success-map neurons of {name}")
            evals = pr.evaluate_points(trial.result, weights, cfg["seed"], args.n_jobs,
                                       args.backend, cache=out / name / "neurons.json")
        else:
            evals = pr.nearest_success_efficiency(weights, results[name].records)
        stats[name] = pr.neuron_efficiency(evals)
    on, off = (stats[n] for n in NEURON_PAIR)
    return {"method": cfg["neuron_eval"], "maps": stats,
            "best_gain": pr.relative_change(on["best"], off["best"]),
            "worst_gain": pr.relative_change(on["worst_succeeding"], off["worst_succeeding"])}


def table_rows(summary: dict) -> list[dict]:
    v, n = summary["variants"], summary["neurons"]
    gain_fixed = pr.relative_change(v["qarl_fixed"]["successes"],
                                    v["noqarl_fixed"]["successes"])
    gain_adaptive = pr.relative_change(v["qarl_adaptive"]["successes"],
                                       v["noqarl_adaptive"]["successes"])
    method = "neurons run as trials" if n["method"] == "trial" else "proxy: nearest success"
    late = v["qarl_adaptive"]["late_from_trial"]
    return [
        {"quantity": "best success-map neuron efficiency, QARL vs not (%)",
         "ours": pr.percent(n["best_gain"]), "paper": "+60 %", "paper_value": 60.0,
         "tolerance": 20.0, "note": f"fixed vigilance; {method}"},
        {"quantity": "worst success-map neuron efficiency, QARL vs not (%)",
         "ours": pr.percent(n["worst_gain"]), "paper": "+40 %", "paper_value": 40.0,
         "tolerance": 20.0, "note": "succeeding neurons only; failing ones counted apart"},
        {"quantity": f"N_s/N_f, adaptive vigilance (mean from trial {late})",
         "ours": v["qarl_adaptive"]["mean_ratio_late"], "paper": "~1", "paper_value": 1.0,
         "tolerance": 0.2, "note": f"final {common._cell(v['qarl_adaptive']['final_ratio'])}"},
        {"quantity": f"N_s/N_f, fixed s_vig = -0.15 (mean from trial {late})",
         "ours": v["qarl_fixed"]["mean_ratio_late"], "paper": "0.65", "paper_value": 0.65,
         "tolerance": 0.15, "note": f"final {common._cell(v['qarl_fixed']['final_ratio'])}"},
        {"quantity": "change in successes with QARL, fixed vigilance (%)",
         "ours": pr.percent(gain_fixed), "paper": "+16 %", "paper_value": 16.0,
         "tolerance": 10.0, "note": f"{v['qarl_fixed']['successes']} vs "
                                    f"{v['noqarl_fixed']['successes']} successes"},
        {"quantity": "change in successes with QARL, adaptive vigilance (%)",
         "ours": pr.percent(gain_adaptive), "paper": "-", "note": "not in the paper"},
    ]


def draw(cfg: dict, results: dict, out: Path) -> list[Path]:
    budget = cfg["budget"]
    qarl = results["qarl_fixed"].records
    checkpoints = [("after the 4th success", None)] + [
        (f"after {k} trials", k) for k in (50, 150) if k < budget] + [
        (f"after {budget} trials", budget)]
    paths = [figures.reward_spheres(pr.reward_panels(qarl, checkpoints), NAMES,
                                    out / "fig8_rewards.png",
                                    title="QARL, fixed vigilance: successes sized by reward rho "
                                          "(paper Fig. 8)")]
    maps = {}
    for name, label in (("noqarl_fixed", "without QARL (rho = 1)"),
                        ("qarl_fixed", "with QARL")):
        weights, _ = success_maps(results[name].optimizer)
        maps[label] = (weights, pr.success_units(results[name].records))
    paths.append(figures.success_maps_3d(maps, NAMES, out / "fig9_success_maps.png",
                                         title="success maps on flat ground (paper Fig. 9)"))
    paths.append(figures.ratio_curves(
        {"adaptive vigilance": results["qarl_adaptive"].records,
         "fixed s_vig = -0.15": results["qarl_fixed"].records},
        out / "fig10_ratio.png", title="N_s/N_f on flat ground, QARL on (paper Fig. 10)",
        reference={"paper adaptive ~1": 1.0, "paper fixed 0.65": 0.65}))
    for name, result in results.items():
        paths.append(figures.cumulative_counts(result.records, out / name / "counts.png",
                                               title=f"nao flat / {name}"))
    return paths


def main(argv=None) -> int:
    return common.run_study(_main, argv, "python -m studies.nao")


def _main(argv=None) -> int:
    args, out, cfg, resume, watch = common.begin_study(build_parser(), argv, "nao", settings,
                                                       check=check_settings)
    trial = make_trial(cfg)
    common.say(f"nao study (QARL paper §IV): 4 variants x {cfg['budget']} trials on flat ground, "
               f"target {cfg['target_m']} m in {cfg['duration_s']} s -> {out}")
    results = {name: run_variant(name, cfg, trial, out, args, resume) for name in VARIANTS}
    summary = {"study": "nao", "settings": cfg,
               "variants": {name: variant_summary(r) for name, r in results.items()}}
    summary["neurons"] = neuron_study(cfg, trial, results, out, args)
    summary["robustness"] = check_robustness(trial, results[CHECKED])
    summary["simulations"] = (sum(v["simulations"] for v in summary["variants"].values())
                              + summary["robustness"]["simulations"])
    figures = draw(cfg, results, out)
    return pr.finish(summary, cfg, table_rows(summary), PAPER, figures, out, watch)


if __name__ == "__main__":
    # run the imported module, so classes stored in a run's identity are named studies.nao.*
    # whether the study was started with python -m or from Python (a resume then matches)
    from studies import nao as _study
    sys.exit(_study.main())
