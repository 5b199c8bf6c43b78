"""How the workbench's processes stop: the stop signals, and children that end with the process
that started them, SIGKILL included.

The command line and its pool stop on :data:`STOP_SIGNALS` as on Ctrl-C: :func:`interrupt` is
the handler (a KeyboardInterrupt, remembered for :func:`stop_received`).

A process killed with SIGKILL runs no cleanup of its own, so its children have to notice that
it is gone. Two kinds of children, two ways (Linux; elsewhere nothing changes):

- A program started with ``subprocess`` (the Rerun server and viewer, the render child): its
  command line goes through :func:`dying_with_this_process`, a few lines of Python that ask
  the kernel for SIGKILL when their parent dies (``prctl(PR_SET_PDEATHSIG)``, which ``execve``
  keeps) and then become the program. The kernel sends that signal when the *thread* that
  started the child ends, so start such children from the main thread (or from a thread that
  lives as long as the process).
- A multiprocessing child (a pool worker): its parent is the forkserver, not the command, so a
  parent-death signal would watch the wrong process. :func:`exit_with_parent`, called by the
  worker's initializer, starts a thread that waits on the parent's sentinel (a pipe whose
  write end only the parent holds, readable once the parent is gone) and ends the worker.
  The initializer starts it after ``import mujoco``, whose glfw version probe (a child that
  prints a BrokenPipeError traceback if its asker dies first) must not be cut short: a worker
  whose parent dies while it is still importing ends when its imports are done (seconds).
  Once the last worker has gone the forkserver and the resource tracker end by their own
  design: each waits for the end of a pipe that only the parent and the workers hold. The
  tracker then removes the semaphores the killed parent left and would say so with a warning
  per kind; :func:`start_quiet_resource_tracker` silences that (the cleanup still happens).

Stdlib only: no numpy, no MuJoCo, no Rerun (every subpackage may use it).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import multiprocessing
import multiprocessing.connection
import os
import shutil
import signal
import sys
import threading
import time
from collections.abc import Iterator

PR_SET_PDEATHSIG = 1
PR_SET_NAME = 15
#: the name of the watching thread, as the kernel shows it (/proc/PID/task/TID/comm)
THREAD_NAME = "lifeline"
#: what a worker whose parent is gone exits with (nobody is left to read it)
ORPHAN_STATUS = 1
#: how long such a worker lets its own children end before it goes
CHILDREN_GRACE_S = 2.0
#: the resource tracker's warnings about what a dead parent left ("There appear to be 5 leaked
#: semaphore objects to clean up at shutdown"): a -W option of the tracker's command line
#: (``multiprocessing.util._args_from_interpreter_flags`` passes sys.warnoptions on)
QUIET_TRACKER = "ignore:resource_tracker:UserWarning:multiprocessing.resource_tracker"

# Run as ``python -I -S -c _LAUNCHER PARENT_PID PROGRAM ARGS...``: the death signal first
# (cleared by fork, kept by execve), then the check that the parent did not die before it was
# set, then the program in its place (same pid: the caller's Popen is the program's).
_LAUNCHER = f"""\
import ctypes, os, sys
ctypes.CDLL(None).prctl({PR_SET_PDEATHSIG}, {int(signal.SIGKILL)}, 0, 0, 0)
if os.getppid() != int(sys.argv[1]):
    os._exit(1)
try:
    os.execv(sys.argv[2], sys.argv[2:])
except OSError as exc:
    sys.stderr.write(sys.argv[2] + ": " + exc.strerror + "\\n")
    os._exit(127)
"""

#: the signals that stop a command as Ctrl-C does: SIGTERM (kill, a service manager) and
#: SIGHUP (its terminal closed)
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)

#: the stop signals received, in order: a C extension whose import a signal interrupts does not
#: pass the KeyboardInterrupt on but fails as an ImportError ("initialization failed" from
#: MuJoCo, "PyCapsule_Import could not import module" from numpy), so start-up failures are
#: judged by this, not by the exception's type
_received: list[int] = []


def interrupt(signum: int, frame: object) -> None:
    """The stop-signal handler of the command line: SIGTERM and SIGHUP take Ctrl-C's path
    (workers, servers and staged files are cleaned up as for a KeyboardInterrupt)."""
    _received.append(signum)
    raise KeyboardInterrupt


@contextlib.contextmanager
def deaf_to_ctrl_c() -> Iterator[None]:
    """Within the block, this thread blocks SIGINT, so the processes it starts (``fork`` and
    ``exec`` keep the mask) begin with SIGINT blocked: multiprocessing's forkserver and resource
    tracker (and the workers the forkserver forks) ignore SIGINT only once their imports are
    done, and a Ctrl-C in the terminal, sent to the whole process group, found one importing:
    a KeyboardInterrupt traceback from a helper. The command stops them itself (SIGTERM and
    the lifeline). This process still receives the signal, through another thread or as soon
    as the block ends."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def stop_received() -> bool:
    """Whether :func:`interrupt` has handled a signal in this process."""
    return bool(_received)



def _linux() -> bool:
    return sys.platform.startswith("linux")


def _prctl(option: int, arg: int | bytes) -> bool:
    try:
        ok: bool = ctypes.CDLL(None, use_errno=True).prctl(option, arg, 0, 0, 0) == 0
        return ok
    except (AttributeError, OSError):  # no prctl in this C library
        return False


def dying_with_this_process(argv: list[str]) -> list[str]:
    """``argv`` as a command line whose program is sent SIGKILL when this process dies.

    The program is looked up here (a missing one is :class:`FileNotFoundError` in this
    process, as ``subprocess`` would raise it). Costs one interpreter start (~20 ms) before the
    program. Call ``subprocess`` with it from the main thread (see the module's note)."""
    program = shutil.which(argv[0])
    if program is None:
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), argv[0])
    if not _linux() or not sys.executable:
        return [program, *argv[1:]]
    return [sys.executable, "-I", "-S", "-c", _LAUNCHER, str(os.getpid()), program, *argv[1:]]


def _children() -> list[int]:
    """This process's live children (from /proc; none where it cannot tell)."""
    kids = []
    try:
        for tid in os.listdir("/proc/self/task"):
            with open(f"/proc/self/task/{tid}/children") as fh:
                kids += [int(pid) for pid in fh.read().split()]
    except OSError:
        return []
    return kids


def _wait_for_children(within: float) -> None:
    """Let this process's children end first, for at most ``within`` seconds: a child that
    outlives it may fail loudly (glfw's version probe, run by ``import mujoco``, prints a
    BrokenPipeError traceback when the process that asked it has gone)."""
    deadline = time.monotonic() + within
    while _children() and time.monotonic() < deadline:
        time.sleep(0.02)


def exit_with_parent(status: int = ORPHAN_STATUS) -> threading.Thread | None:
    """In a multiprocessing child: end this process (``os._exit``) as soon as the process that
    started it is gone, whatever killed it. A daemon thread blocked on the parent's sentinel
    (no polling); None outside a multiprocessing child."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return None
    sentinel = parent.sentinel

    def watch() -> None:
        if _linux():
            _prctl(PR_SET_NAME, THREAD_NAME.encode())
        multiprocessing.connection.wait([sentinel])  # readable: the parent's end is closed
        _wait_for_children(CHILDREN_GRACE_S)
        os._exit(status)

    thread = threading.Thread(target=watch, name=THREAD_NAME, daemon=True)
    thread.start()
    return thread


def start_quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker (if it is not running yet) without the warnings
    it prints when it outlives its parent: after a SIGKILL it removes the semaphores the parent
    left, as it should, and would say so, once per kind, on the terminal the next command is
    using. The -W option goes to the tracker's command line only (sys.warnoptions is restored:
    pytest, for one, reads it)."""
    from multiprocessing import resource_tracker

    sys.warnoptions.append(QUIET_TRACKER)
    try:
        with deaf_to_ctrl_c():  # it starts with SIGINT blocked (see there)
            resource_tracker.ensure_running()
    finally:
        sys.warnoptions.remove(QUIET_TRACKER)
