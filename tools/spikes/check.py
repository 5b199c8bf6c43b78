"""Both spikes against the package's SpatialModel (python path) on random consistent states.

    /tmp/spikevenv/bin/python tools/spikes/check.py

States as tests/test_fast.py draws them (conftest.random_state's recipe: tilt 0.15 rad, body
rates 0.6 rad/s, ball rates 3 rad/s, random ball attitude), on and 1e-4 off the manifold, and
validation.checks.random_states (the bench's). Error: max |a − b| / (1 + |b|), as test_fast's
_close (bound 1e-10 there). Also: the inverse dynamics (id3d's solve) against
SpatialModel.inverse_dynamics, and with the demonstration term J_w ≠ 0 (no reference in the
package) the three spike forms against each other.
"""

from __future__ import annotations

import ctypes
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import nb_model as nb
import sym_model as sm

from ballbot.model import BallbotParams, SpatialModel
from ballbot.model import quaternion as quat
from ballbot.validation.checks import random_states

PTR = ctypes.POINTER(ctypes.c_double)


def cptr(a):
    return a.ctypes.data_as(PTR)


def err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / (1.0 + np.abs(b))))


def test_fast_state(m, rng, tilt=0.15, rate=0.6, roll=3.0):
    """tests/conftest.py random_state's recipe."""
    q_b = quat.from_rotation_vector(rng.normal(size=3) * tilt)
    return m.consistent_state(
        q_b, rng.normal(size=3) * rate, rng.normal(size=3) * roll, rng.normal(size=2),
        quat.normalize(rng.normal(size=4)),
    )  # fmt: skip


def main() -> int:
    src = sm.cached_source()
    so, _ = sm.build(src)
    lib = sm.load(so)
    params = BallbotParams.thesis()
    rng = np.random.default_rng(24)
    worst = {}
    for variant in ("ball_yaw", "imd"):
        mp = SpatialModel(params, variant, "python")
        p = nb.params_array(mp)
        deriv_c = getattr(lib, f"deriv_{variant}")
        inv_c = getattr(lib, f"inverse_{variant}")
        _, bench_cases = random_states(variant, np.random.default_rng(7), 50)
        states = []
        for _ in range(50):
            x = test_fast_state(mp, rng)
            tau = rng.normal(size=3) * 30.0
            states += [(x, tau), (x + rng.normal(size=26) * 1e-4, tau)]
        states += bench_cases
        for x, tau in states:
            tau = tau.copy()
            if variant == "imd":
                tau[2] = 0.0
            ref = mp.derivative(x, tau[: mp.n_inputs])
            a, b, c = np.empty(26), np.empty(26), np.empty(26)
            assert nb.derivative_full(p, x, tau, a) == 0
            assert nb.derivative_reduced(p, x, tau, b) == 0
            assert deriv_c(cptr(p), cptr(x), cptr(tau), cptr(c)) == 0
            for name, v in (("numba full", a), ("numba reduced", b), ("sympy C", c)):
                key = (variant, "derivative", name)
                worst[key] = max(worst.get(key, 0.0), err(v, ref))
            # inverse dynamics (the id3d solve): τ_b that imposes the target L̇_b components
            target = rng.normal(size=mp.n_inputs) * 50.0
            inv = mp.inverse_dynamics(x, target).tau_b
            sol = np.empty(29)
            assert nb.solve_reduced(p, x, target, target, True, sol) == 0
            out = np.empty(29)
            t3 = np.zeros(3)
            t3[: mp.n_inputs] = target
            assert inv_c(cptr(p), cptr(x), cptr(t3), cptr(out)) == 0
            for name, v in (
                ("numba reduced", sol[26:29]),
                ("sympy C", np.r_[out[26 : 26 + mp.n_inputs], [0.0] * (3 - mp.n_inputs)]),
            ):
                key = (variant, "inverse tau_b", name)
                worst[key] = max(worst.get(key, 0.0), err(v, inv))
        # the demonstration term: J_w = diag(0.05, 0.05, 0.02) kg m²; no package reference
        pj = nb.params_array(mp, (0.05, 0.05, 0.02))
        for x, tau in states[:40]:
            tau = tau.copy()
            if variant == "imd":
                tau[2] = 0.0
            a, b, c = np.empty(26), np.empty(26), np.empty(26)
            nb.derivative_full(pj, x, tau, a)
            nb.derivative_reduced(pj, x, tau, b)
            deriv_c(cptr(pj), cptr(x), cptr(tau), cptr(c))
            ref = mp.derivative(x, tau[: mp.n_inputs])
            for name, v in (
                ("numba reduced vs full", err(b, a)),
                ("sympy C vs numba full", err(c, a)),
            ):
                key = (variant, "J_w term", name)
                worst[key] = max(worst.get(key, 0.0), v)
            key = (variant, "J_w term", "(changes ẋ by, vs thesis)")
            worst[key] = max(worst.get(key, 0.0), err(a, ref))
    ok = True
    print(f"{'variant':9s} {'quantity':14s} {'form':28s} max rel. error")
    for (variant, what, name), e in worst.items():
        flag = "" if e <= 1e-10 or name.startswith("(") else "  > 1e-10!"
        ok &= flag == ""
        print(f"{variant:9s} {what:14s} {name:28s} {e:.2e}{flag}")
    print("OK: all within 1e-10 (tests/test_fast.py's bound)" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
