"""Building a trial's world: the PyBullet client, the terrain, the robot in its initial posture
placed on the ground (``build_world`` -> ``World``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.base import RobotModel
from robots.terrain import Terrain
from robots.urdf import JOINT_NAME, link_indices

SPAWN_CLEARANCE_M = 0.002  # sole above the ground at spawn


@dataclass
class World:
    client: object
    robot: RobotModel
    body: int
    joint_ids: list
    ground_ids: set
    foot_ids: tuple
    link_masses: np.ndarray  # (n_links + 1,) base first
    link_ids: list
    torso_com_offset: np.ndarray  # base CoM in the torso link frame

    def __post_init__(self) -> None:
        self.link_mass_list = [float(m) for m in self.link_masses]
        self.child_link_masses = self.link_mass_list[1:]  # of link_ids, base left out
        self.total_mass = float(sum(self.link_mass_list))
        self.foot_rows = [self.link_ids.index(f) for f in self.foot_ids]  # in getLinkStates


class CachedClient:
    """A BulletClient whose bound methods are looked up once (BulletClient builds a new
    functools.partial on every attribute access, a few µs per call in the hot loop)."""

    def __init__(self, client) -> None:
        self._client = client

    def __getattr__(self, name: str):
        value = getattr(self._client, name)
        setattr(self, name, value)
        return value


def bullet_client():
    """A fresh DIRECT client (method lookups cached); PyBullet's C-level banner on stdout is swallowed (stdout stays JSON)."""
    import os
    import sys

    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            client = BulletClient(connection_mode=pybullet.DIRECT)
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return CachedClient(client)


def build_world(
    client,
    robot: RobotModel,
    terrain: Terrain,
    friction: float | None,
    q0: np.ndarray,
    torso_mass_scale: float = 1.0,
) -> World:
    client.setGravity(0, 0, -9.81)
    client.setTimeStep(robot.dt)
    ground = set(terrain.build(client, friction))
    body = robot.load(client, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    if torso_mass_scale != 1.0:  # a payload (> 1) or a lighter torso: mass and inertia scaled
        mass, _, inertia = client.getDynamicsInfo(body, -1)[:3]
        client.changeDynamics(
            body,
            -1,
            mass=mass * torso_mass_scale,
            localInertiaDiagonal=[i * torso_mass_scale for i in inertia],
        )
    names = link_indices(client, body, JOINT_NAME)
    missing = [n for n in robot.joint_names if n not in names]
    if missing:
        raise ValueError(f"robot {robot.name!r} URDF lacks joints {missing}")
    joint_ids = [names[n] for n in robot.joint_names]
    link_names = link_indices(client, body)
    foot_ids = tuple(link_names[n] for n in robot.foot_links)
    link_ids = list(range(client.getNumJoints(body)))
    masses = np.array([client.getDynamicsInfo(body, i)[0] for i in [-1] + link_ids])
    offset = np.array(client.getDynamicsInfo(body, -1)[3])
    for jid, angle in zip(joint_ids, q0):
        client.resetJointState(body, jid, float(angle), 0.0)
    world = World(client, robot, body, joint_ids, ground, foot_ids, masses, link_ids, offset)
    place_on_ground(world, terrain)
    robot.prepare(client, body, joint_ids)
    robot.start_on(terrain.slope_rad(0.0))
    return world


def place_on_ground(world: World, terrain: Terrain) -> None:
    """Put the lowest foot point SPAWN_CLEARANCE_M above the surface at x = 0, torso upright.

    resetBasePositionAndOrientation sets the base *CoM* frame: shift by the CoM offset.
    """
    c, body = world.client, world.body
    lowest = min(c.getAABB(body, f)[0][2] for f in world.foot_ids)
    com = np.array(c.getBasePositionAndOrientation(body)[0])
    torso_origin = com - world.torso_com_offset
    heel = min(c.getAABB(body, f)[0][0] for f in world.foot_ids) - torso_origin[0]
    toe = max(c.getAABB(body, f)[1][0] for f in world.foot_ids) - torso_origin[0]
    # soles flat on the slope (see initial_posture): the lowest sole point is the heel uphill,
    # the toe downhill, and it must sit on the ground below it
    ground_z = terrain.height(heel if terrain.slope_rad(0.0) >= 0 else toe)
    dz = ground_z + SPAWN_CLEARANCE_M - lowest
    target_origin = np.array([0.0, 0.0, torso_origin[2] + dz])
    c.resetBasePositionAndOrientation(
        body, (target_origin + world.torso_com_offset).tolist(), (0.0, 0.0, 0.0, 1.0)
    )


def initial_posture(robot: RobotModel, terrain: Terrain) -> np.ndarray:
    """The stance with the soles flat on the ground at the start: on a slope the ankles pitch by
    the slope (toes up uphill) while the torso stays upright."""
    q0 = robot.stance_vector()
    slope = terrain.slope_rad(0.0)
    if slope:
        for name in ("l_ankle_pitch", "r_ankle_pitch"):
            i = robot.joint_names.index(name)
            spec_ = robot.joints[i]
            q0[i] = min(max(q0[i] - slope, spec_.lower), spec_.upper)  # +y pitch: toes up < 0
    return q0
