"""recommendation="medoid" / "deepest" of qarl and hybrid: a told success inside the region."""

import numpy as np
import pytest

import hybrid
from hybrid import Outcome
from hybrid.testing import check_optimizer

BOUNDS = [(0.0, 1.0), (0.0, 1.0)]
CENTRE = np.array([0.4, 0.6])


def _disc(x):
    """Success inside a disc of radius 0.2 around CENTRE, rewarded most near its rim at +x."""
    d = float(np.linalg.norm(x - CENTRE))
    return Outcome(True, float(x[0])) if d < 0.2 else Outcome(False, 1.0 - d)


def _tell_a_disc(opt, n=400):
    told_x, told = [], []
    for _ in range(n // 8):
        X = opt.ask(8)
        outcomes = [_disc(x) for x in X]
        opt.tell(X, outcomes)
        told_x += list(X)
        told += outcomes
    return told_x, told


@pytest.mark.parametrize("kind", ["medoid", "deepest"])
@pytest.mark.parametrize("name", ["qarl", "hybrid"])
def test_inside_recommendations_are_near_the_centre_of_the_region_and_best_is_not(name, kind):
    paper = {"preset": "paper"}  # the seeds' sampling spans the disc (ours follows the best)
    deep = hybrid.make(name, bounds=BOUNDS, seed=0, recommendation=kind, **paper)
    best = hybrid.make(name, bounds=BOUNDS, seed=0, **paper)
    _tell_a_disc(deep), _tell_a_disc(best)
    assert np.linalg.norm(deep.recommend() - CENTRE) < 0.1  # inside half the radius
    assert deep.options()["recommendation"] == kind
    assert best.options()["recommendation"] == "best"
    # the paper's recommendation follows the highest reward, towards the rim at +x
    assert np.linalg.norm(best.recommend() - CENTRE) > np.linalg.norm(deep.recommend() - CENTRE)


@pytest.mark.parametrize("kind", ["medoid", "deepest"])
def test_an_inside_recommendation_is_a_told_success_and_survives_a_restore(kind):
    opt = hybrid.make("qarl", bounds=BOUNDS, seed=0, recommendation=kind)
    X, outcomes = _tell_a_disc(opt)
    rec = opt.recommend()
    assert any(np.allclose(rec, x) and o.success for x, o in zip(X, outcomes))
    twin = hybrid.restore(opt.state_dict())
    assert np.allclose(twin.recommend(), rec)
    assert (twin.ask(3) == opt.ask(3)).all()


def test_deepest_without_failures_or_successes_falls_back_to_the_paper():
    opt = hybrid.make("qarl", bounds=BOUNDS, seed=0, recommendation="deepest")
    assert opt.recommend() is None
    opt.tell(np.array([[0.5, 0.5], [0.52, 0.5]]), [Outcome(True, 1.0), Outcome(True, 2.0)])
    paper = opt.learner.success_map.weights[opt.learner.success_map.winner(np.array([0.52, 0.5]))]
    assert np.allclose(opt.recommend(), paper)


def test_an_isolated_success_is_not_the_deepest():
    opt = hybrid.make("qarl", bounds=BOUNDS, seed=0, recommendation="deepest")
    X = np.array([[0.9, 0.9], [0.3, 0.3], [0.31, 0.3], [0.35, 0.3], [0.2, 0.2], [0.5, 0.6]])
    opt.tell(
        X,
        [
            Outcome(True, 1.0),
            Outcome(True, 1.0),
            Outcome(True, 1.0),
            Outcome(True, 1.0),
            Outcome(False, 0.5),
            Outcome(False, 0.5),
        ],
    )
    # (0.9, 0.9) is 0.5 from a failure but 0.81 from any other success: not a region
    assert np.allclose(opt.recommend(), [0.35, 0.3])


def test_an_unknown_recommendation_is_refused():
    with pytest.raises(ValueError, match="recommendation='centre' is not valid"):
        hybrid.make("hybrid", bounds=BOUNDS, seed=0, recommendation="centre")


def test_the_medoid_is_the_most_central_success_and_ignores_failures():
    opt = hybrid.make("qarl", bounds=BOUNDS, seed=0, recommendation="medoid")
    X = np.array([[0.1, 0.1], [0.2, 0.1], [0.3, 0.1], [0.9, 0.9], [0.25, 0.12]])
    opt.tell(
        X,
        [
            Outcome(True, 1.0),
            Outcome(True, 1.0),
            Outcome(True, 1.0),
            Outcome(True, 5.0),
            Outcome(False, 0.5),
        ],
    )
    assert np.allclose(opt.recommend(), [0.2, 0.1])


def test_the_blockwise_distances_match_the_direct_ones(monkeypatch):
    import hybrid.optimizers.qarl as q

    A, B = np.random.default_rng(0).random((7, 3)), np.random.default_rng(1).random((5, 3))
    direct = np.sqrt(((A[:, None] - B[None]) ** 2).sum(-1)).min(axis=1)
    monkeypatch.setattr(q, "PAIRWISE_ROWS", 2)
    assert np.allclose(q.pairwise(A, B, lambda d: d.min(axis=1)), direct)


@pytest.mark.parametrize("kind", ["medoid", "deepest"])
@pytest.mark.parametrize("name", ["qarl", "hybrid"])
def test_inside_recommendations_pass_the_optimizer_contract(name, kind):
    check_optimizer(
        lambda bounds, seed: hybrid.make(name, bounds=bounds, seed=seed, recommendation=kind)
    )
