"""The qualitative adaptive reward of QARL, eqs. (5)-(6)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._validation import check_finite


@dataclass(frozen=True)
class RewardScale:
    """The trainer's reward range [rho_min, rho_max] (the paper: 0.1 and 2.5)."""

    rho_min: float = 0.1
    rho_max: float = 2.5

    def __post_init__(self) -> None:
        low = check_finite("rho_min", self.rho_min, 0.0)
        high = check_finite("rho_max", self.rho_max)
        if low >= high:
            raise ValueError(f"rho_min={low!r} must be < rho_max={high!r}")


class AdaptiveReward:
    """Scales a trial quality eta onto [rho_min, rho_max] with the running range, eqs. (5)-(6).

    ``r(eta)`` records eta (updating eta_min / eta_max over all qualities so far, eq. (6),
    including the current one) and returns rho(k) of eq. (5). ``r.rho(eta)`` computes rho for
    eta against the current range without recording it.

    Degenerate range: while eta_max == eta_min (the first trial, eq. (5) k = 0, or every quality
    seen so far equal) rho = rho_max: every quality seen so far is the best.
    """

    def __init__(self, rho_min: float = 0.1, rho_max: float = 2.5) -> None:
        self.scale = RewardScale(rho_min, rho_max)
        self.count = 0
        self.eta_min = math.inf
        self.eta_max = -math.inf

    @property
    def rho_min(self) -> float:
        return float(self.scale.rho_min)

    @property
    def rho_max(self) -> float:
        return float(self.scale.rho_max)

    def __call__(self, eta: float) -> float:
        eta = check_finite("eta", eta)
        self.eta_min = min(self.eta_min, eta)  # eq. (6)
        self.eta_max = max(self.eta_max, eta)
        self.count += 1
        return float(self.rho(eta))

    def rho(self, eta: object) -> float | np.ndarray:
        """rho of eq. (5) for eta (scalar or array) against the recorded range, not recording.

        A quality outside the recorded range is clipped onto it (as it would become the new
        eta_min or eta_max if recorded); with nothing recorded yet the answer is rho_max.
        """
        etas = np.asarray(eta, dtype=np.float64)
        if not np.all(np.isfinite(etas)):
            raise ValueError(f"eta={eta!r} must be finite")
        if self.count == 0 or self.eta_max == self.eta_min:
            rhos = np.full(etas.shape, self.rho_max)
        else:
            # eq. (5), k > 0, written as the convex combination (1 - f) rho_min + f rho_max with
            # f = (eta - eta_min) / (eta_max - eta_min): exact at both ends. Halving first keeps
            # the differences finite for qualities near the float limits.
            clipped = np.clip(etas, self.eta_min, self.eta_max)
            half_min = 0.5 * self.eta_min
            span = 0.5 * self.eta_max - half_min
            if span > 0:
                f = (0.5 * clipped - half_min) / span
            else:  # a range of subnormals that halving rounds away: its difference is finite
                f = (clipped - self.eta_min) / (self.eta_max - self.eta_min)
            rhos = np.clip((1.0 - f) * self.rho_min + f * self.rho_max, self.rho_min, self.rho_max)
        return float(rhos) if rhos.ndim == 0 else rhos

    def state_dict(self) -> dict:
        """JSON-serialisable state; eta_min / eta_max are None before the first quality."""
        return {
            "rho_min": self.rho_min,
            "rho_max": self.rho_max,
            "count": self.count,
            "eta_min": None if self.count == 0 else self.eta_min,
            "eta_max": None if self.count == 0 else self.eta_max,
        }

    @classmethod
    def from_state_dict(cls, d: dict) -> "AdaptiveReward":
        reward = cls(d["rho_min"], d["rho_max"])
        count = d["count"]
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
            raise ValueError(f"state count={count!r} must be an integer >= 0")
        if count > 0:
            low = check_finite("state eta_min", d["eta_min"])
            high = check_finite("state eta_max", d["eta_max"])
            if low > high:
                raise ValueError(f"state eta_min={low!r} must be <= eta_max={high!r}")
            reward.eta_min, reward.eta_max = low, high
        elif d.get("eta_min") is not None or d.get("eta_max") is not None:
            raise ValueError(
                f"state eta_min={d.get('eta_min')!r}, eta_max={d.get('eta_max')!r}: expected "
                "None before the first quality (count 0)"
            )
        reward.count = int(count)
        return reward

    def load_state_dict(self, d: dict) -> None:
        """Become the reward of ``state_dict()`` output ``d`` (validated as ``from_state_dict``)."""
        self.__dict__.update(type(self).from_state_dict(d).__dict__)

    def __repr__(self) -> str:
        return f"AdaptiveReward(rho_min={self.rho_min}, rho_max={self.rho_max}, count={self.count})"
