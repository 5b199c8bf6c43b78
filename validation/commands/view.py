"""``ballbot view``: open a saved ``.rrd`` in the Rerun viewer."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import warnings
from pathlib import Path

from rerun.chunk import RrdReader

from ballbot.model.lifeline import dying_with_this_process
from ballbot.viz.stream import rerun_cli, rerun_program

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
    _check_rrd(args.file)
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise UsageError(
            "no display to open the viewer on (neither DISPLAY nor WAYLAND_DISPLAY is set); "
            f"serve it to a browser instead: {Path(rerun_cli()[0]).name} --serve-web --bind "
            f"127.0.0.1 {args.file}, or run the scenario with ballbot simulate ... --serve"
        )
    # the viewer's own gRPC server binds to this machine only, not every interface; the
    # viewer ends with this process, SIGKILL included (ballbot.model.lifeline)
    viewer = [*rerun_program(), "--bind", "127.0.0.1", str(args.file)]
    return subprocess.call(dying_with_this_process(viewer))


def _check_rrd(path: Path) -> None:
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
