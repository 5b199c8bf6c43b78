"""The workbench's version as installed (stdlib only: ``ballbot --version`` reads it before numpy
loads)."""

from __future__ import annotations

try:  # the distribution's version, when installed
    from importlib.metadata import version as _dist_version

    PACKAGE_VERSION = _dist_version("ballbot-workbench")
except Exception:  # pragma: no cover - source tree without installation
    PACKAGE_VERSION = "unknown"
