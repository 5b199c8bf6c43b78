"""Spike (a), issue 24: the model's derivative written ONCE in plain Python, compiled by numba.

Not part of the package. The same functions are the readable path (run them with
NUMBA_DISABLE_JIT=1, or without numba installed: ``jit`` is then the identity) and the fast
path (numba compiles them, ``cache=True`` keeps the machine code on disk).

Two forms of the same equations:

* :func:`derivative_full`: M U = N assembled row by row as model/spatial.py does (the thesis
  table, one block of lines per equation) and solved whole with np.linalg.solve (LAPACK);
* :func:`derivative_reduced`: the 6–8 unknown reduced form of model/_core.c's model_solve
  (the substitution written by hand once more, in Python), solved by a small Gaussian
  elimination; :func:`solve_reduced` also does the inverse dynamics (thesis (4.2)–(4.5)).

The parameter array ``p`` is model/fast.py's 12-entry model spec
(m_b m_r l r g Ibx Iby Ibz I_r D ball_yaw imd) followed by J_w (3): the demonstration term
of the README ("adding a model term"), a body-fixed rotor inertia about the body axes that adds
R_b diag(J_w) R_bᵀ ω̇_b to the body's angular momentum equation (3.17). J_w = 0 is the thesis
model.
"""

from __future__ import annotations

import math
import os

import numpy as np

try:
    if os.environ.get("SPIKE_NO_NUMBA"):
        raise ImportError
    from numba import njit

    def jit(f):
        return njit(cache=True, nogil=True)(f)

    HAVE_NUMBA = True
except ImportError:  # the readable path: the same source, interpreted

    def jit(f):
        return f

    HAVE_NUMBA = False

P_SIZE = 15

# --- generic small-vector helpers (written once, used by every equation) -----------------------


@jit
def cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@jit
def skew(a):
    S = np.zeros((3, 3))
    S[0, 1], S[0, 2], S[1, 2] = -a[2], a[1], -a[0]
    S[1, 0], S[2, 0], S[2, 1] = a[2], -a[1], a[0]
    return S


@jit
def mat3(A, B):
    C = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return C


@jit
def mv3(A, v):
    return np.array(
        [
            A[0, 0] * v[0] + A[0, 1] * v[1] + A[0, 2] * v[2],
            A[1, 0] * v[0] + A[1, 1] * v[1] + A[1, 2] * v[2],
            A[2, 0] * v[0] + A[2, 1] * v[1] + A[2, 2] * v[2],
        ]
    )


@jit
def rotate_diag(R, I):
    """R diag(I) Rᵀ."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = (
                R[i, 0] * I[0] * R[j, 0] + R[i, 1] * I[1] * R[j, 1] + R[i, 2] * I[2] * R[j, 2]
            )
    return out


@jit
def to_matrix(q):
    w, x, y, z = q[0], q[1], q[2], q[3]
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return R


@jit
def quat_rate(q, w):
    return 0.5 * np.array(
        [
            -w[0] * q[1] - w[1] * q[2] - w[2] * q[3],
            w[0] * q[0] + w[1] * q[3] - w[2] * q[2],
            w[1] * q[0] + w[2] * q[1] - w[0] * q[3],
            w[2] * q[0] + w[0] * q[2] - w[1] * q[1],
        ]
    )


@jit
def gauss_solve(A, b):
    """Gaussian elimination with partial pivoting (A, b overwritten); False when singular."""
    n = b.shape[0]
    for k in range(n):
        p = k
        best = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > best:
                best, p = abs(A[i, k]), i
        if not (best > 0.0) or not math.isfinite(best):
            return False
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]
        if not math.isfinite(b[i]):
            return False
    return True


# --- the model ---------------------------------------------------------------------------------


@jit
def kinematics(p, x):
    """SpatialModel.kinematics: (q_b, q_r, R_b, d_b, v_b, v_r, w_b, w_r, I_bW, L_b, L_r)."""
    m_b, m_r, l, I_b, I_r = p[0], p[1], p[2], p[5:8], p[8]
    q_b = x[6:10] / math.sqrt(x[6] ** 2 + x[7] ** 2 + x[8] ** 2 + x[9] ** 2)
    q_r = x[19:23] / math.sqrt(x[19] ** 2 + x[20] ** 2 + x[21] ** 2 + x[22] ** 2)
    R = to_matrix(q_b)
    L_b, L_r = x[10:13], x[23:26]
    # ω_b = I_bW⁻¹ L_b = R diag(1/I_b) Rᵀ L_b
    w_b = mv3(R, mv3(R.T.copy(), L_b) / I_b)
    return (
        q_b,
        q_r,
        R,
        R[:, 2] * l,
        x[3:6] / m_b,
        x[16:19] / m_r,
        w_b,
        L_r / I_r,
        rotate_diag(R, I_b),
        L_b,
        L_r,
    )


@jit
def derivative_from(x, k, Pdot_b, Ldot_b, Pdot_r, Ldot_r, out):
    q_b, q_r, _, _, v_b, v_r, w_b, w_r = k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7]
    out[0:3] = v_b
    out[3:6] = Pdot_b
    out[6:10] = quat_rate(q_b, w_b)
    out[10:13] = Ldot_b
    out[13:16] = v_r
    out[16:19] = Pdot_r
    out[19:23] = quat_rate(q_r, w_r)
    out[23:26] = Ldot_r


# unknown columns and equation rows of the full system (model/spatial.py's)
PDB, LDB, WDB, PDR, LDR, WDR, FB, FR = 0, 3, 6, 9, 12, 15, 18, 21
NEWTON_B, NEWTON_R, EULER_B, EULER_R, OMEGA_B, OMEGA_R, JOINT, ROLLING = 0, 3, 6, 9, 12, 15, 18, 21


@jit
def derivative_full(p, x, tau, out):
    """ẋ from the whole M U = N of thesis (3.35)/(3.44)/(3.52), assembled as spatial.py does."""
    m_b, m_r, r, g, I_r, D = p[0], p[1], p[3], p[4], p[8], p[9]
    ball_yaw, imd = p[10] != 0.0, p[11] != 0.0
    k = kinematics(p, x)
    R, d_b, w_b, w_r, I_bw, L_b, L_r = k[2], k[3], k[6], k[7], k[8], k[9], k[10]
    n = 24 + int(ball_yaw) + int(imd)
    c_rz, c_bz = 24, 24 + int(ball_yaw)
    M = np.zeros((n, n))
    N = np.zeros(n)
    eye = np.eye(3)
    g_w = np.array([0.0, 0.0, -g])
    r_w = np.array([0.0, 0.0, -r])
    tau3 = np.array([tau[0], tau[1], 0.0 if imd else tau[2]])
    tau_w = mv3(R, tau3)
    S_d, S_r = skew(d_b), skew(r_w)
    z_b = R[:, 2].copy()
    # (3.15) Ṗ_b − F_b = m_b g_w
    M[NEWTON_B : NEWTON_B + 3, PDB : PDB + 3] = eye
    M[NEWTON_B : NEWTON_B + 3, FB : FB + 3] = -eye
    N[NEWTON_B : NEWTON_B + 3] = m_b * g_w
    # (3.16) Ṗ_r − F_r + F_b = m_r g_w
    M[NEWTON_R : NEWTON_R + 3, PDR : PDR + 3] = eye
    M[NEWTON_R : NEWTON_R + 3, FR : FR + 3] = -eye
    M[NEWTON_R : NEWTON_R + 3, FB : FB + 3] = eye
    N[NEWTON_R : NEWTON_R + 3] = m_r * g_w
    # (3.17),(3.50) L̇_b + [J_w,W ω̇_b] + d_b × F_b − z_b τ_bz = R_b τ_b
    M[EULER_B : EULER_B + 3, LDB : LDB + 3] = eye
    M[EULER_B : EULER_B + 3, WDB : WDB + 3] = rotate_diag(R, p[12:15])  # the J_w term
    M[EULER_B : EULER_B + 3, FB : FB + 3] = S_d
    N[EULER_B : EULER_B + 3] = tau_w
    # (3.39),(3.42),(3.49) L̇_r − r_w × F_r − e_z τ_rz + z_b τ_bz = −R_b τ_b − D ω_r,xy
    M[EULER_R : EULER_R + 3, LDR : LDR + 3] = eye
    M[EULER_R : EULER_R + 3, FR : FR + 3] = -S_r
    N[EULER_R : EULER_R + 3] = -tau_w - D * np.array([w_r[0], w_r[1], 0.0])
    # (3.19) I_bW ω̇_b − L̇_b = −ω_b × L_b
    M[OMEGA_B : OMEGA_B + 3, WDB : WDB + 3] = I_bw
    M[OMEGA_B : OMEGA_B + 3, LDB : LDB + 3] = -eye
    N[OMEGA_B : OMEGA_B + 3] = -cross(w_b, L_b)
    # (3.20) I_r ω̇_r − L̇_r = −ω_r × L_r
    M[OMEGA_R : OMEGA_R + 3, WDR : WDR + 3] = I_r * eye
    M[OMEGA_R : OMEGA_R + 3, LDR : LDR + 3] = -eye
    N[OMEGA_R : OMEGA_R + 3] = -cross(w_r, L_r)
    # (3.31) Ṗ_b/m_b − Ṗ_r/m_r + d_b × ω̇_b = ω_b × (ω_b × d_b)
    M[JOINT : JOINT + 3, PDB : PDB + 3] = eye / m_b
    M[JOINT : JOINT + 3, PDR : PDR + 3] = -eye / m_r
    M[JOINT : JOINT + 3, WDB : WDB + 3] = S_d
    N[JOINT : JOINT + 3] = cross(w_b, cross(w_b, d_b))
    # (3.33) Ṗ_r/m_r − r_w × ω̇_r = 0
    M[ROLLING : ROLLING + 3, PDR : PDR + 3] = eye / m_r
    M[ROLLING : ROLLING + 3, WDR : WDR + 3] = -S_r
    if ball_yaw:  # (3.41)/E4 e_z · ω̇_r = 0
        M[24, WDR + 2] = 1.0
        M[EULER_R + 2, c_rz] = -1.0
    if imd:  # (3.48) z_b · (ω̇_b − ω̇_r) = z_b · (ω_b × (ω_b − ω_r))
        M[c_bz, WDB : WDB + 3] = z_b
        M[c_bz, WDR : WDR + 3] = -z_b
        N[c_bz] = z_b @ cross(w_b, w_b - w_r)
        M[EULER_B : EULER_B + 3, c_bz] = -z_b
        M[EULER_R : EULER_R + 3, c_bz] = z_b
    U = np.linalg.solve(M, N)
    derivative_from(
        x, k, U[PDB : PDB + 3], U[LDB : LDB + 3], U[PDR : PDR + 3], U[LDR : LDR + 3], out
    )
    return 0


@jit
def solve_reduced(p, x, tau, target, inverse, sol):
    return solve_reduced_k(p, kinematics(p, x), tau, target, inverse, sol)


@jit
def solve_reduced_k(p, k, tau, target, inverse, sol):
    """model/_core.c's model_solve: unknowns ω̇_b, ω̇_r, [τ_rz], [τ_bz], [τ_b (inverse)].

    With a_r = r_w × ω̇_r, a_b = a_r − d × ω̇_b + c (c = ω_b × (ω_b × d)), F_b = m_b (a_b − g),
    F_r = m_r (a_r − g) + F_b and L̇ = I ω̇ + ω × L substituted into the Euler rows.
    ``sol`` (29): Pdot_b Ldot_b wdot_b Pdot_r Ldot_r wdot_r F_b F_r tau_rz tau_bz tau_b.
    Returns the status (0 ok, -1 singular); ``k`` is :func:`kinematics` of the state."""
    m_b, m_r, r, g, I_r, D = p[0], p[1], p[3], p[4], p[8], p[9]
    ball_yaw, imd = p[10] != 0.0, p[11] != 0.0
    n_in = 2 if imd else 3
    R, d, w_b, w_r, I_bw, L_b, L_r = k[2], k[3], k[6], k[7], k[8], k[9], k[10]
    n = 6 + int(ball_yaw) + int(imd) + (n_in if inverse else 0)
    c_rz, c_bz = 6, 6 + int(ball_yaw)
    c_tau = 6 + int(ball_yaw) + int(imd)
    A = np.zeros((n, n))
    z = np.zeros(n)
    r_w = np.array([0.0, 0.0, -r])
    g_w = np.array([0.0, 0.0, -g])
    S_d, S_r = skew(d), skew(r_w)
    J_w = rotate_diag(R, p[12:15])
    A[0:3, 0:3] = I_bw + J_w - m_b * mat3(S_d, S_d)
    A[0:3, 3:6] = m_b * mat3(S_d, S_r)
    A[3:6, 0:3] = m_b * mat3(S_r, S_d)
    A[3:6, 3:6] = I_r * np.eye(3) - (m_r + m_b) * mat3(S_r, S_r)
    c = cross(w_b, cross(w_b, d))
    cg = c - g_w
    wL_b, wL_r = cross(w_b, L_b), cross(w_r, L_r)
    tau3 = np.zeros(3)
    if not inverse:
        tau3[0], tau3[1], tau3[2] = tau[0], tau[1], 0.0 if imd else tau[2]
    tau_w = mv3(R, tau3)
    z[0:3] = tau_w - wL_b - m_b * cross(d, cg)
    z[3:6] = (
        -tau_w
        - D * np.array([w_r[0], w_r[1], 0.0])
        - wL_r
        + m_b * cross(r_w, cg)
        - m_r * cross(r_w, g_w)
    )
    row = 6
    if ball_yaw:
        A[5, c_rz] = -1.0
        A[row, 5] = 1.0
        row += 1
    if imd:
        z_b = R[:, 2].copy()
        A[0:3, c_bz] = -z_b
        A[3:6, c_bz] = z_b
        A[row, 0:3] = z_b
        A[row, 3:6] = -z_b
        z[row] = z_b @ cross(w_b, w_b - w_r)
        row += 1
    if inverse:
        for a in range(n_in):
            A[0:3, c_tau + a] = -R[:, a]
            A[3:6, c_tau + a] = R[:, a]
            A[row, 0:3] = I_bw[a, :] + J_w[a, :]
            z[row] = target[a] - wL_b[a]
            row += 1
    if not gauss_solve(A, z):
        return -1
    wdb, wdr = z[0:3], z[3:6]
    a_r = cross(r_w, wdr)
    sol[0:3] = m_b * (a_r - cross(d, wdb) + c)  # Pdot_b
    sol[3:6] = mv3(I_bw, wdb) + wL_b  # Ldot_b
    sol[6:9] = wdb
    sol[9:12] = m_r * a_r  # Pdot_r
    sol[12:15] = I_r * wdr + wL_r  # Ldot_r
    sol[15:18] = wdr
    sol[18:21] = sol[0:3] - m_b * g_w  # F_b
    sol[21:24] = sol[9:12] + sol[18:21] - m_r * g_w  # F_r
    sol[24] = z[c_rz] if ball_yaw else 0.0
    sol[25] = z[c_bz] if imd else 0.0
    if inverse:
        sol[26:29] = 0.0
        sol[26 : 26 + n_in] = z[c_tau : c_tau + n_in]
    else:
        sol[26:29] = tau3
    return 0


@jit
def derivative_reduced(p, x, tau, out):
    sol = np.empty(29)
    k = kinematics(p, x)
    if solve_reduced_k(p, k, tau, tau, False, sol) != 0:
        return -1
    derivative_from(x, k, sol[0:3], sol[3:6], sol[9:12], sol[12:15], out)
    return 0


@jit
def loop_reduced(p, x, tau, out, n):
    """n derivative calls from inside compiled code (as an njit RK45 would make them)."""
    s = 0
    for _ in range(n):
        s += derivative_reduced(p, x, tau, out)
    return s


@jit
def loop_full(p, x, tau, out, n):
    s = 0
    for _ in range(n):
        s += derivative_full(p, x, tau, out)
    return s


@jit
def loop_inverse(p, x, target, sol, n):
    s = 0
    for _ in range(n):
        s += solve_reduced(p, x, target, target, True, sol)
    return s


def params_array(model, J_w=(0.0, 0.0, 0.0)) -> np.ndarray:
    """p for a SpatialModel: its fast.py spec and the demonstration term J_w."""
    return np.concatenate([np.asarray(model.spec, dtype=float), np.asarray(J_w, dtype=float)])
