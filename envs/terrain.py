"""Seeded random uneven terrain for ``Ballbot/Terrain-v0``: a MuJoCo height field in place of the
scene's floor plane (docs/envs.md §3).

The field is 20 m × 20 m at 0.1 m resolution. Its heights are white noise smoothed by a Gaussian
of :data:`CORRELATION_M` (so the bumps are wider than the ball, whose radius is 0.106 m), scaled
to rise from z = 0 to ``height``, and flattened to z = 0 within :data:`PAD_M` of the origin,
where the robot starts at rest (its ``home`` keyframe is placed on that pad, before any terrain
is drawn: the compiled field is flat).
"""

from __future__ import annotations

import mujoco
import numpy as np

from ballbot.mjcf import names as N

HALF_SIZE_M = 10.0  # the field spans ±10 m in x and y
CELLS = 201  # rows and columns: 0.1 m between samples
CORRELATION_M = 0.4  # the bumps' length scale (the smoothing Gaussian's sigma)
PAD_M = 0.6  # flat within this radius of the origin, blended out over the next PAD_M
HEIGHT_M = 0.04  # default height of the bumps (m)
HFIELD = "ballbot_terrain"


def heights(rng: np.random.Generator, height: float = HEIGHT_M) -> np.ndarray:
    """Elevations in [0, ``height``] (CELLS × CELLS, m, row = y, column = x), z = 0 on the pad
    at the origin."""
    from scipy.ndimage import gaussian_filter

    noise = gaussian_filter(rng.standard_normal((CELLS, CELLS)),
                            CORRELATION_M / (2 * HALF_SIZE_M / (CELLS - 1)), mode="wrap")  # fmt: skip
    noise -= noise.min()
    span = float(noise.max())
    z = noise * (height / span) if span > 0 else noise
    axis = np.linspace(-HALF_SIZE_M, HALF_SIZE_M, CELLS)
    radius = np.hypot(*np.meshgrid(axis, axis))
    blend = np.clip((radius - PAD_M) / PAD_M, 0.0, 1.0)
    return np.asarray(z * blend, dtype=float)


def add_height_field(spec: mujoco.MjSpec, height: float = HEIGHT_M) -> None:
    """Replace the scene's floor plane by a height field, flat at z = 0 until :func:`write` fills it:
    the geom keeps the floor's name, material and contact parameters."""
    floor = spec.geom(N.FLOOR_GEOM)
    if floor is None:
        raise ValueError("the scene has no floor geom to replace by terrain")
    # MuJoCo's height field rises from the geom's z by size[2] × data, data in [0, 1], over a
    # base of size[3] below. The compiler rescales user data to [0, 1] (all 0.5 becomes all 0)
    # and refuses none: zeros, flat at z = 0
    spec.add_hfield(name=HFIELD, nrow=CELLS, ncol=CELLS, userdata=[0.0] * (CELLS * CELLS),
                    size=[HALF_SIZE_M, HALF_SIZE_M, height, 0.1])  # fmt: skip
    floor.type = mujoco.mjtGeom.mjGEOM_HFIELD
    floor.hfieldname = HFIELD
    floor.size = [0.0, 0.0, 0.0]

def write(model: mujoco.MjModel, z: np.ndarray) -> None:
    """Set the compiled ``model``'s height field to the elevations ``z`` (m, from :func:`heights`
    with the field's ``height``)."""
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_HFIELD, HFIELD)
    top = float(model.hfield_size[i][2])
    data = np.clip(z / top, 0.0, 1.0)
    adr, n = int(model.hfield_adr[i]), int(model.hfield_nrow[i] * model.hfield_ncol[i])
    model.hfield_data[adr : adr + n] = data.reshape(-1)


def flat(model: mujoco.MjModel) -> None:
    """The height field at z = 0 everywhere, as compiled."""
    write(model, np.zeros((CELLS, CELLS)))
