"""Attitude references (docs/design.md §4): what the controllers are asked to track.

A reference maps time t (s) to a :class:`ReferenceSample`: the swing attitude θ_ref = (θ_x, θ_y)
(rad, docs/design.md §4) with its first and second time derivatives, and the yaw reference ψ_ref.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

REFERENCES = ("circle", "line", "upright")


@dataclass(frozen=True)
class ReferenceSample:
    """θ_ref (2,), θ̇_ref (2,), θ̈_ref (2,) in rad, rad/s, rad/s²; ψ_ref (rad)."""

    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    psi: float = 0.0


def _check_shape(amplitude: float, period: float) -> None:
    if not np.isfinite(amplitude) or amplitude < 0:
        raise ValueError(f"amplitude must be finite and >= 0, got {amplitude}")
    if not np.isfinite(period) or period <= 0:
        raise ValueError(f"period must be positive, got {period}")


@dataclass(frozen=True)
class CircleReference:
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
    #: reference number in the compiled core (read from this class only: see fast.reference_spec)
    core_kind: ClassVar[int] = 0

    def __post_init__(self) -> None:
        _check_shape(self.amplitude, self.period)
        if not np.isfinite(self.t_setup) or self.t_setup < 0:
            raise ValueError(f"t_setup must be >= 0, got {self.t_setup}")

    def __call__(self, t: float) -> ReferenceSample:
        w = 2.0 * np.pi / self.period
        if self.t_setup > 0.0 and t < self.t_setup:
            a, a_dot = self.amplitude * t / self.t_setup, self.amplitude / self.t_setup
        else:
            a, a_dot = self.amplitude, 0.0
        s, c = np.sin(w * t), np.cos(w * t)
        theta = np.array([a * s, a * c])
        theta_dot = np.array([a_dot * s + a * w * c, a_dot * c - a * w * s])
        theta_ddot = np.array(
            [2 * a_dot * w * c - a * w * w * s, -2 * a_dot * w * s - a * w * w * c]
        )
        return ReferenceSample(theta, theta_dot, theta_ddot, 0.0)


@dataclass(frozen=True)
class LineReference:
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
    #: reference number in the compiled core (read from this class only: see fast.reference_spec)
    core_kind: ClassVar[int] = 1

    def __post_init__(self) -> None:
        _check_shape(self.amplitude, self.period)

    @property
    def axis(self) -> np.ndarray:
        """Horizontal tilt axis (θ direction): leaning toward h is a rotation about e_z × h."""
        return np.array([-np.sin(self.heading), np.cos(self.heading)])

    def __call__(self, t: float) -> ReferenceSample:
        T = self.period
        if t < 0.0 or t >= T:
            zero = np.zeros(2)
            return ReferenceSample(zero, zero.copy(), zero.copy(), 0.0)
        w = 2.0 * np.pi / T
        sign = 1.0 if t < 0.5 * T else -1.0
        s = sign * self.amplitude * np.sin(w * t) ** 2
        s_dot = sign * self.amplitude * w * np.sin(2 * w * t)
        s_ddot = sign * self.amplitude * 2 * w * w * np.cos(2 * w * t)
        n = self.axis
        return ReferenceSample(s * n, s_dot * n, s_ddot * n, 0.0)


@dataclass(frozen=True)
class UprightReference:
    """Hold upright, heading 0."""

    name: str = "upright"
    #: reference number in the compiled core (read from this class only: see fast.reference_spec)
    core_kind: ClassVar[int] = 2

    def __call__(self, t: float) -> ReferenceSample:
        zero = np.zeros(2)
        return ReferenceSample(zero, zero.copy(), zero.copy(), 0.0)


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
