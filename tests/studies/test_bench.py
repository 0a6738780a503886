import json
import math
from dataclasses import replace

import pytest

from studies import bench
from studies.bench.config import DEFAULT_OPTIMIZERS, LearningConfig, SpeedConfig, default_optimizers
from studies.bench.learning import RunSummary, all_runs, censored_median, learning_run, summarise
from studies.bench.targets import learning_verdicts, speed_verdicts

OPTIMIZERS = default_optimizers()  # the built-ins and the installed peers
LEARNING_KEYS = {
    "first_success_median",
    "failure_share",
    "best_quality_median",
    "recommendation_quality_median",
}


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "bench.json"
    code = bench.main(["--suite", "all", "--quick", "--robots", "nao", "--json", str(path)])
    return code, path, json.loads(path.read_text())


def _positive(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def test_quick_run_writes_every_per_robot_figure_finite_and_positive(quick_report):
    code, _, report = quick_report
    assert code == 0
    for key in bench.PER_ROBOT_KEYS:
        assert set(report[key]) == {"nao"}, key
        assert _positive(report[key]["nao"]), (key, report[key])
    assert _positive(report["decision_candidates_per_s"])
    assert _positive(report["som_update_us"])
    details = report["speed_details"]["nao"]
    assert details["physics_steps_per_s"] == max(details["physics_hold"].values())
    assert math.isfinite(details["trial_overhead_us_per_step"])  # may be < 0 on a noisy machine
    assert _positive(details["reflexes_us_per_step"])
    assert details["parallel"]["cores"] >= 1


def test_quick_run_scaling_rows_cover_the_configured_sizes(quick_report):
    _, _, report = quick_report
    quick = SpeedConfig.quick()
    scaling = report["scaling"]
    sizes = [r["neurons"] for r in scaling["decision_by_map_size"]]
    assert sizes == [side**3 for side in quick.map_sides]
    assert [r["dim"] for r in scaling["decision_by_dim"]] == list(quick.decision_dims)
    assert [r["joints"] for r in scaling["chain_steps_per_s"]] == list(quick.chain_links)
    rows = scaling["decision_by_map_size"] + scaling["decision_by_dim"]
    assert all(_positive(r["candidates_per_s"]) for r in rows)
    assert all(_positive(r["steps_per_s"]) for r in scaling["chain_steps_per_s"])


def test_quick_run_learning_layout_and_plot(quick_report):
    _, path, report = quick_report
    quick = LearningConfig.quick()
    assert set(report["learning"]) == set(OPTIMIZERS)
    for opt, by_dim in report["learning"].items():
        assert set(by_dim) == {str(d) for d in quick.dims}
        for summary in by_dim.values():
            assert LEARNING_KEYS <= set(summary)
            assert 0.0 <= summary["failure_share"] <= 1.0
            assert 0.0 <= summary["best_quality_median"] <= 1.0
            first = summary["first_success_median"]
            assert first is None or 1 <= first <= quick.budget
    assert len(report["learning_runs"]) == len(OPTIMIZERS) * len(quick.dims) * quick.seeds
    plot = path.with_name("bench_learning.png")
    assert report["learning_plot"] == str(plot) and plot.stat().st_size > 1000


def test_quick_run_reports_a_verdict_per_target(quick_report):
    _, _, report = quick_report
    targets = {(t["target"], t["scope"]) for t in report["targets"]}
    assert ("trial_vs_physics", "nao") in targets
    assert ("parallel_efficiency", "nao") in targets
    assert ("decision_candidates_per_s", "125 neurons, dim 3") in targets
    assert ("failure_share hybrid / cmaes", "dim 2") in targets
    assert report["meta"]["loadavg_before"] and report["meta"]["loadavg_after"]


def test_learning_runs_are_deterministic():
    config = LearningConfig(
        optimizers=("hybrid",), landscapes=("band",), dims=(3,), seeds=1, budget=24
    )
    assert learning_run("hybrid", "band", 3, 5, config) == learning_run(
        "hybrid", "band", 3, 5, config
    )


def test_learning_results_do_not_depend_on_n_jobs():
    config = LearningConfig(
        optimizers=("qarl", "cmaes"), landscapes=("band",), dims=(2,), seeds=2, budget=16
    )
    assert all_runs(config) == all_runs(replace(config, n_jobs=2))


def test_censored_median_treats_no_success_as_later_than_the_budget():
    assert censored_median([3, 5, None]) == 5.0
    assert censored_median([3, None, None]) is None
    assert censored_median([2, 4]) == 3.0


def test_summarise_pools_failures_over_trials():
    runs = [
        RunSummary("x", "band", 2, 0, 10, 9, 4, 0.5, 0.4),
        RunSummary("x", "band", 2, 1, 30, 30, None, 0.0, 0.0),
    ]
    s = summarise(runs)
    assert s["failure_share"] == pytest.approx(39 / 40)
    assert s["first_success_median"] is None
    assert s["best_quality_median"] == pytest.approx(0.25)
    assert s["success_rate"] == 0.5


def _learning(hybrid_share, hybrid_first, cmaes_share, cmaes_first):
    def row(share, first):
        return {"2": {"failure_share": share, "first_success_median": first}}

    return {"hybrid": row(hybrid_share, hybrid_first), "cmaes": row(cmaes_share, cmaes_first)}


def test_learning_targets_compare_hybrid_with_cmaes():
    share, first = learning_verdicts(_learning(0.2, 10.0, 0.5, 12.0))
    assert share.met and share.value == pytest.approx(0.4)
    assert first.met and first.value == -2.0
    share, first = learning_verdicts(_learning(0.3, 20.0, 0.5, 12.0))
    assert share.met is False and first.met is False
    _, first = learning_verdicts(_learning(0.3, None, 0.5, 12.0))
    assert first.met is False
    _, first = learning_verdicts(_learning(0.3, 40.0, 0.5, None))
    assert first.met is True
    _, first = learning_verdicts(_learning(0.3, None, 0.5, None))
    assert first.met is None and first.label == "n/a"


def test_learning_targets_check_the_best_quality_and_the_best_peer_of_the_run():
    learning = {
        "hybrid": {
            "3": {"failure_share": 0.2, "first_success_median": 30.0, "best_quality_median": 0.985}
        },
        "cmaes": {
            "3": {"failure_share": 0.5, "first_success_median": 60.0, "best_quality_median": 1.0}
        },
        "hybrid_regions": {"3": {"failure_share": 0.1, "first_success_median": 5.0}},
        "nevergrad": {"3": {"failure_share": 0.25, "first_success_median": 25.0}},
        "random": {"3": {"failure_share": 0.9, "first_success_median": None}},
    }
    verdicts = {v.target: v for v in learning_verdicts(learning)}
    assert verdicts["best_quality hybrid / cmaes"].met  # 0.985 >= 0.98
    share = verdicts["failure_share hybrid - nevergrad"]  # hybrids are not peers
    assert share.met and share.value == pytest.approx(-0.05)
    first = verdicts["first_success hybrid - nevergrad"]
    assert first.met is False and first.value == 5.0
    learning["hybrid"]["3"]["best_quality_median"] = 0.97
    learning["random"]["3"]["failure_share"] = 0.15
    verdicts = {v.target: v for v in learning_verdicts(learning)}
    assert verdicts["best_quality hybrid / cmaes"].met is False
    assert verdicts["failure_share hybrid - random"].met is False


def test_speed_targets_use_the_issue_thresholds():
    verdicts = speed_verdicts(
        {
            "trial_vs_physics": {"nao": 0.9, "compliant": 0.8},
            "parallel_efficiency": {"nao": 0.95},
            "decision_candidates_per_s": 5e5,
        }
    )
    labels = {(v.target, v.scope): v.label for v in verdicts}
    assert labels[("trial_vs_physics", "nao")] == "PASS"
    assert labels[("trial_vs_physics", "compliant")] == "MISS"
    assert labels[("parallel_efficiency", "nao")] == "PASS"
    assert labels[("decision_candidates_per_s", "125 neurons, dim 3")] == "MISS"


@pytest.mark.parametrize(
    "changes, message",
    [
        (
            {"robots": ("nao", "atlas")},
            "unknown name 'atlas'; valid: compliant, compliant_damped, compliant_ground, nao",
        ),
        ({"repeats": 0}, "repeats=0"),
        ({"probe_duration_s": float("nan")}, "probe_duration_s=nan"),
        ({"chain_links": ()}, "chain_links"),
    ],
)
def test_speed_config_names_the_bad_value(changes, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        SpeedConfig(**changes)


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"optimizers": ("hybrid", "sgd")}, "unknown name 'sgd'"),
        ({"landscapes": ("moon",)}, "valid: ball, band, coins, edge, ellipsoid, islands"),
        ({"dims": (1, 3)}, r"dim 1 outside \[2, 10\]"),
        ({"dims": (2, 0)}, r"LearningConfig.dims\[1\]=0: expected an int >= 1"),
        ({"budget": 0}, "budget=0"),
        ({"n_jobs": 0}, r"n_jobs=0: expected -1 \(all cores\)"),
    ],
)
def test_learning_config_names_the_bad_value(changes, message):
    with pytest.raises(ValueError, match=message):
        LearningConfig(**changes)


def test_cli_refuses_an_unknown_robot(capsys):
    with pytest.raises(SystemExit) as exc:
        bench.main(["--suite", "speed", "--robots", "nao,atlas"])
    assert exc.value.code == 2
    assert "valid: compliant, compliant_damped, compliant_ground, nao" in capsys.readouterr().err


@pytest.mark.parametrize(
    "option, text, expected",
    [
        ("--instances", "9-2", "a range A-B with A <= B"),
        ("--instances", "2-", "a range A-B with A <= B"),
        ("--dims", "9-2", "comma-separated integers"),
    ],
)
def test_cli_names_a_bad_range_or_list_and_what_is_expected(capsys, option, text, expected):
    with pytest.raises(SystemExit) as exc:
        bench.build_parser().parse_args(["--suite", "coco", option, text])
    assert exc.value.code == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"argument {option}: expected" in error and expected in error
    assert error.endswith(f"got {text!r}")


def test_cli_applies_seeds_and_budget_to_the_learning_suite():
    args = bench.build_parser().parse_args(
        ["--suite", "learning", "--seeds", "12", "--budget", "100", "--dims", "2,10"]
    )
    speed, learning = bench.make_configs(args)
    assert speed is None
    assert (learning.seeds, learning.budget, learning.dims) == (12, 100, (2, 10))


def test_the_learning_suite_includes_the_installed_peers():
    import hybrid

    assert LearningConfig().optimizers == DEFAULT_OPTIMIZERS + tuple(hybrid.peers.installed())
    for module, name in (("optuna", "optuna_tpe"), ("nevergrad", "nevergrad")):
        try:
            __import__(module)
        except ImportError:
            continue
        assert name in LearningConfig().optimizers


def test_cli_picks_the_learning_optimizers():
    args = bench.build_parser().parse_args(["--suite", "learning", "--optimizers", "hybrid,random"])
    assert bench.make_configs(args)[1].optimizers == ("hybrid", "random")
    args = bench.build_parser().parse_args(["--suite", "learning", "--optimizers", "sgd"])
    with pytest.raises(ValueError, match="unknown name 'sgd'"):
        bench.make_configs(args)


def test_quick_run_judges_the_median_of_repeats_and_reports_the_spread(quick_report):
    _, _, report = quick_report
    spread = report["spread"]
    for figure in ("trial_vs_physics", "parallel_efficiency"):
        low, high = spread[figure]["nao"]
        assert low <= report[figure]["nao"] <= high, figure
    low, high = spread["decision_candidates_per_s"]
    assert low <= report["decision_candidates_per_s"] <= high
    assert report["speed_details"]["nao"]["parallel"]["repeats"] == SpeedConfig.quick().repeats


def test_an_islands_run_says_whether_its_best_success_is_on_the_best_island():
    from studies.bench.learning import group
    from studies.bench.tables import regions_table

    config = replace(LearningConfig.quick(), budget=120)
    runs = [learning_run("hybrid", "islands", 2, seed, config) for seed in (0, 1)]
    # measured: seed 0's best is on the best island (0.996), seed 1's on the 0.7 one (0.697)
    assert [r.best_region for r in runs] == [True, False]
    table = regions_table(group(runs, by_landscape=True))
    assert "best on the best island" in table and "1 / 2" in table


def test_coco_targets_compare_hybrid_with_pycma_and_the_best_peer():
    from studies.bench.targets import coco_verdicts

    def row(share, first, gap):
        return {"failure_share": share, "first_success_median": first, "best_log10_gap_median": gap}

    coco = {
        "hybrid": {"2": row(0.2, 20.0, 1.0), "10": row(0.7, 150.0, None)},
        "pycma_penalty": {"2": row(0.5, 30.0, 0.9), "10": row(0.8, 160.0, 3.0)},
        "nevergrad": {"2": row(0.3, 10.0, 0.5), "10": row(0.9, None, 2.5)},
    }
    verdicts = {(v.target, v.scope): v for v in coco_verdicts(coco, "pycma_penalty")}
    assert verdicts[("failure_share hybrid / pycma_penalty", "dim 2")].met  # 0.4 <= 0.5
    assert verdicts[("failure_share hybrid / pycma_penalty", "dim 10")].met  # <= 1 at dim 10
    gap = verdicts[("best_log10_gap hybrid - pycma_penalty", "dim 2")]
    assert gap.met is False and gap.value == pytest.approx(0.1)
    assert verdicts[("best_log10_gap hybrid - pycma_penalty", "dim 10")].met is None
    assert verdicts[("first_success hybrid - nevergrad", "dim 2")].met is False
    assert verdicts[("first_success hybrid - nevergrad", "dim 10")].met is True  # censored peer
    assert coco_verdicts({"hybrid": coco["hybrid"]}, "pycma_penalty") == []
