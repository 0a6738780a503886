"""The run directory: manifest, append-only trial log, atomic optimizer checkpoint.

Layout of ``out_dir``::

    manifest.json     the run's identity (written once); a resume with another identity is refused
    trials.jsonl      one JSON object per trial, appended batch by batch, flushed and fsync'd
    checkpoint.json   the optimizer state after the last complete batch (temp file + os.replace)
                      and ``log``: the sha256 of the log's bytes it covers, with O(log n) marks

    .lock             held (``fcntl.flock``) by the process using the folder; holds its PID

Write order per batch: the batch's trial lines (flush + fsync), then the checkpoint. So after a
crash the log holds every trial of the checkpoint, possibly followed by one more batch (killed
between the two writes) and possibly by a torn last line (killed during the write). A last line
that is a whole record without its newline (the write cut just before it) is a trial: it is kept
and its newline written back.

The checkpoint's ``log`` digest (``hybrid.runner.logdigest``) is kept batch by batch as the log
is appended (never by reading the log again) and its size grows with the log's batches as
log2(n); a resume refuses a log whose bytes before the checkpoint differ from those the optimizer
state was built from, naming the batches where it first differs. A checkpoint without it (a
folder of an earlier version) resumes as before.

One process at a time: ``FolderLock`` takes an exclusive ``flock`` on the folder and on ``.lock``
for the whole run (a study holds its folder's lock too; a ``.lock`` deleted during the run keeps
no one out, the folder's own lock does); a second process on the same folder is refused with
``FolderLockedError`` naming the holder's PID. The kernel releases a flock when its holder dies,
so a SIGKILLed run never leaves a stale lock behind. Within one process the lock is re-entrant
(a study and its run may share a folder), but two runs of one process on one folder are refused
too (``RunLock``), however the folder is spelt.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import secrets
import shutil
import socket
import stat
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .logdigest import LogDigest, batch_sizes, digest_of, first_changed, stored_marks

MANIFEST = "manifest.json"
LOG = "trials.jsonl"
CHECKPOINT = "checkpoint.json"
LOCK = ".lock"
FORMAT = 1
LOG_REMEDY = (
    "cut the log back before that line to resume from the trials before it, or start "
    "a new run elsewhere"
)
CHECKPOINT_REMEDY = (
    f"delete it to resume from the log ({LOG}: every logged batch is re-asked "
    "and checked, none is run again)"
)


class RunDirectoryError(RuntimeError):
    """The run directory cannot be used for this run (another configuration, or inconsistent)."""


class FolderLockedError(RunDirectoryError):
    """Another process holds the folder's lock."""


class FolderLock:
    """An exclusive, re-entrant (per process) ``flock`` on ``folder/.lock`` and on the folder
    itself: a ``.lock`` deleted while its holder runs does not let a second process in (it would
    lock a new file of that name), the folder's own lock still refuses it.

    with FolderLock(folder):      # FolderLockedError if another process holds it
        ...
    """

    _held: dict[str, list] = {}  # real path -> [file object, depth]
    _guard = threading.Lock()

    def __init__(self, folder):
        self.folder = Path(folder)
        self.path = self.folder / LOCK

    def acquire(self) -> "FolderLock":
        key = os.path.realpath(self.path)
        with self._guard:
            held = self._held.get(key)
            if held is not None:
                held[1] += 1
                return self
            folder_fd = os.open(self.folder, os.O_RDONLY | os.O_DIRECTORY)
            try:
                fcntl.flock(folder_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                f = self._open()
            except BlockingIOError:
                os.close(folder_fd)
                raise self._locked(None) from None
            except BaseException:
                os.close(folder_fd)
                raise
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:  # a process of a version that locks the file alone
                error = self._locked(f)
                f.close()
                os.close(folder_fd)
                raise error from None
            except BaseException:
                f.close()
                os.close(folder_fd)
                raise
            f.seek(0)
            f.truncate()
            f.write(f"{os.getpid()} on {socket.gethostname()}\n")
            f.flush()
            self._held[key] = [f, 1, folder_fd]
        return self

    def _locked(self, f) -> FolderLockedError:
        """The refusal, naming the holder's process as its ``.lock`` says (if it is there)."""
        try:
            if f is not None:
                f.seek(0)
                holder = f.read().strip()
            else:
                with open(self.path, encoding="utf-8", errors="replace") as lock:
                    holder = lock.read(200).strip()
        except OSError:
            holder = ""
        return FolderLockedError(
            f"{self.folder} is in use by process {holder or 'unknown'} (it holds {self.path}); "
            "wait for it to end or choose another folder"
        )

    def _open(self):
        """The lock file, never through a symbolic link (its target would be overwritten with
        the holder's process id) nor anything but a regular file."""
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError:
            if self.path.is_symlink():
                raise RunDirectoryError(
                    f"{self.path} is a symbolic link; remove it (the lock is the folder's own file)"
                ) from None
            raise
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise RunDirectoryError(f"{self.path} is not a regular file; remove it")
        return os.fdopen(fd, "a+", encoding="utf-8")

    def release(self) -> None:
        key = os.path.realpath(self.path)
        with self._guard:
            held = self._held.get(key)
            if held is None:
                return
            held[1] -= 1
            if held[1] == 0:
                del self._held[key]
                held[0].close()  # closing the file and the folder releases their flocks
                os.close(held[2])

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


class RunLock:
    """A run's hold on its folder: the folder's ``FolderLock`` (which a study holding the folder
    shares) and, within this process, no other run on that folder however it is spelt (a
    relative or absolute path, a symbolic link), so two runs never append to one log."""

    _running: set[str] = set()  # real paths of the folders of this process's runs
    _guard = threading.Lock()

    def __init__(self, folder):
        self.folder = Path(folder)
        self._lock = FolderLock(self.folder)
        self._key = ""

    def __enter__(self) -> "RunLock":
        self._lock.acquire()
        key = os.path.realpath(self.folder)
        with self._guard:
            if key in self._running:
                self._lock.release()
                raise FolderLockedError(
                    f"{self.folder} is in use by another run of this process ({os.getpid()}, "
                    f"as {key}); give each run its own folder"
                )
            self._running.add(key)
        self._key = key
        return self

    def __exit__(self, *exc) -> None:
        with self._guard:
            self._running.discard(self._key)
        self._lock.release()


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # platforms without directory fds
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_json_atomic(path: Path, data: Any) -> None:
    """Write ``data`` to ``path`` so that a reader sees the old file or the new one, never half."""
    # Infinity/NaN allowed: optimizer states may hold them
    write_text_atomic(path, json.dumps(data))


# ``write_text_atomic``'s temporary files: ".<name>.<pid>.<8 hex digits>.tmp" beside the file
_TEMPORARY = re.compile(r"\.(.+)\.[0-9]+\.[0-9a-f]{8}\.tmp")


def is_leftover_temporary(name: str) -> bool:
    """A file name of ``write_text_atomic``'s temporary files: one that a process killed
    (SIGKILL, power loss) during the write left behind; the file it was writing is untouched."""
    return _TEMPORARY.fullmatch(name) is not None


def remove_leftover_temporaries(folder: Path) -> list[str]:
    """Delete ``write_text_atomic``'s leftover temporary files in ``folder`` (not below it), for
    a caller that holds the folder's lock, so no other process is writing there; returns their
    names."""
    removed = []
    for p in sorted(Path(folder).iterdir()):
        if is_leftover_temporary(p.name) and p.is_file() and not p.is_symlink():
            p.unlink(missing_ok=True)
            removed.append(p.name)
    return removed


def _temporary_beside(path: Path) -> Path:
    """A new temporary file name beside ``path`` (``is_leftover_temporary`` knows it)."""
    return path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file of its own beside it (a unique name, so
    no leftover is ever in the way) and ``os.replace``; an error names ``path``, never the
    temporary file, which is removed."""
    path = Path(path)
    tmp = _temporary_beside(path)
    try:
        with open(tmp, "x", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.filename not in (None, str(tmp)) and exc.filename2 != str(tmp):
            raise  # about another file (none is opened here)
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    except BaseException:  # e.g. Ctrl-C during the write: no temporary file left behind either
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def read_json(path: Path, remedy: str = "restore it or use another folder") -> Any:
    """Parse a JSON file; a file that does not parse raises RunDirectoryError naming it and
    ``remedy``."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
        raise RunDirectoryError(f"{path} is not valid JSON ({exc}); {remedy}") from None


def read_log_lines(path: Path) -> tuple[list[dict], list[int]]:
    """Parse a JSON-lines log; return (records, end byte offset of each record's line)."""
    _, records, ends = read_log_data(path)
    return records, ends


def read_log_data(path: Path) -> tuple[bytes, list[dict], list[int]]:
    """(the log's bytes, its records, the end byte offset of each record's line).

    A last line without its newline that is a whole record (a JSON object) is kept, the newline
    added to the bytes returned (not to the file: ``RunStore.restore_newline``); any other last
    line without its newline is a torn write and is left out. A complete line that does not
    parse is corruption, not a torn write, and raises ``RunDirectoryError``.
    """
    data = path.read_bytes() if path.exists() else b""
    if _whole_last_record(data):
        data += b"\n"
    records, ends, pos = [], [], 0
    while True:
        nl = data.find(b"\n", pos)
        if nl < 0:
            break
        line = data[pos:nl]
        if line.strip():
            records.append(_parse_line(path, line, len(records) + 1))
            ends.append(nl + 1)
        pos = nl + 1
    return data, records, ends


def _whole_last_record(data: bytes) -> bool:
    """Whether ``data`` ends with a whole JSON object that lacks only its newline."""
    tail = data[data.rfind(b"\n") + 1 :]
    if not tail.strip():
        return False
    try:
        return isinstance(json.loads(tail), dict)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
        return False


def _parse_line(path: Path, line: bytes, number: int) -> dict:
    try:
        record = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
        raise RunDirectoryError(
            f"{path}: line {number} is not valid JSON ({exc}); the log is corrupt: {LOG_REMEDY}"
        ) from None
    if not isinstance(record, dict):
        raise RunDirectoryError(
            f"{path}: line {number} is not a trial record (a JSON object); {LOG_REMEDY}"
        )
    return record


def read_log(out_dir) -> list[dict]:
    """The trial records of a run directory (a torn last line left out)."""
    return read_log_lines(Path(out_dir) / LOG)[0]


_ABSENT = object()


def identity_differences(stored, current, path: str = "") -> list[tuple[str, object, object]]:
    """(dotted path, stored value, current value) of every leaf where two identities differ,
    so a refusal names the option that changed (``_ABSENT``: the key is missing on that side,
    e.g. an option added after the folder was written)."""
    if isinstance(stored, dict) and isinstance(current, dict):
        out = []
        for key in sorted(set(stored) | set(current)):
            sub = f"{path}.{key}" if path else str(key)
            out += identity_differences(stored.get(key, _ABSENT), current.get(key, _ABSENT), sub)
        return out
    return [] if stored == current else [(path, stored, current)]


def _shown(value) -> str:
    return "(absent)" if value is _ABSENT else repr(value)


@dataclass
class RunStore:
    """The files of one run directory."""

    out_dir: Path
    digest: LogDigest = field(default_factory=LogDigest)  # of the log this process wrote or read

    def __post_init__(self):
        self.out_dir = Path(self.out_dir)

    @property
    def manifest_path(self) -> Path:
        return self.out_dir / MANIFEST

    @property
    def log_path(self) -> Path:
        return self.out_dir / LOG

    @property
    def checkpoint_path(self) -> Path:
        return self.out_dir / CHECKPOINT

    def holds_a_run(self) -> bool:
        return any(p.exists() for p in (self.manifest_path, self.log_path, self.checkpoint_path))

    def create(self, manifest: dict) -> None:
        """Start a new run directory; refuse one that already holds a run."""
        if self.holds_a_run():
            raise RunDirectoryError(
                f"{self.out_dir} already holds a run; pass resume=True to "
                "continue it or choose another out_dir (it is never "
                "overwritten)"
            )
        self.out_dir.mkdir(parents=True, exist_ok=True)
        write_json_atomic(self.manifest_path, {"format": FORMAT, **manifest})
        self.log_path.touch()

    def check_identity(self, identity: dict) -> dict:
        """Compare the stored identity with this run's; refuse a mismatch, naming the fields."""
        if not self.manifest_path.exists():
            raise RunDirectoryError(
                f"{self.out_dir} has trial files but no {MANIFEST}; "
                "it is not a run directory of hybrid.runner"
            )
        stored = read_json(
            self.manifest_path,
            "the run's identity is lost: restore the file or start a new run in another folder",
        )
        if not isinstance(stored, dict) or not isinstance(stored.get("identity", {}), dict):
            raise RunDirectoryError(
                f"{self.manifest_path} is not a run manifest; restore it "
                "or start a new run in another folder"
            )
        if stored.get("format") != FORMAT:
            raise RunDirectoryError(
                f"{self.manifest_path}: format {stored.get('format')!r}, expected {FORMAT}"
            )
        differing = identity_differences(stored.get("identity", {}), identity)
        if differing:
            details = "; ".join(
                f"{path}: stored {_shown(theirs)}, this run {_shown(ours)}"
                for path, theirs, ours in differing
            )
            raise RunDirectoryError(
                f"{self.out_dir} holds another configuration, refusing to resume it ({details})"
            )
        return stored

    def own_log(self) -> None:
        """Give this folder a log of its own when another path shares its file: a copy of the
        folder made with hard links (``cp -al``, a snapshot tool) shares the log's inode, and
        appending to it or cutting it in place would change the other folder's trials too. The
        log is copied beside itself and the copy put in its place (``os.replace``), so the
        other folder keeps the file as it was. Called before every change of the log in place."""
        try:
            st = os.stat(self.log_path)
        except FileNotFoundError:
            return
        if st.st_nlink <= 1 or not stat.S_ISREG(st.st_mode):
            return
        tmp = _temporary_beside(self.log_path)
        try:
            shutil.copyfile(self.log_path, tmp)
            with open(tmp, "rb") as f:
                os.fsync(f.fileno())
            os.replace(tmp, self.log_path)
        finally:
            tmp.unlink(missing_ok=True)
        _fsync_dir(self.out_dir)

    def append_batch(self, records: list[dict]) -> None:
        """Append one batch's records as JSON lines, then flush and fsync (and add them to the
        log's digest)."""
        data = "".join(json.dumps(r, allow_nan=False) + "\n" for r in records).encode("utf-8")
        self.own_log()
        with open(self.log_path, "ab") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        self.digest.add(data, len(records))

    def restore_newline(self) -> None:
        """Write back the newline of a last record that lost only it (``read_log_data``): one
        appended byte, so the file is whole before the write and after it."""
        self.own_log()
        with open(self.log_path, "ab") as f:
            f.write(b"\n")
            f.flush()
            os.fsync(f.fileno())

    def truncate_log(self, size: int) -> None:
        """Cut the log back to ``size`` bytes (a torn line or an incomplete batch after a crash)."""
        self.own_log()
        with open(self.log_path, "r+b") as f:
            f.truncate(size)
            f.flush()
            os.fsync(f.fileno())

    def write_checkpoint(self, checkpoint: dict) -> None:
        write_json_atomic(self.checkpoint_path, checkpoint)

    def read_checkpoint(self) -> dict | None:
        if not self.checkpoint_path.exists():
            return None
        checkpoint = read_json(self.checkpoint_path, CHECKPOINT_REMEDY)
        if not isinstance(checkpoint, dict):
            raise RunDirectoryError(
                f"{self.checkpoint_path} is not a checkpoint (a JSON object); {CHECKPOINT_REMEDY}"
            )
        return checkpoint

    def lock(self) -> RunLock:
        """The run's lock on its folder (created with the folder); use as
        ``with store.lock(): ...``."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        return RunLock(self.out_dir)

    def check_digest(
        self, checkpoint: dict | None, data: bytes, ends: list[int], records: list[dict]
    ) -> None:
        """Refuse a log whose first ``len(records)`` records are not the bytes the checkpoint's
        ``log`` digest was taken of, naming the batches between the two marks where they first
        differ (``hybrid.runner.logdigest``); then keep the digest of those records to go on
        from. No checkpoint, or one of an earlier version (no ``log`` field; a ``log`` of null
        is refused): the records are taken as they are."""
        self.digest = digest_of(data, ends, batch_sizes(records))
        if checkpoint is None or "log" not in checkpoint:
            return
        stored = checkpoint["log"]
        marks = stored_marks(stored, len(records), checkpoint.get("batches_done"))
        if marks is None:
            raise RunDirectoryError(
                f"{self.checkpoint_path}: log={stored!r:.60} is not the digest of its "
                f"{len(records)} trials in {checkpoint.get('batches_done')} batches; "
                f"{CHECKPOINT_REMEDY}"
            )
        changed = first_changed(marks, data, ends, per_batch="marks" not in stored)
        if changed is not None:
            b0, b1, t0, t1 = changed
            batches = f"batch {b0}" if b0 == b1 else f"batches {b0}-{b1}"
            self._refuse_edited(f"lines {t0 + 1}-{t1} ({batches}, trials {t0}-{t1 - 1})", t0)
        if not self.digest.matches(stored):
            self._refuse_edited(f"its first {stored['bytes']} bytes", 0)

    def _refuse_edited(self, where: str, first: int) -> None:
        raise RunDirectoryError(
            f"{self.log_path}: {where} differ from the trials {self.checkpoint_path.name} was "
            "written after (the log was edited; the optimizer state holds the original "
            f"trials): restore the log, or cut it back before line {first + 1} and delete "
            f"{self.checkpoint_path.name} to run again from there"
        )
