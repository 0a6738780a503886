import math

import numpy as np
import pytest

from cpg.sensors import Sensors
from robots import TrialSpec, run_trial
from robots.nao import NAO
from robots.switching import (
    DetectorConfig,
    Pattern,
    PitchDetector,
    SwitchingController,
    SwitchingSpec,
    blend,
    blend_weight,
    filtered_extreme,
    run_switching_trial,
    slope_ankle_offset,
    slope_torso_lean,
    with_ankle_offset,
)

A = (0.2, 0.3, 0.5)
B = (0.6, 0.1, 0.9)


def feed(detector, t, pitch):
    return [detector.update(float(ti), float(p)) for ti, p in zip(t, pitch)]


def instant_detector(threshold_rad, **changes):
    """A detector without filter, hold or arming delay (unless ``changes`` give them): it fires
    at the first sample beyond ``threshold_rad``."""
    delays = {"filter_s": 0.0, "hold_s": 0.0, "arm_after_s": 0.0}
    return DetectorConfig(threshold_rad=threshold_rad, **{**delays, **changes})


def a_to_b_controller(robot, detector):
    """A controller switching from pattern A to B within 0.1 s once ``detector`` fires."""
    spec = SwitchingSpec(TrialSpec(), Pattern(A), Pattern(B), detector, switch_ramp_s=0.1)
    return SwitchingController(robot, "paper", spec)


# ------------------------------------------------------------------------------ detector
def test_detector_fires_after_the_filter_lag_and_the_hold_time():
    cfg = DetectorConfig(
        threshold_rad=-0.1, direction="below", filter_s=0.1, hold_s=0.2, arm_after_s=0.5
    )
    t = np.arange(0.0, 4.0, 0.01)
    pitch = np.where(t < 2.0, 0.0, -0.3)
    fired = feed(PitchDetector(cfg), t, pitch)
    first = t[fired.index(True)]
    # the filtered step crosses -0.1 after tau ln(3/2) ~ 0.04 s, then the 0.2 s hold
    assert 2.2 < first < 2.35
    assert all(fired[fired.index(True) :])


def test_detector_keeps_filtering_after_it_fired():
    cfg = instant_detector(0.1, direction="above")
    det = PitchDetector(cfg)
    feed(det, [0.0, 0.1, 0.2], [0.0, 0.3, -0.4])
    assert det.fired_at == pytest.approx(0.1)
    assert det.filtered == pytest.approx(-0.4)  # not frozen at the firing sample


def test_detector_ignores_spikes_shorter_than_the_hold_and_samples_before_arming():
    cfg = DetectorConfig(threshold_rad=-0.1, filter_s=0.0, hold_s=0.3, arm_after_s=1.0)
    t = np.arange(0.0, 3.0, 0.01)
    pitch = np.zeros_like(t)
    pitch[t < 0.9] = -0.5  # start-up transient, not armed yet
    pitch[(t > 1.5) & (t < 1.7)] = -0.5  # 0.2 s spike < 0.3 s hold
    det = PitchDetector(cfg)
    assert not any(feed(det, t, pitch))
    assert det.fired_at is None


def test_detector_direction_above():
    cfg = instant_detector(0.2, direction="above")
    det = PitchDetector(cfg)
    assert feed(det, [0.0, 0.01, 0.02], [0.1, 0.19, 0.25]) == [False, False, True]
    assert det.fired_at == pytest.approx(0.02)


def test_detector_outside_a_band_fires_whichever_way_the_signal_leaves_it():
    cfg = instant_detector(0.2, direction="outside", lower_rad=-0.1)
    up, down = PitchDetector(cfg), PitchDetector(cfg)
    assert feed(up, [0.0, 0.01, 0.02], [0.1, 0.19, 0.25]) == [False, False, True]
    assert feed(down, [0.0, 0.01, 0.02], [0.0, -0.05, -0.15]) == [False, False, True]
    with pytest.raises(ValueError, match="lower_rad=None: expected a finite number"):
        DetectorConfig(direction="outside", threshold_rad=0.1)
    with pytest.raises(ValueError, match="lower_rad=0.3: expected a finite number in"):
        DetectorConfig(direction="outside", threshold_rad=0.1, lower_rad=0.3)
    with pytest.raises(ValueError, match="lower_rad=0.0: expected None unless"):
        DetectorConfig(direction="above", lower_rad=0.0)


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("direction", "sideways", "outside"),
        ("threshold_rad", math.nan, "threshold_rad"),
        ("hold_s", -1.0, "hold_s"),
        ("filter_s", "0.1", "filter_s"),
        ("signal", "foot_pitch", "ankle_correction"),
    ],
)
def test_detector_config_rejects_bad_values(field, value, match):
    with pytest.raises(ValueError, match=match):
        DetectorConfig(**{field: value})


def test_filtered_extreme_reads_only_armed_samples_before_until():
    trace = {"t": [0.0, 1.0, 2.0, 3.0, 4.0], "filtered": [-0.9, -0.1, 0.2, None, 0.8]}
    assert filtered_extreme(trace, "below", arm_after_s=1.0) == pytest.approx(-0.1)
    assert filtered_extreme(trace, "above", arm_after_s=1.0) == pytest.approx(0.8)
    assert filtered_extreme(trace, "above", arm_after_s=1.0, until_s=3.5) == pytest.approx(0.2)
    assert filtered_extreme(trace, "below", arm_after_s=5.0) is None
    with pytest.raises(ValueError, match="direction"):
        filtered_extreme(trace, "up", arm_after_s=0.0)


# --------------------------------------------------------------------------------- blend
def test_blend_weight_is_zero_then_linear_then_one():
    assert blend_weight(5.0, None, 1.0) == 0.0
    assert blend_weight(1.9, 2.0, 1.0) == 0.0
    assert blend_weight(2.25, 2.0, 1.0) == pytest.approx(0.25)
    assert blend_weight(3.5, 2.0, 1.0) == 1.0
    assert blend_weight(2.0, 2.0, 0.0) == 1.0
    assert blend_weight(2.37, 2.0, 1.0, steps=10) == pytest.approx(0.3)
    assert blend_weight(3.0, 2.0, 1.0, steps=10) == 1.0


def test_blend_interpolates_elementwise():
    np.testing.assert_allclose(blend(A, B, 0.0), A)
    np.testing.assert_allclose(blend(A, B, 1.0), B)
    np.testing.assert_allclose(blend(A, B, 0.5), (np.array(A) + B) / 2)


# ------------------------------------------------------------------------ pattern, posture
def test_slope_offset_raises_the_toes_uphill():
    assert slope_ankle_offset(10.0) == pytest.approx(-math.radians(10.0))
    assert slope_ankle_offset(-10.0) > 0 and slope_ankle_offset(0.0) == 0.0
    with pytest.raises(ValueError, match="slope_deg"):
        slope_ankle_offset(60.0)


def test_slope_lean_leans_into_the_slope_by_its_share_of_the_angle():
    assert slope_torso_lean(10.0, 1 / 3) == pytest.approx(math.radians(10.0) / 3)
    assert slope_torso_lean(-10.0, 0.5) == pytest.approx(-math.radians(5.0))
    assert slope_torso_lean(0.0, 1.0) == 0.0 and slope_torso_lean(10.0, 0.0) == 0.0
    with pytest.raises(ValueError, match="share=1.5: expected a finite number in"):
        slope_torso_lean(10.0, 1.5)
    with pytest.raises(ValueError, match="slope_deg"):
        slope_torso_lean(50.0, 0.1)
    with pytest.raises(ValueError, match="leans 0.698 rad: expected at most 0.5 rad"):
        slope_torso_lean(40.0, 1.0)


def test_a_patterns_lean_moves_the_ankle_controllers_target_and_blends_at_the_switch():
    robot = NAO()
    target = robot.cpg_config().target_torso_pitch
    leaning = SwitchingSpec(TrialSpec(), Pattern(A, torso_lean_rad=0.06))
    assert SwitchingController(robot, "paper", leaning).network.config.target_torso_pitch == (
        pytest.approx(target + 0.06)
    )
    spec = SwitchingSpec(
        TrialSpec(),
        Pattern(A, torso_lean_rad=-0.02),
        Pattern(B, torso_lean_rad=0.06),
        instant_detector(-0.1),
        switch_ramp_s=0.1,
    )
    ctl = SwitchingController(robot, "paper", spec)
    assert ctl.network.config.target_torso_pitch == pytest.approx(target - 0.02)
    ctl.step(0.01, Sensors(torso_pitch=-0.2))  # fires
    for _ in range(5):
        ctl.step(0.01, Sensors(torso_pitch=-0.2))
    w = ctl.weight
    assert 0 < w < 1
    middle = target - 0.02 + w * 0.08
    assert ctl.network.config.target_torso_pitch == pytest.approx(middle)
    for _ in range(20):
        ctl.step(0.01, Sensors(torso_pitch=-0.2))
    assert ctl.network.config.target_torso_pitch == pytest.approx(target + 0.06)
    with pytest.raises(ValueError, match="torso_lean_rad"):
        Pattern(A, torso_lean_rad=0.9)


def test_with_ankle_offset_changes_only_the_ankle_pitches():
    robot = NAO()
    shifted = with_ankle_offset(robot, -0.1)
    for name, value in robot.stance.items():
        expected = value - 0.1 if name.endswith("ankle_pitch") else value
        assert shifted.stance[name] == pytest.approx(expected)
    assert robot.stance["l_ankle_pitch"] == NAO().stance["l_ankle_pitch"]  # original intact


def test_pattern_and_spec_validation():
    with pytest.raises(ValueError, match="outside"):
        Pattern((0.2, 1.5, 0.3))
    with pytest.raises(ValueError, match="ankle_offset_rad"):
        Pattern(A, ankle_offset_rad=2.0)
    with pytest.raises(ValueError, match="3 values"):
        SwitchingSpec(TrialSpec(), Pattern((0.2, 0.3)))
    with pytest.raises(ValueError, match="switch_ramp_s"):
        SwitchingSpec(TrialSpec(), Pattern(A), Pattern(B), switch_ramp_s=-1.0)
    with pytest.raises(ValueError, match="blend_steps"):
        SwitchingSpec(TrialSpec(), Pattern(A), Pattern(B), blend_steps=0)


def test_a_switching_trial_walks_the_nao_gait_it_names():
    from robots.nao import NAO_BALANCED_WALKER

    with pytest.raises(ValueError, match="gait 'magic'"):
        SwitchingSpec(TrialSpec(), Pattern(A), gait="magic")
    with pytest.raises(ValueError, match="robot 'compliant'"):
        SwitchingSpec(TrialSpec(robot="compliant"), Pattern(A), gait="balanced")
    trial = TrialSpec(duration_s=3.0, settle_s=3.0, stop_at_target=False)
    walks = {
        gait: run_switching_trial(SwitchingSpec(trial, Pattern(NAO_BALANCED_WALKER), gait=gait))
        for gait in (None, "default", "balanced")
    }
    distance = {gait: w.result.distance_m for gait, w in walks.items()}
    assert distance[None] == distance["default"] != pytest.approx(distance["balanced"])


# ---------------------------------------------------------------- controller, no physics
def test_controller_blends_the_cpg_parameters_and_keeps_the_rhythm():
    robot = NAO()
    detector = instant_detector(-0.1)
    spec = SwitchingSpec(TrialSpec(), Pattern(A), Pattern(B, -0.1), detector, switch_ramp_s=0.1)
    ctl = SwitchingController(robot, "paper", spec)
    dt = 0.01
    gain_a = ctl.network.config.mn_gain_pitch
    for _ in range(20):
        ctl.step(dt, Sensors(torso_pitch=0.0))
    assert ctl.switch_time_s is None and ctl.weight == 0.0
    V_before = ctl.network.V.copy()
    ctl.step(dt, Sensors(torso_pitch=-0.2))  # fires now, weight still 0 at this sample
    ctl.step(dt, Sensors(torso_pitch=-0.2))  # first blended step
    assert ctl.switch_time_s == pytest.approx(0.2)
    assert 0.0 < ctl.weight < 1.0
    assert not np.allclose(ctl.network.V, V_before)  # the rhythm went on
    for _ in range(20):
        ctl.step(dt, Sensors(torso_pitch=-0.2))
    assert ctl.weight == 1.0
    from cpg.spaces import PAPER_SPACE

    gain_b = PAPER_SPACE.to_physical(np.array(B))[0]
    assert ctl.network.config.mn_gain_pitch == pytest.approx(gain_b)
    assert gain_a != pytest.approx(gain_b)
    ankle = robot.cpg_config().per_joint("stance")["l_ankle_pitch"]
    assert ctl.network.config.per_joint("stance")["l_ankle_pitch"] == pytest.approx(ankle - 0.1)
    weights = ctl.trace["weight"]
    assert weights == sorted(weights) and len(weights) == len(ctl.trace["t"])


def test_the_ankle_correction_detector_reads_the_controllers_output_not_the_pitch():
    robot = NAO()
    ctl = a_to_b_controller(
        robot, instant_detector(0.05, direction="above", signal="ankle_correction")
    )
    target = ctl.network.config.target_torso_pitch
    for _ in range(5):  # the torso held at its target: no correction
        ctl.step(0.01, Sensors(torso_pitch=target))
    assert ctl.switch_time_s is None
    assert ctl.trace["correction"][-1] == pytest.approx(0.0)
    for _ in range(100):  # tipped back (onto an uphill): it dorsiflexes
        ctl.step(0.01, Sensors(torso_pitch=target - 0.1))
        if ctl.switch_time_s is not None:
            break
    assert ctl.switch_time_s is not None
    fired = ctl.trace["t"].index(ctl.switch_time_s)
    assert ctl.trace["correction"][fired] > 0.05 > ctl.trace["correction"][fired - 1]
    assert ctl.trace["filtered"][fired] == pytest.approx(ctl.trace["correction"][fired])
    pitch_only = instant_detector(0.05, direction="above")  # the pitch never rises above 0.05
    ctl2 = a_to_b_controller(robot, pitch_only)
    for _ in range(fired + 5):
        ctl2.step(0.01, Sensors(torso_pitch=target - 0.1))
    assert ctl2.switch_time_s is None


# ---------------------------------------------------------------------- real trials (short)
def test_without_switching_the_trial_is_robots_trial():
    spec = TrialSpec(robot="nao", terrain="flat", params=A, duration_s=1.5, seed=3)
    ours = run_switching_trial(SwitchingSpec(spec, Pattern(A))).result
    theirs = run_trial(spec)
    assert ours.steps == theirs.steps
    assert ours.distance_m == pytest.approx(theirs.distance_m)
    assert ours.energy_J == pytest.approx(theirs.energy_J)


def test_a_short_real_switching_trial_switches_and_is_deterministic():
    detector = instant_detector(-1.0, direction="above", arm_after_s=0.3)  # fires once armed
    spec = SwitchingSpec(
        TrialSpec(
            robot="nao",
            terrain="flat_to_up10",
            params=A,
            duration_s=1.5,
            target_m=2.0,
            seed=0,
            record=True,
        ),
        Pattern(A),
        Pattern(B, slope_ankle_offset(10.0)),
        detector,
        switch_ramp_s=0.3,
    )
    first, second = run_switching_trial(spec), run_switching_trial(spec)
    assert first.switch_time_s == pytest.approx(0.3, abs=0.011)
    trace = first.trace
    assert len(trace["t"]) == len(trace["pitch"]) == len(trace["weight"]) > 10
    if first.result.survival_s > 0.7:
        assert trace["weight"][-1] == 1.0
    assert first.result.distance_m == second.result.distance_m
    assert first.result.steps == second.result.steps
    assert first.to_dict()["result"]["terrain"] == "flat_to_up10"
