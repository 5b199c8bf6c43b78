"""``ballbot validate``: the staged standalone-vs-MuJoCo checks, the thesis's experiments and the
report (``ballbot.validation.validate`` does the work; imported when the command runs)."""

from __future__ import annotations

import argparse
import sys

from ballbot.model import ParameterError

from .common import (
    ENGINES,
    UsageError,
    _open_pool,
    add_param_flags,
    add_scenario_flags,
    check_scenario_flags,
    require_rerun,
    resolve_params_flag,
)


def add_parser(subparsers) -> argparse.ArgumentParser:
    val = subparsers.add_parser(
        "validate",
        help="cross-check standalone vs MuJoCo, reproduce the thesis's experiments, write reports",
        description="Staged checks (state mapping, instantaneous dynamics, open-loop horizons, "
        "closed-loop scenarios, convergence) and the thesis's experiments; writes DIR/report.html, "
        "report.md, metrics.json, figures/ and fig4_3.rrd. Exit status 1 when a check fails. Without "
        "--quick or --full: the default level (make report), the thesis's experiments at the "
        "report's resolution, about 2.5 min on 2 cores.",
    )
    level = val.add_mutually_exclusive_group()
    level.add_argument(
        "--quick", action="store_true", help="short runs, a 2x2 grid (about 2 min on 2 cores)"
    )
    level.add_argument(
        "--full",
        action="store_true",
        help="the thesis grids at 1 deg x 1 s on both engines (about 11 min on 2 cores)",
    )
    val.add_argument(
        "--engine",
        choices=("both", *ENGINES),
        default="both",
        help="engines for the scenarios (default both; the cross-checks need mujoco)",
    )
    add_param_flags(
        val,
        damping=False,
        extra="default: thesis; for another robot every check runs for it and the thesis's "
        "claims about its own robot show as not applicable",
    )
    add_scenario_flags(val)
    val.set_defaults(func=run)
    return val


def run(args) -> int:
    from ballbot.validation.validate import validate

    try:
        params, params_name = resolve_params_flag(args.params)
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    check_scenario_flags(args)
    require_rerun("the report's Fig 4.3 recording (fig4_3.rrd)")
    level = "quick" if args.quick else ("full" if args.full else "default")
    engines = ("standalone", "mujoco") if args.engine == "both" else (args.engine,)
    with _open_pool(args) as pool:  # connect first: a bad scheduler fails before any work
        m = validate(
            args.out,
            level,
            engines,
            args.jobs,
            args.cache,
            ["ballbot", *args.argv],
            quiet=args.quiet,
            pool=pool,
            params=params,
            params_name=params_name,
        )
    from ballbot.validation.report import headline

    s = m["summary"]
    print(headline(s))
    for c in m["checks"]:
        if not c["passed"]:
            measured = "not finite" if c["measured"] is None else f"{c['measured']:.3g}"
            print(f"  FAILED {c['id']}: {measured} > {c['tolerance']:.3g}", file=sys.stderr)
    print(f"wrote {args.out}/report.html, report.md, metrics.json")
    return 0 if s["passed"] else 1
