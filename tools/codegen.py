"""Generate the compiled path's model functions from the one declaration, model/equations.py
(docs/design.md §8.1).

    .venv/bin/python tools/codegen.py            # write model/_generated.h
    .venv/bin/python tools/codegen.py --check    # exit 1 if the committed file is not what
                                                 # the declaration gives (tests/test_codegen.py)

The declaration is evaluated with sympy symbols (:class:`Symbolic`, the algebra of
model/equations.py). For each structure (free, ball_yaw, imd), forward and inverse:

1. the unknowns whose coefficients do not depend on the state (momenta, forces, L̇) are
   eliminated as the declaration's ``ELIMINATION`` says: each row solved for its unknown, in
   order, and substituted into the rest;
2. what is left is A(x) z = b(x) in the angular accelerations and the constraint (and, in
   inverse dynamics, the input) torques: 6–10 unknowns instead of M U = N's 24–28;
3. C is written for the entries of A and b (common subexpressions shared, sympy's ``cse``), a
   Gaussian elimination with partial pivoting, and the back-substitution of every unknown of
   U, in model/equations.py's layout (its offsets and sizes as #defines for _core.c).

The kinematics (:func:`ballbot.model.equations.kinematics`, into ``_core.c``'s ``Kin``), the
energy, the constraint residuals and what the reset projection needs (the velocity
constraints' Jacobian, the mass metric and its inverse) are generated the same way. The output
depends only on the declaration, this file and sympy's version (pinned in pyproject.toml's dev
extra): it is committed, and regenerated to check.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import sympy as sp

from ballbot.mjcf import mapping
from ballbot.model import controllers, laws, references, trace  # noqa: F401  (registers the laws)
from ballbot.model import equations as EQ
from ballbot.model import state as S

ROOT = Path(__file__).resolve().parents[1]
TARGET = ROOT / "model" / "_generated.h"
LAWS_TARGET = ROOT / "model" / "_laws.h"
MAP_TARGET = ROOT / "mjcf" / "_map.h"

# The C names of what the generated functions read: the model (_core.c's Model), the
# kinematics (its Kin, row-major 3 × 3 matrices) and the given torques or targets.
PARAMS = {  # the fields of the generated Model, by model/equations.py's MODEL_SPEC
    name: tuple(sp.Symbol(f"m->{name}[{i}]") for i in range(size))
    if size > 1
    else sp.Symbol(f"m->{name}")
    for name, size in EQ.MODEL_SPEC
    if name not in EQ.FLAGS
}
KIN_FIELDS = {  # model/equations.py's name -> (the field of Kin, its size)
    "q_b": ("q_b", 4),
    "q_r": ("q_r", 4),
    "R_b": ("R", 9),
    "d_b": ("d", 3),
    "v_b": ("v_b", 3),
    "v_r": ("v_r", 3),
    "w_b": ("w_b", 3),
    "w_r": ("w_r", 3),
    "I_bw": ("Iw", 9),
    "L_b": ("L_b", 3),
    "L_r": ("L_r", 3),
    "J_dw": ("Jdw", 9),
}
#: the unknowns kept in the reduced system; the others are eliminated
KEPT = ("wdot_b", "wdot_r", "tau_rz", "tau_bz", "tau_b")
#: the kinematics the drive adds (model/drive.py): computed, and solved with, only when the
#: model has a drive; without one the solves are the thesis's own (the drive's terms dropped
#: symbolically, so the arithmetic is the same as before the drive existed)
DRIVE_KIN = ("J_dw",)


class Symbolic:
    """model/equations.py's algebra over sympy: 3-vectors are 3 × 1 matrices."""

    @staticmethod
    def vec(*items):
        return sp.Matrix(items)

    @staticmethod
    def part(x, where):
        return sp.Matrix(x[where])

    @staticmethod
    def column(A, j):
        return A[:, j]

    @staticmethod
    def diag(*items):
        return sp.diag(*items)

    @staticmethod
    def matrix3(*items):
        return sp.Matrix(3, 3, items)

    @staticmethod
    def transpose(A):
        return A.T

    @staticmethod
    def cross(u, v):
        return u.cross(v)

    @staticmethod
    def dot(u, v):
        return u.dot(v)

    @staticmethod
    def norm(v):
        return sp.sqrt(sum(c**2 for c in v))

    @staticmethod
    def normalize(q):
        return q / Symbolic.norm(q)

    @staticmethod
    def rotation(q):  # model/quaternion.py's to_matrix, scalar first
        w, x, y, z = q
        return sp.Matrix(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )


A = Symbolic()


def _kin_symbols() -> dict[str, sp.Matrix]:
    """The kinematics as the C fields that hold them."""
    out = {}
    for name, (field, size) in KIN_FIELDS.items():
        cells = [sp.Symbol(f"k->{field}[{i}]") for i in range(size)]
        out[name] = sp.Matrix(3, 3, cells) if size == 9 else sp.Matrix(cells)
    return out


def _state_symbols() -> list[sp.Symbol]:
    """The state x (3.13) as the C array that holds it."""
    return [sp.Symbol(f"x[{i}]") for i in range(S.STATE_SIZE)]


def _velocity_jacobian(structure: str) -> tuple[list[sp.Symbol], sp.Matrix]:
    """The velocities' symbols v[0..11] and J with J v = 0 the velocity constraints."""
    k = _kin_symbols()
    vs, vectors = _vector_symbols("v")
    v = dict(zip(EQ.VELOCITIES, vectors, strict=True))
    rows = EQ.velocity_constraints(A, PARAMS, k["d_b"], k["R_b"][:, 2], v, structure)
    return vs, sp.Matrix([e for r in rows.values() for e in _flat(r)]).jacobian(vs)


def _flat(value) -> list:
    return list(value) if isinstance(value, sp.MatrixBase) else [sp.sympify(value)]


def _without_drive(rows: dict) -> dict:
    """The rows with the drive's kinematics set to zero (a model without a drive)."""
    k = _kin_symbols()
    zero = {c: 0 for name in DRIVE_KIN for c in k[name]}
    return {n: (v.subs(zero) if isinstance(v, sp.MatrixBase) else sp.sympify(v).subs(zero))
            for n, v in rows.items()}  # fmt: skip


def derive(structure: str, inverse: bool, drive: bool = True):
    """(A, b, kept symbols, U's expressions in them) of one structure's reduced system, with the
    drive's terms (``drive``) or without them."""
    layout = EQ.unknowns(structure, inverse)
    u, order = {}, []
    for name, size in layout:
        syms = [sp.Symbol(f"u_{name}_{i}") for i in range(size)]
        u[name] = syms[0] if size == 1 else sp.Matrix(syms)
        order += syms
    given = [sp.Symbol(f"in[{i}]") for i in range(3)]
    k = _kin_symbols()
    named = EQ.rows(A, PARAMS, k, u, structure, inverse, given)
    if not drive:
        named = _without_drive(named)
    state = {s for m in k.values() for s in m} | set(given)
    back: dict[sp.Symbol, sp.Expr] = {}
    for row_name, unknown in EQ.ELIMINATION:  # each row solved for its unknown, in order
        row = sp.Matrix(_flat(named.pop(row_name))).subs(back)
        target = sp.Matrix(_flat(u[unknown]))
        C = row.jacobian(target)
        assert not (C.free_symbols & state), f"{row_name}: its {unknown} depends on the state"
        rest = row - C * target
        assert not (rest.free_symbols & set(target)), f"{row_name} is not linear in {unknown}"
        solved = C.LUsolve(-rest)
        back.update({t: v for t, v in zip(target, solved, strict=True)})
        back = {t: v.subs(back) for t, v in back.items()}
    kept = [s for name, _ in layout if name in KEPT for s in _flat(u[name])]
    assert set(kept) | set(back) == set(order), (structure, inverse)
    # not expanded: the rows keep their structure (expanding them into sums of monomials costs
    # accuracy where the terms cancel)
    reduced = sp.Matrix([e for v in named.values() for e in _flat(v)]).subs(back)
    assert reduced.rows == len(kept), (structure, inverse, reduced.rows, len(kept))
    Am = reduced.jacobian(kept)  # the rows are linear in the kept unknowns
    bm = -reduced.subs({s: 0 for s in kept})
    U = [back.get(s, s) for s in order]
    return Am, bm, kept, U


def _c(expr) -> str:
    return sp.ccode(expr)


def _assignments(exprs, prefix):
    """cse of ``exprs``: C declarations of the shared subexpressions, and the reduced ones."""
    repl, reduced = sp.cse(list(exprs), symbols=sp.numbered_symbols(prefix), optimizations="basic")
    return [f"    const double {s} = {_c(e)};" for s, e in repl], reduced


def solve_function(structure: str, inverse: bool, drive: bool = False) -> str:
    Am, bm, kept, U = derive(structure, inverse, drive)
    n = len(kept)
    name = f"gen_solve_{structure}{'_inverse' if inverse else ''}{'_drive' if drive else ''}"
    what = "inverse dynamics: the targets of L̇_b" if inverse else "forward: τ_b in B"
    what += ", with the drive's inertia" if drive else ""
    lines = [
        f"/* {structure}, {what}; U in model/equations.py's layout ({len(U)} entries) */",
        f"static int {name}(const Model *m, const Kin *k, const double *in, double *U) {{",
    ]
    decl, reduced = _assignments([*Am, *bm], "a")
    lines += decl
    lines.append(f"    double A[{n * n}], z[{n}];")
    lines += [f"    A[{i}] = {_c(e)};" for i, e in enumerate(reduced[: n * n])]
    lines += [f"    z[{i}] = {_c(e)};" for i, e in enumerate(reduced[n * n :])]
    lines.append(f"    if (lu_solve(A, z, {n}) != 0) return -1; /* _core.c's, partial pivoting */")
    subs = {s: sp.Symbol(f"z[{i}]") for i, s in enumerate(kept)}
    decl, reduced = _assignments([e.subs(subs) for e in U], "s")
    lines += decl
    lines += [f"    U[{i}] = {_c(e)};" for i, e in enumerate(reduced)]
    lines.append("    return 0;\n}")
    return "\n".join(lines)


#: the Model's flag that selects each structure's solves (model/equations.py's STRUCTURES, each a
#: superset of the one before: the first whose flag is set, from the end)
STRUCTURE_FLAG = {"free": None, "ball_yaw": "ball_yaw", "imd": "imd"}


def dispatch_function() -> str:
    """``gen_solve``: the model's own solve, by its structure, inverse or forward, and with the
    drive's terms or without them."""
    lines = [
        "/* the solve of the model's structure (inverse: the targets of L̇_b in ``in``), with the",
        " * drive's terms when it has a drive */",
        "static int gen_solve(const Model *m, const Kin *k, const double *in, int inverse, "
        "double *U) {",
    ]
    for structure in reversed(EQ.STRUCTURES):
        name, flag = f"gen_solve_{structure}", STRUCTURE_FLAG[structure]
        indent = "        " if flag else "    "
        body = [
            f"{indent}if (m->drive)",
            f"{indent}    return inverse ? {name}_inverse_drive(m, k, in, U) : "
            f"{name}_drive(m, k, in, U);",
            f"{indent}return inverse ? {name}_inverse(m, k, in, U) : {name}(m, k, in, U);",
        ]
        lines += [f"    if (m->{flag}) {{", *body, "    }"] if flag else body
    lines.append("}")
    return "\n".join(lines)


def kinematics_function(drive: bool = False) -> str:
    """The kinematics of a state x without the drive's (``drive``: only the drive's, from the
    rest of them: the Model has a drive)."""
    x = _state_symbols()
    kin = EQ.kinematics(A, PARAMS, x)
    exprs, targets = [], []
    for name, (field, size) in KIN_FIELDS.items():
        if (name in DRIVE_KIN) != drive:
            continue
        value = kin[name]
        cells = [value[i, j] for i in range(3) for j in range(3)] if size == 9 else list(value)
        exprs += cells
        targets += [f"k->{field}[{i}]" for i in range(size)]
    decl, reduced = _assignments(exprs, "t")
    name, what = (("gen_drive_kinematics", "the drive's kinematics") if drive else
                  ("gen_kinematics", "kinematics, but the drive's,"))  # fmt: skip
    lines = [
        f"/* model/equations.py's {what} of a state x (26) */",
        f"static void {name}(const Model *m, const double *x, Kin *k) {{",
        *decl,
        *[f"    {t} = {_c(e)};" for t, e in zip(targets, reduced, strict=True)],
        "}",
    ]
    return "\n".join(lines)


def energy_function(drive: bool = False) -> str:
    x = _state_symbols()
    energy = {"E": EQ.energy(A, PARAMS, _kin_symbols(), x)}
    (value,) = (energy if drive else _without_drive(energy)).values()
    decl, (value,) = _assignments([value], "e")
    name = "gen_energy_drive" if drive else "gen_energy"
    return "\n".join([
        "/* model/equations.py's energy of a state x at its kinematics k (J)"
        + (", the drive's wheels included */" if drive else " */"),
        f"static double {name}(const Model *m, const double *x, const Kin *k) {{",
        *decl,
        f"    return {_c(value)};",
        "}",
    ])  # fmt: skip


def _max_abs(items: list[str]) -> str:
    out = f"fabs({items[0]})"
    for item in items[1:]:
        out = f"fmax({out}, fabs({item}))"
    return out


def residuals_function(structure: str) -> str:
    x = _state_symbols()
    left = EQ.residuals(A, PARAMS, _kin_symbols(), x, structure)
    groups = [_flat(left[name]) for name in EQ.RESIDUALS]
    decl, reduced = _assignments([e for g in groups for e in g], "r")
    lines = [
        f"/* {structure}: model/equations.py's residuals, the largest |component| of each, in "
        "RESIDUALS order */",
        f"static void gen_residuals_{structure}(const Model *m, const double *x, const Kin *k, "
        "double *out) {",
        *decl,
    ]
    at = 0
    for i, g in enumerate(groups):
        cells = reduced[at : at + len(g)]
        value = "0.0" if all(e == 0 for e in cells) else _max_abs([_c(e) for e in cells])
        lines.append(f"    out[{i}] = {value};")
        at += len(g)
    lines.append("}")
    return "\n".join(lines)


def _vector_symbols(name: str) -> tuple[list[sp.Symbol], list[sp.Matrix]]:
    """12 symbols ``name[0..11]`` and their four 3-vectors."""
    syms = [sp.Symbol(f"{name}[{i}]") for i in range(12)]
    return syms, [sp.Matrix(syms[3 * i : 3 * i + 3]) for i in range(4)]


def _matrix_function(signature: str, comment: str, entries: list, out: str) -> str:
    decl, reduced = _assignments(entries, "j")
    return "\n".join([
        f"/* {comment} */",
        f"static void {signature} {{",
        *decl,
        *[f"    {out}[{i}] = {_c(e)};" for i, e in enumerate(reduced)],
        "}",
    ])  # fmt: skip


def projection_function(structure: str) -> str:
    """The pieces of the reset projection's v − M⁻¹Jᵀ (J M⁻¹Jᵀ)⁻¹ J v, formed symbolically
    (the metric is block-diagonal and J sparse: most of a numeric product would be zeros): J,
    M⁻¹ Jᵀ and J M⁻¹ Jᵀ."""
    k = _kin_symbols()
    _, J = _velocity_jacobian(structure)
    ps, (P_b, L_b, P_r, L_r) = _vector_symbols("p")
    vel = EQ.velocities(A, PARAMS, k["R_b"], P_b, L_b, P_r, L_r)
    Minv = sp.Matrix([e for name in EQ.VELOCITIES for e in vel[name]]).jacobian(ps)
    MJt = Minv * J.T
    JMJt = J * MJt
    n = J.rows
    decl, reduced = _assignments([*J, *MJt, *JMJt], "j")
    out = [f"J[{i}]" for i in range(12 * n)] + [f"MJt[{i}]" for i in range(12 * n)]
    out += [f"A[{i}]" for i in range(n * n)]
    return "\n".join([
        f"/* {structure}: the reset projection's J ({n} × 12: the velocity constraints, J v = 0), "
        f"M⁻¹ Jᵀ (12 × {n}) and J M⁻¹ Jᵀ ({n} × {n}), row-major */",
        f"static void gen_projection_{structure}(const Model *m, const Kin *k, double *J, "
        "double *MJt, double *A) {",
        *decl,
        *[f"    {o} = {_c(e)};" for o, e in zip(out, reduced, strict=True)],
        "}",
    ])  # fmt: skip


def momenta_function() -> str:
    k = _kin_symbols()
    _, (v_b, w_b, v_r, w_r) = _vector_symbols("v")
    mom = EQ.momenta(A, PARAMS, k["R_b"], v_b, w_b, v_r, w_r)
    return _matrix_function(
        "gen_momenta(const Model *m, const Kin *k, const double *v, double *P)",
        "the momenta [P_b, L_b, P_r, L_r] of the velocities v (reads k->R only)",
        [e for name in EQ.MOMENTA for e in mom[name]], "P",
    )  # fmt: skip


def positions_function() -> str:
    """The reset projection's positions (model/equations.py's grounded_positions)."""
    x = _state_symbols()
    k = _kin_symbols()
    out = EQ.grounded_positions(A, PARAMS, sp.Matrix(x[S.P_B]), sp.Matrix(x[S.P_R]), k["d_b"])
    # the body's from the ball's as written (p_r + its lever): the joint then holds to the last
    # bit, as when the sum is formed in C, not to the round-off of two separate expressions
    lever = out["p_b"] - out["p_r"]
    body = [sp.Symbol(f"out[{i}]") + lever[i] for i in range(3)]
    return _matrix_function(
        "gen_grounded_positions(const Model *m, const double *x, const Kin *k, double *out)",
        "the ball on the ground and the body on the joint, the horizontal centre of mass kept: "
        "out = [p_r, p_b] (reads x's positions and k->d only)",
        [*out["p_r"], *body], "out",
    )  # fmt: skip


def velocities_function() -> str:
    """A consistent state's linear velocities (model/equations.py's consistent_velocities)."""
    d = sp.Matrix([sp.Symbol(f"d[{i}]") for i in range(3)])
    w_b = sp.Matrix([sp.Symbol(f"w_b[{i}]") for i in range(3)])
    w_r = sp.Matrix([sp.Symbol(f"w_r[{i}]") for i in range(3)])
    v = EQ.consistent_velocities(A, PARAMS, d, w_b, w_r)
    return _matrix_function(
        "gen_consistent_velocities(const Model *m, const double *d, const double *w_b, "
        "const double *w_r, double *v)",
        "v = [v_b, v_r] by the joint and rolling at the rates w_b, w_r (d: the joint's lever)",
        [*v["v_b"], *v["v_r"]], "v",
    )  # fmt: skip


HEAD = f"""\
/* GENERATED by tools/codegen.py from model/equations.py (sympy {sp.__version__}): do not edit.
 * Regenerate with `.venv/bin/python tools/codegen.py`; tests/test_codegen.py checks that this
 * file is what the declaration gives. It calls the generic numerics of model/_numerics.h
 * (lu_solve); model/_model.h includes it. */
#ifndef BALLBOT_GENERATED_H
#define BALLBOT_GENERATED_H
#include "_numerics.h"

"""


def layout_defines() -> str:
    """U's offsets (the same in every structure up to the compensator and input torques) and the
    number of velocity constraints of each structure, for _core.c's unpacking and buffers."""
    lines = ["/* U's layout (model/equations.py's unknowns) and the velocity constraints' count */"]
    at = 0
    for name, size in EQ.BASE_UNKNOWNS:
        lines.append(f"#define GEN_U_{name} {at}")
        at += size
    lines.append(f"#define GEN_U_BASE {at}")
    sizes = [sum(n for _, n in EQ.unknowns(s, inv)) for s in EQ.STRUCTURES for inv in (False, True)]
    lines.append(f"#define GEN_U_MAX {max(sizes)}")
    counts = {}
    for structure in EQ.STRUCTURES:
        counts[structure] = _velocity_jacobian(structure)[1].rows
        lines.append(f"#define GEN_N_CONSTRAINTS_{structure} {counts[structure]}")
    lines.append(f"#define GEN_N_CONSTRAINTS_MAX {max(counts.values())}")
    return "\n".join(lines)


def model_struct() -> str:
    """The C ``Model`` of model/equations.py's MODEL_SPEC and the function that unpacks it."""
    fields, parse, at = [], [], 0
    for name, size in EQ.MODEL_SPEC:
        if name in EQ.FLAGS:
            parse.append(f"    m->{name} = p[{at}] != 0.0;")
        elif size == 1:
            fields.append(name)
            parse.append(f"    m->{name} = p[{at}];")
        else:
            fields.append(f"{name}[{size}]")
            parse += [f"    m->{name}[{i}] = p[{at + i}];" for i in range(size)]
        at += size
    return "\n".join([
        "/* the model spec (model/equations.py's MODEL_SPEC), as model/fast.py packs it */",
        f"#define MODEL_SIZE {at}",
        "",
        "typedef struct {",
        f"    double {', '.join(fields)};",
        f"    int {', '.join(EQ.FLAGS)}, n_in, drive; /* n_in: the actuated torques (2 for the "
        "IMD); drive: J_d is not zero */",
        "} Model;",
        "",
        "static void model_parse(const double *p, Model *m) {",
        *parse,
        "    m->n_in = m->imd ? 2 : 3;",
        "    m->drive = 0; /* a drive: any J_d entry not zero (model/drive.py) */",
        "    for (int i = 0; i < 9; i++) m->drive |= m->J_d[i] != 0.0;",
        "}",
    ])  # fmt: skip


#: the kinematics' C struct, its fields those of KIN_FIELDS
KIN = "\n".join([
    "/* model/equations.py's kinematics (row-major 3 × 3 matrices) */",
    "typedef struct {",
    "    double " + ", ".join(f"{f}[{n}]" for f, n in KIN_FIELDS.values()) + ";",
    "} Kin;",
])  # fmt: skip


def generate() -> str:
    parts = [HEAD, layout_defines(), model_struct(), KIN, kinematics_function(),
             kinematics_function(drive=True), energy_function(), energy_function(drive=True),
             momenta_function(),
             positions_function(), velocities_function()]  # fmt: skip
    for structure in EQ.STRUCTURES:
        parts.append(residuals_function(structure))
        parts.append(projection_function(structure))
        for inverse in (False, True):
            for drive in (False, True):
                parts.append(solve_function(structure, inverse, drive))
    parts.append(dispatch_function())
    parts.append("#endif /* BALLBOT_GENERATED_H */")
    return "\n\n".join(parts) + "\n"


# -- the control laws and references (model/laws.py's classes, traced) ---------------------------


def _checks(cls: type, what: str, head: int) -> list[str]:
    """The checks of one class's parameters (model/laws.py's Param.check)."""
    lines, at = [], head
    for prm in cls.SPEC:  # type: ignore[attr-defined]
        where = f"{what} spec: {cls.__name__}.{prm.name}"
        if isinstance(prm, laws.ModelParam):
            lines.append(f"        if ((e = model_check(p + {at})) != NULL) return e;")
        else:
            test = {"finite": "isfinite(v)", "positive": "isfinite(v) && v > 0",
                    "nonnegative": "isfinite(v) && v >= 0"}[prm.check]  # fmt: skip
            wording = {"finite": "finite", "positive": "finite and > 0",
                       "nonnegative": "finite and >= 0"}[prm.check]  # fmt: skip
            lines.append(f"        for (int i = {at}; i < {at + prm.size}; i++) {{")
            lines.append("            double v = p[i];")
            lines.append(f'            if (!({test})) return "{where} must be {wording}";')
            lines.append("        }")
        at += prm.size
    return lines


def _dispatch(what: str, registry: list[type], head: int) -> list[str]:
    kinds = ", ".join(f"{i} ({c.__name__})" for i, c in enumerate(registry))
    up = "CTRL" if what == "controller" else "REF"
    lines = [
        f"static const char *gen_{what}_check(const double *p) {{",
        "    const char *e = NULL;",
        "    (void)e;",
        f"    if (!is_index(p[0], 0, {len(registry)})) return \"{what} spec: kind must be {kinds}\";",
    ]
    if what == "controller":
        lines.append('    if (!(isfinite(p[1]) && p[1] >= 0)) return "controller spec: the torque '
                     'limit must be finite and >= 0 (0: none)";')  # fmt: skip
    lines.append("    switch ((int)p[0]) {")
    for i, cls in enumerate(registry):
        lines.append(f"    case {i}:")
        lines += _checks(cls, what, head)
        lines.append("        break;")
    lines += ["    }", "    return NULL;", "}", ""]
    layouts = ", ".join(f'"{trace.fingerprint(c, what)}"' for c in registry)
    lines.append(f"static const char *const GEN_{up}_LAYOUTS[] = {{{layouts}}};")
    return lines


def _unique(registry: list[type], what: str) -> None:
    names = [c.__name__ for c in registry]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"two compiled {what}s are named {', '.join(twice)}: their C would clash")


def laws_header() -> str:
    _unique(laws.CONTROLLERS, "controller")
    _unique(laws.REFERENCES, "reference")
    ctrl_size = laws.CONTROLLER_HEAD + max(laws.spec_size(c) for c in laws.CONTROLLERS)
    ref_size = laws.REFERENCE_HEAD + max(laws.spec_size(c) for c in laws.REFERENCES)
    parts = [
        LAWS_HEAD,
        "\n".join([
            "/* the spec layouts: a controller's is its kind, its torque limit (0: none) and its "
            "law's parameters; a reference's its kind and its parameters (model/laws.py) */",
            f"#define GEN_N_CONTROLLERS {len(laws.CONTROLLERS)}",
            f"#define GEN_N_REFERENCES {len(laws.REFERENCES)}",
            f"#define GEN_CTRL_HEAD {laws.CONTROLLER_HEAD}",
            f"#define GEN_REF_HEAD {laws.REFERENCE_HEAD}",
            f"#define GEN_CTRL_SIZE {ctrl_size}",
            f"#define GEN_REF_SIZE {ref_size}",
        ]),
    ]  # fmt: skip
    # a traced law may leave a branch's value unused (id3d's feed-forward z) or take no
    # parameter (the upright reference): not slips here
    parts.append("#if defined(__GNUC__)\n#pragma GCC diagnostic push\n"
                 '#pragma GCC diagnostic ignored "-Wunused-parameter"\n'
                 '#pragma GCC diagnostic ignored "-Wunused-but-set-variable"\n#endif')  # fmt: skip
    parts += [trace.controller_c(c) for c in laws.CONTROLLERS]
    parts += [trace.reference_c(c) for c in laws.REFERENCES]
    law = ["/* the controller of kind p[0]: τ_b before the saturation; ERR_NONE or ERR_MODEL */",
           "static int gen_control_law(const double *p, const Meas *me, const RefSample *ref, "
           "double *tau_b) {", "    switch ((int)p[0]) {"]  # fmt: skip
    for i, cls in enumerate(laws.CONTROLLERS):
        law.append(f"    case {i}: return gen_law_{cls.__name__}(p + GEN_CTRL_HEAD, me, ref, tau_b);")
    law += ["    }", "    return ERR_MODEL;", "}"]
    parts.append("\n".join(law))
    ref = ["/* the reference of kind p[0] at t */",
           "static void gen_reference(const double *p, double t, RefSample *o) {",
           "    memset(o, 0, sizeof *o);", "    switch ((int)p[0]) {"]  # fmt: skip
    for i, cls in enumerate(laws.REFERENCES):
        ref.append(f"    case {i}: gen_ref_{cls.__name__}(p + GEN_REF_HEAD, t, o); return;")
    ref += ["    }", "}"]
    parts.append("\n".join(ref))
    parts.append("#if defined(__GNUC__)\n#pragma GCC diagnostic pop\n#endif")
    parts.append("\n".join(_dispatch("controller", laws.CONTROLLERS, laws.CONTROLLER_HEAD)))
    parts.append("\n".join(_dispatch("reference", laws.REFERENCES, laws.REFERENCE_HEAD)))
    parts.append("#endif /* BALLBOT_LAWS_H */")
    return "\n\n".join(parts) + "\n"


LAWS_HEAD = """\
/* GENERATED by tools/codegen.py from the control laws and references of model/controllers.py
 * and model/references.py (model/laws.py's registry): do not edit. Regenerate with
 * `.venv/bin/python tools/codegen.py`; tests/test_codegen.py checks that this file is what the
 * laws give. It calls the primitives of model/_numerics.h (the attitude charts, lu_solve; Meas
 * and RefSample) and model/_model.h (the model's solve and consistent state); model/_core.h
 * includes it. (sympy is not used here: the laws are traced, model/trace.py.) */
#ifndef BALLBOT_LAWS_H
#define BALLBOT_LAWS_H
#include "_model.h"
"""


# -- the state map's spec (mjcf/mapping.py's MAP_FIELDS) ------------------------------------------


def map_header() -> str:
    """``mjcf/_loop.c``'s ``Map``, its unpacking and the fields' offsets, from MAP_FIELDS."""
    fields = {"int": [], "double": []}
    parse, offsets, at = [], [], 0
    for name, size, ctype in mapping.MAP_FIELDS:
        fields[ctype].append(name if size == 1 else f"{name}[{size}]")
        offsets.append(f"#define GEN_MAP_{name} {at}")
        cast = "(int)" if ctype == "int" else ""
        if size == 1:
            parse.append(f"    m->{name} = {cast}p[{at}];")
        else:
            parse.append(f"    for (int i = 0; i < {size}; i++) m->{name}[i] = {cast}p[{at} + i];")
        at += size
    return "\n".join([
        "/* GENERATED by tools/codegen.py from mjcf/mapping.py's MAP_FIELDS: do not edit. The",
        " * state map's spec as mjcf/plant.py packs it (mapping.map_spec); tests/test_codegen.py",
        " * checks that this file is what the list gives. Included by mjcf/_loop.c. */",
        "#ifndef BALLBOT_MAP_H",
        "#define BALLBOT_MAP_H",
        "",
        f"#define MAP_SIZE {at}",
        *offsets,
        "",
        "typedef struct {",
        f"    int {', '.join(fields['int'])};",
        f"    double {', '.join(fields['double'])};",
        "} Map;",
        "",
        "static void map_parse(const double *p, Map *m) {",
        *parse,
        "}",
        "",
        "#endif /* BALLBOT_MAP_H */",
        "",
    ])  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed files")
    ap.add_argument("--out-dir", type=Path, help="write the headers there (tools/mutants.py)")
    args = ap.parse_args(argv)
    traced = Path(laws.__file__).resolve().parents[1]
    if traced != ROOT and args.out_dir is None:  # the classes of one tree, the files of another
        print(f"tools/codegen.py: the ballbot package imported is {traced}'s, not {ROOT}'s; "
              "run it with that tree's tools/ (or give --out-dir)", file=sys.stderr)  # fmt: skip
        return 2
    t0 = time.perf_counter()
    where = args.out_dir or TARGET.parent
    outputs = {where / TARGET.name: generate(), where / LAWS_TARGET.name: laws_header(),
               (args.out_dir.parent / "mjcf" if args.out_dir else MAP_TARGET.parent)
               / MAP_TARGET.name: map_header()}  # fmt: skip
    took = time.perf_counter() - t0
    if args.check:
        stale = [t for t, source in outputs.items()
                 if (t.read_text() if t.exists() else "") != source]  # fmt: skip
        for target in stale:
            print(
                f"{target} is not what its declaration gives; run "
                "tools/codegen.py and rebuild (pip install -e .)",
                file=sys.stderr,
            )
        if stale:
            return 1
        print(f"{', '.join(str(t) for t in outputs)} are up to date ({took:.1f} s)")
        return 0
    for target, source in outputs.items():
        tmp = target.with_suffix(".h.tmp")
        tmp.write_text(source)
        tmp.replace(target)
        print(f"wrote {target}: {len(source.splitlines())} lines")
    print(f"({took:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
