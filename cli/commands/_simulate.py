"""``ballbot simulate``'s run (the parser is :mod:`.simulate`): the scenario built from the flags,
the engine, the outputs."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ballbot.mjcf import MJCF_VARIANTS, MuJoCoOptions, MuJoCoSimulator, TwinError
from ballbot.model import ParameterError, SpatialModel
from ballbot.model.analysis import steady_metrics_for
from ballbot.model.controllers import DEFAULT_GAINS, Gains, make_controller
from ballbot.model.drive import resolve_drive
from ballbot.model.fileio import strict_json
from ballbot.model.references import make_reference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator, starting_state
from ballbot.model.spatial import RESIDUAL_NAMES, ModelError
from ballbot.validation import plots
from ballbot.validation.progress import Progress
from ballbot.validation.staging import StagedOutput, check_outputs, claim_file
from ballbot.viz.stream import LiveSession, no_display, unreachable

from .common import (
    EXIT_USAGE,
    UsageError,
    announce_ready,
    load_params,
    require_folder,
    require_own_file,
    require_rerun,
)

MAX_SAMPLES = 1e8  # a record larger than this (several GB) is refused before the run
RERUN_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")
STANDALONE_ONLY = ("rtol", "atol", "max_step", "reset_interval")
MUJOCO_ONLY = ("timestep", "integrator", "option_set", "imd", "form")

# Constraint residuals proper (thesis constraints 1–4); the quaternion norm is bookkeeping.
CONSTRAINT_RESIDUALS = tuple(n for n in RESIDUAL_NAMES if n != "quaternion_norm")


def _write_outputs(out: Path, traj, summary: dict) -> None:
    with StagedOutput(out) as stage:
        traj.save(stage / "trajectory.npz")
        (stage / "summary.json").write_text(strict_json(summary, indent=2, note_nulls=True))
        window = summary["steady"]["window"] if summary["steady"] else None
        for name, make in plots.FIGURES.items():
            plots.save(make(traj, window), stage / name)


#: what ``simulate`` writes into --out
OUTPUT_NAMES = ["trajectory.npz", "summary.json", *plots.FIGURES]


def _engine_flags(args) -> None:
    """Reject flags of the other engine instead of silently ignoring them."""
    other = MUJOCO_ONLY if args.engine == "standalone" else STANDALONE_ONLY
    given = [name for name in other if getattr(args, name) is not None]
    if given:
        flags = ", ".join("--" + name.replace("_", "-") for name in given)
        verb = "does" if len(given) == 1 else "do"
        raise UsageError(f"{flags} {verb} not apply to --engine {args.engine}")
    if args.engine != "standalone" and args.variant not in MJCF_VARIANTS:
        raise UsageError(
            f"--engine {args.engine} models the variants {', '.join(MJCF_VARIANTS)}, not {args.variant} "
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
        mjx = args.engine == "mjx"
        options = MuJoCoOptions(
            timestep=args.timestep,
            integrator=args.integrator,
            option_set=args.option_set or ("mjx" if mjx else "scene"),
            imd=args.imd,
            form=args.form or "tree",
            sample_rate=args.sample_rate,
            fall_tilt_deg=args.fall_tilt,
        )
        if mjx:
            from ballbot.mjcf.mjx import MJXSimulator

            try:
                return MJXSimulator(params, args.variant, controller, reference, options)
            except ImportError as exc:  # the 'mjx' extra is not installed
                raise UsageError(str(exc)) from None
        return MuJoCoSimulator(params, args.variant, controller, reference, options,
                               drive=model.drive)  # fmt: skip
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def run(args) -> int:
    _engine_flags(args)
    try:
        params = load_params(args)
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    if args.controller == "lqr":
        given = [f for f, v in (("--kp", args.kp), ("--kd", args.kd), ("--kp-yaw", args.kp_yaw),
                                ("--kd-yaw", args.kd_yaw), ("--tilt-rate", args.tilt_rate))
                 if v is not None]  # fmt: skip
        if given:
            raise UsageError(
                f"{', '.join(given)} {'is' if len(given) == 1 else 'are'} for pd, id25 and id3d; "
                "tune lqr by --lqr-q/--lqr-r (its tilt rate is always the exact one)"
            )
    if args.initial_tilt and abs(args.initial_tilt) >= args.fall_tilt:
        raise UsageError(
            f"--initial-tilt {args.initial_tilt:g} starts at or beyond the fall, --fall-tilt "
            f"{args.fall_tilt:g}"
        )
    default = DEFAULT_GAINS.get(args.controller, DEFAULT_GAINS["pd"])
    gains = Gains(
        kp=default.kp if args.kp is None else args.kp,
        kd=default.kd if args.kd is None else args.kd,
        kp_yaw=Gains.kp_yaw if args.kp_yaw is None else args.kp_yaw,
        kd_yaw=Gains.kd_yaw if args.kd_yaw is None else args.kd_yaw,
    )
    try:
        drive = resolve_drive(args.drive, args.params)
    except ParameterError as exc:  # a DriveError: no such drive, or one that cannot work
        raise UsageError(str(exc)) from None
    if drive is not None:
        if args.engine == "mjx":
            raise UsageError(f"--drive {drive.kind} runs on --engine standalone or mujoco, not mjx")
        if args.torque_limit is not None:
            raise UsageError(
                f"--torque-limit clips the ideal body torques; with --drive {drive.kind} the "
                "motors saturate at the parameter set's motor_torque_limit"
            )
    try:
        model = SpatialModel(params, args.variant, drive=drive)
        controller = make_controller(
            args.controller,
            model,
            gains,
            feedforward=args.feedforward,
            tilt_rate=args.tilt_rate or "world",
            lqr_q=args.lqr_q,
            lqr_r=args.lqr_r,
            keep_station=args.reference == "upright",
            torque_limit=args.torque_limit,
        )
        x0 = starting_state(model, args.initial_tilt, args.push)
        reference = make_reference(
            args.reference,
            math.radians(args.amplitude),
            args.period,
            args.t_setup,
            math.radians(args.heading),
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    require_folder("--out", args.out)
    check_outputs(args.out, OUTPUT_NAMES)  # fail early

    require_own_file("--rrd", args.rrd, "a Rerun recording")
    if args.rrd or args.spawn or args.connect or args.serve:
        require_rerun("a Rerun recording or stream (--rrd, --spawn, --connect, --serve)")
    if args.rrd is not None:
        rrd, out = args.rrd.resolve(), args.out.resolve()
        if rrd == out or (rrd.parent == out and rrd.name in OUTPUT_NAMES):
            raise UsageError(f"--rrd {args.rrd} would take the place of --out's own outputs")
    if args.duration * args.sample_rate < 1.0:
        raise UsageError(
            f"--duration {args.duration:g} s is shorter than one sample period at --sample-rate "
            f"{args.sample_rate:g} Hz ({1.0 / args.sample_rate:g} s): the record would hold t = 0 "
            "only"
        )
    if args.duration * args.sample_rate > MAX_SAMPLES:
        raise UsageError(
            f"--duration {args.duration:g} s at --sample-rate {args.sample_rate:g} Hz would record "
            f"{args.duration * args.sample_rate:.3g} samples (at most {MAX_SAMPLES:g})"
        )
    if args.connect is not None and not args.connect.startswith(RERUN_SCHEMES):
        raise UsageError(
            f"--connect {args.connect!r} is not a Rerun address "
            f"({' or '.join(s + '…' for s in RERUN_SCHEMES)}, e.g. rerun+http://127.0.0.1:9876/proxy)"
        )
    if args.spawn and (problem := no_display()):
        raise UsageError(
            f"--spawn: {problem} for a viewer window; use --serve (a web viewer on this "
            "machine) or --rrd FILE.rrd and open it later with ballbot view"
        )
    if args.connect is not None and (reason := unreachable(args.connect)):
        raise UsageError(f"--connect {args.connect}: {reason}; start the viewer first")
    label = f"{args.engine} {args.variant}/{args.controller}"
    try:
        sim = make_simulator(args, params, model, controller, reference)
        session = LiveSession(
            args.rrd, args.spawn, args.connect, args.serve, prefix=args.engine, recording_name=label
        )
        with session:
            announce_ready()  # the handlers are in place (cli/app.py), the run begins
            traj = sim.run(
                args.duration,
                x0,
                progress=Progress(label, not args.quiet),
                on_samples=session.on_samples if session.active else None,
            )
            session.finish(traj)
            traj.metadata["command"] = ["ballbot", *args.argv]
            summary = make_summary(traj, args)
            # inside the session: the folder is moved into place first and the recording on
            # leaving it, so that an interrupt while writing leaves neither of them new
            _write_outputs(args.out, traj, summary)
    except (ModelError, TwinError) as exc:  # inputs that pass the checks but no model can run
        raise UsageError(f"the model cannot run with these inputs: {exc}") from None
    if args.rrd is not None and args.rrd.is_file():
        claim_file(args.rrd)  # ours now: a later run may replace it

    if traj.status != "ok":
        print(
            f"ballbot: error: run ended early ({traj.status}): {traj.metadata['reason']}; "
            f"the partial record is in {args.out}",
            file=sys.stderr,
        )
        return EXIT_USAGE
    for note in summary["record"]["notes"]:  # a capped or cut record says so, even --quiet
        print(f"ballbot: note: the record is {note}", file=sys.stderr)
    if not args.quiet:
        s = summary["steady"]
        if s:
            print(
                f"steady ({s['window']['t_start']:.2f}-{s['window']['t_end']:.2f} s): "
                f"speed {s['speed_mps']:.4f} m/s, "
                + (f"radius {s['radius_m']:.4f} m, " if s["radius_m"] is not None else "")
                + f"yaw rate {s['yaw_rate_radps']:.4g} rad/s, attitude error rms "
                f"{summary['attitude_error_deg']['rms_steady']:.4g} deg"
                + (f" (not steady: {s['not_steady_reason']})" if s["steady"] is False else "")
            )
        else:
            print(f"steady metrics unavailable: {summary['steady_note']}")
        if (e := summary["end"]) and not s:
            print(
                f"at {e['t_s']:.3g} s: tilt {e['tilt_deg']:.3g} deg (largest {e['max_tilt_deg']:.3g}"
                f" deg), ball {e['ball_travel_m']:.3g} m from its start at "
                f"{e['ball_speed_mps']:.3g} m/s; largest torque {_g(summary['max_torque_Nm'])} N m"
            )
        print(f"wrote {args.out}/trajectory.npz, summary.json, {', '.join(plots.FIGURES)}")
    return 0


def _end_state(traj) -> dict | None:
    """The last sample's tilt, ball position, distance from the start and speed, and the
    largest tilt on the way (None for a run with no samples)."""
    if not len(traj):
        return None
    tilt = np.degrees(np.linalg.norm(traj.attitude, axis=1))
    xy = traj.p_r[-1, :2]
    return {
        "t_s": float(traj.times[-1]),
        "tilt_deg": float(tilt[-1]),
        "max_tilt_deg": float(tilt.max()),
        "ball_xy_m": [float(v) for v in xy],
        "ball_travel_m": float(np.linalg.norm(xy - traj.p_r[0, :2])),
        "ball_speed_mps": float(np.linalg.norm(traj.v_r[-1, :2])),
    }


def _record(traj, args) -> dict:
    """What the record holds: its samples and their rate, and why it holds fewer than
    ``--duration`` at ``--sample-rate`` would give (capped, rounded, or ended early)."""
    times = traj.times
    rate = 1.0 / float(times[1] - times[0]) if len(times) > 1 else None
    notes = []
    if rate is not None and not math.isclose(rate, args.sample_rate, rel_tol=1e-6):
        step = (traj.metadata.get("options") or {}).get("timestep")
        notes.append(
            f"sampled at {rate:.6g} Hz, not the {args.sample_rate:g} Hz asked: MuJoCo samples "
            f"every whole number of its time steps ({step:g} s), so at most 1/timestep"
        )
    t_last = float(times[-1]) if len(times) else None
    if not traj.ok:
        notes.append(f"ended early ({traj.status}) at t = {traj.metadata.get('t_end', 0.0):g} s")
    elif t_last is not None and rate is not None and t_last < args.duration - 0.5 / rate:
        notes.append(
            f"the last sample is at {t_last:g} s: {args.duration:g} s is not a whole number "
            f"of sample periods"
        )
    return {
        "samples": len(times),
        "sample_rate_hz": rate,
        "sample_rate_asked_hz": args.sample_rate,
        "t_last_s": t_last,
        "complete": not notes,
        "notes": notes,
    }


def _g(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}"


def _largest(values) -> float | None:
    """The largest finite magnitude in ``values`` (None when there is none)."""
    finite = np.abs(np.asarray(values, dtype=float))
    finite = finite[np.isfinite(finite)]
    return float(finite.max()) if finite.size else None


def make_summary(traj, args) -> dict:
    """``summary.json`` content: status, steady figures with their window, errors, residuals."""
    steady = None
    note = ""
    errors: dict[str, float | None]
    period = args.period if args.reference == "circle" else None
    if traj.ok:
        try:
            m = steady_metrics_for(traj, args.reference, args.period, args.t_setup, args.settle)
            circle = args.reference == "circle"  # a radius means something on a circle only
            steady = {
                "speed_mps": m.speed_mps,
                "radius_m": m.radius_m if circle else None,
                "radius_fit_m": m.radius_fit_m if circle else None,
                "yaw_rate_radps": m.yaw_rate_radps,
                "window": {**m.window.__dict__},
                # the steadiness test of a circle run (ballbot.model.analysis.steadiness)
                "steady": m.steady,
                "not_steady_reason": m.not_steady_reason,
                "radius_fit_relative": m.radius_fit_relative,
                "speed_drift_relative": m.speed_drift_relative,
                "yaw_rate_drift_radps": m.yaw_rate_drift_radps,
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
        "max_torque_Nm": _largest(traj.tau_b),
        "max_ball_speed_mps": _largest(np.linalg.norm(traj.v_r[:, :2], axis=1)),
        "wall_time_s": meta.get("wall_time_s"),
        "n_function_evaluations": meta.get("n_function_evaluations"),
        "options": meta.get("options"),
        # how the run started and the motors' limit (also in "command")
        "start": {"initial_tilt_deg": args.initial_tilt, "push_ns": args.push},
        # where the run ended: what a push or a tilt leaves (a run without steady figures)
        "end": _end_state(traj),
        # how many samples the record holds, at what rate, and whether it was capped or cut
        "record": _record(traj, args),
        "torque_limit_nm": args.torque_limit,
        "versions": meta.get("versions"),
        "command": meta.get("command"),
    }
