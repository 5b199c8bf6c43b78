"""Reports of a validation run: figures, ``report.md``, a self-contained ``report.html`` (figures
embedded) and ``metrics.json`` (schema: ``metrics.schema.json`` beside this module)."""

from __future__ import annotations

import base64
import html
import importlib.resources
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ballbot.model.analysis import STEADY_RADIUS_FIT, STEADY_SPEED_DRIFT, STEADY_YAW_DRIFT

from .checks import D_MIN
from .experiment import NOT_APPLICABLE, SECTIONS, Section, cell
from .pairs import BALL_YAW_YAW_FLOOR, HORIZON_S, KAPPA_FREEBODY
from .records import Check, Claim, Results

SCHEMA_VERSION = 1


# -- metrics.json --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Report:
    """Everything a validation found, typed: what ``metrics.json``, ``report.md`` and
    ``report.html`` are written from.

    Attributes:
        provenance: how and where it ran (``metrics.json``'s ``provenance``).
        checks: every check, staged and of the experiments, in stage order.
        results: every scenario's result.
        claims: the thesis's claims, in the experiments' order.
        parts: the experiments' own entries of ``metrics.json`` (``fig3_3``, ``sweeps``,
            ``steady_speed``, ``forms``, ``controllers``).
        sections: the experiments' own report sections.
    """

    provenance: dict
    checks: list[Check]
    results: Results
    claims: list[Claim]
    parts: Mapping[str, Any] = field(default_factory=dict)
    sections: list[Section] = field(default_factory=list)

    @property
    def summary(self) -> dict:
        return summary(self.checks, self.results, self.claims)

    def metrics(self) -> dict:
        return metrics(self)


def scenario_rows(results: Results) -> list[dict]:
    rows = []
    for name, r in results.items():
        sc = r.scenario
        rows.append(
            {
                "id": name,
                "engine": sc.engine,
                "variant": sc.variant,
                "controller": sc.controller,
                "gains": [sc.kp, sc.kd],
                "amplitude_deg": sc.amplitude_deg,
                "period_s": sc.period,
                "duration_s": sc.duration,
                "parameters": sc.params,
                "status": r.status,
                "reason": r.reason,
                "steady": r.entry.get("steady"),
                "max_speed_mps": r.max_speed_mps,
                "residuals_max": dict(r.residuals_max),
                "wall_time_s": r.wall_time_s,
                "key": r.entry.get("key"),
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


def summary(checks: list[Check], results: Results, claims: list[Claim]) -> dict:
    """The counts the reports open with: checks passed, failed and not steady, the thesis's
    claims by verdict, the runs that ended early."""
    failed = [c.id for c in checks if not c.passed]
    not_steady = [c.id for c in checks if c.not_steady]
    tally: dict[str, int] = {}
    for c in claims:
        if c.verdict != NOT_APPLICABLE:  # another robot's report: counted apart
            tally[c.verdict] = tally.get(c.verdict, 0) + 1
    return {
        "claims_not_applicable": sum(c.verdict == NOT_APPLICABLE for c in claims),
        "passed": not failed,
        "checks": len(checks),
        "checks_passed": len(checks) - len(failed) - len(not_steady),
        "checks_failed": failed,
        "checks_not_steady": not_steady,
        "claims": tally,
        "scenarios": len(results),
        "scenarios_failed": [n for n, r in results.items() if not r.ok],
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


#: the experiments' entries of metrics.json, in the order it has always had them; an entry
#: of another experiment follows (metrics.schema.json must declare it)
PARTS_ORDER = ("steady_speed", "fig3_3", "sweeps", "forms", "controllers")


def metrics(r: Report) -> dict:
    """``metrics.json`` (``metrics.schema.json``): strict JSON (NaN and infinities as null)."""
    parts = {"forms": {"rows": [], "tree_vs_freebody_after_10s": None},
             "controllers": {"rows": []}, **r.parts}  # fmt: skip
    ordered = [k for k in PARTS_ORDER if k in parts] + [k for k in parts if k not in PARTS_ORDER]
    return _jsonable(
        {
            "schema_version": SCHEMA_VERSION,
            "summary": r.summary,
            "provenance": r.provenance,
            "checks": [c.as_dict() for c in r.checks],
            "scenarios": scenario_rows(r.results),
            "claims": [c.as_dict() for c in r.claims],
            **{k: parts[k] for k in ordered},
        }
    )


# -- text reports ----------------------------------------------------------------------------------


def _verdict(c: Check) -> str:
    if c.not_steady:
        return "NOT STEADY"
    return "PASS" if c.passed else "**FAIL**"


def _in_pair_table(c: Check) -> bool:
    """A pair listed in the pairs table, not the checks table; the headline's pairs stay in the
    checks table too, under the ids stage 4 has always given them."""
    return c.subject is not None and c.subject.is_pair and not c.subject.headline


def _attention(checks: list[Check]) -> list[list[str]]:
    """The failed and the not-steady checks, with their numbers (the reports' top)."""
    return [
        [c.id, _verdict(c), cell(c.measured), cell(c.tolerance), c.reason]
        for c in checks
        if not c.passed or c.not_steady
    ]


def pair_rows(checks: list[Check]) -> list[list[str]]:
    """One row per cross-engine pair: its verdict and each quantity's difference/tolerance."""
    by_pair: dict[tuple[str, str], dict[str, Check]] = {}
    for c in checks:
        s = c.subject
        if c.stage != 4 or s is None or not s.is_pair:
            continue
        assert s.case is not None
        by_pair.setdefault((s.case, s.form), {})[s.quantity] = c
    rows = []
    for (case, form), qs in by_pair.items():
        if not all(c.passed for c in qs.values()):
            verdict = "**FAIL**"
        else:
            verdict = "NOT STEADY" if "steady" in qs else "PASS"

        quantities = ("speed", "radius", "yaw_rate", "attitude_error_rms", "trajectory")
        rows.append([case, form, verdict, *(_cell(qs.get(q)) for q in quantities)])
    return rows


def _cell(c: Check | None) -> str:
    if c is None:
        return "–"
    return f"{cell(c.measured)} / {cell(c.tolerance)}" + ("" if c.passed else " FAIL")


def _scenario_rows(results: Results) -> list[list[str]]:
    out = []
    for name, r in results.items():
        st = r.steady
        why = r.reason or (f"not steady: {st.not_steady_reason}"
                           if st is not None and st.steady is False else "")  # fmt: skip
        out.append([
            name,
            r.status,
            cell(st.attitude_error_rms_deg if st else None),
            cell(st.speed_mps if st else None),
            cell(st.radius_m if st else None),
            cell(st.yaw_rate_radps if st else None),
            cell(r.wall_time_s),
            why[:160],
        ])  # fmt: skip
    return out


def sections(r: Report) -> list[Section]:
    """The report's sections in :data:`~.experiment.SECTIONS` order, the failed checks first:
    the generic ones (checks, pairs, claims, scenarios) and the experiments' own."""
    generic = [
        Section(
            "checks",
            "Checks: stages 1–7 and the Fig 4.3 closed loop",
            ["id", "stage", "result", "measured", "tolerance", "reason for the tolerance"],
            [[c.id, str(c.stage), _verdict(c), cell(c.measured), cell(c.tolerance), c.reason]
             for c in r.checks if not _in_pair_table(c)],
            NOTES["checks"],
        ),
        Section(
            "pairs",
            "Cross-engine pairs: every scenario run on more than one engine or form",
            ["case", "form", "verdict", "speed (rel.)", "radius (rel.)", "yaw rate",
             "error rms / A", "tilt, first 10 s / A"],
            pair_rows(r.checks),
            NOTES["pairs"],
        ),
        Section(
            "claims",
            "The thesis's claims",
            ["claim", "where", "verdict", "what this project measures"],
            [[c.claim, c.source, c.verdict, c.evidence] for c in r.claims],
        ),
        Section(
            "scenarios",
            f"Scenarios ({len(r.results)} runs)",
            ["scenario", "status", "error rms (deg)", "speed (m/s)", "radius (m)",
             "yaw rate (rad/s)", "wall (s)", "ended early / not steady: why"],
            _scenario_rows(r.results),
        ),
    ]
    attention = _attention(r.checks)
    if attention:
        generic.append(Section("attention", "Failed and not-steady checks",
                               ["check", "verdict", "measured", "tolerance", "reason"],
                               attention))  # fmt: skip
    everything = generic + list(r.sections)
    keys = [x.key for x in everything]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:  # its anchor and its figures would be repeated
        raise ValueError(f"report sections given twice: {', '.join(twice)}")
    ordered = sorted(everything, key=lambda x: SECTIONS.index(x.key))
    out = []
    for x in ordered:
        header, rows = _drop_empty_columns(x.header, x.rows)
        out.append(Section(x.key, x.title, header, rows, x.note))
    return out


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


def markdown(r: Report, figs: list[tuple[str, str, str]]) -> str:
    s = r.summary
    p = r.provenance
    parts = sections(r)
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
        "Contents: " + " · ".join(f"[{x.title}](#{x.key})" for x in parts),
        "",
    ]
    for x in parts:
        key, header, rows = x.key, x.header, x.rows
        lines += [f'<a id="{key}"></a>', "", f"## {x.title}", ""]
        if x.note:
            lines += [" ".join(x.note.split()), ""]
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
    NOT_APPLICABLE: "na",
}


def _cell_class(c: str) -> str:
    if c in VERDICT_CLASS:
        return f" class='{VERDICT_CLASS[c]}'"
    return " class='fail'" if "FAIL" in c else ""


def html_report(r: Report, figs: list[tuple[str, str, str]], fig_dir) -> str:
    s = r.summary
    p = r.provenance
    parts = sections(r)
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
            f"<li><a href='#{x.key}'>{html.escape(x.title)}</a></li>" for x in parts
        )
        + "</ol></nav>",
    ]
    for x in parts:
        key, header, rows = x.key, x.header, x.rows
        out.append(f"<h2 id='{key}'>{html.escape(x.title)}</h2>")
        if x.note:
            text = html.escape(" ".join(x.note.split()))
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
