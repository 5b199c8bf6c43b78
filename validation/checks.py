"""Engine cross-checks, staged as in practice (DESIGN §6): each returns measured values,
a tolerance with its reason, and pass/fail.

1. state mapping round trip; 2. instantaneous dynamics at random consistent states and torques;
3. short open-loop horizons; (4. closed-loop scenarios: see ``experiments``); 5. convergence of
the MuJoCo–standalone difference with the time step.

Every check takes a :class:`Twin` — how the MuJoCo side is built — so that a deliberately wrong
twin (a 2 % heavier body, a flipped torque sign) can be shown to fail (tests/test_validation.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from ballbot.mjcf import build_model, state_map
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import quaternion as quat

D_MIN = 0.9999  # solimp of the shipped contact (mjcf/ballbot.xml)

# (variant, IMD form, integrator, MJCF form): the forms compared with the thesis model
FORMS = (
    ("ball_yaw", "damper", None, "tree"),
    ("imd", "frictionloss", "RK4", "tree"),
    ("imd", "damper", None, "tree"),
    ("ball_yaw", "damper", None, "freebody"),
)


@dataclass(frozen=True)
class Twin:
    """How the MuJoCo twin is built for the checks (defaults: the correct one).

    Attributes:
        params: overrides of the thesis parameters for the MJCF only (the standalone side keeps
            Table 3.3) — e.g. ``{"m_b": 51.66 * 1.02}`` for a wrong twin.
        torque_sign: multiplies the control sent to MuJoCo (−1: a flipped actuator).
    """

    params: dict = field(default_factory=dict)
    torque_sign: float = 1.0

    def build(self, variant, imd="damper", integrator=None, timestep=None, form="tree"):
        p = BallbotParams.from_mapping({**BallbotParams.thesis().to_dict(), **self.params})
        model = build_model(
            p, variant, timestep=timestep, integrator=integrator, imd=imd, form=form
        )
        return model, state_map(model), mujoco.MjData(model)


def check(cid, stage, name, measured, tolerance, reason, details=None, passed=None) -> dict:
    measured = float(measured)
    ok = bool(measured <= tolerance) if passed is None else bool(passed)
    return {
        "id": cid,
        "stage": stage,
        "name": name,
        "measured": measured,
        "tolerance": float(tolerance),
        "passed": ok and np.isfinite(measured),
        "reason": reason,
        "details": details or {},
    }


def random_states(variant, rng, n):
    m = SpatialModel(BallbotParams.thesis(), variant)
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
        tau = rng.normal(size=3) * 20.0
        if variant == "imd":
            tau[2] = 0.0
        out.append((x, tau))
    return m, out


# -- stage 1 ------------------------------------------------------------------------------------


def stage1_mapping(twin: Twin, n: int = 50, seed: int = 1) -> list[dict]:
    out = []
    for variant, form in (
        ("ball_yaw", "tree"),
        ("imd", "tree"),
        ("ball_yaw", "freebody"),
        ("imd", "freebody"),
    ):
        _, smap, _ = twin.build(variant, form=form)
        _, cases = random_states(variant, np.random.default_rng(seed), n)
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


def softness(model, data) -> float:
    """κ = ‖A⁻¹ diag(R)‖₂, A = J M⁻¹ Jᵀ, R = efc_R: MuJoCo's soft constraint forces are
    f = −(A + R)⁻¹ a₀ against the hard f* = −A⁻¹ a₀, so f − f* ≈ −A⁻¹ R f*."""
    J = data.efc_J.reshape(data.nefc, model.nv)
    MinvJT = np.zeros((model.nv, data.nefc))
    for i in range(data.nefc):
        row = np.zeros((1, model.nv))
        mujoco.mj_solveM(model, data, row, J[i : i + 1])
        MinvJT[:, i] = row[0]
    return float(np.linalg.norm(np.linalg.solve(J @ MinvJT, np.diag(data.efc_R)), 2))


def stage2_instantaneous(twin: Twin, n: int = 20, seed: int = 2) -> list[dict]:
    out = []
    # the IMD damper has no instantaneous equivalent (a penalty)
    for variant, imd, _, form in (f for f in FORMS if not (f[0] == "imd" and f[1] == "damper")):
        model, smap, data = twin.build(variant, imd, form=form)
        m, cases = random_states(variant, np.random.default_rng(seed), n)
        ratios: dict[str, list] = {}
        rel: dict[str, list] = {}
        kappas = []
        dof_z = smap.layout.robot_dof + 2 if form == "tree" else None
        for x, tau in cases:
            smap.set_state(data, x)
            data.ctrl[:] = twin.torque_sign * smap.ctrl(tau)
            mujoco.mj_forward(model, data)
            kappa = softness(model, data)
            kappas.append(kappa)
            acc = smap.accelerations(data)
            qacc = data.qacc.copy()
            data.qacc[:] = data.qacc_smooth
            free = smap.accelerations(data)
            data.qacc[:] = qacc
            force, torque, _ = smap.ball_contact(data)
            u = m.solve(x, tau)
            # the bound holds for the constraint-force vector as a whole: |δf_i| ≤ κ ‖f‖
            f_norm = float(np.linalg.norm(data.efc_force))
            pairs = {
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
            if dof_z is not None and variant == "imd":  # the dof constraint's force is τ_bz
                pairs["tau_bz"] = (data.qfrc_constraint[dof_z], u.tau_bz, f_norm)
            for key, (got, want, scale) in pairs.items():
                err = float(np.linalg.norm(np.atleast_1d(got) - np.atleast_1d(want)))
                ratios.setdefault(key, []).append(err / (2 * kappa * scale + 1e-12))
                rel.setdefault(key, []).append(
                    err / max(float(np.linalg.norm(np.atleast_1d(want))), 1e-12)
                )
        names = {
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
                    f"instant_{variant}{'' if form == 'tree' else '_freebody'}_{key}",
                    2,
                    f"instantaneous {names[key]}, {variant} ({form}, {imd})",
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


def _reference(m, x0, tau, horizon):
    sol = solve_ivp(
        lambda t, x: m.derivative(x, tau[: m.n_inputs]),
        (0, horizon),
        x0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
    )
    x = sol.y[:, -1]
    return quat.swing_twist(x[6:10])[0], x[13:15]


def stage3_horizons(twin: Twin, seed: int = 3, horizons=(0.1, 0.25, 0.5)) -> list[dict]:
    """From the same state with the same constant torque, the tilt after 0.1–0.5 s.

    RK4 forms are compared directly. The shipped IMD form integrates its stiff damper with the
    first-order implicitfast, so its difference is ∝ dt (up to 8 % of the tilt change at 1 ms on
    these fast random states): it is run at dt, dt/2, dt/4 and the Richardson extrapolation
    (8 θ(dt/4) − 6 θ(dt/2) + θ(dt)) / 3 is compared — it must agree to the contact softness like
    the others, i.e. the damper form converges to the thesis model.
    """
    out = []
    rng = np.random.default_rng(seed)
    for variant, imd, integrator, form in FORMS:
        m, cases = random_states(variant, rng, 3)
        worst, worst_ball, worst_raw = 0.0, 0.0, 0.0
        for x0, tau in cases:
            tau = tau * 0.25
            theta0 = quat.swing_twist(x0[6:10])[0]
            for h in horizons:
                theta, ball, h_exact = _open_loop(
                    twin, variant, imd, integrator, None, x0, tau, h, form
                )
                theta_ref, ball_ref = _reference(m, x0, tau, h_exact)
                change = np.linalg.norm(theta_ref - theta0) + 1e-9
                worst_raw = max(worst_raw, np.linalg.norm(theta - theta_ref) / change)
                if integrator is None and variant == "imd":
                    # two-step Richardson on dt, dt/2, dt/4: removes the O(dt) and O(dt²) terms
                    dt = 1e-3
                    t2, b2, _ = _open_loop(twin, variant, imd, integrator, dt / 2, x0, tau, h, form)
                    t4, b4, _ = _open_loop(twin, variant, imd, integrator, dt / 4, x0, tau, h, form)
                    theta = (8 * t4 - 6 * t2 + theta) / 3
                    ball = (8 * b4 - 6 * b2 + ball) / 3
                worst = max(worst, np.linalg.norm(theta - theta_ref) / change)
                worst_ball = max(worst_ball, np.linalg.norm(ball - ball_ref))
        extrapolated = integrator is None and variant == "imd"
        label = f"{variant} ({form}, {imd}, {integrator or 'file integrator'})"
        out.append(
            check(
                f"horizon_{variant}_{imd}" + ("" if form == "tree" else "_freebody"),
                3,
                f"open-loop tilt after 0.1–0.5 s, {label}"
                + (", Richardson-extrapolated" if extrapolated else ""),
                worst,
                10 * (1 - D_MIN),
                "tilt error / tilt change; what may remain is the contact softness, O(1 − d_min) "
                "relative, ×10 for its accumulation over the horizon",
                {
                    "max_ball_position_error_m": worst_ball,
                    "horizons_s": list(horizons),
                    "raw_error_over_change_at_1ms": worst_raw,
                },
            )
        )
    return out


def stage5_convergence(twin: Twin, timesteps=(4e-3, 2e-3, 1e-3, 5e-4), horizon=0.5) -> list[dict]:
    """MuJoCo − standalone difference vs time step, implicitfast: the order is ~1."""
    out = []
    for variant, imd in (("ball_yaw", "damper"), ("imd", "damper")):
        m = SpatialModel(BallbotParams.thesis(), variant)
        x0 = m.consistent_state(quat.from_axis_angle([1.0, 0.6, 0.0], np.radians(5.0)), (0, 0, 0.5))
        tau = np.zeros(3)
        theta_ref, _ = _reference(m, x0, tau, horizon)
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


def run_checks(twin: Twin | None = None, quick: bool = False) -> list[dict]:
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
