"""The validation report's figure conventions, shared by every experiment's figures (PNG), and
the staged checks' own figure. Each figure names the report section it supports, so the report
can put it next to the claim or check it backs.

Conventions, the same in every figure:
- Each engine and MuJoCo form has one fixed style (:data:`STYLE`): a colour plus a solid,
  dashed or dash-dotted line. Where engines are overlaid, a difference panel (MuJoCo −
  standalone) shows what the eye cannot separate.
- Legends sit outside the axes, never on the data.
- Sweep maps use one colour range per quantity across engines, ticks at the sampled amplitudes
  and periods, and the values printed in the cells. A value at the noise level of a quantity
  that is zero by symmetry is masked, not coloured.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from .experiment import SECTIONS
from .records import Check

STYLE = {
    "standalone": {"color": "#1f77b4", "ls": "-", "lw": 1.6},
    "mujoco": {"color": "#d62728", "ls": "--", "lw": 1.2},
    "mujoco-freebody": {"color": "#2ca02c", "ls": ":", "lw": 1.4},
    "mujoco-frictionloss": {"color": "#ff7f0e", "ls": "-.", "lw": 1.2},
}
REFERENCE = {"color": "k", "ls": (0, (1, 2)), "lw": 0.9}
PLANAR = {"color": "0.55", "ls": "-", "lw": 3.0, "alpha": 0.6}
MARKER = {"standalone": "o", "mujoco": "x", "mujoco-freebody": "+", "mujoco-frictionloss": "s"}
ANNOTATE_MAX_CELLS = 40  # print the values in the cells of grids up to this size


def style(engine: str) -> dict:
    return STYLE.get(engine, {"color": "0.3", "ls": "-", "lw": 1.0})


def legend_below(fig, ncol: int | None = None) -> None:
    """One legend for the figure, below the axes (off the data)."""
    handles, labels = {}, []
    for ax in fig.axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in handles:
                handles[lab] = h
                labels.append(lab)
    if labels:
        fig.legend(
            [handles[lab] for lab in labels],
            labels,
            loc="outside lower center",
            ncol=ncol or min(len(labels), 5),
            fontsize=8,
            frameon=False,
        )


def new_figure(ncols: int, nrows: int = 1, width: float = 5.0, height: float = 3.4):
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(width * ncols, height * nrows + 0.6),
        layout="constrained",
        squeeze=False,
    )
    return fig, axes


def grid_ticks(ax, periods, amps) -> None:
    ax.set_xticks(periods, [f"{t:g}" for t in periods], fontsize=7)
    ax.set_yticks(amps, [f"{a:g}" for a in amps], fontsize=7)


def annotate(ax, grid, periods, amps, fmt: str, image=None) -> None:
    """The values in the cells; white on the dark half of the colour map."""
    if grid.size > ANNOTATE_MAX_CELLS:
        return
    for i, a in enumerate(amps):
        for j, t in enumerate(periods):
            v = grid[i, j]
            if isinstance(v, np.ma.core.MaskedConstant) or math.isnan(v):
                continue
            dark = image is not None and sum(image.to_rgba(v)[:3]) < 1.5
            colour = "white" if dark else "black"
            ax.text(t, a, format(v, fmt), ha="center", va="center", fontsize=6.5, color=colour)


def extent(periods, amps):
    def half(v):
        return (v[1] - v[0]) / 2 if len(v) > 1 else 0.5

    return (
        periods[0] - half(periods),
        periods[-1] + half(periods),
        amps[0] - half(amps),
        amps[-1] + half(amps),
    )


class Gallery:
    """Where the report's figures go: ``add(name, caption, section, fig)`` saves a figure as
    PNG into ``out_dir`` and records it for the report."""

    def __init__(self, out_dir: Path) -> None:
        self.out_dir = out_dir
        self.made: list[tuple[str, str, str]] = []

    def add(self, name: str, caption: str, section: str, fig) -> None:
        if section not in SECTIONS:  # it would be written and never shown
            raise ValueError(f"figure {name}: unknown report section {section!r}")
        if any(name == made for made, _, _ in self.made):
            raise ValueError(f"figure {name} drawn twice")
        fig.savefig(self.out_dir / name, dpi=100)
        plt.close(fig)
        self.made.append((name, caption, section))


def convergence(checks: list[Check], add) -> None:
    """Stage 5: the MuJoCo–standalone difference against the time step."""
    conv = [c for c in checks if c.stage == 5]
    if not conv:
        return
    fig, ((ax,),) = new_figure(1, width=7.0, height=3.6)
    for c in conv:
        d = c.details
        ax.loglog(
            d["timesteps_s"], d["tilt_error_rad"], "o-", label=f"{c.id} (order {d['order']:.2f})"
        )
    ax.set(
        xlabel="MuJoCo time step (s)",
        ylabel="tilt difference after 0.5 s (rad)",
        title="MuJoCo (implicitfast) − standalone",
    )
    legend_below(fig, ncol=2)
    add("convergence.png", "Stage 5: the MuJoCo–standalone difference shrinks ∝ dt.", "checks", fig)
