import json

import pytest

from studies import atlas

SUMMARY_KEYS = {"robot", "optimizer", "trials", "successes", "failures", "first_success_trial",
                "handoff_trial", "best", "wall_s"}


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("atlas") / "run"
    code = atlas.main(["--quick", "--out", str(out), "--n-jobs", "2", "--no-progress"])
    return code, out


def test_quick_run_writes_the_log_the_summary_and_the_figures(quick_run):
    code, out = quick_run
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["robot"] == "compliant" and summary["optimizer"] == "hybrid"
    lines = (out / "trials.jsonl").read_text().splitlines()
    assert len(lines) == summary["trials"] == summary["successes"] + summary["failures"]
    assert [json.loads(line)["index"] for line in lines] == list(range(len(lines)))
    for name in ("reward_per_trial.png", "successes_failures.png", "maps.png"):
        assert (out / name).stat().st_size > 1000
    assert summary["random_probe"]["draws"] == 4


def test_resume_of_a_finished_study_runs_no_new_trial(quick_run, capsys):
    _, out = quick_run
    before = (out / "trials.jsonl").read_text()
    assert atlas.main(["--resume", str(out), "--n-jobs", "1", "--no-progress"]) == 0
    assert (out / "trials.jsonl").read_text() == before


def test_a_run_folder_is_never_overwritten(quick_run, capsys):
    _, out = quick_run
    before = (out / "study.json").read_text()
    assert atlas.main(["--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"]) == 2
    assert "already holds a study" in capsys.readouterr().err
    assert (out / "study.json").read_text() == before


def test_scheduler_without_dask_is_refused(capsys):
    with pytest.raises(SystemExit):
        atlas.main(["--quick", "--scheduler", "tcp://127.0.0.1:8786"])
    assert "--backend dask" in capsys.readouterr().err


def test_resume_of_a_missing_folder_is_refused(tmp_path, capsys):
    assert atlas.main(["--resume", str(tmp_path / "nowhere")]) == 2
    assert "no such study folder" in capsys.readouterr().err
