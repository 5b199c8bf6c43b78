"""A tracer: model/laws.py's algebra whose values are C expressions (docs/design.md §8.2).

``tools/codegen.py`` writes ``model/_laws.h`` with :func:`controller_c` and
:func:`reference_c`; ``model/fast.py`` traces a class again before it packs its spec and compares
the digest of its C with the one the build recorded, so a build whose laws are not the classes'
is refused (numpy only: this runs wherever the package does).

Evaluating a law with :class:`Tracer` as its algebra runs the law's Python text once; every
operation appends a C statement (a ``const double`` temporary) to the function being written, and
returns the temporary. Vectors and matrices are numpy object arrays of such values, so numpy's
own ``+ − * @`` write their element-wise C. ``select`` writes an ``if``/``else`` whose branches
are traced in their own blocks (only the chosen one runs, as on the numeric path); the
primitives (the attitude charts, the linear solve, the internal model) call ``_core.c``'s
functions. The result is straight-line C that does, operation for operation, what the numeric
path does.
"""

from __future__ import annotations

import hashlib
import math
from typing import Any

import numpy as np

from . import equations, laws


def literal(x: float) -> str:
    """A C double literal that reads back exactly (Python's repr is the shortest such)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"a non-finite constant {x} in a law")
    text = repr(x)
    if "e" not in text and "." not in text:
        text += ".0"
    return f"({text})" if x < 0 else text


class C:
    """A scalar: the C expression (a temporary's name, a field, or a literal) that holds it."""

    __slots__ = ("code", "t")

    def __init__(self, tracer: Tracer, code: str) -> None:
        self.t = tracer
        self.code = code

    def _bin(self, op: str, other: Any, reverse: bool = False) -> Any:
        if isinstance(other, np.ndarray):
            return NotImplemented
        o = self.t.code(other)
        left, right = (o, self.code) if reverse else (self.code, o)
        return self.t.let(f"{left} {op} {right}")

    def __add__(self, o: Any) -> Any:
        return self._bin("+", o)

    def __radd__(self, o: Any) -> Any:
        return self._bin("+", o, True)

    def __sub__(self, o: Any) -> Any:
        return self._bin("-", o)

    def __rsub__(self, o: Any) -> Any:
        return self._bin("-", o, True)

    def __mul__(self, o: Any) -> Any:
        return self._bin("*", o)

    def __rmul__(self, o: Any) -> Any:
        return self._bin("*", o, True)

    def __truediv__(self, o: Any) -> Any:
        return self._bin("/", o)

    def __rtruediv__(self, o: Any) -> Any:
        return self._bin("/", o, True)

    def __neg__(self) -> C:
        return self.t.let(f"-{self.code}")

    def __pow__(self, n: Any) -> C:
        # the numeric path's scalar ** is libm's pow, not always x * x to the last bit
        raise TypeError("a law writes powers as products (x * x), not x ** n")

    def __bool__(self) -> bool:
        raise TypeError(
            "a law branched on a traced value with Python's if/and/or: use a.select / a.both"
        )

    __hash__ = object.__hash__

    def __eq__(self, other: object) -> bool:
        raise TypeError("a law compared a traced value with ==: use a.lt / a.ge / a.gt")

    __ne__ = __eq__

    def __lt__(self, other: object) -> bool:
        raise TypeError("a law compared a traced value with <, >, <=, >=: use a.lt / a.ge / a.gt")

    __le__ = __gt__ = __ge__ = __lt__

    def __float__(self) -> float:
        raise TypeError(
            "a law used a traced value as a Python number (float(), math.*, a list or array "
            "filled in place): use the algebra's a.sin, a.sqrt, a.vec, …"
        )

    def __index__(self) -> int:
        raise TypeError("a law indexed with a traced value: its indices are Python's")

    __int__ = __index__

    def __abs__(self) -> C:
        raise TypeError("a law took abs() of a traced value: write it with a.select and a.lt")


def _refuse(name: str) -> Any:
    def method(self: C, *args: Any) -> Any:
        raise TypeError(f"a law called numpy's {name} on a traced value: use the algebra's "
                        f"(a.sin, a.cos, a.sqrt, a.atan2, …)")  # fmt: skip

    return method


# numpy's ufuncs on object arrays call the element's method of the same name
for _name in ("sin", "cos", "tan", "sqrt", "exp", "log", "arctan2", "arctan", "arcsin",
              "arccos", "hypot", "absolute", "fabs", "sign", "floor", "ceil", "rint"):  # fmt: skip
    setattr(C, _name, _refuse(_name))


def flatten(value: Any) -> list[Any]:
    if isinstance(value, (tuple, list)):
        return [v for item in value for v in flatten(item)]
    if isinstance(value, np.ndarray):
        return [v for item in value.reshape(-1) for v in flatten(item)]
    return [value]


def structure(value: Any) -> Any:
    """The nesting and shapes of a value (a.select's branches must agree in it)."""
    if isinstance(value, (tuple, list)):
        return (type(value).__name__, tuple(structure(v) for v in value))
    if isinstance(value, np.ndarray):
        return ("array", value.shape)
    return "scalar"


def _rebuild(template: Any, items: list[Any]) -> Any:
    """``items`` (consumed from the front) in ``template``'s nesting."""
    if isinstance(template, (tuple, list)):
        return type(template)(_rebuild(t, items) for t in template)
    if isinstance(template, np.ndarray):
        flat = [_rebuild(t, items) for t in template.reshape(-1)]
        out = np.empty(len(flat), dtype=object)
        out[:] = flat
        return out.reshape(template.shape)
    return items.pop(0)


class State:
    """The internal model's state, opaque to a law: it is handed to a.inertia_world and
    a.inverse_dynamics, never read entry by entry (its layout is the model's, model/state.py)."""

    def __init__(self, array: str) -> None:
        self.array = array

    def __getitem__(self, i: Any) -> Any:
        raise TypeError("a law read the internal model's state entry by entry: hand it to "
                        "a.inertia_world or a.inverse_dynamics")  # fmt: skip


class ModelRef:
    """An internal 3D model: its spec's offset in the law's parameters."""

    def __init__(self, offset: int) -> None:
        self.offset = offset


class Tracer:
    """model/laws.py's algebra, writing C. ``lines`` is the function body so far."""

    pi = math.pi

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.prelude: list[str] = []
        self.depth = 1
        self.count = 0
        self.models: dict[int, str] = {}

    # -- writing ----------------------------------------------------------------------------
    def name(self, prefix: str = "t") -> str:
        self.count += 1
        return f"{prefix}{self.count}"

    def put(self, line: str) -> None:
        self.lines.append("    " * self.depth + line)

    def let(self, expr: str) -> C:
        n = self.name()
        self.put(f"const double {n} = {expr};")
        return C(self, n)

    def code(self, v: Any) -> str:
        if isinstance(v, C):
            return v.code
        if isinstance(v, (bool, np.bool_)):
            return "1.0" if v else "0.0"
        if isinstance(v, (int, float, np.floating, np.integer)):
            return literal(float(v))
        raise TypeError(f"a law used a {type(v).__name__} where a number was expected")

    def field(self, code: str) -> C:
        return C(self, code)

    def array(self, codes: list[str], shape: tuple[int, ...] | None = None) -> np.ndarray:
        out = np.empty(len(codes), dtype=object)
        out[:] = [C(self, c) for c in codes]
        return out.reshape(shape) if shape else out

    def materialize(self, v: Any, n: int) -> str:
        """A C array of the ``n`` entries of ``v`` (for a primitive's pointer argument)."""
        items = flatten(v)
        if len(items) != n:
            raise ValueError(f"a primitive expected {n} entries, got {len(items)}")
        a = self.name("v")
        self.put(f"const double {a}[{n}] = {{{', '.join(self.code(i) for i in items)}}};")
        return a

    # -- the algebra ------------------------------------------------------------------------
    def vec(self, *items: Any) -> np.ndarray:
        out = np.empty(len(items), dtype=object)
        out[:] = [i if isinstance(i, C) else float(i) for i in items]
        return out

    def _call(self, fn: str, *args: Any) -> C:
        return self.let(f"{fn}({', '.join(self.code(a) for a in args)})")

    def sin(self, x: Any) -> C:
        return self._call("sin", x)

    def cos(self, x: Any) -> C:
        return self._call("cos", x)

    def sqrt(self, x: Any) -> C:
        return self._call("sqrt", x)

    def atan2(self, y: Any, x: Any) -> C:
        return self._call("atan2", y, x)

    def wrap(self, x: Any) -> C:
        return self.let(f"py_mod({self.code(x)} + M_PI, 2.0 * M_PI) - M_PI")

    def lt(self, x: Any, y: Any) -> C:
        return self.let(f"{self.code(x)} < {self.code(y)}")

    def ge(self, x: Any, y: Any) -> C:
        return self.let(f"{self.code(x)} >= {self.code(y)}")

    def gt(self, x: Any, y: Any) -> C:
        return self.let(f"{self.code(x)} > {self.code(y)}")

    def both(self, p: Any, q: Any) -> C:
        return self.let(f"({self.code(p)} != 0.0) && ({self.code(q)} != 0.0)")

    def _branch(self, branch: Any) -> Any:
        self.depth += 1
        try:
            return branch() if callable(branch) else branch
        finally:
            self.depth -= 1

    def select(self, cond: Any, then: Any, otherwise: Any) -> Any:
        """``if (cond) {then} else {otherwise}``: each branch traced in its own block, their
        results assigned to temporaries declared before."""
        if isinstance(cond, (bool, np.bool_)):  # known when traced: no branch in C
            return self._branch(then if cond else otherwise)
        at = len(self.lines)
        self.put(f"if ({self.code(cond)} != 0.0) {{")
        first = self._branch(then)
        items = flatten(first)
        if not items:
            raise ValueError("a.select's branches hold no value")
        names = [self.name("s") for _ in items]
        self.lines.insert(at, "    " * self.depth + f"double {', '.join(names)};")
        for n, v in zip(names, items, strict=True):
            self.put(f"    {n} = {self.code(v)};")
        self.put("} else {")
        other = self._branch(otherwise)
        if structure(other) != structure(first):
            raise ValueError(
                f"a.select's branches differ in shape: {structure(first)} and {structure(other)}"
            )
        second = flatten(other)
        for n, v in zip(names, second, strict=True):
            self.put(f"    {n} = {self.code(v)};")
        self.put("}")
        return _rebuild(first, [C(self, n) for n in names])

    def solve(self, A: Any, b: Any) -> np.ndarray:
        """``lu_solve`` (partial pivoting) of A x = b; a singular A ends the law with
        ERR_MODEL."""
        rows = [flatten(r) for r in A]
        n, rhs = len(rows), flatten(b)
        if any(len(r) != n for r in rows) or len(rhs) != n:
            raise ValueError(f"a.solve needs a square A and a b of its size: "
                             f"{[len(r) for r in rows]} and {len(rhs)}")  # fmt: skip
        m, z = self.name("A"), self.name("b")
        self.put(f"double {m}[{n * n}] = {{{', '.join(self.code(v) for r in rows for v in r)}}};")
        self.put(f"double {z}[{n}] = {{{', '.join(self.code(v) for v in rhs)}}};")
        self.put(f"if (lu_solve({m}, {z}, {n}) != 0) return ERR_MODEL;")
        return self.array([f"{z}[{i}]" for i in range(n)])

    def normalize(self, q: Any) -> np.ndarray:
        src, out = self.materialize(q, 4), self.name("q")
        self.put(f"double {out}[4];")
        self.put(f"normalize4({src}, {out});")
        return self.array([f"{out}[{i}]" for i in range(4)])

    def rotation(self, q: Any) -> np.ndarray:
        src, out = self.materialize(q, 4), self.name("R")
        self.put(f"double {out}[9];")
        self.put(f"to_matrix({src}, {out});")
        return self.array([f"{out}[{i}]" for i in range(9)], (3, 3))

    @staticmethod
    def transpose(A: np.ndarray) -> np.ndarray:
        return A.T

    def swing_twist(self, q: Any) -> tuple[np.ndarray, C]:
        src, th, psi = self.materialize(q, 4), self.name("th"), self.name("psi")
        self.put(f"double {th}[2], {psi};")
        self.put(f"swing_twist({src}, {th}, &{psi});")
        return self.array([f"{th}[0]", f"{th}[1]"]), C(self, psi)

    def swing_rate(self, q: Any, w: Any) -> np.ndarray:
        qs, ws, out = self.materialize(q, 4), self.materialize(w, 3), self.name("rate")
        self.put(f"double {out}[2];")
        self.put(f"swing_rate({qs}, {ws}, {out});")
        return self.array([f"{out}[0]", f"{out}[1]"])

    def twist_rate(self, q: Any, w: Any, theta: Any, theta_dot: Any) -> C:
        args = [self.materialize(q, 4), self.materialize(w, 3), self.materialize(theta, 2),
                self.materialize(theta_dot, 2)]  # fmt: skip
        return self.let(f"twist_rate({', '.join(args)})")

    # -- the internal model -----------------------------------------------------------------
    def model(self, ref: ModelRef) -> str:
        if ref.offset not in self.models:
            name = f"im{len(self.models)}"
            self.prelude.append(f"    Model {name};")
            self.prelude.append(f"    model_parse(p + {ref.offset}, &{name});")
            self.models[ref.offset] = name
        return self.models[ref.offset]

    def param(self, ref: ModelRef, name: str) -> C:
        scalars = [n for n, size in equations.MODEL_SPEC if size == 1 and n not in equations.FLAGS]
        if name not in scalars:
            raise ValueError(f"a.param: {name!r} is not a scalar parameter of the model spec "
                             f"({', '.join(scalars)})")  # fmt: skip
        return C(self, f"{self.model(ref)}.{name}")

    def consistent_state(self, ref: ModelRef, q_b: Any, w_b: Any, w_r: Any, x: Any,
                         y: Any) -> State:  # fmt: skip
        m = self.model(ref)
        args = [self.materialize(q_b, 4), self.materialize(w_b, 3), self.materialize(w_r, 3),
                self.code(x), self.code(y)]  # fmt: skip
        out = self.name("x")
        self.put(f"double {out}[26];")
        self.put(f"if (consistent_state(&{m}, {', '.join(args)}, {out}) != 0) return ERR_MODEL;")
        return State(out)

    def _kinematics(self, ref: ModelRef, x: str) -> str:
        """The internal model's kinematics of state ``x``, at this block's depth (a branch's
        would be out of scope after it: each use computes its own)."""
        k = self.name("k")
        self.put(f"Kin {k};")
        self.put(f"kinematics(&{self.model(ref)}, {x}, &{k});")
        return k

    def inertia_world(self, ref: ModelRef, x: State) -> np.ndarray:
        k = self._kinematics(ref, x.array)
        return self.array([f"{k}.Iw[{i}]" for i in range(9)], (3, 3))

    def inverse_dynamics(self, ref: ModelRef, x: State, target: Any) -> np.ndarray:
        m, k = self.model(ref), self._kinematics(ref, x.array)
        tg, sol = self.materialize(target, 3), self.name("sol")
        self.put(f"Sol {sol};")
        self.put(f"if (model_solve(&{m}, &{k}, NULL, {tg}, &{sol}) != 0) return ERR_MODEL;")
        return self.array([f"{sol}.tau_b[{i}]" for i in range(3)])


# -- the C of a law ------------------------------------------------------------------------------


def _traced_parameters(tracer: Tracer, cls: type) -> laws.Values:
    """A law's parameters as the C that reads them: entry ``i`` of its spec is ``p[i]``."""
    values: dict[str, Any] = {}
    at = 0
    for prm in cls.SPEC:  # type: ignore[attr-defined]
        if isinstance(prm, laws.ModelParam):
            values[prm.name] = ModelRef(at)
        elif prm.shape == ():
            values[prm.name] = tracer.field(f"p[{at}]")
        else:
            values[prm.name] = tracer.array([f"p[{at + i}]" for i in range(prm.size)], prm.shape)
        at += prm.size
    return laws.Values(values)


def _body(tracer: Tracer, outputs: list[str], results: list[Any]) -> list[str]:
    return [*tracer.prelude, *tracer.lines,
            *(f"    {o} = {tracer.code(v)};" for o, v in zip(outputs, results, strict=True))]  # fmt: skip


#: what a controller's law sees of the measurement in C (model/_numerics.h's Meas)
MEASURED = (("q_b", 4), ("w_b", 3), ("p_r", 3), ("v_r", 3))


def controller_c(cls: type) -> str:
    """The C function of a controller's law: ``gen_law_<class>``."""
    tr = Tracer()
    c = _traced_parameters(tr, cls)
    meas = laws.Values({"t": tr.field("me->t"),
                        **{name: tr.array([f"me->{name}[{i}]" for i in range(n)])
                           for name, n in MEASURED}})  # fmt: skip
    ref = laws.Values({"psi": tr.field("ref->psi"),
                       **{name: tr.array([f"ref->{name}[{i}]" for i in range(2)])
                          for name in ("theta", "theta_dot", "theta_ddot")}})  # fmt: skip
    tau_b = flatten(cls.law(tr, c, meas, ref))  # type: ignore[attr-defined]
    if len(tau_b) != 3:
        raise ValueError(f"{cls.__name__}.law gave {len(tau_b)} torques, not 3")
    return "\n".join([
        f"/* {cls.__name__}.law ({cls.__module__}): τ_b before the saturation */",
        f"static int gen_law_{cls.__name__}(const double *p, const Meas *me, const RefSample *ref, "
        "double *tau_b) {",
        *_body(tr, [f"tau_b[{i}]" for i in range(3)], tau_b),
        "    return ERR_NONE;",
        "}",
    ])  # fmt: skip


def reference_c(cls: type) -> str:
    """The C function of a reference's law: ``gen_ref_<class>``."""
    tr = Tracer()
    c = _traced_parameters(tr, cls)
    sample = cls.law(tr, c, tr.field("t"))  # type: ignore[attr-defined]
    want = ("tuple", (("array", (2,)),) * 3 + ("scalar",))
    if structure(tuple(sample)) != want:
        raise ValueError(f"{cls.__name__}.law gave {structure(tuple(sample))}, not "
                         "(θ (2,), θ̇ (2,), θ̈ (2,), ψ)")  # fmt: skip
    outputs = [*(f"o->{n}[{i}]" for n in ("theta", "theta_dot", "theta_ddot") for i in range(2)),
               "o->psi"]  # fmt: skip
    body = _body(tr, outputs, flatten(tuple(sample)))
    if any("return" in line for line in body):
        raise ValueError(f"{cls.__name__}.law can fail (a solve); a reference cannot")
    return "\n".join([
        f"/* {cls.__name__}.law ({cls.__module__}) */",
        f"static void gen_ref_{cls.__name__}(const double *p, double t, RefSample *o) {{",
        *body,
        "}",
    ])  # fmt: skip


def fingerprint(cls: type, kind: str) -> str:
    """The class's spec layout and a digest of its law's C (``kind``: "controller" or
    "reference"): what the build records for it, and what ``model/fast.py`` compares."""
    text = controller_c(cls) if kind == "controller" else reference_c(cls)
    return f"{laws.signature(cls)}#{hashlib.sha256(text.encode()).hexdigest()[:16]}"
