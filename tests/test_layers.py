"""The layering, read from the source: pure layers stay pure, studies do not import each other."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUNNABLE_STUDIES = {"atlas", "nao", "slopes", "bench", "design", "nao_gait"}


def imported_modules(package: str) -> dict[str, set[str]]:
    """{file: the absolute module names it imports} for every module of ``package``."""
    found = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        names = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        found[str(path.relative_to(ROOT))] = names
    return found


@pytest.mark.parametrize(
    "package, forbidden",
    [
        ("checks", {"pybullet", "som", "cpg", "hybrid", "robots", "studies"}),
        ("som", {"pybullet", "cpg", "hybrid", "robots", "studies"}),
        ("cpg", {"pybullet", "hybrid", "robots", "studies"}),
        ("hybrid", {"pybullet", "robots", "studies"}),
        ("robots", {"hybrid.runner", "studies"}),
    ],
)
def test_a_layer_never_imports_the_layers_above_it(package, forbidden):
    bad = {
        f: sorted(n for n in names if n.split(".")[0] in forbidden or n in forbidden)
        for f, names in imported_modules(package).items()
    }
    assert {f: n for f, n in bad.items() if n} == {}


def test_studies_never_import_a_runnable_study():
    bad = {}
    for f, names in imported_modules("studies").items():
        own = Path(f).stem if Path(f).stem != "__main__" else Path(f).parent.name
        hits = sorted(
            n
            for n in names
            if n.startswith("studies.")
            and n.split(".")[1] in RUNNABLE_STUDIES - {own}
            and not f.startswith(f"studies/{n.split('.')[1]}")
        )
        if hits:
            bad[f] = hits
    assert bad == {}
