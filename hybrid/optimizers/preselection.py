"""Pre-selection of the search phase's samples by a surrogate of the told trials' ranks.

Before the first success every trial is a fall, and what tells the falls apart is how far each
got: the failure reward (survival time on a robot, nearness to feasibility on COCO). pycma uses
only the order of one generation's rewards; where earlier trials lay is forgotten once the mean
has moved. Pre-selection, the oldest way to let a model of the told trials steer an evolution
strategy (metamodel-assisted ES: Emmerich, Giotis, Oezdemir, Baeck, Giannakoglou 2002; Ulmer,
Streichert, Zell 2003), spends each trial on the most promising of several samples: CMA-ES draws
``m`` candidates per trial from its own distribution, a surrogate predicts each candidate's rank
among the told trials, and the predicted best become the trials. pycma is told those trials and
nothing else, as with any other sample.

The surrogate (``RankSurrogate``): scipy's ``RBFInterpolator`` (thin-plate spline with a linear
tail, exact interpolation) of the told trials' ranks, successes above failures and by reward
within each class, scaled to (0, 1]. Ranks make it invariant to any increasing change of the
rewards, as CMA-ES is, so a survival time in seconds, a log-distance to feasibility and a
success quality are handled alike. It is fitted in CMA-ES's sampling metric (x -> x B D^-1 /
sigma, pycma's C = B D^2 B^T), where CMA-ES's own sample spread is isotropic. Until dim + 2
distinct trials are told (the linear tail needs dim + 1) there is no model and the samples are
pycma's as drawn.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

Surrogate = Callable[[np.ndarray], np.ndarray]


def sampling_transform(es) -> np.ndarray:
    """The matrix T with x @ T the coordinates in which pycma's samples are isotropic: columns
    B D^-1 / sigma (C = B D^2 B^T)."""
    return es.sm.B / (es.sm.D * es.sigma)


def outcome_ranks(success: np.ndarray, rewards: np.ndarray) -> np.ndarray:
    """Ranks in (0, 1]: every success above every failure, by reward within a class (ties
    share their mean rank)."""
    from scipy.stats import rankdata

    ranks = np.empty(len(rewards))
    failures = ~success
    ranks[failures] = rankdata(rewards[failures])
    ranks[success] = failures.sum() + rankdata(rewards[success])
    return ranks / len(rewards)


class RankSurrogate:
    """Predicts the rank of points among the told trials (see the module docstring)."""

    def __init__(self, points: np.ndarray, success: np.ndarray, rewards: np.ndarray, es):
        from scipy.interpolate import RBFInterpolator

        self.transform = sampling_transform(es)
        ranks = outcome_ranks(np.asarray(success, dtype=bool), np.asarray(rewards, dtype=float))
        # a point told twice would make the interpolation singular: keep its mean rank
        unique, inverse = np.unique(np.asarray(points, dtype=float), axis=0, return_inverse=True)
        if len(unique) < unique.shape[1] + 2:
            raise ValueError(f"{len(unique)} distinct points: the model needs dim + 2")
        inverse = np.asarray(inverse).reshape(-1)
        mean_ranks = np.bincount(inverse, weights=ranks) / np.bincount(inverse)
        self.model = RBFInterpolator(
            unique @ self.transform, mean_ranks, kernel="thin_plate_spline", degree=1
        )

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.model(np.asarray(X, dtype=float) @ self.transform)


def fit_rank_surrogate(points, success, rewards, es) -> RankSurrogate | None:
    """A ``RankSurrogate`` of the told trials, or None while there are too few distinct points
    (fewer than dim + 2) or they span no affine basis (the linear tail would be singular)."""
    if len(points) < int(es.N) + 2:
        return None
    try:
        return RankSurrogate(points, success, rewards, es)
    except (ValueError, np.linalg.LinAlgError):
        return None


def preselect(candidates: np.ndarray, surrogate: Surrogate, k: int) -> np.ndarray:
    """The ``k`` candidates with the highest predicted rank, in the order they were drawn (ties
    go to the earlier drawn)."""
    scores = surrogate(candidates)
    best = np.argsort(-scores, kind="stable")[:k]
    return candidates[np.sort(best)]
