"""Rerun recordings read back with rerun.chunk.RrdReader (docs/design.md §7): entities, row counts,
exact round trips (xyzw), blueprint; strict mode on and every warning an error. Live streaming
is checked against an in-process gRPC server on 127.0.0.1; no viewer is ever spawned."""

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import warnings
from collections import defaultdict

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from ballbot.mjcf import MuJoCoSimulator
from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.controllers import Gains, make_controller
from ballbot.model.references import CircleReference
from ballbot.model.simulation import simulate
from ballbot.viz import PLOTS, TIMELINE, log_trajectory, save_rrd, wxyz_to_xyzw
from ballbot.viz.log import series_labels
from ballbot.viz.stream import free_port, rerun_cli

TEMPORAL = (
    "world/ball",
    "world/body",
    "world/body/torque",
    "world/contact_force",
    "world/reference",
    "world/path",
    *(f"plots/{k}" for k in PLOTS),
)
STATIC = (
    "world",
    "world/ground",
    "world/ball/shape_0",
    "world/ball/markers",
    "world/body/axes",
    "world/body/shape_0",
    "metadata",
)


@pytest.fixture(autouse=True)
def strict_and_quiet(monkeypatch, tmp_path):
    rr.set_strict_mode(True)
    for var in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME"):  # CLI analytics stay here
        monkeypatch.setenv(var, str(tmp_path / var.lower()))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


@pytest.fixture(scope="module")
def runs():
    p = BallbotParams.thesis()
    ref = CircleReference(np.radians(10), 2.0, 1.0)
    c = make_controller("id3d", SpatialModel(p, "imd"), Gains(1000, 200))
    sa = simulate(SpatialModel(p, "imd"), c, ref, 3.0)
    mj = MuJoCoSimulator(
        p, "imd", make_controller("id3d", SpatialModel(p, "imd"), Gains(1000, 200)), ref
    ).run(3.0)
    return sa, mj


def read(path, application_id=None):
    reader = RrdReader(path)
    store = None
    if application_id is not None:
        store = next(s for s in reader.recordings() if s.application_id == application_id)
    chunks = defaultdict(list)
    for chunk in reader.stream(store=store):
        chunks[chunk.entity_path].append(chunk)
    return reader, chunks


def temporal_rows(chunks, entity):
    return sum(c.num_rows for c in chunks.get(entity, []) if not c.is_static)


def column(chunks, entity, name):
    batches = [c.to_record_batch() for c in chunks[entity] if not c.is_static]
    table = pa.Table.from_batches(batches).sort_by(TIMELINE)
    col = table.column(name).combine_chunks().flatten()
    if pa.types.is_fixed_size_list(col.type):
        return np.asarray(col.flatten()).reshape(-1, col.type.list_size), table
    return np.asarray(col), table


def test_saved_file_has_the_scene_plots_and_blueprint(tmp_path, runs):
    sa, _ = runs
    path = save_rrd(sa, tmp_path / "run.rrd")
    assert not list(tmp_path.glob(".*tmp"))
    reader, chunks = read(path)
    assert len(reader.recordings()) == 1
    n = len(sa)
    for entity in TEMPORAL:
        assert temporal_rows(chunks, f"/ballbot/{entity}") == n, entity
    for entity in STATIC:
        assert chunks[f"/ballbot/{entity}"] and all(
            c.is_static for c in chunks[f"/ballbot/{entity}"]
        )
    # exact round trips: float32 of the input, quaternions in Rerun's xyzw order
    q, table = column(chunks, "/ballbot/world/body", "Transform3D:quaternion")
    x, _ = column(chunks, "/ballbot/world/ball", "Transform3D:translation")
    assert np.array_equal(q, wxyz_to_xyzw(sa.q_b).astype(np.float32))
    assert np.array_equal(x, sa.p_r.astype(np.float32))
    assert np.array_equal(q[:, 3], sa.q_b[:, 0].astype(np.float32))  # w last
    ns = np.asarray(table.column(TIMELINE).combine_chunks().cast(pa.int64()))
    assert np.array_equal(ns, np.round(sa.times * 1e9).astype(np.int64))
    # the plots carry the trajectory's numbers (attitude in degrees)
    att, _ = column(chunks, "/ballbot/plots/attitude", "Scalars:scalars")
    assert np.allclose(att.reshape(n, 4)[:, :2], np.degrees(sa.attitude))
    # blueprint: a viewport with a 3D view and time-series views
    (bp,) = reader.blueprints()
    assert bp.application_id == reader.recordings()[0].application_id
    bp_entities = {c.entity_path for c in reader.stream(store=bp)}
    assert "/viewport" in bp_entities
    views = {e.split("/")[2] for e in bp_entities if e.startswith("/view/")}
    assert len(views) == 1 + len(PLOTS) + 1  # the 3D scene, the plots, the run's metadata


def test_comparison_file_overlays_both_engines(tmp_path, runs):
    sa, mj = runs
    path = save_rrd({"standalone": sa, "mujoco": mj}, tmp_path / "cmp.rrd", ghost="standalone")
    _, chunks = read(path)
    for prefix, traj in (("standalone", sa), ("mujoco", mj)):
        for entity in TEMPORAL:
            plot = PLOTS.get(entity.removeprefix("plots/"))
            # MuJoCo has no quaternion-norm residual
            has = plot is None or series_labels(plot[1], traj.residual_names)
            assert temporal_rows(chunks, f"/{prefix}/{entity}") == (len(traj) if has else 0)
    # one colour per engine: the standalone run's series in its blue, MuJoCo's in its red
    for prefix, rgb in (("mujoco", (214, 39, 40)),):
        (static,) = [c for c in chunks[f"/{prefix}/plots/yaw"] if c.is_static]
        batch = static.to_record_batch()
        name = next(n for n in batch.schema.names if n.endswith(":colors"))
        packed = int(np.asarray(batch.column(name).flatten())[0])
        assert (packed >> 24, (packed >> 16) & 255, (packed >> 8) & 255) == rgb
    # the ghost is translucent, the other opaque
    for prefix, opaque in (("standalone", False), ("mujoco", True)):
        batch = next(c for c in chunks[f"/{prefix}/world/body/shape_0"]).to_record_batch()
        name = next(n for n in batch.schema.names if n.endswith(":colors"))
        rgba = int(np.asarray(batch.column(name).flatten())[0])
        assert ((rgba & 0xFF) == 255) == opaque
    # MuJoCo runs draw the model's own visual geoms (3 on the robot, 1 on the ball)
    assert {e for e in chunks if e.startswith("/mujoco/world/body/shape_")} == {
        f"/mujoco/world/body/shape_{i}" for i in range(3)
    }
    with pytest.raises(ValueError, match="ghost 'x'"):
        save_rrd({"a": sa}, tmp_path / "bad.rrd", ghost="x")


def test_exported_geometry_is_drawn_as_built(tmp_path):
    """A MuJoCo run of other parameters is drawn with that model's geoms (ball radius)."""
    p = BallbotParams(r=0.2, l=0.8)
    c = make_controller("pd", SpatialModel(p, "ball_yaw"), Gains(1000, 50))
    traj = MuJoCoSimulator(p, "ball_yaw", c, CircleReference(0.0, 2.0, 0.0)).run(0.2)
    _, chunks = read(save_rrd(traj, tmp_path / "big.rrd"))
    batch = chunks["/ballbot/world/ball/shape_0"][0].to_record_batch()
    half = np.asarray(batch.column("Ellipsoids3D:half_sizes").flatten().flatten())
    assert np.allclose(half, 0.2)


def test_log_into_a_users_stream_under_a_prefix(tmp_path, runs):
    sa, _ = runs
    rec = rr.RecordingStream("someone_elses_app")
    rec.save(str(tmp_path / "mine.rrd"))
    with rec:
        log_trajectory(sa, rec, prefix="robots/ballbot_1")
    _, chunks = read(tmp_path / "mine.rrd")
    assert temporal_rows(chunks, "/robots/ballbot_1/world/body") == len(sa)


def test_cli_rrd_and_live_stream_to_an_in_process_server(tmp_path):
    """``ballbot simulate --connect URL`` against an in-process gRPC server bound to
    127.0.0.1; a headless client (the bundled CLI with ``--save``, no viewer) records what the
    server relays. The run arrives in one part per simulated second: streamed while it ran."""
    from ballbot.cli.app import main

    port = free_port()
    host = rr.RecordingStream("test_server")
    sink = rr.GrpcServerSink(bind_ip="127.0.0.1", port=port)
    host.set_sinks(sink)
    assert sink.uri == f"rerun+http://127.0.0.1:{port}/proxy"
    received = tmp_path / "received.rrd"
    client = subprocess.Popen(
        [*rerun_cli(), "--connect", sink.uri, "--save", str(received)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=dict(os.environ),
    )
    try:
        code = main(
            [
                "simulate",
                "--variant",
                "ball_yaw",
                "--controller",
                "pd",
                "--t-setup",
                "1",
                "--settle",
                "1",
                "--period",
                "2",
                "--duration",
                "4",
                "--quiet",
                "--out",
                str(tmp_path / "run"),
                "--rrd",
                str(tmp_path / "run.rrd"),
                "--connect",
                sink.uri,
            ]
        )
        assert code == 0
        deadline, last, stable = time.monotonic() + 30, -1, 0
        while time.monotonic() < deadline and stable < 10:
            time.sleep(0.1)
            size = received.stat().st_size if received.exists() else 0
            stable = stable + 1 if size == last and size > 0 else 0
            last = size
    finally:
        client.send_signal(signal.SIGINT)
        try:
            client.wait(timeout=10)
        except subprocess.TimeoutExpired:
            client.kill()
            client.wait()
        host.disconnect()
    with pytest.warns(rr.error_utils.RerunWarning, match="no footer"):  # a stream has none
        reader, chunks = read(received, application_id="ballbot_workbench")
    live = [c for c in chunks["/standalone/world/body"] if not c.is_static]
    assert sum(c.num_rows for c in live) == 401
    assert len(live) >= 4  # one part per simulated second
    # the --rrd file of the same run is complete and has its blueprint
    reader, chunks = read(tmp_path / "run.rrd")
    assert temporal_rows(chunks, "/standalone/world/body") == 401
    assert reader.blueprints()


def test_view_and_rrd_commands_reject_bad_files(tmp_path, capsys):
    from ballbot.cli.app import main

    (tmp_path / "x.rrd").write_text("not a recording")
    for argv, message in (
        (["view", str(tmp_path / "missing.rrd")], "no such file"),
        (["view", str(tmp_path / "x.rrd")], "not a Rerun recording"),
        (
            ["rrd", str(tmp_path / "x.rrd"), "--out", str(tmp_path / "o.rrd")],
            "not a ballbot trajectory",
        ),
    ):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "o.rrd").exists()


def test_yaw_is_logged_continuous_across_the_live_parts(tmp_path):
    """A yawing IMD run on MuJoCo arrives in one part per simulated second, each part's ψ
    unwrapped on its own; the recording holds one continuous (unwrapped) ψ, the one in
    trajectory.npz, with no 2π jump at the part boundaries."""
    from ballbot.cli.app import main
    from ballbot.model.trajectory import Trajectory

    out, rrd = tmp_path / "run", tmp_path / "run.rrd"
    args = ["simulate", "--engine", "mujoco", "--variant", "imd", "--t-setup", "2"]
    args += ["--settle", "2", "--period", "2", "--duration", "12", "--out", str(out)]
    assert main([*args, "--rrd", str(rrd)]) == 0
    traj = Trajectory.load(out / "trajectory.npz")
    assert traj.yaw.min() < -4 * np.pi  # it turns more than twice: parts start beyond ±π
    _, chunks = read(rrd)
    yaw, _ = column(chunks, "/mujoco/plots/yaw", "Scalars:scalars")
    assert len(yaw) == len(traj)
    assert np.max(np.abs(np.diff(yaw))) < 0.1  # continuous: no jump between samples
    assert np.allclose(yaw, traj.yaw, atol=1e-5)  # float32 of the same unwrapped angle
    # written to a file only: the 1 s parts are gathered into chunks of 1000 samples (2 here)
    assert sum(not c.is_static for c in chunks["/mujoco/plots/yaw"]) == 2


class _StuckRecording:
    """Stands in for a RecordingStream whose viewer accepted the connection and never reads."""

    def __init__(self):
        self.release = threading.Event()

    def flush(self, timeout_sec):
        time.sleep(timeout_sec)
        raise RuntimeError("Flush timed out - not all log messages were sent")

    def disconnect(self):
        self.release.wait()


def test_a_stuck_viewer_is_given_up_on_in_slices(monkeypatch):
    """The end of a live run waits for the viewer in short slices (signals are answered
    between them) and gives up after a deadline instead of waiting without end."""
    from ballbot.viz import stream

    monkeypatch.setattr(stream, "_ABANDONED", [])
    rec = _StuckRecording()
    start = time.monotonic()
    reason, timed_out = stream._flush(rec, deadline_s=0.6)
    assert "Flush timed out" in reason and timed_out and 0.6 <= time.monotonic() - start < 2.0
    assert not stream.abandoned()
    start = time.monotonic()
    stream._disconnect(rec, deadline_s=0.6)
    assert 0.6 <= time.monotonic() - start < 2.0
    assert stream.abandoned()  # the console script then skips rerun's exit hook
    rec.release.set()


def test_view_without_a_display_says_how_to_serve_instead(tmp_path, capsys, monkeypatch):
    """No display (a server, CI): ``view`` stops before starting a viewer, exit 2, and names
    the browser route, bound to this machine only."""
    from ballbot.cli.app import main

    out = tmp_path / "run"
    assert main(["simulate", "--duration", "1", "--quiet", "--out", str(out),
                 "--rrd", str(tmp_path / "run.rrd")]) == 0  # fmt: skip
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(SystemExit) as info:
        main(["view", str(tmp_path / "run.rrd")])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "no display" in err and "--serve-web --bind 127.0.0.1" in err
    # a DISPLAY nothing answers at (the campaign's DISPLAY=:99): the viewer exited 1 with a
    # winit line only; now the same refusal, before any viewer starts
    monkeypatch.setenv("DISPLAY", f":{_unused_display()}")
    with pytest.raises(SystemExit) as info:
        main(["view", str(tmp_path / "run.rrd")])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "no display answers at DISPLAY=" in err


def _unused_display() -> int:
    return next(n for n in range(4000, 5000) if not os.path.exists(f"/tmp/.X11-unix/X{n}"))


def test_spawn_without_a_display_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    """``--spawn`` with no display took ~25 s (rr.spawn waiting for a viewer that could not
    start), printed the viewer's noise and exited 0 with nothing shown."""
    from ballbot.cli.app import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--duration", "0.5", "--quiet", "--out", str(out), "--spawn"])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "--spawn: no display" in err and "--serve" in err
    assert not out.exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="probes are Linux only")
def test_a_display_that_answers_is_found(tmp_path, monkeypatch, capsys):
    """The probe's other side: a listening X11 socket (abstract, as Xorg and Xvfb make them) or
    a Wayland socket in XDG_RUNTIME_DIR counts as a display; a bare number does not."""
    import socket

    from ballbot.viz.stream import no_display

    number = _unused_display()
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("DISPLAY", f":{number}")
    assert no_display() == f"no display answers at DISPLAY=':{number}'"
    with socket.socket(socket.AF_UNIX) as x11:
        x11.bind(f"\0/tmp/.X11-unix/X{number}")
        x11.listen()
        assert no_display() is None
        monkeypatch.setenv("DISPLAY", f"unix:{number}.0")
        assert no_display() is None
        # a viewer that then fails anyway (here: a stand-in that exits 1) is named, one line
        from ballbot.cli.app import main

        rrd = tmp_path / "run.rrd"
        assert main(["simulate", "--duration", "0.5", "--quiet", "--out", str(tmp_path / "r"),
                     "--rrd", str(rrd)]) == 0  # fmt: skip
        monkeypatch.setenv("RERUN_CLI_PATH", shutil.which("false"))
        assert main(["view", str(rrd)]) == 1
        assert "ballbot: error: the Rerun viewer exited with status 1" in capsys.readouterr().err
    monkeypatch.delenv("DISPLAY")
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    monkeypatch.setenv("WAYLAND_DISPLAY", "wayland-test")
    assert no_display() is not None
    with socket.socket(socket.AF_UNIX) as wayland:
        wayland.bind(str(tmp_path / "wayland-test"))
        wayland.listen()
        assert no_display() is None


def test_connect_to_a_server_that_is_not_rerun_is_refused_before_the_run(tmp_path, capsys):
    """``--connect`` to an address where something else listens (here a plain HTTP server; in
    the campaign, a proxy answering a private address no machine had) passed the TCP check,
    ran, and exited 0 with the data gone nowhere. Now the recording's first messages are pushed
    before the run: status 2 naming the address, nothing written, no temporary left."""
    import http.server
    import threading

    from ballbot.cli.app import main

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    url = f"rerun+http://127.0.0.1:{server.server_address[1]}/proxy"
    try:
        code = main(["simulate", "--duration", "1", "--quiet", "--out", str(tmp_path / "run"),
                     "--rrd", str(tmp_path / "run.rrd"), "--connect", url])  # fmt: skip
    finally:
        server.shutdown()
        server.server_close()
    err = capsys.readouterr().err
    assert code == 2 and f"--connect {url}: the server there did not take a Rerun stream" in err
    assert not (tmp_path / "run").exists() and not (tmp_path / "run.rrd").exists()
    assert [p for p in os.listdir(tmp_path) if p.startswith(".")] == []  # no stage, no temporary
