"""Invariants of the 3D free-body model (thesis §3.2): energy, power balance, constraints,
momentum, inverse dynamics, symmetry.

Every test of what the model computes on either path (the derivative, the projection and so
consistent_state) takes the ``implementation`` fixture (tests/conftest.py): it runs on the
compiled path and on the Python one, each held to the physics on its own."""

import dataclasses

import numpy as np
import pytest
from conftest import VARIANTS, bounded, random_state
from scipy.integrate import solve_ivp

from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import quaternion as quat
from ballbot.model import state as S
from ballbot.model.spatial import ModelError


def _tau(model, rng, scale=5.0):
    return rng.normal(size=model.n_inputs) * scale


def test_unknown_variant_is_rejected(params):
    with pytest.raises(ValueError, match="unknown variant 'rigid'"):
        SpatialModel(params, "rigid")


def test_input_shape_is_checked(params):
    x = SpatialModel(params, "imd").consistent_state()
    with pytest.raises(ValueError, match="tau_z must be 0"):
        SpatialModel(params, "imd").derivative(x, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        SpatialModel(params, "ball_yaw").derivative(x, [1.0, 2.0])


@pytest.mark.parametrize("variant", VARIANTS)
def test_upright_rest_is_an_equilibrium(params, variant, implementation):
    m = SpatialModel(params, variant)
    x = m.consistent_state()
    u = m.solve(x, np.zeros(m.n_inputs))
    g = params.g
    for a in (u.Pdot_b, u.Pdot_r, u.Ldot_b, u.Ldot_r, u.wdot_b, u.wdot_r):
        assert np.max(np.abs(a)) < 1e-10
    assert u.F_r == pytest.approx([0.0, 0.0, (params.m_b + params.m_r) * g], abs=1e-9)
    assert u.F_b == pytest.approx([0.0, 0.0, params.m_b * g], abs=1e-9)


@pytest.mark.parametrize("variant", VARIANTS)
def test_energy_is_conserved_without_input_or_damping(params, rng, variant, implementation):
    """docs/design.md §3: with τ = 0 and D_v = 0 the constraint forces do no work.

    Relative drift is taken against the initial *kinetic* energy (stricter than against the
    total, which includes ~400 J of potential energy); 1e-8 over 2 s at rtol = atol = 1e-12.
    """
    m = SpatialModel(dataclasses.replace(params, D_v=0.0), variant)
    x0 = random_state(m, rng)
    tau = np.zeros(m.n_inputs)
    sol = solve_ivp(
        bounded(lambda t, x: m.derivative(x, tau)),
        (0.0, 2.0),
        x0,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        t_eval=np.linspace(0.0, 2.0, 41),
    )
    assert sol.success
    energy = np.array([m.energy(x) for x in sol.y.T])
    kinetic0 = m.kinetic_energy(x0)
    assert kinetic0 > 1.0  # a genuinely moving state
    assert np.max(np.abs(energy - energy[0])) / kinetic0 <= 1e-8
    # and the state really moved: energy exchanged between kinetic and potential
    assert np.ptp([m.kinetic_energy(x) for x in sol.y.T]) > 1e-3


def _power(m, x, dx):
    """dE/dt along ẋ = dx: Σ v · Ṗ + ω · L̇ over both bodies, plus the weights' rate."""
    k, p = m.kinematics(x), m.params
    return (
        k.v_b @ dx[S.MOM_B]
        + k.w_b @ dx[S.ANG_B]
        + k.v_r @ dx[S.MOM_R]
        + k.w_r @ dx[S.ANG_R]
        + p.g * (p.m_b * k.v_b[2] + p.m_r * k.v_r[2])
    )


@pytest.mark.parametrize("variant", VARIANTS)
def test_power_balance(params, rng, variant, implementation):
    """dE/dt = τ_W · (ω_b − ω_r) − D_v |ω_r,xy|² exactly: constraint forces do no work, the
    input torque acts between body and ball, the damper on the ball (thesis (3.39), E3)."""
    m = SpatialModel(dataclasses.replace(params, D_v=1.7), variant)
    for _ in range(5):
        x = random_state(m, rng)
        tau = _tau(m, rng)
        # the state derivative itself (on the path under test), not the Python solve
        dx = m.derivative(x, tau)
        k = m.kinematics(x)
        dE = _power(m, x, dx)
        tau_w = k.R_b @ np.r_[tau, np.zeros(3 - len(tau))]
        expected = tau_w @ (k.w_b - k.w_r) - m.damping * (k.w_r[0] ** 2 + k.w_r[1] ** 2)
        assert dE == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_unconstrained_ignores_damping(params, rng, implementation):
    x = random_state(SpatialModel(params, "unconstrained"), rng)
    d0 = SpatialModel(dataclasses.replace(params, D_v=0.0), "unconstrained").derivative(
        x, [1, 2, 3]
    )
    d1 = SpatialModel(dataclasses.replace(params, D_v=3.0), "unconstrained").derivative(
        x, [1, 2, 3]
    )
    assert np.array_equal(d0, d1)
    d2 = SpatialModel(dataclasses.replace(params, D_v=3.0), "damped").derivative(x, [1, 2, 3])
    assert not np.allclose(d0, d2)


@pytest.mark.parametrize("variant", VARIANTS)
def test_solved_accelerations_keep_velocity_constraints(params, rng, variant, implementation):
    """The acceleration-level constraints (3.31), (3.33), (3.41), (3.48) are the time derivatives
    of the velocity constraints: along ẋ the velocity residuals do not change (central
    difference, h = 1e-6, error O(h²) ≈ 1e-10 relative to rates of ~10)."""
    m = SpatialModel(params, variant)
    x = random_state(m, rng)
    dx = m.derivative(x, _tau(m, rng))

    def velocity_residual(y):
        k = m.kinematics(y)
        return m.velocity_jacobian(k) @ np.concatenate([k.v_b, k.w_b, k.v_r, k.w_r])

    h = 1e-6
    rate = (velocity_residual(x + h * dx) - velocity_residual(x - h * dx)) / (2 * h)
    assert np.max(np.abs(rate)) < 1e-7
    # while an arbitrary direction does change them (the check has teeth)
    wrong = dx.copy()
    wrong[S.ANG_B] += 1.0
    rate_wrong = (velocity_residual(x + h * wrong) - velocity_residual(x - h * wrong)) / (2 * h)
    assert np.max(np.abs(rate_wrong)) > 1e-2


@pytest.mark.parametrize("variant", VARIANTS)
def test_newton_on_the_whole_robot(params, rng, variant, implementation):
    """Internal force F_b cancels: Ṗ_b + Ṗ_r = F_r + (m_b + m_r) g_w (thesis (3.15)+(3.16));
    the ball's yaw constraint torque is the only vertical torque on the ball from outside."""
    m = SpatialModel(params, variant)
    x = random_state(m, rng)
    u = m.solve(x, _tau(m, rng))
    gravity = np.array([0.0, 0.0, -(params.m_b + params.m_r) * params.g])
    assert u.Pdot_b + u.Pdot_r == pytest.approx(u.F_r + gravity, abs=1e-9)
    if variant in ("unconstrained", "damped"):
        assert u.tau_rz == 0.0


@pytest.mark.parametrize("variant", VARIANTS)
def test_consistent_state_and_projection(params, rng, variant, implementation):
    m = SpatialModel(params, variant)
    x = random_state(m, rng)
    assert m.residuals(x).max() < 1e-13
    assert np.allclose(m.project(x), x, atol=1e-13)  # idempotent on the manifold
    # a perturbed state is brought back, and the velocity change is the kinetic-energy-closest one
    noisy = x + rng.normal(size=26) * 1e-3
    noisy[S.Q_B] = quat.normalize(noisy[S.Q_B])
    noisy[S.Q_R] = quat.normalize(noisy[S.Q_R])
    y = m.project(noisy)
    assert m.residuals(y).max() < 1e-12
    k = m.kinematics(noisy)
    ky = m.kinematics(y)
    dv = np.concatenate([k.v_b - ky.v_b, k.w_b - ky.w_b, k.v_r - ky.v_r, k.w_r - ky.w_r])
    J = m.velocity_jacobian(ky)
    mass = np.zeros((12, 12))
    mass[0:3, 0:3] = params.m_b * np.eye(3)
    mass[3:6, 3:6] = ky.I_bw
    mass[6:9, 6:9] = params.m_r * np.eye(3)
    mass[9:12, 9:12] = params.I_r * np.eye(3)
    null = np.linalg.svd(J)[2][J.shape[0] :].T  # basis of admissible velocities
    assert np.max(np.abs(null.T @ mass @ dv)) < 1e-10


@pytest.mark.parametrize("variant", ["unconstrained", "ball_yaw", "imd"])
def test_inverse_dynamics_achieves_imposed_angular_momentum_rate(
    params, rng, variant, implementation
):
    """Thesis (4.2)–(4.5): the solved torque, applied forward, gives the imposed L̇_b."""
    m = SpatialModel(params, variant)
    for _ in range(5):
        x = random_state(m, rng)
        target = rng.normal(size=m.n_inputs) * 20.0
        sol = m.inverse_dynamics(x, target)
        forward = m.solve(x, sol.tau_b)
        assert forward.Ldot_b[: m.n_inputs] == pytest.approx(target, abs=1e-10 * 20)
        # the whole solution agrees, not only the imposed rows
        assert forward.wdot_b == pytest.approx(sol.wdot_b, abs=1e-10)
        assert forward.F_r == pytest.approx(sol.F_r, abs=1e-8)
        if variant == "imd":
            assert sol.tau_b[2] == 0.0


def mirror_state(x):
    """Reflection y → −y: positions and momenta S v, angular quantities (pseudo-vectors)
    −S ω, quaternions [w, −x, y, −z] (S = diag(1, −1, 1))."""
    y = x.copy()
    for sl in (S.P_B, S.MOM_B, S.P_R, S.MOM_R):
        y[sl] = x[sl] * np.array([1.0, -1.0, 1.0])
    for sl in (S.ANG_B, S.ANG_R):
        y[sl] = x[sl] * np.array([-1.0, 1.0, -1.0])
    for sl in (S.Q_B, S.Q_R):
        y[sl] = x[sl] * np.array([1.0, -1.0, 1.0, -1.0])
    return y


@pytest.mark.parametrize("variant", VARIANTS)
def test_mirror_symmetry_open_loop(params, rng, variant, implementation):
    """Mirrored initial state and mirrored input (τ_b → −S τ_b) ⇒ mirrored trajectory (to
    1e-8, the integration's accuracy at rtol 1e-11). The Python path integrates half as long,
    0.75 s (~0.4 s of its time a case): a slip that breaks the symmetry is O(1) in the
    derivative and far beyond 1e-8 within the first step."""
    m = SpatialModel(params, variant)
    t_end = 0.75 if implementation == "python" else 1.5
    x0 = random_state(m, rng)
    a = rng.normal(size=3) * 3

    def tau(t):
        full = a * np.sin(3 * t + np.arange(3))
        return full[: m.n_inputs] if variant != "imd" else np.array([full[0], full[1]])

    def tau_mirror(t):
        full = np.concatenate([tau(t), np.zeros(3 - m.n_inputs)]) * np.array([-1.0, 1.0, -1.0])
        return full[: m.n_inputs]

    kw = dict(method="DOP853", rtol=1e-11, atol=1e-12, t_eval=np.linspace(0, t_end, 16))
    sol = solve_ivp(bounded(lambda t, x: m.derivative(x, tau(t))), (0, t_end), x0, **kw)
    sol_m = solve_ivp(
        bounded(lambda t, x: m.derivative(x, tau_mirror(t))), (0, t_end), mirror_state(x0), **kw
    )
    assert sol.success and sol_m.success
    for xa, xb in zip(sol.y.T, sol_m.y.T, strict=True):
        assert np.max(np.abs(mirror_state(xa) - xb)) < 1e-8


def test_inertia_parameters_enter(params, rng, implementation):
    """Changing I_b changes the dynamics (guards against an unused field)."""
    m1 = SpatialModel(params, "ball_yaw")
    m2 = SpatialModel(BallbotParams(I_b=(12.0, 12.48, 0.66)), "ball_yaw")
    x = random_state(m1, rng)
    assert not np.allclose(m1.derivative(x, [1, 0, 0]), m2.derivative(x, [1, 0, 0]))


def _bad_calls(m, x):
    """(label, call) pairs of bad input to the public model API."""
    nan_state, zero_q = x.copy(), x.copy()
    nan_state[3] = np.nan
    zero_q[6:10] = 0.0
    return [
        ("project zeros", lambda: m.project(np.zeros(26))),
        ("project NaN", lambda: m.project(nan_state)),
        ("project zero q_b", lambda: m.project(zero_q)),
        ("consistent q_b zeros", lambda: m.consistent_state(q_b=[0, 0, 0, 0])),
        ("consistent q_b short", lambda: m.consistent_state(q_b=[1, 0, 0])),
        ("consistent w_b (3, 1)", lambda: m.consistent_state(w_b=np.zeros((3, 1)))),
        ("complex state", lambda: m.derivative(x.astype(complex) + 1e-3j, np.zeros(3))),
        ("complex torque", lambda: m.derivative(x, np.zeros(3) + 1j)),
        ("torque (3, 1)", lambda: m.derivative(x, np.zeros((3, 1)))),
        ("state (26, 1)", lambda: m.derivative(x.reshape(26, 1), np.zeros(3))),
        ("state text", lambda: m.derivative("abc", np.zeros(3))),
        ("inverse target (3, 1)", lambda: m.inverse_dynamics(x, np.zeros((3, 1)))),
    ]


def test_bad_input_fails_alike_on_both_paths(params):
    """The compiled and the Python path refuse the same inputs with the same error and message
    (once the compiled path raised ModelError where the Python one returned NaN, and a complex
    state lost its imaginary part silently)."""
    outcomes = {}
    for impl in ("compiled", "python"):
        m = SpatialModel(params, "ball_yaw", impl)
        for label, call in _bad_calls(m, m.consistent_state()):
            with pytest.raises((ValueError, ModelError)) as info:
                call()
            outcomes.setdefault(label, []).append((type(info.value), str(info.value)))
    for label, (compiled, python) in outcomes.items():
        assert compiled == python, label
    assert outcomes["project zeros"][0][0] is ModelError
    assert "must be real" in outcomes["complex state"][0][1]
    assert "shape (3,), got (3, 1)" in outcomes["torque (3, 1)"][0][1]


# -- physics checks that stand on their own on either path (issue 23's held-out mutants) ------


def test_consistent_state_holds_the_body_angular_momentum_by_its_definition(
    params, rng, implementation
):
    """L_b = R_b I_b R_bᵀ ω_b (thesis (3.13): momenta in W, I_b in B), for tilted and yawed
    bodies whose inertia is not isotropic (Rᵀ I R would differ). The unconstrained variant
    keeps the given rates (nothing to project away)."""
    m = SpatialModel(params, "unconstrained")
    for _ in range(5):
        q_b = quat.from_rotation_vector(rng.normal(size=3) * 0.6)
        w_b, w_r = rng.normal(size=3), rng.normal(size=3) * 3.0
        x = m.consistent_state(q_b, w_b, w_r)
        R = quat.to_matrix(x[S.Q_B])
        expected = R @ np.diag(params.I_b) @ R.T @ w_b
        assert np.allclose(x[S.ANG_B], expected, rtol=1e-12, atol=1e-12)
        assert np.allclose(x[S.ANG_R], params.I_r * w_r, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_derivative_does_not_depend_on_the_quaternions_norms(
    params, rng, variant, implementation
):
    """The model normalises q_b and q_r inside every evaluation (docs/design.md §3), so a state whose
    quaternions have drifted off unit norm (a long run without resets) has the same dynamics:
    every derivative entry but the quaternions' own equals the normalised state's, and those
    scale with the norm."""
    m = SpatialModel(params, variant)
    x = random_state(m, rng)
    tau = _tau(m, rng)
    drifted = x.copy()
    drifted[S.Q_B] *= 1.01
    drifted[S.Q_R] *= 0.98
    a, b = m.derivative(x, tau), m.derivative(drifted, tau)
    others = np.ones(S.STATE_SIZE, bool)
    others[S.Q_B] = others[S.Q_R] = False
    assert np.allclose(b[others], a[others], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("variant", VARIANTS)
def test_energy_rises_by_the_weight_times_the_height(params, rng, variant, implementation):
    """Raising the whole robot by h (ball and body, the joint kept) adds (m_b + m_r) g h to the
    energy and nothing else: the potential energy of each part with its sign (the ball's too,
    which a grounded run never sees change)."""
    m = SpatialModel(params, variant)
    x = random_state(m, rng)
    for h in (0.05, -0.02, 1.0):
        raised = x.copy()
        raised[S.P_B][2] += h
        raised[S.P_R][2] += h
        gain = m.energy(raised) - m.energy(x)
        assert gain == pytest.approx((params.m_b + params.m_r) * params.g * h, rel=1e-12)
    ball_only = x.copy()
    ball_only[S.P_R][2] += 0.01
    body_only = x.copy()
    body_only[S.P_B][2] += 0.01
    assert m.energy(ball_only) - m.energy(x) == pytest.approx(params.m_r * params.g * 0.01)
    assert m.energy(body_only) - m.energy(x) == pytest.approx(params.m_b * params.g * 0.01)


@pytest.mark.parametrize("variant", ["damped", "ball_yaw", "imd"])
def test_the_damper_dissipates_the_balls_world_horizontal_rate_at_any_attitude(
    params, rng, variant, implementation
):
    """The ball–ground damper is −D_v diag(1, 1, 0) ω_r in W (thesis (3.39), erratum E3): it
    brakes the ball's rolling over the ground, whatever the body does. So without input the
    robot loses energy at exactly D_v (ω_r,x² + ω_r,y²), here for a body tilted 0.3 rad and
    turned up to 180° about the vertical while the ball rolls at ~0.6 m/s. A damper read in the
    body's frame (R_b D R_bᵀ ω_r) or turned with the body (R_b D ω_r) would dissipate
    2–100 % less at these states (checked below); the power balance holds to round-off
    (rel 1e-9, as in test_power_balance)."""
    p = dataclasses.replace(params, D_v=2.0)
    m = SpatialModel(p, variant)
    D = np.diag([1.0, 1.0, 0.0])
    for psi in (0.0, 0.9, np.pi / 2, 2.6, np.pi):
        lean = rng.uniform(0.0, 2.0 * np.pi)
        swing = quat.from_rotation_vector(0.3 * np.array([np.cos(lean), np.sin(lean), 0.0]))
        q_b = quat.product(swing, quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), psi))
        z_b = quat.to_matrix(q_b)[:, 2]
        # the ball rolls toward where the body leans (so that z_b · ω_r is far from 0), with a
        # random part; no ball yaw (constraint 3) and ω_b chosen to meet the IMD's constraint,
        # so that consistent_state keeps these rates
        w_r = 6.0 * z_b * np.array([1.0, 1.0, 0.0]) / np.linalg.norm(z_b[:2])
        w_r[:2] += rng.normal(size=2)
        w_b = rng.normal(size=3) * 0.5
        w_b += (z_b @ (w_r - w_b)) * z_b
        x = m.consistent_state(q_b, w_b, w_r)
        k = m.kinematics(x)
        assert k.w_r == pytest.approx(w_r, abs=1e-12)  # the rates were kept
        dx = m.derivative(x, np.zeros(m.n_inputs))
        dissipated = p.D_v * (k.w_r[0] ** 2 + k.w_r[1] ** 2)
        assert _power(m, x, dx) == pytest.approx(-dissipated, rel=1e-9)
        # the check has teeth: the wrong frames would dissipate measurably less here
        in_body = p.D_v * k.w_r @ k.R_b @ D @ k.R_b.T @ k.w_r
        turned = p.D_v * k.w_r @ k.R_b @ D @ k.w_r
        assert abs(in_body - dissipated) > 0.02 * dissipated
        assert abs(turned - dissipated) > 0.02 * dissipated


def test_the_imd_compensator_acts_as_a_body_z_input_torque(params, rng, implementation):
    """Constraint 4's torque τ_bz acts +R_b e_z on the body and −R_b e_z on the ball (thesis
    (3.49), (3.50)), as a τ_z input would: the IMD's motion under (τ_x, τ_y) is the ball-yaw
    model's under (τ_x, τ_y, τ_bz). A sign slip of τ_bz in either Euler row, or in both (which
    only negates the solved τ_bz), breaks the equality."""
    imd, ball_yaw = SpatialModel(params, "imd"), SpatialModel(params, "ball_yaw")
    for _ in range(5):
        q_b = quat.from_rotation_vector(rng.normal(size=3) * 0.3)
        x = imd.consistent_state(q_b, rng.normal(size=3), rng.normal(size=3))
        tau = rng.normal(size=2) * 20.0
        tau_bz = imd.solve(x, tau).tau_bz
        dx_imd = imd.derivative(x, tau)
        dx_by = ball_yaw.derivative(x, [tau[0], tau[1], tau_bz])
        assert abs(tau_bz) > 1e-3  # the constraint does work here
        np.testing.assert_allclose(dx_imd, dx_by, rtol=1e-11, atol=1e-11)


def test_the_ball_yaw_compensator_answers_a_motor_yaw_torque(params):
    """Upright at rest, a motor torque τ_z turns the body (ω̇_b,z = τ_z / I_b,zz) and pushes the
    ball the other way; the ground's yaw torque τ_rz (thesis (3.42)) holds the ball still, so
    τ_rz = +τ_z. On both paths' solves (the compiled one through _core.solve)."""
    from ballbot.model import fast

    m = SpatialModel(params, "ball_yaw")
    x = m.consistent_state()
    sol = m.solve(x, [0.0, 0.0, 5.0])
    assert sol.tau_rz == pytest.approx(5.0, rel=1e-12)
    assert sol.wdot_b[2] == pytest.approx(5.0 / params.I_b[2], rel=1e-12)
    assert sol.wdot_r == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    if fast.available():
        out = np.empty(29)
        assert fast.compiled.solve(m.spec, x, np.array([0.0, 0.0, 5.0]), False, out) == 0
        assert out[24] == pytest.approx(5.0, rel=1e-12)  # tau_rz, after the 24 of U's base
