"""The LQR and the generic linear feedback (model/controllers.py), motor saturation, pushes, and
the controllers' side-by-side comparison (validation/experiments/controllers.py).

Invariants first: the chart rates, the closed loop's stability and optimality, the nonlinear
closed loop following the linear one to second order, yaw equivariance, the impulse's angular
momentum; then behaviour (tracking, station keeping, saturation) and the comparison's logic.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import random_state, torque_on
from scipy.linalg import expm, solve_continuous_lyapunov

from ballbot.model import SpatialModel
from ballbot.model import controllers as C
from ballbot.model import linear as L
from ballbot.model import quaternion as quat
from ballbot.model import state as S
from ballbot.model.references import CircleReference, UprightReference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator, initial_state
from ballbot.validation.experiments import controllers as CMP

UP = UprightReference()


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_twist_rate_is_the_charts_rate(params, rng, variant):
    """quaternion.twist_rate (closed form, J_l) against the chart's ψ̇ (a central-difference
    Jacobian solve, error ~1e-10), far from upright too."""
    m = SpatialModel(params, variant)
    for _ in range(10):
        x = random_state(m, rng, tilt=0.6)
        k = m.kinematics(x)
        z = L._full(m, L.coordinates(m, x))
        theta_dot = quat.swing_rate(k.q_b, k.w_b)
        assert theta_dot == pytest.approx(z[5:7], abs=1e-8)
        assert quat.twist_rate(k.q_b, k.w_b, theta_dot) == pytest.approx(z[7], abs=1e-8)


@pytest.mark.parametrize("read", ["angles", "rates"])
def test_the_linear_feedback_reads_the_charts_coordinates(params, rng, read, implementation):
    """With N = 0 and K = −(unit rows), the linear feedback's torque in W *is* three of the
    chart's coordinates: τ_W = R_z(ψ) u with u the heading frame's (θ_x, θ_y, ψ) or
    (θ̇_x, θ̇_y, ψ̇), and turning back undoes the heading, so R_b τ_b = (θ_x, θ_y, ψ) or
    (θ̇_x, θ̇_y, ψ̇) of linear.coordinates (the chart by central differences, ~1e-10). So the
    swing–twist angles and their rates (quaternion.swing_twist, swing_rate, twist_rate) are
    checked on each path, far from upright (tilts ~0.6 rad)."""
    m = SpatialModel(params, "ball_yaw")
    cols = ("theta_x", "theta_y", "psi") if read == "angles" else (
        "theta_x_dot", "theta_y_dot", "psi_dot")  # fmt: skip
    K = np.zeros((3, len(L.COORDINATES)))
    for i, name in enumerate(cols):
        K[i, L.COORDINATES.index(name)] = -1.0
    ctrl = C.LinearFeedback(K, actuated_yaw=True)
    for _ in range(8):
        x = random_state(m, rng, tilt=0.6)
        k = m.kinematics(x)
        z = L._full(m, L.coordinates(m, x))
        meas = C.Measurement(0.0, k.q_b, k.w_b, x[S.P_R], k.v_r)
        tau_w = k.R_b @ torque_on(implementation, ctrl, UprightReference(), meas)
        assert tau_w == pytest.approx([z[L.COORDINATES.index(c)] for c in cols], abs=1e-8)


def _design(params, variant, keep_station):
    m = SpatialModel(params, variant)
    ctrl = C.make_controller("lqr", m, keep_station=keep_station)
    A, B = C._full_coordinates(m.linearize())
    idx = [L.COORDINATES.index(c) for c in ctrl.design["coordinates"]]
    n_u = len(ctrl.design["inputs"])
    return ctrl, A[np.ix_(idx, idx)], B[np.ix_(idx, range(n_u))], idx, n_u


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
@pytest.mark.parametrize("keep_station", (True, False))
def test_the_lqr_is_stable_optimal_and_keeps_the_planes_apart(params, rng, variant, keep_station):
    """Hurwitz closed loop; K minimizes the cost: J(K) = tr P_K (P_K from the closed loop's
    Lyapunov equation, an independent route from the Riccati solve) grows under every random
    perturbation of K; and, the robot being symmetric about its sagittal planes, K couples
    neither plane's tilt into the other plane's torque."""
    ctrl, Ad, Bd, idx, n_u = _design(params, variant, keep_station)
    Q = np.diag(ctrl.design["Q_diag"])
    R = np.diag(ctrl.design["R_diag"])
    K = ctrl.K[np.ix_(range(n_u), idx)]
    if not keep_station:  # the velocity columns hold the damping's cancellation, not feedback
        assert set(idx).isdisjoint({L.COORDINATES.index(c) for c in ("v_x", "v_y")})

    def cost(K):
        Acl = Ad - Bd @ K
        if np.max(np.linalg.eigvals(Acl).real) >= 0:
            return math.inf
        return float(np.trace(solve_continuous_lyapunov(Acl.T, -(Q + K.T @ R @ K))))

    assert np.max(np.linalg.eigvals(Ad - Bd @ K).real) < -0.2
    j0 = cost(K)
    for _ in range(20):
        d = rng.normal(size=K.shape)
        assert cost(K + 1e-3 * np.abs(K).max() * d / np.abs(d).max()) > j0
    tx, ty = L.COORDINATES.index("theta_x"), L.COORDINATES.index("theta_y")
    assert abs(ctrl.K[0, ty]) < 1e-9 * abs(ctrl.K[0, tx])
    assert abs(ctrl.K[1, tx]) < 1e-9 * abs(ctrl.K[1, ty])
    # the planes differ only by I_b,xx vs I_b,yy (0.9 %)
    assert ctrl.K[0, tx] == pytest.approx(ctrl.K[1, ty], rel=0.01)


def _linear_error(params, variant, tilt_deg, duration=4.0, rtol=1e-10):
    m = SpatialModel(params, variant)
    ctrl = C.make_controller("lqr", m, keep_station=True)
    A, B = C._full_coordinates(m.linearize())
    x0 = initial_state(m, (math.radians(tilt_deg), 0.0))
    z0 = L._full(m, L.coordinates(m, x0))
    opts = SimulationOptions(rtol=rtol, atol=1e-2 * rtol, sample_rate=25.0)
    tr = StandaloneSimulator(m, ctrl, UP, opts).run(duration, x0)
    assert tr.ok and tr.metadata["implementation"] == ("compiled" if m.compiled else "python")
    pick = [L.COORDINATES.index(c) for c in ("theta_x", "v_y")]
    z = np.column_stack([tr.attitude[:, 0], tr.v_r[:, 1]])
    z_lin = np.array([(expm((A - B @ ctrl.K) * t) @ z0)[pick] for t in tr.times])
    return float(np.max(np.abs(z - z_lin) / np.abs(z).max(axis=0)))


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_the_nonlinear_closed_loop_follows_the_linear_one_to_second_order(
    params, variant, implementation
):
    """From a 1° tilt the full model under the LQR follows exp((A − BK) t) z0 to ~5e-4
    (relative); the gap is the model's nonlinearity, O(θ²): doubling the tilt quadruples it.
    A wrong chart, frame or sign in the feedback breaks both. The Python loop runs 0.3 s at
    rtol 1e-8 (4 s at 1e-10 cost it ~8 s): the largest gap, 3.3e-4, is at 0.08 s, and an
    integration error of ~1e-8 moves the ratio by 1e-5."""
    kw = {"duration": 0.3, "rtol": 1e-8} if implementation == "python" else {}
    e1 = _linear_error(params, variant, 1.0, **kw)
    e2 = _linear_error(params, variant, 2.0, **kw)
    assert e1 < 1e-3
    assert 3.5 < e2 / e1 < 4.5


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_the_linear_feedback_is_yaw_equivariant(params, rng, variant):
    """The model is invariant under rotations about the vertical, and so is the feedback: the
    whole scene (state, station, reference) turned by α gives the same τ_b in B."""
    m = SpatialModel(params, variant, "python")
    ctrl = C.make_controller("lqr", m, keep_station=True)
    ctrl.station = np.array([0.3, -0.7])
    base_ref = CircleReference(math.radians(6.0), 4.0, 0.0)
    for _ in range(10):
        x = random_state(m, rng)
        k = m.kinematics(x)
        t = float(rng.uniform(0, 10))
        meas = C.Measurement(t, k.q_b, k.w_b, x[S.P_R].copy(), k.v_r)
        tau = ctrl.torque(meas, base_ref(t))
        a = float(rng.uniform(-3, 3))
        q_a = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), a)
        Rz = quat.to_matrix(q_a)
        turned = C.Measurement(t, quat.product(q_a, k.q_b), Rz @ k.w_b, Rz @ meas.p_r, Rz @ k.v_r)
        r = base_ref(t)
        r2 = type(r)(Rz[:2, :2] @ r.theta, Rz[:2, :2] @ r.theta_dot, Rz[:2, :2] @ r.theta_ddot,
                     r.psi + a)  # fmt: skip
        station = ctrl.station.copy()
        ctrl.station = Rz[:2, :2] @ station
        assert ctrl.torque(turned, r2) == pytest.approx(tau, rel=1e-9, abs=1e-9)
        ctrl.station = station


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_a_push_changes_the_angular_momentum_about_the_contact_by_its_moment(
    params, variant, implementation
):
    """initial_state's impulse J at the body's COM: the constraints answer with impulses at the
    contact point (ground) or between the bodies (joint, IMD) or about the vertical (ball
    yaw), so about the contact point the horizontal angular momentum changes by (p_b − c) × J
    alone; the blow also leaves the constraints satisfied."""
    m = SpatialModel(params, variant)
    J = np.array([40.0, -25.0, 0.0])

    def about_contact(x):
        c = x[S.P_R] - np.array([0.0, 0.0, params.r])
        return (x[S.ANG_B] + x[S.ANG_R] + np.cross(x[S.P_B] - c, x[S.MOM_B])
                + np.cross(x[S.P_R] - c, x[S.MOM_R]))  # fmt: skip

    x0 = initial_state(m, (0.05, -0.02))
    x1 = initial_state(m, (0.05, -0.02), J[:2])
    c = x0[S.P_R] - np.array([0.0, 0.0, params.r])
    expected = np.cross(x0[S.P_B] - c, J)
    assert (about_contact(x1) - about_contact(x0))[:2] == pytest.approx(expected[:2], rel=1e-9)
    assert m.residuals(x1).max() < 1e-12


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_lqr_tracks_the_circle_and_the_imd_yaw_runs_free(params, variant):
    """With the linear model's inverse as feed-forward the LQR tracks the thesis's circle far
    closer than the thesis's controllers (measured 5e-4° / 1.2e-3° against PD 0.34° / 0.30°
    and 3D ID 0.10° / 0.63° at A = 5°). The IMD's body yaws freely on the circle (ψ, ψ̇ have
    no input and are not weighted); the heading frame keeps the tracking unaffected."""
    m = SpatialModel(params, variant)
    ref = CircleReference(math.radians(5.0), 5.0, 10.0)
    lqr = C.make_controller("lqr", m, keep_station=False)
    tr = StandaloneSimulator(m, lqr, ref).run(30.0)
    err = np.degrees(np.linalg.norm(tr.attitude_error[tr.times > 20.0], axis=1))
    assert tr.status == "ok" and np.sqrt(np.mean(err**2)) < 0.005
    pd = StandaloneSimulator(m, C.make_controller("pd", m), ref).run(30.0)
    err_pd = np.degrees(np.linalg.norm(pd.attitude_error[pd.times > 20.0], axis=1))
    assert np.sqrt(np.mean(err_pd**2)) > 50 * np.sqrt(np.mean(err**2))
    yaw_rate = np.abs(tr.yaw_rate[tr.times > 20.0]).mean()
    if variant == "imd":
        assert yaw_rate > 0.3
    else:
        assert yaw_rate < 1e-4  # held by the yaw feedback


def test_lqr_keeps_station_after_a_push_and_saturates(params):
    """A 100 N s push: the station-keeping LQR returns the ball to the origin; with a 50 N m
    limit every torque sample is within it, and the limit is reached."""
    m = SpatialModel(params, "ball_yaw")
    lqr = C.make_controller("lqr", m, keep_station=True, torque_limit=50.0)
    tr = StandaloneSimulator(m, lqr, UP).run(10.0, initial_state(m, impulse=(100.0, 0.0)))
    assert tr.status == "ok"
    assert np.linalg.norm(tr.p_r[-1, :2]) < 0.01
    assert np.abs(tr.tau_b).max() == pytest.approx(50.0, abs=1e-12)
    free = C.make_controller("lqr", m, keep_station=True)
    tr2 = StandaloneSimulator(m, free, UP).run(2.0, initial_state(m, impulse=(100.0, 0.0)))
    assert np.abs(tr2.tau_b).max() > 60.0  # unsaturated it asks for more


def test_gain_and_weight_errors_name_the_problem(params):
    m = SpatialModel(params, "imd")
    with pytest.raises(ValueError, match="psi is not weighted"):
        C.lqr(m, q={"psi": 1.0}, keep_station=True)
    with pytest.raises(ValueError, match="R weight tau_x must be > 0"):
        C.lqr(m, r={"tau_x": 0.0}, keep_station=True)
    with pytest.raises(ValueError, match="the LQR needs keep_station"):
        C.make_controller("lqr", m)  # the two designs answer different references
    with pytest.raises(ValueError, match="K must be finite"):
        C.LinearFeedback(np.full((3, 10), np.nan), True)
    with pytest.raises(ValueError, match="torque limit must be a number > 0"):
        C.make_controller("pd", m, torque_limit=-1.0)
    with pytest.raises(ValueError, match="no feed-forward"):
        C.make_controller("lqr", m, feedforward=True, keep_station=False)


# -- the comparison's logic ---------------------------------------------------------------------


def _fake_runner(thresholds):
    """run_all stand-in: a run recovers iff its value is at most the chain's threshold."""

    def run_all(scenarios, cache, label="", **kw):
        out = {}
        for s in scenarios:
            value = s.push_ns if s.reference == "upright" and s.push_ns else s.initial_tilt_deg
            key = ("push" if s.push_ns else "tilt", s.engine)
            ok = value <= thresholds[key]
            out[s.name] = {"status": "ok" if ok else "fell", "final_tilt_deg": 0.1 if ok else 60}
        return out

    return run_all


def test_bisection_brackets_the_threshold_and_marks_the_top(monkeypatch):
    thresholds = {("push", "standalone"): 123.4, ("push", "mujoco"): 2000.0,
                  ("tilt", "standalone"): 17.3, ("tilt", "mujoco"): 17.9}  # fmt: skip
    monkeypatch.setattr(CMP, "run_all", _fake_runner(thresholds))
    chains = [CMP.Chain(q, "ball_yaw", "pd", e, CMP.PUSH_MAX_NS if q == "push" else 59.0)
              for q in ("push", "tilt") for e in ("standalone", "mujoco")]  # fmt: skip
    CMP.bisect(chains, 10, cache=None)
    by = {(c.quantity, c.engine): c for c in chains}
    for key, c in by.items():
        if c.censored:
            assert thresholds[key] >= c.top and c.lo == c.top and len(c.runs) == 1
        else:
            assert c.lo <= thresholds[key] < c.hi
            assert c.hi - c.lo == pytest.approx(c.top / 2**10)
    assert by[("push", "mujoco")].censored and not by[("push", "standalone")].censored


def test_a_gap_between_the_engines_fails_stage_7():
    """A row is checked on what it shows: thresholds 0.5 % apart pass, 10 % apart fail, and one
    engine recovering at the top of the range while the other does not fails."""

    def row(a, b, top_b=False, torque=(6.0, 6.01)):
        def eng(t, at_least, tq):
            d = {"threshold": t, "bracket": [t, t], "at_least": at_least, "runs": []}
            return {"push_ns": d, "tilt_deg": dict(d), "peak_torque_nm": tq}

        return {"variant": "imd", "controller": "lqr",
                "engines": {"standalone": eng(a, False, torque[0]),
                            "mujoco": eng(b, top_b, torque[1])}}  # fmt: skip

    def verdicts(r):
        return {c.subject.quantity: c.passed for c in CMP._checks(r, 9)}

    assert all(verdicts(row(40.0, 40.2)).values())
    assert verdicts(row(40.0, 44.0)) == {"push": True, "tilt": False, "peak_torque": True}
    assert not verdicts(row(40.0, 40.0, top_b=True))["tilt"]
    assert not verdicts(row(40.0, 40.0, torque=(6.0, 6.2)))["peak_torque"]
    # a bisection too coarse to tell the threshold from none fails instead of passing
    coarse = {c.subject.quantity: c.passed for c in CMP._checks(row(10.0, 10.0), 3)}
    assert not coarse["push"] and not coarse["tilt"]


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_lqr_tracks_the_line_on_both_engines_alike(params, variant):
    """The thesis's line (Fig 3.3: lean 8°, then stop): the tracking LQR follows the tilt (error
    measured 6.8e-4 of A), and the twin's tilt stays within the contact's softness of the
    model's over the whole manoeuvre (7.0e-5 of A; the ball 9 µm apart after 1.5 m).
    Tolerances: ~10× those."""
    from ballbot.mjcf import MuJoCoOptions, MuJoCoSimulator
    from ballbot.model.references import LineReference

    m = SpatialModel(params, variant)
    ref = LineReference(math.radians(8.0), 4.0)
    lqr = C.make_controller("lqr", m, keep_station=False)
    a = StandaloneSimulator(m, lqr, ref, SimulationOptions(sample_rate=50.0)).run(6.0)
    b = MuJoCoSimulator(params, variant, lqr, ref, MuJoCoOptions(sample_rate=50.0)).run(6.0)
    assert a.status == b.status == "ok"
    amplitude = math.radians(8.0)
    assert np.abs(a.attitude_error).max() < 0.01 * amplitude
    assert np.abs(b.attitude - a.attitude).max() < 1e-3 * amplitude
    assert np.linalg.norm(b.p_r[-1] - a.p_r[-1]) < 1e-4  # m
