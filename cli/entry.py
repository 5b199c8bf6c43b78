"""The ``ballbot`` console script. It imports the command line (numpy, MuJoCo, Rerun: a second
or two) inside its own guard, so that Ctrl-C or SIGTERM during start-up ends with status 130
and one line, not a traceback.

It also keeps a watchdog: Python runs signal handlers only between bytecodes of the main
thread, so a library call that blocks without end (rerun-sdk waiting on a viewer that accepted
the connection and never reads) would leave Ctrl-C unanswered. The watchdog thread hears each
signal through ``signal.set_wakeup_fd``; if the process is still alive ``HARD_EXIT_S`` after
one, it says so and ends the process with status 130. The ordinary path (the handler's
KeyboardInterrupt, cleanup, exit) takes 0.3-0.5 s here, well inside that grace.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time

from ballbot.model.lifeline import STOP_SIGNALS, interrupt, stop_received

#: how long after Ctrl-C or SIGTERM a stuck process is ended without its own cleanup
HARD_EXIT_S = 5.0


def _watchdog(fd: int) -> None:
    while os.read(fd, 1):  # one byte per signal received
        time.sleep(HARD_EXIT_S)
        print(
            f"ballbot: interrupted, and a library call did not return within {HARD_EXIT_S:g} s; "
            "stopping without cleanup",
            file=sys.stderr,
            flush=True,
        )
        os._exit(130)


def start_watchdog() -> None:
    r, w = os.pipe()
    os.set_blocking(w, False)
    signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    threading.Thread(target=_watchdog, args=(r,), name="ballbot-watchdog", daemon=True).start()


def _bad_mplbackend() -> str | None:
    """What is wrong with ``MPLBACKEND``, if it is set to something matplotlib refuses (it
    would do so only when the first plot is drawn, as a traceback)."""
    backend = os.environ.get("MPLBACKEND")
    if not backend:
        return None
    try:  # matplotlib validates MPLBACKEND when it is imported (a ValueError)
        from matplotlib import rcsetup

        rcsetup.validate_backend(backend)
    except ValueError:
        return (
            f"MPLBACKEND={backend!r} is not a matplotlib backend; unset it or set it to Agg "
            "(every plot of this tool is written to a file)"
        )
    return None


#: the values mujoco 4.1.0 accepts for MUJOCO_GL on Linux (mujoco/rendering/classic/gl_context.py);
#: it refuses others with a RuntimeError when it is first imported, which a command now does
#: only once it runs (``--help`` imports no MuJoCo): checked here, for every command alike
MUJOCO_GL_VALUES = ("disable", "disabled", "off", "false", "0", "enable", "enabled", "on", "true",
                    "1", "glfw", "", "glx", "egl", "osmesa")  # fmt: skip


def _bad_mujoco_gl() -> str | None:
    value = os.environ.get("MUJOCO_GL")
    if value is None or value.lower().strip() in MUJOCO_GL_VALUES or sys.platform != "linux":
        return None
    return (
        f"MUJOCO_GL={value!r} is not a backend MuJoCo accepts; unset it or set it to egl or "
        "osmesa (headless) or glfw"
    )


def _start():
    """Import the command line and return its ``main``, or the exit status if the start-up
    was refused or interrupted (the message is printed)."""
    try:
        if problem := _bad_mplbackend() or _bad_mujoco_gl():
            print(f"ballbot: error: {problem}", file=sys.stderr)
            return 2
        from ballbot.cli.app import main as run
    except BaseException as exc:
        if stop_received() or isinstance(exc, KeyboardInterrupt):
            print("ballbot: interrupted while starting; nothing was written", file=sys.stderr)
            return 130
        if isinstance(exc, RuntimeError):  # e.g. mujoco refusing MUJOCO_GL=bogus at import
            print(f"ballbot: error: cannot start: {exc}", file=sys.stderr)
            return 2
        raise  # a broken installation: its traceback is the useful report
    return run


def main() -> int:
    start_watchdog()
    for sig in STOP_SIGNALS:  # kept to the end: a signal while exiting is still status 130
        signal.signal(sig, interrupt)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, interrupt)  # the same KeyboardInterrupt, remembered
    for stream in (sys.stdout, sys.stderr):  # a path in a message never fails to print
        with contextlib.suppress(AttributeError, ValueError):
            stream.reconfigure(errors="backslashreplace")  # type: ignore[union-attr]  # a TextIOWrapper
    try:
        run = _start()
        if isinstance(run, int):
            return run
        status = run()
        # a command that never streamed has nothing abandoned (and need not import Rerun)
        stream = sys.modules.get("ballbot.viz.stream")
        abandoned = stream.abandoned if stream is not None else (lambda: False)
    except KeyboardInterrupt:  # a second Ctrl-C during the first one's cleanup, or a late one
        print("ballbot: interrupted", file=sys.stderr)
        return 130
    if abandoned():  # rerun's exit hook would wait without end on a stuck viewer connection
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
