"""Issue 24 spikes, side by side in ONE run: µs per derivative call and ratios to an RK4 mj_step.

    /tmp/spikevenv/bin/python tools/spikes/bench.py [--json out.json]

Same states for every row: validation.checks.random_states(variant, rng(7), 5), the states of
``ballbot bench``; each figure the median over the states of the best of 5 batches (the
machine is shared: quote the ratios). mj_step from the same state as validation/bench.py's
step_costs does it (its _best_steps: each batch restarts at the state and steps on).

Rows per variant (forward derivative, ẋ of the 26-state thesis layout):
  python            SpatialModel(..., "python").derivative  (the readable path)
  C API             SpatialModel(..., "compiled").derivative  (model/fast.py + model/_core.c)
  C raw             fast.compiled.derivative(spec, x, tau, out), no argument checks
  C in C loop       model/_core.c's parse+kinematics+model_solve in a C loop (core_harness.c)
  numba red. py     nb_model.derivative_reduced called from Python (dispatcher)
  numba full py     nb_model.derivative_full (whole M U = N, LAPACK) from Python
  numba red. njit   the same inside an njit loop (as an njit RK45 would call it)
  numba full njit
  sympy C ctypes    sym_model's generated C through ctypes from Python
  sympy C njit      the same function called from an njit loop (numba's ctypes support)
  sympy C C loop    the same function in a C loop
and the inverse dynamics of the id3d controller (the augmented solve) in the compiled loops.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import mujoco  # noqa: E402
import nb_model as nb  # noqa: E402
import sym_model as sm  # noqa: E402
from numba import njit  # noqa: E402

from ballbot.mjcf import build_model, state_map  # noqa: E402
from ballbot.mjcf.plant import INTEGRATOR_NAMES  # noqa: E402
from ballbot.model import SpatialModel, fast  # noqa: E402
from ballbot.validation.bench import _best_of, _best_steps  # noqa: E402
from ballbot.validation.checks import random_states  # noqa: E402

REPO = HERE.parent.parent
PTR = ctypes.POINTER(ctypes.c_double)


def cptr(a):
    return a.ctypes.data_as(PTR)


def build_harness():
    out = sm.BUILD / "harness.so"
    inc = sysconfig.get_paths()["include"]
    src = HERE / "core_harness.c"
    if not out.exists() or out.stat().st_mtime < max(
        src.stat().st_mtime, (REPO / "model/_core.c").stat().st_mtime
    ):
        sm.BUILD.mkdir(parents=True, exist_ok=True)
        subprocess.run(
            ["cc", "-O2", "-ffp-contract=off", "-fPIC", "-shared", f"-I{inc}", f"-I{REPO / 'model'}",
             str(src), "-o", str(out)],
            check=True,
        )  # fmt: skip
    lib = ctypes.CDLL(str(out))
    for name in ("core_loop", "core_inverse_loop"):
        getattr(lib, name).argtypes = [PTR, PTR, PTR, PTR, ctypes.c_long]
    lib.fn_loop.argtypes = [ctypes.c_void_p, PTR, PTR, PTR, PTR, ctypes.c_long]
    return lib


def njit_caller(cfunc_addr):
    """An njit loop calling a generated C function by address (how an njit integrator would)."""
    proto = ctypes.CFUNCTYPE(
        ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p
    )
    f = proto(cfunc_addr)

    @njit
    def loop(p, x, tau, out, n):
        s = 0
        for _ in range(n):
            s |= f(p.ctypes.data, x.ctypes.data, tau.ctypes.data, out.ctypes.data)
        return s

    return loop


def per_call(loop_fn, n):
    """Best mean time (s) per inner call of a compiled loop running ``n`` calls."""
    return _best_of(loop_fn, 5, 1) / n


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", type=Path)
    ap.add_argument("--number", type=int, default=2000, help="Python-level calls per batch")
    ap.add_argument("--inner", type=int, default=20000, help="calls per compiled loop")
    args = ap.parse_args()
    N, K = args.number, args.inner

    lib = sm.load(sm.build(sm.cached_source())[0])
    harness = build_harness()
    results = {}
    for variant in ("ball_yaw", "imd"):
        mc0, cases = random_states(variant, np.random.default_rng(7), 5)
        mp = SpatialModel(mc0.params, variant, "python")
        mc = SpatialModel(mc0.params, variant, "compiled")
        p = nb.params_array(mp)
        spec = np.ascontiguousarray(mc.spec)
        core = fast.compiled
        gen = getattr(lib, f"deriv_{variant}")
        gen_addr = ctypes.cast(gen, ctypes.c_void_p).value
        gen_inv = getattr(lib, f"inverse_{variant}")
        gen_inv_addr = ctypes.cast(gen_inv, ctypes.c_void_p).value
        sym_njit = njit_caller(gen_addr)
        mj = build_model(None, variant)
        smap = state_map(mj)
        data = mujoco.MjData(mj)
        rows: dict[str, list[float]] = {}

        def add(name, seconds):
            rows.setdefault(name, []).append(1e6 * seconds)

        for x, tau in cases:
            x = np.ascontiguousarray(x)
            tau = tau.copy()
            if variant == "imd":
                tau[2] = 0.0
            t_in = tau[: mp.n_inputs].copy()
            out = np.empty(29)
            o26 = np.empty(26)
            target = np.array([12.0, -7.0, 3.0])
            # warm every compiled path once (numba compiles or loads here, untimed)
            nb.derivative_reduced(p, x, tau, o26)
            nb.derivative_full(p, x, tau, o26)
            nb.loop_reduced(p, x, tau, o26, 1)
            nb.loop_full(p, x, tau, o26, 1)
            nb.loop_inverse(p, x, target, out, 1)
            sym_njit(p, x, tau, o26, 1)
            add("python", _best_of(lambda: mp.derivative(x, t_in), 5, max(1, N // 20)))
            add("C API (SpatialModel compiled)", _best_of(lambda: mc.derivative(x, t_in), 5, N))
            add(
                "C raw (fast.compiled.derivative)",
                _best_of(lambda: core.derivative(spec, x, tau, o26), 5, N),
            )
            add(
                "C in C loop",
                per_call(
                    lambda: harness.core_loop(cptr(spec), cptr(x), cptr(tau), cptr(o26), K), K
                ),
            )
            add(
                "numba reduced, from Python",
                _best_of(lambda: nb.derivative_reduced(p, x, tau, o26), 5, N),
            )
            add(
                "numba full M U = N, from Python",
                _best_of(lambda: nb.derivative_full(p, x, tau, o26), 5, N),
            )
            add(
                "numba reduced, in njit loop",
                per_call(lambda: nb.loop_reduced(p, x, tau, o26, K), K),
            )
            add(
                "numba full M U = N, in njit loop",
                per_call(lambda: nb.loop_full(p, x, tau, o26, K // 4), K // 4),
            )
            add(
                "sympy C, ctypes from Python",
                _best_of(lambda: gen(cptr(p), cptr(x), cptr(tau), cptr(o26)), 5, N),
            )
            add("sympy C, in njit loop", per_call(lambda: sym_njit(p, x, tau, o26, K), K))
            add(
                "sympy C, in C loop",
                per_call(
                    lambda: harness.fn_loop(gen_addr, cptr(p), cptr(x), cptr(tau), cptr(o26), K), K
                ),
            )
            # inverse dynamics (id3d's solve), compiled loops only
            add(
                "inverse: C in C loop",
                per_call(
                    lambda: harness.core_inverse_loop(
                        cptr(spec), cptr(x), cptr(target), cptr(out), K
                    ),
                    K,
                ),
            )
            add(
                "inverse: numba reduced, in njit loop",
                per_call(lambda: nb.loop_inverse(p, x, target, out, K), K),
            )
            add(
                "inverse: sympy C, in C loop",
                per_call(
                    lambda: harness.fn_loop(
                        gen_inv_addr, cptr(p), cptr(x), cptr(target), cptr(out), K
                    ),
                    K,
                ),
            )
            add(
                "inverse: python (SpatialModel.inverse_dynamics)",
                _best_of(lambda: mp.inverse_dynamics(x, target[: mp.n_inputs]), 5, max(1, N // 20)),
            )
            start = (*smap.from_thesis(x), smap.ctrl(tau))
            add("mj_step", _best_steps(mj, data, 5, N, start))
        med = {k: float(np.median(v)) for k, v in rows.items()}
        results[variant] = {
            "mujoco_integrator": INTEGRATOR_NAMES[int(mj.opt.integrator)],
            "us": med,
            "over_mj_step": {k: v / med["mj_step"] for k, v in med.items()},
            "over_C_in_C_loop": {k: v / med["C in C loop"] for k, v in med.items()},
        }
    names = list(results["ball_yaw"]["us"])
    print(
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus; "
        f"numpy {np.__version__}, numba {__import__('numba').__version__}, mujoco {mujoco.__version__}"
    )
    print(f"mj_step integrator: {results['ball_yaw']['mujoco_integrator']}")
    print(
        f"{'':48s} {'ball_yaw µs':>11s} {'×mj_step':>9s} {'×C loop':>8s}   {'imd µs':>8s} {'×mj_step':>9s} {'×C loop':>8s}"
    )
    for n in names:
        cells = []
        for v in ("ball_yaw", "imd"):
            r = results[v]
            cells.append(
                f"{r['us'][n]:11.3f} {r['over_mj_step'][n]:9.4f} {r['over_C_in_C_loop'][n]:8.2f}"
            )
        print(f"{n:48s} {cells[0]}   {cells[1]}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
