"""CI runs exactly the README's test command, and that command lints before it tests."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_test_command() -> str:
    blocks = re.findall(r"```bash\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    return next(b.strip() for b in blocks if "pytest" in b)


def test_ci_runs_the_readme_test_command():
    assert readme_test_command() in (ROOT / ".ci" / "run").read_text().splitlines()


def test_the_test_command_installs_lints_and_format_checks_before_the_tests():
    steps = [s.strip() for s in readme_test_command().split("&&")]
    assert steps == [
        'python -m pip install -e ".[test]"',
        "ruff check .",
        "ruff format --check .",
        "python -m pytest",
    ]
    assert '"ruff' in (ROOT / "pyproject.toml").read_text().split("test = [")[1].split("]")[0]
