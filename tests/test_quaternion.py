"""Quaternion algebra of thesis §3.1 and the swing–twist angles of docs/design.md §4."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ballbot.model import quaternion as quat

unit = (
    st.lists(st.floats(-1, 1, allow_nan=False), min_size=4, max_size=4)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
    .map(lambda v: np.array(v) / np.linalg.norm(v))
)
vec3 = st.lists(st.floats(-5, 5, allow_nan=False), min_size=3, max_size=3).map(np.array)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(unit, unit, unit)
def test_product_is_associative_and_matches_P_Q_matrices(p, q, s):
    # thesis (3.7): p ∘ q = P(p) q = Q(q) p
    pq = quat.product(p, q)
    assert np.allclose(pq, quat.left_matrix(p) @ q, atol=1e-14)
    assert np.allclose(pq, quat.right_matrix(q) @ p, atol=1e-14)
    assert np.allclose(quat.product(pq, s), quat.product(p, quat.product(q, s)), atol=1e-14)
    # P and Q are orthogonal for unit quaternions (thesis footnote 4)
    assert np.allclose(quat.left_matrix(p) @ quat.left_matrix(p).T, np.eye(4), atol=1e-14)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(unit, vec3)
def test_rotation_matrix_agrees_with_sandwich_product(q, v):
    # thesis (3.8) q ∘ q* = e and R(q) v = q ∘ v ∘ q*
    assert np.allclose(quat.product(q, quat.conjugate(q)), quat.IDENTITY, atol=1e-14)
    R = quat.to_matrix(q)
    assert np.allclose(R @ v, quat.rotate(q, v), atol=1e-12)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-13)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def test_skew_is_cross_product():
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 4.0, -1.0])
    assert np.allclose(quat.skew(a) @ b, np.cross(a, b))
    assert np.allclose(quat.skew(a), -quat.skew(a).T)


def test_quaternion_rate_is_world_angular_velocity():
    # q̇ = ½ w ∘ q (thesis (3.36)): integrating one small step rotates by w dt in W.
    q = quat.from_rotation_vector([0.3, -0.2, 0.9])
    w = np.array([0.4, -1.1, 0.7])
    dt = 1e-6
    q_next = quat.normalize(q + dt * quat.rate(q, w))
    exact = quat.product(quat.from_rotation_vector(w * dt), q)
    assert quat.angle_between(q_next, exact) < 1e-11


@settings(max_examples=100, deadline=None, derandomize=True)
@given(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), st.floats(-3.1, 3.1))
def test_swing_twist_round_trip(tx, ty, psi):
    if np.hypot(tx, ty) > 1.4:
        return
    q = quat.from_swing_twist(np.array([tx, ty]), psi)
    theta, psi_out = quat.swing_twist(q)
    assert np.allclose(theta, [tx, ty], atol=1e-12)
    assert psi_out == pytest.approx(psi, abs=1e-12)
    # the swing angles do not depend on the twist (docs/design.md §4: yaw-independent)
    theta_other, _ = quat.swing_twist(quat.from_swing_twist(np.array([tx, ty]), psi + 1.0))
    assert np.allclose(theta, theta_other, atol=1e-12)


def test_small_tilts_are_rotations_about_world_axes():
    g = 1e-4
    theta, psi = quat.swing_twist(quat.from_axis_angle([1, 0, 0], g))
    assert theta == pytest.approx([g, 0.0], abs=1e-16) and psi == 0.0
    theta, _ = quat.swing_twist(quat.from_axis_angle([0, 1, 0], g))
    assert theta == pytest.approx([0.0, g], abs=1e-16)
    # body z after a +θ_y swing leans toward +x
    assert quat.to_matrix(quat.from_swing_twist(np.array([0.0, 0.2]), 0.0))[0, 2] > 0


def test_swing_twist_is_sign_independent():
    q = quat.from_swing_twist(np.array([0.3, -0.5]), 2.0)
    t1, p1 = quat.swing_twist(q)
    t2, p2 = quat.swing_twist(-q)
    assert np.allclose(t1, t2, atol=1e-14)
    assert np.isclose(np.cos(p1), np.cos(p2)) and np.isclose(np.sin(p1), np.sin(p2))


@pytest.mark.parametrize("tilt", [0.0, 1e-9, 0.2, 1.0])
def test_swing_rate_matches_finite_difference(tilt):
    rng = np.random.default_rng(7)
    q = quat.from_swing_twist(np.array([tilt * 0.6, -tilt * 0.8]), 0.7)
    w = rng.normal(size=3)
    h = 1e-6
    plus = quat.swing_twist(quat.product(quat.from_rotation_vector(w * h), q))[0]
    minus = quat.swing_twist(quat.product(quat.from_rotation_vector(-w * h), q))[0]
    assert np.allclose(quat.swing_rate(q, w), (plus - minus) / (2 * h), atol=1e-8)


def test_swing_rate_ignores_spin_about_the_body_axis():
    q = quat.from_swing_twist(np.array([0.1, 0.2]), 0.3)
    spin = 2.5 * quat.to_matrix(q)[:, 2]  # pure yaw about the tilted body z
    assert np.allclose(quat.swing_rate(q, spin), 0.0, atol=1e-14)
    assert np.linalg.norm(spin[:2]) > 0.5  # while ω_xy is far from zero


def test_to_matrices_is_to_matrix_row_by_row():
    rng = np.random.default_rng(3)
    qs = rng.normal(size=(20, 4))
    qs /= np.linalg.norm(qs, axis=1)[:, None]
    many = quat.to_matrices(qs)
    assert many.shape == (20, 3, 3)
    for q, R in zip(qs, many, strict=True):
        assert np.array_equal(R, quat.to_matrix(q))
