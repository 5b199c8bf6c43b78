"""Quaternion algebra of thesis §3.1 and the swing–twist attitude angles of docs/design.md §4.

Quaternions are scalar-first ``[w, x, y, z]`` (thesis (3.1); MuJoCo's order). Vectors are
embedded as pure quaternions ``[0, v]`` (thesis (3.12)). All functions take and return numpy
arrays; none of them normalises its input unless it says so.
"""

from __future__ import annotations

import math

import numpy as np

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def product(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Quaternion product ``p ∘ q``, thesis (3.5)."""
    p0, p1, p2, p3 = p
    q0, q1, q2, q3 = q
    return np.array(
        [
            p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p1 * q0 + p0 * q1 + p2 * q3 - p3 * q2,
            p2 * q0 + p0 * q2 + p3 * q1 - p1 * q3,
            p3 * q0 + p0 * q3 + p1 * q2 - p2 * q1,
        ]
    )


def conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate ``q*``, thesis (3.4); the inverse for unit quaternions."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


def left_matrix(p: np.ndarray) -> np.ndarray:
    """The matrix P of thesis (3.6): ``p ∘ q = P(p) q``."""
    p0, p1, p2, p3 = p
    return np.array(
        [
            [p0, -p1, -p2, -p3],
            [p1, p0, -p3, p2],
            [p2, p3, p0, -p1],
            [p3, -p2, p1, p0],
        ]
    )


def right_matrix(q: np.ndarray) -> np.ndarray:
    """The matrix Q of thesis (3.6): ``p ∘ q = Q(q) p``."""
    q0, q1, q2, q3 = q
    return np.array(
        [
            [q0, -q1, -q2, -q3],
            [q1, q0, q3, -q2],
            [q2, -q3, q0, q1],
            [q3, q2, -q1, q0],
        ]
    )


def skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrix Ω_a of thesis (3.11): ``a × b = skew(a) @ b``."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def pure(v: np.ndarray) -> np.ndarray:
    """The pure quaternion ``[0, v]`` of thesis (3.12)."""
    return np.array([0.0, v[0], v[1], v[2]])


def normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternion in the direction of ``q`` (thesis §3.3 normalises in every evaluation)."""
    n = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    unit: np.ndarray = q / n
    return unit


def to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix R(q) of a unit quaternion: ``R(q) v = q ∘ v ∘ q*`` (vector part)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def to_matrices(q: np.ndarray) -> np.ndarray:
    """:func:`to_matrix` of many quaternions at once: rows of ``q`` (N, 4) → (N, 3, 3)."""
    w, x, y, z = np.asarray(q, dtype=float).reshape(-1, 4).T
    return np.stack(
        [
            np.column_stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)]),
            np.column_stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)]),
            np.column_stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]),
        ],
        axis=1,
    )


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``q ∘ v ∘ q*`` for a unit quaternion ``q`` and a 3-vector ``v``."""
    return product(product(q, pure(v)), conjugate(q))[1:]


def from_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Unit quaternion of a rotation by ``angle`` (rad) about ``axis`` (any non-zero length)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate(([np.cos(angle / 2)], np.sin(angle / 2) * axis))


def from_rotation_vector(v: np.ndarray) -> np.ndarray:
    """Unit quaternion of the rotation vector ``v`` (axis × angle, rad)."""
    v = np.asarray(v, dtype=float)
    angle = float(np.linalg.norm(v))
    if angle < 1e-300:
        return IDENTITY.copy()
    return from_axis_angle(v, angle)


def to_rotation_vector(q: np.ndarray) -> np.ndarray:
    """Rotation vector (axis × angle, angle in [0, π]) of a unit quaternion, sign-independent."""
    q = q if q[0] >= 0 else -q
    s = np.linalg.norm(q[1:])
    if s < 1e-300:
        return np.zeros(3)
    angle = 2.0 * np.arctan2(s, q[0])
    v: np.ndarray = q[1:] * (angle / s)
    return v


def rate(q: np.ndarray, w_world: np.ndarray) -> np.ndarray:
    """Quaternion derivative ``q̇ = ½ w ∘ q`` for the angular velocity ``w`` in W (thesis (3.36))."""
    return 0.5 * product(pure(w_world), q)


def swing_twist(q: np.ndarray) -> tuple[np.ndarray, float]:
    """Swing–twist attitude of docs/design.md §4: ``q = q_swing ∘ q_twist``, twist about body z.

    Returns ``(theta, psi)``: ``theta = (theta_x, theta_y)`` is the horizontal rotation vector of
    the swing that takes world z onto body z (rad; for small tilts theta_x is a rotation about
    world x, theta_y about world y), and ``psi`` the twist (yaw) angle in (-π, π].
    Independent of yaw, which matters for the IMD body that spins freely.
    """
    w, x, y, z = q / np.linalg.norm(q)
    # Twist: projection of q onto rotations about body z; psi = 2 atan2(z, w).
    psi = 2.0 * np.arctan2(z, w)
    psi = (psi + np.pi) % (2.0 * np.pi) - np.pi
    # Swing axis: e_z × z_b, angle acos(z_b · e_z), z_b = R(q) e_z.
    zb = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    horizontal = np.hypot(zb[0], zb[1])
    tilt = np.arctan2(horizontal, zb[2])
    if horizontal < 1e-300:
        return np.zeros(2), float(psi)
    scale = tilt / horizontal
    return np.array([-zb[1] * scale, zb[0] * scale]), float(psi)


def swing_rate(q: np.ndarray, w_world: np.ndarray) -> np.ndarray:
    """Time derivative of the swing angles θ of :func:`swing_twist` for angular velocity ``w``.

    θ = (−z_y, z_x) α / h with z = R(q) e_z, h = ‖(z_x, z_y)‖, α = atan2(h, z_z); ż = w × z.
    For small tilts θ̇ ≈ (w_x, w_y) only when the body does not yaw: a body spinning about its
    tilted z axis at rate ψ̇ adds ψ̇ (z_x, z_y) to ω_xy but nothing to θ̇.
    """
    w0, x, y, z = q / np.linalg.norm(q)
    zb = np.array([2 * (x * z + w0 * y), 2 * (y * z - w0 * x), 1 - 2 * (x * x + y * y)])
    zd = np.cross(w_world, zb)
    h = float(np.hypot(zb[0], zb[1]))
    if h < 1e-8:  # α/h → 1 and its derivative → 0
        return np.array([-zd[1], zd[0]])
    alpha = float(np.arctan2(h, zb[2]))
    h_dot = (zb[0] * zd[0] + zb[1] * zd[1]) / h
    alpha_dot = zb[2] * h_dot - h * zd[2]
    ratio = alpha / h
    ratio_dot = (alpha_dot * h - alpha * h_dot) / (h * h)
    return np.array([-zd[1] * ratio - zb[1] * ratio_dot, zd[0] * ratio + zb[0] * ratio_dot])


def twist_rate(q: np.ndarray, w_world: np.ndarray, theta_dot: np.ndarray) -> float:
    """ψ̇ of :func:`swing_twist` for angular velocity ``w`` and swing rate ``theta_dot``.

    q = q_swing(θ) ∘ q_twist(ψ) gives ω = J_l(θ) θ̇ + z_b ψ̇ (J_l the left Jacobian of the
    rotation vector, J_l = 1 + (1 − cos a)/a² [θ]× + (a − sin a)/a³ [θ]×², a = ‖θ‖), so
    ψ̇ = z_b · (ω − J_l θ̇).
    """
    theta, _ = swing_twist(q)
    phi = np.array([theta[0], theta[1], 0.0])
    a2 = float(phi @ phi)
    if a2 < 1e-8:  # the series to a² (their next terms are a⁴/720 and a⁴/5040)
        c1, c2 = 0.5 - a2 / 24.0, 1.0 / 6.0 - a2 / 120.0
    else:
        a = math.sqrt(a2)
        c1, c2 = (1.0 - math.cos(a)) / a2, (a - math.sin(a)) / (a2 * a)
    K = skew(phi)
    rate = np.array([theta_dot[0], theta_dot[1], 0.0])
    w_swing = rate + c1 * (K @ rate) + c2 * (K @ (K @ rate))
    zb = to_matrix(normalize(q))[:, 2]
    return float(zb @ (np.asarray(w_world, dtype=float) - w_swing))


def from_swing_twist(theta: np.ndarray, psi: float) -> np.ndarray:
    """Inverse of :func:`swing_twist`: ``q = q_swing(theta) ∘ q_twist(psi)``."""
    swing = from_rotation_vector(np.array([theta[0], theta[1], 0.0]))
    twist = from_axis_angle(np.array([0.0, 0.0, 1.0]), psi)
    return product(swing, twist)


def angle_between(p: np.ndarray, q: np.ndarray) -> float:
    """Rotation angle (rad) between two unit quaternions, up to sign."""
    d = abs(float(np.dot(p, q)))
    return 2.0 * float(np.arccos(min(1.0, d)))
