"""The URDF builder of every robot, built from primitive solids, and its loading into pybullet.

A robot is a tree of :class:`Link` (one inertial from its solids, optional collision) joined by
:class:`Joint`.  Each link's mass is spread over its solids in proportion to their volume unless a
solid carries its own mass; the link's inertial frame is the combined centre of mass and its
inertia tensor is the sum of the solids' (parallel-axis theorem), so the URDF is physically
consistent with its geometry.  ``Link.armature_kgm2`` adds rotor-like inertia on the diagonal.

``load_urdf`` loads a URDF text through a temporary file and ``link_indices`` maps a loaded
body's link (or joint) names to pybullet indices; the client is passed in, so this module never
imports pybullet.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from xml.sax.saxutils import escape

import numpy as np

SHAPES = ("box", "sphere", "cylinder")


@dataclass(frozen=True)
class Solid:
    """A primitive: box size=(x, y, z); sphere size=(radius,); cylinder size=(radius, length) (z axis)."""

    shape: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    collide: bool = True
    mass: float | None = None  # None: share of the link mass by volume

    def __post_init__(self) -> None:
        expected = {"box": 3, "sphere": 1, "cylinder": 2}
        if self.shape not in expected:
            raise ValueError(f"unknown solid shape {self.shape!r}; valid: {SHAPES}")
        if len(self.size) != expected[self.shape] or min(self.size) <= 0:
            raise ValueError(
                f"{self.shape} needs {expected[self.shape]} positive sizes, got {self.size}"
            )

    def volume(self) -> float:
        if self.shape == "box":
            return float(np.prod(self.size))
        if self.shape == "sphere":
            return 4.0 / 3.0 * np.pi * self.size[0] ** 3
        r, length = self.size
        return np.pi * r * r * length

    def inertia_about_centre(self, mass: float) -> np.ndarray:
        """Inertia tensor (3, 3) about the solid's centre, in the link frame."""
        if self.shape == "box":
            x, y, z = self.size
            local = mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
        elif self.shape == "sphere":
            local = np.eye(3) * 0.4 * mass * self.size[0] ** 2
        else:
            r, length = self.size
            side = mass * (3 * r * r + length * length) / 12.0
            local = np.diag([side, side, 0.5 * mass * r * r])
        rot = _rpy_matrix(self.rpy)
        return rot @ local @ rot.T

    def geometry_xml(self) -> str:
        if self.shape == "box":
            return '<box size="{:.6g} {:.6g} {:.6g}"/>'.format(*self.size)
        if self.shape == "sphere":
            return f'<sphere radius="{self.size[0]:.6g}"/>'
        return '<cylinder radius="{:.6g}" length="{:.6g}"/>'.format(*self.size)


@dataclass(frozen=True)
class Link:
    name: str
    mass: float
    solids: tuple[Solid, ...]
    rgba: tuple[float, float, float, float] | None = (0.8, 0.8, 0.85, 1.0)  # None: no material
    armature_kgm2: float = 0.0  # added to each principal moment (rotor-like inertia)

    def __post_init__(self) -> None:
        if not self.mass > 0:
            raise ValueError(f"link {self.name!r}: mass must be > 0, got {self.mass!r}")
        if not self.solids:
            raise ValueError(f"link {self.name!r}: needs at least one solid for its inertia")
        fixed = sum(s.mass for s in self.solids if s.mass is not None)
        if fixed > self.mass + 1e-12:
            raise ValueError(
                f"link {self.name!r}: solid masses {fixed} exceed the link mass {self.mass}"
            )

    def solid_masses(self) -> list[float]:
        fixed = sum(s.mass for s in self.solids if s.mass is not None)
        free = [s for s in self.solids if s.mass is None]
        free_volume = sum(s.volume() for s in free)
        rest = self.mass - fixed
        if free and free_volume > 0:
            return [
                s.mass if s.mass is not None else rest * s.volume() / free_volume
                for s in self.solids
            ]
        return [s.mass for s in self.solids]  # all fixed; they must sum to the link mass

    def inertial(self) -> tuple[np.ndarray, np.ndarray]:
        """(centre of mass (3,), inertia tensor about it (3, 3)) in the link frame."""
        masses = np.array(self.solid_masses())
        centres = np.array([s.xyz for s in self.solids], dtype=float)
        com = masses @ centres / masses.sum()
        inertia = np.zeros((3, 3))
        for solid, m, c in zip(self.solids, masses, centres):
            d = c - com
            inertia += solid.inertia_about_centre(m) + m * (d @ d * np.eye(3) - np.outer(d, d))
        return com, inertia


@dataclass(frozen=True)
class Joint:
    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float
    effort: float
    velocity: float
    kind: str = "revolute"


@dataclass(frozen=True)
class Robot:
    name: str
    links: tuple[Link, ...]  # links[0] is the root
    joints: tuple[Joint, ...] = field(default=())

    def total_mass(self) -> float:
        return sum(link.mass for link in self.links)

    def to_urdf(self, inertia_floor: float = 1e-7) -> str:
        """The URDF text; ``inertia_floor`` is added to every principal moment (keeping each
        strictly positive)."""
        parts = [f'<?xml version="1.0"?>\n<robot name="{escape(self.name)}">']
        parts += [_link_xml(link, inertia_floor) for link in self.links]
        parts += [_joint_xml(j) for j in self.joints]
        parts.append("</robot>\n")
        return "\n".join(parts)


def _rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _fmt(v) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _link_xml(link: Link, inertia_floor: float) -> str:
    com, inertia = link.inertial()
    if link.armature_kgm2:
        inertia = inertia + link.armature_kgm2 * np.eye(3)
    if inertia_floor:
        inertia = inertia + np.eye(3) * inertia_floor
    rows = [
        f'<link name="{escape(link.name)}">',
        f'<inertial><origin xyz="{_fmt(com)}" rpy="0 0 0"/><mass value="{link.mass:.6g}"/>'
        f'<inertia ixx="{inertia[0, 0]:.6g}" ixy="{inertia[0, 1]:.6g}" ixz="{inertia[0, 2]:.6g}" '
        f'iyy="{inertia[1, 1]:.6g}" iyz="{inertia[1, 2]:.6g}" izz="{inertia[2, 2]:.6g}"/></inertial>',
    ]
    material = (
        ""
        if link.rgba is None
        else (
            f'<material name="{escape(link.name)}_c"><color rgba="{_fmt(link.rgba)}"/></material>'
        )
    )
    for s in link.solids:
        origin = f'<origin xyz="{_fmt(s.xyz)}" rpy="{_fmt(s.rpy)}"/>'
        rows.append(f"<visual>{origin}<geometry>{s.geometry_xml()}</geometry>{material}</visual>")
        if s.collide:
            rows.append(f"<collision>{origin}<geometry>{s.geometry_xml()}</geometry></collision>")
    rows.append("</link>")
    return "".join(rows)


def _joint_xml(j: Joint) -> str:
    return (
        f'<joint name="{escape(j.name)}" type="{j.kind}"><parent link="{escape(j.parent)}"/>'
        f'<child link="{escape(j.child)}"/><origin xyz="{_fmt(j.xyz)}" rpy="0 0 0"/>'
        f'<axis xyz="{_fmt(j.axis)}"/><limit lower="{j.lower:.6g}" upper="{j.upper:.6g}" '
        f'effort="{j.effort:.6g}" velocity="{j.velocity:.6g}"/></joint>'
    )


def load_urdf(client, text: str, prefix: str, position, orientation, flags: int) -> int:
    """Load URDF ``text`` into ``client`` (through a temporary file, removed after) -> body id."""
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix=prefix)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        return client.loadURDF(path, list(position), list(orientation), flags=flags)
    finally:
        os.unlink(path)


JOINT_NAME, LINK_NAME = 1, 12  # fields of pybullet's getJointInfo


def link_indices(client, body: int, field: int = LINK_NAME) -> dict[str, int]:
    """{link name (or, with ``field=JOINT_NAME``, joint name): index} of a loaded body."""
    return {
        client.getJointInfo(body, i)[field].decode(): i for i in range(client.getNumJoints(body))
    }


def link_name(client, body: int, link: int) -> str:
    """The name of link index ``link`` ("base" for -1)."""
    return "base" if link < 0 else client.getJointInfo(body, link)[LINK_NAME].decode()
