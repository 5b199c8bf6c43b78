"""The attitude references (model/references.py, docs/design.md §4): what the controllers are
asked to follow, checked for what the thesis asks of them (the circle of (4.6)–(4.7) with its
spiral-out, the accelerate-then-stop line of Fig 3.3) and for the consistency the feed-forward
relies on (θ̇_ref and θ̈_ref are the derivatives of θ_ref). Each runs on both paths: the
readable one and the compiled twin traced from the same law (model/laws.py)."""

import numpy as np
import pytest
from conftest import sample_on
from scipy.integrate import simpson

from ballbot.model.references import CircleReference, LineReference, UprightReference

A = np.radians(10.0)

CASES = {
    "circle, spiralling out": (CircleReference(A, 5.0, 10.0), [0.3, 2.2, 7.9, 10.4, 13.1, 21.7]),
    "circle from the start": (CircleReference(A, 3.0, 0.0), [0.0, 0.4, 1.9, 5.3]),
    "line toward 35°": (LineReference(np.radians(8.0), 4.0, heading=0.6), [0.3, 1.1, 2.6, 3.7]),
}


@pytest.mark.parametrize("case", CASES)
def test_the_rates_are_the_derivatives_of_the_attitude(case, implementation):
    """θ̇_ref and θ̈_ref, which the D term and the feed-forward use, are the time derivatives of
    θ_ref: central differences with h = 1e-5 s agree to 1e-8 (truncation h² |θ'''| / 6 ≲ 1e-10,
    round-off ε |θ̇| / h ≈ 1e-11), at times away from the kinks (the spiral's end, the line's
    turn at T/2, where θ̈ jumps)."""
    case_ref, times = CASES[case]

    def ref(t):
        return sample_on(implementation, case_ref, t)

    h = 1e-5
    for t in times:
        ahead, behind, now = ref(t + h), ref(t - h), ref(t)
        assert (ahead.theta - behind.theta) / (2 * h) == pytest.approx(now.theta_dot, abs=1e-8)
        assert (ahead.theta_dot - behind.theta_dot) / (2 * h) == pytest.approx(
            now.theta_ddot, abs=1e-8
        )
        assert np.abs(now.theta_ddot).max() > 1e-3  # a moving reference, not a trivial match


def test_the_circle_spirals_out_then_is_traced_at_constant_speed(implementation):
    """Thesis (4.6)–(4.7): the tilt's magnitude grows as A t / t_setup, then stays A, and the
    tilt vector goes round at ω = 2π / T: |θ̇| = A ω, with the centripetal θ̈ = −ω² θ (to
    round-off, 1e-12 rad/s²)."""
    circle = CircleReference(A, 5.0, 10.0)

    def ref(t):
        return sample_on(implementation, circle, t)

    w = 2 * np.pi / 5.0
    for t in (0.0, 2.5, 7.0):
        assert np.linalg.norm(ref(t).theta) == pytest.approx(A * t / 10.0, abs=1e-15)
    for t in np.linspace(10.0, 25.0, 31):
        s = ref(t)
        assert np.linalg.norm(s.theta) == pytest.approx(A, rel=1e-12)
        assert np.linalg.norm(s.theta_dot) == pytest.approx(A * w, rel=1e-12)
        assert s.theta_ddot == pytest.approx(-(w**2) * s.theta, abs=1e-12)


def test_the_line_leans_toward_its_heading_then_back_by_as_much(implementation):
    """Fig 3.3's manoeuvre: the body leans toward the heading for T/2 (a held lean accelerates
    the balancing robot along it, in proportion to the lean), then away from it by the same
    profile. Its net lean ∫θ dt over [0, T] vanishes, so the robot ends the manoeuvre at the
    speed it started with; each half's lean is ±A T/4 about the axis e_z × heading (Simpson
    over 4001 points: error ~1e-13 of A T). Before and after, upright at rest; θ and θ̇ are
    continuous at the turn and at the end (no jump asked of the body)."""
    T, heading = 4.0, 0.6
    amplitude = np.radians(8.0)
    line = LineReference(amplitude, T, heading=heading)

    def ref(t):
        return sample_on(implementation, line, t)

    axis = np.array([-np.sin(heading), np.cos(heading)])
    assert np.cross(np.r_[0.0, 0.0, 1.0], np.r_[np.cos(heading), np.sin(heading), 0.0])[
        :2
    ] == pytest.approx(axis)

    def lean(t0, t1):
        ts = np.linspace(t0, t1, 4001)
        return simpson(np.array([ref(t).theta for t in ts]), x=ts, axis=0)

    first, second = lean(0.0, T / 2), lean(T / 2, T - 1e-12)
    assert first == pytest.approx(amplitude * T / 4 * axis, rel=1e-9)
    assert second == pytest.approx(-amplitude * T / 4 * axis, rel=1e-9)
    for t in (T / 2, T):
        before, after = ref(t - 1e-9), ref(t)
        assert before.theta == pytest.approx(after.theta, abs=1e-12)
        assert before.theta_dot == pytest.approx(after.theta_dot, abs=1e-8)
    for t in (-1.0, T, T + 3.0):
        s = ref(t)
        assert not (s.theta.any() or s.theta_dot.any() or s.theta_ddot.any())


def test_upright_is_upright(implementation):
    s = sample_on(implementation, UprightReference(), 3.0)
    assert not (s.theta.any() or s.theta_dot.any() or s.theta_ddot.any()) and s.psi == 0.0
