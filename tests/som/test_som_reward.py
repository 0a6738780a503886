import json
import pickle

import numpy as np
import pytest

from som import AdaptiveReward


def test_eq5_on_a_sequence_of_qualities():
    r = AdaptiveReward(rho_min=0.1, rho_max=2.5)
    assert r(0.30) == 2.5  # first trial, k = 0: rho_max
    # after the second trial the best gets rho_max and the worst rho_min
    assert r(0.10) == pytest.approx(0.1)
    assert r.rho(0.30) == pytest.approx(2.5)
    assert r(0.20) == pytest.approx(0.1 + 2.4 * 0.5)  # linear in between, eq. (5)
    # a better trial arrives: it takes rho_max, and the former best falls
    assert r(0.90) == 2.5
    assert r.rho(0.30) == pytest.approx(0.1 + 2.4 * (0.2 / 0.8))
    r(1.70)
    former_best = r.rho(0.30)
    assert former_best == pytest.approx(0.1 + 2.4 * (0.2 / 1.6))
    assert former_best < 0.5  # "a trial that matched a high reward at the start ... a low reward"
    assert (r.eta_min, r.eta_max, r.count) == (0.10, 1.70, 5)


def test_running_range_includes_the_current_quality():
    r = AdaptiveReward()
    r(1.0)
    assert r(-4.0) == pytest.approx(0.1)  # new minimum: rho_min
    assert r(9.0) == pytest.approx(2.5)  # new maximum: rho_max


def test_degenerate_range_gives_rho_max():
    r = AdaptiveReward(rho_min=0.2, rho_max=2.0)
    assert r.rho(3.0) == 2.0  # nothing recorded yet
    assert r(0.5) == 2.0
    assert r(0.5) == 2.0  # eta_max == eta_min after the first: every quality is the best
    assert r.rho(-10.0) == 2.0
    assert r(0.4) == pytest.approx(0.2)


def test_rho_is_pure_vectorised_and_clips_outside_the_range():
    r = AdaptiveReward()
    for eta in (0.0, 1.0, 0.5):
        r(eta)
    state = r.state_dict()
    rhos = r.rho(np.array([0.0, 0.25, 1.0, -3.0, 7.0]))
    np.testing.assert_allclose(rhos, [0.1, 0.7, 2.5, 0.1, 2.5])
    assert r.state_dict() == state  # nothing recorded
    assert isinstance(r.rho(0.5), float)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"rho_min": 2.5, "rho_max": 2.5}, "rho_min=2.5 must be < rho_max=2.5"),
        ({"rho_min": 3.0, "rho_max": 1.0}, "rho_min=3.0 must be < rho_max=1.0"),
        ({"rho_min": -0.1}, "rho_min=-0.1: expected a finite number >= 0"),
        ({"rho_max": float("inf")}, "rho_max=inf: expected a finite number"),
        ({"rho_min": "a"}, "expected a finite number"),
    ],
)
def test_bad_ranges(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        AdaptiveReward(**kwargs)


def test_bad_qualities_are_rejected_and_not_recorded():
    r = AdaptiveReward()
    r(1.0)
    for bad in (float("nan"), float("inf"), None):
        with pytest.raises(ValueError, match="eta="):
            r(bad)
    with pytest.raises(ValueError, match="eta="):
        r.rho([0.1, float("nan")])
    assert r.count == 1


def test_state_round_trip_json_and_pickle():
    r = AdaptiveReward(0.3, 1.7)
    assert AdaptiveReward.from_state_dict(json.loads(json.dumps(r.state_dict()))).count == 0
    for eta in (0.1234567890123, 3.3, -0.7):
        r(eta)
    for restored in (
        AdaptiveReward.from_state_dict(json.loads(json.dumps(r.state_dict()))),
        pickle.loads(pickle.dumps(r)),
    ):
        assert restored.state_dict() == r.state_dict()
        assert restored(1.1) == r.rho(1.1)


def test_bad_state_is_rejected():
    state = AdaptiveReward().state_dict()
    state.update(count=2, eta_min=1.0, eta_max=0.0)
    with pytest.raises(ValueError, match="eta_min=1.0 must be <= eta_max=0.0"):
        AdaptiveReward.from_state_dict(state)
    state.update(count=-1)
    with pytest.raises(ValueError, match="count=-1"):
        AdaptiveReward.from_state_dict(state)
