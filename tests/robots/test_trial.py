import json
import math
import pickle

import numpy as np
import pytest

import robots.registry as registry
from robots import Perturbations, TrialResult, TrialSpec, run_trial
from robots.nao import NAO
from robots.sensing import ground_contacts, torso_fall
from robots.terrain import make_terrain
from robots.world import build_world
from tests.robots.trial_helpers import RESULT_KEYS, compliant_spec

SHORT = dict(duration_s=0.6, startup_ramp_s=0.5)
VOLATILE = ("wall_s", "steps_per_s", "cpu_s")


def _stable(result: TrialResult) -> dict:
    d = result.to_dict()
    for k in VOLATILE:
        d.pop(k)
    return d


# ---------------------------------------------------------------------------------- the spec
@pytest.mark.parametrize(
    "params,match",
    [
        ((0.5, 0.5), "3 values"),
        ((0.5, 0.5, 1.2), r"params\[2\] = 1.2 is outside"),
        ((0.5, -0.1, 0.5), r"params\[1\]"),
        ((0.5, float("nan"), 0.5), "nan"),
        ("abc", "sequence"),
    ],
)
def test_bad_params_are_refused_with_the_value(params, match):
    with pytest.raises(ValueError, match=match):
        TrialSpec(params=params)


def test_report_space_takes_four_params():
    assert TrialSpec(space="report", params=(0.1, 0.2, 0.3, 0.4)).params == (0.1, 0.2, 0.3, 0.4)
    with pytest.raises(ValueError, match="4 values"):
        TrialSpec(space="report", params=(0.1, 0.2, 0.3))


@pytest.mark.parametrize(
    "field,value,match",
    [
        (
            "robot",
            "asimo",
            r"valid robots: \['compliant', 'compliant_damped', 'compliant_ground', 'nao'\]",
        ),
        ("terrain", "moon", "valid"),
        ("space", "bogus", r"valid spaces: \['paper', 'report'\]"),
        ("duration_s", 0.0, "duration_s"),
        ("lane_m", float("inf"), "lane_m"),
        ("seed", -1, "seed"),
        ("friction", -0.5, "friction"),
        ("dt", 0.1, "dt"),
        ("robust", "yes", "Perturbations"),
    ],
)
def test_bad_spec_fields_name_the_value_and_the_choices(field, value, match):
    with pytest.raises(ValueError, match=match):
        TrialSpec(**{field: value})


def test_perturbations_are_validated_and_counted():
    assert Perturbations().count() == 2 + 2 + 2 + 1 + 1 + 1
    assert (
        Perturbations(
            n_jitter=0,
            dts=(),
            friction_scales=(),
            init_noise_rad=0.0,
            push_mps=0.0,
            walk_factor=None,
        ).count()
        == 0
    )
    with pytest.raises(ValueError, match="n_jitter"):
        Perturbations(n_jitter=-1)
    with pytest.raises(ValueError, match="dts"):
        Perturbations(dts=(0.0,))
    with pytest.raises(ValueError, match="push_at must be a fraction"):
        Perturbations(push_at=1.5)
    with pytest.raises(ValueError, match="walk_factor"):
        Perturbations(walk_factor=-3.0)
    with pytest.raises(ValueError, match="stop_at_failure"):
        Perturbations(stop_at_failure="yes")
    assert Perturbations(slopes_deg=(2.0, -2.0)).count() == Perturbations().count() + 2
    with pytest.raises(ValueError, match=r"slopes_deg\[0\]=30"):
        Perturbations(slopes_deg=(30.0,))
    for bad in ("2", 2.0, None, b"2"):  # one line naming the field, not a tuple of characters
        with pytest.raises(ValueError, match=r"Perturbations.slopes_deg=.*expected a tuple"):
            Perturbations(slopes_deg=bad)
    with pytest.raises(ValueError, match=r"Perturbations.dts=.*expected a tuple"):
        Perturbations(dts=0.001)
    assert Perturbations(friction_scales=[0.9]).friction_scales == (0.9,)


# ----------------------------------------------------------------------------------- results
def test_trial_result_is_json_able_and_deterministic():
    spec = TrialSpec(params=(0.4, 0.3, 0.6), **SHORT)
    a, b = run_trial(spec), run_trial(spec)
    assert _stable(a) == _stable(b)
    d = json.loads(json.dumps(a.to_dict()))
    for key in (*RESULT_KEYS, "lateral_m", "heading_rad", "kinetic_J"):
        assert key in d
    assert a.energy_J > 0 and a.kinetic_J >= 0 and a.efficiency >= 0
    assert a.steps == round(0.6 / a.dt)
    assert not a.success and a.failure_reason == "short"


def test_spec_result_and_function_are_picklable():
    spec = TrialSpec(params=(0.4, 0.3, 0.6), robust=Perturbations(), **SHORT)
    assert pickle.loads(pickle.dumps(spec)) == spec
    assert pickle.loads(pickle.dumps(run_trial)) is run_trial


def test_a_trial_in_a_joblib_worker_matches_the_local_one():
    joblib = pytest.importorskip("joblib")
    spec = TrialSpec(params=(0.2, 0.7, 0.5), duration_s=0.3, startup_ramp_s=0.2)
    remote = joblib.Parallel(n_jobs=2, backend="loky")(
        joblib.delayed(run_trial)(s) for s in [spec, spec]
    )
    assert _stable(remote[0]) == _stable(run_trial(spec)) == _stable(remote[1])


# ------------------------------------------------------------------------------------- falls
def test_a_violent_gait_falls_and_says_why():
    res = run_trial(TrialSpec(params=(1.0, 1.0, 0.2), duration_s=6.0, startup_ramp_s=0.0))
    assert res.fell and not res.success
    assert res.fall_reason in ("tilt", "torso_height") or res.fall_reason.startswith("contact:")
    assert res.failure_reason == "fell"
    assert res.survival_s < 6.0


@pytest.mark.parametrize("terrain", ["flat", "up10"])
def test_tilt_and_height_checks(terrain):
    robot, t = NAO(), make_terrain(terrain)
    limit = (robot.torso_fall_height_m, math.cos(robot.max_tilt_rad))
    upright = (0.0, 0.0, 0.0, 1.0)
    ground = t.height(1.0)
    assert torso_fall(t, (1.0, 0.0, ground + 0.39), upright, *limit) == ""
    assert torso_fall(t, (1.0, 0.0, ground + 0.1), upright, *limit) == "torso_height"
    a = robot.max_tilt_rad + 0.05
    for axis in ((0.0, 1.0, 0.0), (1.0, 0.0, 0.0)):  # pitched, rolled
        tilted = tuple(v * math.sin(a / 2) for v in axis) + (math.cos(a / 2),)
        assert torso_fall(t, (1.0, 0.0, ground + 0.39), tilted, *limit) == "tilt"
    a = robot.max_tilt_rad - 0.05
    assert (
        torso_fall(
            t, (1.0, 0.0, ground + 0.39), (0.0, math.sin(a / 2), 0.0, math.cos(a / 2)), *limit
        )
        == ""
    )


def test_a_torso_on_the_ground_is_a_non_foot_contact(client):
    robot = NAO()
    world = build_world(client, robot, make_terrain("flat"), None, robot.stance_vector())
    lying = client.getQuaternionFromEuler([0.0, math.pi / 2, 0.0])
    client.resetBasePositionAndOrientation(world.body, [0.0, 0.0, 0.06], lying)
    for _ in range(30):
        client.stepSimulation()
    links = {link for link, _ in ground_contacts(world)}
    assert links - set(world.foot_ids), "lying robot should touch the ground with non-foot links"


class _Exploding(NAO):
    """Launches the body at 1 km/s, as a blown-up solver would: 'unstable', never a success."""

    def command(self, client, body, joint_ids, q_target, q, qd):
        torques = super().command(client, body, joint_ids, q_target, q, qd)
        client.resetBaseVelocity(body, [1000.0, 0.0, 0.0])
        return torques


class _ConstantTorque(NAO):
    """Reports a constant 1 Nm on every joint: E_e = Σ R_i/(k_t g)_i² · t exactly."""

    applied_torque_readback = False

    def command(self, client, body, joint_ids, q_target, q, qd):
        super().command(client, body, joint_ids, q_target, q, qd)
        return np.ones(12)


@pytest.fixture
def extra_robots(monkeypatch):
    monkeypatch.setitem(registry.ROBOTS, "exploding", _Exploding)
    monkeypatch.setitem(registry.ROBOTS, "constant", _ConstantTorque)


def test_numerical_instability_is_a_failure(extra_robots):
    res = run_trial(TrialSpec(robot="exploding", params=(0.5, 0.5, 0.5), **SHORT))
    assert not res.success and res.fell
    assert res.fall_reason == "unstable" and res.failure_reason == "unstable"


def test_energy_matches_a_hand_computed_case(extra_robots):
    res = run_trial(
        TrialSpec(robot="constant", params=(0.0, 0.0, 0.5), duration_s=0.5, startup_ramp_s=0.5)
    )
    assert not res.fell
    joints = NAO().joints
    power = sum(
        j.motor.resistance_ohm / (j.motor.torque_constant_nm_per_a * j.motor.gear_ratio) ** 2
        for j in joints
    )  # eq. (10) with I = 1 Nm / (k_t g)
    assert res.energy_J == pytest.approx(power * res.survival_s, rel=1e-9)  # eq. (11)
    v_a = res.distance_m / res.survival_s if res.distance_m > 0 else res.speed_mps
    assert res.kinetic_J == pytest.approx(0.5 * NAO().mass_kg * res.speed_mps**2)  # eq. (12)
    assert res.efficiency == pytest.approx(res.kinetic_J / res.energy_J)  # eq. (13)
    assert v_a == pytest.approx(res.speed_mps)


def test_leaving_the_lane_ends_the_trial():
    res = run_trial(TrialSpec(params=(0.4, 0.3, 0.6), duration_s=3.0, lane_m=0.002))
    assert not res.success
    assert res.failure_reason in ("left_lane", "fell")
    assert res.max_lateral_m > 0.002 or res.fell


def test_robust_trial_reports_every_variant():
    spec = TrialSpec(
        params=(0.4, 0.3, 0.6),
        robust=Perturbations(n_jitter=1, n_init_noise=1, dts=(1 / 500,), friction_scales=(0.7,)),
        **SHORT,
    )
    res = run_trial(spec)
    assert res.robust_total == res.simulations == 7
    assert [r["variant"] for r in res.robust_runs] == [
        "nominal",
        "friction x0.7",
        "jitter0",
        "noise0",
        "push 0.1 m/s",
        "dt=0.002",
        "walk x3",
    ]
    assert res.robust_passed == sum(r["success"] for r in res.robust_runs)
    assert res.robust_success is False  # none of these short runs reach 1.5 m
    json.dumps(res.to_dict())


def test_a_robust_trial_stops_at_the_first_failure_and_counts_its_simulations():
    spec = TrialSpec(params=(0.4, 0.3, 0.6), robust=Perturbations(stop_at_failure=True), **SHORT)
    res = run_trial(spec)  # the nominal run falls short of 1.5 m
    assert not res.success and res.robust_total == res.simulations == 1
    assert res.robust_success is False


def test_the_perturbed_runs_are_the_documented_set():
    from robots.trial import perturbed_specs

    spec = compliant_spec(params=(0.5,) * 4, duration_s=20.0, settle_s=20.0, seed=3)
    runs = dict(perturbed_specs(spec, Perturbations()))
    assert len(runs) == Perturbations().count()
    mu = spec.resolved_terrain().friction
    assert runs["friction x0.8"].friction == pytest.approx(0.8 * mu)
    assert runs["friction x1.2"].friction == pytest.approx(1.2 * mu)
    assert runs["jitter0"].params != spec.params != runs["jitter1"].params
    assert runs["noise0"].init_noise_rad == 0.01 and runs["noise0"].seed != runs["noise1"].seed
    assert runs["push 0.1 m/s"].push_mps == 0.1 and runs["push 0.1 m/s"].push_at_s == 5.0
    assert runs["dt=0.001"].dt == 0.001
    walk = runs["walk x3"]
    assert walk.duration_s == walk.settle_s == 60.0 and not walk.stop_at_target
    again = dict(perturbed_specs(spec, Perturbations()))
    assert again == runs  # seeded by the trial seed
    later = dict(perturbed_specs(spec, Perturbations(push_mps=-0.1, push_at=0.5)))
    assert later["push -0.1 m/s at 10 s"].push_at_s == 10.0
    heavier = dict(perturbed_specs(spec, Perturbations(torso_mass_scales=(1.1,))))
    assert heavier["torso mass x1.1"].torso_mass_scale == 1.1
    tilted = dict(perturbed_specs(spec, Perturbations(slopes_deg=(2.0,))))["slope +2 deg"]
    assert [s for _, s in tilted.resolved_terrain().segments] == [2.0]
    assert "slope +2 deg" not in runs


def test_a_pushed_trial_runs_past_the_target_until_it_has_recovered_from_the_push():
    from robots.trial import PUSH_RECOVERY_S, PUSH_S

    walker = dict(params=(0.0287, 0.1479, 0.9282), target_m=0.02, settle_s=0.2)
    plain = run_trial(TrialSpec(duration_s=3.0, **walker))
    assert plain.success and plain.survival_s < 1.0  # 2 cm, then 0.2 s: over in under 1 s
    pushed = run_trial(TrialSpec(duration_s=3.0, push_mps=0.02, push_at_s=1.0, **walker))
    assert pushed.success and pushed.survival_s == pytest.approx(3.0)  # capped by the trial
    longer = run_trial(TrialSpec(duration_s=20.0, push_mps=0.02, push_at_s=1.0, **walker))
    end = 1.0 + PUSH_S + PUSH_RECOVERY_S
    assert longer.success and longer.survival_s == pytest.approx(end, abs=0.01)


def test_a_torso_mass_scale_loads_a_heavier_torso_and_is_checked(client):
    robot = NAO()
    light = build_world(client, robot, make_terrain("flat"), None, robot.stance_vector())
    torso = client.getDynamicsInfo(light.body, -1)
    heavy = build_world(client, robot, make_terrain("flat"), None, robot.stance_vector(), 1.2)
    scaled = client.getDynamicsInfo(heavy.body, -1)
    assert scaled[0] == pytest.approx(1.2 * torso[0])
    assert scaled[2] == pytest.approx([1.2 * i for i in torso[2]])
    assert heavy.total_mass == pytest.approx(light.total_mass + 0.2 * torso[0])
    with pytest.raises(ValueError, match="torso_mass_scale"):
        TrialSpec(torso_mass_scale=0.0)
    walker = dict(params=(0.0287, 0.1479, 0.9282), duration_s=0.5)
    plain, same = (
        run_trial(TrialSpec(**walker)),
        run_trial(TrialSpec(torso_mass_scale=1.0, **walker)),
    )
    assert _stable(plain) == _stable(same)
    assert _stable(run_trial(TrialSpec(torso_mass_scale=1.3, **walker))) != _stable(plain)


def test_render_writes_a_filmstrip(tmp_path):
    path = tmp_path / "strip.png"
    run_trial(TrialSpec(params=(0.4, 0.3, 0.6), duration_s=0.5, render=str(path)))
    assert path.stat().st_size > 1000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_record_keeps_a_torso_trace():
    res = run_trial(TrialSpec(params=(0.4, 0.3, 0.6), record=True, **SHORT))
    assert set(res.trace) == {"t", "x", "y", "z", "roll", "pitch", "yaw"}
    assert len(res.trace["t"]) == res.steps
    assert res.trace["z"][0] == pytest.approx(0.398, abs=0.01)


@pytest.mark.parametrize("terrain", ["flat", "up10", "down10", "flat_to_up10", "down10_to_flat"])
def test_the_robot_spawns_on_its_soles_on_every_terrain(client, terrain):
    from robots.sensing import loaded_feet
    from robots.world import initial_posture

    robot, t = NAO(), make_terrain(terrain)
    world = build_world(client, robot, t, None, initial_posture(robot, t))
    z0 = client.getBasePositionAndOrientation(world.body)[0][2]
    target = initial_posture(robot, t)
    for _ in range(24):
        states = client.getJointStates(world.body, world.joint_ids)
        robot.command(
            client,
            world.body,
            world.joint_ids,
            target,
            np.array([s[0] for s in states]),
            np.array([s[1] for s in states]),
        )
        client.stepSimulation()
    assert loaded_feet(world, ground_contacts(world)) == (True, True)
    assert (
        abs(client.getBasePositionAndOrientation(world.body)[0][2] - z0) < 0.01
    )  # no drop, no ejection


CALLS = {"command": 0, "reflexes": 0}


def _counting_compliant():
    """The compliant robot with its command and reflex calls counted in CALLS."""
    from robots.compliant import CompliantHumanoid

    class Counting(CompliantHumanoid):
        def command(self, *args):
            CALLS["command"] += 1
            return super().command(*args)

        def reflexes(self, *args):
            CALLS["reflexes"] += 1
            return super().reflexes(*args)

    return Counting()


def test_a_joint_level_law_runs_every_physics_step_and_the_controller_every_10_ms(monkeypatch):
    monkeypatch.setitem(registry.ROBOTS, "counting", _counting_compliant)
    CALLS.update(command=0, reflexes=0)
    res = run_trial(compliant_spec(robot="counting", params=(0.5,) * 4, duration_s=0.2))
    assert res.steps == 100 and res.dt == pytest.approx(0.002)  # 500 Hz physics
    assert CALLS == {"command": 100, "reflexes": 20}


def test_a_robot_given_to_run_trial_must_be_the_specs_robot():
    from robots.compliant import CompliantHumanoid

    with pytest.raises(ValueError, match="robot 'compliant' does not match spec.robot 'nao'"):
        run_trial(TrialSpec(robot="nao"), CompliantHumanoid())
