"""CPGNetwork: API, determinism and the sensory neurons' effects."""

import dataclasses

import numpy as np
import pytest

from cpg import JOINTS, PAPER_SPACE, CPGConfig, CPGNetwork, Sensors

DT = 1.0 / 240.0
J = JOINTS.index


def run(config, sensors=Sensors(), seconds=5.0, dt=DT, settle=0.0):
    net = CPGNetwork(config)
    C = np.array([net.step(dt, sensors) for _ in range(int(round(seconds / dt)))])
    return C[int(round(settle / dt)) :]


def test_step_returns_a_fresh_array_of_twelve_targets():
    net = CPGNetwork(CPGConfig())
    a = net.step(DT)
    b = net.step(DT, Sensors())
    assert a.shape == (12,) and a.dtype == float and a is not b
    a[:] = 99.0
    assert not np.any(net.step(DT) == 99.0)
    assert net.time == pytest.approx(3 * DT)


def test_same_parameters_and_inputs_give_the_same_commands():
    config = PAPER_SPACE.to_config([0.3, 0.6, 0.8], CPGConfig())
    sensors = Sensors(joint_angles=np.full(12, 0.3), com_x=0.03, com_y=-0.01, torso_pitch=0.2)
    A, B = run(config, sensors), run(dataclasses.replace(config), sensors)
    assert np.array_equal(A, B)
    net = CPGNetwork(config)
    first = [net.step(DT, sensors) for _ in range(100)]
    net.reset()
    assert np.array_equal(first, [net.step(DT, sensors) for _ in range(100)])


def test_no_feedback_sensors_equal_open_loop():
    assert np.array_equal(run(CPGConfig(), Sensors(), 2.0), run(CPGConfig(), Sensors(), 2.0))
    net = CPGNetwork(CPGConfig())
    open_loop = [net.step(DT) for _ in range(200)]
    net.reset()
    fed = [net.step(DT, Sensors(joint_angles=np.zeros(12), com_x=0.0)) for _ in range(100)]
    fed += [net.step(DT) for _ in range(100)]  # feedback removed again -> buffers reset
    net.reset()
    again = [net.step(DT) for _ in range(200)]
    assert np.array_equal(open_loop, again)
    assert not np.array_equal(open_loop[:100], fed[:100])


def test_fall_forward_plantarflexes_and_fall_back_dorsiflexes_the_ankles():
    ankle = J("l_ankle_pitch")
    config = CPGConfig(fall_ankle_gain=1.0)
    free = run(config, seconds=10.0, settle=2.0)[:, ankle].mean()
    forward = run(config, Sensors(com_x=0.1), seconds=10.0, settle=2.0)[:, ankle].mean()
    back = run(config, Sensors(com_x=-0.1), seconds=10.0, settle=2.0)[:, ankle].mean()
    assert forward < free - 0.02 and back > free + 0.02
    off = run(CPGConfig(fall_ankle_gain=0.0), Sensors(com_x=0.1), 10.0, settle=2.0)[:, ankle].mean()
    assert off == pytest.approx(free, abs=1e-12)


def test_lateral_fall_shifts_the_pelvis_back_towards_the_support():
    config = CPGConfig(lateral_fall_gain=2.0)
    free = run(config, seconds=10.0, settle=2.0)
    falling_left = run(config, Sensors(com_y=0.1), seconds=10.0, settle=2.0)
    # pelvis moves towards the right leg: right roll up, left roll down ("towards this leg")
    for joint, direction in (("r_hip_roll", 1), ("r_ankle_roll", 1), ("l_hip_roll", -1)):
        shift = falling_left[:, J(joint)].mean() - free[:, J(joint)].mean()
        assert direction * shift > 0.01


def test_extensor_flexor_neurons_oppose_overflexion():
    config = CPGConfig(es_gain=1.0)
    stance = np.array(config.stance)
    free = run(config, Sensors(joint_angles=stance))
    overflexed = run(config, Sensors(joint_angles=stance + 1.0))
    overextended = run(config, Sensors(joint_angles=stance - 1.0))
    assert np.all(overflexed.mean(0) < free.mean(0) - 0.005)
    assert np.all(overextended.mean(0) > free.mean(0) + 0.005)


def test_anterior_extreme_latches_knee_extension_until_the_hip_returns():
    config = CPGConfig(as_gain=1.0, as_threshold=0.25, as_release=0.0)
    net = CPGNetwork(config)
    angles = np.zeros(12)
    knee = J("l_knee")

    def knee_after(hip_flexion, steps=120):
        angles[J("l_hip_pitch")] = hip_flexion
        return np.mean([net.step(DT, Sensors(joint_angles=angles))[knee] for _ in range(steps)])

    free = knee_after(0.0)
    triggered = knee_after(0.3)
    held = knee_after(0.1)  # below threshold but above release: still latched
    released = knee_after(-0.1)
    assert triggered < free - 0.05 and held < free - 0.05
    assert released > held + 0.05


def test_torso_pitch_moves_the_ankles_centre_of_oscillation():
    config = CPGConfig(
        ankle_pitch_kp=0.5, ankle_pitch_ki=1.0, target_torso_pitch=0.17, ankle_offset_max=0.2
    )
    net = CPGNetwork(config)
    for _ in range(240):
        net.step(DT, Sensors(torso_pitch=0.17 + 0.1))  # leaning forward past the target
    assert -0.2 <= net.ankle_offset < -0.05  # plantarflex to bring the torso back
    for _ in range(2400):
        net.step(DT, Sensors(torso_pitch=1.5))
    assert net.ankle_offset == pytest.approx(-0.2)  # clipped, no windup beyond the limit
    for _ in range(240 * 3):
        net.step(DT, Sensors(torso_pitch=0.17 - 0.3))
    assert net.ankle_offset > 0.0


@pytest.mark.parametrize("dt", [0.0, -1.0, float("nan"), 0.5, True, None, "0.01"])
def test_bad_dt_raises(dt):
    with pytest.raises(ValueError, match=r"dt=.*: expected a finite number in \(0, 0.1\]"):
        CPGNetwork(CPGConfig()).step(dt)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"joint_angles": np.zeros(11)}, "joint_angles"),
        ({"joint_angles": [np.nan] * 12}, "joint_angles"),
        ({"com_x": float("inf")}, "com_x"),
        ({"torso_pitch": "up"}, "torso_pitch"),
        ({"left_sole_span": float("nan")}, "left_sole_span must be finite"),
        ({"right_sole_span": "flat"}, "right_sole_span must be a number"),
    ],
)
def test_bad_sensor_values_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Sensors(**kwargs)


def test_reset_validates_the_initial_state():
    net = CPGNetwork(CPGConfig())
    with pytest.raises(ValueError, match="V0"):
        net.reset(V0=np.zeros(23))
    with pytest.raises(ValueError, match="CPGConfig"):
        CPGNetwork({"sigma_s": 1.0})


def test_network_integrates_the_single_neuron_scheme_of_eqs_7_8():
    from cpg.rg import simulate_single

    config = CPGConfig(wiring=(), sigma_s=3.0, E_s=0.1, i_inj=0.05)
    V0 = np.linspace(-1.0, 1.0, 24)
    net = CPGNetwork(config)
    net.reset(V0=V0, q0=np.zeros(24))
    dt = 1.0 / 1000.0
    trace = np.array([net.step(dt) is not None and net.V.copy() for _ in range(3000)])
    for n in (0, 7, 23):
        ref = simulate_single(3.0, 1.5, V0[n], 0.0, 3.0, dt, E_s=0.1, i_inj=0.05)
        assert np.allclose(trace[:, n], ref, atol=1e-9)


def test_substeps_make_large_control_steps_match_small_ones():
    def commands(max_substep):
        net = CPGNetwork(CPGConfig(max_substep=max_substep))
        return np.array([net.step(1 / 240) for _ in range(480)])

    reference = commands(1 / 4800)
    err_default = np.max(np.abs(commands(CPGConfig().max_substep) - reference))
    err_single = np.max(np.abs(commands(1 / 240) - reference))
    # first-order scheme: the error is mostly phase drift (< 1 % frequency), ~0.12 rad after 2 s
    assert err_default < 0.15
    assert err_default < 0.7 * err_single


def test_sensory_neurons_report_zero_when_not_measured():
    from cpg.sensory import FB, FF, FL, FR, N_SENSORY

    net = CPGNetwork(CPGConfig(lateral_fall_gain=1.0))
    net.step(DT, Sensors(com_x=0.2))
    s = net.outputs()["sensory"]
    assert s.shape == (N_SENSORY,)
    assert s[FF] > 0.99 and s[FB] < 0.01  # far ahead of the support: falling forward
    assert s[FL] == s[FR] == 0.0 and np.all(s[4:] == 0.0)  # com_y, joint angles not measured
    net.step(DT)
    assert np.all(net.outputs()["sensory"] == 0.0)


def test_zero_gains_give_zero_projections():
    from cpg.sensory import projection_matrices

    off = CPGConfig(fall_ankle_gain=0.0, fall_hip_gain=0.0, lateral_fall_gain=0.0, es_gain=0.0)
    assert all(not np.any(g) for g in projection_matrices(off))
    g_pf, g_mn = projection_matrices(CPGConfig())
    assert np.any(g_pf) and np.any(g_mn)


def test_state_round_trip_continues_exactly():
    import json

    config = CPGConfig(as_gain=1.0, ankle_pitch_kp=0.3, ankle_pitch_ki=1.0)
    rng = np.random.default_rng(3)
    readings = [
        Sensors(
            joint_angles=rng.uniform(-0.5, 0.5, 12),
            com_x=rng.uniform(-0.1, 0.1),
            torso_pitch=rng.uniform(-0.3, 0.3),
        )
        for _ in range(400)
    ]
    a = CPGNetwork(config)
    for r in readings[:200]:
        a.step(DT, r)
    b = CPGNetwork(config)
    b.load_state_dict(json.loads(json.dumps(a.state_dict())))
    assert b.state_dict() == a.state_dict()
    assert np.array_equal(
        [a.step(DT, r) for r in readings[200:]], [b.step(DT, r) for r in readings[200:]]
    )
    with pytest.raises(ValueError, match="knee_latch"):
        b.load_state_dict({**a.state_dict(), "knee_latch": [True]})
    with pytest.raises(ValueError, match="lacks"):
        b.load_state_dict({"V": a.state_dict()["V"]})
