"""Distinct success regions (hybrid.regions) and the hybrid's search for several of them."""

import json

import numpy as np
import pytest

import hybrid
from hybrid.landscapes import make_landscape
from hybrid.regions import region_labels, summarize_regions, unexplained_rewards


def two_clusters():
    points = np.array([[0.1, 0.1], [0.12, 0.1], [0.5, 0.5], [0.9, 0.9], [0.88, 0.9], [0.3, 0.3]])
    success = np.array([True, True, False, True, True, False])
    rewards = np.array([0.2, 0.3, 0.1, 0.9, 0.8, 0.05])
    return points, success, rewards


def test_successes_separated_by_failures_are_two_regions():
    points, success, _ = two_clusters()
    labels = region_labels(points, success)
    assert labels.tolist() == [0, 0, -1, 1, 1, -1]


def test_without_failures_every_success_is_one_region():
    points = np.array([[0.1, 0.1], [0.9, 0.9]])
    assert region_labels(points, np.array([True, True])).tolist() == [0, 0]


def test_no_success_no_region():
    points = np.array([[0.1, 0.1], [0.9, 0.9]])
    assert region_labels(points, np.array([False, False])).tolist() == [-1, -1]
    assert summarize_regions(points, np.array([False, False]), np.zeros(2)) == []


def test_summary_is_best_first_and_counts_the_neurons_inside():
    points, success, rewards = two_clusters()
    neurons = np.array([[0.11, 0.1], [0.89, 0.9], [0.895, 0.9], [0.5, 0.1]])
    regions = summarize_regions(points, success, rewards, neurons=neurons)
    assert [r["best_reward"] for r in regions] == [0.9, 0.3]
    assert [r["successes"] for r in regions] == [2, 2]
    assert [r["map_neurons"] for r in regions] == [2, 1]
    assert regions[0]["best_point"] == [0.9, 0.9] and regions[0]["first_trial"] == 3


def test_a_failure_beyond_what_its_distance_to_the_region_explains_stands_out():
    # a region at 0.5; failures near it do well (0.9, 0.8), farther ones worse, but the one at
    # 0.95 does better than its distance explains: it is the trace of something else
    points = np.array([[0.5], [0.52], [0.55], [0.7], [0.8], [0.95], [0.1]])
    success = np.array([True, False, False, False, False, False, False])
    rewards = np.array([1.0, 0.9, 0.8, 0.5, 0.3, 0.6, 0.2])
    gaps, unexplained = unexplained_rewards(points, success, rewards)
    assert np.allclose(gaps, [0.02, 0.05, 0.2, 0.3, 0.45, 0.4])
    assert np.argmax(unexplained) == 4  # the failure at 0.95, not the best-rewarded near ones
    assert np.allclose(unexplained[:2], 0.0) and unexplained[4] > 0.1


def test_without_a_success_nothing_is_explained():
    points, rewards = np.array([[0.1], [0.4]]), np.array([0.3, 0.7])
    gaps, unexplained = unexplained_rewards(points, np.array([False, False]), rewards)
    assert np.all(np.isinf(gaps)) and np.array_equal(unexplained, rewards)


def islands_run(seed, dim=2, budget=300, name="hybrid", **options):
    land = make_landscape("islands", dim, seed=seed)
    opt = hybrid.make(name, bounds=land.bounds, seed=seed, **options)
    opt.configure(budget=budget, batch_size=8)
    phases = set()
    while opt.n_told < budget:
        X = opt.ask(8)
        opt.tell(X, land.evaluate(X))
        phases.add(opt.status()["phase"])
    return opt, land, phases


def on_best_island(opt, land):
    best_point = opt.best[0]
    return int(np.argmin(land.island_distances(best_point)[0])) == int(np.argmax(land.peaks))


def test_exploring_finds_the_best_island_in_more_runs_and_the_maps_keep_each_region():
    seeds = range(30)
    stay = [on_best_island(*islands_run(s)[:2]) for s in seeds]
    runs = [islands_run(s, name="hybrid_regions") for s in seeds]
    explore = [on_best_island(opt, land) for opt, land, _ in runs]
    assert sum(explore) >= sum(stay) + 8, (sum(explore), sum(stay))  # measured 26 vs 14
    # measured 29 (a late first region: none) and 28
    assert sum("explore" in phases for _, _, phases in runs) >= 25
    several = [r for r in (opt.success_regions() for opt, _, _ in runs) if len(r) > 1]
    assert len(several) >= 20
    assert all(r["map_neurons"] >= 1 for regions in several for r in regions)


def test_without_exploration_the_hybrid_never_leaves_its_region():
    opt, _, phases = islands_run(0, budget=160)
    assert "explore" not in phases and opt.status()["explorations"] == 0


def test_the_state_round_trips_during_an_exploration():
    land = make_landscape("islands", 2, seed=1)
    opt = hybrid.make("hybrid_regions", bounds=land.bounds, seed=1, explore_regions=2)
    opt.configure(budget=300, batch_size=8)
    while opt.status()["phase"] != "explore":
        X = opt.ask(8)
        opt.tell(X, land.evaluate(X))
    twin = hybrid.restore(json.loads(json.dumps(opt.state_dict())))
    for _ in range(20):
        X, Y = opt.ask(8), twin.ask(8)
        assert np.array_equal(X, Y)
        opt.tell(X, land.evaluate(X))
        twin.tell(Y, land.evaluate(Y))
    assert twin.success_regions() == opt.success_regions()
    assert np.array_equal(twin.recommend(), opt.recommend())


@pytest.mark.parametrize(
    "options, message",
    [
        ({"explore_regions": -1}, "explore_regions"),
        ({"converged_step_ratio": 0.0}, "converged_step_ratio"),
        ({"explore_trials": 0}, "explore_trials"),
        ({"converged_stagnation_trials": -1}, "converged_stagnation_trials"),
        ({"converged_stagnation_trials": 4.5}, "converged_stagnation_trials"),
        ({"region_visit_share": 0.0}, "region_visit_share"),
        ({"region_visit_share": 1.5}, "region_visit_share"),
    ],
)
def test_bad_exploration_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        hybrid.make("hybrid", bounds=[(0, 1)] * 2, **options)


def first_exploration(seed, **options):
    """The trial index of the first search for another region (None: never), and its asks."""
    land = make_landscape("islands", 3, seed=seed)
    opt = hybrid.make("hybrid_regions", bounds=land.bounds, seed=seed, **options)
    opt.configure(budget=300, batch_size=8)
    while opt.n_told < 300:
        if opt.status()["phase"] == "explore":
            told = np.array(opt.trial_points)
            return opt.n_told, opt.ask(8), told
        X = opt.ask(8)
        opt.tell(X, land.evaluate(X))
    return None, None, None


def test_a_region_whose_best_stopped_improving_is_left_though_its_step_is_still_large():
    # islands dim 3 seed 0: the region's best reaches 0.695 of its island's 0.7 by trial 128,
    # but its step, restarted at the clearance, stays above 0.3 x the start to the end
    alone = {"region_visit_share": None}  # the convergence rules alone
    assert first_exploration(0, converged_stagnation_trials=0, **alone)[0] is None
    when, _, _ = first_exploration(0, **alone)
    assert when is not None and when < 250


def test_a_region_is_left_once_its_visit_took_its_share_of_the_budget():
    # the same run: without the stagnation and step rules the share alone starts the search
    # for another region, 0.2 x 300 = 60 trials after the region phase began
    rules = {"converged_stagnation_trials": 0, "converged_step_ratio": 1e-9}
    when, _, _ = first_exploration(0, **rules)
    land = make_landscape("islands", 3, seed=0)
    opt = hybrid.make("hybrid_regions", bounds=land.bounds, seed=0, **rules)
    opt.configure(budget=300, batch_size=8)
    while opt.status()["phase"] == "cmaes":
        X = opt.ask(8)
        opt.tell(X, land.evaluate(X))
    assert when is not None and 60 <= when - opt.handoff_trial < 60 + 8


def test_without_a_planned_budget_the_visit_share_leaves_no_region():
    land = make_landscape("islands", 3, seed=0)
    rules = {"converged_stagnation_trials": 0, "converged_step_ratio": 1e-9}
    opt = hybrid.make("hybrid_regions", bounds=land.bounds, seed=0, **rules)
    while opt.n_told < 300:  # ask/tell without configure(): no budget to take a share of
        assert opt.status()["phase"] != "explore"
        X = opt.ask(8)
        opt.tell(X, land.evaluate(X))


def test_a_search_for_another_region_does_not_try_its_start_again():
    when, asks, told = first_exploration(0)
    assert when is not None
    gaps = np.min(np.linalg.norm(asks[:, None, :] - told[None, :, :], axis=2), axis=1)
    assert gaps.min() > 0  # the start is a told failure: no ask repeats it
