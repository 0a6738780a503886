"""The coupled network settles into a walking rhythm (open loop)."""

import numpy as np
import pytest

from cpg import JOINTS, PAPER_SPACE, CPGConfig
from cpg.analysis import dominant_frequency, phase_lag_deg, simulate

DT = 1.0 / 240.0
J = JOINTS.index


def settled(config=CPGConfig(), seed=None, dt=DT, duration=30.0, settle=20.0):
    V0 = q0 = None
    if seed is not None:
        rng = np.random.default_rng(seed)
        V0, q0 = rng.uniform(-3, 3, 24), rng.uniform(-3, 3, 24)
    return simulate(config, duration, dt, V0=V0, q0=q0)[int(settle / dt) :]


def circular_distance(a, b):
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("seed", [None, 0, 1, 2, 3, 4])
def test_hip_pitches_in_anti_phase_from_any_initial_state(seed):
    C = settled(seed=seed)
    lag = phase_lag_deg(C[:, J("l_hip_pitch")], C[:, J("r_hip_pitch")])
    assert circular_distance(lag, 180.0) <= 20.0
    assert np.ptp(C[:, J("l_hip_pitch")]) > 0.2  # really swinging


@pytest.mark.parametrize("seed", [None, 5, 6])
def test_gait_phase_relations(seed):
    C = settled(seed=seed)
    hip_l = C[:, J("l_hip_pitch")]
    hip_velocity = np.gradient(hip_l)
    # Lateral sway over the stance leg: the left roll ("towards the left leg") is high while the
    # left hip extends (left stance), and the two hip rolls alternate.
    assert np.corrcoef(C[:, J("l_hip_roll")], -hip_velocity)[0, 1] > 0.5
    assert (
        circular_distance(phase_lag_deg(C[:, J("l_hip_roll")], C[:, J("r_hip_roll")]), 180.0)
        <= 20.0
    )
    # Sway at the step (stride) frequency: one lateral cycle per hip-pitch cycle.
    f_hip = dominant_frequency(hip_l, DT)
    assert dominant_frequency(C[:, J("l_hip_roll")], DT) == pytest.approx(f_hip, rel=0.05)
    # Knee flexes in swing (hip flexing forward), ankle compensates the hip, arms counter-swing.
    assert np.corrcoef(C[:, J("l_knee")], hip_velocity)[0, 1] > 0.5
    assert np.corrcoef(C[:, J("l_ankle_pitch")], hip_l)[0, 1] < -0.9
    assert np.corrcoef(C[:, J("l_shoulder_pitch")], hip_l)[0, 1] < -0.9
    assert np.corrcoef(C[:, J("r_shoulder_pitch")], C[:, J("r_hip_pitch")])[0, 1] < -0.9


def test_one_network_frequency_set_by_sigma_s():
    freqs = []
    for u in (0.0, 0.5, 1.0):
        config = PAPER_SPACE.to_config([0.5, 0.5, u], CPGConfig())
        C = settled(config)
        per_joint = [dominant_frequency(C[:, i], DT) for i in range(len(JOINTS))]
        assert np.ptp(per_joint) < 0.05 * np.mean(per_joint)  # every joint at one frequency
        freqs.append(np.mean(per_joint))
    assert freqs[0] < freqs[1] < freqs[2]
    assert 0.45 < freqs[0] < 0.6 and 2.3 < freqs[2] < 2.8  # the paper space's 0.5-2.5 Hz band


def test_rhythm_is_nearly_independent_of_the_control_rate():
    f = [
        dominant_frequency(settled(dt=dt)[:, J("l_hip_pitch")], dt)
        for dt in (1 / 240, 1 / 500, 1 / 1000)
    ]
    assert max(f) - min(f) < 0.02 * np.mean(f)


def test_commands_oscillate_around_the_stance_posture():
    stance = tuple(0.1 * (i - 6) for i in range(12))
    C = settled(CPGConfig(stance=stance), duration=25.0, settle=5.0)
    amplitude = np.array(CPGConfig().amplitude)
    assert np.all(np.abs(C.mean(axis=0) - stance) < 0.5 * amplitude)
    assert np.all(np.abs(C - stance) <= amplitude * 1.0 + 1e-12)  # |MN_F - MN_E| < 1, gain 1


def test_flexion_sign_mirrors_a_joint():
    flipped = list(CPGConfig().flexion_sign)
    flipped[J("r_hip_roll")] = -1
    A = simulate(CPGConfig(), 3.0, DT)
    B = simulate(CPGConfig(flexion_sign=tuple(flipped)), 3.0, DT)
    assert np.allclose(B[:, J("r_hip_roll")], -A[:, J("r_hip_roll")])
    assert np.array_equal(np.delete(A, J("r_hip_roll"), 1), np.delete(B, J("r_hip_roll"), 1))


def test_zero_rg_to_pf_weight_stops_that_joint_only():
    w = list(CPGConfig().rg_to_pf)
    w[J("l_knee")] = w[J("r_knee")] = 0.0
    C = settled(CPGConfig(rg_to_pf=tuple(w)), duration=25.0)
    assert np.ptp(C[:, J("l_knee")]) < 1e-9 and np.ptp(C[:, J("l_hip_pitch")]) > 0.2


def test_numeric_pf_source_shifts_the_phase_without_changing_the_swing():
    lags, swings = [], []
    for phi in ("V", -30.0, -60.0):
        source = list(CPGConfig().pf_source)
        source[J("l_hip_roll")] = phi
        C = settled(CPGConfig(pf_source=tuple(source)))
        lags.append(phase_lag_deg(C[:, J("l_hip_pitch")], C[:, J("l_hip_roll")]))
        swings.append(np.ptp(C[:, J("l_hip_roll")]))
    assert lags[0] - 45 < lags[1] < lags[0] - 15 and lags[1] - 45 < lags[2] < lags[1] - 15
    assert np.ptp(swings) < 0.05 * np.mean(swings)
    with pytest.raises(ValueError, match="pf_source"):
        CPGConfig(pf_source=("V",) * 11 + (200.0,))
