"""The tasks of the Gymnasium environments: their rewards, termination, commands and pushes
(docs/envs.md §2, where each term's weight has its reason).

Every function that computes a reward or a termination takes the array module ``xp`` (numpy or
``jax.numpy``), so that the CPU environments (:mod:`ballbot.envs.env`) and the batched MJX one
(:mod:`ballbot.envs.mjx`) use one text of each term. What a task draws at reset (a command, a
push) is drawn here too, from the environment's generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ballbot.model import BallbotParams

TASKS = ("balance", "track_velocity", "terrain")
#: Gymnasium ids -> task (ballbot.envs registers them)
IDS = {
    "Ballbot/Balance-v0": "balance",
    "Ballbot/TrackVelocity-v0": "track_velocity",
    "Ballbot/Terrain-v0": "terrain",
}
CONTROL_DT = 0.01  # s: the policy's period (100 Hz), a zero-order hold on the motors
EPISODE_S = 10.0  # s: the TimeLimit's truncation (1000 steps)
FALL_TILT_DEG = 30.0  # a tilt beyond this ends the episode as a fall (terminated)
# reward weights (docs/envs.md §2): the alive term dominates, so a policy first learns not to fall
ALIVE = 1.0
W_TILT = 1.0  # per rad² of tilt
W_POSITION = 0.5  # per m² of the ball's distance from the station (balance)
W_VELOCITY = 1.0  # per (m/s)² of velocity error (balance: the velocity itself)
W_YAW_RATE = 0.25  # per (rad/s)² of yaw-rate error (the ball-yaw variant only: the IMD's is not actuated)
W_ACTION = 0.01  # per unit² of the normalised action
# Table 3.3's robot; another scales by its momentum and speed scales (ScaledTask.of)
PUSH_MAX_NS = 15.0  # N s: the largest random push on the body's COM (0.29 m/s of the body)
PUSH_EVERY_S = 2.0  # s: the mean time between pushes (a Poisson process)
SPEED_MAX = 0.5  # m/s: the largest commanded speed
YAW_RATE_MAX = 0.5  # rad/s: the largest commanded yaw rate (ball_yaw only)
INITIAL_TILT_DEG = 3.0  # the largest initial tilt at reset, about a random horizontal axis


@dataclass(frozen=True)
class ScaledTask:
    """A task's physical sizes for one robot: Table 3.3's, scaled by the robot's momentum scale
    m_b √(g l) (pushes), its speed scale √(g l) (the commanded speed) and its rate scale
    √(g / l) (the commanded yaw rate) against Table 3.3's."""

    push_max: float
    speed_max: float
    yaw_rate_max: float

    @classmethod
    def of(cls, params: BallbotParams) -> ScaledTask:
        t = BallbotParams.thesis()
        speed = math.sqrt(params.g * params.l) / math.sqrt(t.g * t.l)
        rate = math.sqrt(params.g / params.l) / math.sqrt(t.g / t.l)
        momentum = params.m_b * speed / t.m_b
        return cls(PUSH_MAX_NS * momentum, SPEED_MAX * speed, YAW_RATE_MAX * rate)


#: the observation's entries every environment has, before a drive's encoders, and after them
#: (ballbot.envs.env, ballbot.envs.mjx; docs/envs.md §1)
IMU_ODOMETRY_OBS = ("q_w", "q_x", "q_y", "q_z", "gyro_x", "gyro_y", "gyro_z",
                    "ball_x", "ball_y", "ball_vx", "ball_vy")  # fmt: skip
COMMAND_OBS = ("command_vx", "command_vy", "command_yaw_rate")


def tilt(xp: Any, q_b: Any) -> Any:
    """The body's tilt (rad): the angle between body z and world z, from q_b = [w, x, y, z]
    (the last axis)."""
    zz = 1.0 - 2.0 * (q_b[..., 1] ** 2 + q_b[..., 2] ** 2)
    return xp.arccos(xp.clip(zz, -1.0, 1.0))


def past_fall(tilt_rad: Any) -> Any:
    """True where a tilt (rad) is past :data:`FALL_TILT_DEG`."""
    return tilt_rad > math.radians(FALL_TILT_DEG)


def fallen(xp: Any, q_b: Any) -> Any:
    """True where the body has tilted past :data:`FALL_TILT_DEG`."""
    return past_fall(tilt(xp, q_b))


def reward(
    xp: Any,
    task: str,
    q_b: Any,
    ball_xy: Any,
    ball_vxy: Any,
    yaw_rate: Any,
    command: Any,
    action: Any,
    yaw_actuated: bool,
    tilt_rad: Any = None,
) -> Any:
    """The step's reward (docs/envs.md §2), from the state after the step.

    ``ball_xy``, ``ball_vxy``: the ball centre's horizontal position and velocity in W;
    ``yaw_rate``: the body's about world z; ``command``: (v_x, v_y, yaw rate) (balance: zeros);
    ``action``: the normalised action; ``tilt_rad``: :func:`tilt` of ``q_b`` where the caller
    has it. Balance keeps station at the origin; the velocity tasks track the command."""
    angle = tilt(xp, q_b) if tilt_rad is None else tilt_rad
    r = ALIVE - W_TILT * angle**2 - W_ACTION * xp.sum(action**2, axis=-1)
    v_err = ball_vxy - command[..., :2]
    r = r - W_VELOCITY * xp.sum(v_err**2, axis=-1)
    if task == "balance":
        r = r - W_POSITION * xp.sum(ball_xy**2, axis=-1)
    if yaw_actuated:
        r = r - W_YAW_RATE * (yaw_rate - command[..., 2]) ** 2
    return r


# The draws' shapes, written once for numpy's draws (with ``xp=math``) and for JAX's (jax.numpy):
# each takes the uniform samples and returns the entries.


def planar(xp: Any, size: Any, heading: Any) -> tuple[Any, Any]:
    """The horizontal vector of length ``size`` at ``heading`` (rad from world x)."""
    return size * xp.cos(heading), size * xp.sin(heading)


def tilt_quaternion(xp: Any, angle: Any, heading: Any) -> tuple[Any, Any, Any, Any]:
    """q_b tilted by ``angle`` (rad) about the horizontal axis at ``heading``, no yaw."""
    s = xp.sin(angle / 2.0)
    return xp.cos(angle / 2.0), s * xp.cos(heading), s * xp.sin(heading), 0.0


def draw_command(rng: np.random.Generator, task: str, sizes: ScaledTask, yaw_actuated: bool):
    """A velocity command (v_x, v_y, yaw rate): zeros for balance; else a speed uniform in
    [0, speed_max] in a uniform direction and a yaw rate uniform in ±yaw_rate_max (0 for the
    IMD, whose yaw is not actuated)."""
    if task == "balance":
        return np.zeros(3)
    speed = rng.uniform(0.0, sizes.speed_max)
    heading = rng.uniform(-math.pi, math.pi)
    yaw = rng.uniform(-sizes.yaw_rate_max, sizes.yaw_rate_max) if yaw_actuated else 0.0
    return np.array([*planar(math, speed, heading), yaw])


def draw_push(rng: np.random.Generator, sizes: ScaledTask, dt: float) -> np.ndarray | None:
    """A horizontal impulse (N s, in W) on the body's COM in this control step, or None: a push
    arrives in a step with probability dt / :data:`PUSH_EVERY_S` (a Poisson process of that
    mean interval, at most one per step), of a magnitude uniform in [0, push_max] in a uniform
    direction. Balance only."""
    if rng.uniform() >= dt / PUSH_EVERY_S:
        return None
    size = rng.uniform(0.0, sizes.push_max)
    heading = rng.uniform(-math.pi, math.pi)
    return np.array([*planar(math, size, heading), 0.0])


def draw_tilt(rng: np.random.Generator, max_deg: float = INITIAL_TILT_DEG) -> np.ndarray:
    """An initial body attitude q_b: a tilt uniform in [0, max_deg] about a uniform horizontal
    axis, no yaw."""
    angle = math.radians(rng.uniform(0.0, max_deg))
    heading = rng.uniform(-math.pi, math.pi)
    return np.array(tilt_quaternion(math, angle, heading))
