"""Phase entrainment of the hip-roll rhythm to the lateral CoM sway (CPGConfig.sway_entrainment_gain)."""

import numpy as np
import pytest

from cpg import JOINTS, CPGConfig, CPGNetwork, Sensors

DT = 0.01


def hip_roll_frequency(gain: float, f_in: float, seconds: float = 30.0) -> float:
    """Upward zero crossings per second of the left hip-roll activity, after a 10 s transient."""
    net = CPGNetwork(CPGConfig(sway_entrainment_gain=gain))
    j = JOINTS.index("l_hip_roll")
    trace = []
    for k in range(int(seconds / DT)):
        net.step(DT, Sensors(com_y=0.05 * np.sin(2 * np.pi * f_in * k * DT)))
        trace.append(net.activity[j])
    a = np.array(trace[int(10.0 / DT) :])
    a -= a.mean()
    ups = np.count_nonzero((a[:-1] < 0) & (a[1:] >= 0))
    return ups / (len(a) * DT)


def test_gain_zero_keeps_the_free_rhythm():
    free = hip_roll_frequency(0.0, 0.6)
    assert free == pytest.approx(hip_roll_frequency(0.0, 1.0), abs=1e-9)
    assert abs(free - 0.6) > 0.3


@pytest.mark.parametrize("f_in", [0.6, 1.0])
@pytest.mark.parametrize("gain", [50.0, -50.0])
def test_the_hip_roll_rhythm_locks_to_a_sinusoidal_sway(gain, f_in):
    assert hip_roll_frequency(gain, f_in) == pytest.approx(f_in, abs=0.04)


def test_gain_zero_is_identical_to_the_default_network():
    a, b = (
        CPGNetwork(CPGConfig()),
        CPGNetwork(CPGConfig(sway_entrainment_gain=0.0, sway_half_spacing_m=0.1)),
    )
    s = Sensors(com_y=0.03, left_contact=1.0, right_contact=0.0)
    for _ in range(200):
        assert np.array_equal(a.step(DT, s), b.step(DT, s))


def test_single_support_offset_is_referred_to_the_feet_midpoint():
    from cpg.network import sway_offset

    cfg = CPGConfig(sway_entrainment_gain=10.0, sway_half_spacing_m=0.09)
    assert sway_offset(
        cfg, Sensors(com_y=0.01, left_contact=1.0, right_contact=0.0)
    ) == pytest.approx(0.10)
    assert sway_offset(
        cfg, Sensors(com_y=0.01, left_contact=0.0, right_contact=1.0)
    ) == pytest.approx(-0.08)
    assert sway_offset(
        cfg, Sensors(com_y=0.01, left_contact=1.0, right_contact=1.0)
    ) == pytest.approx(0.01)


def test_state_round_trip_keeps_the_sway_input():
    cfg = CPGConfig(sway_entrainment_gain=50.0)
    a = CPGNetwork(cfg)
    for k in range(100):
        a.step(DT, Sensors(com_y=0.05 * np.sin(k * 0.1)))
    b = CPGNetwork(cfg)
    b.load_state_dict(a.state_dict())
    assert np.array_equal(a.step(DT), b.step(DT))


@pytest.mark.parametrize(
    "field, value",
    [
        ("sway_entrainment_gain", float("nan")),
        ("sway_entrainment_gain", 1e4),
        ("sway_half_spacing_m", -0.1),
    ],
)
def test_bad_entrainment_settings_raise(field, value):
    with pytest.raises(ValueError, match=field):
        CPGConfig(**{field: value})
