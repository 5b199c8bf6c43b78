"""Figs 4.12–4.14 (§4.3.4): the steady yaw rate, radius and speed against the amplitude and
period of the reference, 3D inverse dynamics, on every engine and MuJoCo form.

Grids by level: quick 2 × 2; default 3° × 2 s (ball_yaw) and 3° × 5 s (IMD) over the thesis's
ranges; full the thesis's 1° × 1 s (``ballbot sweep --grid thesis`` runs the same scenarios).
Judged: every grid point of every MuJoCo form against the standalone run (stage 4), the
thesis's claim on how the yaw rate grows, and the top speed the example runs reach.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import matplotlib.pyplot as plt
import numpy as np

from ballbot.mjcf.names import MJCF_VARIANTS

from ..experiment import AddFigure, Context, Findings, Section, paired_forms
from ..figures import MARKER, annotate, extent, grid_ticks, legend_below, new_figure, style
from ..pairs import BALL_YAW_YAW_FLOOR, QUANTITIES, pair_checks
from ..records import Check, Claim, Result, Results, Run
from ..scenarios import Scenario
from . import gains

NAME = "sweep"
#: the thesis's ranges: (A from, to) in degrees, (T from, to) in seconds
THESIS_RANGES = {"ball_yaw": ((3, 15), (2, 10)), "imd": ((1, 10), (5, 20))}
#: the figures a grid holds, with their axis labels
FIGURES = (
    ("yaw_rate_radps", "yaw rate (rad/s)"),
    ("radius_m", "radius (m)"),
    ("speed_mps", "ball speed (m/s)"),
)
#: the speed the thesis says its example runs reach (§4.3.3); "confirmed" from 3 m/s
THESIS_TOP_SPEED_MPS = 3.5
TOP_SPEED_CONFIRMED_MPS = 3.0

Grid = dict[str, tuple[tuple[float, ...], tuple[float, ...]]]


def grid(level: str) -> Grid:
    """variant -> (amplitudes in deg, periods in s) of ``level``."""
    if level == "quick":
        return {"ball_yaw": ((6.0, 12.0), (3.0, 6.0)), "imd": ((4.0, 8.0), (5.0, 10.0))}
    if level == "default":
        return {
            "ball_yaw": ((3.0, 6.0, 9.0, 12.0, 15.0), (2.0, 4.0, 6.0, 8.0, 10.0)),
            "imd": ((1.0, 4.0, 7.0, 10.0), (5.0, 10.0, 15.0, 20.0)),
        }
    return {
        v: (tuple(float(a) for a in range(a0, a1 + 1)), tuple(float(t) for t in range(t0, t1 + 1)))
        for v, ((a0, a1), (t0, t1)) in THESIS_RANGES.items()
    }


def grid_runs(g: Grid, engines: tuple[str, ...]) -> list[Run]:
    """The ``sweep/{variant}/{form}/A{A}/T{T}`` runs of a grid: 3D ID circles, each long enough
    for the steady window."""
    out = []
    for variant, (amps, periods) in g.items():
        for form, kw in paired_forms(variant, engines):
            for A in amps:
                for T in periods:
                    case = f"{NAME}/{variant}/A{A:g}/T{T:g}"
                    s = Scenario(f"{NAME}/{variant}/{form}/A{A:g}/T{T:g}", variant=variant,
                                 amplitude_deg=A, period=T, duration=20.0 + 2 * T,
                                 sample_rate=20.0, **kw)  # fmt: skip
                    out.append(Run(s, NAME, case))
    return out


def runs(ctx: Context) -> list[Run]:
    return [Run(ctx.scenario(r.scenario), NAME, r.case) for r in grid_runs(grid(ctx.level),
                                                                           ctx.engines)]  # fmt: skip


def sweep_grid(results: Iterable[Result], variant: str, form: str, key: str):
    """(amplitudes, periods, values[A, T]) of one variant and form; NaN where the run failed."""
    cells = {}
    for r in results:
        s = r.scenario
        if r.run.experiment != NAME or s.variant != variant or r.form != form:
            continue
        steady = r.steady_figures
        cells[(s.amplitude_deg, s.period)] = getattr(steady, key) if steady else math.nan
    amps = sorted({a for a, _ in cells})
    periods = sorted({t for _, t in cells})
    values = np.array([[cells.get((a, t), math.nan) for t in periods] for a in amps])
    return amps, periods, values


def sweep_grids(results: Sequence[Result], variants: Iterable[str], engines: Iterable[str],
                keys: Iterable[str]) -> dict:  # fmt: skip
    """``{"variant/form": {amplitudes_deg, periods_s, key: values[A, T] for each key}}`` for
    every variant and form of ``engines`` that has sweep results (NaN where a run failed)."""
    out = {}
    for variant in variants:
        for form, _ in paired_forms(variant, tuple(engines)):
            if not any(r.scenario.variant == variant and r.form == form for r in results
                       if r.run.experiment == NAME):  # fmt: skip
                continue
            entry: dict = {}
            for key in keys:
                amps, periods, values = sweep_grid(results, variant, form, key)
                entry.update(amplitudes_deg=amps, periods_s=periods)
                entry[key] = values
            out[f"{variant}/{form}"] = entry
    return out


def claims(ctx: Context, results: Results) -> list[Claim]:
    out = []
    amps, periods, yaw = sweep_grid(results.values(), "imd", "standalone", "yaw_rate_radps")
    if len(amps) > 1 and len(periods) > 1:
        mag = np.abs(yaw)
        grows_A = bool(np.all(np.diff(mag, axis=0) > 0))
        grows_T = bool(np.all(np.diff(mag, axis=1) > 0))
        out.append(ctx.claim(
            "The yaw rate grows with the period and with the amplitude",
            "§4.3.4, Fig 4.12",
            "confirmed"
            if grows_A and grows_T
            else ("contradicted" if not (grows_A or grows_T) else "partly confirmed"),
            f"IMD |ψ̇| over A {amps[0]:g}–{amps[-1]:g}°, T {periods[0]:g}–{periods[-1]:g} s: grows with A: "
            f"{grows_A}, grows with T: {grows_T}; range {np.nanmin(mag):.3g}–{np.nanmax(mag):.3g} rad/s",
        ))  # fmt: skip
    top = max(
        (r.max_speed_mps or 0.0 for r in results.where((NAME, gains.NAME))), default=0.0
    )
    out.append(ctx.claim(
        f"The example runs reach ball speeds up to {THESIS_TOP_SPEED_MPS:g} m/s",
        "§4.3.3",
        "confirmed" if top >= TOP_SPEED_CONFIRMED_MPS else "not reproducible",
        f"highest ball speed over the tracking runs and sweeps: {top:.3g} m/s (the thesis does not say "
        f"which run reached {THESIS_TOP_SPEED_MPS:g} m/s)",
    ))  # fmt: skip
    return out


def worst_rows(checks: list[Check]) -> list[list[str]]:
    """Per variant and MuJoCo form, the grid point where each quantity differs most."""
    worst: dict[tuple[str, str, str], Check] = {}
    for c in _differences(checks, with_trajectory=True):
        s = c.subject
        assert s is not None and s.variant is not None
        key = (s.variant, s.form, s.quantity)
        if key not in worst or c.ratio > worst[key].ratio:
            worst[key] = c
    rows = []
    for (variant, form, q), c in sorted(worst.items()):
        s = c.subject
        assert s is not None and s.amplitude_deg is not None and s.period is not None
        rows.append([variant, form, q.replace("_", " "), f"A{s.amplitude_deg:g}/T{s.period:g}",
                     f"{c.details['signed']:+.3g}", f"{c.tolerance:.3g}",
                     "PASS" if c.passed else "**FAIL**"])  # fmt: skip
    return rows


def _differences(checks: list[Check], with_trajectory: bool = False) -> list[Check]:
    """The sweep's pair checks that compared a signed difference."""
    return [
        c
        for c in checks
        if c.subject is not None
        and c.subject.family == NAME
        and c.measured is not None
        and "signed" in c.details
        and (with_trajectory or c.subject.quantity != "trajectory")
    ]


def evaluate(ctx: Context, results: Results, staged: list[Check]) -> Findings:
    mine = results.where(NAME)
    checks = pair_checks(mine)
    grids = sweep_grids(mine, grid(ctx.level), ctx.engines, [k for k, _ in FIGURES])
    return Findings(
        checks=checks,
        claims=claims(ctx, results),
        metrics={"sweeps": grids},
        sections=[Section(
            "sweeps",
            "Sweeps: the worst grid point of each quantity, per MuJoCo form",
            ["variant", "form", "quantity", "grid point", "difference", "tolerance", "result"],
            worst_rows(checks),
        )],
        figures=[lambda add: _figures(mine, checks, add)],
    )


# -- figures ------------------------------------------------------------------------------------


def _masked(values: np.ndarray, variant: str, key: str) -> np.ma.MaskedArray:
    """The ball-yaw body's yaw rate is zero by symmetry: values below its noise floor are
    masked (drawn grey) instead of being spread over the colour map."""
    if variant == "ball_yaw" and key == "yaw_rate_radps":
        return np.ma.masked_where(~(np.abs(values) > BALL_YAW_YAW_FLOOR), values)
    return np.ma.masked_invalid(values)


def _figures(mine: list[Result], checks: list[Check], add: AddFigure) -> None:
    for variant in MJCF_VARIANTS:
        forms = [f for f, _ in paired_forms(variant, ("standalone", "mujoco"))
                 if any(r.scenario.variant == variant and r.form == f for r in mine)]  # fmt: skip
        if not forms:
            continue
        amps, periods, _ = sweep_grid(mine, variant, forms[0], "speed_mps")
        grids = {
            (f, k): _masked(np.asarray(sweep_grid(mine, variant, f, k)[2]), variant, k)
            for f in forms
            for k, _ in FIGURES
        }
        fig, axes = new_figure(len(FIGURES), len(forms), width=4.6, height=3.3)
        cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
        for j, (key, label) in enumerate(FIGURES):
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
                    extent=extent(periods, amps),
                )
                grid_ticks(ax, periods, amps)
                annotate(ax, grids[(form, key)], periods, amps, ".3g", im)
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
        _thesis_form(mine, variant, forms, amps, add)
    _difference_maps(checks, add)


def _thesis_form(mine, variant, forms, amps, add: AddFigure) -> None:
    """The thesis's own form (Figs 4.12–4.14): each quantity against T, one line per A."""
    fig, axes = new_figure(len(FIGURES), width=4.8, height=3.4)
    colours = plt.cm.plasma(np.linspace(0, 0.85, len(amps)))
    for ax, (key, label) in zip(axes[0], FIGURES, strict=True):
        for form in forms:
            a_, periods, values = sweep_grid(mine, variant, form, key)
            for i, (amp, colour) in enumerate(zip(a_, colours, strict=False)):
                line_style = {**style(form), "color": colour}
                ax.plot(
                    periods,
                    values[i],
                    marker=MARKER.get(form, "o"),
                    ms=3.5,
                    label=f"A = {amp:g}°" if form == forms[0] else None,
                    **line_style,
                )
        ax.set(xlabel="period T (s)", ylabel=label, title=label)
    for form in forms:  # the line styles' key
        axes[0, 0].plot(
            [], [], color="0.3", marker=MARKER.get(form, "o"), label=form, ls=style(form)["ls"]
        )
    fig.suptitle(f"{variant}: 3D ID sweep as in Figs 4.12–4.14 (one line per amplitude)")
    legend_below(fig, ncol=8)
    add(
        f"sweep_lines_{variant}.png",
        f"Figs 4.12–4.14 in the thesis's form, {variant}: each quantity against the period, one "
        "colour per amplitude, one line style and marker per engine and form.",
        "sweeps",
        fig,
    )


def _difference_maps(checks: list[Check], add: AddFigure) -> None:
    """Each MuJoCo form's signed difference to the standalone model at every grid point."""
    cells_of: dict[tuple[str, str], dict[tuple[float, float], dict[str, tuple[float, float]]]] = {}
    for c in _differences(checks):
        s = c.subject
        assert s is not None and s.variant is not None
        point = (float(s.amplitude_deg or 0.0), float(s.period or 0.0))
        cells_of.setdefault((s.variant, s.form), {}).setdefault(point, {})[s.quantity] = (
            c.details["signed"], c.tolerance)  # fmt: skip
    for (variant, form), cells in cells_of.items():
        amps = sorted({a for a, _ in cells})
        periods = sorted({t for _, t in cells})
        fig, axes = new_figure(4, width=4.3, height=3.4)
        for ax, q in zip(axes[0], QUANTITIES, strict=True):
            values = np.array(
                [[cells.get((a, t), {}).get(q, (math.nan, 1.0))[0] for t in periods] for a in amps]
            )
            tol = max((v[q][1] for v in cells.values() if q in v), default=1.0)
            im = ax.imshow(
                np.ma.masked_invalid(values),
                origin="lower",
                aspect="auto",
                cmap=plt.get_cmap("RdBu_r").with_extremes(bad="0.85"),
                vmin=-tol,
                vmax=tol,
                extent=extent(periods, amps),
            )
            grid_ticks(ax, periods, amps)
            annotate(ax, values, periods, amps, ".1e", im)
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
