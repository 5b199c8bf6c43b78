"""Figs 4.4–4.11 (§4.3.1, §4.3.3): the attitude error under each controller at the thesis's gains.

Circles with spiral-out (T = 5 s), on the standalone model: pure PD at each of the thesis's gain
sets (Figs 4.4–4.7, A = 10°), and the 2.5D and 3D inverse-dynamics controllers at their default
gains (Figs 4.8–4.11, A = 10° and 15°), those also on MuJoCo (its forms as for a sweep) from
the default level up. Judged: the thesis's claims on the errors, and each MuJoCo form against
the standalone run (stage 4).
"""

from __future__ import annotations

import itertools
import math

import matplotlib.pyplot as plt
import numpy as np

from ballbot.mjcf.names import MJCF_VARIANTS
from ballbot.model.controllers import DEFAULT_GAINS

from ..experiment import (
    AddFigure,
    Context,
    Findings,
    circle_duration,
    paired_forms,
    steady_error,
)
from ..figures import legend_below, new_figure, style
from ..pairs import pair_checks
from ..records import Check, Claim, Result, Results, Run
from ..scenarios import Scenario

NAME = "tracking"
#: the thesis's gain sets (Kp, Kd) of the pure PD controller (Figs 4.4–4.7)
PD_GAINS = {
    "ball_yaw": [
        (500, 25),
        (1000, 50),
        (3000, 60),
        (5000, 70),
        (10000, 100),
        (20000, 150),
        (50000, 200),
        (100000, 300),
        (500000, 500),
    ],
    "imd": [(300, 15), (1000, 50), (30000, 400), (100000, 500), (500000, 600)],
}
ID_CONTROLLERS = ("id25", "id3d")
PD_AMPLITUDE_DEG = 10.0
#: "never vanishes": every steady PD error stays far above the integrator's ~1e-7 deg
PD_ERROR_FLOOR_DEG = 1e-4


def pd_gains(level: str) -> dict[str, list[tuple[int, int]]]:
    """The PD gain sets run at ``level`` (the quick level: the first two of each variant)."""
    return {v: g[:2] for v, g in PD_GAINS.items()} if level == "quick" else PD_GAINS


def amplitudes(level: str) -> tuple[float, ...]:
    """The inverse-dynamics runs' amplitudes (deg)."""
    return (10.0,) if level == "quick" else (10.0, 15.0)


def runs(ctx: Context) -> list[Run]:
    duration = circle_duration(ctx.level)
    out = []
    for variant, gains in pd_gains(ctx.level).items():
        for kp, kd in gains:
            s = Scenario(f"{NAME}/{variant}/pd_{kp}_{kd}/A{PD_AMPLITUDE_DEG:g}/standalone",
                         variant=variant, controller="pd", kp=kp, kd=kd,
                         amplitude_deg=PD_AMPLITUDE_DEG, duration=duration,
                         sample_rate=50.0)  # fmt: skip
            out.append(Run(ctx.scenario(s), NAME))
    engines = ctx.engines if ctx.level != "quick" else ("standalone",)
    for variant in MJCF_VARIANTS:
        for ctrl in ID_CONTROLLERS:
            default = DEFAULT_GAINS[ctrl]
            for A in amplitudes(ctx.level):
                case = f"{NAME}/{variant}/{ctrl}/A{A:g}"
                for form, kw in paired_forms(variant, engines):
                    s = Scenario(f"{case}/{form}", variant=variant, controller=ctrl,
                                 kp=default.kp, kd=default.kd, amplitude_deg=A, duration=duration,
                                 sample_rate=50.0, **kw)  # fmt: skip
                    out.append(Run(ctx.scenario(s), NAME, case))
    return out


def _error(results: Results, variant: str, controller: str, **fields) -> float | None:
    return steady_error(results.one(NAME, "standalone", variant=variant, controller=controller,
                                    **fields))  # fmt: skip


def claims(ctx: Context, results: Results) -> list[Claim]:
    out = []
    measured = [
        (k, _error(results, "ball_yaw", "pd", kp=k[0], kd=k[1])) for k in PD_GAINS["ball_yaw"]
    ]
    pd = [(k, v) for k, v in measured if v is not None]
    if pd:
        out.append(ctx.claim(
            "Pure PD leaves a steady attitude error that shrinks with gain but never vanishes",
            "§4.3.1, Figs 4.4–4.7",
            "confirmed"
            if all(v > PD_ERROR_FLOOR_DEG for _, v in pd)
            and all(a > b for (_, a), (_, b) in itertools.pairwise(pd))
            else "contradicted",
            "ball_yaw rms error: " + ", ".join(f"{k[0]}/{k[1]}: {v:.3g}°" for k, v in pd),
        ))  # fmt: skip
    by_pd = _error(results, "ball_yaw", "pd", kp=1000, kd=50)
    imd_pd = _error(results, "imd", "pd", kp=1000, kd=50)
    if by_pd is not None and imd_pd is not None:
        out.append(ctx.claim(
            "Under PD the ball-yaw model tracks slightly better than the IMD at the same Kp",
            "§4.3.1",
            "confirmed" if by_pd < imd_pd else "contradicted",
            f"PD 1000/50 rms: ball_yaw {by_pd:.3g}°, IMD {imd_pd:.3g}°",
        ))  # fmt: skip
    id3 = _error(results, "ball_yaw", "id3d", amplitude_deg=10.0)
    if id3 is not None:
        # the lag of the tilt loop with the body's inertia about x (Table 3.3: 12.59 kg m²)
        g = DEFAULT_GAINS["id3d"]
        w, inertia = 2 * math.pi / 5, ctx.params.I_b[0]
        lag = 10 * w**2 / abs(g.kp / inertia - w**2 + 1j * w * g.kd / inertia)
        out.append(ctx.claim(
            "3D inverse dynamics on ball_yaw: the attitude error converges to zero",
            "§4.3.3, Fig 4.10",
            "contradicted",
            f"steady rms {id3:.3g}° at A = 10°: the lag of a PD-driven double integrator without "
            f"feed-forward, predicted {lag:.3g}°; with the optional feed-forward it drops tenfold (tests)",
        ))  # fmt: skip
    for A in (10.0, 15.0):
        pair = [results.one(NAME, "standalone", variant="imd", controller=c, amplitude_deg=A)
                for c in ("id3d", "id25")]  # fmt: skip
        a3, a25 = (steady_error(r) for r in pair)
        if a3 is not None and a25 is not None:
            out.append(ctx.claim(
                f"IMD under 3D ID tracks worse than under 2.5D ID (A = {A:g}°)",
                "§4.3.3, Figs 4.9, 4.11",
                "confirmed" if a3 > a25 else "contradicted",
                f"rms: 3D ID {a3:.3g}°, 2.5D ID {a25:.3g}° — both large; the cause measured here is the "
                "world-frame tilt rate in the D term of a yawing body"
                + (
                    " (with --tilt-rate swing 3D ID tracks to 0.17°, tests)"
                    if ctx.robot_name is None
                    else ""
                ),
                runs=pair,
            ))  # fmt: skip
    b3 = _error(results, "ball_yaw", "id3d", amplitude_deg=10.0)
    b25 = _error(results, "ball_yaw", "id25", amplitude_deg=10.0)
    if b3 is not None and b25 is not None:
        out.append(ctx.claim(
            "On ball_yaw 3D ID tracks better than 2.5D ID",
            "§4.3.3",
            "confirmed" if b3 < b25 else "contradicted",
            f"rms at A = 10°: 3D ID {b3:.3g}°, 2.5D ID {b25:.3g}° (2.5D gains 80/16 = the 3D gains "
            "/ Table 3.3's I_b,xx, 12.59 kg m²)",
        ))  # fmt: skip
    return out


def evaluate(ctx: Context, results: Results, staged: list[Check]) -> Findings:
    mine = results.where(NAME)
    return Findings(
        checks=pair_checks(mine),
        claims=claims(ctx, results),
        figures=[lambda add: _pd_figures(mine, add), lambda add: _id_figures(mine, add)],
    )


def _pd_figures(mine: list[Result], add: AddFigure) -> None:
    for variant in MJCF_VARIANTS:
        series = [(r.scenario, r.series) for r in mine
                  if r.scenario.variant == variant and r.scenario.controller == "pd"
                  and r.series is not None]  # fmt: skip
        if not series:
            continue
        fig, ((ax,),) = new_figure(1, width=9.0, height=3.6)
        colours = plt.cm.viridis(np.linspace(0, 0.9, len(series)))
        for (s, ts), colour in zip(series, colours, strict=True):
            err = np.maximum(ts.err_deg, 1e-6)
            ax.semilogy(ts.t, err, lw=1, color=colour, label=f"Kp/Kd {s.kp:g}/{s.kd:g}")
        ax.set(
            xlabel="time (s)",
            ylabel="|θ_ref − θ| (deg)",
            title=f"pure PD, {variant}, A = 10°, T = 5 s (standalone)",
        )
        legend_below(fig)
        add(
            f"pd_{variant}.png",
            f"Figs 4.4–4.7: attitude error under pure PD at the thesis's gains, {variant}.",
            "claims",
            fig,
        )


def _id_figures(mine: list[Result], add: AddFigure) -> None:
    for variant in MJCF_VARIANTS:
        cases: dict[tuple[str, float], dict[str, Result]] = {}
        for r in mine:
            s = r.scenario
            if s.variant == variant and s.controller in ID_CONTROLLERS and r.series is not None:
                cases.setdefault((s.controller, s.amplitude_deg), {})[r.form] = r
        if not cases:
            continue
        keys = sorted(cases)
        # a column per controller and amplitude: the error on top, MuJoCo − standalone below
        fig, axes = new_figure(len(keys), 2, width=3.8, height=2.8)
        for j, key in enumerate(keys):
            ax, diff = axes[0, j], axes[1, j]
            values = []
            base = cases[key].get("standalone")
            for engine, r in sorted(cases[key].items()):
                assert r.series is not None
                err = np.maximum(r.series.err_deg, 1e-6)
                ax.semilogy(r.series.t, err, label=engine, **style(engine))
                values.append(err[len(err) // 4 :])
                if base is not None and base.series is not None and engine != "standalone":
                    other, ref = r.series.err_deg, base.series.err_deg
                    n = min(len(other), len(ref))
                    diff.plot(r.series.t[:n], other[:n] - ref[:n], **style(engine))
            lo = min(float(np.min(v)) for v in values)
            hi = max(float(np.max(v)) for v in values)
            ax.set_ylim(lo / 2, hi * 2)  # tight: the steady part and the settling tail
            ax.set(xlabel="time (s)", ylabel="|θ_ref − θ| (deg)", title=f"{key[0]}, A{key[1]:g}")
            diff.set(xlabel="time (s)", ylabel="MuJoCo − standalone (deg)")
        fig.suptitle(f"inverse dynamics, {variant}, T = 5 s")
        legend_below(fig)
        add(
            f"id_{variant}.png",
            f"Figs 4.8–4.11: attitude error under 2.5D and 3D inverse dynamics, {variant}, one "
            "column per controller and amplitude, every engine; below, each MuJoCo form's error "
            "minus the standalone model's.",
            "claims",
            fig,
        )
