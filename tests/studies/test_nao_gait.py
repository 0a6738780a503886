import json
import shutil

import numpy as np
import pytest

from robots.nao import (
    NAO_BALANCED_GAIT,
    NAO_BALANCED_WALKER,
    NAO_STEPPING_GAIT,
    NAO_STEPPING_WALKER,
)
from robots.strides import RULE
from studies import design, nao_gait

STUDY = nao_gait
QUICK_ARGS = ["--n-jobs", "1"]


def test_the_box_centre_is_the_stepping_gait_and_its_walker():
    gait, params = nao_gait.gait_of(np.full(nao_gait.DIM, 0.5))
    assert gait == NAO_STEPPING_GAIT and params == pytest.approx(NAO_STEPPING_WALKER)
    assert nao_gait.DIM == 18


def test_the_balanced_box_centre_is_the_balanced_gait_without_a_weight_shift():
    box = nao_gait.BOXES["balanced"]
    gait, params = nao_gait.gait_of(np.full(box.dim, 0.5), box=box)
    assert box.dim == 23 and params == pytest.approx(NAO_BALANCED_WALKER)
    assert gait == {**NAO_BALANCED_GAIT, "weight_shift_gain": 0.0}
    high, _ = nao_gait.gait_of(np.ones(box.dim), box=box)
    assert high["reflex"]["knee_gate_share"] == 1.0  # a share stays <= 1
    assert high["weight_shift_gain"] == pytest.approx(2.0)
    assert NAO_BALANCED_GAIT["reflex"]["knee_gate_share"] < 1.0 and "weight_shift_gain" not in (
        NAO_BALANCED_GAIT
    )  # the box copies the table; the table itself is untouched


def test_the_box_edges_move_each_setting_by_its_half_width_within_its_limits():
    low, _ = nao_gait.gait_of(np.zeros(nao_gait.DIM))
    high, params = nao_gait.gait_of(np.ones(nao_gait.DIM), span=0.5)
    knee = NAO_STEPPING_GAIT["stance_knee"]
    assert low["stance_knee"] == pytest.approx(knee - 0.15)
    assert high["stance_knee"] == pytest.approx(knee + 0.075)
    assert low["amplitude"]["hip_roll"] == 0.0  # an amplitude stays >= 0
    assert all(0.0 <= p <= 1.0 for p in params)


@pytest.mark.parametrize("unit", [np.full(3, 0.5), np.full(18, 1.5), np.full(18, np.nan)])
def test_a_bad_gait_vector_is_refused(unit):
    with pytest.raises(ValueError, match="a gait is 18 numbers in"):
        nao_gait.gait_of(unit)


def test_the_score_saturates_inside_the_stride_rule_and_no_term_stands_in_for_another():
    steady = {"length_m": 0.07, "time_cv": 0.05, "length_cv": 0.1, "alternation": 1.0}
    steady["steady"] = True
    assert nao_gait.window_score(steady) == 1.0
    short = {"length_m": 0.03, "time_cv": 0.16, "length_cv": 0.24, "alternation": 0.45}
    short["steady"] = False
    assert nao_gait.window_score(short) == pytest.approx(0.5**4)
    # regular stepping in place: every term saturated but the stride length
    in_place = {**steady, "length_m": 0.003, "steady": False}
    assert nao_gait.window_score(in_place) == pytest.approx(0.05)
    assert nao_gait.window_score({**steady, "time_cv": None}) == 0.0
    # median soft score + the share of steady windows
    assert nao_gait.walk_score([steady, steady, short]) == pytest.approx(1.0 + 2 / 3)
    assert nao_gait.walk_score([]) == 0.0


def test_the_windows_judge_every_10_strides_after_the_start_by_the_stride_rule():
    class Walk:  # the feet alternate: each one's 2 s stride ends 1 s after the other's
        stride_feet = [t % 2 for t in range(2, 32)]
        stride_end_s = [float(t) for t in range(2, 32)]
        stride_times_s = [2.0] * 30
        stride_lengths_m = [0.06] * 20 + [0.02] * 10

    windows = nao_gait.stride_windows(Walk(), skip_s=11.0)
    assert len(windows) == 20  # the windows ending at 12 s .. 31 s (after 11 s)
    assert [w["steady"] for w in windows[:10]] == [True] * 10
    assert not any(w["steady"] for w in windows[10:])
    assert windows[0]["time_cv"] == 0.0 and windows[-1]["length_m"] == pytest.approx(0.02)
    assert all(w["alternation"] == 1.0 for w in windows)
    Walk.stride_end_s = [float(t // 2 * 2) for t in range(2, 32)]  # both feet land together
    assert not any(w["steady"] or w["alternation"] for w in nao_gait.stride_windows(Walk(), 11.0))


def test_the_placed_box_centre_is_the_stepping_gait_with_sagittal_placement():
    box = nao_gait.BOXES["placed"]
    gait, params = nao_gait.gait_of(np.full(box.dim, 0.5), box=box)
    assert box.gait == "stepping" and box.dim == 23 and params == pytest.approx(NAO_STEPPING_WALKER)
    hip = NAO_STEPPING_GAIT["amplitude"]["hip_pitch"]
    assert gait["amplitude"]["hip_pitch"] == pytest.approx(1.5 * hip)
    assert gait["reflex"] == nao_gait.SAGITTAL_REFLEX
    assert gait["reflex"]["knee_gate_share"] == 1.0 and not gait["reflex"]["sole_levelling"]
    low, _ = nao_gait.gait_of(np.zeros(box.dim), box=box)
    assert low["reflex"]["heading_gain"] == 0.0 and low["reflex"]["placement_vel_gain"] == 0.0
    assert "reflex" not in NAO_STEPPING_GAIT  # the box copies the table
    assert nao_gait.TRIALS["placed"]().box is box


def test_the_placed_box_walks_the_nao_with_the_stepping_gaits_settings(monkeypatch):
    from types import SimpleNamespace

    walked = []

    def walk(gait, params, duration_s, seed=0, name="stepping"):
        walked.append((name, gait["reflex"]["placement_pos_gain"]))
        return SimpleNamespace(
            survival_s=duration_s / 2, fell=True, failure_reason="fell", distance_m=0.0,
            n_strides=0, steady=False, stride_feet=[], stride_end_s=[], stride_times_s=[],
            stride_lengths_m=[],
        )  # fmt: skip

    monkeypatch.setattr(nao_gait, "walk", walk)
    trial = nao_gait.TRIALS["placed"](duration_s=1.0)
    outcome = trial(np.full(trial.box.dim, 0.5), seed=0)
    # NAOSettings.gait "stepping" (not the box's key "placed"), with the box's reflexes
    assert walked == [("stepping", 0.3), ("stepping", 0.3)]
    assert not outcome.success and outcome.reward == pytest.approx(0.5)


def test_a_folder_scored_by_an_older_objective_is_refused():
    cfg = nao_gait.settings(nao_gait.build_parser().parse_args(["--quick"]))
    assert cfg["objective_version"] == nao_gait.OBJECTIVE_VERSION
    old = {k: v for k, v in cfg.items() if k != "objective_version"}  # before 0.3.5
    with pytest.raises(ValueError, match="objective_version None: the folder's gaits were scored"):
        nao_gait.check_settings(old)


def test_a_bad_duration_is_refused_in_one_line(tmp_path, capsys):
    assert nao_gait.main(["--quick", "--duration", "-1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--duration=-1.0: expected a finite number in (0, 3600]" in err[0], err


def test_quick_run_writes_the_gait_it_found_and_how(quick_out):
    found = json.loads((quick_out / "nao_gait.json").read_text())
    assert found["command"].startswith("python -m studies.nao_gait --quick")
    assert found["seed"] == 0 and "jittered" in found["objective"]
    assert set(found["best_gait"]) == set(NAO_STEPPING_GAIT)
    lines = [json.loads(line) for line in (quick_out / "trials.jsonl").read_text().splitlines()]
    assert len(lines) == found["trials"] == 2
    assert set(lines[found["best_trial"]]["physical"]) >= {k for k, _ in nao_gait.SETTINGS}
    # every simulation is counted: 2 walks per gait, the check walk and the centre's 2 walks
    assert found["simulations"] == 2 * 2 + 1 + 2
    assert found["check"]["survival_s"] == pytest.approx(2.0)


def test_the_stepping_gaits_constants_name_the_run_that_found_them():
    from robots.nao import STEPPING_PROVENANCE

    command = STEPPING_PROVENANCE["command"]
    assert command.startswith("python -m studies.nao_gait")
    args = nao_gait.build_parser().parse_args(command.split()[3:])
    assert args.seed == STEPPING_PROVENANCE["seed"] and args.budget >= 1


@pytest.mark.parametrize("study", [nao_gait, design])
def test_a_folder_scored_by_an_older_stride_rule_is_refused_on_resume(study, tmp_path, capsys):
    cfg = study.settings(study.build_parser().parse_args(["--quick"]))
    assert cfg["stride_rule"] == RULE
    study.check_settings(cfg)
    old = {k: v for k, v in cfg.items() if k != "stride_rule"}  # as written before 0.3.4
    with pytest.raises(ValueError, match="stride_rule None: the folder's rewards were scored"):
        study.check_settings(old)


def test_resuming_a_folder_without_the_stride_rule_is_refused_in_one_line(
    quick_out, tmp_path, capsys
):
    old = tmp_path / "old"
    shutil.copytree(quick_out, old)
    stored = json.loads((old / "study.json").read_text())
    del stored["stride_rule"]
    (old / "study.json").write_text(json.dumps(stored))
    before = (old / "trials.jsonl").read_bytes()
    assert nao_gait.main(["--resume", str(old), "--n-jobs", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "stride_rule None" in err[0], err
    assert (old / "trials.jsonl").read_bytes() == before
