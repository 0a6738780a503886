"""Tests of the compliant Atlas-sized humanoid (robots/compliant/__init__.py, robots/compliant/model.py)."""

import math
from dataclasses import replace

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from robots.base import JOINT_ORDER
from robots.compliant import CompliantHumanoid, ImpedanceConfig
from robots.compliant import model as compliant_model


@pytest.fixture(scope="module")
def robot():
    return CompliantHumanoid()


@pytest.fixture()
def client():
    c = BulletClient(pybullet.DIRECT)
    c.setGravity(0, 0, -9.81)
    yield c
    c.disconnect()


def test_documented_mass_and_height(robot):
    assert robot.mass_kg == pytest.approx(150.0)
    assert robot.height_m == pytest.approx(1.83)
    assert robot.joint_names == JOINT_ORDER


def test_loaded_body_has_the_documented_mass_and_height(robot, client):
    body = robot.load(client, (0, 0, 3), (0, 0, 0, 1))
    n = client.getNumJoints(body)
    mass = sum(client.getDynamicsInfo(body, i)[0] for i in range(-1, n))
    assert mass == pytest.approx(150.0, rel=1e-6)
    assert tuple(client.getJointInfo(body, i)[1].decode() for i in range(n)) == JOINT_ORDER
    low = min(client.getAABB(body, i)[0][2] for i in range(-1, n))
    high = max(client.getAABB(body, i)[1][2] for i in range(-1, n))
    # AABBs carry a small collision margin on each side
    assert high - low == pytest.approx(1.83, abs=0.02)


def test_link_inertias_are_physical():
    links, _ = compliant_model.body_table()
    for link in links:
        eig = np.linalg.eigvalsh(link.inertial()[1])
        assert np.all(eig > 0), link.name
        a, b, c = sorted(eig)
        assert a + b >= c * (1 - 1e-9), link.name  # triangle inequality of principal moments


def test_impedance_law_is_a_saturated_pd(robot):
    q = np.zeros(12)
    qd = np.zeros(12)
    target = np.full(12, 0.01)
    tau = robot.impedance_torques(target, q, qd)
    assert tau[0] == pytest.approx(robot.impedance.kp * 0.01)
    assert tau[10] == pytest.approx(robot.impedance.kp * robot.impedance.arm_gain_scale * 0.01)
    tau = robot.impedance_torques(q, q, np.full(12, 1.0))
    assert tau[1] == pytest.approx(-robot.impedance.kd)
    huge = robot.impedance_torques(np.full(12, 10.0), q, qd)
    assert np.allclose(huge, [j.effort for j in robot.joints])


def test_energy_equivalent_motors_need_30_amps_at_the_effort_limit(robot):
    for j in robot.joints:
        assert j.motor.current_a(j.effort) == pytest.approx(30.0, rel=0.05)


@pytest.mark.parametrize(
    "field,value", [("kp", 0.0), ("kd", -1.0), ("dt", 0.05), ("armature_kgm2", float("nan"))]
)
def test_bad_impedance_settings_raise(field, value):
    with pytest.raises(ValueError, match=field):
        ImpedanceConfig(**{field: value})


def test_bad_gravity_compensation_lists_the_choices():
    with pytest.raises(ValueError, match="none"):
        ImpedanceConfig(gravity_compensation="full")


# -- through the trial ---------------------------------------------------------------------------
from robots import (  # noqa: E402
    TrialSpec,
    registry,  # noqa: E402
    run_trial,
)
from robots.terrain import make_terrain  # noqa: E402
from robots.world import build_world  # noqa: E402


def _spec(**kw):
    base = dict(
        robot="compliant",
        space="report",
        params=(0.0, 0.0, 0.0, 0.0),
        duration_s=5.0,
        target_m=3.0,
        lane_m=1.0,
    )
    base.update(kw)
    return TrialSpec(**base)


def test_stands_five_seconds_at_zero_cpg_modulation():
    res = run_trial(_spec())
    assert not res.fell, res.fall_reason
    assert res.survival_s == pytest.approx(5.0)
    assert abs(res.distance_m) < 0.2 and abs(res.lateral_m) < 0.1


def test_a_robot_too_soft_to_hold_its_crouch_is_detected_as_fallen(monkeypatch):
    soft = CompliantHumanoid(ImpedanceConfig(kp=300.0, kd=10.0))
    monkeypatch.setitem(registry.ROBOTS, "compliant", lambda: soft)
    res = run_trial(_spec(duration_s=5.0))
    assert res.fell and res.fall_reason
    assert res.survival_s < 5.0


def _stand_and_push(robot, force_n, seconds_before=1.5, push_s=0.5, seconds_after=2.5):
    """Stand at the stance targets, push the torso forward; joint deviation history (rad)."""
    c = BulletClient(pybullet.DIRECT)
    try:
        world = build_world(c, robot, make_terrain("flat"), None, robot.stance_vector())
        ids, body, stance = world.joint_ids, world.body, robot.stance_vector()
        n_before, n_push = int(seconds_before / robot.dt), int(push_s / robot.dt)
        n_total = n_before + n_push + int(seconds_after / robot.dt)
        deviation, heights = [], []
        for k in range(n_total):
            states = c.getJointStates(body, ids)
            q = np.array([s[0] for s in states])
            robot.command(c, body, ids, stance, q, np.array([s[1] for s in states]))
            if n_before <= k < n_before + n_push:
                c.applyExternalForce(
                    body, -1, (force_n, 0.0, 0.0), (0.0, 0.0, 0.4), pybullet.LINK_FRAME
                )
            c.stepSimulation()
            deviation.append(q)
            heights.append(c.getBasePositionAndOrientation(body)[0][2])
        return np.array(deviation), np.array(heights), n_before, n_push
    finally:
        c.disconnect()


def test_a_50_newton_push_deflects_the_joints_and_the_robot_recovers(robot):
    q, heights, n_before, n_push = _stand_and_push(robot, 50.0)
    before = q[n_before - 1]
    deflection = np.abs(q[n_before : n_before + n_push + 250] - before).max()
    assert deflection > math.radians(0.2)  # compliant: it visibly gives
    assert np.abs(q[-1] - before).max() < math.radians(0.5)  # and returns to its posture
    assert heights.min() > 0.9 * heights[0]  # without falling


def test_stance_gravity_feed_forward_removes_the_static_sag():
    def sag(gravity):
        robot = CompliantHumanoid(ImpedanceConfig(gravity_compensation=gravity))
        q, _, n_before, _ = _stand_and_push(
            robot, 0.0, seconds_before=1.0, push_s=0.0, seconds_after=0.0
        )
        return np.abs(q[n_before - 1] - robot.stance_vector()).max()

    plain, compensated = sag("none"), sag("stance")
    assert plain > math.radians(0.2)
    assert compensated < 0.2 * plain


def test_with_dt_keeps_the_settings_and_changes_the_step(robot):
    fine = robot.with_dt(1.0 / 1000.0)
    assert fine.dt == pytest.approx(1e-3) and fine.impedance.kp == robot.impedance.kp
    assert fine.reflex == robot.reflex and robot.dt == pytest.approx(1.0 / 500.0)


def test_a_walking_trial_is_deterministic():
    spec = _spec(params=(0.6, 0.5, 0.4, 0.3), duration_s=2.0)
    first, second = run_trial(spec), run_trial(spec)
    assert first.survival_s == second.survival_s
    assert first.distance_m == second.distance_m and first.energy_J == second.energy_J


# -- the robot-side reflexes (pure functions of cpg.Sensors) ------------------------------------
from cpg.sensors import Sensors  # noqa: E402
from robots.compliant.gait import BalanceReflexes, ReflexConfig  # noqa: E402

_I = {n: i for i, n in enumerate(JOINT_ORDER)}


def _reflexes(**kw):
    robot = CompliantHumanoid()
    reflex = BalanceReflexes(
        ReflexConfig(modulation_ramp_s=0.0, **kw), robot.dt, robot.stance_vector()
    )
    return reflex, robot.stance_vector()


def _upright(torso_pitch=0.025, left_contact=1.0, right_contact=1.0) -> Sensors:
    """The sensors of the robot with its CoM over its feet, upright but for ``torso_pitch``."""
    return Sensors(
        com_x=0.0,
        com_y=0.0,
        torso_pitch=torso_pitch,
        torso_roll=0.0,
        left_contact=left_contact,
        right_contact=right_contact,
    )


def test_sole_levelling_keeps_the_feet_parallel_to_the_pelvis():
    reflex, stance = _reflexes()
    target = stance.copy()
    target[_I["l_hip_roll"]] += 0.05
    target[_I["r_hip_roll"]] -= 0.03
    out = reflex(
        _upright(),
        target,
    )
    for side in "lr":
        hip, ankle = _I[f"{side}_hip_roll"], _I[f"{side}_ankle_roll"]
        assert out[ankle] - stance[ankle] == pytest.approx(-(out[hip] - stance[hip]))


def test_a_loaded_knee_does_not_lift_and_an_unloaded_one_does():
    reflex, stance = _reflexes(knee_gate_share=0.6)
    target = stance.copy()
    target[_I["l_knee"]] += 0.2
    target[_I["r_knee"]] += 0.2
    # single support on the right foot with the CoM right over it: the left leg is free
    out = reflex(
        _upright(left_contact=0.0),
        target,
    )
    assert out[_I["l_knee"]] == pytest.approx(stance[_I["l_knee"]] + 0.2)
    assert out[_I["r_knee"]] == pytest.approx(stance[_I["r_knee"]])


def test_torso_leaning_forward_extends_both_hips():
    reflex, stance = _reflexes()
    out = reflex(
        _upright(torso_pitch=0.125),
        stance.copy(),
    )
    gain, target = ReflexConfig().torso_hip_gain, ReflexConfig().target_torso_pitch
    for side in "lr":
        assert out[_I[f"{side}_hip_pitch"]] - stance[_I[f"{side}_hip_pitch"]] == pytest.approx(
            gain * (0.125 - target)
        )


def test_a_walk_turned_left_steps_further_with_the_left_swing_leg():
    from dataclasses import replace

    reflex, stance = _reflexes()
    turned = replace(_upright(left_contact=0.0), heading=0.1, lateral=0.0)  # left leg swings
    out = reflex(turned, stance.copy())
    straight, _ = _reflexes()
    ref = straight(replace(turned, heading=0.0), stance.copy())
    gain = ReflexConfig().heading_gain
    # hip flexion is negative on this robot: the left swing thigh swings further forward
    assert out[_I["l_hip_pitch"]] - ref[_I["l_hip_pitch"]] == pytest.approx(-gain * 0.1)
    assert out[_I["r_hip_pitch"]] == pytest.approx(ref[_I["r_hip_pitch"]])  # loaded: unchanged


def test_a_walk_left_of_its_line_aims_right_of_its_start_direction():
    from dataclasses import replace

    reflex, stance = _reflexes()
    drifted = replace(_upright(left_contact=0.0), heading=0.0, lateral=0.2)
    out = reflex(drifted, stance.copy())
    straight, _ = _reflexes()
    ref = straight(replace(drifted, lateral=0.0), stance.copy())
    c = ReflexConfig()
    expected = -c.heading_gain * c.lane_gain * 0.2  # heading error = 0 - (-lane_gain * 0.2)
    assert out[_I["l_hip_pitch"]] - ref[_I["l_hip_pitch"]] == pytest.approx(expected)
    off, _ = _reflexes(heading_gain=0.0)
    assert off(drifted, stance.copy())[_I["l_hip_pitch"]] == pytest.approx(ref[_I["l_hip_pitch"]])


@pytest.mark.parametrize(
    "field,value",
    [
        ("torso_hip_gain", -1.0),
        ("heading_gain", -0.5),
        ("lane_gain", float("nan")),
        ("knee_gate_share", 1.5),
        ("modulation_ramp_s", float("inf")),
        ("ground_pitch_filter_s", -1.0),
    ],
)
def test_bad_reflex_settings_raise(field, value):
    with pytest.raises(ValueError, match=field):
        ReflexConfig(**{field: value})


@pytest.mark.parametrize(
    "field,value", [("sigma_s", 0.0), ("amp_knee", -0.1), ("sway_entrainment_gain", float("nan"))]
)
def test_bad_gait_constants_raise_naming_the_field(field, value):
    from robots.compliant.gait import GaitConstants

    with pytest.raises(ValueError, match=f"GaitConstants.{field}=.*: expected a finite number"):
        GaitConstants(**{field: value})


def test_the_gait_constants_reach_the_cpg_and_survive_a_new_dt():
    from dataclasses import replace

    from robots.compliant.gait import GaitConstants

    gait = replace(GaitConstants(), sigma_s=5.0, amp_knee=0.4)
    robot = CompliantHumanoid(gait=gait).with_dt(1.0 / 1000.0)
    config = robot.cpg_config()
    assert robot.gait == gait and config.sigma_s == 5.0
    from cpg.config import JOINTS

    assert config.amplitude[JOINTS.index("l_knee")] == 0.4


# Two uniform random REPORT_SPACE draws, rows 153 and 199 (0-based) of
# np.random.default_rng(11).random((200, 4)), under the design before the steering reflex: the only
# one of the 200 that walked 3 m and stayed up for the whole 20 s, and one that crosses the 3 m line
# in a forward runaway and falls seconds later (both still do with steering).
WALKER = (0.16817794095601424, 0.09467207905932151, 0.26307656905915433, 0.17081585541086208)
RUNAWAY = (0.08168411114278984, 0.2294018059476608, 0.44786525138362554, 0.4517414220133963)


def test_the_compliant_walker_walks_3_m_and_stays_up_for_the_whole_trial():
    res = run_trial(_spec(params=WALKER, duration_s=20.0, settle_s=20.0))
    assert res.success and not res.fell, (res.failure_reason, res.fall_reason)
    assert res.survival_s == pytest.approx(20.0) and res.distance_m > 3.0
    assert abs(res.lateral_m) < 1.0 and res.energy_J > 0


def test_a_runaway_across_the_line_passes_a_short_settle_but_not_the_whole_trial():
    short_settle = run_trial(_spec(params=RUNAWAY, duration_s=20.0, settle_s=1.0))
    assert short_settle.success
    whole = run_trial(_spec(params=RUNAWAY, duration_s=20.0, settle_s=20.0))
    assert whole.time_to_target_s == pytest.approx(short_settle.time_to_target_s)
    assert not whole.success and whole.fell and whole.failure_reason == "fell"
    assert whole.survival_s > whole.time_to_target_s + 1.0


# Two learned gaits (REPORT_SPACE unit points, region-phase successes of a seed-0 flagship run
# before the steering reflex, rounded to 4 digits) that walk their 20 s trial: without steering
# one falls at 31 s and the other leaves the lane at 46 s of a 60 s walk; with it (the defaults)
# both walk the 60 s in the lane.
LEARNED = ((0.1244, 0.128, 0.2446, 0.5024), (0.1206, 0.1274, 0.2187, 0.47))


@pytest.mark.slow
@pytest.mark.parametrize("params", LEARNED)
def test_steering_keeps_a_learned_gait_walking_for_60_s(params):
    from dataclasses import replace

    spec = _spec(params=params, duration_s=60.0, settle_s=60.0)
    steered = run_trial(spec)
    assert steered.success and abs(steered.lateral_m) < 0.5, steered.failure_reason
    unsteered = run_trial(spec, CompliantHumanoid(reflex=replace(ReflexConfig(), heading_gain=0.0)))
    assert not unsteered.success and unsteered.failure_reason in ("fell", "left_lane")


def test_the_damped_robot_differs_from_the_default_in_its_joint_damping_only():
    from robots.compliant import DAMPED_KD
    from robots.registry import make_robot

    default, damped = make_robot("compliant"), make_robot("compliant_damped")
    assert damped.impedance == replace(default.impedance, kd=DAMPED_KD) != default.impedance
    assert (damped.reflex, damped.gait, damped.task) == (default.reflex, default.gait, default.task)
    assert damped.with_dt(1e-3).impedance.kd == DAMPED_KD


# The validated recommendation of `python -m studies.atlas` (seed 0, version 0.3.6): on the
# default robot it falls on ground tilted 2 deg downhill (at 7.49 s), on the damped robot it walks.
RECOMMENDATION_0_3_6 = (
    0.15543001631225667,
    0.10038008692648281,
    0.15579047343577077,
    0.9993496846039844,
)


def test_the_damped_robot_walks_a_learned_gait_downhill_that_the_default_robot_falls_on():
    downhill = make_terrain("down2")
    spec = _spec(params=RECOMMENDATION_0_3_6, terrain=downhill, duration_s=20.0, settle_s=20.0)
    default = run_trial(spec)
    assert default.fell and default.survival_s < 10.0
    damped = run_trial(replace(spec, robot="compliant_damped"))
    assert damped.success and damped.survival_s == 20.0


def _single_support_on_left(sole_pitch: float, stance) -> Sensors:
    """The sensors of the robot standing on its left foot alone, that sole pitched toes up by
    ``sole_pitch`` (the ground's pitch under it: the left ankle bent by it from the stance)."""
    angles = np.array(stance, dtype=float)
    angles[_I["l_ankle_pitch"]] -= sole_pitch
    return replace(_upright(torso_pitch=0.0, right_contact=0.0), joint_angles=angles)


def test_ground_pitch_tracking_tilts_both_ankles_by_the_slope_read_in_single_support():
    reflex, stance = _reflexes(ground_pitch_filter_s=0.5)
    reflex.start_on(0.01)
    for _ in range(3000):  # 6 s of single support (at the physics step) on a 0.05 rad uphill
        out = reflex(_single_support_on_left(0.05, stance), stance.copy())
    assert reflex.ground_pitch == pytest.approx(0.05, abs=1e-6)
    for side in "lr":
        ankle = _I[f"{side}_ankle_pitch"]
        assert out[ankle] == pytest.approx(stance[ankle] - 0.05, abs=1e-6)  # toes up


def test_ground_pitch_tracking_ignores_double_support_and_is_bounded():
    reflex, stance = _reflexes(ground_pitch_filter_s=0.5)
    reflex.start_on(0.03)
    both = replace(_single_support_on_left(0.1, stance), right_contact=1.0)
    for _ in range(100):
        reflex(both, stance.copy())
    assert reflex.ground_pitch == 0.03  # a sole in double support may be on its heel or toe
    for _ in range(2000):
        reflex(_single_support_on_left(0.5, stance), stance.copy())
    assert reflex.ground_pitch == pytest.approx(BalanceReflexes._MAX_GROUND_PITCH)


def test_ground_pitch_tracking_reads_only_a_stance_sole_that_lies_flat():
    from robots.compliant.gait import FLAT_SOLE_SPAN

    reflex, stance = _reflexes(ground_pitch_filter_s=0.5)
    reflex.start_on(0.0)
    on_edge = replace(_single_support_on_left(0.1, stance), left_sole_span=0.0)
    for _ in range(200):  # rocked onto its heel: the sole's pitch is not the ground's
        out = reflex(on_edge, stance.copy())
    assert reflex.ground_pitch == 0.0
    assert out[_I["l_ankle_pitch"]] == pytest.approx(stance[_I["l_ankle_pitch"]])
    half = replace(on_edge, left_sole_span=FLAT_SOLE_SPAN)
    reflex(half, stance.copy())
    assert reflex.ground_pitch == 0.0  # more than the share is needed
    flat = replace(on_edge, left_sole_span=1.0, right_sole_span=0.0)  # the right foot is off
    reflex(flat, stance.copy())
    assert reflex.ground_pitch > 0.0
    unmeasured = _reflexes(ground_pitch_filter_s=0.5)[0]
    unmeasured(_single_support_on_left(0.1, stance), stance.copy())  # no span: read as flat
    assert unmeasured.ground_pitch > 0.0


def test_a_standing_ground_robot_senses_both_soles_flat_and_the_default_robot_does_not_ask(client):
    from robots.registry import make_robot
    from robots.sensing import sense

    for name, expected in (("compliant_ground", (1.0, 1.0)), ("compliant", (None, None))):
        robot = make_robot(name)
        world = build_world(client, robot, make_terrain("flat"), None, robot.stance_vector())
        for _ in range(100):  # let it settle onto its soles
            client.stepSimulation()
        q = np.array([s[0] for s in client.getJointStates(world.body, world.joint_ids)])
        quat = client.getBasePositionAndOrientation(world.body)[1]
        sensors = sense(world, q, quat)
        assert (sensors.left_sole_span, sensors.right_sole_span) == expected
        client.resetSimulation()


def test_without_ground_pitch_tracking_the_ankles_keep_their_stance_on_a_slope():
    reflex, stance = _reflexes()
    reflex.start_on(0.05)
    out = reflex(_single_support_on_left(0.05, stance), stance.copy())
    assert out[_I["l_ankle_pitch"]] == pytest.approx(stance[_I["l_ankle_pitch"]])


def test_the_ground_robot_is_the_damped_robot_with_ground_pitch_tracking():
    from robots.compliant.gait import GROUND_PITCH_FILTER_S
    from robots.registry import make_robot

    damped, ground = make_robot("compliant_damped"), make_robot("compliant_ground")
    assert ground.reflex == replace(damped.reflex, ground_pitch_filter_s=GROUND_PITCH_FILTER_S)
    assert (ground.impedance, ground.gait, ground.task) == (
        damped.impedance,
        damped.gait,
        damped.task,
    )


def test_on_a_3_degree_uphill_the_ground_robot_stands_where_the_default_robot_falls():
    # the default robot's ankles return to their flat-ground stance: it topples backwards
    uphill = make_terrain("up3")
    spec = _spec(terrain=uphill, duration_s=4.0)
    default = run_trial(spec)
    assert default.fell and default.distance_m < -0.5
    ground = run_trial(replace(spec, robot="compliant_ground"))
    assert not ground.fell and abs(ground.distance_m) < 0.1


def test_ground_pitch_tracking_starts_within_its_bound_and_needs_the_joint_angles():
    reflex, stance = _reflexes(ground_pitch_filter_s=0.5)
    reflex.start_on(0.5)  # a start slope beyond the bound: the bound from the start
    assert reflex.ground_pitch == BalanceReflexes._MAX_GROUND_PITCH
    reflex.start_on(0.03)
    out = reflex(_upright(right_contact=0.0), stance.copy())  # single support, no joint angles
    assert reflex.ground_pitch == 0.03  # not updated (nothing to read the sole from) ...
    ankle = _I["l_ankle_pitch"]
    assert out[ankle] == pytest.approx(stance[ankle] - 0.03)  # ... and still applied
    blind = replace(_single_support_on_left(0.05, stance), com_x=None, com_y=None)
    out = reflex(blind, stance.copy())  # no CoM: the other reflexes are off, the tilt is not
    assert out[ankle] == pytest.approx(stance[ankle] - reflex.ground_pitch)
    assert reflex.ground_pitch > 0.03


def test_the_world_tells_the_robot_its_start_slope_after_prepare(client):
    calls = []

    class Recording(CompliantHumanoid):
        def prepare(self, client, body, joint_ids):  # the signature robots have had all along
            calls.append("prepare")
            super().prepare(client, body, joint_ids)

        def start_on(self, ground_pitch_rad):
            calls.append(round(ground_pitch_rad, 9))
            super().start_on(ground_pitch_rad)

    robot = Recording(reflex=ReflexConfig(ground_pitch_filter_s=1.0))
    build_world(client, robot, make_terrain("up3"), None, robot.stance_vector())
    assert calls == ["prepare", round(math.radians(3.0), 9)]
    assert robot._reflexes.ground_pitch == pytest.approx(math.radians(3.0))


@pytest.mark.parametrize("name", ["compliant", "compliant_damped", "compliant_ground"])
def test_a_registered_variant_carries_its_registry_name_through_a_step_change(name):
    from robots.registry import make_robot

    robot = make_robot(name)
    assert robot.name == robot.with_dt(1e-3).name == name
    assert name in repr(robot)


def test_a_variant_name_must_be_a_non_empty_string():
    with pytest.raises(ValueError, match="name must be a non-empty string, got ''"):
        CompliantHumanoid(name="")


@pytest.mark.parametrize("length", [0.0, -0.1, float("nan")])
def test_a_declared_sole_length_must_be_positive(length):
    robot = CompliantHumanoid()
    robot.sole_length_m = length
    with pytest.raises(ValueError, match="CompliantHumanoid.sole_length_m"):
        robot.validate()
