"""The simulation environment of thesis §3.3: residuals, resets, failure handling, records."""

import numpy as np
import pytest
from scipy.integrate import simpson, trapezoid

from ballbot.model import ModelError, SpatialModel
from ballbot.model import quaternion as quat
from ballbot.model.controllers import Gains, ID3DController, PDController
from ballbot.model.references import CircleReference, UprightReference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator
from ballbot.model.trajectory import Trajectory

CONSTRAINTS = ("joint_position", "ground_height", "joint_velocity", "rolling", "ball_yaw_rate")


def fig43(params, options=None, duration=60.0):
    """Thesis Fig 4.3: A = 10°, T = 5 s, spiral-out 10 s, 3D ID on the ball-yaw model."""
    m = SpatialModel(params, "ball_yaw")
    c = ID3DController(Gains(1000.0, 200.0, 100.0, 50.0), SpatialModel(params, "ball_yaw"))
    sim = StandaloneSimulator(m, c, CircleReference(np.radians(10.0), 5.0, 10.0), options)
    return sim.run(duration)


@pytest.fixture(scope="module")
def fig43_default():
    from ballbot.model import BallbotParams

    return fig43(BallbotParams.thesis())


def _max_constraint_residual(traj):
    return max(float(traj.residual(n).max()) for n in CONSTRAINTS)


def test_fig43_constraint_residuals_meet_thesis_claim_at_tight_tolerance(params):
    """Thesis §3.3: "constraint errors never grew beyond 1e-10". Holds here at rtol = 1e-7.

    At the thesis's own rtol = 1e-5 (next test) the joint constraint drifts to ~2e-9 between
    resets: scipy's RK45 controls an RMS error norm where MATLAB's ode45 uses a max norm (a
    factor up to √26 ≈ 5 looser), which accounts for part of the difference.
    """
    traj = fig43(params, SimulationOptions(rtol=1e-7, atol=1e-10))
    assert traj.ok and traj.times[-1] == 60.0
    assert _max_constraint_residual(traj) <= 1e-10


def test_fig43_at_thesis_tolerance(fig43_default):
    traj = fig43_default
    assert traj.ok, traj.metadata["reason"]
    assert len(traj) == 6001 and traj.times[-1] == 60.0
    # measured 2.2e-9 (joint velocity); the bound leaves a factor ~5 (see the test above)
    assert _max_constraint_residual(traj) <= 1e-8
    # linear invariants of the integrator (rolling, ball yaw, ground height) hold to round-off
    for name in ("rolling", "ball_yaw_rate", "ground_height"):
        assert traj.residual(name).max() < 1e-12
    assert traj.metadata["n_resets"] == 59
    assert traj.metadata["max_reset_correction"] < 1e-6


def test_trajectory_round_trip(tmp_path, fig43_default):
    path = fig43_default.save(tmp_path / "run.npz")
    back = Trajectory.load(path)
    for name in ("times", "q_b", "p_r", "tau_b", "residuals", "energy", "yaw_rate"):
        assert np.array_equal(getattr(back, name), getattr(fig43_default, name))
    assert back.residual_names == fig43_default.residual_names
    assert back.metadata["variant"] == "ball_yaw"
    assert back.metadata["parameters"]["m_b"] == 51.66
    assert set(back.metadata["versions"]) >= {"numpy", "scipy", "ballbot-workbench"}
    assert not list(tmp_path.glob(".*tmp"))  # no temporary left behind


def test_trajectory_load_rejects_other_files(tmp_path):
    bad = tmp_path / "x.npz"
    np.savez(bad, a=np.zeros(3))
    with pytest.raises(ValueError, match="not a ballbot trajectory"):
        Trajectory.load(bad)
    junk = tmp_path / "junk.npz"
    junk.write_text("hello")
    with pytest.raises(ValueError, match=r"junk\.npz"):
        Trajectory.load(junk)


def test_recorded_quantities_are_consistent(fig43_default):
    traj = fig43_default
    # body COM is l above the ball centre along body z (constraint 1)
    zb = np.array([quat.to_matrix(q)[:, 2] for q in traj.q_b[::100]])
    assert np.allclose(traj.p_b[::100] - traj.p_r[::100], 0.69 * zb, atol=1e-8)
    # vertical contact force carries the weight on average; torques bounded
    assert np.mean(traj.contact_force[:, 2]) == pytest.approx((51.66 + 2.44) * 9.81, rel=1e-2)
    assert np.all(np.isfinite(traj.tau_b))
    # yaw rate from quaternion kinematics matches the derivative of the recorded yaw
    num = np.gradient(traj.yaw, traj.times)
    assert np.max(np.abs(num[1:-1] - traj.yaw_rate[1:-1])) < 1e-4


def test_fall_is_recorded_not_raised(params):
    """Uncontrolled from 5° tilt the body falls; the run ends early with status "fell"."""
    m = SpatialModel(params, "ball_yaw")

    class Zero:
        name = "zero"

        def torque(self, meas, ref):
            return np.zeros(3)

        def describe(self):
            return {"name": "zero"}

    x0 = m.consistent_state(quat.from_axis_angle([1, 0, 0], np.radians(5.0)))
    traj = StandaloneSimulator(m, Zero(), UprightReference()).run(10.0, x0)
    assert traj.status == "fell"
    assert "tilt exceeded 60 deg" in traj.metadata["reason"]
    assert 0.5 < traj.times[-1] < 5.0
    assert np.all(np.abs(np.degrees(traj.attitude[:, 0])) <= 60.0 + 1e-6)


def test_non_finite_controller_output_is_recorded(params):
    m = SpatialModel(params, "ball_yaw")

    class Broken(PDController):
        def torque(self, meas, ref):
            return np.full(3, np.nan) if meas.t > 0.5 else super().torque(meas, ref)

    traj = StandaloneSimulator(m, Broken(Gains(1000, 50), True), UprightReference()).run(2.0)
    assert traj.status == "non_finite"
    assert "controller returned" in traj.metadata["reason"]
    assert traj.times[-1] <= 0.5 + 1e-9


def test_model_failure_is_recorded(params):
    m = SpatialModel(params, "ball_yaw")

    class Failing(SpatialModel):
        def derivative(self, x, tau_b, k=None):
            raise ModelError("singular constraint system (test)")

    sim = StandaloneSimulator(
        Failing(params, "ball_yaw"), PDController(Gains(1, 1), True), UprightReference()
    )
    traj = sim.run(1.0, m.consistent_state())
    assert traj.status == "solver_failure"
    assert "singular" in traj.metadata["reason"]


def test_resets_keep_the_state_on_the_manifold(params):
    """Without resets the joint residual keeps growing; with them it stays bounded."""
    opts = dict(rtol=1e-4, atol=1e-6)
    free = fig43(params, SimulationOptions(reset_interval=0.0, **opts), duration=20.0)
    reset = fig43(params, SimulationOptions(reset_interval=1.0, **opts), duration=20.0)
    assert reset.residual("joint_velocity").max() < free.residual("joint_velocity").max()
    assert reset.metadata["n_resets"] == 19 and free.metadata["n_resets"] == 0


def test_bad_options_are_rejected():
    with pytest.raises(ValueError, match="rtol"):
        SimulationOptions(rtol=0.0)
    with pytest.raises(ValueError, match="reset_interval"):
        SimulationOptions(reset_interval=-1.0)


# -- on either path (issue 23): the compiled loop and record, and the Python ones ------------


def test_the_implementation_fixture_puts_every_model_on_its_path(params, implementation):
    """What tests/conftest.py's ``implementation`` promises: a model, the closed loop around it
    and a controller's internal model made in the test run on the path under test."""
    m = SpatialModel(params, "ball_yaw")
    c = ID3DController(Gains(1000.0, 200.0), SpatialModel(params, "ball_yaw"))
    assert m.compiled == c.model.compiled == (implementation == "compiled")
    assert StandaloneSimulator(m, c, UprightReference()).implementation == implementation


def test_the_energy_gained_is_the_motors_work_less_the_dampers_loss(params, implementation):
    """The first 2 s of Fig 4.3 (3D ID spiralling out onto the circle), as recorded: the
    constraint forces do no work, so the energy gained equals ∫ τ_W · (ω_b − ω_r) − D_v |ω_r,xy|²
    dt, integrated by Simpson's rule over the 100 Hz samples (measured 1.2e-6 J apart of 4.6 J;
    bound 1e-5 of ∫|P| dt: Simpson at 10 ms, the integrator's rtol 1e-5 and the resets'
    corrections of < 1e-6). The recorded energy is the textbook one of the recorded state,
    ½ Σ (m v² + ω · I_W ω) + g Σ m z, with v_b from the joint (measured 4e-10 J; bound 1e-7 J,
    the joint velocity's residual of ~1e-9 m/s times the momenta)."""
    traj = fig43(params, duration=2.0)
    assert traj.ok and traj.metadata["implementation"] == implementation
    p = params
    R = np.array([quat.to_matrix(q) for q in traj.q_b])
    tau_w = np.einsum("nij,nj->ni", R, traj.tau_b)
    power = np.einsum("ni,ni->n", tau_w, traj.w_b - traj.w_r) - p.D_v * (
        traj.w_r[:, 0] ** 2 + traj.w_r[:, 1] ** 2
    )
    work = simpson(power, x=traj.times)
    gained = traj.energy[-1] - traj.energy[0]
    assert gained > 1.0  # the robot did speed up
    assert abs(gained - work) < 1e-5 * trapezoid(np.abs(power), x=traj.times)
    v_b = traj.v_r + np.cross(traj.w_b, traj.p_b - traj.p_r)
    inertia = np.einsum("nij,j,nkj->nik", R, np.asarray(p.I_b), R)
    kinetic = 0.5 * (
        p.m_b * np.sum(v_b**2, axis=1)
        + np.einsum("ni,nij,nj->n", traj.w_b, inertia, traj.w_b)
        + p.m_r * np.sum(traj.v_r**2, axis=1)
        + p.I_r * np.sum(traj.w_r**2, axis=1)
    )
    potential = p.g * (p.m_b * traj.p_b[:, 2] + p.m_r * traj.p_r[:, 2])
    assert traj.energy == pytest.approx(kinetic + potential, abs=1e-7)
    assert traj.metadata["n_resets"] == 1
