"""``ballbot mjcf``: export the MJCF twin (robot and scene files) for a parameter set."""

from __future__ import annotations

import argparse

from ballbot.mjcf.names import FORMS, MJCF_VARIANTS
from ballbot.model import ParameterError
from ballbot.validation.staging import StagedOutput

from .common import UsageError, add_param_flags, load_params, output_path, require_folder


def add_parser(subparsers) -> argparse.ArgumentParser:
    exp = subparsers.add_parser(
        "mjcf",
        help="export the MJCF twin for a parameter set (standalone XML for other projects)",
        description="Write DIR/ballbot.xml (or ballbot_imd.xml), the robot edited to the given "
        "parameters, and its scene file with floor and light.",
    )
    exp.add_argument(
        "--variant",
        choices=MJCF_VARIANTS,
        default="ball_yaw",
        help="ball_yaw (default; three body-frame torques) or imd (two, the relative yaw held by "
        "the contact pair)",
    )
    add_param_flags(exp)
    exp.add_argument(
        "--form",
        choices=FORMS,
        default="tree",
        help="tree (default) or freebody (two free bodies + equality constraint)",
    )
    exp.add_argument("--out", type=output_path, required=True, metavar="DIR", help="output folder")
    exp.set_defaults(func=run)
    return exp


def run(args) -> int:
    from ballbot.mjcf.builder import export  # MuJoCo: here, not for ``ballbot mjcf --help``

    try:
        params = load_params(args)
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    require_folder("--out", args.out)
    with StagedOutput(args.out) as stage:
        written = export(params, args.variant, stage, form=args.form)
    for path in written:
        print(f"wrote {args.out / path.name}")
    return 0
