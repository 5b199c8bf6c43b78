"""Spike (b), issue 24: the model's equations declared ONCE in sympy; C generated from them.

Not part of the package. :data:`EQUATIONS` below is the whole model a maintainer writes: the
rows of thesis M U = N as vector equations (the table of model/spatial.py's docstring), plus
the kinematics. Everything else is generic machinery, written once for any model:

1. :func:`derive` eliminates the unknowns that enter with state-independent coefficients
   (momenta, forces, angular-momentum rates) symbolically, leaving the small system
   A(x) z = b(x) in the angular accelerations and the constraint torques (the reduced form that
   model/_core.c's model_solve has by hand), and the back-substitution for the eliminated ones;
2. :func:`generate_c` writes C for the kinematics, the entries of A and b, a generic Gaussian
   elimination and the back-substitution (common subexpressions shared, sympy's ``cse``);
3. :func:`build` compiles it (``cc -O2 -ffp-contract=off -shared``) and loads it with ctypes.

The parameter array is nb_model's: fast.py's 12-entry model spec then J_w (3), the README's
demonstration term (body-fixed rotor inertia, + R_b diag(J_w) R_bᵀ ω̇_b in (3.17)).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

import sympy as sp

HERE = Path(__file__).resolve().parent
BUILD = Path(os.environ.get("SPIKE_BUILD", "/tmp/spike_build"))

P = sp.MatrixSymbol("p", 15, 1)
X = sp.MatrixSymbol("x", 26, 1)
TAU = sp.MatrixSymbol("tau", 3, 1)  # forward: τ_b in B; inverse: the target L̇_b components


def vec(name):
    return sp.Matrix(sp.symbols(f"{name}0:3", real=True))


def cross(a, b):
    return a.cross(b)


def rot(q):
    w, x, y, z = q
    return sp.Matrix(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_rate(q, w):
    return sp.Rational(1, 2) * sp.Matrix(
        [
            -w[0] * q[1] - w[1] * q[2] - w[2] * q[3],
            w[0] * q[0] + w[1] * q[3] - w[2] * q[2],
            w[1] * q[0] + w[2] * q[1] - w[0] * q[3],
            w[2] * q[0] + w[0] * q[2] - w[1] * q[1],
        ]
    )


# ================================ the model (what a maintainer writes) ==========================


def kinematics():
    """Named kinematic quantities: each becomes one intermediate (symbol, expression) pair, so
    the derivation works on short symbols and the generated code computes each once."""
    m_b, m_r, l, I_r = P[0], P[1], P[2], P[8]
    I_b = sp.Matrix([P[5], P[6], P[7]])
    J_w = sp.Matrix([P[12], P[13], P[14]])
    xs = [X[i] for i in range(26)]
    qb = sp.Matrix(xs[6:10]) / sp.sqrt(sum(v**2 for v in xs[6:10]))
    qr = sp.Matrix(xs[19:23]) / sp.sqrt(sum(v**2 for v in xs[19:23]))
    R = rot(qb)
    L_b, L_r = sp.Matrix(xs[10:13]), sp.Matrix(xs[23:26])
    defs = {
        "q_b": qb,
        "q_r": qr,
        "R": R,
        "d": R[:, 2] * l,
        "v_b": sp.Matrix(xs[3:6]) / m_b,
        "v_r": sp.Matrix(xs[16:19]) / m_r,
        "I_bW": R * sp.diag(*I_b) * R.T,
        "J_wW": R * sp.diag(*J_w) * R.T,  # the demonstration term's inertia in W
        "w_b": R * sp.diag(*[1 / v for v in I_b]) * R.T * L_b,
        "w_r": L_r / I_r,
        "L_b": L_b,
        "L_r": L_r,
    }
    return defs


def equations(k, u, variant, inverse):
    """The rows of M U = N as expressions equal to zero, thesis (3.15)–(3.52), (4.2)–(4.5).

    ``k``: kinematic symbols by name; ``u``: unknown symbols by name."""
    m_b, m_r, r, g, I_r, D = P[0], P[1], P[3], P[4], P[8], P[9]
    g_w = sp.Matrix([0, 0, -g])
    r_w = sp.Matrix([0, 0, -r])
    e_z = sp.Matrix([0, 0, 1])
    R, d, w_b, w_r, L_b, L_r = k["R"], k["d"], k["w_b"], k["w_r"], k["L_b"], k["L_r"]
    z_b = R[:, 2]
    imd = variant == "imd"
    n_in = 2 if imd else 3
    if inverse:
        tau_b = sp.Matrix([u["tau_b"][i] if i < n_in else 0 for i in range(3)])
    else:
        tau_b = sp.Matrix([TAU[0], TAU[1], 0 if imd else TAU[2]])
    tau_w = R * tau_b
    tau_rz = u.get("tau_rz", 0)
    tau_bz = u.get("tau_bz", 0)
    Pdb, Ldb, wdb = u["Pdot_b"], u["Ldot_b"], u["wdot_b"]
    Pdr, Ldr, wdr = u["Pdot_r"], u["Ldot_r"], u["wdot_r"]
    F_b, F_r = u["F_b"], u["F_r"]
    rows = {
        "newton_b": Pdb - F_b - m_b * g_w,  # (3.15)
        "newton_r": Pdr - F_r + F_b - m_r * g_w,  # (3.16)
        "euler_b": Ldb + k["J_wW"] * wdb + cross(d, F_b) - z_b * tau_bz - tau_w,  # (3.17),(3.50)
        "euler_r": Ldr
        - cross(r_w, F_r)
        - e_z * tau_rz
        + z_b * tau_bz
        + tau_w
        + D * sp.Matrix([w_r[0], w_r[1], 0]),  # (3.39),(3.42),(3.49)
        "omega_b": k["I_bW"] * wdb - Ldb + cross(w_b, L_b),  # (3.19)
        "omega_r": I_r * wdr - Ldr + cross(w_r, L_r),  # (3.20)
        "joint": Pdb / m_b - Pdr / m_r + cross(d, wdb) - cross(w_b, cross(w_b, d)),  # (3.31)
        "rolling": Pdr / m_r - cross(r_w, wdr),  # (3.33)
    }
    if variant in ("ball_yaw", "imd"):
        rows["ball_yaw"] = sp.Matrix([wdr[2]])  # (3.41), E4
    if imd:
        rows["imd"] = sp.Matrix([z_b.dot(wdb - wdr) - z_b.dot(cross(w_b, w_b - w_r))])  # (3.48)
    if inverse:
        rows["imposed"] = sp.Matrix([Ldb[i] - TAU[i] for i in range(n_in)])  # (4.4),(4.5)
    return rows


def unknowns(variant, inverse):
    u = {
        n: vec(n)
        for n in ("Pdot_b", "Ldot_b", "wdot_b", "Pdot_r", "Ldot_r", "wdot_r", "F_b", "F_r")
    }
    if variant in ("ball_yaw", "imd"):
        u["tau_rz"] = sp.Symbol("tau_rz")
    if variant == "imd":
        u["tau_bz"] = sp.Symbol("tau_bz")
    if inverse:
        u["tau_b"] = sp.Matrix(sp.symbols(f"taub0:{2 if variant == 'imd' else 3}"))
    return u


#: the outputs: ẋ in the thesis layout, from kinematics and solved unknowns
def outputs(k, u):
    return sp.Matrix.vstack(
        k["v_b"], u["Pdot_b"], quat_rate(k["q_b"], k["w_b"]), u["Ldot_b"],
        k["v_r"], u["Pdot_r"], quat_rate(k["q_r"], k["w_r"]), u["Ldot_r"],
    )  # fmt: skip


#: the unknowns kept in the small system (the rest are eliminated symbolically)
KEPT = ("wdot_b", "wdot_r", "tau_rz", "tau_bz", "tau_b")

# ================================ generic machinery =============================================


def _symbolize(defs):
    """Replace each kinematic quantity by a matrix of fresh symbols; return (symbols, assignments)."""
    k, assign = {}, []
    for name, expr in defs.items():
        expr = sp.Matrix(expr)
        syms = sp.Matrix(expr.rows, expr.cols, lambda i, j: sp.Symbol(f"k_{name}_{i}{j}"))
        k[name] = syms
        assign += list(zip(syms, expr, strict=True))
    return k, assign


def derive(variant, inverse=False):
    """(assignments, A, b, kept symbols, back-substitution, outputs) of one variant."""
    k, kin_assign = _symbolize(kinematics())
    u = unknowns(variant, inverse)
    rows = equations(k, u, variant, inverse)
    all_rows = [e for m in rows.values() for e in m]
    kept = [s for n in KEPT if n in u for s in sp.Matrix([u[n]])]
    elim = [s for n in u if n not in KEPT for s in u[n]]
    state_syms = {s for m in k.values() for s in m} | set(TAU)
    # rows whose coefficients of the eliminated unknowns are state-independent determine them
    J = sp.Matrix(all_rows).jacobian(elim)
    simple = [i for i in range(len(all_rows)) if not (J.row(i).free_symbols & state_syms)]
    chosen, basis = [], sp.zeros(0, len(elim))
    for i in simple:  # a full-rank choice, greedily
        trial = basis.col_join(J.row(i))
        if trial.rank() > basis.rows:
            chosen.append(i)
            basis = trial
        if basis.rows == len(elim):
            break
    assert basis.rows == len(elim), "cannot eliminate the declared unknowns"
    sol = sp.solve([all_rows[i] for i in chosen], elim, dict=True)[0]
    reduced = [sp.expand(all_rows[i].subs(sol)) for i in range(len(all_rows)) if i not in chosen]
    A, b = sp.linear_eq_to_matrix(reduced, kept)
    back = {s: sol[s] for s in elim}
    out = outputs(k, u).subs(back)
    extra = sp.Matrix([u["tau_b"][i] for i in range(len(u["tau_b"]))]) if inverse else None
    return kin_assign, A, b, kept, out, extra


C_HEAD = r"""/* GENERATED by tools/spikes/sym_model.py from its EQUATIONS: do not edit. */
#include <math.h>
static int gauss(double *A, double *b, int n) {
    for (int k = 0; k < n; k++) {
        int p = k; double best = fabs(A[k * n + k]);
        for (int i = k + 1; i < n; i++) if (fabs(A[i * n + k]) > best) { best = fabs(A[i * n + k]); p = i; }
        if (!(best > 0.0) || !isfinite(best)) return -1;
        if (p != k) {
            for (int j = 0; j < n; j++) { double t = A[k * n + j]; A[k * n + j] = A[p * n + j]; A[p * n + j] = t; }
            double t = b[k]; b[k] = b[p]; b[p] = t;
        }
        for (int i = k + 1; i < n; i++) {
            double f = A[i * n + k] / A[k * n + k];
            if (f == 0.0) continue;
            for (int j = k + 1; j < n; j++) A[i * n + j] -= f * A[k * n + j];
            b[i] -= f * b[k];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (int j = i + 1; j < n; j++) s -= A[i * n + j] * b[j];
        b[i] = s / A[i * n + i];
        if (!isfinite(b[i])) return -1;
    }
    return 0;
}
"""


def generate_c(name, derived):
    kin_assign, A, b, kept, out, extra = derived
    n = len(kept)
    lines = [f"int {name}(const double *p, const double *x, const double *tau, double *out) {{"]
    # the kinematics from x and p, then the entries of A and b from the kinematic symbols
    repl, red = sp.cse([e for _, e in kin_assign], symbols=sp.numbered_symbols("t"))
    for s, e in repl:
        lines.append(f"    const double {s} = {sp.ccode(e)};")
    for (s, _), e in zip(kin_assign, red, strict=True):
        lines.append(f"    const double {s} = {sp.ccode(e)};")
    entries = [A[i, j] for i in range(n) for j in range(n)] + list(b)
    repl, red = sp.cse(entries, symbols=sp.numbered_symbols("a"))
    for s, e in repl:
        lines.append(f"    const double {s} = {sp.ccode(e)};")
    lines.append(f"    double A[{n * n}], z[{n}];")
    for i, e in enumerate(red[: n * n]):
        lines.append(f"    A[{i}] = {sp.ccode(e)};")
    for i, e in enumerate(red[n * n :]):
        lines.append(f"    z[{i}] = {sp.ccode(e)};")
    lines.append(f"    if (gauss(A, z, {n}) != 0) return -1;")
    for i, s in enumerate(kept):
        lines.append(f"    const double {s} = z[{i}];")
    results = list(out) + (list(extra) if extra is not None else [])
    repl2, red2 = sp.cse(results, symbols=sp.numbered_symbols("s"))
    for s, e in repl2:
        lines.append(f"    const double {s} = {sp.ccode(e)};")
    for i, e in enumerate(red2):
        lines.append(f"    out[{i}] = {sp.ccode(e)};")
    lines.append("    return 0;\n}")
    return "\n".join(lines)


FUNCTIONS = (
    ("deriv_ball_yaw", "ball_yaw", False),
    ("deriv_imd", "imd", False),
    ("inverse_ball_yaw", "ball_yaw", True),
    ("inverse_imd", "imd", True),
)


def generate(functions=FUNCTIONS):
    """The C source of all ``functions`` and the time each derivation took (s)."""
    parts, times = [C_HEAD], {}
    for name, variant, inverse in functions:
        t0 = time.perf_counter()
        parts.append(generate_c(name, derive(variant, inverse)))
        times[name] = time.perf_counter() - t0
    return "\n\n".join(parts) + "\n", times


def cached_source() -> str:
    """:func:`generate`'s source, kept in BUILD under the hash of this file (a re-derivation
    only when the equations or the generator change)."""
    tag = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:12]
    path = BUILD / f"generated_{tag}.c"
    if not path.exists():
        BUILD.mkdir(parents=True, exist_ok=True)
        path.write_text(generate()[0])
    return path.read_text()


def build(source: str, cc="cc"):
    """Compile ``source`` to a shared library (cached by content hash); (path, seconds)."""
    BUILD.mkdir(parents=True, exist_ok=True)
    tag = hashlib.sha256(source.encode()).hexdigest()[:12]
    c, so = BUILD / f"sym_{tag}.c", BUILD / f"sym_{tag}.so"
    t0 = time.perf_counter()
    if not so.exists():
        c.write_text(source)
        subprocess.run(
            [cc, "-O2", "-ffp-contract=off", "-fPIC", "-shared", str(c), "-o", str(so), "-lm"],
            check=True,
        )
    return so, time.perf_counter() - t0


def load(so):
    lib = ctypes.CDLL(str(so))
    ptr = ctypes.POINTER(ctypes.c_double)
    for name, _, _ in FUNCTIONS:
        f = getattr(lib, name)
        f.argtypes = [ptr, ptr, ptr, ptr]
        f.restype = ctypes.c_int
    return lib


if __name__ == "__main__":
    t0 = time.perf_counter()
    src, times = generate()
    t1 = time.perf_counter()
    so, t_cc = build(src)
    (HERE / "generated_core.c").write_text(src)  # for reading; the build uses BUILD's copy
    print(
        f"derive+codegen {t1 - t0:.1f} s {times}, compile {t_cc:.2f} s, {len(src.splitlines())} lines -> {so}"
    )
    sys.exit(0)
