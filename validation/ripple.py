"""The roller transitions of a drive-level twin, measured (issue 25; docs/mjcf.md).

A drive-level twin (mjcf/drive.py) carries each wheel's torque to the ball through one of its
ROLLERS passive rollers at a time. As a wheel turns, the contact passes from one roller to the
next, every 360°/ROLLERS of the wheel's angle, and the wheel's effective radius, the contact's
direction and its stiffness change there: the drive's ripple. This module runs the twin on a
steady circle under id3d, records every step of one circle period after the circle has settled,
and measures:

- the ripple of each motor's torque and of each wheel's rate: what remains after the circle's
  own motion (a smoothing over TREND_S) is taken out; its RMS, its peak, and the part of it
  locked to the roller phase (the residual averaged in PHASE_BINS bins of the wheel angle
  modulo a roller's pitch), which is the roller transitions' signature; and the ripple at the
  handovers (how often they come, per wheel and second, and the mean peak within ±HANDOVER_S
  of one) against the ripple between them (its RMS);
- the slip at the roller contacts: the tangential speed of the roller's contact point relative
  to the ball's (from both bodies' point Jacobians), against the ball surface's speed there;
- the worst penetration of a roller into the ball.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.signal import savgol_filter

from ballbot.mjcf import names as N
from ballbot.mjcf.drive import ROLLERS, variant_of
from ballbot.mjcf.plant import MuJoCoOptions, MuJoCoSimulator
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.controllers import DEFAULT_GAINS, make_controller
from ballbot.model.drive import Drive
from ballbot.model.references import make_reference

#: the trend's window (s): what varies slower is the circle's own motion, the rest is ripple
TREND_S = 0.3
#: half the span around a handover (s) in which its ripple peak is taken
HANDOVER_S = 5e-3
#: bins of the roller phase (the wheel angle modulo 360°/ROLLERS) for the locked signature
PHASE_BINS = 24
#: the circle's set-up time (s): the scenarios' (validation/scenarios.py), whose gentle
#: spiral-out kugle's motors hold (a 1 s one saturates them and the robot falls at 10°)
T_SETUP_S = 10.0
#: the window starts here (s): t_setup and the scenarios' 10 s of settling, where their steady
#: window starts; the window is the next period
SETTLE_S = 20.0
#: the span of the window the report's figure shows (s)
PLOT_S = 1.0


@dataclass
class _Log:
    times: list[float] = field(default_factory=list)
    torque: list[np.ndarray] = field(default_factory=list)  # motor torques (N m)
    angle: list[np.ndarray] = field(default_factory=list)  # wheel angles (rad)
    rate: list[np.ndarray] = field(default_factory=list)  # wheel rates (rad/s)
    speed: list[float] = field(default_factory=list)  # the ball's horizontal speed (m/s)
    slip: list[float] = field(default_factory=list)  # every roller contact's slip speed (m/s)
    surface: list[float] = field(default_factory=list)  # the ball surface's speed there (m/s)
    depth: list[float] = field(default_factory=list)  # every roller contact's penetration (m)


class Probe(MuJoCoSimulator):
    """The drive-level twin's closed loop, recording after each step in [``t0``, ``t1``]: a
    scenario with ``probe="ripple"`` runs on it (validation/scenarios.py), so the roller
    transitions are measured on the very run whose steady figures the report checks."""

    def __init__(self, *args, t0: float, t1: float = math.inf, **kw) -> None:
        super().__init__(*args, **kw)
        m = self.model
        self.t0, self.t1 = t0, t1
        self.log = _Log()
        assert self.drive is not None  # the probe is of a drive-level twin
        self.wheels = [m.joint(N.WHEEL_JOINT.format(i)) for i in range(len(self.drive.contacts))]
        self.ball = m.body(N.BALL_BODY).id
        self.ball_geom = m.geom(N.BALL_GEOM).id
        prefix = N.ROLLER.split("{")[0]
        self.rollers = {g for g in range(m.ngeom) if m.geom(g).name.startswith(prefix)}
        self._jp = np.zeros((3, m.nv))
        self._jq = np.zeros((3, m.nv))
        self._v6 = np.zeros(6)

    def _step(self) -> None:
        super()._step()
        m, d = self.model, self.data
        if not self.t0 <= d.time <= self.t1 + 0.5 * m.opt.timestep:  # t1's step included
            return
        mujoco.mj_forward(m, d)  # contacts and Jacobians at the new state
        log = self.log
        log.times.append(d.time)
        log.torque.append(d.actuator_force.copy())
        log.angle.append(np.array([d.qpos[w.qposadr[0]] for w in self.wheels]))
        log.rate.append(np.array([d.qvel[w.dofadr[0]] for w in self.wheels]))
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, self.ball, self._v6, 0)
        log.speed.append(float(np.linalg.norm(self._v6[3:5])))  # the ball centre's, horizontal
        for c in d.contact[: d.ncon]:
            pair = {int(c.geom1), int(c.geom2)}
            if self.ball_geom not in pair or not pair & self.rollers:
                continue
            roller = (pair - {self.ball_geom}).pop()
            n = np.asarray(c.frame[:3])
            mujoco.mj_jac(m, d, self._jp, None, c.pos, m.geom_bodyid[roller])
            mujoco.mj_jac(m, d, self._jq, None, c.pos, self.ball)
            v_roller, v_ball = self._jp @ d.qvel, self._jq @ d.qvel
            rel = v_roller - v_ball
            log.slip.append(float(np.linalg.norm(rel - (rel @ n) * n)))
            # the ball surface's own speed at the contact, relative to the robot's frame
            log.surface.append(float(np.linalg.norm(v_ball - v_ball @ n * n)))
            log.depth.append(float(-c.dist))


def _detrend(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y`` minus its trend: a cubic Savitzky–Golay smoothing over TREND_S, many roller
    passings long at the wheels' mean rates (the circle's own motion is far slower)."""
    dt = float(np.median(np.diff(t)))
    window = 2 * (round(TREND_S / dt) // 2) + 1
    return np.asarray(y - savgol_filter(y, window, 3, mode="interp"))


def _ripple(t: np.ndarray, y: np.ndarray, angle: np.ndarray) -> dict:
    """The ripple of the signals ``y`` (samples × wheels) of wheels at ``angle`` (rad): its
    RMS and peak, its part locked to the roller phase, and how it stands at the handovers
    (the instants the contact passes to the next roller: half a pitch past a roller's centre,
    the hinge's zero being one) and between them."""
    pitch = 2.0 * math.pi / ROLLERS
    phase = np.mod(angle, pitch) / pitch  # 0 where a roller's centre touches
    res = np.column_stack([_detrend(t, y[:, i]) for i in range(y.shape[1])])
    bins = np.minimum((phase * PHASE_BINS).astype(int), PHASE_BINS - 1)
    signature = np.array([[float(np.mean(res[bins[:, i] == b, i])) if np.any(bins[:, i] == b)
                           else 0.0 for b in range(PHASE_BINS)] for i in range(y.shape[1])])  # fmt: skip
    locked = np.take_along_axis(signature.T, bins, axis=0)  # the signature at each sample
    total = float(np.sum(res**2))
    dt = float(np.median(np.diff(t)))
    half = max(1, round(HANDOVER_S / dt))
    roller = np.floor(angle / pitch + 0.5)  # the roller in contact
    peaks, between, count = [], [], 0
    for i in range(y.shape[1]):
        at = np.flatnonzero(np.diff(roller[:, i]) != 0) + 1
        count += len(at)
        near = np.zeros(len(t), dtype=bool)
        for k in at:
            lo, hi = max(0, k - half), min(len(t), k + half + 1)
            near[lo:hi] = True
            peaks.append(float(np.max(np.abs(res[lo:hi, i]))))
        between.append(res[~near, i])
    rest = np.concatenate(between) if between else np.zeros(0)
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    return {
        "rms": float(np.sqrt(np.mean(res**2))),
        "peak": float(np.max(np.abs(res))),
        "signal_rms": float(np.sqrt(np.mean(y**2))),
        "locked_peak_to_peak": float(np.max(np.ptp(signature, axis=1))),
        "locked_share": float(np.sum(locked**2)) / total if total > 0 else 0.0,
        "handover_hz": count / (y.shape[1] * span) if span > 0 else 0.0,
        "handover_peak": float(np.mean(peaks)) if peaks else 0.0,
        "between_rms": float(np.sqrt(np.mean(rest**2))) if rest.size else 0.0,
        "residual": res,
        "signature": signature,
    }


def roller_transitions(params: BallbotParams, drive: Drive, amplitude_deg: float,
                       period: float, settle: float = SETTLE_S,
                       window: float | None = None) -> dict:  # fmt: skip
    """Run the drive-level twin of ``drive`` on id3d's circle (``amplitude_deg``, ``period``)
    to ``settle`` + ``window`` (default: one period) and measure its roller transitions
    (module docstring; ``settle`` below T_SETUP_S + 10 s measures the spiral-out). The
    controller's model carries the drive, as a scenario's does (make_simulator). Returns
    JSON-ready figures under "figures" and the series of a plot under "series"."""
    variant = variant_of(drive)
    model = SpatialModel(params, variant, drive=drive)
    controller = make_controller("id3d", model, DEFAULT_GAINS["id3d"])
    reference = make_reference("circle", math.radians(amplitude_deg), period, T_SETUP_S)
    end = settle + (period if window is None else window)
    probe = Probe(params, variant, controller, reference, MuJoCoOptions(), drive=drive,
                  t0=settle, t1=end)  # fmt: skip
    traj = probe.run(end)
    return measured(probe, traj.status, traj.metadata.get("reason", ""))


def measured(probe: Probe, status: str = "ok", reason: str = "") -> dict:
    """The roller transitions a :class:`Probe` recorded (``status``/``reason``: its run's)."""
    log, drive = probe.log, probe.drive
    assert drive is not None
    if status != "ok" or len(log.times) < 2:
        return {"status": status, "reason": reason, "figures": None}
    t = np.asarray(log.times)
    angle = np.asarray(log.angle)
    driven = [i for i, c in enumerate(drive.contacts) if c.driven]  # the motors' wheels
    torque = _ripple(t, np.asarray(log.torque), angle[:, driven])
    rate = _ripple(t, np.asarray(log.rate), angle)
    speed = _ripple(t, np.asarray(log.speed)[:, None], angle[:, :1])
    mean_rate = float(np.mean(np.abs(np.asarray(log.rate))))
    slip, surface = np.asarray(log.slip), np.asarray(log.surface)
    figures = {
        "window_s": [float(t[0]), float(t[-1])],
        "steps": len(t),
        "rollers_per_wheel": ROLLERS,
        "mean_wheel_rate_radps": mean_rate,
        "roller_passing_hz": ROLLERS * mean_rate / (2.0 * math.pi),
        "torque_ripple_rms_Nm": torque["rms"],
        "torque_ripple_peak_Nm": torque["peak"],
        "torque_rms_Nm": torque["signal_rms"],
        "torque_locked_peak_to_peak_Nm": torque["locked_peak_to_peak"],
        "torque_locked_share": torque["locked_share"],
        "torque_handover_peak_Nm": torque["handover_peak"],
        "torque_between_rms_Nm": torque["between_rms"],
        "rate_ripple_rms_radps": rate["rms"],
        "rate_ripple_peak_radps": rate["peak"],
        "rate_rms_radps": rate["signal_rms"],
        "rate_locked_peak_to_peak_radps": rate["locked_peak_to_peak"],
        "rate_locked_share": rate["locked_share"],
        "handovers_per_s": rate["handover_hz"],
        "rate_handover_peak_radps": rate["handover_peak"],
        "rate_between_rms_radps": rate["between_rms"],
        "speed_ripple_rms_mps": speed["rms"],
        "speed_rms_mps": speed["signal_rms"],
        "slip_rms_mps": float(np.sqrt(np.mean(slip**2))),
        "slip_max_mps": float(np.max(slip)),
        "surface_speed_rms_mps": float(np.sqrt(np.mean(surface**2))),
        "slip_relative": float(np.sqrt(np.mean(slip**2)) / max(np.sqrt(np.mean(surface**2)), 1e-12)),
        "penetration_max_m": float(np.max(log.depth)),
    }
    # the plot's: the first PLOT_S of the window, and the signatures (JSON: a cached result)
    sel = t < t[0] + PLOT_S
    series = {"t": t[sel].tolist(), "torque_ripple": torque["residual"][sel].tolist(),
              "rate_ripple": rate["residual"][sel].tolist(),
              "torque_signature": torque["signature"].tolist(),
              "rate_signature": rate["signature"].tolist(), "driven": driven}  # fmt: skip
    return {"status": "ok", "reason": "", "figures": figures, "series": series}
