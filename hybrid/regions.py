"""Distinct success regions in a set of evaluated trials.

Around each success x the ball of radius d_f(x), its distance to the nearest evaluated failure,
holds no evaluated failure: as far as the trials tell, it is success territory. Two successes
belong to one region when their balls overlap (|a - b| < d_f(a) + d_f(b)); the regions are the
connected components of that overlap graph. A region is therefore never split by evidence that
does not exist, and two regions are told apart only where failures were seen between them.
"""

from __future__ import annotations

import numpy as np


def failure_radii(points: np.ndarray, success: np.ndarray) -> np.ndarray:
    """d_f of each success (inf without any failure), in the points' coordinates."""
    S, F = points[success], points[~success]
    if len(F) == 0:
        return np.full(len(S), np.inf)
    return np.sqrt(((S[:, None, :] - F[None, :, :]) ** 2).sum(axis=2)).min(axis=1)


def region_labels(points, success) -> np.ndarray:
    """Region index (0, 1, ... by first appearance) of each trial; -1 for failures."""
    points = np.asarray(points, dtype=float).reshape(len(success), -1)
    success = np.asarray(success, dtype=bool)
    labels = np.full(len(success), -1)
    index = np.flatnonzero(success)
    if len(index) == 0:
        return labels
    S = points[index]
    radii = failure_radii(points, success)
    gaps = np.sqrt(((S[:, None, :] - S[None, :, :]) ** 2).sum(axis=2))
    linked = gaps < radii[:, None] + radii[None, :]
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
    return labels


def summarize_regions(points, success, rewards, neurons=None) -> list[dict]:
    """One dict per region, best first: its successes, best reward and best point, and (with
    ``neurons``) how many of those points lie in the region's failure-free balls."""
    points = np.asarray(points, dtype=float).reshape(len(success), -1)
    success = np.asarray(success, dtype=bool)
    rewards = np.asarray(rewards, dtype=float)
    labels = region_labels(points, success)
    radii = np.full(len(success), np.nan)
    radii[success] = failure_radii(points, success)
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
            N = np.asarray(neurons, dtype=float)
            gaps = np.sqrt(((N[:, None, :] - points[members][None, :, :]) ** 2).sum(axis=2))
            region["map_neurons"] = int((gaps < radii[members][None, :]).any(axis=1).sum())
        regions.append(region)
    return sorted(regions, key=lambda r: -r["best_reward"])
