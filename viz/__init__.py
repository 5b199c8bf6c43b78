"""ballbot.viz — Rerun visualization of trajectories and live runs (docs/design.md §7).

Depends on ``ballbot.model`` types only.

>>> import rerun as rr
>>> from ballbot.viz import log_trajectory, save_rrd, default_blueprint
>>> save_rrd(traj, "run.rrd")                                  # one run, blueprint included
>>> save_rrd({"standalone": a, "mujoco": b}, "cmp.rrd", ghost="standalone")
>>> with rr.RecordingStream("my_app") as rec:                  # into your own recording
...     log_trajectory(traj, rec, prefix="robots/ballbot")
"""

from .geometry import Shape, default_geometry, geometry_of
from .log import (
    APPLICATION_ID,
    PLOTS,
    TIMELINE,
    RunLogger,
    default_blueprint,
    log_trajectory,
    save_rrd,
    time_column,
    wxyz_to_xyzw,
)

__all__ = [
    "APPLICATION_ID",
    "PLOTS",
    "TIMELINE",
    "RunLogger",
    "Shape",
    "default_blueprint",
    "default_geometry",
    "geometry_of",
    "log_trajectory",
    "save_rrd",
    "time_column",
    "wxyz_to_xyzw",
]
