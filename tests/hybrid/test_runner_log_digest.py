"""The log behind a checkpoint: an edited trial before it is refused (the checkpoint's digest of
the log), naming the batches between two marks; the digest's size grows as log2 of the batches; a
checkpoint of an earlier version (without the digest, or with one tag per batch) still resumes;
the digest is kept batch by batch; a whole last record that lost only its newline is kept."""

import functools
import hashlib
import json

import pytest

from hybrid.runner import RunDirectoryError, logdigest, read_log, run
from tests.hybrid import runner_helpers as h
from tests.hybrid.test_runner_resume import Interrupted, calls_of, interrupt_on_call


def finished_run(out, budget=20):
    return run(
        h.make_optimizer(3), h.pendulum_trial, h.config_for(out, budget=budget), progress=False
    )


def resume(out, budget=20, trial=h.pendulum_trial):
    return run(
        h.make_optimizer(3), trial, h.config_for(out, budget=budget), resume=True, progress=False
    )


def edit_line(log, i, edit):
    lines = log.read_text().splitlines(keepends=True)
    record = json.loads(lines[i])
    edit(record)
    lines[i] = json.dumps(record) + "\n"
    log.write_text("".join(lines))


def killed_after_two_batches(out, monkeypatch, trial=h.pendulum_trial):
    """A run killed between its third batch's log write and its checkpoint (4 + 4 checkpointed
    trials, 4 more logged)."""
    interrupt_on_call(monkeypatch, "write_checkpoint", 4)
    with pytest.raises(Interrupted):
        run(h.make_optimizer(3), trial, h.config_for(out), progress=False)
    monkeypatch.undo()


def killed_counting_run(tmp_path, monkeypatch):
    """``killed_after_two_batches`` with a trial that counts its calls: (folder, trial, the
    trials it ran so far)."""
    calls = tmp_path / "calls.txt"
    trial = functools.partial(h.counting_trial, calls_file=str(calls))
    out = tmp_path / "run"
    killed_after_two_batches(out, monkeypatch, trial)
    return out, trial, lambda: len(calls_of(calls))


def flip(record):
    record["success"] = not record["success"]


def raise_reward(record):
    record["reward"] = record["reward"] + 0.25


@pytest.mark.parametrize("edit", [flip, raise_reward])
def test_a_trial_edited_before_the_checkpoint_is_refused_naming_its_batch(tmp_path, edit):
    out = tmp_path / "run"
    finished_run(out)
    edit_line(out / "trials.jsonl", 5, edit)  # trial 5, batch 1
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(RunDirectoryError) as info:
        resume(out)
    message = str(info.value)
    assert "\n" not in message and str(out / "trials.jsonl") in message
    assert "lines 5-8 (batch 1, trials 4-7) differ from the trials checkpoint.json" in message
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_the_remedy_of_an_edited_log_resumes(tmp_path):
    out = tmp_path / "run"
    reference = finished_run(tmp_path / "reference").records
    finished_run(out)
    log = out / "trials.jsonl"
    edit_line(log, 5, flip)
    with pytest.raises(RunDirectoryError, match="cut it back before line 5 and delete"):
        resume(out)
    log.write_bytes(b"".join(log.read_bytes().splitlines(keepends=True)[:4]))
    (out / "checkpoint.json").unlink()
    resumed = resume(out)
    assert [r["x"] for r in resumed.records] == [r["x"] for r in reference]


def test_an_edit_after_the_checkpoint_is_told_as_logged(tmp_path, monkeypatch):
    out = tmp_path / "run"
    killed_after_two_batches(out, monkeypatch)
    edit_line(out / "trials.jsonl", 9, raise_reward)  # logged after the last checkpoint
    resumed = resume(out)
    assert resumed.records[9] == read_log(out)[9]  # the log and the state agree


def test_a_checkpoint_without_a_digest_resumes_and_the_next_one_has_it(tmp_path, monkeypatch):
    out = tmp_path / "run"
    killed_after_two_batches(out, monkeypatch)
    path = out / "checkpoint.json"
    old = json.loads(path.read_text())
    del old["log"]  # as an earlier version wrote it
    path.write_text(json.dumps(old))
    reference = finished_run(tmp_path / "reference").records
    assert [r["x"] for r in resume(out).records] == [r["x"] for r in reference]
    log = (out / "trials.jsonl").read_bytes()
    digest = json.loads(path.read_text())["log"]
    assert digest["bytes"] == len(log) and digest["sha256"] == hashlib.sha256(log).hexdigest()
    assert [m[:2] for m in digest["marks"]] == [[1, 4], [2, 8], [4, 16], [5, 20]]
    edit_line(out / "trials.jsonl", 1, flip)  # batch 0, covered since the resume
    with pytest.raises(RunDirectoryError, match=r"lines 1-4 \(batch 0"):
        resume(out)


def test_a_log_shorter_than_the_checkpoint_names_both_and_deleting_it_resumes(tmp_path):
    out = tmp_path / "run"
    reference = finished_run(tmp_path / "reference").records
    finished_run(out)
    log = out / "trials.jsonl"
    log.write_bytes(b"".join(log.read_bytes().splitlines(keepends=True)[:14]))  # a copy's
    with pytest.raises(RunDirectoryError) as info:
        resume(out)
    message = str(info.value)
    assert f"{log} holds 14 trials, expected at least 20 (checkpoint.json's trials_done)" in message
    assert "delete checkpoint.json to resume from the log's trials" in message
    assert "\n" not in message
    (out / "checkpoint.json").unlink()
    assert [r["x"] for r in resume(out).records] == [r["x"] for r in reference]


def test_trials_appended_after_a_resume_resume_again(tmp_path, monkeypatch):
    out, trial, ran = killed_counting_run(tmp_path, monkeypatch)
    assert len(resume(out, trial=trial).records) == 20
    before = ran()
    assert len(resume(out, budget=20, trial=trial).records) == 20
    assert ran() == before  # the second resume ran nothing


@pytest.mark.parametrize(
    "log, match",
    [
        ({"bytes": 0, "sha256": "", "batches": [[4, "x"]]}, "is not the digest of its 20"),
        ([1, 2], "is not the digest"),
        ({"batches": [[True, "x"]] * 20}, "is not the digest"),
        (None, "log=None is not the digest"),
        ({"batches": [[1, "0" * 12]] * 20}, "is not the digest"),  # no whole-log digest
        ({"bytes": 1, "sha256": "0" * 64, "batches": [[1, "x"]] * 20}, "is not the digest"),
        ({"bytes": 1, "sha256": "0" * 64, "marks": [[5, 19, "0" * 12]]}, "of its 20 trials in 5"),
        ({"bytes": 1, "sha256": "0" * 64, "marks": [[4, 20, "0" * 12]]}, "is not the digest"),
        ({"bytes": 1, "sha256": "0" * 64, "marks": [[5, 20, "x"]]}, "is not the digest"),
        ({"bytes": 1, "sha256": "0" * 64, "marks": [[2, 8, "0" * 12], [1, 4, "0" * 12]]}, "not"),
        ({"bytes": 1, "sha256": "0" * 64, "marks": [[1, 4, "0" * 12], [5, 20, "0" * 12]]}, "not"),
        ({"bytes": 1, "sha256": "0" * 64, "marks": [[5, 4, "0" * 12]]}, "is not the digest"),
        ({"bytes": 1, "sha256": "0" * 64, "marks": []}, "is not the digest"),
    ],
)
def test_a_malformed_digest_names_the_checkpoint(tmp_path, log, match):
    out = tmp_path / "run"
    finished_run(out)
    path = out / "checkpoint.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), "log": log}))
    with pytest.raises(RunDirectoryError, match=match) as info:
        resume(out)
    assert "checkpoint.json" in str(info.value) and "delete it to resume" in str(info.value)


def test_the_digest_hashes_each_logged_byte_a_bounded_number_of_times(tmp_path, monkeypatch):
    hashed = []
    real = hashlib.sha256

    class Counting:
        def __init__(self, data=b""):
            self._h = real(data)
            hashed.append(len(data))

        def update(self, data):
            hashed.append(len(data))
            self._h.update(data)

        def hexdigest(self):
            return self._h.hexdigest()

    monkeypatch.setattr(logdigest.hashlib, "sha256", Counting)
    out = tmp_path / "run"
    finished_run(out, budget=80)
    size = (out / "trials.jsonl").stat().st_size
    assert sum(hashed) <= size  # the whole log's digest, its marks read off it: no re-hashing


# ----- a last record without its newline --------------------------------------------------
def test_a_last_record_that_lost_only_its_newline_is_kept_and_the_newline_restored(tmp_path):
    out = tmp_path / "run"
    finished_run(out)
    log = out / "trials.jsonl"
    whole = log.read_bytes()
    log.write_bytes(whole[:-1])
    assert len(read_log(out)) == 20
    resumed = resume(out)
    assert len(resumed.records) == 20
    assert log.read_bytes() == whole


def test_a_logged_batch_whose_last_newline_is_lost_is_replayed_not_run(tmp_path, monkeypatch):
    out, trial, ran = killed_counting_run(tmp_path, monkeypatch)
    log = out / "trials.jsonl"
    log.write_bytes(log.read_bytes()[:-1])
    before = ran()
    resume(out, trial=trial)
    assert ran() - before == 8  # batch 2 was told, not run again
    assert log.read_bytes().endswith(b"\n") and len(read_log(out)) == 20


def test_a_torn_last_line_that_is_not_a_whole_record_is_still_cut(tmp_path, monkeypatch):
    out, trial, ran = killed_counting_run(tmp_path, monkeypatch)
    log = out / "trials.jsonl"
    log.write_bytes(log.read_bytes()[:-2])  # its closing brace is gone too
    assert len(read_log(out)) == 11
    before = ran()
    assert len(resume(out, trial=trial).records) == 20
    assert ran() - before == 12  # the torn batch ran again
