"""The handle-based adapter base, exact tells, the rank score and the contract report."""

import json
import threading

import numpy as np
import pytest

import hybrid
from hybrid import registry
from hybrid.adapters import HandleOptimizer
from hybrid.base import Outcome
from hybrid.optimizers.random_search import RandomSearch
from hybrid.scores import rank_score, squash
from hybrid.testing import CHECKS, check_optimizer, contract_trial


class TicketLibrary:
    """A toy handle-based library: tickets out, scores in; it samples near its best score."""

    def __init__(self, dim, seed):
        self.rng, self.dim = np.random.default_rng(seed), dim
        self.open, self.best, self.next_ticket = {}, None, 0

    def ask(self):
        centre = None if self.best is None else self.best[1]
        x = (
            self.rng.random(self.dim)
            if centre is None
            else np.clip(centre + 0.1 * self.rng.standard_normal(self.dim), 0, 1)
        )
        ticket, self.next_ticket = self.next_ticket, self.next_ticket + 1
        self.open[ticket] = x
        return ticket, x

    def tell(self, ticket, score):
        x = self.open.pop(ticket)
        if self.best is None or score > self.best[0]:
            self.best = (score, x)


class Tickets(HandleOptimizer):
    """The whole adapter of a third library."""

    def _new_library(self):
        return TicketLibrary(self.dim, self.library_seed)

    def _library_ask(self, library):
        return library.ask()

    def _library_tell(self, library, handle, score):
        library.tell(handle, score)


@pytest.fixture
def tickets(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    hybrid.register("tickets")(Tickets)
    return lambda bounds, seed: hybrid.make("tickets", bounds=bounds, seed=seed)


@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
def test_a_third_library_passes_the_contract(tickets, check):
    check(tickets)


def test_out_of_order_tells_reach_their_handles(tickets):
    opt = tickets([(0.0, 1.0)] * 2, 0)
    X = opt.ask(4)
    told = []
    opt._library_tell = lambda lib, handle, score: told.append((handle, score))
    order = [2, 0, 3, 1]
    opt.tell(X[order], contract_trial(opt, X[order]))
    assert [h for h, _ in told] == order


def test_a_stray_or_repeated_point_is_refused_and_nothing_is_told(tickets):
    opt = tickets([(0.0, 1.0)] * 2, 0)
    X = opt.ask(2)
    stray = X.copy()
    stray[1] = [0.123, 0.456]
    with pytest.raises(ValueError, match="point 1 is not a pending ask"):
        opt.tell(stray, contract_trial(opt, stray))
    assert opt.status()["pending"] == 2
    opt.tell(X[:1], contract_trial(opt, X[:1]))
    with pytest.raises(ValueError, match="told already"):
        opt.tell(X[:1], contract_trial(opt, X[:1]))
    opt.tell(X[1:], contract_trial(opt, X[1:]))
    assert opt.status()["pending"] == 0 and opt.n_told == 2


def test_replay_that_diverges_is_reported(tickets):
    opt = tickets([(0.0, 1.0)] * 2, 0)
    X = opt.ask(3)
    opt.tell(X, contract_trial(opt, X))
    state = json.loads(json.dumps(opt.state_dict()))
    state["state"]["points"][1][0] += 1e-3
    with pytest.raises(RuntimeError, match="replaying the state, ask 1 gave another point"):
        hybrid.restore(state)


class PlannedTickets(Tickets):
    """A library sized by the plan, as Nevergrad's budget and num_workers size it."""

    def _new_library(self):
        return TicketLibrary(
            self.dim, [self.library_seed, self.planned_budget or 0, self.batch_size]
        )


def test_a_library_sized_by_the_plan_replays_from_the_state(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    hybrid.register("planned_tickets")(PlannedTickets)
    opt = hybrid.make("planned_tickets", bounds=[(0.0, 1.0)] * 2, seed=3)
    opt.configure(budget=24, batch_size=6)
    X = opt.ask(6)
    opt.tell(X, contract_trial(opt, X))
    twin = hybrid.restore(json.loads(json.dumps(opt.state_dict())))  # the plan comes first
    assert (twin.planned_budget, twin.planned_batch_size) == (24, 6)
    assert np.array_equal(twin.ask(6), opt.ask(6))


@pytest.mark.parametrize(
    "field,value,needle",
    [
        ("plan", {"budget": 0}, "state plan="),
        ("asked", [[0.5, "x"]], "state asked"),
        ("state", {"points": [], "events": [["dance"]], "batch_size": 1}, "unknown event"),
    ],
)
def test_a_bad_state_leaves_the_plan_and_counts_as_they_were(field, value, needle):
    opt = (Tickets if field == "state" else RandomSearch)([(0.0, 1.0)] * 2, seed=0)
    X = opt.ask(2)
    opt.tell(X, contract_trial(opt, X))
    state = json.loads(json.dumps(opt.state_dict()))
    state[field] = value
    fresh = type(opt)([(0.0, 1.0)] * 2, seed=0)
    fresh.configure(budget=7, batch_size=2)
    with pytest.raises(ValueError, match=needle):
        fresh.load_state_dict(state)
    assert (fresh.planned_budget, fresh.planned_batch_size, fresh.n_told, fresh.best) == (
        7,
        2,
        0,
        None,
    )


class Spy(RandomSearch):
    def __init__(self, bounds, seed=0):
        super().__init__(bounds, seed)
        self.told_units = []

    def _tell_unit(self, U, outcomes):
        self.told_units.append(U.copy())


def test_tell_hands_over_the_exact_asked_unit_points():
    bounds = [(-2.0, 3.0), (0.1, 0.7), (5.0, 5.5)]
    opt = Spy(bounds, seed=4)
    X = opt.ask(200)
    asked = np.array(opt._asked)
    assert not np.array_equal(opt.to_unit(X), asked)  # recomputing would not be exact
    order = np.arange(200)[::-1]
    opt.tell(X[order], [Outcome(False, 0.0)] * 200)
    assert np.array_equal(opt.told_units[0], asked[order])
    assert opt._asked == []


def test_near_points_match_other_points_are_recomputed():
    opt = Spy([(0.0, 10.0)], seed=0)
    X = opt.ask(2)
    asked = np.array(opt._asked)
    told = np.array([X[0] + 1e-12, [7.25]])
    opt.tell(told, [Outcome(False, 0.0)] * 2)
    assert opt.told_units[0][0] == asked[0, 0]
    assert opt.told_units[0][1] == 0.725
    assert len(opt._asked) == 1  # X[1] is still pending


def test_pending_asked_points_survive_the_state():
    opt = hybrid.make("random", bounds=[(-1.0, 2.0)] * 2, seed=1)
    X = opt.ask(3)
    twin = hybrid.restore(json.loads(json.dumps(opt.state_dict())))
    assert [u.tolist() for u in twin._asked] == [u.tolist() for u in opt._asked]
    assert np.array_equal(twin.to_physical(np.array(twin._asked)), X)


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "8"])
def test_configure_refuses_a_bad_plan(bad):
    opt = hybrid.make("random", bounds=[(0, 1)])
    with pytest.raises(ValueError, match=rf"configure: budget={bad!r}: expected a positive int"):
        opt.configure(budget=bad)


def test_configure_after_the_first_ask_is_refused_and_a_restore_still_loads_the_plan():
    opt = hybrid.make("random", bounds=[(0, 1)] * 2, seed=0)
    opt.configure(budget=10, batch_size=2)
    X = opt.ask(2)
    with pytest.raises(
        RuntimeError,
        match=r"^configure: random has already asked; expected .* before the first ask$",
    ):
        opt.configure(budget=10, batch_size=2)
    state = json.loads(json.dumps(opt.state_dict()))
    twin = hybrid.restore(state)  # load_state_dict puts the plan back past the first ask
    assert (twin.planned_budget, twin.planned_batch_size) == (10, 2)
    with pytest.raises(RuntimeError, match="before the first ask"):
        twin.configure(budget=4)
    opt.tell(X, contract_trial(opt, X))
    opt.load_state_dict(state)  # into an optimizer that has asked: still loads
    assert np.array_equal(opt.ask(2), twin.ask(2))
    fresh = hybrid.make("random", bounds=[(0, 1)] * 2, seed=0)
    fresh.load_state_dict(hybrid.make("random", bounds=[(0, 1)] * 2).state_dict())
    fresh.configure(budget=4)  # a state with nothing asked or told leaves it configurable
    assert fresh.planned_budget == 4


def test_the_runner_tells_the_plan(tickets):
    from hybrid.landscapes import make_landscape
    from hybrid.runner import RunConfig, run

    land = make_landscape("ball", 2, seed=0)
    opt = tickets(land.bounds, 0)
    run(opt, land, RunConfig(budget=20, batch_size=5, backend="sequential"), progress=False)
    assert (opt.planned_budget, opt.planned_batch_size, opt.batch_size) == (20, 5, 5)


# ----- the score -------------------------------------------------------------------------------
def test_every_success_ranks_above_every_failure_whatever_the_scales():
    # the NAO: failures survive 1.8-14.5 s, successes' quality is about 0.024
    failures = [Outcome(False, r) for r in (1.8, 14.5, 1e6, -3.0)]
    successes = [Outcome(True, r) for r in (0.024, 0.0241, -50.0, 1e9)]
    assert max(map(rank_score, failures)) < min(map(rank_score, successes))
    assert rank_score(Outcome(True, 0.0241)) > rank_score(Outcome(True, 0.024))
    assert rank_score(Outcome(False, 14.5)) > rank_score(Outcome(False, 14.4))
    assert squash(1e300) < 1.0 and squash(-1e300) == 0.0


def test_rank_score_refuses_bad_input():
    with pytest.raises(ValueError, match="scale=0"):
        rank_score(Outcome(True, 1.0), scale=0)
    with pytest.raises(TypeError, match="hybrid.Outcome"):
        rank_score((True, 1.0))
    assert hybrid.rank_score is rank_score


# ----- the report --------------------------------------------------------------------------------
class BytesState(RandomSearch):
    def _state(self):
        return {"rng": b"not json"}


class Hangs(RandomSearch):
    def _ask_unit(self, n):
        if n > 1 and self.n_told == 0:
            threading.Event().wait()  # a sequential library asked for a second point
        return super()._ask_unit(n)


class Explodes(RandomSearch):
    def status(self):
        raise KeyError("phase")


def test_report_names_every_failed_check_and_runs_them_all(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    hybrid.register("bytes_state")(BytesState)
    report = check_optimizer(lambda b, s: hybrid.make("bytes_state", bounds=b, seed=s))
    assert len(report) == len(CHECKS) and not report.passed
    failed = {r.name: r.message for r in report.failed}
    assert set(failed) == {"check_state_dict_round_trip", "check_configure"}
    assert "must be JSON data" in failed["check_state_dict_round_trip"]
    assert "state['state']['rng'] is a builtins.bytes" in failed["check_state_dict_round_trip"]
    with pytest.raises(AssertionError, match=f"2 of {len(CHECKS)} contract checks failed"):
        report.raise_if_failed()


def test_a_hanging_check_times_out_and_the_others_still_run(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    hybrid.register("hangs")(Hangs)
    report = check_optimizer(lambda b, s: hybrid.make("hangs", bounds=b, seed=s), timeout_s=0.5)
    by_name = {r.name: r for r in report}
    assert not by_name["check_tell_validation"].passed
    assert "timed out after 0.5 s" in by_name["check_tell_validation"].message
    assert by_name["check_ask_shape_and_bounds"].passed  # ask(1) first, then told


def test_an_unexpected_exception_is_named(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    hybrid.register("explodes")(Explodes)
    report = check_optimizer(lambda b, s: hybrid.make("explodes", bounds=b, seed=s))
    result = {r.name: r for r in report}["check_best_and_status"]
    assert not result.passed and result.message == "unexpected KeyError: 'phase'"
    assert "FAIL check_best_and_status" in str(report)


def test_check_optimizer_refuses_a_bad_timeout():
    with pytest.raises(ValueError, match="timeout_s=0"):
        check_optimizer(lambda b, s: hybrid.make("random", bounds=b, seed=s), timeout_s=0)
