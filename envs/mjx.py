"""The balance and velocity tasks as pure JAX functions on MJX, for batches on an accelerator
(docs/envs.md §6). Needs the ``mjx`` extra.

>>> env = make("balance")
>>> states = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), 1024))
>>> states = jax.jit(jax.vmap(env.step))(states, actions)          # actions (1024, n_act)

The physics is the MJX scene (``scene_mjx.xml``, ``scene_imd_mjx.xml``: RK4 at 1 ms, ten steps
per 10 ms control period), the ideal drive only (the drive-level files' rollers are not MJX
scenes). The observation, the reward and the fall are those of the CPU environment: the same
functions of :mod:`ballbot.envs.tasks` (called with ``jax.numpy``) on the same quantities, read
from the MJX state instead of the sensors. A state whose episode is done (a fall, a non-finite
state, or the 1000-step limit, which ``truncated`` tells apart) is not reset here: ``reset`` the
rows you want (``jnp.where`` on ``done``), as batched RL loops do.

Randomness: each state carries its own key; ``reset`` draws the initial tilt and the command
from it and ``step`` the pushes, the distributions of the CPU tasks (not the same numbers: JAX's
generator is not numpy's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import mujoco

from ballbot.mjcf import names as N
from ballbot.mjcf.builder import build_model
from ballbot.mjcf.mapping import Layout
from ballbot.mjcf.names import MJCF_VARIANTS
from ballbot.model.controllers import body_torque_limit

from . import tasks


class State(NamedTuple):
    """One environment's state (a batch's, after ``vmap``)."""

    data: Any  # mjx.Data
    obs: Any  # (n_obs,) float32
    reward: Any  # ()
    done: Any  # () bool: terminated or truncated
    truncated: Any  # () bool: the time limit, not a fall (bootstrap from it)
    command: Any  # (3,)
    steps: Any  # () int32
    key: Any  # PRNG key


@dataclass(frozen=True)
class MjxEnv:
    """:func:`make`'s result: ``reset(key) -> State``, ``step(State, action) -> State``
    (single environment; ``vmap`` them), and the sizes."""

    task: str
    variant: str
    n_act: int
    n_obs: int
    reset: Any
    step: Any
    model: mujoco.MjModel


def make(task: str = "balance", variant: str = "ball_yaw", params: str = "thesis") -> MjxEnv:
    """The task (``balance`` or ``track_velocity``) for ``variant`` and a shipped parameter set
    or file ``params``."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    from ballbot.model.params import resolve_params

    if task not in ("balance", "track_velocity"):
        raise ValueError(f"the MJX environment has the flat tasks balance and track_velocity, "
                         f"not {task!r} (terrain: the CPU environment)")  # fmt: skip
    if variant not in MJCF_VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; choose one of {', '.join(MJCF_VARIANTS)}")
    p, _ = resolve_params(params)
    model = build_model(p, variant, option_set="mjx")
    limit = body_torque_limit(p)  # the motors' ctrlrange (the builder sets it from p)
    mx = mjx.put_model(model)
    dt = model.opt.timestep
    n_sub = round(tasks.CONTROL_DT / dt)
    motors = [model.actuator(n).id for n in N.MOTORS
              if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) >= 0]  # fmt: skip
    n_act = len(motors)
    ids = jnp.array(motors)
    robot = model.body(N.ROBOT_BODY).id
    home = jnp.asarray(model.key_qpos[model.key(N.HOME_KEY).id], dtype=jnp.float32)
    sizes = tasks.ScaledTask.of(p)
    yaw_actuated = variant == "ball_yaw"
    max_steps = round(tasks.EPISODE_S / tasks.CONTROL_DT)
    data0 = mjx.make_data(mx)

    L = Layout.of(model)
    axes = jnp.asarray(L.slide_axis.T)
    origin = jnp.asarray(L.ball_origin)

    def observe(d: Any, command: Any) -> tuple[Any, ...]:
        # d is after mjx.forward: xquat and cvel are of the current qpos, qvel (after a step
        # they are of its start, as on the CPU)
        q_b = d.xquat[robot]
        R = d.xmat[robot].reshape(3, 3)
        w_b = d.cvel[robot, :3]  # the body's angular velocity in W
        gyro = R.T @ w_b
        ball_xy = (origin + axes @ d.qpos[L.slide_qpos])[:2]  # the ball's slide joints (W)
        ball_vxy = (axes @ d.qvel[L.slide_dof])[:2]
        obs = jnp.concatenate([q_b, gyro, ball_xy, ball_vxy, command]).astype(jnp.float32)
        return obs, q_b, ball_xy, ball_vxy, w_b[2]

    def reset(key: Any) -> State:
        key, k_tilt, k_axis, k_speed, k_head, k_yaw = jax.random.split(key, 6)
        angle = jnp.radians(jax.random.uniform(k_tilt, (), maxval=tasks.INITIAL_TILT_DEG))
        heading = jax.random.uniform(k_axis, (), minval=-math.pi, maxval=math.pi)
        q = jnp.array(tasks.tilt_quaternion(jnp, angle, heading))
        if task == "balance":
            command = jnp.zeros(3)
        else:
            speed = jax.random.uniform(k_speed, (), maxval=sizes.speed_max)
            head = jax.random.uniform(k_head, (), minval=-math.pi, maxval=math.pi)
            yaw = (jax.random.uniform(k_yaw, (), minval=-sizes.yaw_rate_max,
                                      maxval=sizes.yaw_rate_max)
                   if yaw_actuated else 0.0)  # fmt: skip
            command = jnp.array([*tasks.planar(jnp, speed, head), yaw])
        # the ball's rotation is the identity at home, so robot_rot's quaternion is q_b
        qpos = home.at[L.robot_qpos : L.robot_qpos + 4].set(q)
        d = mjx.forward(mx, data0.replace(qpos=qpos))
        obs, *_ = observe(d, command)
        no = jnp.bool_(False)
        return State(d, obs, jnp.float32(0.0), no, no, command, jnp.int32(0), key)

    def step(state: State, action: Any) -> State:
        if jnp.shape(action) != (n_act,):  # shapes are static: checked when jax traces
            raise ValueError(f"action must have shape ({n_act},), got {jnp.shape(action)}")
        a = jnp.clip(jnp.asarray(action, dtype=jnp.float32), -1.0, 1.0)
        key, k_when, k_size, k_head = jax.random.split(state.key, 4)
        if task == "balance":  # tasks.draw_push's pushes
            hit = jax.random.uniform(k_when) < tasks.CONTROL_DT / tasks.PUSH_EVERY_S
            size = jax.random.uniform(k_size, (), maxval=sizes.push_max) * hit
            head = jax.random.uniform(k_head, (), minval=-math.pi, maxval=math.pi)
            force = jnp.array([*tasks.planar(jnp, size, head), 0.0]) / dt
        else:
            force = jnp.zeros(3)
        d = state.data.replace(ctrl=state.data.ctrl.at[ids].set(a * limit))

        def substep(k: Any, d: Any) -> Any:
            f = jnp.where(k == 0, force, 0.0)
            return mjx.step(mx, d.replace(xfrc_applied=d.xfrc_applied.at[robot, :3].set(f)))

        d = jax.lax.fori_loop(0, n_sub, substep, d)
        d = mjx.forward(mx, d.replace(xfrc_applied=jnp.zeros_like(d.xfrc_applied)))
        obs, q_b, ball_xy, ball_vxy, yaw_rate = observe(d, state.command)
        r = tasks.reward(jnp, task, q_b, ball_xy, ball_vxy, yaw_rate, state.command, a,
                         yaw_actuated)  # fmt: skip
        finite = jnp.all(jnp.isfinite(d.qpos)) & jnp.all(jnp.isfinite(d.qvel))
        steps = state.steps + 1
        terminated = (state.done & ~state.truncated) | tasks.fallen(jnp, q_b) | ~finite
        truncated = ~terminated & (state.truncated | (steps >= max_steps))
        return State(d, obs, jnp.where(finite, r, 0.0).astype(jnp.float32),
                     terminated | truncated, truncated, state.command, steps, key)  # fmt: skip

    return MjxEnv(task, variant, n_act, len(obs_names()), reset, step, model)


def obs_names() -> list[str]:
    """The MJX observation's entries (the CPU environment's without a drive or privileges)."""
    return [*tasks.IMU_ODOMETRY_OBS, *tasks.COMMAND_OBS]

