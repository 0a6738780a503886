"""qarl: eqs. (1)-(3) screening, eqs. (4)-(6) learning, Algorithm 1 and the saturation rule."""

import math

import numpy as np
import pytest

import hybrid
from hybrid.landscapes import make_landscape
from hybrid.optimizers.qarl import QARLConfig
from som import SOM

FAIL, WIN = hybrid.Outcome(False, 0.2), hybrid.Outcome(True, 0.7)


def make(dim=3, **options):
    """The paper's QARL (these tests check its mechanics) unless another preset is asked for."""
    options.setdefault("preset", "paper")
    return hybrid.make("qarl", bounds=[(0, 1)] * dim, seed=0, **options)


def test_every_asked_point_is_a_go_decision_of_eq3():
    opt = make(vigilance=0.05, adaptive_vigilance=False)
    land = make_landscape("band", 3, fraction=0.2)
    for _ in range(10):
        learner = opt.learner
        X = opt.ask(4)
        assert np.all(learner.margin(X) > learner.vigilance)  # d_f - d_s > s_vig
        opt.tell(X, land.evaluate(X))


def test_screening_rejects_the_no_go_candidates():
    opt = make(vigilance=0.1, adaptive_vigilance=False)
    X = opt.ask(1000)
    U = np.random.default_rng(1).random((20000, 3))
    go_share = np.mean(opt.learner.margin(U) > 0.1)
    assert 0.0 < go_share < 0.9 and np.all(opt.learner.margin(X) > 0.1)


def test_saturation_lowers_the_vigilance_by_one_step_per_1000_rejections():
    opt = make(vigilance=math.sqrt(3), adaptive_vigilance=False, max_rejections=1000)
    opt.ask(1)  # d_f - d_s never exceeds D: saturates until some vector passes
    learner = opt.learner
    assert learner.saturations >= 1
    assert learner.vigilance == pytest.approx(math.sqrt(3) - 0.01 * learner.saturations)
    assert learner.rejections == 0


def test_algorithm1_moves_the_vigilance_once_per_told_trial():
    opt = make(vigilance=0.0)
    X = opt.ask(3)
    opt.tell(X, [FAIL, FAIL, WIN])  # N_s < N_f after each: +step, +step, +step
    assert opt.learner.vigilance == pytest.approx(0.03)
    X = opt.ask(3)
    opt.tell(X, [WIN, WIN, WIN])  # 2/2 (no change), 3/2, 4/2
    assert opt.learner.vigilance == pytest.approx(0.01)
    assert (opt.status()["n_success"], opt.status()["n_failure"]) == (4, 2)


def test_vigilance_stays_inside_minus_d_plus_d():
    opt = make(dim=2, vigilance=-math.sqrt(2) + 0.005)
    X = opt.ask(2)
    opt.tell(X, [WIN, WIN])
    assert opt.learner.vigilance == pytest.approx(-math.sqrt(2))


def test_success_map_learns_successes_with_rho_and_failure_map_failures():
    opt = make(adaptive_reward=True)
    learner = opt.learner
    s0, f0 = learner.success_map.weights.copy(), learner.failure_map.weights.copy()
    X = opt.ask(1)
    opt.tell(X, [FAIL])
    assert np.array_equal(learner.success_map.weights, s0)
    assert not np.array_equal(learner.failure_map.weights, f0)
    expected = SOM.from_state_dict(learner.success_map.state_dict())
    X = opt.ask(1)
    opt.tell(X, [WIN])
    expected.update(X[0], reward=2.5)  # eq. (5), k = 0: rho_max
    assert np.allclose(learner.success_map.weights, expected.weights)


@pytest.mark.parametrize("qarl, rho", [(True, 0.1), (False, 1.0)])
def test_qarl_off_learns_every_success_with_rho_one(qarl, rho):
    opt = make(adaptive_reward=qarl)
    X = opt.ask(1)
    opt.tell(X, [hybrid.Outcome(True, 0.9)])
    expected = SOM.from_state_dict(opt.learner.success_map.state_dict())
    X = opt.ask(1)
    opt.tell(X, [hybrid.Outcome(True, 0.1)])  # the worst quality so far: rho_min when on
    expected.update(X[0], reward=rho)
    assert np.allclose(opt.learner.success_map.weights, expected.weights)


def test_recommend_is_the_success_neuron_closest_to_the_best_trial():
    opt = hybrid.make("qarl", bounds=[(0, 10)] * 3, seed=0)
    assert opt.recommend() is None
    X = opt.ask(3)
    opt.tell(X, [hybrid.Outcome(True, 0.5), hybrid.Outcome(True, 0.9), FAIL])
    weights = opt.learner.success_map.weights
    best_unit = X[1] / 10
    nearest = weights[np.argmin(np.linalg.norm(weights - best_unit, axis=1))]
    assert np.allclose(opt.recommend(), 10 * nearest)


def test_first_success_option_moves_the_success_map_next_to_it():
    opt = make(preset="default", first_success_spread=0.01)  # first_success: the default
    X = opt.ask(1)
    opt.tell(X, [WIN])
    dist = np.linalg.norm(opt.learner.success_map.weights - X[0], axis=1)
    assert dist.max() < 0.1


def test_near_success_sampling_still_screens_by_eq3():
    opt = make(sampling="near_success", adaptive_vigilance=False)
    X = opt.ask(2)
    opt.tell(X, [WIN, FAIL])
    X = opt.ask(50)
    assert np.all(opt.learner.margin(X) > opt.learner.vigilance)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"vigilance": 2.0}, r"s_vig in \[-D, D\]"),
        ({"failure_reward": "survival"}, r"expected one of \['constant', 'adaptive'\]"),
        ({"sampling": "sobol"}, "sampling"),
        ({"vigilance_step": 0}, "vigilance_step"),
        ({"max_rejections": 0}, "max_rejections"),
        ({"rho_min": 3.0}, "rho_min"),
        ({"map_shape": (5, 0)}, "map_shape"),
        ({"adaptive_reward": "yes"}, "adaptive_reward"),
        ({"success_map_init": "centre"}, "success_map_init"),
    ],
)
def test_bad_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        make(**options)


def test_config_is_frozen():
    with pytest.raises(AttributeError):
        QARLConfig().vigilance = 1.0


def test_before_the_first_success_qarl_explores_around_the_best_failures():
    land = make_landscape("ball", 3, seed=1, fraction=0.001)
    opt = make(preset="default")
    X = opt.ask(8)
    opt.tell(X, land.evaluate(X))
    best = max(opt.learner.best_failures, key=lambda item: item[0])[1]
    Y = opt.to_unit(opt.ask(200))
    near = np.linalg.norm(Y - best, axis=1) < 3 * opt.learner.config.explore_sigma * np.sqrt(3)
    assert 0.2 < near.mean() < 0.9  # about half drawn around the best failures, the rest uniform


def test_preset_paper_restores_the_papers_qarl():
    opt = make(preset="paper")
    config = opt.learner.config
    assert (config.sampling, config.explore, config.success_map_init) == (
        "uniform",
        "maps",
        "omega",
    )
    assert config.target_success_ratio == 1.0


@pytest.mark.parametrize("name", ["qarl", "hybrid"])
def test_the_maps_are_public_and_the_others_have_none(name):
    opt = hybrid.make(name, bounds=[(0, 1)] * 3, seed=0)
    success, failure = opt.map_weights()
    assert success.shape == failure.shape == (125, 3)
    unit = success[7]
    assert np.array_equal(opt.nearest_success_neuron(unit), unit)
    assert opt.go(np.random.default_rng(0).random((5, 3))).shape == (5,)
    assert hybrid.make("cmaes", bounds=[(0, 1)] * 3).map_weights() is None


@pytest.mark.parametrize("name", ["qarl", "hybrid"])
def test_the_public_margin_is_what_the_go_decision_compares_with_the_vigilance(name):
    opt = hybrid.make(name, bounds=[(0, 1)] * 3, seed=0)
    for _ in range(3):
        X = opt.ask(4)
        opt.tell(X, [hybrid.Outcome(bool(x[0] > 0.5), float(x[0])) for x in X])
    U = np.random.default_rng(1).random((50, 3))
    margin = opt.margin(U)
    assert margin.shape == (50,) and np.ptp(margin) > 0
    assert np.array_equal(opt.go(U), margin > opt.learner.vigilance)
