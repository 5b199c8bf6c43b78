"""The MJCF twin: files, parameters, state mapping, instantaneous dynamics, passive fall, plant.

Tolerances come from MuJoCo's soft constraints. A constraint row with impedance d (solimp's
d_min = 0.9999 here) is solved with regulariser R = (1 − d)/d · A, so the constrained
accelerations and constraint forces differ from the hard-constraint (thesis) values by a relative
O(1 − d) = 1e-4; the tests allow 2 (1 − d_min) = 2e-4 for those."""

import dataclasses
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ballbot.mjcf import (
    MuJoCoOptions,
    MuJoCoSimulator,
    StateMap,
    TwinError,
    build_model,
    export,
    state_map,
    xml_path,
)
from ballbot.mjcf import names as N
from ballbot.mjcf.builder import set_torque_limit
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import quaternion as quat
from ballbot.model.controllers import Gains, make_controller
from ballbot.model.references import CircleReference
from ballbot.model.simulation import simulate
from ballbot.model.trajectory import Trajectory
from ballbot.validation.checks import random_states, softness

D_MIN = 0.9999
SOFT = 2 * (1 - D_MIN)  # relative tolerance from the contact softness (module docstring)
FORMS = [("ball_yaw", None), ("imd", "pair"), ("imd", "frictionloss"), ("imd", "damper")]


def random_params(rng) -> BallbotParams:
    while True:
        I = rng.uniform(0.3, 15.0, size=3)
        try:
            return BallbotParams(
                m_b=rng.uniform(10, 80),
                I_b=tuple(I),
                m_r=rng.uniform(0.5, 5),
                I_r=rng.uniform(0.005, 0.05),
                l=rng.uniform(0.3, 1.0),
                r=rng.uniform(0.05, 0.2),
                D_v=rng.uniform(0, 4),
            )
        except ValueError:  # triangle inequality
            continue


def consistent_states(variant, rng, n):
    """Random consistent states (the harness's own generator: tilt ≤ ~0.15 rad, fast ball)."""
    m, cases = random_states(variant, rng, n)
    return m, [x for x, _ in cases]


# -- files ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("form", ["tree", "freebody"])
@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_shipped_scene_runs_under_random_controls_without_warnings(variant, form):
    """Menagerie's model test: compile the file as shipped, run 1 s of pseudo-random controls.

    The actuators are unlimited (the thesis states no limits); the controls are drawn within
    ±5 N m, a torque the controllers use, and held for 10 ms each."""
    model = mujoco.MjModel.from_xml_path(str(xml_path(variant, form=form)))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(N.HOME_KEY).id)
    rng = np.random.default_rng(0)
    for i in range(int(1.0 / model.opt.timestep)):
        if i % 10 == 0:
            data.ctrl[:] = rng.uniform(-5, 5, size=model.nu)
        mujoco.mj_step(model, data)
    assert all(data.warning[w].number == 0 for w in range(int(mujoco.mjtWarning.mjNWARNING)))
    assert np.all(np.isfinite(data.qpos)) and data.ncon >= 1


@pytest.mark.parametrize(("variant", "imd"), FORMS)
def test_built_models_run_without_warnings(variant, imd):
    model = build_model(random_params(np.random.default_rng(3)), variant, imd=imd)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(1)
    for _ in range(500):
        data.ctrl[:] = rng.uniform(-2, 2, size=model.nu)
        mujoco.mj_step(model, data)
    assert all(data.warning[w].number == 0 for w in range(int(mujoco.mjtWarning.mjNWARNING)))


@pytest.mark.parametrize("form", ["tree", "freebody"])
@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_names_module_matches_the_xml(variant, form):
    """names.py spells every name the files define; the robot files define no global setting."""
    robot = ET.parse(xml_path(variant, scene=False, form=form)).getroot()
    scene = ET.parse(xml_path(variant, scene=True, form=form)).getroot()
    named = {
        tag: {e.get("name") for e in robot.iter(tag) if e.get("name")}
        for tag in ("body", "joint", "freejoint", "geom", "site", "material", "texture")
    }
    assert named["body"] == {N.BALL_BODY, N.ROBOT_BODY}
    if form == "tree":
        assert named["joint"] == {*N.SLIDE_JOINTS, N.BALL_JOINT, N.ROBOT_JOINT}
        assert named["site"] == {N.IMU_SITE}
    else:
        assert named["freejoint"] == {N.BALL_FREE, N.ROBOT_FREE}
        assert named["site"] == {N.IMU_SITE, N.BALL_SITE, N.JOINT_SITE}
        assert [e.get("name") for e in robot.find("equality")] == [N.JOINT_EQUALITY]
    imd = variant == "imd" and form == "tree"  # the contact pair (the free-body IMD: a damper)
    assert named["geom"] == {
        N.BALL_GEOM,
        N.BALL_VISUAL,
        N.BODY_VISUAL,
        N.STRUT_VISUAL,
        N.HEADING_VISUAL,
        N.BODY_COLLISION,
        N.STRUT_COLLISION,
        *(N.IMD_GEOMS if imd else ()),
    }
    assert named["material"] == set(N.MATERIALS) and named["texture"] == set(N.TEXTURES)
    main = robot.find("default")  # MuJoCo's "main" class: the files must not change it
    assert [e.tag for e in main] == ["default"] and not main.attrib
    classes = {*N.DEFAULT_CLASSES, *((N.IMD_CLASS,) if imd else ())}
    assert {e.get("class") for e in main.iter("default") if e is not main} == classes
    assert [e.get("name") for e in robot.find("contact")] == [
        N.BALL_ROBOT_EXCLUDE, *((N.IMD_PAIR,) if imd else ())]  # fmt: skip
    actuators = [e.get("name") for e in robot.find("actuator")]
    motors = (list(N.MOTORS) if variant == "ball_yaw" else list(N.MOTORS[:2])
              + ([N.IMD_DAMPER] if form == "freebody" else []))  # fmt: skip
    assert actuators == (motors if form == "tree" else [*motors, *N.BALL_DAMPERS])
    assert [e.get("name") for e in robot.find("sensor")] == list(N.SENSORS)
    # nothing global in the robot file (mjcf/README.md, "Using it in another project")
    assert {e.tag for e in robot} <= {"asset", "default", "worldbody", "contact", "equality",
                                      "actuator", "sensor"}  # fmt: skip
    assert {e.get("name") for e in scene.iter("geom")} == {N.FLOOR_GEOM}
    assert [e.get("name") for e in scene.iter("key")] == [N.HOME_KEY]
    # every element of the robot file is named (Menagerie convention)
    for section, tags in (
        ("worldbody", ("body", "joint", "freejoint", "geom", "site")),
        ("actuator", ("motor", "general")),
        ("asset", ("texture", "material")),
    ):
        for tag in tags:
            assert all(e.get("name") for e in robot.find(section).iter(tag)), tag


@pytest.mark.parametrize("form", ["tree", "freebody"])
@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_thesis_parameters_rebuild_the_shipped_file(variant, form):
    """build_model(Table 3.3) edits nothing that matters: the same geoms and inertials as the
    shipped scene (the shapes' placement rule reproduces the drawn files)."""
    shipped = mujoco.MjModel.from_xml_path(str(xml_path(variant, form=form)))
    built = build_model(BallbotParams.thesis(), variant, form=form)
    for field in ("geom_size", "geom_pos", "geom_type", "body_pos", "body_mass", "body_inertia"):
        assert np.allclose(getattr(shipped, field), getattr(built, field), atol=1e-12), field
    for field in ("geom_quat",):  # capsules from fromto: either sign of the same rotation
        assert np.allclose(np.abs(getattr(shipped, field)), np.abs(getattr(built, field))), field
    assert np.allclose(shipped.key_qpos, built.key_qpos, atol=1e-12)  # home as shipped


@pytest.mark.parametrize("seed", [3, 4, 5, 6])
def test_body_shapes_follow_other_parameters(seed):
    """For other l and r the body's shapes stay above the ball (the upright robot touches the
    floor with its ball only) and the strut spans the ball's top to the body."""
    p = random_params(np.random.default_rng(seed))
    model = build_model(p, "ball_yaw")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    assert [model.geom(c.geom2).name for c in data.contact[: data.ncon]] == [N.BALL_GEOM]
    ball_top = data.xpos[model.body(N.BALL_BODY).id][2] + p.r

    def span(name):  # (lowest, highest) z of an upright capsule or cylinder
        g = model.geom(name).id
        half = model.geom_size[g][1]
        cap = model.geom_size[g][0] if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE else 0
        return data.geom_xpos[g][2] - half - cap, data.geom_xpos[g][2] + half + cap

    for name in (N.BODY_COLLISION, N.STRUT_COLLISION):
        assert span(name)[0] >= ball_top - 1e-9
    assert span(N.STRUT_VISUAL)[0] == pytest.approx(ball_top, abs=1e-9)
    assert span(N.STRUT_VISUAL)[1] == pytest.approx(span(N.BODY_VISUAL)[0], abs=1e-9)
    assert span(N.BODY_COLLISION) == pytest.approx(span(N.BODY_VISUAL), abs=1e-9)


def test_bad_requests_are_refused():
    with pytest.raises(TwinError, match="not 'damped'"):
        build_model(None, "damped")
    with pytest.raises(TwinError, match="unknown integrator"):
        build_model(None, "ball_yaw", integrator="Verlet")
    with pytest.raises(TwinError, match="imd variant only"):
        build_model(None, "ball_yaw", imd="frictionloss")


@pytest.mark.parametrize("seed", [None, 11, 12])
@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_inertial_parameters_equal_the_params(variant, seed):
    p = BallbotParams.thesis() if seed is None else random_params(np.random.default_rng(seed))
    model = build_model(p, variant)
    ball = model.body(N.BALL_BODY)
    robot = model.body(N.ROBOT_BODY)
    assert ball.mass[0] == pytest.approx(p.m_r, rel=1e-12)
    assert robot.mass[0] == pytest.approx(p.m_b, rel=1e-12)
    assert ball.inertia == pytest.approx([p.I_r] * 3, rel=1e-12)
    assert sorted(robot.inertia) == pytest.approx(sorted(p.I_b), rel=1e-12)
    assert robot.inertia == pytest.approx(list(p.I_b), rel=1e-12)  # principal axes = B's axes
    assert np.allclose(robot.iquat, [1, 0, 0, 0]) and np.allclose(robot.ipos, 0)
    assert robot.pos == pytest.approx([0, 0, p.l], rel=1e-12)  # COM offset l above the ball
    assert model.joint(N.ROBOT_JOINT).pos == pytest.approx([0, 0, -p.l], rel=1e-12)
    assert model.geom(N.BALL_GEOM).size[0] == pytest.approx(p.r, rel=1e-12)
    assert model.dof_damping[model.joint(N.BALL_JOINT).dofadr[0]] == pytest.approx(p.D_v)
    assert model.opt.gravity == pytest.approx([0, 0, -p.g])
    # home keyframe: upright, at rest, ball at the static penetration (in contact)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    contacts = {(model.geom(c.geom1).name, model.geom(c.geom2).name): c
                for c in data.contact[: data.ncon]}  # fmt: skip
    assert len(contacts) == (2 if variant == "imd" else 1) and data.nefc > 0
    assert (N.FLOOR_GEOM, N.BALL_GEOM) in contacts
    if variant == "imd":  # the IMD pair's contact: at the ball centre, normal along body z
        c = contacts[N.IMD_GEOMS]
        centre = data.xpos[ball.id]
        assert c.dist == pytest.approx(-2e-4, abs=1e-12)
        assert np.allclose(c.pos, centre, atol=1e-12)
        assert np.allclose(c.frame[:3], data.xmat[robot.id].reshape(3, 3)[:, 2], atol=1e-12)
    assert np.max(np.abs(data.qacc)) < 1e-6


# -- state mapping -------------------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_state_mapping_round_trip(variant):
    rng = np.random.default_rng(5)
    model = build_model(None, variant)
    smap = StateMap(model)
    data = mujoco.MjData(model)
    _, states = consistent_states(variant, rng, 50)
    for x in states:
        qpos, qvel = smap.from_thesis(x)
        y = smap.to_thesis(qpos, qvel)
        scale = np.maximum(1.0, np.abs(x))  # momenta are ~100: compare relative there
        assert np.max(np.abs(y - x) / scale) <= 1e-12
        # and against MuJoCo's own kinematics
        data.qpos[:], data.qvel[:] = qpos, qvel
        mujoco.mj_forward(model, data)
        robot = model.body(N.ROBOT_BODY).id
        assert np.allclose(data.xipos[robot] + [0, 0, smap.z_shift], x[0:3], atol=1e-12)
        assert quat.angle_between(data.xquat[robot], x[6:10]) < 1e-7
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, robot, vel, 0)
        assert np.allclose(
            vel[:3], SpatialModel(BallbotParams.thesis(), variant).kinematics(x).w_b, atol=1e-12
        )


def test_motor_applies_plus_body_minus_ball_torque():
    """docs/design.md §2: ctrl u on robot_rot is +R_b u on the robot and −R_b u on the ball."""
    model = build_model(None, "ball_yaw")
    data = mujoco.MjData(model)
    smap = StateMap(model)
    _, (x,) = consistent_states("ball_yaw", np.random.default_rng(2), 1)
    smap.set_state(data, x)
    u = np.array([3.0, -1.5, 0.7])
    data.ctrl[:] = smap.ctrl(u)
    mujoco.mj_forward(model, data)
    tau_w = quat.to_matrix(x[6:10]) @ u
    expected = np.zeros(model.nv)
    for body, sign in ((N.ROBOT_BODY, 1.0), (N.BALL_BODY, -1.0)):
        b = model.body(body).id
        mujoco.mj_applyFT(model, data, np.zeros(3), sign * tau_w, data.xipos[b], b, expected)
    assert np.allclose(data.qfrc_actuator, expected, atol=1e-12)


# -- dynamics ------------------------------------------------------------------------------------


def _rel(a, b):
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-12))


@pytest.mark.parametrize(
    ("variant", "imd"), [("ball_yaw", None), ("imd", "pair"), ("imd", "frictionloss")]
)
def test_instantaneous_dynamics_agree(variant, imd):
    """mj_forward at random consistent states and torques vs the standalone solve (3.44)/(3.52).

    Tolerance 2κ (``ballbot.validation.checks.softness``: MuJoCo's constraint forces are
    f = −(A + R)⁻¹ a₀ against the hard f* = −A⁻¹ a₀, so f − f* ≈ −A⁻¹ R f*): κ ≈ 2e-4 for
    ball_yaw (≈ 1 − d_min: the contact rows
    are well conditioned), ≈ 8e-3 for the frictionloss IMD, whose relative-yaw row acts on the
    small ball yaw inertia (diag A ≈ 1/I_r), and as small as the contact's for the files' pair,
    whose torsional row has the contact's stiffness. Accelerations are compared against κ times
    the part of them the constraint forces produce (``qacc − qacc_smooth``), τ_bz (constraint
    4's torque: the pair's torsional friction, or the frictionloss dof's force) against 2κ.

    The 0.3.0 files' damper (``imd="damper"``) is a penalty that acts only once the relative yaw
    rate is non-zero, so at a consistent state it has no instantaneous equivalent."""
    rng = np.random.default_rng(8)
    model = build_model(None, variant, imd=imd)
    set_torque_limit(model, None)  # torques beyond the motors' 50 N m: the dynamics, unclamped
    smap = StateMap(model)
    data = mujoco.MjData(model)
    m, states = consistent_states(variant, rng, 20)
    for x in states:
        tau = rng.normal(size=3) * 20.0
        if variant == "imd":
            tau[2] = 0.0
        smap.set_state(data, x)
        data.ctrl[:] = smap.ctrl(tau)
        mujoco.mj_forward(model, data)
        kappa = softness(model, data)
        assert kappa < (2e-3 if variant == "ball_yaw" else 2e-2)
        acc = smap.accelerations(data)
        qacc = data.qacc.copy()
        data.qacc[:] = data.qacc_smooth
        free = smap.accelerations(data)  # same bias terms, no constraint forces
        data.qacc[:] = qacc
        force, torque, _ = smap.ball_contact(data)
        u = m.solve(x, tau)
        expected = {"wdot_b": u.wdot_b, "wdot_r": u.wdot_r, "a_r": u.Pdot_r / m.params.m_r}
        for name, value in expected.items():
            constrained = np.linalg.norm(acc[name] - free[name])
            assert np.linalg.norm(acc[name] - value) <= 2 * kappa * constrained + 1e-9, name
        # F_r ↔ contact force; tau_rz ↔ the torsional friction torque about world z
        assert np.linalg.norm(force - u.F_r) <= 2 * kappa * np.linalg.norm(u.F_r)
        assert abs(torque[2] - u.tau_rz) <= 2 * kappa * max(abs(u.tau_rz), np.linalg.norm(torque))
        if variant == "imd":
            dof_z = smap.layout.robot_dof + 2
            tau_bz = smap.imd_torque(data) if imd == "pair" else data.qfrc_constraint[dof_z]
            assert abs(tau_bz - u.tau_bz) <= 2 * kappa * max(abs(u.tau_bz), 1.0)
            if imd == "pair":  # the pair is the only constraint on robot_rot's z dof
                assert tau_bz == pytest.approx(data.qfrc_constraint[dof_z], rel=1e-9, abs=1e-9)


def _passive_fall(variant, imd=None, integrator=None, timestep=None, duration=0.5):
    """MuJoCo vs standalone from a 5° tilt at rest (plus a small yaw rate), τ = 0."""
    p = BallbotParams.thesis()
    m = SpatialModel(p, variant)
    x0 = m.consistent_state(quat.from_axis_angle([1.0, 0.6, 0.0], np.radians(5.0)), (0, 0, 0.5))
    model = build_model(p, variant, timestep, integrator, imd)
    smap = StateMap(model)
    data = mujoco.MjData(model)
    smap.set_state(data, x0)
    n = round(duration / model.opt.timestep)
    tilt = []
    for _ in range(n):
        mujoco.mj_step(model, data)
        tilt.append(quat.swing_twist(smap.velocities(data.qpos, data.qvel).q_b)[0])
    ts = model.opt.timestep * np.arange(1, n + 1)
    sol = solve_ivp(
        lambda t, x: m.derivative(x, np.zeros(m.n_inputs)),
        (0, duration),
        x0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        t_eval=ts,
    )
    ref = np.array([quat.swing_twist(q)[0] for q in sol.y[6:10].T])
    change = np.max(np.linalg.norm(ref - ref[0], axis=1))
    return float(np.max(np.linalg.norm(np.array(tilt) - ref, axis=1))), change


@pytest.mark.parametrize(
    ("variant", "imd"), [("ball_yaw", None), ("imd", "pair"), ("imd", "frictionloss")]
)
def test_passive_fall_agrees_with_rk4(variant, imd):
    """The body falls from 5° to ~24° in 0.5 s. With RK4 at 1 ms the integration error is
    negligible and what remains is the contact softness: ≤ 2 (1 − d_min) of the tilt change
    (measured ~1e-8 rad against 0.33 rad)."""
    err, change = _passive_fall(variant, imd, integrator="RK4")
    assert change > np.radians(15)
    assert err <= SOFT * change


def _scaled_damper(monkeypatch, scale):
    """Make build_model multiply the IMD damper's kv by ``scale`` (the file's kv otherwise)."""
    from ballbot.mjcf import builder

    original = builder.build_model

    def scaled(*args, **kw):
        model = original(*args, **kw)
        damper = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, N.IMD_DAMPER)
        model.actuator_biasprm[damper, 2] *= scale
        return model

    monkeypatch.setattr(__import__(__name__), "build_model", scaled)


def test_passive_fall_imd_damper_converges_as_one_over_kv(monkeypatch):
    """The 0.3.0 files' IMD damper (``imd="damper"``, kept to measure what a soft IMD costs) is
    a penalty for constraint 4: its difference from the thesis
    model is ∝ 1/kv. Measured on this fall: 5.6e-4 of the 0.33 rad tilt change at the file's
    kv = 5 N m s/rad, then halving with each doubling (ratio 1.97 from 16 to 32 kv); the
    extrapolation 2 e(32 kv) − e(16 kv) leaves the contact softness."""
    e_file, change = _passive_fall("imd", "damper")
    assert e_file < 1e-3 * change
    errors = {}
    for scale in (16, 32):
        _scaled_damper(monkeypatch, scale)
        errors[scale] = _passive_fall("imd", "damper")[0]
    assert 1.8 < errors[16] / errors[32] < 2.2
    assert 2 * errors[32] - errors[16] <= SOFT * change


@pytest.fixture(scope="module")
def closed_loop_pair():
    """Fig 4.3 reference (A = 10°, T = 5 s), shortened: t_setup 5 s, 15 s, 3D ID, both engines."""
    p = BallbotParams.thesis()
    ref = CircleReference(np.radians(10.0), 5.0, 5.0)
    out = {}
    for variant, imd in (("ball_yaw", None), ("imd", None)):

        def make(v=variant):
            return make_controller("id3d", SpatialModel(p, v), Gains(1000, 200, 100, 50))

        mj = MuJoCoSimulator(p, variant, make(), ref, MuJoCoOptions(integrator="RK4", imd=imd)).run(
            15.0
        )
        sa = simulate(SpatialModel(p, variant), make(), ref, 15.0)
        out[variant] = (mj, sa)
    return out


@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_plant_returns_a_trajectory_matching_the_standalone_run(closed_loop_pair, variant):
    mj, sa = closed_loop_pair[variant]
    assert mj.ok and sa.ok
    assert mj.metadata["engine"] == "mujoco" and mj.metadata["options"]["integrator"] == "RK4"
    assert len(mj) == len(sa) == 1501
    assert np.allclose(mj.times, sa.times, rtol=0, atol=1e-12)
    # same closed loop: attitude within 1e-3 rad over 15 s (measured ~1e-5), yaw rate alike
    assert np.max(np.abs(mj.attitude - sa.attitude)) < 1e-3
    assert np.max(np.abs(mj.yaw_rate - sa.yaw_rate)) < 1e-2
    speed = [np.linalg.norm(t.v_r[t.times >= 10, :2], axis=1).mean() for t in (mj, sa)]
    assert speed[0] == pytest.approx(speed[1], rel=1e-3)
    # constraint quality of the MuJoCo run (constraints 2, 3, 4 and the contact)
    assert mj.residual("slip_speed").max() < 1e-6
    assert mj.residual("ball_yaw_rate").max() < 1e-4
    assert mj.residual("imd_rate").max() < (1e-7 if variant == "imd" else 1e-300)
    assert 0 < mj.residual("penetration").max() < 1e-6
    assert np.mean(mj.contact_force[:, 2]) == pytest.approx((51.66 + 2.44) * 9.81, rel=1e-2)


def test_plant_records_a_fall(tmp_path):
    p = BallbotParams.thesis()
    m = SpatialModel(p, "imd")
    weak = make_controller("pd", m, Gains(50.0, 1.0))
    traj = MuJoCoSimulator(p, "imd", weak, CircleReference(np.radians(10), 2.0, 1.0)).run(10.0)
    assert traj.status == "fell" and "tilt exceeded" in traj.metadata["reason"]
    traj.save(tmp_path / "fell.npz")


def test_soft_damper_lags_the_hard_imd_forms_which_agree():
    """The files' pair and the frictionloss dof are two mechanisms for the same hard row: over
    a spiral-out their body yaw agrees (measured 1e-6 rad after 20 s). The 0.3.0 damper
    (``imd="damper"``) transmits the torque that spins the body up, I_bz ψ̈, only through a slip
    (ω_b − ω_r)·z_b = τ_bz / kv: its yaw falls behind the hard forms by ∫ τ_bz / kv dt =
    I_bz Δψ̇ / kv (0.31 rad at Fig 4.3, kv = 5), while the steady yaw rate is the same (the
    damper carries no mean torque on the steady circle)."""
    p = BallbotParams.thesis()
    ref = CircleReference(np.radians(10), 5.0, 10.0)
    runs = {}
    for imd in ("damper", "frictionloss", "pair"):
        c = make_controller("id3d", SpatialModel(p, "imd"), Gains(1000, 200, 100, 50))
        opts = MuJoCoOptions(imd=imd, integrator="RK4")
        runs[imd] = MuJoCoSimulator(p, "imd", c, ref, opts).run(20.0)
    damper, hard, pair = runs["damper"], runs["frictionloss"], runs["pair"]
    assert damper.ok and hard.ok and pair.ok
    assert np.max(np.abs(pair.yaw - hard.yaw)) < 1e-3  # a thousandth of the damper's lag
    assert pair.residual("imd_rate").max() < 1e-7  # measured ~2e-9 rad/s
    model = build_model(p, "imd", imd="damper")
    kv = -model.actuator_biasprm[model.actuator(N.IMD_DAMPER).id, 2]
    late = damper.times >= 15.0
    yaw_rate = np.mean(hard.yaw_rate[late])
    predicted = p.I_b[2] * abs(yaw_rate) / kv
    lag = np.abs(damper.yaw[late] - hard.yaw[late])
    assert lag.mean() == pytest.approx(predicted, rel=0.15)
    assert np.mean(damper.yaw_rate[late]) == pytest.approx(yaw_rate, rel=2e-3)
    # its slip is the damper's torque over kv, and the other constraints hold as in the hard form
    assert damper.residual("imd_rate").max() < 0.2  # measured 0.05 rad/s
    assert damper.residual("slip_speed").max() < 1e-6
    assert damper.residual("ball_yaw_rate").max() < 1e-4


def test_cli_mujoco_engine_and_export(tmp_path):
    from ballbot.cli.app import main

    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--engine",
                "mujoco",
                "--variant",
                "ball_yaw",
                "--controller",
                "pd",
                "--t-setup",
                "1",
                "--settle",
                "1",
                "--period",
                "2",
                "--duration",
                "4",
                "--integrator",
                "implicitfast",
                "--timestep",
                "0.002",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["engine"] == "mujoco" and summary["options"]["timestep"] == 0.002
    assert set(summary["residuals_max"]) == {
        "slip_speed",
        "ball_yaw_rate",
        "imd_rate",
        "penetration",
    }
    params = tmp_path / "p.toml"
    params.write_text("m_b = 40.0\nl = 0.5\n")
    assert (
        main(["mjcf", "--variant", "imd", "--params", str(params), "--out", str(tmp_path / "x")])
        == 0
    )
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "x" / "scene_imd.xml"))
    assert model.body(N.ROBOT_BODY).mass[0] == 40.0
    assert model.body(N.ROBOT_BODY).pos[2] == pytest.approx(0.5)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    assert data.nefc > 0 and np.max(np.abs(data.qacc)) < 1e-6  # exported home is in equilibrium


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--engine", "mujoco", "--variant", "damped"], "models the variants ball_yaw, imd"),
        (["--engine", "mujoco", "--rtol", "1e-6"], "--rtol does not apply"),
        (["--timestep", "0.001"], "--timestep does not apply to --engine standalone"),
        (["--engine", "mujoco", "--imd", "frictionloss"], "--imd applies to --variant imd"),
        (["--engine", "mujoco", "--integrator", "leapfrog"], "invalid choice"),
    ],
)
def test_cli_engine_flag_errors(tmp_path, capsys, flags, message):
    from ballbot.cli.app import main

    with pytest.raises(SystemExit) as info:
        main(["simulate", "--out", str(tmp_path / "o"), "--quiet", *flags])
    assert info.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# -- free-body form ------------------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_freebody_file_is_named(variant):
    robot = ET.parse(xml_path(variant, scene=False, form="freebody")).getroot()
    joints = {e.get("name") for e in robot.iter("freejoint")}
    assert joints == {N.BALL_FREE, N.ROBOT_FREE}
    assert [e.get("name") for e in robot.find("equality")] == [N.JOINT_EQUALITY]
    sites = {e.get("name") for e in robot.find("worldbody").iter("site")}
    assert {N.BALL_SITE, N.JOINT_SITE} <= sites


def test_freebody_torques_and_damping_act_as_in_the_tree():
    """Site transmission with refsite: +R_b u on the robot, −R_b u on the ball; the ball's D_v
    as three affine actuators: −D_v ω_r."""
    p = dataclasses.replace(BallbotParams.thesis(), D_v=1.3)
    model = build_model(p, "ball_yaw", form="freebody")
    smap = state_map(model)
    data = mujoco.MjData(model)
    _, (x,) = consistent_states("ball_yaw", np.random.default_rng(2), 1)
    smap.set_state(data, x)
    u = np.array([3.0, -1.5, 0.7])
    data.ctrl[:] = smap.ctrl(u)
    mujoco.mj_forward(model, data)
    k = smap.velocities(data.qpos, data.qvel)
    tau_w = quat.to_matrix(x[6:10]) @ u
    expected = np.zeros(model.nv)
    ball, robot = model.body(N.BALL_BODY).id, model.body(N.ROBOT_BODY).id
    mujoco.mj_applyFT(model, data, np.zeros(3), tau_w, data.xipos[robot], robot, expected)
    mujoco.mj_applyFT(
        model, data, np.zeros(3), -tau_w - p.D_v * k.w_r, data.xipos[ball], ball, expected
    )
    assert np.allclose(data.qfrc_actuator, expected, atol=1e-10)


def test_freebody_mapping_dynamics_and_closed_loop():
    """Round trip exact; instantaneous dynamics within 2κ (κ ≈ 4e-3: the joint equality is a
    soft constraint too); Fig 4.3 for 10 s agrees with the tree form."""
    rng = np.random.default_rng(4)
    model = build_model(None, "ball_yaw", form="freebody")
    smap = state_map(model)
    data = mujoco.MjData(model)
    m, cases = random_states("ball_yaw", rng, 10)
    for x, tau in cases:
        assert (
            np.max(np.abs(smap.to_thesis(*smap.from_thesis(x)) - x) / np.maximum(1, np.abs(x)))
            < 1e-12
        )
        smap.set_state(data, x)
        data.ctrl[:] = smap.ctrl(tau)
        mujoco.mj_forward(model, data)
        kappa = softness(model, data)
        force, _, _ = smap.ball_contact(data)
        u = m.solve(x, tau)
        assert np.linalg.norm(force - u.F_r) <= 2 * kappa * np.linalg.norm(data.efc_force)
        assert (
            np.linalg.norm(smap.accelerations(data)["wdot_b"] - u.wdot_b)
            <= 2 * kappa * np.linalg.norm(u.wdot_b) + 1e-6
        )
    p = BallbotParams.thesis()
    ref = CircleReference(np.radians(10.0), 5.0, 5.0)
    runs = {}
    for form in ("tree", "freebody"):
        c = make_controller("id3d", SpatialModel(p, "ball_yaw"), Gains(1000, 200, 100, 50))
        runs[form] = MuJoCoSimulator(p, "ball_yaw", c, ref, MuJoCoOptions(form=form)).run(10.0)
    tree, free = runs["tree"], runs["freebody"]
    assert free.ok and free.residual_names[-1] == "joint_gap"
    assert free.residual("joint_gap").max() < 1e-6  # measured 9e-8 m
    assert np.max(np.abs(tree.attitude - free.attitude)) < 1e-5  # measured ~3e-8 rad
    assert np.linalg.norm(tree.p_r[-1] - free.p_r[-1]) < 1e-5  # measured 3e-7 m
    for imd in ("frictionloss", "pair"):
        with pytest.raises(TwinError, match=r"free-body IMD exists with its file.s damper only"):
            build_model(None, "imd", imd=imd, form="freebody")


# -- the fast scenes ----------------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_the_fast_scene_is_the_robot_file_under_mujocos_defaults_at_rk4_5_ms(variant):
    """scene*_fast.xml: the robot file unchanged, every physics option MuJoCo's default except
    RK4 at 5 ms, and the home keyframe at this step's static penetration (MuJoCo raises the
    ball contact's 2 ms time constant to 2 dt, so it differs from scene.xml's)."""
    fast = mujoco.MjModel.from_xml_path(str(xml_path(variant).parent / N.FAST_FILES[variant]))
    scene = mujoco.MjModel.from_xml_path(str(xml_path(variant)))
    default = mujoco.MjModel.from_xml_string("<mujoco/>").opt
    assert fast.opt.timestep == N.FAST_TIMESTEP
    assert fast.opt.integrator == getattr(mujoco.mjtIntegrator, f"mjINT_{N.FAST_INTEGRATOR}")
    for name in ("cone", "impratio", "solver", "iterations", "tolerance", "noslip_iterations",
                 "ls_iterations", "jacobian", "ccd_tolerance"):  # fmt: skip
        assert getattr(fast.opt, name) == getattr(default, name), name
    for field in ("body_mass", "body_inertia", "geom_size", "geom_friction", "geom_solref",
                  "geom_solimp", "dof_damping", "actuator_gear", "pair_solref"):  # fmt: skip
        assert np.array_equal(getattr(fast, field), getattr(scene, field)), field
    built = build_model(None, variant, option_set="fast")
    assert np.allclose(fast.key_qpos, built.key_qpos, atol=1e-15)
    data = mujoco.MjData(fast)
    mujoco.mj_resetDataKeyframe(fast, data, 0)
    mujoco.mj_forward(fast, data)
    assert data.nefc > 0 and np.max(np.abs(data.qacc)) < 1e-6  # in equilibrium, in contact


@pytest.mark.parametrize(("variant", "amplitude", "period"),
                         [("ball_yaw", 10.0, 5.0), ("imd", 10.0, 5.0), ("imd", 10.0, 20.0)])
def test_the_fast_scene_holds_the_standalone_model_to_half_a_percent(variant, amplitude, period):
    """The fast scene's promise (mjcf/README.md): Fig 4.3's circle and the IMD's hardest grid
    point (A 10°, T 20 s), 60 s each, 3D inverse dynamics, within 0.5 % of the standalone model
    in steady speed, radius and (IMD) yaw rate. Measured: at most 0.15 % (the IMD's yaw rate at
    T 20 s); the ball-yaw body's yaw rate, zero by symmetry, within 1e-6 rad/s."""
    from ballbot.validation.scenarios import Scenario, run_scenario

    base = Scenario("fast/standalone", variant=variant, amplitude_deg=amplitude, period=period)
    ref = run_scenario(base)["steady"]
    got = run_scenario(base.with_(name="fast/mujoco", engine="mujoco",
                                  mujoco_option_set="fast"))["steady"]  # fmt: skip
    for key in ("speed_mps", "radius_m"):
        assert got[key] == pytest.approx(ref[key], rel=5e-3), key
    if variant == "imd":
        assert got["yaw_rate_radps"] == pytest.approx(ref["yaw_rate_radps"], rel=5e-3)
    else:
        assert abs(got["yaw_rate_radps"] - ref["yaw_rate_radps"]) < 1e-6


# -- MJX -----------------------------------------------------------------------------------------


@pytest.mark.slow
def test_mjx_engine_follows_the_cpu_twin_on_the_mjx_scene(tmp_path):
    """``simulate --engine mjx`` (float32 MJX, jitted mjx.step) against ``--engine mujoco
    --option-set mjx`` (float64 CPU, the same scene and options): the same closed loop for 0.5 s
    of the line manoeuvre (Fig 3.3's reference). float32 round-off (~1e-7 relative) in a loop
    that tilts the body by 0.19 rad: measured 5.2e-7 rad apart, 1e-4 rad allowed."""
    from ballbot.cli.app import main

    flags = ["--variant", "imd", "--controller", "pd", "--reference", "line", "--period", "2"]
    flags += ["--duration", "0.5", "--sample-rate", "20", "--quiet"]
    runs = {}
    for engine in ("mjx", "mujoco"):
        extra = ["--option-set", "mjx"] if engine == "mujoco" else []
        out = tmp_path / engine
        code = main(["simulate", "--engine", engine, *extra, *flags, "--out", str(out)])
        assert code == 0, engine
        runs[engine] = Trajectory.load(out / "trajectory.npz")
    mjx, cpu = runs["mjx"], runs["mujoco"]
    assert mjx.metadata["engine"] == "mjx" and mjx.metadata["mjx"]["dtype"] == "float32"
    assert mjx.metadata["options"]["option_set"] == "mjx"
    assert len(mjx) == len(cpu) == 11
    assert np.max(np.abs(mjx.attitude - cpu.attitude)) < 1e-4
    assert np.max(np.abs(mjx.attitude)) > 1e-3  # it did move


@pytest.mark.parametrize("form", ["tree", "freebody"])
@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_an_exported_robot_ignores_an_including_scenes_defaults(tmp_path, variant, form):
    """``export`` keeps the shipped files' immunity to an including scene's ``main`` class
    (``MjSpec.to_xml`` alone drops every value equal to MuJoCo's default, and then a hostile
    scene changed ~270 arrays of the exported robot): the kugle robot exported and included
    into tests/test_mjcf_defaults.py's hostile scene equals it in a neutral one, array by
    array."""
    import test_mjcf_defaults as D

    robot, _ = export(BallbotParams.named("kugle"), variant, tmp_path, form=form)
    assert D.differences(D.scene(robot), D.scene(robot, D.HOSTILE), D.robot_names(robot)) == []


def _motor_ranges(model):
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in N.MOTORS]
    ids = [i for i in ids if i >= 0]
    return model.actuator_ctrllimited[ids], model.actuator_ctrlrange[ids]


@pytest.mark.parametrize("scene", sorted(p.name for p in xml_path().parent.glob("scene*.xml")
                                         if "rollers" not in p.name and "omni" not in p.name))
def test_every_shipped_torque_motor_stops_at_the_parameter_sets_limit(scene):
    """The body-torque motors of every shipped ideal scene are limited to ±50 N m, Table 3.3's
    ``body_torque_limit`` (an assumption, documented in the files and model.controllers), so a
    Gymnasium ``MujocoEnv`` around the file as it is gets a real action space."""
    from ballbot.model.controllers import THESIS_TORQUE_LIMIT, body_torque_limit

    assert body_torque_limit(BallbotParams.thesis()) == THESIS_TORQUE_LIMIT == 50.0
    model = mujoco.MjModel.from_xml_path(str(xml_path().parent / scene))
    limited, ranges = _motor_ranges(model)
    assert len(limited) in (2, 3) and limited.all()
    assert np.array_equal(ranges, [[-50.0, 50.0]] * len(limited))


def test_the_exporter_scales_the_limit_and_the_twin_lifts_it(tmp_path):
    """``ballbot mjcf`` writes another robot's limit, 50 N m × its m_b g l over Table 3.3's
    (kugle: 66.8 against 349.7 N m, so 9.555 N m; written to the exporter's six digits, hence
    the 1e-5); the twin of a run sets the controller's own
    limit, or none (the thesis's robot has no limit: a clamp there would bend every
    comparison whose torque passes 50 N m)."""
    kugle = BallbotParams.named("kugle")
    export(kugle, "ball_yaw", tmp_path)
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))
    expected = 50.0 * (kugle.m_b * kugle.g * kugle.l) / (51.66 * 9.81 * 0.69)
    assert np.allclose(_motor_ranges(model)[1], [[-expected, expected]] * 3, rtol=1e-5)
    assert abs(expected - 9.555) < 1e-3
    ref = CircleReference(np.radians(5.0), 5.0, 5.0)
    for limit in (None, 20.0):
        plant = SpatialModel(BallbotParams.thesis(), "ball_yaw")
        ctrl = make_controller("pd", plant, Gains(1000.0, 200.0), torque_limit=limit)
        sim = MuJoCoSimulator(BallbotParams.thesis(), "ball_yaw", ctrl, ref)
        limited, ranges = _motor_ranges(sim.model)
        assert limited.all() == (limit is not None) and limited.any() == (limit is not None)
        if limit is not None:
            assert np.array_equal(ranges, [[-20.0, 20.0]] * 3)
