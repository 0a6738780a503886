"""The runner loop: configuration, determinism across n_jobs and backends, the log, progress."""

import dataclasses
import functools
import io
import json
import os

import numpy as np
import pytest

import hybrid
from hybrid.runner import RunConfig, RunDirectoryError, read_log, record_outcome, run, trial_seed
from hybrid.runner.progress import Progress, format_duration
from hybrid.runner.worker import to_json_value
from tests.hybrid import runner_helpers as h

# Fields that legitimately differ between executions of the same run.
EXECUTION_FIELDS = ("worker", "wall_s")


def comparable(records):
    return [{k: v for k, v in r.items() if k not in EXECUTION_FIELDS} for r in records]


# ----- RunConfig ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"budget": 0}, "budget=0: expected an int >= 1"),
        ({"budget": 2.5}, "budget=2.5: expected an int >= 1"),
        ({"budget": 5, "batch_size": 0}, "batch_size=0: expected an int >= 1"),
        ({"budget": 5, "n_jobs": 0}, "n_jobs must be -1"),
        ({"budget": 5, "n_jobs": -2}, "n_jobs must be -1"),
        ({"budget": 5, "seed": -1}, "seed must be a non-negative int"),
        ({"budget": 5, "timeout_s": 0}, "timeout_s=0: expected None or a finite number > 0"),
        (
            {"budget": 5, "timeout_s": float("inf")},
            "timeout_s=inf: expected None or a finite number",
        ),
        ({"budget": 5, "kill_grace_s": -1}, "kill_grace_s=-1: expected a finite number > 0"),
        ({"budget": 5, "backend": "mpi"}, "valid: loky, dask, ray, threading, sequential"),
        ({"budget": 5, "scheduler": "tcp://h:8786"}, "only used by backend 'dask' or 'ray'"),
        ({"budget": 5, "backend": "dask", "scheduler": ""}, "scheduler must be an address"),
        ({"budget": 5, "describe": {"a": object()}}, "describe must be JSON-serialisable"),
        ({"budget": 5, "describe": [1]}, "describe must be a mapping"),
        ({"budget": 5, "out_dir": 3}, "out_dir must be a path or None"),
        ({"budget": 5, "progress_every": 0}, "progress_every=0: expected an int >= 1"),
    ],
)
def test_run_config_refuses_bad_values_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RunConfig(**kwargs)


def test_run_config_is_frozen_and_normalises(tmp_path):
    config = RunConfig(budget=3, out_dir=str(tmp_path), describe={"terrain": ("flat", 1)})
    assert config.out_dir == tmp_path
    assert dict(config.describe) == {"terrain": ["flat", 1]}
    with pytest.raises(Exception):
        config.budget = 4
    with pytest.raises(TypeError):
        config.describe["x"] = 1


def test_run_refuses_bad_arguments():
    config = RunConfig(budget=2, backend="sequential")
    with pytest.raises(TypeError, match="hybrid.Optimizer"):
        run(object(), h.pendulum_trial, config)
    with pytest.raises(TypeError, match="trial must be callable"):
        run(h.make_optimizer(), 3, config)
    with pytest.raises(TypeError, match="RunConfig"):
        run(h.make_optimizer(), h.pendulum_trial, {"budget": 2})
    with pytest.raises(ValueError, match="needs RunConfig.out_dir"):
        run(h.make_optimizer(), h.pendulum_trial, config, resume=True)


# ----- seeds and outcomes -------------------------------------------------------------------
def test_trial_seed_depends_on_run_seed_and_index_only():
    seeds = [trial_seed(0, i) for i in range(100)]
    assert len(set(seeds)) == 100
    assert seeds == [trial_seed(0, i) for i in range(100)]
    assert trial_seed(1, 0) != trial_seed(0, 0)
    assert all(0 <= s < 2**32 for s in seeds)


def test_record_outcome_applies_the_crash_policy():
    ok = {"status": "ok", "success": True, "reward": 0.5, "metrics": {"d": 1.0}}
    assert record_outcome(ok) == hybrid.Outcome(True, 0.5, {"d": 1.0})
    crashed = {"status": "worker-died", "success": False, "reward": 0.0, "metrics": {}}
    assert record_outcome(crashed) == hybrid.Outcome(False, 0.0, {"status": "worker-died"})


def test_to_json_value_converts_numpy_and_refuses_objects():
    value = {"a": np.float32(0.5), "b": np.arange(3), "c": (np.int64(2), float("nan")), 4: True}
    assert to_json_value(value) == {"a": 0.5, "b": [0, 1, 2], "c": [2, None], "4": True}
    with pytest.raises(TypeError, match=r"metrics\['o'\]: object"):
        to_json_value({"o": object()})


# ----- the loop -----------------------------------------------------------------------------
def test_run_spends_the_budget_and_logs_every_field(tmp_path):
    config = RunConfig(
        budget=19,
        batch_size=8,
        n_jobs=1,
        backend="sequential",
        seed=3,
        out_dir=tmp_path / "run",
        describe={"study": "unit"},
    )
    result = run(
        functools.partial(h.make_optimizer, 1),
        h.pendulum_trial,
        config,
        physical=h.physical_names,
        progress=False,
    )
    assert result.ended_by == "budget"
    assert result.out_dir == tmp_path / "run"
    assert [r["index"] for r in result.records] == list(range(19))
    assert [r["batch"] for r in result.records] == [0] * 8 + [1] * 8 + [2] * 3
    assert read_log(tmp_path / "run") == json.loads(json.dumps(result.records))
    first = result.records[0]
    assert first["seed"] == trial_seed(3, 0)
    assert first["physical"] == {
        "angle": first["x"][0],
        "damping": first["x"][1],
        "frequency": first["x"][2],
    }
    np.testing.assert_allclose(result.optimizer.to_physical(np.array(first["unit"])), first["x"])
    assert first["metrics"]["steps"] == 400 and first["metrics"]["never"] is None
    assert first["status"] == "ok" and first["error"] is None
    assert first["phase"] == "explore" and result.records[-1]["phase"] == "exploit"
    assert result.records[8]["vigilance"] == pytest.approx(
        0.01 * sum(-1 if r["success"] else 1 for r in result.records[:8])
    )
    assert set(first["worker"]) == {"pid", "host"} and first["wall_s"] >= 0
    assert result.counts["trials"] == 19 and result.counts["ok"] == 19
    assert result.counts["successes"] + result.counts["failures"] == 19
    assert result.optimizer.n_told == 19
    assert len(result.batch_wall_s) == 3 and all(t > 0 for t in result.batch_wall_s)
    checkpoint = json.loads((tmp_path / "run" / "checkpoint.json").read_text())
    assert checkpoint["trials_done"] == 19 and checkpoint["batches_done"] == 3
    assert hybrid.restore(checkpoint["optimizer"]).n_told == 19


def test_a_run_result_prints_as_one_short_line(tmp_path):
    config = RunConfig(budget=80, batch_size=8, backend="sequential", out_dir=tmp_path / "run")
    result = run(h.make_optimizer(), h.pendulum_trial, config, progress=False)
    best = max(r["reward"] for r in result.records if r["success"])
    assert (
        repr(result)
        == str(result)
        == (
            f"RunResult(trials=80, successes={result.counts['successes']}, "
            f"failures={result.counts['failures']}, best_reward={best!r}, ended_by='budget', "
            f"out_dir={str(tmp_path / 'run')!r}, wall_s={result.wall_s:.1f})"
        )
    )
    assert len(repr(result)) < 300 and dataclasses.is_dataclass(result)


def test_run_without_out_dir_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = run(
        h.make_optimizer(),
        h.pendulum_trial,
        RunConfig(budget=5, backend="sequential"),
        progress=False,
    )
    assert len(result.records) == 5 and result.out_dir is None
    assert list(tmp_path.iterdir()) == []


def test_run_stops_when_the_optimizer_stops():
    result = run(
        h.make_optimizer(stop_after=10),
        h.pendulum_trial,
        RunConfig(budget=50, batch_size=4, backend="sequential"),
        progress=False,
    )
    assert result.ended_by == "optimizer-stopped"
    assert len(result.records) == 12  # stops after the batch in which it reached 10


def test_a_directory_holding_a_run_is_never_overwritten(tmp_path):
    config = RunConfig(budget=4, backend="sequential", out_dir=tmp_path)
    run(h.make_optimizer(), h.pendulum_trial, config, progress=False)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(RunDirectoryError, match="already holds a run"):
        run(h.make_optimizer(), h.pendulum_trial, config, progress=False)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_same_seed_same_sequence_for_any_n_jobs_and_backend():
    def sequence(seed_override=5, **kwargs):
        config = RunConfig(budget=20, batch_size=6, seed=seed_override, **kwargs)
        return comparable(
            run(h.make_optimizer(2), h.pendulum_trial, config, progress=False).records
        )

    reference = sequence(backend="sequential")
    records = run(
        h.make_optimizer(2),
        h.pendulum_trial,
        RunConfig(budget=20, batch_size=6, seed=5, backend="loky", n_jobs=1),
        progress=False,
    ).records
    assert comparable(records) == reference
    assert all(r["worker"]["pid"] != os.getpid() for r in records)  # a worker process
    assert sequence(backend="loky", n_jobs=2) == reference
    assert sequence(backend="threading", n_jobs=2) == reference
    other_seed = sequence(backend="sequential", seed_override=6)
    assert [r["seed"] for r in other_seed] != [r["seed"] for r in reference]
    assert [r["x"] for r in other_seed] == [r["x"] for r in reference]  # same optimizer seed


def test_ray_backend_without_ray_is_a_clear_error():
    try:
        import ray  # noqa: F401

        pytest.skip("ray is installed")
    except ImportError:
        pass
    with pytest.raises(ImportError, match="backend='ray' needs Ray"):
        run(
            h.make_optimizer(), h.pendulum_trial, RunConfig(budget=2, backend="ray"), progress=False
        )


# ----- progress -----------------------------------------------------------------------------
class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def fields(done, best=None):
    return {
        "done": done,
        "successes": done // 2,
        "failures": done - done // 2,
        "crashes": 0,
        "phase": "qarl",
        "best": best,
    }


def test_progress_plain_lines_every_n_batches_when_not_a_tty():
    stream, clock = io.StringIO(), FakeClock()
    bar = Progress(40, every=2, stream=stream, clock=clock)
    bar.begin(0)
    for k in range(1, 5):
        clock.t = 2.0 * k
        bar.update(final=(k == 4), **fields(10 * k, best=0.5))
    lines = stream.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in stream.getvalue()
    assert lines[0] == (
        "trials 20/40 | success 10 | failure 10 | phase qarl | best 0.5 | 5 trials/s | ETA 4s"
    )
    assert lines[1].startswith("trials 40/40") and lines[1].endswith("ETA 0s")


def test_progress_rewrites_one_line_on_a_tty():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    stream, clock = Tty(), FakeClock()
    bar = Progress(100, stream=stream, clock=clock)
    bar.begin(50)  # resumed: 50 trials from the log do not count in the rate
    clock.t = 10.0
    bar.update(**fields(60))
    clock.t = 20.0
    bar.update(final=True, **fields(70))
    text = stream.getvalue()
    assert text.startswith("\rtrials 60/100") and "1 trials/s | ETA 40s" in text
    assert text.count("\r") == 2 and text.endswith("\n") and text.count("\n") == 1


def test_progress_disabled_prints_nothing():
    stream = io.StringIO()
    Progress(10, enabled=False, stream=stream).update(final=True, **fields(10))
    assert stream.getvalue() == ""


def test_format_duration():
    assert [format_duration(s) for s in (0, 59.4, 61, 3600 * 2 + 60 * 5)] == [
        "0s",
        "59s",
        "1m01s",
        "2h05m",
    ]


def test_run_prints_progress_to_stderr(capsys):
    run(
        h.make_optimizer(),
        h.pendulum_trial,
        RunConfig(budget=6, batch_size=2, backend="sequential", progress_every=1),
    )
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3 and err[-1].startswith("trials 6/6 |")
