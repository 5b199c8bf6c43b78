"""``ballbot accuracy``: the MJCF twin under integrator × time step × option set against the
standalone model on one thesis scenario (``ballbot.validation.accuracy`` does the work)."""

from __future__ import annotations

import argparse

from ballbot.model.fileio import strict_json
from ballbot.validation.accuracy import INTEGRATORS, TIMESTEPS, markdown, run_accuracy
from ballbot.validation.staging import StagedOutput

from .common import (
    UsageError,
    _open_pool,
    add_scenario_flags,
    add_variants_flag,
    check_scenario_flags,
    chosen_variants,
    flag_type,
)


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "accuracy",
        help="the MJCF twin under Euler/implicitfast/RK4 x 1/2/5/10 ms x scene/MuJoCo-default "
        "options (the IMD also as the soft damper)",
        description="Run one thesis scenario (default Fig 4.3: A = 10 deg, T = 5 s, 3D ID, "
        "60 s) on the standalone model and on the MJCF twin under every integrator, time step "
        "and option set (the scene file's, or MuJoCo's defaults as <include> and MjSpec.attach "
        "give them); write DIR/accuracy.json and DIR/accuracy.md (mjcf/README.md quotes it). "
        "Results are cached (--cache), so an interrupted run resumes.",
    )
    add_variants_flag(
        p, "the twin's variant (default: both; the IMD also as the 0.3.0 file's soft damper)"
    )
    p.add_argument(
        "--amplitude",
        type=flag_type("--amplitude"),
        default=10.0,
        metavar="DEG",
        help="the circle's amplitude A in degrees (default 10, Fig 4.3's)",
    )
    p.add_argument(
        "--period",
        type=flag_type("--period"),
        default=5.0,
        metavar="S",
        help="the circle's period T in seconds (default 5, Fig 4.3's)",
    )
    p.add_argument(
        "--duration",
        type=flag_type("--duration"),
        default=60.0,
        metavar="S",
        help="seconds simulated (default 60; at least the 10 s spiral-out, 10 s of settling and "
        "one period)",
    )
    p.add_argument(
        "--integrator",
        action="append",
        choices=INTEGRATORS,
        default=None,
        help="only these integrators (repeat the flag; default: all three)",
    )
    p.add_argument(
        "--timestep",
        action="append",
        type=flag_type("--timestep"),
        default=None,
        metavar="S",
        help="only these time steps (repeat the flag; default: 0.001, 0.002, 0.005 and 0.01)",
    )
    add_scenario_flags(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    if args.duration < 10.0 + 10.0 + args.period:
        raise UsageError(
            f"--duration {args.duration:g} s leaves no whole period of {args.period:g} s after "
            "the 10 s spiral-out and 10 s of settling for the steady window"
        )
    check_scenario_flags(args)
    variants = chosen_variants(args)
    with _open_pool(args) as pool:  # connect first: a bad scheduler fails before any work
        table = run_accuracy(
            args.cache or args.out / "cache",
            variants,
            args.amplitude,
            args.period,
            args.duration,
            args.jobs,
            args.quiet,
            pool=pool,
            integrators=tuple(dict.fromkeys(args.integrator or INTEGRATORS)),
            timesteps=tuple(dict.fromkeys(args.timestep or TIMESTEPS)),
        )
    table["command"] = ["ballbot", *args.argv]
    with StagedOutput(args.out) as stage:
        (stage / "accuracy.json").write_text(strict_json(table))
        (stage / "accuracy.md").write_text(markdown(table))
    failed = [r for r in table["rows"] if r["status"] != "ok"]
    print(
        f"{len(table['rows'])} settings, {len(failed)} ended early; "
        f"wrote {args.out}/accuracy.json, accuracy.md"
    )
    return 0
