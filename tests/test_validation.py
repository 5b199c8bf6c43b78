"""The validation harness: it has teeth, its reports are complete, its sweeps are robust."""

import json
import re

import numpy as np
import pytest
from conftest import remark
from rerun.chunk import RrdReader

from ballbot.cli.app import main
from ballbot.validation import report
from ballbot.validation.checks import Twin, run_checks
from ballbot.validation.scenarios import Scenario, run_all

RELEVANT = ("mapping_", "instant_ball_yaw_wdot_b", "instant_ball_yaw_F_r", "horizon_")


def _by_id(checks):
    return {c.id: c for c in checks}


def test_correct_twin_passes_every_check():
    checks = run_checks(Twin(), quick=True)
    failed = [c.id for c in checks if not c.passed]
    assert not failed, failed
    assert {c.stage for c in checks} == {1, 2, 3, 5}


def test_two_percent_heavier_body_fails_the_relevant_checks():
    checks = _by_id(run_checks(Twin(params={"m_b": 51.66 * 1.02}), quick=True))
    for cid in (
        "mapping_ball_yaw",
        "mapping_imd",
        "instant_ball_yaw_wdot_b",
        "instant_ball_yaw_a_r",
        "instant_ball_yaw_F_r",
        "horizon_ball_yaw",
        "horizon_imd_frictionloss",
        "horizon_imd",
        # a twin that is wrong does not converge to the standalone model as dt → 0: the fitted
        # order is ~0.1, not 1 (a signed comparison of the order would let it pass)
        "convergence_ball_yaw",
        "convergence_imd",
    ):
        assert not checks[cid].passed, cid


def test_a_one_sided_mapping_error_fails_stage_1(monkeypatch):
    """Ball positions 1 µm low on the way back from MuJoCo: every difference has one sign, so
    only a comparison of magnitudes sees it."""
    from ballbot.mjcf.mapping import FreeBodyMap, StateMap
    from ballbot.validation.checks import stage1_mapping

    for cls in (StateMap, FreeBodyMap):
        original = cls.to_thesis

        def low(self, qpos, qvel, _original=original):
            x = _original(self, qpos, qvel).copy()
            x[[2, 15]] -= 1e-6  # p_b z and p_r z
            return x

        monkeypatch.setattr(cls, "to_thesis", low)
    checks = stage1_mapping(Twin(), n=5)
    assert checks and not any(c.passed for c in checks)
    assert all(c.measured >= 1e-7 for c in checks)


def test_a_negative_measure_fails_its_check():
    from ballbot.validation.records import check

    assert not check("x", 1, "x", -0.5, 0.25, "a signed difference").passed
    assert check("x", 1, "x", 0.1, 0.25, "a magnitude").passed


def test_flipped_torque_sign_fails_the_dynamics_checks():
    checks = _by_id(run_checks(Twin(torque_sign=-1.0), quick=True))
    # the mapping and the passive convergence study do not involve the torque: they still pass
    assert checks["mapping_ball_yaw"].passed and checks["convergence_ball_yaw"].passed
    for cid, c in checks.items():
        if cid.startswith(("instant_", "horizon_")):
            assert not c.passed, cid


def test_sweep_records_failures_and_resumes_from_its_cache(tmp_path):
    ok = Scenario(
        "ok",
        controller="pd",
        kp=1000,
        kd=50,
        duration=6.0,
        t_setup=1.0,
        settle=1.0,
        period=2.0,
        sample_rate=20.0,
    )
    falls = ok.with_(name="falls", kp=50.0, kd=1.0)
    broken = ok.with_(name="broken", params={"m_b": -1.0})
    results = run_all([ok, falls, broken], tmp_path, jobs=2, quiet=True)
    assert results["ok"]["status"] == "ok" and results["ok"]["steady"]["speed_mps"] > 0
    assert results["falls"]["status"] == "fell" and "tilt exceeded" in results["falls"]["reason"]
    assert (
        results["broken"]["status"] == "error"
        and "m_b must be positive" in results["broken"]["reason"]
    )
    # cached by scenario: a resumed sweep reads the stored result instead of simulating
    remark(tmp_path / f"{ok.key()}.json")  # with its digest renewed, as the cache writes it
    again = run_all([ok], tmp_path, jobs=1, quiet=True)
    assert again["ok"]["marker"] == "from cache"
    # the key ignores the name, follows everything that changes the result
    assert ok.with_(name="other").key() == ok.key() and ok.with_(kp=1001).key() != ok.key()


def test_schema_rejects_malformed_metrics():
    assert report.validate_against_schema({"schema_version": 1})  # missing everything
    good_check = {
        "id": "x",
        "stage": 1,
        "name": "n",
        "measured": 1.0,
        "tolerance": 2.0,
        "passed": True,
        "verdict": "passed",
        "reason": "r",
        "details": {},
    }
    sch = report.schema()["properties"]["checks"]
    assert report.validate_against_schema([good_check], sch) == []
    assert report.validate_against_schema([{**good_check, "stage": 8}], sch)
    assert report.validate_against_schema([{**good_check, "passed": "yes"}], sch)
    assert report.validate_against_schema([{**good_check, "verdict": "fine"}], sch)


@pytest.mark.slow
def test_validate_quick_writes_complete_reports(tmp_path):
    """``ballbot validate --quick``: every check passes, metrics.json matches its schema,
    report.html embeds every figure, the headline .rrd holds both engines."""
    out = tmp_path / "report"
    assert main(["validate", "--quick", "--quiet", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert report.validate_against_schema(m) == []
    assert m["summary"]["passed"] and {c["stage"] for c in m["checks"]} == set(range(1, 8))
    # the controllers side by side: every row shown on both engines is checked, and passes
    rows = m["controllers"]["rows"]
    assert [(r["variant"], r["controller"]) for r in rows] == [
        (v, c) for v in ("ball_yaw", "imd") for c in ("pd", "id25", "id3d", "lqr")
    ]
    ids = {c["id"] for c in m["checks"]}
    for r in rows:
        case = f"{r['variant']}/{r['controller']}"
        assert set(r["engines"]) == {"standalone", "mujoco"}
        assert {f"controllers/{case}/{q}/mujoco" for q in ("push", "tilt", "peak_torque")} <= ids
        assert f"pair/controllers/{case}/mujoco/attitude_error_rms" in ids
    md = (out / "report.md").read_text()
    table = md.split('<a id="controllers"></a>')[1].split("<a id=")[0]
    verdicts = [line.rstrip(" |").rsplit("| ", 1)[-1] for line in table.splitlines()
                if line.startswith("| ball_yaw") or line.startswith("| imd")]  # fmt: skip
    assert len(verdicts) == len(rows) and all(v.startswith("PASS") for v in verdicts), verdicts
    for c in m["checks"]:
        assert c["reason"] and (c["tolerance"] > 0 or c["verdict"] == "not steady")
    # every sweep grid point ran on both engines and both MuJoCo IMD forms, and is checked
    s = m["summary"]
    assert s["checks_passed"] + len(s["checks_failed"]) + len(s["checks_not_steady"]) == s["checks"]
    assert sum(s["claims"].values()) == len(m["claims"])
    pairs = {(c["details"]["case"], c["details"]["form"]) for c in m["checks"] if c["stage"] == 4}
    for case in ("sweep/imd/A4/T5", "sweep/imd/A8/T10"):
        assert {(case, "mujoco"), (case, "mujoco-frictionloss")} <= pairs
    assert ("sweep/ball_yaw/A6/T3", "mujoco") in pairs and ("fig3_3", "mujoco") in pairs
    # the 0.3.0 file's soft IMD damper is measured in the forms table, never checked; the
    # shipped pair's row is far closer to the standalone model over the spiral-out
    assert not [c["id"] for c in m["checks"] if "damper" in c["id"]]
    forms = {r["form"]: r for r in m["forms"]["rows"]}
    soft = forms["tree IMD, soft damper kv = 5 (the 0.3.0 file; measured, not checked)"]
    pair = forms["tree IMD, contact pair (ballbot_imd.xml)"]
    assert pair["fig4_3_transient_over_A"] < soft["fig4_3_transient_over_A"] / 10
    assert pair["quality_max"]["imd_rate"] < 1e-6 < soft["quality_max"]["imd_rate"]
    assert report.headline(s) in (out / "report.md").read_text()
    assert m["provenance"]["level"] == "quick" and m["provenance"]["command"][:2] == [
        "ballbot",
        "validate",
    ]
    verdicts = {c["claim"]: c["verdict"] for c in m["claims"]}
    assert len(verdicts) >= 8 and set(verdicts.values()) <= {
        "confirmed",
        "partly confirmed",
        "contradicted",
        "not reproducible",
    }
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(figures) >= 9
    page = (out / "report.html").read_text()
    embedded = re.findall(r"<figure id='([^']+)'><img [^>]*src='data:image/png;base64,", page)
    assert sorted(embedded) == figures
    assert "src='figures/" not in page  # self-contained
    md = (out / "report.md").read_text()
    assert all(f"figures/{f}" in md for f in figures)
    reader = RrdReader(out / "fig4_3.rrd")
    entities = {c.entity_path for c in reader.stream()}
    assert {"/standalone/world/body", "/mujoco/world/body"} <= entities
    # steady speed at the thesis's point, both engines, next to the thesis's numbers
    rows = {r["case"]: r for r in m["steady_speed"]["rows"]}
    assert np.isclose(
        rows["speed/Dv0.5/standalone"]["speed_simulated_mps"],
        rows["speed/Dv0.5/mujoco"]["speed_simulated_mps"],
        rtol=1e-3,
    )
    # run again into the same --out (``make report`` twice): its own report, figures included,
    # is replaced, from the cache
    before = (out / "figures" / figures[0]).stat().st_mtime_ns
    assert main(["validate", "--quick", "--quiet", "--out", str(out)]) == 0
    assert (out / "figures" / figures[0]).stat().st_mtime_ns > before
    assert sorted(p.name for p in (out / "figures").glob("*.png")) == figures


def test_validate_exit_status_and_bad_input(tmp_path, capsys, monkeypatch):
    import ballbot.validation.validate as V
    from ballbot.validation.records import Claim, Results, Subject, check, not_compared

    def failing(*args, **kw):
        checks = [
            check("instant_ball_yaw_F_r", 2, "F_r", 0.2, 0.1, "softness"),
            not_compared("pair/x/mujoco/steady", 4, "x", "drifts",
                         Subject("x", "mujoco", "steady", case="x")),
        ]  # fmt: skip
        claims = [Claim("a claim", "§1", "confirmed", "measured")]
        return {
            "summary": report.summary(checks, Results(), claims),
            "checks": [c.as_dict() for c in checks],
        }

    monkeypatch.setattr(V, "validate", failing)
    assert main(["validate", "--quick", "--out", str(tmp_path / "o")]) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith(
        "FAILED: 0 checks passed, 1 failed, 1 not steady (of 2); thesis claims: 1 confirmed"
    )
    assert "FAILED instant_ball_yaw_F_r: 0.2 > 0.1" in captured.err
    with pytest.raises(SystemExit) as info:
        main(["validate", "--jobs", "0", "--out", str(tmp_path / "o")])
    assert info.value.code == 2
    (tmp_path / "file").write_text("x")
    with pytest.raises(SystemExit) as info:
        main(["validate", "--out", str(tmp_path / "file")])
    assert info.value.code == 2 and "not a folder" in capsys.readouterr().err


def test_bench_writes_its_measurements(tmp_path):
    """``ballbot bench``'s parts measure and report; no timing is asserted."""
    import ballbot.validation.bench as B

    result = {
        "step_cost": B.step_costs(n_states=1, number=20, repeats=1),
        "closed_loop": B.closed_loop(0.5),
        "sweep": B.sweep_throughput(sample=1, jobs=1),
    }
    for row in result["step_cost"]:
        assert row["derivative_us"] > 0 and row["mj_step_us"] > 0
        assert row["ratio_derivative_over_mj_step"] == pytest.approx(
            row["derivative_us"] / row["mj_step_us"]
        )
        assert row["implementation"] == "compiled" and row["derivative_python_us"] > 0
    compiled = {
        (r["engine"], r["option_set"], r["variant"], r["controller"])
        for r in result["closed_loop"]
        if r["implementation"] == "compiled"
    }
    assert compiled == {  # the standalone engine and each shipped CPU scene of the twin
        (e, o, v, c)
        for e, o in (("standalone", None), ("mujoco", "scene"), ("mujoco", "fast"))
        for v in ("ball_yaw", "imd")
        for c in ("pd", "id25", "id3d")
    }
    for r in result["closed_loop"]:  # the fast scene's factor over the accurate one's, one run
        if r["option_set"] == "fast":
            accurate = next(a for a in result["closed_loop"] if a["option_set"] == "scene"
                            and a["implementation"] != "python"
                            and (a["variant"], a["controller"]) == (r["variant"], r["controller"]))
            assert r["real_time_factor_over_scene"] == pytest.approx(
                r["real_time_factor"] / accurate["real_time_factor"])
    python = [r for r in result["closed_loop"] if r["implementation"] == "python"]
    assert {(r["engine"], r["controller"]) for r in python} == {
        ("standalone", "id3d"),
        ("mujoco", "id3d"),
    }
    assert all(r["status"] == "ok" and r["real_time_factor"] > 0 for r in result["closed_loop"])
    for r in result["closed_loop"]:
        if r["engine"] == "mujoco":  # the open-loop replay measured a real step cost
            assert r["bare_mj_step_us"] > 0 and r["loop_over_bare_mj_step"] > 0
    sweep = result["sweep"]
    assert sweep["sampled_runs"] == 2 and not sweep["failed"]
    # the thesis grids on both engines, and the IMD grid once more in its second MuJoCo form
    assert sweep["full_grid_runs"] == 2 * (13 * 9 + 10 * 16) + 10 * 16
    assert "ratio" in B.table(result) and "bare mj_step" in B.table(result)
    B.write_json(result, tmp_path / "bench.json")
    assert (
        json.loads((tmp_path / "bench.json").read_text())["step_cost"][0]["variant"] == "ball_yaw"
    )
    with pytest.raises(SystemExit) as info:
        main(["bench", "--jobs", "0"])
    assert info.value.code == 2


def test_a_wrong_yaw_inertia_fails_stage_2_in_the_states_that_see_it():
    """I_bz 5 % off matters in proportion to a state's yaw rate: the worst state exceeds the
    soft-constraint bound 7–18 times while the mildest stays within it, so stage 2 must report
    the worst state, not any other."""
    from ballbot.model import BallbotParams
    from ballbot.validation.checks import stage2_instantaneous

    I_b = BallbotParams.thesis().I_b
    checks = _by_id(
        stage2_instantaneous(Twin(params={"I_b": (I_b[0], I_b[1], I_b[2] * 1.05)}), n=8)
    )
    for cid in ("instant_imd_wdot_r", "instant_imd_F_r", "instant_imd_frictionloss_wdot_r",
                "instant_imd_frictionloss_F_r"):  # fmt: skip
        assert not checks[cid].passed, cid


@pytest.mark.parametrize("order", [0.9, 1.1])
def test_stage_5_passes_an_order_within_a_quarter_of_one_on_either_side(monkeypatch, order):
    """Stage 5 compares |fitted order − 1| with 0.25: an order of 0.9 or 1.1 passes, 0.6 fails.
    A signed comparison would fail every order below 1 (a negative measure fails), which the
    correct twin's orders (measured 1.007 and 1.010) would not show."""
    import ballbot.validation.checks as C

    def stage5(p):  # the standalone tilt at 0, MuJoCo's off by dt**p
        monkeypatch.setattr(C, "_reference", lambda m, x0, tau, h: (np.zeros(2), None, 0.0))
        monkeypatch.setattr(
            C, "_open_loop", lambda twin, v, imd, i, dt, *a: (np.array([dt**p, 0.0]), None, 0.0)
        )
        return C.stage5_convergence(Twin(), timesteps=(2e-3, 1e-3, 5e-4))

    checks = stage5(order)
    assert [c.details["order"] for c in checks] == pytest.approx([order, order])
    assert all(c.passed for c in checks)
    assert not any(c.passed for c in stage5(0.6))


@pytest.mark.parametrize("level, count", [("quick", 61), ("default", 166 + 9),
                                          ("full", 714 + 68 + 9)])  # fmt: skip
def test_each_experiment_declares_its_own_runs(level, count):
    """Every experiment module of ``validation/experiments`` names itself, plans its runs at
    each level and judges them. The names are unique across experiments (the cache and the
    report key on them), every run is its module's, and the totals are the harness's before
    the experiments were split into modules (61 quick and 166 default scenarios, measured from
    the same cache with identical metrics; full: 714 grid runs, the thesis grids on both engines
    and the IMD's frictionloss form, and 68 others, counted from the harness before), and the
    drive-level twins' 9 (validation/experiments/drives.py, not at the quick level)."""
    from ballbot.model import BallbotParams
    from ballbot.validation.experiment import Context
    from ballbot.validation.experiments import EXPERIMENTS

    ctx = Context(level=level, engines=("standalone", "mujoco"), params=BallbotParams.thesis())
    names = []
    for module in EXPERIMENTS:
        assert callable(module.runs) and callable(module.evaluate) and module.NAME
        mine = module.runs(ctx)
        families = {r.experiment for r in mine}
        assert families <= {module.NAME, getattr(module, "STARTUP", module.NAME)}, families
        for r in mine:  # a declared case is what the harness once read out of the name
            parts = r.name.split("/")
            assert r.case is None or (r.form in parts and "/".join(
                p for p in parts if p != r.form) == r.case), r.name  # fmt: skip
        names += [r.name for r in mine]
    assert len(names) == len(set(names)) == count
