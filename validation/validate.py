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

from . import experiments as E
from . import report
from .checks import Twin, run_checks
from .experiment import Context, Findings, overrides_of
from .experiments import sweeps
from .figures import Gallery, convergence
from .linearization import stage6_linearization
from .records import Results
from .scenarios import run_all
from .staging import StagedOutput, check_outputs, exclusive

#: what a report writes into its --out (staged, renamed into place at the end)
#: (the experiments' recordings: their RECORDINGS)
OUTPUTS = ("figures", *(name for e in E.EXPERIMENTS for name in getattr(e, "RECORDINGS", ())),
           "metrics.json", "report.md", "report.html")  # fmt: skip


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
    params = params or BallbotParams.thesis()
    run_kw = {"jobs": jobs, "quiet": quiet, "scheduler": scheduler, "pool": pool}
    robot = overrides_of(params)
    params_name = params_name or ("thesis" if not robot else "custom")
    twin = replace(twin or Twin(), robot=robot)
    ctx = Context(level=level, engines=engines, params=params,
                  robot_name=params_name if robot else None, twin_params=dict(twin.params),
                  cache=cache, run_kw=run_kw)  # fmt: skip
    # the staged checks (stages 1-3, 5, and 6: the linearization about upright rest, three ways)
    staged = []
    if "mujoco" in engines:
        staged = run_checks(twin, quick=level == "quick")
        staged += stage6_linearization(params=params, twin_params=twin.params)
    runs = E.runs(ctx)
    entries = run_all([r.scenario for r in runs], cache, label=f"validate ({level})", **run_kw)
    results = Results.of(runs, entries)
    found = [e.evaluate(ctx, results, staged) for e in E.EXPERIMENTS]
    checks = staged + [c for f in found for c in f.checks]
    checks.sort(key=lambda c: c.stage)  # stable: each stage keeps its own order
    parts = {k: v for f in found for k, v in f.metrics.items()}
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
            v: {"amplitudes_deg": list(a), "periods_s": list(t)}
            for v, (a, t) in sweeps.grid(level).items()
        },
        "twin": {"params": twin.params, "torque_sign": twin.torque_sign},
    }
    with StagedOutput(out) as stage:
        fig_dir = stage / "figures"
        fig_dir.mkdir()
        figs = _figures(fig_dir, found, staged)
        for f in found:
            for name, write in f.recordings.items():
                assert name in OUTPUTS, f"{name}: a recording its experiment does not declare"
                write(stage / name)
        provenance["wall_time_s"] = time.perf_counter() - t0
        rep = report.Report(provenance, checks, results, [c for f in found for c in f.claims],
                            parts, [x for f in found for x in f.sections])  # fmt: skip
        m = rep.metrics()
        problems = report.validate_against_schema(m)
        if problems:  # a bug of ours, never the user's: fail loudly
            raise RuntimeError("metrics.json does not match its schema: " + "; ".join(problems[:5]))
        (stage / "metrics.json").write_text(json.dumps(m, indent=1) + "\n")
        (stage / "report.md").write_text(report.markdown(rep, figs))
        (stage / "report.html").write_text(report.html_report(rep, figs, fig_dir))
    return m


def _figures(out_dir: Path, findings: list[Findings], staged) -> list[tuple[str, str, str]]:
    """Draw every experiment's figures and the staged checks' into ``out_dir`` (PNG); returns
    [(file name, caption, report section)]."""
    gallery = Gallery(out_dir)
    for f in findings:
        for draw in f.figures:
            draw(gallery.add)
    convergence(staged, gallery.add)
    return gallery.made
