"""The drive between body and ball (model/drive.py, docs/design.md §3.1): its maps, its inertia in
the equations of motion, and the geometries it refuses.

Physics first (the reduction to the thesis model, the power balance, the planar reduction of
the linearization), then the maps' round trips, then a cross-check against the peer's own model
(Kugle-MATLAB)."""

import json
import math

import numpy as np
import pytest

from ballbot.cli.app import main
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.drive import Contact, Drive, DriveError, imd_rollers, omni, resolve_drive
from ballbot.validation.checks import random_states

#: Kugle V1's drive (model/robots/kugle.toml's [drive]; Kugle-MATLAB's Constants_Kugle.m)
KUGLE_JW = 0.0031946
KUGLE = omni(45.0, 0.05, KUGLE_JW, 13 / 3)
IMPLEMENTATIONS = ("python", "compiled")  # the build is part of the install (tests/test_fast.py)


def _kugle(**overrides):
    return BallbotParams.named("kugle").with_overrides(overrides)


def _drive_for(variant, inertia=KUGLE_JW):
    if variant == "imd":
        return imd_rollers(45.0, 0.03, inertia, 5.0)
    return omni(45.0, 0.05, inertia, 13 / 3)


# -- the equations of motion ---------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["damped", "ball_yaw", "imd"])
def test_without_wheel_inertia_the_drive_is_the_thesis_model(variant):
    """J_w = 0 is the thesis's ideal torque to the last bit; J_w → 0 approaches it linearly
    (the drive's term is linear in J_d)."""
    p = _kugle()
    _, cases = random_states(variant, np.random.default_rng(7), 4, p)
    ideal = SpatialModel(p, variant)
    massless = SpatialModel(p, variant, drive=_drive_for(variant, 0.0))
    small = [SpatialModel(p, variant, drive=_drive_for(variant, j)) for j in (1e-9, 1e-6)]
    for x, tau in cases:
        tau = tau[: ideal.n_inputs]
        exact = ideal.derivative(x, tau)
        assert np.array_equal(massless.derivative(x, tau), exact)
        d9, d6 = (np.max(np.abs(s.derivative(x, tau) - exact)) for s in small)
        assert 0 < d9 < 1e-6 * np.max(np.abs(exact))
        assert d6 / d9 == pytest.approx(1000, rel=1e-3)  # linear in J_w


@pytest.mark.parametrize("implementation", IMPLEMENTATIONS)
@pytest.mark.parametrize("variant", ["unconstrained", "damped", "ball_yaw", "imd"])
def test_the_power_balance_holds_with_the_drive(variant, implementation):
    """dE/dt = (R_b τ_b) · (ω_b − ω_r) − D_v (ω_r,x² + ω_r,y²), with E including the wheels'
    ½ ω_relᵀ J_d ω_rel: the constraint forces do no work and the drive's inertial torques only
    move energy between body, ball and wheels. dE/dt by a central difference along ẋ
    (h = 1e-6 s: O(h²) ≈ 1e-12 relative; measured ≤ 1e-8 of the terms' scale)."""
    p = _kugle()
    model = SpatialModel(p, variant, implementation, drive=_drive_for(variant))
    _, cases = random_states(variant, np.random.default_rng(3), 6, p)
    h = 1e-6
    for x, tau in cases:
        tau = tau[: model.n_inputs]
        dx = model.derivative(x, tau)
        rate = (model.energy(x + h * dx) - model.energy(x - h * dx)) / (2 * h)
        k = model.kinematics(x)
        tau3 = np.r_[tau, 0.0][:3]
        power = (k.R_b @ tau3) @ (k.w_b - k.w_r) - model.damping * (k.w_r[0] ** 2 + k.w_r[1] ** 2)
        scale = abs(k.R_b @ tau3) @ (abs(k.w_b) + abs(k.w_r)) + 1.0
        assert rate == pytest.approx(power, abs=1e-8 * scale), (rate, power)
    # without the wheels' energy in E the balance fails: the term is needed
    x, tau = cases[0]
    k = model.kinematics(x)
    w_rel = k.w_r - k.w_b
    assert 0.5 * w_rel @ k.J_dw @ w_rel > 1e-3


@pytest.mark.parametrize("variant", ["ball_yaw", "imd"])
def test_the_compiled_drive_is_the_python_drive(variant):
    p = _kugle()
    drive = _drive_for(variant)
    py = SpatialModel(p, variant, "python", drive=drive)
    c = SpatialModel(p, variant, "compiled", drive=drive)
    _, cases = random_states(variant, np.random.default_rng(11), 5, p)
    for x, tau in cases:
        a, b = py.derivative(x, tau[: py.n_inputs]), c.derivative(x, tau[: py.n_inputs])
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(a))
        assert c.energy(x) == pytest.approx(py.energy(x), rel=1e-13)


def _planar_pole(p, I_tilt, J):
    """The unstable pole of the planar ballbot with a drive inertia J on the relative rate
    (φ̇ − θ̇): T = ½ ((m_r + m_b) r² + I_r) φ̇² + m_b r l φ̇ θ̇ + ½ (m_b l² + I) θ̇² + ½ J (φ̇ − θ̇)²,
    V = m_b g l cos θ; det(M s² + K) = 0 with K = diag(0, −m_b g l)."""
    mb, mr, r, l, Ir, g = p.m_b, p.m_r, p.r, p.l, p.I_r, p.g
    M = np.array([[(mr + mb) * r * r + Ir + J, mb * r * l - J],
                  [mb * r * l - J, mb * l * l + I_tilt + J]])  # fmt: skip
    return math.sqrt(mb * g * l * M[0, 0] / np.linalg.det(M))


def test_the_linearization_with_the_drive_reduces_to_the_planar_model():
    """Undamped, the 3D model's linearization with the omniwheels has each tilt axis's unstable
    pole of the planar model with J = J_w (r/r_w)² · 3/2 cos² α, derived here from its own
    Lagrangian: the drive's term, linearized, is the planar relative-rate inertia (to the
    linearization's ~1e-9)."""
    p = _kugle(D_v=0.0)
    J = KUGLE_JW * (p.r / 0.05) ** 2 * 1.5 * math.cos(math.radians(45.0)) ** 2
    assert KUGLE.inertia(p.r)[0, 0] == pytest.approx(J, rel=1e-14)
    for drive, j in ((None, 0.0), (KUGLE, J)):
        poles = np.sort(SpatialModel(p, "ball_yaw", drive=drive).linearize().eigenvalues.real)
        expected = sorted(_planar_pole(p, I, j) for I in p.I_b[:2])
        assert poles[-2:] == pytest.approx(expected, rel=1e-7)


def test_the_drive_inertia_lowers_kugles_unstable_pole_as_the_peers_model_does():
    """Cross-check against Kugle-MATLAB's own model, run in Octave with its J_w = 0.0031946 kg m²
    (the workbench's issue on drive-level ballbots): the unstable pole is 6.1 % lower with J_w
    than without at the workbench's kugle inertias, 2.4 % lower at the peer's (its ball-centre
    tensor's diagonal used as the COM inertia). Both with the peer's negligible damping (its Bvk
    as a rolling damping, 1.66e-5 N m s/rad). Tolerance: the peer's figures are quoted to 0.1 %
    and its model adds motor and body friction of 0.001 that this one does not have."""
    for inertia, shift in (((1.30640, 1.29465, 0.100218), -0.061), ((4.173, 4.161, 0.100), -0.024)):
        p = _kugle(D_v=1.66e-5, I_b=inertia)
        without = max(SpatialModel(p, "ball_yaw").linearize().eigenvalues.real)
        withj = max(SpatialModel(p, "ball_yaw", drive=KUGLE).linearize().eigenvalues.real)
        assert (withj - without) / without == pytest.approx(shift, abs=0.0005)


# -- the maps ------------------------------------------------------------------------------------


def test_the_motor_torque_map_round_trips_and_keeps_the_power():
    """τ_b → τ_m → τ_b is exact for three wheels and for four (least squares: the smallest
    motor torques, orthogonal to what produces no torque), and for the IMD's two driven rollers
    in τ_x, τ_y. The motors' power Σ τ_m G φ̇ is the power of τ_b, −τ_b · ω_rel (D.1, D.2)."""
    r = 0.129
    rng = np.random.default_rng(5)
    four = omni(40.0, 0.06, 1e-3, 5.0, azimuths_deg=(0.0, 90.0, 180.0, 270.0))
    for drive, n in ((KUGLE, 3), (four, 3), (imd_rollers(50.0, 0.03), 2)):
        A = drive.torque_matrix(r)
        for _ in range(5):
            tau_b = rng.normal(size=3) * 10
            tau_m = drive.motor_torques(tau_b, r, n)
            assert drive.body_torque(tau_m, r)[:n] == pytest.approx(tau_b[:n], abs=1e-12)
            null = np.linalg.svd(A[:n])[2][n:]  # motor torques that give no torque
            assert np.allclose(null @ tau_m, 0.0, atol=1e-12)
            w_rel = rng.normal(size=3)
            gears = np.array([c.gear for c in drive.driven])
            rates = drive.wheel_rates(w_rel, r)[[c.driven for c in drive.contacts]]
            power = tau_m @ (gears * rates)
            assert power == pytest.approx(-drive.body_torque(tau_m, r) @ w_rel, rel=1e-12)
    # the IMD's rollers sense no relative yaw and produce no τ_z
    rollers = imd_rollers(45.0, 0.03, 1e-4)
    assert np.allclose(rollers.torque_matrix(r)[2], 0.0)
    assert rollers.inertia(r)[2, 2] == 0.0


@pytest.mark.parametrize(
    "drive, variant, why",
    [
        (lambda: omni(0.0, 0.05), "ball_yaw", "x-y plane"),
        (lambda: omni(90.0, 0.05), "ball_yaw", "parallel"),
        (lambda: omni(45.0, 0.05, azimuths_deg=(0.0, 180.0)), "ball_yaw", "2 driven wheels"),
        (lambda: omni(45.0, 0.05, azimuths_deg=(0.0, 0.0, 120.0)), "ball_yaw", "same point"),
        (lambda: imd_rollers(45.0, 0.03), "ball_yaw", "2 driven wheels"),
        (lambda: omni(90.0, 0.05), "imd", "parallel"),
    ],
)
def test_a_drive_that_cannot_produce_every_torque_is_refused(drive, variant, why):
    with pytest.raises(DriveError, match=why):
        SpatialModel(_kugle(), variant, drive=drive())


def test_the_imd_rollers_drive_the_imd():
    m = SpatialModel(_kugle(), "imd", drive=imd_rollers(45.0, 0.03, 1e-4))
    assert m.n_inputs == 2 and m.drive_inertia[0, 0] > 0


def test_a_malformed_contact_is_refused():
    with pytest.raises(DriveError, match="not tangent"):
        Contact((0, 0, 1), (0, 0, 1), 0.05)
    with pytest.raises(DriveError, match="radius must be positive"):
        Contact((0, 0, 1), (1, 0, 0), 0.0)
    with pytest.raises(DriveError, match="inertia must be non-negative"):
        Contact((0, 0, 1), (1, 0, 0), 0.05, -1.0)
    with pytest.raises(DriveError, match="at least one contact"):
        Drive("omni", ())


def test_the_kugle_set_records_its_drive():
    drive = resolve_drive("omni", "kugle")
    # the geometry and inertia of the model; the motors' limit and the wheel's mass, which only
    # the drive-level MJCF uses, from Constants_Kugle.m too
    assert drive.contacts == KUGLE.contacts
    assert (drive.motor_limit, drive.wheel_mass) == (pytest.approx(30.5e-3 * 15), 0.270)
    assert resolve_drive("ideal", "kugle") is None
    with pytest.raises(DriveError, match="record no drive"):
        resolve_drive("omni", "thesis")
    with pytest.raises(DriveError, match="'omni' drive"):
        resolve_drive("imd-rollers", "kugle")


# -- the command line -----------------------------------------------------------------------------


def test_linearize_takes_the_drive(tmp_path, capsys):
    out = tmp_path / "lin.json"
    assert main(["linearize", "--params", "kugle", "--drive", "omni", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "drive: omni" in text and "without the drive's inertia" in text
    record = json.loads(out.read_text())
    assert record["drive"]["kind"] == "omni" and len(record["drive"]["contacts"]) == 3
    p = _kugle()
    pole = max(SpatialModel(p, "ball_yaw", drive=KUGLE).linearize().eigenvalues.real)
    assert max(e[0] for e in record["eigenvalues"]) == pytest.approx(pole, rel=1e-12)
    ideal = max(SpatialModel(p, "ball_yaw").linearize().eigenvalues.real)
    assert record["unstable_pole_without_drive_inertia"] == pytest.approx(ideal, rel=1e-12)


@pytest.mark.parametrize(
    "table, why",
    [
        ('kind = "omni"\nzenith_deg = 0.0\nwheel_radius = 0.05\n', "x-y plane"),
        ('kind = "omni"\nzenith_deg = 45.0\nwheel_radius = 0.05\nazimuths_deg = [0.0, 90.0]\n',
         "2 driven wheels"),
        ('kind = "omni"\nzenith_deg = 45.0\nwheel_radius = -0.05\n', "radius must be positive"),
        ('kind = "omni"\nzenith_deg = 45.0\nwheels = 3\nwheel_radius = 0.05\n', "unknown key"),
        ('kind = "mecanum"\n', "kind must be one of"),
    ],
)
def test_a_bad_drive_on_the_command_line_exits_2(tmp_path, capsys, table, why):
    path = tmp_path / "robot.toml"
    path.write_text("m_b = 20.0\n\n[drive]\n" + table)
    with pytest.raises(SystemExit) as info:
        main(["linearize", "--params", str(path), "--drive", "omni"])
    err = capsys.readouterr().err
    assert info.value.code == 2 and why in err and "Traceback" not in err


def test_the_wheel_rates_follow_the_balls_rotation():
    """(D.1) by its definition: a ball turning about the first wheel's axis w_1 relative to the
    body moves its surface at the contact along t_1 at r |ω|, and the rim (radius r_w) keeps up
    at φ̇ = (r / r_w) |ω|."""
    r = 0.129
    c = KUGLE.contacts[0]
    w = 2.0 * c.axis
    surface = np.cross(w, r * np.asarray(c.normal))
    assert surface @ np.asarray(c.direction) == pytest.approx(np.linalg.norm(surface))
    assert KUGLE.wheel_rates(w, r)[0] == pytest.approx(r / 0.05 * 2.0)


def test_the_motors_saturate_at_their_limit():
    """Drive.saturate: within the limit, τ_b itself, bit for bit; beyond it, every motor's
    torque is clipped to ±motor_limit and mapped back (D.2), and the torque delivered is that
    of the clipped motors, no more (kugle's omni drive, 0.4575 N m at the motor)."""
    drive = resolve_drive("omni", "kugle")
    r = BallbotParams.named("kugle").r
    limit = drive.motor_limit
    rng = np.random.default_rng(5)
    for _ in range(20):
        tau = rng.normal(size=3)
        motors = drive.motor_torques(tau, r)
        small = tau * (0.99 * limit / np.max(np.abs(motors)))
        assert np.array_equal(drive.saturate(small, r), small)
        big = tau * (3.0 * limit / np.max(np.abs(motors)))
        got = drive.saturate(big, r)
        delivered = drive.motor_torques(got, r)
        assert np.max(np.abs(delivered)) == pytest.approx(limit, rel=1e-12)
        assert np.allclose(delivered, np.clip(drive.motor_torques(big, r), -limit, limit),
                           rtol=0, atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("implementation", ["compiled", "python"])
def test_a_standalone_run_with_the_drive_saturates_its_motors(implementation):
    """The standalone model with kugle's drive, pushed hard (1 rad/s of tilt rate): the torques
    the plant received never ask a motor for more than its limit, though the controller asks
    for more than twice it; the compiled loop's saturation (model/_core.c) is Drive.saturate's
    (the two loops' runs agree to the integrator's tolerance)."""
    from ballbot.model.controllers import make_controller
    from ballbot.model.references import make_reference
    from ballbot.model.simulation import SimulationOptions, StandaloneSimulator

    params, drive = BallbotParams.named("kugle"), resolve_drive("omni", "kugle")
    runs = {}
    for impl in ("compiled", "python"):
        model = SpatialModel(params, "ball_yaw", impl, drive=drive)
        controller = make_controller("id3d", model)
        sim = StandaloneSimulator(model, controller, make_reference("upright", 0.0, 1.0, 0.0),
                                  SimulationOptions(sample_rate=1000.0))  # fmt: skip
        assert sim.implementation == impl
        x0 = model.consistent_state([1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        runs[impl] = sim.run(0.5, x0)
        asked = controller.torque(sim.measurement(x0, 0.0), sim.reference(0.0))
        assert np.max(np.abs(drive.motor_torques(asked, params.r))) > 2.0 * drive.motor_limit
    traj = runs[implementation]
    assert traj.metadata["status"] == "ok"
    motors = np.array([drive.motor_torques(t, params.r) for t in traj.tau_b])
    assert np.max(np.abs(motors)) == pytest.approx(drive.motor_limit, rel=1e-9)
    # the same run either way: the compiled loop is scipy's RK45 (rtol 1e-5) on the same
    # right-hand side; they part only by round-off, which the step control can amplify
    assert np.max(np.abs(runs["compiled"].q_b - runs["python"].q_b)) < 1e-6
