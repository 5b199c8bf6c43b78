"""The MuJoCo plant: the twin driven by the same controllers and references as the standalone
simulator, returning the same :class:`~ballbot.model.trajectory.Trajectory`.

Each ``mj_step`` the controller gets a :class:`~ballbot.model.controllers.Measurement` of the
MuJoCo state (mapped to thesis coordinates) and its torque is held for that step. Samples are
taken every ``round(1 / (sample_rate · timestep))`` steps. Per sample the constraint quality is
recorded as the trajectory's residual columns:

* ``slip_speed``: horizontal velocity of the ball's material point at the contact (m/s),
  constraint 2 (rolling);
* ``ball_yaw_rate``: |ω_r,z| (rad/s), constraint 3;
* ``imd_rate``: |(ω_b − ω_r) · z_b| (rad/s), constraint 4 (0 for ball_yaw);
* ``penetration``: depth of the ball in the floor (m);
* ``joint_gap`` (free-body form): distance of the robot's joint point from the ball centre (m),
  constraint 1.

and ``contact_force`` is the ground reaction on the ball (N). A run that falls, turns
non-finite or draws a MuJoCo warning ends with the reason recorded, as the standalone one does.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import state as S
from ballbot.model.controllers import Measurement
from ballbot.model.simulation import run_metadata, versions
from ballbot.model.trajectory import Trajectory, attitude_series

from .builder import INTEGRATORS, build_model, visual_geoms
from .mapping import state_map

INTEGRATOR_NAMES = {int(v): k for k, v in INTEGRATORS.items()}
QUALITY_NAMES = ("slip_speed", "ball_yaw_rate", "imd_rate", "penetration")


@dataclass(frozen=True)
class MuJoCoOptions:
    """Settings of a MuJoCo run (None: the XML file's value).

    Attributes:
        timestep: s.
        integrator: ``RK4``, ``implicitfast``, ``implicit`` or ``Euler``.
        imd: IMD constraint form, ``damper`` (the file's) or ``frictionloss`` (tree form only).
        form: ``tree`` (ball joint at the ball centre) or ``freebody`` (two free bodies and an
            equality constraint; adds the ``joint_gap`` quality column).
        sample_rate: output samples per second (Hz).
        fall_tilt_deg: body tilt that ends the run as a fall (deg).
    """

    timestep: float | None = None
    integrator: str | None = None
    imd: str = "damper"
    form: str = "tree"
    sample_rate: float = 100.0
    fall_tilt_deg: float = 60.0


def _warnings(data: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised so far (bad qacc/qpos/qvel, full buffers, …)."""
    n = int(mujoco.mjtWarning.mjNWARNING)
    return [mujoco.mjtWarning(i).name for i in range(n) if data.warning[i].number > 0]


class MuJoCoSimulator:
    """Closed-loop simulation of the MJCF twin with a thesis controller."""

    engine = "mujoco"

    def __init__(self, params: BallbotParams, variant: str, controller, reference, options=None):
        self.options = options or MuJoCoOptions()
        opt = self.options
        self.params = params
        self.variant = variant
        self.model = build_model(
            params, variant, opt.timestep, opt.integrator, opt.imd, form=opt.form
        )
        self.data = mujoco.MjData(self.model)
        self.map = state_map(self.model)
        self.quality_names = QUALITY_NAMES + (("joint_gap",) if opt.form == "freebody" else ())
        self.controller = controller
        self.reference = reference
        # thesis-side bookkeeping (energy, initial states) with the same parameters
        self.thesis = SpatialModel(params, variant)

    def measurement(self, t: float) -> Measurement:
        d = self.data
        k = self.map.velocities(d.qpos, d.qvel)
        return Measurement(t=t, q_b=k.q_b, w_b=k.w_b, p_r=self.map.ball_position(d.qpos), v_r=k.v_r)

    def quality(self) -> tuple[np.ndarray, np.ndarray]:
        """(constraint quality as ``quality_names``, ground force on the ball (3,)) now."""
        d = self.data
        k = self.map.velocities(d.qpos, d.qvel)
        force, _torque, contact = self.map.ball_contact(d)
        if contact is None:
            slip, depth = math.nan, 0.0
        else:
            centre = d.xpos[self.map.ball_body]
            v = k.v_r + np.cross(k.w_r, contact.pos - centre)
            slip, depth = float(np.hypot(v[0], v[1])), max(0.0, -float(contact.dist))
        imd = abs(float(k.relative_rate_b[2])) if self.variant == "imd" else 0.0
        values = [slip, abs(float(k.w_r[2])), imd, depth]
        if self.options.form == "freebody":
            values.append(self.map.joint_gap(d.qpos))
        return np.array(values), force

    def static_metadata(self) -> dict:
        """What is known before the run: engine, variant, parameters, the model's visual geoms."""
        meta = run_metadata(self.engine, self.variant, self.controller, self.reference, self.params)
        return {**meta, "geometry": visual_geoms(self.model)}

    def run(
        self,
        duration: float,
        x0: np.ndarray | None = None,
        progress: Callable[[float, float], None] | None = None,
        on_samples: Callable[[Trajectory], None] | None = None,
    ) -> Trajectory:
        """Simulate from ``x0`` (thesis state; default: the ``home`` keyframe) for ``duration`` s.

        ``progress`` and ``on_samples`` as for the standalone simulator (every simulated second).
        """
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be positive, got {duration}")
        m, d, opt = self.model, self.data, self.options
        mujoco.mj_resetDataKeyframe(m, d, 0)
        if x0 is not None:
            self.map.set_state(d, x0)
        mujoco.mj_forward(m, d)
        dt = m.opt.timestep
        n_steps = round(duration / dt)
        every = max(1, round(1.0 / (opt.sample_rate * dt)))
        n_samples = n_steps // every + 1
        cos_fall = math.cos(math.radians(opt.fall_tilt_deg))
        times = np.empty(n_samples)
        states = np.empty((n_samples, S.STATE_SIZE))
        taus = np.empty((n_samples, 3))
        refs = np.empty((n_samples, 2))
        quality = np.empty((n_samples, len(self.quality_names)))
        forces = np.empty((n_samples, 3))
        filled = 0
        status, reason = "ok", ""
        step_time = control_time = 0.0
        wall0 = time.perf_counter()
        report_every = max(1, round(1.0 / dt))
        static = self.static_metadata()
        parts: list[Trajectory] = []
        recorded = 0

        def flush() -> None:
            nonlocal recorded
            if filled > recorded:
                sl = slice(recorded, filled)
                part = self._part(
                    times[sl], states[sl], taus[sl], refs[sl], quality[sl], forces[sl], static
                )
                parts.append(part)
                recorded = filled
                if on_samples is not None:
                    on_samples(part)

        for i in range(n_steps + 1):
            t = i * dt
            c0 = time.perf_counter()
            meas = self.measurement(t)
            ref = self.reference(t)
            tau = np.asarray(self.controller.torque(meas, ref), dtype=float)
            control_time += time.perf_counter() - c0
            if tau.shape != (3,) or not np.all(np.isfinite(tau)):
                status, reason = "non_finite", f"controller returned {tau!r} at t = {t:.4f} s"
                break
            if i % every == 0:
                times[filled] = t
                states[filled] = self.map.to_thesis(d.qpos, d.qvel)
                taus[filled] = tau
                refs[filled] = ref.theta
                quality[filled], forces[filled] = self.quality()
                filled += 1
            q = meas.q_b
            if 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2) < cos_fall:
                status = "fell"
                reason = f"body tilt exceeded {opt.fall_tilt_deg:g} deg at t = {t:.3f} s"
                break
            if i == n_steps:
                break
            d.ctrl[:] = self.map.ctrl(tau)
            s0 = time.perf_counter()
            mujoco.mj_step(m, d)
            step_time += time.perf_counter() - s0
            # warning counters are cumulative: looking once per sample catches every one
            if (i + 1) % every == 0 and (warned := _warnings(d)):
                status = "non_finite"
                reason = f"MuJoCo warning {', '.join(warned)} by t = {d.time:.4f} s"
                break
            if (i + 1) % report_every == 0:
                flush()
                if progress is not None:
                    progress((i + 1) * dt, duration)
        flush()
        wall = time.perf_counter() - wall0
        meta = {
            **static,
            "options": {
                **asdict(opt),
                "timestep": dt,
                "integrator": INTEGRATOR_NAMES[int(m.opt.integrator)],
                "form": opt.form,
            },
            "duration": float(duration),
            "status": status,
            "reason": reason,
            "t_end": float(times[-1]) if filled else 0.0,
            "wall_time_s": wall,
            "mj_step_time_s": step_time,
            "control_time_s": control_time,
            "n_steps": i,
            "z_shift_m": self.map.z_shift,
            "versions": {**versions(), "mujoco": mujoco.__version__},
        }
        return Trajectory.concatenate(parts, meta)

    def _part(self, times, states, taus, refs, quality, forces, metadata) -> Trajectory:
        kin = [self.thesis.kinematics(x) for x in states]
        w_b = np.array([k.w_b for k in kin]).reshape(-1, 3)
        w_r = np.array([k.w_r for k in kin]).reshape(-1, 3)
        q_b = states[:, S.Q_B]
        theta, psi, psi_dot = attitude_series(q_b, w_b)
        return Trajectory(
            times=times,
            q_b=q_b,
            w_b=w_b,
            p_b=states[:, S.P_B],
            p_r=states[:, S.P_R],
            v_r=states[:, S.MOM_R] / self.params.m_r,
            q_r=states[:, S.Q_R],
            w_r=w_r,
            tau_b=taus,
            contact_force=forces,
            reference=refs,
            attitude=theta,
            yaw=psi,
            yaw_rate=psi_dot,
            residuals=quality,
            energy=np.array([self.thesis.energy(x, k) for x, k in zip(states, kin, strict=True)]),
            residual_names=self.quality_names,
            metadata=dict(metadata),
        )
