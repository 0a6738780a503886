"""The body table of the compliant Atlas-sized humanoid and its URDF generator (no pybullet here).

Proportions follow the Atlas report's robot (Boston Dynamics Atlas, ≈ 1.8 m, ≈ 150 kg) built from
primitive shapes, as in the project's feasibility study:

- total 150 kg, standing height 1.83 m (sole to head top, legs straight);
- pelvis + torso + head 88 kg in one rigid root link (Atlas's back joints are not modelled);
- hip joints 0.089 m either side of the pelvis centre (Atlas's l_leg_hpz lateral offset);
- thigh and shank 0.42 m each, ankle 0.08 m above the sole;
- an Atlas-sized foot, 0.26 × 0.13 × 0.05 m (not enlarged), the ankle 0.09 m in front of the heel;
- per leg: hip roll, hip pitch, knee, ankle pitch, ankle roll (Atlas's hpx, hpy, kny, aky, akx);
  one shoulder pitch per arm; arms are 8 kg single links.

Frames: x forward, y left, z up.  Every pitch axis is +y (a positive pitch swings a hanging limb
backwards: knee flexion > 0, hip flexion < 0, toe-up ankle < 0), every roll axis is +x.
The root link frame sits at the hip-joint height in the pelvis centre.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

THIGH_M = 0.42
SHANK_M = 0.42
ANKLE_HEIGHT_M = 0.08
HIP_HALF_WIDTH_M = 0.089
SHOULDER_XYZ = (0.0, 0.25, 0.60)       # left shoulder joint in the root frame
FOOT_SIZE = (0.26, 0.13, 0.05)          # length, width, thickness (m)
FOOT_CENTRE_FROM_ANKLE = (0.04, 0.0, -(ANKLE_HEIGHT_M - FOOT_SIZE[2] / 2))
HEAD_RADIUS_M = 0.11
HEAD_CENTRE_Z = 0.80                    # above the hip joints
HEIGHT_M = THIGH_M + SHANK_M + ANKLE_HEIGHT_M + HEAD_CENTRE_Z + HEAD_RADIUS_M   # 1.83 m


@dataclass(frozen=True)
class Solid:
    """One primitive solid: 'box' (size = x, y, z extents) or 'sphere' (size = (radius,))."""

    shape: str
    size: tuple[float, ...]
    mass: float
    xyz: tuple[float, float, float]     # centre in the link frame

    def __post_init__(self) -> None:
        if self.shape not in ("box", "sphere"):
            raise ValueError(f"Solid.shape must be 'box' or 'sphere', got {self.shape!r}")
        if self.mass <= 0 or any(s <= 0 for s in self.size):
            raise ValueError(f"Solid needs mass > 0 and sizes > 0, got {self.mass!r}, {self.size!r}")

    def inertia_about_centre(self) -> np.ndarray:
        if self.shape == "sphere":
            return np.eye(3) * 0.4 * self.mass * self.size[0] ** 2
        x, y, z = self.size
        return np.diag([y * y + z * z, x * x + z * z, x * x + y * y]) * self.mass / 12.0


@dataclass(frozen=True)
class Link:
    """A rigid link made of solids; ``armature`` adds rotor-like inertia (kg·m²) on its diagonal."""

    name: str
    solids: tuple[Solid, ...]
    armature: bool = False

    @property
    def mass(self) -> float:
        return sum(s.mass for s in self.solids)

    def com(self) -> np.ndarray:
        return sum(s.mass * np.asarray(s.xyz) for s in self.solids) / self.mass

    def inertia_about_com(self) -> np.ndarray:
        """Parallel-axis sum of the solids' inertias about the link CoM."""
        c = self.com()
        total = np.zeros((3, 3))
        for s in self.solids:
            r = np.asarray(s.xyz) - c
            total += s.inertia_about_centre() + s.mass * (r @ r * np.eye(3) - np.outer(r, r))
        return total


@dataclass(frozen=True)
class Joint:
    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]     # joint origin in the parent frame
    axis: tuple[float, float, float]


def _box(size, mass, xyz=(0.0, 0.0, 0.0)) -> Solid:
    return Solid("box", tuple(size), mass, tuple(xyz))


# A small 'connector' solid for the links between coincident joints (hip roll→pitch, ankle
# pitch→roll).  Its own inertia is tiny; the armature (added at URDF time) is what makes it stable.
_CONNECTOR = _box((0.06, 0.06, 0.06), 1.0)


def _leg(side: str, y_sign: float) -> tuple[list[Link], list[Joint]]:
    p = side
    links = [
        Link(f"{p}_hip", (_CONNECTOR,), armature=True),
        Link(f"{p}_thigh", (_box((0.14, 0.14, THIGH_M), 11.0, (0, 0, -THIGH_M / 2)),)),
        Link(f"{p}_shank", (_box((0.11, 0.11, SHANK_M), 7.0, (0, 0, -SHANK_M / 2)),)),
        Link(f"{p}_ankle", (_CONNECTOR,), armature=True),
        Link(f"{p}_foot", (_box(FOOT_SIZE, 3.0, FOOT_CENTRE_FROM_ANKLE),), armature=True),
    ]
    joints = [
        Joint(f"{p}_hip_roll", "torso", f"{p}_hip", (0, y_sign * HIP_HALF_WIDTH_M, 0), (1, 0, 0)),
        Joint(f"{p}_hip_pitch", f"{p}_hip", f"{p}_thigh", (0, 0, 0), (0, 1, 0)),
        Joint(f"{p}_knee", f"{p}_thigh", f"{p}_shank", (0, 0, -THIGH_M), (0, 1, 0)),
        Joint(f"{p}_ankle_pitch", f"{p}_shank", f"{p}_ankle", (0, 0, -SHANK_M), (0, 1, 0)),
        Joint(f"{p}_ankle_roll", f"{p}_ankle", f"{p}_foot", (0, 0, 0), (1, 0, 0)),
    ]
    return links, joints


def _arm(side: str, y_sign: float) -> tuple[Link, Joint]:
    x, y, z = SHOULDER_XYZ
    link = Link(f"{side}_arm", (_box((0.10, 0.10, 0.60), 8.0, (0, 0, -0.30)),))
    joint = Joint(f"{side}_shoulder_pitch", "torso", f"{side}_arm", (x, y_sign * y, z), (0, 1, 0))
    return link, joint


def body_table() -> tuple[tuple[Link, ...], tuple[Joint, ...]]:
    """All links (root first) and joints (in cpg.JOINTS order)."""
    torso = Link("torso", (
        _box((0.20, 0.30, 0.14), 18.0, (0, 0, 0.05)),       # pelvis
        _box((0.30, 0.40, 0.54), 62.0, (0, 0, 0.39)),       # chest
        Solid("sphere", (HEAD_RADIUS_M,), 8.0, (0, 0, HEAD_CENTRE_Z)),
    ))
    links, joints = [torso], []
    for side, sign in (("l", 1.0), ("r", -1.0)):
        leg_links, leg_joints = _leg(side, sign)
        links += leg_links
        joints += leg_joints
    for side, sign in (("l", 1.0), ("r", -1.0)):
        arm_link, arm_joint = _arm(side, sign)
        links.append(arm_link)
        joints.append(arm_joint)
    return tuple(links), tuple(joints)


def total_mass() -> float:
    links, _ = body_table()
    return sum(link.mass for link in links)


def _fmt(v) -> str:
    return " ".join(f"{float(c):.6g}" for c in v)


def _geometry(s: Solid) -> str:
    if s.shape == "sphere":
        return f'<sphere radius="{s.size[0]:.6g}"/>'
    return f'<box size="{_fmt(s.size)}"/>'


def _link_urdf(link: Link, armature_kgm2: float) -> str:
    inertia = link.inertia_about_com()
    if link.armature:
        inertia = inertia + armature_kgm2 * np.eye(3)
    shapes = "".join(
        f'<visual><origin xyz="{_fmt(s.xyz)}"/><geometry>{_geometry(s)}</geometry></visual>'
        f'<collision><origin xyz="{_fmt(s.xyz)}"/><geometry>{_geometry(s)}</geometry></collision>'
        for s in link.solids)
    i = inertia
    return (f'<link name="{link.name}"><inertial><origin xyz="{_fmt(link.com())}"/>'
            f'<mass value="{link.mass:.6g}"/>'
            f'<inertia ixx="{i[0, 0]:.6g}" ixy="{i[0, 1]:.6g}" ixz="{i[0, 2]:.6g}" '
            f'iyy="{i[1, 1]:.6g}" iyz="{i[1, 2]:.6g}" izz="{i[2, 2]:.6g}"/></inertial>'
            f'{shapes}</link>')


def urdf_text(limits: dict[str, tuple[float, float, float, float]], armature_kgm2: float) -> str:
    """The URDF of the body table; ``limits[joint] = (lower, upper, effort, velocity)``."""
    links, joints = body_table()
    parts = ['<?xml version="1.0"?><robot name="compliant_humanoid">']
    parts += [_link_urdf(link, armature_kgm2) for link in links]
    for j in joints:
        lo, hi, effort, vel = limits[j.name]
        parts.append(
            f'<joint name="{j.name}" type="revolute"><parent link="{j.parent}"/>'
            f'<child link="{j.child}"/><origin xyz="{_fmt(j.xyz)}"/><axis xyz="{_fmt(j.axis)}"/>'
            f'<limit lower="{lo:.6g}" upper="{hi:.6g}" effort="{effort:.6g}" velocity="{vel:.6g}"/>'
            f'</joint>')
    parts.append("</robot>")
    return "".join(parts)
