"""Engine cross-checks, staged as in practice (docs/design.md §6): each returns measured values,
a tolerance with its reason, and pass/fail.

1. state mapping round trip; 2. instantaneous dynamics at random consistent states and torques;
3. short open-loop horizons; (4. closed-loop scenarios: see ``experiments``); 5. convergence of
the MuJoCo–standalone difference with the time step.

Every check takes a :class:`Twin` — how the MuJoCo side is built — so that a deliberately wrong
twin (a 2 % heavier body, a flipped torque sign) can be shown to fail (tests/test_validation.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from ballbot.mjcf import build_model, state_map
from ballbot.mjcf.builder import imd_of, set_torque_limit
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import quaternion as quat

from .records import Check, Subject, check, form_label

D_MIN = 0.9999  # solimp of the shipped contact (mjcf/ballbot.xml)

# (variant, IMD form (None: the file's), integrator, MJCF form): the forms compared with the
# thesis model. The free-body IMD is not among them: its file's damper is a penalty, with no
# instantaneous equivalent; stage 4 compares its runs.
FORMS = (
    ("ball_yaw", None, None, "tree"),
    ("imd", "frictionloss", "RK4", "tree"),
    ("imd", None, None, "tree"),
    ("ball_yaw", None, None, "freebody"),
)


@dataclass(frozen=True)
class Twin:
    """How the MuJoCo twin is built for the checks (defaults: the correct one).

    Attributes:
        params: overrides of the robot's parameters for the MJCF only (the standalone side keeps
            the robot's) — e.g. ``{"m_b": 51.66 * 1.02}`` for a wrong twin.
        torque_sign: multiplies the control sent to MuJoCo (−1: a flipped actuator).
        robot: overrides of Table 3.3 for both sides: the robot being validated (``ballbot
            validate --params NAME``; empty: the thesis's).
    """

    params: dict = field(default_factory=dict)
    torque_sign: float = 1.0
    robot: dict = field(default_factory=dict)

    @property
    def robot_params(self) -> BallbotParams:
        """The parameters of the robot being validated (both sides, before ``params``)."""
        return BallbotParams.thesis().with_overrides(self.robot)

    def build(self, variant, imd=None, integrator=None, timestep=None, form="tree"):
        p = self.robot_params.with_overrides(self.params)
        model = build_model(
            p, variant, timestep=timestep, integrator=integrator, imd=imd, form=form
        )
        set_torque_limit(model, None)  # the stages' torques are the thesis's: no motor limit
        return model, state_map(model), mujoco.MjData(model)


def random_states(variant, rng, n, params: BallbotParams | None = None):
    """``n`` random consistent states and torques of a robot: tilts ~0.15 rad, body rates
    ~0.5 rad/s, ball rates ~8 rad/s and torques ~20 N m for Table 3.3. The torques scale with
    the robot's m_b g l against Table 3.3's: they are its operating range (about 6 % of the
    gravity torque of the body lying flat); unscaled, a 16 kg robot (kugle) is asked for contact
    forces ~3× its weight, where the twin's ball slips and the no-slip model no longer holds."""
    thesis = BallbotParams.thesis()
    params = params or thesis
    m = SpatialModel(params, variant)
    scale = (params.m_b * params.g * params.l) / (thesis.m_b * thesis.g * thesis.l)
    out = []
    for _ in range(n):
        q_b = quat.from_rotation_vector(np.r_[rng.normal(size=2) * 0.15, rng.normal()])
        x = m.consistent_state(
            q_b,
            rng.normal(size=3) * 0.5,
            np.r_[rng.normal(size=2) * 8, 0.0],
            rng.normal(size=2),
            quat.from_rotation_vector(rng.normal(size=3)),
        )
        tau = rng.normal(size=3) * 20.0 * scale
        if variant == "imd":
            tau[2] = 0.0
        out.append((x, tau))
    return m, out


# -- stage 1 ------------------------------------------------------------------------------------


def stage1_mapping(twin: Twin, n: int = 50, seed: int = 1) -> list[Check]:
    out = []
    for variant, form in (
        ("ball_yaw", "tree"),
        ("imd", "tree"),
        ("ball_yaw", "freebody"),
        ("imd", "freebody"),
    ):
        _, smap, _ = twin.build(variant, form=form)
        _, cases = random_states(variant, np.random.default_rng(seed), n, twin.robot_params)
        worst = 0.0
        for x, _ in cases:
            y = smap.to_thesis(*smap.from_thesis(x))
            worst = max(worst, float(np.max(np.abs(y - x) / np.maximum(1.0, np.abs(x)))))
        out.append(
            check(
                f"mapping_{variant}" + ("" if form == "tree" else "_freebody"),
                1,
                f"state mapping round trip, {variant} ({form})",
                worst,
                1e-12,
                "pure kinematics: only round-off (~1e-16 per operation) may remain",
                {"states": n},
            )
        )
    return out


# -- stage 2 ------------------------------------------------------------------------------------


def live_rows(model, data) -> np.ndarray:
    """Indices of the constraint rows whose Jacobian is not zero. The IMD pair's normal and
    sliding rows are zero to round-off (≤ 3e-16) in the tree form (docs/mjcf.md): they act on
    nothing (1e3 N × 1e-16 is 1e-13 N), and their constant normal force is no part of any force
    the checks compare."""
    J = data.efc_J.reshape(data.nefc, model.nv)
    return np.flatnonzero(np.abs(J).max(axis=1) > 1e-12) if data.nefc else np.zeros(0, int)


def softness(model, data, rows: np.ndarray | None = None) -> float:
    """κ = ‖A⁻¹ diag(R)‖₂ over the live rows (``rows``: :func:`live_rows`, found if not given),
    A = J M⁻¹ Jᵀ, R = efc_R: MuJoCo's soft constraint forces are f = −(A + R)⁻¹ a₀ against the
    hard f* = −A⁻¹ a₀, so f − f* ≈ −A⁻¹ R f*."""
    rows = live_rows(model, data) if rows is None else rows
    J = data.efc_J.reshape(data.nefc, model.nv)[rows]
    MinvJT = np.zeros((model.nv, len(rows)))
    for i in range(len(rows)):
        row = np.zeros((1, model.nv))
        mujoco.mj_solveM(model, data, row, J[i : i + 1])
        MinvJT[:, i] = row[0]
    R = np.diag(data.efc_R[rows])
    return float(np.linalg.norm(np.linalg.solve(J @ MinvJT, R), 2))


#: the quantities stage 2 compares (its check ids end in them)
INSTANT_KEYS = ("wdot_b", "wdot_r", "a_r", "F_r", "tau_rz", "tau_bz")


def _suffix(imd: str | None, form: str) -> str:
    """A check id's form part: none for the shipped tree file."""
    return ("" if form == "tree" else "_freebody") + (f"_{imd}" if imd else "")


def stage2_instantaneous(twin: Twin, n: int = 20, seed: int = 2) -> list[Check]:
    out = []
    for variant, imd, _, form in FORMS:
        model, smap, data = twin.build(variant, imd, form=form)
        m, cases = random_states(variant, np.random.default_rng(seed), n, twin.robot_params)
        ratios: dict[str, list] = {}
        rel: dict[str, list] = {}
        kappas = []
        for x, tau in cases:
            smap.set_state(data, x)
            data.ctrl[:] = twin.torque_sign * smap.ctrl(tau)
            mujoco.mj_forward(model, data)
            rows = live_rows(model, data)
            kappa = softness(model, data, rows)
            kappas.append(kappa)
            acc = smap.accelerations(data)
            qacc = data.qacc.copy()
            data.qacc[:] = data.qacc_smooth
            free = smap.accelerations(data)
            data.qacc[:] = qacc
            force, torque, _ = smap.ball_contact(data)
            u = m.solve(x, tau)
            # the bound holds for the constraint-force vector as a whole: |δf_i| ≤ κ ‖f‖
            f_norm = float(np.linalg.norm(data.efc_force[rows]))
            pairs: dict[str, tuple[Any, Any, Any]] = {
                "wdot_b": (acc["wdot_b"], u.wdot_b, np.linalg.norm(acc["wdot_b"] - free["wdot_b"])),
                "wdot_r": (acc["wdot_r"], u.wdot_r, np.linalg.norm(acc["wdot_r"] - free["wdot_r"])),
                "a_r": (
                    acc["a_r"],
                    u.Pdot_r / m.params.m_r,
                    np.linalg.norm(acc["a_r"] - free["a_r"]),
                ),
                "F_r": (force, u.F_r, f_norm),
                "tau_rz": (torque[2], u.tau_rz, f_norm),
            }
            if variant == "imd":  # constraint 4's torque: the pair's torsional friction, or the
                # frictionloss dof's force (the only constraint force on robot_rot's z dof)
                dof_z = smap.layout.robot_dof + 2
                pair = imd_of(imd, form) == "pair"
                got = smap.imd_torque(data) if pair else data.qfrc_constraint[dof_z]
                pairs["tau_bz"] = (got, u.tau_bz, f_norm)
            for key, (got, want, scale) in pairs.items():
                err = float(np.linalg.norm(np.atleast_1d(got) - np.atleast_1d(want)))
                ratios.setdefault(key, []).append(err / (2 * kappa * scale + 1e-12))
                rel.setdefault(key, []).append(
                    err / max(float(np.linalg.norm(np.atleast_1d(want))), 1e-12)
                )
        names = {  # INSTANT_KEYS
            "wdot_b": "body angular acceleration",
            "wdot_r": "ball angular acceleration",
            "a_r": "ball acceleration",
            "F_r": "F_r ↔ contact force",
            "tau_rz": "tau_rz ↔ torsional friction",
            "tau_bz": "tau_bz ↔ IMD constraint",
        }
        for key, values in ratios.items():
            out.append(
                check(
                    f"instant_{variant}{_suffix(imd, form)}_{key}",
                    2,
                    f"instantaneous {names[key]}, {variant} ({form}"
                    + (f", {imd_of(imd, form)})" if variant == "imd" else ")"),
                    max(values),
                    1.0,
                    "error as a fraction of the soft-constraint bound 2κ·(constraint part), "
                    "κ = ‖A⁻¹ diag(R)‖ from MuJoCo's own regulariser",
                    {
                        "max_relative_error": max(rel[key]),
                        "kappa_min": min(kappas),
                        "kappa_max": max(kappas),
                        "states": n,
                    },
                    subject=Subject("instant", form_label("mujoco", form, imd), key, variant=variant),
                )
            )
    return out


# -- stages 3 and 5 -----------------------------------------------------------------------------


def _open_loop(twin: Twin, variant, imd, integrator, timestep, x0, tau, horizon, form="tree"):
    model, smap, data = twin.build(variant, imd, integrator, timestep, form)
    smap.set_state(data, x0)
    data.ctrl[:] = twin.torque_sign * smap.ctrl(tau)
    n = round(horizon / model.opt.timestep)
    for _ in range(n):
        mujoco.mj_step(model, data)
    k = smap.velocities(data.qpos, data.qvel)
    return quat.swing_twist(k.q_b)[0], smap.ball_position(data.qpos)[:2], n * model.opt.timestep


# The thesis model has no floor for the body: a horizon is compared only while the body stays
# clear of it, i.e. below the tilt that ends closed-loop runs as a fall (the MJCF body's collision
# shape meets the floor at ~65°).
MAX_COMPARED_TILT = np.radians(60.0)


def _reference(m, x0, tau, horizon):
    """Tilt, ball position (x, y) and the largest tilt on the way of the standalone model."""
    sol = solve_ivp(
        lambda t, x: m.derivative(x, tau[: m.n_inputs]),
        (0, horizon),
        x0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        dense_output=True,
    )
    x = sol.y[:, -1]
    path = sol.sol(np.linspace(0.0, horizon, 101))[6:10].T
    tilt = max(float(np.linalg.norm(quat.swing_twist(q)[0])) for q in path)
    return quat.swing_twist(x[6:10])[0], x[13:15], tilt


def stage3_horizons(twin: Twin, seed: int = 3, horizons=(0.1, 0.25, 0.5)) -> list[Check]:
    """From the same state with the same constant torque, the tilt after 0.1–0.5 s.

    Every form runs its file's (or the stated) integrator at 1 ms; all are RK4, so what may
    remain is the contact softness (the IMD's contact pair is a hard constraint, as hard as the
    ball's contact: no extrapolation, as the 0.3.0 files' damper needed). A horizon on
    which the standalone body tilts beyond ``MAX_COMPARED_TILT`` is not compared: there the MJCF
    body meets the floor, which the thesis model does not have (counted in the details).
    """
    out = []
    rng = np.random.default_rng(seed)
    for variant, imd, integrator, form in FORMS:
        m, cases = random_states(variant, rng, 3, twin.robot_params)
        worst, worst_ball, compared, skipped = 0.0, 0.0, 0, 0
        for x0, tau in cases:
            tau = tau * 0.25
            theta0 = quat.swing_twist(x0[6:10])[0]
            for h in horizons:
                theta, ball, h_exact = _open_loop(
                    twin, variant, imd, integrator, None, x0, tau, h, form
                )
                theta_ref, ball_ref, tilt_max = _reference(m, x0, tau, h_exact)
                if tilt_max > MAX_COMPARED_TILT:
                    skipped += 1
                    continue
                compared += 1
                change = float(np.linalg.norm(theta_ref - theta0)) + 1e-9
                worst = max(worst, float(np.linalg.norm(theta - theta_ref)) / change)
                worst_ball = max(worst_ball, float(np.linalg.norm(ball - ball_ref)))
        label = (
            f"{variant} ({form}, "
            + (f"{imd_of(imd, form)}, " if variant == "imd" else "")
            + (f"{integrator or 'file integrator'})")
        )
        details = {
            "max_ball_position_error_m": worst_ball,
            "horizons_s": list(horizons),
            "compared": compared,
            "not_compared_body_at_floor": skipped,
        }
        tolerance = 10 * (1 - D_MIN)
        out.append(
            check(
                f"horizon_{variant}{_suffix(imd, form)}",
                3,
                f"open-loop tilt after 0.1–0.5 s, {label}",
                worst,
                tolerance,
                "tilt error / tilt change; what may remain is the contact softness, O(1 − d_min) "
                "relative, ×10 for its accumulation over the horizon",
                details,
                passed=bool(worst <= tolerance and compared >= len(horizons)),
            )
        )
    return out


def stage5_convergence(twin: Twin, timesteps=(4e-3, 2e-3, 1e-3, 5e-4), horizon=0.5) -> list[Check]:
    """MuJoCo − standalone difference vs time step, implicitfast: the order is ~1."""
    out = []
    for variant, imd in (("ball_yaw", None), ("imd", None)):
        m = SpatialModel(twin.robot_params, variant)
        x0 = m.consistent_state(
            quat.from_axis_angle(np.array([1.0, 0.6, 0.0]), np.radians(5.0)), (0, 0, 0.5)
        )
        tau = np.zeros(3)
        theta_ref, _, _ = _reference(m, x0, tau, horizon)
        errors = []
        for dt in timesteps:
            theta, _, _ = _open_loop(twin, variant, imd, "implicitfast", dt, x0, tau, horizon)
            errors.append(float(np.linalg.norm(theta - theta_ref)))
        slope = float(np.polyfit(np.log(timesteps), np.log(errors), 1)[0])
        out.append(
            check(
                f"convergence_{variant}",
                5,
                f"difference vs time step, {variant} (implicitfast)",
                abs(slope - 1.0),
                0.25,
                "a first-order integrator's difference must shrink ∝ dt: fitted order within 1 ± 0.25",
                {"timesteps_s": list(timesteps), "tilt_error_rad": errors, "order": slope},
            )
        )
    return out


def run_checks(twin: Twin | None = None, quick: bool = False) -> list[Check]:
    twin = twin or Twin()
    n1, n2 = (20, 8) if quick else (50, 20)
    return [
        *stage1_mapping(twin, n1),
        *stage2_instantaneous(twin, n2),
        *stage3_horizons(twin, horizons=(0.1, 0.5) if quick else (0.1, 0.25, 0.5)),
        *stage5_convergence(
            twin, timesteps=(2e-3, 1e-3, 5e-4) if quick else (4e-3, 2e-3, 1e-3, 5e-4)
        ),
    ]
