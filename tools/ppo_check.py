"""The training check of docs/envs.md §7: a short PPO run (stable-baselines3) on
``Ballbot/Balance-v0`` whose return must beat the random policy's. Outside the default test run;
needs the ``train`` extra (``pip install -e '.[train]'``).

    python tools/ppo_check.py [--steps 200000] [--engine standalone] [--json out/ppo.json]

Trains on ``--envs`` copies (stable-baselines3's ``make_vec_env``, in one process) from seed 0,
then evaluates the trained policy (deterministic actions) and the random policy on the same 10
seeded episodes (seeds 1000 to 1009), and the trained policy, unchanged, on the other engine.
Exit status 0 when the trained mean return is above the random one by more than 3 of the random
returns' standard deviations, 1 otherwise, 2 on bad input.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

EVAL_SEEDS = range(1000, 1010)


def _evaluate(env, act) -> list[float]:
    returns = []
    for seed in EVAL_SEEDS:
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            obs, r, term, trunc, _ = env.step(act(obs))
            total += float(r)
            done = term or trunc
        returns.append(total)
    return returns


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=200_000, help="training steps (all envs)")
    parser.add_argument("--envs", type=int, default=8, help="training environments")
    parser.add_argument("--engine", choices=("mujoco", "standalone"), default="standalone")
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    args = parser.parse_args(argv)
    if args.steps <= 0 or args.envs <= 0:
        print("ppo_check: --steps and --envs must be positive", file=sys.stderr)
        return 2
    from ballbot.cli.commands.common import UsageError, require_own_file

    try:  # the workbench's rule: replace only a file its folder's manifest says it wrote
        require_own_file("--json", args.json, "a training record")
    except UsageError as exc:
        print(f"ppo_check: {exc}", file=sys.stderr)
        return 2
    try:
        import gymnasium as gym
        import torch
        from stable_baselines3 import PPO
    except ImportError as exc:
        print(f"ppo_check: needs the train extra (pip install -e '.[train]'): {exc}",
              file=sys.stderr)  # fmt: skip
        return 2
    import ballbot.envs  # noqa: F401  (registers the ids)

    torch.manual_seed(0)
    torch.set_num_threads(1)
    kw = {"engine": args.engine}
    from stable_baselines3.common.env_util import make_vec_env

    train_env = make_vec_env("Ballbot/Balance-v0", n_envs=args.envs, seed=0, env_kwargs=kw)
    model = PPO("MlpPolicy", train_env, seed=0, n_steps=1024, batch_size=256, n_epochs=10,
                gamma=0.99, learning_rate=3e-4, verbose=0, device="cpu")  # fmt: skip
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    train_s = time.perf_counter() - t0
    env = gym.make("Ballbot/Balance-v0", **kw)
    trained = _evaluate(env, lambda o: model.predict(o, deterministic=True)[0])
    rng = np.random.default_rng(0)
    shape = env.action_space.shape
    random = _evaluate(env, lambda o: rng.uniform(-1.0, 1.0, shape).astype(np.float32))
    # the same policy on the other engine, unchanged: the sim gap as a policy meets it
    other = "mujoco" if args.engine == "standalone" else "standalone"
    transfer = _evaluate(gym.make("Ballbot/Balance-v0", engine=other),
                         lambda o: model.predict(o, deterministic=True)[0])  # fmt: skip
    margin = 3.0 * float(np.std(random))
    ok = float(np.mean(trained)) > float(np.mean(random)) + margin
    result = {
        "env": "Ballbot/Balance-v0", "options": kw, "steps": args.steps, "envs": args.envs,
        "train_s": train_s, "steps_per_s": args.steps / train_s,
        "trained_returns": trained, "random_returns": random,
        "trained_mean": float(np.mean(trained)), "random_mean": float(np.mean(random)),
        "improves": ok, "other_engine": other, "other_engine_returns": transfer,
        "other_engine_mean": float(np.mean(transfer)),
    }  # fmt: skip
    print(f"PPO on Ballbot/Balance-v0 ({args.engine}), {args.steps} steps in {train_s:.0f} s: "
          f"return {result['trained_mean']:.1f} (random policy {result['random_mean']:.1f}, "
          f"margin {margin:.1f}) -> {'improves' if ok else 'does NOT improve'}; on the {other} "
          f"engine, unchanged: {result['other_engine_mean']:.1f}")  # fmt: skip
    if args.json is not None:
        from ballbot.model.fileio import atomic_target, strict_json
        from ballbot.validation.staging import claim_file

        args.json.parent.mkdir(parents=True, exist_ok=True)
        with atomic_target(args.json) as tmp:
            tmp.write_text(strict_json(result))
        claim_file(args.json)
    return 0 if ok else 1


if __name__ == "__main__":
    import signal

    signal.signal(signal.SIGTERM, signal.default_int_handler)  # SIGTERM takes Ctrl-C's path
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("ppo_check: interrupted; nothing written", file=sys.stderr)
        sys.exit(130)
