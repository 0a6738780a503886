"""What studies.nao and studies.slopes share: the paper's QARL variants, N_s/N_f statistics,
evaluating fixed parameter vectors (success-map neurons) as trials, and the paper-beside-ours
table."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

import cpg
from hybrid.runner import evaluate
from robots.spec import TrialSpec
from som import AdaptiveReward
from studies.lib import common

PAPER_MAP_SHAPE = (5, 5, 5)  # §IV-B
PAPER_RHO = (0.1, 2.5)  # §IV-B
PAPER_FIXED_VIGILANCE = -0.15  # §IV-C
RATIO_AFTER = 100  # "after 100 learning trials" (§IV-C)
PAPER_DIM = 3
PAPER_NAMES = cpg.get_space("paper").names  # mn_gain_pitch, mn_gain_roll, sigma_s


def add_paper_trial_options(parser, box_terrain: str) -> None:
    """The trial options the paper's NAO studies share: seeds (default 0-4, five learning runs
    per variant side by side on the cores), batch size, trial length, target, and the uniform
    draws of Omega on ``box_terrain``."""
    common.add_seeds_option(parser, "0-4")
    common.add_batch_size_option(
        parser,
        1,
        "trials per batch; the maps learn after each batch (the paper: "
        "1, after every trial; the cores run the seeds' and variants' "
        "trials side by side)",
    )
    common.add_duration_option(parser)
    parser.add_argument(
        "--target",
        type=common.finite_float,
        default=1.5,
        help="success distance in m (the paper: 1.5; other values are not the "
        "paper's task and the table says so)",
    )
    parser.add_argument(
        "--box-trials",
        type=common.non_negative_int,
        default=50,
        help=f"uniform draws of Omega on {box_terrain} run as trials without any screening "
        "(the box's success share, a measured cause of the N_s/N_f rows); 0: none",
    )


def add_gait_option(parser) -> None:
    """--gait: the NAO's robot-side gait table (``robots.nao.NAO_GAITS``)."""
    from robots.nao import NAO_GAITS

    parser.add_argument(
        "--gait",
        choices=list(NAO_GAITS),
        default="default",
        help="the NAO's robot-side gait table: default (the paper box's gait, the README's "
        "figures), stepping or balanced (robots.nao; the balanced gait's foot-placement "
        'reflexes, docs/measurements.md "NAO, balanced gait"); default: default',
    )


def qarl_options(*, adaptive_reward: bool, adaptive_vigilance: bool) -> dict:
    """Options of the registered "qarl" optimizer for one of the paper's variants.

    Adaptive vigilance (Algorithm 1) starts at s_vig = 0; the fixed variant holds s_vig = -0.15
    (§IV-C) -- the saturation rule of hybrid.optimizers.qarl still lowers it after 1000 rejections in a row.
    """
    return {
        "map_shape": list(PAPER_MAP_SHAPE),
        "adaptive_reward": bool(adaptive_reward),
        "adaptive_vigilance": bool(adaptive_vigilance),
        "vigilance": 0.0 if adaptive_vigilance else PAPER_FIXED_VIGILANCE,
        "rho_min": PAPER_RHO[0],
        "rho_max": PAPER_RHO[1],
    }


def check_paper_runs(cfg: Mapping, variants: Iterable[tuple[bool, bool]]) -> None:
    """A dry build of the optimizer of every (QARL?, adaptive vigilance?) variant, and the stored
    seeds are a list (ValueError names a bad value)."""
    seeds = cfg["seeds"]
    if not isinstance(seeds, list):
        raise ValueError(
            f"seeds={seeds!r} is a count of seeds (stored by an older version); this version "
            "stores the seed list (--seeds A-B|A,B,C) and cannot continue the study: start it "
            "again in a new folder"
        )
    for qarl, adaptive in variants:
        paper_plan(cfg, cfg["seed"], qarl=qarl, adaptive=adaptive).make_optimizer()


def paper_spec(cfg: Mapping, terrain: str) -> TrialSpec:
    """The TrialSpec of a paper study's learning trials on ``terrain``: the NAO in the paper's
    space, the study's trial length, target and lane, and --robust's perturbations."""
    from studies.lib import robustness

    return TrialSpec(
        robot="nao",
        terrain=terrain,
        params=(0.5,) * PAPER_DIM,
        space="paper",
        duration_s=cfg["duration_s"],
        target_m=cfg["target_m"],
        lane_m=cfg["lane_m"],
        seed=0,
        robust=robustness.perturbations(cfg.get("robust", False)),
    )


def seed_dir(out: Path, seed: int) -> Path:
    return out / f"seed{seed}"


def paper_plan(cfg: Mapping, seed: int, *, qarl: bool, adaptive: bool):
    """The LearningRun of one of the paper's QARL variants for one seed."""
    from studies.lib.learning import LearningRun

    return LearningRun(
        optimizer="qarl",
        dim=PAPER_DIM,
        budget=cfg["budget"],
        seed=seed,
        batch_size=cfg["batch_size"],
        options=qarl_options(adaptive_reward=qarl, adaptive_vigilance=adaptive),
    )


def box_plan(cfg: Mapping):
    """The LearningRun of --box-trials uniform draws of Omega (optimizer "random": no maps, no
    screening), seeded by the first seed."""
    from studies.lib.learning import LearningRun

    return LearningRun(
        optimizer="random",
        dim=PAPER_DIM,
        budget=cfg["box_trials"],
        seed=cfg["seed"],
        batch_size=cfg["batch_size"],
    )


# ----------------------------------------------------------------------------- statistics
def ratio_series(records: Sequence[Mapping]) -> np.ndarray:
    """N_s/N_f after each trial (nan while N_f = 0)."""
    success = np.array([bool(r["success"]) for r in records], dtype=bool)
    n_s, n_f = np.cumsum(success), np.cumsum(~success)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(n_f > 0, n_s / np.maximum(n_f, 1), np.nan)


def ratio_stats(records: Sequence[Mapping], after: int = RATIO_AFTER) -> dict:
    """N_s/N_f at the end and its mean over the trials from ``after`` on (None if too few)."""
    series = ratio_series(records)
    tail = series[after:] if len(series) > after else series[len(series) // 2 :]
    tail = tail[np.isfinite(tail)]
    n_s = int(sum(bool(r["success"]) for r in records))
    return {
        "trials": len(records),
        "successes": n_s,
        "failures": len(records) - n_s,
        "final_ratio": _finite_or_none(series[-1]) if len(series) else None,
        "mean_ratio_late": float(tail.mean()) if tail.size else None,
        "late_from_trial": after if len(series) > after else len(series) // 2,
    }


def saturation_causes(records: Sequence[Mapping]) -> dict:
    """Why a QARL run hits the saturation rule (§IV-C): the share of its trials whose ask
    saturated (1000 no-go decisions in a row, s_vig lowered a step) and the share asked while
    N_s < N_f, when Algorithm 1 raises s_vig after every trial (from the logged status)."""
    status = [r.get("opt_status") or {} for r in records]
    if not records or "saturations" not in status[0]:
        return {"saturated_ask_share": None, "asked_behind_share": None}
    sat = [int(st.get("saturations") or 0) for st in status]
    saturated = sum(b > a for a, b in zip([0] + sat[:-1], sat))
    behind = sum(int(st.get("n_success", 0)) < int(st.get("n_failure", 0)) for st in status)
    return {
        "saturated_ask_share": saturated / len(records),
        "asked_behind_share": behind / len(records),
    }


def _finite_or_none(value) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def relative_change(ours: float | None, reference: float | None) -> float | None:
    """ours / reference - 1 (None when undefined)."""
    if ours is None or reference is None or reference <= 0:
        return None
    return ours / reference - 1.0


def success_units(records: Sequence[Mapping]) -> np.ndarray:
    return np.array([r["unit"] for r in records if r["success"]], dtype=float).reshape(
        -1, PAPER_DIM
    )


def map_spread(weights) -> float | None:
    """Size of a map in the unit box: the mean per-axis standard deviation of its neurons."""
    if weights is None:
        return None
    return float(np.asarray(weights, dtype=float).std(axis=0).mean())


def reward_panels(
    records: Sequence[Mapping],
    checkpoints: Sequence[tuple[str, int | None]],
    quality_key: str = "efficiency",
) -> dict:
    """Fig. 8 panels: per checkpoint, the successes so far with rho of eq. (5) against the
    eta range known at that point (what the success map would give each of them then).

    checkpoints: (label, trials so far) with None = "after the 4th success".
    """
    successes = [r for r in records if r["success"]]
    panels = {}
    for label, upto in checkpoints:
        if upto is None:
            chosen = successes[:4]
        else:
            chosen = [r for r in successes if r["index"] < upto]
        etas = [float(r["metrics"].get(quality_key) or r["reward"]) for r in chosen]
        reward = AdaptiveReward(*PAPER_RHO)
        for eta in etas:
            reward(eta)
        rhos = np.asarray(reward.rho(np.asarray(etas))) if etas else np.zeros(0)
        best = int(np.argmax(etas)) if etas else None
        panels[label] = (
            np.array([r["unit"] for r in chosen], dtype=float).reshape(-1, 3),
            np.atleast_1d(rhos),
            best,
        )
    return panels


# ----------------------------------------------------------------- fixed points as trials
def evaluate_points(
    trial_result: Callable, points, seed: int, n_jobs: int, backend: str, cache: Path | None = None
) -> list[dict]:
    """Run ``trial_result(x, seed) -> robots.TrialResult`` for every point; a JSON cache in
    ``cache`` (same points) is reused on a resume.  ``evaluate_point_sets`` does it for several
    point sets in one go."""
    return evaluate_point_sets([(trial_result, points, seed, cache)], n_jobs, backend)[0]


def evaluate_point_sets(sets: Sequence[tuple], n_jobs: int, backend: str) -> list[list[dict]]:
    """``sets``: (trial_result, points, seed, cache or None) each; every point of every set not
    cached yet runs as one batch through the runner (hybrid.runner.evaluate: crash isolation,
    worker watchdog), so the cores run the points of all sets side by side. A Dask backend
    evaluates these on local processes (loky)."""
    out: list[list[dict] | None] = []
    tasks, owners = [], []
    for k, (trial_result, points, seed, cache) in enumerate(sets):
        points = np.asarray(points, dtype=float)
        stored = _cached(cache, points)
        out.append(stored)
        if stored is None:
            fn = functools.partial(_point_outcome, trial_result)
            tasks += [(fn, x.tolist(), int(seed)) for x in points]
            owners += [k] * len(points)
    if tasks:
        results = execute_tasks(tasks, n_jobs, backend)
        for k in sorted(set(owners)):
            mine = [_point_record(t[1], r) for t, r, o in zip(tasks, results, owners) if o == k]
            out[k] = mine
            cache = sets[k][3]
            if cache is not None:
                common.write_json(cache, {"points": [m["x"] for m in mine], "results": mine})
    return out


POINT_TIMEOUT_S = 300.0


def execute_tasks(tasks: Sequence[tuple], n_jobs: int, backend: str) -> list[dict]:
    """(trial, x, seed) tasks as one batch on the runner's executor (loky processes, or this
    process for "sequential"; a Dask backend runs these on local processes)."""
    jobs = 1 if backend == "sequential" else n_jobs
    return evaluate(
        list(tasks),
        backend="sequential" if jobs == 1 else "loky",
        n_jobs=jobs,
        timeout_s=POINT_TIMEOUT_S,
    )


def run_calls(calls: Sequence[Callable[[], dict]], n_jobs: int, backend: str) -> list[dict]:
    """``call() -> dict`` (JSON-able) for every call, side by side on the runner's executor
    (``execute_tasks``); a call that raises, times out or kills its worker raises here."""
    tasks = [(functools.partial(_call_outcome, call), [0.0], 0) for call in calls]
    out = []
    for result in execute_tasks(tasks, n_jobs, backend):
        if result["status"] != "ok":
            raise RuntimeError(f"a study run failed ({result['status']}): {result['error']}")
        out.append(result["metrics"]["value"])
    return out


def _call_outcome(call, x, seed: int):
    from hybrid import Outcome

    return Outcome(True, 0.0, {"value": call()})


def _cached(cache: Path | None, points: np.ndarray) -> list[dict] | None:
    stored = None if cache is None else common.read_cache(cache)
    if stored is None or not isinstance(stored.get("results"), list):
        return None
    try:
        stored_points = np.asarray(stored.get("points"), dtype=float)
    except (TypeError, ValueError):  # not a list of numbers: computed again
        return None
    results = stored["results"]
    # exactly: JSON gives back the floats it was given, and a trial moved by 1e-9 can walk
    # where the cached one fell (the robots are chaotic in their parameters)
    same = stored_points.shape == points.shape and np.array_equal(stored_points, points)
    whole = len(results) == len(points) and all(isinstance(r, dict) for r in results)
    return results if same and whole else None  # else: damaged, computed again


def _point_outcome(trial_result, x, seed: int):
    """A fixed point's trial as a hybrid.Outcome (what the runner's executor runs)."""
    from hybrid import Outcome

    res = trial_result(x, seed)
    return Outcome(
        bool(res.success),
        float(res.efficiency) if res.success else 0.0,
        {
            "raw_efficiency": float(res.efficiency),
            "distance_m": float(res.distance_m),
            "survival_s": float(res.survival_s),
            "speed_mps": float(res.speed_mps),
            "failure_reason": res.failure_reason,
        },
    )


def _point_record(x, result: dict) -> dict:
    """A point's result: a crashed or timed-out trial is a failure with efficiency 0."""
    m = result.get("metrics") or {}
    return {
        "x": [float(v) for v in x],
        "success": bool(result["success"]),
        "efficiency": float(result["reward"]) if result["success"] else 0.0,
        "raw_efficiency": m.get("raw_efficiency"),
        "distance_m": m.get("distance_m"),
        "survival_s": m.get("survival_s"),
        "speed_mps": m.get("speed_mps"),
        "failure_reason": m.get("failure_reason") or result.get("error"),
    }


def neuron_efficiency(evals: Sequence[Mapping]) -> dict:
    """Best and worst efficiency of a map's neurons evaluated as trials.

    Definition: a neuron whose trial fails has efficiency 0 (it does not walk 1.5 m); "best" is
    the maximum over all neurons, "worst" the minimum over the neurons that succeed (a minimum
    over all would be 0 for any map with one failing neuron); the failing ones are counted apart.
    "p10_succeeding" is the 10th percentile over the neurons that succeed: a minimum over more
    succeeding neurons reaches further into the region's edge, a low quantile much less.
    """
    effs = np.array([e["efficiency"] for e in evals], dtype=float)
    ok = np.array([e["success"] for e in evals], dtype=bool)
    return {
        "neurons": len(evals),
        "succeeding": int(ok.sum()),
        "failing": int((~ok).sum()),
        "best": float(effs.max()) if len(effs) else None,
        "worst_succeeding": float(effs[ok].min()) if ok.any() else None,
        # a low quantile instead of the minimum (the worst-neuron row's cause rows)
        "p10_succeeding": float(np.percentile(effs[ok], 10)) if ok.any() else None,
        "mean": float(effs.mean()) if len(effs) else None,
    }


def nearest_success_efficiency(weights, records: Sequence[Mapping]) -> list[dict]:
    """The cheaper proxy: each neuron takes the efficiency of the nearest successful trial."""
    successes = [r for r in records if r["success"]]
    out = []
    for w in np.asarray(weights, dtype=float):
        if not successes:
            out.append({"x": w.tolist(), "success": False, "efficiency": 0.0})
            continue
        units = np.array([r["unit"] for r in successes], dtype=float)
        nearest = successes[int(np.argmin(np.linalg.norm(units - w, axis=1)))]
        eta = nearest["metrics"].get("efficiency")
        out.append(
            {
                "x": w.tolist(),
                "success": True,
                "efficiency": float(eta if eta is not None else nearest["reward"]),
            }
        )
    return out


# ---------------------------------------------------------------------------------- table
AGREE_RULE = (
    "agree? = yes when the paper's value lies inside the seeds' range [min, max] "
    "or within the row's stated tolerance of the seeds' median; NO otherwise"
)


def comparison_table(rows: Sequence[Mapping]) -> str:
    """rows: {"quantity", "values" (one per seed) or "ours", "paper", "note"}; "ours" shows
    median [min, max] over the seeds, the verdict column follows ``AGREE_RULE``."""
    body = [(r["quantity"], _show(r), r["paper"], verdict(r), r.get("note", "")) for r in rows]
    return common.format_table(
        ("quantity", "ours: median [min, max]", "paper", "agree?", "note"), body
    )


def spread(values: Sequence) -> dict | None:
    """Median, min and max of the seeds' values that are defined (None: none is)."""
    defined = [float(v) for v in values if v is not None and np.isfinite(float(v))]
    if not defined:
        return None
    return {
        "median": float(np.median(defined)),
        "min": min(defined),
        "max": max(defined),
        "n": len(defined),
        "of": len(values),
    }


def verdict(row: Mapping) -> str:
    """``AGREE_RULE`` on a row's seed values (a single ``ours`` number is one seed)."""
    values = row.get("values", [row.get("ours")] if _is_number(row.get("ours")) else None)
    target, tol = row.get("paper_value"), row.get("tolerance")
    if values is None and row.get("ours") is None:
        return "n/a (no data)"
    if target is None or tol is None or values is None:
        return "-"
    s = spread(values)
    if s is None:
        return "n/a (no data)"
    inside = s["min"] <= target <= s["max"]
    return "yes" if inside or abs(s["median"] - target) <= tol else "NO"


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _show(row: Mapping):
    if "values" not in row:
        value = row.get("ours")
        return f"{value:.3g}" if isinstance(value, float) else value
    s = spread(row["values"])
    if s is None:
        return None
    missing = "" if s["n"] == s["of"] else f" ({s['n']} of {s['of']} seeds)"
    if s["n"] == 1:
        return f"{s['median']:.3g}{missing}"
    return f"{s['median']:.3g} [{s['min']:.3g}, {s['max']:.3g}]{missing}"


def departures(cfg: Mapping) -> list[str]:
    """Settings that are not the paper's, said in the table's notes."""
    notes = []
    if cfg["target_m"] != 1.5:
        notes.append(f"success = {cfg['target_m']} m, not the paper's 1.5 m: not the paper's task")
    if cfg.get("quick"):
        notes.append("--quick: a few short trials, a smoke run; the numbers mean nothing")
    if cfg.get("batch_size", 1) != 1:
        notes.append(f"batches of {cfg['batch_size']} trials (the paper learns after every trial)")
    if cfg.get("gait", "default") != "default":
        notes.append(f"the NAO's {cfg['gait']} gait (robots.nao), not the default gait's model")
    if cfg.get("slope_lean"):
        notes.append(
            f"torso leant into each slope by {cfg['slope_lean']:g} of its angle "
            "(robots.switching.slope_torso_lean)"
        )
    return notes


def percent(value: float | None) -> float | None:
    return None if value is None else 100.0 * value


def finish(
    summary: dict,
    cfg: Mapping,
    table: list,
    paper: Mapping,
    figures: Sequence[Path],
    out: Path,
    watch: "common.Stopwatch",
) -> int:
    """Write a paper study's summary.json and print its table beside the paper's."""
    summary["table"] = [
        {**row, "spread": spread(row["values"])} if "values" in row else row for row in table
    ]
    summary["agree_rule"] = AGREE_RULE
    summary["departures"] = departures(cfg)
    summary["paper"] = paper
    summary["figures"] = [str(p) for p in figures]
    summary["wall_s"] = watch.elapsed
    summary["environment"] = common.summary_environment(out)
    common.write_json(out / "summary.json", summary)
    common.say()
    common.say(comparison_table(summary["table"]))
    common.say(f"{AGREE_RULE}; {len(cfg['seeds'])} seed(s) {cfg['seeds']}")
    rob = summary.get("robustness")
    if rob and rob.get("runs"):
        from studies.lib import robustness

        common.say("\n" + robustness.report(rob, f"robustness of {rob.get('run', 'the run')}"))
    for note in summary["departures"]:
        common.say(f"NOTE: {note}")
    common.say(
        f"\nwall time {summary['wall_s']:.0f} s; figures, trial logs and summary.json are in {out}/"
    )
    return 0


def paper_settings(
    study: str, args, *, budget: int, duration: float, seeds: Sequence[int], box: int
) -> dict:
    """The identity a paper study's resume must match: the NAO in the paper's space, the
    efficiency quality, and the learning settings both paper studies share."""
    return {
        "study": study,
        "robot": "nao",
        "space": "paper",
        "target_m": args.target,
        "lane_m": 0.5,
        "duration_s": duration,
        "budget": budget,
        "batch_size": args.batch_size,
        "seed": seeds[0],
        "seeds": list(seeds),
        "box_trials": box,
        "quality": "efficiency",
        "quick": bool(args.quick),
        "robust": bool(args.robust),
        # only another gait is stored, so a folder written before --gait existed still resumes
        **({"gait": args.gait} if getattr(args, "gait", "default") != "default" else {}),
    }
