"""The issue's targets, evaluated against a benchmark report (PASS / MISS, or n/a if unmeasured)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

TRIAL_VS_PHYSICS_MIN = 0.85
PARALLEL_EFFICIENCY_MIN = 0.90
DECISION_CANDIDATES_PER_S_MIN = 1e6
FAILURE_SHARE_RATIO_MAX = 0.5  # hybrid's failure share <= half of cmaes's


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
    """Per dim: hybrid's failure share <= half of cmaes's; its first success no later."""
    if "hybrid" not in learning or "cmaes" not in learning:
        return []
    out = []
    for dim, hyb in learning["hybrid"].items():
        cma = learning["cmaes"].get(dim)
        if cma is None:
            continue
        scope = f"dim {dim}"
        ratio = hyb["failure_share"] / cma["failure_share"] if cma["failure_share"] > 0 else None
        out.append(
            Verdict(
                "failure_share hybrid / cmaes",
                scope,
                ratio,
                f"<= {FAILURE_SHARE_RATIO_MAX}",
                None if ratio is None else ratio <= FAILURE_SHARE_RATIO_MAX,
            )
        )
        out.append(
            _first_success_verdict(scope, hyb["first_success_median"], cma["first_success_median"])
        )
    return out


def _first_success_verdict(scope, hybrid_median, cmaes_median) -> Verdict:
    """None means "not within the budget" (later than any number)."""
    name, text = "first_success hybrid - cmaes", "<= 0 trials"
    if hybrid_median is None and cmaes_median is None:
        return Verdict(name, scope, None, text, None)
    if hybrid_median is None:
        return Verdict(name, scope, None, text, False)
    if cmaes_median is None:
        return Verdict(name, scope, None, text, True)
    diff = hybrid_median - cmaes_median
    return Verdict(name, scope, diff, text, diff <= 0)


def all_verdicts(report: dict) -> list[Verdict]:
    return speed_verdicts(report) + learning_verdicts(report.get("learning", {}))
