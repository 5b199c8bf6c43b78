"""The controllers side by side: pure PD, 2.5D and 3D inverse dynamics, and the LQR, on the same
scenarios, for both variants, on both engines.

Per variant, controller and engine:

- **steady tracking error**: the attitude-error rms over the steady window of a circle
  (A = 5°, T = 5 s, 10 s spiral-out, 40 s), and its **peak torque**, the largest component of
  τ_b over the run;
- **push recovery**: the largest horizontal impulse at the body's COM (along x, from upright
  rest) the controller recovers from;
- **region of attraction**: the largest initial tilt (about x, from rest) it recovers from.

Every run has motors that saturate at :data:`TORQUE_LIMIT` per component of τ_b: the thesis
gives no limit, and without one every controller here recovers from a 59° initial tilt (the
fall is at 60°) and the ID controllers from a 1000 N s push (measured: then PD ends 2.5° tilted
after 8 s and the station-keeping LQR falls), so the last two figures would say little.
*Recovered* means: no fall or failure for :data:`RECOVERY_S` s, and a tilt below
:data:`UPRIGHT_DEG` at the end. The PD and inverse-dynamics controllers hold the attitude only,
so a pushed robot recovers by rolling away; the LQR keeps station (it holds the ball at the
origin), so it must also stop the ball, and saturates sooner.

The thresholds are found by bisection on [0, :func:`push_max`] and [0, :data:`TILT_MAX_DEG`],
all chains advancing one round at a time through the harness's pool and cache; a threshold at
the top of its range is reported as "at least". Bisection assumes that recovery is monotone in
the push and the tilt.

Cross-engine checks (stage 7): the two engines' thresholds and peak torques. The tracking runs
are one case per variant and controller (``controllers/{variant}/{controller}``, a run per
form), so stage 4 checks their steady figures, the tracking error among them.
"""

from __future__ import annotations

import math

from ballbot.mjcf.names import MJCF_VARIANTS
from ballbot.model.controllers import (
    CONTROLLERS,
    DEFAULT_GAINS,
    THESIS_TORQUE_LIMIT,
    body_torque_limit,
)

from ..experiment import Context, Findings, Section, cell, paired_forms
from ..pairs import pair_checks
from ..records import Check, Result, Results, Run, Subject, check
from ..scenarios import Scenario, run_all

NAME = "controllers"
VARIANTS = MJCF_VARIANTS  # the twin's variants (mjcf.names)
#: N m per component of τ_b for Table 3.3 (the model's, also the shipped MJCF's ctrlrange); another
#: robot gets the same fraction of its own m_b g l (:func:`torque_limit`)
TORQUE_LIMIT = THESIS_TORQUE_LIMIT
TRACK_AMPLITUDE_DEG = 5.0  # the circle's: its torque stays below the limit for every controller
RECOVERY_S = 8.0
UPRIGHT_DEG = 1.0
PUSH_MAX_NS = 1000.0
TILT_MAX_DEG = 59.0  # the fall is at 60°
ROUNDS = {"quick": 6, "default": 9, "full": 12}
#: stage 7's allowance for the engines' difference beyond the bisection's resolution: the
#: contact's softness (1e-4 relative, stage 2; the IMD's contact pair is as hard) moves a
#: recovery boundary by far less than this; measured differences are given in the report
THRESHOLD_REL = 0.02
#: the peak torque sits where the spiral-out starts and ends; the engines' steps (RK45 against
#: a 1 ms zero-order hold) and the contact's softness move it: measured ≤ 0.3 % (the IMD's PD)
PEAK_TORQUE_REL = 0.01


def _against_thesis(params: dict | None, measure) -> float:
    """``measure`` of the robot (``params``: its overrides of Table 3.3) over Table 3.3's."""
    from ballbot.model import BallbotParams

    thesis = BallbotParams.thesis()
    return measure(thesis.with_overrides(params or {})) / measure(thesis)


def torque_limit(params: dict | None = None) -> float:
    """The motors' limit per component of τ_b of the robot whose overrides of Table 3.3 are
    ``params`` (model.controllers.body_torque_limit)."""
    from ballbot.model import BallbotParams

    return body_torque_limit(BallbotParams.thesis().with_overrides(params or {}))


def push_max(params: dict | None = None) -> float:
    """:data:`PUSH_MAX_NS` scaled by the robot's momentum scale m_b √(g l) against Table 3.3's
    (kugle: 0.24, so its quick bisection still resolves its ~30 N s threshold)."""
    return PUSH_MAX_NS * _against_thesis(params, lambda p: p.m_b * math.sqrt(p.g * p.l))


def engines_forms(engines) -> tuple[str, ...]:
    return tuple(e for e in engines if e in ("standalone", "mujoco"))


def _base(name: str, variant: str, controller: str, engine: str, **kw) -> Scenario:
    """A scenario of the comparison: the controller's default gains (the LQR has none) and the
    robot's torque limit (``params``: the robot's overrides of Table 3.3)."""
    gains = DEFAULT_GAINS.get(controller)
    return Scenario(
        name,
        engine=engine,
        variant=variant,
        controller=controller,
        kp=gains.kp if gains else 0.0,
        kd=gains.kd if gains else 0.0,
        torque_limit=torque_limit(kw.get("params")),
        **kw,
    )


def runs(ctx: Context) -> list[Run]:
    """The circle runs, paired on the engines (the IMD also in the frictionloss form on
    MuJoCo, as every tracking pair of the harness)."""
    out = []
    for variant in VARIANTS:
        for controller in CONTROLLERS:
            case = f"{NAME}/{variant}/{controller}"
            for form, kw in paired_forms(variant, engines_forms(ctx.engines)):
                s = _base(f"{case}/{form}", variant, controller,
                          amplitude_deg=TRACK_AMPLITUDE_DEG, duration=40.0, sample_rate=50.0,
                          params=dict(ctx.robot), **kw)  # fmt: skip
                out.append(Run(ctx.scenario(s), NAME, case))
    return out


def recovered(result: Result) -> bool:
    tilt = result.final_tilt_deg
    return result.ok and tilt is not None and tilt < UPRIGHT_DEG


class Chain:
    """One bisection: the largest value of ``quantity`` (push or tilt) recovered from."""

    def __init__(self, quantity: str, variant: str, controller: str, engine: str, top: float):
        self.quantity, self.variant = quantity, variant
        self.controller, self.engine = controller, engine
        self.lo, self.hi, self.top = 0.0, top, top
        self.runs: list[tuple[float, bool, str]] = []  # (value, recovered, status)
        self.censored = False  # recovered at the top of the range
        self.done = False

    def scenario(self, value: float, params=None, twin_params=None) -> Scenario:
        kw = {"push_ns": value} if self.quantity == "push" else {"initial_tilt_deg": value}
        return _base(
            f"controllers/{self.quantity}/{self.variant}/{self.controller}/{self.engine}"
            f"@{value:.9g}",
            self.variant,
            self.controller,
            self.engine,
            reference="upright",
            duration=RECOVERY_S,
            sample_rate=20.0,
            params=dict(params or {}),
            **kw,
        ).for_twin(twin_params)

    def next_value(self, first: bool) -> float:
        return self.top if first else 0.5 * (self.lo + self.hi)

    def record(self, value: float, result: Result, first: bool) -> None:
        ok = recovered(result)
        self.runs.append((value, ok, result.status))
        if first:
            if ok:
                self.lo, self.censored, self.done = value, True, True
            return
        if ok:
            self.lo = value
        else:
            self.hi = value

    def as_dict(self) -> dict:
        return {
            "threshold": self.lo,
            "bracket": [self.lo, self.hi],
            "at_least": self.censored,
            "runs": [{"value": v, "recovered": ok, "status": st} for v, ok, st in self.runs],
        }


def bisect(chains, rounds, cache, params=None, twin_params=None, **run_kw) -> None:
    """Advance every chain ``rounds`` + 1 evaluations (the top of the range first), one round of
    all chains at a time through :func:`run_all`."""
    for i in range(rounds + 1):
        live = [c for c in chains if not c.done]
        if not live:
            return
        todo = []
        for c in live:
            value = c.next_value(i == 0)
            todo.append((c, value, c.scenario(value, params, twin_params)))
        results = run_all(
            [s for _, _, s in todo],
            cache,
            label=f"controllers: round {i + 1} of {rounds + 1}",
            **run_kw,
        )
        for c, value, s in todo:
            c.record(value, Result.from_entry(Run(s, NAME), results[s.name]), i == 0)


def evaluate(ctx: Context, results: Results, staged: list[Check]) -> Findings:
    """The side-by-side table, its stage-7 checks and the circle runs' pairs (stage 4)."""
    rounds = ROUNDS.get(ctx.level, ROUNDS["default"])
    forms = engines_forms(ctx.engines)
    tops = {"push": push_max(ctx.robot), "tilt": TILT_MAX_DEG}
    chains = [
        Chain(q, v, c, e, tops[q])
        for q in ("push", "tilt")
        for v in VARIANTS
        for c in CONTROLLERS
        for e in forms
    ]
    bisect(chains, rounds, ctx.cache, ctx.robot, ctx.twin_params, **ctx.run_kw)
    by = {(c.quantity, c.variant, c.controller, c.engine): c for c in chains}
    circles = results.where(NAME)
    checks = pair_checks(circles)
    rows = []
    for v in VARIANTS:
        for ctrl in CONTROLLERS:
            row: dict = {"variant": v, "controller": ctrl, "engines": {}}
            for e in forms:
                r = results.one(NAME, e, variant=v, controller=ctrl)
                steady = r.steady_figures if r is not None else None
                row["engines"][e] = {
                    "status": r.status if r is not None else None,
                    "tracking_error_rms_deg": steady.attitude_error_rms_deg if steady else None,
                    "yaw_rate_radps": steady.yaw_rate_radps if steady else None,
                    "peak_torque_nm": r.peak_torque_nm if r is not None else None,
                    "push_ns": by[("push", v, ctrl, e)].as_dict(),
                    "tilt_deg": by[("tilt", v, ctrl, e)].as_dict(),
                }
            rows.append(row)
            if len(forms) == 2:
                checks += _checks(row, rounds, tops)
    table = {
        "torque_limit_nm": torque_limit(ctx.robot),
        "tracking": {"amplitude_deg": TRACK_AMPLITUDE_DEG, "period_s": 5.0, "t_setup_s": 10.0},
        "recovery": {
            "duration_s": RECOVERY_S,
            "upright_deg": UPRIGHT_DEG,
            "push_max_ns": tops["push"],
            "tilt_max_deg": TILT_MAX_DEG,
            "bisection_rounds": rounds,
        },
        "rows": rows,
    }
    limit = table["torque_limit_nm"]
    return Findings(
        checks=checks,
        metrics={"controllers": table},
        sections=[Section(
            "controllers",
            "Controllers side by side: tracking, peak torque, push recovery, region of attraction"
            + (f" (motors saturating at {limit:.3g} N m)" if limit else ""),
            ["variant", "controller", "tracking error rms (deg)", "steady yaw rate (rad/s)",
             "peak torque on the circle (N m)", "push recovered (N s)",
             "initial tilt recovered (deg)", "cross-engine checks"],
            controller_rows(table, checks),
            NOTE,
        )],
    )


def _checks(row: dict, rounds: int, tops: dict | None = None) -> list[Check]:
    v, ctrl = row["variant"], row["controller"]
    sa, mj = row["engines"]["standalone"], row["engines"]["mujoco"]
    tops = tops or {"push": PUSH_MAX_NS, "tilt": TILT_MAX_DEG}
    out = []
    for q, key, unit in (("push", "push_ns", "N s"), ("tilt", "tilt_deg", "deg")):
        a, b, top = sa[key], mj[key], tops[q]
        width = top / 2**rounds  # the bisection's resolution
        tol = 2 * width + THRESHOLD_REL * max(a["threshold"], b["threshold"])
        measured = abs(a["threshold"] - b["threshold"])
        if a["at_least"] != b["at_least"]:
            measured = math.inf  # one engine recovers at the top of the range, the other not
        if not a["at_least"] and tol >= 0.5 * a["threshold"]:
            # a check this coarse could not tell a threshold from none: refuse to pass it
            measured = math.inf
        what = "push recovered from" if q == "push" else "initial tilt recovered from"
        out.append(
            check(
                f"{NAME}/{v}/{ctrl}/{q}/mujoco",
                7,
                f"{v}, {ctrl}: largest {what} ({unit}), MuJoCo vs standalone",
                measured if math.isfinite(measured) else float("nan"),
                tol,
                f"two bisection steps ({width:.3g} {unit} each: either boundary may fall anywhere "
                f"in its last bracket) + {THRESHOLD_REL:.0%} of the threshold for the engines' "
                "difference (contact softness)",
                {"standalone": a["threshold"], "mujoco": b["threshold"], "unit": unit},
                subject=Subject(NAME, "mujoco", q, variant=v, controller=ctrl),
            )
        )
    a, b = sa["peak_torque_nm"], mj["peak_torque_nm"]
    recorded = a is not None and b is not None
    out.append(
        check(
            f"{NAME}/{v}/{ctrl}/peak_torque/mujoco",
            7,
            f"{v}, {ctrl}: peak torque on the circle, MuJoCo vs standalone (relative)",
            abs(a - b) / max(abs(a), 1e-9) if recorded else float("nan"),
            PEAK_TORQUE_REL,
            "the peak sits where the spiral-out starts and ends; the engines' steps (RK45 "
            "against a 1 ms zero-order hold) and the contact's softness move it (≤ 0.3 % "
            "measured)"
            if recorded
            else "a run of the pair gave no torque record",
            {"standalone": a, "mujoco": b, "unit": "N m"} if recorded else None,
            subject=Subject(NAME, "mujoco", "peak_torque", variant=v, controller=ctrl),
        )
    )
    return out



def controller_rows(table: dict, checks: list[Check]) -> list[list[str]]:
    """One row per variant and controller; each cell "standalone / MuJoCo"; the last column the
    verdicts of the checks on those pairs (stage 7, and stage 4 on the tracking run)."""

    def both(engines, get, fmt=cell):
        return " / ".join(fmt(get(e)) for e in engines.values())

    def threshold(d):
        return ("≥ " if d["at_least"] else "") + f"{d['threshold']:.4g}"

    rows = []
    for r in table.get("rows", []):
        engines = r["engines"]
        v, c = r["variant"], r["controller"]
        mine = [x for x in checks if x.subject is not None and x.subject.family == NAME
                and x.subject.variant == v and x.subject.controller == c]  # fmt: skip
        if len(engines) < 2:
            verdict = "one engine: nothing to compare"
        elif not mine:
            verdict = "FAILED: no check on this row"  # a row shown side by side is checked
        else:
            bad = [x.id for x in mine if not x.passed]
            verdict = f"PASS ({len(mine)} checks)" if not bad else "FAILED: " + ", ".join(bad)
        tracking = both(engines, lambda e: e["tracking_error_rms_deg"])
        err = next((x for x in mine if x.subject is not None and x.subject.is_pair
                    and x.subject.form == "mujoco"
                    and x.subject.quantity == "attitude_error_rms"), None)  # fmt: skip
        if err is not None:  # the quantity stage 4 compares: the difference relative to A
            tracking += f" (Δ/A {cell(err.measured)} ≤ {cell(err.tolerance)})"
        rows.append(
            [
                v,
                c,
                tracking,
                both(engines, lambda e: e.get("yaw_rate_radps")),
                both(engines, lambda e: e["peak_torque_nm"]),
                both(engines, lambda e: e["push_ns"], threshold),
                both(engines, lambda e: e["tilt_deg"], threshold),
                verdict,
            ]
        )
    return rows


NOTE = f"""Pure PD, 2.5D and 3D inverse dynamics (the thesis's default gains) and the
LQR (Bryson's rule, `ballbot simulate --controller lqr`) on the same scenarios, each cell
"standalone / MuJoCo". Motors saturate at {TORQUE_LIMIT:g} N m per component of τ_b for
Table 3.3, another robot at the same fraction of its m_b g l (an assumption: the thesis gives no
limit, and without one every controller recovers from a 59° initial tilt, the fall being at 60°,
and the ID controllers from a {PUSH_MAX_NS:g} N s push). Tracking: a circle with spiral-out,
A = {TRACK_AMPLITUDE_DEG:g}°, T = 5 s, the error rms over its steady window. Push: the
largest horizontal impulse at the body's COM, from upright rest; tilt: the largest initial tilt
from rest; recovered = no fall for {RECOVERY_S:g} s and a tilt below {UPRIGHT_DEG:g}° at
the end; found by bisection ("≥" marks the top of the range). PD and ID hold the attitude only
(a pushed robot rolls away); the LQR keeps station, so it must also stop the ball. The IMD's
body yaws freely on the circle (its yaw has no input): the thesis's controllers measure the tilt
rate as ω_b,xy, which that yaw pollutes (hence their IMD error), while the LQR works in the
heading frame and is unaffected. The last column is the harness's verdict on every pair the row
shows: stage 7 for the thresholds and peak torque, stage 4 for the tracking run, whose error it
compares as the engines' difference relative to A (shown in brackets: an error of 1e-3° is the
difference of two 5° attitudes, and MuJoCo's 1 ms zero-order hold alone moves it by ~1e-4°)."""
