"""Controllers of thesis §4.1 and the thesis's qualitative results of §4.3 (Figs 4.4–4.11).

The thesis's long closed loops run on the default path; the laws of the closed loops at the
end (exact inverse dynamics, the yaw loop, the feed-forward, the measurement) take the
``implementation`` fixture (tests/conftest.py) and run on the compiled and the Python path.

Where this project's numbers differ from the thesis, the tests assert what is measured here and
say why (the project rule: do not tune results into agreement)."""

import functools

import numpy as np
import pytest
from conftest import random_state

from ballbot.model import BallbotParams, SpatialModel, simulation
from ballbot.model import quaternion as quat
from ballbot.model import state as S
from ballbot.model.analysis import steady_metrics
from ballbot.model.controllers import (
    Gains,
    ID25Controller,
    Measurement,
    ball_rate_from_velocity,
    make_controller,
)
from ballbot.model.references import (
    CircleReference,
    LineReference,
    ReferenceSample,
    UprightReference,
)
from ballbot.model.simulation import (
    SimulationOptions,
    StandaloneSimulator,
    initial_state,
    simulate,
)

A10 = np.radians(10.0)


@functools.cache
def circle_run(variant, controller, kp, kd, feedforward=False, duration=30.0):
    """A = 10°, T = 5 s, t_setup = 10 s; steady window = the last 2 periods (20–30 s)."""
    p = BallbotParams.thesis()
    m = SpatialModel(p, variant)
    c = make_controller(controller, m, Gains(kp, kd, 100.0, 50.0), feedforward=feedforward)
    traj = simulate(m, c, CircleReference(A10, 5.0, 10.0), duration)
    assert traj.ok, traj.metadata["reason"]
    return steady_metrics(traj, 5.0, 10.0, settle=10.0)


def test_pd_error_shrinks_with_gain_but_does_not_vanish():
    """Figs 4.4–4.5 (ball_yaw) and 4.6 (IMD): measured 1.44°, 0.68°, 0.22° (ball_yaw) and
    2.41°, 1.16° (IMD) rms; the error falls roughly as 1/Kp and never reaches zero."""
    by = [
        circle_run("ball_yaw", "pd", kp, kd).attitude_error_rms_deg
        for kp, kd in ((500, 25), (1000, 50), (3000, 60))
    ]
    assert by[0] > by[1] > by[2] > 0.1
    imd = [
        circle_run("imd", "pd", kp, kd).attitude_error_rms_deg for kp, kd in ((300, 15), (1000, 50))
    ]
    assert imd[0] > imd[1] > 0.5


def test_3d_inverse_dynamics_beats_pd_at_the_same_gains():
    """Fig 4.10: 3D ID on ball_yaw tracks far better than pure PD at the same (Kp, Kd)."""
    pd = circle_run("ball_yaw", "pd", 1000, 200).attitude_error_rms_deg
    id3d = circle_run("ball_yaw", "id3d", 1000, 200).attitude_error_rms_deg
    assert id3d < 0.4 * pd  # measured 0.19° vs 0.65°


def test_3d_inverse_dynamics_error_is_the_pd_lag_not_zero():
    """The thesis reports the 3D-ID error on ball_yaw "converges to zero"; here it settles at
    ≈ 0.19° and does not. With L̇_b = τ* the body obeys I θ̈ ≈ Kp e + Kd ė, so without
    feed-forward a circle of frequency ω is tracked with the error amplitude
    A ω² / |Kp/I − ω² + j ω Kd/I| = 0.1965° (I = I_b,xx = 12.59). Measured agrees within 5 %;
    with the optional feed-forward the error drops more than tenfold."""
    w = 2 * np.pi / 5.0
    I = 12.59
    predicted = np.degrees(A10) * w**2 / abs(1000 / I - w**2 + 1j * w * 200 / I)
    measured = circle_run("ball_yaw", "id3d", 1000, 200).attitude_error_rms_deg
    assert measured == pytest.approx(predicted, rel=0.05)
    with_ff = circle_run("ball_yaw", "id3d", 1000, 200, feedforward=True).attitude_error_rms_deg
    assert with_ff < 0.1 * measured


def test_imd_body_yaws_steadily_ball_yaw_body_does_not():
    """Thesis §4.3.4: on a circle the IMD body yaws (no yaw actuation; constraint 4 ties its
    yaw to the ball's rolling) while the ball-yaw body under yaw control keeps its heading."""
    imd = circle_run("imd", "id3d", 1000, 200).yaw_rate_radps
    by = circle_run("ball_yaw", "id3d", 1000, 200).yaw_rate_radps
    assert abs(imd) > 1.0  # measured −2.38 rad/s
    assert abs(by) < 1e-6  # measured ~1e-9 rad/s
    # the IMD's steady yaw rate is z_b · ω_r ≈ (v / r) sin(tilt) for a body leaning toward the
    # circle's centre; |ψ̇| lies between the values for the actual and the reference tilt
    v = circle_run("imd", "id3d", 1000, 200).speed_mps
    assert 0.5 * v / 0.106 * np.sin(A10) < abs(imd) < 1.5 * v / 0.106 * np.sin(A10)


def test_id25_is_exact_within_a_sagittal_plane(params):
    """On a planar state the 2.5D inverse dynamics is the exact inverse of the 3D model (the 3D
    model reduces to the planar one, thesis §3.4): the body's tilt acceleration equals v."""
    m = SpatialModel(params, "ball_yaw")
    x = m.consistent_state(quat.from_axis_angle([0, 1, 0], 0.1), (0, 0.3, 0), (0, 4.0, 0))
    k = m.kinematics(x)
    ctrl = ID25Controller(Gains(80.0, 16.0), params, actuated_yaw=True)
    ref = ReferenceSample(np.array([0.0, 0.25]), np.zeros(2), np.zeros(2))
    meas = Measurement(0.0, k.q_b, k.w_b, x[13:16], k.v_r)
    tau = ctrl.torque(meas, ref)
    e, e_dot = 0.25 - 0.1, -0.3
    wdot = m.solve(x, tau).wdot_b
    assert wdot[1] == pytest.approx(80.0 * e + 16.0 * e_dot, rel=1e-10)
    assert abs(wdot[0]) < 1e-10


@pytest.mark.parametrize("name", ["pd", "id25", "id3d"])
@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_controllers_need_only_measurements(params, name, variant):
    m = SpatialModel(params, variant)
    c = make_controller(name, m)
    q = quat.from_rotation_vector([0.05, -0.02, 0.3])
    meas = Measurement(
        1.0, q, np.array([0.1, 0.0, 0.2]), np.array([1.0, 2.0, 0.106]), np.array([0.5, -0.2, 0.0])
    )
    tau = c.torque(meas, CircleReference(A10, 5.0, 10.0)(1.0))
    assert tau.shape == (3,) and np.all(np.isfinite(tau))
    if variant == "imd":
        assert tau[2] == 0.0


def test_make_controller_rejects_unknown_names(params):
    with pytest.raises(ValueError, match="unknown controller 'mpc'"):
        make_controller("mpc", SpatialModel(params, "ball_yaw"))
    with pytest.raises(ValueError, match="gain kp"):
        Gains(-1.0, 1.0)


def test_imd_tracking_error_comes_from_the_world_frame_tilt_rate():
    """The thesis finds the IMD under 3D ID far worse than ball_yaw (Fig 4.11; here 4.7° vs
    0.19°). The cause measured here: the D term uses ω_b,xy as the tilt rate (docs/design.md §4), and
    the yawing IMD body (ψ̇ ≈ −2.4 rad/s) adds ψ̇ (z_x, z_y) ≈ 0.4 rad/s to it. With the exact
    swing-angle rate the IMD tracks as well as ball_yaw."""
    world = circle_run("imd", "id3d", 1000, 200).attitude_error_rms_deg
    p = BallbotParams.thesis()
    m = SpatialModel(p, "imd")
    c = make_controller("id3d", m, Gains(1000, 200), tilt_rate="swing")
    swing = steady_metrics(simulate(m, c, CircleReference(A10, 5.0, 10.0), 30.0), 5.0, 10.0, 10.0)
    assert world > 3.0  # measured 4.71°
    assert swing.attitude_error_rms_deg < 0.3  # measured 0.17°


@pytest.mark.parametrize("name", ["pd", "id25", "id3d"])
def test_make_controller_names_a_missing_plant_model(name):
    with pytest.raises(TypeError, match="plant_model must be the plant's SpatialModel"):
        make_controller(name, None)


def test_the_body_torque_is_the_world_command_at_any_yaw(params):
    """τ_b = R_bᵀ τ_W: mapped back to W, the PD's body torque is its world-frame command
    kp e + kd ė, whatever the body's yaw (a transposed mapping agrees only at ψ = 0, so a
    yaw-regulated run near ψ = 0 cannot tell)."""
    rng = np.random.default_rng(7)
    c = make_controller("pd", SpatialModel(params, "ball_yaw"), Gains(300.0, 40.0))
    ref = ReferenceSample(np.array([0.02, -0.01]), np.array([0.1, 0.05]), np.zeros(2), 0.0)
    for psi in (0.0, 0.8, 2.0, -2.6):
        swing = quat.from_rotation_vector(np.r_[rng.normal(size=2) * 0.05, 0.0])
        q_b = quat.product(swing, quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), psi))
        meas = Measurement(0.0, q_b, rng.normal(size=3) * 0.3, np.zeros(3), np.zeros(3))
        _, e, e_dot, _ = c.errors(meas, ref)
        tau_w = quat.to_matrix(q_b) @ c.torque(meas, ref)
        assert tau_w[:2] == pytest.approx(300.0 * e + 40.0 * e_dot, abs=1e-9), psi


# -- physics of the closed loops on either path (issue 23): each runs compiled and Python -----


def _rolling(m, speed, heading):
    """Upright and not turning, carried along by the ball rolling at ``speed`` (m/s) toward
    ``heading`` (rad from world x): ω_r = (−v_y, v_x, 0) / r (rolling, (3.32))."""
    v = speed * np.array([np.cos(heading), np.sin(heading), 0.0])
    return m.consistent_state(w_r=np.array([-v[1], v[0], 0.0]) / m.params.r)


@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_the_measured_state_of_a_rolling_robot_is_its_state(params, rng, variant, implementation):
    """What a model-based controller infers from a measurement (docs/design.md §4): the
    ball's rate from the odometry by rolling (3.32), ω_r = (−v_y, v_x, 0) / r, and from it the
    whole consistent state. For tilted, turning robots rolling at 0.4–2.8 m/s (ω_r up to
    26 rad/s, where ω_r = v r instead of v / r would be off by a factor 1/r² ≈ 89) the inferred
    state is the robot's own, to round-off (abs 1e-10: 1e-12 of the momenta's ~100 N s)."""
    m = SpatialModel(params, variant)
    for _ in range(5):
        x = random_state(m, rng, tilt=0.3, roll=15.0)
        k = m.kinematics(x)
        assert np.linalg.norm(k.v_r) > 0.3  # a robot that rolls
        assert ball_rate_from_velocity(k.v_r, params.r) == pytest.approx(k.w_r, abs=1e-12)
        inferred = m.state_from_measurement(k.q_b, k.w_b, x[S.P_R], k.v_r, x[S.Q_R])
        assert inferred == pytest.approx(x, abs=1e-10)


@pytest.mark.parametrize("name", ["id25", "id3d"])
def test_inverse_dynamics_keeps_a_rolling_body_upright_against_the_damping(
    params, name, implementation
):
    """Upright, rolling at 1.5 m/s along a diagonal and asked to stay upright. The ball–ground
    damper brakes the ball, and left to itself would tip the body (below: ω̇_b,xy ≈ 3 rad/s²
    at once). An inverse-dynamics controller that infers the ball's rate from the odometry
    (ω_r = (−v_y, v_x, 0) / r) cancels that exactly: it imposes L̇_b = τ* = 0, so the body
    never tilts (measured 1e-17 rad; bound 1e-10, far below the 5.7e-3 rad a PD leans).
    Meanwhile the angular momentum about the contact point, J v / r with
    J = I_r + m_r r² + m_b r (r + l) for the upright robot, changes only by the damper's torque
    −D_v v / r: the speed decays as exp(−D_v t / J) (measured to 4e-16; bound rel 1e-9)."""
    m = SpatialModel(params, "ball_yaw")
    x0 = _rolling(m, 1.5, 0.6)
    assert np.linalg.norm(m.solve(x0, np.zeros(3)).wdot_b[:2]) > 1.0  # the damper tips it
    opts = SimulationOptions(rtol=1e-8, atol=1e-10, sample_rate=10.0)
    traj = StandaloneSimulator(m, make_controller(name, m), UprightReference(), opts).run(1.0, x0)
    assert traj.ok and traj.metadata["implementation"] == implementation
    assert np.abs(traj.attitude).max() < 1e-10
    p = params
    J = p.I_r + p.m_r * p.r**2 + p.m_b * p.r * (p.r + p.l)
    speed = np.linalg.norm(traj.v_r[:, :2], axis=1)
    assert speed == pytest.approx(1.5 * np.exp(-p.D_v * traj.times / J), rel=1e-9)
    assert speed[-1] < 0.95 * speed[0]  # the damper did brake


# id25 only at ψ = 0: the 2.5D model takes the body's axes to be the world's
@pytest.mark.parametrize(
    ("name", "psi"), [("id25", 0.0), ("id3d", 0.0), ("id3d", 0.7), ("lqr", 0.0), ("lqr", 0.7)]
)
def test_feedforward_gives_the_references_acceleration_in_both_axes(params, name, psi):
    """At upright rest on the reference (θ = θ_ref = 0, θ̇ = θ̇_ref = 0), whatever the heading,
    a reference that starts to lean in both axes at once asks only for its acceleration
    θ̈_ref: the feedback terms vanish and the feed-forward alone must give the body
    ω̇_b,xy = θ̈_ref in x and y. Exactly (rel 1e-9, round-off) for the inverse dynamics (at rest
    the 3D model is linear in τ and the sagittal planes decouple: id25 is exact there, but only
    for a body whose axes are the world's, ψ = 0); to the linearization's accuracy (rel 1e-7,
    its entries are good to ~1e-9) for the tracking LQR, which turns the request into its
    heading frame."""
    m = SpatialModel(params, "ball_yaw")
    q_b = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), psi)
    x = m.consistent_state(q_b=q_b)
    if name == "lqr":
        ctrl = make_controller("lqr", m, keep_station=False)
    else:
        ctrl = make_controller(name, m, feedforward=True)
    meas = Measurement(0.0, q_b, np.zeros(3), x[S.P_R], np.zeros(3))
    wanted = np.array([1.3, -2.1])  # rad/s²
    ref = ReferenceSample(np.zeros(2), np.zeros(2), wanted, psi)
    wdot = m.solve(x, ctrl.torque(meas, ref)).wdot_b
    rel = 1e-7 if name == "lqr" else 1e-9
    assert wdot[:2] == pytest.approx(wanted, rel=rel)
    assert abs(wdot[2]) < rel * np.abs(wanted).max()


@pytest.mark.parametrize("name", ["id25", "id3d"])
def test_feedforward_follows_a_lean_that_starts_from_rest_in_both_axes(
    params, name, implementation
):
    """The thesis's line (Fig 3.3) toward 35° off world x, 5° over 2 s, starts at rest and
    upright: for its first 0.6 s the reference's acceleration, in both axes, is all there is
    to follow. With the feed-forward the inverse dynamics track it in x and in y with a
    measured worst error per axis of 1.5e-4 and 7e-5 (id3d; exact up to the swing angles'
    curvature) and 1.0e-2 and 4.8e-3 (id25, whose sagittal planes are decoupled only to first
    order) of the feedback-only error (which lags by up to 0.65°); bound 5e-2 per axis, far
    below the 1 of an axis left without feed-forward."""
    m = SpatialModel(params, "ball_yaw")
    ref = LineReference(np.radians(5.0), 2.0, heading=0.6)
    opts = SimulationOptions(sample_rate=100.0)
    worst = {}
    for ff in (False, True):
        ctrl = make_controller(name, m, feedforward=ff)
        traj = StandaloneSimulator(m, ctrl, ref, opts).run(0.6)
        assert traj.ok and traj.metadata["implementation"] == implementation
        worst[ff] = np.abs(traj.attitude_error).max(axis=0)
    assert np.all(worst[False] > np.radians(0.2))  # both axes lag without it
    assert np.all(worst[True] < 5e-2 * worst[False])


# both controllers compiled; on the Python path the PD (id3d's yaw command is the same
# yaw_torque, imposed through the inverse dynamics that tests/test_spatial.py holds)
@pytest.mark.parametrize(
    ("implementation", "name"),
    [("compiled", "pd"), ("compiled", "id3d"), ("python", "pd")],
    indirect=["implementation"],
)
def test_the_yaw_loop_of_an_upright_body_is_the_pd_law(params, name, implementation, monkeypatch):
    """Upright, 0.6 rad off the reference heading and turning at 1 rad/s: the motor's reaction
    on the ball is taken by the ground (constraint 3), no tilt is asked for, so the body's yaw
    obeys I_b,zz ψ̈ = kp_yaw (ψ_ref − ψ) − kd_yaw ψ̇ exactly: ψ(t) is the sum of its two
    exponentials (poles −73.7 and −2.06 1/s), to the integrator's accuracy (measured 2e-10 rad
    at rtol 1e-8; bound 1e-8), and the body stays upright. The run needs ~310 evaluations a
    simulated second; an unstable yaw loop is cut off at 5000 (not the simulator's 1e5, which
    costs the Python path ~100 s of a blow-up)."""
    monkeypatch.setattr(simulation, "MAX_NFEV_PER_S", 5000.0)
    m = SpatialModel(params, "ball_yaw")
    x0 = m.consistent_state(q_b=quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), 0.6),
                            w_b=(0.0, 0.0, 1.0))  # fmt: skip
    ctrl = make_controller(name, m)
    opts = SimulationOptions(rtol=1e-8, atol=1e-10, sample_rate=20.0)
    traj = StandaloneSimulator(m, ctrl, UprightReference(), opts).run(2.0, x0)
    assert traj.ok and traj.metadata["implementation"] == implementation
    g = ctrl.gains
    poles = np.roots([params.I_b[2], g.kd_yaw, g.kp_yaw])
    a, b = np.linalg.solve(np.array([[1.0, 1.0], poles]), [0.6, 1.0])
    expected = a * np.exp(poles[0] * traj.times) + b * np.exp(poles[1] * traj.times)
    assert traj.yaw == pytest.approx(expected, abs=1e-8)
    assert abs(traj.yaw[-1]) < 0.02  # it did turn back
    assert np.abs(traj.attitude).max() < 1e-12


@pytest.mark.parametrize("axis", [0, 1])
def test_3d_inverse_dynamics_makes_a_sagittal_tilt_the_pd_law(params, axis, implementation):
    """Tilted 2° about world x or y at rest and asked to stand up: 3D inverse dynamics imposes
    L̇_b = τ* = −Kp θ − Kd θ̇, and for a rotation about a principal axis L_b = I θ̇ (I = I_b,xx or
    I_b,yy), so the tilt obeys I θ̈ + Kd θ̇ + Kp θ = 0 exactly: the damped oscillation with
    poles (−Kd ± √(Kd² − 4 I Kp)) / 2I (measured within 1.5e-8 of the tilt at rtol 1e-7; bound
    1e-7), the other tilt staying 0. The PD from the same tilt stands up too, with no such law
    (its torque also drives the ball): after 1.5 s its tilt is below 2 % of the start
    (measured 0.14 %)."""
    m = SpatialModel(params, "ball_yaw")
    tilt = np.zeros(2)
    tilt[axis] = np.radians(2.0)
    x0 = initial_state(m, tilt)
    opts = SimulationOptions(rtol=1e-7, atol=1e-9, sample_rate=20.0)
    ctrl = make_controller("id3d", m)
    traj = StandaloneSimulator(m, ctrl, UprightReference(), opts).run(1.5, x0)
    assert traj.ok and traj.metadata["implementation"] == implementation
    g = ctrl.gains
    poles = np.roots([params.I_b[axis], g.kd, g.kp])
    a, b = np.linalg.solve(np.array([[1.0, 1.0], poles]), [tilt[axis], 0.0])
    expected = (a * np.exp(poles[0] * traj.times) + b * np.exp(poles[1] * traj.times)).real
    assert traj.attitude[:, axis] == pytest.approx(expected, abs=1e-7 * tilt[axis])
    assert np.abs(traj.attitude[:, 1 - axis]).max() < 1e-12
    pd = StandaloneSimulator(m, make_controller("pd", m), UprightReference()).run(1.5, x0)
    assert pd.ok and np.abs(pd.attitude[-1]).max() < 0.02 * tilt[axis]
