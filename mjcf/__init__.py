"""ballbot.mjcf — the MJCF twin: XML files (Menagerie-style), builder, state mapping, MuJoCo plant.

>>> import mujoco
>>> from ballbot.mjcf import xml_path, build_model
>>> model = mujoco.MjModel.from_xml_path(str(xml_path("ball_yaw")))   # as shipped
>>> model = build_model(my_params, "imd", timestep=5e-4)              # any BallbotParams

The names below load their module on first use (PEP 562), so that the command line's parsers
can read the names of ``names.py`` without importing MuJoCo (``ballbot --help``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ballbot.model.lazy import exports

if TYPE_CHECKING:  # the same names for the type checker (`X as X`: re-exported)
    from .builder import FILE_IMD as FILE_IMD
    from .builder import INTEGRATORS as INTEGRATORS
    from .builder import TwinError as TwinError
    from .builder import build_model as build_model
    from .builder import build_spec as build_spec
    from .builder import export as export
    from .builder import static_equilibrium as static_equilibrium
    from .builder import static_penetration as static_penetration
    from .builder import xml_path as xml_path
    from .mapping import FreeBodyMap as FreeBodyMap
    from .mapping import Layout as Layout
    from .mapping import StateMap as StateMap
    from .mapping import state_map as state_map
    from .names import FORMS as FORMS
    from .names import IMD_FORMS as IMD_FORMS
    from .names import MJCF_VARIANTS as MJCF_VARIANTS
    from .names import OPTION_SETS as OPTION_SETS
    from .plant import QUALITY_NAMES as QUALITY_NAMES
    from .plant import MuJoCoOptions as MuJoCoOptions
    from .plant import MuJoCoSimulator as MuJoCoSimulator

#: each exported name and the module that defines it
_HOME = {
    "FILE_IMD": ".builder",
    "FORMS": ".names",
    "FreeBodyMap": ".mapping",
    "IMD_FORMS": ".names",
    "INTEGRATORS": ".builder",
    "Layout": ".mapping",
    "MJCF_VARIANTS": ".names",
    "MuJoCoOptions": ".plant",
    "MuJoCoSimulator": ".plant",
    "OPTION_SETS": ".names",
    "QUALITY_NAMES": ".plant",
    "StateMap": ".mapping",
    "TwinError": ".builder",
    "build_model": ".builder",
    "build_spec": ".builder",
    "export": ".builder",
    "state_map": ".mapping",
    "static_equilibrium": ".builder",
    "static_penetration": ".builder",
    "xml_path": ".builder",
}

__all__ = sorted(_HOME)


__getattr__, __dir__ = exports(__name__, _HOME, globals())
