"""Robust successes and the robustness check every study ends with.

``--robust`` (``add_option``): a trial succeeds only if its nominal run and every run of the
perturbation set (``robots.spec.Perturbations``, the default set: friction x0.8 and x1.2, two
parameter jitters of std 0.005, two starts with 0.01 rad joint noise, a 0.1 m/s lateral push on
the torso at a quarter of the trial, a physics step of 1/1000 s and a walk of 3x the trial
length) succeed. The re-runs stop at the first failing run, so a failure costs little; every
simulation is counted (``simulations``) and the study summary reports trials *and* simulations.

``check``: the best trial and the recommendation re-run under the whole perturbation set (no
early stop), as ``{"best": "k/n", "recommendation": "k/n", "variants": {...}}``, and under the
held-out set (``HELDOUT_SET``, its ``"heldout"`` entry of the same form): perturbations of other
kinds and sizes than the set's, which neither a robust study nor the validation below ever runs,
so a recommendation chosen for the set is also measured on a world it was not chosen for.

``validate``: a recommendation tested before it is trusted. Candidates (the optimizer's
``recommendations(k)``, its own choice first) re-run under the whole set one after another; the
first that holds every run is chosen, else the one that held most (the earlier on a tie). Its
jitter and noise draws use ``VALIDATION_SEED``, which ``check`` does not use, so the final
check's random runs are fresh draws for the chosen point (its friction, push, step and long-walk
runs are the same runs: those the choice is made for).
"""

from __future__ import annotations

from typing import Mapping, Sequence

from robots.spec import Perturbations
from studies.lib.common import format_table
from studies.lib.learning import best_success

STUDY_SET = Perturbations(stop_at_failure=True)  # --robust: stop at the first failing run
CHECK_SET = Perturbations()  # the final check: every run, for the table
CHECK_SEED = 0  # the final check's random draws (jitter, noise)
VALIDATION_SEED = 1  # the validation's: other draws than the check's
# The held-out check: friction x0.6 and x1.5, 2 jitters of std 0.01, 2 starts with 0.02 rad of
# joint noise, the push from the other side (-y) at half the trial, a physics step of 1/750 s
# and the ground tilted by +2 and -2 degrees (no long walk: the set's 3x walk covers it).
HELDOUT_SET = Perturbations(
    friction_scales=(0.6, 1.5),
    jitter_sigma=0.01,
    init_noise_rad=0.02,
    push_mps=-0.1,
    push_at=0.5,
    dts=(1.0 / 750.0,),
    slopes_deg=(2.0, -2.0),
    walk_factor=None,
)
HELDOUT_SEED = 2  # its random draws: neither the check's nor the validation's


def add_option(parser) -> None:
    parser.add_argument(
        "--robust",
        action="store_true",
        help="a trial succeeds only if its nominal run and the perturbation set "
        "succeed (friction x0.8 and x1.2, 2 parameter jitters of std 0.005, "
        "2 starts with 0.01 rad joint noise, a 0.1 m/s lateral push, dt "
        "1/1000 s, a walk of 3x the trial length), stopping at the first "
        "failing run; the summary counts every simulation",
    )


def perturbations(robust: bool) -> Perturbations | None:
    """The trial's ``robust`` field for a study run with or without ``--robust``."""
    return STUDY_SET if robust else None


def simulations(records: Sequence[Mapping]) -> int:
    """Simulations behind a run's trials (a robust trial holds 1 to 1 + count() of them)."""
    return int(sum(int(r.get("metrics", {}).get("simulations") or 1) for r in records))


def check(trial, points: Mapping[str, Sequence[float] | None], seed: int = CHECK_SEED) -> dict:
    """Re-run each named point (e.g. best, recommendation) under the whole perturbation set, then
    under the held-out set.

    ``trial`` is a ``studies.lib.trials.RobotTrial``; a None point is skipped (reported as None).
    Returns {name: "k/n", ..., "variants": {variant: {name: passed}}, "runs": {name: [...]},
    "heldout": {the same for HELDOUT_SET}, "simulations": n (both sets), "points": {name: the
    unit-box parameters re-run, or None}}.
    """
    out = run_set(trial, points, CHECK_SET, seed)
    out["points"] = {n: None if x is None else [float(v) for v in x] for n, x in points.items()}
    out["heldout"] = run_set(trial, points, HELDOUT_SET, HELDOUT_SEED)
    out["simulations"] += out["heldout"]["simulations"]
    return out


def run_set(trial, points: Mapping[str, Sequence[float] | None], pset: Perturbations, seed: int):
    """Each named point re-run under ``pset`` (every run, no early stop), as ``check`` reports
    one set."""
    out: dict = {"variants": {}, "runs": {}, "simulations": 0}
    for name, x in points.items():
        if x is None:
            out[name] = None
            continue
        res = trial.result(x, seed=seed, robust=pset)
        out[name] = f"{res.robust_passed}/{res.robust_total}"
        out["runs"][name] = [dict(r) for r in res.robust_runs]
        out["simulations"] += res.simulations
        for run in res.robust_runs:
            out["variants"].setdefault(run["variant"], {})[name] = bool(run["success"])
    return out


def validate(trial, candidates: Sequence[Sequence[float]], seed: int = VALIDATION_SEED) -> dict:
    """Choose among candidate recommendations by re-running them under the whole perturbation
    set (module docstring). Returns {"chosen": index, "candidates": [{"params", "held",
    "failed": [variants]}...], "simulations": n}; the candidates after the first that held
    every run are not run."""
    tried, passed = [], []
    for x in candidates:
        res = trial.result(x, seed=seed, robust=CHECK_SET)
        tried.append(
            {
                "params": [float(v) for v in x],
                "held": f"{res.robust_passed}/{res.robust_total}",
                "failed": [r["variant"] for r in res.robust_runs if not r["success"]],
                "simulations": res.simulations,
            }
        )
        passed.append(res.robust_passed)
        if res.robust_passed == res.robust_total:
            break
    if not tried:
        raise ValueError("validate: no candidate recommendation to run")
    chosen = max(range(len(tried)), key=lambda i: (passed[i], -i))
    return {
        "chosen": chosen,
        "candidates": tried,
        "simulations": sum(t["simulations"] for t in tried),
    }


def table(robustness: Mapping) -> list[tuple]:
    """Rows (variant, passed per point...) for ``common.format_table``."""
    names = [n for n in robustness["runs"]]
    rows = []
    for variant, passed in robustness["variants"].items():
        cells = []
        for n in names:
            run = next(r for r in robustness["runs"][n] if r["variant"] == variant)
            cells.append(
                "ok" if run["success"] else f"{run['failure_reason']} at {run['survival_s']:.1f} s"
            )
        rows.append((variant, *cells))
    rows.append(("held", *(robustness[n] for n in names)))
    return rows


def headers(robustness: Mapping) -> tuple:
    return ("variant", *robustness["runs"])


HELDOUT_TITLE = "held-out set (other perturbations than the set above)"


def report(
    robustness: Mapping, title: str = "robustness", heldout_title: str = HELDOUT_TITLE
) -> str:
    """The printed check: a line of each point's k/n, the per-variant table, and the same for
    the held-out set (a check stored before it existed has no ``"heldout"`` entry)."""

    def one(rob: Mapping, label: str) -> str:
        names = list(rob["runs"])
        held = ", ".join(f"{n} {rob[n]}" for n in names)
        return f"{label}: {held}\n" + format_table(headers(rob), table(rob))

    text = one(robustness, title)
    heldout = robustness.get("heldout")
    if heldout and heldout.get("runs"):
        text += "\n\n" + one(heldout, heldout_title)
    return text


def check_run(trial, result, name: str, say=print) -> dict:
    """``check`` of one learning run's best success and its optimizer's recommendation, as
    ``{"run": name, ...}`` (a paper study's summary field ``robustness``)."""
    best = best_success(result.records)
    rec = result.optimizer.recommend()
    points = {
        "best": None if best is None else best["x"],
        "recommendation": None if rec is None else [float(v) for v in rec],
    }
    announce(points, f" of {name}", say)
    return {"run": name, **check(trial, points)}


def announce(points: Mapping[str, Sequence[float] | None], of: str = "", say=print) -> None:
    """The line a study prints before ``check``: what it re-runs, or that there is nothing
    (no success and no recommendation)."""
    if all(x is None for x in points.values()):
        say(f"nothing{of} to re-run under the perturbation set: no success")
    else:
        say(
            f"re-running the best trial and the recommendation{of} under the perturbation set "
            "and the held-out set"
        )
