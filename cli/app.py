"""The ``ballbot`` command: ``ballbot COMMAND …``, one subcommand per module of
:mod:`ballbot.cli.commands` (simulate, mjcf, render, accuracy, validate, sweep,
bench, linearize, view, rrd).

This module assembles the parser and runs the chosen command: bad input ends with
``ballbot: error: …`` (``ballbot COMMAND: error: …`` for a usage error) and exit status 2, Ctrl-C
with status 130.
``ballbot simulate …`` runs one closed-loop scenario and writes ``trajectory.npz``,
``summary.json`` and PNG plots into ``--out``; ``ballbot COMMAND --help`` describes each command.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import threading
from pathlib import Path
from typing import NoReturn

from ballbot.model.lifeline import STOP_SIGNALS, interrupt, stop_received
from ballbot.model.version import PACKAGE_VERSION
from ballbot.validation.staging import OutputConflict

from .commands import (
    accuracy,
    bench,
    linearize,
    mjcf,
    render,
    rrd,
    simulate,
    sweep,
    validate,
    view,
)
from .commands.common import EXIT_USAGE, UsageError, output_path, require_writable

__all__ = ["EXIT_USAGE", "UsageError", "build_parser", "main"]

#: the subcommands in the order ``ballbot --help`` lists them
COMMANDS = (simulate, mjcf, render, accuracy, validate, sweep, bench, linearize, view, rrd)


#: the status of a command whose output pipe was closed, as if SIGPIPE had ended it (128 + 13)
EXIT_BROKEN_PIPE = 141


def _discard_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's final flush does not fail again
    (the recipe of Python's signal module documentation for SIGPIPE)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


class _Parser(argparse.ArgumentParser):
    """argparse's parser, its usage errors one line (argparse prints the whole usage, twenty
    lines for ``simulate``, above the one that says what was wrong), with where to look. The
    subcommands' parsers are of this class too (argparse makes them of the parent's)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        # argparse reads "-1e3" as an option (its pattern knows -1 and -1.5 only): every number
        # form the flags accept, so that "--push -1e3" means what "--push=-1e3" does
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="ballbot",
        description="Ballbot workbench: the 3D ballbot model of İnal (Bilkent 2012) as software.",
    )
    parser.add_argument("--version", action="version", version=f"ballbot {PACKAGE_VERSION}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def output_flags(parser: argparse.ArgumentParser, args) -> list[tuple[str, Path]]:
    """(flag, path) of every output path the chosen command was given (its ``output_path``
    flags: --out, --rrd, --json, --cache)."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    chosen = sub.choices[args.command]
    return [
        (action.option_strings[0], getattr(args, action.dest))
        for action in chosen._actions
        if action.type is output_path and getattr(args, action.dest, None) is not None
    ]


NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def main(argv: list[str] | None = None) -> int:
    main_thread = threading.current_thread() is threading.main_thread()
    previous = {sig: signal.signal(sig, interrupt) for sig in STOP_SIGNALS} if main_thread else {}
    try:
        parser = build_parser()
        argv = sys.argv[1:] if argv is None else list(argv)
        for token in argv:  # argparse turns "--kp=--" into an empty list, not an error
            if token.startswith("--") and token.endswith("=--"):
                parser.exit(
                    EXIT_USAGE, f"ballbot: error: argument {token[:-3]}: expected a value\n"
                )
        try:
            args = parser.parse_args(argv)
        except SystemExit:  # --help, --version or a usage error: flushed here, where a closed
            sys.stdout.flush()  # pipe is caught, not at the interpreter's exit (status 120)
            raise
        args.argv = argv
        try:
            for flag, path in output_flags(parser, args):  # before any work, naming the flag
                require_writable(flag, path)
            # after the parse: --help and a usage error import no MuJoCo (their start-up stays
            # light), and nothing has run MuJoCo yet
            from ballbot.mjcf.plant import no_mujoco_log_file

            no_mujoco_log_file()
            code = args.func(args)
            sys.stdout.flush()  # the same for what the command printed
            return code
        except (UsageError, OutputConflict) as exc:
            parser.exit(EXIT_USAGE, f"ballbot: error: {exc}\n")
        except KeyboardInterrupt:
            print("ballbot: interrupted; nothing was written", file=sys.stderr)
            return 130
        except BaseException:
            # a stop signal while a library still initialised: MuJoCo's extension modules turn
            # the interrupted initialisation into ImportError ("initialization failed")
            if stop_received():
                print("ballbot: interrupted; nothing was written", file=sys.stderr)
                return 130
            raise
    except BrokenPipeError:  # stdout's reader went away (`ballbot … | head`): stop quietly
        _discard_stdout()
        return EXIT_BROKEN_PIPE
    except OSError as exc:  # a read-only folder, a full disk, a symlink loop, a long name, …
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"ballbot: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
