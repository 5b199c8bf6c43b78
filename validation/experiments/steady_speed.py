"""§4.3.5: the steady speed at T = 5.56 s, A = 12.33° (the thesis's 1.838 m/s calculated against
1.832 m/s simulated), with the damping D_v varied (erratum E6), its sensitivity to I_r and D_v,
and the claim that the steady radius and speed do not depend on the start-up time.

The thesis's relation: in steady state the ball circles once per reference period, so
v = 2π R / T ("radius a linear function of velocity, with period as the proportion constant");
with the radius read off its Fig 4.13 it gets 1.838 m/s against the simulated 1.832 m/s. Here
the same relation is evaluated with the simulated radius, next to the simulated mean speed, for
each D_v. A quasi-static estimate (the system COM as a pendulum over the contact, rotational
inertia neglected) gives R without simulation:
R = e + g e / (h Ω²), e = m_b l sin A / M, h = (m_b (r + l cos A) + m_r r) / M.
"""

from __future__ import annotations

import math

from ballbot.model import BallbotParams
from ballbot.model.params import DEFAULT_DAMPING

from ..experiment import (
    AddFigure,
    Context,
    Findings,
    Section,
    cell,
    circle_duration,
    overrides_of,
)
from ..figures import MARKER, legend_below, new_figure, style
from ..pairs import pair_checks
from ..records import Check, Claim, Result, Results, Run
from ..scenarios import Scenario

NAME = "speed"
STARTUP = "startup"  # the start-up runs' family
PERIOD_S = 5.56
AMPLITUDE_DEG = 12.33
THESIS_CALCULATED_MPS = 1.838
THESIS_SIMULATED_MPS = 1.832
#: the claim holds when the simulated speed is within 1 % of the thesis's simulated one
SPEED_CLAIM_REL = 0.01
#: "independent of startup time": radius and speed within 1 % between t_setup 5 s and 15 s
STARTUP_REL = 1e-2
#: (t_setup, the run's length beyond the circle runs') of the two start-up runs
STARTUP_RUNS = ((5.0, 0.0), (15.0, 5.0))
#: the I_r of the CMU planar simulation for the thesis's robot (rshum19/ballbot_ctrl_sim,
#: models/get_ballbot2D_model_params.m): the other side of the thesis's I_r question (erratum E7)
CMU_I_R = 0.0174  # kg m²
#: N m s/rad: none, the default, erratum E6's CMU value
SENSITIVITY_D_V = (0.0, DEFAULT_DAMPING, 3.68)


def dv_values(level: str) -> tuple[float, ...]:
    """The D_v values run at ``level`` (MuJoCo runs the default one)."""
    return SENSITIVITY_D_V[:2] if level == "quick" else SENSITIVITY_D_V


def runs(ctx: Context) -> list[Run]:
    out = []
    for dv in dv_values(ctx.level):
        case = f"{NAME}/Dv{dv:g}"
        engines = ctx.engines if dv == DEFAULT_DAMPING and "mujoco" in ctx.engines else (
            "standalone",)  # fmt: skip
        for engine in engines:
            s = Scenario(f"{case}/{engine}", engine=engine, amplitude_deg=AMPLITUDE_DEG,
                         period=PERIOD_S, duration=60.0 if ctx.level != "quick" else 40.0,
                         params={"D_v": dv})  # fmt: skip
            out.append(Run(ctx.scenario(s), NAME, case))
    duration = circle_duration(ctx.level)
    for t_setup, longer in STARTUP_RUNS:
        s = Scenario(f"{STARTUP}/t_setup{t_setup:g}", t_setup=t_setup, duration=duration + longer,
                     sample_rate=50.0)  # fmt: skip
        out.append(Run(ctx.scenario(s), STARTUP))
    return out


def steady_speed(results: Results, params: BallbotParams | None = None) -> dict:
    """The §4.3.5 table (module docstring): one row per steady run, the thesis's numbers and
    the quasi-static estimate."""
    T, A = PERIOD_S, math.radians(AMPLITUDE_DEG)
    p = params or BallbotParams.thesis()
    M = p.m_b + p.m_r
    e = p.m_b * p.l * math.sin(A) / M
    h = (p.m_b * (p.r + p.l * math.cos(A)) + p.m_r * p.r) / M
    omega = 2 * math.pi / T
    R_qs = e + p.g * e / (h * omega**2)
    rows = []
    for r in results.where(NAME):
        s = r.steady_figures
        if s is None:
            continue
        rows.append(
            {
                "case": r.name,
                "D_v": r.scenario.params.get("D_v"),
                "engine": r.scenario.engine,
                "radius_m": s.radius_m,
                "speed_simulated_mps": s.speed_mps,
                "speed_from_relation_mps": 2 * math.pi * s.radius_m / T,
                "steady": s.steady,
                "not_steady_reason": s.not_steady_reason,
            }
        )
    return {
        "period_s": T,
        "amplitude_deg": AMPLITUDE_DEG,
        "thesis_calculated_mps": THESIS_CALCULATED_MPS,
        "thesis_simulated_mps": THESIS_SIMULATED_MPS,
        # the thesis's two numbers are for its robot only (Table 3.3)
        "thesis_applicable": p == BallbotParams.thesis(),
        "rows": rows,
        "quasi_static": {"radius_m": R_qs, "speed_mps": omega * R_qs, "e_m": e, "h_m": h},
    }


def speed_sensitivity(params: BallbotParams | None = None, duration: float = 60.0) -> dict:
    """Sensitivity of the §4.3.5 steady speed (3D ID on ball_yaw, the standalone model) to I_r
    and to D_v, one at a time from ``params`` (default Table 3.3).

    I_r: the set's value, the hollow-sphere 2/3 m_r r², the solid-sphere 2/5 m_r r² and, for
    the thesis's robot, the CMU file's 0.0174; D_v: :data:`SENSITIVITY_D_V`. Each row gives the
    speed, its change from the set's own and the elasticity (Δv/v)/(Δp/p) (None where p = 0).
    About 0.1 s a run on the compiled path. Reproduce: ``python -c "from
    ballbot.validation.experiments.steady_speed import speed_sensitivity;
    print(speed_sensitivity())"``.
    """
    from ..scenarios import run_scenario

    p = params or BallbotParams.thesis()
    robot = overrides_of(p)

    def run(overrides):
        s = Scenario(
            "sensitivity",
            amplitude_deg=AMPLITUDE_DEG,
            period=PERIOD_S,
            duration=duration,
            params={**robot, **overrides},
        )
        r = Result.from_entry(Run(s, "sensitivity"), run_scenario(s))
        st = r.steady
        if st is None:
            return r.status, None, None, None
        return r.status, st.speed_mps, st.radius_m, st.steady

    status, v0, R0, steady0 = run({})
    cases = [("I_r", p.I_r, "the set's value")]
    if p == BallbotParams.thesis():
        cases.append(("I_r", CMU_I_R, "CMU planar simulation's value"))
    cases += [
        ("I_r", 2 / 3 * p.m_r * p.r**2, "hollow sphere 2/3 m_r r²"),
        ("I_r", 2 / 5 * p.m_r * p.r**2, "solid sphere 2/5 m_r r²"),
    ]
    cases += [("D_v", dv, "") for dv in SENSITIVITY_D_V]
    rows = []
    for name, value, label in cases:
        base_value = getattr(p, name)
        if value == base_value:
            st, v, R, steady = status, v0, R0, steady0
        else:
            st, v, R, steady = run({name: value})
        ok = v is not None and v0 is not None
        rel_p = (value - base_value) / base_value if base_value else None
        rows.append(
            {
                "parameter": name,
                "value": value,
                "label": label or ("the set's value" if value == base_value else ""),
                "status": st,
                "speed_mps": v,
                "radius_m": R,
                "steady": steady,
                "delta_speed_mps": v - v0 if ok else None,
                "relative_change": (v - v0) / v0 if ok else None,
                "elasticity": ((v - v0) / v0) / rel_p if ok and rel_p else None,
            }
        )
    return {
        "period_s": PERIOD_S,
        "amplitude_deg": AMPLITUDE_DEG,
        "duration_s": duration,
        "base": {"I_r": p.I_r, "D_v": p.D_v, "speed_mps": v0, "radius_m": R0, "steady": steady0},
        "rows": rows,
    }


def claims(ctx: Context, results: Results, speed: dict) -> list[Claim]:
    out = []
    base = next((r for r in speed["rows"]
                 if r["engine"] == "standalone" and r["D_v"] == DEFAULT_DAMPING), None)  # fmt: skip
    if base:
        v = base["speed_simulated_mps"]
        out.append(ctx.claim(
            "Steady speed at T = 5.56 s, A = 12.33°: 1.838 m/s calculated, 1.832 m/s simulated",
            "§4.3.5",
            "confirmed"
            if abs(v - THESIS_SIMULATED_MPS) / THESIS_SIMULATED_MPS < SPEED_CLAIM_REL
            else "contradicted",
            f"simulated {v:.4f} m/s, from v = 2πR/T "
            f"{base['speed_from_relation_mps']:.4f} m/s (D_v = {DEFAULT_DAMPING:g}); "
            f"{(v - THESIS_SIMULATED_MPS) / THESIS_SIMULATED_MPS:+.1%} against the thesis's 1.832; "
            "see the D_v table",
        ))  # fmt: skip
    early, late = (results.one(STARTUP, "standalone", t_setup=t) for t, _ in STARTUP_RUNS)
    s5 = early.steady_figures if early else None
    s15 = late.steady_figures if late else None
    if s5 and s15:
        dr = abs(s5.radius_m - s15.radius_m) / s15.radius_m
        dv = abs(s5.speed_mps - s15.speed_mps) / s15.speed_mps
        out.append(ctx.claim(
            "Steady radius and speed do not depend on the start-up time",
            "§4.3.5",
            "confirmed" if max(dr, dv) < STARTUP_REL else "contradicted",
            f"t_setup 5 s vs 15 s: radius differs by {dr:.2e}, speed by {dv:.2e} (relative)",
            thesis_specific=False,
        ))  # fmt: skip
    return out


def evaluate(ctx: Context, results: Results, staged: list[Check]) -> Findings:
    speed = steady_speed(results, ctx.params)
    speed["sensitivity"] = speed_sensitivity(ctx.params)  # standalone, about 1 s
    return Findings(
        checks=pair_checks(results.where(NAME)),
        claims=claims(ctx, results, speed),
        metrics={"steady_speed": speed},
        sections=[Section(
            "speed",
            "Steady speed at T = 5.56 s, A = 12.33° (§4.3.5)",
            ["case", "D_v", "engine", "radius (m)", "simulated speed (m/s)", "v = 2πR/T (m/s)",
             "steady"],
            rows(speed),
        )],
        figures=[lambda add: _figure(speed, add)],
    )



def rows(speed: dict) -> list[list[str]]:
    """The report's rows: the runs, the thesis's numbers, the sensitivity, the estimate."""
    out = [
        [
            r["case"],
            cell(r["D_v"]),
            r["engine"],
            cell(r["radius_m"]),
            f"{r['speed_simulated_mps']:.4f}",
            f"{r['speed_from_relation_mps']:.4f}",
            "yes" if r.get("steady") else f"NO: {r.get('not_steady_reason', '')}",
        ]
        for r in speed["rows"]
    ]
    label = "thesis" if speed.get("thesis_applicable", True) else (
        "thesis (its own robot): not applicable")  # fmt: skip
    out.append([label, "?", "MATLAB", "–", f"{THESIS_SIMULATED_MPS}", f"{THESIS_CALCULATED_MPS}",
                "–"])  # fmt: skip
    out += sensitivity_rows(speed.get("sensitivity"))
    qs = speed["quasi_static"]
    out.append(["quasi-static pendulum estimate", "0", "formula", cell(qs["radius_m"]), "–",
                f"{qs['speed_mps']:.4f}", "–"])  # fmt: skip
    return out


def sensitivity_rows(sens: dict | None) -> list[list[str]]:
    """The sensitivity's rows (:func:`speed_sensitivity`): I_r and D_v varied one at a time from
    the set's values (the set's own row is the speed/Dv… row of the set's D_v)."""
    out = []
    for r in (sens or {}).get("rows", []):
        if r["label"] == "the set's value":
            continue
        assert sens is not None  # it has rows
        speed = r["speed_mps"]
        out.append(
            [
                f"sensitivity: {r['parameter']} = {r['value']:.4g} {r['label']}".strip(),
                cell(r["value"] if r["parameter"] == "D_v" else sens["base"]["D_v"]),
                "standalone",
                cell(r["radius_m"]),
                "–" if speed is None else f"{speed:.4f} ({r['relative_change']:+.2%})",
                "–",
                "yes" if r.get("steady") else "NO",
            ]
        )
    return out


def _figure(speed: dict, add: AddFigure) -> None:
    rows = sorted(speed["rows"], key=lambda r: (r["engine"], r["D_v"]))
    if not rows:
        return
    fig, ((ax,),) = new_figure(1, width=7.0, height=3.6)
    for engine in ("standalone", "mujoco"):
        mine = [r for r in rows if r["engine"] == engine]
        if not mine:
            continue
        dv = [r["D_v"] for r in mine]
        engine_style = style(engine)
        ax.plot(
            dv,
            [r["speed_simulated_mps"] for r in mine],
            ls="none",
            marker=MARKER[engine],
            ms=8 if engine == "mujoco" else 6,
            mew=2,
            color=engine_style["color"],
            mfc="none" if engine == "standalone" else engine_style["color"],
            label=f"simulated mean speed, {engine}",
        )
        ax.plot(
            dv,
            [r["speed_from_relation_mps"] for r in mine],
            ls="none",
            marker="^" if engine == "standalone" else "1",
            ms=7,
            color=engine_style["color"],
            alpha=0.6,
            label=f"v = 2πR/T (its R), {engine}",
        )
    if speed.get("thesis_applicable", True):  # the thesis's numbers are for its robot only
        ax.axhline(THESIS_SIMULATED_MPS, color="k", lw=0.8, ls=":", label="thesis simulated 1.832")
        ax.axhline(THESIS_CALCULATED_MPS, color="0.5", lw=0.8, ls="--",
                   label="thesis calculated 1.838")  # fmt: skip
    ax.set(xlabel="D_v (N m s/rad)", ylabel="steady speed (m/s)", title="T = 5.56 s, A = 12.33°")
    legend_below(fig, ncol=3)
    add(
        "steady_speed.png",
        "§4.3.5: steady speed at T = 5.56 s, A = 12.33° at each damping D_v simulated (markers "
        "only: three D_v values are no trend).",
        "speed",
        fig,
    )
