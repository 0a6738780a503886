"""Fault injection at the study command lines: a SIGKILLed study resumed twice at once, foreign
folders, changed settings on --resume, bad settings, garbage files, --debug, and one-line errors
(exit code 2) from every CLI."""

import functools
import json
import os
import shutil
import signal
import sys
import time
from pathlib import Path
from subprocess import PIPE, Popen

import pytest

from hybrid.errors import UsageError, one_line
from hybrid.runner import RunDirectoryError
from hybrid.runner.store import LOCK
from robots import __main__ as robots_cli
from studies import atlas, bench, nao, slopes
from studies.lib import common
from tests.fault_helpers import checkout_env, process_group, wait_for

# a NAO study of short trials: 24 trials in 3 batches, no probe
STUDY = ("--robot", "nao", "--budget", "24", "--duration", "2", "--probe", "0", "--no-progress")


def one_error_line(err: str, *needles) -> str:
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1, f"expected one line, got:\n{err}"
    for needle in needles:
        assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"
    return lines[0]


def start_atlas(cwd: Path, *args) -> Popen:
    """``python -m studies.atlas args`` in a new session in ``cwd``, its output captured."""
    return Popen(
        [sys.executable, "-m", "studies.atlas", *map(str, args)],
        cwd=cwd,
        env=checkout_env(),
        start_new_session=True,
        stdout=PIPE,
        stderr=PIPE,
        text=True,
    )


def wait_for_first_batch(folder: Path) -> None:
    """Until the study in ``folder`` has logged its first batch (8 trials; 120 s at most)."""
    log = folder / "trials.jsonl"
    wait_for(lambda: log.exists() and len(log.read_text().splitlines()) >= 8, 120, "8 trials")


def lock_holder(folder: Path):
    text = (folder / LOCK).read_text() if (folder / LOCK).exists() else ""
    return int(text.split()[0]) if text.strip() else None


@pytest.fixture(scope="module")
def killed_then_resumed_twice(tmp_path_factory):
    """SIGKILL a study after its first batch, then two resumes at once; and an uninterrupted run
    of the same study for comparison."""
    base = tmp_path_factory.mktemp("concurrent")
    out, whole = base / "study", base / "whole"

    start = functools.partial(start_atlas, base)
    procs = []
    try:
        first = start(*STUDY, "--n-jobs", "2", "--out", out)
        procs.append(first)
        wait_for_first_batch(out)
        os.kill(first.pid, signal.SIGKILL)
        first.communicate(timeout=30)
        wait_for(lambda: not process_group(first.pid), 15, "the killed study's workers to end")
        a = start("--resume", out, "--n-jobs", "1", "--no-progress")
        procs.append(a)
        wait_for(lambda: lock_holder(out) == a.pid, 60, "the first resume to take the lock")
        b = start("--resume", out, "--n-jobs", "1", "--no-progress")
        procs.append(b)
        _, b_err = b.communicate(timeout=120)
        _, a_err = a.communicate(timeout=300)
        w = start(*STUDY, "--n-jobs", "2", "--out", whole)
        procs.append(w)
        w.communicate(timeout=300)
    finally:
        for proc in procs:
            for pid in process_group(proc.pid):
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
    return {
        "out": out,
        "whole": whole,
        "a": (a.returncode, a_err, a.pid),
        "b": (b.returncode, b_err),
        "whole_rc": w.returncode,
    }


def _log(folder):
    return [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines()]


def test_two_concurrent_resumes_one_runs_the_other_exits_2_naming_its_pid(
    killed_then_resumed_twice,
):
    r = killed_then_resumed_twice
    a_rc, a_err, a_pid = r["a"]
    b_rc, b_err = r["b"]
    assert a_rc == 0, a_err
    assert b_rc == 2
    one_error_line(
        b_err, "python -m studies.atlas: error:", f"in use by process {a_pid}", str(r["out"])
    )
    log = _log(r["out"])
    assert [rec["index"] for rec in log] == list(range(24))  # no trial twice, none lost
    whole = _log(r["whole"])
    keys = ("index", "seed", "x", "success", "reward", "status")
    assert [{k: rec[k] for k in keys} for rec in log] == [
        {k: rec[k] for k in keys} for rec in whole
    ]


def test_sigterm_ends_the_study_with_its_workers_and_it_resumes(
    killed_then_resumed_twice, tmp_path
):
    out = tmp_path / "study"
    proc = start_atlas(tmp_path, *STUDY, "--n-jobs", "2", "--out", out)
    try:
        wait_for_first_batch(out)
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        wait_for(lambda: not process_group(proc.pid), 15, "the workers to end with the study")
    finally:
        for pid in process_group(proc.pid):
            os.kill(pid, signal.SIGKILL)
    assert proc.returncode == 128 + signal.SIGTERM
    assert study_lines(err) == [
        f"python -m studies.atlas: terminated (SIGTERM); continue it with --resume {out}"
    ]
    assert len(_log(out)) < 24
    assert atlas.main(["--resume", str(out), "--no-progress", "--n-jobs", "2"]) == 0
    keys = ("index", "seed", "x", "success", "reward", "status")
    assert [{k: r[k] for k in keys} for r in _log(out)] == [
        {k: r[k] for k in keys} for r in _log(killed_then_resumed_twice["whole"])
    ]


def study_lines(err: str) -> list[str]:
    """The study's own stderr lines: without PyBullet's banner and without the warning loky's
    resource-tracker process prints (with its source lines) when it cleans up a semaphore of a
    worker killed mid-batch, which a loaded machine sometimes shows."""
    lines, in_warning = [], False
    for line in err.splitlines():
        in_warning = "resource_tracker" in line or (in_warning and line[:1].isspace())
        if not in_warning and not line.startswith("pybullet build time"):
            lines.append(line)
    return lines


@pytest.fixture
def study(killed_then_resumed_twice, tmp_path):
    """A copy of the finished study folder, free to damage."""
    copy = tmp_path / "study"
    shutil.copytree(killed_then_resumed_twice["out"], copy)
    (copy / LOCK).unlink(missing_ok=True)
    return copy


def test_resume_refuses_changed_settings_in_one_line(study, capsys):
    code = atlas.main(
        [
            "--resume",
            str(study),
            "--budget",
            "48",
            "--seed",
            "5",
            "--optimizer",
            "cmaes",
            "--n-jobs",
            "1",
        ]
    )
    assert code == 2
    one_error_line(
        capsys.readouterr().err,
        "--budget 48 (the study has 24)",
        "--seed 5 (the study has 0)",
        "--optimizer cmaes (the study has hybrid)",
        "Only --n-jobs, --backend, --scheduler, --no-progress and --check-robot may be given",
    )


def test_resume_of_a_quick_study_compares_the_values_it_ran_with(tmp_path, capsys):
    folder = tmp_path / "quick"
    quick = ["--quick", "--robot", "nao", "--probe", "0", "--validate", "0", "--no-progress"]
    assert atlas.main([*quick, "--out", str(folder)]) == 0
    assert json.loads((folder / "study.json").read_text())["arguments"]["budget"] == 8
    assert atlas.main(["--resume", str(folder), "--budget", "8", "--no-progress"]) == 0
    capsys.readouterr()
    assert atlas.main(["--resume", str(folder), "--budget", "500", "--no-progress"]) == 2
    one_error_line(capsys.readouterr().err, "--budget 500 (the study has 8)")


def test_resume_names_an_option_the_folder_was_written_before(study, capsys):
    path = study / "study.json"
    stored = json.loads(path.read_text())
    del stored["arguments"]["x0"]  # as a folder written before --x0 existed
    path.write_text(json.dumps(stored))
    code = atlas.main(["--resume", str(study), "--x0", "random", "--n-jobs", "1"])
    assert code == 2
    one_error_line(capsys.readouterr().err, "--x0 (this folder was written before --x0 existed)")


def test_resume_accepts_execution_options_and_unchanged_settings(study, capsys):
    log = (study / "trials.jsonl").read_text()
    assert (
        atlas.main(
            [
                "--resume",
                str(study),
                "--n-jobs",
                "1",
                "--no-progress",
                "--robot",
                "nao",
                "--budget",
                "24",
            ]
        )
        == 0
    )
    assert (study / "trials.jsonl").read_text() == log


def test_a_garbage_checkpoint_gives_one_line_and_deleting_it_recovers(study, capsys):
    log = (study / "trials.jsonl").read_text()
    (study / "checkpoint.json").write_text('{"trials_done": 8, "optim')
    assert atlas.main(["--resume", str(study), "--no-progress"]) == 2
    one_error_line(
        capsys.readouterr().err, str(study / "checkpoint.json"), "delete it to resume from the log"
    )
    (study / "checkpoint.json").unlink()
    assert atlas.main(["--resume", str(study), "--no-progress", "--n-jobs", "1"]) == 0
    assert (study / "trials.jsonl").read_text() == log  # replayed, none run again


@pytest.mark.parametrize(
    "name,content,needle",
    [
        ("trials.jsonl", "garbage\n", "line 1 is not valid JSON"),
        ("study.json", "{not json", "study.json is not valid JSON"),
        ("study.json", "[]", "is not a study's settings"),
        ("manifest.json", "", "manifest.json is not valid JSON"),
    ],
)
def test_a_garbage_file_gives_one_line_naming_it(study, capsys, name, content, needle):
    (study / name).write_text(content)
    assert atlas.main(["--resume", str(study), "--no-progress"]) == 2
    one_error_line(capsys.readouterr().err, needle, str(study))


def test_tampered_stored_settings_are_refused_before_a_trial_runs(study, capsys):
    stored = json.loads((study / "study.json").read_text())
    stored["duration_s"] = 1e9
    (study / "study.json").write_text(json.dumps(stored))
    assert atlas.main(["--resume", str(study), "--no-progress"]) == 2
    one_error_line(capsys.readouterr().err, "study.json: bad settings", "duration_s")


def test_debug_shows_the_traceback(study, capsys, monkeypatch):
    (study / "checkpoint.json").write_text("garbage")
    with pytest.raises(RunDirectoryError, match="delete it to resume from the log"):
        atlas.main(["--resume", str(study), "--no-progress", "--debug"])
    monkeypatch.setenv("HYBRID_DEBUG", "1")
    with pytest.raises(RunDirectoryError):
        atlas.main(["--resume", str(study), "--no-progress"])


def test_debug_in_a_child_process_prints_the_traceback(study, cli):
    (study / "checkpoint.json").write_text("garbage")
    quiet = cli("studies.atlas", "--resume", study, "--no-progress")
    assert quiet.returncode == 2 and "Traceback" not in quiet.stderr
    one_error_line(quiet.stderr, "(--debug shows the traceback)")
    loud = cli("studies.atlas", "--resume", study, "--no-progress", "--debug")
    assert (
        loud.returncode != 0 and "Traceback" in loud.stderr and "RunDirectoryError" in loud.stderr
    )


# ----- new folders ---------------------------------------------------------------------------
def test_out_into_a_users_folder_is_refused_and_nothing_written(tmp_path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "summary.json").write_text('{"mine": 1}')
    assert atlas.main([*STUDY, "--out", str(folder)]) == 2
    one_error_line(capsys.readouterr().err, f"--out {folder} is not empty (summary.json)")
    assert sorted(p.name for p in folder.iterdir()) == ["summary.json"]
    assert (folder / "summary.json").read_text() == '{"mine": 1}'


def test_out_left_by_a_study_killed_in_its_first_write_starts_the_study(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()  # a SIGKILL while the first study.json was written leaves these two
    (folder / ".lock").write_text("")
    (folder / ".study.json.4242.0123abcd.tmp").write_text('{"half')
    assert atlas.main([*STUDY, "--out", str(folder)]) == 0
    assert json.loads((folder / "study.json").read_text())["robot"] == "nao"
    assert not list(folder.glob("*.tmp")) and not list(folder.glob(".*.tmp"))


def test_out_under_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    assert atlas.main([*STUDY, "--out", str(tmp_path / "file" / "sub")]) == 2
    one_error_line(capsys.readouterr().err, str(tmp_path / "file"))


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["--optimizer", "nope"], "unknown optimizer 'nope'"),
        (["--duration", "-1"], "duration_s=-1.0: expected a finite number in (0, 3600]"),
        (["--duration", "1e9"], "duration_s=1000000000.0: expected a finite number in (0, 3600]"),
        (["--target", "-2"], "target_m=-2.0: expected a finite number in (0, 1000]"),
        (["--settle", "-1"], "settle_s=-1.0: expected a finite number in [0, 3600]"),
    ],
)
def test_bad_settings_fail_before_anything_is_written(tmp_path, capsys, argv, needle):
    out = tmp_path / "study"
    assert atlas.main([*STUDY, *argv, "--out", str(out)]) == 2
    one_error_line(capsys.readouterr().err, needle)
    assert not out.exists()


@pytest.mark.parametrize(
    "argv", [["--duration", "nan"], ["--target", "nan"], ["--settle", "inf"], ["--duration", "abc"]]
)
def test_non_finite_numbers_are_refused_by_the_parser(tmp_path, capsys, argv):
    out = tmp_path / "study"
    with pytest.raises(SystemExit) as info:
        atlas.main([*STUDY, *argv, "--out", str(out)])
    assert info.value.code == 2
    assert "expected a" in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize(
    "module,argv,needle",
    [
        (nao, ["--duration", "1e9"], "duration_s"),
        (nao, ["--target", "-1"], "target_m"),
        (slopes, ["--duration", "-1"], "duration_s"),
        (slopes, ["--init-noise", "5"], "--init-noise 5.0"),
        (slopes, ["--arm-after", "-2"], "arm_after_s"),
    ],
)
def test_the_paper_studies_validate_before_writing(tmp_path, capsys, module, argv, needle):
    out = tmp_path / "study"
    assert module.main([*argv, "--out", str(out), "--no-progress"]) == 2
    one_error_line(capsys.readouterr().err, needle)
    assert not out.exists()


@pytest.mark.parametrize("module", [atlas, nao, slopes])
def test_a_bare_integer_for_seeds_is_refused_in_one_line_naming_it(tmp_path, capsys, module):
    out = tmp_path / "study"
    with pytest.raises(SystemExit) as info:
        module.main(["--seeds", "5", "--out", str(out), "--no-progress"])
    assert info.value.code == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error.endswith(
        "error: argument --seeds: expected a range A-B or a list A,B,C, got '5' "
        "(one seed: --seed 5)"
    )
    assert not out.exists()


@pytest.mark.parametrize(
    "module,argv,seeds",
    [
        (atlas, [], [0]),
        (nao, [], [0, 1, 2, 3, 4]),  # the old default count 5 from --seed 0
        (slopes, [], [0, 1, 2, 3, 4]),
        (nao, ["--quick"], [0, 1]),  # the old quick count 2
        (slopes, ["--quick"], [0, 1]),
        (atlas, ["--seed", "3"], [3]),
        (nao, ["--seed", "3"], [3]),
        (slopes, ["--seeds", "2,7"], [2, 7]),
        (atlas, ["--seed", "1", "--seeds", "1-3"], [1, 2, 3]),
    ],
)
def test_the_studies_spell_their_seeds_alike(module, argv, seeds):
    args, _ = common.parse_study_args(module.build_parser(), argv)
    cfg = module.settings(args)
    assert (cfg["seeds"], cfg["seed"]) == (seeds, seeds[0])


def test_a_seed_beside_other_seeds_is_refused(capsys):
    with pytest.raises(SystemExit):
        common.parse_study_args(nao.build_parser(), ["--seed", "3", "--seeds", "0-4"])
    assert "--seed 3 with --seeds 0,1,2,3,4" in capsys.readouterr().err


def test_resume_of_a_folder_that_stored_a_count_of_seeds_is_refused(tmp_path, capsys):
    args, _ = common.parse_study_args(nao.build_parser(), [])
    stored = {**nao.settings(args), "seeds": 5}  # what an older version stored
    (tmp_path / "study.json").write_text(json.dumps({**stored, "arguments": {"seeds": 5}}))
    assert nao.main(["--resume", str(tmp_path), "--no-progress"]) == 2
    one_error_line(capsys.readouterr().err, "study.json: bad settings: seeds=5 is a count of seeds")


def test_resume_of_a_folder_without_a_study_writes_nothing_into_it(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert nao.main(["--resume", str(tmp_path), "--no-progress"]) == 2
    one_error_line(capsys.readouterr().err, "no study.json, not a nao study folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_the_robots_cli_checks_the_render_folder_before_the_trial(tmp_path, capsys):
    start = time.perf_counter()
    code = robots_cli.main(
        [
            "--robot",
            "nao",
            "--params",
            "0.5,0.3,0.8",
            "--duration",
            "20",
            "--render",
            str(tmp_path / "missing" / "film.png"),
        ]
    )
    assert code == 2 and time.perf_counter() - start < 5  # a 20 s trial never ran
    one_error_line(
        capsys.readouterr().err, "python -m robots: error:", "no folder", str(tmp_path / "missing")
    )


def test_the_bench_cli_checks_its_output_path_first(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    assert (
        bench.main(
            ["--suite", "learning", "--quick", "--json", str(tmp_path / "file" / "report.json")]
        )
        == 2
    )
    one_error_line(capsys.readouterr().err, "python -m studies.bench: error:", "--json")


def test_os_errors_become_one_line_with_the_file_and_a_remedy():
    text = one_line(PermissionError(13, "Permission denied", "/x/study.json"))
    assert (
        text == "/x/study.json: Permission denied; check the permissions or choose another folder"
    )
    assert one_line(UsageError("a\nb")) == "a b"
    full = one_line(OSError(28, "No space left on device", "/x/trials.jsonl"))
    assert full == (
        "/x/trials.jsonl: No space left on device; free space on the disk, then continue "
        "(a study: --resume DIR; a run: resume=True)"
    )
    assert "copy the folder to a writable one" in one_line(OSError(30, "Read-only", "/x/a"))


def test_the_study_and_its_summary_record_the_package_versions(study):
    import numpy

    for name in ("study.json", "summary.json"):
        environment = json.loads((study / name).read_text())["environment"]
        assert environment["packages"]["numpy"] == numpy.__version__
        assert set(environment["packages"]) >= {"cma", "pybullet", "scipy", "hybrid-qarl"}


def test_resume_with_other_package_versions_says_so_and_keeps_the_trials(study, capsys):
    settings = json.loads((study / "study.json").read_text())
    settings["environment"]["packages"]["numpy"] = "0.0.1"
    (study / "study.json").write_text(json.dumps(settings))
    log = (study / "trials.jsonl").read_text()
    assert atlas.main(["--resume", str(study), "--n-jobs", "1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "other package versions than it started with (numpy 0.0.1 -> " in out
    assert (study / "trials.jsonl").read_text().startswith(log)
    now = common.environment()  # the folder says its trials came from two environments
    stored = json.loads((study / "study.json").read_text())
    assert stored == {**settings, "resumed_under": [now]}
    summary = json.loads((study / "summary.json").read_text())
    assert summary["environment"] == {**now, "sessions": [settings["environment"], now]}
    assert atlas.main(["--resume", str(study), "--n-jobs", "1", "--no-progress"]) == 0
    assert json.loads((study / "study.json").read_text()) == stored  # the same again: once
    other = {**now, "python": "0.0"}  # a resume under a third environment came in between
    (study / "study.json").write_text(json.dumps({**stored, "resumed_under": [now, other]}))
    assert atlas.main(["--resume", str(study), "--n-jobs", "1", "--no-progress"]) == 0
    stored = json.loads((study / "study.json").read_text())
    assert stored["resumed_under"] == [now, other]  # each environment once


def test_resume_with_the_same_versions_says_nothing_about_them(study, capsys):
    assert atlas.main(["--resume", str(study), "--n-jobs", "1", "--no-progress"]) == 0
    assert "package versions" not in capsys.readouterr().out


@pytest.mark.parametrize(
    "module, names",
    [
        (atlas, "--no-progress and --check-robot may differ"),
        (slopes, "and --switch-when may differ"),
    ],
)
def test_the_resume_help_names_the_options_a_resume_may_give(module, names):
    text = " ".join(module.build_parser().format_help().split())
    assert names in text.replace("- ", "-")  # argparse wraps inside hyphenated names
