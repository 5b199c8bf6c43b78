"""The compiled fast path (model/_core.c) against the straightforward Python implementation.

Every entry point is compared on seeded random inputs. Tolerances are round-off: the compiled
model solves the reduced 6–10 unknown form of M U = N where Python solves the 24–28-unknown
system, so single evaluations agree to ~1e-13 relative (the bound 1e-10 leaves room for the
condition number of the systems, ~1e3). Closed loops take the very same RK45 steps (asserted by
equal function-evaluation counts), so whole trajectories agree to ~1e-12; 1e-9 is asserted.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import VARIANTS, random_state

from ballbot.model import SpatialModel, fast
from ballbot.model import quaternion as quat
from ballbot.model.controllers import Gains, Measurement, PDController, make_controller
from ballbot.model.references import CircleReference, LineReference, UprightReference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator
from ballbot.model.trajectory import ARRAY_FIELDS


def test_built_and_chosen_by_default(params, monkeypatch):
    """CI installs the package, which compiles the extension: a missing build is a failure."""
    monkeypatch.delenv(fast.ENV_VAR, raising=False)
    assert fast.available()
    assert SpatialModel(params, "ball_yaw").compiled


def _pair(params, variant):
    return SpatialModel(params, variant, "compiled"), SpatialModel(params, variant, "python")


def _close(a, b, rtol=1e-10):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = 1.0 + np.abs(b)
    return float(np.max(np.abs(a - b) / scale)) <= rtol


@pytest.mark.parametrize("variant", VARIANTS)
def test_derivative_matches_the_full_system(params, rng, variant):
    mc, mp = _pair(params, variant)
    for _ in range(50):
        x = random_state(mp, rng)
        x_off = x + rng.normal(size=26) * 1e-4  # off the manifold too: the same function
        tau = rng.normal(size=3) * 30.0
        if variant == "imd":
            tau[2] = 0.0
        for state in (x, x_off):
            assert _close(mc.derivative(state, tau), mp.derivative(state, tau))


@pytest.mark.parametrize("variant", VARIANTS)
def test_forward_and_inverse_solves_match(params, rng, variant):
    mc, mp = _pair(params, variant)
    core = fast.compiled
    for _ in range(30):
        x = random_state(mp, rng)
        tau = rng.normal(size=3) * 30.0
        if variant == "imd":
            tau[2] = 0.0
        out = np.empty(29)
        assert core.solve(mc.spec, x, tau, False, out) == 0
        ref = mp.solve(x, tau)
        fields = (ref.Pdot_b, ref.Ldot_b, ref.wdot_b, ref.Pdot_r, ref.Ldot_r, ref.wdot_r)
        expected = np.concatenate([*fields, ref.F_b, ref.F_r, [ref.tau_rz, ref.tau_bz], ref.tau_b])
        assert _close(out, expected)
        target = rng.normal(size=mp.n_inputs) * 50.0
        assert core.solve(mc.spec, x, target, True, out) == 0
        inv = mp.inverse_dynamics(x, target)
        assert _close(out[26:29], inv.tau_b)
        assert _close(out[3 : 3 + mp.n_inputs], target)  # the imposed L̇_b components


@pytest.mark.parametrize("variant", VARIANTS)
def test_projection_matches(params, rng, variant):
    mc, mp = _pair(params, variant)
    for _ in range(30):
        x = random_state(mp, rng) + rng.normal(size=26) * 1e-3
        assert _close(mc.project(x), mp.project(x), 1e-12)
        assert mc.residuals(mc.project(x)).max() < 1e-12


def _references():
    return [
        CircleReference(math.radians(12.0), 5.0, 10.0),
        CircleReference(math.radians(4.0), 3.0, 0.0),
        LineReference(math.radians(8.0), 4.0, heading=0.7),
        UprightReference(),
    ]


def test_references_match():
    core = fast.compiled
    out = np.empty(7)
    for ref in _references():
        spec = fast.reference_spec(ref)
        for t in (0.0, 0.3, 1.999, 2.0, 3.7, 9.99, 10.0, 17.3):
            core.reference(spec, t, out)
            r = ref(t)
            expected = np.concatenate([r.theta, r.theta_dot, r.theta_ddot, [r.psi]])
            assert _close(out, expected, 1e-14), (ref, t)


@pytest.mark.parametrize("variant", ("ball_yaw", "imd"))
@pytest.mark.parametrize("name", ("pd", "id25", "id3d"))
@pytest.mark.parametrize("tilt_rate", ("world", "swing"))
def test_controllers_match(params, rng, variant, name, tilt_rate):
    plant = SpatialModel(params, variant, "python")
    for feedforward in (False, True) if name != "pd" else (False,):
        ctrl = make_controller(name, plant, feedforward=feedforward, tilt_rate=tilt_rate)
        _assert_same_torques(plant, ctrl, CircleReference(math.radians(10.0), 5.0, 10.0), rng, 20)


def _assert_same_torques(plant, ctrl, ref, rng, n):
    """The compiled torque of ``ctrl`` equals its Python one at ``n`` random states."""
    spec, rspec = fast.controller_spec(ctrl), fast.reference_spec(ref)
    for _ in range(n):
        x = random_state(plant, rng)
        k = plant.kinematics(x)
        t = float(rng.uniform(0.0, 20.0))
        meas = Measurement(t, k.q_b, k.w_b, x[13:16].copy(), k.v_r)
        out = np.empty(3)
        m = np.concatenate([meas.q_b, meas.w_b, meas.p_r, meas.v_r])
        assert fast.compiled.torque(spec, rspec, t, m, out) == 0
        assert _close(out, ctrl.torque(meas, ref(t)))


@pytest.mark.parametrize("variant", ("ball_yaw", "imd"))
@pytest.mark.parametrize("keep_station", (True, False))
def test_linear_feedback_matches(params, rng, variant, keep_station):
    """The LQR (kind 3, the generic linear feedback) in C equals Python's, at any yaw, with a
    station off the origin and a user's own K and N (random: every entry is used); and the
    motors' saturation of every kind (a 20 N m limit: most random states hit it)."""
    from ballbot.model.controllers import LinearFeedback

    plant = SpatialModel(params, variant, "python")
    lqr = make_controller("lqr", plant, keep_station=keep_station)
    own = LinearFeedback(
        rng.normal(size=(3, 10)) * 100, variant == "ball_yaw", rng.normal(size=(3, 6)) * 50,
        station=(0.4, -1.3),
    )  # fmt: skip
    limited = [
        make_controller(name, plant, keep_station=keep_station, torque_limit=20.0)
        for name in ("pd", "id25", "id3d", "lqr")
    ]
    for ctrl in (lqr, own, *limited):
        for ref in _references():
            _assert_same_torques(plant, ctrl, ref, rng, 10)


def _run(params, variant, name, reference, implementation, duration, **kw):
    if name == "lqr":
        kw.setdefault("keep_station", False)  # the references here are tilt references
    plant = SpatialModel(params, variant, implementation)
    ctrl = make_controller(name, plant, **kw)
    return StandaloneSimulator(plant, ctrl, reference, SimulationOptions()).run(duration)


# MuJoCo's contact forces (and the slip computed from them) come from its iterative constraint
# solver, re-run by mj_forward at each sampled state; it turns the paths' 1e-12 differences in
# the state into larger ones in the force. Measured with MuJoCo 4.1.0: 3.6e-8 relative on the
# IMD file, 1.8e-7 on the frictionloss form, whose relative-yaw row is the worst conditioned
# (κ ≈ 9e-3, stage 2); 4.0.1's solver gave 1.5e-9. The state columns stay at 1e-12.
SOLVER_FIELDS = ("contact_force", "residuals")
SOLVER_TOL = 1e-6


def _assert_same_run(a, b, tol=1e-9, solver_tol=1e-9):
    assert a.status == b.status and len(a) == len(b)
    assert a.metadata["implementation"] == "compiled" and b.metadata["implementation"] == "python"
    for name in ARRAY_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(np.isnan(x), np.isnan(y)), name
        ok = ~np.isnan(y)
        assert _close(x[ok], y[ok], solver_tol if name in SOLVER_FIELDS else tol), name


@pytest.mark.parametrize(
    ("variant", "name"),
    [(v, n) for v in VARIANTS for n in ("pd", "id25", "id3d")]
    + [("ball_yaw", "lqr"), ("imd", "lqr")],  # the LQR's linearization covers these two
)
def test_standalone_closed_loops_take_the_same_steps(params, variant, name):
    ref = CircleReference(math.radians(10.0), 5.0, 2.0)
    a = _run(params, variant, name, ref, "compiled", 3.0)
    b = _run(params, variant, name, ref, "python", 3.0)
    assert a.metadata["n_function_evaluations"] == b.metadata["n_function_evaluations"]
    assert a.metadata["n_resets"] == b.metadata["n_resets"] == 2
    _assert_same_run(a, b)


def test_a_fall_ends_both_paths_at_the_same_time(params):
    """A weak PD loses a 30° lean: both paths record the fall at the same crossing."""
    ref = LineReference(math.radians(30.0), 2.0)
    runs = []
    for impl in ("compiled", "python"):
        plant = SpatialModel(params, "ball_yaw", impl)
        ctrl = PDController(Gains(5.0, 1.0), True)
        runs.append(StandaloneSimulator(plant, ctrl, ref).run(6.0))
    a, b = runs
    assert a.status == b.status == "fell"
    assert a.metadata["reason"] == b.metadata["reason"]
    _assert_same_run(a, b)


def test_a_subclass_or_foreign_controller_runs_the_python_loop(params):
    plant = SpatialModel(params, "ball_yaw", "compiled")

    class MyPD(PDController):
        pass

    sim = StandaloneSimulator(plant, MyPD(Gains(1000, 50), True), UprightReference())
    assert sim.implementation == "python"
    sim = StandaloneSimulator(plant, PDController(Gains(1000, 50), True), UprightReference())
    assert sim.implementation == "compiled"
    opts = SimulationOptions(method="DOP853")
    assert StandaloneSimulator(plant, sim.controller, UprightReference(), opts).spec is None


def test_implementation_choice(params, monkeypatch):
    monkeypatch.setenv(fast.ENV_VAR, "python")
    assert not SpatialModel(params, "ball_yaw").compiled
    assert SpatialModel(params, "ball_yaw", "compiled").compiled
    monkeypatch.setenv(fast.ENV_VAR, "fortran")
    with pytest.raises(ValueError, match="BALLBOT_IMPLEMENTATION"):
        SpatialModel(params, "ball_yaw")
    with pytest.raises(ValueError, match="unknown implementation"):
        SpatialModel(params, "ball_yaw", "gpu")


def test_bad_buffers_are_refused(params):
    m = SpatialModel(params, "ball_yaw", "compiled")
    core = fast.compiled
    with pytest.raises(ValueError, match="x holds"):
        core.derivative(m.spec, np.zeros(10), np.zeros(3), np.empty(26))
    with pytest.raises(TypeError, match="float64"):
        core.derivative(m.spec, np.zeros(26, dtype=np.float32), np.zeros(3), np.empty(26))
    with pytest.raises(ValueError, match="shape"):
        m.derivative(np.zeros(25), np.zeros(3))
    x = m.consistent_state()
    with pytest.raises(ValueError, match="tau_z must be 0"):
        SpatialModel(params, "imd", "compiled").derivative(x, [1.0, 0.0, 2.0])


# -- MuJoCo -------------------------------------------------------------------------------------

MJ_CASES = [
    ("ball_yaw", "tree", None, None),
    ("imd", "tree", None, None),
    ("imd", "tree", "frictionloss", "RK4"),
    ("imd", "tree", "damper", None),
    ("ball_yaw", "freebody", None, None),
    ("imd", "freebody", None, None),
]


def _mj_run(params, variant, form, imd, integrator, name, ref, impl, duration, gains=None):
    from ballbot.mjcf import MuJoCoOptions, MuJoCoSimulator

    plant = SpatialModel(params, variant)
    opts = MuJoCoOptions(form=form, imd=imd, integrator=integrator, implementation=impl)
    # the LQR's station-keeping design: the loops' parity does not depend on the design, and
    # the tracking design's larger contact forces on the circle turn MuJoCo's solver noise in
    # the re-solved contact force of the frictionloss form into 1.5e-5 (states: 4e-12)
    kw = {"keep_station": True} if name == "lqr" else {}
    sim = MuJoCoSimulator(params, variant, make_controller(name, plant, gains, **kw), ref, opts)
    assert sim.implementation == impl
    return sim.run(duration)


@pytest.mark.parametrize(("variant", "form", "imd", "integrator"), MJ_CASES)
@pytest.mark.parametrize("name", ("pd", "id3d", "lqr"))
def test_mujoco_closed_loops_take_the_same_steps(params, variant, form, imd, integrator, name):
    ref = CircleReference(math.radians(10.0), 2.0, 0.5)
    runs = [
        _mj_run(params, variant, form, imd, integrator, name, ref, impl, 1.5)
        for impl in ("compiled", "python")
    ]
    a, b = runs
    assert a.metadata["n_steps"] == b.metadata["n_steps"]
    _assert_same_run(a, b, solver_tol=SOLVER_TOL)


def test_mujoco_fall_and_warning_end_both_paths_alike(params):
    # a fall: a weak PD against a 30° lean
    ref = LineReference(math.radians(30.0), 2.0)
    weak = Gains(5.0, 1.0)
    a, b = (
        _mj_run(params, "ball_yaw", "tree", None, None, "pd", ref, impl, 5.0, weak)
        for impl in ("compiled", "python")
    )
    assert a.status == b.status == "fell" and a.metadata["reason"] == b.metadata["reason"]
    _assert_same_run(a, b, solver_tol=SOLVER_TOL)
    # a blow-up: absurd gains make MuJoCo warn (bad qacc); both stop at the same sample
    wild = Gains(1e6, 1e5, 1e6, 1e5)
    ref = CircleReference(math.radians(10.0), 2.0, 0.5)
    a, b = (
        _mj_run(params, "ball_yaw", "tree", None, None, "pd", ref, impl, 2.0, wild)
        for impl in ("compiled", "python")
    )
    assert a.status == b.status == "non_finite"
    assert a.metadata["reason"] == b.metadata["reason"]
    assert a.metadata["n_steps"] == b.metadata["n_steps"]


def test_quaternion_helpers_used_by_the_core_agree():
    """swing_twist in C (via the PD torque with unit gains and zero rates) equals Python's."""
    rng = np.random.default_rng(7)
    ctrl = PDController(Gains(1.0, 0.0, 1.0, 0.0), True)
    spec, rspec = fast.controller_spec(ctrl), fast.reference_spec(UprightReference())
    out = np.empty(3)
    for _ in range(50):
        q = quat.normalize(rng.normal(size=4))
        m = np.concatenate([q, np.zeros(9)])
        fast.compiled.torque(spec, rspec, 0.0, m, out)
        meas = Measurement(0.0, q, np.zeros(3), np.zeros(3), np.zeros(3))
        assert _close(out, ctrl.torque(meas, UprightReference()(0.0)), 1e-12)


def test_the_effort_bound_ends_a_collapsed_run_alike_on_both_paths(params, monkeypatch):
    """A run whose step size collapses ends as a solver failure after a bounded number of
    derivative evaluations, with the same status, reason, end and count on both paths (the
    bound made tiny here so that an ordinary run meets it; --kp 1e12 meets the real one)."""
    from ballbot.model import simulation

    monkeypatch.setattr(simulation, "MAX_NFEV_PER_S", 100.0)  # an ordinary run needs ~250
    runs = {}
    for impl in ("compiled", "python"):
        m = SpatialModel(params, "ball_yaw", impl)
        c = make_controller("id3d", m, Gains(1000, 200))
        runs[impl] = StandaloneSimulator(m, c, CircleReference(math.radians(10), 5.0)).run(5.0)
    a, b = runs["compiled"], runs["python"]
    assert a.status == b.status == "solver_failure"
    assert (
        a.metadata["reason"] == b.metadata["reason"] and "too much effort" in a.metadata["reason"]
    )
    assert a.metadata["n_function_evaluations"] == b.metadata["n_function_evaluations"]
    assert len(a) == len(b) and np.array_equal(a.times, b.times)
    # the bound is counted per reset interval (1 s): the first one ends it, just past 100
    assert 100 < a.metadata["n_function_evaluations"] <= 100 + 6


def test_a_collapsed_step_size_ends_within_bounded_effort():
    """--kp 1e12 --kd 1e12 (it once ran for hours, deaf to Ctrl-C): now a recorded failure."""
    import tempfile

    from ballbot.cli.app import main

    with tempfile.TemporaryDirectory() as tmp:
        argv = ["simulate", "--t-setup", "0", "--settle", "0", "--period", "1", "--duration", "1"]
        argv += ["--kp", "1e12", "--kd", "1e12", "--quiet", "--out", tmp + "/run"]
        assert main(argv) == 2
        import json

        summary = json.loads(open(tmp + "/run/summary.json").read())
    assert summary["status"] == "solver_failure" and "too much effort" in summary["reason"]
    assert summary["n_function_evaluations"] <= simulation_budget() + 6


def simulation_budget() -> int:
    from ballbot.model.simulation import MAX_NFEV_PER_S

    return int(MAX_NFEV_PER_S)


def _sim_parts(params):
    m = SpatialModel(params, "ball_yaw", "compiled")
    c = make_controller("id3d", m, Gains(100, 20))
    sim = StandaloneSimulator(m, c, CircleReference(math.radians(5), 5.0))
    return sim, m.consistent_state()


@pytest.mark.parametrize(
    ("where", "value", "message"),
    [
        (0, math.nan, "not finite"),  # the plant's m_b
        (2, -1.0, "must be positive"),  # the plant's l
        (fast.MODEL_SIZE, 7.0, "kind must be"),  # the controller kind
        (fast.MODEL_SIZE + fast.CTRL_SIZE, 1e9, "kind must be"),  # the reference kind
        (fast.MODEL_SIZE + fast.CTRL_SIZE + 2, 0.0, "period must be finite and > 0"),
        (fast.SIM_SIZE - 2, math.nan, "max_step must be positive"),  # NaN once looped forever
        (fast.SIM_SIZE - 4, 0.0, "rtol and atol"),
    ],
)
def test_the_core_refuses_an_unsound_sim_spec(params, where, value, message):
    """A direct call with a broken spec is a ValueError naming the entry, never a crash or a
    hang without the interpreter lock (fast.py never builds such a spec)."""
    sim, x = _sim_parts(params)
    spec = sim.spec.copy()
    spec[where] = value
    core = fast.compiled
    times, states = np.linspace(0.0, 1.0, 11), np.empty((11, 26))
    with pytest.raises(ValueError, match=message):
        core.segment(spec, 0.0, 1.0, x, np.empty(26), times, states, 0, 10_000)
    with pytest.raises(ValueError, match=message):
        core.record(spec, times, np.tile(x, (11, 1)), np.empty((11, fast.REC_COLS)))


def test_the_core_refuses_bad_bounds_and_budgets(params):
    sim, x = _sim_parts(params)
    core = fast.compiled
    times, states = np.linspace(0.0, 1.0, 11), np.empty((11, 26))
    for t_bound in (math.nan, math.inf, -1.0):
        with pytest.raises(ValueError, match="t0 <= t_bound"):
            core.segment(sim.spec, 0.0, t_bound, x, np.empty(26), times, states, 0, 10_000)
    with pytest.raises(ValueError, match="budget"):
        core.segment(sim.spec, 0.0, 1.0, x, np.empty(26), times, states, 0, 0)
    bad_model = sim.model.spec.copy()
    bad_model[7] = 0.0  # I_bz
    with pytest.raises(ValueError, match="inertias must be positive"):
        core.derivative(bad_model, x, np.zeros(3), np.empty(26))
    with pytest.raises(ValueError, match="inertias must be positive"):
        core.project(bad_model, x, np.empty(26))


@pytest.mark.parametrize("form", ["tree", "freebody"])
def test_the_loop_bounds_checks_the_state_map(params, form):
    """An index past qpos/qvel once read far outside the arrays (index 1e9: a segfault)."""
    import mujoco

    from ballbot.mjcf import MuJoCoOptions, MuJoCoSimulator, plant
    from ballbot.mjcf.mapping import map_spec

    pd = make_controller("pd", SpatialModel(params, "ball_yaw"), Gains(10, 1))
    sim = MuJoCoSimulator(params, "ball_yaw", pd, UprightReference(), MuJoCoOptions(form=form))
    spec = map_spec(sim.map)
    core = plant._loop  # mjcf/_loop.c
    qpos, qvel = sim.data.qpos.copy(), sim.data.qvel.copy()
    out = np.empty(26)
    core.to_thesis(spec, qpos, qvel, out)  # sound: runs
    assert np.allclose(out, sim.map.to_thesis(qpos, qvel))
    for entry, value in [(1, 1e9), (2, -1.0), (3, len(qvel) - 1), (0, 2.0), (1, 0.5), (4, 1e300)]:
        bad = spec.copy()
        bad[entry] = value
        with pytest.raises(ValueError, match="map spec"):
            core.to_thesis(bad, qpos, qvel, out)
    assert isinstance(sim.model, mujoco.MjModel)


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_recorded_residuals_and_energy_agree_off_the_constraints(params, rng, variant):
    """The generated residuals and energy against the Python ones where every residual is far
    from zero (along a run they stay near 1e-15, where a residual written as 0 would pass)."""
    runs = {}
    states = []
    for _ in range(20):
        x = random_state(SpatialModel(params, variant, "python"), rng)
        x = x + rng.normal(size=26) * 1e-2  # off every constraint, quaternions off unit norm
        states.append(x)
    states = np.array(states)
    times = np.linspace(0.0, 1.0, len(states))
    for impl in ("compiled", "python"):
        m = SpatialModel(params, variant, impl)
        sim = StandaloneSimulator(m, PDController(Gains(100, 20), m.n_inputs == 3),
                                  UprightReference())  # fmt: skip
        assert sim.implementation == impl
        runs[impl] = sim.record(times, states, {})
    c, p = runs["compiled"], runs["python"]
    names = list(c.residual_names)
    for name in names:
        if name in ("ball_yaw_rate",) and variant in ("unconstrained", "damped"):
            continue
        if name == "imd_rate" and variant != "imd":
            continue
        col = names.index(name)
        assert np.min(p.residuals[:, col]) > 1e-5, name  # far from zero at these states
    assert _close(c.residuals, p.residuals, 1e-10)
    assert _close(c.energy, p.energy, 1e-12)
