"""The ``ballbot`` console script. It imports the command line (numpy, MuJoCo, Rerun: a second
or two) inside its own guard, so that Ctrl-C or SIGTERM during start-up ends with status 130
and one line, not a traceback."""

from __future__ import annotations

import signal
import sys


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


def main() -> int:
    previous = signal.signal(signal.SIGTERM, _terminate)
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
