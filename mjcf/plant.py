"""The MuJoCo plant: the twin driven by the same controllers and references as the standalone
simulator, returning the same :class:`~ballbot.model.trajectory.Trajectory`.

Each ``mj_step`` the controller gets a :class:`~ballbot.model.controllers.Measurement` of the
MuJoCo state (mapped to thesis coordinates) and its torque is held for that step. Samples are
taken every ``round(1 / (sample_rate · timestep))`` steps. Per sample the constraint quality is
recorded as the trajectory's residual columns, evaluated at the sampled state by ``mj_forward``
on a scratch ``MjData`` (state, control and warm start as the next ``mj_step`` starts from):

* ``slip_speed``: horizontal velocity of the ball's material point at the contact (m/s),
  constraint 2 (rolling);
* ``ball_yaw_rate``: |ω_r,z| (rad/s), constraint 3;
* ``imd_rate``: |(ω_b − ω_r) · z_b| (rad/s), constraint 4 (0 for ball_yaw);
* ``penetration``: depth of the ball in the floor (m);
* ``joint_gap`` (free-body form): distance of the robot's joint point from the ball centre (m),
  constraint 1.

and ``contact_force`` is the ground reaction on the ball (N). A run that falls, turns
non-finite or draws a MuJoCo warning ends with the reason recorded, as the standalone one does.

With a thesis controller and reference and the compiled fast path built, the loop (mapping,
reference, controller, ``mj_step``) runs in :mod:`ballbot.model.fast`'s C code, which calls
``mj_step`` of the very library the bindings load; otherwise the Python loop below runs. The
two take identical MuJoCo steps and agree to round-off.
"""

from __future__ import annotations

import glob
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, cast

import mujoco
import numpy as np

from ballbot.model import BallbotParams, SpatialModel, fast
from ballbot.model import quaternion as quat
from ballbot.model import state as S
from ballbot.model.controllers import Controller, Measurement
from ballbot.model.simulation import check_fall_tilt, run_metadata, versions
from ballbot.model.spatial import ModelError
from ballbot.model.trajectory import Trajectory, attitude_series

from .builder import INTEGRATORS, build_model, set_torque_limit, visual_geoms
from .mapping import MAP_SIZE, map_spec, state_map

# The compiled MuJoCo loop (mjcf/_loop.c, typed by mjcf/_loop.pyi): the same shared C as
# ballbot.model._core (model/_core.h), so its controller and reference specs are fast.py's.
try:
    from . import _loop

    _LOOP_BUILT = True
except ImportError:  # pragma: no cover - a source tree without the built extension
    _loop = None  # type: ignore[assignment]
    _LOOP_BUILT = False

LOOP_ABI = 2
MJ_SPEC_SIZE = MAP_SIZE + fast.CTRL_SIZE + fast.REF_SIZE + 2
#: why the built loop cannot be used (fast.build_problem: another tree's, or built from other
#: sources than these), or None
_LAYOUT = (LOOP_ABI, fast.CTRL_SIZE, fast.REF_SIZE, MAP_SIZE, MJ_SPEC_SIZE)
LOOP_STALE = fast.build_problem(_loop, __file__, _LAYOUT) if _LOOP_BUILT else None
_LOOP_BUILT = _LOOP_BUILT and LOOP_STALE is None


def compiled_loop(implementation: str) -> bool:
    """Whether the compiled MuJoCo loop runs for ``implementation`` (fast.resolve's reading):
    a stale loop, or ``compiled`` without one, is an error; ``auto`` without one runs Python."""
    if not fast.resolve(implementation):
        return False
    if LOOP_STALE is not None:
        raise RuntimeError(LOOP_STALE)
    if not _LOOP_BUILT:
        if implementation == "compiled":
            raise RuntimeError("the compiled MuJoCo loop (ballbot.mjcf._loop) is not built")
        return False
    return mj_step_address() is not None

if TYPE_CHECKING:
    from ballbot.model.drive import Drive
    from ballbot.model.references import ReferenceSample

    from .mapping import FreeBodyMap, StateMap

INTEGRATOR_NAMES = {int(v): k for k, v in INTEGRATORS.items()}
QUALITY_NAMES = ("slip_speed", "ball_yaw_rate", "imd_rate", "penetration")



def mj_spec(
    smap: StateMap | FreeBodyMap,
    controller: object,
    reference: object,
    fall_tilt_deg: float,
    timestep: float,
) -> np.ndarray | None:
    """Spec of the compiled MuJoCo closed loop (``_loop.mj_loop``): the state map, the
    controller's and the reference's specs, cos(fall tilt) and the time step; None when the
    controller or the reference is not a thesis one (the Python loop runs)."""
    c, r = fast.controller_spec(controller), fast.reference_spec(reference)
    if c is None or r is None:
        return None
    tail = np.array([math.cos(math.radians(fall_tilt_deg)), timestep])
    return np.concatenate([map_spec(smap), c, r, tail])


_MJ_STEP: int | None = None


def mj_step_address() -> int | None:
    """Address of ``mj_step`` in the shared library the ``mujoco`` bindings load, or None."""
    global _MJ_STEP
    if _MJ_STEP is None:
        import ctypes

        here = os.path.dirname(mujoco.__file__)
        names = {"linux": "libmujoco.so*", "darwin": "libmujoco*.dylib", "win32": "mujoco.dll"}
        pattern = names.get(sys.platform, "libmujoco.so*")
        found = sorted(glob.glob(os.path.join(here, pattern)))
        if not found:
            _MJ_STEP = 0
        else:
            lib = ctypes.CDLL(found[-1])
            _MJ_STEP = ctypes.cast(lib.mj_step, ctypes.c_void_p).value or 0
    return _MJ_STEP or None

def no_mujoco_log_file() -> None:
    """MuJoCo's default handler appends its warnings to MUJOCO_LOG.TXT in the current
    directory, even on a usage error. The command line records them itself (a run's status and
    reason) and keeps MuJoCo's console output only. Library users keep MuJoCo's defaults: this
    is called by the command line and its pool workers, not on import."""
    config = mujoco.MjLogConfig.get()
    config.logto_file = False
    config.set()

@dataclass(frozen=True)
class MuJoCoOptions:
    """Settings of a MuJoCo run (None: the XML file's value).

    Attributes:
        timestep: s.
        integrator: ``RK4``, ``implicitfast``, ``implicit`` or ``Euler``.
        imd: IMD constraint form (``ballbot.mjcf.builder``): None (the file's: ``pair`` for the
            tree form, ``damper`` for the free-body form), ``frictionloss`` (tree form) or
            ``damper`` (tree form: the soft IMD of the 0.3.0 file).
        form: ``tree`` (ball joint at the ball centre) or ``freebody`` (two free bodies and an
            equality constraint; adds the ``joint_gap`` quality column).
        option_set: physics options, ``scene`` (the scene file's) or ``defaults`` (MuJoCo's, as
            ``MjSpec.attach`` into a scene without options gives them); ``timestep`` and
            ``integrator`` apply on top.
        sample_rate: output samples per second (Hz).
        fall_tilt_deg: body tilt that ends the run as a fall (deg).
        implementation: closed loop in ``"compiled"`` C or ``"python"``; ``"auto"`` (default):
            compiled when built and the controller and reference are thesis ones.
    """

    timestep: float | None = None
    integrator: str | None = None
    imd: str | None = None
    form: str = "tree"
    option_set: str = "scene"
    sample_rate: float = 100.0
    fall_tilt_deg: float = 60.0
    implementation: str = "auto"

    def __post_init__(self) -> None:
        check_fall_tilt(self.fall_tilt_deg)


def _warnings(data: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised so far (bad qacc/qpos/qvel, full buffers, …)."""
    n = int(mujoco.mjtWarning.mjNWARNING)
    return [mujoco.mjtWarning(i).name for i in range(n) if data.warning[i].number > 0]


def _warning_reason(data: mujoco.MjData, t: float) -> str:
    """The reason a run ends for the warnings raised so far ("" when there are none), ``t``
    the loop's time (not ``data.time``: MuJoCo resets the data on a bad qpos/qvel/qacc)."""
    warned = _warnings(data)
    return f"MuJoCo warning {', '.join(warned)} by t = {t:.4f} s" if warned else ""


class MuJoCoSimulator:
    """Closed-loop simulation of the MJCF twin with a thesis controller."""

    engine = "mujoco"

    def __init__(
        self,
        params: BallbotParams,
        variant: str,
        controller: Controller,
        reference: Callable[[float], ReferenceSample],
        options: MuJoCoOptions | None = None,
        drive: Drive | None = None,
        drive_build: dict[str, Any] | None = None,
    ) -> None:
        """``drive``: run the drive-level twin of ``drive`` (mjcf/drive.py; the controller's
        τ_b becomes the motors' torques, saturated at their ctrlrange) instead of the ideal
        torques; ``drive_build``: further keywords of its builder (``rollers``)."""
        self.options = options or MuJoCoOptions()
        opt = self.options
        self.params = params
        self.variant = variant
        self.drive = drive
        if drive is None:
            self.model = build_model(
                params,
                variant,
                opt.timestep,
                opt.integrator,
                opt.imd,
                form=opt.form,
                option_set=opt.option_set,
            )
            # the motors stop where the controller clips: at its limit, or nowhere (the thesis)
            set_torque_limit(self.model, getattr(controller, "torque_limit", None))
        else:
            from .drive import build_drive_model, variant_of

            if variant_of(drive) != variant or opt.form != "tree" or opt.imd not in (None, "pair"):
                raise ValueError(
                    f"the {drive.kind} drive's twin is the tree form of the {variant_of(drive)} "
                    f"variant with its IMD pair, not {variant} ({opt.form}, imd {opt.imd})"
                )
            self.model = build_drive_model(params, drive, timestep=opt.timestep,
                                           integrator=opt.integrator, option_set=opt.option_set,
                                           **(drive_build or {}))  # fmt: skip
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)  # quality at sampled states
        self.map = state_map(self.model, drive)
        self.quality_names = QUALITY_NAMES + (("joint_gap",) if opt.form == "freebody" else ())
        self.controller = controller
        self.reference = reference
        # thesis-side bookkeeping (energy, initial states) with the same parameters
        self.thesis = SpatialModel(params, variant, drive=drive)
        #: when True, :meth:`run` keeps what an open-loop replay of the run needs:
        #: ``replay = (initial full-physics state, initial warm start, ctrl per step)``
        self.log_controls = False
        self.replay: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        #: the compiled loop's spec, None when the Python loop runs
        self.spec = None
        if compiled_loop(opt.implementation) and drive is None:  # the C loop's map: ideal motors
            self.spec = mj_spec(
                self.map, controller, reference, opt.fall_tilt_deg, self.model.opt.timestep
            )

    @property
    def implementation(self) -> str:
        """``"compiled"`` or ``"python"``: which closed loop :meth:`run` uses."""
        return "python" if self.spec is None else "compiled"

    def measurement(self, t: float) -> Measurement:
        d = self.data
        k = self.map.velocities(d.qpos, d.qvel)
        return Measurement(t=t, q_b=k.q_b, w_b=k.w_b, p_r=self.map.ball_position(d.qpos), v_r=k.v_r)

    def quality(self, data: mujoco.MjData | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(constraint quality as ``quality_names``, ground force on the ball (3,)) of ``data``
        (default: the simulator's own) as its last ``mj_forward``/``mj_step`` left it."""
        d = self.data if data is None else data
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
            values.append(cast("FreeBodyMap", self.map).joint_gap(d.qpos))  # this form's map
        return np.array(values), force

    def static_metadata(self) -> dict[str, Any]:
        """What is known before the run: engine, variant, parameters, the model's visual geoms."""
        meta = run_metadata(self.engine, self.variant, self.controller, self.reference, self.params)
        if self.drive is not None:
            meta["drive"] = self.drive.describe()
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
        controls = None
        if self.log_controls:
            spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
            initial = np.empty(mujoco.mj_stateSize(m, spec))
            mujoco.mj_getState(m, d, initial, spec)
            controls = np.zeros((n_steps + 1, m.nu))
            self.replay = (initial, d.qacc_warmstart.copy(), controls)
        every = max(1, round(1.0 / (opt.sample_rate * dt)))
        n_samples = n_steps // every + 1
        buf = _Samples(n_samples, m.nq, m.nv, m.nu)
        wall0 = time.perf_counter()
        # back in Python every simulated second only for live hooks (one part otherwise)
        live = on_samples is not None or progress is not None
        report_every = max(1, round(1.0 / dt)) if live else n_steps + 1
        static = self.static_metadata()
        parts: list[Trajectory] = []
        recorded = 0

        def flush() -> None:
            nonlocal recorded
            if buf.filled > recorded:
                part = self._part(buf, slice(recorded, buf.filled), static)
                parts.append(part)
                recorded = buf.filled
                if on_samples is not None:
                    on_samples(part)

        loop = self._loop_compiled if self.spec is not None else self._loop_python
        status, reason, i, step_time, control_time = loop(
            buf, n_steps, every, report_every, duration, flush, progress, controls
        )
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
            "t_end": float(buf.times[buf.filled - 1]) if buf.filled else 0.0,
            "wall_time_s": wall,
            "mj_step_time_s": step_time,
            "control_time_s": control_time,
            "n_steps": i,
            "z_shift_m": self.map.z_shift,
            "implementation": self.implementation,
            "versions": {**versions(), "mujoco": mujoco.__version__},
        }
        return Trajectory.concatenate(parts, meta)

    def _loop_python(
        self,
        buf: _Samples,
        n_steps: int,
        every: int,
        report_every: int,
        duration: float,
        flush: Callable[[], None],
        progress: Callable[[float, float], None] | None,
        log: np.ndarray | None,
    ) -> tuple[str, str, int, float, float]:
        """The straightforward loop: measurement, controller, ``mj_step``, in Python."""
        m, d, opt = self.model, self.data, self.options
        dt = m.opt.timestep
        cos_fall = math.cos(math.radians(opt.fall_tilt_deg))
        status, reason = "ok", ""
        step_time = control_time = 0.0
        i = 0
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
            u = self.map.ctrl(tau)
            if i % every == 0:
                j = buf.filled
                buf.times[j] = t
                buf.states[j] = self.map.to_thesis(d.qpos, d.qvel)
                buf.taus[j] = tau
                buf.refs[j] = ref.theta
                buf.qpos[j], buf.qvel[j], buf.warm[j], buf.ctrl[j] = (
                    d.qpos,
                    d.qvel,
                    d.qacc_warmstart,
                    u,
                )
                buf.filled += 1
            q = meas.q_b
            if 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2) < cos_fall:
                status = "fell"
                reason = f"body tilt exceeded {opt.fall_tilt_deg:g} deg at t = {t:.3f} s"
                break
            if i == n_steps:
                break
            d.ctrl[:] = u
            if log is not None:
                log[i] = u
            s0 = time.perf_counter()
            self._step()
            step_time += time.perf_counter() - s0
            # warning counters are cumulative: looking once per sample catches every one
            if (i + 1) % every == 0 and (reason := self._step_failure((i + 1) * dt)):
                status = "non_finite"
                break
            if (i + 1) % report_every == 0:
                flush()
                if progress is not None:
                    progress((i + 1) * dt, duration)
        return status, reason, i, step_time, control_time

    def _step(self) -> None:
        """One physics step of ``self.data`` (the Python loop's; MJX overrides it)."""
        mujoco.mj_step(self.model, self.data)

    def _step_failure(self, t: float) -> str:
        """Why the run must end after the steps up to time ``t`` ("" when it need not)."""
        return _warning_reason(self.data, t)

    def _loop_compiled(
        self,
        buf: _Samples,
        n_steps: int,
        every: int,
        report_every: int,
        duration: float,
        flush: Callable[[], None],
        progress: Callable[[float, float], None] | None,
        log: np.ndarray | None,
    ) -> tuple[str, str, int, float, float]:
        """The same loop in C (``mjcf/_loop.c``), one call per simulated second."""
        m, d, opt = self.model, self.data, self.options
        core, step = _loop, mj_step_address()
        m_addr, d_addr = m._address, d._address
        number = d.warning.number  # a strided view of mjData.warning[].number (int32)
        if number.dtype != np.int32:
            raise TypeError(f"unexpected mjData.warning dtype {number.dtype}")
        warnings = (number.ctypes.data, len(number), number.strides[0])
        status, reason = "ok", ""
        i, step_time, wall0 = 0, 0.0, time.perf_counter()
        while True:
            # run() steps by this method only when __init__ made self.spec (step not None)
            code, i, buf.filled, t_fail, seconds, finished = core.mj_loop(
                cast("np.ndarray", self.spec), cast(int, step), m_addr, d_addr,
                d.qpos, d.qvel, d.ctrl, warnings,
                d.qacc_warmstart, i, n_steps, every, report_every,
                buf.times, buf.states, buf.taus, buf.refs, buf.qpos, buf.qvel, buf.warm,
                buf.ctrl, buf.filled, log,
            )  # fmt: skip
            step_time += seconds
            if code == fast.ST_WARNING:
                status, reason = "non_finite", _warning_reason(d, t_fail)
            elif code == fast.ST_MODEL:
                raise ModelError(f"controller model evaluation failed at t = {t_fail:.4f} s")
            elif code != fast.ST_OK:
                status, reason = fast.failure(code, t_fail, opt.fall_tilt_deg)
            if finished:
                break
            flush()
            if progress is not None:
                progress(i * m.opt.timestep, duration)
        control_time = time.perf_counter() - wall0 - step_time
        return status, reason, i, step_time, control_time

    def _part(self, buf: _Samples, sl: slice, metadata: dict[str, Any]) -> Trajectory:
        states = buf.states[sl].copy()
        if self.thesis.compiled:
            kin = np.empty((len(states), 7))
            fast.compiled.thesis_kinematics(self.thesis.spec, states, kin)
            w_b, w_r, energy = kin[:, 0:3], kin[:, 3:6], kin[:, 6]
        else:
            kins = [self.thesis.kinematics(x) for x in states]
            w_b = np.array([k.w_b for k in kins]).reshape(-1, 3)
            w_r = np.array([k.w_r for k in kins]).reshape(-1, 3)
            energy = np.array([self.thesis.energy(x, k) for x, k in zip(states, kins, strict=True)])
        quality, forces = self._quality_rows(buf, sl, states, w_b, w_r)
        q_b = states[:, S.Q_B]
        theta, psi, psi_dot = attitude_series(q_b, w_b)
        return Trajectory(
            times=buf.times[sl].copy(),
            q_b=q_b,
            w_b=w_b,
            p_b=states[:, S.P_B],
            p_r=states[:, S.P_R],
            v_r=states[:, S.MOM_R] / self.params.m_r,
            q_r=states[:, S.Q_R],
            w_r=w_r,
            tau_b=buf.taus[sl].copy(),
            contact_force=forces,
            reference=buf.refs[sl].copy(),
            attitude=theta,
            yaw=psi,
            yaw_rate=psi_dot,
            residuals=quality,
            energy=energy,
            residual_names=self.quality_names,
            metadata=dict(metadata),
        )

    def _quality_rows(
        self, buf: _Samples, sl: slice, states: np.ndarray, w_b: np.ndarray, w_r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Quality columns and contact forces of samples ``sl``: :meth:`quality` of each sampled
        state after ``mj_forward`` on the scratch data, the per-sample part (contact geometry
        and force) in the loop and the arithmetic vectorised."""
        m, d2 = self.model, self._scratch
        n = len(states)
        lever = np.full((n, 3), np.nan)  # contact point − ball centre (W)
        depth = np.zeros(n)
        forces = np.empty((n, 3))
        ball = self.map.ball_body
        for j, row in enumerate(range(sl.start, sl.stop)):
            d2.time = buf.times[row]
            d2.qpos[:], d2.qvel[:] = buf.qpos[row], buf.qvel[row]
            d2.qacc_warmstart[:], d2.ctrl[:] = buf.warm[row], buf.ctrl[row]
            mujoco.mj_forward(m, d2)
            forces[j], _torque, contact = self.map.ball_contact(d2)
            if contact is not None:
                lever[j] = contact.pos - d2.xpos[ball]
                depth[j] = max(0.0, -float(contact.dist))
        v = states[:, S.MOM_R] / self.params.m_r + np.cross(w_r, lever)
        columns = [np.hypot(v[:, 0], v[:, 1]), np.abs(w_r[:, 2])]
        if self.variant == "imd":  # (ω_b − ω_r) · z_b, the robot joint's z rate
            z_b = quat.to_matrices(states[:, S.Q_B])[:, :, 2]
            columns.append(np.abs(np.sum((w_b - w_r) * z_b, axis=1)))
        else:
            columns.append(np.zeros(n))
        columns.append(depth)
        if self.options.form == "freebody":
            columns.append(cast("FreeBodyMap", self.map).joint_gaps(buf.qpos[sl]))  # its map
        return np.column_stack(columns), forces


class _Samples:
    """Sample buffers of a MuJoCo run: thesis states, torques, references, and the raw MuJoCo
    state (qpos, qvel, warm start, ctrl) the quality columns are evaluated from."""

    def __init__(self, n: int, nq: int, nv: int, nu: int) -> None:
        self.filled = 0
        self.times = np.empty(n)
        self.states = np.empty((n, S.STATE_SIZE))
        self.taus = np.empty((n, 3))
        self.refs = np.empty((n, 2))
        self.qpos = np.empty((n, nq))
        self.qvel = np.empty((n, nv))
        self.warm = np.empty((n, nv))
        self.ctrl = np.empty((n, nu))
