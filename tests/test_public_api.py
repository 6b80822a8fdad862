"""Each subpackage's ``__init__`` is its map: it exports its public names (``__all__``), and
every one of them resolves (no stale entry after a module moved); commands have no API."""

import importlib
import pkgutil

import pytest

import flowangles
import flyby


def _packages():
    for root in (flyby, flowangles):
        yield root.__name__
        for info in pkgutil.walk_packages(root.__path__, root.__name__ + "."):
            if info.ispkg:
                yield info.name


@pytest.mark.parametrize("name", sorted(_packages()))
def test_every_exported_name_resolves_inside_its_package(name):
    pkg = importlib.import_module(name)
    exported = getattr(pkg, "__all__", None)
    if name.endswith(".commands"):
        assert not exported, f"{name}: commands have no Python API"
        return
    assert exported, f"{name}: its __init__ exports nothing (no __all__)"
    for attr in exported:
        assert getattr(pkg, attr) is not None, (name, attr)
