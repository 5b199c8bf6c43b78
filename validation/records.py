"""The validation's typed records (docs/design.md §6): what an experiment plans (:class:`Run`),
what a run gave (:class:`Result`, read from the cache entry), what a comparison found
(:class:`Check`, with its typed :class:`Subject`) and what the thesis claims (:class:`Claim`).

The JSON forms are unchanged: a cache entry is still the dict :func:`scenarios.run_scenario`
writes, and :meth:`Check.as_dict` / :meth:`Claim.as_dict` give ``metrics.json``'s items
(``metrics.schema.json``). Nothing is ever read back out of a name or an id: an experiment says
what a run or a check is about in typed fields, and the report and the figures select on them.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import KW_ONLY, dataclass, field
from typing import Any

import numpy as np

from ballbot.model.analysis import SteadyMetrics, SteadyWindow

from .scenarios import Scenario


def form_label(engine: str, mujoco_form: str = "tree", mujoco_imd: str | None = None) -> str:
    """The engine-and-form label: standalone, mujoco, mujoco-freebody, mujoco-frictionloss,
    mujoco-damper (mjx likewise); ``mujoco_imd`` None is the file's own IMD."""
    if engine == "standalone":
        return "standalone"
    return (engine + ("-freebody" if mujoco_form == "freebody" else "")
            + (f"-{mujoco_imd}" if mujoco_imd else ""))  # fmt: skip


def form_of(s: Scenario) -> str:
    """The engine-and-form label of a scenario (:func:`form_label`)."""
    return form_label(s.engine, s.mujoco_form, s.mujoco_imd)


#: forms that are measured and shown, never checked: the soft IMD damper of the 0.3.0 files,
#: kept so that a user sees what a soft IMD costs (the report's forms section, ballbot accuracy)
MEASURED_ONLY = ("-damper",)


def measured_only(form: str) -> bool:
    return form.endswith(MEASURED_ONLY)


@dataclass(frozen=True)
class Run:
    """A scenario as an experiment plans it.

    Attributes:
        scenario: what runs (its name is the cache's and the report's label).
        experiment: its family, the ``NAME`` of the experiment module that plans it (``fig4_3``,
            ``tracking`` of gains.py, ``sweep`` of sweeps.py, ``speed`` and ``startup`` of
            steady_speed.py, ``controllers``): the first segment of its name and of its pair
            checks' ids, and their ``family``.
        case: the label of the case it belongs to when the case runs on several engines or
            MuJoCo forms (the scenario's name without its form), or None: a run of one form,
            never paired.
    """

    scenario: Scenario
    experiment: str
    case: str | None = None

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def form(self) -> str:
        return form_of(self.scenario)


@dataclass(frozen=True)
class Series:
    """The light time series a result keeps for plots and trajectory comparisons (10 Hz)."""

    t: np.ndarray
    err_deg: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw_rate: np.ndarray
    theta_x: np.ndarray
    theta_y: np.ndarray

    @classmethod
    def from_entry(cls, d: Mapping[str, Any] | None) -> Series | None:
        if not d or "theta_x" not in d:
            return None
        return cls(**{k: np.asarray(d[k], dtype=float) for k in cls.__dataclass_fields__})


def _steady_of(d: Mapping[str, Any] | None) -> SteadyMetrics | None:
    if not d:
        return None
    return SteadyMetrics(**{**d, "window": SteadyWindow(**d["window"])})


@dataclass(frozen=True)
class Result:
    """What one run gave: its :class:`Run` and the cache entry's figures, typed.

    ``entry`` is the cache entry itself, kept for ``metrics.json``'s scenario rows.
    """

    run: Run
    status: str
    reason: str
    t_end: float
    steady: SteadyMetrics | None
    steady_note: str
    series: Series | None
    max_speed_mps: float | None
    peak_torque_nm: float | None
    final_tilt_deg: float | None
    residuals_max: Mapping[str, float]
    wall_time_s: float | None
    entry: Mapping[str, Any] = field(repr=False)

    @classmethod
    def from_entry(cls, run: Run, entry: Mapping[str, Any]) -> Result:
        return cls(
            run=run,
            status=entry.get("status", "?"),
            reason=entry.get("reason", ""),
            t_end=entry.get("t_end", 0.0),
            steady=_steady_of(entry.get("steady")),
            steady_note=entry.get("steady_note", ""),
            series=Series.from_entry(entry.get("series")),
            max_speed_mps=entry.get("max_speed_mps"),
            peak_torque_nm=entry.get("peak_torque_nm"),
            final_tilt_deg=entry.get("final_tilt_deg"),
            residuals_max=entry.get("residuals_max", {}),
            wall_time_s=entry.get("wall_time_s"),
            entry=entry,
        )

    @property
    def name(self) -> str:
        return self.run.name

    @property
    def scenario(self) -> Scenario:
        return self.run.scenario

    @property
    def form(self) -> str:
        return self.run.form

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def steady_figures(self) -> SteadyMetrics | None:
        """The steady figures of a completed run (None when it ended early or had none)."""
        return self.steady if self.ok else None

    @property
    def not_steady(self) -> bool:
        """A completed run whose steadiness test failed (its figures are over the window)."""
        s = self.steady_figures
        return s is not None and s.steady is False


class Results(Mapping[str, Result]):
    """The results of a validation, by scenario name, in the order they were planned; selected
    by their typed fields (:meth:`where`), never by their names."""

    def __init__(self, results: Mapping[str, Result] | None = None) -> None:
        self._by_name: dict[str, Result] = dict(results or {})

    @classmethod
    def of(cls, runs: list[Run], entries: Mapping[str, Mapping[str, Any]]) -> Results:
        return cls({r.name: Result.from_entry(r, entries[r.name]) for r in runs})

    def __getitem__(self, name: str) -> Result:
        return self._by_name[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._by_name)

    def __len__(self) -> int:
        return len(self._by_name)

    def __or__(self, other: Results) -> Results:
        return Results({**self._by_name, **other._by_name})

    def where(self, experiment: str | tuple[str, ...], form: str | None = None,
              **fields: Any) -> list[Result]:  # fmt: skip
        """The results of ``experiment`` (one or several) in ``form`` whose scenario has every
        one of ``fields`` (Scenario attributes)."""
        families = (experiment,) if isinstance(experiment, str) else experiment
        return [
            r
            for r in self._by_name.values()
            if r.run.experiment in families
            and (form is None or r.form == form)
            and all(getattr(r.scenario, k) == v for k, v in fields.items())
        ]

    def one(self, experiment: str | tuple[str, ...], form: str | None = None,
            **fields: Any) -> Result | None:  # fmt: skip
        """The single result :meth:`where` selects, or None (a level or engine set without it)."""
        found = self.where(experiment, form, **fields)
        if len(found) > 1:
            raise LookupError(f"{len(found)} results of {experiment} match {fields} in {form}")
        return found[0] if found else None


@dataclass(frozen=True)
class Subject:
    """What a check compares, in typed fields, so that the report and the figures select checks
    without reading their ids.

    Attributes:
        family: ``instant`` (stage 2) or the experiment of a pair (``fig4_3``, ``sweep``, …).
        form: the engine-and-form label compared (:func:`form_of`).
        quantity: what is compared (a stage-2 key, a pair's quantity, ``push``…).
        variant, controller, amplitude_deg, period: the case's coordinates, where it has them
            (keyword-only; named as the Scenario's fields).
        case: a pair's case label (the scenario's name without its form).
        headline: a pair of the report's headline (Fig 4.3): listed among the checks too,
            under the ids stage 4 has always given it (``closed_loop_…``).
    """

    family: str
    form: str
    quantity: str
    _: KW_ONLY
    variant: str | None = None
    controller: str | None = None
    amplitude_deg: float | None = None
    period: float | None = None
    case: str | None = None
    headline: bool = False

    @property
    def is_pair(self) -> bool:
        """A stage-4 pair: its details carry family, case, form and quantity."""
        return self.case is not None


@dataclass(frozen=True)
class Check:
    """One check's record. ``measured`` is a magnitude (an error, a ratio of errors, a distance
    of a fitted order from its value), None for a pair that was not compared."""

    id: str
    stage: int
    name: str
    measured: float | None
    tolerance: float
    passed: bool
    verdict: str
    reason: str
    details: Mapping[str, Any] = field(default_factory=dict)
    subject: Subject | None = None

    @property
    def not_steady(self) -> bool:
        return self.verdict == "not steady"

    @property
    def ratio(self) -> float:
        """measured / tolerance (inf where it cannot be formed)."""
        if self.measured is None or not self.tolerance:
            return math.inf
        return self.measured / self.tolerance

    def as_dict(self) -> dict[str, Any]:
        """The check as ``metrics.json`` records it."""
        details = dict(self.details)
        if self.subject is not None and self.subject.is_pair:
            s = self.subject
            details = {"family": s.family, "case": s.case, "form": s.form,
                       "quantity": s.quantity, **details}  # fmt: skip
        out: dict[str, Any] = {
            "id": self.id,
            "stage": self.stage,
            "name": self.name,
            "measured": self.measured,
            "tolerance": self.tolerance,
            "passed": self.passed,
            "verdict": self.verdict,
            "reason": self.reason,
            "details": details,
        }
        return out


def check(cid: str, stage: int, name: str, measured: float, tolerance: float, reason: str,
          details: Mapping[str, Any] | None = None, passed: bool | None = None,
          subject: Subject | None = None) -> Check:  # fmt: skip
    """One check. ``measured`` passes when 0 <= measured <= tolerance. A negative value fails,
    since it means a signed difference reached the comparison (a lost ``abs``)."""
    measured = float(measured)
    ok = bool(0.0 <= measured <= tolerance) if passed is None else bool(passed)
    ok = ok and bool(np.isfinite(measured)) and measured >= 0.0
    return Check(cid, stage, name, measured, float(tolerance), ok, "passed" if ok else "failed",
                 reason, dict(details or {}), subject)  # fmt: skip


def not_compared(cid: str, stage: int, name: str, reason: str, subject: Subject) -> Check:
    """A pair that was not compared on its steady figures (a run of it is not steady): it
    neither passes nor fails, and the report lists it apart."""
    return Check(cid, stage, name, None, 0.0, True, "not steady", reason, {}, subject)


@dataclass(frozen=True)
class Claim:
    """One of the thesis's claims and what this project measures for it."""

    claim: str
    source: str
    verdict: str
    evidence: str

    def as_dict(self) -> dict[str, str]:
        return {"claim": self.claim, "source": self.source, "verdict": self.verdict,
                "evidence": self.evidence}  # fmt: skip
