"""What studies.nao and studies.slopes share: the paper's QARL variants, N_s/N_f statistics,
evaluating fixed parameter vectors (success-map neurons) as trials, and the paper-beside-ours
table."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from hybrid import Outcome
from hybrid.runner import evaluate
import cpg
from som import AdaptiveReward
from studies import common

PAPER_MAP_SHAPE = (5, 5, 5)          # §IV-B
PAPER_RHO = (0.1, 2.5)               # §IV-B
PAPER_FIXED_VIGILANCE = -0.15        # §IV-C
RATIO_AFTER = 100                    # "after 100 learning trials" (§IV-C)
PAPER_DIM = 3

PAPER_NAMES = cpg.get_space("paper").names   # mn_gain_pitch, mn_gain_roll, sigma_s


def add_paper_trial_options(parser) -> None:
    """The trial options the paper's NAO studies share: batch size, trial length, target."""
    parser.add_argument("--batch-size", type=common.positive_int, default=4,
                        help="trials per batch; the maps learn after each batch (paper: 1)")
    parser.add_argument("--duration", type=common.finite_float, default=20.0,
                        help="trial length in s, in (0, 3600]")
    parser.add_argument("--target", type=common.finite_float, default=1.5,
                        help="success distance in m (the paper: 1.5; other values are not the "
                             "paper's task and the table says so)")


def qarl_options(*, adaptive_reward: bool, adaptive_vigilance: bool) -> dict:
    """Options of the registered "qarl" optimizer for one of the paper's variants.

    Adaptive vigilance (Algorithm 1) starts at s_vig = 0; the fixed variant holds s_vig = -0.15
    (§IV-C) -- the saturation rule of hybrid.qarl still lowers it after 1000 rejections in a row.
    """
    return {"map_shape": list(PAPER_MAP_SHAPE), "adaptive_reward": bool(adaptive_reward),
            "adaptive_vigilance": bool(adaptive_vigilance),
            "vigilance": 0.0 if adaptive_vigilance else PAPER_FIXED_VIGILANCE,
            "rho_min": PAPER_RHO[0], "rho_max": PAPER_RHO[1]}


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
    tail = series[after:] if len(series) > after else series[len(series) // 2:]
    tail = tail[np.isfinite(tail)]
    n_s = int(sum(bool(r["success"]) for r in records))
    return {"trials": len(records), "successes": n_s, "failures": len(records) - n_s,
            "final_ratio": _finite_or_none(series[-1]) if len(series) else None,
            "mean_ratio_late": float(tail.mean()) if tail.size else None,
            "late_from_trial": after if len(series) > after else len(series) // 2}


def _finite_or_none(value) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def relative_change(ours: float | None, reference: float | None) -> float | None:
    """ours / reference - 1 (None when undefined)."""
    if ours is None or reference is None or reference <= 0:
        return None
    return ours / reference - 1.0


def success_units(records: Sequence[Mapping]) -> np.ndarray:
    return np.array([r["unit"] for r in records if r["success"]], dtype=float).reshape(-1, PAPER_DIM)


def map_spread(weights) -> float | None:
    """Size of a map in the unit box: the mean per-axis standard deviation of its neurons."""
    if weights is None:
        return None
    return float(np.asarray(weights, dtype=float).std(axis=0).mean())


def reward_panels(records: Sequence[Mapping], checkpoints: Sequence[tuple[str, int | None]],
                  quality_key: str = "efficiency") -> dict:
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
        panels[label] = (np.array([r["unit"] for r in chosen], dtype=float).reshape(-1, 3),
                         np.atleast_1d(rhos), best)
    return panels


# ----------------------------------------------------------------- fixed points as trials
def evaluate_points(trial_result: Callable, points, seed: int, n_jobs: int, backend: str,
                    cache: Path | None = None) -> list[dict]:
    """Run ``trial_result(x, seed) -> robots.TrialResult`` for every point; a JSON cache in
    ``cache`` (same points) is reused on a resume.  Loky processes unless backend "sequential"
    (a Dask backend also evaluates these on local processes)."""
    points = np.asarray(points, dtype=float)
    if cache is not None and cache.exists():
        stored = json.loads(cache.read_text())
        if np.allclose(np.asarray(stored["points"], dtype=float), points):
            return stored["results"]
    point = PointTrial(trial_result)
    results = evaluated([(point, x, seed) for x in points], backend, n_jobs)
    if cache is not None:
        common.write_json(cache, {"points": points.tolist(), "results": results})
    return results


def evaluated(tasks: Sequence[tuple], backend: str, n_jobs: int) -> list[dict]:
    """The metrics of each ``(trial, x, seed)`` task's ``trial(x, seed) -> Outcome``, run by
    the runner (``hybrid.runner.evaluate``: loky processes unless backend "sequential"; a Dask
    backend also evaluates these on local processes); a crashed or timed-out task ends the
    study with one line naming it."""
    backend = "sequential" if backend == "sequential" or n_jobs == 1 else "loky"
    results = evaluate(tasks, backend=backend, n_jobs=n_jobs)
    for (_, x, seed), result in zip(tasks, results):
        if result["status"] != "ok":
            raise RuntimeError(f"the evaluation of x={list(np.round(x, 6))} (seed {seed}) "
                               f"ended with {result['status']}: {result['error']}")
    return [dict(result["metrics"]) for result in results]


@dataclass(frozen=True)
class PointTrial:
    """A fixed point as a runner trial: ``trial_result(x, seed)``'s summary as the metrics."""

    trial_result: Callable

    def __call__(self, x, seed: int) -> Outcome:
        res = self.trial_result(x, seed)
        point = {"x": [float(v) for v in x], "success": bool(res.success),
                 "efficiency": float(res.efficiency) if res.success else 0.0,
                 "raw_efficiency": float(res.efficiency), "distance_m": float(res.distance_m),
                 "survival_s": float(res.survival_s), "speed_mps": float(res.speed_mps),
                 "failure_reason": res.failure_reason}
        return Outcome(point["success"], point["efficiency"], point)


def neuron_efficiency(evals: Sequence[Mapping]) -> dict:
    """Best and worst efficiency of a map's neurons evaluated as trials.

    Definition: a neuron whose trial fails has efficiency 0 (it does not walk 1.5 m); "best" is
    the maximum over all neurons, "worst" the minimum over the neurons that succeed (a minimum
    over all would be 0 for any map with one failing neuron); the failing ones are counted apart.
    """
    effs = np.array([e["efficiency"] for e in evals], dtype=float)
    ok = np.array([e["success"] for e in evals], dtype=bool)
    return {"neurons": len(evals), "succeeding": int(ok.sum()), "failing": int((~ok).sum()),
            "best": float(effs.max()) if len(effs) else None,
            "worst_succeeding": float(effs[ok].min()) if ok.any() else None,
            "mean": float(effs.mean()) if len(effs) else None}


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
        out.append({"x": w.tolist(), "success": True,
                    "efficiency": float(eta if eta is not None else nearest["reward"])})
    return out


# ---------------------------------------------------------------------------------- table
def comparison_table(rows: Sequence[Mapping]) -> str:
    """rows: {"quantity", "ours", "paper", "note"}; the verdict column says it plainly."""
    body = [(r["quantity"], _show(r["ours"]), r["paper"], verdict(r), r.get("note", ""))
            for r in rows]
    return common.format_table(("quantity", "ours", "paper", "agree?", "note"), body)


def verdict(row: Mapping) -> str:
    ours, target, tol = row["ours"], row.get("paper_value"), row.get("tolerance")
    if ours is None:
        return "n/a (no data)"
    if target is None or tol is None:
        return "-"
    return "yes" if abs(ours - target) <= tol else "NO"


def _show(value):
    if isinstance(value, float):
        return f"{value:.3g}"
    return value


def departures(cfg: Mapping) -> list[str]:
    """Settings that are not the paper's, said in the table's notes."""
    notes = []
    if cfg["target_m"] != 1.5:
        notes.append(f"success = {cfg['target_m']} m, not the paper's 1.5 m: not the paper's task")
    if cfg.get("quick"):
        notes.append("--quick: a few short trials, a smoke run; the numbers mean nothing")
    if cfg.get("batch_size", 1) != 1:
        notes.append(f"batches of {cfg['batch_size']} trials (the paper learns after every trial)")
    return notes


def percent(value: float | None) -> float | None:
    return None if value is None else 100.0 * value


def finish(summary: dict, cfg: Mapping, table: list, paper: Mapping, figures: Sequence[Path],
           out: Path, watch: "common.Stopwatch") -> int:
    """Write a paper study's summary.json and print its table beside the paper's."""
    summary["table"] = table
    summary["departures"] = departures(cfg)
    summary["paper"] = paper
    summary["figures"] = [str(p) for p in figures]
    summary["wall_s"] = watch.elapsed
    common.write_json(out / "summary.json", summary)
    common.say()
    common.say(comparison_table(summary["table"]))
    rob = summary.get("robustness")
    if rob and rob.get("runs"):
        from studies import robustness
        common.say(f"\nrobustness of {rob.get('run', 'the run')}: best {rob['best']}, "
                   f"recommendation {rob['recommendation']}")
        common.say(common.format_table(robustness.headers(rob), robustness.table(rob)))
    for note in summary["departures"]:
        common.say(f"NOTE: {note}")
    common.say(f"\nwall time {summary['wall_s']:.0f} s; figures, trial logs and summary.json "
               f"are in {out}/")
    return 0

