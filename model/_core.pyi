"""Type stub of the compiled fast path ``ballbot.model._core`` (``model/_core.c``).

The signatures are those of the C method table and its argument parsing: every function is
``METH_FASTCALL`` (positional arguments only), every array argument is read through the buffer
protocol as a C-contiguous float64 buffer (``get_buf``: format ``"d"``; ``out`` and the sample
buffers writable), times go through ``PyFloat_AsDouble``, counts and addresses through
``PyLong_As*``. What each one computes, and the spec layouts, are in ``model/fast.py``.
"""

import numpy as np
import numpy.typing as npt

_F64 = npt.NDArray[np.float64]

def derivative(model_spec: _F64, x: _F64, tau: _F64, out: _F64, /) -> int:
    """ẋ into ``out`` (26); 0, or -1 when the constraint system is singular."""

def solve(model_spec: _F64, x: _F64, tau_or_target: _F64, inverse: object, out: _F64, /) -> int:
    """Forward or (``inverse`` true) inverse solve into ``out`` (29); 0 / -1."""

def project(model_spec: _F64, x: _F64, out: _F64, /) -> int:
    """The reset projection of ``x`` into ``out`` (26); 0 / -1."""

def torque(ctrl_spec: _F64, ref_spec: _F64, t: float, meas: _F64, out: _F64, /) -> int:
    """Controller torque into ``out`` (3) from ``meas`` (13: q_b w_b p_r v_r); 0 / 1."""

def reference(ref_spec: _F64, t: float, out: _F64, /) -> None:
    """Reference sample into ``out`` (7: theta theta_dot theta_ddot psi)."""

def segment(
    sim_spec: _F64,
    t0: float,
    t_bound: float,
    y0: _F64,
    y_end: _F64,
    times: _F64,
    states: _F64,
    filled: int,
    budget: int,
    /,
) -> tuple[int, int, float, int]:
    """One RK45 reset interval: (status, filled, t_stop, nfev)."""

def record(sim_spec: _F64, times: _F64, states: _F64, out: _F64, /) -> None:
    """The per-sample record (``REC_COLS`` columns per sample) into ``out``."""

def thesis_kinematics(model_spec: _F64, states: _F64, out: _F64, /) -> None:
    """w_b, w_r and the energy of each state (7 columns) into ``out``."""

def abi() -> tuple[int, int, int, int, int, int]:
    """The layout constants (CORE_ABI, MODEL_SIZE, CTRL_SIZE, REF_SIZE, SIM_SIZE, REC_COLS)."""

def layouts() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The spec layout of each compiled controller and reference, by kind (model/laws.py's
    ``signature``)."""
