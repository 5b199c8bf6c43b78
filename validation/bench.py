"""``ballbot bench``: performance measured in one run, on the same states (DEVELOPERS.md:
performance lives in benchmarks, never in timed unit tests; quote ratios from one run).

Measures
1. the standalone ``derivative`` cost against MuJoCo's ``mj_step`` for the same variant, on the
   same consistent states (µs per call, and their ratio);
2. the closed-loop real-time factor of the Fig 4.3 run (A = 10°, T = 5 s) on each engine and
   controller;
3. sweep throughput: runs per minute of the default report's sweep scenarios, on all cores, for
   a sample of the grid, and the time the whole default grid would take at that rate.
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from ballbot.mjcf import build_model, state_map
from ballbot.mjcf.plant import INTEGRATOR_NAMES
from ballbot.model import BallbotParams
from ballbot.model.fileio import atomic_target
from ballbot.model.simulation import versions

from . import experiments as E
from .checks import random_states
from .scenarios import Scenario, make_simulator, run_all


def _best_of(fn, repeats: int, number: int) -> float:
    """Smallest mean time per call (s) over ``repeats`` batches of ``number`` calls."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return float(best)


def step_costs(n_states: int = 5, number: int = 2000, repeats: int = 5) -> list[dict]:
    """Standalone derivative vs mj_step, same variant, same states (µs per call)."""
    rows = []
    for variant in ("ball_yaw", "imd"):
        model_sa, cases = random_states(variant, np.random.default_rng(7), n_states)
        mj = build_model(None, variant)
        smap = state_map(mj)
        data = mujoco.MjData(mj)
        d_cost, s_cost = [], []
        for x, tau in cases:
            tau_in = tau[: model_sa.n_inputs]
            d_cost.append(
                _best_of(lambda x=x, t=tau_in, m=model_sa: m.derivative(x, t), repeats, number)
            )
            # mj_step from the same state: each batch restarts there (the state then evolves
            # over the batch's ``number`` steps, as it does in a run)
            qpos, qvel = smap.from_thesis(x)
            best = np.inf
            for _ in range(repeats):
                data.qpos[:], data.qvel[:] = qpos, qvel
                data.ctrl[:] = smap.ctrl(tau)
                t0 = time.perf_counter()
                for _ in range(number):
                    mujoco.mj_step(mj, data)
                best = min(best, (time.perf_counter() - t0) / number)
            s_cost.append(best)
        integrator = INTEGRATOR_NAMES[int(mj.opt.integrator)]
        rows.append(
            {
                "variant": variant,
                "mujoco_integrator": integrator,
                "derivative_us": 1e6 * float(np.median(d_cost)),
                "mj_step_us": 1e6 * float(np.median(s_cost)),
                "ratio_derivative_over_mj_step": float(np.median(d_cost) / np.median(s_cost)),
                "target_ratio": 1.0,
            }
        )
    return rows


def closed_loop(duration: float = 60.0) -> list[dict]:
    """Real-time factor of the Fig 4.3 scenario per engine and controller."""
    rows = []
    for engine in ("standalone", "mujoco"):
        for controller, (kp, kd) in (("pd", (1000.0, 50.0)), *E.ID_GAINS.items()):
            s = Scenario(
                f"bench/{engine}/{controller}",
                engine=engine,
                controller=controller,
                kp=kp,
                kd=kd,
                duration=duration,
            )
            sim = make_simulator(s)
            t0 = time.perf_counter()
            traj = sim.run(duration)
            wall = time.perf_counter() - t0
            row = {
                "engine": engine,
                "controller": controller,
                "duration_s": duration,
                "wall_s": wall,
                "real_time_factor": duration / wall,
                "status": traj.status,
            }
            if engine == "mujoco":
                steps = traj.metadata["n_steps"]
                row["mj_step_us"] = 1e6 * traj.metadata["mj_step_time_s"] / steps
                row["controller_us"] = 1e6 * traj.metadata["control_time_s"] / steps
                row["loop_us_per_step"] = 1e6 * wall / steps
                row["loop_over_mj_step"] = row["loop_us_per_step"] / row["mj_step_us"]
            rows.append(row)
    return rows


def sweep_throughput(sample: int = 4, jobs: int | None = None) -> dict:
    """Runs per minute over a sample of the default grid's sweep scenarios (both engines)."""
    grid = [s for s in E.scenarios(E.plan("default")) if s.name.startswith("sweep/")]
    rng = np.random.default_rng(0)
    picked = []
    for engine in ("standalone", "mujoco"):
        pool = [s for s in grid if s.engine == engine]
        picked += [
            pool[i] for i in rng.choice(len(pool), size=min(sample, len(pool)), replace=False)
        ]
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        results = run_all(picked, Path(cache), jobs=jobs, label="bench sweep", quiet=True)
        wall = time.perf_counter() - t0
    per_minute = 60.0 * len(picked) / wall
    return {
        "sampled_runs": len(picked),
        "wall_s": wall,
        "runs_per_minute": per_minute,
        "jobs": jobs or os.cpu_count(),
        "default_grid_runs": len(grid),
        "default_grid_minutes_at_this_rate": len(grid) / per_minute,
        "failed": [n for n, r in results.items() if r.get("status") != "ok"],
    }


def bench(quick: bool = False, jobs: int | None = None) -> dict:
    t0 = time.perf_counter()
    out = {
        "versions": {**versions(), "mujoco": mujoco.__version__},
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "parameters": BallbotParams.thesis().to_dict(),
        "quick": quick,
        "step_cost": step_costs(number=300 if quick else 2000, repeats=3 if quick else 5),
        "closed_loop": closed_loop(10.0 if quick else 60.0),
        "sweep": sweep_throughput(sample=1 if quick else 4, jobs=jobs),
    }
    out["wall_s"] = time.perf_counter() - t0
    return out


def table(result: dict) -> str:
    lines = ["standalone derivative vs mj_step (same states):"]
    for r in result["step_cost"]:
        lines.append(
            f"  {r['variant']:9s} derivative {r['derivative_us']:7.1f} µs   mj_step "
            f"({r['mujoco_integrator']}) {r['mj_step_us']:6.1f} µs   ratio "
            f"{r['ratio_derivative_over_mj_step']:.2f} (target ≤ 1)"
        )
    lines.append(f"closed loop, Fig 4.3 ({result['closed_loop'][0]['duration_s']:g} s simulated):")
    for r in result["closed_loop"]:
        extra = (
            f"   loop/mj_step {r['loop_over_mj_step']:.1f}× (controller {r['controller_us']:.0f} µs)"
            if r["engine"] == "mujoco"
            else ""
        )
        lines.append(
            f"  {r['engine']:10s} {r['controller']:5s} real-time factor "
            f"{r['real_time_factor']:7.1f}×{extra}"
        )
    s = result["sweep"]
    lines.append(
        f"sweep: {s['runs_per_minute']:.1f} runs/min on {s['jobs']} processes "
        f"({s['sampled_runs']} sampled); default grid of {s['default_grid_runs']} runs ≈ "
        f"{s['default_grid_minutes_at_this_rate']:.1f} min"
    )
    return "\n".join(lines)


def write_json(result: dict, path: Path) -> None:
    with atomic_target(path) as tmp:
        tmp.write_text(json.dumps(result, indent=1) + "\n")
