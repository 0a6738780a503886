"""Seeded runs on the toy landscapes shared by the regression tests (dim 3, batch 1)."""

import numpy as np

import hybrid
from hybrid.landscapes import make_landscape

DIM = 3


def first_success(name, landscape, seed, budget, **landscape_options):
    """Trials before the first success (``budget`` when there is none)."""
    land = make_landscape(landscape, DIM, seed=seed, **landscape_options)
    opt = hybrid.make(name, bounds=land.bounds, seed=seed)
    for trial in range(budget):
        X = opt.ask(1)
        outcome = land.evaluate(X)[0]
        opt.tell(X, [outcome])
        if outcome.success:
            return trial
    return budget


def trace(name, landscape, seed, budget, landscape_options=None, dim=DIM, **options):
    """(optimizer, successes per trial, landscape) after ``budget`` trials."""
    land = make_landscape(landscape, dim, seed=seed, **(landscape_options or {}))
    opt = hybrid.make(name, bounds=land.bounds, seed=seed, **options)
    successes = []
    for _ in range(budget):
        X = opt.ask(1)
        outcome = land.evaluate(X)[0]
        opt.tell(X, [outcome])
        successes.append(outcome.success)
    return opt, np.array(successes), land
