"""hybrid.runner.many: several runs side by side, each exactly as ``run`` would run it."""

from __future__ import annotations

import functools
import os

import numpy as np
import pytest

from hybrid.runner import RunConfig, read_log, run
from hybrid.runner.many import RunJob, run_many
from tests.hybrid import runner_helpers as h

TRIAL = functools.partial(h.pendulum_trial, steps=50)


def _jobs(tmp_path, backend="sequential", n_jobs=1, batch_sizes=(1, 3)):
    return [
        RunJob(
            h.make_optimizer(seed=s),
            TRIAL,
            RunConfig(
                budget=7,
                batch_size=b,
                seed=s,
                n_jobs=n_jobs,
                backend=backend,
                out_dir=None if tmp_path is None else tmp_path / f"run{s}",
            ),
        )
        for s, b in enumerate(batch_sizes)
    ]


def _trials(records):
    return [(r["index"], r["seed"], r["x"], r["success"], r["reward"], r["batch"]) for r in records]


def test_each_run_is_what_run_gives_alone(tmp_path):
    many = run_many(_jobs(tmp_path / "many"), progress=False)
    alone = [
        run(job.optimizer, job.trial, job.config, progress=False)
        for job in _jobs(tmp_path / "alone")
    ]
    assert [_trials(m.records) for m in many] == [_trials(a.records) for a in alone]
    assert [len(m.records) for m in many] == [7, 7]
    assert _trials(read_log(tmp_path / "many" / "run1")) == _trials(alone[1].records)


def test_same_records_on_two_processes():
    seq = run_many(_jobs(None), progress=False)
    par = run_many(_jobs(None, backend="loky", n_jobs=2), progress=False)
    assert [_trials(r.records) for r in seq] == [_trials(r.records) for r in par]


def test_a_run_finished_side_by_side_resumes_with_run(tmp_path):
    many = run_many(_jobs(tmp_path), progress=False)
    again = run(
        h.make_optimizer(seed=1), TRIAL, _jobs(tmp_path)[1].config, resume=True, progress=False
    )
    assert _trials(again.records) == _trials(many[1].records)
    assert again.batch_wall_s == []  # nothing ran again


@pytest.mark.parametrize("field,value", [("n_jobs", 2), ("timeout_s", 5.0)])
def test_runs_must_share_execution_settings(field, value):
    jobs = _jobs(None)
    config = jobs[1].config
    kwargs = {
        k: getattr(config, k)
        for k in ("budget", "batch_size", "seed", "n_jobs", "backend", "timeout_s")
    }
    kwargs[field] = value
    jobs[1] = RunJob(jobs[1].optimizer, TRIAL, RunConfig(**kwargs))
    with pytest.raises(ValueError, match=f"job 1 has {field}="):
        run_many(jobs, progress=False)


def test_refuses_no_jobs_and_a_shared_folder(tmp_path):
    with pytest.raises(ValueError, match="at least one RunJob"):
        run_many([], progress=False)
    jobs = _jobs(tmp_path)
    same = RunJob(
        h.make_optimizer(seed=5),
        TRIAL,
        RunConfig(
            budget=2,
            batch_size=1,
            seed=5,
            n_jobs=1,
            backend="sequential",
            out_dir=jobs[0].config.out_dir,
        ),
    )
    with pytest.raises(ValueError, match="same out_dir"):
        run_many([jobs[0], same], progress=False)


@pytest.mark.parametrize("spelling", ["relative", "link", "dotdot"])
def test_refuses_one_folder_spelt_two_ways(tmp_path, monkeypatch, spelling):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "run0", target_is_directory=True)
    other = {"relative": "run0", "link": tmp_path / "link", "dotdot": tmp_path / "x/../run0"}
    jobs = [
        RunJob(
            h.make_optimizer(seed=0), TRIAL, h.config_for(d, budget=7, batch_size=1), resume=True
        )
        for d in (tmp_path / "run0", other[spelling])
    ]
    with pytest.raises(ValueError) as info:  # both appended to one log: indices 0, 0, 1, 1, ...
        run_many(jobs, progress=False)
    assert (
        f"jobs 0 and 1 write to the same out_dir, {os.path.realpath(tmp_path / 'run0')} (given as"
        in str(info.value)
    )
    assert not (tmp_path / "run0" / "trials.jsonl").exists()


def test_asks_all_runs_before_running_any_round(tmp_path):
    """A round runs the batches of every unfinished run in one executor call."""
    calls = []

    class Recording:
        def run_batch(self, tasks):
            calls.append(len(tasks))
            from hybrid.runner.worker import execute_trial

            return [execute_trial(*t) for t in tasks]

        def close(self, kill_workers=False):
            pass

    import hybrid.runner.executors as rx

    original = rx.make_executor
    rx.make_executor = lambda *a, **k: Recording()
    try:
        run_many(_jobs(None, batch_sizes=(1, 3)), progress=False)
    finally:
        rx.make_executor = original
    # run 0 (batch 1) needs 7 rounds, run 1 (batch 3) 3: 1 + 3 trials in the first 2 rounds,
    # 1 + 1 in the third, then run 0 alone
    assert calls == [4, 4, 2, 1, 1, 1, 1]
    assert np.sum(calls) == 14
