"""The README's optimizer API section runs as written: the example, and the plugin through a real entry point."""

import re
import sys
from pathlib import Path

import pytest

import hybrid
from hybrid import registry

API_MD = Path(__file__).resolve().parents[2] / "README.md"


def blocks(language):
    return re.findall(rf"```{language}\n(.*?)```", API_MD.read_text(), flags=re.S)


@pytest.fixture
def clean_registry(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(registry, "_entry_points_loaded", False)


def install_plugin(tmp_path, monkeypatch, module_name, source, entry_points_txt):
    """A plugin distribution in tmp_path: the module plus a dist-info folder on sys.path."""
    (tmp_path / f"{module_name}.py").write_text(source)
    dist_info = tmp_path / f"{module_name}-0.1.dist-info"
    dist_info.mkdir()
    (dist_info / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {module_name}\nVersion: 0.1\n"
    )
    (dist_info / "entry_points.txt").write_text(entry_points_txt)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, module_name, raising=False)


def test_the_example_runs(capsys):
    example = blocks("python")[0]
    assert len(example.strip().splitlines()) <= 15
    exec(compile(example, str(API_MD), "exec"), {})
    assert "phase" in capsys.readouterr().out


def test_the_plugin_example_works_through_its_entry_point(tmp_path, monkeypatch, clean_registry):
    plugin_source, check_source = blocks("python")[1:3]
    toml = blocks("toml")[0]
    (group,) = re.findall(r'entry-points\."([^"]+)"', toml)
    assert group == registry.ENTRY_POINT_GROUP
    name, target = re.findall(r'^(\w+) = "([^"]+)"', toml, flags=re.M)[0]
    install_plugin(
        tmp_path,
        monkeypatch,
        target.split(":")[0],
        plugin_source,
        f"[{group}]\n{name} = {target}\n",
    )
    assert name in hybrid.available()
    exec(compile("import hybrid\n" + check_source, str(API_MD), "exec"), {})
    opt = hybrid.make(name, bounds=[(0, 1), (0, 2)], seed=0, step=0.1)
    with pytest.raises(ValueError, match="valid: step"):
        hybrid.make(name, bounds=[(0, 1)], seed=0, stride=0.1)
    assert opt.ask(4).shape == (4, 2)


def test_the_readme_and_the_docstring_list_every_contract_check():
    from hybrid import testing

    text = API_MD.read_text()
    section = text[
        text.index("Check it against the contract") : text.index("`check_optimizer` runs")
    ]
    listed = re.findall(r"^(\d+)\. ", section, flags=re.M)
    in_docstring = re.findall(r"^(\d+)\. ", testing.__doc__, flags=re.M)
    expected = [str(i) for i in range(1, len(testing.CHECKS) + 1)]
    assert listed == expected and in_docstring == expected
