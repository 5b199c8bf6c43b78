"""``ballbot view``: open a saved ``.rrd`` in the Rerun viewer."""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

from rerun.chunk import RrdReader

from ballbot.viz.stream import rerun_cli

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
    return subprocess.call([*rerun_cli(), str(args.file)])


def _check_rrd(path: Path) -> None:
    if not path.is_file():
        raise UsageError(f"{path}: no such file")
    try:
        reader = RrdReader(path)
        ok = bool(reader.recordings())
    except Exception as exc:  # the reader's errors are plain exceptions
        raise UsageError(f"{path}: not a Rerun recording ({exc})") from None
    if not ok:
        raise UsageError(f"{path}: contains no recording")
