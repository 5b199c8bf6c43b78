"""ballbot.model — the thesis model, standalone (numpy + scipy only; docs/design.md §1, §3).

The names below load their module on first use (PEP 562), so that importing a stdlib-only
module of this package (``ballbot.model.lifeline``, which the console script needs before
numpy loads) does not import the model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .lazy import exports

if TYPE_CHECKING:  # the same names for the type checker (`X as X`: re-exported)
    from . import quaternion as quaternion
    from .params import DEFAULT_DAMPING as DEFAULT_DAMPING
    from .params import GRAVITY as GRAVITY
    from .params import BallbotParams as BallbotParams
    from .params import ParameterError as ParameterError
    from .spatial import VARIANTS as VARIANTS
    from .spatial import Kinematics as Kinematics
    from .spatial import ModelError as ModelError
    from .spatial import Residuals as Residuals
    from .spatial import Solution as Solution
    from .spatial import SpatialModel as SpatialModel

#: each exported name and the module that defines it
_HOME = {
    "DEFAULT_DAMPING": ".params",
    "GRAVITY": ".params",
    "BallbotParams": ".params",
    "ParameterError": ".params",
    "VARIANTS": ".spatial",
    "Kinematics": ".spatial",
    "ModelError": ".spatial",
    "Residuals": ".spatial",
    "Solution": ".spatial",
    "SpatialModel": ".spatial",
    "quaternion": ".quaternion",
}

__all__ = sorted(_HOME)


__getattr__, __dir__ = exports(__name__, _HOME, globals())
