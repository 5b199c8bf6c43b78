"""``ballbot bench``: model cost vs ``mj_step``, closed-loop real-time factors, sweep throughput
(``ballbot.validation.bench`` does the work; imported when the command runs)."""

from __future__ import annotations

import argparse

from ballbot.validation.staging import claim_file

from .common import check_jobs, output_path, require_own_file


def add_parser(subparsers) -> argparse.ArgumentParser:
    bench = subparsers.add_parser(
        "bench",
        help="measure model cost vs mj_step, closed-loop real-time factors, sweep throughput",
        description="Performance in one run on this machine: the standalone derivative vs "
        "mj_step on the same states, the Fig 4.3 closed loop on each engine and controller, "
        "sweep throughput for the default report's grids, and the Gymnasium environments' "
        "baselines, speed and sim gap.",
    )
    bench.add_argument(
        "--json",
        type=output_path,
        default=None,
        metavar="FILE",
        help="also write the results as JSON",
    )
    bench.add_argument("--quick", action="store_true", help="shorter runs (a smoke test)")
    bench.add_argument(
        "--envs",
        action="store_true",
        help="only the Gymnasium environments: the policies' returns per task, steps per second "
        "of the MuJoCo, standalone and MJX environments, and their sim gap to the standalone "
        "model (docs/envs.md)",
    )
    bench.add_argument(
        "--grid",
        choices=("sample", "default", "full"),
        default="sample",
        help="sweep throughput over: 4 runs per engine of the default grid (sample, the default), "
        "the whole default grid (default), or the full thesis grids at 1° × 1 s on both engines "
        "(full)",
    )
    bench.add_argument(
        "--jobs", type=int, default=None, help="sweep processes (default: all cores)"
    )
    bench.set_defaults(func=run)
    return bench


def run(args) -> int:
    from ballbot.validation.bench import bench, table, write_json

    check_jobs(args.jobs)
    require_own_file("--json", args.json, "a benchmark record")  # proved by the manifest
    result = bench(quick=args.quick, jobs=args.jobs, grid=args.grid, envs_only=args.envs)
    print(table(result))
    if args.json is not None:
        write_json(result, args.json)
        claim_file(args.json)  # ours now: a later run may replace it
        print(f"wrote {args.json}")
    return 0
