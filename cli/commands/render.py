"""``ballbot render``: pictures of the shipped MJCF scenes, rendered offscreen (EGL or OSMesa;
``ballbot.mjcf.render`` does the work in a child process with a headless OpenGL)."""

from __future__ import annotations

import argparse

from ballbot.mjcf.render import HEIGHT, WIDTH, RenderError, render_scenes, view_names
from ballbot.validation.staging import StagedOutput

from .common import UsageError, output_path, require_folder


def add_parser(subparsers) -> argparse.ArgumentParser:
    views = view_names()
    p = subparsers.add_parser(
        "render",
        help="render PNG pictures of the shipped MJCF scenes offscreen (EGL or OSMesa)",
        description="Render each shipped scene in its home keyframe, and the ball-yaw robot with "
        "its collision shapes and after a passive fall, to DIR/NAME.png (mjcf/images holds the "
        "README's). Uses MUJOCO_GL if set, else EGL, then OSMesa. Views: " + ", ".join(views),
    )
    p.add_argument("views", nargs="*", metavar="VIEW", help="views to render (default: all)")
    p.add_argument("--out", type=output_path, required=True, metavar="DIR", help="output folder")
    p.add_argument("--width", type=int, default=WIDTH, help=f"pixels (default {WIDTH})")
    p.add_argument("--height", type=int, default=HEIGHT, help=f"pixels (default {HEIGHT})")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    unknown = [v for v in args.views if v not in view_names()]
    if unknown:
        raise UsageError(
            f"unknown view {', '.join(unknown)}; choose from {', '.join(view_names())}"
        )
    for name, value in (("--width", args.width), ("--height", args.height)):
        if not 16 <= value <= 4096:
            raise UsageError(f"{name} must be between 16 and 4096 pixels, got {value}")
    require_folder("--out", args.out)
    for view in args.views or view_names():
        target = args.out / f"{view}.png"
        if target.is_symlink() or (target.exists() and not target.is_file()):
            raise UsageError(f"{target} exists and is not a regular file; not replacing it")
    try:
        with StagedOutput(args.out) as stage:
            written = render_scenes(stage, args.views or None, args.width, args.height)
    except RenderError as exc:
        raise UsageError(str(exc)) from None
    print(f"wrote {', '.join(str(args.out / p.name) for p in written)}")
    return 0
