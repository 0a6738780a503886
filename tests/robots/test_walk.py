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
