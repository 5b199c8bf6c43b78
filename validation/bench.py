"""``ballbot bench``: performance measured in one run, on the same states (the project rule:
performance lives in benchmarks, never in timed unit tests; quote ratios from one run).

Measures
1. the standalone ``derivative`` cost against MuJoCo's ``mj_step`` for the same variant, on the
   same consistent states (µs per call, and their ratio), for the compiled and the
   straightforward Python path;
2. the closed-loop real-time factor of the Fig 4.3 run (A = 10°, T = 5 s) on each engine,
   controller and variant, for MuJoCo on each shipped CPU scene (the accurate scene*.xml and the
   fast scene*_fast.xml, with the fast one's factor over the accurate one's in the same run), and
   for MuJoCo the cost of a closed-loop step (everything: mapping,
   controller, Python, recording) over a bare ``mj_step`` of the same model measured in this
   run; the id3d loop once more on the straightforward path, for the speed-up;
3. the drive-level scenes (mjcf/drive.py): the real-time factor of each shipped drive scene with
   the thesis 3D inverse-dynamics controller in the loop on a circle, by its bare ``mj_step``
   on the run's own states (one core), against the ideal twin of the same parameter set in the
   same run;
4. sweep throughput: runs per minute of the default report's sweep scenarios, on all cores, for
   a sample of the grid (or a whole grid: ``grid="default"`` or ``"full"``, the thesis grids at
   1° × 1 s on both engines), and the time the whole grid takes or would take at that rate.
"""

from __future__ import annotations

import os
import platform
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from ballbot.mjcf import build_model, state_map
from ballbot.mjcf.plant import INTEGRATOR_NAMES
from ballbot.model import BallbotParams, fast
from ballbot.model.controllers import DEFAULT_GAINS
from ballbot.model.fileio import atomic_target, strict_json
from ballbot.model.simulation import versions

from .checks import random_states
from .envs_bench import envs_bench
from .envs_bench import table as envs_table
from .records import Results, Run
from .scenarios import Scenario, make_simulator, run_all
from .sweep import sweep_scenarios

#: the closed loops benched: the thesis's controllers at their default gains (kp, kd)
_GAINS = {name: (g.kp, g.kd) for name, g in DEFAULT_GAINS.items()}


def _best_of(fn, repeats: int, number: int) -> float:
    """Smallest mean time per call (s) over ``repeats`` batches of ``number`` calls."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return float(best)


def _best_steps(model, data, repeats: int, number: int, start=None) -> float:
    """Smallest mean ``mj_step`` time (s) over ``repeats`` batches of ``number`` steps, each
    batch from ``start`` = (qpos, qvel, ctrl), or from the home keyframe (set untimed)."""
    best = np.inf
    for _ in range(repeats):
        if start is None:
            mujoco.mj_resetDataKeyframe(model, data, 0)
        else:
            data.qpos[:], data.qvel[:], data.ctrl[:] = start
        t0 = time.perf_counter()
        for _ in range(number):
            mujoco.mj_step(model, data)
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
        d_cost, p_cost, s_cost = [], [], []
        for x, tau in cases:
            tau_in = tau[: model_sa.n_inputs]
            d_cost.append(
                _best_of(lambda x=x, t=tau_in, m=model_sa: m.derivative(x, t), repeats, number)
            )
            p_cost.append(
                _best_of(
                    lambda x=x, t=tau_in, m=model_sa: m.derivative_python(x, t),
                    repeats,
                    max(1, number // 20),
                )
            )
            # mj_step from the same state: each batch restarts there (the state then evolves
            # over the batch's ``number`` steps, as it does in a run)
            start = (*smap.from_thesis(x), smap.ctrl(tau))
            s_cost.append(_best_steps(mj, data, repeats, number, start))
        integrator = INTEGRATOR_NAMES[int(mj.opt.integrator)]
        rows.append(
            {
                "variant": variant,
                "mujoco_integrator": integrator,
                "implementation": "compiled" if model_sa.compiled else "python",
                "derivative_us": 1e6 * float(np.median(d_cost)),
                "derivative_python_us": 1e6 * float(np.median(p_cost)),
                "mj_step_us": 1e6 * float(np.median(s_cost)),
                "ratio_derivative_over_mj_step": float(np.median(d_cost) / np.median(s_cost)),
                "target_ratio": 1.0,
            }
        )
    return rows


def bare_mj_step_us(variant: str, number: int = 3000, repeats: int = 5,
                    option_set: str = "scene") -> float:  # fmt: skip
    """A bare ``mj_step`` of the shipped model (µs), from the home keyframe under zero control
    (at rest: fewer solver iterations than a moving state needs)."""
    mj = build_model(None, variant, option_set=option_set)
    data = mujoco.MjData(mj)
    return 1e6 * _best_steps(mj, data, repeats, number)


def replay_mj_step_us(sim, n_steps: int, repeats: int = 3) -> float:
    """Bare ``mj_step`` cost on the run's own states: the run replayed open loop with its logged
    controls by ``mujoco.rollout`` (C++, no Python per step), best of ``repeats`` (µs/step)."""
    from mujoco import rollout

    initial, warm, controls = sim.replay
    data = mujoco.MjData(sim.model)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        rollout.rollout(
            sim.model, data, initial[None], controls[None, :n_steps], initial_warmstart=warm[None]
        )
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / n_steps


def closed_loop(duration: float = 60.0, python_too: bool = True) -> list[dict]:
    """Real-time factor of the Fig 4.3 scenario per engine, controller and variant."""
    rows = []
    bare = {(v, o): bare_mj_step_us(v, option_set=o) for v in ("ball_yaw", "imd")
            for o in ("scene", "fast")}  # fmt: skip
    # each shipped CPU scene of the twin: the accurate one (scene*.xml) and the fast one
    # (scene*_fast.xml); the option set means nothing to the standalone engine
    cases = [
        (engine, option_set, variant, controller, gains, "auto")
        for engine, option_set in (("standalone", "scene"), ("mujoco", "scene"), ("mujoco", "fast"))
        for variant in ("ball_yaw", "imd")
        for controller, gains in _GAINS.items()
    ]
    if python_too:  # the straightforward path, for the speed-up in the same run
        cases += [
            (e, "scene", "ball_yaw", "id3d", _GAINS["id3d"], "python")
            for e in ("standalone", "mujoco")
        ]
    for engine, option_set, variant, controller, (kp, kd), implementation in cases:
        s = Scenario(
            f"bench/{engine}/{option_set}/{variant}/{controller}",
            engine=engine,
            variant=variant,
            controller=controller,
            kp=kp,
            kd=kd,
            duration=duration,
            mujoco_option_set=option_set,
        )
        with fast.forced(implementation):
            sim = make_simulator(s)
        if engine == "mujoco":
            sim.log_controls = True
        t0 = time.perf_counter()
        traj = sim.run(duration)
        wall = time.perf_counter() - t0
        row = {
            "engine": engine,
            "option_set": option_set if engine == "mujoco" else None,
            "variant": variant,
            "controller": controller,
            "implementation": sim.implementation,
            "duration_s": duration,
            "wall_s": wall,
            "real_time_factor": duration / wall,
            "status": traj.status,
        }
        if engine == "standalone":
            row["n_function_evaluations"] = traj.metadata["n_function_evaluations"]
        else:
            steps = traj.metadata["n_steps"]
            row["mj_step_us"] = 1e6 * traj.metadata["mj_step_time_s"] / steps
            row["bare_mj_step_us"] = replay_mj_step_us(sim, steps)
            row["rest_mj_step_us"] = bare[variant, option_set]
            row["controller_us"] = 1e6 * traj.metadata["control_time_s"] / steps
            row["loop_us_per_step"] = 1e6 * wall / steps
            row["loop_over_mj_step"] = row["loop_us_per_step"] / row["mj_step_us"]
            row["loop_over_bare_mj_step"] = row["loop_us_per_step"] / row["bare_mj_step_us"]
            row["target_loop_over_bare_mj_step"] = 2.0
        rows.append(row)
    scene = {(r["variant"], r["controller"]): r["real_time_factor"] for r in rows
             if r["option_set"] == "scene" and r["implementation"] != "python"}  # fmt: skip
    for r in rows:  # the fast scene against the accurate one, same controller, this run
        if r["option_set"] == "fast":
            r["real_time_factor_over_scene"] = r["real_time_factor"] / scene[r["variant"], r["controller"]]
            r["target_real_time_factor"] = 100.0
    return rows


def drive_scenes(duration: float = 20.0) -> list[dict]:
    """Real-time factor of each drive-level scene and of the ideal twin of the same parameters,
    closed loop (id3d on a circle), by the bare ``mj_step`` cost on each run's own states."""
    import math

    from ballbot.mjcf.drive import variant_of
    from ballbot.mjcf.plant import MuJoCoOptions, MuJoCoSimulator
    from ballbot.model import SpatialModel
    from ballbot.model.controllers import make_controller
    from ballbot.model.drive import resolve_drive
    from ballbot.model.references import make_reference

    from .experiments.drives import probe_cases
    from .ripple import T_SETUP_S

    rows = []
    for name, kind, amplitude, period, _ in probe_cases():  # the report's, one per drive
        params = BallbotParams.named(name)
        drive = resolve_drive(kind, name)
        assert drive is not None  # every case names a drive kind
        variant = variant_of(drive)
        row: dict = {"params": name, "drive": kind, "variant": variant, "controller": "id3d",
                     "amplitude_deg": amplitude, "period_s": period, "duration_s": duration}  # fmt: skip
        for label, with_drive in (("drive", drive), ("ideal", None)):
            controller = make_controller(
                "id3d", SpatialModel(params, variant), DEFAULT_GAINS["id3d"]
            )
            reference = make_reference("circle", math.radians(amplitude), period, T_SETUP_S)
            sim = MuJoCoSimulator(params, variant, controller, reference, MuJoCoOptions(),
                                  drive=with_drive)  # fmt: skip
            sim.log_controls = True
            traj = sim.run(duration)
            steps = traj.metadata["n_steps"]
            bare = replay_mj_step_us(sim, steps)
            row[f"{label}_status"] = traj.status
            row[f"{label}_nv"] = int(sim.model.nv)
            row[f"{label}_bare_mj_step_us"] = bare
            row[f"{label}_real_time_factor"] = 1e6 * sim.model.opt.timestep / bare
        row["drive_over_ideal_mj_step"] = (
            row["drive_bare_mj_step_us"] / row["ideal_bare_mj_step_us"]
        )
        row["target_real_time_factor"] = 10.0
        rows.append(row)
    return rows


#: the drive-level scenes' cost drivers, one change from the scene at a time: (label, MuJoCo
#: options' fields, the builder's keywords, model.opt fields set after the build)
DRIVE_LIMITS: tuple[tuple[str, dict, dict, dict], ...] = (
    ("scene (RK4 1 ms, 12 rollers, noslip 20)", {}, {}, {}),
    ("RK4 2 ms", {"timestep": 2e-3}, {}, {}),
    ("noslip 0", {}, {}, {"noslip_iterations": 0}),
    ("RK4 2 ms, noslip 0", {"timestep": 2e-3}, {}, {"noslip_iterations": 0}),
    ("8 rollers", {}, {"rollers": 8}, {}),
    ("20 rollers", {}, {"rollers": 20}, {}),
    ("ccd_tolerance 1e-6 (MuJoCo's default)", {}, {}, {"ccd_tolerance": 1e-6}),
)


def drive_limits(duration: float = 40.0) -> list[dict]:
    """What bounds the drive-level scenes' real-time factor, with what each change costs in
    accuracy: per drive case and DRIVE_LIMITS entry, the bare ``mj_step`` real-time factor on
    the run's own states and the steady circle's speed, radius and yaw rate against the
    standalone model with the drive (both saturating at the motors' limit; the peak of the
    motor torques asked, over the limit, is recorded)."""
    import math

    from ballbot.mjcf.drive import variant_of
    from ballbot.mjcf.plant import MuJoCoOptions, MuJoCoSimulator
    from ballbot.model import SpatialModel
    from ballbot.model.analysis import steady_metrics
    from ballbot.model.controllers import make_controller
    from ballbot.model.drive import resolve_drive
    from ballbot.model.references import make_reference
    from ballbot.model.simulation import StandaloneSimulator

    from .experiments.drives import probe_cases
    from .ripple import T_SETUP_S

    rows = []
    for name, kind, amplitude, period, _ in probe_cases():
        params = BallbotParams.named(name)
        drive = resolve_drive(kind, name)
        assert drive is not None and drive.motor_limit is not None
        variant = variant_of(drive)

        ideal = SpatialModel(params, variant)  # the controller's internal model
        reference = make_reference("circle", math.radians(amplitude), period, T_SETUP_S)
        plant = SpatialModel(params, variant, drive=drive)
        controller = make_controller("id3d", ideal, DEFAULT_GAINS["id3d"])
        base = StandaloneSimulator(plant, controller, reference).run(duration)
        want = steady_metrics(base, period, T_SETUP_S)
        for label, options, build, opt in DRIVE_LIMITS:
            controller = make_controller("id3d", ideal, DEFAULT_GAINS["id3d"])
            sim = MuJoCoSimulator(params, variant, controller, reference,
                                  MuJoCoOptions(**options), drive=drive, drive_build=build)  # fmt: skip
            for field, value in opt.items():
                setattr(sim.model.opt, field, value)
            sim.log_controls = True
            traj = sim.run(duration)
            bare = replay_mj_step_us(sim, traj.metadata["n_steps"], repeats=2)
            got = steady_metrics(traj, period, T_SETUP_S) if traj.metadata["status"] == "ok" else None
            assert sim.replay is not None
            peak = float(np.max(np.abs(sim.replay[2]))) / drive.motor_limit
            row = {"params": name, "drive": kind, "config": label, "status": traj.metadata["status"],
                   "nv": int(sim.model.nv), "bare_mj_step_us": bare,
                   "real_time_factor": 1e6 * sim.model.opt.timestep / bare,
                   "peak_motor_over_limit": peak}  # fmt: skip
            for q, attr in (("speed", "speed_mps"), ("radius", "radius_fit_m")):
                a, b = getattr(want, attr), getattr(got, attr) if got else None
                row[f"{q}_error"] = None if b is None else b / a - 1.0
            row["yaw_rate_error_radps"] = None if got is None else (
                got.yaw_rate_radps - want.yaw_rate_radps)  # fmt: skip
            rows.append(row)
    return rows


def sweep_throughput(sample: int = 4, jobs: int | None = None, grid: str = "sample") -> dict:
    """Runs per minute of sweep scenarios (both engines): ``sample`` runs per engine drawn from
    the default grid, or a whole grid (``"default"``, or ``"full"``: the thesis grids at 1° × 1 s
    over the thesis ranges, as ``ballbot validate --full`` runs them)."""
    scenarios = sweep_scenarios("thesis" if grid == "full" else "default")
    if grid == "sample":
        rng = np.random.default_rng(0)
        picked = []
        for engine in ("standalone", "mujoco"):
            pool = [s for s in scenarios if s.engine == engine]
            take = rng.choice(len(pool), size=min(sample, len(pool)), replace=False)
            picked += [pool[i] for i in take]
    else:
        picked = scenarios
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        entries = run_all(picked, Path(cache), jobs=jobs, label="bench sweep", quiet=True)
        wall = time.perf_counter() - t0
    results = Results.of([Run(s, "sweep") for s in picked], entries)
    per_minute = 60.0 * len(picked) / wall
    by_engine = {}
    for engine in ("standalone", "mujoco"):
        walls = [r.wall_time_s or 0.0 for r in results.values() if r.scenario.engine == engine]
        by_engine[engine] = {"runs": len(walls), "run_wall_s_mean": float(np.mean(walls))}
    return {
        "grid": grid,
        "sampled_runs": len(picked),
        "wall_s": wall,
        "runs_per_minute": per_minute,
        "jobs": jobs or os.cpu_count(),
        "by_engine": by_engine,
        "default_grid_runs": len(sweep_scenarios("default")),
        "full_grid_runs": len(sweep_scenarios("thesis")),
        "grid_minutes_at_this_rate": len(scenarios) / per_minute,
        "failed": [n for n, r in results.items() if not r.ok],
    }


def bench(
    quick: bool = False, jobs: int | None = None, grid: str = "sample", envs_only: bool = False
) -> dict:
    """Every measurement, or (``envs_only``, ``bench --envs``) the environments' only; either
    record says what it ran on."""
    t0 = time.perf_counter()
    out: dict = {
        "versions": {**versions(), "mujoco": mujoco.__version__},
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "parameters": BallbotParams.thesis().to_dict(),
        "quick": quick,
        "compiled_available": fast.available(),
    }
    if envs_only:
        out["envs"] = envs_bench(quick)
        out["wall_s"] = time.perf_counter() - t0
        return out
    out |= {
        "step_cost": step_costs(number=300 if quick else 2000, repeats=3 if quick else 5),
        "closed_loop": closed_loop(10.0 if quick else 60.0, python_too=not quick),
        "drive_scenes": drive_scenes(2.0 if quick else 20.0),
        # what bounds the drive scenes' speed, and what each change costs in accuracy (~10 min)
        "drive_limits": [] if quick else drive_limits(40.0),
        "sweep": sweep_throughput(sample=1 if quick else 4, jobs=jobs, grid=grid),
        "envs": envs_bench(quick),
    }
    out["wall_s"] = time.perf_counter() - t0
    return out


def table(result: dict) -> str:
    if "step_cost" not in result:  # bench --envs
        return envs_table(result["envs"])
    lines = ["standalone derivative vs mj_step (same states):"]
    for r in result["step_cost"]:
        lines.append(
            f"  {r['variant']:9s} derivative {r['derivative_us']:6.2f} µs ({r['implementation']}; "
            f"python {r['derivative_python_us']:5.1f} µs)   mj_step ({r['mujoco_integrator']}) "
            f"{r['mj_step_us']:5.1f} µs   ratio {r['ratio_derivative_over_mj_step']:.3f} "
            "(target ≤ 1)"
        )
    lines.append(f"closed loop, Fig 4.3 ({result['closed_loop'][0]['duration_s']:g} s simulated):")
    for r in result["closed_loop"]:
        extra = (
            f"   step {r['loop_us_per_step']:5.1f} µs = {r['loop_over_bare_mj_step']:.2f}× bare "
            f"mj_step {r['bare_mj_step_us']:.1f} µs (target ≤ 2; at rest {r['rest_mj_step_us']:.1f})"
            if r["engine"] == "mujoco"
            else ""
        )
        if r.get("real_time_factor_over_scene") is not None:
            extra += (f"   {r['real_time_factor_over_scene']:.2f}× the accurate scene's "
                      f"(target ≥ {r['target_real_time_factor']:g}× real time)")  # fmt: skip
        scene = f"{r['option_set'] or '':5s}"
        lines.append(
            f"  {r['engine']:10s} {scene} {r['variant']:8s} {r['controller']:4s} "
            f"{r['implementation']:8s} real-time factor {r['real_time_factor']:7.1f}×{extra}"
        )
    drives = result.get("drive_scenes", [])
    if drives:
        lines.append(f"drive-level scenes (id3d on a circle, {drives[0]['duration_s']:g} s, bare "
                     "mj_step on the run's states, one core):")  # fmt: skip
        for r in drives:
            lines.append(
                f"  {r['params']:6s} {r['drive']:12s} real-time factor "
                f"{r['drive_real_time_factor']:6.1f}× (target ≥ 10; nv {r['drive_nv']}, "
                f"{r['drive_bare_mj_step_us']:.0f} µs)   ideal twin {r['ideal_real_time_factor']:6.1f}× "
                f"({r['ideal_bare_mj_step_us']:.1f} µs)   ratio {r['drive_over_ideal_mj_step']:.1f}"
            )
    limits = result.get("drive_limits", [])
    if limits:
        lines.append("drive-level scenes, one change at a time (id3d circle, 40 s; error vs the "
                     "standalone model with the drive):")  # fmt: skip
        for r in limits:
            err = "".join(
                f"   {q} {100 * r[f'{q}_error']:+.3f} %" if r[f"{q}_error"] is not None
                else f"   {q} –" for q in ("speed", "radius")
            )  # fmt: skip
            lines.append(f"  {r['params']:6s} {r['config']:40s} real-time factor "
                         f"{r['real_time_factor']:5.1f}× ({r['status']}){err}")  # fmt: skip
    s = result["sweep"]
    what = (
        f"{s['sampled_runs']} sampled" if s["grid"] == "sample" else f"the whole {s['grid']} grid"
    )
    grid_runs = s["sampled_runs"] if s["grid"] != "sample" else s["default_grid_runs"]
    lines.append(
        f"sweep: {s['runs_per_minute']:.1f} runs/min on {s['jobs']} processes ({what}, "
        f"{s['wall_s']:.1f} s); grid of {grid_runs} runs ≈ "
        f"{s['grid_minutes_at_this_rate']:.2f} min; full thesis grids "
        f"({s['full_grid_runs']} runs) ≈ {s['full_grid_runs'] / s['runs_per_minute']:.2f} min at "
        "this rate"
    )
    if "envs" in result:
        lines.append(envs_table(result["envs"]))
    return "\n".join(lines)


def write_json(result: dict, path: Path) -> None:
    with atomic_target(path) as tmp:
        tmp.write_text(strict_json(result, note_nulls=True))
