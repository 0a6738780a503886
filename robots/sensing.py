"""What a trial reads from the world: joint states, contacts, the centre of mass, the torso's
pose as ``cpg.Sensors``, and the checks that end a trial (fall, instability, a non-foot
contact)."""

from __future__ import annotations

import math

import numpy as np

from cpg.sensors import Sensors
from robots.terrain import Terrain
from robots.urdf import link_name
from robots.world import World

MAX_JOINT_SPEED = 100.0  # rad/s: beyond this the simulation is numerically unstable
MAX_BASE_SPEED = 20.0  # m/s


def centre_of_mass(
    world: World, link_states: list | None = None, base: tuple | None = None
) -> tuple[float, float, float]:
    """The whole body's CoM; ``link_states`` = getLinkStates(body, world.link_ids) and ``base``
    = the base position, if at hand."""
    c = world.client
    if base is None:
        base = c.getBasePositionAndOrientation(world.body)[0]
    base_mass = world.link_mass_list[0]
    sx, sy, sz = base_mass * base[0], base_mass * base[1], base_mass * base[2]
    if link_states is None:
        link_states = c.getLinkStates(world.body, world.link_ids)
    for m, st in zip(world.child_link_masses, link_states):
        x, y, z = st[0]
        sx += m * x
        sy += m * y
        sz += m * z
    total = world.total_mass
    return sx / total, sy / total, sz / total


def ground_contacts(world: World) -> list:
    """(link index, normal force) of every robot-ground contact."""
    ground = world.ground_ids
    return [
        (cp[3], cp[9]) for cp in world.client.getContactPoints(bodyA=world.body) if cp[2] in ground
    ]


def support_centre(feet: list, loaded: tuple) -> tuple[float, float]:
    """Mean position of the loaded feet (of both when none is loaded)."""
    chosen = [f for f, on in zip(feet, loaded) if on] or feet
    n = len(chosen)
    return sum(f[0] for f in chosen) / n, sum(f[1] for f in chosen) / n


def positions_velocities(states) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and speeds from getJointStates (two arrays from lists of floats: cheaper
    than one from the 2-tuples, or fromiter)."""
    return np.array([s_[0] for s_ in states]), np.array([s_[1] for s_ in states])


def plain_floats(values) -> list[float]:
    """Plain floats of an array or a sequence: per-joint arithmetic on them is much cheaper than
    on numpy scalars, or than numpy calls on 12-element arrays."""
    return values.tolist() if isinstance(values, np.ndarray) else [float(v) for v in values]


def sole_spans(world: World, links: list) -> tuple[float, ...]:
    """Per foot: the share of ``robot.sole_length_m`` that its loaded ground contacts span along
    the foot's own x axis (heel to toe), at most 1."""
    client, length, ground = world.client, world.robot.sole_length_m, world.ground_ids
    spans = []
    for foot, row in zip(world.foot_ids, world.foot_rows):
        origin, orientation = links[row][4], links[row][5]
        axis = client.getMatrixFromQuaternion(orientation)[0::3]  # the foot's x in the world
        along = [
            sum((p - o) * a for p, o, a in zip(cp[5], origin, axis))
            for cp in client.getContactPoints(bodyA=world.body, linkIndexA=foot)
            if cp[2] in ground and cp[9] > 0
        ]
        spans.append(min(1.0, (max(along) - min(along)) / length) if along else 0.0)
    return tuple(spans)


def link_states(world: World) -> list:
    """Every link's state in one query (the CoM and the feet are read from it)."""
    return world.client.getLinkStates(world.body, world.link_ids)


def sense(
    world: World,
    q: np.ndarray,
    quat,
    contacts: list | None = None,
    heading: float | None = None,
    lateral: float | None = None,
    base: tuple | None = None,
    links: list | None = None,
):
    """cpg.Sensors from the simulator: joint angles, CoM vs support centre, torso pitch/roll,
    contacts, and the heading and lateral offset since the start when the trial passes them
    (``base``: the torso's position, ``links``: ``link_states(world)``, if at hand)."""
    links = link_states(world) if links is None else links
    com = centre_of_mass(world, links, base)
    feet = [links[row][0] for row in world.foot_rows]
    loaded = loaded_feet(world, ground_contacts(world) if contacts is None else contacts)
    support = support_centre(feet, loaded)
    axis_x, axis_y = torso_up(quat)[:2]
    spans = (None, None) if world.robot.sole_length_m is None else sole_spans(world, links)
    return Sensors(
        joint_angles=q,
        com_x=float(com[0] - support[0]),
        com_y=float(com[1] - support[1]),
        torso_pitch=math.asin(max(-1.0, min(1.0, axis_x))),
        torso_roll=math.asin(max(-1.0, min(1.0, axis_y))),
        left_contact=float(loaded[0]),
        right_contact=float(loaded[1]),
        heading=heading,
        lateral=lateral,
        left_sole_span=spans[0],
        right_sole_span=spans[1],
    )


def loaded_feet(world: World, contacts: list) -> tuple:
    """Per foot: does any of its ground contacts carry a positive normal force?"""
    loaded = {link for link, force in contacts if force > 0}
    return tuple(f in loaded for f in world.foot_ids)


def torso_up(quat) -> tuple[float, float, float]:
    """The torso's z axis in the world frame (third column of the rotation matrix)."""
    x, y, z, w = quat
    return 2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)


def instability(c, body, states, pos) -> str:
    total = pos[0] + pos[1] + pos[2]
    for s in states:
        if not -MAX_JOINT_SPEED < s[1] < MAX_JOINT_SPEED:  # also catches NaN
            return "unstable"
        total += s[0]
    if not math.isfinite(total):
        return "unstable"
    vx, vy, vz = c.getBaseVelocity(body)[0]
    if not vx * vx + vy * vy + vz * vz < MAX_BASE_SPEED**2:
        return "unstable"
    return ""


def torso_fall(terrain: Terrain, pos, quat, fall_z: float, cos_tilt: float) -> str:
    if pos[2] - terrain.height(pos[0]) < fall_z:
        return "torso_height"
    if torso_up(quat)[2] < cos_tilt:
        return "tilt"
    return ""


def non_foot_contact(world: World, contacts: list) -> str:
    for link, _ in contacts:
        if link not in world.foot_ids:
            return f"contact:{link_name(world.client, world.body, link)}"
    return ""
