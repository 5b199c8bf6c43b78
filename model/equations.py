"""The thesis's 3D model declared once: its kinematics and the rows of M U = N (thesis §3.2,
§4.1.3; the table of :mod:`.spatial`'s docstring). docs/design.md §8.1.

Each function here is written against an *algebra* ``a``, so that one text serves both paths:

- the readable path evaluates it with numbers (:data:`NUMERIC`): the unknowns are affine forms
  (:class:`Affine`), so evaluating the rows yields M and N themselves, which
  :class:`~ballbot.model.spatial.SpatialModel` solves whole;
- ``tools/codegen.py`` evaluates it with sympy symbols, eliminates the unknowns whose
  coefficients do not depend on the state, and writes the compiled path's reduced solves and
  kinematics (``model/_generated.h``), which ``model/_core.c`` includes. A test regenerates
  that file and compares it with the one committed, so the two paths cannot drift.

A new model term is a line here; a new parameter is an entry of :data:`MODEL_SPEC` and of
:func:`parameters`; a new unknown an entry of :func:`unknowns` (and of ``Solution``, ``_core.c``'s
``Sol`` and its unpacking of U, and ``KEPT`` in tools/codegen.py where it stays in the reduced
system). The algebra offers: ``+ − * /`` and ``@`` on vectors and matrices, ``v[i]``,
``a.vec(...)``, ``a.part(x, slice)`` (model/state.py's slices of the state), ``a.column(A, j)``,
``a.diag(...)``, ``a.matrix3(...)`` (nine entries, row-major), ``a.transpose``, ``a.cross``,
``a.dot``, ``a.norm``, ``a.normalize``,
``a.rotation``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import quaternion as quat
from . import state as S

#: the structures of M U = N: the variants unconstrained and damped share one (their damping
#: coefficient differs), ball_yaw adds constraint 3, imd constraints 3 and 4
STRUCTURES = ("free", "ball_yaw", "imd")
STRUCTURE_OF = {"unconstrained": "free", "damped": "free", "ball_yaw": "ball_yaw", "imd": "imd"}

#: the unknowns of U in order, with their sizes (thesis (3.34), (3.43), (3.51), (4.2), (4.3))
BASE_UNKNOWNS = (
    ("Pdot_b", 3), ("Ldot_b", 3), ("wdot_b", 3),
    ("Pdot_r", 3), ("Ldot_r", 3), ("wdot_r", 3),
    ("F_b", 3), ("F_r", 3),
)  # fmt: skip


#: how the compiled path reduces M U = N (tools/codegen.py): each row, in order, solved for the
#: unknown it determines (its coefficients of it are constants) and substituted into the rest.
#: Left are the Euler rows (3.17), (3.39) and the constraint (and imposed) rows, in ω̇_b, ω̇_r
#: and the constraint (and input) torques. The order follows the accelerations' chain (rolling,
#: then the joint), so no large quantities cancel: Ṗ_b is m_b times an acceleration, not
#: F_b + m_b g.
ELIMINATION = (
    ("rolling", "Pdot_r"),  # Ṗ_r = m_r r_w × ω̇_r
    ("joint", "Pdot_b"),  # Ṗ_b = m_b (Ṗ_r/m_r − d_b × ω̇_b + ω_b × (ω_b × d_b))
    ("newton_b", "F_b"),
    ("newton_r", "F_r"),
    ("omega_b", "Ldot_b"),  # L̇_b = I_b,W ω̇_b + ω_b × L_b
    ("omega_r", "Ldot_r"),
)


#: the model spec, the flat array a compiled model is told (model/fast.py packs it; the C
#: ``Model`` that unpacks it and MODEL_SIZE are generated from this list): name and size; the
#: flags (``ball_yaw``, ``imd``) select the structure, the rest are the parameters the rows read
MODEL_SPEC = (("m_b", 1), ("m_r", 1), ("l", 1), ("r", 1), ("g", 1), ("I_b", 3), ("I_r", 1),
              ("damping", 1), ("ball_yaw", 1), ("imd", 1), ("J_d", 9))  # fmt: skip
FLAGS = ("ball_yaw", "imd")
#: no drive: the thesis's ideal torque (J_d = 0)
NO_DRIVE = (0.0,) * 9


def parameters(params: Any, damping: float, drive_inertia: Any = None) -> dict[str, Any]:
    """The parameters the rows read, by name, of a BallbotParams, the damping coefficient in
    effect (0 for the unconstrained variant) and the drive's inertia J_d (3 × 3 in B,
    model/drive.py's (D.3); None: no drive, the thesis's ideal torque)."""
    J_d = NO_DRIVE if drive_inertia is None else tuple(
        float(v) for v in np.asarray(drive_inertia, dtype=float).reshape(9))  # fmt: skip
    return {
        "m_b": params.m_b, "m_r": params.m_r, "l": params.l, "r": params.r, "g": params.g,
        "I_b": tuple(float(i) for i in params.I_b), "I_r": params.I_r, "damping": float(damping),
        "J_d": J_d,
    }  # fmt: skip


def model_spec(params: Any, damping: float, structure: str,
               drive_inertia: Any = None) -> list[float]:  # fmt: skip
    """The model spec of :data:`MODEL_SPEC`, flat."""
    values = {
        **parameters(params, damping, drive_inertia),
        "ball_yaw": float(structure in ("ball_yaw", "imd")),
        "imd": float(structure == "imd"),
    }
    flat: list[float] = []
    for name, size in MODEL_SPEC:
        flat += [float(v) for v in values[name]] if size > 1 else [float(values[name])]
    return flat


def n_inputs(structure: str) -> int:
    """The actuated torque components (thesis §3.2.3: the IMD has two)."""
    return 2 if structure == "imd" else 3


def unknowns(structure: str, inverse: bool) -> tuple[tuple[str, int], ...]:
    """The layout of U: (name, size) in order. Inverse dynamics adds the input torque."""
    extra: list[tuple[str, int]] = []
    if structure in ("ball_yaw", "imd"):
        extra.append(("tau_rz", 1))  # (3.42): about world z, on the ball
    if structure == "imd":
        extra.append(("tau_bz", 1))  # (3.49), (3.50): about body z, between body and ball
    if inverse:
        extra.append(("tau_b", n_inputs(structure)))  # (4.2), (4.3)
    return (*BASE_UNKNOWNS, *extra)


def inertia_world(a: Any, p: Any, R_b: Any) -> Any:
    """The body's inertia about its centre of mass in W: I_b,W = R_b I_b R_bᵀ."""
    return R_b @ a.diag(*p["I_b"]) @ a.transpose(R_b)


def velocities(a: Any, p: Any, R_b: Any, P_b: Any, L_b: Any, P_r: Any, L_r: Any) -> dict[str, Any]:
    """The velocities of the momenta (linear in them): the inverse of the mass metric."""
    return {
        "v_b": P_b / p["m_b"],
        # ω_b = I_b,W⁻¹ L_b = R_b I_b⁻¹ R_bᵀ L_b
        "w_b": R_b @ (a.diag(*(1 / i for i in p["I_b"])) @ (a.transpose(R_b) @ L_b)),
        "v_r": P_r / p["m_r"],
        "w_r": L_r / p["I_r"],  # isotropic ball
    }


def momenta(a: Any, p: Any, R_b: Any, v_b: Any, w_b: Any, v_r: Any, w_r: Any) -> dict[str, Any]:
    """The momenta of the velocities (the state's P_b, L_b, P_r, L_r): the mass metric."""
    return {
        "P_b": p["m_b"] * v_b,
        "L_b": inertia_world(a, p, R_b) @ w_b,
        "P_r": p["m_r"] * v_r,
        "L_r": p["I_r"] * w_r,
    }


def kinematics(a: Any, p: Any, x: Any) -> dict[str, Any]:
    """What the rows need of a state x (3.13), all in W; quaternions normalised (thesis §3.3).

    ``p``: the parameters by name (m_b, m_r, l, I_b as three principal moments, I_r)."""
    q_b = a.normalize(a.part(x, S.Q_B))
    q_r = a.normalize(a.part(x, S.Q_R))
    R_b = a.rotation(q_b)
    L_b = a.part(x, S.ANG_B)
    L_r = a.part(x, S.ANG_R)
    vel = velocities(a, p, R_b, a.part(x, S.MOM_B), L_b, a.part(x, S.MOM_R), L_r)
    return {
        "q_b": q_b,
        "q_r": q_r,
        "R_b": R_b,
        "d_b": a.column(R_b, 2) * p["l"],  # ball centre -> body COM
        "v_b": vel["v_b"],
        "v_r": vel["v_r"],
        "w_b": vel["w_b"],
        "w_r": vel["w_r"],
        "I_bw": inertia_world(a, p, R_b),
        "L_b": L_b,
        "L_r": L_r,
        "J_dw": R_b @ a.matrix3(*p["J_d"]) @ a.transpose(R_b),  # the drive's J_d in W
    }


def drive_torque(a: Any, k: Any, wd_b: Any, wd_r: Any) -> Any:
    """The drive's inertial torque (model/drive.py, docs/design.md §3.1): with H = J_d,W ω_rel
    the wheels' spin momentum (ω_rel = ω_r − ω_b, J_d,W = R_b J_d R_bᵀ), Euler–Lagrange on
    T_w = ½ ω_relᵀ J_d,W ω_rel gives d/dt(L_b − H) = τ − ω_r × H for the body and
    d/dt(L_r + H) = τ + ω_r × H for the ball, so the body's row gains −D and the ball's +D,

        D = Ḣ − ω_r × H = J_d,W (ω̇_r − ω̇_b − ω_b × ω_rel) − ω_rel × H.

    Zero when J_d is (no drive: the thesis's rows)."""
    J, w_b = k["J_dw"], k["w_b"]
    w_rel = k["w_r"] - w_b
    return J @ (wd_r - wd_b - a.cross(w_b, w_rel)) - a.cross(w_rel, J @ w_rel)


def ball_rate(a: Any, r: Any, v_r: Any) -> Any:
    """The ball's angular velocity (ω_x, ω_y, 0) of its centre's velocity by rolling (3.32),
    its yaw rate zero (constraint 3): v_r = r_w × ω_r = r (ω_y, −ω_x, 0) inverted. What a
    robot infers from its odometry (model-based controllers, docs/design.md §4)."""
    return a.vec(-v_r[1] / r, v_r[0] / r, 0.0)


def grounded_positions(a: Any, p: Any, p_b: Any, p_r: Any, d_b: Any) -> dict[str, Any]:
    """The positions' part of the reset projection (thesis §3.3): the ball on the ground and the
    body on the joint (3.21), the horizontal centre of mass kept (the mass-weighted closest
    point with the orientations fixed; ``d_b`` the joint's lever at them)."""
    M = p["m_b"] + p["m_r"]
    com = (p["m_b"] * p_b + p["m_r"] * p_r) / M
    ball = com - (p["m_b"] / M) * d_b
    ball = a.vec(ball[0], ball[1], p["r"])
    return {"p_r": ball, "p_b": ball + d_b}


def consistent_velocities(a: Any, p: Any, d_b: Any, w_b: Any, w_r: Any) -> dict[str, Any]:
    """The linear velocities that satisfy rolling (3.32) and the joint (3.21, differentiated) at
    the rates ``w_b``, ``w_r`` (a consistent state's, before the variant's own constraints)."""
    v_r = a.cross(a.vec(0, 0, -p["r"]), w_r)
    return {"v_r": v_r, "v_b": v_r + a.cross(w_b, d_b)}


def velocity_constraints(
    a: Any, p: Any, d_b: Any, z_b: Any, v: dict[str, Any], structure: str
) -> dict[str, Any]:
    """The velocity-level constraints, each zero when it holds and linear in the velocities
    ``v`` (v_b, w_b, v_r, w_r): the reset projection's J v = 0 and three of the residuals."""
    r_w = a.vec(0, 0, -p["r"])
    out = {
        "joint_velocity": v["v_b"] - v["v_r"] - a.cross(v["w_b"], d_b),  # (3.21), differentiated
        "rolling": v["v_r"] - a.cross(r_w, v["w_r"]),  # (3.32)
    }
    if structure in ("ball_yaw", "imd"):
        out["ball_yaw_rate"] = v["w_r"][2]  # (3.41), erratum E4
    if structure == "imd":
        out["imd_rate"] = a.dot(z_b, v["w_b"] - v["w_r"])  # (3.45)
    return out


def rows(
    a: Any, p: Any, k: Any, u: dict[str, Any], structure: str, inverse: bool, given: Any
) -> dict[str, Any]:
    """The rows of M U = N, each an expression that is zero (thesis (3.15)–(3.52), (4.2)–(4.5)).

    ``k``: :func:`kinematics`' quantities by key (a dict); ``u``: the unknowns by
    name; ``given``: the input torque τ_b in B (forward; its z is dropped for the IMD) or the
    imposed L̇_b components (inverse dynamics, one per actuated axis)."""
    n_in = n_inputs(structure)
    m_b, m_r, g, I_r, D = p["m_b"], p["m_r"], p["g"], p["I_r"], p["damping"]
    g_w = a.vec(0, 0, -g)
    r_w = a.vec(0, 0, -p["r"])
    e_z = a.vec(0, 0, 1)
    R_b, d_b, w_b, w_r, L_b, L_r = k["R_b"], k["d_b"], k["w_b"], k["w_r"], k["L_b"], k["L_r"]
    z_b = a.column(R_b, 2)
    if inverse:  # the actuated axes' torques are unknown
        tau = u["tau_b"]
        tau_b = a.vec(*(tau[i] if i < n_in else 0 for i in range(3)))
    else:
        tau_b = a.vec(given[0], given[1], given[2] if n_in == 3 else 0)
    tau_w = R_b @ tau_b  # +R_b τ_b on the body, −R_b τ_b on the ball (docs/design.md §2)
    tau_rz = u["tau_rz"] if "tau_rz" in u else 0
    tau_bz = u["tau_bz"] if "tau_bz" in u else 0
    Pd_b, Ld_b, wd_b = u["Pdot_b"], u["Ldot_b"], u["wdot_b"]
    Pd_r, Ld_r, wd_r = u["Pdot_r"], u["Ldot_r"], u["wdot_r"]
    F_b, F_r = u["F_b"], u["F_r"]
    drive = drive_torque(a, k, wd_b, wd_r)  # the wheels' inertia (docs/design.md §3.1)
    eq = {
        "newton_b": Pd_b - F_b - m_b * g_w,  # (3.15)
        "newton_r": Pd_r - F_r + F_b - m_r * g_w,  # (3.16)
        "euler_b": Ld_b + a.cross(d_b, F_b) - z_b * tau_bz - tau_w - drive,  # (3.17), (3.50)
        # (3.39), (3.42), (3.49); D acts on the ball's horizontal rate (erratum E3)
        "euler_r": Ld_r - a.cross(r_w, F_r) - e_z * tau_rz + z_b * tau_bz + tau_w
        + D * a.vec(w_r[0], w_r[1], 0) + drive,
        "omega_b": k["I_bw"] @ wd_b - Ld_b + a.cross(w_b, L_b),  # (3.19)
        "omega_r": I_r * wd_r - Ld_r + a.cross(w_r, L_r),  # (3.20), isotropic ball
        "joint": Pd_b / m_b - Pd_r / m_r + a.cross(d_b, wd_b)
        - a.cross(w_b, a.cross(w_b, d_b)),  # (3.31)
        "rolling": Pd_r / m_r - a.cross(r_w, wd_r),  # (3.33)
    }  # fmt: skip
    if structure in ("ball_yaw", "imd"):
        eq["ball_yaw"] = wd_r[2]  # (3.41), erratum E4
    if structure == "imd":
        eq["imd"] = a.dot(z_b, wd_b - wd_r) - a.dot(z_b, a.cross(w_b, w_b - w_r))  # (3.48)
    if inverse:  # (4.4), (4.5): L̇_b,i = τ*_i on the actuated axes
        for i in range(n_in):
            eq[f"imposed_{i}"] = Ld_b[i] - given[i]
    return eq


def kinetic_energy(a: Any, p: Any, k: Any) -> Any:
    """½ (m_b |v_b|² + ω_b · L_b + m_r |v_r|² + ω_r · L_r + ω_rel · J_d,W ω_rel) (J), the last
    the drive's wheels (zero without a drive)."""
    w_rel = k["w_r"] - k["w_b"]
    return (
        p["m_b"] * a.dot(k["v_b"], k["v_b"])
        + a.dot(k["w_b"], k["L_b"])
        + p["m_r"] * a.dot(k["v_r"], k["v_r"])
        + a.dot(k["w_r"], k["L_r"])
        + a.dot(w_rel, k["J_dw"] @ w_rel)
    ) / 2


def potential_energy(a: Any, p: Any, x: Any) -> Any:
    """Gravitational energy (J), zero with both centres of mass at the ground's height."""
    return p["g"] * (p["m_b"] * a.part(x, S.P_B)[2] + p["m_r"] * a.part(x, S.P_R)[2])


def energy(a: Any, p: Any, k: Any, x: Any) -> Any:
    """Total mechanical energy (J)."""
    return kinetic_energy(a, p, k) + potential_energy(a, p, x)


#: the constraint residuals, in the order of spatial.RESIDUAL_NAMES; each is reported as the
#: largest absolute value of its components
RESIDUALS = ("joint_position", "ground_height", "joint_velocity", "rolling", "ball_yaw_rate",
             "imd_rate", "quaternion_norm")  # fmt: skip


def residuals(a: Any, p: Any, k: Any, x: Any, structure: str) -> dict[str, Any]:
    """What each constraint leaves of a state (zero on the constraint manifold): the joint
    (3.21), the ground contact, the velocity constraints, and the quaternions' norms."""
    z_b = a.column(k["R_b"], 2)
    v = {name: k[name] for name in ("v_b", "w_b", "v_r", "w_r")}
    rates = velocity_constraints(a, p, k["d_b"], z_b, v, structure)
    return {
        "joint_position": a.part(x, S.P_B) - a.part(x, S.P_R) - k["d_b"],
        "ground_height": a.part(x, S.P_R)[2] - p["r"],
        "joint_velocity": rates["joint_velocity"],
        "rolling": rates["rolling"],
        "ball_yaw_rate": rates.get("ball_yaw_rate", 0),
        "imd_rate": rates.get("imd_rate", 0),
        "quaternion_norm": a.vec(a.norm(a.part(x, S.Q_B)) - 1, a.norm(a.part(x, S.Q_R)) - 1),
    }


# -- the numeric algebra ------------------------------------------------------------------------


class Affine:
    """A vector (or scalar) that is affine in the unknowns U: ``coef @ U + const``.

    Evaluating :func:`rows` with the unknowns as :meth:`unknown` forms gives each row's
    coefficients (a block of M) and constant (−N). numpy defers its operators to this class
    (``__array_ufunc__ = None``), so ``R @ f`` and ``2.0 * f`` land here."""

    __array_ufunc__ = None
    __slots__ = ("coef", "const")

    def __init__(self, coef: np.ndarray, const: np.ndarray) -> None:
        if coef.ndim != 2 or const.shape != (coef.shape[0],):
            raise ValueError(f"an affine form's shapes disagree: {coef.shape} and {const.shape}")
        self.coef = coef  # (m, n)
        self.const = const  # (m,)

    @classmethod
    def unknown(cls, n: int, start: int, size: int) -> Affine:
        coef = np.zeros((size, n))
        coef[np.arange(size), start + np.arange(size)] = 1.0
        return cls(coef, np.zeros(size))

    def _same(self, other: Affine) -> None:
        if other.coef.shape != self.coef.shape:
            raise ValueError(f"affine forms of {self.coef.shape} and {other.coef.shape} combined")

    def _known(self, other: Any) -> np.ndarray:
        c = np.asarray(other, dtype=float)
        if c.ndim != 0 and c.shape != self.const.shape:
            raise ValueError(f"an affine form of {self.const.shape} and a value of {c.shape}")
        return c

    def __add__(self, other: Any) -> Affine:
        if isinstance(other, Affine):
            self._same(other)
            return Affine(self.coef + other.coef, self.const + other.const)
        return Affine(self.coef, self.const + self._known(other))

    __radd__ = __add__

    def __neg__(self) -> Affine:
        return Affine(-self.coef, -self.const)

    def __sub__(self, other: Any) -> Affine:
        if isinstance(other, Affine):
            self._same(other)
            return Affine(self.coef - other.coef, self.const - other.const)
        return Affine(self.coef, self.const - self._known(other))

    def __rsub__(self, other: Any) -> Affine:
        return Affine(-self.coef, self._known(other) - self.const)

    def __mul__(self, other: Any) -> Affine:
        v = np.asarray(other, dtype=float)
        if v.ndim == 0:
            return Affine(self.coef * v, self.const * v)
        if self.const.shape == (1,) and v.ndim == 1:  # a vector times this scalar form
            return Affine(np.outer(v, self.coef[0]), v * self.const[0])
        raise ValueError(f"an affine form of {self.const.shape} times a value of {v.shape}")

    __rmul__ = __mul__

    def __truediv__(self, other: float) -> Affine:
        return self * (1.0 / other)

    def __rmatmul__(self, A: np.ndarray) -> Affine:
        if np.ndim(A) != 2:
            raise ValueError("a matrix times an affine form: use a.dot for a row vector")
        return Affine(A @ self.coef, A @ self.const)

    def __getitem__(self, i: int) -> Affine:
        i = range(self.const.shape[0])[i]  # a negative index as a sequence takes it
        return Affine(self.coef[i : i + 1], self.const[i : i + 1])


class _Numeric:
    """The algebra of numbers: numpy arrays for known quantities, :class:`Affine` for unknown."""

    @staticmethod
    def vec(*items: Any) -> Any:
        forms = [v for v in items if isinstance(v, Affine)]
        if forms:
            n = forms[0].coef.shape[1]
            coef = np.zeros((len(items), n))
            const = np.zeros(len(items))
            for i, v in enumerate(items):
                if isinstance(v, Affine):
                    if v.const.shape != (1,):
                        raise ValueError("a.vec takes scalars: one-row affine forms or numbers")
                    coef[i], const[i] = v.coef[0], v.const[0]
                else:
                    const[i] = v
            return Affine(coef, const)
        return np.array(items, dtype=float)

    @staticmethod
    def part(x: np.ndarray, where: slice) -> np.ndarray:
        return x[where]

    @staticmethod
    def column(A: np.ndarray, j: int) -> np.ndarray:
        return A[:, j]

    @staticmethod
    def diag(*items: float) -> np.ndarray:
        return np.diag(np.array(items, dtype=float))

    @staticmethod
    def matrix3(*items: float) -> np.ndarray:
        return np.array(items, dtype=float).reshape(3, 3)

    @staticmethod
    def transpose(A: np.ndarray) -> np.ndarray:
        return A.T

    @staticmethod
    def cross(u: Any, v: Any) -> Any:
        if isinstance(v, Affine):
            return quat.skew(u) @ v
        if isinstance(u, Affine):
            return -(quat.skew(v) @ u)
        return np.array(
            [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        )

    @staticmethod
    def dot(u: np.ndarray, v: Any) -> Any:
        if isinstance(v, Affine):
            return Affine((u @ v.coef)[None, :], np.array([u @ v.const]))
        return float(u @ v)

    @staticmethod
    def norm(v: np.ndarray) -> float:
        return float(np.sqrt(v @ v))

    normalize = staticmethod(quat.normalize)
    rotation = staticmethod(quat.to_matrix)


NUMERIC = _Numeric()


@dataclass(frozen=True)
class System:
    """M U = N at one state, and where each unknown stands in U."""

    M: np.ndarray
    N: np.ndarray
    at: dict[str, slice]


@functools.cache
def _unknown_forms(structure: str, inverse: bool) -> tuple[dict[str, slice], dict[str, Affine]]:
    """Where each unknown stands in U, and each as an :class:`Affine` form (made once: forms
    are never changed in place)."""
    layout = unknowns(structure, inverse)
    n = sum(size for _, size in layout)
    at: dict[str, slice] = {}
    forms: dict[str, Affine] = {}
    start = 0
    for name, size in layout:
        at[name] = slice(start, start + size)
        form = Affine.unknown(n, start, size)
        forms[name] = form[0] if size == 1 else form
        start += size
    return at, forms


def system(p: Any, k: Any, structure: str, inverse: bool, given: Any) -> System:
    """:func:`rows` evaluated numerically: M and N (the readable path's M U = N)."""
    at, u = _unknown_forms(structure, inverse)
    parts = list(rows(NUMERIC, p, k, u, structure, inverse, given).values())
    M = np.vstack([r.coef for r in parts])
    N = -np.concatenate([r.const for r in parts])
    return System(M, N, at)


#: the velocities v = [v_b, ω_b, v_r, ω_r] and the momenta [P_b, L_b, P_r, L_r] in order (12)
VELOCITIES = ("v_b", "w_b", "v_r", "w_r")
MOMENTA = ("P_b", "L_b", "P_r", "L_r")


def _forms(names: tuple[str, ...]) -> dict[str, Affine]:
    return {name: Affine.unknown(12, 3 * i, 3) for i, name in enumerate(names)}


def velocity_jacobian(p: Any, d_b: np.ndarray, z_b: np.ndarray, structure: str) -> np.ndarray:
    """J with J v = 0 the velocity constraints (:func:`velocity_constraints`), rows × 12."""
    rows = velocity_constraints(NUMERIC, p, d_b, z_b, _forms(VELOCITIES), structure)
    return np.vstack([r.coef for r in rows.values()])


def inverse_mass(p: Any, R_b: np.ndarray) -> np.ndarray:
    """The 12 × 12 map of :func:`velocities`: momenta -> velocities (the inverse of the
    kinetic-energy metric)."""
    f = _forms(MOMENTA)
    v = velocities(NUMERIC, p, R_b, f["P_b"], f["L_b"], f["P_r"], f["L_r"])
    return np.vstack([v[name].coef for name in VELOCITIES])
