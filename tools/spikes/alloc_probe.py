"""Why numpy-style numba is ~10x the C here: the cost of one small-array allocation in njit code.

/tmp/spikevenv/bin/python tools/spikes/alloc_probe.py
"""

import time

import numpy as np
from numba import njit


@njit
def allocs(n):
    s = 0.0
    for i in range(n):
        a = np.array([1.0 * i, 2.0, 3.0])  # one heap allocation, as nb_model's cross() makes
        s += a[0]
    return s


@njit
def tuples(n):
    s = 0.0
    for i in range(n):
        a = (1.0 * i, 2.0, 3.0)  # a value type: no allocation
        s += a[0]
    return s


for f in (allocs, tuples):
    f(10)
    n = 2_000_000
    best = min(
        (lambda t0: (f(n), time.perf_counter() - t0)[1])(time.perf_counter()) for _ in range(5)
    )
    print(f"{f.__name__:8s} {1e9 * best / n:6.1f} ns per iteration")
