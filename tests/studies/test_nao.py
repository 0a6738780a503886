import json

import numpy as np
import pytest

from studies import nao
from studies.lib import figures
from studies.lib import paper_runs as pr
from tests.studies import paper_helpers

SUMMARY_KEYS, SEEDS = paper_helpers.SUMMARY_KEYS, paper_helpers.SEEDS  # the quick_summary fixture
VARIANT_KEYS = {
    "trials",
    "successes",
    "failures",
    "final_ratio",
    "mean_ratio_late",
    "final_vigilance",
    "best_efficiency",
    "recommendation",
}
FIGURES = ("fig8_rewards.png", "fig9_success_maps.png", "fig10_ratio.png")


STUDY, QUICK_ARGS = nao, ("--backend", "sequential")  # the quick_run fixture (conftest)


def test_quick_run_writes_the_summary_the_table_and_the_figures(quick_out, quick_summary):
    summary = quick_summary
    assert sorted(summary["seeds"]) == [str(s) for s in SEEDS]
    for seed in SEEDS:
        per_seed = summary["seeds"][str(seed)]
        assert set(per_seed["variants"]) == set(nao.VARIANTS)
        assert per_seed["neurons"]["method"] == "nearest"
        for name, v in per_seed["variants"].items():
            assert VARIANT_KEYS <= set(v)
            assert v["trials"] == 6 == v["successes"] + v["failures"]
            lines = (quick_out / f"seed{seed}" / name / "trials.jsonl").read_text().splitlines()
            assert len(lines) == 6
            # batch 1 (the paper's loop): every trial is its own batch
            assert [json.loads(line)["batch"] for line in lines] == list(range(6))
    assert summary["box"]["trials"] == 3
    rows = {r["quantity"]: r for r in summary["table"]}
    assert "change in successes with QARL, fixed vigilance (%)" in rows
    ratio = rows["N_s/N_f, fixed s_vig = -0.15 (mean from trial 3)"]
    assert len(ratio["values"]) == len(SEEDS)
    # the quick run's proxy calls every neuron succeeding: no count row
    assert "cause: succeeding neurons, QARL map minus no-QARL map" not in rows
    assert "cause: 10th-percentile succeeding neuron's efficiency, QARL vs not (%)" in rows
    for name in FIGURES:
        assert (quick_out / name).stat().st_size > 1000


def test_the_seeds_are_different_runs(quick_out):
    xs = [
        [
            json.loads(line)["x"]
            for line in (quick_out / f"seed{seed}" / "qarl_fixed" / "trials.jsonl")
            .read_text()
            .splitlines()
        ]
        for seed in SEEDS
    ]
    assert xs[0] != xs[1]


def test_the_variants_are_the_papers_options(quick_out):
    for name, (qarl, adaptive) in nao.VARIANTS.items():
        options = json.loads((quick_out / "seed1" / name / "manifest.json").read_text())[
            "identity"
        ]["optimizer"]["options"]
        assert options["adaptive_reward"] is qarl and options["adaptive_vigilance"] is adaptive
        assert options["vigilance"] == (0.0 if adaptive else -0.15)
        assert options["map_shape"] == [5, 5, 5]
        assert (options["rho_min"], options["rho_max"]) == (0.1, 2.5)


def test_same_seed_same_trials(quick_out, tmp_path):
    again = tmp_path / "again"
    assert (
        nao.main(["--quick", "--out", str(again), "--backend", "sequential", "--no-progress"]) == 0
    )
    for name in nao.VARIANTS:
        for seed in SEEDS:
            log = f"seed{seed}/{name}/trials.jsonl"
            xs = [json.loads(line)["x"] for line in (quick_out / log).read_text().splitlines()]
            ys = [json.loads(line)["x"] for line in (again / log).read_text().splitlines()]
            assert xs == ys


def test_resume_of_a_finished_study_runs_no_new_trial(quick_out):
    logs = [quick_out / f"seed{s}" / n / "trials.jsonl" for s in SEEDS for n in nao.VARIANTS]
    before = [log.read_text() for log in logs]
    assert nao.main(["--resume", str(quick_out), "--backend", "sequential", "--no-progress"]) == 0
    assert before == [log.read_text() for log in logs]


def test_resume_refuses_another_study(tmp_path, capsys):
    (tmp_path / "study.json").write_text(json.dumps({"study": "atlas"}))
    assert nao.main(["--resume", str(tmp_path)]) == 2
    assert "not nao" in capsys.readouterr().err


def test_bad_options_are_refused(capsys):
    with pytest.raises(SystemExit):
        nao.main(["--neuron-eval", "guess"])
    assert "trial" in capsys.readouterr().err
    assert nao.main(["--duration", "-1", "--out", "unused"]) == 2
    assert "duration_s=-1.0: expected a finite number in (0, 3600]" in capsys.readouterr().err
    assert not __import__("pathlib").Path("unused").exists()


def test_gait_option_runs_the_nao_with_that_gait_table_and_the_default_stores_none():
    from robots.nao import NAO_BALANCED_WALKER
    from studies.lib.trials import NAOGaitTrial, RobotTrial

    default = nao.settings(nao.build_parser().parse_args([]))
    assert "gait" not in default  # folders written before --gait keep their identity
    assert type(nao.make_trial(default)) is RobotTrial
    cfg = nao.settings(nao.build_parser().parse_args(["--gait", "balanced"]))
    trial = nao.make_trial(cfg)
    assert cfg["gait"] == "balanced" and isinstance(trial, NAOGaitTrial)
    # the study's 20 s trial: the balanced gait's walker reaches the target; the default gait
    # walks the same point differently
    balanced = trial(NAO_BALANCED_WALKER, 0)
    assert balanced.success
    walked = nao.make_trial(default)(NAO_BALANCED_WALKER, 0).metrics["distance_m"]
    assert walked != pytest.approx(balanced.metrics["distance_m"])
    with pytest.raises(SystemExit):
        nao.build_parser().parse_args(["--gait", "magic"])


# ------------------------------------------------------------- the statistics, synthetic
def _records(successes, etas=None):
    etas = etas or [0.0] * len(successes)
    rng = np.random.default_rng(0)
    return [
        {
            "index": i,
            "success": s,
            "reward": e if s else 1.0,
            "unit": rng.random(3).tolist(),
            "metrics": {"efficiency": e if s else None},
        }
        for i, (s, e) in enumerate(zip(successes, etas))
    ]


def test_ratio_stats_counts_and_late_mean():
    recs = _records([False, True] * 60 + [True] * 10)
    stats = pr.ratio_stats(recs, after=100)
    assert stats["successes"] == 70 and stats["failures"] == 60
    assert stats["final_ratio"] == pytest.approx(70 / 60)
    series = pr.ratio_series(recs)
    assert stats["mean_ratio_late"] == pytest.approx(np.nanmean(series[100:]))
    assert pr.ratio_stats(_records([True, True]))["final_ratio"] is None


def test_neuron_efficiency_failing_neurons_count_zero_for_best_and_apart_for_worst():
    evals = [
        {"success": True, "efficiency": 0.02},
        {"success": True, "efficiency": 0.05},
        {"success": False, "efficiency": 0.0},
    ]
    stats = pr.neuron_efficiency(evals)
    assert stats == {
        "neurons": 3,
        "succeeding": 2,
        "failing": 1,
        "best": 0.05,
        "worst_succeeding": 0.02,
        "p10_succeeding": pytest.approx(0.023),  # 10th percentile of the succeeding 0.02, 0.05
        "mean": pytest.approx(0.07 / 3),
    }
    assert pr.relative_change(0.08, 0.05) == pytest.approx(0.6)
    assert pr.relative_change(None, 0.05) is None


def test_the_succeeding_neuron_row_counts_neurons_run_as_trials_and_names_a_map_without_one():
    def evals(effs):  # 0 = a neuron whose trial failed
        return [{"success": e > 0, "efficiency": e} for e in effs]

    cfg = {"neuron_eval": "trial"}
    on, off = nao.NEURON_PAIR
    gains = nao._neuron_gains(cfg, {on: evals([0.1, 0.2, 0.3, 0.0]), off: evals([0.1, 0.0])})
    assert gains["p10_gain"] == pytest.approx(0.12 / 0.1 - 1)  # p10 of 0.1..0.3 is 0.12
    skipped = nao._neuron_gains(cfg, {on: evals([0.2]), off: None})
    seeds = {"0": {"neurons": gains}, "1": {"neurons": skipped}}
    values = {
        k: [nao._succeeding(s["neurons"]["maps"][n]) for n in (on, off)] for k, s in seeds.items()
    }
    rows = nao._succeeding_rows({"settings": cfg}, lambda key: [tuple(values[k]) for k in seeds])
    assert rows[0]["values"] == [2, None]
    assert "3 vs 1" in rows[0]["note"] and "1 vs no map" in rows[0]["note"]
    assert nao._succeeding_rows({"settings": {"neuron_eval": "nearest"}}, None) == []


def test_nearest_success_proxy_takes_the_closest_successful_trial():
    recs = [
        {
            "index": 0,
            "success": True,
            "unit": [0.1, 0.1, 0.1],
            "reward": 0.3,
            "metrics": {"efficiency": 0.3},
        },
        {
            "index": 1,
            "success": True,
            "unit": [0.9, 0.9, 0.9],
            "reward": 0.7,
            "metrics": {"efficiency": 0.7},
        },
        {"index": 2, "success": False, "unit": [0.5, 0.5, 0.5], "reward": 2.0, "metrics": {}},
    ]
    evals = pr.nearest_success_efficiency([[0.0, 0.2, 0.1], [0.8, 0.8, 1.0]], recs)
    assert [e["efficiency"] for e in evals] == [0.3, 0.7]


def test_reward_panels_rescale_rho_with_the_range_known_then():
    recs = _records([True] * 6, etas=[0.1, 0.2, 0.3, 0.4, 0.05, 0.5])
    panels = pr.reward_panels(recs, [("4th", None), ("all", 6)])
    units, rhos, best = panels["4th"]
    assert len(units) == 4 and best == 3
    assert rhos[3] == pytest.approx(2.5) and rhos[0] == pytest.approx(0.1)  # eq. (5)
    _, rhos_all, best_all = panels["all"]
    assert best_all == 5 and rhos_all[3] < 2.5  # the early best is no longer the best


def test_verdict_says_no_plainly():
    assert pr.verdict({"ours": 0.3, "paper_value": 0.65, "tolerance": 0.15}) == "NO"
    assert pr.verdict({"ours": 0.6, "paper_value": 0.65, "tolerance": 0.15}) == "yes"
    assert pr.verdict({"ours": None, "paper_value": 0.65, "tolerance": 0.15}).startswith("n/a")


def test_verdict_over_seeds_is_the_stated_rule_not_the_sign():
    row = {"paper_value": 16.0, "tolerance": 5.0}
    assert pr.verdict({**row, "values": [8.7, 9.0, 7.5]}) == "NO"  # same sign, too small
    assert pr.verdict({**row, "values": [2.0, 9.0, 30.0]}) == "yes"  # inside the range
    assert pr.verdict({**row, "values": [12.0, 12.5, 11.5]}) == "yes"  # median within 5
    assert pr.verdict({**row, "values": [None, None]}).startswith("n/a")
    assert pr.spread([3.0, None, 1.0, 2.0]) == {
        "median": 2.0,
        "min": 1.0,
        "max": 3.0,
        "n": 3,
        "of": 4,
    }
    assert pr._show({"values": [3.0, 1.0, 2.0]}) == "2 [1, 3]"


def test_saturation_causes_count_saturating_asks_and_asks_behind():
    status = [
        {"saturations": 0, "n_success": 0, "n_failure": 0},
        {"saturations": 1, "n_success": 0, "n_failure": 1},
        {"saturations": 3, "n_success": 1, "n_failure": 1},
        {"saturations": 3, "n_success": 1, "n_failure": 2},
    ]
    causes = pr.saturation_causes([{"opt_status": st} for st in status])
    assert causes == {"saturated_ask_share": 0.5, "asked_behind_share": 0.5}


def test_paper_figures_draw_synthetic_data(tmp_path):
    rng = np.random.default_rng(1)
    units = rng.random((12, 3))
    panels = {"early": (units[:4], rng.random(4) * 2.5, 1), "late": (units, rng.random(12), 0)}
    p8 = figures.reward_spheres(panels, nao.NAMES, tmp_path / "f8.png")
    p9 = figures.success_maps_3d(
        {"a": (rng.random((125, 3)), units), "b": (None, units[:0])}, nao.NAMES, tmp_path / "f9.png"
    )
    assert p8.stat().st_size > 1000 and p9.stat().st_size > 1000


class _FakeResult:
    def __init__(self, x):
        self.success = bool(x[0] > 0.5)
        self.efficiency = float(x[1])
        self.distance_m, self.survival_s, self.speed_mps = 1.5 * x[0], 10.0, 0.1
        self.failure_reason = "" if self.success else "fell"


def _fake_trial_result(x, seed):
    return _FakeResult(np.asarray(x))


def test_evaluate_points_runs_every_point_and_reuses_its_cache(tmp_path):
    points = np.array([[0.9, 0.2, 0.0], [0.1, 0.7, 0.0], [0.6, 0.4, 0.0]])
    cache = tmp_path / "neurons.json"
    evals = pr.evaluate_points(_fake_trial_result, points, 0, 1, "sequential", cache=cache)
    assert [e["success"] for e in evals] == [True, False, True]
    assert [e["efficiency"] for e in evals] == [0.2, 0.0, 0.4]  # a failure counts 0
    stats = pr.neuron_efficiency(evals)
    assert (stats["best"], stats["worst_succeeding"], stats["failing"]) == (0.4, 0.2, 1)
    assert pr.evaluate_points(None, points, 0, 1, "sequential", cache=cache) == evals
    moved = points.copy()
    moved[0, 1] += 1e-9  # another point: the cache of the old one is not used for it
    again = pr.evaluate_points(_fake_trial_result, moved, 0, 1, "sequential", cache=cache)
    assert again[0]["efficiency"] == 0.2 + 1e-9


@pytest.mark.parametrize(
    "content, said",
    [
        ("[]", "holds [], expected a JSON object; computing it again"),
        ('{"points": [[0.9, 0.2', "is not valid JSON"),  # torn
        ('{"points": "x", "results": []}', None),
        ('{"points": [[0.9, 0.2, 0.0]]}', None),
        ('{"points": [[0.9, 0.2, 0.0], [0.1, 0.7, 0.0]], "results": []}', None),  # short
        ('{"points": [[0.9, 0.2, 0.0], [0.1, 0.7, 0.0]], "results": [1, 2]}', None),
    ],
)
def test_a_damaged_point_cache_is_computed_again(tmp_path, capsys, content, said):
    points = np.array([[0.9, 0.2, 0.0], [0.1, 0.7, 0.0]])
    cache = tmp_path / "neurons.json"
    cache.write_text(content)
    evals = pr.evaluate_points(_fake_trial_result, points, 0, 1, "sequential", cache=cache)
    assert [e["success"] for e in evals] == [True, False]
    err = capsys.readouterr().err
    assert (f"{cache} {said}" in err) if said else err == ""
    assert json.loads(cache.read_text())["results"] == evals


def test_departures_name_every_setting_that_is_not_the_papers():
    paper = {"target_m": 1.5, "batch_size": 1}
    assert pr.departures(paper) == []
    notes = pr.departures({**paper, "gait": "balanced", "slope_lean": 0.333, "batch_size": 4})
    assert any("batches of 4" in n for n in notes)
    assert any("balanced gait" in n for n in notes)
    assert any("leant into each slope by 0.333" in n for n in notes)
    assert pr.departures({**paper, "gait": "default", "slope_lean": 0.0}) == []
