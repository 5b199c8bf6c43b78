"""Stage 4, the closed loop: every scenario that ran on more than one engine or MuJoCo form is
checked against its standalone run — Fig 4.3, the tracking runs, every sweep grid point, the
steady-speed case, and the Fig 3.3 line.

A pair of steady runs is compared on four steady figures, each against a tolerance derived per
form (:func:`tolerance`, which says why):

- speed and radius: relative difference;
- yaw rate: relative difference, except for the ball-yaw body, whose yaw rate is zero by
  symmetry: there the absolute difference is compared with its noise floor;
- attitude-error rms: the difference relative to the amplitude A (the error is a small
  difference of two A-sized attitudes).

Steady state is verified first (``ballbot.model.analysis.steadiness``). A pair in which either
run is not steady gets the verdict "not steady", with the reason; it is then compared on its
trajectory instead: the largest tilt difference over the first ``HORIZON_S`` seconds, relative
to A. A pair in which one run ended early (fell, diverged) fails.

Every check carries ``details`` = {family, case, form, quantity, standalone, other, signed}
(signed: the difference with its sign), from which the report draws its worst-point tables and
heat maps.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ballbot.mjcf.builder import imd_of

from .checks import D_MIN, check

QUANTITIES = ("speed", "radius", "yaw_rate", "attitude_error_rms")
_KEYS = {
    "speed": "speed_mps",
    "radius": "radius_m",
    "yaw_rate": "yaw_rate_radps",
    "attitude_error_rms": "attitude_error_rms_deg",
}
HORIZON_S = 10.0  # trajectory comparison of a pair that is not steady
KAPPA_FREEBODY = 4.5e-3  # stage 2's softness of the free-body form (joint equality + contact)
#: the ball-yaw body's yaw rate is zero by symmetry: both engines hold their mean below 1e-5
#: rad/s (the yaw controller against the ball's torsional slip, itself ≤ 1e-5 rad/s, stage
#: constraint 3); the engines' difference, measured ≤ 2e-8 rad/s over the default report, is
#: compared against 1e-6 rad/s, a tenth of that slip
BALL_YAW_YAW_FLOOR = 1e-6


def form_of(scenario: dict) -> str:
    """The engine-and-form label of a scenario (as in its name): standalone, mujoco,
    mujoco-freebody, mujoco-frictionloss, mujoco-damper (mjx likewise)."""
    if scenario["engine"] == "standalone":
        return "standalone"
    label = scenario["engine"]
    if scenario.get("mujoco_form") == "freebody":
        label += "-freebody"
    if scenario.get("mujoco_imd"):  # not the file's own
        label += "-" + scenario["mujoco_imd"]
    return label


#: forms that are measured and shown, never checked: the soft IMD damper of the 0.3.0 files,
#: kept so that a user sees what a soft IMD costs (the report's forms section, ballbot accuracy)
MEASURED_ONLY = ("-damper",)


def measured_only(form: str) -> bool:
    return form.endswith(MEASURED_ONLY)


def groups(results: dict) -> dict[str, dict[str, dict]]:
    """case -> form -> result, the case being the scenario name without its form segment.
    Only cases that ran in more than one form."""
    out: dict[str, dict[str, dict]] = {}
    for name, r in results.items():
        sc = r.get("scenario")
        if not sc:
            continue
        form = form_of(sc)
        parts = name.split("/")
        if form not in parts or measured_only(form):
            continue  # a single-engine scenario (its name has no form segment), or measured only
        case = "/".join(p for p in parts if p != form)
        out.setdefault(case, {})[form] = r
    return {c: g for c, g in out.items() if len(g) > 1 and "standalone" in g}


@functools.cache
def _scene_timestep(variant: str, form: str) -> float:
    import mujoco

    from ballbot.mjcf import xml_path

    return float(mujoco.MjModel.from_xml_path(str(xml_path(variant, form=form))).opt.timestep)


def tolerance(scenario: dict, quantity: str, yaw_rate: float) -> tuple[float, str]:
    """Tolerance of one quantity for a form, and why (``yaw_rate``: the standalone run's)."""
    variant = scenario["variant"]
    if quantity == "yaw_rate" and variant == "ball_yaw":
        return BALL_YAW_YAW_FLOOR, (
            "zero by symmetry, compared in absolute terms (rad/s) against its noise floor: "
            "a tenth of the ball's torsional slip (≤ 1e-5 rad/s, constraint 3)"
        )
    if scenario.get("mujoco_form") == "freebody":
        tol = 10 * KAPPA_FREEBODY
        why = (
            "free-body form: its softness κ ≈ 4.5e-3 (the joint equality adds to the contact; "
            "stage 2), ×10 for the closed loop"
        )
    else:
        tol = 10 * (1 - D_MIN)
        why = "the contact softness, 1e-4 relative, accumulated in the closed loop (×10)"
    if variant == "imd":
        why += {
            "pair": "; the file's IMD contact pair, a hard constraint",
            "frictionloss": "; the hard frictionloss IMD",
            "damper": "; the IMD damper (the free-body file's), whose slip τ_bz/kv averages out "
            "over a steady period",
        }[imd_of(scenario.get("mujoco_imd"), scenario.get("mujoco_form", "tree"))]
    if quantity in ("attitude_error_rms", "trajectory") and abs(yaw_rate) > 0:
        dt = scenario.get("mujoco_timestep") or _scene_timestep(
            variant, scenario.get("mujoco_form", "tree")
        )
        zoh = abs(yaw_rate) * dt / 2
        tol += zoh
        why += (
            f"; plus the control's zero-order hold: MuJoCo holds the torque over a {dt * 1e3:g} ms "
            f"step while the body turns at {abs(yaw_rate):.3g} rad/s, a lag of |ψ̇| dt / 2 = "
            f"{zoh:.2g} rad (measured first order in dt: 2.0e-3, 1.0e-3, 4.9e-4 of A at 2, 1, "
            "0.5 ms, IMD A = 10°, T = 20 s)"
        )
    return tol, why


def _difference(quantity, a: dict, b: dict, scenario: dict) -> tuple[float, float]:
    """(measured, signed) difference of a quantity between standalone ``a`` and ``b``."""
    key = _KEYS[quantity]
    d = b[key] - a[key]
    if quantity == "yaw_rate" and scenario["variant"] == "ball_yaw":
        return abs(d), d
    if quantity == "attitude_error_rms":
        d /= scenario["amplitude_deg"]
        return abs(d), d
    rel = d / abs(a[key]) if a[key] else math.inf
    return abs(rel), rel


def _not_steady(cid, name, reason, details) -> dict:
    return {
        "id": cid,
        "stage": 4,
        "name": name,
        "measured": None,
        "tolerance": 0.0,
        "passed": True,
        "verdict": "not steady",
        "reason": reason,
        "details": details,
    }


def tilt_difference(a: dict, b: dict, horizon: float) -> float:
    """Largest |θ_b − θ_a| (rad) over the first ``horizon`` seconds of two results' series."""
    sa, sb = a.get("series", {}), b.get("series", {})
    if "theta_x" not in sa or "theta_x" not in sb:
        return math.inf
    ta, tb = np.asarray(sa["t"]), np.asarray(sb["t"])
    n = min(len(ta), len(tb))
    if n == 0 or not np.allclose(ta[:n], tb[:n], atol=1e-6):
        return math.inf
    sel = ta[:n] <= horizon + 1e-9
    dx = np.asarray(sb["theta_x"][:n])[sel] - np.asarray(sa["theta_x"][:n])[sel]
    dy = np.asarray(sb["theta_y"][:n])[sel] - np.asarray(sa["theta_y"][:n])[sel]
    return float(np.max(np.hypot(dx, dy))) if sel.any() else math.inf


def _cid(case: str, form: str, quantity: str) -> str:
    parts = case.split("/")
    if parts[0] == "fig4_3" and len(parts) == 2:  # the ids stage 4 has always had
        return f"closed_loop_{parts[1]}_{form}_{quantity}"
    return f"pair/{case}/{form}/{quantity}"


def pair_checks(results: dict) -> list[dict]:
    """The checks of every multi-form case of ``results`` (see the module docstring)."""
    out = []
    for case, by_form in sorted(groups(results).items()):
        a_res = by_form["standalone"]
        for form, b_res in sorted(by_form.items()):
            if form == "standalone":
                continue
            sc = b_res["scenario"]
            base = {"family": case.split("/")[0], "case": case, "form": form}
            label = f"{case}: {form} vs standalone"
            ended = [
                f"{f} {r.get('status')} at {r.get('t_end', 0):.3g} s ({r.get('reason', '')})"
                for f, r in (("standalone", a_res), (form, b_res))
                if r.get("status") != "ok"
            ]
            if len(ended) == 1:
                out.append(
                    check(
                        _cid(case, form, "ended_early"),
                        4,
                        f"{label}: both runs complete",
                        math.inf,
                        0.0,
                        "a run that ends early while the other does not disagrees: " + ended[0],
                        {**base, "quantity": "completion"},
                    )
                )
                continue
            a, b = a_res.get("steady"), b_res.get("steady")
            not_steady = ended or [
                f"{f}: {s['not_steady_reason'] if s else r.get('steady_note', 'no steady figures')}"
                for f, s, r in (("standalone", a, a_res), (form, b, b_res))
                if not s or s.get("steady") is False
            ]
            if not_steady:
                why = "; ".join(not_steady)
                out.append(
                    _not_steady(
                        _cid(case, form, "steady"),
                        f"{label}: steady figures",
                        f"not compared, {why}; compared on the tilt over the first "
                        f"{HORIZON_S:g} s instead",
                        {**base, "quantity": "steady"},
                    )
                )
                yaw = a["yaw_rate_radps"] if a else 0.0
                tol, reason = tolerance(sc, "trajectory", yaw)
                amplitude = math.radians(sc["amplitude_deg"])
                d = tilt_difference(a_res, b_res, HORIZON_S) / amplitude
                out.append(
                    check(
                        _cid(case, form, "trajectory"),
                        4,
                        f"{label}: tilt over the first {HORIZON_S:g} s",
                        d,
                        tol,
                        reason + "; measured: max |θ − θ_standalone| / A over the horizon",
                        {**base, "quantity": "trajectory", "signed": d},
                    )
                )
                continue
            assert a is not None and b is not None  # both steady: not_steady is empty
            for q in QUANTITIES:
                tol, reason = tolerance(sc, q, a["yaw_rate_radps"])
                measured, signed = _difference(q, a, b, sc)
                how = (
                    "absolute difference (rad/s)"
                    if q == "yaw_rate" and sc["variant"] == "ball_yaw"
                    else "difference / A"
                    if q == "attitude_error_rms"
                    else "relative difference"
                )
                out.append(
                    check(
                        _cid(case, form, q),
                        4,
                        f"{label}: {q.replace('_', ' ')}",
                        measured,
                        tol,
                        f"{reason}; measured: {how}",
                        {
                            **base,
                            "quantity": q,
                            "standalone": a[_KEYS[q]],
                            "other": b[_KEYS[q]],
                            "signed": signed,
                        },
                    )
                )
    return out


def fig3_3_checks(fig33: dict) -> list[dict]:
    """The Fig 3.3 line (PD 1000/50, 8°, 8 s): MuJoCo's tilt against the standalone model's."""
    if "mujoco" not in fig33 or "standalone" not in fig33:
        return []
    amplitude = math.radians(8.0)
    d = float(np.max(np.abs(np.asarray(fig33["mujoco"]) - np.asarray(fig33["standalone"]))))
    tol, why = tolerance({"variant": "ball_yaw", "mujoco_form": "tree"}, "trajectory", 0.0)
    return [
        check(
            "pair/fig3_3/mujoco/trajectory",
            4,
            "Fig 3.3 line: MuJoCo vs standalone tilt",
            d / amplitude,
            tol,
            why + "; no yaw, so no zero-order-hold lag; measured: max |θ_y − θ_y,standalone| / A "
            "over 8 s",
            {"family": "fig3_3", "case": "fig3_3", "form": "mujoco", "quantity": "trajectory"},
        )
    ]
