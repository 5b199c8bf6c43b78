"""Matplotlib figures of one run (PNG, headless).

Each function takes a :class:`~ballbot.model.trajectory.Trajectory` and returns a Figure; the
caller saves it. Titles carry the variant and controller so a figure read on its own is clear.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from ballbot.model.trajectory import Trajectory


def _title(traj: Trajectory, what: str) -> str:
    meta = traj.metadata
    ctrl = meta.get("controller", {})
    ref = meta.get("reference", {})
    bits = [meta.get("engine", "?"), meta.get("variant", "?"), ctrl.get("name", "?")]
    if "amplitude" in ref:
        bits.append(f"A={np.degrees(ref['amplitude']):.4g}°")
    if "period" in ref:
        bits.append(f"T={ref['period']:.4g} s")
    return f"{what} — " + ", ".join(bits)


def _mark_window(ax, window: dict | None) -> None:
    if window:
        ax.axvspan(window["t_start"], window["t_end"], color="0.9", zorder=0, label="steady window")


def attitude(traj: Trajectory, window: dict | None = None):
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for i, (ax, label) in enumerate(zip(axes, ("θ_x", "θ_y"), strict=True)):
        _mark_window(ax, window)
        ax.plot(
            traj.times, np.degrees(traj.reference[:, i]), "k--", lw=1, label=f"{label} reference"
        )
        ax.plot(traj.times, np.degrees(traj.attitude[:, i]), lw=1.2, label=label)
        ax.set_ylabel(f"{label} (deg)")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=8, ncol=3, framealpha=0.8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(_title(traj, "Body attitude vs reference"))
    fig.tight_layout()
    return fig


def attitude_error(traj: Trajectory, window: dict | None = None):
    fig, ax = plt.subplots(figsize=(9, 4))
    _mark_window(ax, window)
    err = np.degrees(traj.attitude_error)
    ax.plot(traj.times, err[:, 0], lw=1, label="e_x")
    ax.plot(traj.times, err[:, 1], lw=1, label="e_y")
    ax.plot(traj.times, np.linalg.norm(err, axis=1), "k", lw=1.2, label="|e|")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("attitude error θ_ref − θ (deg)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(_title(traj, "Attitude tracking error"))
    fig.tight_layout()
    return fig


def ball_path(traj: Trajectory, window: dict | None = None):
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    xy = traj.p_r[:, :2]
    ax.plot(xy[:, 0], xy[:, 1], lw=1, label="ball centre")
    if window:
        sel = traj.times >= window["t_start"] - 1e-9
        ax.plot(xy[sel, 0], xy[sel, 1], lw=1.5, label="steady window")
    ax.plot(xy[0, 0], xy[0, 1], "go", label="start")
    ax.plot(xy[-1, 0], xy[-1, 1], "rs", label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(_title(traj, "Ball path in W"), fontsize=9)
    fig.tight_layout()
    return fig


def yaw_rate(traj: Trajectory, window: dict | None = None):
    fig, ax = plt.subplots(figsize=(9, 4))
    _mark_window(ax, window)
    ax.plot(traj.times, traj.yaw_rate, lw=1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("body yaw rate ψ̇ (rad/s)")
    ax.grid(alpha=0.3)
    ax.set_title(_title(traj, "Body yaw rate"))
    fig.tight_layout()
    return fig


FIGURES = {
    "attitude.png": attitude,
    "attitude_error.png": attitude_error,
    "ball_path.png": ball_path,
    "yaw_rate.png": yaw_rate,
}


def save(fig, path) -> None:
    fig.savefig(path, dpi=110)
    plt.close(fig)
