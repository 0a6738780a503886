import numpy as np
import pytest
from scipy.spatial.distance import cdist

import som.map
from som import SOM


def brute_force(vectors, weights):
    d = cdist(vectors, weights)
    return d.argmin(axis=1), d.min(axis=1)


def test_grid_coordinates_and_sizes():
    m = SOM((2, 3, 4), dim=3, seed=0)
    assert m.n_neurons == 24
    assert m.weights.shape == (24, 3)
    assert m.grid.shape == (24, 3)
    assert m.grid.dtype.kind == "i"
    assert {tuple(g) for g in m.grid} == {
        (i, j, k) for i in range(2) for j in range(3) for k in range(4)
    }
    assert m.steps == 0


def test_uniform_init_inside_box_and_seeded():
    a, b, c = SOM((5, 5, 5), 3, seed=7), SOM((5, 5, 5), 3, seed=7), SOM((5, 5, 5), 3, seed=8)
    assert np.all((a.weights >= 0) & (a.weights <= 1))
    np.testing.assert_array_equal(a.weights, b.weights)
    assert not np.array_equal(a.weights, c.weights)


def test_grid_init_spreads_regularly():
    m = SOM((2, 4), dim=3, init="grid")
    assert set(m.weights[:, 0]) == {0.25, 0.75}
    assert set(m.weights[:, 1]) == {0.125, 0.375, 0.625, 0.875}
    assert set(m.weights[:, 2]) == {0.5}
    # grid init is independent of the seed
    np.testing.assert_array_equal(m.weights, SOM((2, 4), dim=3, seed=3, init="grid").weights)
    with pytest.raises(ValueError, match="len\\(shape\\) <= dim"):
        SOM((2, 2, 2), dim=2, init="grid")


def test_single_vector_queries_return_python_scalars():
    m = SOM((3, 3), dim=2, init="grid")
    v = np.array([0.1, 0.9])
    c = m.winner(v)
    assert isinstance(c, int)
    d = m.distance(v)
    assert isinstance(d, float)
    assert m.winner_distance(v) == (c, d)
    assert d == pytest.approx(np.linalg.norm(v - m.weights[c]))  # eq. (2)
    np.testing.assert_array_equal(m.weights[c], [1 / 6, 5 / 6])


def test_batch_queries_match_brute_force():
    m = SOM((5, 5, 5), dim=3, seed=1)
    v = np.random.default_rng(2).random((2000, 3))
    winners, dists = brute_force(v, m.weights)
    np.testing.assert_array_equal(m.winner(v), winners)
    np.testing.assert_allclose(m.distance(v), dists, rtol=0, atol=1e-15)
    w, d = m.winner_distance(v)
    np.testing.assert_array_equal(w, winners)
    np.testing.assert_array_equal(d, m.distance(v))


def test_distance_to_a_neuron_is_exactly_zero():
    m = SOM((4, 4), dim=2, seed=0)
    d = m.distance(m.weights)
    np.testing.assert_array_equal(d, 0.0)
    np.testing.assert_array_equal(m.winner(m.weights), np.arange(16))


def test_chunked_query_equals_unchunked(monkeypatch):
    m = SOM((5, 5), dim=4, seed=3)
    v = np.random.default_rng(4).random((1001, 4))
    whole = m.winner_distance(v)
    monkeypatch.setattr(som.map, "_MAX_BLOCK_ELEMENTS", 7 * 25 + 3)  # chunks of 7 rows
    chunked = m.winner_distance(v)
    np.testing.assert_array_equal(whole[0], chunked[0])
    np.testing.assert_array_equal(whole[1], chunked[1])


def test_empty_batch():
    m = SOM((2, 2), dim=3)
    assert m.winner(np.empty((0, 3))).shape == (0,)
    assert m.distance(np.empty((0, 3))).shape == (0,)
    with pytest.raises(ValueError, match="at least one"):
        m.quantization_error(np.empty((0, 3)))


@pytest.mark.parametrize(
    "bad, fragment",
    [
        ([0.5, 0.5], r"shape \(2,\); expected \(3,\) or \(M, 3\)"),
        (np.zeros((4, 2)), r"shape \(4, 2\)"),
        (np.zeros((2, 2, 3)), r"shape \(2, 2, 3\)"),
        ([0.5, float("nan"), 0.5], "non-finite value \\(nan\\)"),
        ([0.5, float("inf"), 0.5], "non-finite value \\(inf\\)"),
        ([0.5, 1.2, 0.5], "value 1.2 outside the unit box"),
        ([[0.5, 0.5, 0.5], [-0.3, 0.5, 0.5]], "value -0.3 outside the unit box"),
        (["a", "b", "c"], "numeric"),
    ],
)
def test_bad_vectors_raise_naming_the_value(bad, fragment):
    m = SOM((2, 2), dim=3)
    for method in (m.winner, m.distance, m.update):
        with pytest.raises(ValueError, match=fragment):
            method(bad)


def test_rounding_just_outside_the_box_is_clipped():
    m = SOM((2, 2), dim=2, init="grid")
    assert m.winner([1.0 + 1e-12, -1e-12]) == m.winner([1.0, 0.0])


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"shape": (), "dim": 2}, "non-empty"),
        ({"shape": (2, 0), "dim": 2}, "positive integers"),
        ({"shape": (2, 2.5), "dim": 2}, "positive integers"),
        ({"shape": 5, "dim": 2}, "sequence"),
        ({"shape": (2, 2), "dim": 0}, "dim=0"),
        ({"shape": (2, 2), "dim": 2, "seed": -1}, "seed=-1"),
        ({"shape": (2, 2), "dim": 2, "config": {"learning_rate": 0.1}}, "must be a SOMConfig"),
    ],
)
def test_bad_construction(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        SOM(**kwargs)


def test_quantization_error_is_mean_distance():
    m = SOM((3, 3), dim=2, seed=0)
    data = np.random.default_rng(0).random((50, 2))
    assert m.quantization_error(data) == pytest.approx(brute_force(data, m.weights)[1].mean())


def test_weights_and_grid_are_read_only_views():
    m = SOM((2, 2), dim=2, seed=0)
    with pytest.raises(ValueError, match="read-only"):
        m.weights[0, 0] = 5.0
    with pytest.raises(ValueError, match="read-only"):
        m.grid[0, 0] = 3
    assert np.all((m.weights >= 0) & (m.weights <= 1))


def test_assigning_weights_is_validated():
    m = SOM((2, 2), dim=2, seed=0)
    m.weights = np.full((4, 2), 0.25)
    np.testing.assert_array_equal(m.distance([0.25, 0.25]), 0.0)
    with pytest.raises(ValueError, match=r"weights have shape \(3, 2\); expected \(4, 2\)"):
        m.weights = np.zeros((3, 2))
    with pytest.raises(ValueError, match="weights has a value 2.0 outside the unit box"):
        m.weights = np.full((4, 2), 2.0)
    with pytest.raises(ValueError, match="non-finite"):
        m.weights = np.full((4, 2), np.nan)
