"""What a thesis experiment declares, and what the harness hands it (docs/design.md §6).

Each experiment is a module of ``validation/experiments/`` with a ``NAME`` (its family: the
first segment of its runs' names and its pair checks' ids, e.g. ``tracking`` for gains.py, so
that the ids and the cache keys stay those of the reports before), optionally ``RECORDINGS``
(the file names of the Rerun recordings it writes into a report's folder), and two functions:

- ``runs(ctx) -> list[Run]``: its scenarios at the context's level, run with every other
  experiment's through one pool and one cache;
- ``evaluate(ctx, results, staged) -> Findings``: its judgement (checks and claims), its part
  of ``metrics.json``, its report sections and its figures. ``results`` holds every
  experiment's results (an experiment may read another's: the forms read Fig 4.3's runs);
  ``staged`` the staged checks (stages 1–3, 5, 6).

A new experiment is picked up once it is in :data:`ballbot.validation.experiments.EXPERIMENTS`;
``ballbot validate`` loops over that tuple in order, which is the order of the claims and
figures in the report. Its ``metrics`` entries must be declared in ``metrics.schema.json``
(whose top level admits no other key); its sections and figures name one of :data:`SECTIONS`,
a section of its own key at most once.

Levels: ``quick`` (the test suite's: short runs, a 2 × 2 grid), ``default`` (``make report``:
every experiment, thesis grids at 3° × 2 s (ball_yaw) and 3° × 5 s (IMD)), ``full`` (the
thesis grids at 1° × 1 s on both engines).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ballbot.model import BallbotParams
from ballbot.model.trajectory import Trajectory

from .records import Check, Claim, Result
from .scenarios import Scenario, load_trajectory

LEVELS = ("quick", "default", "full")
NOT_APPLICABLE = "not applicable"
#: the report's sections, in order; an experiment's ``Section`` names one of them
SECTIONS = ("attention", "checks", "pairs", "sweeps", "claims", "controllers", "speed", "forms",
            "drives", "drive_poles", "drive_ripple", "scenarios")  # fmt: skip


def circle_duration(level: str) -> float:
    """The circle runs' length (t_setup 10 s + settle 10 s + the steady window)."""
    return {"quick": 30.0, "default": 40.0, "full": 60.0}[level]


def headline_duration(level: str) -> float:
    """Fig 4.3's and the steady speed's runs: the thesis's 60 s, shorter in the quick level."""
    return 30.0 if level == "quick" else 60.0


def overrides_of(params: BallbotParams) -> dict:
    """The robot's overrides of Table 3.3 ({} for the thesis's robot)."""
    thesis = BallbotParams.thesis().to_dict()
    return {k: v for k, v in params.to_dict().items() if thesis[k] != v}


@dataclass(frozen=True, kw_only=True)
class Context:
    """What every experiment is given.

    Attributes:
        level: ``quick``, ``default`` or ``full``.
        engines: the engines the scenarios run on.
        params: the robot validated (Table 3.3 unless ``validate --params``).
        robot_name: its parameter set's name when it is not Table 3.3's, else None (the claims
            about the thesis's robot are then "not applicable").
        twin_params: overrides of the MJCF twin only (a deliberately wrong twin).
        cache: the scenario cache; ``run_kw``: how :func:`~.scenarios.run_all` runs (jobs,
            quiet, scheduler, pool), for the experiments that run more than their scenarios.
    """

    level: str
    engines: tuple[str, ...]
    params: BallbotParams
    robot_name: str | None = None
    twin_params: dict = field(default_factory=dict)
    cache: Path | None = None
    run_kw: dict = field(default_factory=dict)
    _trajectories: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.level not in LEVELS:
            raise ValueError(f"unknown level {self.level!r}")

    @property
    def robot(self) -> dict:
        """The robot's overrides of Table 3.3 ({} for the thesis's robot)."""
        return overrides_of(self.params)

    def scenario(self, s: Scenario) -> Scenario:
        """``s`` for this context: the robot's parameters under the scenario's own overrides
        (the D_v of the steady-speed runs), the twin's overrides on MuJoCo."""
        if self.robot:
            s = s.with_(params={**self.robot, **s.params})
        return s.for_twin(self.twin_params)

    def trajectory(self, result: Result) -> Trajectory:
        """A kept run's trajectory, loaded from the cache once per validation."""
        s = result.scenario
        if s.name not in self._trajectories:
            assert self.cache is not None, "a kept trajectory needs the cache"
            self._trajectories[s.name] = load_trajectory(s, self.cache)
        return self._trajectories[s.name]

    def claim(self, claim: str, source: str, verdict: str, evidence: str,
              runs: Iterable[Result | None] = (), thesis_specific: bool = True) -> Claim:  # fmt: skip
        """A claim's record. ``runs``: the results the evidence rests on; those not steady are
        named. A claim about the thesis's robot (``thesis_specific``) is "not applicable" to
        another robot; its measurement is still shown."""
        unsteady = [r.name for r in runs if r is not None and r.not_steady]
        if unsteady:
            evidence += "; not steady (figures over the window, not a steady state): " + ", ".join(
                unsteady
            )
        if self.robot_name is not None and thesis_specific:
            robot = self.robot_name
            evidence = (
                f"{NOT_APPLICABLE} (parameters: {robot}): a claim about the thesis's robot "
                f"(Table 3.3); measured for {robot}, {verdict} would be the verdict: {evidence}"
            )
            verdict = NOT_APPLICABLE
        return Claim(claim, source, verdict, evidence)


@dataclass(frozen=True)
class Section:
    """A table of the report: ``key`` one of :data:`SECTIONS`; ``note`` the paragraph above it."""

    key: str
    title: str
    header: list[str]
    rows: list[list[str]]
    note: str | None = None

    def __post_init__(self) -> None:
        if self.key not in SECTIONS:
            raise ValueError(f"unknown report section {self.key!r}")


def cell(v: Any) -> str:
    """A value as a report's table shows it: "–" for none, 3 significant digits for a float."""
    if v is None:
        return "–"
    return f"{v:.3g}" if isinstance(v, float) else str(v)


#: ``add(file name, caption, section, figure)``: how an experiment's figure reaches the report
AddFigure = Callable[[str, str, str, Any], None]


@dataclass
class Findings:
    """What an experiment found: its checks and claims, its entries of ``metrics.json``, its
    report sections, its figures (each drawn by ``figures(add)`` when the report is written)
    and its recordings (file name -> ``write(path)``, a Rerun file of the report)."""

    checks: list[Check] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)
    sections: list[Section] = field(default_factory=list)
    figures: list[Callable[[AddFigure], None]] = field(default_factory=list)
    recordings: dict[str, Callable[[Path], None]] = field(default_factory=dict)


def paired_forms(variant: str, engines: tuple[str, ...]) -> Iterable[tuple[str, dict[str, Any]]]:
    """(form label, Scenario fields) of the forms a tracking or sweep run uses: each engine,
    and for the IMD on MuJoCo both hard forms: the shipped file (its contact pair) and the
    frictionloss IMD under RK4."""
    for engine in engines:
        yield engine, {"engine": engine}
        if engine == "mujoco" and variant == "imd":
            yield (
                "mujoco-frictionloss",
                {"engine": "mujoco", "mujoco_imd": "frictionloss", "mujoco_integrator": "RK4"},
            )


def steady_error(r: Result | None) -> float | None:
    """The steady attitude-error rms (deg) of a completed run, or None."""
    s = r.steady_figures if r is not None else None
    return None if s is None else s.attitude_error_rms_deg
