"""The robot-trial adapter: failure rewards by name and the Atlas study's success window."""

import pytest

from robots.spec import TrialSpec
from studies import atlas
from studies.lib.trials import FAILURE_REWARDS, RobotTrial
from tests.robots.trial_helpers import fake_result


def _trial(failure_reward: str) -> RobotTrial:
    spec = TrialSpec(robot="compliant", space="report", params=(0.5,) * 4, target_m=3.0)
    return RobotTrial(spec=spec, failure_reward=failure_reward)


def test_survival_is_the_reports_failure_reward():
    assert _trial("survival").outcome(fake_result()).reward == 20.0


def test_progress_ranks_a_walker_above_a_robot_that_stood_still():
    trial = _trial("survival_progress")
    walked, stood = (
        trial.outcome(fake_result(distance_m=1.5)),
        trial.outcome(fake_result(distance_m=0.0)),
    )
    assert walked.reward == pytest.approx(20.5) and stood.reward == 20.0


def test_progress_gives_nothing_to_a_fall_or_to_going_backwards():
    trial = _trial("survival_progress")
    lunge = fake_result(
        fell=True, fall_reason="tilt", failure_reason="fell", survival_s=5.0, distance_m=2.9
    )
    assert trial.outcome(lunge).reward == 5.0
    assert trial.outcome(fake_result(distance_m=-0.4)).reward == 20.0


def test_unknown_failure_reward_lists_the_valid_ones():
    with pytest.raises(
        ValueError, match="unknown failure_reward 'distance'; valid: " + ", ".join(FAILURE_REWARDS)
    ):
        _trial("distance")


def test_the_atlas_study_needs_a_success_to_stay_up_for_the_whole_trial():
    cfg = atlas.settings(atlas.build_parser().parse_args([]))
    assert cfg["settle_s"] == cfg["duration_s"] == 20.0
    assert atlas.make_trial(cfg).spec.settle_s == 20.0
    cfg = atlas.settings(atlas.build_parser().parse_args(["--settle", "1.5"]))
    assert atlas.make_trial(cfg).spec.settle_s == 1.5


def test_settle_longer_than_an_hour_is_refused():
    with pytest.raises(ValueError, match=r"settle_s=4000: expected a finite number in \[0, 3600\]"):
        TrialSpec(settle_s=4000)
