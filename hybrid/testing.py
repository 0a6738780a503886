"""The optimizer contract, as plain check functions a plugin author can run on their own optimizer.

    from hybrid.testing import check_optimizer
    check_optimizer(lambda bounds, seed: MyOptimizer(bounds, seed=seed))

or one check at a time (``CHECKS`` lists them), e.g. parametrised in pytest as in
``tests/hybrid/test_contract.py``. A check raises ``AssertionError`` naming what broke.
"""
from __future__ import annotations

import copy
import json
import math
import pickle
from typing import Callable

import numpy as np

from .base import Optimizer, Outcome
from .registry import restore

Factory = Callable[[list, int], Optimizer]

# Physical bounds of different widths and signs, so unit mapping mistakes show.
CONTRACT_BOUNDS = [(-2.0, 3.0), (0.0, 10.0), (5.0, 5.5)]
_CENTRE = np.array([0.4, 0.6, 0.5])


def contract_trial(opt: Optimizer, X: np.ndarray) -> list[Outcome]:
    """A success ball (radius 0.3 of the unit box) with quality peaking at its centre."""
    lo, hi = opt.bounds[:, 0], opt.bounds[:, 1]
    dist = np.linalg.norm((X - lo) / (hi - lo) - _CENTRE[: X.shape[1]], axis=1)
    return [Outcome(True, float(1.0 - d)) if d < 0.3 else Outcome(False, float(1.0 / (1.0 + d)))
            for d in dist]


def _run(opt: Optimizer, rounds: int, batch: int) -> list[np.ndarray]:
    asked = []
    for _ in range(rounds):
        if opt.stopped:
            break
        X = opt.ask(batch)
        asked.append(X.copy())
        opt.tell(X, contract_trial(opt, X))
    return asked


def check_ask_shape_and_bounds(factory: Factory) -> None:
    opt = factory(CONTRACT_BOUNDS, 0)
    bounds = np.asarray(CONTRACT_BOUNDS)
    for n in (1, 3, 8, 13):
        X = opt.ask(n)
        assert isinstance(X, np.ndarray) and X.shape == (n, len(CONTRACT_BOUNDS)), \
            f"ask({n}) returned shape {np.shape(X)}, expected {(n, len(CONTRACT_BOUNDS))}"
        assert np.all(np.isfinite(X)), f"ask({n}) returned non-finite values"
        assert np.all(X >= bounds[:, 0]) and np.all(X <= bounds[:, 1]), \
            f"ask({n}) returned points outside the bounds"
        opt.tell(X, contract_trial(opt, X))


def _expect_value_error(action, what: str) -> None:
    try:
        action()
    except ValueError:
        return
    raise AssertionError(f"tell accepted {what}; expected a ValueError")


def check_tell_validation(factory: Factory) -> None:
    opt = factory(CONTRACT_BOUNDS, 0)
    X = opt.ask(3)
    good = contract_trial(opt, X)
    _expect_value_error(lambda: opt.tell(X[:, :2], good), "points of the wrong dimension")
    _expect_value_error(lambda: opt.tell(X[0], good[:1]), "a 1-D array of points")
    _expect_value_error(lambda: opt.tell(X, good[:2]), "a count mismatch")
    outside = X.copy()
    outside[1, 1] = CONTRACT_BOUNDS[1][1] + 1.0
    _expect_value_error(lambda: opt.tell(outside, good), "a point outside the bounds")
    with_nan = X.copy()
    with_nan[0, 0] = np.nan
    _expect_value_error(lambda: opt.tell(with_nan, good), "a NaN coordinate")
    for bad in (math.nan, math.inf):
        try:
            Outcome(False, bad)
        except ValueError:
            continue
        raise AssertionError(f"Outcome accepted reward {bad!r}")
    opt.tell(X, good)  # the refused tells left the optimizer usable
    assert opt.n_told == 3, f"n_told is {opt.n_told} after one accepted tell of 3 points"


def check_state_dict_round_trip(factory: Factory) -> None:
    for batch in (1, 4):
        opt = factory(CONTRACT_BOUNDS, 3)
        _run(opt, rounds=25 // batch + 3, batch=batch)
        state = json.loads(json.dumps(opt.state_dict()))
        assert state.get("name") == opt.name, "state_dict() must carry the registered name"
        twin = restore(state)
        for _ in range(3):
            A, B = opt.ask(batch), twin.ask(batch)
            assert np.array_equal(A, B), "the restored optimizer asked different points"
            opt.tell(A, contract_trial(opt, A))
            twin.tell(B, contract_trial(twin, B))
        assert opt.status() == twin.status(), "status differs after the round trip"
        half = factory(CONTRACT_BOUNDS, 3)
        half.ask(2)  # asked, not told: the state carries the buffer too
        twin = restore(json.loads(json.dumps(half.state_dict())))
        assert np.array_equal(half.ask(2), twin.ask(2)), "round trip mid-batch changed the ask"


def check_pickle_and_deepcopy(factory: Factory) -> None:
    """An optimizer pickles and deep-copies mid-batch, and the copies ask the same next points
    (so it can cross process boundaries and be snapshotted)."""
    opt = factory(CONTRACT_BOUNDS, 2)
    _run(opt, rounds=4, batch=3)
    X = opt.ask(2)
    opt.tell(X[:1], contract_trial(opt, X[:1]))
    twins = [pickle.loads(pickle.dumps(opt)), copy.deepcopy(opt)]
    for twin in twins:
        twin.tell(X[1:], contract_trial(twin, X[1:]))
    opt.tell(X[1:], contract_trial(opt, X[1:]))
    expected = opt.ask(3)
    for twin, how in zip(twins, ("pickle round trip", "deepcopy")):
        assert np.array_equal(twin.ask(3), expected), f"the {how} asked different points"


def check_seed_determinism(factory: Factory) -> None:
    runs = [_run(factory(CONTRACT_BOUNDS, seed), rounds=12, batch=3) for seed in (5, 5, 6)]
    same = all(np.array_equal(a, b) for a, b in zip(runs[0], runs[1]))
    assert same and len(runs[0]) == len(runs[1]), "the same seed gave different asked points"
    assert not np.array_equal(runs[0][0], runs[2][0]), "different seeds gave the same first ask"


def check_best_and_status(factory: Factory) -> None:
    opt = factory(CONTRACT_BOUNDS, 1)
    assert opt.best is None, "best must be None before any success"
    told = []
    for X in _run(opt, rounds=15, batch=4):
        told += [(x, o) for x, o in zip(X, contract_trial(opt, X))]
    successes = [(x, o.reward) for x, o in told if o.success]
    if successes:
        x_best, r_best = max(successes, key=lambda s: s[1])
        assert opt.best is not None and opt.best[1] == r_best, "best is not the best success"
        assert np.array_equal(opt.best[0], x_best), "best x is not the best success's point"
    status = opt.status()
    assert isinstance(status.get("phase"), str), "status() must hold a str 'phase'"
    json.dumps(status)  # plain scalars only
    rec = opt.recommend()
    assert rec is None or np.shape(rec) == (len(CONTRACT_BOUNDS),), "recommend() shape"


CHECKS = (check_ask_shape_and_bounds, check_tell_validation, check_state_dict_round_trip,
          check_pickle_and_deepcopy, check_seed_determinism, check_best_and_status)


def check_optimizer(factory: Factory) -> None:
    """Run every contract check on ``factory(bounds, seed) -> Optimizer``."""
    for check in CHECKS:
        check(factory)
