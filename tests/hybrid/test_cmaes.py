"""cmaes: pycma ask/tell with success-above-failure ranking, own RNG, buffered generations."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hybrid
from hybrid.landscapes import make_landscape
from hybrid.optimizers.cmaes import CMAConfig, outcome_costs

rewards = st.floats(-1e12, 1e12, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.booleans(), rewards), min_size=1, max_size=20))
def test_costs_rank_every_success_above_every_failure(pairs):
    outcomes = [hybrid.Outcome(s, r) for s, r in pairs]
    costs = outcome_costs(outcomes)
    for (s1, r1), c1 in zip(pairs, costs):
        for (s2, r2), c2 in zip(pairs, costs):
            if s1 and not s2:
                assert c1 < c2
            elif s1 == s2 and r1 > r2:
                assert c1 <= c2  # strict unless the offset's rounding ties them
            if s1 == s2 and not s1 and r1 > r2:
                assert c1 < c2  # failures are not offset: exact


def test_global_numpy_rng_is_untouched():
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    opt = hybrid.make("cmaes", bounds=[(0, 1)] * 3, seed=0)
    land = make_landscape("ball", 3)
    for _ in range(5):
        X = opt.ask(opt._engine.es.popsize)
        opt.tell(X, land.evaluate(X))
    assert np.array_equal(np.random.get_state()[1], before)


def test_generation_is_told_to_pycma_only_when_complete():
    opt = hybrid.make("cmaes", bounds=[(0, 1)] * 2, seed=0, popsize=6)
    land = make_landscape("ball", 2)
    for k in (2, 2):
        X = opt.ask(k)
        opt.tell(X, land.evaluate(X))
        assert opt._engine.es.countiter == 0
    X = opt.ask(2)
    opt.tell(X, land.evaluate(X))
    assert opt._engine.es.countiter == 1


def test_ask_beyond_the_generation_enlarges_it():
    opt = hybrid.make("cmaes", bounds=[(0, 1)] * 2, seed=0, popsize=6)
    X = opt.ask(9)
    assert X.shape == (9, 2) and len(np.unique(X, axis=0)) == 9
    opt.tell(X, make_landscape("ball", 2).evaluate(X))
    assert opt._engine.es.countiter == 1


def test_tell_must_match_the_asked_points_in_order():
    opt = hybrid.make("cmaes", bounds=[(-1, 1)] * 2, seed=0)
    X = opt.ask(3)
    outcomes = [hybrid.Outcome(False, 0.1)] * 3
    with pytest.raises(ValueError, match="does not match the asked point"):
        opt.tell(X[::-1], outcomes)
    with pytest.raises(ValueError, match="only 3 asked"):
        opt.tell(np.vstack([X, X[:1]]), outcomes + outcomes[:1])
    opt.tell(X, outcomes)


def test_step_size_starts_at_sigma0_in_unit_units():
    opt = hybrid.make("cmaes", bounds=[(0, 100)] * 2, seed=0, sigma0=0.1, x0="center")
    assert opt._engine.es.sigma == pytest.approx(0.1)
    assert np.allclose(opt._engine.es.mean, 0.5)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"sigma0": 0.0}, "sigma0"),
        ({"sigma0": 2.0}, "sigma0"),
        ({"popsize": 1}, "popsize"),
        ({"x0": "middle"}, r"expected one of \['random', 'center'\]"),
    ],
)
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CMAConfig(**kwargs)


def test_converges_into_the_ball_and_state_survives_json():
    land = make_landscape("ball", 3, seed=1)
    opt = hybrid.make("cmaes", bounds=land.bounds, seed=1)
    for _ in range(40):
        X = opt.ask(4)
        opt.tell(X, land.evaluate(X))
        opt = hybrid.restore(json.loads(json.dumps(opt.state_dict())))
    assert opt.best is not None and land.is_success(opt.best[0][None])[0]
