"""Steady-state measures of a trajectory (thesis §4.3, §4.3.5): speed, radius, yaw rate, error.

The steady window consists of whole reference periods that end at the last sample and start no
earlier than ``t_setup + settle`` (after the spiral-out and its transient). For references
without a period the window is simply [t_setup + settle, end].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .trajectory import Trajectory


@dataclass(frozen=True)
class SteadyWindow:
    t_start: float
    t_end: float
    periods: int | None  # whole periods in the window (None: reference has no period)


@dataclass(frozen=True)
class SteadyMetrics:
    """Steady-state figures of a run.

    Attributes:
        speed_mps: mean horizontal ball speed (m/s).
        radius_m: mean radius of curvature of the ball path, |v|³ / |v × a| averaged over the
            window (thesis §4.3.5 footnote: "averaged steady state radius of curvature").
        radius_fit_m: radius of the least-squares circle through the ball path (m).
        yaw_rate_radps: mean body yaw rate, (ψ(t_end) − ψ(t_start)) / (t_end − t_start) (rad/s).
        attitude_error_rms_deg, attitude_error_max_deg: |θ_ref − θ| over the window (deg).
    """

    speed_mps: float
    radius_m: float
    radius_fit_m: float
    yaw_rate_radps: float
    attitude_error_rms_deg: float
    attitude_error_max_deg: float
    window: SteadyWindow

    def as_dict(self) -> dict:
        return asdict(self)


def steady_window(
    traj: Trajectory, period: float | None, t_setup: float, settle: float
) -> SteadyWindow:
    """The steady window of a completed run; raises ``ValueError`` when the run is too short."""
    t_end = float(traj.times[-1])
    earliest = t_setup + settle
    if period is None:
        if t_end <= earliest:
            raise ValueError(
                f"run ends at {t_end:g} s, before the steady window starts ({earliest:g} s)"
            )
        return SteadyWindow(earliest, t_end, None)
    n = math.floor((t_end - earliest) / period + 1e-9)
    if n < 1:
        raise ValueError(
            f"no whole period of {period:g} s fits between t_setup + settle = {earliest:g} s "
            f"and the end of the run at {t_end:g} s; lengthen --duration"
        )
    return SteadyWindow(t_end - n * period, t_end, n)


def circle_fit(xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares (Kåsa) circle through points (N, 2): (centre (2,), radius)."""
    A = np.column_stack([2 * xy[:, 0], 2 * xy[:, 1], np.ones(len(xy))])
    b = (xy**2).sum(axis=1)
    (cx, cy, c), *_ = np.linalg.lstsq(A, b, rcond=None)
    return np.array([cx, cy]), float(np.sqrt(max(c + cx * cx + cy * cy, 0.0)))


def steady_metrics(
    traj: Trajectory, period: float | None, t_setup: float, settle: float = 10.0
) -> SteadyMetrics:
    """Steady-state figures over the window of :func:`steady_window`."""
    win = steady_window(traj, period, t_setup, settle)
    t = traj.times
    sel = t >= win.t_start - 1e-9
    v = traj.v_r[:, :2]
    acc = np.gradient(v, t, axis=0)
    vs, acs = v[sel], acc[sel]
    speed = np.linalg.norm(vs, axis=1)
    cross = np.abs(vs[:, 0] * acs[:, 1] - vs[:, 1] * acs[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature_radius = speed**3 / cross
    finite = np.isfinite(curvature_radius)
    radius = float(np.mean(curvature_radius[finite])) if finite.any() else math.inf
    _, radius_fit = circle_fit(traj.p_r[sel, :2])
    ts = t[sel]
    yaw_rate = float((traj.yaw[sel][-1] - traj.yaw[sel][0]) / (ts[-1] - ts[0]))
    err = np.degrees(np.linalg.norm(traj.attitude_error[sel], axis=1))
    return SteadyMetrics(
        speed_mps=float(speed.mean()),
        radius_m=radius,
        radius_fit_m=radius_fit,
        yaw_rate_radps=yaw_rate,
        attitude_error_rms_deg=float(np.sqrt(np.mean(err**2))),
        attitude_error_max_deg=float(err.max()),
        window=win,
    )


def steady_metrics_for(
    traj: Trajectory, reference: str, period: float, t_setup: float, settle: float = 10.0
) -> SteadyMetrics:
    """:func:`steady_metrics` with the window rule of each reference kind: a circle uses whole
    periods after its spiral-out; a line's steady state starts after its manoeuvre (one
    period); holding upright starts at once."""
    if reference == "circle":
        return steady_metrics(traj, period, t_setup, settle)
    start = period if reference == "line" else 0.0
    return steady_metrics(traj, None, start, settle)
