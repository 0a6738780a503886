"""Regression: hybrid reaches a first success sooner than qarl and random (dim 3, medians).

The band needs more seeds: there the CMA phase leads uniform sampling by less (measured medians
over 15 seeds, budget 300: hybrid 30, random 46, qarl 116 trials).
"""

import numpy as np
import pytest

from tests.hybrid.regression_helpers import first_success


@pytest.mark.parametrize("landscape, n_seeds, budget", [("ball", 7, 100), ("band", 11, 120)])
def test_hybrid_finds_a_first_success_sooner_than_qarl_and_random(landscape, n_seeds, budget):
    median = {
        name: np.median([first_success(name, landscape, s, budget) for s in range(n_seeds)])
        for name in ("hybrid", "qarl", "random")
    }
    assert median["hybrid"] < median["qarl"], median
    assert median["hybrid"] < median["random"], median
