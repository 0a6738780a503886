"""docs/ARCHITECTURE.md's recipes run as written: a new optimizer, a new robot, a new study."""

import re
import sys
import types
from pathlib import Path

import pytest

import hybrid
from hybrid import registry as optimizer_registry
from hybrid.testing import check_optimizer
from robots import registry as robot_registry

DOC = Path(__file__).resolve().parents[1] / "docs" / "ARCHITECTURE.md"


def recipe(heading: str) -> str:
    """The python block of the section ``## <heading>``."""
    section = DOC.read_text().split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    return block


def run(code: str, monkeypatch) -> dict:
    """Execute a recipe as an importable module (its classes pickle, as the contract checks)."""
    module = types.ModuleType("architecture_recipe")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    exec(compile(code, str(DOC), "exec"), module.__dict__)
    return module.__dict__


def test_the_new_optimizer_recipe_registers_and_passes_the_contract(monkeypatch):
    monkeypatch.setattr(optimizer_registry, "_REGISTRY", dict(optimizer_registry._REGISTRY))
    cls = run(recipe("Where a new optimizer goes"), monkeypatch)["CoordinateSearch"]
    assert [o.name for o in hybrid.options("coordinate_recipe")] == ["step"]
    with pytest.raises(ValueError, match=r"step=2: expected a finite number in \(0, 1\]"):
        hybrid.make("coordinate_recipe", bounds=[(0, 1)], step=2)
    report = check_optimizer(lambda bounds, seed: cls(bounds, seed=seed))
    assert report.failed == []


def test_the_new_robot_recipe_runs_a_trial(monkeypatch):
    monkeypatch.setattr(robot_registry, "ROBOTS", dict(robot_registry.ROBOTS))
    namespace = run(recipe("Where a new robot goes"), monkeypatch)
    assert namespace["task"].space == "paper"
    assert namespace["result"].robot == "nao_grippy" and namespace["result"].steps > 0


def test_the_new_study_recipe_runs_through_the_runner(monkeypatch):
    summary = run(recipe("Where a new study goes"), monkeypatch)["summary"]
    assert summary["counts"]["trials"] == 24 and summary["success_neurons"] == 125
