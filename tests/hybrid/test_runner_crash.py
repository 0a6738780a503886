"""Crash isolation: exceptions, NaN, timeouts, blocked signals and segfaults are logged; the run
completes, and every other trial gives what it gives in a clean run."""

import functools
import os

import pytest

import hybrid
from hybrid.runner import RunConfig, run, trial_seed
from tests.hybrid import runner_helpers as h

SEED = 11


def seeds(*indexes):
    return frozenset(trial_seed(SEED, i) for i in indexes)


def clean_records(budget, batch_size):
    clean = functools.partial(h.faulty_trial)
    return run(
        h.make_optimizer(4),
        clean,
        RunConfig(budget=budget, batch_size=batch_size, seed=SEED, backend="sequential"),
        progress=False,
    ).records


def check_run(result, expected_status, budget, batch_size):
    """Faulty trials carry their status and reason; all other trials match a clean run."""
    assert [r["index"] for r in result.records] == list(range(budget))
    clean = clean_records(budget, batch_size)
    for record, reference in zip(result.records, clean):
        assert record["x"] == reference["x"]  # the failures were told, the sequence went on
        status = expected_status.get(record["index"], "ok")
        assert record["status"] == status, record
        if status == "ok":
            assert (record["success"], record["reward"]) == (
                reference["success"],
                reference["reward"],
            )
            assert record["error"] is None
        else:
            assert record["success"] is False and record["reward"] == 0.0
            assert record["error"]
    assert result.optimizer.n_told == budget


def test_loky_parallel_batch_survives_every_kind_of_failure():
    faulty = functools.partial(
        h.faulty_trial,
        raise_seeds=seeds(1),
        nan_seeds=seeds(2),
        nan_outcome_seeds=seeds(3),
        hang_seeds=seeds(4),
        segfault_seeds=seeds(5),
        wrong_type_seeds=seeds(6),
        exit_seeds=seeds(7),
    )
    config = RunConfig(
        budget=10, batch_size=8, n_jobs=2, seed=SEED, timeout_s=1.0, kill_grace_s=1.0
    )
    result = run(h.make_optimizer(4), faulty, config, progress=False)
    expected = {
        1: "error",
        2: "nonfinite",
        3: "nonfinite",
        4: "timeout",
        5: "worker-died",
        6: "error",
        7: "worker-died",
    }
    check_run(result, expected, 10, 8)
    records = result.records
    assert "RuntimeError: boom" in records[1]["error"]
    assert records[2]["error"] == "trial returned nan"
    assert "Outcome.reward must be finite" in records[3]["error"]
    assert "exceeded the timeout of 1.0 s" in records[4]["error"]
    assert "SIGSEGV" in records[5]["error"]
    assert "expected a hybrid.Outcome" in records[6]["error"]
    assert "EXIT(3)" in records[7]["error"]
    assert result.counts["worker-died"] == 2 and result.counts["timeout"] == 1
    # the worker survived the in-worker timeout, and died workers were replaced
    assert records[4]["worker"]["pid"] not in (None, os.getpid())
    assert all(r["worker"]["pid"] is not None for r in records[8:])


def test_single_worker_loky_isolates_a_segfault():
    faulty = functools.partial(h.faulty_trial, segfault_seeds=seeds(1))
    config = RunConfig(budget=4, batch_size=4, n_jobs=1, seed=SEED, timeout_s=1.0)
    result = run(h.make_optimizer(4), faulty, config, progress=False)
    check_run(result, {1: "worker-died"}, 4, 4)
    assert result.records[0]["worker"]["pid"] != result.records[2]["worker"]["pid"]


@pytest.mark.slow
def test_a_trial_that_blocks_the_alarm_is_ended_by_the_watchdog():
    faulty = functools.partial(h.faulty_trial, blocked_hang_seeds=seeds(1))
    config = RunConfig(budget=4, batch_size=4, n_jobs=2, seed=SEED, timeout_s=1.0, kill_grace_s=1.0)
    result = run(h.make_optimizer(4), faulty, config, progress=False)
    check_run(result, {1: "timeout"}, 4, 4)
    assert "watchdog ended its worker" in result.records[1]["error"]


def test_sequential_backend_isolates_exceptions_nan_and_timeouts_in_process():
    faulty = functools.partial(
        h.faulty_trial, raise_seeds=seeds(0), nan_seeds=seeds(3), hang_seeds=seeds(5)
    )
    config = RunConfig(budget=8, batch_size=4, seed=SEED, timeout_s=0.5, backend="sequential")
    result = run(h.make_optimizer(4), faulty, config, progress=False)
    check_run(result, {0: "error", 3: "nonfinite", 5: "timeout"}, 8, 4)
    assert result.records[0]["worker"]["pid"] == os.getpid()


def test_failures_are_told_to_the_optimizer_as_zero_reward_failures():
    told = []

    class Recording(h.UniformTestOptimizer):
        def _tell_unit(self, U, outcomes):
            told.extend(outcomes)
            super()._tell_unit(U, outcomes)

    faulty = functools.partial(h.faulty_trial, raise_seeds=seeds(1))
    run(
        Recording(h.BOUNDS, seed=4),
        faulty,
        RunConfig(budget=3, seed=SEED, backend="sequential"),
        progress=False,
    )
    assert told[1] == hybrid.Outcome(False, 0.0, {"status": "error"})
    assert told[0].metrics and told[2].metrics


def test_unserialisable_metrics_are_an_error_of_that_trial():
    result = run(
        h.make_optimizer(),
        h.object_metrics_trial,
        RunConfig(budget=2, backend="sequential"),
        progress=False,
    )
    assert [r["status"] for r in result.records] == ["error", "error"]
    assert "is not JSON-serialisable" in result.records[0]["error"]


def test_the_watchdog_is_armed_and_cancelled_even_without_a_real_stderr(monkeypatch):
    import io

    from hybrid.runner.worker import execute_trial

    monkeypatch.setattr("sys.stderr", io.StringIO())
    # runner = another process: the watchdog is armed (60 s) around the trial, then cancelled
    result = execute_trial(
        h.pendulum_trial,
        [0.1, 1.0, 12.0],
        3,
        timeout_s=30.0,
        kill_after_s=60.0,
        runner=("elsewhere", -1),
    )
    assert result["status"] == "ok" and result["worker"]["pid"] == os.getpid()
