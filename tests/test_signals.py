"""SIGTERM, like Ctrl-C, stops a command and everything it started: a sweep's pool workers and
a served run's Rerun server are gone within seconds, not orphaned (each case runs the real
command in its own session, so its whole process group can be watched). SIGKILL, which the
command cannot answer, takes its children along too (ballbot.model.lifeline), and the next
run's output is clean."""

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

BALLBOT = [sys.executable, "-m", "ballbot.cli"]


def _start(args, tmp_path, stderr=subprocess.PIPE, ready=None):
    """The command in its own session; ``ready``: where it announces that its handlers are
    installed and its run begins (BALLBOT_READY_FILE, cli/commands/common.py)."""
    env = {**os.environ}
    if ready is not None:
        env["BALLBOT_READY_FILE"] = str(ready)
    for var in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME"):  # Rerun's files stay here
        env[var] = str(tmp_path / var.lower())
    return subprocess.Popen(
        [*BALLBOT, *args],
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=stderr,
        text=True,
        env=env,
    )


def _group_gone(pgid: int, within: float) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def _wait_for(predicate, within: float) -> None:
    deadline = time.monotonic() + within
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.1)


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time the process has used (/proc/PID/stat), in seconds."""
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _running(child, ready, computing: float = 0.5, within: float = 180.0) -> None:
    """Wait until ``child`` has announced its run (the ready file) and then computed for
    ``computing`` s of CPU: it is inside its loop, whatever the machine's load (CPU time, unlike
    a sleep, only grows while it runs)."""
    _wait_for(lambda: ready.exists() or child.poll() is not None, within)
    assert child.poll() is None, child.stderr.read()
    assert int(ready.read_text()) == child.pid
    start = _cpu_seconds(child.pid)
    _wait_for(lambda: child.poll() is not None or _cpu_seconds(child.pid) - start >= computing,
              within)  # fmt: skip
    assert child.poll() is None, child.stderr.read()


@pytest.mark.parametrize("how", ["SIGTERM to the main process", "Ctrl-C to the process group"])
def test_a_signal_stops_a_sweep_and_its_workers(tmp_path, how):
    """SIGTERM reaches the main process only (a service manager, `kill`); a terminal's Ctrl-C
    reaches every process of the group, workers included (they leave it to the main one)."""
    out = tmp_path / "sweep"
    args = ["sweep", "--grid", "default", "--engine", "mujoco", "--variant", "imd"]
    child = _start([*args, "--jobs", "2", "--out", str(out)], tmp_path)
    try:
        # working: the workers have delivered a first result
        _wait_for(
            lambda: (out / "results.jsonl").exists() and (out / "results.jsonl").stat().st_size, 120
        )
        if how.startswith("SIGTERM"):
            child.send_signal(signal.SIGTERM)
        else:
            os.killpg(child.pid, signal.SIGINT)
        assert child.wait(timeout=10) == 130
        assert _group_gone(child.pid, within=5), "pool workers outlived the sweep"
        err = child.stderr.read()
        assert "Traceback" not in err and "run the same command to resume" in err
        for line in (out / "results.jsonl").read_text().splitlines():
            json.loads(line)  # every line complete
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)


def _processes_with(argument: str) -> list[int]:
    """Pids whose command line holds ``argument`` (the server runs in its own session)."""
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/cmdline", "rb") as fh:
                    if argument.encode() in fh.read().replace(b"\0", b" "):
                        pids.append(int(entry))
            except OSError:
                pass
    return pids


def test_sigterm_stops_a_served_run_and_its_rerun_server(tmp_path):
    # SIGTERM while the run is still streaming (the MuJoCo loop hands back every second)
    args = ["simulate", "--engine", "mujoco", "--duration", "600", "--quiet", "--serve"]
    child = _start([*args, "--out", str(tmp_path / "run")], tmp_path)
    port = None
    try:
        lines = []
        _wait_for(
            lambda: lines.append(child.stderr.readline()) or "serving the run" in lines[-1], 120
        )
        port = re.search(r"127\.0\.0\.1:(\d+)/", lines[-1]).group(1)
        marker = f"--web-viewer-port {port}"
        _wait_for(lambda: _processes_with(marker), 60)  # the server it started is up
        child.send_signal(signal.SIGTERM)
        assert child.wait(timeout=15) == 130
        _wait_for(lambda: not _processes_with(marker), 5)  # the server went with the run
        assert _group_gone(child.pid, within=5)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
        if port is not None:
            for pid in _processes_with(f"--web-viewer-port {port}"):
                os.kill(pid, signal.SIGKILL)


#: a child that sends itself ``signal`` when the import of ``module`` begins, then runs the
#: command line: the signal comes inside the imports at a known point, not after a guessed sleep
_SIGNAL_AT_IMPORT = """\
import importlib.abc, os, signal, sys
module, sig = sys.argv[1], getattr(signal, sys.argv[2])
del sys.argv[1:3]
class SignalAt(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == module:
            os.kill(os.getpid(), sig)
sys.meta_path.insert(0, SignalAt())
from ballbot.cli.entry import main
sys.exit(main())
"""


@pytest.mark.parametrize(
    "module, sig, command",
    [
        # MuJoCo's extension modules turn an interrupted initialisation into ImportError
        # ("initialization failed"): the traceback and status 1 the third campaign met
        ("mujoco._enums", "SIGTERM", "linearize"),
        ("mujoco._structs", "SIGINT", "linearize"),
        ("numpy", "SIGHUP", "linearize"),
        # Rerun and matplotlib load only in a run that draws or streams (simulate's)
        ("rerun", "SIGTERM", "simulate"),
        ("matplotlib.pyplot", "SIGINT", "simulate"),
    ],
)
def test_an_interrupt_during_start_up_is_one_line_and_status_130(tmp_path, module, sig, command):
    """Ctrl-C, SIGTERM or SIGHUP while the command still imports its libraries."""
    lin = tmp_path / "lin.json"
    argv = (["linearize", "--json", str(lin)] if command == "linearize"
            else ["simulate", "--duration", "0.2", "--quiet", "--out", str(lin)])  # fmt: skip
    child = subprocess.run(
        [sys.executable, "-c", _SIGNAL_AT_IMPORT, module, sig, *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert child.returncode == 130, (child.returncode, child.stderr)
    # one line: "while starting" when the signal came before the command line was imported,
    # or the command's own when its run imported the library (the engines load there, so that
    # --help stays light)
    assert child.stderr.strip() in (
        "ballbot: interrupted while starting; nothing was written",
        "ballbot: interrupted; nothing was written",
    ), child.stderr
    assert not lin.exists() and not child.stdout


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize(
    "sig, when", [("SIGTERM", "forkserver"), ("SIGINT", "forkserver"), ("SIGTERM", "workers")]
)
def test_a_signal_while_the_pool_starts_is_answered_without_a_worker_traceback(
    tmp_path, sig, when
):
    """The signal comes as soon as the forkserver exists (the first worker is being asked for)
    or both workers do (they still unpickle their start data, which imports numpy and MuJoCo:
    seconds). A worker whose start the signal cut short was one the main process had no handle
    on; it released the pool's semaphore under it (a FileNotFoundError traceback from that
    worker). Runs the pool was about to fail were cancelled first (an InvalidStateError
    traceback from the pool's thread)."""
    out = tmp_path / "sweep"
    args = ["sweep", "--grid", "quick", "--engine", "mujoco", "--variant", "ball_yaw"]
    child = _start([*args, "--jobs", "2", "--quiet", "--out", str(out)], tmp_path)
    try:

        def workers_started() -> bool:  # two children of the forkserver
            tree = _tree(child.pid)
            servers = {pid for pid in tree if "forkserver import main" in _cmdline(pid)}
            return sum((st := _stat(pid)) is not None and st[1] in servers for pid in tree) >= 2

        def forkserver_started() -> bool:
            return any("forkserver import main" in _cmdline(pid) for pid in _tree(child.pid))

        _wait_for(forkserver_started if when == "forkserver" else workers_started, 120)
        child.send_signal(getattr(signal, sig))
        assert child.wait(timeout=15) == 130
        assert _group_gone(child.pid, within=10), "workers outlived the sweep"
        err = child.stderr.read()
        assert "Traceback" not in err and "Error" not in err, err
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)


def test_the_compiled_loops_answer_a_signal_within_a_second(tmp_path):
    """The compiled loops run without the interpreter lock; they take it back every 50 ms to
    let the signal handlers run. One compiled call covers the whole standalone run here
    (--reset-interval 0: 10⁵ simulated seconds, minutes of work), so without that polling the
    signal would wait for the end of the run."""
    cases = [
        (signal.SIGINT, ["--reset-interval", "0"]),
        (signal.SIGTERM, ["--engine", "mujoco"]),
    ]
    for sig, extra in cases:
        out = tmp_path / f"run-{sig.name}"
        ready = tmp_path / f"ready-{sig.name}"
        child = _start(["simulate", "--duration", "100000", "--quiet", "--out", str(out), *extra],
                       tmp_path, ready=ready)  # fmt: skip
        try:
            _running(child, ready)  # inside the compiled loop
            sent = time.monotonic()
            child.send_signal(sig)
            child.wait(timeout=30)
            took = time.monotonic() - sent
            err = child.stderr.read()
            assert child.returncode == 130 and "Traceback" not in err, (sig, err)
            # 1 s is the requirement; 0.3-0.5 s measured here, including the interpreter's exit.
            # The bound leaves room for a loaded 2-core machine; a deaf loop takes minutes.
            assert took < 2.0, (sig, extra, took)
            assert not out.exists()  # nothing half-written
        finally:
            if child.poll() is None:
                os.killpg(child.pid, signal.SIGKILL)


def test_the_watchdog_ends_a_process_whose_main_thread_does_not_answer():
    """A library call that never returns would leave Ctrl-C unanswered; the console script's
    watchdog ends such a process HARD_EXIT_S after the signal (here the handler does nothing,
    standing in for a main thread stuck in native code)."""
    from ballbot.cli.entry import HARD_EXIT_S

    code = (
        "import signal, time\n"
        "from ballbot.cli.entry import start_watchdog\n"
        "start_watchdog()\n"
        "signal.signal(signal.SIGINT, lambda *a: None)\n"
        "print('ready', flush=True)\n"
        "time.sleep(120)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout.readline().strip() == "ready"
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        child.wait(timeout=HARD_EXIT_S + 10)
        took = time.monotonic() - sent
        assert child.returncode == 130
        assert HARD_EXIT_S - 0.5 < took < HARD_EXIT_S + 3
        assert "did not return within" in child.stderr.read()
    finally:
        if child.poll() is None:
            child.kill()


def test_sighup_stops_a_run_like_ctrl_c_and_a_bad_mujoco_gl_is_a_usage_error(tmp_path):
    """SIGHUP (the terminal closed) takes Ctrl-C's path; MUJOCO_GL=bogus, which mujoco refuses
    when it is imported, is one line and status 2, even for --help (which imports no MuJoCo:
    the console script checks it first)."""
    out = tmp_path / "run"
    ready = tmp_path / "ready"
    child = _start(["simulate", "--duration", "100000", "--quiet", "--out", str(out)], tmp_path,
                   ready=ready)  # fmt: skip
    try:
        _running(child, ready)
        child.send_signal(signal.SIGHUP)
        assert child.wait(timeout=10) == 130
        assert "Traceback" not in child.stderr.read() and not out.exists()
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    bad = subprocess.run(
        [sys.executable, "-c", "from ballbot.cli.entry import main; import sys; "
         "sys.exit(main())", "--help"],
        env={**os.environ, "MUJOCO_GL": "bogus"}, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "MUJOCO_GL" in bad.stderr


# -- SIGKILL ------------------------------------------------------------------------------------


def _stat(pid: int) -> tuple[str, int, int, int] | None:
    """(state, parent, session, start time) of a process; None when there is none."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rpartition(")")[2].split()
    except OSError:
        return None
    return fields[0], int(fields[1]), int(fields[3]), int(fields[19])


def _tree(root: int, also=()) -> dict[int, int]:
    """The running processes of ``root``'s session, of ``also`` (a server in a session of its
    own) and their descendants, each with its start time (a reused pid is another process)."""
    table = {int(e): st for e in os.listdir("/proc") if e.isdigit() and (st := _stat(int(e)))}
    members = {pid for pid, st in table.items() if st[2] == root} | set(also)
    while more := {pid for pid, st in table.items() if st[1] in members} - members:
        members |= more
    return {pid: table[pid][3] for pid in members if pid in table and table[pid][0] != "Z"}


def _still_running(seen: dict[int, int]) -> list[int]:
    """Which of the processes ``seen`` still run (a zombie has ended: only its entry is left)."""
    return [
        pid for pid, start in seen.items() if (st := _stat(pid)) and st[3] == start and st[0] != "Z"
    ]


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _thread_names(pid: int) -> list[str]:
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return []
    names = []
    for tid in tids:
        with contextlib.suppress(OSError), open(f"/proc/{pid}/task/{tid}/comm") as fh:
            names.append(fh.read().strip())
    return names


def _survivors(seen: dict[int, int], session: int, within: float) -> list[str]:
    """The command lines of what still runs, of ``seen`` and of ``session``, after waiting up
    to ``within`` seconds for them all to end."""
    deadline = time.monotonic() + within
    while (left := {*_still_running(seen), *_tree(session)}) and time.monotonic() < deadline:
        time.sleep(0.05)
    return [_cmdline(pid) for pid in left]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_of_a_sweep_takes_its_workers_forkserver_and_tracker_along(tmp_path):
    """The workers watch the main process (a thread named THREAD_NAME); once they are gone the
    forkserver and the resource tracker end by themselves. Both runs write to one stderr, as on
    a terminal: whatever the killed run's children print afterwards lands in the next run's.
    (MuJoCo runs take seconds each, so the sweep is still working when it is killed; the next
    run is the quicker standalone grid.)"""
    from ballbot.model.lifeline import THREAD_NAME

    log, results = tmp_path / "stderr", tmp_path / "a" / "results.jsonl"
    args = ["sweep", "--grid", "quick", "--variant", "imd", "--jobs", "2", "--quiet"]
    with open(log, "w") as err:
        child = _start([*args, "--engine", "mujoco", "--out", str(tmp_path / "a")], tmp_path, err)
    seen: dict[int, int] = {}  # every process of its tree met (glfw's probes come and go)
    now: dict[int, int] = {}

    def working() -> bool:  # both workers watch their parent, so they are past their imports
        now.clear()  # (without that watch: a first result is in)
        now.update(_tree(child.pid))
        seen.update(now)
        watching = sum(THREAD_NAME in _thread_names(pid) for pid in now)
        return watching == 2 or (results.exists() and results.stat().st_size > 0)

    try:
        _wait_for(working, 120)
        assert child.poll() is None, "the sweep ended before it could be killed"
        kinds = [_cmdline(pid) for pid in now]
        assert len(now) == 5, kinds  # the sweep, the resource tracker, the forkserver, 2 workers
        assert sum("resource_tracker import main" in c for c in kinds) == 1, kinds
        child.kill()
        child.wait(timeout=10)
        assert not (left := _survivors(seen, child.pid, within=10)), left
    finally:
        if child.poll() is None:
            child.kill()
        for pid in _still_running(seen):
            os.kill(pid, signal.SIGKILL)
    with open(log, "a") as err:  # the next run, which says nothing on stderr
        again = _start(
            [*args, "--engine", "standalone", "--out", str(tmp_path / "b")], tmp_path, err
        )
        try:
            assert again.wait(timeout=300) == 0
        finally:
            if again.poll() is None:
                os.killpg(again.pid, signal.SIGKILL)
    said = log.read_text()
    assert not any(word in said for word in ("Traceback", "Error", "Warning")), said
    assert "4 runs" in again.stdout.read()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_of_a_served_run_takes_its_rerun_server_along(tmp_path):
    """The server is the rerun executable itself (not the Python wrapper of the `rerun` console
    script, which ran it as a child of its own), in a session of its own, with SIGKILL as its
    parent-death signal. Its output goes to /dev/null, so nothing of it can reach a later
    run's stderr; the killed run's stderr is read to its end (no process holds it open)."""
    args = ["simulate", "--engine", "mujoco", "--duration", "600", "--quiet", "--serve"]
    child = _start([*args, "--out", str(tmp_path / "run")], tmp_path)
    seen: dict[int, int] = {}
    try:
        lines = []
        _wait_for(
            lambda: lines.append(child.stderr.readline()) or "serving the run" in lines[-1], 120
        )
        port = re.search(r"127\.0\.0\.1:(\d+)/", lines[-1]).group(1)
        servers = _processes_with(f"--web-viewer-port {port}")
        assert len(servers) == 1, "no rerun server, or more than one process"
        seen = _tree(child.pid, also=servers)
        assert child.pid in seen and servers[0] in seen
        child.kill()
        child.wait(timeout=10)
        assert not (left := _survivors(seen, child.pid, within=10)), left
        assert "Traceback" not in child.stderr.read()  # at its end: no process holds it open
    finally:
        if child.poll() is None:
            child.kill()
        for pid in _still_running(seen):
            os.kill(pid, signal.SIGKILL)


#: a sitecustomize that, in the process named by $BALLBOT_TEST_HELPER (a fragment of its
#: command line), sends SIGINT to the whole process group while that process starts: a Ctrl-C
#: in the terminal at the moment multiprocessing's helper is still importing, not after a sleep
_CTRL_C_IN_HELPER = """\
import os, signal, sys
if os.environ.get("BALLBOT_TEST_HELPER", "\\0") in " ".join(getattr(sys, "orig_argv", [])):
    os.killpg(0, signal.SIGINT)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="process groups, /proc")
@pytest.mark.parametrize("helper", ["resource_tracker import main", "forkserver import main"])
def test_ctrl_c_while_a_pool_helper_starts_leaves_no_helper_traceback(tmp_path, helper):
    """The third campaign's signal-014 (seed 0, at 9160f91): Ctrl-C reached the group while the
    resource tracker or the forkserver still imported multiprocessing, and it printed a
    KeyboardInterrupt traceback under the sweep's own 'interrupted' line. They now start with
    SIGINT blocked (model/lifeline.py's deaf_to_ctrl_c); the sweep stops them itself."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(_CTRL_C_IN_HELPER)
    env = {**os.environ, "BALLBOT_TEST_HELPER": helper}
    env["PYTHONPATH"] = os.pathsep.join([str(site), *filter(None, [env.get("PYTHONPATH")])])
    out = tmp_path / "sweep"
    args = ["sweep", "--grid", "quick", "--engine", "standalone", "--variant", "ball_yaw"]
    child = subprocess.Popen(
        [*BALLBOT, *args, "--jobs", "2", "--quiet", "--out", str(out)],
        start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env,
    )  # fmt: skip
    try:
        status = child.wait(timeout=120)
        err = child.stderr.read()
        assert status == 130, (status, err)  # the sweep heard it
        assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
        assert _group_gone(child.pid, within=10), "a helper outlived the sweep"
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
