"""Log trajectories to Rerun (rerun-sdk 0.41), columnar, with a default blueprint (docs/design.md §7).

Everything temporal goes through ``RecordingStream.send_columns`` on one ``sim_time`` duration
timeline (integer nanoseconds: ``TimeColumn(duration=float seconds)`` truncates, e.g. 0.29 s →
289 999 999 ns). Quaternions are converted to Rerun's ``xyzw`` here and nowhere else.

Entity layout under a run's ``prefix``::

    /{prefix}/world                 RIGHT_HAND_Z_UP (static)
    /{prefix}/world/ground          floor grid (static; not for ghosts)
    /{prefix}/world/ball            Transform3D(p_r, q_r) per sample
    /{prefix}/world/ball/shape_*    the ball's visual shapes, great-circle markers (static)
    /{prefix}/world/body            Transform3D(p_b, q_b) per sample, body axes (static)
    /{prefix}/world/body/shape_*    the body's visual shapes (static)
    /{prefix}/world/body/torque     input torque τ_b as an arrow in B
    /{prefix}/world/contact_force   ground reaction on the ball at the contact point
    /{prefix}/world/reference       reference tilt: body z as the reference asks, from the ball
    /{prefix}/world/trail           the last 5 s of the ball's path
    /{prefix}/world/path            the whole path (static, written when the run is complete)
    /{prefix}/plots/<name>          time series (see PLOTS)
    /{prefix}/metadata              the trajectory's metadata as JSON (static)
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ballbot.model import quaternion as quat
from ballbot.model.fileio import atomic_target
from ballbot.model.trajectory import Trajectory

from .geometry import Shape, geometry_of, great_circles

TIMELINE = "sim_time"
APPLICATION_ID = "ballbot_workbench"
FORCE_SCALE = 1.0 / 1000.0  # m of arrow per N (the 530 N weight → 0.53 m)
TORQUE_SCALE = 1.0 / 20.0  # m of arrow per N m
GHOST_ALPHA = 0.3


def _deg(a):
    return np.degrees(a)


# The constraint residuals / quality columns by unit: one view each, every value as |·| (a
# residual's size is what matters)
RESIDUAL_UNITS = {
    "position (m)": ("joint_position", "ground_height", "penetration", "joint_gap"),
    "velocity (m/s)": ("joint_velocity", "rolling", "slip_speed"),
    "rate (rad/s)": ("ball_yaw_rate", "imd_rate"),
    "|quaternion| − 1": ("quaternion_norm",),
}


class _Residuals(tuple):
    """The residual columns of one unit; a run's view shows those the run has."""


def series_labels(labels, residual_names) -> list[str]:
    """The series a run has in a plot of :data:`PLOTS` (its residual views show only the
    run's own residual columns)."""
    if isinstance(labels, _Residuals):
        return [n for n in labels if n in residual_names]
    return list(labels)


def _abs_residuals(t, labels):
    return np.abs(np.column_stack([t.residual(n) for n in labels]))


# name -> (view title, series labels, (trajectory, labels) -> values (N, k)); the labels spell
# out what a view shows, since the views hide their legends (hover a line for its name)
PLOTS = {
    "attitude": (
        "attitude θ_x, θ_y (deg)",
        ["θ_x", "θ_y", "θ_x reference", "θ_y reference"],
        lambda t, _: np.column_stack([_deg(t.attitude), _deg(t.reference)]),
    ),
    "attitude_error": (
        "attitude error |θ_ref − θ| (deg)",
        ["|θ_ref − θ|"],
        lambda t, _: _deg(np.linalg.norm(t.attitude_error, axis=1))[:, None],
    ),
    # ψ continuous (unwrapped) across the whole run, as in trajectory.npz: RunLogger.append
    # carries the 2π turns over from one part to the next
    "yaw": ("yaw ψ, unwrapped (rad)", ["yaw (unwrapped)"], lambda t, _: t.yaw[:, None]),
    "yaw_rate": ("yaw rate (rad/s)", ["yaw rate"], lambda t, _: t.yaw_rate[:, None]),
    "torque": ("input torque τ_x, τ_y, τ_z (N m)", ["τ_x", "τ_y", "τ_z"], lambda t, _: t.tau_b),
    "ball_speed": (
        "ball speed |v| (m/s)",
        ["|v|"],
        lambda t, _: np.linalg.norm(t.v_r[:, :2], axis=1)[:, None],
    ),
    "contact_force_xy": (
        "ground reaction F_x, F_y (N)",
        ["F_x", "F_y"],
        lambda t, _: t.contact_force[:, :2],
    ),
    "contact_force_z": ("ground reaction F_z (N)", ["F_z"], lambda t, _: t.contact_force[:, 2:3]),
    **{
        f"residuals_{i}": (f"residuals: {unit}", _Residuals(names), _abs_residuals)
        for i, (unit, names) in enumerate(RESIDUAL_UNITS.items())
    },
    "energy": ("total energy (J)", ["E"], lambda t, _: t.energy[:, None]),
}
#: one colour per engine or form (the report's colours, validation/figures.py); another run
#: takes the default
ENGINE_COLORS = {
    "standalone": (31, 119, 180),
    "mujoco": (214, 39, 40),
    "mujoco-freebody": (44, 160, 44),
    "mujoco-frictionloss": (255, 127, 14),
    "mjx": (148, 103, 189),
}
DEFAULT_COLOR = (31, 119, 180)
REFERENCE_COLOR = (120, 120, 120)


def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """Scalar-first (docs/design.md §2) → Rerun's scalar-last."""
    return np.asarray(q)[..., [1, 2, 3, 0]]


def time_column(times: np.ndarray) -> rr.TimeColumn:
    ns = np.round(np.asarray(times, dtype=np.float64) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


def _color(rgba, ghost: bool) -> list[int]:
    c = np.clip(np.asarray(rgba, dtype=float), 0.0, 1.0)
    if ghost:
        c = np.array([*(0.5 * c[:3] + 0.25), GHOST_ALPHA])
    return [round(255 * v) for v in c]


def _log_shape(rec, path: str, shape: Shape, ghost: bool) -> None:
    color = [_color(shape.rgba, ghost)]
    q = [wxyz_to_xyzw(np.array(shape.quat))]
    centre = np.array(shape.pos)
    arch: rr.Ellipsoids3D | rr.Boxes3D | rr.Cylinders3D | rr.Capsules3D
    if shape.type in ("sphere", "ellipsoid"):
        half = [shape.size[0]] * 3 if shape.type == "sphere" else list(shape.size)
        arch = rr.Ellipsoids3D(
            half_sizes=[half], centers=[centre], quaternions=q, colors=color, fill_mode="Solid"
        )
    elif shape.type == "box":
        arch = rr.Boxes3D(
            half_sizes=[list(shape.size)],
            centers=[centre],
            quaternions=q,
            colors=color,
            fill_mode="Solid",
        )
    elif shape.type == "cylinder":
        arch = rr.Cylinders3D(
            lengths=[2 * shape.size[1]],
            radii=[shape.size[0]],
            centers=[centre],
            quaternions=q,
            colors=color,
            fill_mode="Solid",
        )
    else:  # capsule: Rerun's runs from its translation along +z for `length`
        R = quat.to_matrix(np.array(shape.quat))
        start = centre - R @ np.array([0.0, 0.0, shape.size[1]])
        arch = rr.Capsules3D(
            lengths=[2 * shape.size[1]],
            radii=[shape.size[0]],
            translations=[start],
            quaternions=q,
            colors=color,
        )
    rec.log(path, arch, static=True)


class RunLogger:
    """Logs one run under ``prefix``: the static scene once, then trajectory parts as they come.

    Use :meth:`append` with consecutive parts (a live plant's chunks) or once with a whole
    trajectory; :meth:`finish` adds what needs the complete run (the whole path).
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        prefix: str = "ballbot",
        label: str | None = None,
        ghost: bool = False,
    ) -> None:
        self.rec = rec
        self.prefix = prefix.strip("/")
        self.label = label
        self.ghost = ghost
        self._static_done = False
        self._last_ground: np.ndarray | None = None
        self._radius = 0.106
        self._lever = 0.69
        self._last_yaw: float | None = None  # of the previous part: ψ continues from it

    def _path(self, *parts: str) -> str:
        return "/".join([self.prefix, *parts])

    def _series_style(self, labels: list[str]) -> tuple[list[list[int]], list[float]]:
        """One colour per engine (shades of it for a view's several series, grey for a
        reference); the ghost run light and thin."""
        base = np.array(ENGINE_COLORS.get(self.prefix, DEFAULT_COLOR), dtype=float)
        own = [lab for lab in labels if "reference" not in lab]
        colors, widths = [], []
        k = 0
        for lab in labels:
            if "reference" in lab:
                c = np.array(REFERENCE_COLOR, dtype=float)
            else:  # darkest first, lighter for the next series of the same view
                c = base + (255 - base) * (0.45 * k / max(len(own) - 1, 1))
                k += 1
            if self.ghost:
                c = 0.45 * c + 0.55 * 200
            colors.append([round(v) for v in c] + [255])
            widths.append(1.0 if self.ghost else 2.0)
        return colors, widths

    def _names(self, names: list[str]) -> list[str]:
        return [f"{self.label}: {n}" for n in names] if self.label else list(names)

    def log_static(self, metadata: dict, residual_names: tuple[str, ...]) -> None:
        rec, w = self.rec, self._path("world")
        params = metadata.get("parameters", {})
        self._radius = float(params.get("r", self._radius))
        self._lever = float(params.get("l", self._lever))
        rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log(w, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if not self.ghost:
            ext = 4.0
            ticks = np.arange(-ext, ext + 1e-9, 0.5)
            grid = [np.array([[x, -ext, 0.0], [x, ext, 0.0]]) for x in ticks]
            grid += [np.array([[-ext, y, 0.0], [ext, y, 0.0]]) for y in ticks]
            rec.log(
                f"{w}/ground",
                rr.LineStrips3D(grid, colors=[[90, 90, 90]], radii=0.002),
                static=True,
            )
        counts = {"ball": 0, "robot": 0}
        for shape in geometry_of(metadata):
            entity = "ball" if shape.body == "ball" else "body"
            _log_shape(rec, f"{w}/{entity}/shape_{counts[shape.body]}", shape, self.ghost)
            counts[shape.body] += 1
        markers = [[230, 40, 40], [40, 200, 40], [40, 40, 230]]
        rec.log(
            f"{w}/ball/markers",
            rr.LineStrips3D(
                great_circles(1.02 * self._radius),
                colors=[_color(np.array(c) / 255, self.ghost) for c in markers],
                radii=0.004,
            ),
            static=True,
        )
        rec.log(f"{w}/body/axes", rr.TransformAxes3D(0.35), static=True)
        arrows = (
            ("body/torque", [200, 0, 200]),
            ("contact_force", [250, 180, 0]),
            ("reference", [30, 180, 30]),
        )
        for entity, c in arrows:
            rec.log(
                f"{w}/{entity}",
                rr.Arrows3D.from_fields(
                    colors=[_color(np.array(c) / 255, self.ghost)], radii=0.008
                ),
                static=True,
            )
        # the ball's path on the ground, one segment per sample, shown up to the time cursor
        # (the blueprint gives this entity an "everything until now" time range)
        rec.log(
            f"{w}/path",
            rr.LineStrips3D.from_fields(
                colors=[_color([0.4, 0.4, 0.9, 1.0], self.ghost)], radii=0.004
            ),
            static=True,
        )
        for name, (_title, spec, _fn) in PLOTS.items():
            labels = series_labels(spec, residual_names)
            if not labels:
                continue
            colors, widths = self._series_style(labels)
            rec.log(
                self._path("plots", name),
                rr.SeriesLines(names=self._names(labels), colors=colors, widths=widths),
                static=True,
            )
        rec.log(
            self._path("metadata"),
            rr.TextDocument(json.dumps(metadata, indent=1, default=str)),
            static=True,
        )
        self._static_done = True

    def append(self, traj: Trajectory) -> None:
        """Log the samples of ``traj`` (consecutive to what was appended before). Values beyond
        float32 (a diverged run's) become ±inf in Rerun's columns, without numpy's warning."""
        with np.errstate(over="ignore", invalid="ignore"):
            self._append(traj)

    def _append(self, traj: Trajectory) -> None:
        if not self._static_done:
            self.log_static(traj.metadata, traj.residual_names)
        n = len(traj)
        if n == 0:
            return
        # each part's ψ is unwrapped on its own (it starts in (−π, π]): shift it by whole turns
        # to continue the previous part (consecutive samples differ by far less than π)
        if self._last_yaw is not None:
            turns = np.round((self._last_yaw - traj.yaw[0]) / (2 * np.pi))
            if turns:
                traj = dataclasses.replace(traj, yaw=traj.yaw + 2 * np.pi * turns)
        self._last_yaw = float(traj.yaw[-1])
        rec, w, tc = self.rec, self._path("world"), time_column(traj.times)
        rec.send_columns(
            f"{w}/ball",
            indexes=[tc],
            columns=rr.Transform3D.columns(translation=traj.p_r, quaternion=wxyz_to_xyzw(traj.q_r)),
        )
        rec.send_columns(
            f"{w}/body",
            indexes=[tc],
            columns=rr.Transform3D.columns(translation=traj.p_b, quaternion=wxyz_to_xyzw(traj.q_b)),
        )
        rec.send_columns(
            f"{w}/body/torque",
            indexes=[tc],
            columns=rr.Arrows3D.columns(
                origins=np.zeros((n, 3)), vectors=np.nan_to_num(traj.tau_b) * TORQUE_SCALE
            ),
        )
        contact = traj.p_r - np.array([0.0, 0.0, self._radius])
        rec.send_columns(
            f"{w}/contact_force",
            indexes=[tc],
            columns=rr.Arrows3D.columns(
                origins=contact, vectors=np.nan_to_num(traj.contact_force) * FORCE_SCALE
            ),
        )
        z_ref = np.array(
            [quat.to_matrix(quat.from_swing_twist(th, 0.0))[:, 2] for th in traj.reference]
        )
        rec.send_columns(
            f"{w}/reference",
            indexes=[tc],
            columns=rr.Arrows3D.columns(origins=traj.p_r, vectors=self._lever * z_ref),
        )
        self._append_path(traj.times, contact)
        for name, (_title, spec, fn) in PLOTS.items():
            labels = series_labels(spec, traj.residual_names)
            if not labels:
                continue
            values = np.asarray(fn(traj, labels), dtype=np.float64).reshape(n, -1)
            rec.send_columns(
                self._path("plots", name),
                indexes=[tc],
                columns=rr.Scalars.columns(scalars=values.ravel()).partition(
                    np.full(n, values.shape[1])
                ),
            )

    def _append_path(self, times: np.ndarray, points: np.ndarray) -> None:
        ground = points.copy()
        ground[:, 2] = 0.0
        previous = ground[:1] if self._last_ground is None else self._last_ground[None, :]
        starts = np.vstack([previous, ground[:-1]])
        self._last_ground = ground[-1].copy()
        self.rec.send_columns(
            self._path("world", "path"),
            indexes=[time_column(times)],
            columns=rr.LineStrips3D.columns(strips=np.stack([starts, ground], axis=1)),
        )

    def finish(self, traj: Trajectory) -> None:
        """The run's final metadata (status, reason, end time) in its text view."""
        self.rec.log(
            self._path("metadata"),
            rr.TextDocument(json.dumps(traj.metadata, indent=1, default=str)),
            static=True,
        )


def log_trajectory(
    traj: Trajectory,
    rec: rr.RecordingStream,
    prefix: str = "ballbot",
    label: str | None = None,
    ghost: bool = False,
) -> None:
    """Log a whole trajectory to ``rec`` under ``prefix`` (Python API for other projects)."""
    logger = RunLogger(rec, prefix, label, ghost)
    logger.append(traj)
    logger.finish(traj)


def default_blueprint(prefixes: list[str] | tuple[str, ...] = ("ballbot",)) -> rrb.Blueprint:
    """The 3D scene, following the robot, next to a grid of time-series views that overlay all
    runs (legends hidden: one colour per engine, hover a line for its name) and a text view
    per run with its metadata (variant, engine, gains, parameters, versions)."""
    prefixes = [p.strip("/") for p in prefixes]
    until_now = rrb.VisibleTimeRanges(
        rrb.VisibleTimeRange(
            TIMELINE,
            start=rrb.TimeRangeBoundary.infinite(),
            end=rrb.TimeRangeBoundary.cursor_relative(seconds=0.0),
        )
    )
    world = rrb.Spatial3DView(
        name="3D scene",
        origin="/",
        contents=[f"/{p}/world/**" for p in prefixes],
        overrides={f"/{p}/world/path": until_now for p in prefixes},
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            position=[2.2, -2.2, 1.6],
            look_target=[0.0, 0.0, 0.5],
            eye_up=[0.0, 0.0, 1.0],
            tracking_entity=f"/{prefixes[-1]}/world/ball",
        ),
    )
    plots = [
        rrb.TimeSeriesView(
            name=title,
            origin="/",
            contents=[f"/{p}/plots/{name}" for p in prefixes],
            plot_legend=rrb.PlotLegend(visible=False),
        )
        for name, (title, _labels, _fn) in PLOTS.items()
    ]
    texts = [rrb.TextDocumentView(name=f"{p}: metadata", origin=f"/{p}/metadata") for p in prefixes]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(world, rrb.Tabs(*texts), row_shares=[3, 1]),
            rrb.Grid(*plots),
            column_shares=[2, 3],
        ),
        collapse_panels=True,
    )


def save_rrd(
    runs: Trajectory | dict[str, Trajectory],
    path: str | Path,
    ghost: str | None = None,
    recording_name: str | None = None,
) -> Path:
    """Write one run, or several side by side (``{label: trajectory}``), to an ``.rrd``.

    Several runs share the sim-time timeline; the one named by ``ghost`` is drawn translucent.
    The file is written to a temporary name and renamed when complete (the footer is written
    when the recording stream closes).
    """
    if isinstance(runs, Trajectory):
        runs = {"ballbot": runs}
    if ghost is not None and ghost not in runs:
        raise ValueError(f"ghost {ghost!r} is not one of the runs {list(runs)}")
    path = Path(path)
    with atomic_target(path) as tmp:
        rec = rr.RecordingStream(APPLICATION_ID)
        rec.save(str(tmp), default_blueprint=default_blueprint(list(runs)))
        with rec:
            if recording_name:
                rec.send_recording_name(recording_name)
            several = len(runs) > 1
            for label, traj in runs.items():
                log_trajectory(
                    traj, rec, prefix=label, label=label if several else None, ghost=label == ghost
                )
    return path
