"""Lazy exports of a package (PEP 562): its names load their module on first use. Used by
``ballbot.model`` and ``ballbot.mjcf``, whose ``__init__`` lists each name with the module that
defines it (and the same names under ``TYPE_CHECKING`` for the type checker). Standard library
only: the console script imports this before numpy."""

from __future__ import annotations

import importlib
from collections.abc import Callable, MutableMapping
from typing import Any


def exports(package: str, homes: dict[str, str], namespace: MutableMapping[str, Any]
            ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:  # fmt: skip
    """The ``__getattr__`` and ``__dir__`` of ``package``: ``homes`` maps each exported name to
    the module that defines it (relative); a name whose home is its own module (``"quaternion":
    ".quaternion"``) is that module. A loaded name is kept in ``namespace`` (the package's
    globals), so it is looked up once."""

    def __getattr__(name: str) -> Any:
        home = homes.get(name)
        if home is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(home, package)
        value = module if home == f".{name}" else getattr(module, name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *homes})

    return __getattr__, __dir__
