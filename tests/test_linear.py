"""The linearization (model/linear.py, validation stage 6): invariants first (the chart, the
linear model predicting the nonlinear one to second order), then the three-way agreement and
its teeth."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import random_state
from scipy.integrate import solve_ivp

from ballbot.cli.app import main
from ballbot.model import SpatialModel
from ballbot.model import linear as L
from ballbot.validation.linearization import (
    LINEAR_MJ_TOL,
    LINEAR_MODEL_TOL,
    stage6_linearization,
)


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_the_chart_is_a_consistent_state_and_inverts(params, rng, variant):
    m = SpatialModel(params, variant)
    for _ in range(5):
        n = len(L.coordinate_names(variant))
        z = np.concatenate([rng.normal(size=2) * 0.1, [rng.uniform(-3.0, 3.0)],
                            rng.normal(size=n - 3) * 0.5])  # fmt: skip
        x = L.state(m, z)
        # every constraint of the variant holds (to the chart's ω: a central difference, O(h²))
        assert m.residuals(x).max() < 1e-9
        assert L.coordinates(m, x) == pytest.approx(z, rel=1e-9, abs=1e-9)
    x = random_state(m, rng)  # and the other way round, from any consistent state
    assert L.state(m, L.coordinates(m, x))[:16] == pytest.approx(x[:16], rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_the_3d_linearization_at_rest_is_the_planar_one(params, variant):
    """(2.19)/(2.21) in both sagittal planes with a rigid body's yaw rows: the 3D model at
    upright rest decouples into them exactly (measured: 2e-10 relative)."""
    lin = SpatialModel(params, variant).linearize()
    A, B = L.planar_linearization_for(params, variant)
    assert np.max(np.abs(lin.A - A)) <= LINEAR_MODEL_TOL * np.max(np.abs(A))
    assert np.max(np.abs(lin.B - B)) <= LINEAR_MODEL_TOL * np.max(np.abs(B))
    # one unstable pole per plane, τ ≈ 0.23 s; the IMD's yaw has no input
    assert sum(e.real > 1.0 for e in lin.eigenvalues) == 2
    assert 0.2 < lin.unstable_time_constant < 0.25
    assert lin.controllability_rank() == (10 if variant == "ball_yaw" else 8)  # of 10 or 9


@pytest.mark.parametrize("variant", L.LINEARIZED_VARIANTS)
def test_the_rate_of_change_is_the_full_models_and_a_is_its_derivative(params, variant):
    """About a moving consistent state (not an equilibrium): the chart's ż equals the rate
    of the coordinates along the full model's own flow (an independent route: the 26-state
    derivative integrated ±h, mapped to coordinates; error O(h²) ≈ 1e-8); and A is the
    derivative of ż: the Taylor residual f(z0 + ε d) − f(z0) − ε A d shrinks as ε²."""
    m = SpatialModel(params, variant)
    x0 = m.consistent_state(w_b=(0.2, -0.1, 0.3), w_r=(1.0, -0.5, 0.0))
    u = np.zeros(m.n_inputs)
    z0 = L.coordinates(m, x0)
    h = 1e-4
    ends = [
        solve_ivp(lambda t, x: m.derivative(x, u), (0, s * h), x0, rtol=1e-13, atol=1e-14,
                  method="DOP853").y[:, -1]
        for s in (-1.0, 1.0)
    ]  # fmt: skip
    flow = (L.coordinates(m, ends[1]) - L.coordinates(m, ends[0])) / (2 * h)
    f0 = L.rate_of_change(m, z0, u)
    assert np.linalg.norm(f0) > 0.1  # a moving state
    assert f0 == pytest.approx(flow, rel=1e-6, abs=1e-6)
    lin = m.linearize(x0)
    d = np.random.default_rng(3).normal(size=len(z0))
    residual = [
        np.linalg.norm(L.rate_of_change(m, z0 + e * d, u) - f0 - e * lin.A @ d)
        for e in (1e-3, 5e-4)
    ]
    assert 3.5 < residual[0] / residual[1] < 4.5, residual


def test_stage6_passes_on_the_twin_and_fails_a_wrong_l(params):
    checks = stage6_linearization()
    failed = [c.id for c in checks if not c.passed]
    assert not failed, failed
    assert {c.stage for c in checks} == {6}
    worst = max(c.measured for c in checks if c.id.endswith("_mujoco"))
    assert worst < LINEAR_MJ_TOL
    wrong = {c.id: c for c in stage6_linearization(twin_params={"l": params.l * 1.01})}
    for variant in L.LINEARIZED_VARIANTS:
        for form in ("tree", "freebody"):
            assert not wrong[f"linear_{variant}_{form}_A_mujoco"].passed
        assert wrong[f"linear_{variant}_A_planar"].passed  # the models are not the twin
    assert not wrong["linear_imd_tree_frictionloss_A_mujoco"].passed


def test_the_linearize_command(tmp_path, capsys):
    out = tmp_path / "lin.json"
    assert main(["linearize", "--variant", "imd", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "controllability rank: 8 of 9" in text and "time constant" in text
    record = json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(c))
    assert np.array(record["A"]).shape == (9, 9) and np.array(record["B"]).shape == (9, 2)
    assert record["controllability_rank"] == 8
    with pytest.raises(SystemExit) as info:
        main(["linearize", "--variant", "damped"])
    assert info.value.code == 2
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(SystemExit):
        main(["linearize", "--json", str(tmp_path / "notes.txt")])
    assert (tmp_path / "notes.txt").read_text() == "mine"
