"""The compiled fast path: :mod:`ballbot.model._core` (``model/_core.c``) and what it is told.

The Python modules (:mod:`.spatial`, :mod:`.controllers`, :mod:`.references`,
:mod:`.simulation`, :mod:`ballbot.mjcf.plant`) are the straightforward reference implementation;
``_core`` computes the same things from flat float64 *spec* arrays packed here:

* the model's derivative (the 6–10 unknown reduced form of M U = N, generated from
  :mod:`.equations` into ``model/_generated.h``), forward and inverse solves, the reset
  projection;
* the thesis controllers (pd, id25, id3d), linear state feedback (the LQR's) and the
  references (circle, line, upright);
* a whole reset interval of the standalone closed loop, stepped as scipy's RK45 steps it;
* the MuJoCo closed loop, calling ``mj_step`` from C (its spec is packed by
  :func:`ballbot.mjcf.plant.mj_spec`: this package imports nothing of MuJoCo).

Which path runs is chosen per object by ``implementation``: ``"compiled"``, ``"python"`` or
``"auto"`` (compiled when built; the environment variable ``BALLBOT_IMPLEMENTATION`` overrides
``auto``). A controller or reference of any other class (a user's own) always runs on the
Python path. ``tests/test_fast.py`` holds the two paths to round-off of each other.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator
from typing import TYPE_CHECKING, Protocol, cast

import numpy as np

from . import equations

if TYPE_CHECKING:
    import numpy.typing as npt

    from .params import BallbotParams

    _F64 = npt.NDArray[np.float64]


# What the spec packers read of the objects they are given, stated here: the model, the
# controllers, the references and the simulator import this module, so it imports none of them
# (docs/design.md §1: no cycle, type-only imports included). The classes named are these.
class PackedModel(Protocol):
    """:class:`~ballbot.model.spatial.SpatialModel`, as packed."""

    params: BallbotParams
    damping: float
    structure: str


class PackedOptions(Protocol):
    """:class:`~ballbot.model.simulation.SimulationOptions`, as packed."""

    @property
    def method(self) -> str: ...
    @property
    def rtol(self) -> float: ...
    @property
    def atol(self) -> float: ...
    @property
    def max_step(self) -> float: ...
    @property
    def fall_tilt_deg(self) -> float: ...


class _Gains(Protocol):
    kp: float
    kd: float
    kp_yaw: float
    kd_yaw: float


class _Controller(Protocol):  # every compiled controller (model/controllers.py)
    actuated_yaw: bool
    tilt_rate: str
    torque_limit: float | None


class _LinearFeedback(_Controller, Protocol):
    K: np.ndarray
    N: np.ndarray
    station: np.ndarray


class _Planar(Protocol):  # model/planar.py's Decoupled25DModel
    params: BallbotParams
    damping: str


class _GainController(_Controller, Protocol):  # pd, id25 (a planar model), id3d (a 3D one)
    gains: _Gains
    model: _Planar | PackedModel


class _Circle(Protocol):  # model/references.py
    amplitude: float
    period: float
    t_setup: float


class _Line(Protocol):
    amplitude: float
    period: float
    heading: float


# The extension module, typed by its stub (model/_core.pyi, the one statement of its
# signatures). Without a build it is None; callers reach it only after available() or
# resolve() said the compiled path runs, so its type leaves None out.
try:
    from . import _core

    compiled = _core
    _BUILT = True
except ImportError:  # pragma: no cover - a source tree without the built extension
    compiled = None  # type: ignore[assignment]
    _BUILT = False

IMPLEMENTATIONS = ("auto", "compiled", "python")
ENV_VAR = "BALLBOT_IMPLEMENTATION"

# Layout constants (must match _core.c; checked on import)
CORE_ABI = 4
MODEL_SIZE = sum(size for _, size in equations.MODEL_SPEC)  # 12: model/equations.py's list
CTRL_HEAD = 11  # the controller's head, then its internal model, then K, N and the station
LIN_OFFSET = CTRL_HEAD + MODEL_SIZE
CTRL_SIZE = LIN_OFFSET + 3 * 10 + 3 * 6 + 2
REF_SIZE = 5
SIM_SIZE = MODEL_SIZE + CTRL_SIZE + REF_SIZE + 4
MAP_SIZE = 52
MJ_SPEC_SIZE = MAP_SIZE + CTRL_SIZE + REF_SIZE + 2
REC_COLS = 39

if _BUILT and compiled.abi() != (
    CORE_ABI,
    MODEL_SIZE,
    CTRL_SIZE,
    REF_SIZE,
    SIM_SIZE,
    MAP_SIZE,
    MJ_SPEC_SIZE,
    REC_COLS,
):  # pragma: no cover - a stale build
    raise ImportError(
        f"ballbot.model._core is stale (layout {compiled.abi()}); reinstall: pip install -e ."
    )

# status codes of _core.segment / _core.mj_loop
ST_OK, ST_FELL, ST_STATE, ST_CTRL, ST_DERIV, ST_MODEL, ST_SMALL, ST_WARNING, ST_EFFORT = range(9)


def available() -> bool:
    """Whether the compiled extension is built and importable."""
    return _BUILT


def resolve(implementation: str = "auto") -> bool:
    """True for the compiled path. ``auto`` follows ``$BALLBOT_IMPLEMENTATION``, else compiled
    when available; ``compiled`` without the extension is an error."""
    if implementation not in IMPLEMENTATIONS:
        raise ValueError(
            f"unknown implementation {implementation!r}; choose one of {', '.join(IMPLEMENTATIONS)}"
        )
    if implementation == "auto":
        implementation = os.environ.get(ENV_VAR, "auto") or "auto"
        if implementation not in IMPLEMENTATIONS:
            raise ValueError(
                f"{ENV_VAR}={implementation!r}; choose one of {', '.join(IMPLEMENTATIONS)}"
            )
    if implementation == "python":
        return False
    if implementation == "compiled" and not _BUILT:
        raise RuntimeError(
            "the compiled fast path (ballbot.model._core) is not built; install the package "
            "with a C compiler available (pip install -e .)"
        )
    return _BUILT


@contextlib.contextmanager
def forced(implementation: str) -> Iterator[None]:
    """Within the block, ``auto`` means ``implementation`` (sets ``$BALLBOT_IMPLEMENTATION``)."""
    resolve(implementation)
    old = os.environ.get(ENV_VAR)
    os.environ[ENV_VAR] = implementation
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(ENV_VAR, None)
        else:
            os.environ[ENV_VAR] = old


# -- specs --------------------------------------------------------------------------------------


def model_spec(model: PackedModel) -> np.ndarray:
    """Spec of a :class:`~ballbot.model.spatial.SpatialModel`."""
    return np.array(
        equations.model_spec(model.params, model.damping, model.structure), dtype=float
    )


def _own_kind(obj: object) -> int | None:
    """``core_kind`` as declared by the object's class itself (not inherited), or None."""
    kind = vars(type(obj)).get("core_kind")
    return kind if isinstance(kind, int) else None


def controller_spec(controller: object) -> np.ndarray | None:
    """Spec of a compiled controller, or None for any other controller class.

    Such a class declares its number in the core as ``core_kind`` (0 pd, 1 id25, 2 id3d,
    3 linear feedback, the one generic path of every gain matrix: the LQR's and a user's); only
    the class's own attribute counts, so a subclass, which may override ``torque``, runs the
    Python loop. Read this way, this module needs no import of the controllers (which import
    the model, which imports this module).

    Layout: a head of :data:`CTRL_HEAD` entries (kind, kp, kd, kp_yaw, kd_yaw, actuated_yaw,
    swing tilt rate, feedforward, id25's damping reading and D_v, the torque limit, 0 for none),
    the internal model's
    :data:`MODEL_SIZE` (id25, id3d), then K (3 × 10, row-major), N (3 × 6) and the station (2)
    of a linear feedback.
    """
    kind = _own_kind(controller)
    if kind is None:
        return None
    # a class that declares its own core_kind is one of the compiled controllers: 0 pd, 1 id25,
    # 2 id3d, 3 the linear feedback (the casts only tell the type checker so)
    ctrl = cast("_Controller", controller)
    spec = np.zeros(CTRL_SIZE)
    spec[0] = kind
    spec[5] = float(ctrl.actuated_yaw)
    spec[6] = float(ctrl.tilt_rate == "swing")
    spec[10] = ctrl.torque_limit or 0.0
    if kind == 3:
        feedback = cast("_LinearFeedback", controller)
        lin = np.concatenate([feedback.K.reshape(-1), feedback.N.reshape(-1), feedback.station])
        spec[LIN_OFFSET : LIN_OFFSET + len(lin)] = lin
        return spec
    gain_controller = cast("_GainController", controller)
    g = gain_controller.gains
    spec[1:5] = [g.kp, g.kd, g.kp_yaw, g.kd_yaw]
    spec[7] = float(getattr(controller, "feedforward", False))
    if kind == 1:
        planar = cast("_Planar", gain_controller.model)
        spec[8] = float(planar.damping == "thesis")
        spec[9] = planar.params.D_v
        spec[CTRL_HEAD:LIN_OFFSET] = equations.model_spec(planar.params, 0.0, "free")
    elif kind == 2:
        spec[CTRL_HEAD:LIN_OFFSET] = model_spec(cast("PackedModel", gain_controller.model))
    return spec


def reference_spec(reference: object) -> np.ndarray | None:
    """Spec of a thesis reference (``core_kind`` 0 circle, 1 line, 2 upright, declared by the
    class itself as for the controllers), or None for any other reference class."""
    kind = _own_kind(reference)
    if kind == 0:
        circle = cast("_Circle", reference)  # the class declares it: see above
        return np.array([0, circle.amplitude, circle.period, circle.t_setup, 0.0], float)
    if kind == 1:
        line = cast("_Line", reference)
        return np.array([1, line.amplitude, line.period, 0.0, line.heading], float)
    if kind == 2:
        return np.array([2, 0.0, 1.0, 0.0, 0.0], float)
    return None


def sim_spec(
    model: PackedModel, controller: object, reference: object, options: PackedOptions
) -> np.ndarray | None:
    """Spec of a standalone closed loop, or None when some part has no compiled counterpart."""
    c, r = controller_spec(controller), reference_spec(reference)
    if c is None or r is None or options.method != "RK45":
        return None
    cos_fall = math.cos(math.radians(options.fall_tilt_deg))
    tail = [options.rtol, options.atol, options.max_step, cos_fall]
    return np.concatenate([model_spec(model), c, r, np.array(tail, dtype=float)])


def failure(status: int, t: float, fall_tilt_deg: float) -> tuple[str, str]:
    """(status, reason) of a compiled run that ended early, worded as the Python path words it."""
    if status == ST_FELL:
        return "fell", f"body tilt exceeded {fall_tilt_deg:g} deg at t = {t:.3f} s"
    if status == ST_STATE:
        return "non_finite", f"non-finite state at t = {t:.4f} s"
    if status == ST_CTRL:
        return "non_finite", f"controller returned a non-finite torque at t = {t:.4f} s"
    if status == ST_DERIV:
        return "non_finite", f"non-finite derivative at t = {t:.4f} s"
    if status == ST_MODEL:
        return (
            "solver_failure",
            f"model evaluation failed at t = {t:.4f} s: singular or non-finite constraint system",
        )
    if status == ST_SMALL:
        return (
            "solver_failure",
            f"integrator failed at t = {t:.4f} s: "
            "Required step size is less than spacing between numbers.",
        )
    return "non_finite", f"status {status} at t = {t:.4f} s"
