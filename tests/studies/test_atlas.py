import json
import shutil

import numpy as np
import pytest

from studies import atlas

SUMMARY_KEYS = {
    "robot",
    "optimizer",
    "trials",
    "successes",
    "failures",
    "first_success_trial",
    "handoff_trial",
    "best",
    "wall_s",
}


STUDY, QUICK_ARGS = atlas, ("--n-jobs", "2")  # the quick_run fixture (conftest)


def test_quick_run_writes_the_log_the_summary_and_the_figures(quick_out, quick_summary):
    summary = quick_summary
    assert summary["robot"] == "compliant" and summary["optimizer"] == "hybrid"
    lines = (quick_out / "trials.jsonl").read_text().splitlines()
    assert len(lines) == summary["trials"] == summary["successes"] + summary["failures"]
    assert [json.loads(line)["index"] for line in lines] == list(range(len(lines)))
    for name in ("reward_per_trial.png", "successes_failures.png", "maps.png"):
        assert (quick_out / name).stat().st_size > 1000
    assert summary["random_probe"]["draws"] == 4
    # the options the optimizer ran with, the study's flags resolved into them
    assert summary["options"]["target_success_ratio"] == atlas.DEFAULT_SUCCESS_RATIO
    assert summary["options"]["search_candidates"] == 1 and summary["options"]["x0"] == "random"


def test_a_preset_runs_with_its_own_success_ratio_not_the_flags():
    cfg = {**atlas.settings(atlas.build_parser().parse_args(["--quick"])), "optimizer": "hybrid"}
    cfg["optimizer_options"] = {"preset": "paper"}
    import hybrid

    opt = hybrid.make("hybrid", bounds=[(0, 1)] * 4, **atlas.optimizer_options("hybrid", cfg))
    assert opt.options()["target_success_ratio"] == 1.0  # the paper's, not --success-ratio's 4


def test_resume_of_a_finished_study_runs_no_new_trial(quick_out, capsys):
    before = (quick_out / "trials.jsonl").read_text()
    assert atlas.main(["--resume", str(quick_out), "--n-jobs", "1", "--no-progress"]) == 0
    assert (quick_out / "trials.jsonl").read_text() == before


def test_a_folder_written_before_options_were_added_resumes_with_their_previous_values(
    quick_out, tmp_path, capsys
):
    import shutil

    from studies.lib.learning import LearningRun

    old = tmp_path / "written_by_0.3.7"
    shutil.copytree(quick_out, old)
    manifest = json.loads((old / "manifest.json").read_text())
    options = manifest["identity"]["optimizer"]["options"]
    assert options["region_confirm_trials"] == 40  # a default, not its previous value: stored
    for name in ("region_confirm_trials", "screen_collapse_ratio"):  # added in 0.3.8
        del options[name]
    del options["screen_collapse_unscreened"]  # added in 0.3.9
    (old / "manifest.json").write_text(json.dumps(manifest))
    before = (old / "trials.jsonl").read_text()
    assert atlas.main(["--resume", str(old), "--n-jobs", "1", "--no-progress"]) == 0
    assert (old / "trials.jsonl").read_text() == before
    plan = LearningRun("hybrid", 3, 8, 0)
    resumed = plan.make_optimizer(stored_options=options).config
    assert resumed.region_confirm_trials == 0 and resumed.screen_collapse_ratio == 0.0
    assert resumed.screen_collapse_unscreened is False
    assert plan.make_optimizer().config.region_confirm_trials == 40


def test_a_run_folder_is_never_overwritten(quick_out, capsys):
    before = (quick_out / "study.json").read_text()
    assert atlas.main(["--quick", "--out", str(quick_out), "--n-jobs", "1", "--no-progress"]) == 2
    assert "already holds a study" in capsys.readouterr().err
    assert (quick_out / "study.json").read_text() == before


def test_scheduler_without_dask_is_refused(capsys):
    with pytest.raises(SystemExit):
        atlas.main(["--quick", "--scheduler", "tcp://127.0.0.1:8786"])
    assert "--backend dask" in capsys.readouterr().err


def test_resume_of_a_missing_folder_is_refused(tmp_path, capsys):
    assert atlas.main(["--resume", str(tmp_path / "nowhere")]) == 2
    assert "no such study folder" in capsys.readouterr().err


def test_optimizer_option_values_are_json_literals_else_strings():
    from studies.lib.learning import option_arg

    assert option_arg("sigma0=0.3") == ("sigma0", 0.3)
    assert option_arg("multivariate=true") == ("multivariate", True)
    assert option_arg("popsize=null") == ("popsize", None)
    assert option_arg("optimizer=CMA") == ("optimizer", "CMA")
    assert option_arg('x0="center"') == ("x0", "center")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--optimizer-option", "sigma0"], "expected KEY=VALUE (e.g. sigma0=0.3), got 'sigma0'"),
        (
            ["--optimizer", "cmaes", "--optimizer-option", "sigma=0.3"],
            "--optimizer-option sigma: not an option of 'cmaes'; valid: sigma0, popsize, x0",
        ),
        (
            ["--optimizer", "cmaes", "--optimizer-option", "sigma0=2"],
            "--optimizer-option for 'cmaes': sigma0=2: expected a finite number in (0, 1]",
        ),
        (
            ["--optimizer", "cmaes", "--optimizer-option", "x0=left"],
            "x0='left' is not valid; expected one of ['random', 'center']",
        ),
        (["--optimizer", "nope"], "unknown optimizer 'nope'; valid: "),
    ],
)
def test_bad_optimizer_options_get_a_one_line_error(tmp_path, capsys, argv, message):
    try:
        code = atlas.main(["--quick", "--out", str(tmp_path / "run"), *argv])
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert message in err
    assert not (tmp_path / "run").exists()


def test_the_handoff_is_the_last_one_when_one_was_taken_back():
    from studies.lib.learning import handoff_trial

    phases = ["cmaes"] * 3 + ["region"] * 4 + ["cmaes"] * 2 + ["region"] * 3
    records = [{"index": i, "phase": p} for i, p in enumerate(phases)]
    assert handoff_trial(records) == 9
    assert handoff_trial(records[:7]) == 3
    assert handoff_trial(records[:3]) is None
    assert handoff_trial([{"index": 0, "phase": "qarl"}]) is None


def test_compare_runs_hybrid_the_chosen_optimizer_and_the_installed_peers():
    import hybrid
    from studies.lib.learning import compared_optimizers

    names = compared_optimizers("optuna_tpe" if "optuna_tpe" in hybrid.available() else "random")
    assert names[0] in ("optuna_tpe", "random") and "hybrid" in names
    assert set(hybrid.peers.installed()) <= set(names) and len(set(names)) == len(names)


def test_the_robot_study_runs_the_hybrid_s_search_without_pre_selection_unless_asked():
    cfg = {"optimizer": "hybrid", "handoff_successes": 1, "optimizer_options": {}}
    assert atlas.optimizer_options("hybrid", cfg)["search_candidates"] == 1
    cfg["optimizer_options"] = {"search_candidates": 4}
    assert atlas.optimizer_options("hybrid", cfg)["search_candidates"] == 4
    assert "search_candidates" not in atlas.optimizer_options("cmaes", cfg)
    assert atlas.optimizer_options("hybrid_regions", cfg)["search_candidates"] == 1


def _start_options(argv, name="hybrid"):
    cfg = atlas.settings(atlas.build_parser().parse_args(argv))
    options = atlas.optimizer_options(name, cfg)
    return options.get("x0"), options.get("evaluate_x0")


def test_the_robot_study_starts_the_hybrids_where_cmaes_starts_unless_asked():
    assert _start_options([]) == ("random", False)
    assert _start_options(["--x0", "center"]) == ("center", True)
    assert _start_options(["--compare"], "hybrid_regions") == ("random", False)
    for other in ("cmaes", "qarl", "random"):
        assert _start_options(["--compare"], other) == (None, None)
    # --optimizer-option x0 is a start as --x0 gives it
    assert _start_options(["--optimizer-option", "x0=center"]) == ("center", True)
    # ... and one that contradicts --x0 is refused, naming both
    with pytest.raises(ValueError, match="--x0 center and --optimizer-option x0='random'"):
        _start_options(["--x0", "center", "--optimizer-option", "x0=random"])
    assert _start_options(["--optimizer-option", "evaluate_x0=true"]) == ("random", True)
    # --x0 with no hybrid in the study is refused, as the other hybrid-only flags are
    with pytest.raises(ValueError, match="--x0 center: no run of this study takes it"):
        _start_options(["--optimizer", "cmaes", "--x0", "center"], "cmaes")
    assert _start_options(["--optimizer", "cmaes", "--compare", "--x0", "center"]) == (
        "center",
        True,
    )
    # a study stored before --x0 (no "x0" in its settings): the hybrid's own start, the centre
    cfg = atlas.settings(atlas.build_parser().parse_args([]))
    del cfg["x0"]
    assert "x0" not in atlas.optimizer_options("hybrid", cfg)


def _ratio(argv, name="hybrid"):
    cfg = atlas.settings(atlas.build_parser().parse_args(argv))
    return atlas.optimizer_options(name, cfg).get("target_success_ratio")


def test_the_robot_study_aims_the_hybrids_at_its_success_ratio():
    assert _ratio([]) == 4.0 == _ratio(["--compare"], "hybrid_regions")
    assert _ratio(["--success-ratio", "6"]) == 6.0
    for other in ("cmaes", "qarl", "random"):
        assert _ratio(["--compare"], other) is None
    assert _ratio(["--optimizer-option", "target_success_ratio=3"]) == 3
    with pytest.raises(ValueError, match="--success-ratio 5 and --optimizer-option"):
        _ratio(["--success-ratio", "5", "--optimizer-option", "target_success_ratio=3"])
    with pytest.raises(ValueError, match="--success-ratio -1: expected a number > 0"):
        _ratio(["--success-ratio", "-1"])
    # a study stored before --success-ratio: the optimizer's own target
    cfg = atlas.settings(atlas.build_parser().parse_args([]))
    del cfg["success_ratio"]
    assert "target_success_ratio" not in atlas.optimizer_options("hybrid", cfg)


def test_from_cmaes_s_start_the_hybrid_asks_cmaes_s_trials_until_its_first_success():
    import hybrid

    cfg = atlas.settings(atlas.build_parser().parse_args([]))
    bounds = [(0.0, 1.0)] * 4
    hyb = hybrid.make("hybrid", bounds=bounds, seed=5, **atlas.optimizer_options("hybrid", cfg))
    plain = hybrid.make("cmaes", bounds=bounds, seed=5)
    for _ in range(4):  # batches of failures, each rewarded by its distance from a corner
        asked = hyb.ask(8)
        assert np.array_equal(asked, plain.ask(8))
        outcomes = [hybrid.Outcome(False, -float(np.sum(x**2))) for x in asked]
        hyb.tell(asked, outcomes)
        plain.tell(asked, outcomes)
    assert hyb.status()["phase"] == "cmaes"


def test_options_reach_the_optimizer_and_the_plan_reaches_it_too(tmp_path):
    pytest.importorskip("nevergrad")
    out = tmp_path / "ng"
    code = atlas.main(
        [
            "--quick",
            "--out",
            str(out),
            "--n-jobs",
            "1",
            "--no-progress",
            "--probe",
            "0",
            "--optimizer",
            "nevergrad",
            "--batch-size",
            "4",
            "--optimizer-option",
            "optimizer=CMA",
        ]
    )
    assert code == 0
    study = json.loads((out / "study.json").read_text())
    assert study["optimizer_options"] == {"optimizer": "CMA"} and study["batch_size"] == 4
    checkpoint = json.loads((out / "checkpoint.json").read_text())["optimizer"]
    assert checkpoint["options"] == {"optimizer": "CMA"}
    assert checkpoint["plan"] == {"budget": 8, "batch_size": 4}
    assert [
        json.loads(line)["batch"] for line in (out / "trials.jsonl").read_text().splitlines()
    ] == [0] * 4 + [1] * 4


@pytest.mark.parametrize(
    "text, seeds", [("0-4", [0, 1, 2, 3, 4]), ("3,1,7", [3, 1, 7]), ("2-2", [2])]
)
def test_seed_lists_are_ranges_or_lists(text, seeds):
    from studies.lib import common

    assert common.seed_list(text) == seeds


@pytest.mark.parametrize("text", ["4-2", "1,1", "-1", "a-b", "", "2"])
def test_bad_seed_lists_are_refused(text):
    import argparse

    from studies.lib import common

    with pytest.raises(argparse.ArgumentTypeError, match="expected"):
        common.seed_list(text)


def test_seed_spread_counts_a_run_without_success_as_censored():
    row = {"successes": 0, "failures": 10, "best_speed_mps": None, "simulations": 10}
    rows = {
        "0": {**row, "first_success_trial": 4, "successes": 6, "best_speed_mps": 0.3},
        "1": {**row, "first_success_trial": None},
        "2": {**row, "first_success_trial": 8, "successes": 2, "best_speed_mps": 0.1},
    }
    spread = atlas.seed_spread(rows, budget=10)
    first = {"median": 8.0, "min": 4, "max": 11, "censored_at": 11}
    assert spread["first_success_trial"] == first
    assert spread["successes"]["median"] == 2.0
    assert spread["best_speed_mps"] == {"median": 0.2, "min": 0.1, "max": 0.3}
    assert spread["runs_without_success"] == 1
    seeds = {"seeds": [0, 1, 2], "spread": {"hybrid": spread}}
    assert "8 [4, none]" in atlas.seeds_table(seeds)  # the run without a success: "none"
    two = {k: rows[k] for k in ("0", "1")}  # 4 and none: the median is not 7.5, it is unknown
    assert atlas.seed_spread(two, budget=10)["first_success_trial"]["median"] is None
    rows["2"]["first_success_trial"] = None
    assert atlas.seed_spread(rows, budget=10)["first_success_trial"]["median"] is None
    assert "none in budget [4, none]" in atlas.seeds_table(
        {**seeds, "spread": {"hybrid": atlas.seed_spread(rows, budget=10)}}
    )
    rows["0"]["first_success_trial"] = None  # no seed found one: not "[11, 11]"
    table = atlas.seeds_table({**seeds, "spread": {"hybrid": atlas.seed_spread(rows, budget=10)}})
    assert "none in budget " in table and "11" not in table.split("\n", 3)[3]


def test_compare_with_limits_the_compared_optimizers():
    cfg = {"optimizer": "hybrid", "compare": True, "compare_with": ["cmaes", "hybrid"]}
    assert atlas.run_names(cfg) == ["hybrid", "cmaes"]
    assert atlas.run_names({**cfg, "compare": False}) == ["hybrid"]


class _Candidates:
    def __init__(self, rows):
        self.rows = rows

    def recommendations(self, k):
        return np.array(self.rows[:k], dtype=float)

    def to_unit(self, X):
        return np.asarray(X, dtype=float)


def test_each_validated_candidate_gets_its_clearance_from_the_failed_trials(
    scripted_trial, quick_summary
):
    trial = scripted_trial({0.0: 8, 1.0: 8})
    records = [
        {"unit": [-1.0], "success": False},
        {"unit": [0.0], "success": True},
        {"unit": [3.0], "success": False},
    ]
    out = atlas.validate_recommendation(
        trial, _Candidates([[0.0], [1.0]]), {"validate": 4}, {"recommendation": [0.0]}, records
    )
    assert [c["clearance"] for c in out["candidates"]] == [1.0, 2.0]
    lines = atlas.report({**quick_summary, "validation": out}).splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("candidate"))
    assert "clearance" in lines[header]
    assert lines[header + 2].split()[-2:] == ["1", "yes"]  # the first, on a tie of held runs
    assert lines[header + 3].split()[-1] == "2"


def test_validate_replaces_the_recommendation_by_the_candidate_that_held_all(scripted_trial):
    summary = {"recommendation": [0.0]}
    trial = scripted_trial({0.0: 8, 1.0: 10})
    out = atlas.validate_recommendation(
        trial, _Candidates([[0.0], [1.0]]), {"validate": 4}, summary
    )
    assert out["chosen"] == 1 and summary["recommendation"] == [1.0]
    for cfg, rows in (
        ({"validate": 0}, [[0.0], [1.0]]),
        ({}, [[0.0], [1.0]]),
        ({"validate": 4}, [[0.0]]),
    ):
        kept = {"recommendation": [0.0]}  # off, a study stored before --validate, one candidate
        assert atlas.validate_recommendation(trial, _Candidates(rows), cfg, kept) is None
        assert kept["recommendation"] == [0.0]


_OTHER_COMPLIANT = "['compliant_damped', 'compliant_ground']"


@pytest.mark.parametrize(
    "value,message",
    [
        ("nope", f"--check-robot 'nope': expected one of {_OTHER_COMPLIANT} (the registered"),
        ("compliant", f"--check-robot 'compliant': expected one of {_OTHER_COMPLIANT}"),
        ("nao", "other than --robot compliant with its parameter space 'report')"),
        (",", "--check-robot ',': expected comma-separated robot names"),
        ("compliant_damped --robot nao", "expected nothing: no other robot has that space"),
    ],
)
def test_a_bad_check_robot_gets_a_one_line_error(tmp_path, capsys, value, message):
    value, *rest = value.split()
    argv = ["--quick", "--out", str(tmp_path / "run"), "--check-robot", value, *rest]
    code = atlas.main(argv)
    assert code == 2
    assert message in capsys.readouterr().err.strip().splitlines()[-1]
    assert not (tmp_path / "run").exists()


def test_the_check_on_another_robot_runs_the_same_points_there(quick_out, monkeypatch):
    from robots import registry

    built = []
    damped = registry.ROBOTS["compliant_damped"]
    monkeypatch.setitem(registry.ROBOTS, "compliant_damped", lambda: built.append(1) or damped())
    cfg = json.loads((quick_out / "study.json").read_text())
    walker = [0.16817794095601424, 0.09467207905932151, 0.26307656905915433, 0.17081585541086208]
    summary = {"best": None, "recommendation": walker}
    other = atlas.check_on_robot(cfg, "compliant_damped", summary)
    assert built and other["best"] is None
    assert other["points"]["recommendation"] == walker
    assert other["recommendation"].endswith("/10") and other["heldout"]["recommendation"]
    assert other["simulations"] == 21
    main = {**other, "robots": {"compliant_damped": other}}
    text = atlas.report(
        {**json.loads((quick_out / "summary.json").read_text()), "robustness": main}
    )
    assert f"on robot compliant_damped: recommendation {other['recommendation']}" in text


def test_a_resume_may_add_robots_to_the_final_check(quick_out, tmp_path, capsys):
    folder = tmp_path / "study"
    shutil.copytree(quick_out, folder)
    study = folder / "study.json"
    old = json.loads(study.read_text())
    del old["check_robots"], old["arguments"]["check_robot"]  # as written before --check-robot
    study.write_text(json.dumps(old))
    before = (folder / "trials.jsonl").read_text()
    argv = ["--resume", str(folder), "--check-robot", "compliant_damped,compliant_damped"]
    assert atlas.main([*argv, "--n-jobs", "1", "--no-progress"]) == 0
    assert (folder / "trials.jsonl").read_text() == before
    robots = json.loads((folder / "summary.json").read_text())["robustness"]["robots"]
    assert list(robots) == ["compliant_damped"]  # named twice, checked once
    out = capsys.readouterr().out
    assert "on robot compliant_damped: nothing to re-run (no success, no recommendation)" in out
    stored = json.loads(study.read_text())  # the folder says what was run
    assert stored["check_robots"] == ["compliant_damped"]
    assert stored["arguments"]["check_robot"] == "compliant_damped,compliant_damped"
    assert stored == {
        **old,
        "check_robots": stored["check_robots"],
        "arguments": stored["arguments"],
    }
    assert atlas.main(["--resume", str(folder), "--n-jobs", "1", "--no-progress"]) == 0
    robots = json.loads((folder / "summary.json").read_text())["robustness"]["robots"]
    assert list(robots) == ["compliant_damped"]  # a later resume checks what the folder says


def test_a_preset_keeps_its_own_success_ratio():
    import hybrid

    cfg = atlas.settings(atlas.build_parser().parse_args(["--optimizer-option", "preset=paper"]))
    opt = hybrid.make(
        "hybrid", bounds=[(0.0, 1.0)] * 4, seed=0, **atlas.optimizer_options("hybrid", cfg)
    )
    assert opt.config.target_success_ratio == 1.0 and opt.config.handoff_successes == 3


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--compare-with", "cmaes"], "--compare-with 'cmaes': needs --compare"),
        (["--optimizer", "cmaes", "--success-ratio", "5"], "--success-ratio 5.0: no run"),
        (["--optimizer", "cmaes", "--handoff-successes", "3"], "--handoff-successes 3: no run"),
        (["--seeds", "0-5000"], "expected at most 1000 seeds"),
        (["--n-jobs", "100000"], "expected at most"),
    ],
)
def test_a_flag_no_run_takes_or_a_runaway_value_is_refused_before_the_folder(
    tmp_path, capsys, argv, message
):
    out = tmp_path / "study"
    with pytest.raises(SystemExit):  # argparse's errors exit 2
        code = atlas.main([*argv, "--quick", "--out", str(out)])
        raise SystemExit(code)
    last = capsys.readouterr().err.strip().splitlines()[-1]  # argparse prints its usage first
    assert last.startswith("python -m studies.atlas: error:") and message in last, last
    assert not out.exists()


def test_a_study_without_a_success_says_the_check_has_nothing_to_re_run(capsys):
    out = atlas.check_robustness(None, {"best": None, "recommendation": None})
    assert out["best"] is None and out["recommendation"] is None and out["simulations"] == 0
    said = capsys.readouterr()
    assert "nothing to re-run" in said.out + said.err and "re-running" not in said.out + said.err
