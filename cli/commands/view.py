"""``ballbot view``: open a saved ``.rrd`` in the Rerun viewer."""

from __future__ import annotations

import argparse
import subprocess
import sys
import warnings
from pathlib import Path

from ballbot.model.lifeline import dying_with_this_process

from .common import UsageError


def add_parser(subparsers) -> argparse.ArgumentParser:
    view = subparsers.add_parser(
        "view",
        help="open a saved .rrd in the Rerun viewer",
        description="Open FILE.rrd (from simulate --rrd, rrd or validate) in the Rerun viewer "
        "of the installed rerun-sdk. It needs a display; without one, serve the recording to a "
        "browser instead: ballbot simulate ... --serve, or rerun --serve-web FILE.rrd.",
    )
    view.add_argument("file", type=Path, metavar="FILE.rrd", help="the recording to open")
    view.set_defaults(func=run)
    return view


def run(args) -> int:
    # here, not above: ``ballbot view --help`` imports no Rerun
    from ballbot.viz.stream import no_display, rerun_cli, rerun_program

    _check_rrd(args.file)
    if problem := no_display():
        raise UsageError(
            f"{problem} to open the viewer on; serve it to a browser instead: "
            f"{Path(rerun_cli()[0]).name} --serve-web --bind 127.0.0.1 {args.file}, "
            "or run the scenario with ballbot simulate ... --serve"
        )
    # the viewer's own gRPC server binds to this machine only, not every interface; the
    # viewer ends with this process, SIGKILL included (ballbot.model.lifeline)
    viewer = [*rerun_program(), "--bind", "127.0.0.1", str(args.file)]
    status = subprocess.call(dying_with_this_process(viewer))
    if status != 0:  # the viewer said why above (its own lines); this names who failed
        print(
            f"ballbot: error: the Rerun viewer exited with status {status} "
            f"({' '.join(viewer[:1])} {args.file})",
            file=sys.stderr,
        )
    return status


def _check_rrd(path: Path) -> None:
    from rerun.chunk import RrdReader

    if not path.is_file():
        raise UsageError(f"{path}: no such file")
    try:
        with warnings.catch_warnings(record=True) as seen:  # said below, in one line
            warnings.simplefilter("always")
            reader = RrdReader(path)
            ok = bool(reader.recordings())
        if any("no footer" in str(w.message) for w in seen):
            print(
                f"ballbot: note: {path} has no footer (a recording cut short, or streamed); "
                "the viewer reads it whole",
                file=sys.stderr,
            )
    except Exception as exc:  # the reader's errors are plain exceptions
        raise UsageError(f"{path}: not a Rerun recording ({exc})") from None
    if not ok:
        raise UsageError(f"{path}: contains no recording")
