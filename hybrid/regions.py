"""Distinct success regions in a set of evaluated trials.

Around each success x the ball of radius d_f(x), its distance to the nearest evaluated failure,
holds no evaluated failure: as far as the trials tell, it is success territory. Two successes
belong to one region when their balls overlap (|a - b| < d_f(a) + d_f(b)); the regions are the
connected components of that overlap graph. A region is therefore never split by evidence that
does not exist, and two regions are told apart only where failures were seen between them.
"""

from __future__ import annotations

import numpy as np

from .optimizers.qarl import pairwise


def failure_radii(points: np.ndarray, success: np.ndarray) -> np.ndarray:
    """d_f of each success (inf without any failure), in the points' coordinates."""
    S, F = points[success], points[~success]
    if len(S) == 0 or len(F) == 0:
        return np.full(len(S), np.inf)
    return pairwise(S, F, lambda d: d.min(axis=1))


def _labels_and_radii(points: np.ndarray, success: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    labels = np.full(len(success), -1)
    index = np.flatnonzero(success)
    radii = failure_radii(points, success)
    if len(index) == 0:
        return labels, radii
    S = points[index]
    linked = pairwise(S, S, lambda d: d) < radii[:, None] + radii[None, :]
    component = np.full(len(index), -1)
    for start in range(len(index)):  # flood fill in order of appearance
        if component[start] >= 0:
            continue
        component[start] = label = component.max() + 1
        frontier = [start]
        while frontier:
            i = frontier.pop()
            for j in np.flatnonzero(linked[i] & (component < 0)):
                component[j] = label
                frontier.append(j)
    labels[index] = component
    return labels, radii


def region_labels(points, success) -> np.ndarray:
    """Region index (0, 1, ... by first appearance) of each trial; -1 for failures."""
    success = np.asarray(success, dtype=bool)
    points = np.asarray(points, dtype=float).reshape(len(success), -1)
    return _labels_and_radii(points, success)[0]


def summarize_regions(points, success, rewards, neurons=None) -> list[dict]:
    """One dict per region, best first: its successes, best reward and best point, and (with
    ``neurons``) how many of those points lie in the region's failure-free balls."""
    success = np.asarray(success, dtype=bool)
    points = np.asarray(points, dtype=float).reshape(len(success), -1)
    rewards = np.asarray(rewards, dtype=float)
    labels, success_radii = _labels_and_radii(points, success)
    radii = np.full(len(success), np.nan)
    radii[success] = success_radii
    regions = []
    for label in range(labels.max() + 1):
        members = np.flatnonzero(labels == label)
        best = members[np.argmax(rewards[members])]
        region = {
            "successes": int(len(members)),
            "best_reward": float(rewards[best]),
            "best_point": points[best].tolist(),
            "first_trial": int(members[0]),
        }
        if neurons is not None:
            inside = pairwise(
                np.asarray(neurons, dtype=float),
                points[members],
                lambda d, r=radii[members]: (d < r[None, :]).any(axis=1),
            )
            region["map_neurons"] = int(inside.sum())
        regions.append(region)
    return sorted(regions, key=lambda r: -r["best_reward"])


def unexplained_rewards(points, success, rewards) -> tuple[np.ndarray, np.ndarray]:
    """(distance to the nearest success, unexplained reward) of each failure.

    Near a success region failures do well because they are near it: their reward falls with
    their distance to the nearest success. That part is explained by the regions known; what a
    failure earns beyond it points elsewhere. The explained part is the decreasing function of
    the distance that fits the failures' rewards best (least squares, scipy's
    ``isotonic_regression``); the unexplained reward is the reward minus it. Without a success
    nothing is explained: every failure keeps its reward."""
    from scipy.optimize import isotonic_regression

    success = np.asarray(success, dtype=bool)
    points = np.asarray(points, dtype=float).reshape(len(success), -1)
    rewards = np.asarray(rewards, dtype=float)[~success]
    failures = points[~success]
    if not success.any() or len(failures) == 0:
        return np.full(len(failures), np.inf), rewards.copy()
    gaps = pairwise(failures, points[success], lambda d: d.min(axis=1))
    order = np.argsort(gaps, kind="stable")
    explained = np.empty(len(rewards))
    explained[order] = isotonic_regression(rewards[order], increasing=False).x
    return gaps, rewards - explained
