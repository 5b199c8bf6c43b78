"""Drive-level twins (issue 25): the robot as it is driven, on MuJoCo and standalone.

Each shipped drive (kugle's omniwheels, cmu's IMD rollers) runs Fig 4.3's circle, and cmu's
also §4.3.5's steady-speed circle, under the thesis's 3D inverse-dynamics controller twice: on
the drive-level MJCF twin (mjcf/drive.py: wheels with passive rollers, torque through friction,
motors saturating at the set's limit) and on the standalone model with the same drive's
inertia and motor limit (model/drive.py). The steady speed, radius and yaw rate of the two are
compared, as every other pair is. The ideal standalone run of the same robot shows the size of
the effect the twin must resolve: the drive's inertia. For each drive, the twin's balance poles
are also compared with the standalone model's (validation/linearization.py) and its roller
transitions measured (validation/ripple.py).

Not at the quick level: the drive-level twin steps ~10–15× slower than the ideal one (``ballbot
bench``, "drive-level scenes") and runs in the Python loop.
"""

from __future__ import annotations

import numpy as np

from ballbot.mjcf.drive import VARIANT
from ballbot.mjcf.names import DRIVE_FILES
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.drive import resolve_drive
from ballbot.model.params import drive_table

from .. import linearization as LIN
from ..experiment import AddFigure, Context, Findings, Section, cell, circle_duration, overrides_of
from ..figures import legend_below, new_figure
from ..records import Check, Results, Run, Subject, check, not_compared
from ..scenarios import Scenario
from .steady_speed import AMPLITUDE_DEG as SPEED_AMPLITUDE_DEG
from .steady_speed import PERIOD_S as SPEED_PERIOD_S

NAME = "drives"
#: (parameter set, drive kind, circle amplitude in degrees, period in s, the case's tag): Fig
#: 4.3's circle (A 10°, T 5 s) on both drives, and §4.3.5's steady-speed circle on cmu's. Not on
#: kugle's: its motors (0.4575 N m, 1.98 N m at the wheel) saturate for 13 % of that circle, and
#: the robot falls, on the standalone model as on the twin (measured; at Fig 4.3's they saturate
#: at the end of the spiral-out only, 10–11.8 s, 2.5 % of the samples)
CASES = (
    ("kugle", "omni", 10.0, 5.0, "fig4_3"),
    ("cmu", "imd-rollers", 10.0, 5.0, "fig4_3"),
    ("cmu", "imd-rollers", SPEED_AMPLITUDE_DEG, SPEED_PERIOD_S, "speed"),
)
#: the drive-level twin against the standalone model with the drive: the target of the issue.
#: What may differ: the roller transitions' slip (0.1 % of a wheel's turn over two transitions,
#: tests/test_mjcf_drive.py) and ripple (to 3 % of the wheel's rate at a transition), which
#: average over the steady window, and the contacts' softness (1e-4, as the ideal pairs').
#: Measured at 40 s: 0.25 % (kugle, Fig 4.3), 0.13–0.31 % (cmu, Fig 4.3) and 0.23–0.45 % (cmu,
#: the steady-speed circle)
TOLERANCE = 5e-3
#: a ball-yaw robot's yaw rate is zero by symmetry: compared in absolute terms (rad/s)
YAW_FLOOR = 1e-3
QUANTITIES = (("speed", "speed_mps"), ("radius", "radius_fit_m"), ("yaw_rate", "yaw_rate_radps"))
FORMS = ("standalone", "mujoco", "standalone-ideal")
#: the drive-level twin's balance poles (mjd_transitionFD, validation/linearization.py) against
#: the standalone model's with the drive. What may differ: the finite-difference step's
#: resolution of the rollers' convex contacts (over steps 1e-4…1e-3 the poles move by up to
#: 0.5 %, measured) and the suspension's and contacts' compliance. The drive's inertia itself
#: moves the pole by 3.6 % (kugle) and 6.6 % (cmu): this tolerance resolves it
POLE_TOLERANCE = 1e-2
#: MuJoCo's default convex-collider tolerance, with the ideal twin's step (1e-6): what a scene
#: without the drive scenes' ccd_tolerance gets (shown, not checked)
DEFAULT_CCD = 1e-6


def case_of(name: str, kind: str, tag: str) -> str:
    return f"{NAME}/{name}-{kind}/{tag}"


def probe_cases() -> list[tuple[str, str, float, float, str]]:
    """The first case of each drive: where its poles, ripple and speed are measured."""
    seen: dict[str, tuple[str, str, float, float, str]] = {}
    for c in CASES:
        seen.setdefault(c[1], c)
    return list(seen.values())


def _scenario(name: str, kind: str, amplitude: float, period: float, tag: str, engine: str,
              ideal: bool, duration: float) -> Scenario:  # fmt: skip
    """One run of a case; the twin's run of each drive's first case (probe_cases) measures
    the roller transitions as it goes (validation/ripple.py)."""
    table, _ = drive_table(name)
    params = BallbotParams.named(name)
    variant = VARIANT[kind]
    label = "standalone-ideal" if ideal else engine
    probed = engine == "mujoco" and (name, kind, amplitude, period, tag) in probe_cases()
    return Scenario(f"{case_of(name, kind, tag)}/{label}", engine=engine, variant=variant,
                    controller="id3d", amplitude_deg=amplitude, period=period,
                    duration=duration, params=overrides_of(params),
                    drive={} if ideal else dict(table or {}),
                    probe="ripple" if probed else "")  # fmt: skip


def runs(ctx: Context) -> list[Run]:
    if ctx.level == "quick" or "mujoco" not in ctx.engines:
        return []
    out = []
    for name, kind, amplitude, period, tag in CASES:
        case = case_of(name, kind, tag)
        for engine, ideal in (("standalone", False), ("mujoco", False), ("standalone", True)):
            s = _scenario(name, kind, amplitude, period, tag, engine, ideal,
                          circle_duration(ctx.level))  # fmt: skip
            # its own robot, not the context's; the ideal run is no form of the case's pair
            out.append(Run(s, NAME, None if ideal else case))
    return out


def _label(r) -> str:
    return "standalone-ideal" if not r.scenario.drive else r.scenario.engine


def evaluate(ctx: Context, results: Results, staged: list[Check]) -> Findings:
    checks, rows, numbers = [], [], []
    for name, kind, amplitude, period, tag in CASES:
        case = case_of(name, kind, tag)
        found = {_label(r): r for r in results.where(NAME) if r.name.startswith(case + "/")}
        if not found:
            continue
        base, twin = found.get("standalone"), found.get("mujoco")
        variant = VARIANT[kind]
        for quantity, attr in QUANTITIES:
            subject = Subject(NAME, "mujoco", quantity, variant=variant, controller="id3d",
                              amplitude_deg=amplitude, period=period, case=case)  # fmt: skip
            cid = f"pair/{case}/mujoco/{quantity}"
            label = (f"{DRIVE_FILES[kind][1]} ({name}): {quantity} vs the standalone model "
                     "with the drive")  # fmt: skip
            a = base.steady_figures if base else None
            b = twin.steady_figures if twin else None
            if a is None or b is None or not (a.steady and b.steady):
                checks.append(not_compared(cid, 4, label, "a run ended early or is not steady",
                                           subject))  # fmt: skip
                continue
            va, vb = getattr(a, attr), getattr(b, attr)
            if quantity == "yaw_rate" and variant == "ball_yaw":
                measured, tol = abs(vb - va), YAW_FLOOR
                why = "zero by symmetry, compared in absolute terms (rad/s)"
            else:
                measured, tol = abs(vb / va - 1.0), TOLERANCE
                why = (
                    "the issue's target for a drive-level twin; the roller transitions' slip "
                    "(0.1 % of a wheel's turn) and ripple average over the steady window"
                )
            checks.append(check(cid, 4, label, measured, tol, why, subject=subject))
        ref = base.steady_figures if base else None
        for label in FORMS:
            r = found.get(label)
            s = r.steady_figures if r else None
            rel = (None if s is None or ref is None or label == "standalone"
                   else s.speed_mps / ref.speed_mps - 1.0)  # fmt: skip
            numbers.append({"params": name, "drive": kind, "amplitude_deg": amplitude,
                            "period_s": period, "case": tag, "form": label,
                            "status": r.status if r else None,
                            "speed_mps": s.speed_mps if s else None,
                            "radius_m": s.radius_fit_m if s else None,
                            "yaw_rate_radps": s.yaw_rate_radps if s else None})  # fmt: skip
            rows.append([f"{name} {kind}, A {amplitude:g}°, T {period:g} s", label,
                         cell(s.speed_mps if s else None), cell(s.radius_fit_m if s else None),
                         cell(s.yaw_rate_radps if s else None),
                         "–" if rel is None else f"{100 * rel:+.3f} %",
                         cell(r.scenario.duration if r else None)])  # fmt: skip
    if not rows:
        return Findings()
    poles, pole_rows = [], []
    ripples, ripple_rows, series = [], [], {}
    for name, kind, _, _, tag in probe_cases():
        case = case_of(name, kind, tag)
        if not any(r.run.case == case for r in results.where(NAME)):
            continue
        entry, check_ = _poles(name, kind, f"{NAME}/{name}-{kind}")
        poles.append(entry)
        checks.append(check_)
        pole_rows.append([f"{name} {kind}", *(cell(entry[k]) for k in (
            "standalone_ideal", "standalone_drive", "mujoco", "mujoco_default_ccd")),
            f"{100 * entry['relative']:+.3f} %", f"{100 * entry['spread']:.2f} %"])  # fmt: skip
        twin = next((r for r in results.where(NAME)
                     if r.run.case == case and r.scenario.probe), None)  # fmt: skip
        probe = (twin.entry.get("probe") if twin else None) or {
            "status": twin.status if twin else "not run", "figures": None}
        f = probe["figures"]
        ripples.append({"params": name, "drive": kind, "status": probe["status"], "figures": f})
        if f is None:
            ripple_rows.append([f"{name} {kind}", probe["status"], *["–"] * 8])
            continue
        series[f"{name} {kind}"] = {k: np.asarray(v) for k, v in probe["series"].items()}
        ripple_rows.append([
            f"{name} {kind}",
            f"{cell(f['torque_ripple_rms_Nm'])} of {cell(f['torque_rms_Nm'])}",
            f"{cell(f['rate_ripple_rms_radps'])} of {cell(f['rate_rms_radps'])}",
            f"{cell(f['speed_ripple_rms_mps'])} of {cell(f['speed_rms_mps'])}",
            f"{cell(f['handovers_per_s'])} ({cell(f['roller_passing_hz'])})",
            f"{cell(f['rate_handover_peak_radps'])} / {cell(f['rate_between_rms_radps'])}",
            f"{cell(100 * f['rate_locked_share'])} %",
            f"{cell(f['slip_rms_mps'])} rms, {cell(f['slip_max_mps'])} max "
            f"({cell(100 * f['slip_relative'])} %)",
            f"{cell(1e3 * f['penetration_max_m'])}",
        ])  # fmt: skip
    # fmt: off
    return Findings(
        checks=checks,
        metrics={NAME: {"tolerance": TOLERANCE, "rows": numbers,
                        "pole_tolerance": POLE_TOLERANCE, "poles": poles,
                        "ripple": ripples}},
        figures=[lambda add: _ripple_figure(series, add)] if series else [],
        sections=[Section(
            "drive_poles",
            "Drive-level twins: the balance poles",
            ["case", "standalone, ideal (/s)", "standalone with the drive", "MuJoCo twin",
             "MuJoCo twin, default ccd_tolerance", "twin vs standalone with the drive",
             "spread over FD steps"],
            pole_rows,
            "The unstable (balance) poles about upright rest, the larger of the two: "
            "mjd_transitionFD of the drive-level twin's whole state (wheels, rollers and "
            f"suspension; FD step {LIN.DRIVE_FD_EPS:g}, Euler's steps extrapolated to dt → 0), "
            "against SpatialModel.linearize with the drive. The drive scenes set "
            "ccd_tolerance 1e-10: at MuJoCo's default 1e-6 the rollers' convex contacts do not "
            "follow motions below ~1e-5 m and the small-signal dynamics are wrong (the column "
            "'default ccd_tolerance', at the ideal twin's FD step 1e-6; shown, not checked).",
        ), Section(
            "drive_ripple",
            "Drive-level twins: the roller transitions",
            ["case", "motor torque ripple, rms (N m)", "wheel rate ripple, rms (rad/s)",
             "ball speed ripple, rms (m/s)",
             "handovers per wheel (/s) (roller passing at the mean rate)",
             "wheel rate ripple at a handover, mean peak / between, rms (rad/s)",
             "rate ripple locked to the roller phase", "slip at the roller contacts (m/s)",
             "worst penetration (mm)"],
            ripple_rows,
            "One circle period (the drives table's first case of each drive) after 20 s, every "
            "step: the ripple is what remains of a signal after a 0.3 s smoothing "
            "(validation/ripple.py); a handover is where the contact passes to the next roller "
            "(its peak: within ±5 ms); 'locked' is the ripple's share that repeats with the "
            "roller phase (the wheel angle modulo 30°); the "
            "slip is the tangential speed of a roller's contact point relative to the ball's "
            "(against the ball surface's speed there). Measured, not checked.",
        ), Section(
            "drives",
            "Drive-level twins: the robot as it is driven",
            ["case", "form", "speed (m/s)", "radius, fitted (m)", "yaw rate (rad/s)",
             "speed vs standalone with the drive", "run (s)"],
            rows,
            "The drive-level MJCF twins (mjcf/ballbot_omni.xml for kugle, "
            "mjcf/ballbot_imd_rollers.xml for cmu: wheels with passive rollers, torque through "
            "friction) against the standalone model with the same drive's inertia, id3d on a "
            "steady circle; 'standalone-ideal' is the thesis's ideal torque on the same robot, "
            "the size of the drive's effect. Their checks are the rows drives/… of the pairs table.",
        )],
    )
    # fmt: on


def _drive(name: str, kind: str):
    drive = resolve_drive(kind, name)
    assert drive is not None  # every case names a drive kind
    return drive


def _poles(name: str, kind: str, case: str) -> tuple[dict, Check]:
    """The balance poles of a case, standalone and on the twin, and the twin's check."""
    params, drive = BallbotParams.named(name), _drive(name, kind)
    variant = VARIANT[kind]

    def top(model: SpatialModel) -> float:
        ev = model.linearize().eigenvalues
        return float(np.max(ev.real))

    ideal = top(SpatialModel(params, variant))
    want = top(SpatialModel(params, variant, drive=drive))
    cid = f"pair/{case}/mujoco/balance_pole"
    label = f"{DRIVE_FILES[kind][1]} ({name}): balance pole vs the standalone model with the drive"
    subject = Subject(NAME, "mujoco", "balance_pole", variant=variant, case=case)
    try:
        got = {eps: float(LIN.drive_balance_poles(params, drive, eps)[-1])
               for eps in LIN.DRIVE_FD_SPREAD}  # fmt: skip
        default = float(LIN.drive_balance_poles(params, drive, 1e-6, DEFAULT_CCD)[-1])
    except RuntimeError as e:
        entry = {"params": name, "drive": kind, "standalone_ideal": ideal,
                 "standalone_drive": want, "mujoco": None, "mujoco_default_ccd": None,
                 "relative": None, "spread": None}  # fmt: skip
        return entry, not_compared(cid, 6, label, str(e), subject)
    mj = got[LIN.DRIVE_FD_EPS]
    spread = max(abs(v / want - 1.0) for v in got.values())
    entry = {"params": name, "drive": kind, "standalone_ideal": ideal, "standalone_drive": want,
             "mujoco": mj, "mujoco_default_ccd": default, "relative": mj / want - 1.0,
             "spread": spread, "fd_steps": {f"{k:g}": v for k, v in got.items()}}  # fmt: skip
    why = ("the FD step's resolution of the rollers' convex contacts (0.5 % over steps "
           "1e-4…1e-3) and the drive's compliance; the drive's inertia moves the pole 3.6–6.6 %")
    return entry, check(cid, 6, label, abs(mj / want - 1.0), POLE_TOLERANCE, why, subject=subject)


def _ripple_figure(series: dict, add: AddFigure) -> None:
    fig, axes = new_figure(3, len(series), width=5.0, height=3.0)
    for row, (case, s) in zip(axes, series.items(), strict=True):
        t = s["t"]
        sel = t < t[0] + 1.0  # one second of the window
        a, b, c = row
        for k, i in enumerate(s["driven"]):  # a motor in its wheel's colour
            a.plot(t[sel], s["torque_ripple"][sel, k], lw=0.7, color=f"C{i}")
        for i in range(s["rate_ripple"].shape[1]):
            b.plot(t[sel], s["rate_ripple"][sel, i], lw=0.7, color=f"C{i}", label=f"wheel {i}")
            phase = (np.arange(s["rate_signature"].shape[1]) + 0.5) / s["rate_signature"].shape[1]
            c.plot(30.0 * phase, s["rate_signature"][i], marker=".", lw=0.8, color=f"C{i}")
        c.axvline(15.0, color="0.6", lw=0.8, ls="--")
        a.set(xlabel="time (s)", ylabel="torque ripple (N m)", title=f"{case}: motor torques")
        b.set(xlabel="time (s)", ylabel="rate ripple (rad/s)", title=f"{case}: wheel rates")
        c.set(xlabel="wheel angle past a roller's centre (deg)", ylabel="mean rate ripple (rad/s)",
              title=f"{case}: by roller phase (- - handover)")  # fmt: skip
    legend_below(fig)
    add("drive_ripple.png",
        "The roller transitions of the drive-level twins: the ripple of the motor torques (each "
        "in its wheel's colour) and of the wheel rates over one second of a steady circle, and "
        "the rate ripple averaged over the wheel's angle modulo a roller's pitch (30°).",
        "drive_ripple", fig)  # fmt: skip
