"""``ballbot sweep``: the amplitude x period grids, locally or on a Dask cluster
(``ballbot.validation.sweep`` does the work; imported when the command runs)."""

from __future__ import annotations

import argparse
import sys

from .common import (
    ENGINES,
    _open_pool,
    add_scenario_flags,
    add_variants_flag,
    check_scenario_flags,
    chosen_variants,
)


def add_parser(subparsers) -> argparse.ArgumentParser:
    sw = subparsers.add_parser(
        "sweep",
        help="run the amplitude x period grids (Figs 4.12-4.14), locally or on a Dask cluster",
        description="The sweep/... scenarios of the validation (3D ID circles over amplitude x "
        "period), one JSON line per finished run in DIR/results.jsonl, DIR/summary.json at the "
        "end (counts, wall time, runs per minute, the grids of steady speed, radius, yaw rate, "
        "attitude error). Results are cached: the same command resumes an interrupted sweep. "
        "Failed runs are recorded, not fatal.",
    )
    sw.add_argument(
        "--grid",
        choices=("thesis", "default", "quick"),
        default="default",
        help="thesis: 1 deg x 1 s over the thesis's ranges (ball_yaw A 3-15 deg, T 2-10 s; imd "
        "A 1-10 deg, T 5-20 s); default: the report's coarser grid; quick: 2 x 2 (default: "
        "default)",
    )
    sw.add_argument(
        "--engine",
        choices=("both", *ENGINES),
        default="both",
        help="the engines to run the grid on (default: both; on MuJoCo the IMD grid runs in "
        "both hard forms, the file's contact pair and the frictionloss IMD)",
    )
    add_variants_flag(sw, "the variants whose grids to run (default: both)")
    add_scenario_flags(sw)
    sw.set_defaults(func=run)
    return sw


def run(args) -> int:
    from ballbot.validation.staging import check_outputs, exclusive
    from ballbot.validation.sweep import OUTPUT_NAMES, run_sweep, sweep_scenarios

    check_scenario_flags(args)
    check_outputs(args.out, OUTPUT_NAMES)  # before the pool: a user's file is not touched
    engines = ENGINES if args.engine == "both" else (args.engine,)
    variants = chosen_variants(args)
    scenarios = sweep_scenarios(args.grid, engines, variants)
    cache = args.cache or (args.out / "cache")
    meta = {
        "command": ["ballbot", *args.argv],
        "grid": args.grid,
        "engines": list(engines),
        "variants": list(variants),
    }
    with _open_pool(args) as pool, exclusive(args.out):  # connect before anything is written
        try:
            s = run_sweep(
                scenarios, args.out, cache, pool, f"sweep ({args.grid})", args.quiet, meta
            )
        except KeyboardInterrupt:
            print(
                f"ballbot: interrupted; {args.out}/results.jsonl holds the finished runs and the "
                f"cache {cache} keeps them: run the same command to resume",
                file=sys.stderr,
            )
            return 130
    rate = f", {s['runs_per_minute']:.1f} runs/min" if s["runs_per_minute"] else ""
    print(
        f"{s['runs']} runs ({s['failed']} failed, {s['cached']} from the cache) in "
        f"{s['wall_time_s']:.1f} s{rate} on {_where(s['executor'])}; "
        f"wrote {args.out}/results.jsonl, summary.json"
    )
    return 0


def _where(executor: dict) -> str:
    if executor["backend"] == "dask":
        return f"{executor['scheduler']} ({executor['workers']} workers)"
    return f"{executor['jobs']} local process{'es' if executor['jobs'] != 1 else ''}"
