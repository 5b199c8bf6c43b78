"""Shared fixtures. All randomness is seeded (DEVELOPERS.md: tests assert real behaviour)."""

from __future__ import annotations

import numpy as np
import pytest

from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import quaternion as quat

VARIANTS = ("unconstrained", "damped", "ball_yaw", "imd")


@pytest.fixture
def params() -> BallbotParams:
    return BallbotParams.thesis()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20120801)


def random_state(model: SpatialModel, rng: np.random.Generator, tilt=0.15, rate=0.6, roll=3.0):
    """A random moving constraint-consistent state: tilt (rad), rates (rad/s)."""
    q_b = quat.from_rotation_vector(rng.normal(size=3) * tilt)
    w_b = rng.normal(size=3) * rate
    w_r = rng.normal(size=3) * roll
    ball_xy = rng.normal(size=2)
    q_r = quat.normalize(rng.normal(size=4))
    return model.consistent_state(q_b, w_b, w_r, ball_xy, q_r)
