"""The issue's targets, evaluated against a benchmark report (PASS / MISS, or n/a if unmeasured)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

TRIAL_VS_PHYSICS_MIN = 0.85
PARALLEL_EFFICIENCY_MIN = 0.90
DECISION_CANDIDATES_PER_S_MIN = 1e6
FAILURE_SHARE_RATIO_MAX = 0.5  # hybrid's failure share <= half of cmaes's
BEST_QUALITY_RATIO_MIN = 0.98  # hybrid's median best quality >= cmaes's, within 2 %


@dataclass(frozen=True)
class Verdict:
    target: str
    scope: str
    value: float | None
    threshold: str
    met: bool | None  # None: not measurable (e.g. a median first success is censored)

    @property
    def label(self) -> str:
        return "n/a" if self.met is None else ("PASS" if self.met else "MISS")

    def to_dict(self) -> dict:
        return asdict(self)


def _at_least(target, scope, value, minimum, text) -> Verdict:
    ok = value is not None and math.isfinite(value)
    return Verdict(target, scope, value, text, (value >= minimum) if ok else None)


def speed_verdicts(report: dict) -> list[Verdict]:
    out = []
    for robot, value in report.get("trial_vs_physics", {}).items():
        out.append(
            _at_least(
                "trial_vs_physics",
                robot,
                value,
                TRIAL_VS_PHYSICS_MIN,
                f">= {TRIAL_VS_PHYSICS_MIN:.0%}",
            )
        )
    for robot, value in report.get("parallel_efficiency", {}).items():
        out.append(
            _at_least(
                "parallel_efficiency",
                robot,
                value,
                PARALLEL_EFFICIENCY_MIN,
                f">= {PARALLEL_EFFICIENCY_MIN:.0%}",
            )
        )
    if "decision_candidates_per_s" in report:
        out.append(
            _at_least(
                "decision_candidates_per_s",
                "125 neurons, dim 3",
                report["decision_candidates_per_s"],
                DECISION_CANDIDATES_PER_S_MIN,
                ">= 1e6 /s",
            )
        )
    return out


def learning_verdicts(learning: dict) -> list[Verdict]:
    """Per dim: hybrid's failure share <= half of cmaes's, its first success no later and its
    median best quality within 2 % of cmaes's or above; against the best of the other
    optimizers of the run (not cmaes, not a hybrid), no higher failure share and no later first
    success."""
    if "hybrid" not in learning or "cmaes" not in learning:
        return []
    others = [name for name in learning if name != "cmaes" and not name.startswith("hybrid")]
    out = []
    for dim, hyb in learning["hybrid"].items():
        cma = learning["cmaes"].get(dim)
        if cma is None:
            continue
        scope = f"dim {dim}"
        out.append(_failure_ratio_verdict(scope, hyb, cma, "cmaes", FAILURE_SHARE_RATIO_MAX))
        out.append(
            _first_success_verdict(scope, hyb["first_success_median"], cma["first_success_median"])
        )
        if "best_quality_median" in hyb and "best_quality_median" in cma:
            out.append(_best_quality_verdict(scope, hyb["best_quality_median"], cma))
        peers = {name: learning[name][dim] for name in others if dim in learning[name]}
        if peers:
            out.extend(_peer_verdicts(scope, hyb, peers))
    return out


def _failure_ratio_verdict(scope, hyb: dict, other: dict, against: str, cap: float) -> Verdict:
    share = other["failure_share"]
    ratio = hyb["failure_share"] / share if share > 0 else None
    met = None if ratio is None else ratio <= cap
    return Verdict(f"failure_share hybrid / {against}", scope, ratio, f"<= {cap}", met)


def _best_quality_verdict(scope, hybrid_best: float, cma: dict) -> Verdict:
    best = cma["best_quality_median"]
    ratio = hybrid_best / best if best > 0 else None
    met = hybrid_best >= best if ratio is None else ratio >= BEST_QUALITY_RATIO_MIN
    return Verdict("best_quality hybrid / cmaes", scope, ratio, f">= {BEST_QUALITY_RATIO_MIN}", met)


def _peer_verdicts(scope, hyb: dict, peers: dict) -> list[Verdict]:
    """Against the peer with the lowest failure share and the one with the earliest first
    success (a censored median, None, is the latest)."""
    fewest = min(peers, key=lambda name: peers[name]["failure_share"])
    diff = hyb["failure_share"] - peers[fewest]["failure_share"]
    share = Verdict(f"failure_share hybrid - {fewest}", scope, diff, "<= 0", diff <= 0)
    firsts = {name: row["first_success_median"] for name, row in peers.items()}
    earliest = min(firsts, key=lambda name: math.inf if firsts[name] is None else firsts[name])
    first = _first_success_verdict(
        scope, hyb["first_success_median"], firsts[earliest], against=earliest
    )
    return [share, first]


def _first_success_verdict(scope, hybrid_median, other_median, against="cmaes") -> Verdict:
    """None means "not within the budget" (later than any number)."""
    name, text = f"first_success hybrid - {against}", "<= 0 trials"
    if hybrid_median is None and other_median is None:
        return Verdict(name, scope, None, text, None)
    if hybrid_median is None:
        return Verdict(name, scope, None, text, False)
    if other_median is None:
        return Verdict(name, scope, None, text, True)
    diff = hybrid_median - other_median
    return Verdict(name, scope, diff, text, diff <= 0)


def coco_verdicts(coco: dict, baseline: str) -> list[Verdict]:
    """Per dim: hybrid's failure share <= half of pycma's with the penalty (at dim 10 no
    higher), its first feasible point no later, its median best log10(f - f_opt) no higher;
    against the best of the other optimizers of the run (not a hybrid, not the baseline), no
    higher failure share and no later first success."""
    if "hybrid" not in coco or baseline not in coco:
        return []
    others = [name for name in coco if name != baseline and not name.startswith("hybrid")]
    out = []
    for dim, hyb in coco["hybrid"].items():
        base = coco[baseline].get(dim)
        if base is None:
            continue
        scope = f"dim {dim}"
        cap = FAILURE_SHARE_RATIO_MAX if int(dim) <= 5 else 1.0
        out.append(_failure_ratio_verdict(scope, hyb, base, baseline, cap))
        out.append(
            _first_success_verdict(
                scope, hyb["first_success_median"], base["first_success_median"], baseline
            )
        )
        gaps = hyb["best_log10_gap_median"], base["best_log10_gap_median"]
        known = None not in gaps
        diff = gaps[0] - gaps[1] if known else None
        out.append(
            Verdict(
                f"best_log10_gap hybrid - {baseline}",
                scope,
                diff,
                "<= 0",
                diff <= 0 if known else None,
            )
        )
        peers = {name: coco[name][dim] for name in others if dim in coco[name]}
        if peers:
            out.extend(_peer_verdicts(scope, hyb, peers))
    return out


def all_verdicts(report: dict) -> list[Verdict]:
    return speed_verdicts(report) + learning_verdicts(report.get("learning", {}))
