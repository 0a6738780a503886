"""python -m studies.nao — the QARL paper's flat-terrain study (§IV) on our NAO model.

Four learning runs of the paper's success-failure learning, same seed: QARL on or off (rho = 1)
times adaptive vigilance (Algorithm 1) or a fixed s_vig = -0.15; 3 parameters (MN gain in pitch,
MN gain in roll, sigma_s), 5x5x5 maps, success = 1.5 m, quality = efficiency eta (eqs. 10-13),
rho in [0.1, 2.5]. Then the success-map neurons of the fixed-vigilance runs are evaluated as
trials (the paper's +60 % / +40 %). Figures 8-10 and a table of our numbers beside the paper's.

Seeds: every variant runs at each of --seeds (default 0-4), all runs side by side on the cores
(``hybrid.runner.many``) while each learns after every trial (--batch-size 1, the paper's loop);
each table row is the median and the range over the seeds and ``agree?`` follows
``studies.lib.paper_runs.AGREE_RULE``. The rows below the paper's are measured causes of its gaps:
the efficiency headroom of the walks our NAO model finds (the largest gain a success-map neuron
could show), the success share of --box-trials uniform draws of Omega (what a risky fixed
vigilance samples), and why Algorithm 1 hits the saturation rule (the share of trials asked
while N_s < N_f).

Documented choices: --batch-size other than 1 departs from the paper (the maps learn after each
batch); the neuron comparison uses the fixed-vigilance pair (the paper
reports it before introducing vigilance adaptation, with the +16 % "without the auto-adjustable
vigilance"); a neuron whose trial fails counts with efficiency 0 for the best and is left out of
the worst (counted apart); --neuron-eval nearest is the cheaper proxy (efficiency of the nearest
successful trial, no new trials).
"""

from __future__ import annotations

import sys
from pathlib import Path

from studies.lib import common, figures, robustness
from studies.lib import paper_runs as pr
from studies.lib.learning import (
    PlannedRun,
    best_success,
    execute_many,
    physical_of,
    success_maps,
)
from studies.lib.trials import RobotTrial, paper_trial

DESCRIPTION = __doc__.split("\n\n")[0] + (
    " Writes one sub-folder per variant, summary.json and PNG figures to --out, prints a table."
)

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
PAPER = {
    "best_gain": 0.60,
    "worst_gain": 0.40,
    "ratio_adaptive": 1.0,
    "ratio_fixed": 0.65,
    "success_gain_fixed": 0.16,
}

TERRAIN = "flat"  # of every learning run and the box draws


def build_parser():
    parser = common.study_parser("python -m studies.nao", DESCRIPTION, budget=500)
    pr.add_paper_trial_options(parser, box_terrain=TERRAIN)
    parser.add_argument(
        "--neuron-eval",
        choices=NEURON_EVALS,
        default="trial",
        help="evaluate every success-map neuron as a trial, or take the "
        "efficiency of the nearest successful trial (cheaper proxy; --quick "
        "uses it)",
    )
    robustness.add_option(parser)
    pr.add_gait_option(parser)
    return parser


def settings(args) -> dict:
    quick = common.quick_values(
        args,
        args.quick,
        budget=6,
        duration=3.0,
        neuron_eval="nearest",
        seeds=lambda seeds: seeds[:2],
        box_trials=3,
    )
    return {
        **pr.paper_settings(
            "nao",
            args,
            budget=quick["budget"],
            duration=quick["duration"],
            seeds=quick["seeds"],
            box=quick["box_trials"],
        ),
        "terrain": TERRAIN,
        "neuron_eval": quick["neuron_eval"],
    }


def check_settings(cfg: dict) -> None:
    """A dry build of the trial and of every variant's optimizer (ValueError names a bad value)."""
    make_trial(cfg)
    if cfg["neuron_eval"] not in NEURON_EVALS:
        raise ValueError(f"neuron_eval={cfg['neuron_eval']!r}; expected one of {NEURON_EVALS}")
    pr.check_paper_runs(cfg, VARIANTS.values())


def make_trial(cfg: dict) -> RobotTrial:
    spec = pr.paper_spec(cfg, cfg["terrain"])
    return paper_trial(spec, cfg.get("gait", "default"), quality="efficiency")


BOX = "box_uniform"  # the run of --box-trials uniform draws (optimizer "random")


def planned_runs(cfg: dict, trial, out: Path) -> dict:
    """{(seed, variant): PlannedRun} of every learning run, and (None, BOX) for the box draws."""
    runs = {}
    for seed in cfg["seeds"]:
        for name, (qarl, adaptive) in VARIANTS.items():
            runs[seed, name] = PlannedRun(
                pr.paper_plan(cfg, seed, qarl=qarl, adaptive=adaptive),
                trial,
                pr.seed_dir(out, seed) / name,
                {**cfg, "variant": name, "run_seed": seed},
            )
    if cfg["box_trials"]:
        runs[None, BOX] = PlannedRun(pr.box_plan(cfg), trial, out / BOX, {**cfg, "variant": BOX})
    return runs


def run_all(cfg: dict, trial, out: Path, args, resume: bool) -> dict:
    """Every learning run side by side: {(seed, variant): RunResult}."""
    runs = planned_runs(cfg, trial, out)
    common.say(
        f"[nao] {len(runs)} runs side by side: {len(VARIANTS)} variants x seeds "
        f"{cfg['seeds']} x {cfg['budget']} trials, batches of {cfg['batch_size']}"
        + (f", and {cfg['box_trials']} uniform box trials" if cfg["box_trials"] else "")
    )
    results = execute_many(list(runs.values()), args, resume=resume, physical=physical_of(cfg))
    return dict(zip(runs, results))


def variant_summary(result) -> dict:
    records = result.records
    best = best_success(records)
    status = result.optimizer.status()
    rec = result.optimizer.recommend()
    return {
        **pr.ratio_stats(records),
        "wall_s": result.wall_s,
        "trials": len(records),
        "simulations": robustness.simulations(records),
        "final_vigilance": status.get("vigilance"),
        "saturations": status.get("saturations"),
        **pr.saturation_causes(records),
        "best_efficiency": None if best is None else best["metrics"].get("efficiency"),
        "best_trial": None if best is None else best["index"],
        "recommendation": None if rec is None else [float(v) for v in rec],
    }


def box_summary(result) -> dict:
    """The uniform draws: their success share and the N_s/N_f it gives."""
    stats = pr.ratio_stats(result.records)
    stats["success_share"] = stats["successes"] / max(1, stats["trials"])
    return stats


CHECKED = "qarl_adaptive"  # the variant whose best trial and recommendation are re-run


def check_robustness(trial, result) -> dict:
    """The best trial and the recommendation of the ``CHECKED`` run under the perturbation set."""
    return robustness.check_run(trial, result, CHECKED, say=lambda t: common.say(f"[nao] {t}"))


def neuron_study(cfg: dict, trial, results: dict, out: Path, args) -> dict:
    """Per seed: best and worst success-map neuron efficiency of the QARL / no-QARL
    fixed-vigilance maps (eq. (13) of each neuron's own trial; all seeds' neurons side by side)."""
    evals, pending = {}, []
    for seed in cfg["seeds"]:
        for name in NEURON_PAIR:
            result = results[seed, name]
            weights, _ = success_maps(result.optimizer)
            if not any(r["success"] for r in result.records):
                evals[seed, name] = None  # never moved from its uniform start: nothing learnt
            elif cfg["neuron_eval"] == "trial":
                pending.append((seed, name, weights))
            else:
                evals[seed, name] = pr.nearest_success_efficiency(weights, result.records)
    if pending:
        common.say(
            f"[nao] evaluating {sum(len(w) for *_, w in pending)} success-map neurons "
            f"as trials ({len(pending)} maps)"
        )
        sets = [
            (trial.result, w, seed, pr.seed_dir(out, seed) / name / "neurons.json")
            for seed, name, w in pending
        ]
        for (seed, name, _), e in zip(
            pending, pr.evaluate_point_sets(sets, args.n_jobs, args.backend)
        ):
            evals[seed, name] = e
    return {
        seed: _neuron_gains(cfg, {n: evals[seed, n] for n in NEURON_PAIR}) for seed in cfg["seeds"]
    }


def _neuron_gains(cfg: dict, evals: dict) -> dict:
    stats = {
        n: (
            {**pr.neuron_efficiency([]), "skipped": "the map learnt no success"}
            if e is None
            else pr.neuron_efficiency(e)
        )
        for n, e in evals.items()
    }
    on, off = (stats[n] for n in NEURON_PAIR)
    return {
        "method": cfg["neuron_eval"],
        "maps": stats,
        "best_gain": pr.relative_change(on["best"], off["best"]),
        "worst_gain": pr.relative_change(on["worst_succeeding"], off["worst_succeeding"]),
        "p10_gain": pr.relative_change(on["p10_succeeding"], off["p10_succeeding"]),
    }


def efficiency_headroom(results: dict, seed: int, neurons: dict) -> dict:
    """What our robot's walks allow (a measured cause of the neuron rows): the best and the
    worst efficiency of every successful trial of the seed's four runs, and the gain the QARL
    map's best neuron would show if it sat on the best walk seen, over the no-QARL map's best."""
    etas = [
        r["metrics"].get("efficiency")
        for name in VARIANTS
        for r in results[seed, name].records
        if r["success"]
    ]
    etas = [float(e) for e in etas if e is not None]
    off_best = neurons["maps"][NEURON_PAIR[1]]["best"]
    best = max(etas) if etas else None
    return {
        "successes": len(etas),
        "best_walk": best,
        "worst_walk": min(etas) if etas else None,
        "walk_range": None if not etas or min(etas) <= 0 else best / min(etas),
        "headroom_gain": pr.relative_change(best, off_best),
    }


def seed_values(per_seed: dict) -> dict:
    """One seed's number for each table row."""
    v, n, h = per_seed["variants"], per_seed["neurons"], per_seed["headroom"]
    gain = {
        mode: pr.relative_change(v[f"qarl_{mode}"]["successes"], v[f"noqarl_{mode}"]["successes"])
        for mode in ("fixed", "adaptive")
    }
    adaptive = v["qarl_adaptive"]
    return {
        "best_gain": pr.percent(n["best_gain"]),
        "worst_gain": pr.percent(n["worst_gain"]),
        "p10_gain": pr.percent(n["p10_gain"]),
        "succeeding": tuple(_succeeding(n["maps"][name]) for name in NEURON_PAIR),
        "ratio_adaptive": adaptive["mean_ratio_late"],
        "ratio_fixed": v["qarl_fixed"]["mean_ratio_late"],
        "ratio_fixed_noqarl": v["noqarl_fixed"]["mean_ratio_late"],
        "success_gain_fixed": pr.percent(gain["fixed"]),
        "success_gain_adaptive": pr.percent(gain["adaptive"]),
        "headroom": pr.percent(h["headroom_gain"]),
        "walk_range": h["walk_range"],
        "saturations": adaptive["saturations"],
        "asked_behind": adaptive["asked_behind_share"],
        "saturated_asks": adaptive["saturated_ask_share"],
        "successes_fixed": (v["qarl_fixed"]["successes"], v["noqarl_fixed"]["successes"]),
    }


def table_rows(summary: dict) -> list[dict]:
    per = {seed: seed_values(s) for seed, s in summary["seeds"].items()}

    def values(key):
        return [per[seed][key] for seed in per]

    method = (
        "neurons run as trials"
        if summary["settings"]["neuron_eval"] == "trial"
        else "proxy: nearest success"
    )
    late = next(iter(summary["seeds"].values()))["variants"]["qarl_adaptive"]["late_from_trial"]
    counts = ", ".join(f"{a} vs {b}" for a, b in values("successes_fixed"))
    rows = [
        {
            "quantity": "best success-map neuron efficiency, QARL vs not (%)",
            "values": values("best_gain"),
            "paper": "+60 %",
            "paper_value": 60.0,
            "tolerance": 20.0,
            "note": f"fixed vigilance; {method}",
        },
        {
            "quantity": "worst success-map neuron efficiency, QARL vs not (%)",
            "values": values("worst_gain"),
            "paper": "+40 %",
            "paper_value": 40.0,
            "tolerance": 20.0,
            "note": "succeeding neurons only; failing ones counted apart",
        },
        {
            "quantity": f"N_s/N_f, adaptive vigilance (mean from trial {late})",
            "values": values("ratio_adaptive"),
            "paper": "~1",
            "paper_value": 1.0,
            "tolerance": 0.2,
            "note": "QARL on",
        },
        {
            "quantity": f"N_s/N_f, fixed s_vig = -0.15 (mean from trial {late})",
            "values": values("ratio_fixed"),
            "paper": "0.65",
            "paper_value": 0.65,
            "tolerance": 0.15,
            "note": "QARL on",
        },
        {
            "quantity": "change in successes with QARL, fixed vigilance (%)",
            "values": values("success_gain_fixed"),
            "paper": "+16 %",
            "paper_value": 16.0,
            "tolerance": 10.0,
            "note": f"successes per seed: {counts}",
        },
        {
            "quantity": "change in successes with QARL, adaptive vigilance (%)",
            "values": values("success_gain_adaptive"),
            "paper": "-",
            "note": "not in the paper",
        },
    ]
    return rows + cause_rows(summary, values)


def cause_rows(summary: dict, values) -> list[dict]:
    """Measured causes of the gaps (not the paper's numbers; agree? is '-')."""
    rows = [
        {
            "quantity": "cause: best walk seen over the no-QARL map's best neuron (%)",
            "values": values("headroom"),
            "paper": "-",
            "note": "the most the best-neuron row can reach on our walks (it needs 60)",
        },
        *_succeeding_rows(summary, values),
        {
            "quantity": "cause: 10th-percentile succeeding neuron's efficiency, QARL vs not (%)",
            "values": values("p10_gain"),
            "paper": "-",
            "note": "the worst-neuron row with a low quantile instead of the minimum",
        },
        {
            "quantity": "cause: efficiency range of the successful walks (max/min)",
            "values": values("walk_range"),
            "paper": "-",
            "note": "all 4 runs of a seed; the worst-neuron row's +40 % needs room below",
        },
        {
            "quantity": "cause: N_s/N_f without QARL, fixed s_vig = -0.15",
            "values": values("ratio_fixed_noqarl"),
            "paper": "-",
            "note": "the fixed-vigilance ratio with rho = 1",
        },
        {
            "quantity": "cause: saturations in the adaptive QARL run",
            "values": values("saturations"),
            "paper": "-",
            "note": f"of {summary['settings']['budget']} trials; share of asks that saturated: "
            f"{_median_text(values('saturated_asks'))}, asked with N_s < N_f: "
            f"{_median_text(values('asked_behind'))} (median)",
        },
    ]
    box = summary.get("box")
    if box:
        rows.append(
            {
                "quantity": "cause: N_s/N_f of uniform draws of Omega (no screening)",
                "values": [box["final_ratio"]],
                "paper": "-",
                "note": f"{box['successes']}/{box['trials']} succeed: what a vigilance "
                "that lets everything go would give",
            }
        )
    return rows


def _succeeding(stats: dict) -> int | None:
    """A map's succeeding neurons (None for a map that learnt no success)."""
    return None if "skipped" in stats else stats["succeeding"]


def _succeeding_rows(summary: dict, values) -> list[dict]:
    """Succeeding neurons, QARL map minus no-QARL map: only for neurons run as trials (the
    nearest-success proxy calls every neuron of a map with a success succeeding)."""
    if summary["settings"]["neuron_eval"] != "trial":
        return []
    pairs = values("succeeding")
    return [
        {
            "quantity": "cause: succeeding neurons, QARL map minus no-QARL map",
            "values": [None if None in p else p[0] - p[1] for p in pairs],
            "paper": "-",
            "note": "fixed vigilance, per seed: "
            + ", ".join(" vs ".join("no map" if v is None else str(v) for v in p) for p in pairs)
            + "; the worst row is a minimum over them",
        }
    ]


def _median_text(values) -> str:
    s = pr.spread(values)
    return "-" if s is None else f"{s['median']:.2f}"


def draw(cfg: dict, all_results: dict, out: Path) -> list[Path]:
    """Figs. 8-10 from the first seed's runs; counts per run."""
    seed = cfg["seeds"][0]
    results = {name: all_results[seed, name] for name in VARIANTS}
    budget = cfg["budget"]
    qarl = results["qarl_fixed"].records
    checkpoints = (
        [("after the 4th success", None)]
        + [(f"after {k} trials", k) for k in (50, 150) if k < budget]
        + [(f"after {budget} trials", budget)]
    )
    paths = [
        figures.reward_spheres(
            pr.reward_panels(qarl, checkpoints),
            NAMES,
            out / "fig8_rewards.png",
            title=f"QARL, fixed vigilance, seed {seed}: successes sized by "
            "reward rho (paper Fig. 8)",
        )
    ]
    maps = {}
    for name, label in (("noqarl_fixed", "without QARL (rho = 1)"), ("qarl_fixed", "with QARL")):
        weights, _ = success_maps(results[name].optimizer)
        maps[label] = (weights, pr.success_units(results[name].records))
    paths.append(
        figures.success_maps_3d(
            maps,
            NAMES,
            out / "fig9_success_maps.png",
            title="success maps on flat ground (paper Fig. 9)",
        )
    )
    paths.append(
        figures.ratio_curves(
            {
                "adaptive vigilance": results["qarl_adaptive"].records,
                "fixed s_vig = -0.15": results["qarl_fixed"].records,
            },
            out / "fig10_ratio.png",
            title="N_s/N_f on flat ground, QARL on (paper Fig. 10)",
            reference={"paper adaptive ~1": 1.0, "paper fixed 0.65": 0.65},
        )
    )
    for (run_seed, name), result in all_results.items():
        if run_seed is not None:
            paths.append(
                figures.cumulative_counts(
                    result.records,
                    pr.seed_dir(out, run_seed) / name / "counts.png",
                    title=f"nao flat / {name}, seed {run_seed}",
                )
            )
    return paths


def main(argv=None) -> int:
    return common.run_study(_main, argv, "python -m studies.nao")


def _main(argv=None) -> int:
    args, out, cfg, resume, watch = common.begin_study(
        build_parser(), argv, "nao", settings, check=check_settings
    )
    trial = make_trial(cfg)
    common.say(
        f"nao study (QARL paper §IV): 4 variants x {cfg['budget']} trials x "
        f"{len(cfg['seeds'])} seeds on flat ground, target {cfg['target_m']} m in "
        f"{cfg['duration_s']} s, the {cfg.get('gait', 'default')} gait -> {out}"
    )
    results = run_all(cfg, trial, out, args, resume)
    neurons = neuron_study(cfg, trial, results, out, args)
    summary = {"study": "nao", "settings": cfg, "seeds": {}}
    for seed in cfg["seeds"]:
        summary["seeds"][seed] = {
            "variants": {name: variant_summary(results[seed, name]) for name in VARIANTS},
            "neurons": neurons[seed],
            "headroom": efficiency_headroom(results, seed, neurons[seed]),
        }
    if (None, BOX) in results:
        summary["box"] = box_summary(results[None, BOX])
    first = cfg["seeds"][0]
    summary["robustness"] = check_robustness(trial, results[first, CHECKED])
    summary["simulations"] = (
        sum(robustness.simulations(r.records) for r in results.values())
        + summary["robustness"]["simulations"]
    )
    figures = draw(cfg, results, out)
    return pr.finish(summary, cfg, table_rows(summary), PAPER, figures, out, watch)


if __name__ == "__main__":
    # run the imported module, so classes stored in a run's identity are named studies.nao.*
    # whether the study was started with python -m or from Python (a resume then matches)
    from studies import nao as _study

    sys.exit(_study.main())
