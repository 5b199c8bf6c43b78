"""Linearized dynamics of the 3D model in minimal coordinates (``SpatialModel.linearize``).

Coordinates (docs/design.md §4 attitude, world frame):

    z = [θ_x, θ_y, ψ, p_x, p_y, θ̇_x, θ̇_y, ψ̇, v_x, v_y]

θ the swing angles of the body (the horizontal rotation vector taking world z onto body z), ψ
its twist (yaw) about body z, (p_x, p_y) the ball centre and v its velocity; the body attitude
is q_b = q_swing(θ) ∘ q_twist(ψ). The ball's rates follow from rolling and ω_r,z = 0
(constraint 3, both variants). The inputs are τ_b (3) for the ball-yaw variant and (τ_x, τ_y)
for the IMD. The IMD's constraint z_b · (ω_b − ω_r) = 0 makes ψ̇ a function of the other
rates, so its coordinates drop ψ̇ (9 of them); ψ itself stays, and enters no equation at rest
(the free yaw: a zero pole with no input). The ball's own orientation does not enter the
dynamics (an isotropic sphere) and is not a coordinate.

Method: ż = f(z, u) is evaluated through the model's exact solve M U = N at the state the chart
gives (:func:`state`); the attitude rates come from the chart's angular velocity
ω_b = J(θ, ψ) (θ̇, ψ̇) and its time derivative (J̇ r by a central difference, h = 1e-6). A and
B are then central differences of f with steps h_i = 1e-5 max(1, |z_i|): the truncation error
is O(h²) ≈ 1e-10 relative, the round-off ≈ ε |f| / h ≈ 1e-11 relative, so entries are good to
~1e-9 relative to the largest entry of their row (measured against the planar model's
analytic linearization: 1e-10, tests/test_linear.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from . import equations
from . import quaternion as quat
from . import state as S

if TYPE_CHECKING:
    import numpy.typing as npt

    from .params import BallbotParams


# What the linearization reads of a model, stated here so that this module needs no import of
# model/spatial.py, which imports it for SpatialModel.linearize (docs/design.md §1: no cycle,
# type-only imports included). SpatialModel, its Kinematics and its Solution are these.
class _Kinematics(Protocol):
    @property
    def q_b(self) -> np.ndarray: ...
    @property
    def w_b(self) -> np.ndarray: ...
    @property
    def v_r(self) -> np.ndarray: ...


class _Solution(Protocol):
    @property
    def wdot_b(self) -> np.ndarray: ...
    @property
    def Pdot_r(self) -> np.ndarray: ...


class Linearizable(Protocol):
    """The members of :class:`~ballbot.model.spatial.SpatialModel` this module uses."""

    params: BallbotParams
    variant: str
    has_imd: bool
    n_inputs: int

    def kinematics(self, x: np.ndarray) -> _Kinematics: ...
    def solve(self, x: np.ndarray, tau_b: npt.ArrayLike) -> _Solution: ...
    def consistent_state(self) -> np.ndarray: ...

COORDINATES = ("theta_x", "theta_y", "psi", "p_x", "p_y",
               "theta_x_dot", "theta_y_dot", "psi_dot", "v_x", "v_y")  # fmt: skip
LINEARIZED_VARIANTS = ("ball_yaw", "imd")
PSI_DOT = COORDINATES.index("psi_dot")


def coordinate_names(variant: str) -> tuple[str, ...]:
    return tuple(c for c in COORDINATES if variant != "imd" or c != "psi_dot")


H_CHART = 1e-6  # the chart's own differences (ω from q̇, J̇)
H_JACOBIAN = 1e-5  # the differences of f for A and B

E_Z = np.array([0.0, 0.0, 1.0])


def attitude(theta: np.ndarray, psi: float) -> np.ndarray:
    """q_b = q_swing(θ) ∘ q_twist(ψ) (the inverse of :func:`quaternion.swing_twist`)."""
    return quat.product(
        quat.from_rotation_vector(np.array([theta[0], theta[1], 0.0])),
        quat.from_axis_angle(E_Z, psi),
    )


def angular_velocity(angles: np.ndarray, rates: np.ndarray, h: float = H_CHART) -> np.ndarray:
    """ω_b in W of the chart moving at ``rates`` = (θ̇_x, θ̇_y, ψ̇) through ``angles``
    = (θ_x, θ_y, ψ): ω = 2 q̇ ∘ q* (vector part), q̇ by a central difference along the motion."""
    ahead = attitude(angles[:2] + h * rates[:2], angles[2] + h * rates[2])
    behind = attitude(angles[:2] - h * rates[:2], angles[2] - h * rates[2])
    q = attitude(angles[:2], angles[2])
    q_dot = (ahead - behind) / (2.0 * h)
    return 2.0 * quat.product(q_dot, quat.conjugate(q))[1:]


def rate_jacobian(angles: np.ndarray) -> np.ndarray:
    """J with ω_b = J (θ̇_x, θ̇_y, ψ̇) (ω is linear in the rates)."""
    return np.column_stack([angular_velocity(angles, e) for e in np.eye(3)])


def _ball_rate(model: Linearizable, v: np.ndarray) -> np.ndarray:
    """Rolling v_r = r_w × ω_r inverted, ω_r,z = 0 (model/equations.py's ball_rate)."""
    return np.asarray(equations.ball_rate(equations.NUMERIC, model.params.r, v))


def _full(model: Linearizable, z: np.ndarray) -> np.ndarray:
    """The 10 coordinates with ψ̇ of a variant's own coordinates (for the IMD, ψ̇ from
    z_b · (ω_b − ω_r) = 0, which is linear in ψ̇)."""
    z = np.asarray(z, dtype=float)
    if not model.has_imd:
        return z
    angles, theta_dot, v = z[0:3], z[5:7], z[7:9]
    J = rate_jacobian(angles)
    z_b = quat.to_matrix(attitude(angles[:2], angles[2]))[:, 2]
    w_r = _ball_rate(model, v)
    psi_dot = (z_b @ w_r - z_b @ (J[:, :2] @ theta_dot)) / (z_b @ J[:, 2])
    return np.concatenate([z[:7], [psi_dot], v])


def _own(model: Linearizable, z10: np.ndarray) -> np.ndarray:
    return np.delete(z10, PSI_DOT) if model.has_imd else z10


def state(model: Linearizable, z: np.ndarray) -> np.ndarray:
    """The constraint-consistent thesis state of coordinates ``z`` (ball orientation identity)."""
    z = _full(model, z)
    p = model.params
    q_b = attitude(z[0:2], z[2])
    w_b = angular_velocity(z[0:3], z[5:8])
    v_r = np.array([z[8], z[9], 0.0])
    w_r = _ball_rate(model, v_r[:2])
    R_b = quat.to_matrix(q_b)
    d_b = R_b[:, 2] * p.l
    p_r = np.array([z[3], z[4], p.r])
    v_b = v_r + np.cross(w_b, d_b)
    I_bw = R_b @ np.diag(p.I_b) @ R_b.T
    return S.join(p_r + d_b, p.m_b * v_b, q_b, I_bw @ w_b, p_r, p.m_r * v_r, quat.IDENTITY,
                  p.I_r * w_r)  # fmt: skip


def coordinates(model: Linearizable, x: np.ndarray) -> np.ndarray:
    """The coordinates ``z`` of a thesis state (the inverse of :func:`state` on the manifold)."""
    x = S.check_state(x)
    k = model.kinematics(x)
    theta, psi = quat.swing_twist(k.q_b)
    angles = np.array([theta[0], theta[1], psi])
    rates = np.linalg.solve(rate_jacobian(angles), k.w_b)
    return _own(model, np.concatenate([angles, x[S.P_R][:2], rates, k.v_r[:2]]))


def rate_of_change(model: Linearizable, z: np.ndarray, u: np.ndarray) -> np.ndarray:
    """ż = f(z, u) through the model's exact solve."""
    z = _full(model, z)
    x = state(model, _own(model, z))
    sol = model.solve(x, u)
    angles, rates = z[0:3], z[5:8]
    h = H_CHART
    # d/dt (J r) = J ṙ + J̇ r, J̇ r the change of ω at fixed rates as the angles move
    j_dot_r = (
        angular_velocity(angles + h * rates, rates) - angular_velocity(angles - h * rates, rates)
    ) / (2.0 * h)
    rates_dot = np.linalg.solve(rate_jacobian(angles), sol.wdot_b - j_dot_r)
    accel = sol.Pdot_r[:2] / model.params.m_r
    return _own(model, np.concatenate([rates, z[8:10], rates_dot, accel]))


@dataclass
class Linearization:
    """ż ≈ A (z − z0) + B (u − u0), continuous time, in :data:`COORDINATES`."""

    A: np.ndarray
    B: np.ndarray
    z0: np.ndarray
    u0: np.ndarray
    variant: str
    coordinates: tuple[str, ...] = COORDINATES
    inputs: tuple[str, ...] = field(default=("tau_x", "tau_y", "tau_z"))
    method: str = (
        "central differences (h = 1e-5 max(1, |z_i|)) of ż through the exact solve; "
        "error ~1e-9 relative"
    )

    @property
    def eigenvalues(self) -> np.ndarray:
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.imag, -ev.real))]

    @property
    def unstable_time_constant(self) -> float | None:
        """1 / the largest positive real part (s), None when no pole is unstable."""
        re = float(np.max(self.eigenvalues.real))
        return 1.0 / re if re > 1e-9 else None

    def controllability_rank(self, tol: float | None = None) -> int:
        n = self.A.shape[0]
        blocks, M = [], self.B
        for _ in range(n):
            blocks.append(M)
            M = self.A @ M
        C = np.hstack(blocks)
        s = np.linalg.svd(C, compute_uv=False)
        tol = s[0] * 1e-10 if tol is None else tol
        return int(np.sum(s > tol))

    def as_dict(self) -> dict[str, Any]:
        ev = self.eigenvalues
        return {
            "variant": self.variant,
            "coordinates": list(self.coordinates),
            "inputs": list(self.inputs),
            "method": self.method,
            "z0": self.z0.tolist(),
            "u0": self.u0.tolist(),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in ev],
            "unstable_time_constant_s": self.unstable_time_constant,
            "controllability_rank": self.controllability_rank(),
        }


def linearize(
    model: Linearizable, x0: np.ndarray | None = None, u0: npt.ArrayLike | None = None
) -> Linearization:
    """A, B of ``model`` about the consistent state ``x0`` (default: upright rest) and input
    ``u0`` (default: zero). See the module docstring for the coordinates and the error."""
    if model.variant not in LINEARIZED_VARIANTS:
        raise ValueError(
            f"linearize covers {', '.join(LINEARIZED_VARIANTS)}, not {model.variant!r} (its "
            "ball yaw is a free coordinate the chart does not carry)"
        )
    x0 = model.consistent_state() if x0 is None else S.check_state(x0)
    z0 = coordinates(model, x0)
    n_u = model.n_inputs
    u0 = np.zeros(n_u) if u0 is None else S.real_vector(u0, "u0", n_u)
    n = len(z0)
    A, B = np.empty((n, n)), np.empty((n, n_u))
    for i in range(n):
        h = H_JACOBIAN * max(1.0, abs(z0[i]))
        e = np.zeros(n)
        e[i] = h
        A[:, i] = (rate_of_change(model, z0 + e, u0) - rate_of_change(model, z0 - e, u0)) / (2 * h)
    for j in range(n_u):
        h = H_JACOBIAN * max(1.0, abs(u0[j]))
        e = np.zeros(n_u)
        e[j] = h
        B[:, j] = (rate_of_change(model, z0, u0 + e) - rate_of_change(model, z0, u0 - e)) / (2 * h)
    inputs = ("tau_x", "tau_y", "tau_z")[:n_u]
    return Linearization(A, B, z0, u0, model.variant, coordinate_names(model.variant), inputs)


def planar_linearization(params: BallbotParams) -> tuple[np.ndarray, np.ndarray]:
    """The planar model's analytic linearization about upright rest, (2.19)/(2.21) with the
    ground reading of the damping (the one the 3D model reduces to), mapped into
    :data:`COORDINATES` for the two sagittal planes, with the yaw rows of a rigid body
    (ψ̈ = τ_z / I_b,z: ball_yaw's ground holds the ball's yaw) — the 3D model's A, B at rest
    must equal these (B's third column is for ball_yaw).

    Plane about x: φ = θ_x, ball rate α̇ = θ̇ + φ̇ = ω_r,x = −v_y / r, planar τ = −τ_x. Plane
    about y: φ = θ_y, ω_r,y = v_x / r, τ = −τ_y. At φ = 0 (2.19) reads
    D0 (θ̈, φ̈) = (τ − D_v α̇, m_b g l φ − τ), D0 = [[a, a + c], [c, b + c]]."""
    p = params
    a = p.I_r + (p.m_r + p.m_b) * p.r**2
    c = p.m_b * p.r * p.l
    A = np.zeros((10, 10))
    B = np.zeros((10, 3))
    A[0:5, 5:10] = np.eye(5)
    for axis, (tilt, vel, sign) in enumerate([(0, 9, -1.0), (1, 8, 1.0)]):
        b = p.I_b[axis] + p.m_b * p.l**2
        D0inv = np.linalg.inv(np.array([[a, a + c], [c, b + c]]))
        # (θ̈, φ̈) per unit φ, per unit α̇ (the damping) and per unit τ
        d_phi = D0inv @ np.array([0.0, p.m_b * p.g * p.l])
        d_alpha_dot = D0inv @ np.array([-p.D_v, 0.0])
        d_tau = D0inv @ np.array([1.0, -1.0])
        # the tilt rate's row takes φ̈ = (0, 1)·(θ̈, φ̈); the velocity's v̇ = sign r α̈, α̈ = (1, 1)·…
        for row, pick, scale in ((5 + tilt, (0.0, 1.0), 1.0), (vel, (1.0, 1.0), sign * p.r)):
            w = np.array(pick)
            A[row, tilt] = scale * (w @ d_phi)
            A[row, vel] = scale * (w @ d_alpha_dot) * sign / p.r  # α̇ = sign v / r
            B[row, axis] = -scale * (w @ d_tau)  # planar τ = −τ_axis
    B[7, 2] = 1.0 / p.I_b[2]
    return A, B


def planar_linearization_for(params: BallbotParams, variant: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`planar_linearization` in ``variant``'s own coordinates and inputs (the IMD: no
    ψ̇ row or column, no τ_z)."""
    A, B = planar_linearization(params)
    if variant == "imd":
        # ψ's row held only ψ̇, which is 0 to first order at rest (z_b · ω_r − …, quadratic)
        A = np.delete(np.delete(A, PSI_DOT, axis=0), PSI_DOT, axis=1)
        B = np.delete(B, PSI_DOT, axis=0)[:, :2]
    return A, B
