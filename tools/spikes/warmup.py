"""First-call latency in a fresh pool worker: numba with a cold vs a warm on-disk cache, and the
compiled C paths for comparison.

    /tmp/spikevenv/bin/python tools/spikes/warmup.py

Each measurement runs in a NEW process of a ``spawn`` ProcessPoolExecutor (what a sweep's pool
worker is: a fresh interpreter that imports the model), with NUMBA_CACHE_DIR pointing at a
fresh temporary folder: worker 1 finds it empty (cold: numba compiles and writes the cache),
workers 2 and 3 find it filled (warm: numba loads the machine code). Times are wall seconds
inside the worker, from the start of the task (the interpreter and numpy already imported).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent


def numba_worker(cache_dir: str) -> dict:
    os.environ["NUMBA_CACHE_DIR"] = cache_dir
    sys.path.insert(0, str(HERE))
    t = {}
    t0 = time.perf_counter()
    import numba  # noqa: F401

    t["import numba"] = time.perf_counter() - t0
    import numpy as np

    from ballbot.model import BallbotParams, SpatialModel

    m = SpatialModel(BallbotParams.thesis(), "imd", "python")
    x = m.consistent_state(w_b=(0.1, 0.2, 0.0))
    t1 = time.perf_counter()
    import nb_model as nb

    t["import nb_model"] = time.perf_counter() - t1
    p = nb.params_array(m)
    out, sol, tau = np.empty(26), np.empty(29), np.array([1.0, 2.0, 0.0])
    for name, call in (
        ("first derivative_reduced", lambda: nb.derivative_reduced(p, x, tau, out)),
        ("first loop_reduced (njit caller)", lambda: nb.loop_reduced(p, x, tau, out, 1)),
        ("first solve_reduced inverse", lambda: nb.solve_reduced(p, x, tau, tau, True, sol)),
        ("first derivative_full", lambda: nb.derivative_full(p, x, tau, out)),
    ):
        t1 = time.perf_counter()
        call()
        t[name] = time.perf_counter() - t1
    t1 = time.perf_counter()
    nb.derivative_reduced(p, x, tau, out)
    t["second derivative_reduced"] = time.perf_counter() - t1
    t["total in worker"] = time.perf_counter() - t0
    return t


def c_worker(_: str) -> dict:
    sys.path.insert(0, str(HERE))
    t = {}
    t0 = time.perf_counter()
    import numpy as np

    from ballbot.model import BallbotParams, SpatialModel

    t["import ballbot.model (C ext)"] = time.perf_counter() - t0
    m = SpatialModel(BallbotParams.thesis(), "imd", "compiled")
    x = m.consistent_state(w_b=(0.1, 0.2, 0.0))
    t1 = time.perf_counter()
    m.derivative(x, [1.0, 2.0])
    t["first existing-C derivative"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    import ctypes
    import glob

    # the generated library as an install would ship it (built already: no sympy at run time)
    build = os.environ.get("SPIKE_BUILD", "/tmp/spike_build")
    so = max(glob.glob(f"{build}/sym_*.so"), key=os.path.getmtime)
    lib = ctypes.CDLL(so)
    p = np.concatenate([m.spec, np.zeros(3)])
    out = np.empty(26)
    tau = np.array([1.0, 2.0, 0.0])
    ptr = ctypes.POINTER(ctypes.c_double)
    lib.deriv_imd(*(a.ctypes.data_as(ptr) for a in (p, x, tau, out)))
    t["sympy C: dlopen .so + first call"] = time.perf_counter() - t1
    return t


def fresh(fn, arg):
    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as ex:
        return ex.submit(fn, arg).result()


def main():
    with tempfile.TemporaryDirectory(prefix="nbcache_") as cache:
        runs = [("numba, cold cache (worker 1)", fresh(numba_worker, cache))]
        runs += [(f"numba, warm cache (worker {i})", fresh(numba_worker, cache)) for i in (2, 3)]
    runs.append(("compiled C paths", fresh(c_worker, "")))
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus")
    for title, t in runs:
        print(title)
        for k, v in t.items():
            print(f"  {k:48s} {v * 1e3:10.1f} ms")


if __name__ == "__main__":
    main()
