"""The planar model (2.19)/(2.21), the 2.5D model, and the 3D → 2D reduction (thesis §3.4)."""

import dataclasses

import numpy as np
import pytest
from conftest import VARIANTS, bounded
from scipy.integrate import solve_ivp

from ballbot.model import SpatialModel
from ballbot.model import quaternion as quat
from ballbot.model.controllers import Gains, PDController
from ballbot.model.planar import Decoupled25DModel, PlanarModel
from ballbot.model.references import LineReference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator

TIGHT = dict(method="DOP853", rtol=1e-11, atol=1e-13)


def test_planar_energy_is_conserved_without_damping(params):
    """(2.19) derives from a Lagrangian; with τ = 0, D_v = 0 energy is conserved. The erratum E1
    term −m_b φ̇ r l cosφ of (2.18) would break this (checked below)."""
    model = PlanarModel(dataclasses.replace(params, D_v=0.0))
    s0 = np.array([0.2, 0.0, 0.5, -3.0])
    sol = solve_ivp(
        lambda t, s: model.derivative(s, 0.0), (0, 1.0), s0, **TIGHT, t_eval=np.linspace(0, 1, 11)
    )
    energy = [model.energy(s) for s in sol.y.T]
    kinetic0 = model.energy(s0) - model.energy(np.array([s0[0], 0.0, 0.0, 0.0]))
    assert kinetic0 > 1.0
    assert np.ptp(energy) / kinetic0 < 1e-8  # as for the 3D model (test_spatial)

    # The (2.18) reading adds −c φ̇ cosφ to row 2's right-hand side: energy drifts at once.
    a, b, c = model.a, model.b, model.c
    p = model.params

    def erroneous(t, s):
        phi, _, dphi, dth = s
        D = np.array([[a, a + c * np.cos(phi)], [c * np.cos(phi), b + c * np.cos(phi)]])
        rhs = [dphi**2 * c * np.sin(phi), p.m_b * p.g * p.l * np.sin(phi) - c * dphi * np.cos(phi)]
        ddth, ddphi = np.linalg.solve(D, rhs)
        return [dphi, dth, ddphi, ddth]

    sol_e = solve_ivp(erroneous, (0, 1.0), s0, **TIGHT, t_eval=np.linspace(0, 1, 11))
    assert np.ptp([model.energy(s) for s in sol_e.y.T]) > 1e-3


def test_planar_inverse_dynamics_round_trip(params):
    model = PlanarModel(params)
    for phi, dphi, dth, want in [(0.1, 0.3, -2.0, 1.5), (-0.4, -1.0, 5.0, -3.0)]:
        tau, ddth = model.inverse_dynamics(phi, dphi, dth, want, axis=1)
        got_ddth, got_ddphi = model.accelerations(phi, dphi, dth, tau, axis=1)
        assert got_ddphi == pytest.approx(want, abs=1e-12)
        assert got_ddth == pytest.approx(ddth, abs=1e-12)


def test_unknown_damping_reading(params):
    with pytest.raises(ValueError, match="unknown damping reading"):
        PlanarModel(params, damping="body")


def _state_in_plane(model, axis, phi, dphi, alpha_dot):
    """3D consistent state tilted by φ about world axis ``axis`` (0: x, 1: y)."""
    n = np.eye(3)[axis]
    return model.consistent_state(
        quat.from_axis_angle(n, phi), dphi * n, alpha_dot * n, (0.3, -0.1)
    )


# Every variant and axis on the compiled path; on the Python one (~2 s a case) the IMD about
# y, the variant with every constraint and the damper (the model's code has no per-axis branch;
# the axes' signs are held on both paths by the mirror test of tests/test_spatial.py).
REDUCTIONS = [("compiled", v, axis) for axis in (0, 1) for v in VARIANTS]
REDUCTIONS += [("python", "imd", 1)]


@pytest.mark.parametrize(
    ("implementation", "variant", "axis"), REDUCTIONS, indirect=["implementation"]
)
def test_3d_model_on_a_line_reduces_to_planar(params, variant, axis, implementation):
    """Thesis §3.4 / Fig 3.3, open loop: a 3D run confined to a sagittal plane equals the planar
    model with the "ground" damping reading (erratum E2) to integration accuracy (≤ 1e-8 rad)."""
    p = dataclasses.replace(params, D_v=1.3)  # a visible damping, so the reading matters
    m3 = SpatialModel(p, variant)
    plane = PlanarModel(p, "ground", include_damping=m3.has_damping)
    n = np.eye(3)[axis]
    phi0, dphi0, alpha0 = 0.08, -0.3, 4.0

    def tau_world(t, phi, dphi):  # a stabilising tilt feedback toward a moving target (N m)
        return 400.0 * (0.15 * np.sin(2.0 * t) - phi) - 60.0 * dphi

    def rhs3(t, x):
        phi = quat.swing_twist(x[6:10])[0][axis]
        dphi = m3.kinematics(x).w_b[axis]
        full = tau_world(t, phi, dphi) * n  # τ_W along n; R_bᵀ n = n for a rotation about n
        return m3.derivative(x, full[: m3.n_inputs])

    def rhs2(t, s, model):  # planar τ = −n · τ_W
        return model.derivative(s, -tau_world(t, s[0], s[2]), axis)

    x0 = _state_in_plane(m3, axis, phi0, dphi0, alpha0)
    ts = np.linspace(0, 3.0, 31)
    sol3 = solve_ivp(bounded(rhs3), (0, 3.0), x0, t_eval=ts, **TIGHT)
    s0 = np.array([phi0, 0.0, dphi0, alpha0 - dphi0])
    sol2 = solve_ivp(rhs2, (0, 3.0), s0, t_eval=ts, args=(plane,), **TIGHT)
    theta3 = np.array([quat.swing_twist(q)[0][axis] for q in sol3.y[6:10].T])
    assert 0.1 < np.ptp(theta3) and np.max(np.abs(theta3)) < 0.5  # it moved, did not fall
    assert np.max(np.abs(theta3 - sol2.y[0])) <= 1e-8
    # the other tilt and the yaw stay zero
    other = np.array([quat.swing_twist(q)[0][1 - axis] for q in sol3.y[6:10].T])
    assert np.max(np.abs(other)) < 1e-12

    # The literal (2.21) reading damps θ̇ and does not reduce (erratum E2 has teeth).
    if m3.has_damping:
        literal = PlanarModel(p, "thesis")
        sol_l = solve_ivp(rhs2, (0, 3.0), s0, t_eval=ts, args=(literal,), **TIGHT)
        assert np.max(np.abs(theta3 - sol_l.y[0])) > 1e-5


def test_closed_loop_line_reduces_to_planar(params):
    """Fig 3.3 scenario: PD on an accelerate-then-stop line, 3D simulator vs planar model."""
    m3 = SpatialModel(params, "ball_yaw")
    gains = Gains(1000.0, 50.0)
    ref = LineReference(np.radians(8.0), 4.0, heading=0.0)  # travel along +x: tilt about +y
    opts = SimulationOptions(rtol=1e-11, atol=1e-13, reset_interval=0.0, sample_rate=20.0)
    traj = StandaloneSimulator(m3, PDController(gains, True), ref, opts).run(6.0)
    assert traj.ok
    plane = PlanarModel(params)

    def planar_rhs(t, s):
        r = ref(t)
        tau_w = gains.kp * (r.theta[1] - s[0]) + gains.kd * (r.theta_dot[1] - s[2])
        return plane.derivative(s, -tau_w, axis=1)

    sol = solve_ivp(planar_rhs, (0, 6.0), np.zeros(4), t_eval=traj.times, **TIGHT)
    assert np.ptp(traj.attitude[:, 1]) > np.radians(5)
    assert np.max(np.abs(traj.attitude[:, 1] - sol.y[0])) <= 1e-8
    # accelerate, then stop: the ball travels along +x and ends with a small fraction of its
    # peak speed (the reference is symmetric in tilt, not in ball speed: ~10 % remains)
    assert traj.p_r[-1, 0] > 0.5
    assert abs(traj.v_r[-1, 0]) < 0.15 * np.abs(traj.v_r[:, 0]).max()


def test_25d_model_torques_match_planar(params):
    model = Decoupled25DModel(params)
    theta, w_b, w_r = np.array([0.1, -0.05]), np.array([0.2, 0.4, 0.0]), np.array([3.0, -1.0, 0.0])
    tau_w = model.world_torque(theta, w_b, w_r, np.array([1.0, -2.0]))
    plane = PlanarModel(params)
    for i in (0, 1):
        tau, _ = plane.inverse_dynamics(theta[i], w_b[i], w_r[i] - w_b[i], [1.0, -2.0][i], axis=i)
        assert tau_w[i] == pytest.approx(-tau)
