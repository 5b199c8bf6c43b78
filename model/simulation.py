"""The simulation environment of thesis §3.3 for the 3D models.

Adaptive Runge–Kutta 4(5) (``scipy.integrate.RK45``, the counterpart of MATLAB's ode45),
relative tolerance 1e-5 and maximum step 0.1 s by default; quaternions normalised inside every
evaluation (in :meth:`SpatialModel.kinematics`); every ``reset_interval`` (1 s) of simulated time
the state is reset to the closest constraint-satisfying state (:meth:`SpatialModel.project`).

The controller runs in continuous time inside the derivative, as in the thesis. A run that falls
(tilt beyond ``fall_tilt_deg``), produces non-finite values or whose solver fails ends early
with the reason recorded in ``Trajectory.metadata`` — never with an exception.

When the model is compiled (:attr:`SpatialModel.compiled`), the controller and reference are
thesis ones and the method is RK45, each reset interval runs in :mod:`ballbot.model.fast`'s C
loop, which steps exactly as ``scipy.integrate.RK45`` does; the samples are recorded there too.
Otherwise this module's Python loop around scipy runs; the two agree to round-off.
"""

from __future__ import annotations

import math
import platform
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import scipy
from scipy.integrate import DOP853, LSODA, RK23, RK45, Radau
from scipy.optimize import brentq

from . import fast
from . import quaternion as quat
from . import state as S
from .controllers import Controller, Measurement
from .references import ReferenceSample
from .spatial import RESIDUAL_NAMES, Kinematics, ModelError, SpatialModel
from .trajectory import Trajectory, attitude_series
from .version import PACKAGE_VERSION

if TYPE_CHECKING:
    import numpy.typing as npt

    from .drive import Drive
    from .params import BallbotParams



#: the effort bound of a standalone run: at most this many derivative evaluations per simulated
#: second (the stiffest thesis case, PD 500000/500, needs ~6000, 16x less; a run beyond it has a
#: collapsed step size, e.g. --kp 1e12, and would otherwise run for hours). Each reset interval
#: is one call of the compiled loop, so the bound also keeps a call short enough to answer
#: Ctrl-C between intervals.
MAX_NFEV_PER_S = 1e5


def effort_budget(t: float, t_end: float) -> int:
    """Derivative evaluations allowed over [t, t_end] (:data:`MAX_NFEV_PER_S`)."""
    return int(MAX_NFEV_PER_S * max(t_end - t, 1e-3))


def effort_reason(t: float) -> str:
    return (
        f"too much effort at t = {t:.4f} s: more than {MAX_NFEV_PER_S:g} derivative evaluations "
        "per simulated second (the step size collapsed: the gains or parameters make the system "
        "too stiff)"
    )


MAX_FALL_TILT_DEG = S.MAX_FALL_TILT_DEG  # model/state.py's (the command line reads it there)


def check_fall_tilt(fall_tilt_deg: float) -> None:
    """Refuse a fall tilt outside (0, :data:`MAX_FALL_TILT_DEG`] degrees."""
    if not (math.isfinite(fall_tilt_deg) and 0.0 < fall_tilt_deg <= MAX_FALL_TILT_DEG):
        raise ValueError(
            f"fall_tilt_deg must be in (0, {MAX_FALL_TILT_DEG:g}] degrees, got {fall_tilt_deg!r}: "
            "past 90 degrees the body would go through the floor"
        )


@dataclass(frozen=True)
class SimulationOptions:
    """Integrator and environment settings (defaults: thesis §3.3).

    Attributes:
        rtol: relative tolerance (thesis: 1e-5).
        atol: absolute tolerance (the thesis does not state it; MATLAB's default is 1e-6).
        max_step: largest integrator step (s) (thesis: 0.1).
        method: scipy integrator, ``"RK45"`` (ode45's Dormand–Prince pair) by default.
        reset_interval: simulated time between resets to the constraint manifold (s); 0 = never.
        sample_rate: output samples per second (Hz).
        fall_tilt_deg: body tilt from vertical that counts as a fall (deg).
    """

    rtol: float = 1e-5
    atol: float = 1e-8
    max_step: float = 0.1
    method: str = "RK45"
    reset_interval: float = 1.0
    sample_rate: float = 100.0
    fall_tilt_deg: float = 60.0

    def __post_init__(self) -> None:
        for name in ("rtol", "atol", "max_step", "sample_rate", "fall_tilt_deg"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"simulation option {name} must be positive, got {v!r}")
        check_fall_tilt(self.fall_tilt_deg)
        if self.method not in _METHODS:
            raise ValueError(
                f"unknown integrator {self.method!r}; choose one of {', '.join(_METHODS)}"
            )
        if not (math.isfinite(self.reset_interval) and self.reset_interval >= 0):
            raise ValueError(f"reset_interval must be >= 0, got {self.reset_interval}")


_METHODS = {"RK45": RK45, "DOP853": DOP853, "RK23": RK23, "Radau": Radau, "LSODA": LSODA}


class _Abort(Exception):
    def __init__(self, status: str, reason: str) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason


def versions() -> dict[str, str]:
    """Versions that determine a run's numbers (recorded in every trajectory)."""
    return {
        "ballbot-workbench": PACKAGE_VERSION,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    }


class StandaloneSimulator:
    """Closed-loop simulation of a :class:`SpatialModel` plant (thesis §3.3).

    >>> sim = StandaloneSimulator(model, controller, reference)
    >>> traj = sim.run(duration=60.0)
    """

    engine = "standalone"

    def __init__(
        self,
        model: SpatialModel,
        controller: Controller,
        reference: Callable[[float], ReferenceSample],
        options: SimulationOptions | None = None,
    ) -> None:
        self.model = model
        self.controller = controller
        self.reference = reference
        self.options = options or SimulationOptions()
        #: the compiled closed loop's spec, None when the Python loop runs (see module docstring);
        #: a subclass of SpatialModel may override its methods, so it runs the Python loop
        compiled = model.compiled and type(model) is SpatialModel
        #: a drive with a motor limit saturates its motors' torques (Drive.saturate; the
        #: compiled loop's motor_saturate, model/_core.c)
        drive = model.drive
        self.motor_limited = drive is not None and drive.motor_limit is not None
        self.spec = fast.sim_spec(model, controller, reference, self.options) if compiled else None

    @property
    def implementation(self) -> str:
        """``"compiled"`` or ``"python"``: which closed loop :meth:`run` uses."""
        return "python" if self.spec is None else "compiled"

    def measurement(self, x: np.ndarray, t: float, k: Kinematics | None = None) -> Measurement:
        k = self.model.kinematics(x) if k is None else k
        return Measurement(t=t, q_b=k.q_b, w_b=k.w_b, p_r=x[S.P_R].copy(), v_r=k.v_r)

    def control(
        self, t: float, x: np.ndarray, k: Kinematics | None = None
    ) -> tuple[np.ndarray, ReferenceSample]:
        ref = self.reference(t)
        tau = np.asarray(self.controller.torque(self.measurement(x, t, k), ref), dtype=float)
        if tau.shape != (3,) or not np.all(np.isfinite(tau)):
            raise _Abort("non_finite", f"controller returned {tau!r} at t = {t:.4f} s")
        if self.motor_limited:
            m = self.model
            tau = cast("Drive", m.drive).saturate(tau, m.params.r, m.n_inputs)
        return tau, ref

    def _rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(x)):
            raise _Abort("non_finite", f"non-finite state at t = {t:.4f} s")
        try:
            k = self.model.kinematics(
                x
            )  # once: the controller's measurement and the model share it
            tau, _ = self.control(t, x, k)
            dx = self.model.derivative(x, tau, k)
        except ModelError as exc:
            raise _Abort(
                "solver_failure", f"model evaluation failed at t = {t:.4f} s: {exc}"
            ) from None
        if not np.all(np.isfinite(dx)):
            raise _Abort("non_finite", f"non-finite derivative at t = {t:.4f} s")
        return dx

    def _tilt_margin(self, x: np.ndarray) -> float:
        """cos(tilt) − cos(fall tilt): negative once the body has fallen."""
        q = x[S.Q_B] / np.linalg.norm(x[S.Q_B])
        zb_z = 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2)  # body z · world z
        margin: float = zb_z - math.cos(math.radians(self.options.fall_tilt_deg))
        return margin

    def static_metadata(self) -> dict[str, Any]:
        """What is known of the run before it starts (engine, variant, parameters, …)."""
        return run_metadata(
            self.engine, self.model.variant, self.controller, self.reference, self.model.params
        )

    def run(
        self,
        duration: float,
        x0: np.ndarray | None = None,
        progress: Callable[[float, float], None] | None = None,
        on_samples: Callable[[Trajectory], None] | None = None,
    ) -> Trajectory:
        """Simulate from ``x0`` (default: upright at rest at the origin) for ``duration`` s.

        ``progress(t, duration)`` is called after every reset interval; ``on_samples(part)``
        receives each newly recorded part of the trajectory as it is produced (live viewers).
        """
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be positive, got {duration}")
        opt = self.options
        x = self.model.project(self.model.consistent_state() if x0 is None else S.check_state(x0))
        n_samples = math.floor(duration * opt.sample_rate + 1e-9) + 1
        sample_times = np.arange(n_samples) / opt.sample_rate
        states = np.empty((n_samples, S.STATE_SIZE))
        states[0] = x
        filled = 1  # samples recorded so far (sample_times[:filled])
        status, reason = "ok", ""
        t = 0.0
        segment = opt.reset_interval if opt.reset_interval > 0 else duration
        wall0 = time.perf_counter()
        n_resets = 0
        max_reset_correction = 0.0
        nfev = 0
        parts: list[Trajectory] = []
        recorded = 0  # samples already turned into trajectory parts
        static = self.static_metadata()

        def flush() -> None:
            nonlocal recorded
            if filled > recorded:
                part = self.record(sample_times[recorded:filled], states[recorded:filled], static)
                parts.append(part)
                recorded = filled
                if on_samples is not None:
                    on_samples(part)

        step_segment = self._segment_python if self.spec is None else self._segment_compiled
        live = on_samples is not None or progress is not None
        while t < duration - 1e-12 and status == "ok":
            t_end = min(t + segment, duration)
            status, reason, x_end, filled, n = step_segment(
                t, t_end, x, sample_times, states, filled
            )
            nfev += n
            if status != "ok":
                break
            t = t_end
            if opt.reset_interval > 0 and t < duration - 1e-12:
                x = self.model.project(x_end)
                max_reset_correction = max(max_reset_correction, float(np.max(np.abs(x - x_end))))
                n_resets += 1
                # a sample exactly at the reset time records the reset state
                if filled and abs(sample_times[filled - 1] - t) < 1e-12:
                    states[filled - 1] = x
            else:
                x = x_end
            if live:  # parts as they are produced; otherwise one record at the end
                flush()
            if progress is not None:
                progress(t, duration)
        flush()  # what an early end left
        wall = time.perf_counter() - wall0
        meta = {
            **static,
            "options": asdict(opt),
            "duration": float(duration),
            "status": status,
            "reason": reason,
            "t_end": float(sample_times[filled - 1]) if filled else 0.0,
            "wall_time_s": wall,
            "n_function_evaluations": int(nfev),
            "n_resets": n_resets,
            "max_reset_correction": max_reset_correction,
            "implementation": self.implementation,
            "versions": versions(),
        }
        return Trajectory.concatenate(parts, meta)

    def _segment_compiled(
        self,
        t: float,
        t_end: float,
        x: np.ndarray,
        sample_times: np.ndarray,
        states: np.ndarray,
        filled: int,
    ) -> tuple[str, str, np.ndarray, int, int]:
        """One reset interval in :mod:`ballbot.model.fast`'s C loop (as :meth:`_segment_python`)."""
        x_end = np.empty(S.STATE_SIZE)
        # self.spec is not None: run() steps by this method only on the compiled path
        code, filled, t_stop, nfev = fast.compiled.segment(
            cast("np.ndarray", self.spec),
            t,
            t_end,
            x,
            x_end,
            sample_times,
            states,
            filled,
            effort_budget(t, t_end),
        )
        if code == fast.ST_OK:
            status, reason = "ok", ""
        elif code == fast.ST_EFFORT:
            status, reason = "solver_failure", effort_reason(t_stop)
        else:
            status, reason = fast.failure(code, t_stop, self.options.fall_tilt_deg)
        return status, reason, x_end, filled, nfev

    def _segment_python(
        self,
        t: float,
        t_end: float,
        x: np.ndarray,
        sample_times: np.ndarray,
        states: np.ndarray,
        filled: int,
    ) -> tuple[str, str, np.ndarray, int, int]:
        """One reset interval [t, t_end] by scipy's solver, sampling ``states`` from its dense
        output; (status, reason, state at t_end, samples filled, function evaluations)."""
        opt = self.options
        tilt_margin = self._tilt_margin
        n_samples = len(sample_times)
        budget = effort_budget(t, t_end)
        status, reason = "ok", ""
        try:  # the constructor evaluates the derivative at t already
            solver = _METHODS[opt.method](
                self._rhs, t, x, t_end, rtol=opt.rtol, atol=opt.atol, max_step=opt.max_step
            )
        except _Abort as exc:
            return exc.status, exc.reason, x, filled, 0
        while solver.status == "running":
            t_old = solver.t
            try:
                message = solver.step()
            except _Abort as exc:
                status, reason = exc.status, exc.reason
                break
            if solver.status == "failed":
                status = "solver_failure"
                reason = f"integrator failed at t = {t_old:.4f} s: {message}"
                break
            dense = solver.dense_output()
            t_new = solver.t
            if tilt_margin(solver.y) < 0.0:  # fell during this step: locate the crossing
                t_new = brentq(lambda s, d=dense: tilt_margin(d(s)), t_old, solver.t, xtol=1e-9)
                status = "fell"
                reason = f"body tilt exceeded {opt.fall_tilt_deg:g} deg at t = {t_new:.3f} s"
            while filled < n_samples and sample_times[filled] <= t_new + 1e-12:
                states[filled] = dense(sample_times[filled])
                filled += 1
            if status != "ok":
                break
            if solver.status == "running" and solver.nfev > budget:
                status, reason = "solver_failure", effort_reason(t_new)
                break
        return status, reason, solver.y, filled, solver.nfev

    def record(self, times: np.ndarray, states: np.ndarray, metadata: dict[str, Any]) -> Trajectory:
        """Build the :class:`Trajectory` of sampled states (controller re-evaluated per sample)."""
        if self.spec is not None:
            return self._record_compiled(times, states, metadata)
        m = self.model
        n = len(times)
        out = {name: np.empty((n, w)) for name, w in RECORD_COLUMNS}
        for i, (t, x) in enumerate(zip(times, states, strict=True)):
            k = m.kinematics(x)
            try:
                tau, ref = self.control(float(t), x, k)
                F_r = m.solve(x, tau, k).F_r
            except (_Abort, ModelError):
                tau, ref = np.full(3, np.nan), self.reference(float(t))
                F_r = np.full(3, np.nan)
            out["q_b"][i] = k.q_b
            out["w_b"][i] = k.w_b
            out["p_b"][i] = x[S.P_B]
            out["p_r"][i] = x[S.P_R]
            out["v_r"][i] = k.v_r
            out["q_r"][i] = k.q_r
            out["w_r"][i] = k.w_r
            out["tau_b"][i] = tau
            out["contact_force"][i] = F_r
            out["reference"][i] = ref.theta
            out["residuals"][i] = list(m.residuals(x, k).as_dict().values())
            out["energy"][i] = m.energy(x, k)
        return _trajectory(times, out, metadata)

    def _record_compiled(
        self, times: np.ndarray, states: np.ndarray, metadata: dict[str, Any]
    ) -> Trajectory:
        """:meth:`record` by the compiled path (the same columns, computed in C)."""
        times = np.ascontiguousarray(times, dtype=float)
        table = np.empty((len(times), fast.REC_COLS))
        # self.spec is not None: record() calls this method only on the compiled path
        fast.compiled.record(
            cast("np.ndarray", self.spec), times, np.ascontiguousarray(states, dtype=float), table
        )
        out, col = {}, 0
        for name, width in RECORD_COLUMNS:
            out[name] = table[:, col : col + width].copy()
            col += width
        return _trajectory(times.copy(), out, metadata)


#: the per-sample columns a standalone record computes, in the compiled record's order
RECORD_COLUMNS = (
    ("q_b", 4),
    ("w_b", 3),
    ("p_b", 3),
    ("p_r", 3),
    ("v_r", 3),
    ("q_r", 4),
    ("w_r", 3),
    ("tau_b", 3),
    ("contact_force", 3),
    ("reference", 2),
    ("residuals", len(RESIDUAL_NAMES)),
    ("energy", 1),
)
assert sum(w for _, w in RECORD_COLUMNS) == fast.REC_COLS


def _trajectory(
    times: np.ndarray, out: dict[str, np.ndarray], metadata: dict[str, Any]
) -> Trajectory:
    """The :class:`Trajectory` of recorded columns ``out`` (:data:`RECORD_COLUMNS`)."""
    theta, psi, psi_dot = attitude_series(out["q_b"], out["w_b"])
    return Trajectory(
        times=times,
        **{**out, "energy": out["energy"][:, 0]},
        attitude=theta,
        yaw=psi,
        yaw_rate=psi_dot,
        residual_names=RESIDUAL_NAMES,
        metadata=dict(metadata),
    )


def run_metadata(
    engine: str, variant: str, controller: Controller, reference: object, params: BallbotParams
) -> dict[str, Any]:
    """The metadata every engine records before a run starts."""
    return {
        "engine": engine,
        "variant": variant,
        "controller": controller.describe(),
        "reference": _describe_reference(reference),
        "parameters": params.to_dict(),
    }


def _describe_reference(reference: object) -> dict[str, Any]:
    d = {"name": getattr(reference, "name", type(reference).__name__)}
    for key in ("amplitude", "period", "t_setup", "heading"):
        if hasattr(reference, key):
            d[key] = float(getattr(reference, key))
    return d


def initial_state(
    model: SpatialModel, tilt: npt.ArrayLike = (0.0, 0.0), impulse: npt.ArrayLike = (0.0, 0.0)
) -> np.ndarray:
    """Rest at the origin, tilted by the swing angles ``tilt`` (rad, docs/design.md §4), then struck at
    the body's COM by the horizontal ``impulse`` (N s).

    The blow adds the impulse to the body's momentum, and the constraints answer with their own
    impulses: the state after it is the kinetic-energy-metric projection of that state onto the
    constraints (:meth:`SpatialModel.project`), which is what an impulse on a constrained system
    gives (Gauss's principle: the smallest change of the velocities in that metric). Both
    engines start from this state (the MuJoCo twin through its state map).
    """
    tilt = S.real_vector(tilt, "tilt", 2)
    impulse = S.real_vector(impulse, "impulse", 2)
    x = model.consistent_state(q_b=quat.from_swing_twist(tilt, 0.0))
    x[S.MOM_B][:2] += impulse
    return model.project(x)


def starting_state(
    model: SpatialModel, tilt_deg: float = 0.0, push_ns: float = 0.0
) -> np.ndarray | None:
    """The start of a run tilted by ``tilt_deg`` about world x and pushed by ``push_ns`` along
    world x (:func:`initial_state`), or None for upright rest at the origin, which each engine
    takes as its own (the MJCF twin: its ``home`` keyframe)."""
    if not (tilt_deg or push_ns):
        return None
    return initial_state(model, (math.radians(tilt_deg), 0.0), (push_ns, 0.0))


def simulate(
    model: SpatialModel,
    controller: Controller,
    reference: Callable[[float], ReferenceSample],
    duration: float,
    x0: np.ndarray | None = None,
    options: SimulationOptions | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> Trajectory:
    """Convenience wrapper: ``StandaloneSimulator(model, controller, reference, options).run(...)``."""
    return StandaloneSimulator(model, controller, reference, options).run(duration, x0, progress)


__all__ = [
    "SimulationOptions",
    "StandaloneSimulator",
    "initial_state",
    "simulate",
    "starting_state",
    "versions",
]
