"""Property: every parameter vector in the learners' spaces and any bounded sensor input keep the
network finite and bounded over 30 s of simulated time."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cpg import JOINTS, PAPER_SPACE, REPORT_SPACE, CPGConfig, CPGNetwork, Sensors

unit = st.floats(0.0, 1.0, allow_nan=False)


def bounded_sensor_sequence(seed, n_segments):
    """Piecewise-constant random readings, one segment per simulated second."""
    rng = np.random.default_rng(seed)
    return [
        Sensors(
            joint_angles=rng.uniform(-3.0, 3.0, 12),
            com_x=rng.uniform(-0.5, 0.5),
            com_y=rng.uniform(-0.5, 0.5),
            torso_pitch=rng.uniform(-1.5, 1.5),
            torso_roll=rng.uniform(-1.5, 1.5),
            left_contact=rng.uniform(0, 500),
            right_contact=rng.uniform(0, 500),
        )
        if rng.random() < 0.9
        else Sensors()
        for _ in range(n_segments)
    ]


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    paper=st.tuples(unit, unit, unit),
    report=st.tuples(unit, unit, unit, unit),
    gains=st.tuples(unit, unit, unit, unit, unit),
    seed=st.integers(0, 2**31 - 1),
    dt=st.sampled_from([1 / 240, 1 / 500, 1 / 1000]),
)
def test_states_stay_finite_and_bounded_for_30_s(paper, report, gains, seed, dt):
    base = CPGConfig(
        es_gain=2 * gains[0],
        as_gain=2 * gains[1],
        lateral_fall_gain=2 * gains[2],
        ankle_pitch_kp=gains[3],
        ankle_pitch_ki=5 * gains[4],
        fall_hip_gain=gains[0],
        stance=tuple(np.linspace(-0.5, 0.5, 12)),
    )
    config = REPORT_SPACE.to_config(report, PAPER_SPACE.to_config(paper, base))
    net = CPGNetwork(config)
    sensors = bounded_sensor_sequence(seed, 30)
    steps_per_s = int(round(1 / dt))
    stance = np.array(config.stance)
    gain = np.where([j.endswith("roll") for j in JOINTS], config.mn_gain_roll, config.mn_gain_pitch)
    swing_bound = np.array(config.amplitude) * gain + config.ankle_offset_max + 1e-9
    v_max = q_max = cmd_dev = 0.0
    for second in range(30):
        for _ in range(steps_per_s):
            cmd = net.step(dt, sensors[second])
            cmd_dev = max(cmd_dev, float(np.max(np.abs(cmd - stance) - swing_bound)))
        assert np.all(np.isfinite(net.V)) and np.all(np.isfinite(net.q))
        v_max = max(v_max, float(np.max(np.abs(net.V))))
        q_max = max(q_max, float(np.max(np.abs(net.q))))
    # Analytic envelope: the linear part of eqs. (7)-(8) is stable and the rest is bounded by
    # A_f + sum of synaptic weights (+ |i_inj|); these limits are far below any divergence.
    assert v_max < 10.0
    assert q_max < 10.0 * (1.0 + config.sigma_s)
    assert cmd_dev <= 0.0
    out = net.outputs()
    assert np.all((out["PF"] >= 0) & (out["PF"] <= 1) & (out["MN"] >= 0) & (out["MN"] <= 1))
