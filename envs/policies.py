"""The model's controllers as policies of the environments: observation in, normalised action
out (the baselines of docs/envs.md §5).

A policy reads only the observation a robot has (the IMU, odometry, the command): the
controller's :class:`~ballbot.model.controllers.Measurement` is built from it, the controller's
body torque τ_b is mapped to the drive's motors (D.2's inverse) where there is a drive, and
divided by the actuators' limits.

- ``lqr``: the LQR about upright rest, keeping station: at the origin in ``balance``, at a point
  that moves with the commanded velocity (and a heading turning at the commanded yaw rate) in
  the velocity tasks;
- ``pd``, ``id25``, ``id3d``: the thesis's controllers at their default gains, holding the body
  upright (they track a tilt reference and know no position, so they drift where they are
  pushed and do not follow a velocity command);
- ``random``: uniform actions from a generator seeded at each :meth:`Policy.reset` (by
  :func:`episode`, with the episode's seed); ``zero``: no torque.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ballbot.model import SpatialModel
from ballbot.model import quaternion as quat
from ballbot.model.controllers import CONTROLLERS, Measurement, make_controller
from ballbot.model.references import ReferenceSample

POLICIES = (*CONTROLLERS, "random", "zero")


class Policy:
    """``policy(obs) -> action``; :meth:`reset` at each episode's start."""

    def __init__(self, env: gym.Env, name: str = "lqr", seed: int = 0) -> None:
        if name not in POLICIES:
            raise ValueError(f"unknown policy {name!r}; choose one of {', '.join(POLICIES)}")
        from .env import BallbotEnv

        u = env.unwrapped
        if not isinstance(u, BallbotEnv):
            raise TypeError(f"a policy drives a ballbot environment, not {type(u).__name__}")
        self.env = u
        self.name = name
        self.seed = seed
        self.index = {n: i for i, n in enumerate(u.obs_names)}
        self.shape = (u.n_act,)
        self.controller: Any = None
        if name in CONTROLLERS:
            plant = SpatialModel(u.params, u.variant)
            self.controller = make_controller(
                name, plant, keep_station=True if name == "lqr" else None
            )
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """A new episode: the clock at 0, and the random policy's generator seeded with
        ``seed`` (None: the policy's own seed)."""
        self.t = 0.0
        self.rng = np.random.default_rng(self.seed if seed is None else seed)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.name == "random":
            return self.rng.uniform(-1.0, 1.0, self.shape).astype(np.float32)
        if self.name == "zero":
            return np.zeros(self.shape, np.float32)
        u, ix, t = self.env, self.index, self.t
        o = np.asarray(obs, dtype=float)
        q_b = quat.normalize(o[[ix["q_w"], ix["q_x"], ix["q_y"], ix["q_z"]]])
        gyro = o[[ix["gyro_x"], ix["gyro_y"], ix["gyro_z"]]]
        cmd = o[[ix["command_vx"], ix["command_vy"], ix["command_yaw_rate"]]]
        r = u.params.r
        # the station moves with the command: the LQR holds the ball at it (balance: the origin)
        p = np.array([o[ix["ball_x"]] - cmd[0] * t, o[ix["ball_y"]] - cmd[1] * t, r])
        v = np.array([o[ix["ball_vx"]] - cmd[0], o[ix["ball_vy"]] - cmd[1], 0.0])
        meas = Measurement(t, q_b, quat.to_matrix(q_b) @ gyro, p, v)
        zero = np.zeros(2)
        ref = ReferenceSample(zero, zero, zero, psi=float(cmd[2] * t))
        tau = np.asarray(self.controller.torque(meas, ref), dtype=float)
        self.t = t + u.dt
        if u.drive is not None:
            motors = u.drive.motor_torques(tau, r, u.thesis.n_inputs)
        else:
            motors = tau[: self.shape[0]]
        return np.clip(motors / u.backend.ctrl_high, -1.0, 1.0).astype(np.float32)


def episode(env: gym.Env, policy: Policy, seed: int) -> dict[str, Any]:
    """One episode of ``policy`` from ``env.reset(seed=seed)``: its return, length, and whether
    it ended in a fall (terminated) or at the time limit (truncated)."""
    obs, _ = env.reset(seed=seed)
    policy.reset(seed)  # the random policy's actions differ from episode to episode too
    total, n = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        n += 1
        if terminated or truncated:
            return {"return": total, "steps": n, "fell": bool(terminated),
                    "failure": info.get("failure", "")}  # fmt: skip
