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

from dataclasses import replace

from robots.urdf import Joint, Link, Robot, Solid

THIGH_M = 0.42
SHANK_M = 0.42
ANKLE_HEIGHT_M = 0.08
HIP_HALF_WIDTH_M = 0.089
SHOULDER_XYZ = (0.0, 0.25, 0.60)  # left shoulder joint in the root frame
FOOT_SIZE = (0.26, 0.13, 0.05)  # length, width, thickness (m)
FOOT_CENTRE_FROM_ANKLE = (0.04, 0.0, -(ANKLE_HEIGHT_M - FOOT_SIZE[2] / 2))
HEAD_RADIUS_M = 0.11
HEAD_CENTRE_Z = 0.80  # above the hip joints
HEIGHT_M = THIGH_M + SHANK_M + ANKLE_HEIGHT_M + HEAD_CENTRE_Z + HEAD_RADIUS_M  # 1.83 m


ARMATURE_LINKS = ("hip", "ankle", "foot")  # link kinds given the armature (rotor-like inertia)


def _box(size, mass, xyz=(0.0, 0.0, 0.0)) -> Solid:
    return Solid("box", tuple(size), tuple(xyz), mass=mass)


def _link(name: str, *solids: Solid) -> Link:
    return Link(name, sum(s.mass for s in solids), solids, rgba=None)


def _joint(name: str, parent: str, child: str, xyz, axis) -> Joint:
    """A revolute joint; its limits are set from the actuator table (``urdf_text``)."""
    return Joint(
        name,
        parent,
        child,
        tuple(float(v) for v in xyz),
        tuple(float(v) for v in axis),
        0.0,
        0.0,
        0.0,
        0.0,
    )


# A small 'connector' solid for the links between coincident joints (hip roll→pitch, ankle
# pitch→roll).  Its own inertia is tiny; the armature (added at URDF time) is what makes it stable.
_CONNECTOR = _box((0.06, 0.06, 0.06), 1.0)


def _leg(side: str, y_sign: float) -> tuple[list[Link], list[Joint]]:
    p = side
    links = [
        _link(f"{p}_hip", _CONNECTOR),
        _link(f"{p}_thigh", _box((0.14, 0.14, THIGH_M), 11.0, (0, 0, -THIGH_M / 2))),
        _link(f"{p}_shank", _box((0.11, 0.11, SHANK_M), 7.0, (0, 0, -SHANK_M / 2))),
        _link(f"{p}_ankle", _CONNECTOR),
        _link(f"{p}_foot", _box(FOOT_SIZE, 3.0, FOOT_CENTRE_FROM_ANKLE)),
    ]
    joints = [
        _joint(f"{p}_hip_roll", "torso", f"{p}_hip", (0, y_sign * HIP_HALF_WIDTH_M, 0), (1, 0, 0)),
        _joint(f"{p}_hip_pitch", f"{p}_hip", f"{p}_thigh", (0, 0, 0), (0, 1, 0)),
        _joint(f"{p}_knee", f"{p}_thigh", f"{p}_shank", (0, 0, -THIGH_M), (0, 1, 0)),
        _joint(f"{p}_ankle_pitch", f"{p}_shank", f"{p}_ankle", (0, 0, -SHANK_M), (0, 1, 0)),
        _joint(f"{p}_ankle_roll", f"{p}_ankle", f"{p}_foot", (0, 0, 0), (1, 0, 0)),
    ]
    return links, joints


def _arm(side: str, y_sign: float) -> tuple[Link, Joint]:
    x, y, z = SHOULDER_XYZ
    link = _link(f"{side}_arm", _box((0.10, 0.10, 0.60), 8.0, (0, 0, -0.30)))
    joint = _joint(f"{side}_shoulder_pitch", "torso", f"{side}_arm", (x, y_sign * y, z), (0, 1, 0))
    return link, joint


def body_table() -> tuple[tuple[Link, ...], tuple[Joint, ...]]:
    """All links (root first) and joints (in cpg.JOINTS order; limits unset)."""
    torso = _link(
        "torso",
        _box((0.20, 0.30, 0.14), 18.0, (0, 0, 0.05)),  # pelvis
        _box((0.30, 0.40, 0.54), 62.0, (0, 0, 0.39)),  # chest
        Solid("sphere", (HEAD_RADIUS_M,), (0, 0, HEAD_CENTRE_Z), mass=8.0),
    )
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


def urdf_text(limits: dict[str, tuple[float, float, float, float]], armature_kgm2: float) -> str:
    """The URDF of the body table; ``limits[joint] = (lower, upper, effort, velocity)``; the
    connector and foot links carry ``armature_kgm2``."""
    links, joints = body_table()
    links = tuple(
        replace(link, armature_kgm2=armature_kgm2)
        if link.name.split("_", 1)[-1] in ARMATURE_LINKS
        else link
        for link in links
    )
    joints = tuple(
        replace(
            j,
            lower=limits[j.name][0],
            upper=limits[j.name][1],
            effort=limits[j.name][2],
            velocity=limits[j.name][3],
        )
        for j in joints
    )
    return Robot("compliant_humanoid", links, joints).to_urdf(inertia_floor=0.0)
