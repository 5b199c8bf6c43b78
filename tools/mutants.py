"""The mutation suite: named, physically meaningful slips, and the tests or checks that must
catch each one.

    .venv/bin/python tools/mutants.py            # every mutant; prints the kill rate
    .venv/bin/python tools/mutants.py --fast     # the subset the default test run also runs
    .venv/bin/python tools/mutants.py --only joint-acceleration-sign --json out/mutants.json
    .venv/bin/python tools/mutants.py --list

Each mutant replaces one exact snippet of one source file, in a copy of the package (the
working tree is never touched), and runs only its named killers against that copy
(``PYTHONPATH`` puts the copy first). It is *killed* when at least one killer fails.

- Model, controller and reference mutants of the Python code run with
  ``BALLBOT_IMPLEMENTATION=python``: a model mutant edits the declaration
  (``model/equations.py``), which both paths take once the C is regenerated, and a controller
  or reference mutant edits a law's one text (model/laws.py), which the C is traced from, so
  their killers are physics tests (energy, the power balance,
  the constraint derivatives, the reduction to the planar model, symmetry, inverse dynamics,
  closed-loop behaviour), never the compiled-vs-Python comparison of ``tests/test_fast.py``.
  Most physics tests take the ``implementation`` fixture (tests/conftest.py) and run on both
  paths whatever the environment says, so the default test run holds the Python code to the
  same physics as the compiled one: a Python mutant fails their ``[python-…]`` cases (the
  killers run only the mutant's path's cases: ``BALLBOT_TEST_PATHS``); the environment still
  decides the tests without the fixture (the long closed loops).
- C mutants rebuild ``_core`` in the copy and run the same physics tests on the compiled path.
- Code-generator mutants (area ``codegen``: the tracer, ``model/trace.py``) regenerate the
  headers with the slipped tracer in the copy, rebuild, and run physics tests on the compiled
  path.
- MJCF mutants (the builder, the state map) are killed by the harness itself:
  ``run_checks(Twin(), quick=True)`` (stages 1, 2, 3, 5) must fail some check. A slip in a
  shipped file that the builder overwrites from the parameters (area ``mjcf-file``) is invisible
  to the harness: the file's own tests must catch it.
- Check mutants (``validation/checks.py``, ``validation/pairs.py``) are killed by the teeth
  tests: wrong twins that the checks must fail.
- Logging mutants are killed by the Rerun tests, which read the written .rrd back.

Exit status: 0 when every selected mutant is killed, 1 when one survives, 2 on a bad request
or a catalogue entry whose snippet is not in its file exactly once.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("cli", "model", "mjcf", "validation", "viz", "envs")  # the ballbot.* subpackages (pyproject.toml)
PYTHON = sys.executable
TIMEOUT_S = 900  # per mutant; a mutant that makes its killers hang counts as killed (noted)

CHECKS = "checks"  # killer: the harness's own checks must fail on the mutated twin
HARNESS_SNIPPET = """
import json, sys
from ballbot.validation.checks import Twin, run_checks
failed = [c.id for c in run_checks(Twin(), quick=True) if not c.passed]
print(json.dumps(failed))
sys.exit(1 if failed else 0)
"""

T_SPATIAL = "tests/test_spatial.py"
T_PLANAR = "tests/test_planar.py"
T_CTRL = "tests/test_controllers.py"
T_SIM = "tests/test_simulation.py"
T_VAL = "tests/test_validation.py"
T_PAIRS = "tests/test_pairs.py"
T_VIZ = "tests/test_viz.py"
T_LQR = "tests/test_lqr.py"

ENERGY = f"{T_SPATIAL}::test_energy_is_conserved_without_input_or_damping"
POWER = f"{T_SPATIAL}::test_power_balance"
DRIVE_POWER = "tests/test_drive.py::test_the_power_balance_holds_with_the_drive"
CONSTRAINTS = f"{T_SPATIAL}::test_solved_accelerations_keep_velocity_constraints"
NEWTON = f"{T_SPATIAL}::test_newton_on_the_whole_robot"
PROJECTION = f"{T_SPATIAL}::test_consistent_state_and_projection"
INVERSE = f"{T_SPATIAL}::test_inverse_dynamics_achieves_imposed_angular_momentum_rate"
MIRROR = f"{T_SPATIAL}::test_mirror_symmetry_open_loop"
INERTIA = f"{T_SPATIAL}::test_inertia_parameters_enter"
REST = f"{T_SPATIAL}::test_upright_rest_is_an_equilibrium"
PLANAR = f"{T_PLANAR}::test_3d_model_on_a_line_reduces_to_planar"
PLANAR_LOOP = f"{T_PLANAR}::test_closed_loop_line_reduces_to_planar"
T_REF = "tests/test_references.py"
T_SIMREC = f"{T_SIM}::test_the_energy_gained_is_the_motors_work_less_the_dampers_loss"
# the physics of the damper, the measurement and the closed loops, on either path (issue 23)
DAMPER = f"{T_SPATIAL}::test_the_damper_dissipates_the_balls_world_horizontal_rate_at_any_attitude"
MEASURED = f"{T_CTRL}::test_the_measured_state_of_a_rolling_robot_is_its_state"
ROLLING_UPRIGHT = (
    f"{T_CTRL}::test_inverse_dynamics_keeps_a_rolling_body_upright_against_the_damping"
)
FF_ACCEL = f"{T_CTRL}::test_feedforward_gives_the_references_acceleration_in_both_axes"
FF_LOOP = f"{T_CTRL}::test_feedforward_follows_a_lean_that_starts_from_rest_in_both_axes"
YAW_LAW = f"{T_CTRL}::test_the_yaw_loop_of_an_upright_body_is_the_pd_law"
TILT_LAW = f"{T_CTRL}::test_3d_inverse_dynamics_makes_a_sagittal_tilt_the_pd_law"
CIRCLE_RATES = f"{T_REF}::test_the_rates_are_the_derivatives_of_the_attitude"
CIRCLE_SHAPE = f"{T_REF}::test_the_circle_spirals_out_then_is_traced_at_constant_speed"
LINE_LEAN = f"{T_REF}::test_the_line_leans_toward_its_heading_then_back_by_as_much"
CHART = f"{T_LQR}::test_the_linear_feedback_reads_the_charts_coordinates"
PHYSICS = [ENERGY, POWER, CONSTRAINTS, NEWTON, PROJECTION, INVERSE, MIRROR, PLANAR, REST]


@dataclass(frozen=True)
class Mutant:
    """One slip: ``old`` → ``new`` in ``path`` (exactly one occurrence), and its killers."""

    name: str
    area: str  # model | model-c | codegen | controller | reference | mjcf | checks | logging
    path: str
    old: str
    new: str
    why: str
    killers: list[str] = field(default_factory=list)  # pytest node ids, or CHECKS
    python_path: bool = False  # run with BALLBOT_IMPLEMENTATION=python
    fast: bool = False  # in the default test run's subset


def _m(name, area, path, old, new, why, killers, python_path=None, fast=False) -> Mutant:
    if python_path is None:
        python_path = area in ("model", "controller", "reference")
    return Mutant(name, area, path, old, new, why, list(killers), python_path, fast)


CATALOGUE: list[Mutant] = [
    # -- the model, Python (the same slip in both paths) ------------------------------------
    _m("joint-acceleration-sign", "model", "model/equations.py",
       "Pd_b / m_b - Pd_r / m_r + a.cross(d_b, wd_b)", "Pd_b / m_b + Pd_r / m_r + a.cross(d_b, wd_b)",
       "a sign in the joint constraint's acceleration row (3.31)",
       [CONSTRAINTS, ENERGY], fast=True),
    _m("rolling-lever-sign", "model", "model/equations.py",
       "Pd_r / m_r - a.cross(r_w, wd_r)", "Pd_r / m_r + a.cross(r_w, wd_r)",
       "a sign in the rolling constraint's row (3.33)", [CONSTRAINTS, ENERGY], fast=True),
    _m("centripetal-term-sign", "model", "model/equations.py",
       "- a.cross(w_b, a.cross(w_b, d_b)),", "+ a.cross(w_b, a.cross(w_b, d_b)),",
       "the centripetal term of the joint constraint's derivative, sign flipped",
       [CONSTRAINTS, ENERGY], fast=True),
    _m("gyroscopic-term-sign", "model", "model/equations.py",
       "- Ld_b + a.cross(w_b, L_b)", "- Ld_b - a.cross(w_b, L_b)",
       "the body's gyroscopic term ω × L with the wrong sign", [ENERGY, POWER], fast=True),
    _m("damping-on-ball-yaw", "model", "model/equations.py",
       "+ D * a.vec(w_r[0], w_r[1], 0) + drive,", "+ D * a.vec(w_r[0], w_r[1], w_r[2]) + drive,",
       "viscous damping also on the ball's yaw rate (the thesis damps rolling only)",
       [POWER], fast=True),
    _m("damping-on-body-rate", "model", "model/equations.py",
       "+ D * a.vec(w_r[0], w_r[1], 0) + drive,", "+ D * a.vec(w_b[0], w_b[1], 0) + drive,",
       "damping on the wrong velocity: the body's rate instead of the ball's", [POWER]),
    _m("damping-in-body-frame", "model", "model/equations.py",
       "+ D * a.vec(w_r[0], w_r[1], 0) + drive,",
       "+ D * (R_b @ (a.diag(1, 1, 0) @ (a.transpose(R_b) @ w_r))) + drive,",
       "the damper D_v diag(1, 1, 0) taken in the body's frame (R_b D R_bᵀ ω_r), not the world's",
       [DAMPER, POWER]),
    _m("damping-turned-with-body", "model", "model/equations.py",
       "+ D * a.vec(w_r[0], w_r[1], 0) + drive,", "+ D * (R_b @ a.vec(w_r[0], w_r[1], 0)) + drive,",
       "the damper's torque turned with the body (R_b D ω_r), as an input torque in B would be",
       [DAMPER, POWER]),
    _m("drive-torque-sign-on-body", "model", "model/equations.py",
       "- tau_w - drive,", "- tau_w + drive,",
       "the drive's inertial torque with the ball's sign on the body (an unbalanced momentum "
       "exchange between body, ball and wheels)", [DRIVE_POWER]),
    _m("ball-inertia-off", "model", "model/equations.py",
       '"omega_r": I_r * wd_r', '"omega_r": 1.02 * I_r * wd_r',
       "the ball's moment of inertia 2 % off in Euler's equation only", [ENERGY, NEWTON],
       fast=True),
    _m("ball-weight-uses-body-mass", "model", "model/equations.py",
       "Pd_r - F_r + F_b - m_r * g_w", "Pd_r - F_r + F_b - m_b * g_w",
       "the ball's weight computed with the body's mass", [ENERGY, NEWTON, REST], fast=True),
    _m("inertia-frame-transposed", "model", "model/equations.py",
       'return R_b @ a.diag(*p["I_b"]) @ a.transpose(R_b)',
       'return a.transpose(R_b) @ a.diag(*p["I_b"]) @ R_b',
       "the body inertia rotated with the transposed rotation (B ← W instead of W ← B)",
       [ENERGY, POWER, INERTIA, MIRROR]),
    # issue 23's held-out mutants, each with a physics test of its own
    _m("consistent-state-inertia-transposed", "model", "model/equations.py",
       '"L_b": inertia_world(a, p, R_b) @ w_b,',
       '"L_b": a.transpose(R_b) @ a.diag(*p["I_b"]) @ R_b @ w_b,',
       "the momenta of consistent_state (and the projection) build L_b with Rᵀ I R, not R I Rᵀ",
       [f"{T_SPATIAL}::test_consistent_state_holds_the_body_angular_momentum_by_its_definition"]),
    _m("kinematics-quaternion-unnormalised", "model", "model/equations.py",
       "q_b = a.normalize(a.part(x, S.Q_B))", "q_b = a.part(x, S.Q_B)",
       "the body quaternion's normalisation dropped in the kinematics",
       [f"{T_SPATIAL}::test_the_derivative_does_not_depend_on_the_quaternions_norms"]),
    _m("ball-potential-sign", "model", "model/equations.py",
       'p["m_b"] * a.part(x, S.P_B)[2] + p["m_r"] * a.part(x, S.P_R)[2]',
       'p["m_b"] * a.part(x, S.P_B)[2] - p["m_r"] * a.part(x, S.P_R)[2]',
       "the ball's potential energy with the wrong sign (a grounded run never sees it change)",
       [f"{T_SPATIAL}::test_energy_rises_by_the_weight_times_the_height", T_SIMREC]),
    _m("imd-row-sign", "model", "model/equations.py",
       "a.dot(z_b, wd_b - wd_r)", "a.dot(z_b, wd_b + wd_r)",
       "a sign in the IMD constraint's row (constraint 4)", [CONSTRAINTS, ENERGY], fast=True),
    _m("imd-reaction-missing", "model", "model/equations.py",
       "- e_z * tau_rz + z_b * tau_bz", "- e_z * tau_rz - z_b * tau_bz",
       "the IMD torque acts on the ball with the body's sign (no reaction)",
       [ENERGY, NEWTON]),
    _m("ball-yaw-row-wrong-axis", "model", "model/equations.py",
       'eq["ball_yaw"] = wd_r[2]', 'eq["ball_yaw"] = wd_r[1]',
       "the ball-yaw constraint put on the ball's y rate", [CONSTRAINTS, ENERGY]),
    _m("motor-reaction-sign", "model", "model/equations.py",
       "z_b * tau_bz + tau_w", "z_b * tau_bz - tau_w",
       "the motor's reaction on the ball with the wrong sign", [POWER, NEWTON], fast=True),
    _m("projection-metric-mass", "model", "model/equations.py",
       '"v_r": P_r / p["m_r"],', '"v_r": P_r / p["m_b"],',
       "the ball's velocity from its momentum with the body's mass (the projection's metric)",
       [PROJECTION]),
    _m("quaternion-rate-frame", "model", "model/quaternion.py",
       "return 0.5 * product(pure(w_world), q)", "return 0.5 * product(q, pure(w_world))",
       "q̇ = ½ q ∘ ω: the body-frame formula fed the world-frame rate", [ENERGY, MIRROR, PLANAR]),
    # -- the model, C (compiled path) ---------------------------------------------------------
    # (its model terms are generated from model/equations.py, whose mutants above stand for
    # them: these are slips in what _core.c still writes by hand around them)
    _m("c-unpacks-ldot-r-from-wdot-r", "model-c", "model/_model.h",
       "s->Ldot_r[i] = U[GEN_U_Ldot_r + i];", "s->Ldot_r[i] = U[GEN_U_wdot_r + i];",
       "the C model reads L̇_r from the wrong entries of U", [ENERGY, POWER]),
    _m("c-ball-yaw-solved-as-free", "model-c", "model/_generated.h",
       "    if (m->ball_yaw) {\n        if (m->drive)", "    if (0) {\n        if (m->drive)",
       "the C model solves the ball-yaw variant without constraint 3 (its dispatch, gen_solve)",
       [CONSTRAINTS, ENERGY]),
    # -- controllers and references (one text for both paths: model/laws.py) ---------------
    _m("pd-damping-sign", "controller", "model/controllers.py",
       "tau_xy = c.kp * e + c.kd * e_dot", "tau_xy = c.kp * e - c.kd * e_dot",
       "the PD's derivative term with the wrong sign (an unstable loop)",
       [TILT_LAW, f"{T_CTRL}::test_pd_error_shrinks_with_gain_but_does_not_vanish"], fast=True),
    _m("tilt-error-sign", "controller", "model/controllers.py",
       "return theta, ref.theta - theta, ref.theta_dot - rate, psi",
       "return theta, theta - ref.theta, ref.theta_dot - rate, psi",
       "the tilt error measured the wrong way round",
       [TILT_LAW, f"{T_CTRL}::test_3d_inverse_dynamics_beats_pd_at_the_same_gains"]),
    _m("yaw-damping-sign", "controller", "model/controllers.py",
       "- c.kd_yaw * m.w_b[2]", "+ c.kd_yaw * m.w_b[2]",
       "the yaw loop's damping with the wrong sign",
       [YAW_LAW, f"{T_SIM}::test_fig43_at_thesis_tolerance"]),
    _m("torque-frame-transposed", "controller", "model/controllers.py",
       "tau_b = a.transpose(a.rotation(a.normalize(q_b))) @ tau_w",
       "tau_b = a.rotation(a.normalize(q_b)) @ tau_w",
       "the world → body torque mapping transposed",
       [f"{T_CTRL}::test_the_body_torque_is_the_world_command_at_any_yaw"]),
    _m("rolling-rate-sign", "controller", "model/equations.py",
       "return a.vec(-v_r[1] / r, v_r[0] / r, 0.0)", "return a.vec(v_r[1] / r, -v_r[0] / r, 0.0)",
       "the ball rate inferred from odometry with the wrong handedness",
       [MEASURED, f"{T_CTRL}::test_id25_is_exact_within_a_sagittal_plane"]),
    _m("measured-ball-rate-times-r", "controller", "model/equations.py",
       "return a.vec(-v_r[1] / r, v_r[0] / r, 0.0)", "return a.vec(-v_r[1] * r, v_r[0] * r, 0.0)",
       "the ball rate inferred from odometry as v r instead of v / r (id3d's internal state, "
       "id25's damping term)", [MEASURED, ROLLING_UPRIGHT]),
    _m("id25-damping-reading-swapped", "controller", "model/planar.py",
       "lambda: D * theta_dot, lambda: D * (theta_dot + phi_dot)",
       "lambda: D * (theta_dot + phi_dot), lambda: D * theta_dot",
       "the planar model's two damping readings swapped (id25's internal model damps θ̇ only)",
       [ROLLING_UPRIGHT, f"{T_PLANAR}::test_3d_model_on_a_line_reduces_to_planar"]),
    _m("id3d-feedforward-one-axis", "controller", "model/controllers.py",
       "target = a.vec(tilt[0] + ff[0], tilt[1] + ff[1],",
       "target = a.vec(tilt[0] + ff[0], tilt[1] + 0.0 * ff[1],",
       "id3d's feed-forward I_b,W θ̈_ref added on the x axis only",
       [FF_ACCEL, FF_LOOP]),
    # -- what the C still writes by hand around the traced laws, and the tracer --------------
    _m("c-no-saturation", "model-c", "model/_core.h",
       "if (err == ERR_NONE && limit > 0.0)", "if (err == ERR_NONE && limit < 0.0)",
       "the C controllers ignore the motors' torque limit",
       [f"{T_LQR}::test_lqr_keeps_station_after_a_push_and_saturates"]),
    _m("c-twist-rate-sign", "model-c", "model/_numerics.h",
       "double d[3] = {wv[0] - w_swing[0], wv[1] - w_swing[1], wv[2] - w_swing[2]};",
       "double d[3] = {wv[0] + w_swing[0], wv[1] + w_swing[1], wv[2] + w_swing[2]};",
       "the C twin of quaternion.twist_rate adds the swing's share (the linear feedback's ψ̇)",
       [CHART]),
    _m("c-swing-rate-sign", "model-c", "model/_numerics.h",
       "out[0] = -zd[1] * ratio - zb[1] * ratio_dot;", "out[0] = -zd[1] * ratio + zb[1] * ratio_dot;",
       "the C twin of quaternion.swing_rate with a sign slip in θ̇_x's tilting term", [CHART]),
    _m("trace-reversed-operands", "codegen", "model/trace.py",
       "left, right = (o, self.code) if reverse else (self.code, o)",
       "left, right = (self.code, o)",
       "the tracer writes a reflected operation (2π / T, 1 − x) with its operands swapped",
       [CIRCLE_SHAPE, TILT_LAW]),
    _m("trace-select-branches-swapped", "codegen", "model/trace.py",
       "first = self._branch(then)", "first = self._branch(otherwise)",
       "the tracer's if/else takes the other branch's value where the condition holds",
       [TILT_LAW, YAW_LAW]),
    # -- the LQR and the generic linear feedback ---------------------------------------------
    _m("lqr-feedback-sign", "controller", "model/controllers.py",
       "u = c.N @ r - c.K @ e", "u = c.N @ r + c.K @ e",
       "the linear feedback pushing the error the wrong way",
       [f"{T_LQR}::test_the_nonlinear_closed_loop_follows_the_linear_one_to_second_order"]),
    _m("lqr-heading-turned-back", "controller", "model/controllers.py",
       "return a.vec(cos * v[0] + sin * v[1], -sin * v[0] + cos * v[1])",
       "return a.vec(cos * v[0] - sin * v[1], sin * v[0] + cos * v[1])",
       "the heading frame turned by +ψ instead of −ψ",
       [f"{T_LQR}::test_the_linear_feedback_is_yaw_equivariant"]),
    _m("lqr-feedforward-sign", "controller", "model/controllers.py",
       "N[:2, 4:6] = B_inv", "N[:2, 4:6] = -B_inv",
       "the reference's acceleration fed forward with the wrong sign",
       [FF_ACCEL, f"{T_LQR}::test_lqr_tracks_the_circle_and_the_imd_yaw_runs_free"]),
    _m("twist-rate-sign", "controller", "model/quaternion.py",
       "return float(zb @ (np.asarray(w_world, dtype=float) - w_swing))",
       "return float(zb @ (np.asarray(w_world, dtype=float) + w_swing))",
       "ψ̇ with the swing's share added instead of removed",
       [f"{T_LQR}::test_twist_rate_is_the_charts_rate"]),
    _m("circle-phase-swapped", "reference", "model/references.py",
       "theta = a.vec(amp * s, amp * co)", "theta = a.vec(amp * co, amp * s)",
       "the circle reference's components swapped (it turns the other way)",
       [CIRCLE_RATES, CIRCLE_SHAPE,
        f"{T_CTRL}::test_3d_inverse_dynamics_error_is_the_pd_lag_not_zero",
        f"{T_SIM}::test_fig43_at_thesis_tolerance"]),
    _m("line-return-sign", "reference", "model/references.py",
       "sign = a.select(a.lt(t, 0.5 * T), 1.0, -1.0)", "sign = 1.0",
       "the line reference never brakes (no sign change at half period)",
       [LINE_LEAN, PLANAR_LOOP]),
    # -- the MJCF twin and the state map (killed by the harness checks) -----------------------
    _m("mjcf-body-mass-2pc", "mjcf", "mjcf/builder.py",
       "robot.mass = p.m_b", "robot.mass = 1.02 * p.m_b",
       "the MJCF body 2 % heavier than Table 3.3", [CHECKS]),
    _m("mjcf-ball-inertia-solid", "mjcf", "mjcf/builder.py",
       "ball.inertia = [p.I_r, p.I_r, p.I_r]",
       "ball.inertia = [0.4 * p.m_r * p.r**2] * 3",
       "the ball's inertia of a solid sphere instead of the thesis's I_r", [CHECKS]),
    _m("mjcf-lever-sign", "mjcf", "mjcf/mapping.py",
       "        d_b = R_b @ L.lever_b\n        v_b = k.v_r + np.cross(k.w_b, d_b)",
       "        d_b = -R_b @ L.lever_b\n        v_b = k.v_r + np.cross(k.w_b, d_b)",
       "the state map's lever ball → body COM pointing down", [CHECKS]),
    _m("mjcf-relative-quaternion", "mjcf", "mjcf/mapping.py",
       "quat.product(quat.conjugate(q_r), q_b)", "quat.product(q_b, quat.conjugate(q_r))",
       "the ball joint's relative orientation composed in the wrong order", [CHECKS]),
    _m("mjcf-body-rate-frame", "mjcf", "mjcf/mapping.py",
       "qvel[L.robot_dof : L.robot_dof + 3] = R_b.T @ (w_b - w_r)",
       "qvel[L.robot_dof : L.robot_dof + 3] = R_r.T @ (w_b - w_r)",
       "the ball joint's rate expressed in the ball's frame instead of the body's", [CHECKS]),
    _m("mjcf-motor-gear-sign", "mjcf", "mjcf/ballbot.xml",
       '<motor name="tau_y" class="ballbot" joint="robot_rot" gear="0 1 0 0 0 0"',
       '<motor name="tau_y" class="ballbot" joint="robot_rot" gear="0 -1 0 0 0 0"',
       "the shipped file's tau_y motor geared the wrong way", [CHECKS]),
    _m("mjcf-no-torsional-friction", "mjcf", "mjcf/ballbot.xml",
       '<geom condim="4" friction="2 1 0"/>', '<geom condim="3" friction="2 1 0"/>',
       "the ball's contact without torsional friction: constraint 3 (no ball yaw) is gone",
       [CHECKS]),
    _m("mjcf-imd-pair-apart", "mjcf-file", "mjcf/ballbot_imd.xml",
       '<geom name="ballbot_imd_robot" class="ballbot_imd" size="0.0011" pos="0 0 -0.689"/>',
       '<geom name="ballbot_imd_robot" class="ballbot_imd" size="0.0011" pos="0 0 -0.688"/>',
       "the IMD pair's robot sphere 2 mm above the ball centre in the shipped file: the spheres "
       "no longer touch, so a pure-MJCF user's constraint 4 is gone (the harness builds the "
       "sphere's place from the parameters, so the file's own tests must catch it)",
       ["tests/test_mjcf_asset.py::test_the_imd_pair_touches_at_the_ball_centre_along_body_z",
        "tests/test_mjcf.py::test_thesis_parameters_rebuild_the_shipped_file"]),
    _m("mjcf-imd-pair-weak-spin", "mjcf", "mjcf/ballbot_imd.xml",
       'condim="4" friction="1 1 1 0 0" solref="-30 -100"',
       'condim="4" friction="1 1 1e-4 0 0" solref="-30 -100"',
       "the IMD pair's torsional coefficient 1e-4 m: it holds ~0.1 N m and the relative yaw "
       "slips under the torques the checks apply", [CHECKS]),
    # -- the checks (killed by the teeth tests) -------------------------------------------------
    _m("stage5-order-signed", "checks", "validation/checks.py",
       "                abs(slope - 1.0),", "                slope - 1.0,",
       "stage 5 compares the fitted order signed: every order below 1 fails, however close",
       [f"{T_VAL}::test_stage_5_passes_an_order_within_a_quarter_of_one_on_either_side",
        f"{T_VAL}::test_two_percent_heavier_body_fails_the_relevant_checks",
        f"{T_VAL}::test_correct_twin_passes_every_check"]),
    _m("stage1-error-signed", "checks", "validation/checks.py",
       "np.max(np.abs(y - x) / np.maximum(1.0, np.abs(x)))",
       "np.max((y - x) / np.maximum(1.0, np.abs(x)))",
       "stage 1 compares signed differences: a one-sided mapping error passes",
       [f"{T_VAL}::test_a_one_sided_mapping_error_fails_stage_1"]),
    _m("stage3-and-or", "checks", "validation/checks.py",
       "passed=bool(worst <= tolerance and compared >= len(horizons))",
       "passed=bool(worst <= tolerance or compared >= len(horizons))",
       "stage 3 passes when either condition holds",
       [f"{T_VAL}::test_two_percent_heavier_body_fails_the_relevant_checks"]),
    _m("stage2-min-not-max", "checks", "validation/checks.py",
       "                    max(values),\n                    1.0,",
       "                    min(values),\n                    1.0,",
       "stage 2 reports the best state instead of the worst",
       [f"{T_VAL}::test_a_wrong_yaw_inertia_fails_stage_2_in_the_states_that_see_it"]),
    _m("pair-difference-signed", "checks", "validation/pairs.py",
       "    rel = d / abs(va) if va else math.inf\n    return abs(rel), rel",
       "    rel = d / abs(va) if va else math.inf\n    return rel, rel",
       "a pair compares its signed relative difference: a twin that is slow passes",
       [f"{T_PAIRS}::test_a_twin_one_percent_off_fails_at_every_grid_point"]),
    # -- the Rerun logging (killed by the tests that read the .rrd back) ----------------------
    _m("rerun-quaternion-order", "logging", "viz/log.py",
       "return np.asarray(q)[..., [1, 2, 3, 0]]", "return np.asarray(q)[..., [0, 1, 2, 3]]",
       "quaternions handed to Rerun scalar-first (it expects x, y, z, w)",
       [f"{T_VIZ}::test_saved_file_has_the_scene_plots_and_blueprint",
        f"{T_VIZ}::test_exported_geometry_is_drawn_as_built"]),
    _m("rerun-ball-at-body", "logging", "viz/log.py",
       "columns=rr.Transform3D.columns(translation=traj.p_r, quaternion=wxyz_to_xyzw(traj.q_r))",
       "columns=rr.Transform3D.columns(translation=traj.p_b, quaternion=wxyz_to_xyzw(traj.q_r))",
       "the ball drawn at the body's COM",
       [f"{T_VIZ}::test_saved_file_has_the_scene_plots_and_blueprint"]),
]  # fmt: skip


class CatalogueError(ValueError):
    pass


def validate_catalogue(mutants: list[Mutant]) -> None:
    names = [m.name for m in mutants]
    if len(set(names)) != len(names):
        raise CatalogueError("mutant names must be unique")
    for m in mutants:
        text = (ROOT / m.path).read_text()
        n = text.count(m.old)
        if n != 1 or m.old == m.new:
            raise CatalogueError(
                f"{m.name}: the snippet occurs {n} times in {m.path} (needs exactly 1)"
                if n != 1
                else f"{m.name}: old and new are the same"
            )
        if not m.killers:
            raise CatalogueError(f"{m.name}: names no killer")
        if m.python_path and any("test_fast.py" in k for k in m.killers):
            raise CatalogueError(f"{m.name}: the compiled-vs-Python comparison does not count")


def _copy_package(dest: Path) -> Path:
    """The ``ballbot`` namespace (its five subpackages and the built extension) under ``dest``."""
    pkg = dest / "ballbot"
    for sub in PACKAGES:
        shutil.copytree(
            ROOT / sub, pkg / sub, ignore=shutil.ignore_patterns("__pycache__", "images", "*.png")
        )
    return dest


def _build_core(model_dir: Path) -> None:
    """Compile the mutated model/_core.c and mjcf/_loop.c (both include model/_core.h) in
    place, as setuptools does (pyproject.toml)."""
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    for source, module in ((model_dir / "_core.c", "_core"),
                           (model_dir.parent / "mjcf" / "_loop.c", "_loop")):  # fmt: skip
        for old in source.parent.glob(f"{module}*.so"):
            old.unlink()
        cmd = [
            sysconfig.get_config_var("CC").split()[0] or "cc", "-shared", "-fPIC", "-O2",
            "-ffp-contract=off", f"-I{sysconfig.get_paths()['include']}", str(source),
            "-o", str(source.parent / f"{module}{suffix}"), "-lm",
        ]  # fmt: skip
        subprocess.run(cmd, check=True, capture_output=True, text=True)


def _env(copy: Path, python_path: bool) -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(copy), "PYTHONDONTWRITEBYTECODE": "1"}
    # the tests that run on both paths (tests/conftest.py's ``implementation``) run only the
    # mutant's: the other path's cases run the unmutated code
    env["BALLBOT_TEST_PATHS"] = "python" if python_path else "compiled"
    if python_path:
        env["BALLBOT_IMPLEMENTATION"] = "python"
    else:
        env.pop("BALLBOT_IMPLEMENTATION", None)
    return env


def _run(cmd: list[str], env: dict, timeout: float) -> tuple[int | None, str]:
    """(status, output) of ``cmd`` in its own process group; None when it timed out."""
    proc = subprocess.Popen(
        cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        out, _ = proc.communicate(timeout=timeout)
        return proc.returncode, out
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        return None, proc.communicate()[0]
    except BaseException:  # Ctrl-C: no orphans
        os.killpg(proc.pid, signal.SIGKILL)
        raise


def run_killers(copy: Path, python_path: bool, killers: list[str]) -> dict:
    """Run ``killers`` against the package in ``copy``: which failed, and the output's tail."""
    env = _env(copy, python_path)
    failed: list[str] = []
    notes: list[str] = []
    tests = [k for k in killers if k != CHECKS]
    if tests:
        cmd = [PYTHON, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-x", "-rf", *tests]
        status, out = _run(cmd, env, TIMEOUT_S)
        if status is None:
            failed.append("timeout: " + " ".join(tests))
            notes.append("the killer tests timed out")
        elif status != 0:
            found = sorted(set(re.findall(r"^FAILED (\S+?)(?:\[| |$)", out, re.M)))
            failed += found or [f"pytest exit {status}"]
            if status not in (0, 1):
                notes.append(out.strip().splitlines()[-1] if out.strip() else f"exit {status}")
    if CHECKS in killers:
        status, out = _run([PYTHON, "-c", HARNESS_SNIPPET], env, TIMEOUT_S)
        if status is None:
            failed.append("timeout: harness checks")
        elif status != 0:
            try:
                ids = json.loads(out.strip().splitlines()[-1])
                failed += [f"check {cid}" for cid in ids]
            except (ValueError, IndexError):
                failed.append("harness checks: " + (out.strip().splitlines() or ["crashed"])[-1])
    return {"failed": failed, "notes": notes}


def run_mutant(m: Mutant, keep: bool = False) -> dict:
    start = time.monotonic()
    tmp = Path(tempfile.mkdtemp(prefix=f"ballbot-mutant-{m.name}-"))
    try:
        copy = _copy_package(tmp)
        model_dir = copy / "ballbot" / "model"
        target = copy / "ballbot" / m.path
        text = target.read_text()
        target.write_text(text.replace(m.old, m.new, 1))
        if m.area == "codegen":  # the code generator: regenerate the C with it, in the copy
            subprocess.run(
                [PYTHON, str(ROOT / "tools" / "codegen.py"), "--out-dir", str(model_dir)],
                check=True, capture_output=True, text=True, env=_env(copy, False),
            )  # fmt: skip
        if m.path.endswith((".c", ".h")) or m.area == "codegen":
            _build_core(model_dir)
        result = run_killers(copy, m.python_path, m.killers)
    finally:
        if not keep:
            shutil.rmtree(tmp, ignore_errors=True)
    return {
        "name": m.name,
        "area": m.area,
        "file": m.path,
        "why": m.why,
        "python_path": m.python_path,
        "killers": m.killers,
        "killed": bool(result["failed"]),
        "failed_killers": result["failed"],
        "notes": result["notes"],
        "seconds": round(time.monotonic() - start, 1),
    }


def baseline(mutants: list[Mutant]) -> list[str]:
    """The killers must pass on the unmutated copy (else a 'kill' would mean nothing)."""
    with tempfile.TemporaryDirectory(prefix="ballbot-mutant-baseline-") as tmp:
        copy = _copy_package(Path(tmp))
        problems = []
        for python_path in (True, False):
            killers = sorted(
                {k for m in mutants if m.python_path == python_path for k in m.killers}
            )
            if killers:
                failed = run_killers(copy, python_path, killers)["failed"]
                problems += [f"{'python' if python_path else 'compiled'}: {f}" for f in failed]
        return problems


def run_suite(mutants: list[Mutant], jobs: int = 2, progress=print) -> list[dict]:
    results: list[dict] = []
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        for r in pool.map(run_mutant, mutants):
            progress(
                f"  {'killed  ' if r['killed'] else 'SURVIVED'} {r['name']:32s} {r['seconds']:6.1f} s"
                + (f"  by {r['failed_killers'][0]}" if r["killed"] else "")
            )
            results.append(r)
    return results


def summary(results: list[dict]) -> str:
    killed = sum(r["killed"] for r in results)
    lines = [f"kill rate: {killed}/{len(results)} ({100.0 * killed / max(1, len(results)):.0f} %)"]
    for r in results:
        if not r["killed"]:
            lines.append(f"  survivor: {r['name']} ({r['file']}): {r['why']}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fast", action="store_true", help="only the default test run's subset")
    ap.add_argument("--only", action="append", default=[], metavar="NAME", help="these mutants")
    ap.add_argument("--area", action="append", default=[], help="only mutants of these areas")
    ap.add_argument("--list", action="store_true", help="list the catalogue and stop")
    ap.add_argument("--baseline", action="store_true", help="first check the killers pass")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    try:
        validate_catalogue(CATALOGUE)
    except CatalogueError as exc:
        print(f"mutants: error: {exc}", file=sys.stderr)
        return 2
    chosen = [
        m
        for m in CATALOGUE
        if (not args.fast or m.fast)
        and (not args.only or m.name in args.only)
        and (not args.area or m.area in args.area)
    ]
    unknown = set(args.only) - {m.name for m in CATALOGUE}
    if unknown or not chosen:
        print(f"mutants: error: no such mutant(s): {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    if args.list:
        for m in chosen:
            print(f"{m.name:32s} {m.area:10s} {m.path:24s} {'fast ' if m.fast else ''}{m.why}")
        return 0
    if args.baseline:
        problems = baseline(chosen)
        if problems:
            print("mutants: error: killers fail without a mutant:\n  " + "\n  ".join(problems))
            return 2
    print(f"{len(chosen)} mutants, {args.jobs} at a time")
    try:
        results = run_suite(chosen, args.jobs)
    except KeyboardInterrupt:
        print("mutants: interrupted", file=sys.stderr)
        return 130
    print(summary(results))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.json.with_name(f".{args.json.name}.tmp")
        tmp.write_text(json.dumps({"results": results}, indent=1, allow_nan=False) + "\n")
        tmp.replace(args.json)
    return 0 if all(r["killed"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
