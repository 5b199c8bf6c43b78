"""Stage 4, the closed loop: every case that ran on more than one engine or MuJoCo form is
checked against its standalone run — Fig 4.3, the tracking runs, every sweep grid point, the
steady-speed case, the controllers' circles (each experiment calls :func:`pair_checks` on its
own results; the Fig 3.3 line's check is experiments/fig3_3.py's, with :func:`tolerance`).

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

Every check carries a typed :class:`~.records.Subject` (family, form, quantity, the case and
its coordinates), from which the report draws its pair table, worst points and heat maps, and
``details`` = {standalone, other, signed} (signed: the difference with its sign);
``metrics.json`` records the subject's family, case, form and quantity in ``details`` too.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable

import numpy as np

from ballbot.mjcf.builder import imd_of
from ballbot.model.analysis import SteadyMetrics

from .checks import D_MIN
from .records import Check, Result, Subject, check, measured_only, not_compared
from .scenarios import Scenario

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


def groups(results: Iterable[Result]) -> dict[str, dict[str, Result]]:
    """case -> form -> result, for the cases that ran in more than one form, the standalone
    model among them (the soft damper's runs are measured only: never paired)."""
    out: dict[str, dict[str, Result]] = {}
    for r in results:
        if r.run.case is None or measured_only(r.form):
            continue
        out.setdefault(r.run.case, {})[r.form] = r
    return {c: g for c, g in out.items() if len(g) > 1 and "standalone" in g}


@functools.cache
def _scene_timestep(variant: str, form: str) -> float:
    import mujoco

    from ballbot.mjcf import xml_path

    return float(mujoco.MjModel.from_xml_path(str(xml_path(variant, form=form))).opt.timestep)


def tolerance(s: Scenario, quantity: str, yaw_rate: float) -> tuple[float, str]:
    """Tolerance of one quantity for the form ``s`` runs in, and why (``yaw_rate``: the
    standalone run's)."""
    variant = s.variant
    if quantity == "yaw_rate" and variant == "ball_yaw":
        return BALL_YAW_YAW_FLOOR, (
            "zero by symmetry, compared in absolute terms (rad/s) against its noise floor: "
            "a tenth of the ball's torsional slip (≤ 1e-5 rad/s, constraint 3)"
        )
    if s.mujoco_form == "freebody":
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
        }[imd_of(s.mujoco_imd, s.mujoco_form)]
    if quantity in ("attitude_error_rms", "trajectory") and abs(yaw_rate) > 0:
        dt = s.mujoco_timestep or _scene_timestep(variant, s.mujoco_form)
        zoh = abs(yaw_rate) * dt / 2
        tol += zoh
        why += (
            f"; plus the control's zero-order hold: MuJoCo holds the torque over a {dt * 1e3:g} ms "
            f"step while the body turns at {abs(yaw_rate):.3g} rad/s, a lag of |ψ̇| dt / 2 = "
            f"{zoh:.2g} rad (measured first order in dt: 2.0e-3, 1.0e-3, 4.9e-4 of A at 2, 1, "
            "0.5 ms, IMD A = 10°, T = 20 s)"
        )
    return tol, why


def _difference(quantity: str, a: SteadyMetrics, b: SteadyMetrics,
                s: Scenario) -> tuple[float, float]:  # fmt: skip
    """(measured, signed) difference of a quantity between standalone ``a`` and ``b``."""
    key = _KEYS[quantity]
    va, vb = getattr(a, key), getattr(b, key)
    d = vb - va
    if quantity == "yaw_rate" and s.variant == "ball_yaw":
        return abs(d), d
    if quantity == "attitude_error_rms":
        d /= s.amplitude_deg
        return abs(d), d
    rel = d / abs(va) if va else math.inf
    return abs(rel), rel


def tilt_difference(a: Result, b: Result, horizon: float) -> float:
    """Largest |θ_b − θ_a| (rad) over the first ``horizon`` seconds of two results' series."""
    sa, sb = a.series, b.series
    if sa is None or sb is None:
        return math.inf
    n = min(len(sa.t), len(sb.t))
    if n == 0 or not np.allclose(sa.t[:n], sb.t[:n], atol=1e-6):
        return math.inf
    sel = sa.t[:n] <= horizon + 1e-9
    dx = sb.theta_x[:n][sel] - sa.theta_x[:n][sel]
    dy = sb.theta_y[:n][sel] - sa.theta_y[:n][sel]
    return float(np.max(np.hypot(dx, dy))) if sel.any() else math.inf


def pair_checks(results: Iterable[Result], headline: bool = False) -> list[Check]:
    """The checks of every multi-form case of ``results`` (see the module docstring), by case
    and form. ``headline``: the report's headline pairs (Fig 4.3), whose ids are the ones stage
    4 has always given them, ``closed_loop_{variant}_{form}_{quantity}``; every other pair's is
    ``pair/{case}/{form}/{quantity}``."""
    out = []
    for case, by_form in sorted(groups(results).items()):
        a_res = by_form["standalone"]
        for form, b_res in sorted(by_form.items()):
            if form == "standalone":
                continue
            out += _pair(_Pair(case, b_res, headline), a_res)
    return out


class _Pair:
    """How the checks of one form of a case are named and what they are about."""

    def __init__(self, case: str, b: Result, headline: bool) -> None:
        self.case, self.b, self.headline = case, b, headline

    def cid(self, quantity: str) -> str:
        if self.headline:
            return f"closed_loop_{self.b.scenario.variant}_{self.b.form}_{quantity}"
        return f"pair/{self.case}/{self.b.form}/{quantity}"

    def subject(self, quantity: str) -> Subject:
        s = self.b.scenario
        return Subject(self.b.run.experiment, self.b.form, quantity, variant=s.variant,
                       controller=s.controller, amplitude_deg=s.amplitude_deg, period=s.period,
                       case=self.case, headline=self.headline)  # fmt: skip


def _pair(p: _Pair, a_res: Result) -> list[Check]:
    """The checks of ``p``'s form against the standalone run ``a_res``."""
    b_res = p.b
    sc, form = b_res.scenario, b_res.form
    label = f"{p.case}: {form} vs standalone"
    ended = [
        f"{f} {r.status} at {r.t_end:.3g} s ({r.reason})"
        for f, r in (("standalone", a_res), (form, b_res))
        if not r.ok
    ]
    if len(ended) == 1:
        return [
            check(
                p.cid("ended_early"),
                4,
                f"{label}: both runs complete",
                math.inf,
                0.0,
                "a run that ends early while the other does not disagrees: " + ended[0],
                subject=p.subject("completion"),
            )
        ]
    a, b = a_res.steady_figures, b_res.steady_figures
    not_steady = ended or [
        f"{f}: {s.not_steady_reason if s else (r.steady_note or 'no steady figures')}"
        for f, s, r in (("standalone", a, a_res), (form, b, b_res))
        if s is None or s.steady is False
    ]
    if not_steady:
        why = "; ".join(not_steady)
        yaw = a.yaw_rate_radps if a else 0.0
        tol, reason = tolerance(sc, "trajectory", yaw)
        d = tilt_difference(a_res, b_res, HORIZON_S) / math.radians(sc.amplitude_deg)
        return [
            not_compared(
                p.cid("steady"),
                4,
                f"{label}: steady figures",
                f"not compared, {why}; compared on the tilt over the first {HORIZON_S:g} s "
                "instead",
                p.subject("steady"),
            ),
            check(
                p.cid("trajectory"),
                4,
                f"{label}: tilt over the first {HORIZON_S:g} s",
                d,
                tol,
                reason + "; measured: max |θ − θ_standalone| / A over the horizon",
                {"signed": d},
                subject=p.subject("trajectory"),
            ),
        ]
    assert a is not None and b is not None  # both steady: not_steady is empty
    out = []
    for q in QUANTITIES:
        tol, reason = tolerance(sc, q, a.yaw_rate_radps)
        measured, signed = _difference(q, a, b, sc)
        how = (
            "absolute difference (rad/s)"
            if q == "yaw_rate" and sc.variant == "ball_yaw"
            else "difference / A"
            if q == "attitude_error_rms"
            else "relative difference"
        )
        out.append(
            check(
                p.cid(q),
                4,
                f"{label}: {q.replace('_', ' ')}",
                measured,
                tol,
                f"{reason}; measured: {how}",
                {"standalone": getattr(a, _KEYS[q]), "other": getattr(b, _KEYS[q]),
                 "signed": signed},
                subject=p.subject(q),
            )
        )
    return out
