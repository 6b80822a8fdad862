"""The packages' public names, imported on first use (PEP 562 module ``__getattr__``), so
that ``import flyby`` or ``import flowangles`` stays as fast as the command line needs."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from importlib import import_module


def lazy_api(package: str, names: Mapping[str, str], namespace: dict
             ) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for `package` whose public `names` live in the
    modules they map to; a name once imported is kept in `namespace` (the package's
    globals)."""

    def __getattr__(name: str):
        if name in names:
            value = getattr(import_module(names[name]), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(["__version__", *names])

    return __getattr__, __dir__
