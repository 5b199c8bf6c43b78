"""Sweeps on local processes and on a Dask cluster: same results, bounded memory, resumable.

The cluster is a real one on 127.0.0.1 in a separate process (scheduler and two worker
processes), as a user's would be: the client under test is this process only.
"""

from __future__ import annotations

import gc
import json
import socket
import subprocess
import sys
import tempfile
import textwrap
import tracemalloc
from pathlib import Path

import pytest
from conftest import remark

from ballbot.cli.app import main
from ballbot.validation import sweep as sweep_mod
from ballbot.validation.scenarios import (
    DaskPool,
    Scenario,
    iter_results,
    load_trajectory,
    run_all,
)
from ballbot.validation.sweep import sweep_scenarios

CLUSTER = textwrap.dedent(
    """
    import json, sys
    import distributed
    if __name__ == "__main__":
        with distributed.LocalCluster(
            host="127.0.0.1", n_workers=2, threads_per_worker=1, processes=True,
            dashboard_address=None,
        ) as cluster:
            print(json.dumps({"scheduler": cluster.scheduler_address}), flush=True)
            sys.stdin.read()  # until the test closes our stdin
    """
)

QUICK = ["--grid", "quick", "--variant", "ball_yaw", "--engine", "standalone", "--quiet"]


@pytest.fixture(scope="module")
def scheduler():
    """A local Dask cluster (its own process) on 127.0.0.1; its scheduler's address."""
    proc = subprocess.Popen(
        [sys.executable, "-c", CLUSTER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        address = json.loads(proc.stdout.readline())["scheduler"]
        yield address
    finally:
        proc.stdin.close()  # the cluster closes itself
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    """The quick ball_yaw grid on two local processes: (out folder, cache folder)."""
    out = tmp_path_factory.mktemp("local") / "out"
    assert main(["sweep", *QUICK, "--jobs", "2", "--out", str(out)]) == 0
    return out, out / "cache"


def _lines(out: Path) -> dict[str, dict]:
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    by_name = {r["name"]: r for r in rows}
    assert len(by_name) == len(rows)
    return by_name


def _cheap(n: int, tag: str) -> list[Scenario]:
    base = Scenario(
        "c", controller="pd", kp=1000, kd=50, duration=3.0, t_setup=1.0, settle=1.0, period=2.0
    )
    return [base.with_(name=f"{tag}{i}", kp=1000.0 + i, sample_rate=20.0) for i in range(n)]


def test_dask_sweep_equals_the_local_one(scheduler, local_sweep, tmp_path):
    assert scheduler.startswith("tcp://127.0.0.1:")
    out = tmp_path / "dask"
    assert main(["sweep", *QUICK, "--scheduler", scheduler, "--out", str(out)]) == 0
    names = {s.name for s in sweep_scenarios("quick", ("standalone",), ("ball_yaw",))}
    local, remote = _lines(local_sweep[0]), _lines(out)
    assert set(local) == set(remote) == names and len(names) == 4
    for name in names:  # the same code on the workers: the same numbers, exactly
        assert remote[name]["status"] == local[name]["status"] == "ok"
        assert remote[name]["steady"] == local[name]["steady"]
        assert remote[name]["series"] == local[name]["series"]
    s = json.loads((out / "summary.json").read_text())
    ls = json.loads((local_sweep[0] / "summary.json").read_text())
    assert (s["runs"], s["ok"], s["failed"], s["computed"], s["cached"]) == (4, 4, 0, 4, 0)
    assert s["executor"]["backend"] == "dask" and s["executor"]["workers"] == 2
    assert s["executor"]["scheduler"] == scheduler and ls["executor"]["backend"] == "local"
    assert s["max_in_flight"] <= s["executor"]["window"] == 4
    assert s["grids"] == ls["grids"]
    g = s["grids"]["ball_yaw/standalone"]
    assert g["amplitudes_deg"] == [6.0, 12.0] and g["periods_s"] == [3.0, 6.0]
    a, t = g["amplitudes_deg"].index(12.0), g["periods_s"].index(6.0)
    assert g["speed_mps"][a][t] == remote["sweep/ball_yaw/standalone/A12/T6"]["steady"]["speed_mps"]
    assert s["wall_time_s"] > 0 and s["runs_per_minute"] > 0
    # the client wrote the cache (the workers were given none)
    assert len(list((out / "cache").glob("*.json"))) == 4


def test_dask_workers_run_the_compiled_mujoco_loop(scheduler, tmp_path):
    """The MuJoCo twin on the workers: the compiled loop (mj_step through a pointer into the
    bindings' own library) works in a worker process and gives the local run's samples."""
    s = Scenario(
        "mj",
        engine="mujoco",
        variant="imd",
        amplitude_deg=6.0,
        period=3.0,
        t_setup=2.0,
        duration=6.0,
        settle=1.0,
        sample_rate=20.0,
    )
    remote = run_all([s], tmp_path / "dask", scheduler=scheduler, quiet=True)["mj"]
    local = run_all([s], tmp_path / "local", jobs=1, quiet=True)["mj"]
    assert remote["status"] == local["status"] == "ok"
    assert remote["implementation"] == local["implementation"] == "compiled"
    assert remote["series"] == local["series"]  # the simulation is deterministic: exactly
    # the steady-window fit goes through BLAS, whose thread count may differ between processes
    for key, value in local["steady"].items():
        if isinstance(value, (bool, str, dict)):  # the steadiness verdict and the window
            assert remote["steady"][key] == value, key
        else:
            assert remote["steady"][key] == pytest.approx(value, rel=1e-12, abs=1e-15), key


def test_kept_trajectory_travels_back_from_the_workers(scheduler, tmp_path):
    keep = _cheap(1, "keep")[0].with_(keep_trajectory=True)
    remote = run_all([keep], tmp_path / "dask", scheduler=scheduler, quiet=True)
    local = run_all([keep], tmp_path / "local", jobs=1, quiet=True)
    assert remote["keep0"]["steady"] == local["keep0"]["steady"]
    a, b = load_trajectory(keep, tmp_path / "dask"), load_trajectory(keep, tmp_path / "local")
    assert len(a) > 10 and (a.p_r == b.p_r).all() and (a.times == b.times).all()


def _traced() -> int:
    """Bytes allocated in this process, less the comm's read buffers (64 kB chunks allocated
    and freed at random moments by the I/O thread: noise, not results)."""
    snap = tracemalloc.take_snapshot().filter_traces([tracemalloc.Filter(False, "*/tornado/*")])
    return sum(stat.size for stat in snap.statistics("filename"))


def _retained(scenarios, pool, keep: bool) -> int:
    """Bytes still allocated in this process after streaming (or keeping) the results."""
    kept = []
    gc.collect()
    before = _traced()
    with tempfile.TemporaryDirectory() as cache:
        for _, result in iter_results(scenarios, Path(cache), pool=pool):
            if keep:
                kept.append(result)
    gc.collect()
    return _traced() - before


def test_client_memory_stays_flat_with_sweep_size(scheduler):
    import dask

    # the client's own bounded log of recent messages (1000 by default) would add ~1 kB a run
    # up to its limit: switched off so that only what this code keeps is measured
    with (
        dask.config.set({"distributed.admin.low-level-log-length": 0}),
        DaskPool(scheduler) as pool,
    ):
        workers = pool.client.scheduler_info()["workers"]
        assert len(workers) == 2 and all(w.startswith("tcp://127.0.0.1:") for w in workers)
        assert pool.window == 4
        observed = []
        for _ in iter_results(_cheap(16, "w"), None, pool=pool):
            observed.append(len(pool.client.futures))  # futures the client still holds
        assert pool.max_in_flight == pool.window and max(observed) <= pool.window
        tracemalloc.start()
        try:
            _retained(_cheap(4, "warm"), pool, keep=False)
            small = _retained(_cheap(5, "n"), pool, keep=False)
            large = _retained(_cheap(20, "m"), pool, keep=False)
            kept = _retained(_cheap(20, "k"), pool, keep=True)
        finally:
            tracemalloc.stop()
    per_result = (kept - small) / 20
    assert per_result > 5_000  # the control: keeping the results is visible (~12 kB each)
    assert large - small < 2 * per_result  # streaming 4x as many retains (next to) nothing more


@pytest.mark.parametrize(
    "address, message",
    [
        ("closed-port", "cannot reach a scheduler"),
        ("localhost", "not an address of the form tcp://HOST:PORT"),
        ("tcp://127.0.0.1:99999", "not an address of the form"),
        ("http://127.0.0.1:8786", "unsupported scheme 'http'"),
    ],
)
@pytest.mark.parametrize("command", ["sweep", "validate"])
def test_bad_scheduler_exits_2_and_writes_nothing(tmp_path, capsys, address, message, command):
    if address == "closed-port":
        with socket.socket() as sock:  # a port nothing listens on
            sock.bind(("127.0.0.1", 0))
            address = f"tcp://127.0.0.1:{sock.getsockname()[1]}"
    out = tmp_path / "out"
    flags = QUICK if command == "sweep" else ["--quick", "--quiet"]
    with pytest.raises(SystemExit) as exc:
        main([command, *flags, "--scheduler", address, "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("ballbot: error: --scheduler") and message in err
    assert "Traceback" not in err and not out.exists()


def test_scheduler_without_distributed_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(SystemExit) as exc:
        main(["sweep", *QUICK, "--scheduler", "tcp://127.0.0.1:8786", "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    assert "pip install 'ballbot-workbench[dask]'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_jobs_with_scheduler_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", *QUICK, "--jobs", "2", "--scheduler", "tcp://127.0.0.1:8786", "--out", "x"])
    assert exc.value.code == 2 and "--jobs applies to local processes" in capsys.readouterr().err


def test_interrupted_sweep_leaves_valid_lines_and_resumes_from_the_cache(
    local_sweep, tmp_path, monkeypatch, capsys
):
    out, cache = tmp_path / "out", tmp_path / "cache"
    flags = ["sweep", *QUICK, "--jobs", "1", "--cache", str(cache), "--out", str(out)]

    class Interrupt(sweep_mod.ProgressBar):  # Ctrl-C after the second finished run
        def step(self, result):
            super().step(result)
            if self.done == 2:
                raise KeyboardInterrupt

    original = sweep_mod.ProgressBar
    monkeypatch.setattr(sweep_mod, "ProgressBar", Interrupt)
    assert main(flags) == 130
    assert "run the same command to resume" in capsys.readouterr().err
    first = _lines(out)  # every line complete and parseable
    assert len(first) == 2 and not (out / "summary.json").exists()
    assert len(list(cache.glob("*.json"))) == 2

    monkeypatch.setattr(sweep_mod, "ProgressBar", original)
    # mark the cached entries (with their digests renewed, as the cache writes them): the
    # resumed sweep must read them, not recompute
    for path in cache.glob("*.json"):
        remark(path)
    assert main(flags) == 0
    s = json.loads((out / "summary.json").read_text())
    assert (s["runs"], s["cached"], s["computed"], s["ok"]) == (4, 2, 2, 4)
    again, local = _lines(out), _lines(local_sweep[0])
    assert {n for n, r in again.items() if r.get("marker") == "from cache"} == set(first)
    for name, row in again.items():  # the resumed results equal an uninterrupted sweep's
        assert row["steady"] == local[name]["steady"]


def test_a_second_writer_of_a_sweep_folder_is_refused(tmp_path):
    """Two sweeps into one --out once both exited 0 with their records mixed; the folder's
    lock (flock, released with the process) now stops the second one."""
    from ballbot.validation.staging import OutputConflict, exclusive

    with exclusive(tmp_path / "cc"):
        with pytest.raises(OutputConflict, match="being written by another ballbot command"):
            with exclusive(tmp_path / "cc"):
                pass
    with exclusive(tmp_path / "cc"):  # free again
        pass
