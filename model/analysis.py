"""Steady-state measures of a trajectory (thesis §4.3, §4.3.5): speed, radius, yaw rate, error.

The steady window consists of whole reference periods that end at the last sample and start no
earlier than ``t_setup + settle`` (after the spiral-out and its transient). For references
without a period the window is simply [t_setup + settle, end].

A circle run's window is also *tested* for being steady (:func:`steadiness`): the least-squares
circle through the path must agree with the mean radius of curvature, and the speed and yaw
rate must not drift between periods. A run that fails the test is "not steady": its steady
figures are still computed, but the validation harness does not compare them across engines.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass
from typing import Any, cast

import numpy as np

from .trajectory import Trajectory

# The steadiness test (thesis §4.3: "steady state" = the ball on a closed circle at constant
# speed). Thresholds, measured on the default report's 141 circle runs (both engines, every
# form): a steady run's fitted and mean radius agree within 2.5 % (worst: the IMD at A = 1°,
# T = 15 s, whose two-period window still holds a decaying transient; 0.1 % is typical), its
# per-period speeds within 1.0 % and its per-period yaw rates within 0.8 % of the mean. Runs that
# are not steady miss by far more: a drifting circle (D_v = 0: its centre moves 0.94 m per
# period) has fitted 2.46 m against mean 1.69 m (46 %); the IMD under 2.5D ID at A = 15°
# (standalone) 63 %, with speed drifting 3.7 % and yaw rate 4 % between periods. The thresholds
# sit at twice the worst steady run.
STEADY_RADIUS_FIT = 0.05  # |R_fit − R_mean| / R_mean
STEADY_SPEED_DRIFT = 0.02  # (max − min) / mean of the per-period mean speeds
STEADY_YAW_DRIFT = 0.02  # (max − min) of the per-period yaw rates / |mean yaw rate| ...
STEADY_YAW_FLOOR = 1e-3  # ... or this absolute floor (rad/s) for a body that does not yaw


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
        steady: the verdict of :func:`steadiness` (None: not tested, the reference has no
            period); not_steady_reason says why a run is not steady ("" when it is).
        radius_fit_relative, speed_drift_relative, yaw_rate_drift_radps: the tested figures.
    """

    speed_mps: float
    radius_m: float
    radius_fit_m: float
    yaw_rate_radps: float
    attitude_error_rms_deg: float
    attitude_error_max_deg: float
    window: SteadyWindow
    steady: bool | None = None
    not_steady_reason: str = ""
    radius_fit_relative: float | None = None
    speed_drift_relative: float | None = None
    yaw_rate_drift_radps: float | None = None

    def as_dict(self) -> dict[str, Any]:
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
    test = steadiness(traj, win, radius, radius_fit) if win.periods else {}
    return SteadyMetrics(
        speed_mps=float(speed.mean()),
        radius_m=radius,
        radius_fit_m=radius_fit,
        yaw_rate_radps=yaw_rate,
        attitude_error_rms_deg=float(np.sqrt(np.mean(err**2))),
        attitude_error_max_deg=float(err.max()),
        window=win,
        **test,
    )


def steadiness(
    traj: Trajectory, win: SteadyWindow, radius: float, radius_fit: float
) -> dict[str, Any]:
    """Is the periodic window steady? The fitted against the mean radius, and the per-period
    mean speed and yaw rate (a one-period window is split in halves), against the thresholds
    ``STEADY_*`` of this module. Returns the :class:`SteadyMetrics` fields of the test."""
    t = traj.times
    # win.periods is an int: steady_metrics tests only a periodic window
    edges = np.linspace(win.t_start, win.t_end, max(cast(int, win.periods), 2) + 1)
    speed = np.linalg.norm(traj.v_r[:, :2], axis=1)
    speeds, yaw_rates = [], []
    for a, b in itertools.pairwise(edges):
        sel = (t >= a - 1e-9) & (t <= b + 1e-9)
        ts, ys = t[sel], traj.yaw[sel]
        speeds.append(float(speed[sel].mean()))
        yaw_rates.append(float((ys[-1] - ys[0]) / (ts[-1] - ts[0])))
    mean_speed = float(np.mean(speeds))
    fit = abs(radius_fit - radius) / radius if math.isfinite(radius) and radius > 0 else math.inf
    speed_drift = (max(speeds) - min(speeds)) / mean_speed if mean_speed > 0 else math.inf
    yaw_drift = max(yaw_rates) - min(yaw_rates)
    yaw_allowed = max(STEADY_YAW_DRIFT * abs(float(np.mean(yaw_rates))), STEADY_YAW_FLOOR)
    reasons = []
    if not fit <= STEADY_RADIUS_FIT:
        reasons.append(
            f"the fitted circle's radius {radius_fit:.3g} m differs from the mean radius of "
            f"curvature {radius:.3g} m by {fit:.1%} (> {STEADY_RADIUS_FIT:.0%}): the path is not "
            "a closed circle"
        )
    if not speed_drift <= STEADY_SPEED_DRIFT:
        reasons.append(
            f"the speed varies by {speed_drift:.1%} between periods (> {STEADY_SPEED_DRIFT:.0%})"
        )
    if not yaw_drift <= yaw_allowed:
        reasons.append(
            f"the yaw rate varies by {yaw_drift:.3g} rad/s between periods (> {yaw_allowed:.3g})"
        )
    return {
        "steady": not reasons,
        "not_steady_reason": "; ".join(reasons),
        "radius_fit_relative": fit,
        "speed_drift_relative": speed_drift,
        "yaw_rate_drift_radps": yaw_drift,
    }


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
