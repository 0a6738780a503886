"""Strides from foot touch-downs and the steadiness rule (robots/strides.py)."""

import numpy as np
import pytest

from robots import TrialSpec, run_trial
from robots.__main__ import main
from robots.strides import (
    MIN_ALTERNATION,
    MIN_SWING_S,
    STEADY_STRIDES,
    StrideLog,
    judge,
    judge_window,
    plot_strides,
    touchdown_times,
)
from tests.robots.trial_helpers import compliant_spec

WALKER = (0.16817794095601424, 0.09467207905932151, 0.26307656905915433, 0.17081585541086208)


def _alternating_log(period=0.6, length=0.12, n=30, chatter=False):
    log = StrideLog()
    dt, t, k = 0.01, 0.0, 0
    while t < n * period / 2:
        phase = (t % period) / period
        left, right = phase >= 0.3, not 0.5 <= phase < 0.8  # each foot off for 0.3 period
        if chatter and k % 60 == 6:
            right = False  # a 10 ms contact loss: no step
        log.update(t, (left, right), lambda i, t=t: t / period * length)
        t, k = t + dt, k + 1
    return log


def test_a_regular_walk_gives_regular_strides_and_is_steady():
    strides = _alternating_log().strides()
    assert len(strides) >= STEADY_STRIDES
    assert all(s[2] == pytest.approx(0.6, abs=0.011) for s in strides)
    assert all(s[3] == pytest.approx(0.12, abs=0.003) for s in strides)
    report = judge(strides, walked_through=True)
    assert report["steady"] and report["stride_time_cv"] < 0.02
    assert report["stride_alternation"] == 1.0
    assert not judge(strides, walked_through=False)["steady"]  # a fall is never steady


def test_contact_chatter_shorter_than_a_swing_is_not_a_step():
    assert MIN_SWING_S > 0.01
    lost = StrideLog()
    lost.update(0.0, (True, True), float)
    lost.update(0.01, (True, False), float)
    lost.update(0.02, (True, True), float)
    assert lost.touchdowns == [[], []]
    assert len(_alternating_log(chatter=True).strides()) == len(_alternating_log().strides())


def test_irregular_or_too_few_strides_are_not_steady():
    few = [(0, 0.6 * k, 0.6, 0.12) for k in range(STEADY_STRIDES - 1)]
    assert not judge(few, walked_through=True)["steady"]
    irregular = [(k % 2, 0.6 * k, 0.3 + 0.4 * (k % 2), 0.12) for k in range(20)]
    assert not judge(irregular, walked_through=True)["steady"]
    in_place = [(k % 2, 0.6 * k, 0.6, 0.01) for k in range(20)]
    assert not judge(in_place, walked_through=True)["steady"]


def test_feet_that_land_together_are_a_hop_not_a_steady_walk():
    both = StrideLog()
    for k in range(600):  # both feet off for 0.1 s of every 0.3 s, regular 6 cm strides
        t = 0.01 * k
        up = 10 <= k % 30 < 20
        both.update(t, (not up, not up), lambda i, t=t: t / 0.3 * 0.06)
    hop = both.strides()
    assert len(hop) >= STEADY_STRIDES
    report = judge(hop, walked_through=True)
    assert report["stride_time_cv"] < 0.1 and report["stride_length_mean_m"] > 0.05
    assert report["stride_alternation"] == 0.0 and not report["steady"]


def test_alternation_survives_the_reports_rounding_on_a_control_grid():
    log = StrideLog()
    period, dt = 1.09, 1.0 / 120.0  # the NAO's stepping rhythm on its control grid
    for k in range(int(30 / dt)):
        t = k * dt
        phase = (t % period) / period
        left, right = phase >= 0.3, not 0.5 <= phase < 0.8
        log.update(t, (left, right), lambda i, t=t: t / period * 0.06)
    report = judge(log.strides(), walked_through=True)
    assert report["stride_alternation"] == 1.0 and report["steady"]
    rounded = list(  # the fields a TrialResult keeps, rounded to 4 decimals
        zip(
            report["stride_feet"],
            report["stride_end_s"],
            report["stride_times_s"],
            report["stride_lengths_m"],
        )
    )
    touchdowns = touchdown_times(rounded)
    assert all(np.all(np.diff(t) > 0.5) for t in touchdowns)  # no touch-down counted twice
    window = judge_window(rounded[-STEADY_STRIDES:], touchdowns)
    assert window["stride_alternation"] == 1.0 and window["steady"]


def test_a_walk_whose_feet_alternate_only_sometimes_is_not_steady():
    strides = _alternating_log().strides()
    late = len(strides) - STEADY_STRIDES
    # the right foot's touch-downs in the judged window moved next to the left's
    shifted = [
        (f, e - 0.29 if (f == 1 and k >= late) else e, d, length)
        for k, (f, e, d, length) in enumerate(strides)
    ]
    report = judge(shifted, walked_through=True)
    assert report["stride_alternation"] < MIN_ALTERNATION and not report["steady"]


def test_the_compliant_walker_walks_with_a_steady_rhythm(tmp_path):
    res = run_trial(compliant_spec(params=WALKER, duration_s=8.0, settle_s=8.0))
    assert not res.fell and res.n_strides >= STEADY_STRIDES and res.steady
    assert 0.4 < res.stride_time_mean_s < 0.8 and 0.05 < res.stride_length_mean_m < 0.2
    assert res.stride_alternation >= MIN_ALTERNATION
    assert len(res.stride_times_s) == res.n_strides == len(res.stride_feet)
    path = plot_strides(res, str(tmp_path / "strides.png"))
    assert (tmp_path / "strides.png").stat().st_size > 1000 and path


def test_standing_still_takes_no_stride():
    res = run_trial(compliant_spec(params=(0.0,) * 4, duration_s=2.0))
    assert res.n_strides == 0 and not res.steady and res.stride_time_cv is None


def test_cli_whole_walk_runs_past_the_target_and_plots_strides(tmp_path, capsys):
    import json

    path = tmp_path / "s.png"
    assert (
        main(
            [
                "--robot",
                "nao",
                "--params",
                "0.0287,0.1479,0.9282",
                "--duration",
                "12",
                "--whole",
                "--stride-plot",
                str(path),
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["time_to_target_s"] is not None and out["survival_s"] == pytest.approx(
        12.0, abs=0.01
    )
    assert out["n_strides"] > 10 and "steady" in out and path.stat().st_size > 1000


def test_bad_push_is_refused_naming_the_value():
    with pytest.raises(ValueError, match="push_mps=nan: expected a finite number in"):
        TrialSpec(push_mps=float("nan"))
    with pytest.raises(ValueError, match="push_at_s"):
        TrialSpec(push_at_s=-1.0)
    with pytest.raises(ValueError, match=r"push_at_s=50.0: the push would come at or after"):
        TrialSpec(push_mps=0.1, push_at_s=50.0, duration_s=20.0)
    TrialSpec(push_mps=0.0, push_at_s=50.0, duration_s=20.0)  # no push: its time is not used


def test_a_lateral_push_moves_the_robot_sideways():
    base = dict(params=(0.0,) * 4, duration_s=2.0, push_at_s=1.0)
    still = run_trial(compliant_spec(**base))
    pushed = run_trial(compliant_spec(**base, push_mps=0.1))
    assert not pushed.fell
    assert pushed.max_lateral_m > still.max_lateral_m + 0.01


# the recommendation (medoid) of python -m studies.atlas, seed 0 (docs/measurements.md: long walks)
RECOMMENDED = (0.10343090969376337, 0.12845319269687844, 0.10028198203494834, 0.0)


@pytest.mark.slow
def test_the_flagships_recommended_gait_walks_120_s_steadily_and_holds_the_whole_set():
    from robots import Perturbations

    base = dict(robot="compliant", space="report", params=RECOMMENDED, target_m=3.0, lane_m=1.0)
    long = run_trial(TrialSpec(**base, duration_s=120.0, settle_s=120.0, stop_at_target=False))
    assert long.success and not long.fell and long.steady, (long.failure_reason, long.survival_s)
    assert long.distance_m > 30.0
    robust = run_trial(TrialSpec(**base, duration_s=20.0, settle_s=20.0, robust=Perturbations()))
    assert robust.robust_passed == robust.robust_total == 1 + Perturbations().count()


def _slip_log(moves_while_loaded: bool) -> StrideLog:
    """One foot stepping 0.1 m a stride: it moves during its 0.3 s swing, or (a skate) while
    it carries load; the other foot stands."""
    log, x = StrideLog(), [0.0, 0.0]
    for k in range(300):
        swing = (k % 60) < 30  # 0.3 s of every 0.6 s off the ground
        moving = swing != moves_while_loaded
        if moving:
            x[0] += 0.1 / 30
        log.update(k * 0.01, (not swing, True), lambda i: x[i])
    return log


def test_a_foot_that_moves_only_in_its_swing_does_not_slip():
    log = _slip_log(moves_while_loaded=False)
    assert log.travel_m == pytest.approx(0.5, abs=0.01)
    assert log.stance_slip_share() == pytest.approx(0.0, abs=0.05)


def test_a_foot_that_moves_while_it_carries_load_slips():
    log = _slip_log(moves_while_loaded=True)
    assert log.stance_slip_share() == pytest.approx(1.0, abs=0.05)
    assert StrideLog().stance_slip_share() is None  # no travel: no share


def test_the_compliant_walker_slides_its_feet_through_a_sixth_of_their_travel():
    # measured 0.163 (docs/measurements.md, "The compliant robot's feet"): the gait shuffles
    res = run_trial(compliant_spec(params=WALKER, duration_s=20.0, settle_s=20.0))
    assert res.success
    assert 0.1 < res.stance_slip_share < 0.3
