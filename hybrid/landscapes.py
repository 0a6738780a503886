"""Toy success/failure landscapes on [0, 1]^dim (dim 2-10), for users, tests and benchmarks.

Each landscape is a frozen dataclass and a picklable trial ``landscape(x, seed=0) -> Outcome``
with a known success-volume fraction (``success_fraction``, exact: the regions lie wholly inside
the box and do not overlap; on "coins" the expected share) and a known best quality
(``best_quality`` at ``best_x``).

* a failure's reward is survival-like: ``1 / (1 + distance / survival_scale)`` in (0, 1), growing
  as the point nears the success region;
* a success's reward is a smooth quality ``peak * exp(-|x - x*|^2 / (2 l^2))`` whose optimum x* is
  inside the region; on "edge" it is linear instead, so its optimum lies on the region's
  boundary, where a robot's fastest gait lies just short of a fall.

``make_landscape(name, dim, **options)`` builds one by name: "band", "ball", "islands",
"ellipsoid", "edge", "shell", "coins" (the ball where each point succeeds by a fixed coin of its
own: a chaotic trial).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Sequence

import numpy as np

import checks

from .base import Outcome
from .declaration import refuse_unknown

MIN_DIM, MAX_DIM = 2, 10
# Salts the landscapes' random placement so that a landscape seed never shares a random stream
# with an optimizer given the same seed (np.random.default_rng(seed) there).
_PLACEMENT_SALT = 0x5EED_1A4D


def ball_volume(dim: int, radius: float) -> float:
    """Volume of a dim-ball: pi^(d/2) r^d / Gamma(d/2 + 1)."""
    return math.pi ** (dim / 2) * radius**dim / math.gamma(dim / 2 + 1)


def _check_dim(dim) -> int:
    return checks.integer("dim", dim, MIN_DIM, MAX_DIM)


def _check_fraction(fraction, high: float = 0.2) -> float:
    return checks.positive("fraction", fraction, high)


@dataclass(frozen=True)
class Landscape:
    """Base: subclasses define ``_distance`` (0 inside the region) and set ``best_x``, ``length``
    and ``peak`` for ``_quality`` (or define their own)."""

    dim: int
    seed: int = 0
    survival_scale: float = 0.1

    name = "landscape"

    def __post_init__(self):
        _check_dim(self.dim)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed={self.seed!r}: expected a non-negative int")
        checks.positive("survival_scale", self.survival_scale)

    def _set(self, **derived):
        for key, value in derived.items():
            object.__setattr__(self, key, value)

    def _placement_rng(self) -> np.random.Generator:
        code = sum(ord(c) for c in self.name)
        return np.random.default_rng([_PLACEMENT_SALT, code, self.seed])

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(0.0, 1.0)] * self.dim

    def _points(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        X2 = X.reshape(1, -1) if X.ndim == 1 else X
        if X2.ndim != 2 or X2.shape[1] != self.dim:
            raise ValueError(
                f"{self.name}: points must have shape ({self.dim},) or "
                f"(n, {self.dim}), got {X.shape}"
            )
        return X2

    def distance(self, X) -> np.ndarray:
        """Distance to the success region (0 inside) for points (n, dim)."""
        return self._distance(self._points(X))

    def is_success(self, X) -> np.ndarray:
        X = self._points(X)
        return self._succeeds(X, self._distance(X))

    def _succeeds(self, X, dist) -> np.ndarray:
        """Which of the points X, at distances ``dist`` from the region, succeed: those in it."""
        return dist <= 0.0

    def _fall_reward(self, dist) -> np.ndarray:
        """The reward of a fall at distance ``dist``: survival-like, in (0, 1]."""
        return 1.0 / (1.0 + dist / self.survival_scale)

    def quality(self, X) -> np.ndarray:
        """The success quality (meaningful inside the region)."""
        return self._quality(self._points(X))

    def region_index(self, X) -> np.ndarray:
        """Which success region each point is nearest to (a one-region landscape: 0)."""
        return np.zeros(len(self._points(X)), dtype=int)

    @property
    def best_region(self) -> int:
        """The index of the region holding ``best_x``."""
        return 0

    def survival(self, X) -> np.ndarray:
        return self._fall_reward(self.distance(X))

    def evaluate(self, X) -> list[Outcome]:
        X = self._points(X)
        dist = self._distance(X)
        quality, fall = self._quality(X), self._fall_reward(dist)
        return [
            Outcome(True, float(q), {"distance": 0.0})
            if ok
            else Outcome(False, float(r), {"distance": float(d)})
            for d, q, r, ok in zip(dist, quality, fall, self._succeeds(X, dist))
        ]

    def __call__(self, x, seed: int = 0) -> Outcome:
        """One trial; ``seed`` is accepted for the runner's trial signature (deterministic)."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.dim,):
            raise ValueError(f"{self.name}: x must have shape ({self.dim},), got {x.shape}")
        return self.evaluate(x[None, :])[0]

    def _quality(self, X) -> np.ndarray:
        """A Gaussian of width ``length`` around ``best_x``, ``peak`` at its top (the quality of
        every landscape but Islands, whose islands peak apart)."""
        sq = np.sum((X - self.best_x) ** 2, axis=1)
        return self.peak * np.exp(-sq / (2.0 * self.length * self.length))


@dataclass(frozen=True)
class _OneRegion(Landscape):
    """Base of the landscapes with one success region (their own ``fraction`` and ``peak``
    fields): ``_place(fraction)`` sets the region from the checked fraction."""

    def __post_init__(self):
        super().__post_init__()
        self._place(_check_fraction(self.fraction))

    def _place(self, fraction: float) -> None:
        raise NotImplementedError

    def _set_region(self, best_x, fraction: float, length: float, **derived):
        """``_set`` with the quality ``peak`` at ``best_x`` (``_quality`` with width ``length``)
        and the success ``fraction``."""
        self._set(
            **derived,
            best_x=best_x,
            success_fraction=fraction,
            best_quality=float(self.peak),
            length=length,
        )


@dataclass(frozen=True)
class ThinBand(_OneRegion):
    """|x_2 - g(x_1)| < w with g(t) = 0.5 + amplitude sin(2 pi (waves t + phase)); fraction = 2 w.

    A band around a curve in the (x_1, x_2) plane, extruded along the other coordinates; the
    distance is the vertical one, |x_2 - g(x_1)| - w. The quality peaks on the curve.
    """

    fraction: float = 0.015
    amplitude: float = 0.25
    waves: float = 1.0
    peak: float = 1.0
    name = "band"

    def _place(self, fraction: float) -> None:
        checks.positive("waves", self.waves)
        half_width = fraction / 2.0
        if not 0.0 <= self.amplitude <= 0.5 - half_width:
            raise ValueError(
                f"amplitude={self.amplitude!r}: expected [0, {0.5 - half_width}] so "
                "that the band stays inside the box"
            )
        rng = self._placement_rng()
        phase = float(rng.random())
        best_x = rng.uniform(0.2, 0.8, self.dim)
        best_x[1] = self._curve(best_x[0], phase)
        self._set_region(best_x, fraction, 0.25, half_width=half_width, phase=phase)

    def _curve(self, t, phase=None):
        phase = self.phase if phase is None else phase
        return 0.5 + self.amplitude * np.sin(2.0 * np.pi * (self.waves * t + phase))

    def _distance(self, X):
        return np.maximum(0.0, np.abs(X[:, 1] - self._curve(X[:, 0])) - self.half_width)


@dataclass(frozen=True)
class SmallBall(_OneRegion):
    """A ball of volume ``fraction`` wholly inside the box; the quality peaks off-centre."""

    fraction: float = 0.001
    peak: float = 1.0
    name = "ball"

    def _place(self, fraction: float) -> None:
        radius = (fraction / ball_volume(self.dim, 1.0)) ** (1.0 / self.dim)
        if radius >= 0.5:
            raise ValueError(
                f"fraction={fraction!r} needs radius {radius:.3f} >= 0.5 in "
                f"dim={self.dim}: the ball would not fit in the box"
            )
        rng = self._placement_rng()
        centre = rng.uniform(radius, 1.0 - radius, self.dim)
        direction = rng.standard_normal(self.dim)
        best_x = centre + 0.5 * radius * direction / np.linalg.norm(direction)
        self._set_region(best_x, fraction, radius, radius=radius, centre=centre)

    def _distance(self, X):
        return np.maximum(0.0, np.linalg.norm(X - self.centre, axis=1) - self.radius)


@dataclass(frozen=True)
class Islands(Landscape):
    """Separated axis-aligned cubes (side a, total volume ``fraction``) with different peaks.

    Island i sits near the box corner given by a distinct random binary code, so any two islands
    are at least ``gap`` apart along some coordinate. Its quality peaks at its centre with
    ``peaks[i]``; the best quality is max(peaks).
    """

    peaks: Sequence[float] = field(default=(1.0, 0.7, 0.4))
    fraction: float = 0.0015
    gap: float = 0.02
    name = "islands"

    def __post_init__(self):
        super().__post_init__()
        peaks = tuple(float(p) for p in self.peaks)
        if len(peaks) < 2 or len(peaks) > 2**self.dim:
            raise ValueError(f"peaks={self.peaks!r}: expected 2 to 2**dim={2**self.dim} values")
        if any(not math.isfinite(p) or p <= 0 for p in peaks):
            raise ValueError(f"peaks={self.peaks!r}: expected positive finite qualities")
        object.__setattr__(self, "peaks", peaks)
        fraction = _check_fraction(self.fraction)
        checks.positive("gap", self.gap)
        side = (fraction / len(peaks)) ** (1.0 / self.dim)
        slack = (1.0 - 2.0 * side - self.gap) / 2.0
        if slack < 0.0:
            raise ValueError(
                f"fraction={fraction!r} gives islands of side {side:.3f}: too large "
                f"for {len(peaks)} islands {self.gap} apart in dim={self.dim}"
            )
        rng = self._placement_rng()
        codes = rng.choice(2**self.dim, size=len(peaks), replace=False)
        bits = (codes[:, None] >> np.arange(self.dim)) & 1
        margin = rng.uniform(0.0, slack, (len(peaks), self.dim))
        lows = np.where(bits == 1, 1.0 - side - margin, margin)
        centres = lows + side / 2.0
        best = int(np.argmax(peaks))
        self._set(
            side=side,
            lows=lows,
            highs=lows + side,
            centres=centres,
            best_x=centres[best].copy(),
            best_quality=peaks[best],
            success_fraction=fraction,
        )

    def island_distances(self, X) -> np.ndarray:
        """(n, k) Euclidean distances of the points to each cube (0 inside)."""
        X = self._points(X)
        below = np.maximum(self.lows[None] - X[:, None], 0.0)
        above = np.maximum(X[:, None] - self.highs[None], 0.0)
        return np.linalg.norm(np.maximum(below, above), axis=2)

    def _distance(self, X):
        return self.island_distances(X).min(axis=1)

    def region_index(self, X) -> np.ndarray:
        return np.argmin(self.island_distances(X), axis=1)

    @property
    def best_region(self) -> int:
        return int(np.argmax(self.peaks))

    def _quality(self, X):
        nearest = np.argmin(self.island_distances(X), axis=1)
        centres = self.centres[nearest]
        peaks = np.asarray(self.peaks)[nearest]
        sq = np.sum((X - centres) ** 2, axis=1)
        return peaks * np.exp(-sq / (2.0 * (self.side / 2.0) ** 2))


@dataclass(frozen=True)
class ThinEllipsoid(_OneRegion):
    """A prolate spheroid along a (seeded, signed) main diagonal of the box, at a seeded centre.

    Semi-axes a (long) and a / aspect (the dim - 1 others); volume fraction exact. ``aspect=None``
    picks the largest aspect <= 20 whose ellipsoid extent stays within 0.45 of the centre along
    every coordinate. The distance is (sqrt((p/a)^2 + (q/b)^2) - 1) * b (p, q: the components along
    and across the long axis), so it is in units of the thin semi-axis b. The quality peaks on the
    long axis, half-way to its tip.
    """

    fraction: float = 0.002
    aspect: float | None = None
    peak: float = 1.0
    name = "ellipsoid"
    max_aspect = 20.0
    max_extent = 0.45

    def _place(self, fraction: float) -> None:
        aspect = self._default_aspect(fraction) if self.aspect is None else self.aspect
        if isinstance(aspect, bool) or not isinstance(aspect, (int, float)) or aspect < 1.0:
            raise ValueError(f"aspect={aspect!r}: expected None or a number >= 1")
        long_axis = self._long_axis(fraction, aspect)
        extent = self._extent(long_axis, aspect)
        if extent > 0.5:
            raise ValueError(
                f"fraction={fraction!r}, aspect={aspect!r}: the ellipsoid reaches "
                f"{extent:.3f} > 0.5 from the centre in dim={self.dim}"
            )
        rng = self._placement_rng()
        signs = np.where(rng.random(self.dim) < 0.5, -1.0, 1.0)
        axis = signs / math.sqrt(self.dim)
        # The centre depends on the seed (anywhere the ellipsoid still fits in the box), so a
        # method that starts at the box centre is not handed the region.
        centre = rng.uniform(extent, 1.0 - extent, self.dim)
        self._set_region(
            centre + 0.5 * long_axis * axis,
            fraction,
            long_axis / 2,
            long_axis=long_axis,
            thin_axis=long_axis / aspect,
            axis=axis,
            centre=centre,
            aspect_used=float(aspect),
        )

    def _long_axis(self, fraction, aspect) -> float:
        # fraction = V_d(1) * a * (a / aspect)^(d - 1)
        return (fraction * aspect ** (self.dim - 1) / ball_volume(self.dim, 1.0)) ** (1 / self.dim)

    def _extent(self, long_axis, aspect) -> float:
        """Half-extent along each coordinate: sqrt(a^2 u_j^2 + b^2 (1 - u_j^2)), u_j^2 = 1/d."""
        thin = long_axis / aspect
        return math.sqrt(long_axis**2 / self.dim + thin**2 * (1 - 1 / self.dim))

    def _default_aspect(self, fraction) -> float:
        def fits(k):
            return self._extent(self._long_axis(fraction, k), k) <= self.max_extent

        if fits(self.max_aspect):
            return self.max_aspect
        if not fits(1.0):
            return 1.0  # not even a ball fits with the margin; __post_init__ checks 0.5
        low, high = 1.0, self.max_aspect
        for _ in range(60):
            mid = 0.5 * (low + high)
            low, high = (mid, high) if fits(mid) else (low, mid)
        return low

    def _scaled_radius(self, X):
        y = X - self.centre
        along = y @ self.axis
        across_sq = np.maximum(np.sum(y * y, axis=1) - along**2, 0.0)
        return np.sqrt((along / self.long_axis) ** 2 + across_sq / self.thin_axis**2)

    def _distance(self, X):
        return np.maximum(0.0, self._scaled_radius(X) - 1.0) * self.thin_axis


@dataclass(frozen=True)
class EdgeEllipsoid(ThinEllipsoid):
    """``ThinEllipsoid``'s region with a linear quality, so the best success lies on its boundary.

    The quality rises along u = (tilt a + n) / |tilt a + n|, a the long axis and n a seeded unit
    vector across it: ``peak * (u . (x - c) + h) / (2 h)``, 0 to ``peak`` over the region, h =
    sqrt(u^T M^-1 u) for the region {(x - c)^T M (x - c) <= 1}. Its maximum is at x* = c +
    M^-1 u / h, near the tip of the long axis for any tilt > 1 / aspect: where a success is
    found, the quality climbs mostly across the thin axis (towards a failure), while the best
    success lies far along the long one. This is the shape of the compliant robot's success
    region (docs/measurements.md, "The flagship over five seeds"): the speed grows with one gait
    parameter up to a fall, and how far it may grow depends on the others.
    """

    tilt: float = 0.2
    name = "edge"

    def _place(self, fraction: float) -> None:
        checks.positive("tilt", self.tilt)
        super()._place(fraction)
        rng = np.random.default_rng([_PLACEMENT_SALT, 1, self.seed])
        across = rng.standard_normal(self.dim)
        across -= (across @ self.axis) * self.axis
        across /= np.linalg.norm(across)
        u = self.tilt * self.axis + across
        u /= np.linalg.norm(u)
        along = u @ self.axis
        # M^-1 u with M^-1 = a^2 axis axis^T + b^2 (I - axis axis^T)
        stretched = (
            self.thin_axis**2 * u + (self.long_axis**2 - self.thin_axis**2) * along * self.axis
        )
        half_span = math.sqrt(float(u @ stretched))
        self._set(
            # just inside: on the boundary itself rounding can put it outside
            best_x=self.centre + (1.0 - 1e-9) * stretched / half_span,
            quality_direction=u,
            half_span=half_span,
        )

    def _quality(self, X):
        height = (X - self.centre) @ self.quality_direction
        return self.peak * np.clip((height + self.half_span) / (2.0 * self.half_span), 0.0, 1.0)


@dataclass(frozen=True)
class Shell(Landscape):
    """A thin spherical shell R - w <= |x - c| <= R + w (a ring at dim 2) wholly inside the box.

    Curved in every direction and thin across: a search that enters the shell far from the best
    point must travel along it to get there (the band curves in one plane only, the other
    regions are convex). The quality is a Gaussian of width ``length`` around a seeded point on
    the middle of the shell; the success fraction is exact: V_d(R + w) - V_d(R - w).
    """

    radius: float = 0.3
    half_width: float = 0.01
    length: float = 0.2
    peak: float = 1.0
    name = "shell"

    def __post_init__(self):
        super().__post_init__()
        radius = checks.positive("radius", self.radius, 0.5)
        half_width = checks.positive("half_width", self.half_width, radius)
        checks.positive("length", self.length)
        checks.positive("peak", self.peak)
        outer = radius + half_width
        if outer >= 0.5:
            raise ValueError(
                f"radius={radius!r}, half_width={half_width!r}: the shell reaches "
                f"{outer:.3f} >= 0.5 from its centre and would not fit in the box"
            )
        rng = self._placement_rng()
        centre = rng.uniform(outer, 1.0 - outer, self.dim)
        direction = rng.standard_normal(self.dim)
        self._set(
            centre=centre,
            best_x=centre + radius * direction / np.linalg.norm(direction),
            best_quality=float(self.peak),
            success_fraction=ball_volume(self.dim, outer)
            - ball_volume(self.dim, radius - half_width),
        )

    def _distance(self, X):
        off = np.abs(np.linalg.norm(X - self.centre, axis=1) - self.radius)
        return np.maximum(0.0, off - self.half_width)


_MIX = (np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB))
MIN_COIN_SHARE = 0.01  # "coins": the smallest success share (its best_x is then 10 000 tries)
_COIN_FALL_TOP = 0.9  # "coins": the reward of a fall inside the ball (it survived longest)


def _point_coins(X: np.ndarray, seed: int) -> np.ndarray:
    """A fixed uniform number in [0, 1) for each row of X: splitmix64 over the bits of its
    coordinates and the seed, so the same point gives the same number in any process, and
    points 1e-15 apart give unrelated ones (-0.0 counts as 0.0)."""
    bits = (np.asarray(X, dtype=np.float64) + 0.0).copy(order="C").view(np.uint64)
    start = np.uint64(seed % 2**64) ^ np.uint64(_PLACEMENT_SALT)
    h = np.full(len(X), start, dtype=np.uint64)
    with np.errstate(over="ignore"):
        for column in bits.T:
            h = h ^ column
            h = h + _MIX[0]
            h = (h ^ (h >> np.uint64(30))) * _MIX[1]
            h = (h ^ (h >> np.uint64(27))) * _MIX[2]
            h = h ^ (h >> np.uint64(31))
    return (h >> np.uint64(11)).astype(np.float64) / 2.0**53


@dataclass(frozen=True)
class Coins(SmallBall):
    """The ball, where a point inside succeeds only if a fixed coin of the point itself says so
    (``success_share`` of them, 3 in 10 by default), at every scale: a chaotic trial, as the
    NAO's walks are (of its region-phase samples 1e-5 apart and closer, 16-44 % walked). The
    same point always gives the same outcome; its neighbours tell nothing about it.

    ``success_fraction`` is the expected share, ``success_share`` x the ball's volume. A fall
    inside the ball has reward 0.9 (it survived longest), one outside 0.9 / (1 + distance /
    survival_scale); the quality peaks at ``best_x``, the first point whose coin succeeds along
    +x_1 from the ball's placement of it, in steps of 1e-12.
    """

    success_share: float = 0.3
    name = "coins"

    def _place(self, fraction: float) -> None:
        share = checks.number("success_share", self.success_share, MIN_COIN_SHARE, 1.0)
        super()._place(fraction)
        placed, step = self.best_x, np.r_[1e-12, np.zeros(self.dim - 1)]
        tries = int(math.ceil(100.0 / share))  # misses all with probability < e^-100
        best_x = next(
            (
                x
                for x in (placed + k * step for k in range(tries))
                if _point_coins(x[None, :], self.seed)[0] < share
            ),
            None,
        )
        if best_x is None:
            raise ValueError(
                f"success_share={share!r}: no success within {tries} points of the quality's "
                "peak; expected a larger share"
            )
        self._set(best_x=best_x, success_fraction=share * fraction)

    def _succeeds(self, X, dist) -> np.ndarray:
        return (dist <= 0.0) & (_point_coins(X, self.seed) < self.success_share)

    def _fall_reward(self, dist) -> np.ndarray:
        return _COIN_FALL_TOP * super()._fall_reward(dist)


LANDSCAPES = {
    "band": ThinBand,
    "ball": SmallBall,
    "islands": Islands,
    "ellipsoid": ThinEllipsoid,
    "edge": EdgeEllipsoid,
    "shell": Shell,
    "coins": Coins,
}


def make_landscape(name: str, dim: int, **options) -> Landscape:
    """Build a landscape by name; unknown names and options list the valid ones."""
    try:
        cls = LANDSCAPES[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown landscape {name!r}; valid: {', '.join(sorted(LANDSCAPES))}"
        ) from None
    valid = [f.name for f in fields(cls) if f.init and f.name != "dim"]
    refuse_unknown(options, valid, f"landscape {name!r}")
    return cls(dim=dim, **options)
