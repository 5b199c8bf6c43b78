"""ballbot.mjcf — the MJCF twin: XML files (Menagerie-style), builder, state mapping, MuJoCo plant.

>>> import mujoco
>>> from ballbot.mjcf import xml_path, build_model
>>> model = mujoco.MjModel.from_xml_path(str(xml_path("ball_yaw")))   # as shipped
>>> model = build_model(my_params, "imd", timestep=5e-4)              # any BallbotParams
"""

from .builder import (
    FILE_IMD,
    IMD_FORMS,
    INTEGRATORS,
    OPTION_SETS,
    TwinError,
    build_model,
    build_spec,
    export,
    static_equilibrium,
    static_penetration,
    xml_path,
)
from .mapping import FreeBodyMap, Layout, StateMap, state_map
from .names import FORMS, MJCF_VARIANTS
from .plant import QUALITY_NAMES, MuJoCoOptions, MuJoCoSimulator

__all__ = [
    "FILE_IMD",
    "FORMS",
    "IMD_FORMS",
    "INTEGRATORS",
    "MJCF_VARIANTS",
    "OPTION_SETS",
    "QUALITY_NAMES",
    "FreeBodyMap",
    "Layout",
    "MuJoCoOptions",
    "MuJoCoSimulator",
    "StateMap",
    "TwinError",
    "build_model",
    "build_spec",
    "export",
    "state_map",
    "static_equilibrium",
    "static_penetration",
    "xml_path",
]
