"""The MuJoCo formulations side by side: tree, free-body and the IMD's forms against the
standalone model.

Per form: its stage-2 error and softness κ, its Fig 4.3 agreement (the steady speed, and the
tilt over the spiral-out's first 10 s relative to A) and its constraint quality (joint gap,
slip, ball yaw, IMD violation, penetration), and the tree against the free-body file after
10 s of Fig 4.3. It runs nothing of its own: it reads Fig 4.3's runs and stage 2's checks.
The soft IMD damper's row is measured only: no check depends on it.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import INSTANT_KEYS
from ..experiment import Context, Findings, Section, cell
from ..pairs import HORIZON_S, tilt_difference
from ..records import Check, Results, Run
from . import fig4_3

NAME = "forms"
#: (row label, the stage-2 form it shows (variant, form) or None, its Fig 4.3 run (variant, form))
FORMS = (
    ("tree (ballbot.xml)", ("ball_yaw", "mujoco"), ("ball_yaw", "mujoco")),
    ("free-body (ballbot_freebody.xml)", ("ball_yaw", "mujoco-freebody"),
     ("ball_yaw", "mujoco-freebody")),
    ("tree IMD, contact pair (ballbot_imd.xml)", ("imd", "mujoco"), ("imd", "mujoco")),
    ("tree IMD, frictionloss + RK4", ("imd", "mujoco-frictionloss"),
     ("imd", "mujoco-frictionloss")),
    ("free-body IMD, damper kv = 3 (ballbot_freebody_imd.xml)", None, ("imd", "mujoco-freebody")),
    ("tree IMD, soft damper kv = 5 (the 0.3.0 file; measured, not checked)", None,
     ("imd", "mujoco-damper")),
)  # fmt: skip
#: the tree and the free-body file compared after this long of Fig 4.3 (s)
TREE_VS_FREEBODY_S = 10.0


def runs(ctx: Context) -> list[Run]:
    return []  # Fig 4.3's runs


def forms_table(ctx: Context, results: Results, staged: list[Check]) -> dict:
    rows = []
    for label, instant, (variant, form) in FORMS:
        inst = [c for c in staged
                if instant is not None and c.subject is not None and c.subject.family == "instant"
                and (c.subject.variant, c.subject.form) == instant
                and c.subject.quantity in INSTANT_KEYS]  # fmt: skip
        r = results.one(fig4_3.NAME, form, variant=variant)
        if r is None:
            continue  # a level or engine set without this form
        standalone = results.one(fig4_3.NAME, "standalone", variant=variant)
        a = standalone.steady_figures if standalone else None
        b = r.steady_figures
        amplitude = math.radians(r.scenario.amplitude_deg)
        transient = (tilt_difference(standalone, r, HORIZON_S) / amplitude
                     if standalone is not None else math.inf)  # fmt: skip
        rows.append(
            {
                "form": label,
                "fig4_3_transient_over_A": transient if math.isfinite(transient) else None,
                "instantaneous_max_relative_error": max(
                    (c.details["max_relative_error"] for c in inst), default=None
                ),
                "kappa_max": max((c.details["kappa_max"] for c in inst), default=None),
                "fig4_3_speed_relative_difference": abs(b.speed_mps - a.speed_mps) / a.speed_mps
                if a and b
                else None,
                "quality_max": dict(r.residuals_max),
            }
        )
    diff = None
    by = fig4_3.kept(ctx, results).get("ball_yaw", {})
    if "mujoco" in by and "mujoco-freebody" in by:
        ta, tb = by["mujoco"], by["mujoco-freebody"]
        i = int(np.searchsorted(ta.times, TREE_VS_FREEBODY_S))
        j = int(np.searchsorted(tb.times, TREE_VS_FREEBODY_S))
        diff = {
            "attitude_rad": float(np.linalg.norm(ta.attitude[i] - tb.attitude[j])),
            "ball_position_m": float(np.linalg.norm(ta.p_r[i] - tb.p_r[j])),
        }
    return {"rows": rows, "tree_vs_freebody_after_10s": diff}



def rows(table: dict) -> list[list[str]]:
    out = []
    for r in table["rows"]:
        q = r["quality_max"]
        out.append([
            r["form"],
            cell(r["instantaneous_max_relative_error"]),
            cell(r["kappa_max"]),
            cell(r["fig4_3_speed_relative_difference"]),
            cell(r.get("fig4_3_transient_over_A")),
            *(cell(q.get(k)) for k in ("joint_gap", "slip_speed", "ball_yaw_rate", "imd_rate",
                                        "penetration")),
        ])  # fmt: skip
    d = table["tree_vs_freebody_after_10s"]
    if d:
        out.append(["tree − free-body after 10 s of Fig 4.3", *["–"] * 8,
                    f"attitude {d['attitude_rad']:.2e} rad, ball {d['ball_position_m']:.2e} m"])  # fmt: skip
    return out


def evaluate(ctx: Context, results: Results, staged: list[Check]) -> Findings:
    table = forms_table(ctx, results, staged)
    return Findings(
        metrics={"forms": table},
        sections=[Section(
            "forms",
            "MuJoCo formulations vs the standalone model (tree, free-body, IMD forms)",
            ["form", "stage-2 max rel. error", "κ max", "Fig 4.3 speed rel. diff.",
             "Fig 4.3 tilt diff. over 10 s / A", "joint gap (m)", "slip (m/s)",
             "ball yaw (rad/s)", "IMD violation (rad/s)", "penetration (m)"],
            rows(table),
        )],
    )
