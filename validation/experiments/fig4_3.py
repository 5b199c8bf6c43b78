"""Fig 4.3 (§4.3.2): the spiral-out to a circle, the report's headline run.

A = 10°, T = 5 s, 3D inverse dynamics, 60 s (30 s in the quick level), on each engine and, on
MuJoCo, each form: the shipped tree file, the free-body file and, for the IMD, the frictionloss
IMD under RK4 and the soft damper of the 0.3.0 files (measured for the forms table, never
checked). The ball-yaw runs are kept whole: they are the figure, the forms' trajectory
comparison and the report's Rerun recording. Judged: every form against the standalone run
(stage 4) and the thesis's claim on its constraint errors (§3.3).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ballbot.mjcf.names import MJCF_VARIANTS
from ballbot.model.trajectory import Trajectory

from ..experiment import AddFigure, Context, Findings, headline_duration
from ..figures import REFERENCE, legend_below, new_figure, style
from ..pairs import pair_checks
from ..records import Check, Results, Run
from ..scenarios import Scenario

NAME = "fig4_3"
#: the thesis's claim: "constraint errors never grew beyond 1e-10" (§3.3)
CONSTRAINT_CLAIM = 1e-10
#: the variant whose runs are kept whole (figure, recording, forms comparison)
KEPT_VARIANT = "ball_yaw"
#: the report's Rerun recording of the headline run
RECORDING = "fig4_3.rrd"
RECORDINGS = (RECORDING,)


def runs(ctx: Context) -> list[Run]:
    duration = headline_duration(ctx.level)
    out: list[Run] = []

    def add(variant: str, form: str, **kw) -> None:
        s = Scenario(f"{NAME}/{variant}/{form}", variant=variant, duration=duration,
                     keep_trajectory=variant == KEPT_VARIANT, **kw)  # fmt: skip
        out.append(Run(ctx.scenario(s), NAME, f"{NAME}/{variant}"))

    for variant in MJCF_VARIANTS:
        for engine in ctx.engines:
            add(variant, engine, engine=engine)
        if "mujoco" not in ctx.engines:
            continue
        add(variant, "mujoco-freebody", engine="mujoco", mujoco_form="freebody")
        if variant == "imd":
            add(variant, "mujoco-frictionloss", engine="mujoco", mujoco_imd="frictionloss",
                mujoco_integrator="RK4")  # fmt: skip
            # the soft damper of the 0.3.0 files: measured for the forms table, never checked
            # (records.MEASURED_ONLY), so that a user sees what a soft IMD costs
            add(variant, "mujoco-damper", engine="mujoco", mujoco_imd="damper")
    return out


def kept(ctx: Context, results: Results) -> dict[str, dict[str, Trajectory]]:
    """The kept trajectories that completed or fell, by variant and form (loaded once)."""
    out: dict[str, dict[str, Trajectory]] = {}
    for r in results.where(NAME):
        if r.scenario.keep_trajectory and r.status in ("ok", "fell"):
            out.setdefault(r.scenario.variant, {})[r.form] = ctx.trajectory(r)
    return out


def evaluate(ctx: Context, results: Results, staged: list[Check]) -> Findings:
    mine = results.where(NAME)
    standalone = results.one(NAME, "standalone", variant=KEPT_VARIANT)
    joint = max(
        (v for k, v in (standalone.residuals_max if standalone else {}).items()
         if k != "quaternion_norm"),
        default=None,
    )  # fmt: skip
    claims = [] if joint is None else [ctx.claim(  # the claim is the standalone model's
        "Constraint errors never grew beyond 1e-10",
        "§3.3",
        "contradicted" if joint > CONSTRAINT_CLAIM else "confirmed",
        f"max constraint residual {joint:.2e} in the Fig 4.3 run at the thesis's rtol 1e-5 (scipy's RMS "
        "error norm; MATLAB's max norm is up to √26 stricter); ≤ 1e-10 at rtol 1e-7 (tests)",
        thesis_specific=False,
    )]  # fmt: skip
    trajectories = kept(ctx, results)
    # the recording: the engines' own runs only (not the free-body form's)
    headline = {e: t for e, t in trajectories.get(KEPT_VARIANT, {}).items() if e in ctx.engines}
    return Findings(
        checks=pair_checks(mine, headline=True),
        claims=claims,
        figures=[lambda add: _figures(trajectories, add)],
        recordings={RECORDING: lambda path: _record(headline, path)} if headline else {},
    )


def _record(runs: dict[str, Trajectory], path: Path) -> None:
    """The headline's Rerun file: MuJoCo with the standalone run as a ghost under it, or the
    one engine that ran."""
    from ballbot.viz import save_rrd

    if len(runs) == 2:
        save_rrd({"standalone": runs["standalone"], "mujoco": runs["mujoco"]}, path,
                 ghost="standalone", recording_name="Fig 4.3, ball_yaw: standalone vs MuJoCo")  # fmt: skip
    else:
        save_rrd(next(iter(runs.values())), path)


def _figures(trajectories: dict[str, dict[str, Trajectory]], add: AddFigure) -> None:
    for variant, runs in trajectories.items():
        if not runs:
            continue
        fig, ((a, b, c),) = new_figure(3, width=5.2, height=3.8)
        base = runs.get("standalone")
        for engine, traj in runs.items():
            sel = traj.times <= 25
            a.plot(
                traj.times[sel], np.degrees(traj.attitude[sel, 0]), label=engine, **style(engine)
            )
            c.plot(traj.p_r[:, 0], traj.p_r[:, 1], label=None, **style(engine))
            if base is not None and engine != "standalone" and len(traj) == len(base):
                d = np.degrees(np.linalg.norm(traj.attitude - base.attitude, axis=1))
                b.semilogy(traj.times, d + 1e-12, label=None, **style(engine))
        if b.lines:  # tight: from 1/1000 of the largest difference up
            top = max(float(np.max(line.get_ydata())) for line in b.lines)
            b.set_ylim(top / 1e3, top * 2)
        ref = next(iter(runs.values()))
        sel = ref.times <= 25
        a.plot(ref.times[sel], np.degrees(ref.reference[sel, 0]), label="reference", **REFERENCE)
        a.set(xlabel="time (s)", ylabel="θ_x (deg)", title=f"{variant}: spiral-out (first 25 s)")
        b.set(xlabel="time (s)", ylabel="|θ − θ_standalone| (deg)", title="MuJoCo − standalone")
        c.set(xlabel="x (m)", ylabel="y (m)", title="ball path in W, 60 s", aspect="equal")
        legend_below(fig)
        add(
            f"fig4_3_{variant}.png",
            f"Fig 4.3, {variant}: attitude, the engines' difference and the ball path "
            "(A = 10°, T = 5 s, 3D ID).",
            "pairs",
            fig,
        )
