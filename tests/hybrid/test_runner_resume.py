"""Resume: after a SIGKILL, a kill between log and checkpoint, a torn line; identity refusal."""

import functools
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

import hybrid
from hybrid.runner import RunDirectoryError, added_field, describe_callable, read_log, run
from hybrid.runner.store import RunStore
from tests.hybrid import runner_helpers as h
from tests.hybrid.test_runner import comparable

SCRIPT = Path(__file__).with_name("runner_script.py")


class Interrupted(BaseException):
    """Stands in for the process dying at a chosen point of a batch's writes."""


def uninterrupted(tmp_path, trial, **overrides):
    return run(
        h.make_optimizer(3),
        trial,
        h.config_for(tmp_path / "reference", **overrides),
        progress=False,
    ).records


def assert_complete_and_identical(records, reference, budget):
    assert [r["index"] for r in records] == list(range(budget))  # consecutive, no duplicates
    assert comparable(records) == comparable(reference)


def test_sigkill_mid_run_then_resume_gives_the_uninterrupted_run(tmp_path):
    out, budget, delay = tmp_path / "killed", 40, 0.05
    proc = subprocess.Popen(
        [sys.executable, str(SCRIPT), str(out), str(budget), "4", "2", str(delay)],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "trials.jsonl").exists() and len(read_log(out)) >= 12:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the runner finished before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)  # the runner itself, mid-run
        proc.wait(timeout=10)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # and its orphaned loky workers
        except ProcessLookupError:
            pass
    logged = read_log(out)
    assert 12 <= len(logged) < budget
    trial = functools.partial(h.slow_trial, delay_s=delay)
    # resume in this process, on another backend: the sequence must not depend on it
    resumed = run(
        h.make_optimizer(3), trial, h.config_for(out, budget=budget), resume=True, progress=False
    )
    assert comparable(resumed.records[: len(logged)]) == comparable(logged[: len(resumed.records)])
    reference = uninterrupted(tmp_path, trial, budget=budget)
    assert_complete_and_identical(resumed.records, reference, budget)
    assert_complete_and_identical(read_log(out), reference, budget)
    assert resumed.optimizer.n_told == budget


def interrupt_on_call(monkeypatch, method, call_number, before=None):
    """Make RunStore.<method> die on its call_number-th call (after ``before`` ran, if given)."""
    original = getattr(RunStore, method)
    calls = {"n": 0}

    def patched(self, *args):
        calls["n"] += 1
        if calls["n"] == call_number:
            if before is not None:
                before(self, *args)
            raise Interrupted()
        return original(self, *args)

    monkeypatch.setattr(RunStore, method, patched)


def calls_of(path):
    return path.read_text().split() if path.exists() else []


def test_a_kill_between_log_and_checkpoint_replays_the_logged_batch(tmp_path, monkeypatch):
    calls = tmp_path / "calls.txt"
    trial = functools.partial(h.counting_trial, calls_file=str(calls))
    out = tmp_path / "run"
    # checkpoint call 1 is the initial one; call 3 follows the log write of batch 1
    interrupt_on_call(monkeypatch, "write_checkpoint", 3)
    with pytest.raises(Interrupted):
        run(h.make_optimizer(3), trial, h.config_for(out), progress=False)
    monkeypatch.undo()
    assert len(read_log(out)) == 8
    assert json.loads((out / "checkpoint.json").read_text())["trials_done"] == 4
    ran_before = calls_of(calls)
    resumed = run(h.make_optimizer(3), trial, h.config_for(out), resume=True, progress=False)
    ran_after = calls_of(calls)[len(ran_before) :]
    assert len(ran_before) == 8 and len(ran_after) == 12  # batch 1 was told, not run again
    logged_seeds = {str(r["seed"]) for r in resumed.records[4:8]}
    assert logged_seeds.isdisjoint(ran_after)
    reference = uninterrupted(
        tmp_path, functools.partial(h.counting_trial, calls_file=str(tmp_path / "ref.txt"))
    )
    assert_complete_and_identical(resumed.records, reference, 20)


def test_a_torn_batch_is_cut_off_and_run_again(tmp_path, monkeypatch):
    out = tmp_path / "run"

    def write_one_and_a_half_lines(store, records):
        text = "".join(json.dumps(r) + "\n" for r in records)
        cut = len(json.dumps(records[0])) + 1 + len(json.dumps(records[1])) // 2
        with open(store.log_path, "a") as f:
            f.write(text[:cut])

    interrupt_on_call(monkeypatch, "append_batch", 3, before=write_one_and_a_half_lines)
    with pytest.raises(Interrupted):
        run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out), progress=False)
    monkeypatch.undo()
    assert not (out / "trials.jsonl").read_bytes().endswith(b"\n")
    assert len(read_log(out)) == 9  # two whole batches, one line of the third, one torn line
    resumed = run(
        h.make_optimizer(3), h.pendulum_trial, h.config_for(out), resume=True, progress=False
    )
    reference = uninterrupted(tmp_path, h.pendulum_trial)
    assert_complete_and_identical(resumed.records, reference, 20)
    assert_complete_and_identical(read_log(out), reference, 20)


def test_resuming_a_finished_run_runs_nothing(tmp_path):
    calls = tmp_path / "calls.txt"
    trial = functools.partial(h.counting_trial, calls_file=str(calls))
    first = run(h.make_optimizer(3), trial, h.config_for(tmp_path / "run"), progress=False)
    again = run(
        h.make_optimizer(3), trial, h.config_for(tmp_path / "run"), resume=True, progress=False
    )
    assert len(calls_of(calls)) == 20
    assert again.records == json.loads(json.dumps(first.records))
    assert again.optimizer.n_told == 20 and again.ended_by == "budget"
    assert again.optimizer.best[1] == first.optimizer.best[1]


def test_resume_into_an_empty_directory_starts_the_run(tmp_path):
    result = run(
        h.make_optimizer(3),
        h.pendulum_trial,
        h.config_for(tmp_path / "new"),
        resume=True,
        progress=False,
    )
    assert len(read_log(tmp_path / "new")) == 20 == len(result.records)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"seed": 8}, "seed"),
        ({"budget": 24}, "budget"),
        ({"batch_size": 5}, "batch_size"),
        ({"timeout_s": 3.0}, "timeout_s"),
        ({"describe": {"script": "other"}}, "describe.script"),
        ({"optimizer_seed": 4}, "optimizer.seed"),
        ({"trial": h.slow_trial}, "trial"),
    ],
)
def test_a_directory_of_another_configuration_is_refused(tmp_path, change, field):
    out = tmp_path / "run"
    run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), progress=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    change = dict(change)
    optimizer = h.make_optimizer(change.pop("optimizer_seed", 3))
    trial = change.pop("trial", h.pendulum_trial)
    overrides = {"budget": 8, **change}
    with pytest.raises(RunDirectoryError, match=f"holds another configuration.*{field}: stored"):
        run(optimizer, trial, h.config_for(out, **overrides), resume=True, progress=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_refusal_names_an_option_the_folder_was_written_without(tmp_path):
    out = tmp_path / "run"
    run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), progress=False)
    manifest = json.loads((out / "manifest.json").read_text())
    del manifest["identity"]["optimizer"]["options"][
        "stop_after"
    ]  # as if written before it existed
    (out / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(
        RunDirectoryError, match=r"optimizer\.options\.stop_after: stored \(absent\), this run None"
    ):
        run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), resume=True)


def test_n_jobs_and_backend_may_change_between_sessions(tmp_path):
    out = tmp_path / "run"
    run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), progress=False)
    resumed = run(
        h.make_optimizer(3),
        h.pendulum_trial,
        h.config_for(out, budget=8, backend="threading", n_jobs=2),
        resume=True,
        progress=False,
    )
    assert len(resumed.records) == 8


def test_a_restored_optimizer_that_asks_other_points_is_refused(tmp_path, monkeypatch):
    out = tmp_path / "run"
    interrupt_on_call(monkeypatch, "write_checkpoint", 3)
    with pytest.raises(Interrupted):
        run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out), progress=False)
    monkeypatch.undo()
    lines = (out / "trials.jsonl").read_text().splitlines()
    tampered = json.loads(lines[5])
    tampered["x"][0] = 0.123
    lines[5] = json.dumps(tampered)
    (out / "trials.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(RunDirectoryError) as info:
        run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out), resume=True, progress=False)
    assert "trials.jsonl: trial 5 has x[0]=0.123, the optimizer asks 0." in str(info.value)
    assert "(line 6, batch 1, replayed from checkpoint.json's 4 trials)" in str(info.value)
    assert "cut it back before line 5 to run again from there" in str(info.value)


def test_an_edited_log_replayed_without_its_checkpoint_names_the_trial_and_the_remedy(tmp_path):
    cmaes = functools.partial(hybrid.make, "cmaes", h.BOUNDS, seed=3)
    out = tmp_path / "run"
    run(cmaes(), h.pendulum_trial, h.config_for(out), progress=False)
    log = out / "trials.jsonl"
    lines = log.read_text().splitlines(keepends=True)
    edited = {**json.loads(lines[5]), "success": True}
    edited["reward"] += 5.0
    lines[5] = json.dumps(edited) + "\n"  # trial 5 (batch 1) made a better success
    log.write_text("".join(lines))
    (out / "checkpoint.json").unlink()  # the remedy of a garbage checkpoint
    with pytest.raises(RunDirectoryError) as info:
        run(cmaes(), h.pendulum_trial, h.config_for(out), resume=True, progress=False)
    message = str(info.value)  # it blamed the optimizer's state_dict, naming no line
    assert message.startswith(f"{log}: trial 8 has x[") and "\n" not in message
    assert "(line 9, batch 2, replayed from the log's start (no checkpoint)): a trial" in message
    assert "cut it back before line 1 to run again from there" in message


def test_a_corrupt_log_line_is_refused_not_dropped(tmp_path):
    out = tmp_path / "run"
    run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), progress=False)
    lines = (out / "trials.jsonl").read_text().splitlines()
    lines[2] = lines[2][:10]
    (out / "trials.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(RunDirectoryError, match="line 3 is not valid JSON"):
        run(
            h.make_optimizer(3),
            h.pendulum_trial,
            h.config_for(out, budget=8),
            resume=True,
            progress=False,
        )


@pytest.mark.parametrize("name", ["random", "cmaes", "qarl", "hybrid"])
def test_resume_is_exact_with_the_built_in_optimizers(tmp_path, monkeypatch, name):
    import hybrid

    if name not in hybrid.available():
        pytest.skip(f"optimizer {name!r} is not registered yet")

    def optimizer():
        return hybrid.make(name, h.BOUNDS, seed=1)

    config = functools.partial(h.config_for, budget=16, batch_size=4, describe={"opt": name})
    interrupt_on_call(monkeypatch, "append_batch", 3)
    with pytest.raises(Interrupted):
        run(optimizer, h.pendulum_trial, config(tmp_path / "run"), progress=False)
    monkeypatch.undo()
    resumed = run(
        optimizer, h.pendulum_trial, config(tmp_path / "run"), resume=True, progress=False
    )
    reference = run(optimizer, h.pendulum_trial, config(tmp_path / "ref"), progress=False)
    assert_complete_and_identical(resumed.records, reference.records, 16)


@dataclass(frozen=True)
class Inner:
    width: float = 1.0
    later: float = added_field(0.0)


@dataclass(frozen=True)
class PendulumTrial:
    """A dataclass trial with a field added later (``added_field``), at the top and nested."""

    steps: int = 400
    inner: Inner = Inner()
    drive: float = added_field(0.0)

    def __call__(self, x, seed: int):
        return h.pendulum_trial(x, seed, self.steps + int(10 * self.drive))


def test_a_field_added_later_keeps_older_folders_resumable_until_it_changes(tmp_path):
    assert describe_callable(PendulumTrial())["fields"] == {"steps": 400, "inner": {"width": 1.0}}
    changed = describe_callable(PendulumTrial(inner=Inner(later=0.5), drive=2.0))["fields"]
    assert changed == {"steps": 400, "inner": {"width": 1.0, "later": 0.5}, "drive": 2.0}
    out = tmp_path / "run"
    run(h.make_optimizer(3), PendulumTrial(), h.config_for(out, budget=8), progress=False)
    stored = json.loads((out / "manifest.json").read_text())["identity"]["trial"]["fields"]
    assert "drive" not in stored and "later" not in stored["inner"]  # as a folder written before
    resumed = run(
        h.make_optimizer(3),
        PendulumTrial(),
        h.config_for(out, budget=8),
        progress=False,
        resume=True,
    )
    assert len(resumed.records) == 8
    with pytest.raises(
        RunDirectoryError, match=r"trial\.fields\.drive: stored \(absent\), this run 2"
    ):
        run(
            h.make_optimizer(3),
            PendulumTrial(drive=2.0),
            h.config_for(out, budget=8),
            resume=True,
            progress=False,
        )


def test_an_option_added_later_is_left_out_of_the_identity_at_its_previous_value(tmp_path):
    import hybrid
    from hybrid.runner import optimizer_identity

    bounds = [(0.0, 1.0)] * 3
    now = optimizer_identity(hybrid.make("hybrid", bounds=bounds))["options"]
    before = optimizer_identity(
        hybrid.make("hybrid", bounds=bounds, region_confirm_trials=0, screen_collapse_ratio=0.0)
    )["options"]
    assert now["region_confirm_trials"] == 40 and now["screen_collapse_ratio"] == 0.01
    assert "region_confirm_trials" not in before and "screen_collapse_ratio" not in before
    # a folder written before the options existed resumes with those values, not the defaults
    out = tmp_path / "run"
    old = functools.partial(
        hybrid.make, "hybrid", bounds=bounds, region_confirm_trials=0, screen_collapse_ratio=0.0
    )
    run(old(), h.pendulum_trial, h.config_for(out, budget=8), progress=False)
    assert len(run(old(), h.pendulum_trial, h.config_for(out, budget=8), resume=True).records) == 8
    with pytest.raises(
        RunDirectoryError, match=r"region_confirm_trials: stored \(absent\), this run 40"
    ):
        run(
            hybrid.make("hybrid", bounds=bounds),
            h.pendulum_trial,
            h.config_for(out, budget=8),
            resume=True,
        )


@pytest.mark.parametrize(
    "field, value",
    [
        ("reward", float("nan")),
        ("reward", 10**400),
        ("x", ["a", "b", "c"]),
        ("unit", [0.1]),
        ("metrics", None),
    ],
)
def test_an_edited_record_is_refused_naming_the_field_and_the_log_kept(tmp_path, field, value):
    out = tmp_path / "run"
    run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), progress=False)
    log = out / "trials.jsonl"
    lines = log.read_text().splitlines()
    record = json.loads(lines[2])
    record[field] = value
    lines[2] = json.dumps(record)
    log.write_text("\n".join(lines) + "\n")
    before = log.read_bytes()
    with pytest.raises(RunDirectoryError, match=f"record 2 has {field}="):
        run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), resume=True)
    assert log.read_bytes() == before


def test_a_folder_killed_before_its_log_was_created_resumes(tmp_path):
    out = tmp_path / "run"
    first = run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), progress=False)
    # the state a kill between writing manifest.json and creating trials.jsonl leaves
    for name in ("trials.jsonl", "checkpoint.json"):
        (out / name).unlink(missing_ok=True)
    again = run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=8), resume=True)
    assert [r["x"] for r in again.records] == [r["x"] for r in first.records]
