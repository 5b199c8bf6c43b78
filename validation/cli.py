"""The ``ballbot`` command.

``ballbot simulate …`` runs one closed-loop scenario and writes ``trajectory.npz``,
``summary.json`` and PNG plots into ``--out``. Bad flags or files end with a message naming the
problem and exit status 2, before anything is written; a run that falls or diverges writes its
(complete) record with the failure recorded and exits with status 2 as well.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from rerun.chunk import RrdReader

from ballbot.mjcf import (
    FORMS,
    IMD_FORMS,
    INTEGRATORS,
    MJCF_VARIANTS,
    MuJoCoOptions,
    MuJoCoSimulator,
    export,
)
from ballbot.model import VARIANTS, BallbotParams, ParameterError, SpatialModel
from ballbot.model.analysis import steady_metrics_for
from ballbot.model.controllers import (
    CONTROLLERS,
    DEFAULT_GAINS,
    TILT_RATES,
    Gains,
    make_controller,
)
from ballbot.model.references import REFERENCES, make_reference
from ballbot.model.simulation import PACKAGE_VERSION, SimulationOptions, StandaloneSimulator
from ballbot.model.spatial import RESIDUAL_NAMES
from ballbot.model.trajectory import Trajectory
from ballbot.viz import save_rrd
from ballbot.viz.stream import LiveSession, rerun_cli

from . import plots
from .staging import StagedOutput

EXIT_USAGE = 2
ENGINES = ("standalone", "mujoco")
STANDALONE_ONLY = ("rtol", "atol", "max_step", "reset_interval")
MUJOCO_ONLY = ("timestep", "integrator", "imd", "form")

# Constraint residuals proper (thesis constraints 1–4); the quaternion norm is bookkeeping.
CONSTRAINT_RESIDUALS = tuple(n for n in RESIDUAL_NAMES if n != "quaternion_norm")


class UsageError(Exception):
    """Bad input from the user: printed as ``ballbot: error: …`` with exit status 2."""


def _number(kind: str, minimum: float | None = None, strict: bool = True):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{kind} must be finite, got {text!r}")
        if minimum is not None and (value <= minimum if strict else value < minimum):
            relation = ">" if strict else ">="
            raise argparse.ArgumentTypeError(f"{kind} must be {relation} {minimum:g}, got {text}")
        return value

    return parse


positive = _number("value", 0.0)
non_negative = _number("value", 0.0, strict=False)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ballbot",
        description="Ballbot workbench: the 3D ballbot model of İnal (Bilkent 2012) as software.",
    )
    parser.add_argument("--version", action="version", version=f"ballbot {PACKAGE_VERSION}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    sim = sub.add_parser(
        "simulate",
        help="run one closed-loop scenario and write trajectory, summary and plots",
        description="Run one closed-loop scenario (thesis §3.3, §4.3) and write "
        "DIR/trajectory.npz, DIR/summary.json and PNG plots.",
    )
    sim.add_argument(
        "--engine",
        choices=ENGINES,
        default="standalone",
        help="simulator (default: standalone thesis model)",
    )
    sim.add_argument(
        "--variant",
        choices=VARIANTS,
        default="ball_yaw",
        help="3D model variant, thesis §3.2 (default: ball_yaw)",
    )
    sim.add_argument(
        "--controller",
        choices=CONTROLLERS,
        default="id3d",
        help="attitude controller, thesis §4.1 (default: id3d)",
    )
    sim.add_argument(
        "--reference",
        choices=REFERENCES,
        default="circle",
        help="attitude reference (default: circle, thesis (4.6)-(4.7))",
    )
    sim.add_argument(
        "--amplitude",
        type=non_negative,
        default=10.0,
        metavar="DEG",
        help="reference amplitude A_max in degrees (default 10)",
    )
    sim.add_argument(
        "--period",
        type=positive,
        default=5.0,
        metavar="S",
        help="reference period t_cycle in seconds (default 5)",
    )
    sim.add_argument(
        "--t-setup",
        type=non_negative,
        default=10.0,
        metavar="S",
        help="spiral-out duration in seconds (default 10)",
    )
    sim.add_argument(
        "--heading",
        type=_number("heading"),
        default=0.0,
        metavar="DEG",
        help="direction of travel for --reference line, degrees from x (default 0)",
    )
    sim.add_argument(
        "--duration",
        type=positive,
        default=60.0,
        metavar="S",
        help="simulated time in seconds (default 60)",
    )
    sim.add_argument(
        "--kp",
        type=non_negative,
        default=None,
        help="tilt P gain (pd, id3d: N m/rad; id25: 1/s²); default per controller: "
        + ", ".join(f"{k} {g.kp:g}" for k, g in DEFAULT_GAINS.items()),
    )
    sim.add_argument(
        "--kd",
        type=non_negative,
        default=None,
        help="tilt D gain (pd, id3d: N m s/rad; id25: 1/s); default per controller: "
        + ", ".join(f"{k} {g.kd:g}" for k, g in DEFAULT_GAINS.items()),
    )
    sim.add_argument(
        "--kp-yaw",
        type=non_negative,
        default=100.0,
        help="yaw P gain, N m/rad (default 100; not used by the IMD)",
    )
    sim.add_argument(
        "--kd-yaw",
        type=non_negative,
        default=50.0,
        help="yaw D gain, N m s/rad (default 50; not used by the IMD)",
    )
    sim.add_argument(
        "--feedforward",
        action="store_true",
        help="add reference acceleration feed-forward (id25, id3d; off in the thesis)",
    )
    sim.add_argument(
        "--tilt-rate",
        choices=TILT_RATES,
        default="world",
        help="tilt rate in the D term: world = ω_b,xy (thesis/DESIGN §4, default), "
        "swing = exact rate of the swing angles (differs when the body yaws, e.g. the IMD)",
    )
    sim.add_argument(
        "--damping",
        type=non_negative,
        default=None,
        metavar="D_v",
        help="ball-ground viscous damping D_v, N m s/rad (default 0.5, erratum E6)",
    )
    sim.add_argument(
        "--params",
        type=Path,
        default=None,
        metavar="FILE.toml",
        help="parameter file (keys: m_b, I_b, m_r, I_r, l, r, D_v, g)",
    )
    sim.add_argument(
        "--settle",
        type=non_negative,
        default=10.0,
        metavar="S",
        help="time after t_setup before the steady window starts (default 10)",
    )
    sim.add_argument(
        "--rtol", type=positive, default=None, help="integrator rtol (standalone; default 1e-5)"
    )
    sim.add_argument(
        "--atol", type=positive, default=None, help="integrator atol (standalone; default 1e-8)"
    )
    sim.add_argument(
        "--max-step",
        type=positive,
        default=None,
        metavar="S",
        help="largest integrator step (standalone; default 0.1 s)",
    )
    sim.add_argument(
        "--reset-interval",
        type=non_negative,
        default=None,
        metavar="S",
        help="reset to the constraint manifold every S seconds (standalone; default 1; 0 = never)",
    )
    sim.add_argument(
        "--sample-rate",
        type=positive,
        default=100.0,
        metavar="HZ",
        help="output samples per second (default 100)",
    )
    sim.add_argument(
        "--fall-tilt",
        type=positive,
        default=60.0,
        metavar="DEG",
        help="tilt that ends the run as a fall (default 60)",
    )
    sim.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    sim.add_argument(
        "--timestep",
        type=positive,
        default=None,
        metavar="S",
        help="MuJoCo time step (engine mujoco; default: the XML file's, 0.001)",
    )
    sim.add_argument(
        "--integrator",
        choices=tuple(INTEGRATORS),
        default=None,
        help="MuJoCo integrator (engine mujoco; default: the XML file's, RK4 for ball_yaw, "
        "implicitfast for imd)",
    )
    sim.add_argument(
        "--imd",
        choices=IMD_FORMS,
        default=None,
        help="MuJoCo form of the IMD constraint (engine mujoco, variant imd): damper (the XML "
        "file's, default) or frictionloss (a hard dof constraint set from Python)",
    )
    sim.add_argument(
        "--form",
        choices=FORMS,
        default=None,
        help="MuJoCo formulation (engine mujoco): tree (ball joint at the ball centre, default) or "
        "freebody (two free bodies joined by an equality constraint, as the thesis derives it)",
    )
    sim.add_argument(
        "--rrd",
        type=Path,
        default=None,
        metavar="FILE.rrd",
        help="save the run as a Rerun recording (3D scene, plots, blueprint)",
    )
    live = sim.add_mutually_exclusive_group()
    live.add_argument(
        "--spawn",
        action="store_true",
        help="stream the run live to a local Rerun viewer while it simulates",
    )
    live.add_argument(
        "--connect",
        default=None,
        metavar="URL",
        help="stream the run live to a running viewer/server "
        "(e.g. rerun+http://127.0.0.1:9876/proxy)",
    )
    live.add_argument(
        "--serve",
        action="store_true",
        help="serve the run (gRPC + web viewer on 127.0.0.1) for a browser; keeps "
        "serving after the run until Ctrl-C",
    )
    sim.add_argument("--quiet", action="store_true", help="no progress output")
    sim.set_defaults(func=cmd_simulate)

    exp = sub.add_parser(
        "mjcf",
        help="export the MJCF twin for a parameter set (standalone XML for other projects)",
        description="Write DIR/ballbot.xml (or ballbot_imd.xml), the robot edited to the given "
        "parameters, and its scene file with floor and light.",
    )
    exp.add_argument("--variant", choices=MJCF_VARIANTS, default="ball_yaw")
    exp.add_argument(
        "--params",
        type=Path,
        default=None,
        metavar="FILE.toml",
        help="parameter file (default: thesis Table 3.3)",
    )
    exp.add_argument(
        "--damping",
        type=non_negative,
        default=None,
        metavar="D_v",
        help="ball-ground viscous damping D_v, N m s/rad",
    )
    exp.add_argument(
        "--form",
        choices=FORMS,
        default="tree",
        help="tree (default) or freebody (two free bodies + equality constraint)",
    )
    exp.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    exp.set_defaults(func=cmd_mjcf)

    val = sub.add_parser(
        "validate",
        help="cross-check standalone vs MuJoCo, reproduce the thesis's experiments, write reports",
        description="Staged checks (state mapping, instantaneous dynamics, open-loop horizons, "
        "closed-loop scenarios, convergence) and the thesis's experiments; writes DIR/report.html, "
        "report.md, metrics.json, figures/ and fig4_3.rrd. Exit status 1 when a check fails.",
    )
    level = val.add_mutually_exclusive_group()
    level.add_argument("--quick", action="store_true", help="short runs, a 2x2 grid (under 3 min)")
    level.add_argument(
        "--full",
        action="store_true",
        help="the thesis grids at 1 deg x 1 s on both engines (about an hour)",
    )
    val.add_argument(
        "--engine",
        choices=("both", *ENGINES),
        default="both",
        help="engines for the scenarios (default both; the cross-checks need mujoco)",
    )
    val.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    val.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDR",
        help="run the scenarios on the Dask cluster at ADDR (tcp://HOST:PORT) instead of local "
        "processes; needs the 'dask' extra",
    )
    val.add_argument(
        "--cache",
        type=Path,
        default=None,
        metavar="DIR",
        help="scenario result cache (default DIR/cache; an interrupted run resumes)",
    )
    val.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    val.add_argument("--quiet", action="store_true", help="no progress bar")
    val.set_defaults(func=cmd_validate)

    sw = sub.add_parser(
        "sweep",
        help="run the amplitude x period grids (Figs 4.12-4.14), locally or on a Dask cluster",
        description="The sweep/... scenarios of the validation (3D ID circles over amplitude x "
        "period), one JSON line per finished run in DIR/results.jsonl, DIR/summary.json at the "
        "end (counts, wall time, runs per minute, the grids of steady speed, radius, yaw rate, "
        "attitude error). Results are cached: the same command resumes an interrupted sweep. "
        "Failed runs are recorded, not fatal.",
    )
    sw.add_argument(
        "--grid",
        choices=("thesis", "default", "quick"),
        default="default",
        help="thesis: 1 deg x 1 s over the thesis's ranges (ball_yaw A 3-15 deg, T 2-10 s; imd "
        "A 1-10 deg, T 5-20 s); default: the report's coarser grid; quick: 2 x 2 (default: "
        "default)",
    )
    sw.add_argument("--engine", choices=("both", *ENGINES), default="both")
    sw.add_argument("--variant", choices=("ball_yaw", "imd", "both"), default="both")
    sw.add_argument(
        "--jobs", type=int, default=None, help="local worker processes (default: all cores)"
    )
    sw.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDR",
        help="run on the Dask cluster at ADDR (tcp://HOST:PORT) instead of local processes; "
        "the workers need this package installed; needs the 'dask' extra",
    )
    sw.add_argument(
        "--cache",
        type=Path,
        default=None,
        metavar="DIR",
        help="scenario result cache (default DIR/cache; shared with ballbot validate's)",
    )
    sw.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sw.set_defaults(func=cmd_sweep)

    bench = sub.add_parser(
        "bench",
        help="measure model cost vs mj_step, closed-loop real-time factors, sweep throughput",
        description="Performance in one run on this machine: the standalone derivative vs "
        "mj_step on the same states, the Fig 4.3 closed loop on each engine and controller, and "
        "sweep throughput for the default report's grids.",
    )
    bench.add_argument(
        "--json", type=Path, default=None, metavar="FILE", help="also write the results as JSON"
    )
    bench.add_argument("--quick", action="store_true", help="shorter runs (a smoke test)")
    bench.add_argument(
        "--grid",
        choices=("sample", "default", "full"),
        default="sample",
        help="sweep throughput over 4 runs per engine of the default grid (sample, default), the "
        "whole default grid, or the full thesis grids at 1° × 1 s on both engines (full)",
    )
    bench.add_argument(
        "--jobs", type=int, default=None, help="sweep processes (default: all cores)"
    )
    bench.set_defaults(func=cmd_bench)

    view = sub.add_parser("view", help="open a saved .rrd in the Rerun viewer")
    view.add_argument("file", type=Path, metavar="FILE.rrd")
    view.set_defaults(func=cmd_view)

    rrd = sub.add_parser(
        "rrd",
        help="write saved trajectories (.npz) to one Rerun recording, side by side",
        description="One run, or several overlaid on a shared sim-time timeline (e.g. the "
        "standalone and MuJoCo runs of one scenario), with a default blueprint.",
    )
    rrd.add_argument("trajectories", type=Path, nargs="+", metavar="TRAJECTORY.npz")
    rrd.add_argument("--out", type=Path, required=True, metavar="FILE.rrd")
    rrd.add_argument(
        "--ghost",
        default=None,
        metavar="LABEL",
        help="draw this run translucent (labels: the runs' engines, e.g. standalone)",
    )
    rrd.set_defaults(func=cmd_rrd)
    return parser


class Progress:
    """Progress on stderr: a rewriting line on a terminal, a line per 10 % otherwise."""

    def __init__(self, label: str, enabled: bool = True) -> None:
        self.label = label
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.next_mark = 0.1
        self.t0 = time.perf_counter()

    def __call__(self, done: float, total: float) -> None:
        if not self.enabled:
            return
        frac = done / total if total > 0 else 1.0
        elapsed = time.perf_counter() - self.t0
        line = f"{self.label}: {done:7.2f}/{total:g} s simulated ({100 * frac:5.1f} %), {elapsed:.1f} s"
        if self.tty:
            sys.stderr.write("\r" + line + ("\n" if frac >= 1.0 else ""))
            sys.stderr.flush()
        elif frac >= self.next_mark - 1e-9:
            sys.stderr.write(line + "\n")
            while self.next_mark <= frac + 1e-9:
                self.next_mark += 0.1


def load_params(args) -> BallbotParams:
    params = BallbotParams.from_toml(args.params) if args.params else BallbotParams.thesis()
    if args.damping is not None:
        params = BallbotParams.from_mapping({**params.to_dict(), "D_v": args.damping})
    return params


def _engine_flags(args) -> None:
    """Reject flags of the other engine instead of silently ignoring them."""
    other = MUJOCO_ONLY if args.engine == "standalone" else STANDALONE_ONLY
    given = [name for name in other if getattr(args, name) is not None]
    if given:
        flags = ", ".join("--" + name.replace("_", "-") for name in given)
        raise UsageError(f"{flags} do(es) not apply to --engine {args.engine}")
    if args.engine == "mujoco" and args.variant not in MJCF_VARIANTS:
        raise UsageError(
            f"--engine mujoco models the variants {', '.join(MJCF_VARIANTS)}, not {args.variant} "
            "(a contact holds the ball's yaw; the unconstrained/damped variants leave it free)"
        )
    if args.imd is not None and args.variant != "imd":
        raise UsageError("--imd applies to --variant imd only")


def make_simulator(args, params, model, controller, reference):
    """The chosen engine's simulator; raises UsageError for invalid engine options."""
    try:
        if args.engine == "standalone":
            options = SimulationOptions(
                rtol=1e-5 if args.rtol is None else args.rtol,
                atol=1e-8 if args.atol is None else args.atol,
                max_step=0.1 if args.max_step is None else args.max_step,
                reset_interval=1.0 if args.reset_interval is None else args.reset_interval,
                sample_rate=args.sample_rate,
                fall_tilt_deg=args.fall_tilt,
            )
            return StandaloneSimulator(model, controller, reference, options)
        options = MuJoCoOptions(
            timestep=args.timestep,
            integrator=args.integrator,
            imd=args.imd or "damper",
            form=args.form or "tree",
            sample_rate=args.sample_rate,
            fall_tilt_deg=args.fall_tilt,
        )
        return MuJoCoSimulator(params, args.variant, controller, reference, options)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def cmd_simulate(args) -> int:
    _engine_flags(args)
    try:
        params = load_params(args)
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    default = DEFAULT_GAINS[args.controller]
    gains = Gains(
        kp=default.kp if args.kp is None else args.kp,
        kd=default.kd if args.kd is None else args.kd,
        kp_yaw=args.kp_yaw,
        kd_yaw=args.kd_yaw,
    )
    if args.reference == "circle" and args.duration < args.t_setup + args.settle + args.period:
        raise UsageError(
            f"--duration {args.duration:g} s leaves no whole period of {args.period:g} s after "
            f"--t-setup {args.t_setup:g} s + --settle {args.settle:g} s for the steady window"
        )
    try:
        model = SpatialModel(params, args.variant)
        controller = make_controller(
            args.controller, model, gains, feedforward=args.feedforward, tilt_rate=args.tilt_rate
        )
        reference = make_reference(
            args.reference,
            math.radians(args.amplitude),
            args.period,
            args.t_setup,
            math.radians(args.heading),
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out} exists and is not a folder")

    if args.rrd is not None and args.rrd.is_dir():
        raise UsageError(f"--rrd {args.rrd} is a folder; give a file name such as run.rrd")
    label = f"{args.engine} {args.variant}/{args.controller}"
    sim = make_simulator(args, params, model, controller, reference)
    session = LiveSession(
        args.rrd, args.spawn, args.connect, args.serve, prefix=args.engine, recording_name=label
    )
    with session:
        traj = sim.run(
            args.duration,
            progress=Progress(label, not args.quiet),
            on_samples=session.on_samples if session.active else None,
        )
        session.finish(traj)
    traj.metadata["command"] = ["ballbot", *args.argv]
    summary = make_summary(traj, args)

    with StagedOutput(args.out) as stage:
        traj.save(stage / "trajectory.npz")
        (stage / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        window = summary["steady"]["window"] if summary["steady"] else None
        for name, make in plots.FIGURES.items():
            plots.save(make(traj, window), stage / name)

    if traj.status != "ok":
        print(
            f"ballbot: error: run ended early ({traj.status}): {traj.metadata['reason']}; "
            f"the partial record is in {args.out}",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if not args.quiet:
        s = summary["steady"]
        if s:
            print(
                f"steady ({s['window']['t_start']:.2f}-{s['window']['t_end']:.2f} s): "
                f"speed {s['speed_mps']:.4f} m/s, radius {s['radius_m']:.4f} m, "
                f"yaw rate {s['yaw_rate_radps']:.4g} rad/s, attitude error rms "
                f"{summary['attitude_error_deg']['rms_steady']:.4g} deg"
            )
        print(f"wrote {args.out}/trajectory.npz, summary.json, {', '.join(plots.FIGURES)}")
    return 0


def cmd_mjcf(args) -> int:
    try:
        params = load_params(args)
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out} exists and is not a folder")
    with StagedOutput(args.out) as stage:
        written = export(params, args.variant, stage, form=args.form)
    for path in written:
        print(f"wrote {args.out / path.name}")
    return 0


def _executor_flags(args) -> None:
    """--jobs and --scheduler: well-formed, and not both (the cluster has its own workers)."""
    from .scenarios import SchedulerError, parse_scheduler

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.scheduler is not None:
        if args.jobs is not None:
            raise UsageError(
                "--jobs applies to local processes; with --scheduler the cluster's "
                "workers run the scenarios"
            )
        try:
            parse_scheduler(args.scheduler)
        except SchedulerError as exc:
            raise UsageError(str(exc)) from None


def _open_pool(args):
    from .scenarios import SchedulerError, open_pool

    try:
        return open_pool(args.jobs, args.scheduler)
    except SchedulerError as exc:
        raise UsageError(str(exc)) from None


def cmd_validate(args) -> int:
    from .validate import validate

    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out} exists and is not a folder")
    _executor_flags(args)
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
        )
    s = m["summary"]
    print(
        f"{'all checks passed' if s['passed'] else 'FAILED: ' + ', '.join(s['checks_failed'])}; "
        f"{s['checks']} checks, {s['scenarios']} scenarios ({len(s['scenarios_failed'])} ended early); "
        f"wrote {args.out}/report.html, report.md, metrics.json"
    )
    return 0 if s["passed"] else 1


def cmd_sweep(args) -> int:
    from .sweep import run_sweep, sweep_scenarios

    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out} exists and is not a folder")
    if args.cache is not None and args.cache.exists() and not args.cache.is_dir():
        raise UsageError(f"--cache {args.cache} exists and is not a folder")
    _executor_flags(args)
    engines = ENGINES if args.engine == "both" else (args.engine,)
    variants = ("ball_yaw", "imd") if args.variant == "both" else (args.variant,)
    scenarios = sweep_scenarios(args.grid, engines, variants)
    cache = args.cache or (args.out / "cache")
    meta = {
        "command": ["ballbot", *args.argv],
        "grid": args.grid,
        "engines": list(engines),
        "variants": list(variants),
    }
    with _open_pool(args) as pool:  # connect before anything is written
        try:
            s = run_sweep(
                scenarios, args.out, cache, pool, f"sweep ({args.grid})", args.quiet, meta
            )
        except KeyboardInterrupt:
            print(
                f"ballbot: interrupted; {args.out}/results.jsonl holds the finished runs and the "
                f"cache {cache} keeps them: run the same command to resume",
                file=sys.stderr,
            )
            return 130
    rate = f", {s['runs_per_minute']:.1f} runs/min" if s["runs_per_minute"] else ""
    print(
        f"{s['runs']} runs ({s['failed']} failed, {s['cached']} from the cache) in "
        f"{s['wall_time_s']:.1f} s{rate} on {_where(s['executor'])}; "
        f"wrote {args.out}/results.jsonl, summary.json"
    )
    return 0


def _where(executor: dict) -> str:
    if executor["backend"] == "dask":
        return f"{executor['scheduler']} ({executor['workers']} workers)"
    return f"{executor['jobs']} local process{'es' if executor['jobs'] != 1 else ''}"


def cmd_bench(args) -> int:
    from .bench import bench, table, write_json

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.json is not None and args.json.is_dir():
        raise UsageError(f"--json {args.json} is a folder; give a file name")
    result = bench(quick=args.quick, jobs=args.jobs, grid=args.grid)
    print(table(result))
    if args.json is not None:
        write_json(result, args.json)
        print(f"wrote {args.json}")
    return 0


def cmd_view(args) -> int:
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


def cmd_rrd(args) -> int:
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
    if args.out.is_dir():
        raise UsageError(f"--out {args.out} is a folder; give a file name such as runs.rrd")
    save_rrd(runs, args.out, ghost=args.ghost)
    print(f"wrote {args.out} ({', '.join(runs)})")
    return 0


def make_summary(traj, args) -> dict:
    """``summary.json`` content: status, steady figures with their window, errors, residuals."""
    steady = None
    note = ""
    period = args.period if args.reference == "circle" else None
    if traj.ok:
        try:
            m = steady_metrics_for(traj, args.reference, args.period, args.t_setup, args.settle)
            steady = {
                "speed_mps": m.speed_mps,
                "radius_m": m.radius_m,
                "radius_fit_m": m.radius_fit_m,
                "yaw_rate_radps": m.yaw_rate_radps,
                "window": {**m.window.__dict__},
                "window_rule": "whole reference periods ending at the last sample, starting no "
                "earlier than t_setup + settle"
                if period
                else "[start + settle, end]",
            }
            errors = {
                "rms_steady": m.attitude_error_rms_deg,
                "max_steady": m.attitude_error_max_deg,
            }
        except ValueError as exc:
            note = str(exc)
            errors = {"rms_steady": None, "max_steady": None}
    else:
        note = f"run ended early: {traj.metadata.get('reason', '')}"
        errors = {"rms_steady": None, "max_steady": None}
    err_all = np.degrees(np.linalg.norm(traj.attitude_error, axis=1))
    errors["max_overall"] = float(err_all.max()) if len(err_all) else None
    residuals = {name: float(traj.residual(name).max()) for name in traj.residual_names}
    meta = traj.metadata
    return {
        "status": traj.status,
        "reason": meta.get("reason", ""),
        "engine": meta.get("engine"),
        "variant": meta.get("variant"),
        "controller": meta.get("controller"),
        "reference": meta.get("reference"),
        "parameters": meta.get("parameters"),
        "duration_s": meta.get("duration"),
        "t_end_s": meta.get("t_end"),
        "steady": steady,
        "steady_note": note,
        "attitude_error_deg": errors,
        "max_constraint_residual": max(
            (residuals[n] for n in CONSTRAINT_RESIDUALS if n in residuals), default=None
        ),
        "residuals_max": residuals,
        "max_torque_Nm": float(np.nanmax(np.abs(traj.tau_b))) if len(traj) else None,
        "max_ball_speed_mps": float(np.linalg.norm(traj.v_r[:, :2], axis=1).max())
        if len(traj)
        else None,
        "wall_time_s": meta.get("wall_time_s"),
        "n_function_evaluations": meta.get("n_function_evaluations"),
        "options": meta.get("options"),
        "versions": meta.get("versions"),
        "command": meta.get("command"),
    }


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    args.argv = argv
    try:
        return args.func(args)
    except UsageError as exc:
        parser.exit(EXIT_USAGE, f"ballbot: error: {exc}\n")
    except KeyboardInterrupt:
        print("ballbot: interrupted; nothing was written", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
