"""Where a live run's recording goes: a file, a spawned viewer, a running viewer, or a local server.

``LiveSession`` opens one ``RecordingStream`` with every requested sink at once (so ``--rrd``
combines with any live target) and a :class:`~ballbot.viz.log.RunLogger`; the simulators hand
it each new part of the trajectory as they produce it (``on_samples``), so viewers see the run
while it simulates. Servers bind 127.0.0.1 only (``rr.serve_grpc`` and ``rr.serve_web_viewer``
bind 0.0.0.0 in rerun-sdk 0.41, so ``--serve`` runs the bundled ``rerun`` CLI with ``--bind``).
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.parse
from pathlib import Path
from typing import Literal

import rerun as rr

from ballbot.model.fileio import atomic_target
from ballbot.model.lifeline import dying_with_this_process
from ballbot.model.trajectory import Trajectory

from .log import APPLICATION_ID, RunLogger, default_blueprint

FILE_CHUNK_ROWS = 1000  # samples per chunk when a live run only goes to a file


def _serve_until_interrupted(server: subprocess.Popen) -> None:
    """Block until Ctrl-C or SIGTERM (or the server exits)."""

    def stop(signum, frame):
        raise KeyboardInterrupt

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        server.wait()
    except KeyboardInterrupt:
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def rerun_cli() -> list[str]:
    """The rerun CLI that ships with rerun-sdk (beside this Python, else ``python -m rerun``)."""
    exe = Path(sys.executable).parent / "rerun"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "rerun"]


def rerun_program() -> list[str]:
    """The rerun executable itself, for a server or viewer that ends with this process: the
    CLI of :func:`rerun_cli` is a Python wrapper (``rerun_cli/__main__.py``) that runs this
    executable as a child of its own, which the wrapper's death would leave running. Like the
    wrapper it honours ``RERUN_CLI_PATH``; off Linux, and where it is not found, the wrapper."""
    if not sys.platform.startswith("linux"):
        return rerun_cli()
    if os.environ.get("RERUN_CLI_PATH"):
        return [os.environ["RERUN_CLI_PATH"]]
    spec = importlib.util.find_spec("rerun_cli")
    for folder in (spec.submodule_search_locations or []) if spec else []:
        if (exe := Path(folder) / "rerun").is_file():
            return [str(exe)]
    return rerun_cli()


def _wait_for_port(port: int, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    raise RuntimeError(f"the rerun server did not start listening on 127.0.0.1:{port}")


#: how long a live viewer may take to accept the end of a run before it is given up on
FLUSH_DEADLINE_S = 10.0
#: the slices that wait is cut into, so that Ctrl-C and SIGTERM are answered meanwhile
FLUSH_SLICE_S = 0.25
#: how long ``--connect``'s server has to take the recording's first messages before the run
CONNECT_DEADLINE_S = 5.0
DEFAULT_GRPC_PORT = 9876  # Rerun's


def _accepts(family: int, address, timeout: float) -> bool:
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.settimeout(timeout)
        try:
            s.connect(address)
        except OSError:
            return False
        return True


def no_display(timeout: float = 1.0) -> str | None:
    """Why a native viewer could not open a window here, or None when it probably can.

    The Rerun viewer (winit) fails late and loudly without a display: ``rerun FILE`` prints a
    backtrace-like line and exits 1, ``rr.spawn`` waits for a viewer that never listens. So a
    display is probed first, the way a client would reach it: Wayland's socket in
    ``XDG_RUNTIME_DIR``; X11's ``:N`` on its local socket (abstract or in /tmp/.X11-unix) or
    ``HOST:N`` on TCP port 6000 + N. Only reachability is checked (not authorisation); off
    Linux nothing is probed."""
    if not sys.platform.startswith("linux"):
        return None
    wayland, x11 = os.environ.get("WAYLAND_DISPLAY"), os.environ.get("DISPLAY")
    if not wayland and not x11:
        return "no display (neither DISPLAY nor WAYLAND_DISPLAY is set)"
    if wayland:
        runtime = os.environ.get("XDG_RUNTIME_DIR", "")
        path = wayland if os.path.isabs(wayland) else os.path.join(runtime, wayland)
        if _accepts(socket.AF_UNIX, path, timeout):
            return None
    if x11:
        host, _, rest = x11.rpartition(":")
        number = rest.split(".")[0]
        if number.isdigit() and host in ("", "unix"):
            local = f"/tmp/.X11-unix/X{number}"
            if _accepts(socket.AF_UNIX, "\0" + local, timeout) or _accepts(
                socket.AF_UNIX, local, timeout
            ):
                return None
        elif number.isdigit():
            family = socket.AF_INET6 if ":" in host else socket.AF_INET
            if _accepts(family, (host.strip("[]"), 6000 + int(number)), timeout):
                return None
    shown = " and ".join(
        f"{name}={value!r}" for name, value in (("DISPLAY", x11), ("WAYLAND_DISPLAY", wayland))
        if value
    )
    return f"no display answers at {shown}"


class RecordingError(OSError):
    """The .rrd file could not be written whole (a full disk, say)."""


def unreachable(url: str, timeout: float = 2.0) -> str | None:
    """Why nothing accepts connections at a Rerun gRPC ``url``, or None when something does.

    Rerun connects lazily and keeps retrying, so an address nobody listens on would only show
    at the end of the run (a flush that never completes); this opens and closes one TCP
    connection first, so that a wrong address is a usage error before any work."""
    parts = urllib.parse.urlsplit(url)
    try:
        port = parts.port or (443 if parts.scheme.endswith("https") else DEFAULT_GRPC_PORT)
    except ValueError:
        return f"{url!r} has a bad port"
    if not parts.hostname:
        return f"{url!r} names no host"
    try:
        with socket.create_connection((parts.hostname, port), timeout=timeout):
            return None
    except OSError as exc:
        return f"nothing accepts connections at {parts.hostname}:{port} ({exc.strerror or exc})"


def _flush(
    rec: rr.RecordingStream, deadline_s: float = FLUSH_DEADLINE_S
) -> tuple[str, bool] | None:
    """Flush ``rec`` in short slices (rerun's own wait cannot be interrupted). None when it
    completes; else (reason, timed_out): timed out after ``deadline_s`` (a viewer that stopped
    reading), or a sink failed (a full disk: no use waiting)."""
    end = time.monotonic() + deadline_s
    while True:
        try:
            rec.flush(timeout_sec=FLUSH_SLICE_S)
            return None
        except RuntimeError as exc:  # "Flush timed out - not all log messages were sent"
            if "timed out" not in str(exc):
                return str(exc), False
            if time.monotonic() >= end:
                return f"{exc} within {deadline_s:g} s", True


def _disconnect(rec: rr.RecordingStream, deadline_s: float = FLUSH_DEADLINE_S) -> None:
    """``rec.disconnect()`` in a helper thread, waited for in short slices: rerun waits without
    end for a viewer that accepted the connection but stopped reading, and signals are only
    handled between the slices. Past the deadline the recording is abandoned: :func:`abandoned`
    tells the command line to end the process without rerun's exit hook, which would wait on it
    again."""
    done = threading.Thread(target=rec.disconnect, name="rerun-disconnect", daemon=True)
    done.start()
    end = time.monotonic() + deadline_s
    while done.is_alive():
        done.join(FLUSH_SLICE_S)
        if time.monotonic() >= end:
            print(
                f"ballbot: warning: the live viewer did not close within {deadline_s:g} s",
                file=sys.stderr,
            )
            _ABANDONED.append(rec)
            return


_ABANDONED: list[rr.RecordingStream] = []


def abandoned() -> bool:
    """Whether a recording was given up on (its rerun threads are stuck on a viewer)."""
    return bool(_ABANDONED)


class LiveSession:
    """Context manager around one recording of one run.

    Args:
        rrd: write the recording to this file (temporary name, renamed when complete).
        spawn: start a local viewer and stream to it.
        connect: stream to a running viewer or server at this gRPC URL
            (e.g. ``rerun+http://127.0.0.1:9876/proxy``).
        serve: host a gRPC server and a web viewer on 127.0.0.1; after the run it keeps serving
            until interrupted (Ctrl-C).
    """

    def __init__(
        self,
        rrd: Path | None = None,
        spawn: bool = False,
        connect: str | None = None,
        serve: bool = False,
        prefix: str = "ballbot",
        recording_name: str | None = None,
    ):
        self.rrd = Path(rrd) if rrd else None
        self.spawn, self.connect, self.serve = spawn, connect, serve
        self.prefix = prefix
        self.recording_name = recording_name
        self.rec: rr.RecordingStream | None = None
        self.logger: RunLogger | None = None
        self._tmp: Path | None = None
        self._file: contextlib.AbstractContextManager[Path] | None = None
        self._server: subprocess.Popen | None = None
        self.web_url: str | None = None

    @property
    def active(self) -> bool:
        return bool(self.rrd or self.spawn or self.connect or self.serve)

    def __enter__(self) -> LiveSession:
        if not self.active:
            return self
        sinks: list[rr.FileSink | rr.GrpcSink] = []
        if self.rrd:
            self._file = atomic_target(self.rrd)
            self._tmp = self._file.__enter__()
            sinks.append(rr.FileSink(str(self._tmp)))
        if self.spawn:
            port = free_port()
            rr.spawn(port=port, connect=False)
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{port}/proxy"))
        if self.connect:
            sinks.append(rr.GrpcSink(self.connect))
        if self.serve:
            grpc_port, web_port = free_port(), free_port()
            self._server = subprocess.Popen(
                start_new_session=True,  # its own process group: stopped as a whole
                # and killed by the kernel if this process dies first (a SIGKILL); the signal
                # follows the thread that starts it: this one, the main thread, lives to the end
                args=dying_with_this_process(
                    [
                        *rerun_program(),
                        "--serve-web",
                        "--bind",
                        "127.0.0.1",
                        "--port",
                        str(grpc_port),
                        "--web-viewer-port",
                        str(web_port),
                    ]
                ),
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            _wait_for_port(grpc_port)
            url = f"rerun+http://127.0.0.1:{grpc_port}/proxy"
            sinks.append(rr.GrpcSink(url))
            self.web_url = f"http://127.0.0.1:{web_port}/?url={url}"
            print(f"serving the run at {self.web_url}", file=sys.stderr)
        self.rec = rr.RecordingStream(APPLICATION_ID)
        self.rec.set_sinks(*sinks, default_blueprint=default_blueprint([self.prefix]))
        if self.recording_name:
            self.rec.send_recording_name(self.recording_name)
        if self.connect:  # an open port is not a Rerun server (a proxy, another service)
            self._check_connection()
        self.logger = RunLogger(self.rec, self.prefix)
        self._pending: list[Trajectory] = []
        return self

    def _check_connection(self) -> None:
        """Push the recording's first messages to ``--connect``'s server before any work and
        stop with :class:`RecordingError` if it refuses them: whatever listens at an address
        passes the TCP check of :func:`unreachable` (a proxy answered a private address that
        no machine had, and the run's data went nowhere with status 0)."""
        assert self.rec is not None  # called from __enter__, once the stream is made
        failed = _flush(self.rec, deadline_s=CONNECT_DEADLINE_S)
        if failed and not failed[1]:  # refused (a timeout is a slow viewer: streaming goes on)
            self._abandon_sinks()
            raise RecordingError(
                f"--connect {self.connect}: the server there did not take a Rerun stream "
                f"({failed[0]}); give the address of a running viewer or `rerun --serve-grpc`"
            )

    def _abandon_sinks(self) -> None:
        """Close the sinks of a session that stops before its run (the temporary .rrd is
        removed by the caller's exit)."""
        assert self.rec is not None
        _disconnect(self.rec)
        if self._tmp is not None and self._file is not None:
            self._file.__exit__(RecordingError, None, None)
            self._tmp = None
        if self._server is not None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self._server.pid, signal.SIGTERM)
            self._server.wait(timeout=10)
            self._server = None
        self.rec = None

    def on_samples(self, part: Trajectory) -> None:
        """Stream one newly simulated part of the run. With only a file to write (nobody
        watching live), parts are gathered into chunks of ``FILE_CHUNK_ROWS`` samples, so the
        file holds a few large chunks rather than one small chunk per simulated second."""
        if self.logger is None:
            return
        if self.spawn or self.connect or self.serve:
            self.logger.append(part)
            return
        self._pending.append(part)
        if sum(len(p) for p in self._pending) >= FILE_CHUNK_ROWS:
            self._flush()

    def _flush(self) -> None:
        if self._pending and self.logger is not None:
            self.logger.append(Trajectory.concatenate(self._pending))
            self._pending = []

    def finish(self, traj: Trajectory) -> None:
        if self.logger is not None:
            self._flush()
            self.logger.finish(traj)

    def __exit__(self, exc_type, exc, tb) -> Literal[False]:
        if self.rec is None:
            return False
        try:
            failed = _flush(self.rec)
            if failed and self.rrd and not failed[1]:
                raise RecordingError(f"--rrd {self.rrd}: the recording is incomplete ({failed[0]})")
            if failed:  # the run and the file are complete; only a live viewer missed data
                print(
                    f"ballbot: warning: the live viewer did not take the whole run: {failed[0]}",
                    file=sys.stderr,
                )
            _disconnect(self.rec)  # closes file sinks (footer written) and connections
        finally:
            if exc_type is None:  # a failure of the flush itself counts as one
                exc_type, exc, tb = sys.exc_info()
            if self._tmp is not None and self._file is not None:  # renamed into place on
                self._file.__exit__(exc_type, exc, tb)  # success, removed otherwise
            if self._server is not None:
                if exc_type is None:
                    print(f"serving at {self.web_url}; press Ctrl-C to stop", file=sys.stderr)
                    _serve_until_interrupted(self._server)
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self._server.pid, signal.SIGTERM)
                self._server.wait(timeout=10)
        return False
