"""Behaviour of trained maps: coverage, convergence, and the Fig. 9 effect of the adaptive reward."""

import numpy as np
import pytest

from som import SOM, AdaptiveReward

LOW, HIGH = 0.2, 0.6  # the trained region, a cube of side 0.4 inside Omega = [0, 1]^3

# A perfect 5 x 5 x 5 lattice over the cube would put each neuron at the centre of a cube cell of
# side a = 0.4 / 5 = 0.08; the mean distance of a uniform point in a cube to its centre is
# 0.4803 a, so the best achievable quantisation error is about 0.038. A SOM's border neurons are
# pulled inwards (the neighbourhood averages), so we allow 1.6 x that ideal: 0.06. For scale, a map
# collapsed onto the cube's centre scores 0.4803 * 0.4 = 0.19, an untrained uniform map 0.10-0.14.
QE_BOUND = 0.06


def train_on_region(seed, n=1500):
    rng = np.random.default_rng(seed)
    m = SOM((5, 5, 5), dim=3, seed=seed)
    data = rng.uniform(LOW, HIGH, size=(n, 3))
    displacements = np.array([m.update(x) for x in data])
    test = rng.uniform(LOW, HIGH, size=(4000, 3))
    return m, displacements, test


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_map_covers_the_trained_region(seed):
    m, _, test = train_on_region(seed)
    untrained = SOM((5, 5, 5), dim=3, seed=seed)
    assert untrained.quantization_error(test) > 1.4 * QE_BOUND
    assert m.quantization_error(test) < QE_BOUND
    margin = 0.05
    assert np.all((m.weights > LOW - margin) & (m.weights < HIGH + margin))
    # every part of the region is near some neuron: no holes larger than a couple of cells
    assert m.distance(test).max() < 0.2


@pytest.mark.parametrize("seed", [0, 1])
def test_displacement_falls_until_converged(seed):
    m, displacements, _ = train_on_region(seed)
    assert displacements[:100].mean() > 1e3 * displacements[-100:].mean()
    assert m.converged(window=20, tol=1e-4)
    first = next(
        k for k in range(20, len(displacements) + 1) if displacements[k - 20 : k].max() < 1e-4
    )
    assert 20 < first < len(displacements)  # not converged from the start


def quality(x):
    """A trial quality peaked in one corner of the success region (an 'efficiency')."""
    return np.exp(-np.sum((x - np.array([0.8, 0.7, 0.6])) ** 2, axis=-1) / 0.1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_adaptive_reward_pulls_the_map_toward_high_quality(seed):
    """Fig. 9: same successful samples, same initial map; rho from eq. (5) versus rho = 1."""
    samples = np.random.default_rng(100 + seed).uniform(0.0, 1.0, size=(300, 3))
    plain, qarl = SOM((5, 5, 5), 3, seed=seed), SOM((5, 5, 5), 3, seed=seed)
    reward = AdaptiveReward(rho_min=0.1, rho_max=2.5)
    for x in samples:
        plain.update(x, reward=1.0)
        qarl.update(x, reward=reward(quality(x)))
    assert quality(qarl.weights).mean() > quality(plain.weights).mean() + 0.1
    best = np.array([0.8, 0.7, 0.6])
    assert np.linalg.norm(qarl.weights.mean(0) - best) < np.linalg.norm(
        plain.weights.mean(0) - best
    )
