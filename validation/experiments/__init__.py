"""The thesis's experiments, one module each (validation/experiment.py says what a module
declares); ``ballbot validate`` runs them in this order, which is the report's order of claims
and figures:

- :mod:`.fig3_3`: the 3D model on a line against the planar model (§3.4);
- :mod:`.fig4_3`: the spiral-out to a circle on every engine and form, the headline (§4.3.2);
- :mod:`.gains`: the attitude error under each controller at the thesis's gains (Figs 4.4–4.11);
- :mod:`.sweeps`: yaw rate, radius and speed over amplitude and period (Figs 4.12–4.14);
- :mod:`.steady_speed`: the steady speed, its sensitivity and the start-up time (§4.3.5);
- :mod:`.forms`: the MuJoCo formulations side by side (from Fig 4.3's runs and stage 2);
- :mod:`.controllers`: the controllers side by side (tracking, pushes, initial tilts);
- :mod:`.drives`: the drive-level twins against the standalone model with the drive (issue 25).
"""

from __future__ import annotations

from ..experiment import Context
from ..records import Run
from . import controllers, drives, fig3_3, fig4_3, forms, gains, steady_speed, sweeps

EXPERIMENTS = (fig3_3, fig4_3, gains, sweeps, steady_speed, forms, controllers, drives)


def runs(ctx: Context) -> list[Run]:
    """Every experiment's runs at the context's level, in order (names unique)."""
    return [r for e in EXPERIMENTS for r in e.runs(ctx)]
