"""Regression: the paper's Fig. 10 effect (the paper's QARL) and seed determinism."""

import numpy as np
import pytest

from tests.hybrid.regression_helpers import trace

SEEDS = range(5)
CHECKPOINTS = (100, 125, 150)
BAND = {"fraction": 0.2}  # a wide band: a success share like the NAO's (~19-24 %)


def ratio_medians(**options):
    ratios = []
    for seed in SEEDS:
        _, successes, _ = trace(
            "qarl", "band", seed, max(CHECKPOINTS), BAND, preset="paper", **options
        )
        ratios.append([successes[:k].sum() / (k - successes[:k].sum()) for k in CHECKPOINTS])
    return np.median(ratios, axis=0)


def test_adaptive_vigilance_holds_ns_over_nf_near_one_after_100_trials():
    adaptive = ratio_medians(adaptive_vigilance=True)
    fixed = ratio_medians(adaptive_vigilance=False, vigilance=-0.15)
    assert np.all((adaptive >= 0.8) & (adaptive <= 1.25)), adaptive
    assert np.all((fixed < 0.8) | (fixed > 1.25)), fixed


@pytest.mark.parametrize("name", ["random", "cmaes", "qarl", "hybrid"])
def test_same_seed_gives_the_same_asked_points(name):
    def asked(seed):
        opt, _, land = (
            trace(name, "band", seed, 0, BAND, handoff_successes=2)
            if name == "hybrid"
            else trace(name, "band", seed, 0, BAND)
        )
        points = []
        for _ in range(30):
            X = opt.ask(2)
            opt.tell(X, land.evaluate(X))
            points.append(X)
        return np.array(points), opt.status()["phase"]

    (a, phase), (b, _), (c, _) = asked(4), asked(4), asked(5)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    if name == "hybrid":
        assert phase == "region"  # the sequence crossed the handoff
