"""Named, reproducible closed-loop scenarios, run on local processes or a Dask cluster, cached.

A :class:`Scenario` is plain data (engine, variant, controller and gains, reference, duration,
parameters). :func:`run_scenario` simulates it and returns a JSON-able result: status and reason,
the steady-state figures, and light time series for plots. :func:`run_all` runs many on all
cores (or on an existing Dask cluster), shows progress, records a failing run with its reason and
carries on, and caches every result under its scenario's hash, so an interrupted sweep resumes
where it stopped. :func:`iter_results` yields the results as they complete, for sweeps that
stream them to disk.

The cache is checked before it is trusted (:func:`read_cached`): an entry is used only if it is
a regular file of at most ``MAX_CACHE_BYTES`` (read without following a link and without
blocking: a fifo or device in its place is passed over), holds a JSON object whose digest
matches its contents, and names this very scenario (its stored key and scenario fields); a kept
trajectory must match the digest recorded with it. Anything else is a cache miss, recomputed,
with a one-line warning. The digest catches damage (a bit flip, a truncated or copied entry),
not a deliberate edit that also recomputes it: the cache is this tool's working data, not a
signed record.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import signal
import socket
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Generator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ballbot.model import BallbotParams, SpatialModel
from ballbot.model.analysis import steady_metrics_for
from ballbot.model.controllers import Gains, make_controller
from ballbot.model.drive import from_table
from ballbot.model.fileio import DamagedFile, NotAFileError, atomic_target, read_regular
from ballbot.model.lifeline import (
    STOP_SIGNALS,
    deaf_to_ctrl_c,
    exit_with_parent,
    start_quiet_resource_tracker,
)
from ballbot.model.references import make_reference
from ballbot.model.simulation import SimulationOptions, StandaloneSimulator, starting_state
from ballbot.model.trajectory import Trajectory

from .progress import ProgressBar

# 2: MuJoCo results depend on the MJCF files and MuJoCo; 3: steadiness, tilt series;
# 4: the LQR, torque limits, initial tilts and pushes; peak torque and final tilt in the result;
# 5: entries carry a digest of their contents (and of a kept trajectory's bytes)
CACHE_VERSION = 5
#: of the drive runs' keys only (the ideal runs' keys are unchanged): 2, the standalone model's
#: motors saturate at their limit as the drive-level twin's do
DRIVE_VERSION = 2
MAX_CACHE_BYTES = 16 * 2**20  # a result is ~50 kB (series at 10 Hz)
MAX_NPZ_BYTES = 512 * 2**20  # a kept 60 s trajectory at 100 Hz is ~2 MB
SERIES_RATE = 10.0  # Hz of the time series kept in a result (plots)


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run. Angles in degrees, times in seconds, gains as the controller's."""

    name: str
    engine: str = "standalone"
    variant: str = "ball_yaw"
    controller: str = "id3d"
    kp: float = 1000.0
    kd: float = 200.0
    kp_yaw: float = 100.0
    kd_yaw: float = 50.0
    feedforward: bool = False
    tilt_rate: str = "world"
    reference: str = "circle"
    amplitude_deg: float = 10.0
    period: float = 5.0
    t_setup: float = 10.0
    duration: float = 60.0
    settle: float = 10.0
    params: dict = field(default_factory=dict)  # overrides of BallbotParams.thesis()
    #: overrides for the MJCF twin only, on top of ``params`` (a deliberately wrong twin)
    twin_params: dict = field(default_factory=dict)
    sample_rate: float = 100.0
    mujoco_integrator: str | None = None
    mujoco_imd: str | None = None  # None: the file's (ballbot.mjcf.builder.FILE_IMD)
    mujoco_timestep: float | None = None
    mujoco_form: str = "tree"
    mujoco_option_set: str = "scene"  # "defaults": MuJoCo's options instead of the scene file's
    keep_trajectory: bool = False  # store the .npz beside the cached result
    #: lqr's Q and R weights by name, in place of Bryson's (model/controllers.py)
    lqr_q: dict = field(default_factory=dict)
    lqr_r: dict = field(default_factory=dict)
    torque_limit: float = 0.0  # N m per component of τ_b; 0: none
    initial_tilt_deg: float = 0.0  # start tilted about world x (simulation.initial_state)
    push_ns: float = 0.0  # start with this horizontal impulse (N s) along x at the body's COM
    #: the drive between body and ball, as a parameter set's ``[drive]`` table (model/drive.py;
    #: {}: the thesis's ideal torques): the standalone model gains its inertia, MuJoCo runs the
    #: drive-level twin (mjcf/drive.py)
    drive: dict = field(default_factory=dict)
    #: "ripple": a drive-level twin's run also measures its roller transitions over one period
    #: from the steady window's start, t_setup + settle (validation/ripple.py), into the
    #: result's "probe"
    probe: str = ""

    def key(self) -> str:
        """Hash of everything that determines the result (the name excluded): the record,
        so the runs without a probe keep their keys too."""
        d = self.record()
        d.pop("name")
        d.pop("keep_trajectory")
        if not d["drive"]:  # the ideal runs keep the keys they had before drives existed
            d.pop("drive")
        else:  # 2: the standalone model's motors saturate too (Drive.saturate)
            d["drive_version"] = DRIVE_VERSION
        if self.engine != "standalone":  # an edited XML file or another MuJoCo gives others
            d["twin"] = _twin_digest()
        blob = json.dumps({"v": CACHE_VERSION, **d}, sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def record(self) -> dict:
        """The scenario as its cache entry records it: every field, an empty probe left out
        (the entries written before probes existed stay valid)."""
        d = asdict(self)
        if not d["probe"]:
            d.pop("probe")
        return d

    def with_(self, **kw) -> Scenario:
        return replace(self, **kw)

    def for_twin(self, twin_params: dict | None) -> Scenario:
        """This scenario with ``twin_params`` overriding the MJCF twin's parameters on MuJoCo
        (a deliberately wrong twin); a standalone run keeps the robot's."""
        if not twin_params or self.engine == "standalone":
            return self
        return self.with_(twin_params=dict(twin_params))

    @property
    def ballbot_params(self) -> BallbotParams:
        return BallbotParams.thesis().with_overrides(self.params)


@functools.cache
def _twin_digest() -> str:
    """Hash of the shipped MJCF files and the MuJoCo version."""
    import mujoco

    from ballbot.mjcf import xml_path

    h = hashlib.sha256(mujoco.__version__.encode())
    for path in sorted(xml_path().parent.glob("*.xml")):
        h.update(path.name.encode() + path.read_bytes())
    return h.hexdigest()[:16]


def make_simulator(s: Scenario):
    params = s.ballbot_params
    drive = from_table(s.drive, s.name) if s.drive else None
    model = SpatialModel(params, s.variant, drive=drive)
    gains = Gains(s.kp, s.kd, s.kp_yaw, s.kd_yaw)
    controller = make_controller(
        s.controller,
        model,
        gains,
        s.feedforward,
        tilt_rate=s.tilt_rate,
        lqr_q=s.lqr_q,
        lqr_r=s.lqr_r,
        keep_station=s.reference == "upright",
        torque_limit=s.torque_limit or None,
    )
    reference = make_reference(s.reference, math.radians(s.amplitude_deg), s.period, s.t_setup)
    if s.engine == "standalone":
        return StandaloneSimulator(
            model, controller, reference, SimulationOptions(sample_rate=s.sample_rate)
        )
    if s.engine in ("mujoco", "mjx"):
        from ballbot.mjcf import MuJoCoOptions, MuJoCoSimulator

        if s.twin_params:
            params = params.with_overrides(s.twin_params)

        twin_options = MuJoCoOptions(
            timestep=s.mujoco_timestep,
            integrator=s.mujoco_integrator,
            imd=s.mujoco_imd,
            form=s.mujoco_form,
            option_set=s.mujoco_option_set,
            sample_rate=s.sample_rate,
        )
        if s.engine == "mjx":
            if drive is not None:
                raise ValueError(f"{s.name}: MJX has no drive-level twin")
            from ballbot.mjcf.mjx import MJXSimulator

            return MJXSimulator(params, s.variant, controller, reference, twin_options)
        if s.probe:
            if s.probe != "ripple" or drive is None:
                raise ValueError(f"{s.name}: probe {s.probe!r} is for a drive-level twin "
                                 "('ripple')")  # fmt: skip
            from .ripple import Probe

            start = s.t_setup + s.settle  # the steady window's start: ripple.SETTLE_S's rule
            return Probe(params, s.variant, controller, reference, twin_options, drive=drive,
                         t0=start, t1=start + s.period)  # fmt: skip
        return MuJoCoSimulator(params, s.variant, controller, reference, twin_options,
                               drive=drive)  # fmt: skip
    raise ValueError(f"unknown engine {s.engine!r}")


def initial_state_of(s: Scenario):
    """The scenario's start (thesis state), or None for upright rest at the origin."""
    model = SpatialModel(s.ballbot_params, s.variant)
    return starting_state(model, s.initial_tilt_deg, s.push_ns)


def summarize(s: Scenario, traj: Trajectory) -> dict:
    """Result of a run: status, steady figures (None if it ended early), series for plots."""
    out: dict = {
        "status": traj.status,
        "reason": traj.metadata.get("reason", ""),
        "t_end": float(traj.times[-1]) if len(traj) else 0.0,
        "wall_time_s": traj.metadata.get("wall_time_s"),
        "implementation": traj.metadata.get("implementation"),
    }
    if traj.ok:
        try:
            out["steady"] = steady_metrics_for(
                traj, s.reference, s.period, s.t_setup, s.settle
            ).as_dict()
        except ValueError as exc:
            out["steady"], out["steady_note"] = None, str(exc)
    else:
        out["steady"] = None
    step = max(1, round(s.sample_rate / SERIES_RATE))
    err = np.degrees(np.linalg.norm(traj.attitude_error, axis=1))
    out["series"] = {
        "t": traj.times[::step].round(6).tolist(),
        "err_deg": err[::step].round(8).tolist(),
        "x": traj.p_r[::step, 0].round(6).tolist(),
        "y": traj.p_r[::step, 1].round(6).tolist(),
        "yaw_rate": traj.yaw_rate[::step].round(8).tolist(),
        # the tilt (docs/design.md §4, rad): compared across engines over the first seconds when a run
        # is not steady (validation/pairs.py)
        "theta_x": traj.attitude[::step, 0].round(9).tolist(),
        "theta_y": traj.attitude[::step, 1].round(9).tolist(),
    }
    out["max_speed_mps"] = float(np.linalg.norm(traj.v_r[:, :2], axis=1).max())
    # the largest motor torque (any component of τ_b) and the tilt where the run ended
    out["peak_torque_nm"] = float(np.nanmax(np.abs(traj.tau_b))) if len(traj) else None
    out["final_tilt_deg"] = (
        float(np.degrees(np.linalg.norm(traj.attitude[-1]))) if len(traj) else None
    )
    out["residuals_max"] = {n: float(np.nanmax(traj.residual(n))) for n in traj.residual_names}
    return out


def run_scenario(s: Scenario, cache_dir: Path | None = None) -> dict:
    """Run one scenario (or return its cached result). Never raises for a failing run."""
    cached = read_cached(s, cache_dir)
    if cached is not None:
        return cached
    t0 = time.perf_counter()
    try:
        sim = make_simulator(s)
        traj = sim.run(s.duration, initial_state_of(s))
        result = summarize(s, traj)
        if s.probe:
            from .ripple import measured

            result["probe"] = measured(sim, traj.status, traj.metadata.get("reason", ""))
    except Exception as exc:  # a broken scenario is a recorded failure, not a crash of the sweep
        traj = None
        result = {
            "status": "error",
            "reason": f"{type(exc).__name__}: {exc}",
            "steady": None,
            "traceback": traceback.format_exc(limit=5),
        }
    result["scenario"] = s.record()
    result["key"] = s.key()
    result["wall_time_s"] = time.perf_counter() - t0
    if cache_dir is not None:
        npz = None
        if traj is not None and s.keep_trajectory:
            with tempfile.TemporaryDirectory(prefix="ballbot-") as tmp:
                traj.save(Path(tmp) / "t.npz")
                npz = (Path(tmp) / "t.npz").read_bytes()
        _store(s, cache_dir, result, npz)
    return result


def load_trajectory(s: Scenario, cache_dir: Path) -> Trajectory:
    return Trajectory.load(cache_dir / f"{s.key()}.npz")


# -- execution: local processes or a Dask cluster ----------------------------------------------
#
# Workers only compute: each runs the unchanged ``run_scenario`` without a cache and hands the
# result back; the client (this process) reads and writes the cache. Workers therefore need not
# share the client's file system. A ``keep_trajectory`` scenario runs on the worker with a
# temporary cache folder of its own, and the bytes of its .npz travel back with the result; the
# client stores them beside the JSON. At most ``window`` runs are in flight (about twice the
# number of worker slots), and each is dropped as soon as it is stored, so the client's memory
# does not grow with the sweep.

DASK_EXTRA = "ballbot-workbench[dask]"
SCHEDULER_SCHEMES = ("tcp", "tls")
CONNECT_TIMEOUT_S = 10.0


class SchedulerError(Exception):
    """A scheduler address that is malformed or unreachable, or Dask not installed."""


def _compute(s: Scenario) -> tuple[str, dict, bytes | None]:
    """What a worker runs: the scenario, its result and (if kept) its trajectory's bytes."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if not s.keep_trajectory:
        return s.name, run_scenario(s, None), None
    with tempfile.TemporaryDirectory(prefix="ballbot-") as tmp:
        result = run_scenario(s, Path(tmp))
        npz = Path(tmp) / f"{s.key()}.npz"
        return s.name, result, npz.read_bytes() if npz.exists() else None


def _digest(entry: dict) -> str:
    body = {k: v for k, v in entry.items() if k != "digest"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def read_cached(s: Scenario, cache_dir: Path | None, warn: bool = True) -> dict | None:
    """The cached result of ``s``, or None: missing (its kept trajectory too), or damaged, which
    ``warn`` reports on stderr (module docstring)."""
    if cache_dir is None:
        return None
    path = Path(cache_dir) / f"{s.key()}.json"
    try:
        data = read_regular(path, MAX_CACHE_BYTES)
        if data is None:
            return None
        try:
            entry = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise DamagedFile("is not JSON") from None
        if not isinstance(entry, dict):
            raise DamagedFile("is not a JSON object")
        if entry.get("digest") != _digest(entry):
            raise DamagedFile("does not match its digest")
        if entry.get("key") != s.key() or entry.get("scenario") != _plain(s.record()):
            raise DamagedFile("is another scenario's")
        if s.keep_trajectory:
            npz = read_regular(path.with_suffix(".npz"), MAX_NPZ_BYTES)
            if npz is None:
                return None
            if hashlib.sha256(npz).hexdigest() != entry.get("npz_sha256"):
                raise DamagedFile("has a trajectory that does not match its digest")
    except (DamagedFile, OSError) as exc:
        if warn:
            why = exc if isinstance(exc, DamagedFile) else f"cannot be read ({exc.strerror or exc})"
            print(f"ballbot: warning: cache entry {path} {why}; recomputing it", file=sys.stderr)
        return None
    entry.pop("digest")
    entry.pop("npz_sha256", None)
    return entry


def _plain(obj):
    """``obj`` as JSON gives it back (tuples as lists)."""
    return json.loads(json.dumps(obj))


def _store(s: Scenario, cache_dir: Path, result: dict, npz: bytes | None) -> None:
    """Cache a result with its digest, the .npz first: the JSON's presence marks a complete
    entry. A place taken by something that is not a regular file (a fifo, a folder) is left
    alone: the result is not cached (said on stderr)."""
    entry = _plain(result)
    if npz is not None:
        entry["npz_sha256"] = hashlib.sha256(npz).hexdigest()
    entry["digest"] = _digest(entry)
    try:
        Path(cache_dir).mkdir(parents=True, exist_ok=True)
        if npz is not None:
            with atomic_target(Path(cache_dir) / f"{s.key()}.npz", tidy=False) as tmp:
                tmp.write_bytes(npz)
        with atomic_target(Path(cache_dir) / f"{s.key()}.json", tidy=False) as tmp:
            tmp.write_text(json.dumps(entry))
    except NotAFileError as exc:
        print(f"ballbot: warning: not caching {s.name}: {exc}", file=sys.stderr)


def _not_run(s: Scenario, exc: BaseException) -> dict:
    """Result of a run whose worker failed (not the scenario): recorded, never cached."""
    return {
        "status": "error",
        "reason": f"worker failed: {type(exc).__name__}: {exc}",
        "steady": None,
        "scenario": s.record(),
        "key": s.key(),
        "worker_error": True,
    }


def parse_scheduler(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of ``tcp://HOST:PORT`` (or ``tls://``; bare ``HOST:PORT`` is tcp)."""
    text = address.strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme not in SCHEDULER_SCHEMES:
        raise SchedulerError(
            f"--scheduler {address!r}: unsupported scheme {scheme!r} "
            f"(give {' or '.join(s + '://HOST:PORT' for s in SCHEDULER_SCHEMES)})"
        )
    host, colon, port = rest.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not colon or not host or "/" in host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SchedulerError(
            f"--scheduler {address!r} is not an address of the form tcp://HOST:PORT "
            "(e.g. tcp://127.0.0.1:8786)"
        )
    return scheme, host, int(port)


class _Pool:
    """Run scenarios with at most ``window`` in flight; subclasses say how to submit and wait."""

    backend = "?"

    def __init__(self) -> None:
        self.window = 1
        self.max_in_flight = 0
        self.stats = {"cached": 0, "computed": 0}

    def describe(self) -> dict:
        raise NotImplementedError

    def run(self, todo: list[Scenario]) -> Generator[tuple[Scenario, dict, bytes | None], None, None]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _windowed(self, todo, submit, wait_first, take, cancel=True):
        """Submit up to ``window`` runs, yield each as it completes, top the window up; on the
        way out the runs still pending are cancelled (unless ``cancel`` is false: the caller
        stops them itself)."""
        pending: dict = {}
        queue = iter(todo)
        try:
            while True:
                for s in itertools.islice(queue, max(0, self.window - len(pending))):
                    pending[submit(s)] = s
                self.max_in_flight = max(self.max_in_flight, len(pending))
                if not pending:
                    return
                for fut in wait_first(list(pending)):
                    s = pending.pop(fut)
                    try:
                        _, result, npz = take(fut)
                    except Exception as exc:  # the worker, not the scenario, failed
                        result, npz = _not_run(s, exc), None
                    del fut
                    yield s, result, npz
        finally:
            for fut in pending if cancel else ():
                fut.cancel()


def _worker_init() -> None:
    """A pool worker leaves Ctrl-C to the main process, which stops it (no traceback from it),
    writes no MUJOCO_LOG.TXT, like the command line, and ends as soon as the main process is
    gone, SIGKILL included (model/lifeline.py; the forkserver and the resource tracker then
    end too).

    Workers never render, so MuJoCo loads no OpenGL backend in them unless the user chose one:
    the default (glfw) runs a version probe in a child at ``import mujoco``, which prints a
    BrokenPipeError traceback when the worker is stopped before it reads the answer (Ctrl-C
    while the workers start: one traceback per worker). The watch starts after that import
    all the same, for a user's MUJOCO_GL=glfw."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("MUJOCO_GL", "disable")
    from ballbot.mjcf.plant import no_mujoco_log_file  # after MUJOCO_GL is set

    no_mujoco_log_file()
    exit_with_parent()


#: the signals held while a worker starts (see _submit)
HELD_SIGNALS = (signal.SIGINT, *STOP_SIGNALS)
#: how long a stopped worker is waited for (SIGTERM ends it at once; this is slack for a busy
#: machine, and SIGKILL follows)
STOP_WAIT_S = 2.0


def _submit(pool: ProcessPoolExecutor, s: Scenario):
    """``pool.submit(_compute, s)`` with the stop signals held until it returns: a submit may
    start a worker, and a worker whose start is cut short is one the pool has no handle on
    (the forkserver has forked it, its pid is not read yet), so :func:`_stop_workers` could not
    end it. A signal that comes meanwhile is raised again as soon as the submit returns.

    Held at Python's level (the handlers), not with ``pthread_sigmask``: the kernel hands a
    process's signal to any thread that does not block it, and Python runs the handler in the
    main thread whichever thread received it. SIGINT is also blocked in this thread meanwhile,
    but for the children's sake (:func:`~ballbot.model.lifeline.deaf_to_ctrl_c`): the
    forkserver the submit may start begins with it blocked."""
    with _stop_signals_held(), deaf_to_ctrl_c():
        return pool.submit(_compute, s)


@contextlib.contextmanager
def _stop_signals_held() -> Generator[None, None, None]:
    """:data:`HELD_SIGNALS` collected while the block runs and raised again after it (see
    :func:`_submit`); only the main thread has handlers to hold."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {sig: signal.signal(sig, lambda n, f: held.append(n)) for sig in HELD_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if held:
            signal.raise_signal(held[0])  # the handler it would have met: ours raises


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """End ``pool``'s workers now and wait until they are gone, before the pool's queues and
    semaphores are released.

    Two races of concurrent.futures when a pool is stopped in the middle (Python 3.11):

    - A worker still starting unpickles the call queue's semaphore; if the main process
      unlinks it first, that worker prints a FileNotFoundError traceback. So every started
      child is ended, not only the table's (see :func:`_submit`), and waited for.
    - The pool's manager thread marks each pending run failed when it sees a worker gone
      (BrokenProcessPool); a run cancelled before that makes it raise InvalidStateError, a
      thread traceback. So the pending runs are not cancelled: the pool fails them itself,
      and shutdown waits for that.
    """
    workers = {*getattr(pool, "_processes", {}).values(), *multiprocessing.active_children()}
    for process in workers:
        with contextlib.suppress(OSError, ValueError):
            process.terminate()
    deadline = time.monotonic() + STOP_WAIT_S
    for process in workers:
        with contextlib.suppress(OSError, ValueError, AssertionError):
            process.join(max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()
                process.join(STOP_WAIT_S)


class LocalPool(_Pool):
    """``jobs`` local processes (in this process when ``jobs`` is 1)."""

    backend = "local"

    def __init__(self, jobs: int | None = None) -> None:
        super().__init__()
        self.jobs = jobs or os.cpu_count() or 1
        self.window = 2 * self.jobs

    def describe(self) -> dict:
        return {"backend": self.backend, "jobs": self.jobs, "window": self.window}

    def run(self, todo):
        if self.jobs == 1:
            for s in todo:
                self.max_in_flight = 1
                _, result, npz = _compute(s)
                yield s, result, npz
            return
        if not todo:
            return
        # forkserver, not fork: the caller may have started threads (JAX, for the MJX engine, or
        # a BLAS), and a forked copy of a multithreaded process can deadlock
        context = multiprocessing.get_context("forkserver")
        start_quiet_resource_tracker()  # before the forkserver would start it
        workers = min(self.jobs, len(todo))
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=_worker_init
        )
        try:
            yield from self._windowed(
                todo,
                lambda s: _submit(pool, s),
                lambda fs: wait(fs, return_when=FIRST_COMPLETED).done,
                lambda fut: fut.result(),
                cancel=False,
            )
        except BaseException:  # Ctrl-C, SIGTERM (the CLI raises it as KeyboardInterrupt), or
            # the caller stopped early (GeneratorExit): the workers stop now, not after their run
            _stop_workers(pool)
            pool.shutdown(wait=True, cancel_futures=False)
            raise
        pool.shutdown(wait=True)


class DaskPool(_Pool):
    """An existing Dask cluster: ``distributed.Client(address)``; its workers need this package
    (the same version) installed, not the client's files."""

    backend = "dask"

    def __init__(self, address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
        super().__init__()
        scheme, host, port = parse_scheduler(address)
        self.address = f"{scheme}://{host if ':' not in host else f'[{host}]'}:{port}"
        try:
            import distributed
        except ImportError:
            raise SchedulerError(
                f"--scheduler needs Dask's distributed package: pip install '{DASK_EXTRA}'"
            ) from None
        self._distributed = distributed
        try:  # a plain TCP probe first: an unreachable address fails fast and quietly
            socket.create_connection((host, port), timeout=timeout).close()
        except OSError as exc:
            raise SchedulerError(
                f"--scheduler {address}: cannot reach a scheduler there ({exc.strerror or exc})"
            ) from None
        try:
            self.client = distributed.Client(
                self.address, timeout=f"{timeout}s", set_as_default=False
            )
        except Exception as exc:
            raise SchedulerError(f"--scheduler {address}: cannot connect ({exc})") from None
        try:
            threads = sum(self.client.nthreads().values())
            if threads == 0:
                self.client.wait_for_workers(1, timeout=timeout)
                threads = sum(self.client.nthreads().values())
        except Exception:
            self.client.close()
            raise SchedulerError(
                f"--scheduler {address}: the scheduler has no workers (waited {timeout:g} s)"
            ) from None
        self.workers = len(self.client.nthreads())
        self.threads = threads
        self.window = 2 * max(1, threads)

    def describe(self) -> dict:
        return {
            "backend": self.backend,
            "scheduler": self.address,
            "workers": self.workers,
            "threads": self.threads,
            "window": self.window,
        }

    def run(self, todo):
        dd = self._distributed

        def take(fut):
            try:
                return fut.result()
            finally:
                fut.release()  # the cluster may forget it as soon as it is stored

        def wait_first(fs):
            try:
                with self.client.as_current():
                    return dd.wait(fs, return_when="FIRST_COMPLETED").done
            except Exception:  # a cancelled future (e.g. the scheduler restarted): take it
                done = [f for f in fs if f.done()]
                if not done:
                    raise
                return done

        yield from self._windowed(
            todo, lambda s: self.client.submit(_compute, s, pure=False), wait_first, take
        )

    def close(self) -> None:
        self.client.close()


def open_pool(jobs: int | None = None, scheduler: str | None = None) -> _Pool:
    """Local processes by default, a Dask cluster given its scheduler's address."""
    return LocalPool(jobs) if scheduler is None else DaskPool(scheduler)


def iter_results(
    scenarios: list[Scenario],
    cache_dir: Path | None,
    jobs: int | None = None,
    scheduler: str | None = None,
    pool: _Pool | None = None,
) -> Generator[tuple[str, dict], None, None]:
    """Yield ``(name, result)`` as runs complete: cached results first, then the rest on local
    processes or a Dask cluster (``scheduler``, or an open ``pool``); each new result is cached
    before it is yielded, so an interrupted sweep resumes where it stopped."""
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ValueError("scenario names must be unique")
    own = pool is None
    pool = open_pool(jobs, scheduler) if pool is None else pool
    try:
        todo = []
        for s in scenarios:
            cached = read_cached(s, cache_dir)
            if cached is None:
                todo.append(s)
            else:
                pool.stats["cached"] += 1
                yield s.name, cached
        runs = pool.run(todo)
        try:
            for s, result, npz in runs:
                if cache_dir is not None and not result.get("worker_error"):
                    _store(s, cache_dir, result, npz)
                pool.stats["computed"] += 1
                yield s.name, result
        finally:  # the workers stop here, before anything of the pool is released
            runs.close()
    finally:
        if own:
            pool.close()


def run_all(
    scenarios: list[Scenario],
    cache_dir: Path,
    jobs: int | None = None,
    label: str = "scenarios",
    quiet: bool = False,
    scheduler: str | None = None,
    pool: _Pool | None = None,
) -> dict[str, dict]:
    """Run every scenario (names unique) on ``jobs`` local processes, or on the Dask cluster at
    ``scheduler`` (or an open ``pool``); results by name."""
    results: dict[str, dict] = {}
    bar = ProgressBar(label, len(scenarios), quiet=quiet)
    with contextlib.closing(iter_results(scenarios, cache_dir, jobs, scheduler, pool)) as runs:
        for name, result in runs:  # closed on the way out: see run_sweep
            results[name] = result
            bar.step(result)
    bar.close()
    return {s.name: results[s.name] for s in scenarios}
