"""The checkpoint's digest of the log stays small: marks after batches 1, 2, 4, 8, ... and the
last, so an edit is named to the batches between two marks; checkpoints written with one tag per
batch (version 0.3.12) still resume and still refuse an edit, naming its batch."""

import hashlib
import json

import pytest

from hybrid.runner import RunDirectoryError, RunStore, run
from hybrid.runner.logdigest import LogDigest
from tests.hybrid import runner_helpers as h
from tests.hybrid.test_runner_log_digest import edit_line, flip, killed_after_two_batches


def short_trial(x, seed):
    return h.pendulum_trial(x, seed, steps=20)


def one_by_one(out, budget):
    config = h.config_for(out, budget=budget, batch_size=1)
    return run(h.make_optimizer(3), short_trial, config, progress=False)


def resume_one_by_one(out, budget):
    config = h.config_for(out, budget=budget, batch_size=1)
    return run(h.make_optimizer(3), short_trial, config, resume=True, progress=False)


def test_the_digest_keeps_a_mark_per_power_of_two_and_the_last():
    digest = LogDigest()
    for k in range(1, 100_001):
        digest.add(b'{"index": 0}\n', 1)
        if k in (1, 2, 3, 1000):
            powers = [2**i for i in range(k.bit_length()) if 2**i < k]
            assert [m[0] for m in digest.marks] == [*powers, k]
    assert [m[0] for m in digest.marks] == [*(2**i for i in range(17)), 100_000]
    assert len(json.dumps(digest.as_dict())) < 1000


def test_a_checkpoint_after_every_trial_does_not_grow_with_the_run(tmp_path, monkeypatch):
    sizes = []
    real = RunStore.write_checkpoint

    def write(self, checkpoint):
        sizes.append(len(json.dumps(checkpoint["log"])))
        real(self, checkpoint)

    monkeypatch.setattr(RunStore, "write_checkpoint", write)
    out = tmp_path / "run"
    one_by_one(out, 300)
    marks = json.loads((out / "checkpoint.json").read_text())["log"]["marks"]
    assert [m[:2] for m in marks] == [[2**i, 2**i] for i in range(9)] + [[300, 300]]
    assert max(sizes) == sizes[-1] < 400  # one tag per batch would be about 5000


@pytest.mark.parametrize(
    "line, where",
    [
        (0, "lines 1-1 (batch 0, trials 0-0)"),
        (2, "lines 3-4 (batches 2-3, trials 2-3)"),
        (20, "lines 17-32 (batches 16-31, trials 16-31)"),
        (39, "lines 33-40 (batches 32-39, trials 32-39)"),
    ],
)
def test_an_edit_is_refused_naming_the_batches_between_its_marks(tmp_path, line, where):
    out = tmp_path / "run"
    one_by_one(out, 40)
    edit_line(out / "trials.jsonl", line, flip)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(RunDirectoryError) as info:
        resume_one_by_one(out, 40)
    message = str(info.value)
    assert f"{where} differ from the trials checkpoint.json" in message and "\n" not in message
    assert f"cut it back before line {where.split()[1].split('-')[0]} and delete" in message
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def per_batch_digest(out) -> dict:
    """The log's digest as version 0.3.12 wrote it: one [trials, tag] per batch."""
    data = (out / "trials.jsonl").read_bytes()
    lines = data.splitlines(keepends=True)
    batches = [json.loads(line)["batch"] for line in lines]
    tags, first = [], 0
    for k in sorted(set(batches)):
        n = batches.count(k)
        tags.append([n, hashlib.sha256(b"".join(lines[first : first + n])).hexdigest()[:12]])
        first += n
    return {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest(), "batches": tags}


def with_per_batch_digest(out, log_lines: int | None = None) -> None:
    path = out / "checkpoint.json"
    checkpoint = json.loads(path.read_text())
    log = out / "trials.jsonl"
    whole = log.read_bytes()
    if log_lines is not None:  # the digest of the checkpoint's trials only
        log.write_bytes(b"".join(whole.splitlines(keepends=True)[:log_lines]))
    checkpoint["log"] = per_batch_digest(out)
    log.write_bytes(whole)
    path.write_text(json.dumps(checkpoint))


def test_a_per_batch_digest_still_refuses_an_edit_naming_its_batch(tmp_path):
    out = tmp_path / "run"
    run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out), progress=False)
    with_per_batch_digest(out)
    resumed = run(
        h.make_optimizer(3), h.pendulum_trial, h.config_for(out), resume=True, progress=False
    )
    assert len(resumed.records) == 20
    edit_line(out / "trials.jsonl", 13, flip)
    with pytest.raises(RunDirectoryError, match=r"lines 13-16 \(batch 3, trials 12-15\) differ"):
        run(h.make_optimizer(3), h.pendulum_trial, h.config_for(out), resume=True, progress=False)


def test_a_per_batch_digest_resumes_and_the_next_checkpoint_has_marks(tmp_path, monkeypatch):
    out = tmp_path / "run"
    killed_after_two_batches(out, monkeypatch)  # 8 trials checkpointed, 4 more logged
    with_per_batch_digest(out, log_lines=8)
    reference = run(
        h.make_optimizer(3), h.pendulum_trial, h.config_for(tmp_path / "ref"), progress=False
    )
    resumed = run(
        h.make_optimizer(3), h.pendulum_trial, h.config_for(out), resume=True, progress=False
    )
    assert [r["x"] for r in resumed.records] == [r["x"] for r in reference.records]
    stored = json.loads((out / "checkpoint.json").read_text())["log"]
    lines = (out / "trials.jsonl").read_bytes().splitlines(keepends=True)
    prefix = [hashlib.sha256(b"".join(lines[:n])).hexdigest() for n in (4, 8, 16, 20)]
    assert stored["marks"] == [
        [b, n, p[:12]] for b, n, p in zip((1, 2, 4, 5), (4, 8, 16, 20), prefix)
    ]
    assert "batches" not in stored and stored["sha256"] == prefix[-1]
