"""The drive-level MJCF twin (mjcf/drive.py): omniwheels and the IMD's rollers with passive
rollers on stock MuJoCo. Physics first (the body is the parameter set's, the rest state is at
rest, the wheels roll on the ball as the drive's map says), then the shipped files are what the
exporter writes, then the command line runs every controller on the drive."""

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ballbot.mjcf import names as N
from ballbot.mjcf.drive import build_drive_model, export_drive, preload, variant_of
from ballbot.mjcf.mapping import state_map
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.drive import resolve_drive

MJCF = Path(__file__).resolve().parents[1] / "mjcf"
#: the command line, as a user runs it (the installed entry point)
CLI = [sys.executable, "-c", "from ballbot.cli.entry import main; import sys; sys.exit(main())"]
SETS = {"omni": "kugle", "imd-rollers": "cmu"}


@pytest.fixture(scope="module", params=sorted(SETS))
def twin(request):
    kind = request.param
    params = BallbotParams.named(SETS[kind])
    drive = resolve_drive(kind, SETS[kind])
    return params, drive, build_drive_model(params, drive)


def test_the_body_with_its_wheels_is_the_parameter_sets(twin):
    """Wheels and rollers locked, the robot's tree is m_b with its COM at l above the ball
    centre and I_b about it (what the state map reads), to round-off."""
    params, _, model = twin
    layout = state_map(model).layout
    assert layout.m_b == pytest.approx(params.m_b, rel=1e-12)
    assert np.allclose(layout.I_b, np.diag(params.I_b), atol=1e-9 * max(params.I_b))
    assert np.allclose(layout.lever_b, [0.0, 0.0, params.l], atol=1e-12)


def test_the_home_keyframe_is_at_rest(twin):
    """Upright at rest the wheels sit on the ball at their preload: every acceleration is below
    1e-2 (measured 5e-4 for kugle's; an unseated wheel gives ~10² and a missing ipos 10²)."""
    params, drive, model = twin
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    assert np.max(np.abs(data.qacc)) < 1e-2
    force = np.zeros(6)
    on_rollers = []
    for i in range(data.ncon):
        c = data.contact[i]
        if model.geom(c.geom2).name.startswith("ballbot_roller"):
            mujoco.mj_contactForce(model, data, i, force)
            on_rollers.append(force[0])
    assert len(on_rollers) == len(drive.contacts)  # one roller of each wheel touches
    # the spring's preload plus the weight of the wheel and its rollers along its slide
    wheel = model.body(N.WHEEL_BODY.format(0)).id
    carried = (
        model.body_subtreemass[wheel] * params.g * np.array([c.normal[2] for c in drive.contacts])
    )
    assert np.allclose(on_rollers, preload(params, drive) + carried, rtol=1e-3)


def test_the_wheels_roll_on_the_ball_as_the_drive_map_says(twin):
    """Motor torques for a body torque, 0.4 s from rest (the wheels pass two roller
    transitions). Over the run each wheel turns by ∫ S_i ω_rel dt (D.1) to 0.3 % of its angle
    (measured: 0.125 % kugle, 0.093 % cmu: the slip of the transitions), and at each step its
    rate is S_i ω_rel to 5 % (measured peaks 2.8 % and 2.1 %, at the transitions; ~0 between
    them). A wrong hinge direction is off by 200 %, a freely slipping roller by tens of %. And
    the ball turns against the body torque, −τ_b on the ball (D.2)."""
    params, drive, model = twin
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    tau_b = np.array([1.0, -0.6, 0.4 if variant_of(drive) == "ball_yaw" else 0.0])
    smap = state_map(model, drive)
    data.ctrl[:] = smap.ctrl(tau_b)
    hinges = [model.joint(N.WHEEL_JOINT.format(i)) for i in range(len(drive.contacts))]
    angle0 = np.array([data.qpos[h.qposadr[0]] for h in hinges])
    dt = model.opt.timestep
    integral, peak = np.zeros(len(hinges)), 0.0
    for _ in range(400):
        w_before = -smap.velocities(data.qpos, data.qvel).relative_rate_b
        mujoco.mj_step(model, data)
        w_rel = -smap.velocities(data.qpos, data.qvel).relative_rate_b
        integral += 0.5 * dt * drive.wheel_rates(w_before + w_rel, params.r)  # trapezoid
        rates = np.array([data.qvel[h.dofadr[0]] for h in hinges])
        expected = drive.wheel_rates(w_rel, params.r)
        peak = max(peak, float(np.max(np.abs(rates - expected)) / np.max(np.abs(expected))))
    turned = np.array([data.qpos[h.qposadr[0]] for h in hinges]) - angle0
    assert np.max(np.abs(turned)) > 0.5  # rad: past two roller transitions (30° apart)
    assert np.max(np.abs(turned - integral)) < 3e-3 * np.max(np.abs(turned))
    assert peak < 5e-2
    assert float(w_rel[:2] @ tau_b[:2]) < 0.0


@pytest.mark.parametrize("kind", sorted(SETS))
def test_the_shipped_files_are_what_the_exporter_writes(kind, tmp_path):
    """mjcf/ballbot_omni.xml (kugle) and ballbot_imd_rollers.xml (cmu) and their scenes are
    ``ballbot mjcf --drive KIND --params SET``'s output, byte for byte."""
    params = BallbotParams.named(SETS[kind])
    written = export_drive(params, resolve_drive(kind, SETS[kind]), tmp_path)
    assert [p.name for p in written] == list(N.DRIVE_FILES[kind])
    for path in written:
        assert path.read_text() == (MJCF / path.name).read_text(), path.name


def test_a_plain_mujoco_user_loads_the_scene_and_reads_its_encoders():
    """No ballbot import needed: the scene compiles, has a motor per driven wheel with the
    parameter set's ctrlrange, and an angle sensor per wheel."""
    model = mujoco.MjModel.from_xml_path(str(MJCF / "scene_omni.xml"))
    names = [model.actuator(i).name for i in range(model.nu)]
    assert names == ["motor0", "motor1", "motor2"]
    assert np.allclose(model.actuator_ctrlrange, [[-0.4575, 0.4575]] * 3)
    assert np.allclose(model.actuator_gear[:, 0], 13.0 / 3.0, rtol=1e-15)
    sensors = [model.sensor(i).name for i in range(model.nsensor)]
    assert {"wheel0_angle", "wheel1_angle", "wheel2_angle"} <= set(sensors)


@pytest.mark.parametrize("controller", ("pd", "id25", "id3d", "lqr"))
def test_every_controller_balances_on_the_omni_drive(controller, tmp_path):
    """``ballbot simulate --engine mujoco --drive omni --params kugle`` with each controller:
    2 s upright from a 2° tilt, the run ends ok and the tilt comes back under 2°."""
    out = tmp_path / "run"
    done = subprocess.run(
        [*CLI, "simulate", "--engine", "mujoco", "--drive", "omni",
         "--params", "kugle", "--controller", controller, "--reference", "upright",
         "--initial-tilt", "2", "--duration", "2", "--out", str(out)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    traj = np.load(out / "trajectory.npz")
    q = traj["q_b"][-1]
    tilt = math.degrees(math.acos(min(1.0, 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2))))
    assert tilt < 2.0


def test_a_drive_the_command_cannot_build_is_refused(tmp_path):
    for args, why in (
        (["mjcf", "--drive", "omni", "--out", str(tmp_path / "a")], "record no drive"),
        (["mjcf", "--drive", "omni", "--params", "kugle", "--variant", "imd", "--out",
          str(tmp_path / "b")], "drives the ball_yaw variant"),
        (["simulate", "--engine", "mujoco", "--drive", "omni", "--params", "kugle",
          "--torque-limit", "5", "--duration", "1", "--out", str(tmp_path / "c")],
         "motors saturate"),
    ):  # fmt: skip
        done = subprocess.run([*CLI, *args], capture_output=True,
                              text=True, timeout=120)  # fmt: skip
        assert done.returncode == 2 and why in done.stderr, (args, done.stderr)
        assert "Traceback" not in done.stderr
        assert not any(tmp_path.iterdir())


def test_the_report_runs_each_drive_on_both_engines_and_the_ideal_robot():
    """validation/experiments/drives.py: not at the quick level; at the default level each
    shipped drive on the standalone model with the drive, on the drive-level twin, and the
    ideal robot standalone, with the set's own [drive] table (not the context's robot)."""
    from ballbot.model.params import drive_table
    from ballbot.validation.experiment import Context
    from ballbot.validation.experiments import drives

    def ctx(level):
        return Context(level=level, engines=("standalone", "mujoco"),
                       params=BallbotParams.thesis())  # fmt: skip

    assert drives.runs(ctx("quick")) == []
    runs = drives.runs(ctx("default"))
    assert [(r.scenario.engine, bool(r.scenario.drive)) for r in runs] == [
        ("standalone", True), ("mujoco", True), ("standalone", False)] * len(drives.CASES)  # fmt: skip
    for r, (name, kind, amplitude, period, _) in zip(runs[::3], drives.CASES, strict=True):
        assert r.scenario.drive == drive_table(name)[0] and r.scenario.drive["kind"] == kind
        assert r.scenario.ballbot_params == BallbotParams.named(name)
        assert (r.scenario.amplitude_deg, r.scenario.period) == (amplitude, period)
    # Fig 4.3's circle on both drives, and §4.3.5's steady-speed circle
    assert {(c[1], c[4]) for c in drives.CASES} >= {("omni", "fig4_3"), ("imd-rollers", "fig4_3"),
                                                   ("imd-rollers", "speed")}  # fmt: skip


def test_a_drive_changes_a_scenarios_key_and_no_drive_keeps_it():
    """The ideal scenarios keep the cache keys they had before drives existed; a drive (and
    each of its numbers) is part of the key."""
    from ballbot.model.params import drive_table
    from ballbot.validation.scenarios import Scenario, make_simulator

    table = drive_table("kugle")[0]
    plain = Scenario("a")
    assert plain.key() == Scenario("a", drive={}).key()
    with_drive = Scenario("a", drive=table)
    assert with_drive.key() != plain.key()
    assert Scenario("a", drive={**table, "inertia": 0.0}).key() != with_drive.key()
    sim = make_simulator(with_drive.with_(params={}, engine="standalone"))
    assert np.max(np.abs(sim.model.drive_inertia)) > 0


def test_the_drive_twins_balance_poles_are_the_standalone_models_with_the_drive():
    """mjd_transitionFD of each drive-level twin's whole state: its balance pole is the
    standalone model's with the drive to 1 % (validation/experiments/drives.py's tolerance;
    measured 0.15 % and 0.04 %), and moved from the ideal robot's by more than that (the drive's
    inertia: 3.6 % and 6.6 %). At MuJoCo's default ccd_tolerance the rollers' contacts do not
    follow small motions and the pole is 26 % and 29 % low: the scenes' ccd_tolerance matters."""
    from ballbot.validation.linearization import drive_balance_poles

    for kind, name in SETS.items():
        params, drive = BallbotParams.named(name), resolve_drive(kind, name)
        variant = variant_of(drive)
        want = np.max(SpatialModel(params, variant, drive=drive).linearize().eigenvalues.real)
        ideal = np.max(SpatialModel(params, variant).linearize().eigenvalues.real)
        got = drive_balance_poles(params, drive)[-1]
        assert abs(got / want - 1.0) < 1e-2, (kind, got, want)
        assert abs(ideal / want - 1.0) > 3e-2
        frozen = drive_balance_poles(params, drive, 1e-6, ccd_tolerance=1e-6)[-1]
        assert frozen / want - 1.0 < -0.2, (kind, frozen, want)
        scene = mujoco.MjModel.from_xml_path(str(MJCF / N.DRIVE_FILES[kind][1]))
        assert scene.opt.ccd_tolerance == 1e-10


def test_the_roller_transitions_are_measured():
    """validation/ripple.py on a short window of kugle's circle: the ripple is small against
    the signals it rides on, a roller slips by little, and no roller sinks into the ball by
    more than a millimetre (measured over a whole period: 0.14 mm)."""
    from ballbot.validation.ripple import roller_transitions

    found = roller_transitions(BallbotParams.named("kugle"), resolve_drive("omni", "kugle"),
                               5.0, 5.0, settle=4.0, window=1.0)  # fmt: skip
    assert found["status"] == "ok"
    f = found["figures"]
    assert f["steps"] == 1000 and f["mean_wheel_rate_radps"] > 1.0
    assert f["rate_ripple_rms_radps"] < 0.02 * f["rate_rms_radps"]
    assert 0.0 < f["slip_relative"] < 0.1
    assert 0.0 < f["penetration_max_m"] < 1e-3
    assert json.dumps(f, allow_nan=False)


def test_a_probed_drive_run_carries_its_roller_transitions_in_its_result(tmp_path):
    """Scenario.probe="ripple": the drive-level twin's own run records one period from its
    steady window's start (here t_setup 1 s + settle 1 s) and its cached result carries the
    figures and the plotted series (JSON, as the cache keeps it); a probe is part of the key.
    A probe on an ideal twin is refused."""
    from ballbot.model.params import drive_table
    from ballbot.validation.scenarios import Scenario, read_cached, run_scenario

    table, _ = drive_table("kugle")
    s = Scenario("probe/kugle", engine="mujoco", variant="ball_yaw", amplitude_deg=5.0,
                 period=1.0, t_setup=1.0, settle=1.0, duration=3.0,
                 params=BallbotParams.named("kugle").to_dict(), drive=dict(table),
                 probe="ripple")  # fmt: skip
    assert s.key() != s.with_(probe="").key()
    result = run_scenario(s, tmp_path)
    probe = result["probe"]
    assert result["status"] == probe["status"] == "ok"
    f = probe["figures"]
    # from the first step at or past 2 s (the clock's sum of 1 ms steps may fall just short)
    # to 3 s, every step of the 1 ms twin
    assert 2.0 - 1e-9 < f["window_s"][0] <= 2.001 + 1e-9
    assert f["window_s"][1] == pytest.approx(3.0, abs=1e-9) and f["steps"] in (1000, 1001)
    assert 0.0 < f["penetration_max_m"] < 1e-3 and 0.0 < f["slip_relative"] < 0.1
    assert len(probe["series"]["t"]) == len(probe["series"]["rate_ripple"]) > 900
    assert read_cached(s, tmp_path)["probe"] == json.loads(json.dumps(probe))
    # an unprobed run's entry is what it was before probes existed (no "probe" field), so the
    # caches written then stay valid
    plain = Scenario("probe/none", duration=0.5)
    assert "probe" not in run_scenario(plain, tmp_path / "c")["scenario"]
    assert read_cached(plain, tmp_path / "c")["scenario"] == json.loads(json.dumps(
        {k: v for k, v in dataclasses.asdict(plain).items() if k != "probe"}))
    with pytest.raises(ValueError, match="drive-level twin"):
        from ballbot.validation.scenarios import make_simulator

        make_simulator(s.with_(drive={}))
