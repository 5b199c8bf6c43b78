"""The MJCF twin under the settings people use: integrator × time step × option set, each run
against the standalone thesis model on one thesis scenario (mjcf/README.md's accuracy table).

``option_set`` ``scene`` is the scene file's options (RK4 at 1 ms, elliptic cone, impratio 100,
noslip); ``defaults`` is MuJoCo's own (Euler at 2 ms, pyramidal cone, impratio 1, no noslip),
which is what a robot file included into, or attached to, a scene without options gets. The
integrator and time step are then set on top, so the ``defaults`` rows show what each integrator
does with MuJoCo's contact settings. ``fast`` is the fast scene (scene*_fast.xml: MuJoCo's
defaults with RK4 at 5 ms), one row per variant at its own options.

The IMD also runs in the 0.3.0 file's soft form (``imd="damper"``, kv = 5 N m s/rad), measured
and never checked, so that the table shows what a soft IMD costs next to the shipped pair.

Figures per run (maxima over the run; steady figures over the steady window):
slip speed of the contact point (constraint 2), ball yaw rate (constraint 3), IMD violation
(constraint 4), penetration, and the steady speed, radius and yaw rate against the standalone
run of the same scenario (relative; the ball-yaw body's yaw rate, zero by symmetry, absolute),
and the closed loop's real-time factor (simulated over wall time of the run, controller
included, in its pool worker: the other workers share the machine, so ``ballbot bench`` is
where speed is measured as ratios in one run).
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING

from ballbot.mjcf.names import FAST_INTEGRATOR, FAST_TIMESTEP, MJCF_VARIANTS

if TYPE_CHECKING:
    from .records import Results
    from .scenarios import Scenario

# The scenarios' runner and the builder (MuJoCo) are imported where they are used: the command
# line's parser reads this module's names (``ballbot accuracy --help``).

INTEGRATORS = ("Euler", "implicitfast", "RK4")
TIMESTEPS = (1e-3, 2e-3, 5e-3, 10e-3)
OPTION_SETS = ("scene", "defaults")
NAME = "accuracy"
VARIANTS = MJCF_VARIANTS  # the twin's variants (mjcf.names)
#: the IMD forms of the table: the file's (None) and the 0.3.0 file's soft damper
IMD_FORMS = (None, "damper")


def accuracy_scenarios(
    variants=VARIANTS,
    amplitude_deg: float = 10.0,
    period: float = 5.0,
    duration: float = 60.0,
    integrators=INTEGRATORS,
    timesteps=TIMESTEPS,
) -> list[Scenario]:
    """The standalone reference and every MuJoCo setting, per variant (3D ID 1000/200/100/50)."""
    from .scenarios import Scenario

    out = []
    for variant in variants:
        base = Scenario(
            f"accuracy/{variant}/standalone",
            variant=variant,
            amplitude_deg=amplitude_deg,
            period=period,
            duration=duration,
        )
        out.append(base)
        for imd, option_set, integrator, dt in itertools.product(
            IMD_FORMS if variant == "imd" else (None,), OPTION_SETS, integrators, timesteps
        ):
            form = f"-{imd}" if imd else ""
            out.append(
                base.with_(
                    name=f"accuracy/{variant}/mujoco{form}/{option_set}/{integrator}/{dt * 1e3:g}ms",
                    engine="mujoco",
                    mujoco_imd=imd,
                    mujoco_integrator=integrator,
                    mujoco_timestep=dt,
                    mujoco_option_set=option_set,
                )
            )
        if FAST_INTEGRATOR in integrators and FAST_TIMESTEP in timesteps:
            # the fast scene, at its own integrator and time step
            fast = base.with_(name=f"accuracy/{variant}/mujoco/fast", engine="mujoco",
                              mujoco_option_set="fast")  # fmt: skip
            out.append(fast)
    return out


def _relative(value, reference):
    if value is None or reference is None or reference == 0:
        return None
    return (value - reference) / abs(reference)


def accuracy_rows(results: Results, variants=VARIANTS) -> list[dict]:
    """One row per MuJoCo setting: status, constraint quality and the steady differences."""
    from ballbot.mjcf.builder import imd_of

    rows = []
    for variant in variants:
        reference = results.one(NAME, "standalone", variant=variant)
        ref = reference.steady if reference is not None else None
        for r in results.where(NAME, variant=variant):
            sc = r.scenario
            if sc.engine == "standalone":
                continue
            steady = r.steady_figures
            q = r.residuals_max
            fast = sc.mujoco_option_set == "fast"
            wall = r.wall_time_s
            row = {
                "variant": variant,
                "imd": imd_of(sc.mujoco_imd, sc.mujoco_form) if variant == "imd" else None,
                "option_set": sc.mujoco_option_set,
                "integrator": FAST_INTEGRATOR if fast else sc.mujoco_integrator,
                "timestep_s": FAST_TIMESTEP if fast else sc.mujoco_timestep,
                "status": r.status,
                "reason": r.reason,
                "slip_mps": q.get("slip_speed"),
                "ball_yaw_radps": q.get("ball_yaw_rate"),
                "imd_violation_radps": q.get("imd_rate") if variant == "imd" else None,
                "penetration_m": q.get("penetration"),
                "speed_rel": None,
                "radius_rel": None,
                "yaw_rate_diff": None,
                "wall_time_s": wall,
                "real_time_factor": sc.duration / wall if wall else None,
            }
            if steady and ref:
                row["speed_rel"] = _relative(steady.speed_mps, ref.speed_mps)
                row["radius_rel"] = _relative(steady.radius_m, ref.radius_m)
                if variant == "imd":
                    row["yaw_rate_diff"] = _relative(steady.yaw_rate_radps, ref.yaw_rate_radps)
                else:  # zero by symmetry: the absolute difference (rad/s)
                    row["yaw_rate_diff"] = steady.yaw_rate_radps - ref.yaw_rate_radps
            rows.append(row)
    return rows


def run_accuracy(
    cache_dir,
    variants=VARIANTS,
    amplitude_deg: float = 10.0,
    period: float = 5.0,
    duration: float = 60.0,
    jobs: int | None = None,
    quiet: bool = False,
    pool=None,
    integrators=INTEGRATORS,
    timesteps=TIMESTEPS,
) -> dict:
    """Run the matrix (cached per scenario, on ``jobs`` processes) and return the table."""
    from .records import Results, Run
    from .scenarios import run_all

    scenarios = accuracy_scenarios(
        variants, amplitude_deg, period, duration, integrators, timesteps
    )
    entries = run_all(scenarios, cache_dir, jobs, "accuracy", quiet, pool=pool)
    results = Results.of([Run(s, NAME) for s in scenarios], entries)
    refs = {v: _reference_entry(results, v) for v in variants}
    return {
        "scenario": {
            "reference": "circle with spiral-out (thesis (4.6)-(4.7))",
            "amplitude_deg": amplitude_deg,
            "period_s": period,
            "t_setup_s": scenarios[0].t_setup,
            "duration_s": duration,
            "controller": "id3d 1000/200/100/50",
            "D_v": scenarios[0].ballbot_params.D_v,
        },
        "standalone": refs,
        "rows": accuracy_rows(results, variants),
    }


def _reference_entry(results: Results, variant: str) -> dict | None:
    """The standalone reference's steady figures as the table's JSON records them."""
    r = results.one(NAME, "standalone", variant=variant)
    return None if r is None else r.entry.get("steady")


def _fmt(value, kind) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if kind == "pct":
        return f"{100 * value:+.3g} %"
    if kind == "times":
        return f"{value:.0f}×"
    return f"{value:.2g}"


def markdown(table: dict) -> str:
    """The table as Markdown (mjcf/README.md quotes it)."""
    s = table["scenario"]
    lines = [
        f"Scenario: A = {s['amplitude_deg']:g}°, T = {s['period_s']:g} s, {s['controller']}, "
        f"D_v {s['D_v']:g}, {s['duration_s']:g} s; steady figures against the standalone model.",
        "",
        "| variant | IMD | options | integrator | dt | status | slip (m/s) | ball yaw (rad/s) "
        "| IMD violation (rad/s) | speed | radius | yaw rate | real time |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table["rows"]:
        yaw = (
            _fmt(r["yaw_rate_diff"], "pct")
            if r["variant"] == "imd"
            else (
                _fmt(r["yaw_rate_diff"], "abs") + " rad/s"
                if r["yaw_rate_diff"] is not None
                else "–"
            )
        )
        status = r["status"] if r["status"] == "ok" else f"**{r['status']}**"
        lines.append(
            f"| {r['variant']} | {r['imd'] or '–'} | {r['option_set']} | {r['integrator']} | "
            f"{r['timestep_s'] * 1e3:g} ms | {status} | {_fmt(r['slip_mps'], 'abs')} | "
            f"{_fmt(r['ball_yaw_radps'], 'abs')} | {_fmt(r['imd_violation_radps'], 'abs')} | "
            f"{_fmt(r['speed_rel'], 'pct')} | {_fmt(r['radius_rel'], 'pct')} | {yaw} | "
            f"{_fmt(r['real_time_factor'], 'times')} |"
        )
    return "\n".join(lines) + "\n"
