"""Regression: a NAO parameter vector found by random search that walks 1.5 m on flat ground."""

import pytest

from robots import Perturbations, TrialSpec, run_trial

WALKER = (0.0287, 0.1479, 0.9282)  # PAPER_SPACE (MN gain pitch, MN gain roll, sigma_s), normalised


def test_nao_walks_the_papers_distance_on_flat_ground():
    res = run_trial(TrialSpec(robot="nao", terrain="flat", params=WALKER, duration_s=20.0))
    assert res.success and not res.fell and res.failure_reason == ""
    assert res.distance_m >= 1.5 and abs(res.lateral_m) <= 0.5
    assert 0.0 < res.time_to_target_s < 20.0
    assert res.speed_mps == pytest.approx(1.5 / res.time_to_target_s)
    assert res.energy_J > 0 and 0 < res.efficiency < 1


@pytest.mark.slow
def test_the_walk_holds_half_of_the_default_perturbations():
    res = run_trial(TrialSpec(params=WALKER, duration_s=20.0, robust=Perturbations()))
    # Measured with settle_s = 1 s: 5 of 10 hold (docs/measurements.md): both jitters, one noisy start,
    # dt 1/1000 s and the 3x walk (60 s, falls at 26.7 s) fail.
    assert res.success and res.robust_total == 1 + Perturbations().count()
    assert res.robust_passed >= 5, res.robust_runs


def test_the_stepping_gaits_stored_walker_steps_for_a_few_seconds_without_falling():
    from robots.nao import NAO, NAO_STEPPING_WALKER, NAOSettings

    spec = TrialSpec(params=NAO_STEPPING_WALKER, duration_s=6.0, settle_s=6.0, stop_at_target=False)
    res = run_trial(spec, NAO(NAOSettings(gait="stepping")))
    assert not res.fell and res.failure_reason == "short" and res.survival_s == pytest.approx(6.0)
    assert res.n_strides >= 5 and res.distance_m > 0.05  # it steps forward (measured 50 in 30 s)


@pytest.mark.slow
def test_the_stepping_gait_walks_120_s_in_its_lane_with_regular_short_steps():
    from robots.nao import NAO, NAO_STEPPING_WALKER, NAOSettings

    spec = TrialSpec(
        params=NAO_STEPPING_WALKER, duration_s=120.0, settle_s=120.0, stop_at_target=False
    )
    res = run_trial(spec, NAO(NAOSettings(gait="stepping")))
    # Measured (docs/measurements.md, "NAO, 120 s"): up and in the lane for 120 s, 2.74 m, 196 strides of
    # 1.095 s (CV 0.043) but 2.4 cm (CV 0.18): not steady, the strides are shorter than 5 cm.
    assert res.success and res.survival_s == pytest.approx(120.0)
    assert res.max_lateral_m < 0.5 and res.distance_m > 2.5
    assert res.stride_time_cv < 0.1 and not res.steady


def test_the_balanced_gaits_walker_walks_from_a_noisy_start():
    from robots.nao import NAO, NAO_BALANCED_WALKER, NAOSettings

    spec = TrialSpec(
        params=NAO_BALANCED_WALKER,
        duration_s=8.0,
        settle_s=8.0,
        stop_at_target=False,
        init_noise_rad=0.01,
        seed=100,
    )
    res = run_trial(spec, NAO(NAOSettings(gait="balanced")))
    # measured: 20 of 20 noisy 20 s walks (seeds 100-119) hold, 1.90-2.62 m (docs/measurements.md)
    assert not res.fell and res.survival_s == pytest.approx(8.0) and res.distance_m > 0.5


@pytest.mark.slow
def test_the_balanced_gaits_walker_holds_the_perturbation_set():
    from robots.nao import NAO, NAO_BALANCED_WALKER, NAOSettings

    spec = TrialSpec(params=NAO_BALANCED_WALKER, duration_s=20.0, robust=Perturbations())
    res = run_trial(spec, NAO(NAOSettings(gait="balanced")))
    # measured, trial seeds 0-2: 10/10, 9/10 (a jitter fell), 10/10 (docs/measurements.md)
    assert res.success and res.robust_passed >= 9, res.robust_runs
