"""``ballbot mjcf``: export the MJCF twin (robot and scene files) for a parameter set."""

from __future__ import annotations

import argparse

from ballbot.mjcf.names import FORMS, MJCF_VARIANTS
from ballbot.model import ParameterError
from ballbot.model.drive import KINDS, resolve_drive
from ballbot.validation.staging import StagedOutput

from .common import UsageError, add_param_flags, load_params, output_path, require_folder


def add_parser(subparsers) -> argparse.ArgumentParser:
    exp = subparsers.add_parser(
        "mjcf",
        help="export the MJCF twin for a parameter set (standalone XML for other projects)",
        description="Write DIR/ballbot.xml (or ballbot_imd.xml), the robot edited to the given "
        "parameters, and its scene file with floor and light. With --drive, the drive-level "
        "robot instead: DIR/ballbot_omni.xml or ballbot_imd_rollers.xml (wheels with passive "
        "rollers and their motors, from the parameter set's [drive] table) and its scene.",
    )
    exp.add_argument(
        "--variant",
        choices=MJCF_VARIANTS,
        default=None,
        help="ball_yaw (default; three body-frame torques) or imd (two, the relative yaw held by "
        "the contact pair); with --drive, the drive's (omni: ball_yaw, imd-rollers: imd)",
    )
    add_param_flags(exp)
    exp.add_argument(
        "--form",
        choices=FORMS,
        default="tree",
        help="tree (default) or freebody (two free bodies + equality constraint)",
    )
    exp.add_argument(
        "--drive",
        choices=("ideal", *KINDS),
        default="ideal",
        help="ideal (default: the thesis's torques between body and ball) or the parameter set's "
        "omni or imd-rollers drive, as wheels with passive rollers (kugle has an omniwheel "
        "drive, cmu an IMD one)",
    )
    exp.add_argument("--out", type=output_path, required=True, metavar="DIR", help="output folder")
    exp.set_defaults(func=run)
    return exp


def run(args) -> int:
    from ballbot.mjcf.builder import export  # MuJoCo: here, not for ``ballbot mjcf --help``

    try:
        params = load_params(args)
        drive = resolve_drive(args.drive, args.params)  # a DriveError is a ParameterError
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    if drive is not None:
        from ballbot.mjcf.drive import export_drive, variant_of

        if args.variant not in (None, variant_of(drive)):
            raise UsageError(f"--drive {drive.kind} drives the {variant_of(drive)} variant, not "
                             f"--variant {args.variant}")  # fmt: skip
        if args.form != "tree":
            raise UsageError(f"--drive {drive.kind} builds the tree form, not --form {args.form}")
    require_folder("--out", args.out)
    with StagedOutput(args.out) as stage:
        if drive is None:
            written = export(params, args.variant or "ball_yaw", stage, form=args.form)
        else:
            try:
                written = export_drive(params, drive, stage)
            except ValueError as exc:  # TwinError, DriveError: the drive cannot be built
                raise UsageError(str(exc)) from None
    for path in written:
        print(f"wrote {args.out / path.name}")
    return 0
