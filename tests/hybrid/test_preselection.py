"""Pre-selection of the search phase's samples (``hybrid.optimizers.preselection``)."""

import numpy as np
import pytest

import hybrid
from hybrid.landscapes import make_landscape
from hybrid.optimizers.cmaes import CMAConfig, CMAEngine
from hybrid.optimizers.preselection import (
    fit_rank_surrogate,
    outcome_ranks,
    preselect,
    sampling_transform,
)
from tests.hybrid.asks_helpers import assert_same_asks, drive


def engine(seed=0, dim=3, **kwargs):
    return CMAEngine(dim, np.random.default_rng(seed), CMAConfig(x0="center"), **kwargs)


def test_ranks_put_every_success_above_every_failure_and_share_ties():
    success = np.array([True, False, False, True, False])
    ranks = outcome_ranks(success, np.array([0.1, 5.0, 2.0, 0.3, 2.0]))
    assert np.allclose(ranks, [0.8, 0.6, 0.3, 1.0, 0.3])


def test_ranks_ignore_the_reward_scale():
    rng = np.random.default_rng(1)
    success, rewards = rng.random(20) < 0.3, rng.normal(size=20)
    assert np.array_equal(
        outcome_ranks(success, rewards), outcome_ranks(success, np.exp(3.0 * rewards) - 7.0)
    )


def test_the_surrogate_interpolates_the_told_ranks_and_merges_a_point_told_twice():
    es = engine().es
    rng = np.random.default_rng(2)
    points = rng.random((12, 3))
    points = np.vstack([points, points[:1]])  # told twice
    success = np.zeros(13, dtype=bool)
    rewards = np.r_[rng.random(12), 0.0]
    model = fit_rank_surrogate(points, success, rewards, es)
    ranks = outcome_ranks(success, rewards)
    assert np.allclose(model(points[1:12]), ranks[1:12], atol=1e-8)
    assert model(points[:1])[0] == pytest.approx((ranks[0] + ranks[12]) / 2, abs=1e-8)


def test_no_surrogate_before_dim_plus_two_distinct_points():
    es = engine().es
    points = np.random.default_rng(3).random((5, 3))
    flags, rewards = np.zeros(5, dtype=bool), np.arange(5.0)
    assert fit_rank_surrogate(points[:4], flags[:4], rewards[:4], es) is None
    twice = np.vstack([points[:4]] * 2)  # eight trials, four distinct points
    assert fit_rank_surrogate(twice, np.zeros(8, dtype=bool), np.arange(8.0), es) is None
    assert fit_rank_surrogate(points, flags, rewards, es) is not None


def test_the_surrogate_works_in_cma_es_s_sampling_metric():
    es = engine().es
    T = sampling_transform(es)
    x = np.random.default_rng(4).standard_normal(3)
    assert np.allclose(x @ T, es.sm.B.T @ x / es.sm.D / es.sigma)


def test_preselect_keeps_the_best_predicted_in_the_order_drawn():
    candidates = np.array([[0.9], [0.1], [0.5], [0.3], [0.7]])
    chosen = preselect(candidates, lambda X: -X[:, 0], 2)
    assert np.array_equal(chosen, [[0.1], [0.3]])


def test_an_engine_with_candidates_keeps_one_pycma_draw_and_asks_the_surrogate_s_best():
    prefer_small_x0 = lambda es: lambda X: -X[:, 0]  # noqa: E731
    chosen = engine(seed=5, surrogate=prefer_small_x0, candidates=3)
    plain = engine(seed=5)
    k = chosen.es.popsize
    X = chosen.ask(k)
    assert np.array_equal(X[:1], plain.es.ask(1))  # the first sample as pycma drew it
    drawn = np.array(plain.es.ask(3 * (k - 1)))
    assert np.allclose(X[1:], preselect(drawn, lambda D: -D[:, 0], k - 1))
    more = chosen.ask(3)  # a shortfall is drawn the same way: one plain, 2 of 3 x 2 draws
    assert np.array_equal(more[:1], plain.es.ask(1))
    assert np.allclose(more[1:], preselect(np.array(plain.es.ask(6)), lambda D: -D[:, 0], 2))
    one = chosen.ask(1)  # a single sample is pre-selected
    assert np.allclose(one, preselect(np.array(plain.es.ask(3)), lambda D: -D[:, 0], 1))


def test_an_engine_without_a_model_yet_asks_pycma_s_samples():
    waiting = engine(seed=6, surrogate=lambda es: None, candidates=4)
    plain = engine(seed=6)
    assert np.array_equal(waiting.ask(5), plain.ask(5))


def test_the_hybrid_pre_selects_only_in_the_search_phase():
    land = make_landscape("ball", 3, seed=0, fraction=0.05)
    opt = hybrid.make("hybrid", bounds=land.bounds, seed=0)
    assert opt.cma.candidates == 4
    assert opt._search_surrogate(opt.cma.es) is None  # nothing told yet
    while opt.phase == "cmaes":
        X = opt.ask(4)
        opt.tell(X, land.evaluate(X))
        if opt.phase == "cmaes" and len(opt.trial_points) >= 5:
            assert opt._search_surrogate(opt.cma.es) is not None
    assert opt._search_surrogate(opt.region.es) is None


def test_one_candidate_is_plain_cma_es_until_the_handoff():
    land = make_landscape("ball", 2, seed=1, fraction=0.001)
    opt = hybrid.make(
        "hybrid", bounds=land.bounds, seed=1, x0="random", evaluate_x0=False, search_candidates=1
    )
    plain = hybrid.make("cmaes", bounds=land.bounds, seed=1, x0="random")
    while opt.phase == "cmaes":
        X, Y = opt.ask(6), plain.ask(6)
        assert np.array_equal(X, Y)
        outcomes = land.evaluate(X)
        opt.tell(X, outcomes)
        plain.tell(Y, outcomes)


@pytest.mark.parametrize("value", [0, 2.5, True])
def test_a_bad_search_candidates_is_refused_in_one_line(value):
    with pytest.raises(ValueError, match=f"search_candidates={value!r}"):
        hybrid.make("hybrid", bounds=[(0, 1)] * 2, search_candidates=value)


def test_the_hybrid_pre_selects_from_four_candidates_by_default_and_the_paper_preset_not():
    bounds = [(0, 1)] * 2
    assert hybrid.make("hybrid", bounds=bounds).options()["search_candidates"] == 4
    assert hybrid.make("hybrid", bounds=bounds, preset="paper").options()["search_candidates"] == 1


def test_pre_selection_finds_the_first_success_sooner():
    # ball, dim 2 (0.1 % of the box), 7 seeds; measured medians 42 against 75 trials
    def first(seed, candidates):
        land = make_landscape("ball", 2, seed=seed)
        opt = hybrid.make("hybrid", bounds=land.bounds, seed=seed, search_candidates=candidates)
        for batch in range(40):
            X = opt.ask(8)
            outcomes = land.evaluate(X)
            opt.tell(X, outcomes)
            hits = [i for i, o in enumerate(outcomes) if o.success]
            if hits:
                return 8 * batch + hits[0] + 1
        return 321

    with_model = np.median([first(s, 4) for s in range(7)])
    without = np.median([first(s, 1) for s in range(7)])
    assert with_model < 0.85 * without, (with_model, without)


def test_a_pre_selecting_search_resumes_exactly_from_its_state():
    land = make_landscape("islands", 3, seed=0)
    opt = hybrid.make("hybrid", bounds=land.bounds, seed=0, search_candidates=4)
    drive(opt, land, 3, 5)  # 15 trials, generations of 7: the state holds a part-told one
    assert opt.phase == "cmaes" and opt.cma.pending == 0
    twin = hybrid.restore(opt.state_dict())
    assert_same_asks(drive(opt, land, 4, 5), drive(twin, land, 4, 5))
