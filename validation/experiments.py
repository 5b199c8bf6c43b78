"""The thesis's experiments as named scenarios, at three levels of resolution, and what is
derived from them: closed-loop engine checks (stage 4), the steady-speed relation (§4.3.5) and
the table of the thesis's claims.

Levels: ``quick`` (the test suite's: short runs, a 2 × 2 grid), ``default`` (``make report``:
every experiment, thesis grids at 3° × 2 s (ball_yaw) and 3° × 5 s (IMD)), ``full`` (the
thesis grids at 1° × 1 s on both engines).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import solve_ivp

from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.controllers import DEFAULT_GAINS, Gains, PDController
from ballbot.model.params import DEFAULT_DAMPING
from ballbot.model.planar import PlanarModel
from ballbot.model.references import LineReference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator

from .checks import INSTANT_KEYS
from .pairs import HORIZON_S, tilt_difference
from .scenarios import Scenario

if TYPE_CHECKING:
    from ballbot.mjcf import MuJoCoSimulator

LEVELS = ("quick", "default", "full")

# Thesis gain sets (Figs 4.4–4.7): (Kp, Kd) of the pure PD controller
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
#: the inverse-dynamics controllers' (kp, kd): their defaults (model.controllers.DEFAULT_GAINS)
ID_GAINS = {name: (DEFAULT_GAINS[name].kp, DEFAULT_GAINS[name].kd) for name in ("id25", "id3d")}
THESIS_RANGES = {"ball_yaw": ((3, 15), (2, 10)), "imd": ((1, 10), (5, 20))}  # (A deg), (T s)


@dataclass(frozen=True)
class Plan:
    level: str
    engines: tuple[str, ...]
    duration: float  # circle runs: t_setup 10 s + settle 10 s + steady window
    tracking_pd: dict
    amplitudes: tuple[float, ...]
    grid: dict  # variant -> (amplitudes, periods)
    sweep_engines: tuple[str, ...]
    dv_values: tuple[float, ...]


def plan(level: str, engines: tuple[str, ...] = ("standalone", "mujoco")) -> Plan:
    if level not in LEVELS:
        raise ValueError(f"unknown level {level!r}")
    if level == "quick":
        return Plan(
            level,
            engines,
            30.0,
            {"ball_yaw": PD_GAINS["ball_yaw"][:2], "imd": PD_GAINS["imd"][:2]},
            (10.0,),
            {"ball_yaw": ((6.0, 12.0), (3.0, 6.0)), "imd": ((4.0, 8.0), (5.0, 10.0))},
            engines,
            (0.0, 0.5),
        )
    if level == "default":
        return Plan(
            level,
            engines,
            40.0,
            PD_GAINS,
            (10.0, 15.0),
            {
                "ball_yaw": ((3.0, 6.0, 9.0, 12.0, 15.0), (2.0, 4.0, 6.0, 8.0, 10.0)),
                "imd": ((1.0, 4.0, 7.0, 10.0), (5.0, 10.0, 15.0, 20.0)),
            },
            engines,
            SENSITIVITY_D_V,
        )
    grid = {
        v: (tuple(float(a) for a in range(a0, a1 + 1)), tuple(float(t) for t in range(t0, t1 + 1)))
        for v, ((a0, a1), (t0, t1)) in THESIS_RANGES.items()
    }
    return Plan(level, engines, 60.0, PD_GAINS, (10.0, 15.0), grid, engines, SENSITIVITY_D_V)


def scenarios(
    p: Plan, twin_params: dict | None = None, robot: dict | None = None
) -> list[Scenario]:
    """Every closed-loop scenario of the plan (names are unique and readable); ``twin_params``
    overrides parameters in the MJCF twin only (a deliberately wrong twin); ``robot`` overrides
    Table 3.3 in every scenario (another robot: ``validate --params NAME``), under the
    scenario's own overrides (the D_v of the steady-speed runs)."""
    out = _scenarios(p)
    if robot:
        out = [s.with_(params={**robot, **s.params}) for s in out]
    return [s.for_twin(twin_params) for s in out]


def _scenarios(p: Plan) -> list[Scenario]:
    out: list[Scenario] = []
    # Fig 4.3: spiral-out to a circle, A = 10°, T = 5 s, 3D ID, 60 s (the headline, kept whole)
    for variant in ("ball_yaw", "imd"):
        for engine in p.engines:
            out.append(
                Scenario(
                    f"fig4_3/{variant}/{engine}",
                    engine=engine,
                    variant=variant,
                    duration=60.0 if p.level != "quick" else 30.0,
                    keep_trajectory=variant == "ball_yaw",
                )
            )
        if "mujoco" in p.engines:
            out.append(
                Scenario(
                    f"fig4_3/{variant}/mujoco-freebody",
                    engine="mujoco",
                    variant=variant,
                    mujoco_form="freebody",
                    duration=60.0 if p.level != "quick" else 30.0,
                    keep_trajectory=variant == "ball_yaw",
                )
            )
        if "mujoco" in p.engines and variant == "imd":
            out.append(
                Scenario(
                    "fig4_3/imd/mujoco-frictionloss",
                    engine="mujoco",
                    variant="imd",
                    mujoco_imd="frictionloss",
                    mujoco_integrator="RK4",
                    duration=60.0 if p.level != "quick" else 30.0,
                )
            )
            # the soft damper of the 0.3.0 files: measured for the forms table, never checked
            # (pairs.MEASURED_ONLY), so that a user sees what a soft IMD costs
            out.append(
                Scenario(
                    "fig4_3/imd/mujoco-damper",
                    engine="mujoco",
                    variant="imd",
                    mujoco_imd="damper",
                    duration=60.0 if p.level != "quick" else 30.0,
                )
            )
    # Figs 4.4–4.11: tracking error per controller × model × amplitude, T = 5 s
    for variant, gains in p.tracking_pd.items():
        for kp, kd in gains:
            out.append(
                Scenario(
                    f"tracking/{variant}/pd_{kp}_{kd}/A10/standalone",
                    variant=variant,
                    controller="pd",
                    kp=kp,
                    kd=kd,
                    duration=p.duration,
                    sample_rate=50.0,
                )
            )
    for variant in ("ball_yaw", "imd"):
        for ctrl, (kp, kd) in ID_GAINS.items():
            for A in p.amplitudes:
                engines = p.engines if p.level != "quick" else ("standalone",)
                for engine, kw in sweep_forms(variant, engines):
                    out.append(
                        Scenario(
                            f"tracking/{variant}/{ctrl}/A{A:g}/{engine}",
                            variant=variant,
                            controller=ctrl,
                            kp=kp,
                            kd=kd,
                            amplitude_deg=A,
                            duration=p.duration,
                            sample_rate=50.0,
                            **kw,
                        )
                    )
    # Figs 4.12–4.14: yaw rate, radius and speed vs amplitude and period (3D ID)
    out += grid_scenarios(p.grid, p.sweep_engines)
    # §4.3.5 steady speed at T = 5.56 s, A = 12.33°, with the damping D_v varied (erratum E6)
    for dv in p.dv_values:
        for engine in (
            ("standalone", "mujoco") if (dv == 0.5 and "mujoco" in p.engines) else ("standalone",)
        ):
            out.append(
                Scenario(
                    f"speed/Dv{dv:g}/{engine}",
                    engine=engine,
                    amplitude_deg=12.33,
                    period=5.56,
                    duration=60.0 if p.level != "quick" else 40.0,
                    params={"D_v": dv},
                )
            )
    # §4.3.5: "radius and velocity are independent of startup time"
    out.append(Scenario("startup/t_setup5", t_setup=5.0, duration=p.duration, sample_rate=50.0))
    out.append(
        Scenario("startup/t_setup15", t_setup=15.0, duration=p.duration + 5.0, sample_rate=50.0)
    )
    return out


def grid_scenarios(grid: dict, engines: tuple[str, ...]) -> list[Scenario]:
    """The ``sweep/{variant}/{engine}/A{A}/T{T}`` scenarios of a grid (variant -> (amplitudes,
    periods)): 3D ID circles, each long enough for the steady window (Figs 4.12–4.14)."""
    out = []
    for variant, (amps, periods) in grid.items():
        for engine, kw in sweep_forms(variant, engines):
            for A in amps:
                for T in periods:
                    out.append(
                        Scenario(
                            f"sweep/{variant}/{engine}/A{A:g}/T{T:g}",
                            variant=variant,
                            amplitude_deg=A,
                            period=T,
                            duration=20.0 + 2 * T,
                            sample_rate=20.0,
                            **kw,
                        )
                    )
    return out


def sweep_forms(variant: str, engines: tuple[str, ...]):
    """(label, Scenario fields) of the forms a sweep or tracking run uses: each engine, and for
    the IMD on MuJoCo both hard forms: the shipped file (its contact pair) and the frictionloss
    IMD under RK4."""
    for engine in engines:
        yield engine, {"engine": engine}
        if engine == "mujoco" and variant == "imd":
            yield (
                "mujoco-frictionloss",
                {
                    "engine": "mujoco",
                    "mujoco_imd": "frictionloss",
                    "mujoco_integrator": "RK4",
                },
            )


# -- Fig 3.3: 2D vs 3D on an accelerate-then-stop line ------------------------------------------


def fig3_3(
    engines=("standalone", "mujoco"), rtol: float = 1e-5, twin_params=None, params=None
) -> dict:
    """Pure PD (1000, 50) on a line along +x (A = 8°, T = 4 s), 3D engines vs the planar model
    (``twin_params``: MJCF-only overrides, as for :func:`scenarios`; ``params``: the robot,
    default Table 3.3)."""
    p = params or BallbotParams.thesis()
    gains = Gains(1000.0, 50.0)
    ref = LineReference(math.radians(8.0), 4.0)
    duration = 8.0
    runs = {}
    for engine in engines:
        controller = PDController(gains, True)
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
        runs[engine] = sim.run(duration)
    times = runs[engines[0]].times
    plane = PlanarModel(p)

    def rhs(t, s):
        r = ref(t)
        tau_w = gains.kp * (r.theta[1] - s[0]) + gains.kd * (r.theta_dot[1] - s[2])
        return plane.derivative(s, -tau_w, axis=1)

    sol = solve_ivp(
        rhs, (0, duration), np.zeros(4), t_eval=times, method="DOP853", rtol=1e-11, atol=1e-13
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


# -- derived results ------------------------------------------------------------------------------


def _steady(results, name):
    r = results.get(name)
    return r["steady"] if r and r.get("status") == "ok" and r.get("steady") else None


def steady_speed(results: dict, params: BallbotParams | None = None) -> dict:
    """§4.3.5 at T = 5.56 s, A = 12.33°.

    The thesis's relation: in steady state the ball circles once per reference period, so
    v = 2π R / T ("radius a linear function of velocity, with period as the proportion
    constant"); with the radius read off its Fig 4.13 it gets 1.838 m/s against the simulated
    1.832 m/s. Here the same relation is evaluated with the simulated radius, next to the
    simulated mean speed, for each D_v. A quasi-static estimate (the system COM as a pendulum
    over the contact, rotational inertia neglected) gives R without simulation:
    R = e + g e / (h Ω²), e = m_b l sin A / M, h = (m_b (r + l cos A) + m_r r) / M.
    """
    T, A = 5.56, math.radians(12.33)
    p = params or BallbotParams.thesis()
    M = p.m_b + p.m_r
    e = p.m_b * p.l * math.sin(A) / M
    h = (p.m_b * (p.r + p.l * math.cos(A)) + p.m_r * p.r) / M
    omega = 2 * math.pi / T
    R_qs = e + p.g * e / (h * omega**2)
    rows = []
    for name, r in results.items():
        if not name.startswith("speed/") or r.get("status") != "ok" or not r.get("steady"):
            continue
        s = r["steady"]
        rows.append(
            {
                "case": name,
                "D_v": r["scenario"]["params"].get("D_v"),
                "engine": r["scenario"]["engine"],
                "radius_m": s["radius_m"],
                "speed_simulated_mps": s["speed_mps"],
                "speed_from_relation_mps": 2 * math.pi * s["radius_m"] / T,
                "steady": s.get("steady"),
                "not_steady_reason": s.get("not_steady_reason", ""),
            }
        )
    return {
        "period_s": T,
        "amplitude_deg": 12.33,
        "thesis_calculated_mps": 1.838,
        "thesis_simulated_mps": 1.832,
        # the thesis's two numbers are for its robot only (Table 3.3)
        "thesis_applicable": p == BallbotParams.thesis(),
        "rows": rows,
        "quasi_static": {"radius_m": R_qs, "speed_mps": omega * R_qs, "e_m": e, "h_m": h},
    }


#: the I_r of the CMU planar simulation for the thesis's robot (rshum19/ballbot_ctrl_sim,
#: models/get_ballbot2D_model_params.m): the other side of the thesis's I_r question (erratum E7)
CMU_I_R = 0.0174  # kg m²
SENSITIVITY_D_V = (
    0.0,
    DEFAULT_DAMPING,
    3.68,
)  # N m s/rad: none, the default, erratum E6's CMU value


def speed_sensitivity(params: BallbotParams | None = None, duration: float = 60.0) -> dict:
    """Sensitivity of the §4.3.5 steady speed (T = 5.56 s, A = 12.33°, 3D ID on ball_yaw, the
    standalone model) to I_r and to D_v, one at a time from ``params`` (default Table 3.3).

    I_r: the set's value, the hollow-sphere 2/3 m_r r², the solid-sphere 2/5 m_r r² and, for
    the thesis's robot, the CMU file's 0.0174; D_v: :data:`SENSITIVITY_D_V`. Each row gives the
    speed, its change from the set's own and the elasticity (Δv/v)/(Δp/p) (None where p = 0).
    About 0.1 s a run on the compiled path. Reproduce: ``python -c "from
    ballbot.validation.experiments import speed_sensitivity; print(speed_sensitivity())"``.
    """
    from .scenarios import run_scenario

    p = params or BallbotParams.thesis()
    robot = {k: v for k, v in p.to_dict().items() if BallbotParams.thesis().to_dict()[k] != v}

    def run(overrides):
        s = Scenario(
            "sensitivity",
            amplitude_deg=12.33,
            period=5.56,
            duration=duration,
            params={**robot, **overrides},
        )
        r = run_scenario(s)
        st = r.get("steady") or {}
        return r["status"], st.get("speed_mps"), st.get("radius_m"), st.get("steady")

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
        "period_s": 5.56,
        "amplitude_deg": 12.33,
        "duration_s": duration,
        "base": {"I_r": p.I_r, "D_v": p.D_v, "speed_mps": v0, "radius_m": R0, "steady": steady0},
        "rows": rows,
    }


def sweep_grids(results: dict, variants, engines, keys) -> dict:
    """``{"variant/form": {amplitudes_deg, periods_s, key: values[A, T] for each key}}`` for every
    variant and form (:func:`sweep_forms`) of ``engines`` that has sweep results (NaN where a
    run failed)."""
    grids = {}
    for variant in variants:
        for engine, _ in sweep_forms(variant, tuple(engines)):
            if not any(name.startswith(f"sweep/{variant}/{engine}/") for name in results):
                continue
            entry: dict = {}
            for key in keys:
                amps, periods, grid = sweep_grid(results, variant, engine, key)
                entry.update(amplitudes_deg=amps, periods_s=periods)
                entry[key] = grid
            grids[f"{variant}/{engine}"] = entry
    return grids


def sweep_grid(results: dict, variant: str, engine: str, key: str):
    """(amplitudes, periods, values[A, T]) of a sweep; NaN where the run failed."""
    cells = {}
    for name, r in results.items():
        if not name.startswith(f"sweep/{variant}/{engine}/"):
            continue
        sc = r["scenario"]
        value = r["steady"][key] if r.get("status") == "ok" and r.get("steady") else math.nan
        cells[(sc["amplitude_deg"], sc["period"])] = value
    amps = sorted({a for a, _ in cells})
    periods = sorted({t for _, t in cells})
    grid = np.array([[cells.get((a, t), math.nan) for t in periods] for a in amps])
    return amps, periods, grid


def _err(results, name):
    s = _steady(results, name)
    return None if s is None else s["attitude_error_rms_deg"]


NOT_APPLICABLE = "not applicable"


def claims(
    results: dict,
    checks: list[dict],
    fig33: dict,
    speed: dict,
    residuals: dict,
    robot: str | None = None,
    params=None,
) -> list[dict]:
    """The thesis's claims and what this project measures for each.

    ``robot``: the name of the parameter set validated when it is not the thesis's. The claims
    about the thesis's robot (its numbers, its gains' outcomes: §4.3, Figs 4.4–4.14) are then
    "not applicable" (the measurement is still shown); the claims about the model and the
    method (§3.3, §3.4, independence of the start-up time) are judged as for the thesis.
    """
    out = []

    def add(claim, source, verdict, evidence, runs=(), thesis_specific=True):
        """``runs``: the scenarios the evidence rests on; those not steady are named."""
        unsteady = [n for n in runs if (_steady(results, n) or {}).get("steady") is False]
        if unsteady:
            evidence += "; not steady (figures over the window, not a steady state): " + ", ".join(
                unsteady
            )
        if robot is not None and thesis_specific:
            evidence = (
                f"{NOT_APPLICABLE} (parameters: {robot}): a claim about the thesis's robot "
                f"(Table 3.3); measured for {robot}, {verdict} would be the verdict: {evidence}"
            )
            verdict = NOT_APPLICABLE
        out.append({"claim": claim, "source": source, "verdict": verdict, "evidence": evidence})

    d = fig33.get("standalone_max_difference_rad")
    add(
        "The 3D model on a straight line gives the planar model's attitude",
        "§3.4, Fig 3.3",
        "confirmed" if d is not None and d < 1e-6 else "contradicted",
        f"max |θ_3D − φ_2D| = {d:.2e} rad at rtol 1e-5 (PD 1000/50, 8° line); "
        "tests: ≤ 1e-8 at tight tolerance",
        thesis_specific=False,
    )
    joint = residuals.get("max_constraint_residual")
    add(
        "Constraint errors never grew beyond 1e-10",
        "§3.3",
        "contradicted" if joint is not None and joint > 1e-10 else "confirmed",
        f"max constraint residual {joint:.2e} in the Fig 4.3 run at the thesis's rtol 1e-5 (scipy's RMS "
        "error norm; MATLAB's max norm is up to √26 stricter); ≤ 1e-10 at rtol 1e-7 (tests)",
        thesis_specific=False,
    )
    pd = [
        (k, _err(results, f"tracking/ball_yaw/pd_{k[0]}_{k[1]}/A10/standalone"))
        for k in PD_GAINS["ball_yaw"]
    ]
    pd = [(k, v) for k, v in pd if v is not None]
    if pd:
        add(
            "Pure PD leaves a steady attitude error that shrinks with gain but never vanishes",
            "§4.3.1, Figs 4.4–4.7",
            # "never vanishes": every steady error stays far above the integrator's ~1e-7 deg
            "confirmed"
            if all(v > 1e-4 for _, v in pd)
            and all(a > b for (_, a), (_, b) in itertools.pairwise(pd))
            else "contradicted",
            "ball_yaw rms error: " + ", ".join(f"{k[0]}/{k[1]}: {v:.3g}°" for k, v in pd),
        )
    by_pd = _err(results, "tracking/ball_yaw/pd_1000_50/A10/standalone")
    imd_pd = _err(results, "tracking/imd/pd_1000_50/A10/standalone")
    if by_pd is not None and imd_pd is not None:
        add(
            "Under PD the ball-yaw model tracks slightly better than the IMD at the same Kp",
            "§4.3.1",
            "confirmed" if by_pd < imd_pd else "contradicted",
            f"PD 1000/50 rms: ball_yaw {by_pd:.3g}°, IMD {imd_pd:.3g}°",
        )
    id3 = _err(results, "tracking/ball_yaw/id3d/A10/standalone")
    if id3 is not None:
        # the lag of the tilt loop with the body's inertia about x (Table 3.3: 12.59 kg m²)
        w, I = 2 * math.pi / 5, (params or BallbotParams.thesis()).I_b[0]
        lag = 10 * w**2 / abs(1000 / I - w**2 + 1j * w * 200 / I)
        add(
            "3D inverse dynamics on ball_yaw: the attitude error converges to zero",
            "§4.3.3, Fig 4.10",
            "contradicted",
            f"steady rms {id3:.3g}° at A = 10°: the lag of a PD-driven double integrator without "
            f"feed-forward, predicted {lag:.3g}°; with the optional feed-forward it drops tenfold (tests)",
        )
    for A in (10.0, 15.0):
        a3, a25 = (
            _err(results, f"tracking/imd/id3d/A{A:g}/standalone"),
            _err(results, f"tracking/imd/id25/A{A:g}/standalone"),
        )
        if a3 is not None and a25 is not None:
            add(
                f"IMD under 3D ID tracks worse than under 2.5D ID (A = {A:g}°)",
                "§4.3.3, Figs 4.9, 4.11",
                "confirmed" if a3 > a25 else "contradicted",
                f"rms: 3D ID {a3:.3g}°, 2.5D ID {a25:.3g}° — both large; the cause measured here is the "
                "world-frame tilt rate in the D term of a yawing body"
                + (
                    " (with --tilt-rate swing 3D ID tracks to 0.17°, tests)"
                    if robot is None
                    else ""
                ),
                runs=[f"tracking/imd/{c}/A{A:g}/standalone" for c in ("id3d", "id25")],
            )
    b3 = _err(results, "tracking/ball_yaw/id3d/A10/standalone")
    b25 = _err(results, "tracking/ball_yaw/id25/A10/standalone")
    if b3 is not None and b25 is not None:
        add(
            "On ball_yaw 3D ID tracks better than 2.5D ID",
            "§4.3.3",
            "confirmed" if b3 < b25 else "contradicted",
            f"rms at A = 10°: 3D ID {b3:.3g}°, 2.5D ID {b25:.3g}° (2.5D gains 80/16 = the 3D gains "
            "/ Table 3.3's I_b,xx, 12.59 kg m²)",
        )
    amps, periods, yaw = sweep_grid(results, "imd", "standalone", "yaw_rate_radps")
    if len(amps) > 1 and len(periods) > 1:
        mag = np.abs(yaw)
        grows_A = bool(np.all(np.diff(mag, axis=0) > 0))
        grows_T = bool(np.all(np.diff(mag, axis=1) > 0))
        add(
            "The yaw rate grows with the period and with the amplitude",
            "§4.3.4, Fig 4.12",
            "confirmed"
            if grows_A and grows_T
            else ("contradicted" if not (grows_A or grows_T) else "partly confirmed"),
            f"IMD |ψ̇| over A {amps[0]:g}–{amps[-1]:g}°, T {periods[0]:g}–{periods[-1]:g} s: grows with A: "
            f"{grows_A}, grows with T: {grows_T}; range {np.nanmin(mag):.3g}–{np.nanmax(mag):.3g} rad/s",
        )
    top = max(
        (
            r.get("max_speed_mps", 0.0)
            for n, r in results.items()
            if n.startswith(("sweep/", "tracking/"))
        ),
        default=0.0,
    )
    add(
        "The example runs reach ball speeds up to 3.5 m/s",
        "§4.3.3",
        "confirmed" if top >= 3.0 else "not reproducible",
        f"highest ball speed over the tracking runs and sweeps: {top:.3g} m/s (the thesis does not say "
        "which run reached 3.5 m/s)",
    )
    rows = {r["case"]: r for r in speed["rows"]}
    base = rows.get("speed/Dv0.5/standalone")
    if base:
        add(
            "Steady speed at T = 5.56 s, A = 12.33°: 1.838 m/s calculated, 1.832 m/s simulated",
            "§4.3.5",
            "confirmed"
            if abs(base["speed_simulated_mps"] - 1.832) / 1.832 < 0.01
            else "contradicted",
            f"simulated {base['speed_simulated_mps']:.4f} m/s, from v = 2πR/T "
            f"{base['speed_from_relation_mps']:.4f} m/s (D_v = 0.5); "
            f"{(base['speed_simulated_mps'] - 1.832) / 1.832:+.1%} against the thesis's 1.832; "
            "see the D_v table",
        )
    s5, s15 = _steady(results, "startup/t_setup5"), _steady(results, "startup/t_setup15")
    if s5 and s15:
        dr = abs(s5["radius_m"] - s15["radius_m"]) / s15["radius_m"]
        dv = abs(s5["speed_mps"] - s15["speed_mps"]) / s15["speed_mps"]
        add(
            "Steady radius and speed do not depend on the start-up time",
            "§4.3.5",
            "confirmed" if max(dr, dv) < 1e-2 else "contradicted",
            f"t_setup 5 s vs 15 s: radius differs by {dr:.2e}, speed by {dv:.2e} (relative)",
            thesis_specific=False,
        )
    return out


def forms_table(results: dict, checks: list[dict], trajectories: dict) -> dict:
    """Tree vs free-body vs standalone: stage-2 errors, Fig 4.3 agreement (steady speed, and the
    tilt over the spiral-out's first 10 s relative to A), constraint quality. The soft IMD
    damper's row is measured only: no check depends on it."""
    rows = []
    for label, prefix, scen in (
        ("tree (ballbot.xml)", "instant_ball_yaw_", "fig4_3/ball_yaw/mujoco"),
        (
            "free-body (ballbot_freebody.xml)",
            "instant_ball_yaw_freebody_",
            "fig4_3/ball_yaw/mujoco-freebody",
        ),
        ("tree IMD, contact pair (ballbot_imd.xml)", "instant_imd_", "fig4_3/imd/mujoco"),
        (
            "tree IMD, frictionloss + RK4",
            "instant_imd_frictionloss_",
            "fig4_3/imd/mujoco-frictionloss",
        ),
        (
            "free-body IMD, damper kv = 3 (ballbot_freebody_imd.xml)",
            None,
            "fig4_3/imd/mujoco-freebody",
        ),
        (
            "tree IMD, soft damper kv = 5 (the 0.3.0 file; measured, not checked)",
            None,
            "fig4_3/imd/mujoco-damper",
        ),
    ):
        inst = [c for c in checks if prefix and c["id"].startswith(prefix)
                and c["id"].removeprefix(prefix) in INSTANT_KEYS]  # fmt: skip
        r = results.get(scen, {})
        if not r:
            continue  # a level or engine set without this form
        variant = scen.split("/")[1]
        a, b = _steady(results, f"fig4_3/{variant}/standalone"), _steady(results, scen)
        amplitude = math.radians(r["scenario"]["amplitude_deg"]) if r.get("scenario") else None
        standalone = results.get(f"fig4_3/{variant}/standalone", {})
        transient = tilt_difference(standalone, r, HORIZON_S) / amplitude if amplitude else None
        rows.append(
            {
                "form": label,
                "fig4_3_transient_over_A": transient
                if transient is not None and math.isfinite(transient)
                else None,
                "instantaneous_max_relative_error": max(
                    (c["details"]["max_relative_error"] for c in inst), default=None
                ),
                "kappa_max": max((c["details"]["kappa_max"] for c in inst), default=None),
                "fig4_3_speed_relative_difference": abs(b["speed_mps"] - a["speed_mps"])
                / a["speed_mps"]
                if a and b
                else None,
                "quality_max": r.get("residuals_max", {}),
            }
        )
    diff = None
    by = trajectories.get("ball_yaw", {})
    if "mujoco" in by and "mujoco-freebody" in by:
        a, b = by["mujoco"], by["mujoco-freebody"]
        i, j = int(np.searchsorted(a.times, 10.0)), int(np.searchsorted(b.times, 10.0))
        diff = {
            "attitude_rad": float(np.linalg.norm(a.attitude[i] - b.attitude[j])),
            "ball_position_m": float(np.linalg.norm(a.p_r[i] - b.p_r[j])),
        }
    return {"rows": rows, "tree_vs_freebody_after_10s": diff}
