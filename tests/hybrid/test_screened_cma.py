"""The hybrid's region phase: CMA-ES screened by eq. (3) on the trial memory."""

import json

import numpy as np
import pytest

import hybrid
from hybrid.landscapes import make_landscape
from hybrid.optimizers.screened_cma import ScreenConfig
from hybrid.testing import json_state
from tests.hybrid.asks_helpers import assert_same_asks, drive


def into_region(dim=3, seed=0, **options):
    land = make_landscape("ball", dim, seed=seed, fraction=0.05)
    opt = hybrid.make("hybrid", bounds=land.bounds, seed=seed, **options)
    while opt.status()["phase"] == "cmaes":
        X = opt.ask(4)
        opt.tell(X, land.evaluate(X))
    return opt, land


@pytest.mark.parametrize("memory", ["trials", "maps"])
def test_every_region_trial_is_a_go_decision_of_eq3(memory):
    opt, land = into_region(screen_memory=memory)
    for _ in range(15):
        region = opt.region
        vigilance = region.vigilance
        X = opt.ask(4)
        margins = region.margins(opt.to_unit(X))
        assert np.all(margins > vigilance - 1e-9), (margins, vigilance)  # eq. (3): go
        opt.tell(X, land.evaluate(X))
    assert opt.status()["virtual_told"] > 0  # no-go samples were told, not evaluated


def test_region_phase_fails_rarely_and_keeps_improving():
    opt, land = into_region()
    start_best = opt.best[1]
    outcomes = []
    for _ in range(25):
        X = opt.ask(8)
        out = land.evaluate(X)
        opt.tell(X, out)
        outcomes += out
    failure_share = np.mean([not o.success for o in outcomes])
    assert failure_share < 0.25, failure_share
    assert opt.best[1] >= start_best


def test_the_state_round_trips_mid_batch_in_the_region_phase():
    opt, land = into_region(dim=4, seed=3)
    assert opt.options()["success_step_rate"] > 0  # the step rule's sigma is in the state too
    for _ in range(3):
        X = opt.ask(5)
        opt.tell(X, land.evaluate(X))
    pending = opt.ask(3)
    twin = hybrid.restore(json.loads(json.dumps(opt.state_dict())))
    for o in (opt, twin):
        o.tell(pending, land.evaluate(pending))
    for _ in range(4):
        X, Y = opt.ask(6), twin.ask(6)
        assert np.array_equal(X, Y)
        opt.tell(X, land.evaluate(X))
        twin.tell(Y, land.evaluate(Y))


def test_a_region_state_with_more_passed_than_screened_samples_is_refused():
    opt, _ = into_region()
    state = json.loads(json.dumps(opt.region.state_dict()))
    state["screened"], state["passed"] = 2, 3
    with pytest.raises(ValueError, match="passed=3: expected <= screened=2"):
        opt.region.load_state_dict(state)
    del state["screened"], state["passed"]  # a state from before the anti-windup
    opt.region.load_state_dict(state)
    assert opt.region.screened == opt.region.passed == 0


def test_algorithm_1_with_a_target_ratio_moves_the_vigilance_both_ways():
    opt, _ = into_region(target_success_ratio=4.0)
    region = opt.region
    before = region.vigilance
    region._adapt_vigilance(False)  # N_s < 4 N_f: avoid risks
    assert region.vigilance > before
    region.n_success += 100
    up = region.vigilance
    region._adapt_vigilance(True)  # N_s > 4 N_f: take risks
    assert region.vigilance < up


def test_the_vigilance_stops_rising_once_the_screen_rejects_most_samples():
    opt, _ = into_region(screen_go_floor=0.5)
    region = opt.region
    region.screened, region.passed = 10, 4  # 40 % went: below the floor
    before = region.vigilance
    region._adapt_vigilance(False)
    assert region.vigilance == before
    region.passed = 5  # half went: Algorithm 1 again
    region._adapt_vigilance(False)
    assert region.vigilance > before


@pytest.mark.parametrize("floor", [0.5, 0.0])
def test_a_generation_of_virtual_failures_keeps_its_step_size_with_the_anti_windup(floor):
    opt, _ = into_region(screen_go_floor=floor)
    region = opt.region
    es = region.es
    sigma, mean = es.sigma, es.mean.copy()
    X = np.array([np.asarray(x, dtype=float) for x in es.ask()])
    region.generation = [[x, "virtual", float(-i)] for i, x in enumerate(X)]
    region._tell_generation()
    assert es.countiter >= 1 and not np.allclose(es.mean, mean)  # pycma learnt from it
    assert (region.es.sigma == sigma) == (floor > 0)


def test_without_the_anti_windup_and_pre_selection_the_hybrid_is_the_previous_versions():
    # The last batch of 20 and the virtual failures told, recorded with the version before
    # screen_go_floor and search_candidates existed and the target success ratio was 9 (same
    # seed, landscape and batches).
    land = make_landscape("band", 5, seed=0)
    opt = hybrid.make(
        "hybrid",
        bounds=land.bounds,
        seed=0,
        screen_go_floor=0,
        search_candidates=1,
        target_success_ratio=9.0,
    )
    for _ in range(20):
        X = opt.ask(8)
        opt.tell(X, land.evaluate(X))
    previous = [0.56570905195, 0.755451779035, 0.290085429551, 0.810604058935, 0.99697834441]
    assert np.allclose(X[-1], previous, atol=1e-9)
    assert opt.status()["virtual_told"] == 1036


def test_the_region_phase_aims_at_six_successes_per_failure_by_default():
    opt, _ = into_region()
    assert opt.options()["target_success_ratio"] == 6.0
    assert opt.screen_config.target_success_ratio == 6.0
    region = opt.region
    region.n_success, region.n_failure, region.vigilance = 6, 1, 0.0
    region._adapt_vigilance(True)  # 7 > 6 x 1: more successes than aimed at, s_vig falls
    assert region.vigilance < 0.0


def test_the_anti_windup_keeps_the_thin_band_s_vigilance_and_screening_bounded():
    # Measured on this case (160 trials, target success ratio 9): without it s_vig climbs to
    # +2.6 step units and 1 036 samples are told as virtual failures; with it +1.1 and 292.
    land = make_landscape("band", 5, seed=0)
    runs = {}
    for floor in (0.0, 0.5):
        opt = hybrid.make(
            "hybrid",
            bounds=land.bounds,
            seed=0,
            screen_go_floor=floor,
            search_candidates=1,
            target_success_ratio=9.0,
        )
        for _ in range(20):
            X = opt.ask(8)
            opt.tell(X, land.evaluate(X))
        runs[floor] = opt.status()
    assert runs[0.0]["vigilance"] > 2 * runs[0.5]["vigilance"]
    assert runs[0.0]["virtual_told"] > 3 * runs[0.5]["virtual_told"]


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("target_success_ratio", 0.0, "target_success_ratio=0.0"),
        ("memory", "both", "memory='both' is not valid"),
        ("restart_sigma", 2.0, "restart_sigma=2.0"),
        ("max_rejections", True, "max_rejections=True"),
        ("success_step_rate", -0.1, "success_step_rate=-0.1"),
        ("vigilance_go_floor", 1.5, "vigilance_go_floor=1.5"),
        ("collapse_ratio", -0.5, "collapse_ratio=-0.5"),
    ],
)
def test_bad_screen_options_are_refused_in_one_line(field, value, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ScreenConfig(**{field: value})


def test_preset_paper_is_the_reports_hybrid():
    land = make_landscape("ball", 3, seed=0, fraction=0.05)
    opt = hybrid.make("hybrid", bounds=land.bounds, seed=0, preset="paper")
    assert opt.region_search == "qarl" and opt.handoff_successes == 3
    assert opt.qarl_config.sampling == "uniform" and opt.qarl_config.success_map_init == "omega"
    assert opt.qarl_config.target_success_ratio == 1.0
    explicit = hybrid.make(
        "hybrid", bounds=land.bounds, seed=0, preset="paper", handoff_successes=7
    )
    assert explicit.handoff_successes == 7  # an explicit value wins over the preset
    paper = hybrid.make(
        "hybrid",
        bounds=land.bounds,
        seed=0,
        region_search="qarl",
        handoff_successes=3,
        restart_without_success=False,
        sampling="uniform",
        success_map_init="omega",
        target_success_ratio=1.0,
        search_candidates=1,
    )
    for a, b in ((opt, paper),):
        for _ in range(30):
            X, Y = a.ask(4), b.ask(4)
            assert np.array_equal(X, Y)
            a.tell(X, land.evaluate(X))
            b.tell(Y, land.evaluate(Y))
    with pytest.raises(ValueError, match="preset='nope' is not valid"):
        hybrid.make("hybrid", bounds=land.bounds, preset="nope")


@pytest.mark.parametrize("seed", range(5))
def test_the_region_phase_starts_at_the_best_success_on_the_scale_of_its_clearance(seed):
    # the best success may be in the batch whose tell starts the region phase
    opt, _ = into_region(dim=3, seed=seed, x0="random", region_sigma_factor=0.5)
    points = np.array(opt.trial_points)
    success = np.array(opt.trial_success)
    best = opt.to_unit(np.array([opt.best[0]]))[0]
    d_f = np.min(np.linalg.norm(points[~success] - best, axis=1))
    es = opt.region.es
    # pycma's mean is the genotype: BoundTransform maps it onto the best near a bound
    assert es.countiter == 0 and np.allclose(es.boundary_handler.transform(es.mean), best)
    assert es.sigma0 == pytest.approx(0.5 * d_f / np.sqrt(3))


def test_without_a_restart_the_region_phase_continues_the_search_distribution():
    opt, _ = into_region(dim=3, seed=1, x0="random", region_sigma_factor=0, success_step_rate=0)
    assert opt.region.es is opt.region.engine.es
    assert opt.region.es.countiter > 0  # the search phase's generations go on


def test_by_default_the_region_phase_restarts_and_scales_its_step_by_the_success_share():
    options = hybrid.make("hybrid", bounds=[(0, 1)] * 3).options()
    assert options["region_sigma_factor"] == 0.5 and options["success_step_rate"] == 0.1
    opt, _ = into_region(dim=3, seed=1, x0="random")
    assert opt.region.es.countiter == 0  # a fresh CMA-ES at the best success


def test_evaluate_x0_makes_the_start_the_first_trial():
    opt = hybrid.make("cmaes", bounds=[(0.0, 1.0)] * 4, seed=2, x0="center", evaluate_x0=True)
    assert np.allclose(opt.ask(3)[0], 0.5)
    plain = hybrid.make("cmaes", bounds=[(0.0, 1.0)] * 4, seed=2, x0="center")
    assert not np.allclose(plain.ask(3)[0], 0.5)
    assert np.allclose(hybrid.make("hybrid", bounds=[(0.0, 1.0)] * 4, seed=2).ask(1)[0], 0.5)


def test_the_success_share_step_rule_grows_the_step_on_successes_and_shrinks_it_on_failures():
    from hybrid import Outcome

    opt, _ = into_region(success_step_rate=0.1, target_success_ratio=9.0)  # r / (1 + r) = 0.9
    region = opt.region
    sigma = region.es.sigma
    region._scale_step([Outcome(True, 1.0)] * 10)  # 10 x (1 - 0.9) above the target
    assert region.es.sigma == pytest.approx(sigma * np.exp(0.1 * 1.0))
    region._scale_step([Outcome(False, 0.5)] * 2)  # 2 x (0 - 0.9) below it
    assert region.es.sigma == pytest.approx(sigma * np.exp(0.1 * (1.0 - 1.8)))
    off, _ = into_region(success_step_rate=0)
    before = off.region.es.sigma
    off.region._scale_step([Outcome(True, 1.0)] * 10)  # rate 0: CMA-ES's own step only
    assert off.region.es.sigma == before


class CoinWalk:
    """A chaotic trial: inside a disc of radius 0.3 about the box centre each point walks or
    falls as a fixed coin of the point itself decides (3 in 10 walk), at every scale; the reward
    of a walk is a coin too, a fall's its distance to the disc. Outside, every point falls."""

    def evaluate(self, X):
        out = []
        for x in np.atleast_2d(X):
            r = np.linalg.norm(x - 0.5)
            coin = np.random.default_rng(np.frombuffer(x.tobytes(), dtype=np.uint32)).random()
            if r < 0.3 and coin < 0.3:
                out.append(hybrid.Outcome(True, float(coin)))
            else:
                out.append(hybrid.Outcome(False, 1.0 / (1.0 + max(r - 0.3, 0.0))))
        return out


def _on_coins(trials: int, **options) -> dict:
    opt = hybrid.make("hybrid", bounds=[(0, 1)] * 2, seed=1, **options)
    land = CoinWalk()
    for _ in range(trials // 4):
        X = opt.ask(4)
        opt.tell(X, land.evaluate(X))
    return opt.status()


def test_a_step_that_collapses_without_more_successes_restarts_once_without_the_share_rule():
    collapsed = _on_coins(120)
    shrunk = _on_coins(120, screen_collapse_ratio=0.0)  # the previous versions' region phase
    assert collapsed["step_collapses"] == 1 and shrunk["step_collapses"] == 0
    # pycma's own step control after the restart, against the share rule's shrinking
    assert collapsed["sigma"] > 20 * shrunk["sigma"]


def _collapsed_on_coins(**options):
    opt = hybrid.make("hybrid", bounds=[(0, 1)] * 2, seed=1, **options)
    land = CoinWalk()
    for _ in range(500):
        if opt.status().get("step_collapses", 0):
            return opt, land
        X = opt.ask(4)
        opt.tell(X, land.evaluate(X))
    raise AssertionError("no step collapse in 2 000 trials")


@pytest.mark.parametrize("unscreened", [True, False])
def test_after_a_step_collapse_every_sample_is_tried_unless_asked_to_keep_the_screen(unscreened):
    opt, land = _collapsed_on_coins(screen_collapse_unscreened=unscreened)
    vetoed, vigilance = opt.status()["virtual_told"], opt.status()["vigilance"]
    for _ in range(10):
        X = opt.ask(4)
        opt.tell(X, land.evaluate(X))
    assert opt.region.unscreened is unscreened
    assert bool(np.all(np.isinf(opt.region.margins(X)))) is unscreened
    assert (opt.status()["vigilance"] == vigilance) is unscreened  # nothing left to steer
    if unscreened:  # no sample vetoed since the collapse
        assert opt.status()["virtual_told"] == vetoed
    else:  # the screen goes on vetoing the samples whose nearest trial fell
        assert opt.status()["virtual_told"] > vetoed


def test_the_step_collapse_rule_leaves_a_region_with_an_interior_alone():
    opt, land = into_region()
    for _ in range(40):
        X = opt.ask(8)
        opt.tell(X, land.evaluate(X))
    assert opt.status()["step_collapses"] == 0


def test_the_state_after_a_step_collapse_round_trips():
    opt, land = _collapsed_on_coins()
    twin = hybrid.restore(json_state(opt))  # the restored twin of the uninterrupted optimizer
    assert twin.status()["step_collapses"] == 1

    def trial(x):
        return land.evaluate(x)[0]

    assert_same_asks(drive(opt, trial, 5, 4), drive(twin, trial, 5, 4))
    assert opt.status() == twin.status()


@pytest.mark.parametrize("unscreened", [True, False])
def test_after_a_collapse_with_the_screen_off_the_recommendation_is_the_best_told_success(
    unscreened,
):
    opt, land = _collapsed_on_coins(screen_collapse_unscreened=unscreened)
    for _ in range(5):
        X = opt.ask(4)
        opt.tell(X, land.evaluate(X))
    rec = opt.recommend()
    best_region = np.array(opt._region_best()[0])
    if unscreened:  # a point that was tried and walked
        assert np.array_equal(rec, opt.to_physical(best_region))
        assert land.evaluate(rec[None])[0].success
    else:  # the Sec. II-F neuron, a point never tried
        told = np.array(opt.trial_points)
        assert np.min(np.linalg.norm(told - opt.to_unit(rec), axis=1)) > 0
    assert np.array_equal(opt.recommendations(3)[0], rec)


def test_a_region_whose_start_step_was_clipped_to_its_floor_can_still_collapse():
    # kappa d_f / sqrt(dim) far below 1e-6: the region's start step is clipped to 1e-6, and
    # ratio x start (1e-8) is the success-share rule's floor, which the step cannot go below.
    # pycma's own stop criteria restart such a region at restart_sigma, and from there the
    # collapse rule applies as anywhere
    opt, _ = _collapsed_on_coins(region_sigma_factor=1e-9)
    assert opt.region.es.sigma0 == pytest.approx(0.05)
    assert opt.status()["step_collapses"] == 1 and opt.status()["region_restarts"] >= 2
