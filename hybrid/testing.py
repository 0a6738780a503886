"""The optimizer contract, as plain check functions a plugin author can run on their own optimizer.

    from hybrid.testing import check_optimizer
    report = check_optimizer(lambda bounds, seed: MyOptimizer(bounds, seed=seed))
    print(report)            # one line per check: PASS / FAIL, its name, what broke
    report.raise_if_failed()  # AssertionError listing every failed check

``check_optimizer`` runs every check (``CHECKS``) even after one fails, each in a thread with a
timeout (``timeout_s``, default 60 s: an ask that blocks forever fails its check instead of hanging
the caller; the stuck thread is left behind as a daemon). A check's unexpected exception is
reported with the check's name and the exception's type. One check at a time, e.g. parametrised
in pytest as in ``tests/hybrid/test_contract.py``: a check raises ``AssertionError`` naming what
broke.

The rules checked (the README's plugin section lists the same):

1. ``ask(n)`` returns an ndarray (n, dim) of finite points inside the bounds, for n = 1, 3, 8, 13.
2. ``tell`` refuses with a ValueError: no points, points of the wrong dimension, a 1-D array, a count
   mismatch, a point outside the bounds, NaN; ``Outcome`` refuses NaN and infinite rewards; after
   the refusals the optimizer still takes a good tell and counts it in ``n_told``.
3. ``state_dict()`` is JSON data (dicts, lists, str, finite numbers, bool, None) carrying the
   registered ``name``; ``hybrid.restore`` of it asks the identical next points and gives the
   same ``status()``, for batches of 1 and 4, and also mid-batch: points asked but not yet told
   survive the state (the restored optimizer accepts their tell and then asks the same).
4. The same seed gives the same asks; another seed gives another first ask.
5. ``best`` is None before a success, then the (x, reward) of the best told success;
   ``status()`` is JSON scalars with a str ``phase``; ``recommend()`` is None or shape (dim,).
6. ``configure(budget=, batch_size=)`` before the first ask is accepted, the optimizer then runs
   that plan, and the plan survives the state.
7. The optimizer pickles and deep-copies mid-batch, and the copies ask the same next points.
"""

from __future__ import annotations

import copy
import json
import math
import pickle
import threading
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from checks import positive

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
    return [
        Outcome(True, float(1.0 - d)) if d < 0.3 else Outcome(False, float(1.0 / (1.0 + d)))
        for d in dist
    ]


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
        assert isinstance(X, np.ndarray) and X.shape == (n, len(CONTRACT_BOUNDS)), (
            f"ask({n}) returned shape {np.shape(X)}, expected {(n, len(CONTRACT_BOUNDS))}"
        )
        assert np.all(np.isfinite(X)), f"ask({n}) returned non-finite values"
        assert np.all(X >= bounds[:, 0]) and np.all(X <= bounds[:, 1]), (
            f"ask({n}) returned points outside the bounds"
        )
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
    _expect_value_error(lambda: opt.tell(X[:0], []), "no points")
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


def _not_json(value, path: str = "state") -> str | None:
    """Where ``value`` stops being JSON data, or None."""
    if value is None or isinstance(value, (bool, str, int)):
        return None
    if isinstance(value, float):
        return None if math.isfinite(value) else f"{path} = {value!r} (not a finite number)"
    if isinstance(value, (list, tuple)):
        return next((w for i, v in enumerate(value) if (w := _not_json(v, f"{path}[{i}]"))), None)
    if isinstance(value, dict):
        for k, v in value.items():
            if not isinstance(k, str):
                return f"{path} has the key {k!r} (keys must be str)"
            if (where := _not_json(v, f"{path}[{k!r}]")) is not None:
                return where
        return None
    return f"{path} is a {type(value).__module__}.{type(value).__qualname__}"


def json_state(opt: Optimizer) -> dict:
    """``opt.state_dict()`` after a JSON round trip; AssertionError naming a non-JSON part."""
    state = opt.state_dict()
    where = _not_json(state)
    assert where is None, (
        f"state_dict() must be JSON data (dict, list, str, finite number, "
        f"bool, None; e.g. base64 text for bytes): {where}"
    )
    return json.loads(json.dumps(state))


def check_state_dict_round_trip(factory: Factory) -> None:
    for batch in (1, 4):
        opt = factory(CONTRACT_BOUNDS, 3)
        _run(opt, rounds=25 // batch + 3, batch=batch)
        state = json_state(opt)
        assert state.get("name") == opt.name, "state_dict() must carry the registered name"
        twin = restore(state)
        for _ in range(3):
            A, B = opt.ask(batch), twin.ask(batch)
            assert np.array_equal(A, B), "the restored optimizer asked different points"
            opt.tell(A, contract_trial(opt, A))
            twin.tell(B, contract_trial(twin, B))
        assert opt.status() == twin.status(), "status differs after the round trip"
        half = factory(CONTRACT_BOUNDS, 3)
        _run(half, rounds=2, batch=batch)
        X = half.ask(2)  # asked, not told: the state carries the pending asks too
        twin = restore(json_state(half))
        assert np.array_equal(half.ask(2), twin.ask(2)), "round trip mid-batch changed the ask"
        for o in (half, twin):
            try:
                o.tell(X, contract_trial(o, X))
            except ValueError as exc:
                raise AssertionError(
                    f"the restored optimizer refused the tell of points asked "
                    f"before the state was taken: {exc}"
                ) from None
        assert np.array_equal(half.ask(batch), twin.ask(batch)), (
            "telling the points pending at the round trip changed the next ask"
        )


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


def check_configure(factory: Factory) -> None:
    opt = factory(CONTRACT_BOUNDS, 2)
    opt.configure(budget=24, batch_size=6)
    assert (opt.planned_budget, opt.planned_batch_size) == (24, 6), (
        "configure(budget=24, batch_size=6) was not kept in planned_budget / planned_batch_size"
    )
    asked = _run(opt, rounds=4, batch=6)
    assert sum(len(X) for X in asked) == 24 or opt.stopped, "the configured run asked too few"
    twin = restore(json_state(opt))
    assert (twin.planned_budget, twin.planned_batch_size) == (24, 6), (
        "the plan did not survive the state"
    )


CHECKS = (
    check_ask_shape_and_bounds,
    check_tell_validation,
    check_state_dict_round_trip,
    check_pickle_and_deepcopy,
    check_seed_determinism,
    check_best_and_status,
    check_configure,
)

DEFAULT_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class CheckResult:
    """One check's verdict: its name, whether it passed, what broke (empty when it passed)."""

    name: str
    passed: bool
    message: str = ""
    seconds: float = 0.0

    def __str__(self) -> str:
        verdict = "PASS" if self.passed else "FAIL"
        tail = f": {self.message}" if self.message else ""
        return f"{verdict} {self.name} ({self.seconds:.2f} s){tail}"


class ContractReport(tuple):
    """The ``CheckResult`` of every check, in ``CHECKS`` order (a tuple)."""

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self)

    @property
    def failed(self) -> list[CheckResult]:
        return [r for r in self if not r.passed]

    def raise_if_failed(self) -> None:
        """AssertionError listing every failed check (nothing if all passed)."""
        if not self.passed:
            raise AssertionError(
                f"{len(self.failed)} of {len(self)} contract checks failed:\n"
                + "\n".join(str(r) for r in self.failed)
            )

    def __str__(self) -> str:
        return "\n".join(str(r) for r in self)


def run_check(
    check: Callable[[Factory], None], factory: Factory, timeout_s: float | None = DEFAULT_TIMEOUT_S
) -> CheckResult:
    """Run one check in a daemon thread; a failure, exception or timeout becomes its message."""
    name = getattr(check, "__name__", repr(check))
    outcome: list[BaseException | None] = []

    def target():
        try:
            check(factory)
            outcome.append(None)
        except BaseException as exc:  # reported, not raised: every check runs
            outcome.append(exc)

    start = time.perf_counter()
    thread = threading.Thread(target=target, name=f"hybrid-contract-{name}", daemon=True)
    thread.start()
    thread.join(timeout_s)
    seconds = time.perf_counter() - start
    if thread.is_alive():
        return CheckResult(
            name,
            False,
            f"timed out after {timeout_s:g} s (an ask or tell that "
            "never returns? e.g. a sequential library asked for several points "
            "before any is told)",
            seconds,
        )
    exc = outcome[0] if outcome else None
    if exc is None:
        return CheckResult(name, True, "", seconds)
    if isinstance(exc, AssertionError):
        return CheckResult(name, False, str(exc) or "assertion failed", seconds)
    return CheckResult(name, False, f"unexpected {type(exc).__name__}: {exc}", seconds)


def check_optimizer(
    factory: Factory,
    *,
    timeout_s: float | None = DEFAULT_TIMEOUT_S,
    checks: Sequence[Callable[[Factory], None]] = CHECKS,
) -> ContractReport:
    """Run every contract check on ``factory(bounds, seed) -> Optimizer``; see the module
    docstring. ``timeout_s`` is per check (None = no limit)."""
    positive("check_optimizer: timeout_s", timeout_s, none=True)
    return ContractReport(run_check(check, factory, timeout_s) for check in checks)


def assert_optimizer_contract(
    factory: Factory, *, timeout_s: float | None = DEFAULT_TIMEOUT_S
) -> ContractReport:
    """``check_optimizer(...)`` that raises AssertionError listing the failed checks."""
    report = check_optimizer(factory, timeout_s=timeout_s)
    report.raise_if_failed()
    return report
