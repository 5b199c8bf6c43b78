"""One source for the model's equations (docs/design.md §8.1): model/equations.py is evaluated
with numbers by the readable path and with sympy symbols by tools/codegen.py, whose output
(model/_generated.h) the compiled path includes.

The paths cannot drift: the committed C is regenerated here and compared byte for byte, so an
edit of the declaration that is not regenerated (or an edit of the generated file) fails. The
two algebras are checked against each other, and tests/test_fast.py still holds the compiled
path to round-off of the Python one."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))

import codegen

from ballbot.model import BallbotParams, SpatialModel, fast, laws, trace
from ballbot.model import equations as EQ


@pytest.mark.slow
def test_the_committed_c_is_what_the_declaration_gives():
    """If this fails: run `.venv/bin/python tools/codegen.py` and reinstall (pip install -e .)."""
    assert codegen.TARGET.read_text() == codegen.generate()


def test_a_new_term_in_the_declaration_reaches_the_generated_c(monkeypatch):
    """The check above has teeth: one extra term in one row changes the generated solve."""
    before = codegen.solve_function("free", False)
    rows = EQ.rows

    def with_a_term(a, p, k, u, structure, inverse, given):
        eq = rows(a, p, k, u, structure, inverse, given)
        eq["euler_b"] = eq["euler_b"] + 0.01 * u["wdot_b"]  # a small rotor inertia, say
        return eq

    monkeypatch.setattr(EQ, "rows", with_a_term)
    assert codegen.solve_function("free", False) != before


@pytest.mark.parametrize("structure", EQ.STRUCTURES)
@pytest.mark.parametrize("inverse", [False, True], ids=["forward", "inverse"])
def test_the_numeric_algebra_assembles_what_the_symbolic_one_does(structure, inverse):
    """M and N from the affine forms (the readable path) equal the Jacobian and the constant of
    the same rows evaluated by sympy at the same state: two independent readings of one text."""
    variant = {"free": "damped", "ball_yaw": "ball_yaw", "imd": "imd"}[structure]
    model = SpatialModel(BallbotParams.thesis(), variant, "python")
    rng = np.random.default_rng(7)
    q = rng.normal(size=4)
    x = model.consistent_state(q / np.linalg.norm(q), rng.normal(size=3), rng.normal(size=3))
    kin = vars(model.kinematics(x))
    given = rng.normal(size=3) * 10
    numeric = EQ.system(model._p, kin, structure, inverse, given)

    layout = EQ.unknowns(structure, inverse)
    u, order = {}, []
    for name, size in layout:
        syms = sp.symbols(f"{name}_0:{size}")
        u[name] = syms[0] if size == 1 else sp.Matrix(syms)
        order += syms
    k = {name: sp.Matrix(value) for name, value in kin.items()}
    rows = EQ.rows(codegen.Symbolic(), model._p, k, u, structure, inverse, list(given))
    flat = sp.Matrix([e for v in rows.values() for e in codegen._flat(v)])
    M = np.array(flat.jacobian(order), dtype=float)
    N = -np.array(flat.subs({s: 0 for s in order}), dtype=float).ravel()
    assert numeric.M.shape == M.shape
    np.testing.assert_allclose(numeric.M, M, rtol=0, atol=1e-12)
    np.testing.assert_allclose(numeric.N, N, rtol=1e-12, atol=1e-12)


def test_the_symbolic_kinematics_are_the_numeric_ones():
    model = SpatialModel(BallbotParams.thesis(), "ball_yaw", "python")
    rng = np.random.default_rng(3)
    x = model.consistent_state(w_b=rng.normal(size=3), w_r=rng.normal(size=3))
    x[6:10] *= 1.3  # the kinematics normalise the quaternions
    numeric = EQ.kinematics(EQ.NUMERIC, model._p, x)
    symbolic = EQ.kinematics(codegen.Symbolic(), model._p, [sp.Float(v, 30) for v in x])
    for name, value in numeric.items():
        np.testing.assert_allclose(
            value, np.array(symbolic[name], dtype=float).reshape(np.shape(value)), atol=1e-13
        )


def test_the_residuals_are_declared_in_the_order_the_records_use():
    from ballbot.model.spatial import RESIDUAL_NAMES

    assert EQ.RESIDUALS == RESIDUAL_NAMES


@pytest.mark.parametrize("structure", EQ.STRUCTURES)
def test_the_other_declared_functions_read_alike_in_both_algebras(structure):
    """energy, residuals, velocity constraints, velocities and momenta, the projection's
    positions and a consistent state's velocities: the numbers of the
    numeric algebra (with affine forms where the readable path uses them) are sympy's."""
    variant = {"free": "damped", "ball_yaw": "ball_yaw", "imd": "imd"}[structure]
    model = SpatialModel(BallbotParams.thesis(), variant, "python")
    rng = np.random.default_rng(11)
    x = model.consistent_state(w_b=rng.normal(size=3), w_r=rng.normal(size=3))
    x = x + rng.normal(size=26) * 1e-2  # off the constraints: every residual is non-zero
    kin = vars(model.kinematics(x))
    sym = codegen.Symbolic()
    k_sym = {name: sp.Matrix(value) for name, value in kin.items()}
    x_sym = [sp.Float(v, 30) for v in x]
    p = model._p

    def close(numeric, symbolic):
        np.testing.assert_allclose(
            np.asarray(numeric, dtype=float).ravel(),
            np.array(sp.Matrix(codegen._flat(symbolic)), dtype=float).ravel(),
            rtol=1e-12, atol=1e-12,
        )  # fmt: skip

    close(EQ.energy(EQ.NUMERIC, p, kin, x), EQ.energy(sym, p, k_sym, x_sym))
    num = EQ.residuals(EQ.NUMERIC, p, kin, x, structure)
    for name, value in EQ.residuals(sym, p, k_sym, x_sym, structure).items():
        close(num[name], value)
    v = rng.normal(size=12)
    z_b = kin["R_b"][:, 2]
    J = EQ.velocity_jacobian(p, kin["d_b"], z_b, structure)
    vs = dict(zip(EQ.VELOCITIES, (sp.Matrix(v[i : i + 3]) for i in range(0, 12, 3)), strict=True))
    rows = EQ.velocity_constraints(sym, p, k_sym["d_b"], sp.Matrix(z_b), vs, structure)
    close(J @ v, sp.Matrix([e for r in rows.values() for e in codegen._flat(r)]))
    Minv = EQ.inverse_mass(p, kin["R_b"])
    vel = EQ.velocities(sym, p, k_sym["R_b"], *(sp.Matrix(v[i : i + 3]) for i in range(0, 12, 3)))
    close(Minv @ v, sp.Matrix([e for n in EQ.VELOCITIES for e in vel[n]]))
    mom = EQ.momenta(EQ.NUMERIC, p, kin["R_b"], v[0:3], v[3:6], v[6:9], v[9:12])
    back = Minv @ np.concatenate([mom[n] for n in EQ.MOMENTA])
    np.testing.assert_allclose(back, v, rtol=1e-12, atol=1e-12)  # momenta and velocities invert
    d_sym, S_B, S_R = k_sym["d_b"], slice(0, 3), slice(13, 16)
    num = EQ.grounded_positions(EQ.NUMERIC, p, x[S_B], x[S_R], kin["d_b"])
    sym_pos = EQ.grounded_positions(sym, p, sp.Matrix(x_sym[S_B]), sp.Matrix(x_sym[S_R]), d_sym)
    for name in ("p_r", "p_b"):
        close(num[name], sym_pos[name])
    num = EQ.consistent_velocities(EQ.NUMERIC, p, kin["d_b"], v[3:6], v[9:12])
    sym_v = EQ.consistent_velocities(sym, p, d_sym, sp.Matrix(v[3:6]), sp.Matrix(v[9:12]))
    for name in ("v_b", "v_r"):
        close(num[name], sym_v[name])


def test_an_affine_form_refuses_operands_of_the_wrong_shape():
    f = EQ.Affine.unknown(6, 0, 3)
    s = f[-1]  # the last component, as a sequence takes it
    assert s.coef.shape == (1, 6) and s.coef[0, 2] == 1.0
    with pytest.raises(ValueError):
        s + np.ones(3)  # a scalar form plus a vector
    with pytest.raises(ValueError):
        np.eye(3) * s  # elementwise by a matrix
    with pytest.raises(ValueError):
        EQ.NUMERIC.vec(f, 0.0, 0.0)  # a vector form as a component
    with pytest.raises(ValueError):
        np.ones(3) @ f  # a row vector: a.dot says what is meant
    assert np.array_equal((np.ones(3) * s).coef[:, 2], np.ones(3))


# -- the control laws and references (model/laws.py; docs/design.md §8.2) -----------------------


def test_the_committed_laws_are_what_the_classes_give():
    """If this fails: run `.venv/bin/python tools/codegen.py` and reinstall (pip install -e .)."""
    assert codegen.LAWS_TARGET.read_text() == codegen.laws_header()


def test_an_edit_of_a_law_reaches_its_c(monkeypatch):
    """The check above has teeth: a changed law (here the PD's derivative term halved)
    changes its generated function, and only its own."""
    from ballbot.model import controllers as C

    before = {cls: trace.controller_c(cls) for cls in laws.CONTROLLERS}

    def halved(a, c, m, ref):
        _, e, e_dot, psi = C.tilt_errors(a, c, m, ref)
        tau_xy = c.kp * e + 0.5 * c.kd * e_dot
        return C.to_body(a, c, m.q_b, a.vec(tau_xy[0], tau_xy[1], C.yaw_torque(a, c, m, ref, psi)))

    monkeypatch.setattr(C.PDController, "law", staticmethod(halved))
    after = {cls: trace.controller_c(cls) for cls in laws.CONTROLLERS}
    assert [cls for cls in laws.CONTROLLERS if after[cls] != before[cls]] == [C.PDController]


@pytest.mark.parametrize(
    ("slip", "message"),
    [
        (lambda tr, x: bool(x), r"a\.select"),  # Python's if on a traced value
        (lambda tr, x: x == 1.0, r"a\.lt"),  # == would be Python's identity: a silent branch
        (lambda tr, x: x < 1.0, r"a\.lt"),
        (lambda tr, x: np.sin(tr.vec(x, x)), r"a\.sin"),
        (lambda tr, x: __import__("math").sqrt(x), "Python number"),
        (lambda tr, x: x**2, r"x \* x"),  # the numeric path's scalar ** is libm's pow
        (lambda tr, x: abs(x), "abs"),
        # branches alike in their count of values but not in their nesting
        (lambda tr, x: tr.select(x, lambda: (tr.vec(x, x), x), lambda: (x, tr.vec(x, x))),
         "differ in shape"),
        (lambda tr, x: tr.select(x, (), ()), "no value"),
        (lambda tr, x: tr.solve([[x, x, x], [x, x, x]], [x, x]), "square"),
        (lambda tr, x: tr.param(trace.ModelRef(0), "I_b"), "scalar parameter"),
    ],
)
def test_a_law_the_tracer_cannot_write_faithfully_is_refused(slip, message):
    """What the C could not do as the numeric path does is refused when traced, naming the
    algebra's way, rather than written as C that computes something else (a review found ==
    and mismatched select branches compiling silently to other torques)."""
    tr = trace.Tracer()
    with pytest.raises((TypeError, ValueError), match=message):
        slip(tr, tr.field("p[0]"))


def test_an_edited_law_without_a_rebuild_is_refused(monkeypatch):
    """The build records each law's layout and a digest of its C (trace.fingerprint); a class
    whose law is not the built one's is refused by name, not run with the old C. A registered
    class the build does not have runs on the Python path."""
    from ballbot.model import controllers as C

    plant = SpatialModel(BallbotParams.thesis(), "ball_yaw")
    pd = C.make_controller("pd", plant)
    assert fast.controller_spec(pd)[0] == laws.CONTROLLERS.index(C.PDController)

    def doubled(a, c, m, ref):
        _, e, e_dot, psi = C.tilt_errors(a, c, m, ref)
        tau_xy = 2.0 * c.kp * e + c.kd * e_dot
        return C.to_body(a, c, m.q_b, a.vec(tau_xy[0], tau_xy[1], C.yaw_torque(a, c, m, ref, psi)))

    monkeypatch.setattr(C.PDController, "law", staticmethod(doubled))
    fast._built_kind.cache_clear()
    try:
        with pytest.raises(RuntimeError, match="stale: its law of PDController"):
            fast.controller_spec(pd)
        monkeypatch.setattr(laws, "CONTROLLERS", list(laws.CONTROLLERS))

        @laws.controller
        class NotBuilt(C.PDController):
            @staticmethod
            def law(a, c, m, ref):
                return a.vec(0.0, 0.0, 0.0)

        assert fast.controller_spec(NotBuilt(C.Gains(1.0, 1.0), True)) is None
    finally:
        monkeypatch.undo()
        fast._built_kind.cache_clear()


def test_a_new_controller_is_one_class(tmp_path, monkeypatch):
    """What "one class in one file" means, done: a new controller (a P law with a yaw loop,
    written once against the algebra) is registered, the headers are generated and the core is
    compiled with it (into tmp_path); its compiled torque equals its Python torque at random
    measurements, and the controllers already there still run there."""
    import importlib.util
    import subprocess
    import sysconfig

    from ballbot.model import controllers as C
    from ballbot.model import quaternion as quat
    from ballbot.model.references import CircleReference

    monkeypatch.setattr(laws, "CONTROLLERS", list(laws.CONTROLLERS))

    @laws.controller
    class Proportional(C._AttitudeController):
        name = "p"

        @staticmethod
        def law(a, c, m, ref):
            _, e, _, psi = C.tilt_errors(a, c, m, ref)
            tau_w = a.vec(c.kp * e[0], c.kp * e[1], C.yaw_torque(a, c, m, ref, psi))
            return C.to_body(a, c, m.q_b, tau_w)

    model_dir = tmp_path / "model"
    model_dir.mkdir()
    root = Path(codegen.__file__).resolve().parents[1]
    for name in ("_core.c", "_core.h", "_numerics.h", "_model.h"):
        (model_dir / name).write_text((root / "model" / name).read_text())
    (model_dir / "_generated.h").write_text(codegen.TARGET.read_text())
    (model_dir / "_laws.h").write_text(codegen.laws_header())
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    built = model_dir / f"_core{suffix}"
    subprocess.run(
        [sysconfig.get_config_var("CC").split()[0] or "cc", "-shared", "-fPIC", "-O1",
         "-ffp-contract=off", f"-I{sysconfig.get_paths()['include']}",
         str(model_dir / "_core.c"), "-o", str(built), "-lm"],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    spec = importlib.util.spec_from_file_location("_core", built)
    core = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(core)
    layouts = core.layouts()[0]
    assert layouts[-1] == trace.fingerprint(Proportional, "controller")
    assert layouts[:-1] == fast.compiled.layouts()[0]  # the others' laws unchanged

    rng = np.random.default_rng(11)
    size = core.abi()[2]
    circle = CircleReference(np.radians(6.0), 4.0, 2.0)
    plant = SpatialModel(BallbotParams.thesis(), "ball_yaw")
    for ctrl in (Proportional(C.Gains(300.0, 0.0, 40.0, 9.0), True),
                 C.make_controller("id3d", plant)):  # fmt: skip
        kind = laws.CONTROLLERS.index(type(ctrl))
        packed = [kind, 0.0, *laws.pack(type(ctrl), ctrl.parameters())]
        cspec = np.zeros(size)
        cspec[: len(packed)] = packed
        rspec = fast.reference_spec(circle)
        for _ in range(5):
            q = quat.from_rotation_vector(rng.normal(size=3) * 0.2)
            meas = C.Measurement(rng.uniform(0, 6), q, rng.normal(size=3), rng.normal(size=3),
                                 rng.normal(size=3) * np.r_[1, 1, 0])  # fmt: skip
            out = np.empty(3)
            m = np.concatenate([meas.q_b, meas.w_b, meas.p_r, meas.v_r])
            assert core.torque(cspec, rspec, meas.t, m, out) == 0
            assert out == pytest.approx(ctrl.torque(meas, circle(meas.t)), rel=1e-12, abs=1e-12)


def test_the_committed_state_map_layout_is_what_its_list_gives():
    """mjcf/_map.h (the compiled loop's Map) is mjcf/mapping.py's MAP_FIELDS, and map_spec packs
    exactly that many entries: one layout on both sides."""
    from ballbot.mjcf import mapping

    assert codegen.MAP_TARGET.read_text() == codegen.map_header()
    assert mapping.MAP_SIZE == sum(size for _, size, _ in mapping.MAP_FIELDS)
