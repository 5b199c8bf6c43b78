"""``ballbot rrd``: saved trajectories (``.npz``) to one Rerun recording, side by side."""

from __future__ import annotations

import argparse
from pathlib import Path

from ballbot.validation.staging import claim_file

from .common import UsageError, output_path, require_own_file, require_rerun


def add_parser(subparsers) -> argparse.ArgumentParser:
    rrd = subparsers.add_parser(
        "rrd",
        help="write saved trajectories (.npz) to one Rerun recording, side by side",
        description="One run, or several overlaid on a shared sim-time timeline (e.g. the "
        "standalone and MuJoCo runs of one scenario), with a default blueprint.",
    )
    rrd.add_argument(
        "trajectories",
        type=Path,
        nargs="+",
        metavar="TRAJECTORY.npz",
        help="runs saved by simulate (trajectory.npz), one or more",
    )
    rrd.add_argument(
        "--out",
        type=output_path,
        required=True,
        metavar="FILE.rrd",
        help="the recording to write (an existing file only if this tool wrote it)",
    )
    rrd.add_argument(
        "--ghost",
        default=None,
        metavar="LABEL",
        help="draw this run translucent (labels: the runs' engines, e.g. standalone)",
    )
    rrd.set_defaults(func=run)
    return rrd


def run(args) -> int:
    # here, not above: ``ballbot rrd --help`` imports no Rerun
    from ballbot.model.trajectory import Trajectory
    from ballbot.viz import save_rrd

    require_rerun(f"a recording ({args.out})")
    runs = {}
    for path in args.trajectories:
        try:
            traj = Trajectory.load(path)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        label = traj.metadata.get("engine", "run")
        base, k = label, 2
        while label in runs:
            label, k = f"{base}{k}", k + 1
        runs[label] = traj
    if args.ghost is not None and args.ghost not in runs:
        raise UsageError(f"--ghost {args.ghost}: not one of the runs ({', '.join(runs)})")
    require_own_file("--out", args.out, "a Rerun recording")
    save_rrd(runs, args.out, ghost=args.ghost)
    claim_file(args.out)
    print(f"wrote {args.out} ({', '.join(runs)})")
    return 0
