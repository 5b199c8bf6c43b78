"""The planar ballbot (thesis §2.2, (2.19), (2.21)) and the decoupled 2.5D model (§2.3).

Planar generalised coordinates s = (φ, θ): φ is the body's tilt from vertical, θ the ball's
angle relative to the body, so φ + θ is the ball's absolute angle; the ball rolls with
ẋ_r = −(θ̇ + φ̇) r (2.8). The equations of motion (2.19) are

    [ a        a + c cosφ ] [θ̈]   [ −φ̇² c sinφ ]   [ τ − damping ]
    [ c cosφ   b + c cosφ ] [φ̈] + [ −m_b g l sinφ ] = [ −τ          ]

with a = I_r + (m_r + m_b) r², b = I_b + m_b l², c = m_b r l. Row 1 is the Lagrange equation of
θ; row 2 is the φ equation minus the θ equation. Erratum E1: (2.18) carries a term
−m_b φ̇ r l cosφ that the Lagrangian does not produce; (2.19) is correct and is what is used.

Damping, erratum E2: (2.20) damps θ̇ (the ball *relative to the body*), while the text says
"between ball and ground" and the 3D model (3.39) damps the ball's absolute rate. Both readings:

* ``"ground"`` (default): a viscous torque −D_v (θ̇ + φ̇) on the ball from the ground. Its
  generalised forces are Q_θ = Q_φ = −D_v (θ̇ + φ̇), so row 1 gets −D_v (θ̇ + φ̇) and row 2
  nothing. With this reading the 3D model on a straight line reduces exactly to the planar one
  (thesis §3.4).
* ``"thesis"``: (2.21) as printed, −D_v θ̇ in row 1 only.

Relation to the 3D model (used by the 2.5D model and the reduction tests). For a sagittal plane
whose tilt axis is the world axis n ∈ {e_x, e_y}: φ = θ_n (the swing angle about n, docs/design.md §4),
φ̇ = ω_b · n, θ̇ + φ̇ = ω_r · n, and the planar τ equals −n · τ_W, τ_W = R_b τ_b the world input
torque (the ball receives −τ_W, docs/design.md §2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .laws import NUMERIC
from .params import BallbotParams

if TYPE_CHECKING:
    import numpy.typing as npt

DAMPING_READINGS = ("ground", "thesis")


# -- the planar equations, declared once (against model/laws.py's algebra: the readable path
# and the compiled id25 controller evaluate this text; docs/design.md §8.2) ---------------------


def coefficients(p: Any, axis: int) -> tuple[Any, Any, Any]:
    """(a, b, c) of (2.19): a = I_r + (m_r + m_b) r², b = I_b[axis] + m_b l², c = m_b r l."""
    return (p.I_r + (p.m_r + p.m_b) * (p.r * p.r), p.I_b[axis] + p.m_b * (p.l * p.l),
            p.m_b * p.r * p.l)  # fmt: skip


def equations(
    a: Any, p: Any, axis: int, D: Any, thesis: Any, phi: Any, phi_dot: Any, theta_dot: Any
) -> tuple[tuple[tuple[Any, Any, Any], ...], tuple[Any, Any]]:
    """(2.19)/(2.21) as C (θ̈, φ̈, τ) = k: the rows' coefficients C (2 × 3) and constants k.

    ``p``: the parameters by attribute (m_b, m_r, l, r, g, I_b, I_r); ``axis``: which body
    inertia I_b[axis] the plane has; ``D``: the damping coefficient; ``thesis``: the damping
    reading (true: (2.21)'s −D θ̇, false: the ground's −D (θ̇ + φ̇); see the module docstring)."""
    A, B, c = coefficients(p, axis)
    cos, sin = a.cos(phi), a.sin(phi)
    damping = a.select(thesis, lambda: D * theta_dot, lambda: D * (theta_dot + phi_dot))
    C = ((A, A + c * cos, -1.0), (c * cos, B + c * cos, 1.0))
    k = (phi_dot * phi_dot * c * sin - damping, p.m_b * p.g * p.l * sin)
    return C, k


def inverse(
    a: Any, p: Any, axis: int, D: Any, thesis: Any, phi: Any, phi_dot: Any, theta_dot: Any,
    phi_ddot: Any,
) -> Any:
    """(θ̈, τ) that make φ̈ equal ``phi_ddot`` (thesis (4.1) with (2.21)): :func:`equations`
    solved with θ̈ and τ as the unknowns,
    [a, −1; c cosφ, 1] [θ̈, τ] = [−(a + c cosφ) φ̈ + φ̇² c sinφ − damping,
                                  −(b + c cosφ) φ̈ + m_b g l sinφ]."""
    C, k = equations(a, p, axis, D, thesis, phi, phi_dot, theta_dot)
    return a.solve(
        [[C[0][0], C[0][2]], [C[1][0], C[1][2]]],
        [k[0] - C[0][1] * phi_ddot, k[1] - C[1][1] * phi_ddot],
    )


@dataclass(frozen=True)
class PlanarModel:
    """Planar ballbot of thesis (2.19)/(2.21) on one sagittal plane.

    State ``s = [φ, θ, φ̇, θ̇]`` (thesis (2.1)); ``tau`` is the planar joint torque (N m),
    positive on the ball, negative on the body.
    """

    params: BallbotParams
    damping: str = "ground"
    include_damping: bool = True

    def __post_init__(self) -> None:
        if self.damping not in DAMPING_READINGS:
            raise ValueError(
                f"unknown damping reading {self.damping!r}; choose {', '.join(DAMPING_READINGS)}"
            )

    @property
    def a(self) -> float:
        a: float = coefficients(self.params, 0)[0]
        return a

    @property
    def b(self) -> float:
        b: float = coefficients(self.params, 0)[1]
        return b

    @property
    def c(self) -> float:
        c: float = coefficients(self.params, 0)[2]
        return c

    def _b_for(self, axis: int) -> float:
        b: float = coefficients(self.params, axis)[1]
        return b

    def _damping(self) -> float:
        return self.params.D_v if self.include_damping else 0.0

    def accelerations(
        self, phi: float, phi_dot: float, theta_dot: float, tau: float, axis: int = 0
    ) -> tuple[float, float]:
        """(θ̈, φ̈) from (2.19)/(2.21). ``axis`` picks the body inertia I_b[axis] (0: x, 1: y)."""
        C, k = equations(NUMERIC, self.params, axis, self._damping(), self.damping == "thesis",
                         phi, phi_dot, theta_dot)  # fmt: skip
        theta_ddot, phi_ddot = np.linalg.solve(
            [[C[0][0], C[0][1]], [C[1][0], C[1][1]]], [k[0] - C[0][2] * tau, k[1] - C[1][2] * tau]
        )
        return float(theta_ddot), float(phi_ddot)

    def derivative(self, s: np.ndarray, tau: float, axis: int = 0) -> np.ndarray:
        """ṡ for s = [φ, θ, φ̇, θ̇]."""
        phi, _theta, phi_dot, theta_dot = s
        theta_ddot, phi_ddot = self.accelerations(phi, phi_dot, theta_dot, tau, axis)
        return np.array([phi_dot, theta_dot, phi_ddot, theta_ddot])

    def inverse_dynamics(
        self, phi: float, phi_dot: float, theta_dot: float, phi_ddot: float, axis: int = 0
    ) -> tuple[float, float]:
        """(τ, θ̈) that make φ̈ equal ``phi_ddot`` (thesis (4.1) with (2.21)): :func:`inverse`."""
        theta_ddot, tau = inverse(NUMERIC, self.params, axis, self._damping(),
                                  self.damping == "thesis", phi, phi_dot, theta_dot, phi_ddot)  # fmt: skip
        return float(tau), float(theta_ddot)

    def energy(self, s: np.ndarray, axis: int = 0) -> float:
        """Total energy (J), potential zero at the ball centre height."""
        phi, _theta, phi_dot, theta_dot = s
        a, c = self.a, self.c
        b = self._b_for(axis)
        alpha_dot = theta_dot + phi_dot
        kinetic = (
            0.5 * a * alpha_dot**2 + c * np.cos(phi) * alpha_dot * phi_dot + 0.5 * b * phi_dot**2
        )
        p = self.params
        return float(kinetic + p.m_b * p.g * p.l * np.cos(phi))

    def ball_position(self, s: np.ndarray, x0: float = 0.0) -> float:
        """Ball centre along the plane's x axis (m), from (2.8) integrated: x_r = x0 − (φ + θ) r."""
        x_r: float = x0 - (s[0] + s[1]) * self.params.r
        return x_r


@dataclass(frozen=True)
class Decoupled25DModel:
    """The 2.5D model (thesis §2.3): two planar models on the sagittal planes of world x and y.

    Plane ``i`` (0: tilt about world x, 1: tilt about world y) uses φ_i = θ_i (swing angle),
    φ̇_i = ω_b,i, θ̇_i = ω_r,i − ω_b,i and the body inertia I_b[i]. The world torque it asks for is
    τ_W,i = −τ_i (see the module docstring).
    """

    params: BallbotParams
    damping: str = "ground"

    @property
    def plane(self) -> PlanarModel:
        return PlanarModel(self.params, self.damping)

    def planar_states(
        self,
        theta: npt.NDArray[np.float64],
        w_b: npt.NDArray[np.float64],
        w_r: npt.NDArray[np.float64],
    ) -> list[np.ndarray]:
        """The two planar states [φ, θ (unknown, 0), φ̇, θ̇] from 3D attitude and rates."""
        return [np.array([theta[i], 0.0, w_b[i], w_r[i] - w_b[i]]) for i in (0, 1)]

    def world_torque(
        self,
        theta: npt.NDArray[np.float64],
        w_b: npt.NDArray[np.float64],
        w_r: npt.NDArray[np.float64],
        phi_ddot: npt.NDArray[np.float64],
    ) -> np.ndarray:
        """World torque (τ_W,x, τ_W,y) that imposes φ̈_i = ``phi_ddot[i]`` in each plane (4.1)."""
        plane = self.plane
        out = np.empty(2)
        for i in (0, 1):
            tau, _ = plane.inverse_dynamics(theta[i], w_b[i], w_r[i] - w_b[i], phi_ddot[i], axis=i)
            out[i] = -tau
        return out
