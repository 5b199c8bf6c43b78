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


def _start(model, nudge=0.0):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    if nudge:
        data.qvel[model.joint("robot_rot").dofadr[0]] = nudge
    mujoco.mj_forward(model, data)
    return data


def _rollout(model, data, ctrls):
    """float32 MJX: jit(scan(mjx.step)); returns qpos and the robot's z axis per step."""
    mx, dx = mjx.put_model(model), mjx.put_data(model, data)
    robot = model.body("robot").id

    def body(dx, u):
        dx = mjx.step(mx, dx.replace(ctrl=u))
        return dx, (dx.qpos, dx.xmat[robot, :, 2])

    run = jax.jit(lambda dx, us: jax.lax.scan(body, dx, us)[1])
    qpos, z_axis = run(dx, jnp.asarray(ctrls, dtype=jnp.float32))
    return np.asarray(qpos), np.asarray(z_axis)


def test_jax_runs_in_float32_here():
    assert not jax.config.jax_enable_x64 and jnp.zeros(1).dtype == jnp.float32


@pytest.mark.parametrize("scene", SCENES + MJX_SCENES)
def test_every_scene_goes_into_mjx(scene):
    """put_model/put_data accept every file (MJX has no noslip: it ignores noslip_iterations);
    the MJX scenes then step in the rollouts below (a jit per scene costs ~25 s here)."""
    model = mujoco.MjModel.from_xml_path(str(MJCF / scene))
    mx, dx = mjx.put_model(model), mjx.put_data(model, _start(model))
    assert mx.nq == model.nq and dx.qpos.dtype == jnp.float32


@pytest.mark.parametrize("scene", MJX_SCENES)
def test_mjx_scene_falls_and_runs_random_controls_without_nan(scene):
    """A 3 s passive fall from a 0.3 rad/s nudge (the robot ends on the floor) and 3 s of
    ±5 N m random controls held 10 ms, in one float32 rollout."""
    model = mujoco.MjModel.from_xml_path(str(MJCF / scene))
    n = round(3.0 / model.opt.timestep)
    hold = round(0.01 / model.opt.timestep)
    rng = np.random.default_rng(0)
    random = np.repeat(rng.uniform(-5, 5, size=(n // hold, model.nu)), hold, axis=0)
    ctrls = np.concatenate([np.zeros((n, model.nu)), random])
    qpos, z_axis = _rollout(model, _start(model, nudge=0.3), ctrls)
    assert np.all(np.isfinite(qpos))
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
            m = mjw.put_model(model)
            d = mjw.put_data(model, _start(model, nudge=0.3))
            for _ in range(50):
                mjw.step(m, d)
            qpos = d.qpos.numpy()
            assert qpos.shape == (1, model.nq) and np.all(np.isfinite(qpos))
            assert float(d.time.numpy()[0]) == pytest.approx(50 * model.opt.timestep, rel=1e-5)


def _relative_yaw_start(model):
    """Upright at rest but for a 1 rad/s relative yaw rate (ω_b − ω_r)·z_b, which the IMD's
    contact pair (ballbot_imd.xml) forbids."""
    data = _start(model)
    dz = model.joint("robot_rot").dofadr[0] + 2
    data.qvel[dz] = 1.0
    mujoco.mj_forward(model, data)
    return data, dz


def test_the_imd_pair_holds_in_mjx_and_warp_as_on_the_cpu():
    """The IMD's contact pair is a constraint in MJX and Warp too (both support its condim-4
    sphere pair): a 1 rad/s relative yaw is removed within 10 steps, as CPU MuJoCo removes it
    (measured 0.375 rad/s after one step and 5.5e-5 after ten on all three); without the pair
    it would persist (nothing else acts on that dof)."""
    import mujoco_warp as mjw
    import warp as wp

    model = mujoco.MjModel.from_xml_path(str(MJCF / "scene_imd_mjx.xml"))
    data, dz = _relative_yaw_start(model)
    cpu = mujoco.MjData(model)
    cpu.qpos[:], cpu.qvel[:] = data.qpos, data.qvel
    expected = []
    for _ in range(10):
        mujoco.mj_step(model, cpu)
        expected.append(cpu.qvel[dz])
    assert abs(expected[0]) < 0.5 and abs(expected[-1]) < 1e-3

    mx, dx = mjx.put_model(model), mjx.put_data(model, data)

    def body(dx, _):
        dx = mjx.step(mx, dx)
        return dx, dx.qvel[dz]

    got = np.asarray(jax.jit(lambda dx: jax.lax.scan(body, dx, None, length=10)[1])(dx))
    assert np.allclose(got, expected, rtol=1e-3, atol=1e-5)  # float32

    wp.config.quiet = True
    wp.init()
    with wp.ScopedDevice("cpu"):
        m, d = mjw.put_model(model), mjw.put_data(model, data)
        warp = []
        for _ in range(10):
            mjw.step(m, d)
            warp.append(float(d.qvel.numpy()[0, dz]))
    assert np.allclose(warp, expected, rtol=1e-3, atol=1e-5)
