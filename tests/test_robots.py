"""The shipped parameter sets (model/robots/*.toml): values, provenance, ``--params NAME``."""

import dataclasses
import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ballbot.cli.app import main
from ballbot.model import BallbotParams, ParameterError
from ballbot.model.params import provenance, resolve_params, robot_names, shadowed_set

ROOT = Path(__file__).resolve().parent.parent
FIELDS = [f.name for f in dataclasses.fields(BallbotParams) if f.init]


def test_the_shipped_sets():
    assert robot_names() == ("cmu", "kugle", "thesis")


def test_thesis_toml_is_table_3_3_exactly():
    assert BallbotParams.named("thesis") == BallbotParams.thesis()
    assert BallbotParams.from_toml(ROOT / "model/robots/thesis.toml") == BallbotParams.thesis()


@pytest.mark.parametrize("name", robot_names())
def test_every_set_says_where_each_value_comes_from(name):
    p = BallbotParams.named(name)  # validated on construction
    prov = provenance(name)
    assert prov["name"] == name
    for key in ("robot", "source", "table_or_page", "actuation"):
        assert isinstance(prov[key], str) and len(prov[key]) > 20, key
    assert set(prov["values"]) == set(FIELDS), "a note for every value, no more"
    for listed in ("assumed", "unknown"):
        assert set(prov[listed]) <= set(FIELDS)
        for key in prov[listed]:
            assert prov["reasons"][key], f"{listed} {key} needs a reason"
    # every value the file sets is stated in full: no field left to the thesis defaults silently
    data = tomllib.loads((ROOT / f"model/robots/{name}.toml").read_text())
    assert set(data) - {"provenance", "drive"} == set(FIELDS)
    assert p.to_dict() == {k: (list(v) if isinstance(v, list) else v) for k, v in data.items()
                           if k not in ("provenance", "drive")}  # fmt: skip
    if "drive" in data:  # a drive the model can run, with where its values come from
        from ballbot.model.drive import resolve_drive

        drive = resolve_drive(data["drive"]["kind"], name)
        assert drive is not None and drive.kind == data["drive"]["kind"]
        assert len(data["drive"]["provenance"]["source"]) > 20


def test_derived_values_match_the_arithmetic_in_their_notes():
    kugle = BallbotParams.named("kugle")
    assert kugle.I_r == pytest.approx(2 / 3 * 1.478 * (0.129 - 0.004) ** 2, rel=1e-15)
    com = np.array([-0.02069e-3, -3.20801e-3, 550.23854e-3 - 0.129])
    assert kugle.l == pytest.approx(float(np.linalg.norm(com)), rel=1e-15)
    assert kugle.m_b == pytest.approx(14.31 + 1.844, rel=1e-15)
    cmu = BallbotParams.named("cmu")
    assert (cmu.I_r, cmu.I_b[0], cmu.r) == (0.0174, 12.5905, 0.105838037)


def test_sets_are_package_data():
    """A non-editable install carries the files: pyproject's package-data names them."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = data["tool"]["setuptools"]["package-data"]["ballbot.model"]
    assert any(list((ROOT / "model").glob(pattern)) for pattern in patterns if "robots" in pattern)


def test_from_toml_accepts_provenance_and_still_refuses_unknown_keys(tmp_path):
    path = tmp_path / "r.toml"
    path.write_text('m_b = 40.0\n[provenance]\nsource = "my lab book, p. 3"\n')
    assert BallbotParams.from_toml(path).m_b == 40.0
    path.write_text('m_b = 40.0\nwheels = 3\n[provenance]\nsource = "x"\n')
    with pytest.raises(ParameterError, match=r"unknown parameter.*wheels"):
        BallbotParams.from_toml(path)
    path.write_text('provenance = "a string"\n')
    with pytest.raises(ParameterError, match="provenance must be a table"):
        BallbotParams.from_toml(path)


def test_resolve_a_name_a_file_and_neither(tmp_path, monkeypatch):
    assert resolve_params("kugle") == (BallbotParams.named("kugle"), "kugle")
    path = tmp_path / "r.toml"
    path.write_text("m_b = 40.0\n")
    assert resolve_params(str(path))[0].m_b == 40.0
    with pytest.raises(ParameterError, match="known: cmu, kugle, thesis"):
        resolve_params("rezero")
    with pytest.raises(ParameterError, match="no parameter set named"):
        BallbotParams.named("rezero")
    # an existing path wins over a set of the same name (documented in --help)
    monkeypatch.chdir(tmp_path)
    Path("kugle").write_text("m_b = 41.0\n")
    assert shadowed_set("kugle") == "kugle"
    assert resolve_params("kugle") == (  # labelled as the file, not as the set it hides
        BallbotParams.thesis().with_overrides({"m_b": 41.0}),
        "./kugle",
    )


def test_cli_unknown_name_exits_2_naming_the_sets(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["mjcf", "--params", "rezero", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "ballbot: error:" in err and "cmu, kugle, thesis" in err
    assert "Traceback" not in err and not (tmp_path / "o").exists()


def test_cli_shadowing_file_is_said(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("cmu").write_text("m_b = 41.0\n")
    assert main(["mjcf", "--params", "cmu", "--out", "o"]) == 0
    assert "reading the file cmu, not the shipped set cmu" in capsys.readouterr().err
    assert mujoco.MjModel.from_xml_path("o/scene.xml").body("robot").mass[0] == 41.0


@pytest.mark.parametrize("name", ["kugle", "cmu"])
def test_mjcf_export_of_a_set_loads_in_plain_mujoco_with_its_masses(tmp_path, name):
    p = BallbotParams.named(name)
    assert main(["mjcf", "--params", name, "--out", str(tmp_path / "o")]) == 0
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "o" / "scene.xml"))
    robot, ball = model.body("robot"), model.body("ball")
    # MuJoCo's XML writer prints 6 significant digits: a rounding of at most 5e-6 relative
    assert robot.mass[0] == pytest.approx(p.m_b, rel=5e-6)
    assert ball.mass[0] == pytest.approx(p.m_r, rel=5e-6)
    np.testing.assert_allclose(robot.inertia, p.I_b, rtol=5e-6)
    np.testing.assert_allclose(ball.inertia, [p.I_r] * 3, rtol=5e-6)
    assert robot.pos[2] == pytest.approx(p.l, rel=5e-6) and model.opt.gravity[2] == -p.g
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 100)
    assert np.all(np.isfinite(data.qpos))


# -- validate for another robot -------------------------------------------------------------------


def test_claims_about_the_thesis_robot_are_not_applicable_to_another():
    from dataclasses import replace

    from ballbot.validation import report
    from ballbot.validation.experiment import Context
    from ballbot.validation.experiments import steady_speed, sweeps
    from ballbot.validation.records import Results

    speed = {"rows": [{"case": "speed/Dv0.5/standalone", "engine": "standalone", "D_v": 0.5,
                       "speed_simulated_mps": 1.43, "speed_from_relation_mps": 1.43}]}  # fmt: skip
    thesis_ctx = Context(level="quick", engines=("standalone",), params=BallbotParams.thesis())
    kugle_ctx = replace(thesis_ctx, params=BallbotParams.named("kugle"), robot_name="kugle")

    def judged(ctx):
        claims = steady_speed.claims(ctx, Results(), speed) + sweeps.claims(ctx, Results())
        claims.append(ctx.claim("The 3D model on a line", "§3.4", "confirmed", "1e-9 rad",
                                thesis_specific=False))  # fmt: skip
        return {c.claim[:12]: c for c in claims}

    thesis, other = judged(thesis_ctx), judged(kugle_ctx)
    assert thesis["Steady speed"].verdict == "contradicted"  # 1.43 is not the thesis's 1.832
    assert other["Steady speed"].verdict == "not applicable"
    assert other["Steady speed"].evidence.startswith("not applicable (parameters: kugle)")
    assert "1.4300 m/s" in other["Steady speed"].evidence  # the measurement is still shown
    assert thesis["The example "].verdict == "not reproducible"  # no runs: no top speed
    assert other["The example "].verdict == "not applicable"
    # the model and the method: judged as usual
    assert other["The 3D model"].verdict == thesis["The 3D model"].verdict == "confirmed"
    n_a = sum(c.verdict == "not applicable" for c in other.values())
    assert n_a == len(other) - 1 == 2
    s = report.summary([], Results(), list(other.values()))
    assert s["claims"] == {"confirmed": 1} and s["claims_not_applicable"] == n_a
    assert f"1 confirmed; {n_a} not applicable" in report.headline(s)


def test_steady_speed_sensitivity_to_damping_and_ball_inertia():
    """Thesis §4.3.5 point on the standalone model: more ball–ground damping takes energy from
    the rolling ball, so the steady speed falls (erratum E6 expects ~20 % at D_v = 3.68; at least
    10 % is asked). The ball's inertia is a small part of the rolling inertia I_r + (m_b + m_r) r²,
    so the I_r question (0.018 vs 0.0174) moves the speed by at most twice the relative change of
    that sum (0.1 %), smaller I_r (lighter ball rolling) being faster."""
    from ballbot.validation.experiments.steady_speed import speed_sensitivity

    sens = speed_sensitivity()
    p = BallbotParams.thesis()
    rows = {(r["parameter"], round(r["value"], 6)): r for r in sens["rows"]}
    v = {dv: rows[("D_v", dv)]["speed_mps"] for dv in (0.0, 0.5, 3.68)}
    assert v[0.0] > v[0.5] > v[3.68]
    assert (v[0.5] - v[3.68]) / v[0.5] > 0.10
    assert sens["base"]["speed_mps"] == v[0.5] and rows[("D_v", 3.68)]["steady"]
    cmu = rows[("I_r", 0.0174)]
    rolling = p.I_r + (p.m_b + p.m_r) * p.r**2
    assert 0.0 < cmu["relative_change"] <= 2 * (p.I_r - 0.0174) / rolling


@pytest.mark.slow
def test_validate_quick_for_the_cmu_set_end_to_end(tmp_path):
    """``validate --quick --params cmu`` (about 45 s on 2 cores): the report is for that robot,
    every cross check ran for it, the thesis's own numbers are not applicable."""
    import json

    from ballbot.validation import report

    out = tmp_path / "r"
    assert main(["validate", "--quick", "--quiet", "--params", "cmu", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert report.validate_against_schema(m) == []
    cmu = BallbotParams.named("cmu")
    assert m["provenance"]["parameter_set"] == "cmu"
    assert m["provenance"]["parameters"] == json.loads(json.dumps(cmu.to_dict()))
    assert {c["stage"] for c in m["checks"]} == set(range(1, 8))
    for s in m["scenarios"]:  # every scenario ran with the set (the D_v runs vary only D_v)
        assert s["parameters"]["I_r"] == 0.0174 and s["parameters"]["m_b"] == cmu.m_b
    verdicts = {c["claim"][:12]: c["verdict"] for c in m["claims"]}
    assert verdicts["Steady speed"] == "not applicable" and verdicts["The 3D model"] == "confirmed"
    assert "not applicable" not in m["summary"]["claims"]
    assert m["steady_speed"]["thesis_applicable"] is False
    assert m["steady_speed"]["sensitivity"]["base"]["I_r"] == 0.0174
    md = (out / "report.md").read_text()
    assert "Parameters: `cmu`" in md and "not applicable (parameters: cmu)" in md
