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


def metrics(provenance, checks, results, claims_table, speed, fig33, grids, forms=None) -> dict:
    failed = [c["id"] for c in checks if not c["passed"]]
    runs_failed = [n for n, r in results.items() if r.get("status") != "ok"]
    return _jsonable(
        {
            "schema_version": SCHEMA_VERSION,
            "summary": {
                "passed": not failed,
                "checks": len(checks),
                "checks_failed": failed,
                "scenarios": len(results),
                "scenarios_failed": runs_failed,
            },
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


def _tables(m: dict) -> list[tuple[str, list[str], list[list[str]]]]:
    checks = [
        [
            c["id"],
            str(c["stage"]),
            "PASS" if c["passed"] else "**FAIL**",
            _fmt(c["measured"]),
            _fmt(c["tolerance"]),
            c["reason"],
        ]
        for c in m["checks"]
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
        ]
        for r in speed["rows"]
    ]
    speed_rows.append(["thesis", "?", "MATLAB", "–", "1.832", "1.838"])
    qs = speed["quasi_static"]
    speed_rows.append(
        [
            "quasi-static pendulum estimate",
            "0",
            "formula",
            _fmt(qs["radius_m"]),
            "–",
            f"{qs['speed_mps']:.4f}",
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
                s["reason"][:80],
            ]
        )
    return [
        (
            "Checks",
            ["id", "stage", "result", "measured", "tolerance", "reason for the tolerance"],
            checks,
        ),
        (
            "The thesis's claims",
            ["claim", "where", "verdict", "what this project measures"],
            claims_rows,
        ),
        (
            "Steady speed at T = 5.56 s, A = 12.33° (§4.3.5)",
            ["case", "D_v", "engine", "radius (m)", "simulated speed (m/s)", "v = 2πR/T (m/s)"],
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
                "reason",
            ],
            scen,
        ),
    ]


INTRO = """Validation of the ballbot workbench against the thesis (İnal, Bilkent 2012): the
standalone thesis model and the MuJoCo twin are cross-checked in stages (1 state mapping,
2 instantaneous dynamics, 3 short open-loop horizons, 4 closed-loop scenarios, 5 convergence
with the time step), each against a tolerance derived from the physics, and the thesis's
experiments are reproduced as named scenarios."""


def markdown(m: dict, figs: list[tuple[str, str]]) -> str:
    s = m["summary"]
    p = m["provenance"]
    lines = [
        "# Ballbot validation report",
        "",
        INTRO,
        "",
        f"**Result: {'all checks passed' if s['passed'] else 'FAILED: ' + ', '.join(s['checks_failed'])}** "
        f"({s['checks']} checks, {s['scenarios']} scenarios, {len(s['scenarios_failed'])} runs ended early).",
        "",
        f"Level `{p['level']}`, engines {', '.join(p['engines'])}, git {p['git_revision']}, "
        f"{p['wall_time_s']:.0f} s wall on {p['machine']['cpus']} cores. "
        f"Command: `{' '.join(p['command'])}`.",
        "",
    ]
    for title, header, rows in _tables(m):
        lines += [
            f"## {title}",
            "",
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
vertical-align:top}th{background:#f2f2f2}.pass{color:#176117}.fail{color:#b00;font-weight:bold}
figure{margin:1.5em 0}img{max-width:100%}figcaption{font-size:0.9em;color:#555}"""


def html_report(m: dict, figs: list[tuple[str, str]], fig_dir) -> str:
    s = m["summary"]
    p = m["provenance"]
    out = [
        "<!doctype html><html><head><meta charset='utf-8'><title>Ballbot validation report</title>",
        f"<style>{CSS}</style></head><body><h1>Ballbot validation report</h1>",
        f"<p>{html.escape(INTRO)}</p>",
        f"<p class='{'pass' if s['passed'] else 'fail'}'>"
        + (
            "All checks passed"
            if s["passed"]
            else "FAILED: " + html.escape(", ".join(s["checks_failed"]))
        )
        + f" — {s['checks']} checks, {s['scenarios']} scenarios, "
        f"{len(s['scenarios_failed'])} runs ended early.</p>",
        f"<p>Level <code>{p['level']}</code>, engines {', '.join(p['engines'])}, git "
        f"<code>{html.escape(p['git_revision'])}</code>, {p['wall_time_s']:.0f} s wall. Command: "
        f"<code>{html.escape(' '.join(p['command']))}</code>.</p>",
    ]
    for title, header, rows in _tables(m):
        out.append(
            f"<h2>{html.escape(title)}</h2><table><tr>"
            + "".join(f"<th>{html.escape(h)}</th>" for h in header)
            + "</tr>"
        )
        for row in rows:
            cells = []
            for c in row:
                cls = " class='pass'" if c == "PASS" else (" class='fail'" if "FAIL" in c else "")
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
