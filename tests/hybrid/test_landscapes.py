"""Toy landscapes: known success fraction and best quality, survival rising towards the region."""

import pickle
import re
from pathlib import Path

import numpy as np
import pytest

import hybrid
from hybrid.landscapes import LANDSCAPES, make_landscape

NAMES = sorted(LANDSCAPES)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", [2, 3, 10])
def test_success_fraction_matches_monte_carlo(name, dim):
    land = make_landscape(name, dim, seed=4)
    X = np.random.default_rng(dim).random((100_000, dim))
    estimate = land.is_success(X).mean()
    p = land.success_fraction
    assert abs(estimate - p) < 5 * np.sqrt(p * (1 - p) / len(X))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", [2, 5])
def test_best_quality_is_reached_inside_the_region(name, dim):
    land = make_landscape(name, dim, seed=2)
    best = land(land.best_x)
    assert best.success and best.reward == pytest.approx(land.best_quality)
    X = np.random.default_rng(0).random((50_000, dim))
    inside = X[land.is_success(X)]
    assert np.all(land.quality(inside) <= land.best_quality + 1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_failure_reward_grows_towards_the_region(name):
    land = make_landscape(name, 3, seed=1)
    X = np.random.default_rng(3).random((2000, 3))
    outcomes = land.evaluate(X)
    failures = [(o.metrics["distance"], o.reward) for o in outcomes if not o.success]
    dist, reward = np.array(failures).T
    order = np.argsort(dist)
    assert np.all(np.diff(reward[order]) <= 0) and np.all((reward > 0) & (reward < 1))


def test_islands_have_different_peaks_and_are_separated():
    land = make_landscape("islands", 4, seed=0, peaks=(1.0, 0.5, 0.25))
    lows, highs = land.lows, land.highs
    for i in range(3):
        for j in range(i + 1, 3):
            gaps = np.maximum(lows[j] - highs[i], lows[i] - highs[j])
            assert gaps.max() >= land.gap
    qualities = [land(c).reward for c in land.centres]
    assert qualities == pytest.approx([1.0, 0.5, 0.25])


def test_ellipsoid_is_thin_and_rotated():
    land = make_landscape("ellipsoid", 3, seed=0)
    assert land.aspect_used == 20.0
    assert not np.any(np.isclose(np.abs(land.axis), 1.0))  # not along a coordinate axis
    tip = land.centre + 0.99 * land.long_axis * land.axis
    side = land.centre + 1.5 * land.thin_axis * np.linalg.svd(land.axis[None])[2][1]
    assert land(tip).success and not land(side).success


@pytest.mark.parametrize("dim", [2, 3, 5])
def test_edge_has_its_best_success_on_the_boundary_far_along_the_long_axis(dim):
    land = make_landscape("edge", dim, seed=3)
    outward = land.best_x - land.centre
    assert land(land.best_x).success and not land(land.centre + 1.001 * outward).success
    assert land(land.centre).reward == pytest.approx(0.5 * land.best_quality)
    # where a success is found the quality climbs mostly across the thin axis ...
    assert abs(land.quality_direction @ land.axis) < 0.5
    # ... while the best success lies most of the way to the tip of the long one
    assert outward @ land.axis > 0.6 * land.long_axis


@pytest.mark.parametrize("dim", [2, 3, 10])
def test_shell_is_thin_curved_and_inside_the_box(dim):
    land = make_landscape("shell", dim, seed=5)
    assert np.all(land.centre - land.radius - land.half_width > 0)
    assert np.all(land.centre + land.radius + land.half_width < 1)
    u = (land.best_x - land.centre) / land.radius
    assert land(land.best_x).success and land(land.best_x).reward == pytest.approx(1.0)
    # across the shell: in at +-0.9 w, out at +-1.1 w and at the centre
    for off in (0.9, -0.9):
        assert land(land.best_x + off * land.half_width * u).success
    for off in (1.1, -1.1):
        assert not land(land.best_x + off * land.half_width * u).success
    assert not land(land.centre).success
    # curved: the point opposite the best is in the shell, the midpoint between them is not
    opposite = land.centre - land.radius * u
    assert land(opposite).success and land(opposite).reward < 0.2 * land.best_quality


def test_coins_walk_by_a_fixed_coin_of_each_point_inside_the_ball():
    land = make_landscape("coins", 3, seed=1, fraction=0.01)
    rng = np.random.default_rng(0)
    inside = land.centre + 0.9 * land.radius * rng.uniform(-1, 1, (4000, 3)) / np.sqrt(3)
    hits = land.is_success(inside)
    assert abs(hits.mean() - land.success_share) < 0.03
    again = pickle.loads(pickle.dumps(land))
    assert np.array_equal(again.is_success(inside), hits)  # the same point, the same outcome
    # neighbours 1e-9 apart tell nothing: they agree no more often than chance
    near = land.is_success(inside + 1e-9)
    chance = hits.mean() ** 2 + (1 - hits.mean()) ** 2
    assert abs(np.mean(near == hits) - chance) < 0.03
    outside = land.centre + np.r_[1.5 * land.radius, 0.0, 0.0]
    assert not land.is_success(outside)[0]
    falls = [o for o in land.evaluate(inside[:200]) if not o.success]
    assert all(o.reward == pytest.approx(0.9) for o in falls)
    assert land(outside).reward < 0.9


def test_landscape_is_a_picklable_trial():
    land = make_landscape("band", 3, seed=0)
    again = pickle.loads(pickle.dumps(land))
    x = np.full(3, 0.3)
    assert again(x, seed=7) == land(x)
    assert isinstance(land(x), hybrid.Outcome)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: make_landscape("cube", 3), r"unknown landscape 'cube'; valid: ball, band"),
        (
            lambda: make_landscape("ball", 3, radius=0.2),
            r"^unknown option\(s\) \['radius'\] for landscape 'ball'; "
            r"valid: seed, survival_scale, fraction, peak$",
        ),
        (lambda: make_landscape("ball", 1), r"dim=1: expected an int in \[2, 10\]"),
        (lambda: make_landscape("ball", 11), "dim=11"),
        (lambda: make_landscape("ball", 3, fraction=0.0), "fraction"),
        (lambda: make_landscape("ball", 10, fraction=0.2), "would not fit"),
        (lambda: make_landscape("islands", 10, fraction=0.2), "too large"),
        (lambda: make_landscape("band", 3, amplitude=0.6), "amplitude"),
        (lambda: make_landscape("ellipsoid", 3, aspect=1000.0), "reaches"),
        (lambda: make_landscape("edge", 3, tilt=0.0), r"tilt=0.0: expected"),
        (lambda: make_landscape("shell", 3, radius=0.49), "would not fit"),
        (lambda: make_landscape("shell", 3, half_width=0.5), r"half_width=0.5: expected"),
        (lambda: make_landscape("coins", 3, success_share=0.0), r"success_share=0.0: expected"),
        (
            lambda: make_landscape("coins", 3, success_share=1e-4),
            r"success_share=0.0001: expected",
        ),
        (lambda: make_landscape("ball", 3)(np.zeros(4)), r"shape \(3,\)"),
    ],
)
def test_bad_input_is_refused(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_islands_name_the_region_of_a_point_and_the_best_one():
    land = make_landscape("islands", 3, seed=2, peaks=(0.4, 1.0, 0.7))
    assert land.region_index(land.centres).tolist() == [0, 1, 2]
    assert land.best_region == 1
    ball = make_landscape("ball", 3, seed=2)
    assert ball.region_index(np.random.default_rng(0).random((4, 3))).tolist() == [0] * 4
    assert ball.best_region == 0


def test_the_readme_describes_every_landscape():
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    section = readme.split("### Toy landscapes", 1)[1].split("\n## ", 1)[0]
    assert [name for name in NAMES if not re.search(rf'`"{name}"`\s\(', section)] == []
