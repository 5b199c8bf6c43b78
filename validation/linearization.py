"""The linearization checked three ways about upright rest (validation stage 6).

1. the planar model's analytic linearization (2.19)/(2.21) in both sagittal planes, with a
   rigid body's yaw rows (:func:`ballbot.model.linear.planar_linearization`);
2. the 3D standalone model's (:meth:`SpatialModel.linearize`);
3. MuJoCo's ``mjd_transitionFD`` on the MJCF twin (tree and free-body forms), mapped into
   the same coordinates and converted to continuous time.

The MuJoCo map (method 3): ``mjd_transitionFD`` (centred differences, eps 1e-6) gives the
discrete one-step Jacobians A_d, B_d of MuJoCo's tangent state (dq, dv). The coordinates z enter
through E = ∂(dq, dv)/∂z (the chart's state mapped into MuJoCo) and are read back through
T = ∂z/∂(dq, dv) (MuJoCo's state mapped to the thesis state, then to z), both by central
differences; A_z = T A_d E and B_z = T B_d C (C: body torques → ctrl) is the one-step map
of z restricted to the constraint manifold. Continuous time from the zero-order hold:
[[A, B], [0, 0]] = logm([[A_z, B_z], [0, I]]) / dt.

Tolerances, with their reasons:
- 1 ↔ 2: round-off and the central differences' step (~1e-9 relative, see
  ballbot.model.linear); 1e-7 relative to the largest entry of each matrix.
- 2 ↔ 3: MuJoCo's soft constraints (the ball–floor contact, and the free-body form's
  equality, are solved with impedance d_min; what remains of a hard constraint is
  O(1 − d_min) relative) and what the extrapolation in dt leaves (O(dt²)). Measured on the
  thesis parameters: 1.3e-7 (tree form), 9e-5 in A and 5.3e-4 in B (free-body form, its soft
  equality); LINEAR_MJ_TOL = 2e-3 relative to the largest entry. A 1 % longer l in the twin
  gives 1.1e-2 in A. The IMD's two hard forms, the files' contact pair and the frictionloss dof,
  are both checked; at rest they hold the relative yaw, which the chart keeps at zero.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.linalg import logm

from ballbot.mjcf import build_model, state_map
from ballbot.mjcf.builder import imd_of
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import linear as L

from .records import Check, check

#: 2 ↔ 3, relative to the largest entry (see the module docstring; measured below it)
LINEAR_MJ_TOL = 2e-3
#: 1 ↔ 2, relative to the largest entry
LINEAR_MODEL_TOL = 1e-7
H_MAP = 1e-6


def _tangent(model, qpos_a, qpos_b, h) -> np.ndarray:
    dq = np.zeros(model.nv)
    mujoco.mj_differentiatePos(model, dq, 2.0 * h, qpos_a, qpos_b)
    return dq


def mujoco_linearization(params: BallbotParams, variant: str, imd: str | None = None,
                         form: str = "tree", chart_params: BallbotParams | None = None,
                         ) -> tuple[np.ndarray, np.ndarray, dict]:  # fmt: skip
    """(A, B, details) of the MJCF twin built with ``params`` about upright rest in the
    coordinates of :mod:`ballbot.model.linear`, continuous time (see the module docstring):
    Richardson's extrapolation dt → 0 of the semi-implicit Euler maps at MJ_TIMESTEPS
    (mjd_transitionFD does not take RK4; Euler's first-order error in dt cancels). The
    coordinates are those of the standalone model of ``chart_params`` (default ``params``),
    the one the twin is compared with."""
    chart = SpatialModel(chart_params or params, variant)  # the chart only (no dynamics)
    (A1, B1, d), (A2, B2, _) = (
        _mujoco_linearization(params, chart, imd, form, dt) for dt in MJ_TIMESTEPS
    )
    d = {**d, "timesteps_s": list(MJ_TIMESTEPS), "extrapolated": "dt -> 0 (Richardson, order 1)"}
    return 2.0 * A2 - A1, 2.0 * B2 - B1, d


#: the two Euler time steps of the MuJoCo linearization (extrapolated to dt → 0)
MJ_TIMESTEPS = (2e-4, 1e-4)


def _mujoco_linearization(params, m3, imd, form, timestep):
    variant = m3.variant
    model = build_model(params, variant, imd=imd, form=form, integrator="Euler", timestep=timestep)
    smap = state_map(model)
    data = mujoco.MjData(model)
    z0 = np.zeros(len(L.coordinate_names(variant)))
    x0 = L.state(m3, z0)
    smap.set_state(data, x0)
    mujoco.mj_forward(model, data)
    nv, nu = model.nv, model.nu
    n_state = 2 * nv + model.na
    A_d = np.zeros((n_state, n_state))
    B_d = np.zeros((n_state, nu))
    mujoco.mjd_transitionFD(model, data, 1e-6, True, A_d, B_d, None, None)
    h = H_MAP
    n = len(z0)
    E = np.zeros((n_state, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        qa, va = smap.from_thesis(L.state(m3, z0 - e))
        qb, vb = smap.from_thesis(L.state(m3, z0 + e))
        E[:nv, i] = _tangent(model, qa, qb, h)
        E[nv : 2 * nv, i] = (vb - va) / (2.0 * h)
    T = np.zeros((n, n_state))
    qpos0, qvel0 = data.qpos.copy(), data.qvel.copy()
    for j in range(2 * nv):
        zs = []
        for s in (-1.0, 1.0):
            qpos, qvel = qpos0.copy(), qvel0.copy()
            if j < nv:
                dq = np.zeros(nv)
                dq[j] = 1.0
                mujoco.mj_integratePos(model, qpos, dq, s * h)
            else:
                qvel[j - nv] += s * h
            zs.append(L.coordinates(m3, smap.to_thesis(qpos, qvel)))
        T[:, j] = (zs[1] - zs[0]) / (2.0 * h)
    n_in = 2 if variant == "imd" else 3
    C = np.column_stack([smap.ctrl(np.eye(3)[j]) for j in range(n_in)])
    A_z = T @ A_d @ E
    B_z = T @ B_d @ C
    dt = model.opt.timestep
    block = np.zeros((n + n_in, n + n_in))
    block[:n, :n], block[:n, n:], block[n:, n:] = A_z, B_z, np.eye(n_in)
    cont = np.real(logm(block)) / dt
    details = {"timestep_s": dt, "integrator": mujoco.mjtIntegrator(model.opt.integrator).name,
               "imd": imd, "form": form}  # fmt: skip
    return cont[:n, :n], cont[:n, n:], details


def _worst(a: np.ndarray, b: np.ndarray) -> float:
    scale = max(float(np.max(np.abs(b))), 1e-12)
    return float(np.max(np.abs(a - b))) / scale


def _eig_worst(a: np.ndarray, b: np.ndarray) -> float:
    ea, eb = np.sort_complex(np.linalg.eigvals(a)), np.sort_complex(np.linalg.eigvals(b))
    return float(np.max(np.abs(ea - eb))) / max(float(np.max(np.abs(eb))), 1e-12)


#: (variant, MJCF form, IMD form; None: the file's) of the MuJoCo side
FORMS_6 = (
    ("ball_yaw", "tree", None),
    ("imd", "tree", None),
    ("imd", "tree", "frictionloss"),
    ("ball_yaw", "freebody", None),
    ("imd", "freebody", None),
)


def stage6_linearization(params: BallbotParams | None = None,
                         twin_params: dict | None = None) -> list[Check]:  # fmt: skip
    """The three-way check; ``twin_params`` overrides the MJCF's parameters only (teeth)."""
    params = params or BallbotParams.thesis()
    twin = params.with_overrides(twin_params or {})
    out = []
    lins = {v: SpatialModel(params, v).linearize() for v in L.LINEARIZED_VARIANTS}
    for variant, lin in lins.items():
        A1, B1 = L.planar_linearization_for(params, variant)
        for what, got, want in (("A", lin.A, A1), ("B", lin.B, B1)):
            out.append(check(
                f"linear_{variant}_{what}_planar", 6,
                f"{what} of the 3D model ({variant}) vs the planar model's analytic one",
                _worst(got, want), LINEAR_MODEL_TOL,
                "round-off and the central differences' step (ballbot.model.linear)",
            ))  # fmt: skip
        out.append(check(
            f"linear_{variant}_poles_planar", 6,
            f"eigenvalues of the 3D model ({variant}) vs the planar model's",
            _eig_worst(lin.A, A1), LINEAR_MODEL_TOL, "as for A",
            {"eigenvalues": [[float(e.real), float(e.imag)] for e in lin.eigenvalues]},
        ))  # fmt: skip
    for variant, form, imd in FORMS_6:
        lin = lins[variant]
        A3, B3, details = mujoco_linearization(twin, variant, imd, form, chart_params=params)
        label = f"{variant} ({form}" + (f", {imd_of(imd, form)})" if variant == "imd" else ")")
        form = form if (variant, imd) != ("imd", "frictionloss") else "tree_frictionloss"
        for what, got, want in (("A", A3, lin.A), ("B", B3, lin.B)):
            out.append(check(
                f"linear_{variant}_{form}_{what}_mujoco", 6,
                f"{what} of the MJCF twin, {label}, via mjd_transitionFD vs the 3D model's",
                _worst(got, want), LINEAR_MJ_TOL,
                "MuJoCo's soft contact and equality (O(1 − d_min)) and what the dt → 0 "
                "extrapolation of Euler's maps leaves (O(dt²))", details,
            ))  # fmt: skip
        out.append(check(
            f"linear_{variant}_{form}_poles_mujoco", 6,
            f"eigenvalues of the MJCF twin, {label}, vs the 3D model's",
            _eig_worst(A3, lin.A), LINEAR_MJ_TOL, "as for A", details,
        ))  # fmt: skip
    return out


# -- the drive-level twins (mjcf/drive.py) -----------------------------------------------------

#: mjd_transitionFD's step on a drive-level twin. Its rollers are ellipsoids, collided by
#: MuJoCo's general convex routine, whose contact point is resolved to ~1e-6 of a step: steps
#: of 1e-6 (the ideal twin's) differentiate that noise. Measured at ccd_tolerance 1e-10, the
#: balance pole over steps 1e-4, 3e-4, 1e-3: kugle's omni 5.2518, 5.2471, 5.2489 /s; cmu's IMD
#: 4.1118, 4.1347, 4.1293 /s (standalone with the drive: 5.2550, 4.1329)
DRIVE_FD_EPS = 3e-4
DRIVE_FD_SPREAD = (1e-4, 3e-4, 1e-3)
#: the balance poles are of √(g/l)'s size; the drive's own modes (suspension, roller contacts,
#: and at Euler's steps their numerical instability) are above this (/s) and left out
BALANCE_POLE_MAX = 100.0


def drive_balance_poles(params: BallbotParams, drive, eps: float = DRIVE_FD_EPS,
                        ccd_tolerance: float | None = None) -> np.ndarray:  # fmt: skip
    """The two balance (unstable, real) poles of the drive-level twin about its ``home`` rest,
    in /s, ascending: the eigenvalues of ``mjd_transitionFD``'s one-step map of MuJoCo's whole
    state (the wheels, rollers and suspension included), s = log λ / dt, extrapolated dt → 0
    from Euler's steps MJ_TIMESTEPS as :func:`mujoco_linearization` is. A drive-level twin has
    no chart onto the thesis's coordinates (its wheels and rollers are held by friction, not
    by joints), so its poles, not its matrices, are compared. ``ccd_tolerance``: the convex
    collider's (None: the scene's, ``mjcf.drive.CCD_TOLERANCE``)."""
    from ballbot.mjcf.drive import build_drive_model

    found = []
    for dt in MJ_TIMESTEPS:
        model = build_drive_model(params, drive, integrator="Euler", timestep=dt)
        if ccd_tolerance is not None:
            model.opt.ccd_tolerance = ccd_tolerance
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        mujoco.mj_forward(model, data)
        n = 2 * model.nv + model.na
        A_d = np.zeros((n, n))
        mujoco.mjd_transitionFD(model, data, eps, True, A_d, None, None, None)
        s = np.log(np.linalg.eigvals(A_d).astype(complex)) / dt
        real = np.sort(s.real[(np.abs(s.imag) < 1e-6) & (s.real > 0) & (s.real < BALANCE_POLE_MAX)])
        if len(real) < 2:
            raise RuntimeError(f"the drive-level twin at dt {dt:g} has {len(real)} balance poles")
        found.append(real[-2:])
    return 2.0 * found[1] - found[0]
