"""Robust successes in the studies and the final robustness check (studies/lib/robustness.py)."""

import json
from dataclasses import replace

from robots import Perturbations, TrialSpec
from studies import atlas
from studies.lib import robustness
from studies.lib.trials import RobotTrial

WALKER = (0.0287, 0.1479, 0.9282)  # the NAO walker of tests/robots/test_walk.py


def _easy_trial(**kw):
    # 2 cm in 1.5 s: every perturbed run of the NAO walker gets there (cheap, ~1 s in all)
    spec = TrialSpec(robot="nao", params=WALKER, duration_s=1.5, target_m=0.02, settle_s=0.2, **kw)
    return RobotTrial(spec=spec, quality="speed")


def test_the_check_reruns_each_point_under_the_whole_set():
    out = robustness.check(_easy_trial(), {"best": WALKER, "recommendation": None})
    n = 1 + Perturbations().count()
    assert out["recommendation"] is None and out["best"].endswith(f"/{n}")
    assert n == len(out["runs"]["best"]) == len(out["variants"])
    passed = sum(r["success"] for r in out["runs"]["best"])
    assert out["best"] == f"{passed}/{n}" and passed >= n - 2
    rows = robustness.table(out)
    assert rows[-1] == ("held", out["best"]) and robustness.headers(out) == ("variant", "best")
    # then the held-out set: other kinds and sizes, its own seed, counted in the simulations
    held = out["heldout"]
    h = 1 + robustness.HELDOUT_SET.count()
    assert held["recommendation"] is None and held["best"].endswith(f"/{h}")
    assert out["simulations"] == n + h == n + held["simulations"]
    assert not set(held["variants"]) - {"nominal"} & set(out["variants"])
    assert {"slope +2 deg", "slope -2 deg", "push -0.1 m/s at 0.75 s"} <= set(held["variants"])
    push = next(r for r in held["runs"]["best"] if r["variant"].startswith("push"))
    assert push["survival_s"] >= 0.75 + 0.1 or push["failure_reason"]  # the push was applied
    text = robustness.report(out)
    assert text.startswith(f"robustness: best {out['best']}") and "held-out" in text
    assert f"best {held['best']}" in text.split("held-out")[1]
    assert out["points"] == {"best": list(WALKER), "recommendation": None}


def test_the_held_out_set_shares_no_perturbation_with_the_validated_set():
    from robots.trial import perturbed_specs

    spec = _easy_trial().spec
    validated = dict(perturbed_specs(spec, robustness.CHECK_SET))
    held = dict(perturbed_specs(spec, robustness.HELDOUT_SET))
    for label, run in held.items():
        assert label not in validated
        assert all(run != other for other in validated.values())
    seeds = {robustness.CHECK_SEED, robustness.VALIDATION_SEED, robustness.HELDOUT_SEED}
    assert len(seeds) == 3


def test_a_check_stored_before_the_held_out_set_still_prints():
    old = {"best": "1/1", "runs": {"best": [{"variant": "nominal", "success": True}]}}
    old["variants"] = {"nominal": {"best": True}}
    assert "held-out" not in robustness.report(old)


def test_a_robust_trial_counts_its_simulations_and_stops_at_the_first_failure():
    trial = _easy_trial(robust=robustness.perturbations(True))
    ok = trial(WALKER, seed=0)
    assert ok.metrics["simulations"] == ok.metrics["robust_total"]
    assert ok.success == (ok.metrics["robust_passed"] == 1 + Perturbations().count())
    far = RobotTrial(spec=replace(trial.spec, target_m=5.0), quality="speed")
    standing = far(WALKER, seed=0)  # 5 m in 1.5 s: the nominal run fails
    assert not standing.success and standing.metrics["simulations"] == 1
    records = [{"metrics": ok.metrics}, {"metrics": standing.metrics}, {"metrics": {}}]
    assert robustness.simulations(records) == ok.metrics["simulations"] + 2


def test_atlas_quick_robust_reports_trials_and_simulations(tmp_path):
    out = tmp_path / "run"
    assert (
        atlas.main(["--quick", "--robust", "--out", str(out), "--n-jobs", "1", "--no-progress"])
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads((out / "study.json").read_text())["robust"] is True
    lines = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert summary["simulations"] == sum(r["metrics"]["simulations"] for r in lines)
    assert summary["simulations"] >= summary["trials"] == len(lines)
    assert summary["simulations_total"] >= summary["simulations"] + summary["random_probe"]["draws"]
    assert set(summary["robustness"]) >= {"best", "recommendation", "variants"}


def test_the_best_gait_rerun_writes_filmstrip_animation_and_stride_plot(tmp_path):
    trial = _easy_trial(robust=robustness.perturbations(True))
    gait = atlas.best_gait(trial, {"x": list(WALKER), "index": 7}, tmp_path)
    assert gait["reproduced"]
    for key in ("filmstrip", "torso", "animation", "strides"):
        assert (tmp_path / gait[key].split("/")[-1]).stat().st_size > 1000
    assert gait["animation"].endswith(".gif") and "steady" in gait


def test_a_robust_failure_whose_nominal_run_succeeded_ranks_above_every_nominal_failure():
    from studies.lib.trials import FAILURE_REWARDS, robust_failure_bonus
    from tests.robots.trial_helpers import fake_result

    spec = replace(_easy_trial().spec, robust=robustness.perturbations(True))
    # the NAO walker up for 1.5 s, 0.5 m on (what the rewards read); a nominal failure, and a
    # nominal success whose perturbed runs were not all held
    walk = fake_result(
        survival_s=1.5, distance_m=0.5, speed_mps=0.3, robot="nao", params=WALKER, space="paper"
    )
    standing = replace(walk, robust_success=False, robust_passed=0, robust_total=1)
    fragile = replace(
        standing,
        success=True,
        failure_reason="",
        time_to_target_s=0.1,
        robust_passed=4,
        robust_total=5,
    )
    n = Perturbations().count()
    assert robust_failure_bonus(fragile, spec) == 1.0 + 3 / n
    assert robust_failure_bonus(standing, spec) == 0.0
    trial = RobotTrial(spec=spec, quality="speed", failure_reward="survival_progress")
    assert not trial.outcome(fragile).success
    best_nominal_failure = FAILURE_REWARDS["survival_progress"](standing, 0.02) + 0.0
    assert trial.outcome(fragile).reward > max(best_nominal_failure, spec.duration_s + 1.0)


def test_validation_takes_the_first_candidate_that_holds_every_run_and_runs_no_more(
    scripted_trial,
):
    trial = scripted_trial({0.0: 8, 1.0: 10, 2.0: 10})
    out = robustness.validate(trial, [[0.0], [1.0], [2.0]])
    assert out["chosen"] == 1 and len(out["candidates"]) == 2 and out["simulations"] == 20
    assert out["candidates"][0]["held"] == "8/10" and out["candidates"][0]["failed"] == ["v8", "v9"]
    assert {seed for _, seed in trial.calls} == {robustness.VALIDATION_SEED}
    assert robustness.VALIDATION_SEED != robustness.CHECK_SEED


def test_without_a_candidate_holding_all_validation_takes_the_one_that_held_most_earliest(
    scripted_trial,
):
    out = robustness.validate(scripted_trial({0.0: 7, 1.0: 9, 2.0: 9}), [[0.0], [1.0], [2.0]])
    assert out["chosen"] == 1 and len(out["candidates"]) == 3
    assert robustness.validate(scripted_trial({0.0: 3}), [[0.0]])["chosen"] == 0


def test_validation_runs_the_real_perturbation_set():
    out = robustness.validate(_easy_trial(), [WALKER])
    assert out["chosen"] == 0 and out["simulations"] == 1 + Perturbations().count()
    assert out["candidates"][0]["params"] == list(WALKER)


def test_a_robust_failure_names_the_perturbed_run_that_failed():
    trial = _easy_trial(robust=Perturbations(stop_at_failure=True))
    nominal = _easy_trial().result(WALKER, seed=0)
    assert nominal.success
    runs = (
        {"variant": "nominal", "success": True, "failure_reason": ""},
        {"variant": "friction x0.8", "success": False, "failure_reason": "fell"},
    )
    res = replace(nominal, robust_success=False, robust_passed=1, robust_total=2, robust_runs=runs)
    out = trial.outcome(res)
    assert not out.success and out.metrics["failure_reason"] == "robust: friction x0.8 fell"
    assert trial.outcome(nominal).metrics["failure_reason"] == ""  # a plain success: none
