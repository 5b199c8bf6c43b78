"""What the 3D view draws for the ball and the body.

A geometry is a list of visual shapes, each attached to the ``ball`` or the ``robot`` frame:
``{"body", "type", "size", "pos", "quat", "rgba"}`` with MuJoCo's conventions (``size`` as in
MJCF: sphere (r), cylinder/capsule (radius, half-length), box (half-sizes), ellipsoid (radii);
``pos``/``quat`` in the body frame, scalar-first). MuJoCo runs carry the geometry of the model
they ran (``Trajectory.metadata["geometry"]``, written by the MuJoCo plant), so any variant or
exported model is drawn as it is. Standalone runs have only l and r: :func:`default_geometry`
draws the shipped MJCF's visuals for those.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

SHAPES = ("sphere", "cylinder", "capsule", "box", "ellipsoid")


def _floats(values, n: int) -> Any:
    """``values`` as a tuple of ``n`` floats (a shape's size, position, quaternion, colour)."""
    out = tuple(float(v) for v in values)
    if len(out) != n:
        raise ValueError(f"expected {n} numbers, got {len(out)}")
    return out


@dataclass(frozen=True)
class Shape:
    body: str  # "ball" or "robot"
    type: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]

    @classmethod
    def from_dict(cls, d: dict) -> Shape:
        if d.get("type") not in SHAPES or d.get("body") not in ("ball", "robot"):
            raise ValueError(f"unsupported visual shape {d!r}")
        return cls(
            body=d["body"],
            type=d["type"],
            size=_floats(d["size"], 3),
            pos=_floats(d["pos"], 3),
            quat=_floats(d["quat"], 4),
            rgba=_floats(d["rgba"], 4),
        )


def default_geometry(r: float, l: float) -> list[Shape]:
    """The shipped MJCF's visuals for ball radius ``r`` and COM height ``l`` (mjcf/ballbot.xml)."""
    body_bottom = 0.05 - 0.6
    top_of_ball = -l + r
    strut_half = max(0.5 * (body_bottom - top_of_ball), 0.01)
    identity = (1.0, 0.0, 0.0, 0.0)
    blue, yellow = (0.3, 0.4, 0.7, 1.0), (0.95, 0.8, 0.1, 1.0)
    return [
        Shape("ball", "sphere", (r, 0.0, 0.0), (0.0, 0.0, 0.0), identity, (0.85, 0.35, 0.2, 1.0)),
        Shape("robot", "cylinder", (0.12, 0.6, 0.0), (0.0, 0.0, 0.05), identity, blue),
        Shape(
            "robot",
            "cylinder",
            (0.03, strut_half, 0.0),
            (0.0, 0.0, 0.5 * (body_bottom + top_of_ball)),
            identity,
            blue,
        ),
        Shape("robot", "box", (0.1, 0.025, 0.025), (0.2, 0.0, 0.55), identity, yellow),
    ]


def geometry_of(metadata: dict) -> list[Shape]:
    """The trajectory's own geometry if it has one, else the default for its l and r."""
    if metadata.get("geometry"):
        return [Shape.from_dict(d) for d in metadata["geometry"]]
    p = metadata.get("parameters", {})
    return default_geometry(float(p.get("r", 0.106)), float(p.get("l", 0.69)))


def great_circles(radius: float, n: int = 48) -> list[np.ndarray]:
    """Three orthogonal great circles (in the ball frame): they make the ball's rotation visible."""
    a = np.linspace(0.0, 2.0 * np.pi, n + 1)
    c, s, z = radius * np.cos(a), radius * np.sin(a), np.zeros_like(a)
    return [np.column_stack([c, s, z]), np.column_stack([c, z, s]), np.column_stack([z, c, s])]
