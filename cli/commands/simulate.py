"""``ballbot simulate``: one closed-loop scenario on the standalone model or the MuJoCo twin.

Writes ``trajectory.npz``, ``summary.json`` and PNG plots into ``--out``. Bad flags or files end
with a message naming the problem and exit status 2, before anything is written; a run that falls
or diverges writes its (complete) record with the failure recorded and exits with status 2 as well.
"""

from __future__ import annotations

import argparse
import math

from ballbot.mjcf.names import FORMS, IMD_FORMS, INTEGRATOR_NAMES, OPTION_SETS
from ballbot.model.controllers import CONTROLLERS, DEFAULT_GAINS, TILT_RATES, Gains
from ballbot.model.drive import KINDS as DRIVE_KINDS
from ballbot.model.references import REFERENCES
from ballbot.model.spatial import VARIANTS

from .common import (
    ENGINES,
    PARAMS_METAVAR,
    _number,
    flag_type,
    non_negative,
    output_path,
    params_help,
    positive,
)

# This module is the command's parser (``ballbot simulate --help`` imports nothing heavier than
# the model's names); the run is in ._simulate.


def weights(text: str) -> dict[str, float]:
    """An argparse type: ``NAME=W,NAME=W`` (diagonal LQR weights by name), each W a finite
    number >= 0."""
    out: dict[str, float] = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise argparse.ArgumentTypeError(f"expected NAME=WEIGHT[,NAME=WEIGHT…], got {text!r}")
        try:
            w = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"weight of {name} must be a number, got {value!r}"
            ) from None
        if not math.isfinite(w) or w < 0:
            raise argparse.ArgumentTypeError(
                f"weight of {name} must be finite and >= 0, got {value}"
            )
        if name in out:
            raise argparse.ArgumentTypeError(f"{name} is given twice")
        out[name] = w
    return out





def add_parser(subparsers) -> argparse.ArgumentParser:
    sim = subparsers.add_parser(
        "simulate",
        help="run one closed-loop scenario and write trajectory, summary and plots",
        description="Run one closed-loop scenario (thesis §3.3, §4.3) and write "
        "DIR/trajectory.npz, DIR/summary.json and PNG plots.",
    )
    sim.add_argument(
        "--engine",
        choices=(*ENGINES, "mjx"),
        default="standalone",
        help="simulator (default: standalone thesis model); mujoco: the MJCF twin; mjx: the twin "
        "stepped by MJX in float32 with the MJX scene's options (slow on a CPU: ~7 ms per 1 ms "
        "step; needs the 'mjx' extra)",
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
        help="controller: the thesis's §4.1 (pd, id25, id3d; default id3d) or lqr (its "
        "linearization; station keeping with --reference upright, tilt tracking otherwise)",
    )
    sim.add_argument(
        "--reference",
        choices=REFERENCES,
        default="circle",
        help="attitude reference (default: circle, thesis (4.6)-(4.7))",
    )
    sim.add_argument(
        "--amplitude",
        type=flag_type("--amplitude"),
        default=10.0,
        metavar="DEG",
        help="reference amplitude A_max in degrees (default 10)",
    )
    sim.add_argument(
        "--period",
        type=flag_type("--period"),
        default=5.0,
        metavar="S",
        help="reference period t_cycle in seconds (default 5)",
    )
    sim.add_argument(
        "--t-setup",
        type=flag_type("--t-setup"),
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
        type=flag_type("--duration"),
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
        default=None,
        help=f"yaw P gain, N m/rad (default {Gains.kp_yaw:g}; not used by the IMD)",
    )
    sim.add_argument(
        "--kd-yaw",
        type=non_negative,
        default=None,
        help=f"yaw D gain, N m s/rad (default {Gains.kd_yaw:g}; not used by the IMD)",
    )
    sim.add_argument(
        "--lqr-q",
        type=weights,
        default=None,
        metavar="NAME=W,...",
        help="lqr: diagonal weights of Q by coordinate (theta_x, theta_y, psi, p_x, p_y, "
        "theta_x_dot, theta_y_dot, psi_dot, v_x, v_y), in place of Bryson's 1/max² from "
        "controllers.BRYSON_TOLERANCES (e.g. --lqr-q theta_x=1e4,theta_y=1e4)",
    )
    sim.add_argument(
        "--lqr-r",
        type=weights,
        default=None,
        metavar="NAME=W,...",
        help="lqr: diagonal weights of R by input (tau_x, tau_y, tau_z), in place of Bryson's "
        "1/max² from controllers.BRYSON_TORQUES (50, 50, 20 N m)",
    )
    sim.add_argument(
        "--torque-limit",
        type=positive,
        default=None,
        metavar="N_M",
        help="motor saturation: clip each component of the body torque τ_b to ±N_M newton-metres "
        "(default: no limit; the thesis gives none)",
    )
    sim.add_argument(
        "--initial-tilt",
        type=flag_type("--initial-tilt"),
        default=0.0,
        metavar="DEG",
        help="start tilted by DEG about world x (default 0: upright)",
    )
    sim.add_argument(
        "--push",
        type=flag_type("--push"),
        default=0.0,
        metavar="N_S",
        help="start with a horizontal impulse of N_S newton-seconds along world x at the body's "
        "COM (default 0)",
    )
    sim.add_argument(
        "--feedforward",
        action="store_true",
        help="add reference acceleration feed-forward (id25, id3d; off in the thesis)",
    )
    sim.add_argument(
        "--tilt-rate",
        choices=TILT_RATES,
        default=None,
        help="tilt rate in the D term: world = ω_b,xy (thesis; docs/design.md §4, default), "
        "swing = exact rate of the swing angles (differs when the body yaws, e.g. the IMD)",
    )
    sim.add_argument(
        "--damping",
        type=flag_type("--damping"),
        default=None,
        metavar="D_v",
        help="ball-ground viscous damping D_v, N m s/rad (default: the parameter set's, 0.5 in "
        "every shipped set, erratum E6)",
    )
    sim.add_argument("--params", default=None, metavar=PARAMS_METAVAR, help=params_help())
    sim.add_argument(
        "--settle",
        type=flag_type("--settle"),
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
        type=flag_type("--max-step"),
        default=None,
        metavar="S",
        help="largest integrator step (standalone; default 0.1 s)",
    )
    sim.add_argument(
        "--reset-interval",
        type=flag_type("--reset-interval"),
        default=None,
        metavar="S",
        help="reset to the constraint manifold every S seconds (standalone; default 1; 0 = never)",
    )
    sim.add_argument(
        "--sample-rate",
        type=flag_type("--sample-rate"),
        default=100.0,
        metavar="HZ",
        help="output samples per second (default 100)",
    )
    sim.add_argument(
        "--fall-tilt",
        type=flag_type("--fall-tilt"),
        default=60.0,
        metavar="DEG",
        help="tilt that ends the run as a fall (default 60; at most 90, where the body lies level "
        "with the ball's centre: the model has no floor contact for the body)",
    )
    sim.add_argument("--out", type=output_path, required=True, metavar="DIR", help="output folder")
    sim.add_argument(
        "--timestep",
        type=flag_type("--timestep"),
        default=None,
        metavar="S",
        help="MuJoCo time step (engine mujoco; default: the XML file's, 0.001)",
    )
    sim.add_argument(
        "--integrator",
        choices=INTEGRATOR_NAMES,
        default=None,
        help="MuJoCo integrator (engine mujoco; default: the scene file's, RK4)",
    )
    sim.add_argument(
        "--option-set",
        choices=OPTION_SETS,
        default=None,
        help="MuJoCo physics options (engines mujoco, mjx): scene (the scene file's; mujoco's "
        "default), defaults (MuJoCo's own, what MjSpec.attach into a scene without options "
        "gives) or mjx (the MJX scene's; mjx's default)",
    )
    sim.add_argument(
        "--imd",
        choices=IMD_FORMS,
        default=None,
        help="MuJoCo form of the IMD constraint (engine mujoco, variant imd; default: the "
        "file's): pair (ballbot_imd.xml's contact pair, hard), frictionloss (a hard dof "
        "constraint set from Python, tree form) or damper (soft: ballbot_freebody_imd.xml's, "
        "kv = 3; on the tree form the kv = 5 damper of the 0.3.0 file)",
    )
    sim.add_argument(
        "--drive",
        choices=("ideal", *DRIVE_KINDS),
        default="ideal",
        help="the drive between body and ball: ideal (default; the thesis's torques) or the "
        "parameter set's omni or imd-rollers drive ([drive] table; kugle: omni, cmu: imd-rollers). "
        "Standalone: the model gains the drive's inertia. MuJoCo: the drive-level twin, wheels "
        "with passive rollers. On both, the controller's τ_b becomes the motors' torques, which "
        "saturate at the set's motor_torque_limit",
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
        type=output_path,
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
    sim.set_defaults(func=run)
    return sim


def run(args) -> int:
    """Run the command (its implementation, :mod:`._simulate`, imports the engines)."""
    from ._simulate import run as run_simulate

    return run_simulate(args)


