"""The fixture the study tests share: one quick run of the module's study."""

import pytest


@pytest.fixture(scope="module")
def quick_run(request, tmp_path_factory):
    """(exit code, folder) of ``STUDY.main(["--quick", *QUICK_ARGS])`` for the test module's
    ``STUDY`` and ``QUICK_ARGS``, run once per module."""
    study = request.module.STUDY
    out = tmp_path_factory.mktemp(study.__name__.rsplit(".", 1)[-1]) / "run"
    args = ["--quick", "--out", str(out), *request.module.QUICK_ARGS, "--no-progress"]
    return study.main(args), out
