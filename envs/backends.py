"""The engines behind the environments: the MJCF twin on MuJoCo, and the standalone model.

Both take the motors' torques (N m: the ideal body torques τ_b, or a drive's motor torques),
hold them for one control period, and answer what a robot senses (docs/envs.md §1):

- the IMU: the body's attitude q_b (W ← B) and its rate in B (a gyro);
- odometry: the ball centre's horizontal position and velocity in W (what a ballbot integrates
  from its ball or wheel encoders when the ball rolls);
- a drive's wheel encoders: each wheel's angle and rate;
- privileged state (the observation has it on request): the ball's position and velocity, the
  body's rate and the ball's rate, in W.

The MuJoCo backend steps the scene at its own time step; the standalone one integrates the
thesis's model with classic RK4 at :data:`STANDALONE_SUBSTEPS` steps per control period and
projects the state back onto its constraints after each period (thesis §3.3's reset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ballbot.mjcf import names as N
from ballbot.mjcf.builder import build_spec, compile_scene
from ballbot.mjcf.mapping import state_map
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import quaternion as quat
from ballbot.model import state as S
from ballbot.model.controllers import body_torque_limit
from ballbot.model.drive import Drive
from ballbot.model.spatial import ModelError

from . import terrain as T

#: RK4 steps per control period of the standalone engine (2.5 ms at 100 Hz: converged to 1e-6
#: in the state after 1 s against 16 steps, tests/test_envs.py)
STANDALONE_SUBSTEPS = 4
#: the drive-level scenes' time step in an environment: RK4 at 2 ms, which their drop-in tests
#: hold (mjcf/README.md), 2× the accurate scene's 1 ms
DRIVE_TIMESTEP = 0.002


class EngineFailure(RuntimeError):
    """The engine could not go on (a MuJoCo warning, a non-finite state, a singular solve)."""


@dataclass(frozen=True)
class Senses:
    """What the robot senses after a step (module docstring)."""

    q_b: np.ndarray  # (4,)
    gyro: np.ndarray  # (3,) rad/s in B
    ball_xy: np.ndarray  # (2,) m in W
    ball_vxy: np.ndarray  # (2,) m/s in W
    yaw_rate: float  # the body's about world z, rad/s
    wheel_angle: np.ndarray  # (n_wheels,) rad; empty without a drive
    wheel_rate: np.ndarray  # (n_wheels,) rad/s
    privileged: np.ndarray  # (12,): p_r, v_r, w_b, w_r in W


def _limits(params: BallbotParams, drive: Drive | None, n_inputs: int) -> np.ndarray:
    if drive is None:
        return np.full(n_inputs, body_torque_limit(params))
    if drive.motor_limit is None:
        raise ValueError("a drive in an environment needs a motor torque limit to scale its "
                         "actions by ([drive] motor_torque_limit in the parameter file)")  # fmt: skip
    return np.full(len(drive.driven), float(drive.motor_limit))


class MuJoCoBackend:
    """The MJCF twin (``physics``: the ideal files' option set, ``fast`` by default; the drive
    files run their scene's options at :data:`DRIVE_TIMESTEP`)."""

    engine = "mujoco"

    def __init__(
        self,
        params: BallbotParams,
        variant: str,
        drive: Drive | None,
        control_dt: float,
        physics: str = "fast",
        terrain_height: float | None = None,
    ) -> None:
        if drive is None:
            spec = build_spec(params, variant, option_set=physics)
        else:
            from ballbot.mjcf.drive import build_drive_spec

            spec = build_drive_spec(params, drive, timestep=DRIVE_TIMESTEP)
        if terrain_height is not None:
            T.add_height_field(spec, terrain_height)
        self.model = compile_scene(spec, variant)
        m = self.model
        self.data = mujoco.MjData(m)
        self.map = state_map(m, drive)
        self.drive = drive
        self.n_sub = round(control_dt / m.opt.timestep)
        if self.n_sub < 1 or not math.isclose(self.n_sub * m.opt.timestep, control_dt):
            raise ValueError(f"the control period {control_dt} s is not a whole number of the "
                             f"model's {m.opt.timestep} s steps")  # fmt: skip
        if drive is None:  # the builder set their ctrlrange from params (checked below)
            names = [n for n in N.MOTORS if _has(m, n)]  # the IMD's are two
        else:
            names = [N.WHEEL_MOTOR.format(i) for i, c in enumerate(drive.contacts) if c.driven]
        self.actuators = np.array([m.actuator(n).id for n in names])
        self.ctrl_high = np.asarray(m.actuator_ctrlrange[self.actuators, 1], dtype=float)
        expected = _limits(params, drive, len(names))
        if not np.allclose(self.ctrl_high, expected):
            raise ValueError(f"the model's ctrlrange {self.ctrl_high} is not the parameter "
                             f"set's limit {expected}")  # fmt: skip
        self.n_wheels = 0 if drive is None else len(drive.contacts)
        wheels = [m.joint(N.WHEEL_JOINT.format(i)).id for i in range(self.n_wheels)]
        self._wheel_qpos = [int(m.jnt_qposadr[j]) for j in wheels]  # what its encoder reads
        self._wheel_dof = [int(m.jnt_dofadr[j]) for j in wheels]
        self._robot = m.body(N.ROBOT_BODY).id
        self._home = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, N.HOME_KEY)

    def reset(self, x0: np.ndarray) -> None:
        """Start from the consistent thesis state ``x0`` (the environment projects it)."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._home)
        self.map.set_state(self.data, x0)
        mujoco.mj_forward(self.model, self.data)

    def step(self, torque: np.ndarray, push: np.ndarray | None) -> None:
        """Hold ``torque`` (N m, the actuators' units) for one control period; ``push``: an
        impulse (N s, W) on the body's COM, spread over the period's first time step."""
        m, d = self.model, self.data
        d.ctrl[self.actuators] = torque
        for k in range(self.n_sub):
            if k == 0 and push is not None:
                d.xfrc_applied[self._robot, :3] = push / m.opt.timestep
            mujoco.mj_step(m, d)
            if k == 0 and push is not None:
                d.xfrc_applied[self._robot, :3] = 0.0
        bad = [w for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                           mujoco.mjtWarning.mjWARN_BADQVEL) if d.warning[w].number > 0]  # fmt: skip
        if bad:
            raise EngineFailure(f"MuJoCo warning {', '.join(w.name for w in bad)}")

    def senses(self) -> Senses:
        # From qpos and qvel, not from the sensors or xquat: mj_step evaluates those at the
        # start of its last step, so after it they are one time step old (docs/envs.md §1)
        d = self.data
        k = self.map.velocities(d.qpos, d.qvel)
        p_r = self.map.ball_position(d.qpos)
        R_b = quat.to_matrix(k.q_b)
        return Senses(
            q_b=k.q_b,
            gyro=R_b.T @ k.w_b,
            ball_xy=p_r[:2].copy(),
            ball_vxy=k.v_r[:2].copy(),
            yaw_rate=float(k.w_b[2]),
            wheel_angle=d.qpos[self._wheel_qpos],
            wheel_rate=d.qvel[self._wheel_dof],
            privileged=np.concatenate([p_r, k.v_r, k.w_b, k.w_r]),
        )

    def thesis_state(self) -> np.ndarray:
        return self.map.to_thesis(self.data.qpos, self.data.qvel)


def _has(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name) >= 0


class StandaloneBackend:
    """The thesis's model (with the drive's inertia and motors for a drive)."""

    engine = "standalone"

    def __init__(
        self, params: BallbotParams, variant: str, drive: Drive | None, control_dt: float
    ) -> None:
        self.model = SpatialModel(params, variant, drive=drive)
        self.params, self.drive = params, drive
        self.dt = control_dt
        self.substeps = STANDALONE_SUBSTEPS
        self.ctrl_high = _limits(params, drive, self.model.n_inputs)
        self.n_wheels = 0 if drive is None else len(drive.contacts)
        self.x = self.model.consistent_state()
        self.wheel_angle = np.zeros(self.n_wheels)

    def reset(self, x0: np.ndarray) -> None:
        """Start from the consistent thesis state ``x0`` (the environment projects it)."""
        self.x = np.array(x0, dtype=float)
        self.wheel_angle = np.zeros(self.n_wheels)

    def body_torque(self, torque: np.ndarray) -> np.ndarray:
        """τ_b (3,) of the actuators' torques (a drive's through D.2)."""
        if self.drive is None:
            tau = np.zeros(3)
            tau[: len(torque)] = torque
            return tau
        tau = self.drive.body_torque(list(torque), self.params.r)
        if self.model.n_inputs == 2:
            tau[2] = 0.0  # the IMD's body-z torque is its constraint's (model/drive.py)
        return tau

    def step(self, torque: np.ndarray, push: np.ndarray | None) -> None:
        m = self.model
        tau = self.body_torque(np.clip(torque, -self.ctrl_high, self.ctrl_high))
        x = self.x.copy()
        if push is not None:  # an impulse on the body's COM: the constraints' impulses follow
            x[S.MOM_B] += push  # from the projection in the kinetic-energy metric (Gauss)
            x = m.project(x)
        rates0 = self._wheel_rates(x)
        h = self.dt / self.substeps
        try:
            for _ in range(self.substeps):
                k1 = m.derivative(x, tau)
                k2 = m.derivative(x + 0.5 * h * k1, tau)
                k3 = m.derivative(x + 0.5 * h * k2, tau)
                k4 = m.derivative(x + h * k3, tau)
                x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            x = m.project(x)
        except (ModelError, ValueError) as exc:
            raise EngineFailure(f"the standalone model failed: {exc}") from None
        if not np.all(np.isfinite(x)):
            raise EngineFailure("the standalone state is not finite")
        self.x = x
        self.wheel_angle = self.wheel_angle + 0.5 * self.dt * (rates0 + self._wheel_rates(x))

    def _wheel_rates(self, x: np.ndarray) -> np.ndarray:
        if self.drive is None:
            return np.zeros(0)
        k = self.model.kinematics(x)
        return self.drive.wheel_rates(k.R_b.T @ (k.w_r - k.w_b), self.params.r)

    def senses(self) -> Senses:
        k = self.model.kinematics(self.x)
        p_r = self.x[S.P_R]
        return Senses(
            q_b=k.q_b.copy(),
            gyro=k.R_b.T @ k.w_b,
            ball_xy=p_r[:2].copy(),
            ball_vxy=k.v_r[:2].copy(),
            yaw_rate=float(k.w_b[2]),
            wheel_angle=self.wheel_angle.copy(),
            wheel_rate=self._wheel_rates(self.x),
            privileged=np.concatenate([p_r, k.v_r, k.w_b, k.w_r]),
        )

    def thesis_state(self) -> np.ndarray:
        return self.x.copy()
