import importlib

import pytest


@pytest.mark.parametrize("name", ["checks", "hybrid", "som", "cpg", "robots", "studies"])
def test_top_level_packages_import(name):
    assert importlib.import_module(name).__name__ == name
