"""Terrains along +x built from primitive boxes: flat ground, constant slopes and transitions.

A terrain is a profile of straight segments ``(length_m, slope_deg)`` laid end to end along +x,
starting ``apron_m`` behind the robot's start (x = 0).  Lengths are measured along the surface;
a positive slope rises with x.  Each segment is one box whose top face is the segment, rotated
about y; consecutive top faces share their end points, so transitions have no step.

Distances along the walking direction are measured along the surface (:meth:`Terrain.arc_length`):
on flat ground this is the x progress, on a ramp it is the path length a start/finish line pair on
the ramp would measure (the paper's 1.5 m walk).
"""

from __future__ import annotations

import bisect
import math
import re
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

import checks

BOX_THICKNESS_M = 0.5
BOX_WIDTH_M = 20.0


@dataclass(frozen=True)
class Terrain:
    name: str
    segments: tuple[tuple[float, float], ...]  # (length along the surface m, slope deg)
    friction: float = 1.0
    apron_m: float = 1.0  # ground behind the start point x = 0

    def __post_init__(self) -> None:
        if not self.segments:
            raise ValueError(f"terrain {self.name!r}: needs at least one segment")
        for length, slope in self.segments:
            checks.positive(f"terrain {self.name!r}: segment length", length)
            checks.number(
                f"terrain {self.name!r}: slope", slope, -45.0, 45.0, low_open=True, high_open=True
            )
        checks.positive(f"terrain {self.name!r}: friction", self.friction)
        checks.number(
            f"terrain {self.name!r}: apron_m",
            self.apron_m,
            0.0,
            self.segments[0][0],
            high_open=True,
        )

    def tilted(self, deg: float) -> "Terrain":
        """This terrain with every segment's slope raised by ``deg`` (+ = steeper uphill): a
        robustness variant of the ground."""
        checks.number("tilt (deg)", deg, -45.0, 45.0, low_open=True, high_open=True)
        return replace(
            self,
            name=f"{self.name}{deg:+g}deg",
            segments=tuple((length, slope + deg) for length, slope in self.segments),
        )

    # -- profile ---------------------------------------------------------------------------------
    def vertices(self) -> np.ndarray:
        """Segment end points (n+1, 2) as (x, z); the start x = 0 lies on the surface at z = 0."""
        pts = [(0.0, 0.0)]
        for length, slope in self.segments:
            a = math.radians(slope)
            x, z = pts[-1]
            pts.append((x + length * math.cos(a), z + length * math.sin(a)))
        pts = np.array(pts)
        pts[:, 0] -= self.apron_m * math.cos(math.radians(self.segments[0][1]))
        pts[:, 1] -= self.apron_m * math.sin(math.radians(self.segments[0][1]))
        return pts

    @cached_property
    def _profile(self) -> tuple[list, list, list]:
        """Vertex x, z and the cumulative surface length at each vertex (plain lists: fast)."""
        v = self.vertices()
        xs, zs = v[:, 0].tolist(), v[:, 1].tolist()
        cum = [0.0]
        for i in range(1, len(xs)):
            cum.append(cum[-1] + math.hypot(xs[i] - xs[i - 1], zs[i] - zs[i - 1]))
        return xs, zs, cum

    def height(self, x: float) -> float:
        """Surface height at x (flat continuation beyond the ends)."""
        xs, zs, _ = self._profile
        if x <= xs[0]:
            return zs[0]
        if x >= xs[-1]:
            return zs[-1]
        i = bisect.bisect_right(xs, x) - 1
        return zs[i] + (zs[i + 1] - zs[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])

    def slope_rad(self, x: float) -> float:
        xs = self._profile[0]
        i = min(max(bisect.bisect_right(xs, x) - 1, 0), len(self.segments) - 1)
        return math.radians(self.segments[i][1])

    def surface_position(self, x: float) -> float:
        """Path length along the surface from the first vertex to x (horizontal beyond the ends)."""
        xs, _, cum = self._profile
        if x <= xs[0]:
            return x - xs[0]
        if x >= xs[-1]:
            return cum[-1] + x - xs[-1]
        i = bisect.bisect_right(xs, x) - 1
        return cum[i] + (cum[i + 1] - cum[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])

    def arc_length(self, x0: float, x1: float) -> float:
        """Signed path length along the surface between x0 and x1."""
        return self.surface_position(x1) - self.surface_position(x0)

    # -- building --------------------------------------------------------------------------------
    def build(self, client, friction: float | None = None) -> list[int]:
        """Create the boxes in ``client``; return their body ids."""
        mu = self.friction if friction is None else friction
        ids = []
        v = self.vertices()
        for (length, slope), start in zip(self.segments, v[:-1]):
            a = math.radians(slope)
            normal = np.array([-math.sin(a), math.cos(a)])
            mid = start + 0.5 * length * np.array([math.cos(a), math.sin(a)])
            centre = mid - 0.5 * BOX_THICKNESS_M * normal
            shape = client.createCollisionShape(
                client.GEOM_BOX, halfExtents=[length / 2, BOX_WIDTH_M / 2, BOX_THICKNESS_M / 2]
            )
            visual = client.createVisualShape(
                client.GEOM_BOX,
                halfExtents=[length / 2, BOX_WIDTH_M / 2, BOX_THICKNESS_M / 2],
                rgbaColor=[0.55, 0.62, 0.5, 1] if slope == 0 else [0.62, 0.55, 0.45, 1],
            )
            body = client.createMultiBody(
                baseMass=0,
                baseCollisionShapeIndex=shape,
                baseVisualShapeIndex=visual,
                basePosition=[centre[0], 0.0, centre[1]],
                baseOrientation=client.getQuaternionFromEuler([0.0, -a, 0.0]),
            )
            client.changeDynamics(body, -1, lateralFriction=mu)
            ids.append(body)
        return ids


def flat(friction: float = 1.0) -> Terrain:
    return Terrain("flat", ((40.0, 0.0),), friction)


def slope(deg: float, friction: float = 1.0) -> Terrain:
    """A constant slope (deg > 0 uphill) starting 1 m behind the robot."""
    return Terrain(f"{'up' if deg >= 0 else 'down'}{abs(deg):g}", ((15.0, float(deg)),), friction)


def transition(
    first_deg: float,
    second_deg: float,
    at_m: float = 0.5,
    friction: float = 1.0,
    name: str | None = None,
) -> Terrain:
    """``first_deg`` ground until ``at_m`` (along the surface) ahead of the start, then ``second_deg``."""
    if not (math.isfinite(at_m) and at_m > 0):
        raise ValueError(f"transition point at_m must be > 0, got {at_m!r}")
    apron = 1.0
    return Terrain(
        name or f"{_slope_name(first_deg)}_to_{_slope_name(second_deg)}",
        ((apron + at_m, float(first_deg)), (15.0, float(second_deg))),
        friction,
        apron,
    )


def _slope_name(deg: float) -> str:
    return "flat" if deg == 0 else f"{'up' if deg > 0 else 'down'}{abs(deg):g}"


TERRAINS: dict[str, Terrain] = {
    "flat": flat(),
    "up10": slope(10.0),
    "down10": slope(-10.0),
    "up5": slope(5.0),
    "down5": slope(-5.0),
    "flat_to_up10": transition(0.0, 10.0),
    "down10_to_flat": transition(-10.0, 0.0),
    "flat_to_down10": transition(0.0, -10.0),
    "up10_to_flat": transition(10.0, 0.0),
}

_PART = r"(flat|up\d+(?:\.\d+)?|down\d+(?:\.\d+)?)"


def _parse_part(part: str) -> float:
    if part == "flat":
        return 0.0
    return float(part[2:]) if part.startswith("up") else -float(part[4:])


def make_terrain(terrain: "str | Terrain") -> Terrain:
    """A Terrain from a registry name, a pattern (``up7.5``, ``down3``, ``flat_to_up8``) or itself."""
    if isinstance(terrain, Terrain):
        return terrain
    if isinstance(terrain, str):
        if terrain in TERRAINS:
            return TERRAINS[terrain]
        single = re.fullmatch(_PART, terrain)
        if single:
            deg = _parse_part(terrain)
            return flat() if deg == 0 else slope(deg)
        pair = re.fullmatch(_PART + "_to_" + _PART, terrain)
        if pair:
            return transition(_parse_part(pair.group(1)), _parse_part(pair.group(2)))
    raise ValueError(
        f"unknown terrain {terrain!r}; valid: {sorted(TERRAINS)} or a pattern "
        f"like 'up7.5', 'down3', 'flat_to_up8' (slopes in degrees, below 45)"
    )
