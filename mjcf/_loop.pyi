"""Type stub of the compiled MuJoCo loop ``ballbot.mjcf._loop`` (``mjcf/_loop.c``).

As for ``ballbot.model._core`` (model/_core.pyi): ``METH_FASTCALL``, positional arguments only,
arrays through the buffer protocol as C-contiguous float64. What each one computes, and the spec
layouts, are in ``mjcf/plant.py`` and ``mjcf/mapping.py``.
"""

import numpy as np
import numpy.typing as npt

_F64 = npt.NDArray[np.float64]

def to_thesis(map_spec: _F64, qpos: _F64, qvel: _F64, out: _F64, /) -> None:
    """The thesis state (26) of a MuJoCo state into ``out``."""

def mj_loop(
    spec: _F64,
    mj_step: int,
    model: int,
    data: int,
    qpos: _F64,
    qvel: _F64,
    ctrl: _F64,
    warnings: tuple[int, int, int],
    qacc_warmstart: _F64,
    i: int,
    n_steps: int,
    every: int,
    report_every: int,
    s_times: _F64,
    s_states: _F64,
    s_tau: _F64,
    s_ref: _F64,
    s_qpos: _F64,
    s_qvel: _F64,
    s_warm: _F64,
    s_ctrl: _F64,
    filled: int,
    ctrl_log: _F64 | None,
    /,
) -> tuple[int, int, int, float, float, int]:
    """The MuJoCo closed loop from step ``i``: (status, i, filled, t_fail, step_seconds,
    finished); ``warnings`` is (address, count, stride in bytes) of the warning counters."""

def abi() -> tuple[int, int, int, int, int]:
    """The layout constants (LOOP_ABI, CTRL_SIZE, REF_SIZE, MAP_SIZE, MJ_SPEC_SIZE)."""
