"""The fixtures the study tests share: one quick run of the module's study, and its summary."""

import json

import pytest


@pytest.fixture(scope="module")
def quick_run(request, tmp_path_factory):
    """(exit code, folder) of ``STUDY.main(["--quick", *QUICK_ARGS])`` for the test module's
    ``STUDY`` and ``QUICK_ARGS``, run once per module."""
    study = request.module.STUDY
    out = tmp_path_factory.mktemp(study.__name__.rsplit(".", 1)[-1]) / "run"
    args = ["--quick", "--out", str(out), *request.module.QUICK_ARGS, "--no-progress"]
    return study.main(args), out


@pytest.fixture(scope="module")
def quick_out(quick_run):
    """The quick run's folder, once the run has exited 0."""
    code, out = quick_run
    assert code == 0
    return out


@pytest.fixture(scope="module")
def quick_summary(quick_out, request):
    """The quick run's summary.json, once the run has exited 0 and written the test module's
    ``SUMMARY_KEYS`` (at least)."""
    summary = json.loads((quick_out / "summary.json").read_text())
    assert request.module.SUMMARY_KEYS <= set(summary)
    return summary
