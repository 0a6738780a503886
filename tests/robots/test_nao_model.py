import math
import pickle
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import cpg
from robots.base import JOINT_ORDER, MotorSpec
from robots.nao import NAO, NAO_TABLE, NAOSettings
from robots.sensing import centre_of_mass
from robots.terrain import make_terrain
from robots.world import build_world


def test_joint_order_matches_cpg():
    assert JOINT_ORDER == cpg.JOINTS
    assert NAO().joint_names == cpg.JOINTS


def test_urdf_masses_sum_to_the_published_table():
    urdf = ET.fromstring(NAO().urdf())
    total = sum(float(m.get("value")) for m in urdf.iter("mass"))
    table = NAO_TABLE["mass_kg"]
    expected = (
        table["torso"]
        + table["neck"]
        + table["head"]
        + 2
        * sum(
            table[k]
            for k in (
                "pelvis",
                "shoulder",
                "biceps",
                "elbow",
                "forearm",
                "hand",
                "hip",
                "thigh",
                "tibia",
                "ankle",
                "foot",
            )
        )
    )
    assert total == pytest.approx(expected, abs=1e-4)
    assert total == pytest.approx(5.25, abs=0.06)  # NAO H25 ≈ 5.2-5.3 kg
    assert NAO().mass_kg == pytest.approx(total, abs=1e-4)


def test_loaded_model_has_the_documented_height_and_mass(client):
    robot = NAO()
    world = build_world(client, robot, make_terrain("flat"), None, np.zeros(12))
    body = world.body
    links = range(-1, client.getNumJoints(body))
    top = max(client.getAABB(body, i)[1][2] for i in links)
    bottom = min(client.getAABB(body, i)[0][2] for i in links)
    # straight legs, sole to head top; AABBs carry a ~1 mm margin
    assert top - bottom == pytest.approx(NAO_TABLE["height_m"], abs=0.004)
    assert sum(client.getDynamicsInfo(body, i)[0] for i in links) == pytest.approx(
        robot.mass_kg, abs=1e-6
    )


def test_leg_geometry_follows_the_published_lengths(client):
    world = build_world(client, NAO(), make_terrain("flat"), None, np.zeros(12))
    c, body = client, world.body
    idx = {c.getJointInfo(body, i)[1].decode(): i for i in range(c.getNumJoints(body))}
    hip = np.array(c.getLinkState(body, idx["l_hip_pitch"])[4])
    knee = np.array(c.getLinkState(body, idx["l_knee"])[4])
    ankle = np.array(c.getLinkState(body, idx["l_ankle_pitch"])[4])
    r_hip = np.array(c.getLinkState(body, idx["r_hip_pitch"])[4])
    assert np.linalg.norm(hip - knee) == pytest.approx(0.100, abs=1e-6)
    assert np.linalg.norm(knee - ankle) == pytest.approx(0.1029, abs=1e-6)
    assert (hip - r_hip)[1] == pytest.approx(2 * 0.050, abs=1e-6)
    sole = c.getAABB(body, idx["l_ankle_roll"])[0][2]
    assert ankle[2] - sole == pytest.approx(0.04519, abs=0.0015)


def test_joint_limits_and_motor_constants_are_the_published_ones():
    j = {s.name: s for s in NAO().joints}
    assert math.degrees(j["l_knee"].upper) == pytest.approx(121.04)
    assert math.degrees(j["r_hip_roll"].lower) == pytest.approx(-45.29)
    assert j["l_hip_pitch"].velocity == pytest.approx(math.radians(366.83), rel=1e-3)  # documented
    assert j["l_hip_roll"].velocity == pytest.approx(math.radians(238.45), rel=1e-3)
    assert j["l_knee"].effort == pytest.approx(7.78, abs=0.01)
    assert j["l_ankle_roll"].effort == pytest.approx(11.97, abs=0.02)
    m = j["l_knee"].motor
    w0 = 8000 * 2 * math.pi / 60
    # copper loss per squared motor torque depends only on no-load speed / stall torque
    assert m.resistance_ohm / m.torque_constant_nm_per_a**2 == pytest.approx(w0 / 0.0595)


def test_motor_power_matches_a_hand_computed_case():
    m = MotorSpec(resistance_ohm=2.0, torque_constant_nm_per_a=0.01, gear_ratio=100.0)
    # τ = 0.5 Nm at the joint -> I = 0.5 / (0.01 * 100) = 0.5 A -> P = 2 * 0.25 = 0.5 W (eq. 10)
    assert m.current_a(0.5) == pytest.approx(0.5)
    assert m.copper_power_w(0.5) == pytest.approx(0.5)
    assert m.copper_power_w(-0.5) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="resistance_ohm"):
        MotorSpec(resistance_ohm=-1.0, torque_constant_nm_per_a=0.01, gear_ratio=100.0)


def _hold_stance(client, robot, seconds, push=None):
    world = build_world(client, robot, make_terrain("flat"), None, robot.stance_vector())
    target = robot.stance_vector()
    z = []
    for step in range(int(seconds / robot.dt)):
        states = client.getJointStates(world.body, world.joint_ids)
        q = np.array([s[0] for s in states])
        qd = np.array([s[1] for s in states])
        robot.command(client, world.body, world.joint_ids, target, q, qd)
        if push is not None and push[0] <= step * robot.dt < push[1]:
            client.applyExternalForce(world.body, -1, push[2], [0, 0, 0], client.LINK_FRAME)
        client.stepSimulation()
        z.append(client.getBasePositionAndOrientation(world.body)[0][2])
    return world, np.array(z)


@pytest.mark.parametrize(
    "settings", [NAOSettings(), NAOSettings(dt=1 / 500), NAOSettings(servo="pybullet")]
)
def test_nao_stands_in_its_stance(client, settings):
    robot = NAO(settings)
    world, z = _hold_stance(client, robot, 2.0)
    assert z.min() > z[0] - 0.02  # no collapse (the stance leans a little onto the toes)
    assert z[-1] > z[-60] - 0.001  # and it has settled
    rot = np.array(
        client.getMatrixFromQuaternion(client.getBasePositionAndOrientation(world.body)[1])
    )
    from robots.nao import NAO_GAIT

    assert rot[8] > math.cos(NAO_GAIT["stance_lean"] + 0.05)  # torso at its stance lean
    com = centre_of_mass(world)
    feet = [client.getLinkState(world.body, f)[0] for f in world.foot_ids]
    assert abs(com[0] - np.mean([f[0] for f in feet])) < 0.04  # CoM over the feet


def test_joint_speed_never_exceeds_nao_no_load_speed(client):
    robot = NAO()
    world = build_world(client, robot, make_terrain("flat"), None, robot.stance_vector())
    target = robot.stance_vector().copy()
    target[10] = target[11] = -1.5  # swing both arms up as fast as possible
    peak = 0.0
    for _ in range(120):
        states = client.getJointStates(world.body, world.joint_ids)
        q = np.array([s[0] for s in states])
        qd = np.array([s[1] for s in states])
        robot.command(client, world.body, world.joint_ids, target, q, qd)
        client.stepSimulation()
        peak = max(peak, abs(client.getJointState(world.body, world.joint_ids[10])[1]))
    w0 = robot.joints[10].velocity
    assert 0.8 * w0 < peak <= w0 * 1.001


def test_settings_are_validated():
    with pytest.raises(ValueError, match="servo"):
        NAOSettings(servo="magic")
    with pytest.raises(ValueError, match="dt"):
        NAOSettings(dt=0.5)
    with pytest.raises(ValueError, match="position_gain_per_rad"):
        NAOSettings(position_gain_per_rad=float("nan"))


def test_model_is_picklable_and_its_cpg_config_uses_its_stance():
    robot = pickle.loads(pickle.dumps(NAO()))
    config = robot.cpg_config()
    assert config.stance == tuple(robot.stance[n] for n in cpg.JOINTS)
    assert robot.with_dt(1 / 500).dt == pytest.approx(1 / 500)


def test_flat_foot_reflex_cancels_hip_and_knee_deviation_at_the_ankle():
    robot = NAO()
    stance = robot.stance_vector()
    target = stance.copy()
    names = list(cpg.JOINTS)
    target[names.index("l_hip_pitch")] += -0.10  # thigh forward
    target[names.index("l_knee")] += 0.25  # knee bent
    target[names.index("l_ankle_pitch")] += 0.02  # the CPG's own ankle term stays on top
    out = robot.reflexes(None, target)
    assert out[names.index("l_ankle_pitch")] == pytest.approx(
        stance[names.index("l_ankle_pitch")] + 0.02 - 0.15
    )
    assert out[names.index("r_ankle_pitch")] == pytest.approx(stance[names.index("r_ankle_pitch")])
    np.testing.assert_array_equal(NAO(NAOSettings(foot_flat=False)).reflexes(None, target), target)


def test_stance_keeps_the_soles_parallel_to_the_torso_up_to_the_lean():
    from robots.nao import NAO_GAIT

    s = NAO().stance
    for side in "lr":
        total = s[f"{side}_hip_pitch"] + s[f"{side}_knee"] + s[f"{side}_ankle_pitch"]
        assert total == pytest.approx(NAO_GAIT["stance_lean"])


def test_the_default_gait_is_the_documented_model():
    from robots.nao import NAO_GAIT, _stance

    robot = NAO()
    assert NAOSettings().gait == "default" and robot.gait is NAO_GAIT
    assert robot.stance == _stance(NAO_GAIT)
    assert robot.cpg_config().pf_source == cpg.CPGConfig().pf_source
    with pytest.raises(ValueError, match="NAOSettings.gait 'magic' unknown"):
        NAOSettings(gait="magic")


def test_weight_shift_reflex_moves_the_pelvis_over_the_stance_leg_with_flat_soles():
    from robots.nao import NAO_STEPPING_GAIT

    robot = NAO(NAOSettings(gait="stepping"))
    names = list(cpg.JOINTS)
    stance = robot.stance_vector()
    target = stance.copy()
    target[names.index("l_knee")] += 0.2  # the CPG lifts the left leg
    target[names.index("r_knee")] -= 0.1
    out = robot.reflexes(None, target)
    shift = NAO_STEPPING_GAIT["weight_shift_gain"] * 0.15  # half the knees' difference
    for side in "lr":  # + on both hip rolls: the pelvis moves right, over the right foot
        hip, ankle = names.index(f"{side}_hip_roll"), names.index(f"{side}_ankle_roll")
        assert out[hip] == pytest.approx(stance[hip] + shift)
        assert out[ankle] == pytest.approx(stance[ankle] - shift)
    default = NAO().reflexes(None, target)  # the default model leaves the rolls to the CPG
    rolls = [names.index(n) for n in ("l_hip_roll", "r_hip_roll", "l_ankle_roll", "r_ankle_roll")]
    np.testing.assert_array_equal(default[rolls], target[rolls])


def test_stepping_gait_sets_its_pitch_phase_and_sole_spin_friction(client):
    from robots.nao import NAO_STEPPING_GAIT

    robot = NAO(NAOSettings(gait="stepping"))
    sources = robot.cpg_config().per_joint("pf_source")
    phase = NAO_STEPPING_GAIT["pitch_pf_phase_deg"]
    assert sources["l_hip_pitch"] == sources["r_ankle_pitch"] == phase
    assert sources["l_knee"] == "V"
    world = build_world(client, robot, make_terrain("flat"), None, robot.stance_vector())
    spin = [client.getDynamicsInfo(world.body, f)[7] for f in world.foot_ids]
    assert spin == pytest.approx([NAO_STEPPING_GAIT["foot_spinning_friction"]] * 2)
    default = build_world(client, NAO(), make_terrain("flat"), None, NAO().stance_vector())
    assert client.getDynamicsInfo(default.body, default.foot_ids[0])[7] == 0.0


def test_balanced_gait_runs_the_balance_reflexes():
    from robots.compliant.gait import BalanceReflexes, ReflexConfig
    from robots.nao import NAO_BALANCED_GAIT

    robot = NAO(NAOSettings(gait="balanced"))
    names = list(cpg.JOINTS)
    stance = robot.stance_vector()
    target = stance.copy()
    target[names.index("l_knee")] += 0.1
    # the right foot alone carries the weight and the CoM drifts left: the left (swing) hip rolls
    sensors = cpg.Sensors(com_x=0.0, com_y=0.02, right_contact=10.0, left_contact=0.0)
    reflex = BalanceReflexes(
        ReflexConfig(**NAO_BALANCED_GAIT["reflex"]), robot.dt * 2, stance
    )  # 2 physics steps per 10 ms command at dt 1/240
    expected = robot._flat_foot(reflex(sensors, target))
    robot.prepare(None, None, None)
    np.testing.assert_allclose(robot.reflexes(sensors, target), expected)
    hip = names.index("l_hip_roll")
    assert robot.reflexes(sensors, target)[hip] != pytest.approx(target[hip])
    # the default model has no balance reflexes: only the flat-foot reflex touches the targets
    np.testing.assert_allclose(NAO().reflexes(sensors, target), NAO()._flat_foot(target))
