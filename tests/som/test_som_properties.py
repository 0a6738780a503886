import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.distance import cdist

from som import DECAYS, NEIGHBOURHOODS, SOM, AdaptiveReward, SOMConfig

unit = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)


@st.composite
def map_and_data(draw):
    shape = tuple(draw(st.lists(st.integers(1, 4), min_size=1, max_size=3)))
    dim = draw(st.integers(1, 4))
    config = SOMConfig(
        learning_rate=draw(st.floats(min_value=1e-3, max_value=1.0)),
        decay=draw(st.sampled_from(DECAYS)),
        decay_steps=draw(st.floats(min_value=0.5, max_value=500.0)),
        neighbourhood=draw(st.sampled_from(NEIGHBOURHOODS)),
    )
    init = "grid" if len(shape) <= dim and draw(st.booleans()) else "uniform"
    m = SOM(shape, dim, seed=draw(st.integers(0, 2**31)), init=init, config=config)
    n = draw(st.integers(1, 25))
    vectors = draw(arrays(np.float64, (n, dim), elements=unit))
    rewards = draw(st.lists(st.floats(min_value=0.0, max_value=1e6), min_size=n, max_size=n))
    return m, vectors, rewards


@settings(max_examples=150, deadline=None)
@given(map_and_data())
def test_weights_stay_in_the_box_and_finite(case):
    m, vectors, rewards = case
    for v, rho in zip(vectors, rewards):
        displacement = m.update(v, reward=rho)
        assert np.isfinite(displacement) and displacement >= 0.0
        assert np.all(np.isfinite(m.weights))
        assert np.all((m.weights >= 0.0) & (m.weights <= 1.0))
    assert m.steps == len(vectors)


@settings(max_examples=100, deadline=None)
@given(map_and_data())
def test_batch_queries_agree_with_brute_force(case):
    m, vectors, _ = case
    d = cdist(vectors, m.weights)
    winners = m.winner(vectors)
    dists = m.distance(vectors)
    np.testing.assert_allclose(dists, d.min(axis=1), rtol=0, atol=1e-12)
    # the chosen winner is a nearest neuron (ties may pick either)
    np.testing.assert_allclose(d[np.arange(len(vectors)), winners], d.min(axis=1), atol=1e-12)
    for i in range(len(vectors)):  # one vector at a time: also a nearest neuron
        assert d[i, m.winner(vectors[i])] <= d[i].min() + 1e-12


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(finite, min_size=1, max_size=30),
    st.floats(min_value=0.0, max_value=10.0),
    st.floats(min_value=1e-3, max_value=10.0),
)
@example(etas=[0.0, 5e-324], rho_min=0.0, width=1.0)  # halving rounds this range to 0
@example(etas=[-5e-324, 5e-324], rho_min=1.0, width=0.5)
def test_adaptive_reward_stays_in_range_and_the_best_gets_rho_max(etas, rho_min, width):
    r = AdaptiveReward(rho_min=rho_min, rho_max=rho_min + width)
    for eta in etas:
        rho = r(eta)
        assert r.rho_min <= rho <= r.rho_max
        if eta == r.eta_max:
            assert rho == r.rho_max
    assert r.rho(min(etas)) == (r.rho_max if min(etas) == max(etas) else r.rho_min)
