"""Driving an optimizer through batches and comparing what two of them asked."""

import numpy as np


def drive(opt, trial, generations, batch):
    """``generations`` batches of ``batch`` asks, each told ``trial``'s outcomes (fewer if the
    optimizer stops); returns the asked arrays."""
    asked = []
    for _ in range(generations):
        if opt.stopped:
            break
        X = opt.ask(batch)
        asked.append(X)
        opt.tell(X, [trial(x) for x in X])
    return asked


def assert_same_asks(a, b):
    assert len(a) == len(b)
    for i, (x, y) in enumerate(zip(a, b)):
        assert np.array_equal(x, y), f"ask {i} differs after the round trip"
