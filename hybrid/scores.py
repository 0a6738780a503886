"""One number per outcome for libraries that know a single objective: every success above every
failure, whatever the reward scales.

``Outcome.reward`` means two things: for a failure how far the trial got (e.g. survival time), for
a success its quality (speed, efficiency). The scales differ wildly: on the NAO, failures survive
1.8-14.5 s while the successes' quality is about 0.024. A plugin that hands the raw reward to a
maximiser (or its negative to a minimiser) therefore prefers long falls to successes.
``rank_score`` fixes the order without knowing the scales::

    success -> 1 + squash(reward)   in [1, 2)
    failure ->     squash(reward)   in (0, 1)

with ``squash(r) = (1 + z / (1 + |z|)) / 2``, ``z = r / scale``, strictly increasing and bounded:
within a class the order of the rewards is kept, and any success scores above any failure. The
score needs no other outcome (unlike the per-generation offset of the built-in ``cmaes``), so a
library can be told one trial at a time. Rank-based libraries (TPE, CMA-ES, differential
evolution) see only this order; ``scale`` matters to model-based ones (a Gaussian process sees
rewards near ``scale`` spread out, much larger ones compressed towards the class's ceiling).

Minimisers take ``-rank_score(outcome)``.
"""

from __future__ import annotations

import math

import checks

from .base import Outcome

_BELOW_ONE = math.nextafter(1.0, 0.0)


def squash(reward: float, scale: float = 1.0) -> float:
    """A strictly increasing map of the reals into (0, 1) (in float: [0, 1 - 2**-53])."""
    z = float(reward) / scale
    return min(0.5 * (1.0 + z / (1.0 + abs(z))), _BELOW_ONE)


def rank_score(outcome: Outcome, *, scale: float = 1.0) -> float:
    """Higher is better: 1 + squash(reward) for a success, squash(reward) for a failure, so every
    success ranks above every failure (see the module docstring for the scale warning)."""
    if not isinstance(outcome, Outcome):
        raise TypeError(f"rank_score: expected a hybrid.Outcome, got {outcome!r}")
    checks.positive("rank_score: scale", scale)
    s = squash(outcome.reward, scale)
    return 1.0 + s if outcome.success else s
