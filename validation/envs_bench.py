"""The environments' baselines, speeds and sim gap (``ballbot bench --envs``; docs/envs.md §5).

- **baselines**: the return, length and falls of each policy of :mod:`ballbot.envs.policies` on
  each task and engine, over seeded episodes (seeds 0 … n−1);
- **speed**: environment steps per second on one core, the MuJoCo (fast scene), standalone and
  MJX environments side by side in one run (MJX on this machine's JAX device, a batch of 1 and
  of :data:`MJX_BATCH`);
- **sim gap**: how far each engine's episode is from the standalone model's (the thesis's) at
  1 s and 10 s, under the same policy (closed loop: what a policy trained on one engine meets
  on the other) and under the same actions (open loop: the standalone episode's actions
  replayed; the upright robot is unstable, so this grows as e^(5 t)).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

N_EPISODES = 5
MJX_BATCH = 256
GAP_TIMES = (1.0, 10.0)


def _make(env_id: str, **kw: Any):
    import gymnasium as gym

    import ballbot.envs  # noqa: F401  (registers the ids)

    return gym.make(env_id, **kw)


def baselines(n_episodes: int = N_EPISODES) -> list[dict]:
    from ballbot.envs.policies import Policy, episode
    from ballbot.envs.tasks import IDS

    cases: list[tuple[str, dict]] = []
    for env_id, task in IDS.items():
        cases.append((env_id, {}))
        if task != "terrain":
            cases.append((env_id, {"engine": "standalone"}))
    cases += [("Ballbot/Balance-v0", {"variant": "imd"}), ("Ballbot/Balance-v0", {"drive": "omni"})]
    out = []
    for env_id, kw in cases:
        env = _make(env_id, **kw)
        for name in ("lqr", "pd", "id3d", "random"):
            policy = Policy(env, name)
            runs = [episode(env, policy, seed) for seed in range(n_episodes)]
            returns = [r["return"] for r in runs]
            out.append({
                "env": env_id, "options": kw, "policy": name, "episodes": n_episodes,
                "return_mean": float(np.mean(returns)), "return_min": float(np.min(returns)),
                "return_max": float(np.max(returns)),
                "steps_mean": float(np.mean([r["steps"] for r in runs])),
                "falls": sum(r["fell"] for r in runs),
            })  # fmt: skip
        env.close()
    return out


def _cpu_steps_per_s(env_id: str, n: int, **kw: Any) -> float:
    env = _make(env_id, **kw)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [0.05 * env.action_space.sample() for _ in range(n)]
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return n / (time.perf_counter() - t0)


def _mjx_steps_per_s(batch: int, n: int) -> dict:
    import jax
    import jax.numpy as jnp

    from ballbot.envs import mjx as E

    env = E.make("balance")
    reset, step = jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step))
    t0 = time.perf_counter()
    states = reset(jax.random.split(jax.random.PRNGKey(0), batch))
    actions = jnp.zeros((batch, env.n_act))
    states = step(states, actions)
    jax.block_until_ready(states.obs)
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(n):
        states = step(states, actions)
    jax.block_until_ready(states.obs)
    wall = time.perf_counter() - t0
    return {"batch": batch, "steps_per_s": batch * n / wall, "compile_s": compile_s,
            "device": str(jax.devices()[0].platform)}  # fmt: skip


def speed(quick: bool = False) -> dict:
    n = 300 if quick else 3000
    out: dict[str, Any] = {"steps": n}
    for label, kw in (("mujoco_fast", {}), ("mujoco_scene", {"physics": "scene"}),
                      ("standalone", {"engine": "standalone"}),
                      ("mujoco_omni", {"drive": "omni"}),
                      ("standalone_omni", {"drive": "omni", "engine": "standalone"})):  # fmt: skip
        out[label] = _cpu_steps_per_s("Ballbot/Balance-v0", n, **kw)
    try:
        out["mjx"] = [_mjx_steps_per_s(1, 20 if quick else 100),
                      _mjx_steps_per_s(8 if quick else MJX_BATCH, 5 if quick else 20)]  # fmt: skip
    except ImportError as exc:
        out["mjx"] = {"skipped": str(exc)}
    out["gpu"] = "none on this machine: the MJX figures are JAX on the CPU"
    return out


def _states(env, policy, actions=None, seed: int = 7, steps: int = 1000) -> tuple[list, list]:
    """Observations at GAP_TIMES and the actions taken, from ``reset(seed)``: ``policy`` in the
    loop, or ``actions`` replayed."""
    obs, _ = env.reset(seed=seed, options={"command": [0.3, 0.1, 0.2]})
    policy.reset()
    marks = {round(t / env.unwrapped.dt) for t in GAP_TIMES}
    taken, at = [], []
    fell = False
    for i in range(steps):
        a = policy(obs) if actions is None else actions[i]
        taken.append(a)
        if not fell:
            obs, _, term, _, _ = env.step(a)
            fell = term
        if i + 1 in marks:
            at.append(None if fell else obs.copy())
    return at, taken


def _gap(a, b) -> dict:
    from ballbot.envs.tasks import tilt

    if a is None or b is None:
        return {"fell": True}
    return {
        "tilt_rad": float(abs(tilt(np, a[:4].astype(float)) - tilt(np, b[:4].astype(float)))),
        "ball_position_m": float(np.linalg.norm(a[7:9] - b[7:9])),
        "ball_velocity_m_s": float(np.linalg.norm(a[9:11] - b[9:11])),
    }


def sim_gap() -> list[dict]:
    """The TrackVelocity task, a fixed command (0.3, 0.1) m/s and 0.2 rad/s, the same seed."""
    from ballbot.envs.policies import Policy

    out = []
    for kw, label in (({}, "ideal"), ({"drive": "omni"}, "omni")):
        ref_env = _make("Ballbot/TrackVelocity-v0", engine="standalone", **kw)
        ref, actions = _states(ref_env, Policy(ref_env, "lqr"))
        # the drive files have one option set: their scene's, at 2 ms
        engines = ([("mujoco fast", {}), ("mujoco scene", {"physics": "scene"}),
                    ("mujoco mjx options", {"physics": "mjx"})]
                   if label == "ideal" else [("mujoco drive 2 ms", {})])  # fmt: skip
        for name, extra in engines:
            env = _make("Ballbot/TrackVelocity-v0", **kw, **extra)
            closed, _ = _states(env, Policy(env, "lqr"))
            opened, _ = _states(env, Policy(env, "lqr"), actions)
            for t, r, c, o in zip(GAP_TIMES, ref, closed, opened, strict=True):
                out.append({"drive": label, "engine": name, "t_s": t,
                            "same_policy": _gap(c, r), "same_actions": _gap(o, r)})  # fmt: skip
    return out


def envs_bench(quick: bool = False) -> dict:
    t0 = time.perf_counter()
    out: dict[str, Any] = {
        "baselines": baselines(2 if quick else N_EPISODES),
        "speed": speed(quick),
        "sim_gap": sim_gap(),
    }
    out["wall_s"] = time.perf_counter() - t0
    return out


def _shown(gap: dict) -> str:
    if gap.get("fell"):
        return "fell"
    return (f"tilt {gap['tilt_rad']:.1e} rad, position {gap['ball_position_m']:.1e} m, "
            f"velocity {gap['ball_velocity_m_s']:.1e} m/s")


def table(result: dict) -> str:
    lines = ["environments: returns per task (mean over seeded episodes; falls of n):"]
    for r in result["baselines"]:
        opts = ",".join(f"{k}={v}" for k, v in r["options"].items()) or "default"
        lines.append(f"  {r['env']:26s} {opts:18s} {r['policy']:6s} return {r['return_mean']:8.1f} "
                     f"[{r['return_min']:.1f}, {r['return_max']:.1f}]  steps {r['steps_mean']:6.0f}"
                     f"  falls {r['falls']}/{r['episodes']}")  # fmt: skip
    s = result["speed"]
    lines.append(f"environment steps per second, one core, one run ({s['steps']} steps):")
    for key in ("mujoco_fast", "mujoco_scene", "standalone", "mujoco_omni", "standalone_omni"):
        lines.append(f"  {key:16s} {s[key]:8.0f} steps/s  "
                     f"({s[key] / s['mujoco_fast']:.2f}× the MuJoCo fast scene's)")  # fmt: skip
    if isinstance(s["mjx"], list):
        for m in s["mjx"]:
            lines.append(f"  mjx batch {m['batch']:<5d} {m['steps_per_s']:8.0f} steps/s on "
                         f"{m['device']} (compile {m['compile_s']:.1f} s)")  # fmt: skip
    lines.append(f"  GPU: {s['gpu']}")
    lines.append("sim gap against the standalone model (TrackVelocity, LQR, same seed):")
    for g in result["sim_gap"]:
        lines.append(f"  {g['drive']:5s} {g['engine']:18s} at {g['t_s']:4.0f} s  same policy: "
                     f"{_shown(g['same_policy'])};  same actions: {_shown(g['same_actions'])}")
    return "\n".join(lines)

