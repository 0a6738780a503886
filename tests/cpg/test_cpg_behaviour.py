import numpy as np
import pytest

from cpg import BEHAVIOURS, classify_behaviour
from cpg.behaviour import behaviour_map


@pytest.mark.parametrize(
    "sigma_s, sigma_f, expected",
    [
        (4.0, 1.5, "oscillator"),
        (0.5, 3.0, "plateau"),
        (0.5, 0.5, "quiescence"),
        (5.0, 0.5, "almost-oscillator"),
    ],
)
def test_each_behaviour_at_a_known_point(sigma_s, sigma_f, expected):
    label, freq = classify_behaviour(sigma_s, sigma_f)
    assert label == expected
    if expected in ("oscillator", "almost-oscillator"):
        assert 0.1 < freq < 10.0
    else:
        assert freq is None


def test_all_four_behaviours_appear_in_the_sigma_plane():
    labels = {
        classify_behaviour(s, f, duration=20.0)[0]
        for s in (0.3, 1.0, 3.0, 6.0)
        for f in (0.5, 1.5, 3.0)
    }
    assert labels == set(BEHAVIOURS)


def test_oscillation_onset_follows_sigma_s_above_sigma_f_minus_one():
    # Feasibility finding: oscillates once sigma_s > sigma_f - 1 (here sigma_f 2.5 -> 1.5).
    assert classify_behaviour(2.5, 2.5)[0] == "oscillator"
    assert classify_behaviour(0.3, 2.5)[0] == "plateau"


def test_frequency_rises_monotonically_with_sigma_s():
    sigmas = [0.6, 1.0, 2.0, 4.0, 6.0, 8.0, 12.0]
    results = [classify_behaviour(s, 1.5) for s in sigmas]
    assert all(label == "oscillator" for label, _ in results)
    freqs = np.array([f for _, f in results])
    assert np.all(np.diff(freqs) > 0)
    # Feasibility finding: 0.4-2.0 Hz for sigma_s 0.6-8 at tau_s = 1.
    assert 0.3 < freqs[0] < 0.5 and 1.8 < freqs[5] < 2.2


def test_frequency_scales_with_tau_s():
    _, f1 = classify_behaviour(4.0, 1.5, tau_s=1.0)
    _, f2 = classify_behaviour(4.0, 1.5, tau_s=2.0, tau_m=0.1)
    assert f2 == pytest.approx(f1 / 2.0, rel=0.05)  # time rescaling halves the frequency


@pytest.mark.parametrize(
    "bad",
    [{"sigma_s": float("nan")}, {"sigma_f": -1.0}, {"sigma_s": 1.0, "dt": 0.0}, {"sigma_s": "x"}],
)
def test_bad_arguments_raise(bad):
    kwargs = {"sigma_s": 1.0, "sigma_f": 1.5, **bad}
    with pytest.raises(ValueError):
        classify_behaviour(kwargs.pop("sigma_s"), kwargs.pop("sigma_f"), **kwargs)


def test_behaviour_map_layout_matches_fig_6b_regions():
    labels, freqs = behaviour_map([0.2, 4.0], [0.5, 3.0], duration=20.0)
    assert labels.shape == (2, 2)
    assert labels[0, 0] == "quiescence" and labels[0, 1] == "almost-oscillator"
    assert labels[1, 0] == "plateau" and labels[1, 1] == "oscillator"
    assert np.isnan(freqs[0, 0]) and np.isnan(freqs[1, 0]) and freqs[1, 1] > 0


@pytest.mark.slow
def test_no_oscillation_without_fast_positive_feedback_over_a_full_grid():
    sigma_s = [0.1, 0.3, 0.5, 1.0, 2.0, 4.0, 8.0]
    labels, _ = behaviour_map(sigma_s, [0.3, 0.6, 0.9, 1.3, 2.0, 3.0])
    assert "oscillator" not in labels[:3]  # sigma_f <= 1: the rest state is always stable
    assert np.all(labels[3:, -1] == "oscillator")
    assert np.all(labels[3:, 0] == "plateau")
    for row in labels[3:]:  # one boundary per row: plateau for small sigma_s, then oscillator
        osc = [label == "oscillator" for label in row]
        assert osc == sorted(osc)
