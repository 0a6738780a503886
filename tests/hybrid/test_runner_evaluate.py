"""hybrid.runner.evaluate: fixed (trial, x, seed) tasks under the runner's execution policy."""

import functools

import numpy as np
import pytest

from hybrid.runner import RunConfig, evaluate, holds_a_run, run
from tests.hybrid import runner_helpers as h


@pytest.mark.parametrize("backend, n_jobs", [("sequential", 1), ("loky", 2)])
def test_results_come_in_task_order_and_a_raising_task_is_isolated(backend, n_jobs):
    trial = functools.partial(h.faulty_trial, raise_seeds=(2,))
    tasks = [(trial, np.full(3, 0.1 * i), i) for i in range(4)]
    results = evaluate(tasks, backend=backend, n_jobs=n_jobs)
    assert [r["status"] for r in results] == ["ok", "ok", "error", "ok"]
    assert "boom at seed 2" in results[2]["error"]
    alone = evaluate([tasks[3]], backend="sequential")
    assert alone[0]["metrics"] == results[3]["metrics"]


def test_no_tasks_give_no_results():
    assert evaluate([], backend="sequential") == []


def test_holds_a_run_sees_a_run_folder(tmp_path):
    assert not holds_a_run(tmp_path)
    run(
        h.make_optimizer(),
        h.pendulum_trial,
        RunConfig(budget=2, batch_size=2, backend="sequential", out_dir=tmp_path),
        progress=False,
    )
    assert holds_a_run(tmp_path)
