"""``ballbot linearize``: A, B of the 3D model about upright rest in minimal coordinates, its
eigenvalues, the unstable pole's time constant and the controllability rank
(:mod:`ballbot.model.linear`)."""

from __future__ import annotations

import argparse

import numpy as np

from ballbot.model import ParameterError, SpatialModel
from ballbot.model.drive import KINDS, resolve_drive
from ballbot.model.fileio import atomic_target, strict_json
from ballbot.model.linear import LINEARIZED_VARIANTS
from ballbot.validation.staging import claim_file

from .common import (
    UsageError,
    add_param_flags,
    load_params,
    output_path,
    require_own_file,
)


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "linearize",
        help="linearized dynamics about upright rest: A, B, poles, controllability",
        description="Continuous-time A, B of the 3D model about upright rest, in the "
        "coordinates (theta_x, theta_y, psi, p_x, p_y and their rates; the IMD's psi_dot follows "
        "from its constraint); the inputs are the body torques (tau_x, tau_y, tau_z; the IMD has "
        "no tau_z). Central differences through the exact solve, entries good to ~1e-9 "
        "relative.",
    )
    p.add_argument(
        "--variant",
        choices=LINEARIZED_VARIANTS,
        default="ball_yaw",
        help="the model variant to linearize about upright rest (default: ball_yaw)",
    )
    add_param_flags(p)
    p.add_argument(
        "--drive",
        choices=("ideal", *KINDS),
        default="ideal",
        help="the drive between body and ball: ideal, the thesis's torque (default), or the "
        "parameter set's omni or imd-rollers drive (its [drive] table; kugle has an omniwheel "
        "one), whose wheels' inertia enters the model (docs/design.md §3.1)",
    )
    p.add_argument(
        "--json",
        type=output_path,
        default=None,
        metavar="FILE",
        help="also write the record here as JSON (without it: printed only)",
    )
    p.set_defaults(func=run)
    return p


def _matrix(name: str, M: np.ndarray, rows, cols) -> list[str]:
    lines = [f"{name} ({M.shape[0]}×{M.shape[1]}):", " " * 12 + "".join(f"{c:>12s}" for c in cols)]
    for r, row in zip(rows, M, strict=True):
        lines.append(f"{r:>12s}" + "".join(f"{v:12.5g}" for v in row))
    return lines


def run(args) -> int:
    require_own_file("--json", args.json, "a linearization record")  # proved by the manifest
    try:
        params = load_params(args)
        drive = resolve_drive(args.drive, args.params)
        model = SpatialModel(params, args.variant, drive=drive)
    except ParameterError as exc:  # a DriveError too
        raise UsageError(str(exc)) from None
    lin = model.linearize()
    lines = [f"{args.variant}, about upright rest; {lin.method}"]
    ideal_pole = None
    if drive is not None:
        J = model.drive_inertia
        lines.append(
            f"drive: {drive.kind}, {len(drive.contacts)} contacts ({len(drive.driven)} driven); "
            f"its inertia J_d in B (kg m²): diag {np.diag(J).round(6).tolist()}"
            + ("" if np.allclose(J, np.diag(np.diag(J))) else " (with products)")
        )
        ideal_pole = float(np.max(SpatialModel(params, args.variant).linearize().eigenvalues.real))
    lines += _matrix("A", lin.A, lin.coordinates, lin.coordinates)
    lines += _matrix("B", lin.B, lin.coordinates, lin.inputs)
    ev = ", ".join(
        f"{e.real:.5g}{e.imag:+.3g}j" if e.imag else f"{e.real:.5g}" for e in lin.eigenvalues
    )
    lines.append(f"eigenvalues (1/s): {ev}")
    tc = lin.unstable_time_constant
    lines.append(f"unstable pole's time constant: {tc:.4g} s" if tc else "no unstable pole")
    if ideal_pole is not None:
        pole = float(np.max(lin.eigenvalues.real))
        lines.append(f"unstable pole {pole:.5g} 1/s; without the drive's inertia {ideal_pole:.5g} "
                     f"1/s ({(pole - ideal_pole) / ideal_pole:+.2%})")  # fmt: skip
    rank = lin.controllability_rank()
    lines.append(
        f"controllability rank: {rank} of {lin.A.shape[0]}"
        + ("" if rank == lin.A.shape[0] else " (the IMD's yaw ψ has no input)")
    )
    print("\n".join(lines))
    if args.json is not None:
        with atomic_target(args.json) as tmp:
            record = {
                **lin.as_dict(),
                "parameters": params.to_dict(),
                "parameter_set": args.params or "thesis",
                "drive": None if drive is None else drive.describe(),
                "unstable_pole_without_drive_inertia": ideal_pole,
            }
            tmp.write_text(strict_json(record))
        claim_file(args.json)  # ours now: a later run may replace it
        print(f"wrote {args.json}")
    return 0
