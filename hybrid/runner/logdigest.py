"""The checkpoint's digest of the log: how a resume tells a log edited before the checkpoint.

A checkpoint's ``log`` field::

    {"bytes": size of the log it covers, "sha256": the sha256 of those bytes (64 hex),
     "marks": [[batches, trials, tag], ...]}

A mark is kept after batch 1, 2, 4, 8, ... and after the last batch: ``tag`` is the first
``TAG_CHARS`` hex digits of the sha256 of the log's first ``trials`` records (its first
``batches`` batches). So the digest holds O(log n) marks for n batches (a checkpoint written
after every batch does not grow with the run), every byte of the log is covered by the whole
sha256, and an edit is placed between two marks: "batches 64-127" (0-based, as the log's
``batch`` field). The digest is kept as batches are appended, never by reading the log again.

Read too: a checkpoint of version 0.3.12 and earlier whose ``batches`` is one ``[trials, tag]``
per batch (its edits named to the batch; the next checkpoint has the marks).
"""

from __future__ import annotations

import hashlib

TAG_CHARS = 12  # hex characters of a mark's digest (the whole log's: all 64)


def line_start(ends: list[int], i: int) -> int:
    """The byte offset where record ``i``'s line starts (the log's size with ``i`` records)."""
    return ends[i - 1] if i else 0


def batch_sizes(records: list[dict]) -> list[int]:
    """The trials of each batch of consecutive ``records`` (by their ``batch`` field)."""
    sizes: list[int] = []
    for i, r in enumerate(records):
        if i and r["batch"] == records[i - 1]["batch"]:
            sizes[-1] += 1
        else:
            sizes.append(1)
    return sizes


def _kept(batches: int) -> bool:
    """Whether the mark after ``batches`` batches stays when the next batch is added."""
    return batches & (batches - 1) == 0  # 1, 2, 4, 8, ...


class LogDigest:
    """The sha256 of the log's bytes and its marks (module docstring), kept as batches are
    appended."""

    def __init__(self):
        self._whole = hashlib.sha256()
        self.size = 0
        self.marks: list[list] = []  # [batches, trials, tag of the log up to there]

    def add(self, data: bytes, trials: int) -> None:
        batches, done = self.marks[-1][:2] if self.marks else (0, 0)
        self._whole.update(data)
        self.size += len(data)
        if self.marks and not _kept(batches):
            self.marks.pop()  # the previous last batch's mark
        self.marks.append([batches + 1, done + trials, self._whole.hexdigest()[:TAG_CHARS]])

    def as_dict(self) -> dict:
        return {"bytes": self.size, "sha256": self._whole.hexdigest(), "marks": self.marks}

    def matches(self, stored: dict) -> bool:
        return [self.size, self._whole.hexdigest()] == [stored.get("bytes"), stored.get("sha256")]


def digest_of(data: bytes, ends: list[int], sizes: list[int]) -> LogDigest:
    """The ``LogDigest`` of the log's first ``sum(sizes)`` records, batch by batch."""
    digest, first = LogDigest(), 0
    for n in sizes:
        digest.add(data[line_start(ends, first) : ends[first + n - 1]], n)
        first += n
    return digest


def is_hex(value, length: int) -> bool:
    return (
        isinstance(value, str)
        and len(value) == length
        and all(c in "0123456789abcdef" for c in value)
    )


def stored_marks(stored, done: int, batches_done: int) -> list[tuple[int, int, str]] | None:
    """The (batches, trials, tag) marks of a stored digest of ``done`` trials in
    ``batches_done`` batches, cumulative, oldest first (a per-batch digest of an earlier version:
    one mark per batch); None if it is not such a digest."""
    if not (
        isinstance(stored, dict)
        and type(stored.get("bytes")) is int
        and is_hex(stored.get("sha256"), 64)
    ):
        return None
    if "marks" in stored:
        marks = _triples(stored["marks"])
        if marks is None or not _well_placed(marks):
            return None
        return marks if (marks[-1][:2] if marks else (0, 0)) == (batches_done, done) else None
    return _per_batch(stored.get("batches"), done)


def _triples(marks) -> list[tuple[int, int, str]] | None:
    if not isinstance(marks, list) or not all(
        isinstance(m, list)
        and len(m) == 3
        and type(m[0]) is int
        and type(m[1]) is int
        and is_hex(m[2], TAG_CHARS)
        for m in marks
    ):
        return None
    return [tuple(m) for m in marks]


def _well_placed(marks: list[tuple[int, int, str]]) -> bool:
    """The marks after batches 1, 2, 4, ... and the last, with at least one trial a batch."""
    last = marks[-1][0] if marks else 0
    powers = [2**i for i in range(last.bit_length()) if 2**i < last]
    if [m[0] for m in marks] != powers + [last] * bool(last):
        return False
    previous = (0, 0)
    for batches, trials, _ in marks:
        if trials - previous[1] < batches - previous[0]:
            return False
        previous = (batches, trials)
    return True


def _per_batch(batches, done: int) -> list[tuple[int, int, str]] | None:
    """The per-batch digest of an earlier version as cumulative marks."""
    if not isinstance(batches, list) or not all(
        isinstance(b, list)
        and len(b) == 2
        and type(b[0]) is int
        and b[0] > 0
        and is_hex(b[1], TAG_CHARS)
        for b in batches
    ):
        return None
    marks, trials = [], 0
    for k, (n, tag) in enumerate(batches):
        trials += n
        marks.append((k + 1, trials, tag))
    return marks if trials == done else None


def first_changed(
    marks: list[tuple[int, int, str]], data: bytes, ends: list[int], per_batch: bool
) -> tuple[int, int, int, int] | None:
    """(first batch, last batch, first trial, end trial) of the first span between two marks
    whose bytes in ``data`` differ from the mark's digest; None if every mark holds.
    ``per_batch``: the marks are one per batch, each the digest of its own batch's bytes."""
    whole, batches, trials = hashlib.sha256(), 0, 0
    for b, t, tag in marks:
        part = data[line_start(ends, trials) : line_start(ends, t)]
        if per_batch:
            now = hashlib.sha256(part).hexdigest()[:TAG_CHARS]
        else:
            whole.update(part)
            now = whole.hexdigest()[:TAG_CHARS]
        if now != tag:
            return batches, b - 1, trials, t
        batches, trials = b, t
    return None
