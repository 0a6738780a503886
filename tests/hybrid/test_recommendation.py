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


def _two_discs(x):
    """Successes in two discs, of radius 0.1 at (0.25, 0.5) and of radius 0.2 at (0.75, 0.5);
    failures elsewhere, rewarded as they near a disc."""
    near = min(np.linalg.norm(x - [0.25, 0.5]) / 0.1, np.linalg.norm(x - [0.75, 0.5]) / 0.2)
    return Outcome(True, 1.0) if near < 1 else Outcome(False, 1.0 - near / 10)


def _told_discs(name, kind, n, seed):
    opt = hybrid.make(name, bounds=BOUNDS, seed=0, recommendation=kind)
    X = np.random.default_rng(seed).random((n, 2))
    outcomes = [_two_discs(x) for x in X]
    opt.tell(X, outcomes)
    return opt, X, outcomes


def test_medoid_candidates_start_at_the_recommendation_and_cover_both_regions():
    opt, X, outcomes = _told_discs("qarl", "medoid", 400, 3)
    rows = opt.recommendations(4)
    assert np.allclose(rows[0], opt.recommend()) and len(rows) == 4
    assert len({tuple(r) for r in rows}) == len(rows)
    told = {tuple(x) for x, o in zip(X, outcomes) if o.success}
    assert all(tuple(r) in told for r in rows)
    assert {bool(r[0] > 0.5) for r in rows} == {True, False}  # a candidate in each disc
    assert np.allclose(opt.recommendations(1), [opt.recommend()])
    twin = hybrid.restore(opt.state_dict())
    assert np.allclose(twin.recommendations(4), rows)
    assert (twin.ask(3) == opt.ask(3)).all()  # asking for candidates moved no random stream


def test_medoid_candidates_alternate_the_regions_parts_with_the_deepest_successes():
    opt, X, outcomes = _told_discs("qarl", "medoid", 400, 3)
    learner = opt.learner
    rows = learner.recommend_units(6)
    parts, deepest = learner.medoid_successes(3), learner.deepest_successes(3)
    assert len(rows) == 6 and len({tuple(r) for r in rows}) == 6
    assert np.allclose(rows[0::2], parts) and np.allclose(rows[1::2], deepest)
    assert np.allclose(learner.recommend_units(1), parts[:1])  # recommend() is still the medoid
    lonely = learner.recommend_units(3)  # odd k: the extra candidate is the parts'
    assert np.allclose(lonely[[0, 2]], learner.medoid_successes(2))


def test_a_deepest_success_that_is_also_a_part_is_a_candidate_once():
    opt = hybrid.make("qarl", bounds=BOUNDS, seed=0, recommendation="medoid")
    X = np.array([[0.4, 0.6], [0.45, 0.6], [0.9, 0.9]])
    opt.tell(X, [Outcome(True, 1.0), Outcome(True, 1.0), Outcome(False, 0.0)])
    rows = opt.learner.recommend_units(4)
    assert len({tuple(r) for r in rows}) == len(rows) == 2  # two successes, each once


def test_deepest_candidates_are_ordered_by_their_clearance_from_the_failures():
    opt, X, outcomes = _told_discs("qarl", "deepest", 300, 4)
    rows = opt.recommendations(5)
    assert np.allclose(rows[0], opt.recommend()) and len(rows) == 5
    F = X[[not o.success for o in outcomes]]
    clearance = [np.min(np.linalg.norm(F - r, axis=1)) for r in rows]
    assert clearance == sorted(clearance, reverse=True)


def test_the_hybrids_candidates_are_its_told_successes_its_recommendation_first():
    opt = hybrid.make("hybrid", bounds=BOUNDS, seed=0, recommendation="medoid")
    told = set()
    for _ in range(40):
        X = opt.ask(8)
        outcomes = [_two_discs(x) for x in X]
        opt.tell(X, outcomes)
        told |= {tuple(x) for x, o in zip(X, outcomes) if o.success}
    rows = opt.recommendations(4)
    assert len(rows) == 4 and np.allclose(rows[0], opt.recommend())
    assert all(tuple(r) in told for r in rows)


@pytest.mark.parametrize("name", ["cmaes", "random", "hybrid"])
def test_recommendations_default_to_the_recommendation_alone(name):
    opt = hybrid.make(name, bounds=BOUNDS, seed=0)
    assert opt.recommendations(3).shape == (0, 2)
    with pytest.raises(ValueError, match="k=0: expected an int >= 1"):
        opt.recommendations(0)
    X = opt.ask(8)
    opt.tell(X, [Outcome(True, float(x[0])) for x in X])
    rows = opt.recommendations(3)
    assert rows.shape == (1, 2) and np.allclose(rows[0], opt.recommend())
