"""A tracer: model/laws.py's algebra whose values are C expressions (docs/design.md §8.2).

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

import math
from typing import Any

import numpy as np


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

    def __pow__(self, n: int) -> C:
        if n != 2:
            raise ValueError("a law squares (x ** 2); write other powers as products")
        return self._bin("*", self)

    def __bool__(self) -> bool:
        raise TypeError(
            "a law branched on a traced value with Python's if/and/or: use a.select / a.both"
        )


def flatten(value: Any) -> list[Any]:
    if isinstance(value, (tuple, list)):
        return [v for item in value for v in flatten(item)]
    if isinstance(value, np.ndarray):
        return [v for item in value.reshape(-1) for v in flatten(item)]
    return [value]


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
        names = [self.name("s") for _ in items]
        self.lines.insert(at, "    " * self.depth + f"double {', '.join(names)};")
        for n, v in zip(names, items, strict=True):
            self.put(f"    {n} = {self.code(v)};")
        self.put("} else {")
        second = flatten(self._branch(otherwise))
        if len(second) != len(items):
            raise ValueError("a.select's branches differ in shape")
        for n, v in zip(names, second, strict=True):
            self.put(f"    {n} = {self.code(v)};")
        self.put("}")
        return _rebuild(first, [C(self, n) for n in names])

    def solve(self, A: Any, b: Any) -> np.ndarray:
        """``lu_solve`` (partial pivoting) of A x = b; a singular A ends the law with
        ERR_MODEL."""
        rows = [flatten(r) for r in A]
        n = len(rows)
        m, z = self.name("A"), self.name("b")
        self.put(f"double {m}[{n * n}] = {{{', '.join(self.code(v) for r in rows for v in r)}}};")
        self.put(f"double {z}[{n}] = {{{', '.join(self.code(v) for v in flatten(b))}}};")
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
        return C(self, f"{self.model(ref)}.{name}")

    def consistent_state(self, ref: ModelRef, q_b: Any, w_b: Any, w_r: Any, x: Any,
                         y: Any) -> str:  # fmt: skip
        m = self.model(ref)
        args = [self.materialize(q_b, 4), self.materialize(w_b, 3), self.materialize(w_r, 3),
                self.code(x), self.code(y)]  # fmt: skip
        out = self.name("x")
        self.put(f"double {out}[26];")
        self.put(f"if (consistent_state(&{m}, {', '.join(args)}, {out}) != 0) return ERR_MODEL;")
        return out

    def _kinematics(self, ref: ModelRef, x: str) -> str:
        """The internal model's kinematics of state ``x``, at this block's depth (a branch's
        would be out of scope after it: each use computes its own)."""
        k = self.name("k")
        self.put(f"Kin {k};")
        self.put(f"kinematics(&{self.model(ref)}, {x}, &{k});")
        return k

    def inertia_world(self, ref: ModelRef, x: str) -> np.ndarray:
        k = self._kinematics(ref, x)
        return self.array([f"{k}.Iw[{i}]" for i in range(9)], (3, 3))

    def inverse_dynamics(self, ref: ModelRef, x: str, target: Any) -> np.ndarray:
        m, k = self.model(ref), self._kinematics(ref, x)
        tg, sol = self.materialize(target, 3), self.name("sol")
        self.put(f"Sol {sol};")
        self.put(f"if (model_solve(&{m}, &{k}, NULL, {tg}, &{sol}) != 0) return ERR_MODEL;")
        return self.array([f"{sol}.tau_b[{i}]" for i in range(3)])
