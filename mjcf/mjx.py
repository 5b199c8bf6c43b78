"""The MJCF twin in MJX (MuJoCo in JAX), driven by the same controllers as the CPU twin.

:class:`MJXSimulator` is :class:`~ballbot.mjcf.plant.MuJoCoSimulator` with the physics step done
by a jitted ``mjx.step`` on the device (JAX's default float32 unless ``jax_enable_x64`` is set):
the MJX state stays on the device, and after each step its qpos, qvel and time are copied into
the simulator's ``MjData``, from which the controller measures, the samples are recorded and the
constraint quality is evaluated (in float64, by the CPU ``mj_forward`` of the plant). The loop is
the plant's Python loop (one controller call per step), so it is slow on a CPU — it measures the
MJX physics, it is not how to batch MJX. A step that turns the MJX state non-finite ends the run
(``non_finite``), as a MuJoCo warning ends a CPU run. Needs the ``mjx`` extra.

The default physics options are the MJX scenes' (``option_set="mjx"``: ``scene_mjx.xml``,
``scene_imd_mjx.xml``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np

from .plant import MuJoCoOptions, MuJoCoSimulator

if TYPE_CHECKING:
    from mujoco.mjx import Data as MjxData

    from ballbot.model import BallbotParams
    from ballbot.model.controllers import Controller
    from ballbot.model.references import ReferenceSample
    from ballbot.model.trajectory import Trajectory


def _mjx() -> tuple[ModuleType, ModuleType]:
    try:
        import jax
        from mujoco import mjx
    except ImportError as exc:  # pragma: no cover (the dev install has the extra)
        raise ImportError(
            "MJX needs the 'mjx' extra: pip install 'ballbot-workbench[mjx]'"
        ) from exc
    return jax, mjx


class MJXSimulator(MuJoCoSimulator):
    """Closed-loop simulation of the MJCF twin stepped by MJX."""

    engine = "mjx"

    def __init__(
        self,
        params: BallbotParams,
        variant: str,
        controller: Controller,
        reference: Callable[[float], ReferenceSample],
        options: MuJoCoOptions | None = None,
    ) -> None:
        jax, mjx = _mjx()
        options = options or MuJoCoOptions(option_set="mjx")
        # the compiled loop calls the CPU mj_step: the Python loop steps MJX
        options = dataclasses.replace(options, implementation="python")
        super().__init__(params, variant, controller, reference, options)
        self._jax = jax
        self._mjx = mjx
        self.mx = mjx.put_model(self.model)
        self._jit_step = jax.jit(mjx.step)
        self._dx: MjxData | None = None
        self._failure = ""

    def static_metadata(self) -> dict[str, Any]:
        meta = super().static_metadata()
        dtype = "float64" if self._jax.config.jax_enable_x64 else "float32"
        meta["mjx"] = {"jax": self._jax.__version__, "dtype": dtype}
        return meta

    def run(
        self,
        duration: float,
        x0: np.ndarray | None = None,
        progress: Callable[[float, float], None] | None = None,
        on_samples: Callable[[Trajectory], None] | None = None,
    ) -> Trajectory:
        self._dx, self._failure = None, ""  # put on the device at the first step, from x0
        return super().run(duration, x0, progress, on_samples)

    def _step(self) -> None:
        d = self.data
        if self._dx is None:
            self._dx = self._mjx.put_data(self.model, d)
        dx = self._jit_step(self.mx, self._dx.replace(ctrl=self._jax.numpy.asarray(d.ctrl)))
        self._dx = dx
        qpos, qvel = np.asarray(dx.qpos, dtype=float), np.asarray(dx.qvel, dtype=float)
        if not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel))):
            self._failure = (
                f"MJX state turned non-finite by t = {d.time + self.model.opt.timestep:.4f} s"
            )
            return
        d.qpos[:], d.qvel[:] = qpos, qvel
        d.time = float(dx.time)

    def _step_failure(self, t: float) -> str:
        return self._failure or super()._step_failure(t)
