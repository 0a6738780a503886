import numpy as np
import pytest

from cpg import (
    PAPER_SPACE,
    REPORT_SPACE,
    CPGConfig,
    Dimension,
    classify_behaviour,
    get_space,
)


def test_paper_space_maps_the_box_to_its_three_parameters():
    assert PAPER_SPACE.names == ("mn_gain_pitch", "mn_gain_roll", "sigma_s")
    base = CPGConfig()
    lo = PAPER_SPACE.to_config([0, 0, 0], base)
    hi = PAPER_SPACE.to_config([1, 1, 1], base)
    assert (lo.mn_gain_pitch, lo.mn_gain_roll, lo.sigma_s) == tuple(PAPER_SPACE.low)
    assert (hi.mn_gain_pitch, hi.mn_gain_roll, hi.sigma_s) == tuple(PAPER_SPACE.high)
    mid = PAPER_SPACE.to_config([0.5, 0.5, 0.5], base)
    assert mid.sigma_s == pytest.approx(PAPER_SPACE.low[2] / 2 + PAPER_SPACE.high[2] / 2)
    assert mid.stance == base.stance and mid.wiring == base.wiring


def test_paper_sigma_s_range_oscillates_in_the_walking_band():
    for sigma_s in (PAPER_SPACE.low[2], PAPER_SPACE.high[2]):
        label, freq = classify_behaviour(sigma_s, CPGConfig().sigma_f)
        assert label == "oscillator" and 0.5 <= freq <= 3.0


def test_report_space_sets_both_legs():
    c = REPORT_SPACE.to_config([0.25, 0.5, 0.75, 1.0], CPGConfig())
    w = c.per_joint("rg_to_pf")
    hi = REPORT_SPACE.high
    assert w["l_hip_roll"] == w["r_hip_roll"] == pytest.approx(0.25 * hi[0])
    assert w["l_hip_pitch"] == w["r_hip_pitch"] == pytest.approx(0.5 * hi[1])
    assert w["l_knee"] == w["r_knee"] == pytest.approx(0.75 * hi[2])
    assert w["l_ankle_pitch"] == w["r_ankle_pitch"] == pytest.approx(hi[3])
    assert w["l_ankle_roll"] == CPGConfig().per_joint("rg_to_pf")["l_ankle_roll"]


@pytest.mark.parametrize(
    "u, match",
    [
        ([0.5, 0.5], "shape"),
        ([0.5, np.nan, 0.5], "mn_gain_roll"),
        ([0.5, 0.5, 1.01], "sigma_s"),
        ([-0.1, 0.5, 0.5], "mn_gain_pitch"),
    ],
)
def test_bad_unit_vectors_raise_naming_the_value(u, match):
    with pytest.raises(ValueError, match=match):
        PAPER_SPACE.to_config(u, CPGConfig())


def test_to_unit_inverts_to_physical_and_bounds_match():
    u = np.array([0.1, 0.7, 0.3, 0.9])
    assert np.allclose(REPORT_SPACE.to_unit(REPORT_SPACE.to_physical(u)), u)
    assert REPORT_SPACE.bounds == list(zip(REPORT_SPACE.low, REPORT_SPACE.high))


def test_get_space_by_name():
    assert get_space("paper") is PAPER_SPACE and get_space("report") is REPORT_SPACE
    with pytest.raises(ValueError, match="'paper', 'report'"):
        get_space("atlas")


@pytest.mark.parametrize(
    "low, high, match",
    [
        (0.0, "x", r"w\.high='x': expected a finite number"),
        (None, 1.0, r"w\.low=None: expected a finite number"),
        ((0.0, 1.0), 2.0, r"w\.low=\(0.0, 1.0\): expected a finite number"),
        (1.0, 0.0, "need finite low < high"),
    ],
)
def test_a_bad_dimension_is_refused_naming_the_value(low, high, match):
    with pytest.raises(ValueError, match=match):
        Dimension(name="w", low=low, high=high, field="tau_m")
