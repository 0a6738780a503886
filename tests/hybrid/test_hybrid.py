"""hybrid: the CMA-ES phase trains the maps, the handoff, then QARL on them (report Sec. 3.5)."""

import json

import numpy as np
import pytest

import hybrid
from hybrid.landscapes import make_landscape


def run(opt, land, trials, batch=1):
    for _ in range(trials // batch):
        X = opt.ask(batch)
        opt.tell(X, land.evaluate(X))


# the hybrid's two region phases: QARL's, or CMA-ES screened by the maps
REGION_SEARCHES = pytest.mark.parametrize(
    "region_search, region_phase", [("qarl", "qarl"), ("screened_cma", "region")]
)


def _on_a_band(seed: int, **options):
    """A 3-d band of a fifth of the box and the hybrid on it (``options``), both seeded."""
    land = make_landscape("band", 3, seed=seed, fraction=0.2)
    return land, hybrid.make("hybrid", bounds=land.bounds, seed=seed, **options)


@REGION_SEARCHES
def test_phase_switches_after_handoff_successes_and_stays(region_search, region_phase):
    land, opt = _on_a_band(seed=0, handoff_successes=3, region_search=region_search)
    assert opt.status()["phase"] == "cmaes" and opt.status()["handoff_trial"] is None
    successes = 0
    while opt.status()["phase"] == "cmaes":
        X = opt.ask(1)
        outcomes = land.evaluate(X)
        successes += outcomes[0].success
        opt.tell(X, outcomes)
    status = opt.status()
    assert successes == 3 and status["cma_successes"] == 3
    assert status["handoff_trial"] == opt.n_told
    run(opt, land, 20)
    later = opt.status()
    assert later["phase"] == region_phase and later["handoff_trial"] == status["handoff_trial"]


def test_handoff_when_cmaes_stops():
    land = make_landscape("ball", 2, seed=0, fraction=0.001)
    opt = hybrid.make(
        "hybrid",
        bounds=land.bounds,
        seed=0,
        handoff_successes=10**6,
        restart_without_success=False,
        search_candidates=1,  # pre-selection finds the ball within the two generations
    )
    opt.cma.es.opts["maxiter"] = 2  # make pycma's termination come quickly
    run(opt, land, 40, batch=2)
    assert opt.status()["phase"] == "qarl"
    assert opt.status()["handoff_trial"] is not None and not opt.stopped


def test_failure_map_learns_cma_failures_weighted_by_survival():
    land = make_landscape("ball", 3, seed=0)
    opt = hybrid.make("hybrid", bounds=land.bounds, seed=0)
    before = opt.learner.failure_map.weights.copy()
    run(opt, land, 6)
    learner = opt.learner
    assert learner.n_failure == 6 and not np.array_equal(learner.failure_map.weights, before)
    assert learner.failure_reward.count == 6  # eq. (5) on the survival rewards
    assert learner.vigilance == 0.0  # not adapted while CMA-ES decides


def test_constant_failure_reward_is_the_paper_choice():
    land = make_landscape("ball", 3, seed=0)
    opt = hybrid.make("hybrid", bounds=land.bounds, seed=0, failure_reward="constant")
    run(opt, land, 4)
    assert opt.learner.failure_reward.count == 0


def test_cma_phase_refuses_points_it_did_not_ask():
    opt = hybrid.make("hybrid", bounds=[(0, 1)] * 2, seed=0)
    opt.ask(2)
    with pytest.raises(ValueError, match="does not match"):
        opt.tell(np.full((2, 2), 0.5), [hybrid.Outcome(False, 0.1)] * 2)


@REGION_SEARCHES
def test_restore_across_the_handoff_is_exact(region_search, region_phase):
    land, opt = _on_a_band(seed=1, handoff_successes=2, region_search=region_search)
    states = []
    for _ in range(30):
        states.append(json.dumps(opt.state_dict()))
        run(opt, land, 2, batch=2)
    assert opt.status()["phase"] == region_phase
    phases = {json.loads(s)["state"]["phase"] for s in states}
    assert phases == {"cmaes", region_phase}
    for state in (states[1], states[-1]):
        a, b = hybrid.restore(json.loads(state)), hybrid.restore(json.loads(state))
        for _ in range(3):
            A, B = a.ask(3), b.ask(3)
            assert np.array_equal(A, B)
            a.tell(A, land.evaluate(A))
            b.tell(B, land.evaluate(B))


@pytest.mark.parametrize(
    "options, message",
    [
        ({"handoff_successes": 0}, "handoff_successes"),
        ({"handoff_on_stop": 1}, "handoff_on_stop"),
        ({"sigma0": -1}, "sigma0"),
        ({"failure_reward": "x"}, "failure_reward"),
        ({"screen_max_rejections": 0}, "^screen_max_rejections=0: expected an int >= 1"),
        ({"screen_vigilance_step": -1}, "^screen_vigilance_step=-1"),
        ({"screen_memory": "x"}, "^screen_memory='x' is not valid"),
        ({"screen_go_floor": 2}, r"^screen_go_floor=2: expected a finite number in \[0, 1\]"),
        ({"region_confirm_trials": -1}, r"^region_confirm_trials=-1: expected an int >= 0"),
    ],
)
def test_bad_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        hybrid.make("hybrid", bounds=[(0, 1)] * 2, **options)


def _never_succeeds(opt, batches):
    for _ in range(batches):
        X = opt.ask(4)
        opt.tell(X, [hybrid.Outcome(False, 1.0) for _ in X])  # flat: pycma stops soon


def test_cma_stop_without_any_success_restarts_cmaes_instead_of_handing_off():
    opt = hybrid.make("hybrid", bounds=[(0, 1)] * 3, seed=1)
    _never_succeeds(opt, 150)
    status = opt.status()
    assert status["phase"] == "cmaes" and status["cma_restarts"] >= 1
    twin = hybrid.restore(opt.state_dict())
    assert twin.status()["cma_restarts"] == status["cma_restarts"]
    assert np.array_equal(twin.ask(4), opt.ask(4))


def test_the_reports_handoff_on_any_stop_is_an_option():
    opt = hybrid.make("hybrid", bounds=[(0, 1)] * 3, seed=1, restart_without_success=False)
    _never_succeeds(opt, 150)
    assert opt.status()["phase"] == "qarl" and opt.status()["cma_restarts"] == 0


def _tell_all(opt, success_at=None, reward=0.9, batch=4):
    """Ask a batch and tell it: all failures (survival growing towards the box centre) but
    the point at index ``success_at`` of the batch, a success of ``reward``."""
    X = opt.ask(batch)
    outcomes = [
        hybrid.Outcome(True, reward)
        if i == success_at
        else hybrid.Outcome(False, 1.0 / (1.0 + 10 * np.linalg.norm(x - 0.5)))
        for i, x in enumerate(X)
    ]
    opt.tell(X, outcomes)
    return X


def _after_an_isolated_success(**options):
    """The hybrid whose search found one success (reward 0.9) that no neighbour repeats: 40
    region-phase trials, every one a failure."""
    opt = hybrid.make("hybrid", bounds=[(0, 1)] * 2, seed=3, search_candidates=1, **options)
    _tell_all(opt)
    lucky = _tell_all(opt, success_at=1)[1]
    assert opt.status()["phase"] == "region"
    for _ in range(10):
        _tell_all(opt)
    return opt, lucky


def test_a_handoff_to_an_isolated_success_is_taken_back():
    opt, lucky = _after_an_isolated_success()
    status = opt.status()
    assert status["phase"] == "cmaes" and status["handoffs_undone"] == 1
    assert status["handoff_trial"] is None and status["cma_successes"] == 0
    assert opt.recommend() is None  # not the isolated success
    # the search goes on; its next success (worse than the isolated one) opens the region
    found = _tell_all(opt, success_at=0, reward=0.2)[0]
    assert opt.status()["phase"] == "region"
    start = opt.region.best_point()  # where the region's CMA-ES was restarted
    assert np.allclose(start, found) and not np.allclose(start, lucky)


def test_after_a_handoff_taken_back_the_successes_are_counted_anew():
    opt = hybrid.make(
        "hybrid", bounds=[(0, 1)] * 2, seed=3, search_candidates=1, handoff_successes=2
    )
    _tell_all(opt, success_at=1)
    assert opt.status()["phase"] == "cmaes"  # one success of the two
    _tell_all(opt, success_at=2)
    assert opt.status()["phase"] == "region"
    for _ in range(10):  # the region's 40 trials all fail: both successes were isolated
        _tell_all(opt)
    assert opt.status()["handoffs_undone"] == 1 and opt.status()["cma_successes"] == 0
    first = _tell_all(opt, success_at=0, reward=0.2)[0]
    assert opt.status()["phase"] == "cmaes"  # the isolated two do not count towards it
    second = _tell_all(opt, success_at=3, reward=0.3)[3]
    assert opt.status()["phase"] == "region"
    assert np.allclose(opt.region.best_point(), second) and not np.allclose(second, first)


def test_the_handoff_stays_without_confirmation():
    opt, _ = _after_an_isolated_success(region_confirm_trials=0)
    assert opt.status()["phase"] == "region" and opt.status()["handoffs_undone"] == 0


def test_an_unconfirmed_region_is_not_left_for_an_exploration():
    opt, _ = _after_an_isolated_success(explore_regions=3)
    assert opt.status()["handoffs_undone"] == 1 and opt.status()["explorations"] == 0


def test_restore_after_a_handoff_taken_back_is_exact():
    opt, _ = _after_an_isolated_success()
    state = json.loads(json.dumps(opt.state_dict()))
    a, b = opt, hybrid.restore(state)  # the uninterrupted optimizer and the restored one
    assert a.status()["handoffs_undone"] == 1
    for _ in range(3):
        assert np.array_equal(
            _tell_all(a, success_at=2, reward=0.3), _tell_all(b, success_at=2, reward=0.3)
        )
    assert a.status()["phase"] == b.status()["phase"] == "region"


def test_a_state_saved_before_the_confirmation_loads_with_the_rules_off():
    opt, _ = _after_an_isolated_success(
        region_confirm_trials=0, screen_collapse_ratio=0.0, screen_collapse_unscreened=False
    )
    state = json.loads(json.dumps(opt.state_dict()))
    for key in ("search_state", "isolated", "handoffs_undone"):
        del state["state"][key]
    for name in ("region_confirm_trials", "screen_collapse_ratio"):  # added in 0.3.8
        del state["options"][name]
    del state["options"]["screen_collapse_unscreened"]  # added in 0.3.9
    restored = hybrid.restore(state)
    assert restored.status()["handoffs_undone"] == 0
    assert restored.config.region_confirm_trials == 0 and restored.config.screen_collapse_ratio == 0
    assert restored.config.screen_collapse_unscreened is False
    for _ in range(3):
        assert np.array_equal(_tell_all(opt), _tell_all(restored))
