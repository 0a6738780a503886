"""The fixtures the study tests share: one quick run of the module's study, and its summary;
a trial with scripted perturbation-set results."""

import json
from types import SimpleNamespace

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


class _ScriptedTrial:
    """A trial whose perturbation-set result per candidate is given: {x[0]: passed of 10}."""

    def __init__(self, passed):
        self.passed, self.calls = passed, []

    def result(self, x, seed, robust):
        self.calls.append((float(x[0]), seed))
        k = self.passed[float(x[0])]
        runs = [{"variant": f"v{i}", "success": i < k} for i in range(10)]
        return SimpleNamespace(robust_passed=k, robust_total=10, robust_runs=runs, simulations=10)


@pytest.fixture
def scripted_trial():
    """``_ScriptedTrial``: build one with {candidate's first coordinate: runs held of 10}."""
    return _ScriptedTrial
