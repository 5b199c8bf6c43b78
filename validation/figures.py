"""The validation report's figures (PNG). Each figure names the report section it supports, so
the report can put it next to the claim or check it backs.

Conventions, the same in every figure:
- Each engine and MuJoCo form has one fixed style (:data:`STYLE`): a colour plus a solid,
  dashed or dash-dotted line. Where engines are overlaid, a difference panel (MuJoCo −
  standalone) shows what the eye cannot separate.
- Legends sit outside the axes, never on the data.
- Sweep maps use one colour range per quantity across engines, ticks at the sampled amplitudes
  and periods, and the values printed in the cells. A value at the noise level of a quantity
  that is zero by symmetry is masked, not coloured.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from .experiments import PD_GAINS, sweep_forms, sweep_grid
from .pairs import BALL_YAW_YAW_FLOOR

STYLE = {
    "standalone": {"color": "#1f77b4", "ls": "-", "lw": 1.6},
    "mujoco": {"color": "#d62728", "ls": "--", "lw": 1.2},
    "mujoco-freebody": {"color": "#2ca02c", "ls": ":", "lw": 1.4},
    "mujoco-frictionloss": {"color": "#ff7f0e", "ls": "-.", "lw": 1.2},
}
REFERENCE = {"color": "k", "ls": (0, (1, 2)), "lw": 0.9}
PLANAR = {"color": "0.55", "ls": "-", "lw": 3.0, "alpha": 0.6}
MARKER = {"standalone": "o", "mujoco": "x", "mujoco-freebody": "+", "mujoco-frictionloss": "s"}
QUANTITIES = (
    ("yaw_rate_radps", "yaw rate (rad/s)"),
    ("radius_m", "radius (m)"),
    ("speed_mps", "ball speed (m/s)"),
)
ANNOTATE_MAX_CELLS = 40  # print the values in the cells of grids up to this size


def _style(engine: str) -> dict:
    return STYLE.get(engine, {"color": "0.3", "ls": "-", "lw": 1.0})


def _legend_below(fig, ncol: int | None = None) -> None:
    """One legend for the figure, below the axes (off the data)."""
    handles, labels = {}, []
    for ax in fig.axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in handles:
                handles[lab] = h
                labels.append(lab)
    if labels:
        fig.legend(
            [handles[lab] for lab in labels],
            labels,
            loc="outside lower center",
            ncol=ncol or min(len(labels), 5),
            fontsize=8,
            frameon=False,
        )


def _new(ncols: int, nrows: int = 1, width: float = 5.0, height: float = 3.4):
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(width * ncols, height * nrows + 0.6),
        layout="constrained",
        squeeze=False,
    )
    return fig, axes


def _grid_ticks(ax, periods, amps) -> None:
    ax.set_xticks(periods, [f"{t:g}" for t in periods], fontsize=7)
    ax.set_yticks(amps, [f"{a:g}" for a in amps], fontsize=7)


def _annotate(ax, grid, periods, amps, fmt: str, image=None) -> None:
    """The values in the cells; white on the dark half of the colour map."""
    if grid.size > ANNOTATE_MAX_CELLS:
        return
    for i, a in enumerate(amps):
        for j, t in enumerate(periods):
            v = grid[i, j]
            if isinstance(v, np.ma.core.MaskedConstant) or math.isnan(v):
                continue
            dark = image is not None and sum(image.to_rgba(v)[:3]) < 1.5
            colour = "white" if dark else "black"
            ax.text(t, a, format(v, fmt), ha="center", va="center", fontsize=6.5, color=colour)


def _extent(periods, amps):
    def half(v):
        return (v[1] - v[0]) / 2 if len(v) > 1 else 0.5

    return (
        periods[0] - half(periods),
        periods[-1] + half(periods),
        amps[0] - half(amps),
        amps[-1] + half(amps),
    )


def figures(
    out_dir, results: dict, fig33: dict, checks: list[dict], trajectories: dict, speed: dict
) -> list[tuple[str, str, str]]:
    """Write every figure as PNG into ``out_dir``; returns [(file name, caption, section)],
    the section being one of ``checks``, ``pairs``, ``sweeps``, ``claims``, ``speed``."""
    made = []

    def add(name, caption, section, fig):
        fig.savefig(out_dir / name, dpi=100)
        plt.close(fig)
        made.append((name, caption, section))

    _fig3_3(fig33, add)
    _fig4_3(trajectories, add)
    _pd(results, add)
    _inverse_dynamics(results, add)
    _sweeps(results, checks, add)
    _steady_speed(speed, add)
    _convergence(checks, add)
    return made


def _fig3_3(fig33, add) -> None:
    fig, ((a, b, c),) = _new(3)
    t = fig33["times"]
    a.plot(t, np.degrees(fig33["reference"]), label="reference", **REFERENCE)
    a.plot(t, np.degrees(fig33["planar"]), label="planar model (2.19)", **PLANAR)
    for engine in ("standalone", "mujoco"):
        if engine in fig33:
            a.plot(t, np.degrees(fig33[engine]), label=f"3D, {engine}", **_style(engine))
            b.semilogy(
                t, np.abs(fig33[engine] - fig33["planar"]) + 1e-16, label=None, **_style(engine)
            )
    if "mujoco" in fig33 and "standalone" in fig33:
        c.plot(t, np.degrees(fig33["mujoco"] - fig33["standalone"]), label=None, **_style("mujoco"))
    a.set(xlabel="time (s)", ylabel="tilt θ_y (deg)", title="accelerate-then-stop line, PD 1000/50")
    b.set(xlabel="time (s)", ylabel="|θ_3D − φ_2D| (rad)", title="each 3D engine − planar")
    c.set(xlabel="time (s)", ylabel="θ_y difference (deg)", title="MuJoCo − standalone")
    _legend_below(fig)
    add(
        "fig3_3.png",
        "Fig 3.3: the 3D models on a straight line against the planar model, and MuJoCo against "
        "the standalone model.",
        "claims",
        fig,
    )


def _fig4_3(trajectories, add) -> None:
    for variant, runs in trajectories.items():
        if not runs:
            continue
        fig, ((a, b, c),) = _new(3, width=5.2, height=3.8)
        base = runs.get("standalone")
        for engine, traj in runs.items():
            sel = traj.times <= 25
            a.plot(
                traj.times[sel], np.degrees(traj.attitude[sel, 0]), label=engine, **_style(engine)
            )
            c.plot(traj.p_r[:, 0], traj.p_r[:, 1], label=None, **_style(engine))
            if base is not None and engine != "standalone" and len(traj) == len(base):
                d = np.degrees(np.linalg.norm(traj.attitude - base.attitude, axis=1))
                b.semilogy(traj.times, d + 1e-12, label=None, **_style(engine))
        if b.lines:  # tight: from 1/1000 of the largest difference up
            top = max(float(np.max(line.get_ydata())) for line in b.lines)
            b.set_ylim(top / 1e3, top * 2)
        ref = next(iter(runs.values()))
        sel = ref.times <= 25
        a.plot(ref.times[sel], np.degrees(ref.reference[sel, 0]), label="reference", **REFERENCE)
        a.set(xlabel="time (s)", ylabel="θ_x (deg)", title=f"{variant}: spiral-out (first 25 s)")
        b.set(xlabel="time (s)", ylabel="|θ − θ_standalone| (deg)", title="MuJoCo − standalone")
        c.set(xlabel="x (m)", ylabel="y (m)", title="ball path in W, 60 s", aspect="equal")
        _legend_below(fig)
        add(
            f"fig4_3_{variant}.png",
            f"Fig 4.3, {variant}: attitude, the engines' difference and the ball path "
            "(A = 10°, T = 5 s, 3D ID).",
            "pairs",
            fig,
        )


def _pd(results, add) -> None:
    for variant in ("ball_yaw", "imd"):
        series = [
            (kp, kd, results.get(f"tracking/{variant}/pd_{kp}_{kd}/A10/standalone"))
            for kp, kd in PD_GAINS[variant]
        ]
        series = [(kp, kd, r) for kp, kd, r in series if r and r.get("series")]
        if not series:
            continue
        fig, ((ax,),) = _new(1, width=9.0, height=3.6)
        colours = plt.cm.viridis(np.linspace(0, 0.9, len(series)))
        for (kp, kd, r), colour in zip(series, colours, strict=True):
            err = np.maximum(r["series"]["err_deg"], 1e-6)
            ax.semilogy(r["series"]["t"], err, lw=1, color=colour, label=f"Kp/Kd {kp}/{kd}")
        ax.set(
            xlabel="time (s)",
            ylabel="|θ_ref − θ| (deg)",
            title=f"pure PD, {variant}, A = 10°, T = 5 s (standalone)",
        )
        _legend_below(fig)
        add(
            f"pd_{variant}.png",
            f"Figs 4.4–4.7: attitude error under pure PD at the thesis's gains, {variant}.",
            "claims",
            fig,
        )


def _inverse_dynamics(results, add) -> None:
    for variant in ("ball_yaw", "imd"):
        cases: dict[tuple[str, str], dict[str, dict]] = {}
        for name, r in results.items():
            parts = name.split("/")
            if name.startswith(f"tracking/{variant}/id") and r.get("series") and len(parts) == 5:
                cases.setdefault((parts[2], parts[3]), {})[parts[4]] = r
        if not cases:
            continue
        keys = sorted(cases)
        # a column per controller and amplitude: the error on top, MuJoCo − standalone below
        fig, axes = _new(len(keys), 2, width=3.8, height=2.8)
        for j, key in enumerate(keys):
            ax, diff = axes[0, j], axes[1, j]
            values = []
            base = cases[key].get("standalone")
            for engine, r in sorted(cases[key].items()):
                err = np.maximum(np.asarray(r["series"]["err_deg"]), 1e-6)
                ax.semilogy(r["series"]["t"], err, label=engine, **_style(engine))
                values.append(err[len(err) // 4 :])
                if base is not None and engine != "standalone":
                    other, ref = np.asarray(r["series"]["err_deg"]), base["series"]["err_deg"]
                    n = min(len(other), len(ref))
                    diff.plot(
                        r["series"]["t"][:n], other[:n] - np.asarray(ref[:n]), **_style(engine)
                    )
            lo = min(float(np.min(v)) for v in values)
            hi = max(float(np.max(v)) for v in values)
            ax.set_ylim(lo / 2, hi * 2)  # tight: the steady part and the settling tail
            ax.set(xlabel="time (s)", ylabel="|θ_ref − θ| (deg)", title=f"{key[0]}, {key[1]}")
            diff.set(xlabel="time (s)", ylabel="MuJoCo − standalone (deg)")
        fig.suptitle(f"inverse dynamics, {variant}, T = 5 s")
        _legend_below(fig)
        add(
            f"id_{variant}.png",
            f"Figs 4.8–4.11: attitude error under 2.5D and 3D inverse dynamics, {variant}, one "
            "column per controller and amplitude, every engine; below, each MuJoCo form's error "
            "minus the standalone model's.",
            "claims",
            fig,
        )


def _masked(grid: np.ndarray, variant: str, key: str) -> np.ma.MaskedArray:
    """The ball-yaw body's yaw rate is zero by symmetry: values below its noise floor are
    masked (drawn grey) instead of being spread over the colour map."""
    if variant == "ball_yaw" and key == "yaw_rate_radps":
        return np.ma.masked_where(~(np.abs(grid) > BALL_YAW_YAW_FLOOR), grid)
    return np.ma.masked_invalid(grid)


def _sweeps(results, checks, add) -> None:
    for variant in ("ball_yaw", "imd"):
        forms = [
            f
            for f, _ in sweep_forms(variant, ("standalone", "mujoco"))
            if _has(results, variant, f)
        ]
        if not forms:
            continue
        amps, periods, _ = sweep_grid(results, variant, forms[0], "speed_mps")
        grids = {
            (f, k): _masked(np.asarray(sweep_grid(results, variant, f, k)[2]), variant, k)
            for f in forms
            for k, _ in QUANTITIES
        }
        fig, axes = _new(len(QUANTITIES), len(forms), width=4.6, height=3.3)
        cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
        for j, (key, label) in enumerate(QUANTITIES):
            parts = [grids[(f, key)].compressed() for f in forms]
            stack = np.concatenate(parts) if any(len(s) for s in parts) else np.array([0.0, 1.0])
            lo, hi = float(stack.min()), float(stack.max())  # one range per quantity
            for i, form in enumerate(forms):
                ax = axes[i, j]
                im = ax.imshow(
                    grids[(form, key)],
                    origin="lower",
                    aspect="auto",
                    cmap=cmap,
                    vmin=lo,
                    vmax=hi if hi > lo else lo + 1e-12,
                    extent=_extent(periods, amps),
                )
                _grid_ticks(ax, periods, amps)
                _annotate(ax, grids[(form, key)], periods, amps, ".3g", im)
                ax.set(xlabel="period T (s)", ylabel="A (deg)", title=f"{label}, {form}")
                if variant == "ball_yaw" and key == "yaw_rate_radps":
                    ax.set_title(
                        f"{label}, {form}\ngrey: |ψ̇| < {BALL_YAW_YAW_FLOOR:g} (zero by symmetry)",
                        fontsize=9,
                    )
            fig.colorbar(im, ax=axes[:, j], label=label, shrink=0.8)
        fig.suptitle(f"{variant}: 3D ID sweep, steady state (colour range shared by the rows)")
        add(
            f"sweep_{variant}.png",
            f"Figs 4.12–4.14, {variant}: yaw rate, radius and speed against period and amplitude, "
            "one row per engine and form, one colour range per quantity (values in the cells; "
            "grey: failed run or, for the ball-yaw body's yaw rate, the noise floor).",
            "sweeps",
            fig,
        )
        _thesis_form(results, variant, forms, amps, add)
    _sweep_difference_maps(checks, add)


def _has(results, variant, form) -> bool:
    return any(n.startswith(f"sweep/{variant}/{form}/") for n in results)


def _thesis_form(results, variant, forms, amps, add) -> None:
    """The thesis's own form (Figs 4.12–4.14): each quantity against T, one line per A."""
    fig, axes = _new(len(QUANTITIES), width=4.8, height=3.4)
    colours = plt.cm.plasma(np.linspace(0, 0.85, len(amps)))
    for ax, (key, label) in zip(axes[0], QUANTITIES, strict=True):
        for form in forms:
            a_, periods, grid = sweep_grid(results, variant, form, key)
            for i, (amp, colour) in enumerate(zip(a_, colours, strict=False)):
                style = {**_style(form), "color": colour}
                ax.plot(
                    periods,
                    grid[i],
                    marker=MARKER.get(form, "o"),
                    ms=3.5,
                    label=f"A = {amp:g}°" if form == forms[0] else None,
                    **style,
                )
        ax.set(xlabel="period T (s)", ylabel=label, title=label)
    for form in forms:  # the line styles' key
        axes[0, 0].plot(
            [], [], color="0.3", marker=MARKER.get(form, "o"), label=form, ls=_style(form)["ls"]
        )
    fig.suptitle(f"{variant}: 3D ID sweep as in Figs 4.12–4.14 (one line per amplitude)")
    _legend_below(fig, ncol=8)
    add(
        f"sweep_lines_{variant}.png",
        f"Figs 4.12–4.14 in the thesis's form, {variant}: each quantity against the period, one "
        "colour per amplitude, one line style and marker per engine and form.",
        "sweeps",
        fig,
    )


def _sweep_differences(checks: list[dict]) -> dict:
    """(variant, form) -> (A, T) -> quantity -> (signed difference, tolerance), from the
    sweep pair checks (their case names end in A{A}/T{T})."""
    out: dict = {}
    for c in checks:
        d = c.get("details", {})
        if d.get("family") != "sweep" or "signed" not in d or d["quantity"] == "trajectory":
            continue
        parts = d["case"].split("/")
        key = (float(parts[-2][1:]), float(parts[-1][1:]))
        out.setdefault((parts[1], d["form"]), {}).setdefault(key, {})[d["quantity"]] = (
            d["signed"],
            c["tolerance"],
        )
    return out


def _sweep_difference_maps(checks, add) -> None:
    for (variant, form), cells in _sweep_differences(checks).items():
        amps = sorted({a for a, _ in cells})
        periods = sorted({t for _, t in cells})
        quantities = ("speed", "radius", "yaw_rate", "attitude_error_rms")
        fig, axes = _new(4, width=4.3, height=3.4)
        for ax, q in zip(axes[0], quantities, strict=True):
            grid = np.array(
                [[cells.get((a, t), {}).get(q, (math.nan, 1.0))[0] for t in periods] for a in amps]
            )
            tol = max((v[q][1] for v in cells.values() if q in v), default=1.0)
            im = ax.imshow(
                np.ma.masked_invalid(grid),
                origin="lower",
                aspect="auto",
                cmap=plt.get_cmap("RdBu_r").with_extremes(bad="0.85"),
                vmin=-tol,
                vmax=tol,
                extent=_extent(periods, amps),
            )
            _grid_ticks(ax, periods, amps)
            _annotate(ax, grid, periods, amps, ".1e", im)
            if q == "yaw_rate" and variant == "ball_yaw":
                unit = "rad/s"
            else:
                unit = "/ A" if q == "attitude_error_rms" else "relative"
            fig.colorbar(im, ax=ax, label=f"{form} − standalone ({unit})")
            ax.set(
                xlabel="period T (s)",
                ylabel="A (deg)",
                title=f"{q.replace('_', ' ')} (± tolerance)",
            )
        fig.suptitle(f"{variant}, {form} − standalone: 3D ID sweep, steady state")
        add(
            f"sweep_diff_{variant}_{form}.png",
            f"The sweep's cross-engine differences, {variant}, {form}: each quantity's signed "
            "difference to the standalone model at every grid point, colours scaled to ± the "
            "check's tolerance (grey: not compared).",
            "sweeps",
            fig,
        )


def _steady_speed(speed, add) -> None:
    rows = sorted(speed["rows"], key=lambda r: (r["engine"], r["D_v"]))
    if not rows:
        return
    fig, ((ax,),) = _new(1, width=7.0, height=3.6)
    for engine in ("standalone", "mujoco"):
        mine = [r for r in rows if r["engine"] == engine]
        if not mine:
            continue
        dv = [r["D_v"] for r in mine]
        style = _style(engine)
        ax.plot(
            dv,
            [r["speed_simulated_mps"] for r in mine],
            ls="none",
            marker=MARKER[engine],
            ms=8 if engine == "mujoco" else 6,
            mew=2,
            color=style["color"],
            mfc="none" if engine == "standalone" else style["color"],
            label=f"simulated mean speed, {engine}",
        )
        ax.plot(
            dv,
            [r["speed_from_relation_mps"] for r in mine],
            ls="none",
            marker="^" if engine == "standalone" else "1",
            ms=7,
            color=style["color"],
            alpha=0.6,
            label=f"v = 2πR/T (its R), {engine}",
        )
    if speed.get("thesis_applicable", True):  # the thesis's numbers are for its robot only
        ax.axhline(1.832, color="k", lw=0.8, ls=":", label="thesis simulated 1.832")
        ax.axhline(1.838, color="0.5", lw=0.8, ls="--", label="thesis calculated 1.838")
    ax.set(xlabel="D_v (N m s/rad)", ylabel="steady speed (m/s)", title="T = 5.56 s, A = 12.33°")
    _legend_below(fig, ncol=3)
    add(
        "steady_speed.png",
        "§4.3.5: steady speed at T = 5.56 s, A = 12.33° at each damping D_v simulated (markers "
        "only: three D_v values are no trend).",
        "speed",
        fig,
    )


def _convergence(checks, add) -> None:
    conv = [c for c in checks if c["stage"] == 5]
    if not conv:
        return
    fig, ((ax,),) = _new(1, width=7.0, height=3.6)
    for c in conv:
        d = c["details"]
        ax.loglog(
            d["timesteps_s"], d["tilt_error_rad"], "o-", label=f"{c['id']} (order {d['order']:.2f})"
        )
    ax.set(
        xlabel="MuJoCo time step (s)",
        ylabel="tilt difference after 0.5 s (rad)",
        title="MuJoCo (implicitfast) − standalone",
    )
    _legend_below(fig, ncol=2)
    add("convergence.png", "Stage 5: the MuJoCo–standalone difference shrinks ∝ dt.", "checks", fig)
