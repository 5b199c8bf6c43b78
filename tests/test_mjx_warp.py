"""The MJCF files in MJX (JAX, float32, CPU) and MuJoCo Warp (CPU device), as a plain user meets
them: ``mujoco``, ``mujoco.mjx`` and ``mujoco_warp`` only, no ``ballbot`` import.

* every shipped scene goes through ``mjx.put_model``/``put_data``;
* the MJX scenes (scene_mjx.xml, scene_imd_mjx.xml) run a passive fall onto the floor and
  random controls in float32 with no NaN (the CPU scenes' own options do not: float32 cannot
  hold their solimp 0.9999 / impratio 100 contact, see mjcf/README.md);
* MuJoCo Warp's put_model/put_data/step run the MJX scenes on the CPU device;
* the IMD's contact pair holds the relative yaw in MJX and Warp as on the CPU.

JIT compilation dominates the cost (about 20 s per scene on 2 cores); each test compiles once.
"""

from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

MJCF = Path(__file__).resolve().parents[1] / "mjcf"
SCENES = ("scene.xml", "scene_imd.xml", "scene_freebody.xml", "scene_freebody_imd.xml")
MJX_SCENES = ("scene_mjx.xml", "scene_imd_mjx.xml")


def _start(model, nudge=0.0, relative_yaw=0.0):
    """The home pose with a tilt rate ``nudge`` and a relative yaw rate (ω_b − ω_r)·z_b, which
    the IMD's contact pair (ballbot_imd.xml) forbids (rad/s)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    if nudge or relative_yaw:  # the tree form's robot_rot (the free-body scenes start at rest)
        dof = model.joint("robot_rot").dofadr[0]
        data.qvel[dof] = nudge
        data.qvel[dof + 2] = relative_yaw
    mujoco.mj_forward(model, data)
    return data


def _rollout(model, data, ctrls):
    """float32 MJX: jit(scan(mjx.step)); returns qpos, qvel and the robot's z axis per step."""
    mx, dx = mjx.put_model(model), mjx.put_data(model, data)
    robot = model.body("robot").id

    def body(dx, u):
        dx = mjx.step(mx, dx.replace(ctrl=u))
        return dx, (dx.qpos, dx.qvel, dx.xmat[robot, :, 2])

    run = jax.jit(lambda dx, us: jax.lax.scan(body, dx, us)[1])
    qpos, qvel, z_axis = run(dx, jnp.asarray(ctrls, dtype=jnp.float32))
    return np.asarray(qpos), np.asarray(qvel), np.asarray(z_axis)


def _cpu_relative_yaw(model, data, steps=10):
    """CPU MuJoCo's relative yaw rate over the first ``steps`` steps from ``data`` (zero ctrl)."""
    cpu = mujoco.MjData(model)
    cpu.qpos[:], cpu.qvel[:] = data.qpos, data.qvel
    out = []
    for _ in range(steps):
        mujoco.mj_step(model, cpu)
        out.append(cpu.qvel[model.joint("robot_rot").dofadr[0] + 2])
    return np.array(out)


def test_jax_runs_in_float32_here():
    assert not jax.config.jax_enable_x64 and jnp.zeros(1).dtype == jnp.float32


@pytest.mark.parametrize("scene", SCENES + MJX_SCENES)
def test_every_scene_goes_into_mjx(scene):
    """put_model/put_data accept every file (MJX has no noslip: it ignores noslip_iterations);
    the MJX scenes then step in the rollouts below (a jit per scene costs ~25 s here)."""
    model = mujoco.MjModel.from_xml_path(str(MJCF / scene))
    mx, dx = mjx.put_model(model), mjx.put_data(model, _start(model))
    assert mx.nq == model.nq and dx.qpos.dtype == jnp.float32


@pytest.mark.slow
@pytest.mark.parametrize("scene", MJX_SCENES)
def test_mjx_scene_falls_and_runs_random_controls_without_nan(scene):
    """A 3 s passive fall from a 0.3 rad/s nudge (the robot ends on the floor) and 3 s of
    ±5 N m random controls held 10 ms, in one float32 rollout. The IMD scene starts with a
    1 rad/s relative yaw as well: its contact pair is a constraint in MJX too (MJX supports the
    condim-4 sphere pair), and removes it as CPU MuJoCo does (0.375 rad/s after one step,
    5.5e-5 after ten, measured on both); without the pair it would persist."""
    model = mujoco.MjModel.from_xml_path(str(MJCF / scene))
    n = round(3.0 / model.opt.timestep)
    hold = round(0.01 / model.opt.timestep)
    rng = np.random.default_rng(0)
    random = np.repeat(rng.uniform(-5, 5, size=(n // hold, model.nu)), hold, axis=0)
    ctrls = np.concatenate([np.zeros((n, model.nu)), random])
    imd = "imd" in scene
    start = _start(model, nudge=0.3, relative_yaw=1.0 if imd else 0.0)
    qpos, qvel, z_axis = _rollout(model, start, ctrls)
    assert np.all(np.isfinite(qpos))
    if imd:
        expected = _cpu_relative_yaw(model, start)
        assert abs(expected[0]) < 0.5 and abs(expected[-1]) < 1e-3
        dz = model.joint("robot_rot").dofadr[0] + 2
        assert np.allclose(qvel[:10, dz], expected, rtol=1e-3, atol=1e-5)  # float32
    tilt_after_fall = np.degrees(np.arccos(np.clip(z_axis[n - 1, 2], -1, 1)))
    assert tilt_after_fall > 80.0  # lying on its body
    assert np.max(qpos[:, 2]) < 0.1  # ball_z: never launched


def test_warp_steps_the_mjx_scenes_on_the_cpu():
    import mujoco_warp as mjw
    import warp as wp

    wp.config.quiet = True
    wp.init()
    with wp.ScopedDevice("cpu"):
        for scene in MJX_SCENES:
            model = mujoco.MjModel.from_xml_path(str(MJCF / scene))
            imd = "imd" in scene  # with a relative yaw its pair must remove (MJX test above)
            start = _start(model, nudge=0.3, relative_yaw=1.0 if imd else 0.0)
            m = mjw.put_model(model)
            d = mjw.put_data(model, start)
            dz = model.joint("robot_rot").dofadr[0] + 2
            relative_yaw = []
            for _ in range(50):
                mjw.step(m, d)
                relative_yaw.append(float(d.qvel.numpy()[0, dz]))
            if imd:
                expected = _cpu_relative_yaw(model, start)
                assert np.allclose(relative_yaw[:10], expected, rtol=1e-3, atol=1e-5)
            qpos = d.qpos.numpy()
            assert qpos.shape == (1, model.nq) and np.all(np.isfinite(qpos))
            assert float(d.time.numpy()[0]) == pytest.approx(50 * model.opt.timestep, rel=1e-5)
