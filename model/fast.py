"""The compiled fast path: :mod:`ballbot.model._core` (``model/_core.c``) and what it is told.

The Python modules (:mod:`.spatial`, :mod:`.controllers`, :mod:`.references`,
:mod:`.simulation`, :mod:`ballbot.mjcf.plant`) are the straightforward reference implementation;
``_core`` computes the same things from flat float64 *spec* arrays packed here:

* the model's derivative (the 6–10 unknown reduced form of M U = N, generated from
  :mod:`.equations` into ``model/_generated.h``), forward and inverse solves, the reset
  projection;
* the thesis controllers (pd, id25, id3d), linear state feedback (the LQR's) and the
  references (circle, line, upright), traced from their one text (model/laws.py) into
  ``model/_laws.h``;
* a whole reset interval of the standalone closed loop, stepped as scipy's RK45 steps it;
* not the MuJoCo closed loop: that is ``ballbot.mjcf._loop`` (``mjcf/_loop.c``), which compiles
  the same shared C (``model/_core.h``) and whose spec ``ballbot.mjcf.plant.mj_spec`` packs; this
  package imports nothing of MuJoCo.

Which path runs is chosen per object by ``implementation``: ``"compiled"``, ``"python"`` or
``"auto"`` (compiled when built; the environment variable ``BALLBOT_IMPLEMENTATION`` overrides
``auto``). A controller or reference of a class not registered with :mod:`.laws` (a user's
own, or a subclass) always runs on the Python path. ``tests/test_fast.py`` holds the two
paths to round-off of each other.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from . import equations, laws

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
    drive_inertia: np.ndarray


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

# Layout constants (must match _core.c; checked on import). The controllers' and references'
# spec sizes are the generated core's (model/_laws.h, from model/laws.py's registry, which this
# module does not import: see controller_spec).
CORE_ABI = 8
MODEL_SIZE = sum(size for _, size in equations.MODEL_SPEC)  # 12: model/equations.py's list
CTRL_HEAD = laws.CONTROLLER_HEAD  # kind, torque limit (0: none), then the law's parameters
REF_HEAD = laws.REFERENCE_HEAD  # kind, then the reference's parameters
REC_COLS = 39


def build_problem(module: Any, home: str, layout: tuple[int, ...]) -> str | None:
    """Why the built extension ``module`` cannot serve the sources of the file ``home``, or
    None: it was found outside their folder (another tree's build, through the import path), or
    its ``abi()`` is not ``layout`` (a build older than the sources; ``layout[0]`` the ABI)."""
    name = module.__name__
    if os.path.dirname(os.path.abspath(module.__file__ or "")) != os.path.dirname(
        os.path.abspath(home)
    ):  # pragma: no cover - another tree's build found through the import path
        return (
            f"{name} was found at {module.__file__}, not beside {home}: another tree's build; "
            "build this one (pip install -e .)"
        )
    if module.abi() != layout:  # pragma: no cover - a stale build
        return (
            f"{name} is stale (layout {module.abi()}, this source's ABI {layout[0]}); "
            "reinstall: pip install -e ."
        )
    return None


if _BUILT:
    CTRL_SIZE, REF_SIZE = compiled.abi()[2:4]
else:  # pragma: no cover - without a build no spec is packed
    CTRL_SIZE = REF_SIZE = 0
#: the drive's motor saturation in a sim spec (:func:`motor_spec`; _core.c's layout)
MOTORS_MAX = 4
MOTOR_SIZE = 3 + 6 * MOTORS_MAX
SIM_SIZE = MODEL_SIZE + CTRL_SIZE + REF_SIZE + MOTOR_SIZE + 4
#: why the built extension cannot be used (:func:`build_problem`), or None. A stale build is not
#: an import error: tools/codegen.py, which regenerates what the build is made from, imports
#: this package; every request for the compiled path raises with this reason.
_LAYOUT = (CORE_ABI, MODEL_SIZE, CTRL_SIZE, REF_SIZE, SIM_SIZE, REC_COLS)
STALE = build_problem(compiled, __file__, _LAYOUT) if _BUILT else None
_BUILT = _BUILT and STALE is None

# status codes of _core.segment and of ballbot.mjcf._loop.mj_loop (model/_core.h)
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
    if STALE is not None:
        raise RuntimeError(STALE)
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
        equations.model_spec(model.params, model.damping, model.structure, model.drive_inertia),
        dtype=float,
    )


def _own_kind(obj: object) -> int | None:
    """``core_kind`` as given to the object's class itself (not inherited), or None."""
    kind = vars(type(obj)).get("core_kind")
    return kind if isinstance(kind, int) else None


@functools.cache
def _built_kind(cls: type, which: int) -> int | None:
    """The number of ``cls``'s law in the build (found by its layout and its law's digest,
    :func:`~ballbot.model.trace.fingerprint`), or None when the build has no law of that
    class's name (a class registered after it was built: it runs on the Python path). A law of
    that name with another layout or another C is a stale build: refused."""
    from . import trace

    built = compiled.layouts()[which]
    mine = trace.fingerprint(cls, ("controller", "reference")[which])
    if mine in built:
        return built.index(mine)
    name = cls.__name__ + "("
    if any(b.startswith(name) for b in built):
        raise RuntimeError(
            f"ballbot.model._core is stale: its law of {cls.__name__} is not the class's "
            f"({mine} is not among {', '.join(built)}); regenerate and rebuild "
            "(tools/codegen.py; pip install -e .)"
        )
    return None


def _law_spec(obj: object, which: int, head: list[float], size: int) -> np.ndarray | None:
    """The spec of a compiled law's object: its number in the build, ``head``, then its
    parameters packed in its class's ``SPEC`` order (model/laws.py), zero-padded to ``size``;
    None for a class not compiled."""
    if _own_kind(obj) is None:
        return None
    cls: type = type(obj)
    kind = _built_kind(cls, which)
    if kind is None:
        return None
    flat = [float(kind), *head, *laws.pack(cls, obj.parameters())]  # type: ignore[attr-defined]
    spec = np.zeros(size)
    spec[: len(flat)] = flat
    return spec


def controller_spec(controller: object) -> np.ndarray | None:
    """Spec of a compiled controller, or None for any other controller class.

    A compiled controller's class is registered with :func:`laws.controller`, which gives it
    its number in the core (``core_kind``); only the class's own attribute counts, so a
    subclass, which may override ``torque``, runs the Python loop. Layout: the kind, the torque
    limit (0 for none), then the law's parameters (model/laws.py's ``pack``)."""
    limit = getattr(controller, "torque_limit", None)
    return _law_spec(controller, 0, [float(limit or 0.0)], CTRL_SIZE)


def reference_spec(reference: object) -> np.ndarray | None:
    """Spec of a compiled reference (registered with :func:`laws.reference`), or None for any
    other reference class: the kind, then its parameters."""
    return _law_spec(reference, 1, [], REF_SIZE)


def sim_spec(
    model: PackedModel, controller: object, reference: object, options: PackedOptions
) -> np.ndarray | None:
    """Spec of a standalone closed loop, or None when some part has no compiled counterpart."""
    c, r, m = controller_spec(controller), reference_spec(reference), motor_spec(model)
    if c is None or r is None or m is None or options.method != "RK45":
        return None
    cos_fall = math.cos(math.radians(options.fall_tilt_deg))
    tail = [options.rtol, options.atol, options.max_step, cos_fall]
    return np.concatenate([model_spec(model), c, r, m, np.array(tail, dtype=float)])


def motor_spec(model: object) -> np.ndarray | None:
    """The sim spec's motor block (_core.c): the plant's drive's motor limit and its maps
    M = Drive.motor_torques's (n_m × n_in) and A = Drive.torque_matrix (3 × n_m), zero-padded;
    all zeros without a drive or a limit; None for a drive of more than MOTORS_MAX driven
    wheels (the Python loop saturates it)."""
    out = np.zeros(MOTOR_SIZE)
    drive = getattr(model, "drive", None)
    if drive is None or drive.motor_limit is None:
        return out
    r, n_in = model.params.r, model.n_inputs  # type: ignore[attr-defined]
    A = drive.torque_matrix(r)
    n_m = A.shape[1]
    if n_m > MOTORS_MAX:
        return None
    M = np.zeros((MOTORS_MAX, 3))
    M[:n_m, :n_in] = drive.motor_map(r, n_in)
    A_pad = np.zeros((3, MOTORS_MAX))
    A_pad[:, :n_m] = A
    out[:3] = (drive.motor_limit, n_in, n_m)
    out[3 : 3 + 3 * MOTORS_MAX] = M.ravel()
    out[3 + 3 * MOTORS_MAX :] = A_pad.ravel()
    return out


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
