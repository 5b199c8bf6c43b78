"""The Gymnasium environments (ballbot.envs, docs/envs.md): the shipped files in Gymnasium's own
MujocoEnv, the ecosystem's checker over every task × option, seeding, reset options, rendering,
vectorisation, and the physics the environments must keep (constraints, the engines' agreement,
the encoders' convention, the terrain)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.utils.env_checker import check_env

import ballbot.envs  # noqa: F401  (registers the ids)
from ballbot.envs import tasks
from ballbot.envs.backends import STANDALONE_SUBSTEPS
from ballbot.envs.env import BallbotEnv
from ballbot.envs.policies import Policy, episode
from ballbot.mjcf import names as N
from ballbot.mjcf import xml_path
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import quaternion as quat
from ballbot.model.controllers import Measurement, make_controller
from ballbot.model.drive import resolve_drive
from ballbot.model.references import UprightReference

ROOT = Path(__file__).resolve().parents[1]
MJCF = xml_path().parent

# -- 1. the shipped files in Gymnasium's MujocoEnv, as they are ---------------------------------

SCENES = sorted(p.name for p in MJCF.glob("scene*.xml"))
#: scene -> (parameter set, drive kind or None)
SCENE_ROBOT = {"scene_omni.xml": ("kugle", "omni"), "scene_imd_rollers.xml": ("cmu", "imd-rollers")}


class _FileEnv(MujocoEnv):
    """The least a Gymnasium user writes around a shipped scene: its sensors as observation,
    its actuators as the action space (MujocoEnv reads their ctrlrange), reset to ``home``."""

    def __init__(self, path: Path, frame_skip: int) -> None:
        obs = gym.spaces.Box(-np.inf, np.inf, (13,), np.float64)
        super().__init__(str(path), frame_skip, obs, width=64, height=64)

    def _get_obs(self) -> np.ndarray:
        d = self.data
        return np.concatenate([d.sensor(n).data for n in N.SENSORS])

    def reset_model(self) -> np.ndarray:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(N.HOME_KEY).id)
        mujoco.mj_forward(self.model, self.data)
        return self._get_obs()

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self._get_obs(), 0.0, False, False, {}


@pytest.mark.parametrize("scene", SCENES)
def test_every_shipped_scene_balances_in_gymnasiums_mujoco_env(scene):
    """Gymnasium's ``MujocoEnv`` around each shipped scene, as it is: the action space is the
    motors' ctrlrange (the ideal files' ±50 N m, a drive's motor limit), and the LQR, through
    that action space and the files' own sensors, recovers from a 5 N s push and stands within
    1° after 5 s. The free-body files keep their passive dampers as actuators (ctrlrange 0 0:
    a zero-width dimension; mjcf/README.md, "Actuators")."""
    params_name, kind = SCENE_ROBOT.get(scene, ("thesis", None))
    params = BallbotParams.named(params_name)
    drive = resolve_drive(kind, params_name)
    variant = "imd" if "imd" in scene else "ball_yaw"
    model = mujoco.MjModel.from_xml_path(str(MJCF / scene))
    frame_skip = round(0.01 / model.opt.timestep)
    env = _FileEnv(MJCF / scene, frame_skip)
    low, high = env.action_space.low, env.action_space.high
    if drive is None:
        motors = [model.actuator(n).id for n in N.MOTORS[: 3 if variant == "ball_yaw" else 2]]
        assert np.allclose(high[motors], 50.0) and np.allclose(low[motors], -50.0)
        passive = sorted(set(range(model.nu)) - set(motors))
        assert all(model.actuator(i).name in (*N.BALL_DAMPERS, N.IMD_DAMPER) for i in passive)
        assert np.all(high[passive] == 0.0) and np.all(low[passive] == 0.0)
    else:
        motors = [model.actuator(N.WHEEL_MOTOR.format(i)).id
                  for i, c in enumerate(drive.contacts) if c.driven]  # fmt: skip
        assert model.nu == len(motors) and np.allclose(high, drive.motor_limit)
    plant = SpatialModel(params, variant)
    lqr = make_controller("lqr", plant, keep_station=True)
    obs, _ = env.reset(seed=0)
    env.data.xfrc_applied[env.model.body(N.ROBOT_BODY).id, 0] = 5.0 / model.opt.timestep
    mujoco.mj_step(env.model, env.data)
    env.data.xfrc_applied[:] = 0.0
    for i in range(500):
        q_b, gyro, p_r, v_r = obs[:4], obs[4:7], obs[7:10], obs[10:13]
        meas = Measurement(i * 0.01, q_b, quat.to_matrix(q_b) @ gyro, p_r, v_r)
        tau = lqr.torque(meas, UprightReference()(i * 0.01))
        action = np.zeros(model.nu)
        if drive is None:
            action[motors] = tau[: len(motors)]
        else:
            action[motors] = drive.motor_torques(tau, params.r, plant.n_inputs)
        obs, *_ = env.step(np.clip(action, low, high))
    tilt = math.degrees(tasks.tilt(np, obs[:4] / np.linalg.norm(obs[:4])))
    assert tilt < 1.0, (scene, tilt)
    env.close()


# -- 2-3. the environments by the ecosystem's own checker -----------------------------------------

#: every task × option the suite checks: (id, options)
CASES = [
    (env_id, opts)
    for env_id in tasks.IDS
    for opts in (
        {},
        {"variant": "imd"},
        {"engine": "standalone"},
        {"engine": "standalone", "variant": "imd"},
        {"drive": "omni"},
        {"drive": "imd-rollers"},
        {"drive": "omni", "engine": "standalone"},
        {"drive": "imd-rollers", "engine": "standalone"},
        {"privileged": True},
        {"params": "kugle"},
        {"physics": "scene"},
    )
    if not (tasks.IDS[env_id] == "terrain" and opts.get("engine") == "standalone")
]


def _id(case):
    env_id, opts = case
    return env_id.split("/")[1] + "-" + ("-".join(f"{k}={v}" for k, v in opts.items()) or "default")


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_check_env_passes(case):
    """``gymnasium.utils.env_checker.check_env`` on the unwrapped env of every task × option
    (rendering is checked once below, where a GL is set up). Its only warnings may be about the
    observation's unbounded entries (positions and rates have no physical bound)."""
    env_id, opts = case
    env = gym.make(env_id, **opts)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    messages = {str(w.message) for w in caught}
    assert all("infinity" in m for m in messages), messages
    assert env.spec.max_episode_steps == 1000
    env.close()


@pytest.mark.parametrize("opts", [{}, {"engine": "standalone"}, {"drive": "omni"}, {"variant": "imd"}])
def test_the_same_seed_gives_bit_identical_episodes(opts):
    """Two environments, the same seed, the same (seeded) actions: every observation, reward
    and info bit for bit equal, pushes included; another seed differs."""

    def run(seed):
        env = gym.make("Ballbot/Balance-v0", **opts)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        rows, pushes = [obs], []
        policy = Policy(env, "lqr")
        for _ in range(300):
            a = policy(obs) + 0.1 * env.action_space.sample()
            obs, r, term, _, info = env.step(np.clip(a, -1, 1))
            rows.append(np.append(obs, r))
            if "push" in info:
                pushes.append(info["push"])
            if term:
                break
        return np.concatenate(rows), pushes

    a, pa = run(3)
    b, pb = run(3)
    c, _ = run(4)
    assert a.tobytes() == b.tobytes()
    assert len(pa) == len(pb) >= 1 and all(np.array_equal(x, y) for x, y in zip(pa, pb, strict=True))
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_reset_options_are_what_the_docs_say():
    """``x0`` starts there (projected), ``tilt_deg=0`` at upright rest at the origin,
    ``command`` replaces the drawn one, ``terrain=False`` keeps the terrain; an unknown option
    or a bad value is refused by name."""
    env = gym.make("Ballbot/TrackVelocity-v0", engine="standalone")
    u = env.unwrapped
    obs, info = env.reset(seed=1, options={"tilt_deg": 0.0, "command": [0.2, -0.1, 0.3]})
    assert np.allclose(obs[:4], [1, 0, 0, 0]) and np.allclose(obs[7:11], 0.0)
    assert np.allclose(info["command"], [0.2, -0.1, 0.3])
    assert np.allclose(obs[-3:], [0.2, -0.1, 0.3])
    x0 = SpatialModel(u.params, "ball_yaw").consistent_state(
        q_b=quat.from_rotation_vector([0.05, 0.0, 0.0]), ball_xy=(1.0, 2.0))
    obs, _ = env.reset(seed=1, options={"x0": x0})
    assert np.allclose(obs[7:9], [1.0, 2.0]) and np.allclose(obs[:4], x0[6:10])
    state = env.np_random.bit_generator.state
    for bad, word in (({"tilt": 1}, "unknown reset option"), ({"tilt_deg": 45}, "tilt_deg"),
                      ({"tilt_deg": None}, "tilt_deg"), ({"command": [1, 2]}, "command"),
                      ({"terrain": "no"}, "terrain")):  # fmt: skip
        with pytest.raises(ValueError, match=word):
            env.reset(seed=99, options=bad)
    assert env.np_random.bit_generator.state == state  # refused before anything changed
    with pytest.raises(ValueError, match="takes no command"):
        gym.make("Ballbot/Balance-v0").reset(options={"command": [0.1, 0, 0]})
    with pytest.raises(ValueError, match="yaw is not actuated"):
        gym.make("Ballbot/TrackVelocity-v0", variant="imd").reset(options={"command": [0, 0, 0.1]})
    # x0 is projected on the MuJoCo engine too: a ball 5 cm up and sliding comes back to rolling
    lifted = x0.copy()
    lifted[15] += 0.05
    lifted[16] += 5.0
    for engine in ("mujoco", "standalone"):
        e = gym.make("Ballbot/Balance-v0", engine=engine, privileged=True).unwrapped
        o, _ = e.reset(seed=0, options={"x0": lifted})
        assert abs(o[e.obs_names.index("p_r_z")] - e.params.r) < 1e-6, engine
        assert abs(o[e.obs_names.index("v_r_x")] - e.params.r * o[e.obs_names.index("w_r_y")]) < 1e-5
    terrain = gym.make("Ballbot/Terrain-v0").unwrapped
    terrain.reset(seed=5)
    field = terrain.backend.model.hfield_data.copy()
    terrain.reset(seed=6, options={"terrain": False})
    assert np.array_equal(field, terrain.backend.model.hfield_data)
    terrain.reset(seed=6)
    assert not np.array_equal(field, terrain.backend.model.hfield_data)


@pytest.mark.parametrize(("kwargs", "word"), [
    ({"variant": "planar"}, "unknown variant"), ({"drive": "mecanum"}, "unknown drive"),
    ({"engine": "mjx"}, "unknown engine"), ({"task": "terrain", "engine": "standalone"}, "terrain"),
    ({"drive": "omni", "variant": "imd"}, "built for the ball_yaw"),
    ({"drive": "omni", "params": "thesis"}, "record no drive"),
    ({"terrain_height": -1.0}, "terrain_height"), ({"params": "nosuchset"}, "nosuchset"),
    ({"render_mode": "human"}, "render_mode"), ({"physics": "warp"}, "physics"),
    ({"physics": "scene", "drive": "omni"}, "drive files"),
    ({"physics": "scene", "engine": "standalone"}, "standalone engine"),
])  # fmt: skip
def test_bad_options_are_refused_by_name(kwargs, word):
    with pytest.raises(ValueError, match=word):
        BallbotEnv(**kwargs)


def test_a_bad_action_is_refused_and_an_out_of_range_one_clipped():
    env = gym.make("Ballbot/Balance-v0", engine="standalone").unwrapped
    env.reset(seed=0)
    for bad in ([0.0, 0.0], [np.nan, 0.0, 0.0]):
        with pytest.raises(ValueError, match="action must be 3 finite numbers"):
            env.step(bad)
    a = BallbotEnv(engine="standalone")
    b = BallbotEnv(engine="standalone")
    a.reset(seed=0)
    b.reset(seed=0)
    oa = a.step([5.0, -5.0, 0.3])[0]
    ob = b.step([1.0, -1.0, 0.3])[0]
    assert np.array_equal(oa, ob)


# -- rendering -------------------------------------------------------------------------------------


def _child(code: str, gl: str | None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    if gl is not None:
        env.update(MUJOCO_GL=gl, PYOPENGL_PLATFORM=gl)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=600, check=False)  # fmt: skip


@pytest.mark.slow
def test_rgb_array_renders_offscreen_and_check_env_passes_with_rendering():
    """Under EGL: ``check_env`` with its render checks, and an image of each engine (the
    standalone state drawn on the twin) that shows the robot: not one colour, and the robot's
    pixels move when it leans."""
    code = """
import warnings, numpy as np, gymnasium as gym, ballbot.envs
from gymnasium.utils.env_checker import check_env
warnings.simplefilter("ignore")
check_env(gym.make("Ballbot/Terrain-v0", render_mode="rgb_array").unwrapped)
for engine in ("mujoco", "standalone"):
    env = gym.make("Ballbot/Balance-v0", engine=engine, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0, options={"tilt_deg": 0.0})
    a = env.render()
    env.reset(seed=0, options={"tilt_deg": 20.0})
    b = env.render()
    assert a.shape == (120, 160, 3) and a.dtype == np.uint8, a.shape
    assert a.std() > 5 and np.abs(a.astype(int) - b).mean() > 0.5, (a.std(), np.abs(a.astype(int) - b).mean())
print("rendered")
"""
    done = _child(code, "egl")
    assert done.returncode == 0 and "rendered" in done.stdout, done.stderr[-2000:]


def test_rendering_without_gl_says_what_to_do():
    """With no GL (no display, the windowed backend), ``render()`` raises RenderError naming
    MUJOCO_GL and the packages, not MuJoCo's bare message."""
    code = """
import gymnasium as gym, ballbot.envs
from ballbot.envs.env import RenderError
env = gym.make("Ballbot/Balance-v0", render_mode="rgb_array")
env.reset(seed=0)
try:
    env.render()
except RenderError as exc:
    print("refused:", exc)
"""
    done = _child(code, "glfw")
    assert "refused:" in done.stdout and "MUJOCO_GL=egl" in done.stdout, done.stdout + done.stderr


# -- vectorisation ---------------------------------------------------------------------------------


@pytest.mark.slow
def test_make_vec_sync_and_async_agree_with_single_envs():
    """``gymnasium.make_vec`` in both modes steps 2 environments; both give what the single
    environments with the same seeds give (async: each in its own process)."""
    seeds = [11, 12]
    actions = np.random.default_rng(0).uniform(-0.3, 0.3, (20, 2, 3)).astype(np.float32)

    def single(seed):
        env = gym.make("Ballbot/Balance-v0", engine="standalone")
        obs = [env.reset(seed=seed)[0]]
        for a in actions[:, seeds.index(seed)]:
            o, *_ = env.step(a)
            obs.append(o)
        return np.array(obs)

    expected = np.stack([single(s) for s in seeds], axis=1)
    for mode in ("sync", "async"):
        envs = gym.make_vec("Ballbot/Balance-v0", num_envs=2, vectorization_mode=mode,
                            engine="standalone")  # fmt: skip
        got = [envs.reset(seed=seeds)[0]]
        for a in actions:
            o, r, term, *_ = envs.step(a)
            assert r.shape == (2,) and term.shape == (2,)
            got.append(o)
        envs.close()
        assert np.array_equal(np.array(got)[: len(expected)], expected), mode


# -- the physics the environments keep --------------------------------------------------------------


def test_the_standalone_engine_keeps_its_constraints_and_its_rk4_converges():
    """Under an LQR episode with pushes, the standalone state stays on the constraints (its
    residuals, after the projection, ≤ 1e-9), and RK4 at 2.5 ms is converged: 16 substeps move
    the state after 1 s by ≤ 1e-6 (m, rad) from 4."""
    env = gym.make("Ballbot/Balance-v0", engine="standalone").unwrapped
    obs, _ = env.reset(seed=2)
    policy = Policy(env, "lqr")
    actions = []
    for _ in range(100):
        a = policy(obs)
        actions.append(a)
        obs, *_ = env.step(a)
        assert env.backend.model.residuals(env.backend.x).max() <= 1e-9
    x4 = env.backend.thesis_state()
    env2 = gym.make("Ballbot/Balance-v0", engine="standalone").unwrapped
    env2.reset(seed=2)  # the same pushes: drawn from the same seed
    env2.backend.substeps = 4 * STANDALONE_SUBSTEPS
    for a in actions:
        env2.step(a)
    x16 = env2.backend.thesis_state()
    assert np.max(np.abs(x16[13:16] - x4[13:16])) < 1e-6  # ball position
    assert np.max(np.abs(x16[6:10] - x4[6:10])) < 1e-6  # body attitude


@pytest.mark.parametrize(("opts", "tol"), [({}, 1e-3), ({"variant": "imd"}, 1e-3),
                                           ({"drive": "omni"}, 5e-3)])  # fmt: skip
def test_the_engines_agree_under_the_same_policy(opts, tol):
    """The same LQR, the same seed (so the same initial tilt and pushes): after 1 s the MuJoCo
    and standalone episodes' tilt, ball position and velocity agree to ``tol`` (rad, m, m/s).
    Ideal: 1e-3 (measured 5.8e-4: the fast scene's 0.15 % and a push spread over 5 ms rather
    than an impulse); the omni drive: 5e-3 (measured 3.0e-3 after a 3 N s push, 5 % of the
    motion: the rollers' contacts are compliant and ripple, mjcf/README.md). The figures at 1 s
    and 10 s are ``ballbot bench --envs``'s sim gap."""
    out = {}
    for engine in ("mujoco", "standalone"):
        env = gym.make("Ballbot/Balance-v0", engine=engine, **opts)
        obs, _ = env.reset(seed=7)
        policy = Policy(env, "lqr")
        for _ in range(100):
            obs, *_ = env.step(policy(obs))
        out[engine] = obs
    a, b = out["mujoco"], out["standalone"]
    assert abs(tasks.tilt(np, a[:4]) - tasks.tilt(np, b[:4])) < tol
    assert np.max(np.abs(a[7:11] - b[7:11])) < tol


def test_the_encoders_mean_the_same_on_both_engines():
    """The omni drive's wheel rates on MuJoCo (the hinges' qvel) are the standalone model's
    D.1 rates of the same state while the robot rolls at 0.4 m/s, averaged over 0.5 s (the
    rollers' ripple), to 1 % of their size (measured 0.35 %: the wheels creep on the rollers'
    soft contacts). The two engines give a policy the same encoder convention and sign."""
    env = gym.make("Ballbot/TrackVelocity-v0", drive="omni").unwrapped
    obs, _ = env.reset(seed=3, options={"command": [0.4, 0.0, 0.0]})
    policy = Policy(env, "lqr")
    model = SpatialModel(env.params, "ball_yaw", drive=env.drive)
    got, d1 = [], []
    for i in range(200):
        obs, *_ = env.step(policy(obs))
        if i >= 150:
            k = model.kinematics(env.backend.thesis_state())
            d1.append(env.drive.wheel_rates(k.R_b.T @ (k.w_r - k.w_b), env.params.r))
            got.append(env.backend.senses().wheel_rate)
    got, d1 = np.mean(got, axis=0), np.mean(d1, axis=0)
    assert np.linalg.norm(d1) > 1.0
    assert np.linalg.norm(got - d1) < 0.01 * np.linalg.norm(d1), (got, d1)


def test_the_terrain_is_seeded_uneven_and_flat_where_the_robot_starts():
    """The height field is the same for the same seed and differs for another; it is flat
    (z = 0) within 0.6 m of the origin and rises to its height beyond; the LQR tracking a
    0.4 m/s command rides over it (the ball's centre leaves z = r by more than 5 mm)."""
    from ballbot.envs import terrain as T

    a = T.heights(np.random.default_rng(1))
    b = T.heights(np.random.default_rng(1))
    c = T.heights(np.random.default_rng(2))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    axis = np.linspace(-T.HALF_SIZE_M, T.HALF_SIZE_M, T.CELLS)
    radius = np.hypot(*np.meshgrid(axis, axis))
    assert np.all(a[radius <= T.PAD_M] == 0.0)
    assert a.min() == 0.0 and math.isclose(a.max(), T.HEIGHT_M, rel_tol=0.05)
    env = gym.make("Ballbot/Terrain-v0", privileged=True).unwrapped
    obs, _ = env.reset(seed=4, options={"command": [0.4, 0.0, 0.0]})
    policy = Policy(env, "lqr")
    z = []
    for _ in range(1000):
        obs, _, term, *_ = env.step(policy(obs))
        z.append(obs[env.obs_names.index("p_r_z")])
        assert not term
    assert max(z) - env.params.r > 5e-3


def test_the_baselines_order_as_they_should():
    """The LQR keeps a full episode on every task of the ideal MuJoCo twin; the random policy
    falls within 2 s; the LQR's return beats the random one's by far (the reward's alive term)."""
    for env_id in tasks.IDS:
        env = gym.make(env_id)
        lqr = episode(env, Policy(env, "lqr"), seed=0)
        rnd = episode(env, Policy(env, "random"), seed=0)
        assert lqr["steps"] == 1000 and not lqr["fell"], (env_id, lqr)
        assert rnd["fell"] and rnd["steps"] < 200, (env_id, rnd)
        assert lqr["return"] > 900 > 100 > rnd["return"]
    # the random policy is reseeded by each episode's seed: two episodes, two action streams
    env = gym.make("Ballbot/Balance-v0", engine="standalone")
    policy = Policy(env, "random")
    assert episode(env, policy, 1) != episode(env, policy, 2)


# -- 4. batched on MJX -------------------------------------------------------------------------------


@pytest.mark.slow
def test_the_mjx_environment_batches_and_matches_the_cpu_one():
    """``ballbot.envs.mjx``: reset and step ``vmap``-ed and jitted over a batch of 3 on the CPU.
    The same key gives the same batch bit for bit; with the CPU environment on the MJX scene's
    options started from the same attitude and command and given row 0's LQR actions (open
    loop), row 0 after 1 s agrees to 1e-3 (MJX runs float32: the attitude's 1e-7 relative steps add up) and
    its reward is the same function's value."""
    import jax
    import jax.numpy as jnp

    from ballbot.envs import mjx as E

    env = E.make("track_velocity")
    reset, step = jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step))
    keys = jax.random.split(jax.random.PRNGKey(0), 3)
    states = reset(keys)
    again = reset(keys)
    assert np.array_equal(np.asarray(states.obs), np.asarray(again.obs))
    assert states.obs.shape == (3, env.n_obs) and env.n_obs == len(E.obs_names())
    cpu = gym.make("Ballbot/TrackVelocity-v0", physics="mjx").unwrapped
    assert cpu.obs_names == E.obs_names()
    obs0 = np.asarray(states.obs)
    x0 = SpatialModel(cpu.params, "ball_yaw").consistent_state(q_b=obs0[0, :4].astype(float))
    obs, _ = cpu.reset(seed=0, options={"x0": x0, "command": np.asarray(states.command[0])})
    policies = [Policy(cpu, "lqr") for _ in range(3)]
    for _ in range(100):
        batch = np.asarray(states.obs)
        actions = np.stack([policies[i](batch[i]) for i in range(3)])
        states = step(states, jnp.asarray(actions))
        obs, r, *_ = cpu.step(actions[0])
    row = np.asarray(states.obs[0])
    assert not np.any(np.asarray(states.done))
    assert np.max(np.abs(row - obs)) < 1e-3, np.abs(row - obs)
    assert abs(float(states.reward[0]) - r) < 1e-3
