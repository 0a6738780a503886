"""python -m studies.bench --suite coco: COCO bbob-constrained problems as success/failure trials."""

import json
import math

import numpy as np
import pytest

cocoex = pytest.importorskip("cocoex")

from studies import bench  # noqa: E402
from studies.bench import coco as bench_coco  # noqa: E402


def test_a_coco_trial_succeeds_exactly_when_feasible_and_the_optimum_scores_zero():
    trial = bench_coco.narrow_problems(bench_coco.CocoConfig.quick(dims=(2,)))[0]
    problem = bench_coco._problem(trial.problem_id)
    rng = np.random.default_rng(0)
    for x in rng.uniform(problem.lower_bounds, problem.upper_bounds, (200, 2)):
        outcome = trial(x)
        feasible = np.all(np.asarray(problem.constraint(x)) <= 0)
        assert outcome.success == feasible
        assert outcome.reward <= 0.0 and math.isfinite(outcome.reward)
    assert bench_coco.best_value(problem) == pytest.approx(trial.f_opt)


def test_narrow_problems_are_narrow():
    config = bench_coco.CocoConfig.quick(dims=(3,))
    for trial in bench_coco.narrow_problems(config):
        problem = bench_coco._problem(trial.problem_id)
        assert bench_coco.feasible_fraction(problem, config.narrow_samples) < config.narrow_fraction


def test_the_quick_suite_reports_every_optimizer_per_dim(tmp_path):
    out = tmp_path / "coco.json"
    code = bench.main(
        [
            "--suite",
            "coco",
            "--quick",
            "--n-jobs",
            "1",
            "--json",
            str(out),
            "--optimizers",
            "hybrid,cmaes,pycma_penalty",
        ]
    )
    assert code == 0
    report = json.loads(out.read_text())
    assert set(report["coco"]) == {"hybrid", "cmaes", "pycma_penalty"}
    for by_dim in report["coco"].values():
        assert set(by_dim) == {"2", "3"}
        for row in by_dim.values():
            assert 0.0 <= row["failure_share"] <= 1.0 and row["runs"] >= 1
    runs = report["coco_runs"]
    assert all(r["trials"] == 40 for r in runs)
    assert (tmp_path / "coco_coco.png").exists()
    targets = {(t["target"], t["scope"]) for t in report["targets"]}
    for dim in ("2", "3"):
        assert ("failure_share hybrid / pycma_penalty", f"dim {dim}") in targets
        assert ("first_success hybrid - cmaes", f"dim {dim}") in targets  # cmaes: the peer


def test_bad_coco_settings_are_refused():
    with pytest.raises(ValueError, match="not a bbob-constrained dimension"):
        bench_coco.CocoConfig(dims=(4,))
    with pytest.raises(ValueError, match="unknown name 'nope'"):
        bench_coco.CocoConfig(optimizers=("nope",))
    with pytest.raises(
        ValueError, match=r"CocoConfig.instances: expected at least one value, got \(\)"
    ):
        bench_coco.CocoConfig(instances=())
