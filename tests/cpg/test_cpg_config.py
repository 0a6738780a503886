import dataclasses
import math

import pytest

from cpg import JOINTS, CPGConfig, Synapse, default_wiring, neuron_index


def test_defaults_follow_the_paper():
    c = CPGConfig()
    assert c.tau_m == 0.05 and c.tau_s == 1.0
    assert c.tau_s / c.tau_m == pytest.approx(20.0)
    assert len(c.stance) == len(c.amplitude) == len(c.rg_to_pf) == len(JOINTS) == 12


def test_config_is_frozen_and_replace_friendly():
    c = CPGConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.sigma_s = 2.0
    d = dataclasses.replace(c, sigma_s=2.0, stance=[0.1] * 12)
    assert d.sigma_s == 2.0 and d.stance == (0.1,) * 12 and isinstance(d.stance, tuple)
    assert hash(d) != hash(c)


def test_with_joint_values_sets_named_joints_only():
    c = CPGConfig().with_joint_values("stance", l_knee=0.7, r_knee=0.7)
    stance = c.per_joint("stance")
    assert stance["l_knee"] == stance["r_knee"] == 0.7
    assert all(v == 0.0 for j, v in stance.items() if j not in ("l_knee", "r_knee"))
    with pytest.raises(ValueError, match="unknown joint"):
        CPGConfig().with_joint_values("stance", l_elbow=0.1)


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("sigma_s", math.nan, "sigma_s"),
        ("tau_m", 0.0, "tau_m"),
        ("mn_gain_pitch", -0.1, "mn_gain_pitch"),
        ("stance", (0.0,) * 11, "12 values"),
        ("amplitude", (0.1,) * 11 + (math.inf,), "amplitude"),
        ("flexion_sign", (1,) * 11 + (0,), "flexion_sign"),
        ("pf_source", ("V",) * 11 + ("x",), "'V', 'q'"),
        ("as_release", 0.5, "as_release"),
        ("es_gain", True, "es_gain"),
    ],
)
def test_bad_values_raise_naming_the_field(field, value, match):
    with pytest.raises(ValueError, match=match):
        CPGConfig(**{field: value})


def test_wiring_contains_the_connections_stated_in_the_paper():
    wiring = {(s.source, s.target): s.sign for s in default_wiring()}
    assert wiring[(("l_hip_pitch", "E"), ("r_hip_pitch", "F"))] == +1
    assert wiring[(("l_hip_pitch", "E"), ("l_hip_roll", "E"))] == -1
    assert wiring[(("l_hip_pitch", "E"), ("l_shoulder_pitch", "E"))] == -1
    # mirrored on the right side
    assert wiring[(("r_hip_pitch", "E"), ("l_hip_pitch", "F"))] == +1
    # every joint has mutually inhibiting flexor and extensor
    for j in JOINTS:
        assert wiring[((j, "F"), (j, "E"))] == wiring[((j, "E"), (j, "F"))] == -1


def test_synapse_validation():
    with pytest.raises(ValueError, match="unknown joint"):
        Synapse(("l_elbow", "F"), ("l_knee", "F"), 1, 0.3)
    with pytest.raises(ValueError, match="unknown cell"):
        Synapse(("l_knee", "X"), ("l_knee", "F"), 1, 0.3)
    with pytest.raises(ValueError, match="sign"):
        Synapse(("l_knee", "E"), ("l_knee", "F"), 0, 0.3)
    with pytest.raises(ValueError, match="self-connection"):
        Synapse(("l_knee", "F"), ("l_knee", "F"), 1, 0.3)
    assert neuron_index("l_hip_roll", "F") == 0 and neuron_index("r_shoulder_pitch", "E") == 23


def test_integrator_stability_is_checked_for_the_substep():
    from cpg.rg import linear_part_stable

    for sigma_s in (0.0, 1.2, 14.0, 50.0):  # config range; the learners use 1.2-14
        assert linear_part_stable(CPGConfig().max_substep, 0.05, 1.0, sigma_s)
        assert linear_part_stable(0.01, 0.05, 1.0, sigma_s)
    assert not linear_part_stable(0.01, 0.001, 0.01, 50.0)
    with pytest.raises(ValueError, match="max_substep"):
        CPGConfig(tau_m=0.001, tau_s=0.01, max_substep=0.01, sigma_s=50.0)
