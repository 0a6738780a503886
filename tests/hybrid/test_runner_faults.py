"""Fault injection at the runner: concurrent runs on one folder, SIGTERM and SIGKILL of the runner
(its workers must end with it), garbage and tampered checkpoints, logs and manifests."""

import base64
import functools
import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import hybrid
from hybrid.landscapes import make_landscape
from hybrid.runner import RunConfig, RunDirectoryError, read_log, run
from hybrid.runner.store import LOCK, FolderLock, FolderLockedError, RunStore
from tests.fault_helpers import checkout_env, process_group, wait_for
from tests.hybrid import runner_helpers as h
from tests.hybrid.test_runner import comparable

SCRIPT = Path(__file__).with_name("runner_script.py")
DELAY = 0.05


def start_script(out, budget=40, n_jobs=2, delay=DELAY):
    return subprocess.Popen(
        [sys.executable, str(SCRIPT), str(out), str(budget), "4", str(n_jobs), str(delay)],
        start_new_session=True,
        env=checkout_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def kill_group(proc):
    for pid in process_group(proc.pid):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def reference(tmp_path, budget=40, delay=DELAY, **overrides):
    trial = functools.partial(h.slow_trial, delay_s=delay)
    config = h.config_for(tmp_path / "reference", budget=budget, **overrides)
    return run(h.make_optimizer(3), trial, config, progress=False).records


def resume_here(out, budget=40, delay=DELAY, **overrides):
    trial = functools.partial(h.slow_trial, delay_s=delay)
    return run(
        h.make_optimizer(3),
        trial,
        h.config_for(out, budget=budget, **overrides),
        resume=True,
        progress=False,
    )


def holder_pid(out):
    text = (out / LOCK).read_text() if (out / LOCK).exists() else ""
    return int(text.split()[0]) if text.strip() else None


# ----- the lock -----------------------------------------------------------------------------
def test_a_second_run_on_a_folder_is_refused_naming_the_holder(tmp_path):
    out, budget, delay = tmp_path / "run", 24, 0.25  # the first run lasts a few seconds
    first = start_script(out, budget=budget, delay=delay)
    try:
        wait_for(lambda: holder_pid(out) == first.pid, 30, "the first run to take the lock")
        second = start_script(out, budget=budget, delay=delay)
        _, err = second.communicate(timeout=60)
        assert second.returncode != 0
        assert f"is in use by process {first.pid} on" in err and "FolderLockedError" in err
        _, err = first.communicate(timeout=120)
        assert first.returncode == 0, err
    finally:
        kill_group(first)
    records = read_log(out)
    assert [r["index"] for r in records] == list(range(budget))
    assert comparable(records) == comparable(
        reference(tmp_path, budget, delay, backend="loky", n_jobs=2)
    )


LOCK_PROBE = (
    "import sys; from hybrid.runner.store import FolderLock\n"
    "try:\n    FolderLock(sys.argv[1]).acquire()\nexcept Exception as e:\n"
    "    print(e); sys.exit(3)\n"
)


def _lock_from_another_process(folder):
    return subprocess.run(
        [sys.executable, "-c", LOCK_PROBE, str(folder)],
        env=checkout_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_a_lock_file_deleted_while_held_still_keeps_a_second_process_out(tmp_path):
    with FolderLock(tmp_path):
        (tmp_path / LOCK).unlink()  # a user tidying the folder during the run
        refused = _lock_from_another_process(tmp_path)
        assert refused.returncode == 3, refused.stdout + refused.stderr
        assert f"{tmp_path} is in use by process unknown" in refused.stdout
    assert _lock_from_another_process(tmp_path).returncode == 0  # released


def test_the_lock_is_reentrant_in_a_process_and_exclusive_between_processes(tmp_path):
    with FolderLock(tmp_path):
        with FolderLock(tmp_path):  # the same process: re-entrant
            pass
        refused = _lock_from_another_process(tmp_path)  # still held after the inner release
        assert refused.returncode == 3 and f"process {os.getpid()} on" in refused.stdout
    assert _lock_from_another_process(tmp_path).returncode == 0  # released


def test_a_second_run_of_one_process_on_a_folder_is_refused_however_it_is_spelt(tmp_path):
    out = tmp_path / "run"
    (tmp_path / "link").symlink_to(out, target_is_directory=True)
    with RunStore(out).lock():  # a run of this process (a thread, a run_many job) holds it
        with FolderLock(tmp_path / "link"):  # a study's lock is shared with its run
            pass
        with pytest.raises(FolderLockedError) as info:
            run(h.make_optimizer(3), h.pendulum_trial, h.config_for(tmp_path / "link"))
        assert (
            f"is in use by another run of this process ({os.getpid()}, as {os.path.realpath(out)})"
            in str(info.value)
        )
    assert not (out / "trials.jsonl").exists()
    assert len(run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out)).records) == 20


def test_a_lock_that_is_a_symbolic_link_is_refused_and_its_target_kept(tmp_path):
    log = tmp_path / "trials.jsonl"
    log.write_text('{"index": 0}\n')
    (tmp_path / LOCK).symlink_to(log.name)
    with pytest.raises(RunDirectoryError, match="is a symbolic link; remove it"):
        FolderLock(tmp_path).acquire()
    assert log.read_text() == '{"index": 0}\n'


def test_a_stale_lock_file_of_a_dead_process_does_not_block(tmp_path):
    out, budget, delay = tmp_path / "run", 24, 0.2
    proc = start_script(out, budget=budget, delay=delay)
    try:
        wait_for(
            lambda: (out / "trials.jsonl").exists() and len(read_log(out)) >= 8, 60, "8 trials"
        )
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        kill_group(proc)
    assert holder_pid(out) == proc.pid  # its PID stays in the file, the flock does not
    assert len(read_log(out)) < budget
    resumed = resume_here(out, budget, delay, backend="loky", n_jobs=2)
    assert comparable(resumed.records) == comparable(
        reference(tmp_path, budget, delay, backend="loky", n_jobs=2)
    )


# ----- signals: the workers end with the runner ---------------------------------------------
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_workers_end_with_the_runner_and_the_run_resumes(tmp_path, sig):
    out, budget, delay = tmp_path / "run", 60, 0.2
    proc = start_script(out, budget=budget, delay=delay)
    try:
        wait_for(
            lambda: (out / "trials.jsonl").exists() and len(read_log(out)) >= 12, 60, "12 trials"
        )
        workers = [p for p in process_group(proc.pid) if p != proc.pid]
        assert workers, "the run should have started loky workers"
        os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=30)
        start = time.monotonic()
        wait_for(lambda: not process_group(proc.pid), 15, "the workers to end")
        lingered = time.monotonic() - start
    finally:
        kill_group(proc)
    assert lingered < 15
    if sig == signal.SIGTERM:
        assert "RunTerminated" in err
    logged = read_log(out)
    assert 12 <= len(logged) < budget
    resumed = resume_here(out, budget=budget, delay=delay, backend="loky", n_jobs=2)
    assert [r["index"] for r in resumed.records] == list(range(budget))
    assert comparable(resumed.records[: len(logged)]) == comparable(logged)


# ----- torn and garbage files ---------------------------------------------------------------
@pytest.fixture
def finished(tmp_path):
    out = tmp_path / "run"
    resume_here(out, budget=20)
    return out


def resume_finished(out):
    return resume_here(out, budget=20)


def test_a_garbage_checkpoint_names_the_file_and_deleting_it_recovers(finished, tmp_path):
    log = (finished / "trials.jsonl").read_text()
    (finished / "checkpoint.json").write_text('{"trials_done": 12, "batch')
    with pytest.raises(
        RunDirectoryError,
        match=r"checkpoint.json is not valid JSON .*delete it "
        r"to resume from the log",
    ):
        resume_finished(finished)
    (finished / "checkpoint.json").unlink()
    resumed = resume_finished(finished)
    assert (finished / "trials.jsonl").read_text() == log  # replayed, nothing re-run
    assert comparable(resumed.records) == comparable(reference(tmp_path, budget=20))


@pytest.mark.parametrize(
    "content,match",
    [
        ("[1, 2]", "is not a checkpoint"),
        ('{"trials_done": 4, "batches_done": 1}', "field 'optimizer' is missing"),
        ('{"trials_done": -4, "batches_done": 1, "optimizer": {}}', "trials_done=-4"),
        (
            '{"trials_done": 4, "batches_done": 1, "optimizer": {"n_told": 4, "best": null, '
            '"state": {}}}',
            "rng",
        ),
    ],
)
def test_a_malformed_checkpoint_is_refused_with_the_remedy(finished, content, match):
    (finished / "checkpoint.json").write_text(content)
    with pytest.raises(RunDirectoryError, match=match) as info:
        resume_finished(finished)
    assert "delete it to resume from the log" in str(info.value)


def test_a_leftover_temporary_checkpoint_is_ignored(finished, tmp_path):
    (finished / ".checkpoint.json.tmp").write_text("garbage from a kill mid-write")
    assert comparable(resume_finished(finished).records) == comparable(
        reference(tmp_path, budget=20)
    )


@pytest.mark.parametrize(
    "line,match",
    [
        ("not json", "line 3 is not valid JSON"),
        ("[1, 2, 3]", "line 3 is not a trial record"),
        ('{"index": 2}', "record 2 has batch=None"),
    ],
)
def test_a_garbage_log_line_names_the_line_and_the_remedy(finished, line, match):
    log = finished / "trials.jsonl"
    lines = log.read_text().splitlines(keepends=True)
    lines[2] = line + "\n"
    log.write_text("".join(lines))
    with pytest.raises(RunDirectoryError, match=match) as info:
        resume_finished(finished)
    assert "trials.jsonl" in str(info.value) and "cut the log back before that line" in str(
        info.value
    )


def test_a_garbage_manifest_is_refused_naming_it(finished):
    (finished / "manifest.json").write_text("{{{")
    with pytest.raises(RunDirectoryError, match="manifest.json is not valid JSON"):
        resume_finished(finished)


def test_a_checkpoint_with_a_pickle_payload_cannot_run_code(tmp_path):
    class Payload:
        def __reduce__(self):
            return (os.system, (f"touch {tmp_path / 'ran'}",))

    trial = make_landscape("ball", dim=3, seed=0)
    config = RunConfig(
        budget=16, batch_size=4, seed=0, backend="sequential", out_dir=tmp_path / "run"
    )
    run(hybrid.make("cmaes", bounds=trial.bounds, seed=0), trial, config, progress=False)
    path = tmp_path / "run" / "checkpoint.json"
    checkpoint = json.loads(path.read_text())
    checkpoint["optimizer"]["state"] = {
        "pickle": base64.b64encode(pickle.dumps(Payload())).decode(),
        "generation": [],
        "handed": 0,
        "told": [],
    }
    path.write_text(json.dumps(checkpoint))
    with pytest.raises(RunDirectoryError, match="pickle.*refused.*delete it to resume"):
        run(
            hybrid.make("cmaes", bounds=trial.bounds, seed=0),
            trial,
            config,
            resume=True,
            progress=False,
        )
    assert not (tmp_path / "ran").exists()
    path.unlink()  # the remedy: the log replays the run
    resumed = run(
        hybrid.make("cmaes", bounds=trial.bounds, seed=0),
        trial,
        config,
        resume=True,
        progress=False,
    )
    assert [r["index"] for r in resumed.records] == list(range(16))


def test_folder_locked_error_is_a_run_directory_error():
    assert issubclass(FolderLockedError, RunDirectoryError)


# ----- a copy of the folder made with hard links ----------------------------------------------
def hard_linked_copy(src: Path, dst: Path) -> None:
    dst.mkdir()
    for p in src.iterdir():
        if p.is_file():
            os.link(p, dst / p.name)


def run_pendulum(out, budget, resume=False):
    config = h.config_for(out, budget=budget)
    return run(h.make_optimizer(3), h.pendulum_trial, config, resume=resume, progress=False)


def test_a_hard_linked_copy_keeps_its_log_when_the_original_goes_on(tmp_path):
    whole = run_pendulum(tmp_path / "whole", 32).records
    run_pendulum(tmp_path / "a", 32)
    log = tmp_path / "a" / "trials.jsonl"
    kept = log.read_bytes().splitlines(keepends=True)[:16]
    log.write_bytes(b"".join(kept) + b'{"index": 16, "torn')  # as a run killed mid-write
    (tmp_path / "a" / "checkpoint.json").unlink()  # the resume replays the 16 from the log
    hard_linked_copy(tmp_path / "a", tmp_path / "b")
    copied = (tmp_path / "b" / "trials.jsonl").read_bytes()
    assert os.stat(tmp_path / "b" / "trials.jsonl").st_nlink == 2

    assert comparable(run_pendulum(tmp_path / "a", 32, resume=True).records) == comparable(whole)
    assert (tmp_path / "b" / "trials.jsonl").read_bytes() == copied  # neither cut nor appended
    assert os.stat(tmp_path / "b" / "trials.jsonl").st_nlink == 1
    assert comparable(run_pendulum(tmp_path / "b", 32, resume=True).records) == comparable(whole)
    assert comparable(read_log(tmp_path / "a")) == comparable(read_log(tmp_path / "b"))
    leftovers = [p.name for d in ("a", "b") for p in (tmp_path / d).iterdir()]
    assert not [n for n in leftovers if n.endswith(".tmp")]
