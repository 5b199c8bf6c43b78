"""Fig 3.3 (§3.4): the 3D model on a straight line against the planar model.

Pure PD (1000, 50) on an accelerate-then-stop line along +x (A = 8°, T = 4 s, 8 s), each 3D
engine against the planar model (2.19) integrated tightly. Judged: the claim that the 3D model
reduces to the planar one, and MuJoCo's tilt against the standalone model's (stage 4). It runs
outside the scenario pool: three short runs, its own sampling.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import solve_ivp

from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.controllers import Gains, PDController
from ballbot.model.planar import PlanarModel
from ballbot.model.references import LineReference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator

from ..experiment import AddFigure, Context, Findings
from ..figures import PLANAR, REFERENCE, legend_below, new_figure, style
from ..pairs import tolerance
from ..records import Check, Results, Run, Subject, check
from ..scenarios import Scenario

if TYPE_CHECKING:
    from ballbot.mjcf import MuJoCoSimulator

NAME = "fig3_3"
GAINS = Gains(1000.0, 50.0)
AMPLITUDE_DEG = 8.0
PERIOD_S = 4.0
DURATION_S = 8.0
#: the claim's bound on |θ_3D − φ_2D| at the thesis's rtol 1e-5 (tests: ≤ 1e-8 at tight tolerance)
REDUCTION_TOL_RAD = 1e-6


def runs(ctx: Context) -> list[Run]:
    return []  # its own three runs (fig3_3), not pooled scenarios


def fig3_3(engines=("standalone", "mujoco"), rtol: float = 1e-5, twin_params=None,
           params=None) -> dict:  # fmt: skip
    """The line on each engine and the planar model: {times, planar, reference, each engine's
    tilt θ_y, ``{engine}_max_difference_rad`` and ``{engine}_off_plane_rad``} (``twin_params``:
    MJCF-only overrides; ``params``: the robot, default Table 3.3)."""
    p = params or BallbotParams.thesis()
    ref = LineReference(math.radians(AMPLITUDE_DEG), PERIOD_S)
    runs = {}
    for engine in engines:
        controller = PDController(GAINS, True)
        if engine == "standalone":
            sim: StandaloneSimulator | MuJoCoSimulator = StandaloneSimulator(
                SpatialModel(p, "ball_yaw"),
                controller,
                ref,
                SimulationOptions(rtol=rtol, sample_rate=50.0),
            )
        else:
            from ballbot.mjcf import MuJoCoOptions, MuJoCoSimulator

            twin = p.with_overrides(twin_params or {})
            sim = MuJoCoSimulator(
                twin, "ball_yaw", controller, ref, MuJoCoOptions(sample_rate=50.0)
            )
        runs[engine] = sim.run(DURATION_S)
    times = runs[engines[0]].times
    plane = PlanarModel(p)

    def rhs(t, s):
        r = ref(t)
        tau_w = GAINS.kp * (r.theta[1] - s[0]) + GAINS.kd * (r.theta_dot[1] - s[2])
        return plane.derivative(s, -tau_w, axis=1)

    sol = solve_ivp(
        rhs, (0, DURATION_S), np.zeros(4), t_eval=times, method="DOP853", rtol=1e-11, atol=1e-13
    )
    out = {
        "times": times,
        "planar": sol.y[0],
        "reference": np.array([ref(t).theta[1] for t in times]),
    }
    for engine, traj in runs.items():
        out[engine] = traj.attitude[:, 1]
        out[f"{engine}_max_difference_rad"] = float(np.max(np.abs(traj.attitude[:, 1] - sol.y[0])))
        out[f"{engine}_off_plane_rad"] = float(np.max(np.abs(traj.attitude[:, 0])))
    return out


def line_check(line: dict) -> list[Check]:
    """MuJoCo's tilt on the line against the standalone model's (stage 4)."""
    if "mujoco" not in line or "standalone" not in line:
        return []
    amplitude = math.radians(AMPLITUDE_DEG)
    d = float(np.max(np.abs(np.asarray(line["mujoco"]) - np.asarray(line["standalone"]))))
    line_on_mujoco = Scenario(NAME, engine="mujoco", variant="ball_yaw", reference="line")
    tol, why = tolerance(line_on_mujoco, "trajectory", 0.0)
    return [
        check(
            "pair/fig3_3/mujoco/trajectory",
            4,
            "Fig 3.3 line: MuJoCo vs standalone tilt",
            d / amplitude,
            tol,
            why + "; no yaw, so no zero-order-hold lag; measured: max |θ_y − θ_y,standalone| / A "
            "over 8 s",
            subject=Subject(NAME, "mujoco", "trajectory", variant="ball_yaw", controller="pd",
                            amplitude_deg=AMPLITUDE_DEG, period=PERIOD_S, case=NAME),
        )
    ]


def evaluate(ctx: Context, results: Results, staged: list[Check]) -> Findings:
    line = fig3_3(ctx.engines, twin_params=ctx.twin_params, params=ctx.params)
    d = line.get("standalone_max_difference_rad")
    claims = [] if d is None else [ctx.claim(  # the claim is the standalone model's
        "The 3D model on a straight line gives the planar model's attitude",
        "§3.4, Fig 3.3",
        "confirmed" if d < REDUCTION_TOL_RAD else "contradicted",
        f"max |θ_3D − φ_2D| = {d:.2e} rad at rtol 1e-5 (PD 1000/50, 8° line); "
        "tests: ≤ 1e-8 at tight tolerance",
        thesis_specific=False,
    )]  # fmt: skip
    return Findings(
        checks=line_check(line),
        claims=claims,
        metrics={"fig3_3": {k: v for k, v in line.items() if k.endswith("_rad")}},
        figures=[lambda add: _figure(line, add)],
    )


def _figure(line: dict, add: AddFigure) -> None:
    fig, ((a, b, c),) = new_figure(3)
    t = line["times"]
    a.plot(t, np.degrees(line["reference"]), label="reference", **REFERENCE)
    a.plot(t, np.degrees(line["planar"]), label="planar model (2.19)", **PLANAR)
    for engine in ("standalone", "mujoco"):
        if engine in line:
            a.plot(t, np.degrees(line[engine]), label=f"3D, {engine}", **style(engine))
            b.semilogy(
                t, np.abs(line[engine] - line["planar"]) + 1e-16, label=None, **style(engine)
            )
    if "mujoco" in line and "standalone" in line:
        c.plot(t, np.degrees(line["mujoco"] - line["standalone"]), label=None, **style("mujoco"))
    a.set(xlabel="time (s)", ylabel="tilt θ_y (deg)", title="accelerate-then-stop line, PD 1000/50")
    b.set(xlabel="time (s)", ylabel="|θ_3D − φ_2D| (rad)", title="each 3D engine − planar")
    c.set(xlabel="time (s)", ylabel="θ_y difference (deg)", title="MuJoCo − standalone")
    legend_below(fig)
    add(
        "fig3_3.png",
        "Fig 3.3: the 3D models on a straight line against the planar model, and MuJoCo against "
        "the standalone model.",
        "claims",
        fig,
    )
