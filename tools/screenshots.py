"""Headless screenshots of the validation report and of the Rerun web viewer, for review.

What it does
    --report DIR  opens DIR/report.html (made by ``ballbot validate --out DIR``) in headless
                  Chromium and saves the top of the page (report_top.png) and the whole page
                  (report_full.png), both --report-width CSS pixels wide.
    --rrd FILE    serves FILE with the Rerun CLI bundled in the venv (web viewer and gRPC
                  proxy, both bound to 127.0.0.1 on free ports), opens the web viewer in
                  headless Chromium with software WebGL (SwiftShader), waits until the wasm
                  viewer has started and the rendered frame has stopped changing (the data has
                  arrived and been drawn), and saves viewer.png.

    Chromium is driven over the DevTools protocol through a small WebSocket client written
    with the standard library only (no third-party packages). Rerun and Chromium run in their
    own process groups with a throw-away config/data/cache/profile directory, and are killed
    when the script ends, also on errors, Ctrl-C and SIGTERM.

How to run it
    .venv/bin/python tools/screenshots.py --report /tmp/d3 --rrd /tmp/d3/fig4_3.rrd --out /tmp/shots

    At least one of --report and --rrd is needed; --out defaults to out/screenshots. The paths
    of the PNGs written are printed, one a line. Other options: --chromium, --rerun,
    --viewer-size, --report-width, --timeout (see --help).

Exit status
    0  all requested screenshots written;
    1  something failed on the way (a process died, the viewer did not load in time; a last
       frame of the viewer is still saved when there is one);
    2  bad usage: Chromium or the Rerun CLI not found, or a given file or folder missing.
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import hashlib
import io
import json
import math
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.parse
from pathlib import Path

from ballbot.viz.stream import free_port  # the workbench's own (a free 127.0.0.1 port)

# --------------------------------------------------------------------------------------------
# A minimal WebSocket client (RFC 6455): masked client frames, text messages, fragments, ping.


class WebSocket:
    """Blocking WebSocket connection to a ``ws://`` URL, enough for the DevTools protocol."""

    _GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"

    def __init__(self, url: str, timeout: float = 10.0) -> None:
        parts = urllib.parse.urlsplit(url)
        if parts.scheme != "ws" or parts.hostname is None or parts.port is None:
            raise ValueError(f"unsupported WebSocket URL {url!r}")
        self._sock = socket.create_connection((parts.hostname, parts.port), timeout=timeout)
        self._buf = bytearray()  # bytes received, not yet parsed
        self._message = bytearray()  # fragments of a message not yet complete
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f"GET {parts.path or '/'} HTTP/1.1\r\n"
            f"Host: {parts.hostname}:{parts.port}\r\n"
            "Upgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        self._sock.sendall(request.encode())
        while b"\r\n\r\n" not in self._buf:
            self._fill()
        head, _, rest = bytes(self._buf).partition(b"\r\n\r\n")
        self._buf = bytearray(rest)
        lines = head.decode("latin-1").split("\r\n")
        if " 101 " not in lines[0] + " ":
            raise ConnectionError(f"WebSocket handshake refused: {lines[0]}")
        headers = {k.strip().lower(): v.strip() for k, _, v in (ln.partition(":") for ln in lines)}
        accept = base64.b64encode(hashlib.sha1((key + self._GUID).encode()).digest()).decode()
        if headers.get("sec-websocket-accept") != accept:
            raise ConnectionError("WebSocket handshake: bad Sec-WebSocket-Accept")

    def _fill(self) -> None:
        chunk = self._sock.recv(1 << 20)
        if not chunk:
            raise ConnectionError("WebSocket closed by the peer")
        self._buf += chunk

    def _frame(self) -> tuple[int, bytes]:
        """(first header byte, payload) of the next frame.

        Nothing is consumed from the buffer before the whole frame is in, so that a timeout
        while waiting leaves the stream intact for the next call.
        """
        while True:
            buf = self._buf
            if len(buf) >= 2:
                if buf[1] & 0x80:
                    raise ConnectionError("WebSocket: masked frame from the server")
                n, start = buf[1] & 0x7F, 2
                if n == 126 and len(buf) >= 4:
                    (n,), start = struct.unpack_from("!H", buf, 2), 4
                elif n == 127 and len(buf) >= 10:
                    (n,), start = struct.unpack_from("!Q", buf, 2), 10
                if n < 126 or start > 2:
                    if len(buf) >= start + n:
                        head, payload = buf[0], bytes(buf[start : start + n])
                        del buf[: start + n]
                        return head, payload
            self._fill()

    def _send_frame(self, opcode: int, payload: bytes) -> None:
        n = len(payload)
        if n < 126:
            header = struct.pack("!BB", 0x80 | opcode, 0x80 | n)
        elif n < 1 << 16:
            header = struct.pack("!BBH", 0x80 | opcode, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x80 | opcode, 0x80 | 127, n)
        mask = os.urandom(4)
        keystream = (mask * (n // 4 + 1))[:n]
        masked = (int.from_bytes(payload, "big") ^ int.from_bytes(keystream, "big")).to_bytes(
            n, "big"
        )
        self._sock.sendall(header + mask + masked)

    def send(self, text: str) -> None:
        self._send_frame(0x1, text.encode())

    def recv(self, timeout: float | None) -> str:
        """Next text message; raises TimeoutError after ``timeout`` seconds without one."""
        self._sock.settimeout(timeout)
        while True:
            head, payload = self._frame()
            opcode = head & 0x0F
            if opcode == 0x8:
                raise ConnectionError("WebSocket closed by the peer")
            if opcode == 0x9:
                self._send_frame(0xA, payload)
            elif opcode in (0x0, 0x1, 0x2):
                self._message += payload
                if head & 0x80:  # final fragment
                    text, self._message = self._message.decode(), bytearray()
                    return text

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._send_frame(0x8, b"")
        self._sock.close()


# --------------------------------------------------------------------------------------------
# DevTools protocol over that WebSocket.


class CdpError(RuntimeError):
    pass


class Cdp:
    """Calls and events of the Chrome DevTools protocol on the browser endpoint (flat sessions)."""

    def __init__(self, ws_url: str) -> None:
        self._ws = WebSocket(ws_url)
        self._next_id = 0
        self._events: list[dict] = []
        self.console: list[str] = []  # console errors and exceptions of the pages, for diagnosis

    def _dispatch(self, msg: dict) -> None:
        method, params = msg.get("method"), msg.get("params", {})
        if method == "Runtime.exceptionThrown":
            details = params.get("exceptionDetails", {})
            text = details.get("exception", {}).get("description") or details.get("text", "")
            self.console.append(f"exception: {text}")
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "warning"):
            args = " ".join(str(a.get("value", a.get("description", ""))) for a in params["args"])
            self.console.append(f"console.{params['type']}: {args}")
        elif method:
            self._events.append(msg)
            del self._events[:-200]

    def call(self, method: str, session: str | None = None, timeout: float = 30.0, **params):
        self._next_id += 1
        msg_id = self._next_id
        msg: dict = {"id": msg_id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        self._ws.send(json.dumps(msg))
        deadline = time.monotonic() + timeout
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError(f"no answer to {method} within {timeout:g} s")
            try:
                reply = json.loads(self._ws.recv(remaining))
            except TimeoutError:
                raise TimeoutError(f"no answer to {method} within {timeout:g} s") from None
            if reply.get("id") == msg_id:
                if "error" in reply:
                    raise CdpError(f"{method}: {reply['error'].get('message')}")
                return reply.get("result", {})
            self._dispatch(reply)

    def wait_event(self, method: str, session: str | None, timeout: float) -> dict:
        deadline = time.monotonic() + timeout
        while True:
            for i, ev in enumerate(self._events):
                if ev["method"] == method and ev.get("sessionId") == session:
                    del self._events[: i + 1]
                    return ev.get("params", {})
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError(f"no {method} within {timeout:g} s")
            try:
                self._dispatch(json.loads(self._ws.recv(remaining)))
            except TimeoutError:
                continue

    def drain(self) -> None:
        """Handle the messages already waiting (console output), without blocking."""
        with contextlib.suppress(TimeoutError):
            while True:
                self._dispatch(json.loads(self._ws.recv(0.05)))

    def new_page(self, width: int, height: int) -> str:
        """A new tab of ``width`` x ``height`` CSS pixels; returns its session id."""
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        self.call("Page.enable", session)
        self.call("Runtime.enable", session)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            session,
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
        )
        return session

    def evaluate(self, session: str, expression: str, timeout: float = 30.0):
        result = self.call(
            "Runtime.evaluate",
            session,
            timeout=timeout,
            expression=expression,
            returnByValue=True,
            awaitPromise=True,
        )
        if "exceptionDetails" in result:
            raise CdpError(f"evaluate failed: {result['exceptionDetails'].get('text')}")
        return result["result"].get("value")

    def screenshot(self, session: str, **params) -> bytes:
        data = self.call("Page.captureScreenshot", session, timeout=60.0, format="png", **params)
        return base64.b64decode(data["data"])

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.call("Browser.close", timeout=5.0)
        self._ws.close()


# --------------------------------------------------------------------------------------------
# Child processes: own process group, logs in the scratch folder, killed at the end.


class Children:
    """Processes started in their own process groups, all killed by :meth:`kill_all`."""

    def __init__(self, scratch: Path, env: dict[str, str]) -> None:
        self.scratch, self.env = scratch, env
        self._procs: list[tuple[subprocess.Popen, Path]] = []

    def start(self, name: str, argv: list[str]) -> tuple[subprocess.Popen, Path]:
        log = self.scratch / f"{name}.log"
        with open(log, "wb") as fh:
            proc = subprocess.Popen(
                argv,
                stdin=subprocess.DEVNULL,
                stdout=fh,
                stderr=subprocess.STDOUT,
                env=self.env,
                start_new_session=True,
            )
        self._procs.append((proc, log))
        return proc, log

    def kill_all(self) -> None:
        for proc, _ in reversed(self._procs):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
            # The group may outlive its leader (Chromium's helpers): kill what is left.
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=5)
        self._procs.clear()


def tail(path: Path, n: int = 15) -> str:
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return ""
    return "\n".join("    " + ln for ln in lines[-n:])


def log_note(msg: str) -> None:
    print(f"screenshots: {msg}", file=sys.stderr, flush=True)


def wait_for_port(port: int, proc: subprocess.Popen, log: Path, what: str, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"{what} exited with status {proc.returncode}:\n{tail(log)}")
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.5):
            return
        time.sleep(0.2)
    raise RuntimeError(f"{what} is not listening on 127.0.0.1:{port} after {timeout:g} s")


def start_chromium(chromium: str, children: Children, timeout: float = 30.0) -> Cdp:
    profile = children.scratch / "chromium-profile"
    argv = [
        chromium,
        "--headless=new",
        "--remote-debugging-address=127.0.0.1",
        "--remote-debugging-port=0",
        f"--user-data-dir={profile}",
        "--no-sandbox",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-extensions",
        "--disable-sync",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        "--mute-audio",
        # Software WebGL: SwiftShader through ANGLE, allowed although there is no GPU.
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--ignore-gpu-blocklist",
        "--enable-webgl",
        "about:blank",
    ]
    proc, log = children.start("chromium", argv)
    active = profile / "DevToolsActivePort"  # "port\n/devtools/browser/<id>" once listening
    deadline = time.monotonic() + timeout
    while True:
        if proc.poll() is not None:
            raise RuntimeError(f"Chromium exited with status {proc.returncode}:\n{tail(log)}")
        with contextlib.suppress(OSError, ValueError):
            port, path = active.read_text().split()[:2]
            return Cdp(f"ws://127.0.0.1:{int(port)}{path}")
        if time.monotonic() > deadline:
            raise RuntimeError(f"Chromium did not open its DevTools port:\n{tail(log)}")
        time.sleep(0.2)


# --------------------------------------------------------------------------------------------
# The two subjects.


_BAND = 4096  # CSS px per capture of the full report page


def shoot_report(cdp: Cdp, folder: Path, out: Path, width: int, height: int) -> list[Path]:
    session = cdp.new_page(width, height)
    cdp.call("Page.navigate", session, url=(folder / "report.html").resolve().as_uri())
    cdp.wait_event("Page.loadEventFired", session, timeout=60)
    # Every figure decoded and the fonts ready before measuring the page.
    cdp.evaluate(
        session,
        "Promise.all([document.fonts.ready, ...Array.from(document.images, im => im.complete"
        " ? 0 : new Promise(r => { im.onload = im.onerror = r; }))]).then(() => true)",
    )
    top, full = out / "report_top.png", out / "report_full.png"
    top.write_bytes(cdp.screenshot(session))
    total = math.ceil(cdp.call("Page.getLayoutMetrics", session)["cssContentSize"]["height"])
    # Captured in bands and stitched: a single capture taller than the renderer's largest
    # texture (8192 px with SwiftShader) silently repeats the top of the page below that height.
    from PIL import Image  # Pillow: in the venv as a dependency of matplotlib

    page = Image.new("RGB", (width, max(total, height)), "white")
    for y in range(0, total, _BAND):
        clip = {"x": 0, "y": y, "width": width, "height": min(_BAND, total - y), "scale": 1}
        band = cdp.screenshot(session, captureBeyondViewport=True, clip=clip)
        page.paste(Image.open(io.BytesIO(band)).convert("RGB"), (0, y))
    page.save(full, optimize=True)
    return [top, full]


# True once the wasm app has started: the canvas shown and the "Loading…" text hidden.
_VIEWER_STARTED = (
    "(() => { const c = document.getElementById('the_canvas_id');"
    " const t = document.getElementById('center_text');"
    " return !!c && c.classList.contains('visible') && c.width > 0"
    " && (!t || !t.classList.contains('visible')); })()"
)


def shoot_viewer(args: argparse.Namespace, cdp: Cdp, children: Children, out: Path) -> Path:
    web_port, grpc_port = free_port(), free_port()
    while grpc_port == web_port:
        grpc_port = free_port()
    argv = [args.rerun, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port)]
    argv += ["--port", str(grpc_port), str(args.rrd.resolve())]
    proc, log = children.start("rerun", argv)
    wait_for_port(web_port, proc, log, "the Rerun web viewer server", timeout=30)
    wait_for_port(grpc_port, proc, log, "the Rerun gRPC server", timeout=30)

    source = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
    url = f"http://127.0.0.1:{web_port}/?url={source}&renderer={args.renderer}&persist=false"
    width, height = args.viewer_size
    session = cdp.new_page(width, height)
    cdp.call("Page.navigate", session, url=url)

    # Poll: first until the app has started, then until --stable successive frames are
    # identical (all data received and drawn: the plots rescale while series arrive), and at
    # least --settle seconds after the start. With software rendering and the wasm busy
    # ingesting data, one capture can take several seconds.
    path = out / "viewer.png"
    t0 = time.monotonic()
    deadline = t0 + args.timeout
    started_at: float | None = None
    frame: bytes | None = None
    same = 0  # successive identical frames so far
    while time.monotonic() < deadline:
        time.sleep(1.0)
        if proc.poll() is not None:
            raise RuntimeError(f"the Rerun server exited with status {proc.returncode}")
        cdp.drain()
        if started_at is None:
            if cdp.evaluate(session, _VIEWER_STARTED, timeout=10):
                started_at = time.monotonic()
                log_note(f"viewer started after {started_at - t0:.0f} s")
            continue
        previous, frame = frame, cdp.screenshot(session)
        same = same + 1 if frame == previous else 1
        if same >= args.stable and time.monotonic() - started_at >= args.settle:
            path.write_bytes(frame)
            log_note(f"viewer frame stable after {time.monotonic() - t0:.0f} s")
            return path
    if frame is None:  # never started: keep what the page shows, for diagnosis
        with contextlib.suppress(Exception):
            frame = cdp.screenshot(session)
    if frame is not None:
        path.write_bytes(frame)
    state = "kept changing" if started_at is not None else "did not start"
    msg = f"the viewer {state} within {args.timeout:g} s"
    if frame is not None:
        msg += f"; last frame saved to {path}"
    if cdp.console:
        msg += "\n  page console:\n" + "\n".join("    " + ln for ln in cdp.console[-10:])
    raise RuntimeError(msg)


# --------------------------------------------------------------------------------------------


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    return w, h


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    here = Path(sys.executable).parent
    default_rerun = here / "rerun" if (here / "rerun").exists() else shutil.which("rerun")
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--report", type=Path, help="folder with report.html (ballbot validate)")
    p.add_argument("--rrd", type=Path, help="Rerun recording to show in the web viewer")
    p.add_argument("--out", type=Path, default=Path("out/screenshots"), help="output folder")
    p.add_argument("--chromium", help="Chromium executable (default: chromium on the PATH)")
    p.add_argument("--rerun", default=default_rerun, help="Rerun CLI (default: next to python)")
    p.add_argument("--report-width", type=int, default=1300, help="CSS px (default 1300)")
    p.add_argument("--report-height", type=int, default=900, help="top view, CSS px")
    p.add_argument("--viewer-size", type=_size, default=(1600, 1000), help="default 1600x1000")
    p.add_argument("--renderer", choices=("webgl", "webgpu"), default="webgl")
    p.add_argument("--timeout", type=float, default=90.0, help="viewer wait, s (default 90)")
    p.add_argument("--settle", type=float, default=5.0, help="min. wait after start, s")
    p.add_argument("--stable", type=int, default=3, help="identical frames needed (default 3)")
    args = p.parse_args(argv)
    if args.report is None and args.rrd is None:
        p.error("give --report DIR, --rrd FILE or both")
    return args


class Terminated(BaseException):
    """Raised by the SIGTERM/SIGHUP handler, so that the clean-up runs as on Ctrl-C."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def usage_error(msg: str) -> int:
    print(f"screenshots: {msg}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    chromium = args.chromium or next(
        filter(None, map(shutil.which, ("chromium", "chromium-browser", "google-chrome"))), None
    )
    if not chromium or not shutil.which(chromium):
        return usage_error("Chromium not found (install it, or pass --chromium PATH)")
    if args.report is not None and not (args.report / "report.html").is_file():
        return usage_error(f"{args.report / 'report.html'} does not exist")
    if args.rrd is not None:
        if not args.rrd.is_file():
            return usage_error(f"{args.rrd} does not exist")
        if not args.rerun or not shutil.which(str(args.rerun)):
            return usage_error("the Rerun CLI was not found (pass --rerun PATH)")
    args.out.mkdir(parents=True, exist_ok=True)

    scratch = Path(tempfile.mkdtemp(prefix="ballbot-screenshots-"))
    # Rerun and Chromium keep their config, data and caches in the scratch folder, not in ~.
    env = os.environ | {
        "XDG_CONFIG_HOME": str(scratch / "config"),
        "XDG_DATA_HOME": str(scratch / "data"),
        "XDG_CACHE_HOME": str(scratch / "cache"),
    }
    children = Children(scratch, env)
    cdp: Cdp | None = None
    written: list[Path] = []
    status = 0

    # SIGTERM and SIGHUP end the run like Ctrl-C does, through the finally below.
    def _terminate(signum, _frame):
        raise Terminated(signum)

    handled = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    saved = {sig: signal.getsignal(sig) for sig in handled}
    signal.signal(signal.SIGTERM, _terminate)
    signal.signal(signal.SIGHUP, _terminate)
    try:
        cdp = start_chromium(chromium, children)
        if args.report is not None:
            written += shoot_report(
                cdp, args.report, args.out, args.report_width, args.report_height
            )
        if args.rrd is not None:
            written.append(shoot_viewer(args, cdp, children, args.out))
    except (RuntimeError, TimeoutError, ConnectionError, OSError) as exc:
        print(f"screenshots: {exc}", file=sys.stderr)
        status = 1
    except KeyboardInterrupt:
        print("screenshots: interrupted", file=sys.stderr)
        status = 128 + signal.SIGINT
    except Terminated as exc:
        print(f"screenshots: {signal.Signals(exc.signum).name}, stopping", file=sys.stderr)
        status = 128 + exc.signum
    finally:
        for sig in handled:
            signal.signal(sig, signal.SIG_IGN)  # let the clean-up finish
        if cdp is not None:
            cdp.close()
        children.kill_all()
        shutil.rmtree(scratch, ignore_errors=True)
        for sig, handler in saved.items():
            signal.signal(sig, handler)
    for path in written:
        print(path)
    return status


if __name__ == "__main__":
    sys.exit(main())
