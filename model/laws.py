"""Control laws and references declared once (docs/design.md §8.2).

A compiled controller or reference is a class that declares

* ``SPEC``: its parameters in order, each a :class:`Param` (a name, a size, what the compiled
  path checks of it), or :data:`MODEL` for an internal 3D model;
* ``parameters(self)``: their values by name (for the internal model, the
  :class:`~ballbot.model.spatial.SpatialModel` itself);
* ``law``: a static method written against an *algebra* ``a``: the control law
  ``law(a, c, m, ref) -> τ_b`` (3,) before the motors' saturation, or the reference
  ``law(a, c, t) -> (θ, θ̇, θ̈, ψ)``. ``c`` holds the parameters by attribute, ``m`` the
  :class:`~ballbot.model.controllers.Measurement`, ``ref`` the reference sample.

and is registered with :func:`controller` or :func:`reference`, which number it in the compiled
core. The readable path evaluates ``law`` with numbers (:data:`NUMERIC`); ``tools/codegen.py``
evaluates the same text with a tracer whose values are C expressions and writes each law as a C
function into ``model/_laws.h``, which the core includes; a test regenerates the file and
compares it with the one committed, and model/fast.py refuses a build whose law's C is not the
class's (``trace.fingerprint``). So a new controller is one class in one file (and a
regeneration): its Python and its C are the same text.

The algebra offers: ``+ − * /`` and ``@`` on numbers and numpy arrays (no ``**``: write
``x * x``; no ``==``, ``<``, ``if``, ``abs`` or math/numpy functions on a traced value: the tracer
refuses them, model/trace.py), ``a.vec``,
``a.sin``, ``a.cos``, ``a.sqrt``, ``a.atan2``, ``a.wrap`` (an angle into [−π, π)), the
comparisons ``a.lt``, ``a.ge``, ``a.gt`` and ``a.both``, ``a.select(cond, then, otherwise)``
(each branch a value or a function of none, only the chosen one evaluated), ``a.solve(A, b)``,
``a.normalize``, ``a.rotation``, ``a.transpose``, the attitude charts of
:mod:`.quaternion` (``a.swing_twist``, ``a.swing_rate``, ``a.twist_rate``), and the internal
model's ``a.param(model, name)``, ``a.consistent_state``, ``a.inertia_world`` and
``a.inverse_dynamics``. The compiled core keeps these primitives (generic numerics, each held
to its Python twin by tests/test_fast.py); every law's own text is written here once.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from . import equations
from . import quaternion as quat

#: what the compiled path checks of a parameter before it runs (a direct call into the core
#: must not be able to crash or hang it; fast.py packs only validated objects)
CHECKS = ("finite", "positive", "nonnegative")


@dataclass(frozen=True)
class Param:
    """One parameter of a compiled law: its name, its size (entries, row-major for a matrix)
    and shape, and what the compiled path checks of each entry."""

    name: str
    shape: tuple[int, ...] = ()
    check: str = "finite"

    def __post_init__(self) -> None:
        if self.check not in CHECKS:
            raise ValueError(f"{self.name}: check {self.check!r} is not one of {CHECKS}")

    @property
    def size(self) -> int:
        return math.prod(self.shape)


#: the size of an internal model's entry: model/equations.py's MODEL_SPEC, flat
MODEL_SIZE = sum(size for _, size in equations.MODEL_SPEC)


@dataclass(frozen=True)
class ModelParam:
    """An internal 3D model (a SpatialModel), packed as model/equations.py's model spec."""

    name: str = "model"

    @property
    def size(self) -> int:
        return MODEL_SIZE


MODEL = ModelParam()

#: the slots every controller spec starts with: its kind and its torque limit (0: none)
CONTROLLER_HEAD = 2
#: every reference spec starts with its kind
REFERENCE_HEAD = 1

#: the compiled controllers and references, in the order of their numbers (``core_kind``)
CONTROLLERS: list[type] = []
REFERENCES: list[type] = []

T = TypeVar("T", bound=type)


def _register(registry: list[type], cls: T) -> T:
    if "law" not in vars(cls) or not hasattr(cls, "SPEC"):
        raise TypeError(f"{cls.__name__}: a compiled law declares SPEC and its own law")
    cls.core_kind = len(registry)  # type: ignore[attr-defined]
    registry.append(cls)
    return cls


def controller(cls: T) -> T:
    """Register a controller class for the compiled core (its ``core_kind`` is its number)."""
    return _register(CONTROLLERS, cls)


def reference(cls: T) -> T:
    """Register a reference class for the compiled core."""
    return _register(REFERENCES, cls)


def signature(cls: type) -> str:
    """The layout of a class's spec, as the generated core records it (a stale build is found
    by comparing the two)."""
    spec = vars(cls).get("SPEC", getattr(cls, "SPEC", ()))
    items = [f"{p.name}:{p.size}" for p in spec]
    return f"{cls.__name__}({','.join(items)})"


def spec_size(cls: type) -> int:
    return sum(p.size for p in cls.SPEC)  # type: ignore[attr-defined]


def pack(cls: type, values: Mapping[str, Any]) -> list[float]:
    """The flat spec of a law's parameters (after the head), in ``cls.SPEC``'s order."""
    flat: list[float] = []
    for p in cls.SPEC:  # type: ignore[attr-defined]
        v = values[p.name]
        if isinstance(p, ModelParam):
            flat += equations.model_spec(v.params, v.damping, v.structure, v.drive_inertia)
        else:
            a = np.asarray(v, dtype=float).reshape(-1)
            if a.size != p.size:
                raise ValueError(f"{cls.__name__}.{p.name}: {a.size} entries, not {p.size}")
            flat += a.tolist()
    return flat


class Values:
    """A law's parameters by attribute (the numeric path's ``c``)."""

    def __init__(self, values: Mapping[str, Any]) -> None:
        self.__dict__.update(values)


# -- the numeric algebra ------------------------------------------------------------------------


def _chosen(branch: Any) -> Any:
    return branch() if callable(branch) else branch


class _Numeric:
    """The algebra of numbers: Python floats and numpy arrays."""

    pi = math.pi

    # math's, with C's answers where math raises (a NaN, not an exception: the compiled path's
    # non-finite torque is reported as such)
    @staticmethod
    def sin(x: float) -> float:
        return math.sin(x) if math.isfinite(x) else math.nan

    @staticmethod
    def cos(x: float) -> float:
        return math.cos(x) if math.isfinite(x) else math.nan

    @staticmethod
    def sqrt(x: float) -> float:
        return math.sqrt(x) if x >= 0 else math.nan

    atan2 = staticmethod(math.atan2)

    @staticmethod
    def vec(*items: Any) -> np.ndarray:
        return np.array(items, dtype=float)

    @staticmethod
    def wrap(angle: float) -> float:
        """The angle in [−π, π) (Python's modulo: the compiled path's py_mod)."""
        return float((angle + math.pi) % (2.0 * math.pi) - math.pi)

    @staticmethod
    def lt(x: float, y: float) -> bool:
        return bool(x < y)

    @staticmethod
    def ge(x: float, y: float) -> bool:
        return bool(x >= y)

    @staticmethod
    def gt(x: float, y: float) -> bool:
        return bool(x > y)

    @staticmethod
    def both(p: bool, q: bool) -> bool:
        return bool(p) and bool(q)

    @staticmethod
    def select(cond: Any, then: Any, otherwise: Any) -> Any:
        return _chosen(then) if cond else _chosen(otherwise)

    @staticmethod
    def solve(A: Any, b: Any) -> np.ndarray:
        out: np.ndarray = np.linalg.solve(np.asarray(A, dtype=float), np.asarray(b, dtype=float))
        return out

    normalize = staticmethod(quat.normalize)
    rotation = staticmethod(quat.to_matrix)

    @staticmethod
    def transpose(A: np.ndarray) -> np.ndarray:
        return A.T

    swing_twist = staticmethod(quat.swing_twist)

    @staticmethod
    def swing_rate(q: np.ndarray, w: np.ndarray) -> np.ndarray:
        return quat.swing_rate(q, w)

    @staticmethod
    def twist_rate(q: np.ndarray, w: np.ndarray, theta: np.ndarray, theta_dot: np.ndarray) -> float:
        """ψ̇ (``theta``, the swing of ``q``, is what the compiled primitive is given)."""
        return quat.twist_rate(q, w, theta_dot)

    # the internal 3D model (a SpatialModel)
    @staticmethod
    def param(model: Any, name: str) -> Any:
        return getattr(model.params, name)

    @staticmethod
    def consistent_state(
        model: Any, q_b: np.ndarray, w_b: np.ndarray, w_r: np.ndarray, x: float, y: float
    ) -> np.ndarray:
        state: np.ndarray = model.consistent_state(q_b, w_b, w_r, (x, y))
        return state

    @staticmethod
    def inertia_world(model: Any, x: np.ndarray) -> np.ndarray:
        I_bw: np.ndarray = model.kinematics(x).I_bw
        return I_bw

    @staticmethod
    def inverse_dynamics(model: Any, x: np.ndarray, target: np.ndarray) -> np.ndarray:
        """τ_b (3; z = 0 for the IMD) that imposes L̇_b = ``target`` on the actuated axes."""
        tau_b: np.ndarray = model.inverse_dynamics(x, target[: model.n_inputs]).tau_b
        return tau_b


NUMERIC = _Numeric()


def evaluate(cls: type, values: Mapping[str, Any], *args: Any, law: Callable[..., Any] | None = None
             ) -> Any:  # fmt: skip
    """``cls``'s law (or ``law``, a piece of one) evaluated with numbers on the parameters
    ``values``, as the compiled path sees them: only ``cls.SPEC``'s, each a float64 (IEEE
    arithmetic, as in C: a division by zero is an infinity, not an exception) or a float64 array
    of its declared shape; an internal model as itself."""
    seen: dict[str, Any] = {}
    for p in cls.SPEC:  # type: ignore[attr-defined]
        v = values[p.name]
        if isinstance(p, ModelParam):
            seen[p.name] = v
        elif p.shape == ():
            seen[p.name] = np.float64(v)
        else:
            seen[p.name] = np.asarray(v, dtype=float).reshape(p.shape)
    return (law or cls.law)(NUMERIC, Values(seen), *args)  # type: ignore[attr-defined]
