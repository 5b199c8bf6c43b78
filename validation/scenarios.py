"""Named, reproducible closed-loop scenarios, run on local processes with a cache.

A :class:`Scenario` is plain data (engine, variant, controller and gains, reference, duration,
parameters). :func:`run_scenario` simulates it and returns a JSON-able result: status and reason,
the steady-state figures, and light time series for plots. :func:`run_all` runs many on all
cores, shows progress, records a failing run with its reason and carries on, and caches every
result under its scenario's hash, so an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.analysis import steady_metrics_for
from ballbot.model.controllers import Gains, make_controller
from ballbot.model.fileio import atomic_target
from ballbot.model.references import make_reference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator
from ballbot.model.trajectory import Trajectory

CACHE_VERSION = 1
SERIES_RATE = 10.0  # Hz of the time series kept in a result (plots)


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run. Angles in degrees, times in seconds, gains as the controller's."""

    name: str
    engine: str = "standalone"
    variant: str = "ball_yaw"
    controller: str = "id3d"
    kp: float = 1000.0
    kd: float = 200.0
    kp_yaw: float = 100.0
    kd_yaw: float = 50.0
    feedforward: bool = False
    tilt_rate: str = "world"
    reference: str = "circle"
    amplitude_deg: float = 10.0
    period: float = 5.0
    t_setup: float = 10.0
    duration: float = 60.0
    settle: float = 10.0
    params: dict = field(default_factory=dict)  # overrides of BallbotParams.thesis()
    sample_rate: float = 100.0
    mujoco_integrator: str | None = None
    mujoco_imd: str = "damper"
    mujoco_timestep: float | None = None
    mujoco_form: str = "tree"
    keep_trajectory: bool = False  # store the .npz beside the cached result

    def key(self) -> str:
        """Hash of everything that determines the result (the name excluded)."""
        d = asdict(self)
        d.pop("name")
        d.pop("keep_trajectory")
        blob = json.dumps({"v": CACHE_VERSION, **d}, sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def with_(self, **kw) -> Scenario:
        return replace(self, **kw)

    @property
    def ballbot_params(self) -> BallbotParams:
        return BallbotParams.from_mapping({**BallbotParams.thesis().to_dict(), **self.params})


def make_simulator(s: Scenario):
    params = s.ballbot_params
    model = SpatialModel(params, s.variant)
    gains = Gains(s.kp, s.kd, s.kp_yaw, s.kd_yaw)
    controller = make_controller(s.controller, model, gains, s.feedforward, tilt_rate=s.tilt_rate)
    reference = make_reference(s.reference, math.radians(s.amplitude_deg), s.period, s.t_setup)
    if s.engine == "standalone":
        options = SimulationOptions(sample_rate=s.sample_rate)
        return StandaloneSimulator(model, controller, reference, options)
    if s.engine == "mujoco":
        from ballbot.mjcf import MuJoCoOptions, MuJoCoSimulator

        options = MuJoCoOptions(
            timestep=s.mujoco_timestep,
            integrator=s.mujoco_integrator,
            imd=s.mujoco_imd,
            form=s.mujoco_form,
            sample_rate=s.sample_rate,
        )
        return MuJoCoSimulator(params, s.variant, controller, reference, options)
    raise ValueError(f"unknown engine {s.engine!r}")


def summarize(s: Scenario, traj: Trajectory) -> dict:
    """Result of a run: status, steady figures (None if it ended early), series for plots."""
    out: dict = {
        "status": traj.status,
        "reason": traj.metadata.get("reason", ""),
        "t_end": float(traj.times[-1]) if len(traj) else 0.0,
        "wall_time_s": traj.metadata.get("wall_time_s"),
    }
    if traj.ok:
        try:
            out["steady"] = steady_metrics_for(
                traj, s.reference, s.period, s.t_setup, s.settle
            ).as_dict()
        except ValueError as exc:
            out["steady"], out["steady_note"] = None, str(exc)
    else:
        out["steady"] = None
    step = max(1, round(s.sample_rate / SERIES_RATE))
    err = np.degrees(np.linalg.norm(traj.attitude_error, axis=1))
    out["series"] = {
        "t": traj.times[::step].round(6).tolist(),
        "err_deg": err[::step].round(8).tolist(),
        "x": traj.p_r[::step, 0].round(6).tolist(),
        "y": traj.p_r[::step, 1].round(6).tolist(),
        "yaw_rate": traj.yaw_rate[::step].round(8).tolist(),
    }
    out["max_speed_mps"] = float(np.linalg.norm(traj.v_r[:, :2], axis=1).max())
    out["residuals_max"] = {n: float(np.nanmax(traj.residual(n))) for n in traj.residual_names}
    return out


def run_scenario(s: Scenario, cache_dir: Path | None = None) -> dict:
    """Run one scenario (or return its cached result). Never raises for a failing run."""
    if cache_dir is not None:
        cached = cache_dir / f"{s.key()}.json"
        if cached.exists() and (not s.keep_trajectory or cached.with_suffix(".npz").exists()):
            try:
                return json.loads(cached.read_text())
            except (OSError, json.JSONDecodeError):
                pass  # a damaged cache entry is recomputed
    t0 = time.perf_counter()
    try:
        traj = make_simulator(s).run(s.duration)
        result = summarize(s, traj)
    except Exception as exc:  # a broken scenario is a recorded failure, not a crash of the sweep
        traj = None
        result = {
            "status": "error",
            "reason": f"{type(exc).__name__}: {exc}",
            "steady": None,
            "traceback": traceback.format_exc(limit=5),
        }
    result["scenario"] = {**asdict(s)}
    result["key"] = s.key()
    result["wall_time_s"] = time.perf_counter() - t0
    if cache_dir is not None:
        cache_dir.mkdir(parents=True, exist_ok=True)
        if traj is not None and s.keep_trajectory:
            traj.save(cache_dir / f"{s.key()}.npz")
        with atomic_target(cache_dir / f"{s.key()}.json") as tmp:
            tmp.write_text(json.dumps(result))
    return result


def load_trajectory(s: Scenario, cache_dir: Path) -> Trajectory:
    return Trajectory.load(cache_dir / f"{s.key()}.npz")


def _worker(args):
    s, cache_dir = args
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    return s.name, run_scenario(s, cache_dir)


def run_all(
    scenarios: list[Scenario],
    cache_dir: Path,
    jobs: int | None = None,
    label: str = "scenarios",
    quiet: bool = False,
) -> dict[str, dict]:
    """Run every scenario (names unique) on ``jobs`` local processes; results by name."""
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ValueError("scenario names must be unique")
    jobs = jobs or os.cpu_count() or 1
    results: dict[str, dict] = {}
    todo = []
    for s in scenarios:  # cached results first: a resumed sweep starts where it stopped
        cached = cache_dir / f"{s.key()}.json"
        if cached.exists() and (not s.keep_trajectory or cached.with_suffix(".npz").exists()):
            results[s.name] = run_scenario(s, cache_dir)
        else:
            todo.append(s)
    bar = ProgressBar(label, len(scenarios), done=len(results), quiet=quiet)
    if todo:
        if jobs == 1:
            for s in todo:
                results[s.name] = run_scenario(s, cache_dir)
                bar.step(results[s.name])
        else:
            with ProcessPoolExecutor(max_workers=min(jobs, len(todo))) as pool:
                futures = [pool.submit(_worker, (s, cache_dir)) for s in todo]
                for fut in as_completed(futures):
                    name, result = fut.result()
                    results[name] = result
                    bar.step(result)
    bar.close()
    return {s.name: results[s.name] for s in scenarios}


class ProgressBar:
    """A one-line progress bar on stderr (a line per 10 % when not a terminal)."""

    def __init__(self, label: str, total: int, done: int = 0, quiet: bool = False) -> None:
        self.label, self.total, self.done, self.failed = label, total, done, 0
        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.t0 = time.perf_counter()
        self._last_decile = -1
        self._draw()

    def step(self, result: dict) -> None:
        self.done += 1
        if result.get("status") != "ok":
            self.failed += 1
        self._draw()

    def _draw(self) -> None:
        if self.quiet or self.total == 0:
            return
        frac = self.done / self.total
        width = 30
        bar = "#" * round(width * frac) + "-" * (width - round(width * frac))
        line = (
            f"{self.label}: [{bar}] {self.done}/{self.total}"
            f"{f', {self.failed} failed' if self.failed else ''}, {time.perf_counter() - self.t0:.0f} s"
        )
        if self.tty:
            sys.stderr.write("\r" + line)
            sys.stderr.flush()
        elif int(10 * frac) != self._last_decile:
            self._last_decile = int(10 * frac)
            sys.stderr.write(line + "\n")

    def close(self) -> None:
        if self.tty and not self.quiet and self.total:
            sys.stderr.write("\n")
