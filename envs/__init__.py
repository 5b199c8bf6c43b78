"""Gymnasium environments of the ballbot (docs/envs.md): ``import ballbot.envs`` registers

- ``Ballbot/Balance-v0``: station keeping under random pushes;
- ``Ballbot/TrackVelocity-v0``: a commanded planar velocity and yaw rate;
- ``Ballbot/Terrain-v0``: velocity tracking over seeded random uneven terrain (MuJoCo);

each made with ``gymnasium.make(ID, variant=..., drive=..., engine=..., params=...)``
(:class:`ballbot.envs.env.BallbotEnv` lists the options), 1000 steps of 10 ms to a truncation.
The batched JAX variant on MJX is :mod:`ballbot.envs.mjx`; policies from the model's controllers
are :mod:`ballbot.envs.policies`.
"""

from __future__ import annotations

try:
    import gymnasium as gym
except ImportError as exc:  # the extra is not installed
    raise ImportError(
        "ballbot.envs needs Gymnasium: pip install 'ballbot-workbench[envs]'"
    ) from exc

from .tasks import CONTROL_DT, EPISODE_S, IDS

ENTRY_POINT = "ballbot.envs.env:BallbotEnv"
MAX_EPISODE_STEPS = round(EPISODE_S / CONTROL_DT)


def register() -> None:
    """Register the tasks' ids with Gymnasium (done on import; again is a no-op)."""
    for env_id, task in IDS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=ENTRY_POINT, kwargs={"task": task},
                         max_episode_steps=MAX_EPISODE_STEPS)  # fmt: skip


register()

__all__ = ["ENTRY_POINT", "IDS", "MAX_EPISODE_STEPS", "register"]
