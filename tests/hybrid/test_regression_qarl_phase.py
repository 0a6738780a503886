"""Regression: after the handoff (toy ball, dim 3, 200 trials, 6 seeds, hybrid defaults)."""

import numpy as np
import pytest

from tests.hybrid.regression_helpers import trace

SEEDS = range(6)
BUDGET = 200


def hybrid_runs():
    return [trace("hybrid", "ball", seed, BUDGET) for seed in SEEDS]


@pytest.fixture(scope="module")
def runs():
    return hybrid_runs()


def test_every_run_hands_off(runs):
    assert all(opt.status()["handoff_trial"] is not None for opt, _, _ in runs)


def test_recommendation_improves_on_the_best_cma_phase_success(runs):
    gains = []
    for opt, _, land in runs:
        recommended = land(opt.recommend())
        assert recommended.success
        gains.append(recommended.reward - opt.status()["best_cma_reward"])
    assert np.median(gains) > 0.0, gains


def qarl_phase_failure_shares(runs, other):
    mine, theirs = [], []
    for seed, (opt, successes, _) in zip(SEEDS, runs):
        start = opt.status()["handoff_trial"]
        _, other_successes, _ = trace(other, "ball", seed, BUDGET)
        mine.append(1.0 - successes[start:].mean())
        theirs.append(1.0 - other_successes[start:].mean())
    return np.median(mine), np.median(theirs)


def test_qarl_phase_fails_less_than_random_over_the_same_trials(runs):
    mine, random = qarl_phase_failure_shares(runs, "random")
    assert mine < random, (mine, random)


def test_qarl_phase_fails_less_than_cmaes_over_the_same_trials(runs):
    mine, cmaes = qarl_phase_failure_shares(runs, "cmaes")
    assert mine < cmaes, (mine, cmaes)


@pytest.mark.xfail(
    strict=True,
    reason=(
        "the seeds' uniform QARL sampling: measured median failure share over the QARL-phase trials "
        "0.38 for hybrid vs 0.10 for cmaes (ball, dim 3, 200 trials, 6 seeds). CMA-ES converged "
        "inside the ball rarely fails; uniform QARL keeps exploring the whole box: Algorithm 1 raises "
        "s_vig until the saturation rule lowers it, so it tries the best 1-in-1000 uniform candidates, "
        "~40 % of which still fail"
    ),
)
def test_uniform_sampling_qarl_phase_fails_less_than_cmaes():
    runs = [
        trace("hybrid", "ball", seed, BUDGET, sampling="uniform", region_search="qarl")
        for seed in SEEDS
    ]
    mine, cmaes = qarl_phase_failure_shares(runs, "cmaes")
    assert mine < cmaes, (mine, cmaes)


@pytest.mark.slow
def test_near_success_sampling_keeps_the_qarl_phase_safe_in_dim_10():
    shares = {}
    for sampling in ("near_success", "uniform"):
        shares[sampling] = []
        for seed in range(5):
            opt, successes, _ = trace(
                "hybrid", "ball", seed, 200, dim=10, sampling=sampling, region_search="qarl"
            )
            start = opt.status()["handoff_trial"]
            assert start is not None
            shares[sampling].append(1.0 - successes[start:].mean())
    assert np.median(shares["near_success"]) < 0.5 * np.median(shares["uniform"]), shares
