"""Reports of a validation run: figures, ``report.md``, a self-contained ``report.html`` (figures
embedded) and ``metrics.json`` (schema: ``metrics.schema.json`` beside this module)."""

from __future__ import annotations

import base64
import html
import importlib.resources
import json
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from .experiments import PD_GAINS, sweep_grid

SCHEMA_VERSION = 1


# -- figures --------------------------------------------------------------------------------------


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def figures(
    out_dir, results: dict, fig33: dict, checks: list[dict], trajectories: dict, speed: dict
) -> list[tuple[str, str]]:
    """Write every figure as PNG into ``out_dir``; returns [(file name, caption)]."""
    made = []

    def add(name, caption, fig):
        _save(fig, out_dir / name)
        made.append((name, caption))

    # Fig 3.3
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8))
    t = fig33["times"]
    a.plot(t, np.degrees(fig33["reference"]), "k--", lw=1, label="reference")
    a.plot(t, np.degrees(fig33["planar"]), lw=2.5, alpha=0.5, label="planar (2.19)")
    for engine in ("standalone", "mujoco"):
        if engine in fig33:
            a.plot(t, np.degrees(fig33[engine]), lw=1, label=f"3D, {engine}")
            b.semilogy(t, np.abs(fig33[engine] - fig33["planar"]) + 1e-16, lw=1, label=engine)
    a.set(xlabel="time (s)", ylabel="tilt θ_y (deg)", title="accelerate-then-stop line, PD 1000/50")
    b.set(xlabel="time (s)", ylabel="|θ_3D − φ_2D| (rad)", title="3D vs planar")
    a.legend(fontsize=8)
    b.legend(fontsize=8)
    add("fig3_3.png", "Fig 3.3: the 3D models on a straight line against the planar model.", fig)

    # Fig 4.3 (both variants, both engines)
    for variant, runs in trajectories.items():
        fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
        for engine, traj in runs.items():
            sel = traj.times <= 25
            a.plot(traj.times[sel], np.degrees(traj.attitude[sel, 0]), lw=1, label=f"θ_x {engine}")
            a.plot(traj.times[sel], np.degrees(traj.attitude[sel, 1]), lw=1, label=f"θ_y {engine}")
            b.plot(traj.p_r[:, 0], traj.p_r[:, 1], lw=1, label=engine)
        ref = next(iter(runs.values()))
        sel = ref.times <= 25
        a.plot(ref.times[sel], np.degrees(ref.reference[sel]), "k--", lw=0.7)
        a.set(
            xlabel="time (s)", ylabel="attitude (deg)", title=f"{variant}: spiral-out (first 25 s)"
        )
        b.set(
            xlabel="x (m)", ylabel="y (m)", title=f"{variant}: ball path in W, 60 s", aspect="equal"
        )
        a.legend(fontsize=7, ncol=2)
        b.legend(fontsize=8)
        add(
            f"fig4_3_{variant}.png",
            f"Fig 4.3, {variant}: attitude and ball path, A = 10°, T = 5 s, 3D ID.",
            fig,
        )

    # Figs 4.4–4.7: PD at the thesis gain sets
    for variant in ("ball_yaw", "imd"):
        fig, ax = plt.subplots(figsize=(9, 3.8))
        for kp, kd in PD_GAINS[variant]:
            r = results.get(f"tracking/{variant}/pd_{kp}_{kd}/A10/standalone")
            if r and r.get("series"):
                ax.semilogy(
                    r["series"]["t"],
                    np.maximum(r["series"]["err_deg"], 1e-6),
                    lw=1,
                    label=f"{kp}/{kd}",
                )
        ax.set(
            xlabel="time (s)",
            ylabel="|θ_ref − θ| (deg)",
            title=f"pure PD, {variant}, A = 10°, T = 5 s",
            ylim=(1e-4, 30),
        )
        ax.legend(fontsize=7, ncol=3, title="Kp/Kd")
        add(
            f"pd_{variant}.png",
            f"Figs 4.4–4.7: attitude error under pure PD at the thesis's gains, {variant}.",
            fig,
        )

    # Figs 4.8–4.11: 2.5D and 3D ID, both models, both amplitudes
    for variant in ("ball_yaw", "imd"):
        fig, ax = plt.subplots(figsize=(9, 3.8))
        for name, r in results.items():
            if name.startswith(f"tracking/{variant}/id") and r.get("series"):
                ctrl, amp, engine = name.split("/")[2:]
                ax.semilogy(
                    r["series"]["t"],
                    np.maximum(r["series"]["err_deg"], 1e-6),
                    lw=1,
                    ls="-" if engine == "standalone" else ":",
                    label=f"{ctrl} {amp} {engine}",
                )
        ax.set(
            xlabel="time (s)",
            ylabel="|θ_ref − θ| (deg)",
            title=f"inverse dynamics, {variant}, T = 5 s",
            ylim=(1e-4, 30),
        )
        ax.legend(fontsize=7, ncol=2)
        add(
            f"id_{variant}.png",
            f"Figs 4.8–4.11: attitude error under 2.5D and 3D inverse dynamics, {variant}.",
            fig,
        )

    # Figs 4.12–4.14: sweeps as heat maps
    for variant in ("ball_yaw", "imd"):
        for engine in ("standalone", "mujoco"):
            amps, periods, _ = sweep_grid(results, variant, engine, "speed_mps")
            if not amps:
                continue
            fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
            for ax, (key, label) in zip(
                axes,
                (
                    ("yaw_rate_radps", "yaw rate (rad/s)"),
                    ("radius_m", "radius (m)"),
                    ("speed_mps", "ball speed (m/s)"),
                ),
                strict=True,
            ):
                _, _, grid = sweep_grid(results, variant, engine, key)
                im = ax.imshow(
                    grid,
                    origin="lower",
                    aspect="auto",
                    cmap="viridis",
                    extent=_extent(periods, amps),
                )
                fig.colorbar(im, ax=ax, label=label)
                ax.set(xlabel="period T (s)", ylabel="amplitude A (deg)", title=label)
                for i, a_ in enumerate(amps):
                    for j, t_ in enumerate(periods):
                        if math.isnan(grid[i, j]):
                            ax.text(t_, a_, "×", ha="center", va="center", color="red")
            fig.suptitle(f"{variant}, {engine}: 3D ID, steady state")
            add(
                f"sweep_{variant}_{engine}.png",
                f"Figs 4.12–4.14, {variant}, {engine}: yaw rate, radius and speed vs period and amplitude "
                "(× = run failed).",
                fig,
            )

    # the sweeps' cross-engine differences, per MuJoCo form
    for (variant, form), cells in _sweep_differences(checks).items():
        amps = sorted({a for a, _ in cells})
        periods = sorted({t for _, t in cells})
        quantities = [q for q in ("speed", "radius", "yaw_rate", "attitude_error_rms")]
        fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
        for ax, q in zip(axes, quantities, strict=True):
            grid = np.array(
                [[cells.get((a, t), {}).get(q, (math.nan, 1.0))[0] for t in periods] for a in amps]
            )
            tol = max((v[1] for c in cells.values() for k, v in c.items() if k == q), default=1.0)
            im = ax.imshow(
                grid,
                origin="lower",
                aspect="auto",
                cmap="RdBu_r",
                vmin=-tol,
                vmax=tol,
                extent=_extent(periods, amps),
            )
            unit = (
                "rad/s"
                if q == "yaw_rate" and variant == "ball_yaw"
                else ("/ A" if q == "attitude_error_rms" else "relative")
            )
            fig.colorbar(im, ax=ax, label=f"MuJoCo − standalone ({unit})")
            ax.set(
                xlabel="period T (s)",
                ylabel="amplitude A (deg)",
                title=f"{q.replace('_', ' ')} (colour limits ± tolerance)",
            )
            if len(amps) * len(periods) <= 40:
                for i, a_ in enumerate(amps):
                    for j, t_ in enumerate(periods):
                        if not math.isnan(grid[i, j]):
                            ax.text(
                                t_, a_, f"{grid[i, j]:.1e}", ha="center", va="center", fontsize=6
                            )
        fig.suptitle(f"{variant}, {form} − standalone: 3D ID sweep, steady state")
        add(
            f"sweep_diff_{variant}_{form}.png",
            f"The sweep's cross-engine differences, {variant}, {form}: each quantity's signed "
            "difference to the standalone model at every grid point, colours scaled to ± the "
            "check's tolerance (white: not compared).",
            fig,
        )

    # steady speed vs D_v
    rows = [r for r in speed["rows"] if r["engine"] == "standalone"]
    if rows:
        rows.sort(key=lambda r: r["D_v"])
        fig, ax = plt.subplots(figsize=(6.5, 3.8))
        dv = [r["D_v"] for r in rows]
        ax.plot(dv, [r["speed_simulated_mps"] for r in rows], "o-", label="simulated mean speed")
        ax.plot(
            dv, [r["speed_from_relation_mps"] for r in rows], "s--", label="v = 2πR/T (simulated R)"
        )
        ax.axhline(1.832, color="k", lw=0.8, ls=":", label="thesis simulated 1.832")
        ax.axhline(1.838, color="r", lw=0.8, ls=":", label="thesis calculated 1.838")
        ax.set(
            xlabel="D_v (N m s/rad)", ylabel="steady speed (m/s)", title="T = 5.56 s, A = 12.33°"
        )
        ax.legend(fontsize=8)
        add(
            "steady_speed.png",
            "§4.3.5: steady speed at T = 5.56 s, A = 12.33° against the damping D_v.",
            fig,
        )

    # stage 5 convergence
    conv = [c for c in checks if c["stage"] == 5]
    if conv:
        fig, ax = plt.subplots(figsize=(6.5, 3.8))
        for c in conv:
            d = c["details"]
            ax.loglog(
                d["timesteps_s"],
                d["tilt_error_rad"],
                "o-",
                label=f"{c['id']} (order {d['order']:.2f})",
            )
        ax.set(
            xlabel="MuJoCo time step (s)",
            ylabel="tilt difference after 0.5 s (rad)",
            title="MuJoCo (implicitfast) − standalone",
        )
        ax.legend(fontsize=8)
        add("convergence.png", "Stage 5: the MuJoCo–standalone difference shrinks ∝ dt.", fig)
    return made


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


def _extent(periods, amps):
    def half(v):
        return (v[1] - v[0]) / 2 if len(v) > 1 else 0.5

    return (
        periods[0] - half(periods),
        periods[-1] + half(periods),
        amps[0] - half(amps),
        amps[-1] + half(amps),
    )


# -- metrics.json --------------------------------------------------------------------------------


def scenario_rows(results: dict) -> list[dict]:
    rows = []
    for name, r in results.items():
        sc = r.get("scenario", {})
        rows.append(
            {
                "id": name,
                "engine": sc.get("engine"),
                "variant": sc.get("variant"),
                "controller": sc.get("controller"),
                "gains": [sc.get("kp"), sc.get("kd")],
                "amplitude_deg": sc.get("amplitude_deg"),
                "period_s": sc.get("period"),
                "duration_s": sc.get("duration"),
                "parameters": sc.get("params", {}),
                "status": r.get("status"),
                "reason": r.get("reason", ""),
                "steady": r.get("steady"),
                "max_speed_mps": r.get("max_speed_mps"),
                "residuals_max": r.get("residuals_max", {}),
                "wall_time_s": r.get("wall_time_s"),
                "key": r.get("key"),
            }
        )
    return rows


def schema() -> dict:
    return json.loads(
        (importlib.resources.files("ballbot.validation") / "metrics.schema.json").read_text()
    )


def validate_against_schema(obj, sch: dict | None = None, path: str = "$") -> list[str]:
    """Errors of ``obj`` against the JSON-Schema subset used by ``metrics.schema.json``
    (type, required, properties, additionalProperties, items, enum, minimum)."""
    sch = schema() if sch is None else sch
    errors = []
    types = {
        "object": dict,
        "array": list,
        "string": str,
        "boolean": bool,
        "null": type(None),
        "number": (int, float),
        "integer": int,
    }
    t = sch.get("type")
    if t is not None:
        allowed = t if isinstance(t, list) else [t]
        ok = any(
            isinstance(obj, types[a]) and not (a in ("number", "integer") and isinstance(obj, bool))
            for a in allowed
        )
        if not ok:
            return [f"{path}: expected {allowed}, got {type(obj).__name__}"]
    if "enum" in sch and obj not in sch["enum"]:
        errors.append(f"{path}: {obj!r} not in {sch['enum']}")
    if "minimum" in sch and isinstance(obj, (int, float)) and obj < sch["minimum"]:
        errors.append(f"{path}: {obj} < {sch['minimum']}")
    if isinstance(obj, dict):
        for key in sch.get("required", []):
            if key not in obj:
                errors.append(f"{path}: missing {key!r}")
        props = sch.get("properties", {})
        for key, value in obj.items():
            if key in props:
                errors += validate_against_schema(value, props[key], f"{path}.{key}")
            elif sch.get("additionalProperties") is False:
                errors.append(f"{path}: unexpected {key!r}")
    if isinstance(obj, list) and "items" in sch:
        for i, item in enumerate(obj):
            errors += validate_against_schema(item, sch["items"], f"{path}[{i}]")
    return errors


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def summary(checks: list[dict], results: dict, claims_table: list[dict]) -> dict:
    """The counts the reports open with: checks passed, failed and not steady, the thesis's
    claims by verdict, the runs that ended early."""
    failed = [c["id"] for c in checks if not c["passed"]]
    not_steady = [c["id"] for c in checks if c.get("verdict") == "not steady"]
    tally: dict[str, int] = {}
    for c in claims_table:
        tally[c["verdict"]] = tally.get(c["verdict"], 0) + 1
    return {
        "passed": not failed,
        "checks": len(checks),
        "checks_passed": len(checks) - len(failed) - len(not_steady),
        "checks_failed": failed,
        "checks_not_steady": not_steady,
        "claims": tally,
        "scenarios": len(results),
        "scenarios_failed": [n for n, r in results.items() if r.get("status") != "ok"],
    }


def headline(s: dict) -> str:
    """The first line of every report and of the command's output."""
    claims = ", ".join(f"{n} {verdict}" for verdict, n in sorted(s["claims"].items()))
    return (
        f"{'PASSED' if s['passed'] else 'FAILED'}: {s['checks_passed']} checks passed, "
        f"{len(s['checks_failed'])} failed, {len(s['checks_not_steady'])} not steady "
        f"(of {s['checks']}); thesis claims: {claims or 'none evaluated'}; {s['scenarios']} "
        f"scenarios, {len(s['scenarios_failed'])} ended early"
    )


def metrics(provenance, checks, results, claims_table, speed, fig33, grids, forms=None) -> dict:
    return _jsonable(
        {
            "schema_version": SCHEMA_VERSION,
            "summary": summary(checks, results, claims_table),
            "provenance": provenance,
            "checks": checks,
            "scenarios": scenario_rows(results),
            "claims": claims_table,
            "steady_speed": speed,
            "fig3_3": {k: v for k, v in fig33.items() if k.endswith("_rad")},
            "sweeps": grids,
            "forms": forms or {"rows": [], "tree_vs_freebody_after_10s": None},
        }
    )


# -- text reports ----------------------------------------------------------------------------------


def _fmt(v):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def _verdict(c: dict) -> str:
    if c.get("verdict") == "not steady":
        return "NOT STEADY"
    return "PASS" if c["passed"] else "**FAIL**"


def _is_pair(c: dict) -> bool:
    return c["id"].startswith("pair/")


def _attention(m: dict) -> list[list[str]]:
    """The failed and the not-steady checks, with their numbers (the reports' top)."""
    return [
        [c["id"], _verdict(c), _fmt(c["measured"]), _fmt(c["tolerance"]), c["reason"]]
        for c in m["checks"]
        if not c["passed"] or c.get("verdict") == "not steady"
    ]


def pair_rows(checks: list[dict]) -> list[list[str]]:
    """One row per cross-engine pair: its verdict and each quantity's difference/tolerance."""
    by_pair: dict[tuple[str, str], dict] = {}
    for c in checks:
        d = c.get("details", {})
        if c["stage"] != 4 or "case" not in d:
            continue
        by_pair.setdefault((d["case"], d["form"]), {})[d["quantity"]] = c
    rows = []
    for (case, form), qs in by_pair.items():
        verdict = (
            "NOT STEADY"
            if "steady" in qs
            else ("PASS" if all(c["passed"] for c in qs.values()) else "**FAIL**")
        )
        if any(not c["passed"] for c in qs.values()):
            verdict = "**FAIL**"

        quantities = ("speed", "radius", "yaw_rate", "attitude_error_rms", "trajectory")
        rows.append([case, form, verdict, *(_cell(qs.get(q)) for q in quantities)])
    return rows


def _cell(c: dict | None) -> str:
    if c is None:
        return "–"
    return f"{_fmt(c['measured'])} / {_fmt(c['tolerance'])}" + ("" if c["passed"] else " FAIL")


def worst_rows(checks: list[dict]) -> list[list[str]]:
    """Per variant and MuJoCo form, the sweep grid point where each quantity differs most."""
    worst: dict[tuple[str, str, str], dict] = {}
    for c in checks:
        d = c.get("details", {})
        if d.get("family") != "sweep" or c["measured"] is None or "signed" not in d:
            continue
        key = (d["case"].split("/")[1], d["form"], d["quantity"])
        if key not in worst or c["measured"] / c["tolerance"] > (
            worst[key]["measured"] / worst[key]["tolerance"]
        ):
            worst[key] = c
    rows = []
    for (variant, form, q), c in sorted(worst.items()):
        d = c["details"]
        rows.append(
            [
                variant,
                form,
                q.replace("_", " "),
                "/".join(d["case"].split("/")[2:]),
                f"{d['signed']:+.3g}",
                _fmt(c["tolerance"]),
                "PASS" if c["passed"] else "**FAIL**",
            ]
        )
    return rows


def _tables(m: dict) -> list[tuple[str, list[str], list[list[str]]]]:
    checks = [
        [
            c["id"],
            str(c["stage"]),
            _verdict(c),
            _fmt(c["measured"]),
            _fmt(c["tolerance"]),
            c["reason"],
        ]
        for c in m["checks"]
        if not _is_pair(c)
    ]
    claims_rows = [[c["claim"], c["source"], c["verdict"], c["evidence"]] for c in m["claims"]]
    speed = m["steady_speed"]
    speed_rows = [
        [
            r["case"],
            _fmt(r["D_v"]),
            r["engine"],
            _fmt(r["radius_m"]),
            f"{r['speed_simulated_mps']:.4f}",
            f"{r['speed_from_relation_mps']:.4f}",
            "yes" if r.get("steady") else f"NO: {r.get('not_steady_reason', '')}",
        ]
        for r in speed["rows"]
    ]
    speed_rows.append(["thesis", "?", "MATLAB", "–", "1.832", "1.838", "–"])
    qs = speed["quasi_static"]
    speed_rows.append(
        [
            "quasi-static pendulum estimate",
            "0",
            "formula",
            _fmt(qs["radius_m"]),
            "–",
            f"{qs['speed_mps']:.4f}",
            "–",
        ]
    )
    forms = []
    for r in m["forms"]["rows"]:
        q = r["quality_max"]
        forms.append(
            [
                r["form"],
                _fmt(r["instantaneous_max_relative_error"]),
                _fmt(r["kappa_max"]),
                _fmt(r["fig4_3_speed_relative_difference"]),
                _fmt(q.get("joint_gap")),
                _fmt(q.get("slip_speed")),
                _fmt(q.get("ball_yaw_rate")),
                _fmt(q.get("imd_rate")),
                _fmt(q.get("penetration")),
            ]
        )
    d = m["forms"]["tree_vs_freebody_after_10s"]
    if d:
        forms.append(
            [
                "tree − free-body after 10 s of Fig 4.3",
                "–",
                "–",
                "–",
                "–",
                "–",
                "–",
                "–",
                f"attitude {d['attitude_rad']:.2e} rad, ball {d['ball_position_m']:.2e} m",
            ]
        )
    scen = []
    for s in m["scenarios"]:
        st = s.get("steady") or {}
        scen.append(
            [
                s["id"],
                s["status"],
                _fmt(st.get("attitude_error_rms_deg")),
                _fmt(st.get("speed_mps")),
                _fmt(st.get("radius_m")),
                _fmt(st.get("yaw_rate_radps")),
                _fmt(s.get("wall_time_s")),
                (
                    s["reason"]
                    or (
                        "not steady: " + st["not_steady_reason"]
                        if st.get("steady") is False
                        else ""
                    )
                )[:160],
            ]
        )
    return [
        (
            "Checks (stages 1–5; the Fig 4.3 closed loop)",
            ["id", "stage", "result", "measured", "tolerance", "reason for the tolerance"],
            checks,
        ),
        (
            "Cross-engine pairs: every scenario run on more than one engine or form",
            [
                "case",
                "form",
                "verdict",
                "speed (rel.)",
                "radius (rel.)",
                "yaw rate",
                "error rms / A",
                "tilt, first 10 s / A",
            ],
            pair_rows(m["checks"]),
        ),
        (
            "Sweeps: the worst grid point of each quantity, per MuJoCo form",
            ["variant", "form", "quantity", "grid point", "difference", "tolerance", "result"],
            worst_rows(m["checks"]),
        ),
        (
            "The thesis's claims",
            ["claim", "where", "verdict", "what this project measures"],
            claims_rows,
        ),
        (
            "Steady speed at T = 5.56 s, A = 12.33° (§4.3.5)",
            [
                "case",
                "D_v",
                "engine",
                "radius (m)",
                "simulated speed (m/s)",
                "v = 2πR/T (m/s)",
                "steady",
            ],
            speed_rows,
        ),
        (
            "MuJoCo formulations vs the standalone model (tree, free-body, IMD forms)",
            [
                "form",
                "stage-2 max rel. error",
                "κ max",
                "Fig 4.3 speed rel. diff.",
                "joint gap (m)",
                "slip (m/s)",
                "ball yaw (rad/s)",
                "IMD violation (rad/s)",
                "penetration (m)",
            ],
            forms,
        ),
        (
            "Scenarios",
            [
                "scenario",
                "status",
                "error rms (deg)",
                "speed (m/s)",
                "radius (m)",
                "yaw rate (rad/s)",
                "wall (s)",
                "ended early / not steady: why",
            ],
            scen,
        ),
    ]


INTRO = """Validation of the ballbot workbench against the thesis (İnal, Bilkent 2012): the
standalone thesis model and the MuJoCo twin are cross-checked in stages (1 state mapping,
2 instantaneous dynamics, 3 short open-loop horizons, 4 closed-loop scenarios, 5 convergence
with the time step), each against a tolerance derived from the physics, and the thesis's
experiments are reproduced as named scenarios."""


PAIRS_NOTE = """Cross-engine pairs (stage 4): every scenario that ran on more than one engine or
MuJoCo form is compared with its standalone run, each quantity as "difference / tolerance".
Speed and radius: relative difference; yaw rate: relative, except the ball-yaw body's (zero by
symmetry: absolute, rad/s, against a 1e-6 rad/s noise floor); error rms: difference / A.
Tolerances: 1e-3 for the tree forms (the contact softness 1e-4, ×10 in the closed loop), 4.5e-2
for the free-body forms (their softness κ ≈ 4.5e-3), plus, for the error of a yawing body, the
control's zero-order hold |ψ̇| dt / 2. Steady state is tested first (fitted vs mean radius within
5 %, per-period speed and yaw rate within 2 %); a pair with a run that is not steady is
compared on its tilt over the first 10 s instead, relative to A."""


def _attention_table():
    return ["check", "verdict", "measured", "tolerance", "reason"]


def markdown(m: dict, figs: list[tuple[str, str]]) -> str:
    s = m["summary"]
    p = m["provenance"]
    lines = [
        "# Ballbot validation report",
        "",
        f"**{headline(s)}.**",
        "",
        INTRO,
        "",
        f"Level `{p['level']}`, engines {', '.join(p['engines'])}, git {p['git_revision']}, "
        f"{p['wall_time_s']:.0f} s wall on {p['machine']['cpus']} cores. "
        f"Command: `{' '.join(p['command'])}`.",
        "",
    ]
    attention = _attention(m)
    tables = _tables(m)
    if attention:
        tables.insert(0, ("Failed and not-steady checks", _attention_table(), attention))
    for title, header, rows in tables:
        lines += [f"## {title}", ""]
        if title.startswith("Cross-engine"):
            lines += [PAIRS_NOTE, ""]
        lines += [
            "| " + " | ".join(header) + " |",
            "|" + "|".join(" --- " for _ in header) + "|",
        ]
        lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows]
        lines.append("")
    lines += ["## Figures", ""]
    for name, caption in figs:
        lines += [f"![{caption}](figures/{name})", "", f"*{caption}*", ""]
    return "\n".join(lines) + "\n"


CSS = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #ccc;padding:3px 6px;
vertical-align:top}th{background:#f2f2f2}.pass{color:#176117}.fail{color:#b00;font-weight:bold}.ns{color:#a60;font-weight:bold}
figure{margin:1.5em 0}img{max-width:100%}figcaption{font-size:0.9em;color:#555}"""


def html_report(m: dict, figs: list[tuple[str, str]], fig_dir) -> str:
    s = m["summary"]
    p = m["provenance"]
    out = [
        "<!doctype html><html><head><meta charset='utf-8'><title>Ballbot validation report</title>",
        f"<style>{CSS}</style></head><body><h1>Ballbot validation report</h1>",
        f"<p class='{'pass' if s['passed'] else 'fail'}'>{html.escape(headline(s))}.</p>",
        f"<p>{html.escape(INTRO)}</p>",
        f"<p>Level <code>{p['level']}</code>, engines {', '.join(p['engines'])}, git "
        f"<code>{html.escape(p['git_revision'])}</code>, {p['wall_time_s']:.0f} s wall. Command: "
        f"<code>{html.escape(' '.join(p['command']))}</code>.</p>",
    ]
    attention = _attention(m)
    tables = _tables(m)
    if attention:
        tables.insert(0, ("Failed and not-steady checks", _attention_table(), attention))
    for title, header, rows in tables:
        if title.startswith("Cross-engine"):
            out.append(f"<h2>{html.escape(title)}</h2><p>{html.escape(PAIRS_NOTE)}</p><table><tr>")
        else:
            out.append(f"<h2>{html.escape(title)}</h2><table><tr>")
        out.append("" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>")
        for row in rows:
            cells = []
            for c in row:
                cls = (
                    " class='pass'"
                    if c == "PASS"
                    else (
                        " class='fail'"
                        if "FAIL" in c
                        else (" class='ns'" if c == "NOT STEADY" else "")
                    )
                )
                cells.append(f"<td{cls}>{html.escape(c.replace('**', ''))}</td>")
            out.append("<tr>" + "".join(cells) + "</tr>")
        out.append("</table>")
    out.append("<h2>Figures</h2>")
    for name, caption in figs:
        data = base64.b64encode((fig_dir / name).read_bytes()).decode()
        out.append(
            f"<figure id='{name}'><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
    out.append("</body></html>")
    return "\n".join(out)
