"""The optimizer contract (hybrid.testing) over every registered optimizer, built-in or plugin."""

import pytest

import hybrid
from hybrid.testing import CHECKS


def factory_for(name):
    return lambda bounds, seed: hybrid.make(name, bounds=bounds, seed=seed)


@pytest.mark.parametrize("name", hybrid.available())
@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
def test_contract(name, check):
    check(factory_for(name))


def test_builtins_are_registered():
    assert {"random", "cmaes", "qarl", "hybrid"} <= set(hybrid.available())
