"""ballbot.model — the thesis model, standalone (numpy + scipy only; docs/design.md §1, §3)."""

from . import quaternion
from .params import DEFAULT_DAMPING, GRAVITY, BallbotParams, ParameterError
from .spatial import VARIANTS, Kinematics, ModelError, Residuals, Solution, SpatialModel

__all__ = [
    "DEFAULT_DAMPING",
    "GRAVITY",
    "VARIANTS",
    "BallbotParams",
    "Kinematics",
    "ModelError",
    "ParameterError",
    "Residuals",
    "Solution",
    "SpatialModel",
    "quaternion",
]
