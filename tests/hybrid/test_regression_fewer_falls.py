"""The hybrid's reason to exist, on a fixed seed set: fewer failures than plain CMA-ES, a first
success no later, and a best success as good (the benchmark, ``python -m studies.bench --suite
learning``, measures it at full size)."""

import numpy as np
import pytest

from tests.hybrid.regression_helpers import trace

SEEDS = range(4)
LANDSCAPES = ("ball", "ellipsoid")
BUDGET = 160


@pytest.fixture(scope="module")
def runs():
    return {
        name: [trace(name, land, seed, BUDGET) for land in LANDSCAPES for seed in SEEDS]
        for name in ("hybrid", "cmaes")
    }


def _failure_share(runs):
    return np.mean([~s for _, s, _ in runs])


def _first_success(runs):
    return np.median([int(np.argmax(s)) if s.any() else BUDGET for _, s, _ in runs])


def _best_quality(runs):
    return np.median(
        [opt.best[1] / land.best_quality if opt.best else 0.0 for opt, _, land in runs]
    )


def test_the_hybrid_fails_at_most_two_thirds_as_often_as_cmaes(runs):
    assert _failure_share(runs["hybrid"]) <= 2 / 3 * _failure_share(runs["cmaes"])


def test_the_hybrid_finds_its_first_success_no_later_than_cmaes(runs):
    assert _first_success(runs["hybrid"]) <= _first_success(runs["cmaes"])


def test_the_hybrids_best_success_is_within_2_percent_of_cmaes(runs):
    assert _best_quality(runs["hybrid"]) >= 0.98 * _best_quality(runs["cmaes"])
