"""``ballbot sweep``: the amplitude × period grids of Figs 4.12–4.14, streamed to disk.

The scenarios are exactly the ``sweep/…`` scenarios of the report's sweeps experiment (built by
:func:`experiments.sweeps.grid_runs`); ``thesis`` is the full level's grid, 1° × 1 s over the
thesis's ranges. Each finished run is appended to ``DIR/results.jsonl`` as one JSON line
(written with one unbuffered ``write``), so the file holds finished runs only and an interrupted
sweep leaves a valid file; every result is also cached, so running the same command again
resumes. ``DIR/summary.json`` (written atomically at the end) has the counts, the wall time and
throughput, where it ran, and per variant and engine the grids of the steady figures.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

from ballbot.mjcf.names import MJCF_VARIANTS
from ballbot.model.fileio import atomic_target, strict_json
from ballbot.model.simulation import PACKAGE_VERSION

from .experiments import sweeps
from .progress import ProgressBar
from .records import Result, Run
from .scenarios import Scenario, _Pool, iter_results
from .staging import check_outputs, claim_outputs

GRIDS = {"thesis": "full", "default": "default", "quick": "quick"}  # grid -> plan level
VARIANTS = MJCF_VARIANTS  # the twin's variants (mjcf.names)
ENGINES = ("standalone", "mujoco")
FIGURES = ("speed_mps", "radius_m", "yaw_rate_radps", "attitude_error_rms_deg")


#: what a sweep writes into its output folder
OUTPUT_NAMES = ("results.jsonl", "summary.json")


def sweep_scenarios(grid: str, engines=ENGINES, variants=VARIANTS) -> list[Scenario]:
    """The grid's scenarios for the given engines and variants."""
    full = sweeps.grid(GRIDS[grid])
    return [r.scenario for r in sweeps.grid_runs({v: full[v] for v in variants}, tuple(engines))]


def _slim(result: dict) -> dict:
    """What the summary keeps of a run: where it sits in the grid and its steady figures."""
    steady = result.get("steady") if result.get("status") == "ok" else None
    sc = result.get("scenario", {})
    return {
        "status": result.get("status"),
        "scenario": {k: sc.get(k) for k in ("amplitude_deg", "period", "variant", "engine")},
        "steady": {k: steady.get(k) for k in FIGURES} if steady else None,
    }


def _typed(s: Scenario, result: dict) -> Result:
    """A sweep run's result as the grids read it (its series left out: the summary has none)."""
    return Result.from_entry(Run(s, sweeps.NAME), {k: v for k, v in result.items() if k != "series"})


def _none_for_nan(grid) -> list:
    return [[None if v is None or math.isnan(v) else float(v) for v in row] for row in grid]


class JsonLines:
    """Append-only JSON lines: each record is one ``os.write`` of a complete line."""

    def __init__(self, path: Path) -> None:
        self.path = path
        flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_APPEND | os.O_NOFOLLOW
        self.fd = os.open(path, flags, 0o666)
        self.count = 0

    def write(self, record: dict) -> None:
        data = memoryview(strict_json(record, indent=None, note_nulls=True).encode())
        while data:
            data = data[os.write(self.fd, data) :]
        self.count += 1

    def close(self) -> None:
        os.close(self.fd)


def run_sweep(
    scenarios: list[Scenario],
    out: Path,
    cache_dir: Path,
    pool: _Pool,
    label: str = "sweep",
    quiet: bool = False,
    meta: dict | None = None,
) -> dict:
    """Run the scenarios on ``pool``, streaming results to ``out``; returns the summary."""
    check_outputs(out, OUTPUT_NAMES)  # a user's file, folder, symlink or fifo: not touched
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    slim: dict[str, dict] = {}
    typed: list[Result] = []  # what the grids are formed from
    failures = []
    bar = ProgressBar(label, len(scenarios), quiet=quiet)
    lines = JsonLines(out / "results.jsonl")
    claim_outputs(out, ["results.jsonl"], exact=False)  # it grows: ours while a regular file
    by_name = {s.name: s for s in scenarios}
    results = iter_results(scenarios, cache_dir, pool=pool)
    try:
        for name, result in results:
            lines.write({"name": name, **result})
            slim[name] = _slim(result)
            typed.append(_typed(by_name[name], result))
            if result.get("status") != "ok":
                failures.append(
                    {"name": name, "status": result.get("status"), "reason": result.get("reason")}
                )
            bar.step(result)
    finally:  # closed now, not when the traceback is freed: an interrupted pool stops its
        results.close()  # workers before the process exits (scenarios._stop_workers)
        lines.close()
        bar.close()
    wall = time.perf_counter() - t0
    computed = pool.stats["computed"]
    grids = {
        name: {k: _none_for_nan(v) if k in FIGURES else v for k, v in entry.items()}
        for name, entry in sweeps.sweep_grids(typed, VARIANTS, ENGINES, FIGURES).items()
    }
    summary = {
        **(meta or {}),
        "runs": len(slim),
        "ok": sum(r["status"] == "ok" for r in slim.values()),
        "failed": len(failures),
        "cached": pool.stats["cached"],
        "computed": computed,
        "wall_time_s": wall,
        "runs_per_minute": 60.0 * computed / wall if computed and wall > 0 else None,
        "executor": pool.describe(),
        "max_in_flight": pool.max_in_flight,
        "package_version": PACKAGE_VERSION,
        "failures": failures,
        "grids": grids,
        "grid_rows_columns": "values[i][j] at amplitudes_deg[i], periods_s[j]; null where the "
        "run failed or has no steady window",
    }
    with atomic_target(out / "summary.json") as tmp:
        tmp.write_text(strict_json(summary, note_nulls=True))
    claim_outputs(out, ["summary.json"])
    return summary
