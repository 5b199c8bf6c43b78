"""Attitude references (docs/design.md §4): what the controllers are asked to track.

A reference maps time t (s) to a :class:`ReferenceSample`: the swing attitude θ_ref = (θ_x, θ_y)
(rad, docs/design.md §4) with its first and second time derivatives, and the yaw reference ψ_ref.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from . import laws

REFERENCES = ("circle", "line", "upright")


@dataclass(frozen=True)
class ReferenceSample:
    """θ_ref (2,), θ̇_ref (2,), θ̈_ref (2,) in rad, rad/s, rad/s²; ψ_ref (rad)."""

    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    psi: float = 0.0


class _Traced:
    """A reference whose law is declared once (model/laws.py): its fields are its parameters,
    and a sample is its law evaluated with numbers."""

    def parameters(self) -> dict[str, Any]:
        return vars(self)

    @staticmethod
    def law(a: Any, c: Any, t: Any) -> tuple[Any, Any, Any, Any]:
        raise NotImplementedError

    def __call__(self, t: float) -> ReferenceSample:
        theta, theta_dot, theta_ddot, psi = laws.evaluate(type(self), self.parameters(), t)
        # fresh arrays: a sample's arrays are the caller's to change
        return ReferenceSample(np.array(theta), np.array(theta_dot), np.array(theta_ddot),
                               float(psi))  # fmt: skip


def _check_shape(amplitude: float, period: float) -> None:
    if not np.isfinite(amplitude) or amplitude < 0:
        raise ValueError(f"amplitude must be finite and >= 0, got {amplitude}")
    if not np.isfinite(period) or period <= 0:
        raise ValueError(f"period must be positive, got {period}")


@laws.reference
@dataclass(frozen=True)
class CircleReference(_Traced):
    """Circular attitude profile with spiral-out, thesis (4.6)–(4.7) and §4.3.

    a(t) = A·min(t / t_setup, 1); θ_x = a sin(2πt/T), θ_y = a cos(2πt/T). Starts upright.

    Attributes:
        amplitude: A_max (rad).
        period: t_cycle (s).
        t_setup: spiral-out duration (s); 0 starts on the circle.
    """

    amplitude: float
    period: float
    t_setup: float = 10.0
    name: str = "circle"
    SPEC: ClassVar[tuple[laws.Param, ...]] = (
        laws.Param("amplitude", check="nonnegative"), laws.Param("period", check="positive"),
        laws.Param("t_setup", check="nonnegative"))  # fmt: skip

    def __post_init__(self) -> None:
        _check_shape(self.amplitude, self.period)
        if not np.isfinite(self.t_setup) or self.t_setup < 0:
            raise ValueError(f"t_setup must be >= 0, got {self.t_setup}")

    @staticmethod
    def law(a: Any, c: Any, t: Any) -> tuple[Any, Any, Any, Any]:
        w = 2.0 * a.pi / c.period
        spiral = a.both(a.gt(c.t_setup, 0.0), a.lt(t, c.t_setup))
        amp, amp_dot = a.select(spiral, lambda: (c.amplitude * t / c.t_setup,
                                                 c.amplitude / c.t_setup), (c.amplitude, 0.0))  # fmt: skip
        s, co = a.sin(w * t), a.cos(w * t)
        theta = a.vec(amp * s, amp * co)
        theta_dot = a.vec(amp_dot * s + amp * w * co, amp_dot * co - amp * w * s)
        theta_ddot = a.vec(2 * amp_dot * w * co - amp * w * w * s,
                           -2 * amp_dot * w * s - amp * w * w * co)  # fmt: skip
        return theta, theta_dot, theta_ddot, 0.0

@laws.reference
@dataclass(frozen=True)
class LineReference(_Traced):
    """Accelerate-then-stop on a straight line (as in thesis Fig 3.3).

    The body leans toward ``heading`` with tilt A sin²(2πt/T) for t ∈ [0, T/2] (accelerate),
    then away from it with the same profile for t ∈ [T/2, T] (decelerate), then stays upright.

    Attributes:
        amplitude: peak tilt A (rad).
        period: T (s), total duration of the manoeuvre.
        heading: direction of travel in the x–y plane (rad from world x).
    """

    amplitude: float
    period: float
    heading: float = 0.0
    name: str = "line"
    SPEC: ClassVar[tuple[laws.Param, ...]] = (
        laws.Param("amplitude", check="nonnegative"), laws.Param("period", check="positive"),
        laws.Param("heading"))  # fmt: skip

    def __post_init__(self) -> None:
        _check_shape(self.amplitude, self.period)

    @property
    def axis(self) -> np.ndarray:
        """Horizontal tilt axis (θ direction): leaning toward h is a rotation about e_z × h."""
        return np.array([-np.sin(self.heading), np.cos(self.heading)])

    @staticmethod
    def law(a: Any, c: Any, t: Any) -> tuple[Any, Any, Any, Any]:
        T = c.period

        def moving() -> tuple[Any, ...]:
            w = 2.0 * a.pi / T
            sign = a.select(a.lt(t, 0.5 * T), 1.0, -1.0)
            sn = a.sin(w * t)
            s = sign * c.amplitude * (sn * sn)
            s_dot = sign * c.amplitude * w * a.sin(2 * w * t)
            s_ddot = sign * c.amplitude * 2 * w * w * a.cos(2 * w * t)
            n0, n1 = -a.sin(c.heading), a.cos(c.heading)  # the tilt axis
            return s * n0, s * n1, s_dot * n0, s_dot * n1, s_ddot * n0, s_ddot * n1

        active = a.both(a.ge(t, 0.0), a.lt(t, T))
        v = a.select(active, moving, (0.0,) * 6)
        return a.vec(v[0], v[1]), a.vec(v[2], v[3]), a.vec(v[4], v[5]), 0.0

@laws.reference
@dataclass(frozen=True)
class UprightReference(_Traced):
    """Hold upright, heading 0."""

    name: str = "upright"
    SPEC: ClassVar[tuple[laws.Param, ...]] = ()

    @staticmethod
    def law(a: Any, c: Any, t: Any) -> tuple[Any, Any, Any, Any]:
        zero = a.vec(0.0, 0.0)
        return zero, zero, zero, 0.0

def make_reference(
    name: str, amplitude: float, period: float, t_setup: float, heading: float = 0.0
) -> CircleReference | LineReference | UprightReference:
    """Reference by CLI name; angles in rad."""
    if name == "circle":
        return CircleReference(amplitude, period, t_setup)
    if name == "line":
        return LineReference(amplitude, period, heading)
    if name == "upright":
        return UprightReference()
    raise ValueError(f"unknown reference {name!r}; choose one of {', '.join(REFERENCES)}")
