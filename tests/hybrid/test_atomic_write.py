"""Atomic writes (the checkpoint, the manifest, a study's JSON files): an error names the user's
file, never the temporary one, and no temporary file is left behind or in the way."""

import errno
import json

import pytest

from hybrid.errors import one_line
from hybrid.runner import store
from studies.lib import common


@pytest.mark.parametrize("write", [store.write_json_atomic, common.write_json])
def test_a_leftover_temporary_name_is_not_in_the_way(tmp_path, write):
    for leftover in (".checkpoint.json.tmp", "checkpoint.json.tmp"):  # earlier versions' names
        (tmp_path / leftover).mkdir()
    write(tmp_path / "checkpoint.json", {"a": 1})
    assert json.loads((tmp_path / "checkpoint.json").read_text()) == {"a": 1}


def refuse_fsync(fd):
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("write", [store.write_json_atomic, common.write_json])
def test_a_failed_write_names_the_file_and_leaves_no_temporary_file(tmp_path, monkeypatch, write):
    path = tmp_path / "summary.json"
    path.write_text('{"old": true}')
    monkeypatch.setattr(store.os, "fsync", refuse_fsync)
    with pytest.raises(OSError) as info:
        write(path, {"new": True})
    assert one_line(info.value).startswith(f"{path}: No space left on device; free space")
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]
    assert json.loads(path.read_text()) == {"old": True}  # the old file, whole


def test_a_folder_in_place_of_the_file_is_named_not_the_temporary_file(tmp_path):
    path = tmp_path / "summary.json"
    path.mkdir()
    with pytest.raises(OSError) as info:
        common.write_json(path, {})
    assert one_line(info.value).startswith(f"{path}: Is a directory")
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def interrupt_fsync(fd):
    raise KeyboardInterrupt


@pytest.mark.parametrize("write", [store.write_json_atomic, common.write_json])
def test_an_interrupted_write_leaves_no_temporary_file(tmp_path, monkeypatch, write):
    path = tmp_path / "summary.json"
    path.write_text('{"old": true}')
    monkeypatch.setattr(store.os, "fsync", interrupt_fsync)
    with pytest.raises(KeyboardInterrupt):
        write(path, {"new": True})
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]
    assert json.loads(path.read_text()) == {"old": True}


def test_the_temporary_file_a_killed_write_leaves_is_recognised_and_removed(tmp_path, monkeypatch):
    made = []

    def killed(src, dst):  # the process dies between writing the temporary file and the rename
        made.append(src)
        raise KeyboardInterrupt

    monkeypatch.setattr(store.os, "replace", killed)
    with pytest.raises(KeyboardInterrupt):
        store.write_json_atomic(tmp_path / "study.json", {"a": 1})
    name = made[0].name
    assert store.is_leftover_temporary(name)
    (tmp_path / name).write_text("{half")  # what a SIGKILL would have left
    for kept in ("study.json.tmp", ".study.json.tmp", ".x.12.abc.tmp", "notes.txt"):
        (tmp_path / kept).write_text("mine")
    assert store.remove_leftover_temporaries(tmp_path) == [name]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["study.json.tmp", ".study.json.tmp", ".x.12.abc.tmp", "notes.txt"]
    )
