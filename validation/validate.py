"""``ballbot validate``: the staged checks, the thesis experiments, the reports."""

from __future__ import annotations

import datetime as dt
import json
import os
import platform
import subprocess
import time
from dataclasses import replace
from pathlib import Path

import mujoco
import rerun as rr

from ballbot.model import BallbotParams, fast
from ballbot.model.simulation import versions
from ballbot.viz import save_rrd

from . import experiments as E
from . import report
from .checks import Twin, run_checks
from .comparison import compare, tracking_scenarios
from .figures import figures
from .linearization import stage6_linearization
from .pairs import fig3_3_checks, pair_checks
from .scenarios import load_trajectory, run_all
from .staging import StagedOutput, check_outputs, exclusive

#: what a report writes into its --out (staged, renamed into place at the end)
OUTPUTS = ("figures", "fig4_3.rrd", "metrics.json", "report.md", "report.html")


def git_revision() -> str:
    try:
        root = Path(__file__).resolve().parent.parent
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
        )
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain"],
            capture_output=True,
            text=True,
            timeout=5,
        ).stdout.strip()
        return (
            out.stdout.strip() + ("+dirty" if dirty else "") if out.returncode == 0 else "unknown"
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def validate(
    out: Path,
    level: str = "default",
    engines=("standalone", "mujoco"),
    jobs=None,
    cache: Path | None = None,
    command=(),
    twin: Twin | None = None,
    quiet: bool = False,
    scheduler: str | None = None,
    pool=None,
    params: BallbotParams | None = None,
    params_name: str | None = None,
) -> dict:
    """Run everything and write the reports into ``out``; returns the metrics. The scenarios
    run on ``jobs`` local processes, the Dask cluster at ``scheduler``, or an open ``pool``.
    ``params``: the robot (default Table 3.3), named ``params_name`` in the reports; for
    another robot the thesis's claims about its own robot are "not applicable".

    An earlier report of this tool in ``out`` is replaced (figures included); a name there
    that is not this tool's, unchanged, stops it before any work (``OutputConflict``), and so
    does another command writing into ``out`` (its lock)."""
    out = Path(out)
    check_outputs(out, OUTPUTS)
    with exclusive(out):
        return _validate(out, level, engines, jobs, cache, command, twin, quiet, scheduler, pool,
                         params, params_name)  # fmt: skip


def _validate(out, level, engines, jobs, cache, command, twin, quiet, scheduler, pool, params,
              params_name) -> dict:  # fmt: skip
    t0 = time.perf_counter()
    started = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    engines = tuple(engines)
    cache = cache or (out / "cache")
    thesis = BallbotParams.thesis().to_dict()
    params = params or BallbotParams.thesis()
    robot = {k: v for k, v in params.to_dict().items() if thesis[k] != v}  # {} for Table 3.3
    params_name = params_name or ("thesis" if not robot else "custom")
    twin = replace(twin or Twin(), robot=robot)
    checks = run_checks(twin, quick=level == "quick") if "mujoco" in engines else []
    if "mujoco" in engines:  # stage 6: the linearization about upright rest, three ways
        checks += stage6_linearization(params=params, twin_params=twin.params)
    p = E.plan(level, engines)
    scen = E.scenarios(p, twin.params, robot)
    scen += tracking_scenarios(engines, robot, twin_params=twin.params)
    results = run_all(
        scen,
        cache,
        jobs=jobs,
        label=f"validate ({level})",
        quiet=quiet,
        scheduler=scheduler,
        pool=pool,
    )
    fig33 = E.fig3_3(engines, twin_params=twin.params, params=params)
    run_kw = {"jobs": jobs, "quiet": quiet, "scheduler": scheduler, "pool": pool}
    side_by_side, stage7 = compare(level, engines, cache, results, robot, twin.params, **run_kw)
    checks += pair_checks(results) + fig3_3_checks(fig33) + stage7
    checks.sort(key=lambda c: c["stage"])  # stable: each stage keeps its own order
    speed = E.steady_speed(results, params)
    speed["sensitivity"] = E.speed_sensitivity(params)  # standalone, about 1 s
    by_name = {s.name: s for s in scen}
    kept = headline_all(results, by_name, cache, engines)  # each kept trajectory loaded once
    ball_yaw = kept.get("ball_yaw", {})  # the Fig 4.3 recording: the engines' own runs only
    headline = {"ball_yaw": {e: ball_yaw[e] for e in engines if e in ball_yaw}}
    fig43_sa = results.get("fig4_3/ball_yaw/standalone", {})
    residuals = {
        "max_constraint_residual": max(
            (v for k, v in fig43_sa.get("residuals_max", {}).items() if k != "quaternion_norm"),
            default=None,
        )
    }
    claims_table = E.claims(
        results, checks, fig33, speed, residuals, params_name if robot else None, params
    )
    grids = E.sweep_grids(
        results, p.grid, p.sweep_engines, ("yaw_rate_radps", "radius_m", "speed_mps")
    )
    provenance = {
        "versions": {**versions(), "mujoco": mujoco.__version__, "rerun-sdk": rr.__version__},
        "git_revision": git_revision(),
        # which path "auto" took in this process (model/fast.py); each scenario records its own
        "implementation": "compiled" if fast.resolve("auto") else "python",
        "parameters": params.to_dict(),
        "parameter_set": params_name,
        "command": list(command),
        "level": level,
        "engines": list(engines),
        "started": started,
        "wall_time_s": 0.0,
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "jobs": jobs or os.cpu_count(),
            "executor": pool.describe() if pool is not None else {"scheduler": scheduler},
        },
        "grid": {
            v: {"amplitudes_deg": list(a), "periods_s": list(t)} for v, (a, t) in p.grid.items()
        },
        "twin": {"params": twin.params, "torque_sign": twin.torque_sign},
    }
    with StagedOutput(out) as stage:
        fig_dir = stage / "figures"
        fig_dir.mkdir()
        figs = figures(fig_dir, results, fig33, checks, kept, speed)
        if len(headline["ball_yaw"]) == 2:
            save_rrd(
                {
                    "standalone": headline["ball_yaw"]["standalone"],
                    "mujoco": headline["ball_yaw"]["mujoco"],
                },
                stage / "fig4_3.rrd",
                ghost="standalone",
                recording_name="Fig 4.3, ball_yaw: standalone vs MuJoCo",
            )
        elif headline["ball_yaw"]:
            save_rrd(next(iter(headline["ball_yaw"].values())), stage / "fig4_3.rrd")
        provenance["wall_time_s"] = time.perf_counter() - t0
        forms = E.forms_table(results, checks, kept)
        m = report.metrics(
            provenance, checks, results, claims_table, speed, fig33, grids, forms, side_by_side
        )
        problems = report.validate_against_schema(m)
        if problems:  # a bug of ours, never the user's: fail loudly
            raise RuntimeError("metrics.json does not match its schema: " + "; ".join(problems[:5]))
        (stage / "metrics.json").write_text(json.dumps(m, indent=1) + "\n")
        (stage / "report.md").write_text(report.markdown(m, figs))
        (stage / "report.html").write_text(report.html_report(m, figs, fig_dir))
    return m


def headline_all(results, by_name, cache, engines) -> dict:
    """Fig 4.3 trajectories that were kept, by variant and engine."""
    out: dict = {}
    for name, s in by_name.items():
        if (
            name.startswith("fig4_3/")
            and s.keep_trajectory
            and results[name].get("status") in ("ok", "fell")
        ):
            _, variant, engine = name.split("/")
            out.setdefault(variant, {})[engine] = load_trajectory(s, cache)
    return out
