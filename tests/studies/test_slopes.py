import json
import pickle

import numpy as np
import pytest

from hybrid.errors import UsageError
from robots.spec import Perturbations
from robots.switching import slope_ankle_offset
from studies import slopes
from studies.lib import figures
from tests.studies import paper_helpers

# the quick_summary fixture
SUMMARY_KEYS = paper_helpers.SUMMARY_KEYS | {"switching_seed", "patterns", "switching"}
SEEDS = paper_helpers.SEEDS
FIGURES = (
    "fig11_success_maps.png",
    "fig12_ratio_up10.png",
    "fig12_ratio_down10.png",
    "fig13_flat_to_up10.png",
    "fig13_down10_to_flat.png",
)


STUDY, QUICK_ARGS = slopes, ("--backend", "sequential")  # the quick_run fixture (conftest)


def test_quick_run_writes_the_summary_the_table_and_the_figures(quick_out, quick_summary):
    summary = quick_summary
    for seed in SEEDS:
        runs = summary["seeds"][str(seed)]["runs"]
        assert set(runs) == set(slopes.RUNS)
        for name, run in runs.items():
            assert run["trials"] == 4 == run["successes"] + run["failures"]
            log = quick_out / f"seed{seed}" / name / "trials.jsonl"
            assert [json.loads(line)["batch"] for line in log.read_text().splitlines()] == [
                0,
                1,
                2,
                3,
            ]  # batch 1: the paper's loop
    assert summary["box"]["trials"] == 2
    box = json.loads((quick_out / "box_uniform" / "manifest.json").read_text())
    assert box["identity"]["describe"]["run"] == "box_uniform"
    for transition in slopes.TRANSITIONS:
        sw = summary["switching"][transition]
        assert sw["without"]["runs"] == sw["with"]["runs"] == 2
        assert 0 <= sw["with"]["falls"] <= 2
        stored = json.loads((quick_out / f"switching_{transition}.json").read_text())
        shown = sw["figure_seed"]
        assert stored["without"][shown]["trace"]["filtered"]  # the drawn pair
        assert stored["with"][shown]["trace"]["pitch"]
        assert stored["with"][shown]["trace"]["correction"]
        assert all(r["trace"] is None for i, r in enumerate(stored["with"]) if i != shown)
        assert all(r["switch_time_s"] is None for r in stored["without"])
        assert sw["switched"] == sum(t is not None for t in sw["switch_times_s"])
        cal = summary["switching_settings"]["calibrated"][transition]
        assert cal["direction"] == slopes.SIGNAL_DIRECTIONS["ankle_correction"][transition]
        assert cal["signal"] == "ankle_correction"
    patterns_json = json.loads((quick_out / "patterns.json").read_text())["patterns"]
    assert all(len(p["check"]["walks"]) == 1 for p in patterns_json.values())
    assert set(summary["patterns"]) == set(slopes.SLOPES)
    for name in FIGURES:
        assert (quick_out / name).stat().st_size > 1000


def test_the_fall_rows_count_each_slopes_falls_from_its_trials(quick_out, quick_summary):
    for seed in SEEDS:
        for name, run in quick_summary["seeds"][str(seed)]["runs"].items():
            lines = (quick_out / f"seed{seed}" / name / "trials.jsonl").read_text().splitlines()
            metrics = [json.loads(line)["metrics"] for line in lines]
            assert run["fall_share"] == pytest.approx(np.mean([m["fell"] for m in metrics]))
            survival = np.median([m["survival_s"] for m in metrics])
            assert run["median_survival_s"] == pytest.approx(survival)
    rows = {r["quantity"]: r for r in quick_summary["table"]}
    down = rows["cause: share of trials that fall, 10° downhill (adaptive)"]
    runs = [quick_summary["seeds"][str(s)]["runs"]["down10_adaptive"] for s in SEEDS]
    assert down["values"] == [r["fall_share"] for r in runs]


def test_a_summary_without_fall_fields_has_no_fall_rows():
    old = {"0": {"runs": {"up10_adaptive": {"successes": 1}, "down10_adaptive": {}}}}
    assert slopes.fall_rows(old) == []


def test_slope_runs_learn_on_their_terrain_with_its_posture(quick_out):
    for name, (terrain, _) in slopes.RUNS.items():
        first = json.loads(
            (quick_out / "seed0" / name / "trials.jsonl").read_text().splitlines()[0]
        )
        assert first["status"] == "ok"
        assert first["metrics"]["survival_s"] > 0
    patterns = json.loads((quick_out / "summary.json").read_text())["patterns"]
    assert patterns["up10"]["ankle_offset_rad"] == pytest.approx(slope_ankle_offset(10.0))
    assert patterns["down10"]["ankle_offset_rad"] > 0 == patterns["flat"]["ankle_offset_rad"]


def test_resume_does_not_repeat_trials_or_switching_runs(quick_out):
    names = [f"seed{s}/{n}/trials.jsonl" for s in SEEDS for n in slopes.RUNS] + [
        f"switching_{t}.json" for t in slopes.TRANSITIONS
    ]
    before = {n: (quick_out / n).read_text() for n in names}
    assert (
        slopes.main(["--resume", str(quick_out), "--backend", "sequential", "--no-progress"]) == 0
    )
    assert before == {n: (quick_out / n).read_text() for n in names}


def test_a_damaged_cache_is_computed_again_and_says_so(quick_out, tmp_path, capsys):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(quick_out, copy)
    patterns, switching = copy / "patterns.json", copy / "switching_flat_to_up10.json"
    before = {p.name: json.loads(p.read_text()) for p in (patterns, switching)}
    patterns.write_text("[]")
    switching.write_text('{"settings": ')  # torn
    argv = ["--resume", str(copy), "--backend", "sequential", "--no-progress"]
    assert slopes.main(argv) == 0
    err = capsys.readouterr().err
    assert f"{patterns} holds [], expected a JSON object; computing it again" in err
    assert f"{switching} is not valid JSON (" in err
    assert {p.name: json.loads(p.read_text()) for p in (patterns, switching)} == before


def test_pattern_trial_is_picklable_and_uses_the_terrain_posture():
    cfg = slopes.settings(slopes.build_parser().parse_args(["--quick"]))
    trial = slopes.make_trial(cfg, "up10")
    clone = pickle.loads(pickle.dumps(trial))
    assert clone == trial and clone.ankle_offset_rad == pytest.approx(slope_ankle_offset(10.0))
    outcome = trial(np.array([0.3, 0.3, 0.5]), seed=1)
    assert outcome.reward > 0 and "survival_s" in outcome.metrics


def test_gait_option_runs_the_learning_and_the_switching_walks_with_that_gait():
    default_args = slopes.build_parser().parse_args(["--quick"])
    default = slopes.settings(default_args)
    assert "gait" not in default and type(slopes.make_trial(default, "up10")) is slopes.PatternTrial
    assert "gait" not in slopes.switching_settings(default_args, True)
    args = slopes.build_parser().parse_args(["--quick", "--gait", "balanced"])
    cfg = slopes.settings(args)
    trial = slopes.make_trial(cfg, "up10")
    assert cfg["gait"] == "balanced" and isinstance(trial, slopes.GaitPatternTrial)
    assert trial.gait_table() == "balanced" and pickle.loads(pickle.dumps(trial)) == trial
    sw = slopes.switching_settings(default_args, True, cfg)  # a resume without --gait
    assert sw["gait"] == "balanced"
    detector = sw["detectors"]["down10_to_flat"]
    walks = slopes.check_walk_specs(sw, "up10", (0.5, 0.5, 0.5), detector)
    assert walks and all(w.gait == "balanced" for w in walks)


def test_slope_lean_leans_every_slope_pattern_into_its_slope_and_is_stored_only_when_set():
    from hybrid.runner import describe_callable
    from robots.switching import slope_torso_lean

    parser = slopes.build_parser()
    default = slopes.settings(parser.parse_args(["--quick"]))
    assert "slope_lean" not in default
    plain = slopes.make_trial(default, "up10")
    assert plain.torso_lean_rad == 0.0
    assert "torso_lean_rad" not in describe_callable(plain)["fields"]  # older folders resume
    args = parser.parse_args(["--quick", "--slope-lean", "0.34"])
    cfg = slopes.settings(args)
    assert cfg["slope_lean"] == 0.34
    for terrain, deg in slopes.SLOPES.items():
        lean = slopes.make_trial(cfg, terrain).torso_lean_rad
        assert lean == pytest.approx(slope_torso_lean(deg, 0.34))
    assert (
        slopes.make_trial(cfg, "up10").torso_lean_rad
        > 0
        > slopes.make_trial(cfg, "down10").torso_lean_rad
    )
    sw = slopes.switching_settings(parser.parse_args(["--quick"]), True, cfg)  # a resume
    assert sw["slope_lean"] == 0.34
    detector = sw["detectors"]["flat_to_up10"]
    walks = slopes.check_walk_specs(sw, "down10", (0.5, 0.5, 0.5), detector)
    assert all(w.before.torso_lean_rad == pytest.approx(slope_torso_lean(-10, 0.34)) for w in walks)
    stored = {"params": [0.5, 0.5, 0.5], "ankle_offset_rad": -0.17, "torso_lean_rad": 0.06}
    assert slopes._posed(stored) == ((0.5, 0.5, 0.5), -0.17, 0.06)
    del stored["torso_lean_rad"]  # a pattern cached before --slope-lean
    assert slopes._posed(stored)[2] == 0.0
    with pytest.raises(UsageError, match="--slope-lean 1.5: expected a share of the slope"):
        slopes.settings(parser.parse_args(["--quick", "--slope-lean", "1.5"]))


def test_bad_detector_options_are_refused(capsys):
    with pytest.raises(SystemExit):
        slopes.main(["--threshold-flat-to-up10", "steep"])
    assert "expected a number, got 'steep'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="hold_s"):
        slopes.switching_settings(slopes.build_parser().parse_args(["--hold", "-1"]), False)


def test_detector_directions_are_the_measured_ones_whatever_the_threshold_sign():
    args = slopes.build_parser().parse_args(
        [
            "--threshold-flat-to-up10",
            "7",
            "--threshold-down10-to-flat",
            "-4",
            "--detector-signal",
            "torso_pitch",
        ]
    )
    detectors = slopes.switching_settings(args, quick=False)["detectors"]
    assert detectors["flat_to_up10"]["direction"] == "below"  # onto the uphill: back
    assert detectors["down10_to_flat"]["direction"] == "above"  # off the downhill: forward
    assert detectors["flat_to_up10"]["signal"] == "torso_pitch"
    correction = slopes.switching_settings(slopes.build_parser().parse_args([]), False)
    assert correction["detectors"]["flat_to_up10"]["direction"] == "above"  # dorsiflexes
    assert correction["detectors"]["down10_to_flat"]["direction"] == "below"
    assert correction["detectors"]["flat_to_up10"]["signal"] == "ankle_correction"
    assert detectors["flat_to_up10"]["threshold_deg"] == 7
    default = slopes.switching_settings(slopes.build_parser().parse_args([]), quick=False)
    assert all(d["threshold_deg"] is None for d in default["detectors"].values())
    assert default["pattern"] == "reliable"


def _walks(lows, highs):
    return {
        "check": {
            "walks": [{"pitch_min_rad": lo, "pitch_max_rad": hi} for lo, hi in zip(lows, highs)]
        }
    }


def test_measured_thresholds_lie_beyond_the_own_terrain_extreme_by_the_margin():
    sw = slopes.switching_settings(
        slopes.build_parser().parse_args(
            ["--threshold-margin", "1", "--detector-signal", "torso_pitch"]
        ),
        quick=False,
    )
    patterns = {
        "flat": _walks([0.02, -0.01, None], [0.09, 0.12, None]),
        "down10": _walks([0.0, 0.01], [0.08, 0.11]),
    }
    cal = slopes.calibrate_detectors(sw, patterns)
    margin = np.radians(1.0)
    assert cal["flat_to_up10"]["threshold_rad"] == pytest.approx(-0.01 - margin)
    assert cal["down10_to_flat"]["threshold_rad"] == pytest.approx(0.11 + margin)
    assert cal["flat_to_up10"]["threshold_source"] == "measured"
    # a command-line threshold wins; nothing measured falls back to upright +- margin
    sw2 = slopes.switching_settings(
        slopes.build_parser().parse_args(
            [
                "--threshold-flat-to-up10",
                "-3",
                "--threshold-margin",
                "1",
                "--detector-signal",
                "torso_pitch",
            ]
        ),
        quick=False,
    )
    cal2 = slopes.calibrate_detectors(
        sw2, {"flat": _walks([None], [None]), "down10": _walks([None], [None])}
    )
    assert cal2["flat_to_up10"]["threshold_rad"] == pytest.approx(np.radians(-3))
    assert cal2["flat_to_up10"]["threshold_source"] == "command line"
    assert cal2["down10_to_flat"]["threshold_rad"] == pytest.approx(margin)
    assert cal2["down10_to_flat"]["threshold_source"].startswith("unmeasured")
    # on the ankle correction, onto the uphill fires above the flat walks' highest correction
    sw3 = slopes.switching_settings(
        slopes.build_parser().parse_args(["--threshold-margin", "1"]), quick=False
    )
    cal3 = slopes.calibrate_detectors(sw3, patterns)
    assert cal3["flat_to_up10"]["threshold_rad"] == pytest.approx(0.12 + margin)
    assert cal3["down10_to_flat"]["threshold_rad"] == pytest.approx(0.0 - margin)


def test_an_outside_detector_fires_beyond_the_own_terrain_band_either_way():
    parser = slopes.build_parser()
    args = parser.parse_args(["--threshold-margin", "1", "--detector-direction", "outside"])
    sw = slopes.switching_settings(args, quick=False)
    assert {d["direction"] for d in sw["detectors"].values()} == {"outside"}
    patterns = {
        "flat": _walks([0.02, -0.01, None], [0.09, 0.12, None]),
        "down10": _walks([0.0, 0.01], [0.08, 0.11]),
    }
    cal = slopes.calibrate_detectors(sw, patterns)
    margin = np.radians(1.0)
    down = cal["down10_to_flat"]
    assert down["lower_rad"] == pytest.approx(0.0 - margin)
    assert down["threshold_rad"] == pytest.approx(0.11 + margin)
    assert down["threshold_source"] == "measured band"
    assert slopes._band_or_threshold(down) == (down["lower_rad"], down["threshold_rad"])
    spec = slopes.switching_spec(
        {**sw, "calibrated": cal},
        "down10_to_flat",
        {t: {"params": [0.5] * 3, "ankle_offset_rad": 0.0} for t in ("down10", "flat")},
        seed=0,
        switch=True,
        record=False,
    )
    assert spec.detector.direction == "outside" and spec.detector.lower_rad == down["lower_rad"]
    given = ["--detector-direction", "outside", "--threshold-flat-to-up10", "3"]
    with pytest.raises(UsageError, match="--threshold-flat-to-up10 3.0: a given threshold needs"):
        slopes.switching_settings(parser.parse_args(given), quick=False)


class _Maps:
    """An optimizer's public maps view, as switch_decisions reads it: the margin of a point is
    its first coordinate minus 0.5 (so a test sees which terrain's pattern was judged)."""

    def __init__(self, successes: int = 5):
        self.successes = successes

    def to_unit(self, X):
        return np.asarray(X, dtype=float)

    def margin(self, U):
        return np.asarray(U, dtype=float)[:, 0] - 0.5

    def status(self):
        return {"n_success": self.successes}


class _Result:
    def __init__(self, optimizer):
        self.optimizer = optimizer


def _no_go_case(flat_first: float, down_first: float, successes: int = 5):
    """Patterns the other terrain's maps give the margins ``flat_first``, ``down_first``."""
    patterns = {
        "flat": {"params": [flat_first + 0.5, 0.5, 0.5], "ankle_offset_rad": 0.0},
        "down10": {"params": [down_first + 0.5, 0.5, 0.5], "ankle_offset_rad": 0.0},
        "up10": {"params": [0.9, 0.9, 0.9], "ankle_offset_rad": 0.0},  # never judged
    }
    results = {f"{t}_adaptive": _Result(_Maps(successes)) for t in slopes.SLOPES}
    return patterns, slopes.switch_decisions(patterns, results)


def test_no_go_switches_only_where_the_new_terrains_maps_refuse_the_walking_pattern():
    parser = slopes.build_parser()
    assert "switch_when" not in slopes.switching_settings(parser.parse_args([]), False)
    sw = slopes.switching_settings(parser.parse_args(["--switch-when", "no-go"]), False)
    assert sw["switch_when"] == "no-go"
    # flat's pattern judged on the uphill maps, the downhill's on the flat maps
    patterns, first = _no_go_case(flat_first=-0.3, down_first=0.1)
    assert first["flat_to_up10"]["switch"] and not first["down10_to_flat"]["switch"]
    assert first["flat_to_up10"]["margin"] == pytest.approx(-0.3)
    assert first["down10_to_flat"]["margin"] == pytest.approx(0.1)
    _, swapped = _no_go_case(flat_first=0.1, down_first=-0.3)
    assert not swapped["flat_to_up10"]["switch"] and swapped["down10_to_flat"]["switch"]
    _, at_vigilance = _no_go_case(flat_first=-0.15, down_first=-0.149)
    assert at_vigilance["flat_to_up10"]["switch"] and not at_vigilance["down10_to_flat"]["switch"]
    _, no_success = _no_go_case(flat_first=0.9, down_first=0.9, successes=0)
    assert all(d["switch"] for d in no_success.values())  # no success map to vouch
    cal = {t: {**sw["detectors"][t], "threshold_rad": 0.1} for t in slopes.TRANSITIONS}
    sw = {**sw, "calibrated": cal, "decisions": first}
    kept = slopes.switching_spec(sw, "down10_to_flat", patterns, 0, switch=True, record=False)
    switched = slopes.switching_spec(sw, "flat_to_up10", patterns, 0, switch=True, record=False)
    assert kept.after is None and switched.after is not None
    assert "keep walking" in slopes._decision_note(sw["decisions"], "down10_to_flat")
    assert slopes._decision_note({}, "down10_to_flat") == ""


def test_a_kept_transitions_walks_with_switching_are_its_walks_without(tmp_path, monkeypatch):
    parser = slopes.build_parser()
    args = parser.parse_args(["--switch-when", "no-go", "--repeats", "3"])
    sw = slopes.switching_settings(args, False)
    patterns, decided = _no_go_case(flat_first=-0.3, down_first=0.1)
    cal = {t: {**sw["detectors"][t], "threshold_rad": 0.1} for t in slopes.TRANSITIONS}
    sw = {**sw, "calibrated": cal, "decisions": decided}
    simulated = []

    def run_calls(calls, n_jobs, backend):
        simulated.extend(c.args[0] for c in calls)
        return [
            {
                "seed": c.args[0].trial.seed,
                "success": True,
                "fell": False,
                "failure_reason": "",
                "survival_s": 1.0,
                "distance_m": 2.0,
                "switch_time_s": None if c.args[0].after is None else 0.5,
                "trace": None,
            }
            for c in calls
        ]

    monkeypatch.setattr(slopes.pr, "run_calls", run_calls)
    monkeypatch.setattr(slopes.figures, "switching_pitch", lambda *a, **k: tmp_path / "f.png")
    summary, _ = slopes.switching_study(sw, patterns, tmp_path, args)
    per = {t: sum(s.trial.terrain == t for s in simulated) for t in slopes.TRANSITIONS}
    assert per == {"flat_to_up10": 6, "down10_to_flat": 3}  # kept: no second set of walks
    assert summary["down10_to_flat"]["with"] == summary["down10_to_flat"]["without"]
    assert summary["down10_to_flat"]["switched"] == 0 and summary["flat_to_up10"]["switched"] == 3
    stored = json.loads((tmp_path / "switching_down10_to_flat.json").read_text())
    assert stored["with"] == stored["without"] and len(stored["with"]) == 3


def test_bad_switching_options_are_refused():
    parser = slopes.build_parser()
    with pytest.raises(UsageError, match="threshold-margin"):
        slopes.switching_settings(parser.parse_args(["--threshold-margin", "-1"]), False)
    with pytest.raises(ValueError, match="arm_after_s"):
        slopes.switching_settings(parser.parse_args(["--arm-after", "-2"]), False)


def test_resume_with_other_switching_settings_reruns_only_the_switching(
    quick_out, tmp_path, capsys
):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(quick_out, copy)
    logs = {n: (copy / "seed0" / n / "trials.jsonl").read_text() for n in slopes.RUNS}
    study = json.loads((copy / "study.json").read_text())
    assert (
        slopes.main(
            [
                "--resume",
                str(copy),
                "--backend",
                "sequential",
                "--no-progress",
                "--repeats",
                "1",
                "--threshold-flat-to-up10",
                "3",
            ]
        )
        == 0
    )
    assert logs == {n: (copy / "seed0" / n / "trials.jsonl").read_text() for n in slopes.RUNS}
    stored = json.loads((copy / "switching_flat_to_up10.json").read_text())
    assert stored["settings"]["repeats"] == 1 and len(stored["with"]) == 1
    now = json.loads((copy / "study.json").read_text())  # the folder says what was run
    assert now["arguments"] == {**study["arguments"], "repeats": 1, "threshold_flat_to_up10": 3.0}
    assert {**now, "arguments": None} == {**study, "arguments": None}
    # a resume that gives none of them goes on with the stored ones, not the defaults
    again = ["--resume", str(copy), "--backend", "sequential", "--no-progress"]
    assert slopes.main(again) == 0
    assert json.loads((copy / "study.json").read_text())["arguments"] == now["arguments"]
    assert json.loads((copy / "switching_flat_to_up10.json").read_text()) == stored
    # a stored value of another kind (a tampered file) is refused in one line, naming it
    tampered = json.loads((copy / "study.json").read_text())
    tampered["arguments"]["init_noise"] = "lots"
    (copy / "study.json").write_text(json.dumps(tampered))
    capsys.readouterr()
    assert slopes.main(again) == 2
    err = capsys.readouterr().err.strip()
    assert "arguments init_noise='lots' is not a value of --init-noise" in err
    assert len(err.splitlines()) == 1


def test_the_figure_draws_the_first_run_that_switched():
    runs = [
        {"switch_time_s": None},
        {"switch_time_s": None},
        {"switch_time_s": 4.2},
        {"switch_time_s": 3.0},
    ]
    assert slopes.figure_seed(runs) == 2
    assert slopes.figure_seed(runs[:2]) == 0


def test_switching_figure_draws_synthetic_traces(tmp_path):
    t = np.linspace(0, 3, 300)
    runs = {
        "without": {"t": t, "pitch": -0.1 * t, "switch_t": None, "fell_t": 3.0},
        "with": {"t": t, "pitch": list(-0.02 * t), "switch_t": 1.2, "fell_t": None},
    }
    path = figures.switching_pitch(runs, tmp_path / "f13.png", threshold=-0.09)
    assert path.stat().st_size > 1000


def test_robust_pattern_trials_run_the_perturbation_set_on_their_terrain():
    cfg = {"duration_s": 1.0, "target_m": 0.01, "lane_m": 0.5, "robust": True}
    trial = slopes.make_trial(cfg, "down10")
    assert trial.spec.robust is not None and trial.spec.robust.stop_at_failure
    small = Perturbations(
        n_jitter=1, n_init_noise=1, dts=(), friction_scales=(0.8,), push_mps=0.0, walk_factor=None
    )
    res = trial.result((0.5, 0.5, 0.5), seed=3, robust=small)
    assert res.simulations == res.robust_total == 1 + small.count()
    assert [r["variant"] for r in res.robust_runs][:2] == ["nominal", "friction x0.8"]
    # the nominal run is the pattern trial without re-runs (the downhill's ankle posture)
    plain = trial.result((0.5, 0.5, 0.5), seed=3, robust=None)
    assert res.robust_runs[0]["survival_s"] == plain.survival_s
    assert res.robust_passed == sum(r["success"] for r in res.robust_runs)


def test_robust_is_a_setting_of_the_slopes_study():
    args = slopes.build_parser().parse_args(["--robust"])
    assert slopes.settings(args)["robust"] is True
    assert slopes.settings(slopes.build_parser().parse_args([]))["robust"] is False


def test_quick_run_counts_simulations_and_checks_the_downhill_run(quick_out):
    summary = json.loads((quick_out / "summary.json").read_text())
    assert summary["robustness"]["run"] == slopes.CHECKED == "down10_adaptive"
    runs = [run for seed in summary["seeds"].values() for run in seed["runs"].values()]
    runs += [summary["box"]] if "box" in summary else []
    trials = sum(run["trials"] for run in runs)
    assert summary["simulations"] == (
        sum(run["simulations"] for run in runs) + summary["robustness"]["simulations"]
    )
    assert all(run["simulations"] == run["trials"] for run in runs)
    assert summary["simulations"] >= trials
