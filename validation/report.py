"""Reports of a validation run: figures, ``report.md``, a self-contained ``report.html`` (figures
embedded) and ``metrics.json`` (schema: ``metrics.schema.json`` beside this module)."""

from __future__ import annotations

import base64
import html
import importlib.resources
import json
import math
import re

import numpy as np

from ballbot.model.analysis import STEADY_RADIUS_FIT, STEADY_SPEED_DRIFT, STEADY_YAW_DRIFT

from . import comparison as CMP
from .checks import D_MIN
from .pairs import BALL_YAW_YAW_FLOOR, HORIZON_S, KAPPA_FREEBODY

SCHEMA_VERSION = 1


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
    types: dict[str, type | tuple[type, ...]] = {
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
        if c["verdict"] != "not applicable":  # another robot's report: counted apart
            tally[c["verdict"]] = tally.get(c["verdict"], 0) + 1
    return {
        "claims_not_applicable": sum(c["verdict"] == "not applicable" for c in claims_table),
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
    if s.get("claims_not_applicable"):
        claims = (claims + "; " if claims else "") + f"{s['claims_not_applicable']} not applicable"
    return (
        f"{'PASSED' if s['passed'] else 'FAILED'}: {s['checks_passed']} checks passed, "
        f"{len(s['checks_failed'])} failed, {len(s['checks_not_steady'])} not steady "
        f"(of {s['checks']}); thesis claims: {claims or 'none evaluated'}; {s['scenarios']} "
        f"scenarios, {len(s['scenarios_failed'])} ended early"
    )


def metrics(
    provenance, checks, results, claims_table, speed, fig33, grids, forms=None, controllers=None
) -> dict:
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
            "controllers": controllers or {"rows": []},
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
        if not all(c["passed"] for c in qs.values()):
            verdict = "**FAIL**"
        else:
            verdict = "NOT STEADY" if "steady" in qs else "PASS"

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


def sensitivity_rows(sens: dict | None) -> list[list[str]]:
    """The steady-speed table's rows for :func:`~ballbot.validation.experiments.speed_sensitivity`:
    I_r and D_v varied one at a time from the set's values (standalone; the set's own row is
    the speed/Dv… row of the set's D_v)."""
    rows = []
    for r in (sens or {}).get("rows", []):
        if r["label"] == "the set's value":
            continue
        assert sens is not None  # it has rows
        speed = r["speed_mps"]
        rows.append(
            [
                f"sensitivity: {r['parameter']} = {r['value']:.4g} {r['label']}".strip(),
                _fmt(r["value"] if r["parameter"] == "D_v" else sens["base"]["D_v"]),
                "standalone",
                _fmt(r["radius_m"]),
                "–" if speed is None else f"{speed:.4f} ({r['relative_change']:+.2%})",
                "–",
                "yes" if r.get("steady") else "NO",
            ]
        )
    return rows


def _tables(m: dict) -> list[tuple[str, str, list[str], list[list[str]]]]:
    """The report's sections: (key, title, header, rows), the failed checks first."""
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
    if speed.get("thesis_applicable", True):
        speed_rows.append(["thesis", "?", "MATLAB", "–", "1.832", "1.838", "–"])
    else:
        speed_rows.append(
            ["thesis (its own robot): not applicable", "?", "MATLAB", "–", "1.832", "1.838", "–"]
        )
    speed_rows += sensitivity_rows(speed.get("sensitivity"))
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
                _fmt(r.get("fig4_3_transient_over_A")),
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
    sections = [
        (
            "checks",
            "Checks: stages 1–7 and the Fig 4.3 closed loop",
            ["id", "stage", "result", "measured", "tolerance", "reason for the tolerance"],
            checks,
        ),
        (
            "pairs",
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
            "sweeps",
            "Sweeps: the worst grid point of each quantity, per MuJoCo form",
            ["variant", "form", "quantity", "grid point", "difference", "tolerance", "result"],
            worst_rows(m["checks"]),
        ),
        (
            "claims",
            "The thesis's claims",
            ["claim", "where", "verdict", "what this project measures"],
            claims_rows,
        ),
        (
            "controllers",
            "Controllers side by side: tracking, peak torque, push recovery, region of attraction"
            + (
                f" (motors saturating at {m['controllers']['torque_limit_nm']:.3g} N m)"
                if m.get("controllers", {}).get("torque_limit_nm")
                else ""
            ),
            [
                "variant",
                "controller",
                "tracking error rms (deg)",
                "steady yaw rate (rad/s)",
                "peak torque on the circle (N m)",
                "push recovered (N s)",
                "initial tilt recovered (deg)",
                "cross-engine checks",
            ],
            controller_rows(m),
        ),
        (
            "speed",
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
            "forms",
            "MuJoCo formulations vs the standalone model (tree, free-body, IMD forms)",
            [
                "form",
                "stage-2 max rel. error",
                "κ max",
                "Fig 4.3 speed rel. diff.",
                "Fig 4.3 tilt diff. over 10 s / A",
                "joint gap (m)",
                "slip (m/s)",
                "ball yaw (rad/s)",
                "IMD violation (rad/s)",
                "penetration (m)",
            ],
            forms,
        ),
        (
            "scenarios",
            f"Scenarios ({len(scen)} runs)",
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
    attention = _attention(m)
    if attention:
        sections.insert(
            0,
            (
                "attention",
                "Failed and not-steady checks",
                ["check", "verdict", "measured", "tolerance", "reason"],
                attention,
            ),
        )
    return [
        (key, title, *_drop_empty_columns(header, rows)) for key, title, header, rows in sections
    ]


def controller_rows(m: dict) -> list[list[str]]:
    """One row per variant and controller; each cell "standalone / MuJoCo"; the last column the
    verdicts of the checks on those pairs (stage 7, and stage 4 on the tracking run)."""

    def cell(engines, get, fmt):
        return " / ".join(fmt(get(e)) for e in engines.values())

    def threshold(d):
        return ("≥ " if d["at_least"] else "") + f"{d['threshold']:.4g}"

    rows = []
    for r in m.get("controllers", {}).get("rows", []):
        engines = r["engines"]
        v, c = r["variant"], r["controller"]
        mine = [
            x
            for x in m["checks"]
            if x["id"].startswith((f"controllers/{v}/{c}/", f"pair/controllers/{v}/{c}/mujoco"))
        ]
        if len(engines) < 2:
            verdict = "one engine: nothing to compare"
        elif not mine:
            verdict = "FAILED: no check on this row"  # a row shown side by side is checked
        else:
            bad = [x["id"] for x in mine if not x["passed"]]
            verdict = f"PASS ({len(mine)} checks)" if not bad else "FAILED: " + ", ".join(bad)
        tracking = cell(engines, lambda e: e["tracking_error_rms_deg"], _fmt)
        err = next((x for x in mine if x["id"].endswith("/mujoco/attitude_error_rms")), None)
        if err is not None:  # the quantity stage 4 compares: the difference relative to A
            tracking += f" (Δ/A {_fmt(err['measured'])} ≤ {_fmt(err['tolerance'])})"
        rows.append(
            [
                v,
                c,
                tracking,
                cell(engines, lambda e: e.get("yaw_rate_radps"), _fmt),
                cell(engines, lambda e: e["peak_torque_nm"], _fmt),
                cell(engines, lambda e: e["push_ns"], threshold),
                cell(engines, lambda e: e["tilt_deg"], threshold),
                verdict,
            ]
        )
    return rows


def _drop_empty_columns(header: list[str], rows: list[list[str]]):
    """Leave out a column that is empty ("–" or "") in every row."""
    if not rows:
        return header, rows
    keep = [j for j in range(len(header)) if any(row[j] not in ("–", "") for row in rows)]
    return [header[j] for j in keep], [[row[j] for j in keep] for row in rows]


NOTES = {
    "pairs": f"""Every scenario that ran on more than one engine or MuJoCo form is compared with its
standalone run, each quantity as "difference / tolerance". Speed and radius: relative
difference; yaw rate: relative, except the ball-yaw body's (zero by symmetry: absolute, rad/s,
against a {BALL_YAW_YAW_FLOOR:g} rad/s noise floor); error rms: difference / A. Tolerances:
{10 * (1 - D_MIN):g} for the tree forms (the contact softness {1 - D_MIN:g}, ×10 in the closed
loop), {10 * KAPPA_FREEBODY:g} for the free-body forms (their softness κ ≈ {KAPPA_FREEBODY:g}),
plus, for the error of a yawing body, the control's zero-order hold |ψ̇| dt / 2. Steady state
is tested first (fitted vs mean radius within {STEADY_RADIUS_FIT:.0%}, per-period speed within
{STEADY_SPEED_DRIFT:.0%}, yaw rate within {STEADY_YAW_DRIFT:.0%}); a pair with a run that is not
steady is compared on its tilt over the first {HORIZON_S:g} s instead, relative to A.""",
    "controllers": f"""Pure PD, 2.5D and 3D inverse dynamics (the thesis's default gains) and the
LQR (Bryson's rule, `ballbot simulate --controller lqr`) on the same scenarios, each cell
"standalone / MuJoCo". Motors saturate at {CMP.TORQUE_LIMIT:g} N m per component of τ_b for
Table 3.3, another robot at the same fraction of its m_b g l (an assumption: the thesis gives no
limit, and without one every controller recovers from a 59° initial tilt, the fall being at 60°,
and the ID controllers from a {CMP.PUSH_MAX_NS:g} N s push). Tracking: a circle with spiral-out,
A = {CMP.TRACK_AMPLITUDE_DEG:g}°, T = 5 s, the error rms over its steady window. Push: the
largest horizontal impulse at the body's COM, from upright rest; tilt: the largest initial tilt
from rest; recovered = no fall for {CMP.RECOVERY_S:g} s and a tilt below {CMP.UPRIGHT_DEG:g}° at
the end; found by bisection ("≥" marks the top of the range). PD and ID hold the attitude only
(a pushed robot rolls away); the LQR keeps station, so it must also stop the ball. The IMD's
body yaws freely on the circle (its yaw has no input): the thesis's controllers measure the tilt
rate as ω_b,xy, which that yaw pollutes (hence their IMD error), while the LQR works in the
heading frame and is unaffected. The last column is the harness's verdict on every pair the row
shows: stage 7 for the thresholds and peak torque, stage 4 for the tracking run, whose error it
compares as the engines' difference relative to A (shown in brackets: an error of 1e-3° is the
difference of two 5° attitudes, and MuJoCo's 1 ms zero-order hold alone moves it by ~1e-4°).""",
    "checks": """The headline run's recording, fig4_3.rrd (standalone as a ghost under MuJoCo),
opens in the Rerun viewer: `.venv/bin/ballbot view fig4_3.rrd` (or `rerun fig4_3.rrd`).""",
}


INTRO = """Validation of the ballbot workbench against the thesis (İnal, Bilkent 2012): the
standalone thesis model and the MuJoCo twin are cross-checked in stages (1 state mapping,
2 instantaneous dynamics, 3 short open-loop horizons, 4 closed-loop scenarios, 5 convergence
with the time step, 6 the linearization about upright rest: planar model, 3D model and
MuJoCo's mjd_transitionFD, 7 the controllers side by side: push recovery, region of
attraction, peak torque), each against a tolerance derived from the physics, and the
thesis's experiments are reproduced as named scenarios."""


def markdown(m: dict, figs: list[tuple[str, str, str]]) -> str:
    s = m["summary"]
    p = m["provenance"]
    sections = _tables(m)
    lines = [
        "# Ballbot validation report",
        "",
        f"**{headline(s)}.**",
        "",
        INTRO,
        "",
        f"Level `{p['level']}`, engines {', '.join(p['engines'])}, git {p['git_revision']}, "
        f"{p['wall_time_s']:.0f} s wall on {p['machine']['cpus']} cores. "
        f"Parameters: `{p.get('parameter_set', 'thesis')}`. "
        f"Command: `{' '.join(p['command'])}`.",
        "",
        "Contents: " + " · ".join(f"[{title}](#{key})" for key, title, _, _ in sections),
        "",
    ]
    for key, title, header, rows in sections:
        lines += [f'<a id="{key}"></a>', "", f"## {title}", ""]
        if key in NOTES:
            lines += [" ".join(NOTES[key].split()), ""]
        lines += [
            "| " + " | ".join(header) + " |",
            "|" + "|".join(" --- " for _ in header) + "|",
        ]
        lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows]
        lines.append("")
        for name, caption, section in figs:
            if section == key:
                lines += [f"![{caption}](figures/{name})", "", f"*{caption}*", ""]
    return "\n".join(lines) + "\n"


CSS = """nav{background:#f7f7f7;padding:0.5em 1em;font-size:0.9em}nav ol{margin:0.3em 0}
.headline{font-size:1.15em}details{margin:1em 0}summary{cursor:pointer;color:#036}
body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #ccc;padding:3px 6px;
vertical-align:top}th{background:#f2f2f2}.pass{color:#176117}.fail{color:#b00;font-weight:bold}.ns{color:#a60;font-weight:bold}
.na{color:#777}figure{margin:1.5em 0}img{max-width:100%}figcaption{font-size:0.9em;color:#555}"""


VERDICT_CLASS = {
    "PASS": "pass",
    "confirmed": "pass",
    "partly confirmed": "ns",
    "NOT STEADY": "ns",
    "contradicted": "fail",
    "not reproducible": "ns",
    "not applicable": "na",
}


def _cell_class(c: str) -> str:
    if c in VERDICT_CLASS:
        return f" class='{VERDICT_CLASS[c]}'"
    return " class='fail'" if "FAIL" in c else ""


def html_report(m: dict, figs: list[tuple[str, str, str]], fig_dir) -> str:
    s = m["summary"]
    p = m["provenance"]
    sections = _tables(m)
    out = [
        "<!doctype html><html><head><meta charset='utf-8'><title>Ballbot validation report</title>",
        f"<style>{CSS}</style></head><body><h1>Ballbot validation report</h1>",
        f"<p class='headline {'pass' if s['passed'] else 'fail'}'>{html.escape(headline(s))}.</p>",
        f"<p>{html.escape(INTRO)}</p>",
        f"<p>Level <code>{p['level']}</code>, engines {', '.join(p['engines'])}, git "
        f"<code>{html.escape(p['git_revision'])}</code>, {p['wall_time_s']:.0f} s wall. "
        f"Parameters: <code>{html.escape(p.get('parameter_set', 'thesis'))}</code>. Command: "
        f"<code>{html.escape(' '.join(p['command']))}</code>.</p>",
        "<nav><b>Contents</b><ol>"
        + "".join(
            f"<li><a href='#{key}'>{html.escape(title)}</a></li>" for key, title, _, _ in sections
        )
        + "</ol></nav>",
    ]
    for key, title, header, rows in sections:
        out.append(f"<h2 id='{key}'>{html.escape(title)}</h2>")
        if key in NOTES:
            text = html.escape(" ".join(NOTES[key].split()))
            out.append("<p>" + re.sub(r"`([^`]+)`", r"<code>\1</code>", text) + "</p>")
        table = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
        for row in rows:
            table.append(
                "<tr>"
                + "".join(
                    f"<td{_cell_class(c)}>{html.escape(c.replace('**', ''))}</td>" for c in row
                )
                + "</tr>"
            )
        table.append("</table>")
        if key in ("scenarios", "pairs"):  # long: collapsed
            out.append(
                f"<details><summary>show the {len(rows)} rows</summary>{''.join(table)}</details>"
            )
        else:
            out.append("".join(table))
        for name, caption, section in figs:
            if section == key:
                data = base64.b64encode((fig_dir / name).read_bytes()).decode()
                out.append(
                    f"<figure id='{name}'><img alt='{html.escape(caption)}' "
                    f"src='data:image/png;base64,{data}'>"
                    f"<figcaption>{html.escape(caption)}</figcaption></figure>"
                )
    out.append("</body></html>")
    return "\n".join(out)
