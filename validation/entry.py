"""The ``ballbot`` console script. It imports the command line (numpy, MuJoCo, Rerun: a second
or two) inside its own guard, so that Ctrl-C or SIGTERM during start-up ends with status 130
and one line, not a traceback."""

from __future__ import annotations

import signal
import sys


def interrupt(signum, frame) -> None:
    """The SIGTERM handler of the command line: SIGTERM takes Ctrl-C's path (workers, servers
    and staged files are cleaned up as for a KeyboardInterrupt)."""
    raise KeyboardInterrupt


def main() -> int:
    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        from ballbot.validation.cli import main as run
    except KeyboardInterrupt:
        print("ballbot: interrupted while starting; nothing was written", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    return run()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
