"""``BallbotEnv``: the Gymnasium environment of every task, variant, drive and engine
(docs/envs.md).

>>> import gymnasium as gym, ballbot.envs
>>> env = gym.make("Ballbot/Balance-v0", variant="imd", engine="standalone")
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ballbot.mjcf.drive import VARIANT as DRIVE_VARIANT  # the variant each drive is built for
from ballbot.mjcf.names import MJCF_VARIANTS
from ballbot.model import SpatialModel
from ballbot.model import state as S
from ballbot.model.drive import KINDS, resolve_drive
from ballbot.model.params import resolve_params

from . import tasks
from . import terrain as T
from .backends import EngineFailure, MuJoCoBackend, Senses, StandaloneBackend

ENGINES = ("mujoco", "standalone")
DRIVES = ("ideal", *KINDS)
#: the shipped parameter set that records each drive (the default ``params`` for it)
DRIVE_PARAMS = {"omni": "kugle", "imd-rollers": "cmu"}
PHYSICS = ("fast", "scene", "defaults", "mjx")


class RenderError(RuntimeError):
    """``render_mode="rgb_array"`` found no OpenGL to render with."""


class BallbotEnv(gym.Env):
    """A ballbot task (``balance``, ``track_velocity``, ``terrain``) on an engine.

    Args:
        task: one of :data:`ballbot.envs.tasks.TASKS` (the registered ids set it).
        variant: ``ball_yaw`` (three body torques) or ``imd`` (two; the body's yaw relative to
            the ball is held). Default: the drive's, else ``ball_yaw``.
        drive: ``ideal`` (the thesis's body torques), ``omni`` or ``imd-rollers`` (the motors'
            torques through the drive-level twin, a parameter set with a ``[drive]`` table).
        engine: ``mujoco`` (the MJCF twin) or ``standalone`` (the thesis's model; flat ground).
        params: a shipped parameter set's name or a parameter file. Default: ``thesis``, or the
            set that records the drive (omni: kugle, imd-rollers: cmu).
        privileged: append the privileged state to the observation (module backends).
        physics: the ideal MJCF's option set: ``fast`` (RK4 5 ms, ~100× real time), ``scene``
            (the accurate RK4 1 ms), ``defaults`` or ``mjx`` (the MJX scene's options on the CPU, to
            compare with :mod:`ballbot.envs.mjx`). The drive files run their scene at 2 ms.
        terrain_height: the terrain's largest height (m; ``terrain`` only).
        render_mode: None or ``rgb_array``; ``width``, ``height``: the image's size.
    """

    metadata = {  # noqa: RUF012  (Gymnasium's Env declares it an instance attribute)
        "render_modes": ["rgb_array"],
        "render_fps": round(1.0 / tasks.CONTROL_DT),
    }

    def __init__(
        self,
        task: str = "balance",
        variant: str | None = None,
        drive: str = "ideal",
        engine: str = "mujoco",
        params: str | Path | None = None,
        privileged: bool = False,
        physics: str = "fast",
        terrain_height: float = T.HEIGHT_M,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
    ) -> None:
        _choose("task", task, tasks.TASKS)
        _choose("drive", drive, DRIVES)
        _choose("engine", engine, ENGINES)
        _choose("physics", physics, PHYSICS)
        _choose("render_mode", render_mode, (None, *self.metadata["render_modes"]))
        variant = variant or DRIVE_VARIANT.get(drive, "ball_yaw")
        _choose("variant", variant, MJCF_VARIANTS)
        if drive != "ideal" and DRIVE_VARIANT[drive] != variant:
            raise ValueError(f"the {drive} drive is built for the {DRIVE_VARIANT[drive]} "
                             f"variant, not {variant}")  # fmt: skip
        if task == "terrain" and engine != "mujoco":
            raise ValueError("the terrain task runs on the mujoco engine only (the standalone "
                             "model's ball rolls on a plane)")  # fmt: skip
        if physics != "fast" and (drive != "ideal" or engine != "mujoco"):
            why = ("the drive files run their own scene at 2 ms" if drive != "ideal"
                   else "the standalone engine integrates with its own RK4")  # fmt: skip
            raise ValueError(f"physics={physics!r} sets the ideal MJCF's options; {why}")
        if not (isinstance(terrain_height, (int, float)) and math.isfinite(terrain_height)
                and terrain_height > 0):  # fmt: skip
            raise ValueError(f"terrain_height must be a positive number of metres, got "
                             f"{terrain_height!r}")  # fmt: skip
        spec = params if params is not None else DRIVE_PARAMS.get(drive, "thesis")
        self.params, self.params_label = resolve_params(spec)
        try:
            self.drive = resolve_drive(drive, spec)
        except ValueError as exc:  # the model's message speaks of the command line's flags
            raise ValueError(f"drive={drive!r}, params={str(spec)!r}: "
                             f"{str(exc).split(': ', 1)[-1]}") from None
        self.task, self.variant, self.engine_name = task, variant, engine
        self.privileged = bool(privileged)
        self.render_mode, self.width, self.height = render_mode, int(width), int(height)
        self.dt = tasks.CONTROL_DT
        self.sizes = tasks.ScaledTask.of(self.params)
        self.yaw_actuated = variant == "ball_yaw"
        self.terrain_height = terrain_height if task == "terrain" else None
        if engine == "mujoco":
            self.backend: MuJoCoBackend | StandaloneBackend = MuJoCoBackend(
                self.params, variant, self.drive, self.dt, physics, self.terrain_height
            )
            #: the thesis's model of this robot: initial states, and the x0 projection
            self.thesis = SpatialModel(self.params, variant, drive=self.drive)
        else:
            self.backend = StandaloneBackend(self.params, variant, self.drive, self.dt)
            self.thesis = self.backend.model
        n_act = len(self.backend.ctrl_high)
        self.n_act = n_act
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        self.obs_names = self._obs_names()
        n_obs = len(self.obs_names)
        low = np.full(n_obs, -np.inf, np.float32)
        high = np.full(n_obs, np.inf, np.float32)
        low[:4], high[:4] = -1.0, 1.0  # the quaternion
        self.observation_space = spaces.Box(low, high, (n_obs,), np.float32)
        self.command = np.zeros(3)
        self._renderer: Any = None
        self._view: Any = None
        self._last_obs = np.zeros(n_obs, np.float32)

    # -- the observation ---------------------------------------------------------------------

    def _obs_names(self) -> list[str]:
        n = self.backend.n_wheels
        names = [*tasks.IMU_ODOMETRY_OBS]
        names += [f"wheel{i}_angle" for i in range(n)] + [f"wheel{i}_rate" for i in range(n)]
        names += tasks.COMMAND_OBS
        if self.privileged:
            names += [f"{q}_{a}" for q in ("p_r", "v_r", "w_b", "w_r") for a in "xyz"]
        return names

    def _observe(self) -> tuple[np.ndarray, Senses]:
        s = self.backend.senses()
        parts = [s.q_b, s.gyro, s.ball_xy, s.ball_vxy, s.wheel_angle, s.wheel_rate, self.command]
        if self.privileged:
            parts.append(s.privileged)
        return np.concatenate(parts).astype(np.float32), s

    # -- the Gymnasium API -------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (docs/envs.md §4). ``options``:

        - ``x0``: the initial thesis state (26,), projected onto the constraints; else
        - ``tilt_deg``: the largest initial tilt (default 3°; 0: upright rest), about a random
          horizontal axis, at rest, the ball at the origin;
        - ``command``: the velocity command (v_x, v_y, yaw rate) instead of a random one;
        - ``terrain``: False keeps the last episode's terrain (``terrain`` task).
        """
        options = dict(options or {})
        unknown = set(options) - {"x0", "tilt_deg", "command", "terrain"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {', '.join(sorted(unknown))}; known: "
                             "x0, tilt_deg, command, terrain")  # fmt: skip
        # every option checked before anything changes: a refused reset leaves the env as it was
        x0 = None
        if "x0" in options:
            x0 = self.thesis.project(S.check_state(np.asarray(options["x0"], dtype=float)))
        tilt_deg = options.get("tilt_deg", tasks.INITIAL_TILT_DEG)
        if not (isinstance(tilt_deg, (int, float)) and math.isfinite(tilt_deg)
                and 0.0 <= tilt_deg < tasks.FALL_TILT_DEG):  # fmt: skip
            raise ValueError(f"tilt_deg must be a number in [0, {tasks.FALL_TILT_DEG:g}), got "
                             f"{tilt_deg!r}")  # fmt: skip
        command = None
        if "command" in options:
            command = np.asarray(options["command"], dtype=float)
            if command.shape != (3,) or not np.all(np.isfinite(command)):
                raise ValueError(f"command must be 3 finite numbers (v_x, v_y, yaw rate), got "
                                 f"{options['command']!r}")  # fmt: skip
            if self.task == "balance" and np.any(command != 0.0):
                raise ValueError("the balance task keeps station: it takes no command (use "
                                 "Ballbot/TrackVelocity-v0)")  # fmt: skip
            if not self.yaw_actuated and command[2] != 0.0:
                raise ValueError("the IMD's yaw is not actuated: its command's yaw rate must "
                                 "be 0")  # fmt: skip
        keep = options.get("terrain", True)
        if not isinstance(keep, bool):
            raise ValueError(f"terrain must be True or False, got {keep!r}")
        super().reset(seed=seed)
        rng = self.np_random
        if self.terrain_height is not None and keep:
            assert isinstance(self.backend, MuJoCoBackend)
            T.write(self.backend.model, T.heights(rng, self.terrain_height))
            if self._renderer is not None:
                self._upload_terrain()
        if x0 is None:
            x0 = self.thesis.consistent_state(q_b=tasks.draw_tilt(rng, float(tilt_deg)))
        drawn = tasks.draw_command(rng, self.task, self.sizes, self.yaw_actuated)
        self.command = drawn if command is None else command
        self.backend.reset(x0)
        obs, _ = self._observe()
        self._last_obs = obs
        return obs, {"command": self.command.copy()}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != (self.n_act,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be {self.n_act} finite numbers, got "
                             f"{action!r}")  # fmt: skip
        a = np.clip(a, -1.0, 1.0)
        push = tasks.draw_push(self.np_random, self.sizes, self.dt) if self.task == "balance" else None
        info: dict[str, Any] = {"command": self.command.copy()}
        if push is not None:
            info["push"] = push
        try:
            self.backend.step(a * self.backend.ctrl_high, push)
        except EngineFailure as exc:
            info["failure"] = str(exc)
            return self._last_obs.copy(), 0.0, True, False, info
        obs, s = self._observe()
        self._last_obs = obs
        tilt = float(tasks.tilt(np, s.q_b))
        r = tasks.reward(np, self.task, s.q_b, s.ball_xy, s.ball_vxy, s.yaw_rate, self.command,
                         a, self.yaw_actuated, tilt)  # fmt: skip
        terminated = bool(tasks.past_fall(tilt))
        info["tilt_deg"] = math.degrees(tilt)
        return obs, float(r), terminated, False, info

    # -- rendering ---------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: make the env with "
                            "render_mode='rgb_array'")  # fmt: skip
            return None
        import mujoco

        if self._renderer is None:
            self._make_renderer(mujoco)
        model, data, smap = self._view
        if isinstance(self.backend, MuJoCoBackend):  # the current state, on a scratch copy: the
            sim = self.backend.data  # simulation's own data is a step old after mj_step
            data.qpos[:], data.qvel[:] = sim.qpos, sim.qvel
        else:
            smap.set_state(data, self.backend.thesis_state())
        mujoco.mj_forward(model, data)
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        camera.trackbodyid = model.body("robot").id
        camera.distance, camera.elevation, camera.azimuth = 3.0, -15.0, 120.0
        self._renderer.update_scene(data, camera)
        return np.asarray(self._renderer.render())

    def _make_renderer(self, mujoco: Any) -> None:
        if isinstance(self.backend, MuJoCoBackend):
            model = self.backend.model
            self._view = (model, mujoco.MjData(model), None)
        else:  # the standalone state drawn on the twin's model
            view = MuJoCoBackend(self.params, self.variant, self.drive, self.dt)
            self._view = (view.model, view.data, view.map)
            model = view.model
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        try:
            self._renderer = mujoco.Renderer(model, self.height, self.width)
        except Exception as exc:  # MuJoCo raises whatever its GL backend raises
            raise RenderError(
                "render_mode='rgb_array' needs a headless OpenGL and found none: set MUJOCO_GL="
                "egl (Debian: libegl1 libgl1-mesa-dri) or MUJOCO_GL=osmesa (libosmesa6) before "
                f"Python imports mujoco (MUJOCO_GL here: {_gl()!r}; MuJoCo said: {exc})"
            ) from None
        if self.terrain_height is not None:
            self._upload_terrain()

    def _upload_terrain(self) -> None:
        import mujoco

        assert isinstance(self.backend, MuJoCoBackend)
        m = self.backend.model
        # mujoco.Renderer has no public call for this: its context is the private attribute
        ctx = self._renderer._mjr_context
        mujoco.mjr_uploadHField(m, ctx, m.hfield(T.HFIELD).id)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()


def _gl() -> str:
    import os

    return os.environ.get("MUJOCO_GL", "")


def _choose(what: str, value: Any, choices: tuple[Any, ...]) -> None:
    if value not in choices:
        shown = ", ".join(str(c) for c in choices)
        raise ValueError(f"unknown {what} {value!r}; choose one of {shown}")
