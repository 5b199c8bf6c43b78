"""What several ``ballbot`` commands share: usage errors, argparse number types, progress output,
the parameter set from ``--params``/``--damping``, and the ``--jobs``/``--scheduler`` pool."""

from __future__ import annotations

import argparse
import errno
import math
import os
import stat
import sys
import tempfile
from pathlib import Path

from ballbot.model import BallbotParams, ParameterError
from ballbot.model.fileio import (
    NotAFileError,
    check_file_target,
    existing_target,
)
from ballbot.model.state import MAX_FALL_TILT_DEG

EXIT_USAGE = 2
ENGINES = ("standalone", "mujoco")


class UsageError(Exception):
    """Bad input from the user: printed as ``ballbot: error: …`` with exit status 2."""


def _number(
    kind: str,
    minimum: float | None = None,
    strict: bool = True,
    maximum: float | None = None,
    zero_ok: bool = False,
):
    """An argparse type: a finite number above ``minimum`` (``strict``: not equal to it), at
    most ``maximum``; ``zero_ok``: 0 is accepted too (a flag whose 0 means "off")."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except (ValueError, TypeError):
            raise argparse.ArgumentTypeError(f"{kind} must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{kind} must be finite, got {text!r}")
        if zero_ok and value == 0.0:
            return value
        if minimum is not None and (value <= minimum if strict else value < minimum):
            relation = ">" if strict else ">="
            zero = " (or 0)" if zero_ok else ""
            raise argparse.ArgumentTypeError(
                f"{kind} must be {relation} {minimum:g}{zero}, got {text}"
            )
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"{kind} must be <= {maximum:g}, got {text}")
        return value

    return parse


def bounded(low: float, high: float, zero_ok: bool = False):
    """A number in [low, high]: the range in which a flag gives a run of bounded effort (a
    period of 1e-300 s or a time step of 1e-300 s would not end; 1e308 s would not fit)."""
    return _number("value", low, strict=False, maximum=high, zero_ok=zero_ok)


positive = _number("value", 0.0)
non_negative = _number("value", 0.0, strict=False)

#: The type of every number flag that more than one command takes, or that could otherwise ask
#: for a run of unbounded effort, so that a flag has the same bounds on every command
#: (tests/test_cli.py checks that a flag name never has two types). Times are bounded by 1e6 s
#: (11.6 days simulated), the fall tilt by 90 degrees (model.simulation.MAX_FALL_TILT_DEG),
#: tilts by 89 degrees (a tilt reference of 90 degrees or more is not
#: balancing), impulses by 1e3 N s (20 m/s on the thesis robot: a fall either way).
FLAG_TYPES = {
    "--duration": bounded(1e-3, 1e6),
    "--period": bounded(1e-3, 1e6),
    "--t-setup": bounded(0.0, 1e6),
    "--settle": bounded(0.0, 1e6),
    "--amplitude": bounded(0.0, 89.0),
    "--timestep": bounded(1e-6, 0.1),
    "--max-step": bounded(1e-6, 1e3),
    "--reset-interval": bounded(1e-3, 1e6, zero_ok=True),
    "--sample-rate": bounded(1e-3, 1e5),
    "--fall-tilt": _number("value", 0.0, maximum=MAX_FALL_TILT_DEG),
    "--initial-tilt": _number("tilt", maximum=89.0),
    "--push": bounded(-1e3, 1e3),
    "--damping": non_negative,
}


def flag_type(flag: str):
    """The argparse type of ``flag`` (:data:`FLAG_TYPES`)."""
    return FLAG_TYPES[flag]


def output_path(text: str) -> Path:
    """An argparse type for output paths: not empty (an empty path would mean the current
    folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty (give a folder or file name)")
    return Path(text)


def _receiving_folder(path: Path) -> Path | None:
    """The existing folder that writing ``path`` (a folder or a file, made with its parents)
    writes into: ``path`` itself when it is a folder, else its nearest existing ancestor; None
    when that is not a folder, or ``path`` is something other than a file or folder (the
    command's own checks name those)."""
    try:
        st = path.stat()
    except OSError:
        st = None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            return path
        if not stat.S_ISREG(st.st_mode):
            return None
    for parent in path.absolute().parents:
        if parent.exists() or parent.is_symlink():
            return parent if parent.is_dir() else None
    return None


def require_writable(flag: str, path: Path | None) -> None:
    """Refuse, before any work, an output ``path`` for ``flag`` whose folder cannot be written
    (read-only, immutable, on a read-only mount, not ours): the message names the user's path,
    not a staging file inside it. Judged by trying it (an empty temporary file, removed at
    once): permission bits say nothing for root or an immutable folder."""
    if path is None:
        return
    folder = _receiving_folder(Path(path))
    if folder is None:
        return
    try:
        if not os.access(folder, os.W_OK | os.X_OK):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
        fd, probe = tempfile.mkstemp(prefix=".ballbot-probe-", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        into = "it" if folder == Path(path) else f"its folder {folder}"
        raise UsageError(
            f"{flag} {path}: cannot write into {into} ({exc.strerror or exc})"
        ) from None


#: values of $RERUN with which rerun-sdk records nothing (its own reading of the variable)
RERUN_OFF = ("0", "false", "off", "no")


def require_rerun(what: str) -> None:
    """Refuse, before any work, a command that records ``what`` with Rerun while ``$RERUN``
    turns Rerun off: rerun-sdk would drop every call with a warning and the recording would
    silently be empty or missing."""
    value = os.environ.get("RERUN", "")
    if value.strip().lower() in RERUN_OFF:
        raise UsageError(
            f"RERUN={value} turns Rerun's recording off, and this command writes {what}; unset "
            "RERUN (or set it to on)"
        )


def require_folder(flag: str, path: Path | None) -> None:
    """Reject a ``path`` given for ``flag`` that exists and is not a folder, or is a dangling
    symlink (None: not given). A symlink to a folder is a folder."""
    if path is None:
        return
    try:
        st = existing_target(path, "folder")
    except NotAFileError as exc:
        raise UsageError(f"{flag} {exc}") from None
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise UsageError(f"{flag} {path} exists and is not a folder")


def require_file_target(flag: str, path: Path | None) -> None:
    """Reject, before any work, an output file for ``flag`` that cannot be written: an existing
    device, fifo, socket or folder (never written over), a dangling symlink, or a path under a
    file (:func:`~ballbot.model.fileio.check_file_target`)."""
    if path is None:
        return
    try:
        check_file_target(path)
    except NotAFileError as exc:
        raise UsageError(f"{flag} {exc}") from None


def require_own_file(flag: str, path: Path | None, what: str) -> None:
    """Reject, before any work, an output file for ``flag`` that cannot be written (as
    :func:`require_file_target`) or that exists, holds something, and is not ``what`` this tool
    wrote there (its folder's manifest does not list it unchanged: ``staging.owns_file``). Call
    ``staging.claim_file`` once it is written."""
    require_file_target(flag, path)
    if path is None or not (path.exists() or path.is_symlink()):
        return
    from ballbot.validation.staging import owns_file

    if path.is_file() and path.stat().st_size and not owns_file(path):
        raise UsageError(
            f"{flag} {path} exists and is not {what} this tool wrote (its folder's manifest does "
            "not list it, unchanged); not writing over it (remove it or pick another name)"
        )


def add_variants_flag(parser: argparse.ArgumentParser, help: str) -> None:
    """``--variant ball_yaw|imd|both`` (default both): the twin's variants a command runs."""
    parser.add_argument("--variant", choices=("ball_yaw", "imd", "both"), default="both", help=help)


def chosen_variants(args) -> tuple[str, ...]:
    """The variants ``--variant`` names (both: ball_yaw and imd)."""
    return ("ball_yaw", "imd") if args.variant == "both" else (args.variant,)


#: --jobs at most this many times the cores: more processes than that only cost memory
JOBS_PER_CORE = 16


def check_jobs(jobs: int | None) -> None:
    """--jobs: at least 1, at most ``JOBS_PER_CORE`` × the cores."""
    if jobs is None:
        return
    cap = JOBS_PER_CORE * (os.cpu_count() or 1)
    if not 1 <= jobs <= cap:
        raise UsageError(
            f"--jobs must be from 1 to {cap} ({JOBS_PER_CORE} x the {os.cpu_count() or 1} cores), "
            f"got {jobs}"
        )


PARAMS_METAVAR = "NAME|FILE.toml"


def params_help(extra: str = "default: thesis, Table 3.3") -> str:
    """The help text of ``--params`` (shared by every command that takes it)."""
    from ballbot.model.params import robot_names

    return (
        f"a shipped parameter set ({', '.join(robot_names())}; provenance in "
        "model/robots/NAME.toml) or a parameter file (keys: m_b, I_b, m_r, I_r, l, r, D_v, g; "
        f"an existing path always wins over a set of the same name; {extra})"
    )


def add_param_flags(
    parser: argparse.ArgumentParser, damping: bool = True, extra: str | None = None
) -> None:
    """``--params NAME|FILE.toml`` and (``damping``) ``--damping D_v``, read by
    :func:`load_params`; ``extra`` ends the help text of ``--params``."""
    help_text = params_help() if extra is None else params_help(extra)
    parser.add_argument("--params", default=None, metavar=PARAMS_METAVAR, help=help_text)
    if damping:
        parser.add_argument(
            "--damping",
            type=flag_type("--damping"),
            default=None,
            metavar="D_v",
            help="ball-ground viscous damping D_v, N m s/rad (default: the parameter set's, 0.5 in "
            "every shipped set, erratum E6)",
        )


def resolve_params_flag(spec) -> tuple[BallbotParams, str]:
    """(parameters, label) of ``--params SPEC`` (None: the thesis set); a bad value is a
    :class:`~ballbot.model.ParameterError` naming the known sets. A file that hides a shipped
    set of the same name is said on stderr."""
    from ballbot.model.params import resolve_params, shadowed_set

    if spec is None:
        return BallbotParams.thesis(), "thesis"
    if not str(spec).strip():
        raise ParameterError("--params must not be empty (give a set name or a file)")
    hidden = shadowed_set(spec)
    if hidden:
        print(
            f"ballbot: note: --params {spec}: reading the file {spec}, not the shipped set "
            f"{hidden} (an existing path wins)",
            file=sys.stderr,
        )
    return resolve_params(spec)


def load_params(args) -> BallbotParams:
    params, _ = resolve_params_flag(args.params)
    if getattr(args, "damping", None) is not None:
        params = params.with_overrides({"D_v": args.damping})
    return params


def add_scenario_flags(parser: argparse.ArgumentParser) -> None:
    """The flags of the commands that run many scenarios (validate, sweep, accuracy): where they
    run, their result cache, the output folder and the progress bar."""
    parser.add_argument(
        "--jobs", type=int, default=None, help="local worker processes (default: all cores)"
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDR",
        help="run the scenarios on the Dask cluster at ADDR (tcp://HOST:PORT) instead of local "
        "processes; the workers need this package installed; needs the 'dask' extra",
    )
    parser.add_argument(
        "--cache",
        type=output_path,
        default=None,
        metavar="DIR",
        help="scenario result cache (default DIR/cache; validate, sweep and accuracy can share "
        "one; an interrupted run resumes)",
    )
    parser.add_argument(
        "--out", type=output_path, required=True, metavar="DIR", help="output folder"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def check_scenario_flags(args) -> None:
    """The checks of :func:`add_scenario_flags`' flags, before anything runs or is written."""
    require_folder("--out", args.out)
    require_folder("--cache", args.cache)
    _executor_flags(args)


def _executor_flags(args) -> None:
    """--jobs and --scheduler: well-formed, and not both (the cluster has its own workers)."""
    from ballbot.validation.scenarios import SchedulerError, parse_scheduler

    check_jobs(args.jobs)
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
    from ballbot.validation.scenarios import SchedulerError, open_pool

    try:
        return open_pool(args.jobs, args.scheduler)
    except SchedulerError as exc:
        raise UsageError(str(exc)) from None


#: for a supervisor (a service manager, a test): the file a command creates, holding its pid,
#: once its stop handlers are installed and its run has begun
READY_FILE_VAR = "BALLBOT_READY_FILE"


def announce_ready() -> None:
    """Create ``$BALLBOT_READY_FILE`` (when set) with this process's pid: the command now
    answers Ctrl-C, SIGTERM and SIGHUP with status 130 and is about to run. The file is created,
    never replaced: a name that already exists (a file, a fifo, a device) is left as it is, with
    a warning."""
    path = os.environ.get(READY_FILE_VAR)
    if not path:
        return
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
    except OSError as exc:
        print(f"ballbot: warning: {READY_FILE_VAR}={path}: not created ({exc.strerror})",
              file=sys.stderr)  # fmt: skip
        return
    with os.fdopen(fd, "w") as fh:
        fh.write(f"{os.getpid()}\n")
