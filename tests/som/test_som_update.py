import math

import numpy as np
import pytest

from som import SOM, SOMConfig


def tiny_map(config, weights):
    """A 1-D map of len(weights) neurons with the given weights, via the validated state path."""
    weights = np.asarray(weights, dtype=float)
    base = SOM((len(weights),), dim=weights.shape[1], config=config)
    state = base.state_dict()
    state["weights"] = weights.tolist()
    return SOM.from_state_dict(state)


CONFIG = SOMConfig(
    learning_rate=0.4, radius=1.0, radius_final=0.5, decay="inverse", decay_steps=10.0
)
WEIGHTS = [[0.1, 0.1], [0.5, 0.5], [0.9, 0.9]]


def test_eq4_by_hand_two_steps():
    m = tiny_map(CONFIG, WEIGHTS)
    v = np.array([0.2, 0.0])
    # k = 0: gamma = 0.4, sigma = 1.0, winner c = 0, grid distances 0, 1, 2; rho = 1.5
    h = np.array([1.0, math.exp(-1 / 2), math.exp(-4 / 2)])
    coef = 0.4 * h * 1.5
    expected = np.array(WEIGHTS) + coef[:, None] * (v - np.array(WEIGHTS))
    disp = m.update(v, reward=1.5)
    np.testing.assert_allclose(m.weights, expected, rtol=0, atol=1e-15)
    assert disp == pytest.approx(np.sum((expected - np.array(WEIGHTS)) ** 2), rel=1e-12)
    assert m.steps == 1
    # k = 1: gamma = 0.4 / 1.1, sigma = 0.5 + 0.5 / 1.1; the winner is now neuron 0 again
    gamma, sigma = 0.4 / 1.1, 0.5 + 0.5 / 1.1
    assert m.learning_rate() == pytest.approx(gamma)
    assert m.radius() == pytest.approx(sigma)
    v2 = np.array([0.9, 1.0])  # nearest to neuron 2
    h2 = np.exp(-np.array([4.0, 1.0, 0.0]) / (2 * sigma**2))
    before = m.weights.copy()
    expected2 = before + (gamma * h2 * 1.0)[:, None] * (v2 - before)
    disp2 = m.update(v2)
    np.testing.assert_allclose(m.weights, expected2, rtol=0, atol=1e-15)
    assert disp2 == pytest.approx(np.sum((expected2 - before) ** 2), rel=1e-12)
    np.testing.assert_allclose(m.displacements, [disp, disp2])


def test_step_coefficient_is_capped_at_one():
    config = SOMConfig(learning_rate=1.0, radius=1.0, radius_final=0.5)
    m = tiny_map(config, WEIGHTS)
    v = np.array([0.0, 0.3])
    m.update(v, reward=2.5)
    # winner: 1.0 * 1 * 2.5 -> capped at 1, lands exactly on v
    np.testing.assert_array_equal(m.weights[0], v)
    # grid distance 1: 2.5 * exp(-1/2) = 1.52 -> capped, lands on v (no overshoot)
    np.testing.assert_array_equal(m.weights[1], v)
    # grid distance 2: 2.5 * exp(-2) = 0.338 -> not capped
    c = 2.5 * math.exp(-2)
    np.testing.assert_allclose(m.weights[2], np.array([0.9, 0.9]) + c * (v - [0.9, 0.9]))


def test_bubble_moves_only_inside_the_radius():
    config = SOMConfig(learning_rate=0.5, radius=1.0, radius_final=0.5, neighbourhood="bubble")
    m = tiny_map(config, WEIGHTS)
    v = np.array([0.0, 0.0])
    m.update(v)
    np.testing.assert_allclose(m.weights[0], [0.05, 0.05])
    np.testing.assert_allclose(m.weights[1], [0.25, 0.25])
    np.testing.assert_array_equal(m.weights[2], [0.9, 0.9])


def test_zero_reward_leaves_the_map_still_but_counts_the_step():
    m = SOM((3, 3), dim=2, seed=0)
    before = m.weights.copy()
    assert m.update([0.3, 0.3], reward=0.0) == 0.0
    np.testing.assert_array_equal(m.weights, before)
    assert m.steps == 1


def test_higher_reward_moves_further():
    a, b = SOM((4, 4), dim=2, seed=0), SOM((4, 4), dim=2, seed=0)
    v = [0.9, 0.1]
    assert b.update(v, reward=2.5) > a.update(v, reward=0.1)


@pytest.mark.parametrize(
    "reward, fragment",
    [
        (-0.1, "reward=-0.1: expected a finite number >= 0"),
        (float("nan"), "finite"),
        (float("inf"), "finite"),
        (None, "expected a finite number"),
    ],
)
def test_bad_rewards(reward, fragment):
    m = SOM((2, 2), dim=2)
    with pytest.raises(ValueError, match=fragment):
        m.update([0.5, 0.5], reward=reward)
    assert m.steps == 0


def test_update_rejects_a_batch():
    m = SOM((2, 2), dim=2)
    with pytest.raises(ValueError, match="one vector"):
        m.update(np.full((3, 2), 0.5))


def test_converged_window_and_validation():
    m = SOM((3, 3), dim=2, seed=0, config=SOMConfig(history=30))
    assert not m.converged(window=5)
    for _ in range(5):
        m.update([0.5, 0.5], reward=0.0)  # zero displacement
    assert m.converged(window=5)
    assert not m.converged(window=6)  # not enough history yet
    m.update([0.0, 1.0], reward=1.0)
    assert not m.converged(window=5, tol=1e-6)
    with pytest.raises(ValueError, match="window=31 exceeds"):
        m.converged(window=31)
    with pytest.raises(ValueError, match="tol=0.0"):
        m.converged(tol=0.0)
    with pytest.raises(ValueError, match="window=0"):
        m.converged(window=0)


def test_displacement_history_is_bounded():
    m = SOM((2, 2), dim=2, config=SOMConfig(history=10))
    for i in range(25):
        m.update([0.5, i / 25])
    assert m.steps == 25
    assert m.displacements.shape == (10,)


def test_learning_rate_and_radius_schedules_follow_the_step():
    m = SOM(
        (6, 2),
        dim=2,
        config=SOMConfig(
            learning_rate=0.5,
            decay="linear",
            decay_steps=4,
            learning_rate_final=0.1,
            radius_final=1.0,
        ),
    )
    assert m.radius() == 3.0  # half the largest side
    assert [m.learning_rate(k) for k in (0, 2, 4, 8)] == pytest.approx([0.5, 0.3, 0.1, 0.1])
    assert [m.radius(k) for k in (0, 2, 4)] == pytest.approx([3.0, 2.0, 1.0])


def test_same_seed_same_training():
    data = np.random.default_rng(5).random((100, 3))
    a, b = SOM((4, 4), 3, seed=2), SOM((4, 4), 3, seed=2)
    da = [a.update(x, 0.5 + x[0]) for x in data]
    db = [b.update(x, 0.5 + x[0]) for x in data]
    assert da == db
    np.testing.assert_array_equal(a.weights, b.weights)


def test_numpy_scalar_rewards_are_accepted():
    a, b, c = (SOM((3, 3), dim=2, seed=0) for _ in range(3))
    v = [0.2, 0.7]
    assert a.update(v, 1.5) == b.update(v, np.float64(1.5)) == c.update(v, np.array(1.5))
