"""Stage 4 over every cross-engine pair: steady state is tested before it is compared, a pair
that is not steady is compared on its trajectory, and a wrong twin fails at the grid points."""

import copy
import json
import math

import pytest

from ballbot.model import BallbotParams
from ballbot.model.analysis import STEADY_RADIUS_FIT
from ballbot.validation.experiment import Context
from ballbot.validation.experiments import runs
from ballbot.validation.experiments.sweeps import grid_runs
from ballbot.validation.pairs import BALL_YAW_YAW_FLOOR, groups, pair_checks, tolerance
from ballbot.validation.records import Result, Results, Run
from ballbot.validation.scenarios import Scenario, run_all, run_scenario


def _steady_speed_case(dv):
    return Scenario(
        f"speed/Dv{dv:g}/standalone", amplitude_deg=12.33, period=5.56, params={"D_v": dv}
    )


def test_a_drifting_circle_is_not_steady_and_a_closed_one_is():
    """D_v = 0 (erratum E6): constant speed and yaw rate, but the circle's centre drifts
    0.94 m per period, so the fitted radius misses the mean radius of curvature by ~46 %.
    With the thesis's D_v = 0.5 the path closes: the two radii agree to 5e-5."""
    drifting = run_scenario(_steady_speed_case(0.0))["steady"]
    assert drifting["steady"] is False
    assert drifting["radius_fit_relative"] > 5 * STEADY_RADIUS_FIT
    assert "not a closed circle" in drifting["not_steady_reason"]
    assert drifting["speed_drift_relative"] < 1e-6  # the test is on the path, not the speed
    closed = run_scenario(_steady_speed_case(0.5))["steady"]
    assert closed["steady"] is True and closed["not_steady_reason"] == ""
    assert closed["radius_fit_relative"] < 1e-3 and closed["speed_drift_relative"] < 0.01


def _fake(experiment, case, form, variant="imd", status="ok", **steady):
    """A result of ``case`` in ``form`` (standalone, mujoco) with the given steady figures."""
    base = {
        "speed_mps": 2.0,
        "radius_m": 1.0,
        "radius_fit_m": 1.0,
        "yaw_rate_radps": -2.0,
        "attitude_error_rms_deg": 4.0,
        "attitude_error_max_deg": 4.0,
        "window": {"t_start": 10.0, "t_end": 20.0, "periods": 2},
        "steady": True,
        "not_steady_reason": "",
    }
    t = [0.1 * i for i in range(201)]
    engine = "standalone" if form == "standalone" else "mujoco"
    s = Scenario(f"{case}/{form}", engine=engine, variant=variant, amplitude_deg=10.0)
    entry = {
        "status": status,
        "steady": {**base, **steady} if status == "ok" else None,
        "series": {k: [0.0] * len(t) for k in ("err_deg", "x", "y", "yaw_rate", "theta_x",
                                                "theta_y")} | {"t": t},
    }  # fmt: skip
    return Result.from_entry(Run(s, experiment, case), entry)


def _results(*rs):
    return Results({r.name: r for r in rs})


def _with(r: Result, **entry) -> Result:
    """``r`` with its cache entry changed (the series: a copy)."""
    new = copy.deepcopy(dict(r.entry))
    for k, v in entry.items():
        if isinstance(v, dict) and isinstance(new.get(k), dict):
            new[k] = {**new[k], **v}
        else:
            new[k] = v
    return Result.from_entry(r.run, new)


def test_pairs_are_grouped_by_case_and_compared_quantity_by_quantity():
    res = _results(
        _fake("sweep", "sweep/imd/A10/T5", "standalone"),
        _fake("sweep", "sweep/imd/A10/T5", "mujoco", speed_mps=2.0 * 1.0005, radius_m=1.01),
        _fake("tracking", None, "standalone"),  # single engine: no pair
    )
    assert set(groups(res.values())) == {"sweep/imd/A10/T5"}
    checks = {c.subject.quantity: c for c in pair_checks(res.values())}
    assert set(checks) == {"speed", "radius", "yaw_rate", "attitude_error_rms"}
    assert checks["speed"].passed and math.isclose(checks["speed"].measured, 5e-4)
    assert not checks["radius"].passed and checks["radius"].verdict == "failed"
    assert checks["radius"].details["signed"] == pytest.approx(0.01)
    record = checks["radius"].as_dict()  # metrics.json's form
    assert record["id"] == "pair/sweep/imd/A10/T5/mujoco/radius"
    assert {k: record["details"][k] for k in ("family", "case", "form", "quantity")} == {
        "family": "sweep", "case": "sweep/imd/A10/T5", "form": "mujoco", "quantity": "radius"}


def test_the_ball_yaw_bodys_yaw_rate_is_compared_in_absolute_terms():
    zero = {"yaw_rate_radps": 1e-9}
    a = _fake("fig4_3", "fig4_3/ball_yaw", "standalone", variant="ball_yaw", **zero)
    b = _fake("fig4_3", "fig4_3/ball_yaw", "mujoco", variant="ball_yaw", yaw_rate_radps=5e-9)
    (plain,) = [c for c in pair_checks([a, b]) if c.subject.quantity == "yaw_rate"]
    assert plain.id == "pair/fig4_3/ball_yaw/mujoco/yaw_rate"
    (yaw,) = [c for c in pair_checks([a, b], headline=True) if c.subject.quantity == "yaw_rate"]
    assert yaw.id == "closed_loop_ball_yaw_mujoco_yaw_rate"  # the headline's ids kept
    assert yaw.passed and yaw.measured == pytest.approx(4e-9)  # relative would be 4
    assert yaw.tolerance == BALL_YAW_YAW_FLOOR
    b = _with(b, steady={"yaw_rate_radps": 2e-6})
    (yaw,) = [c for c in pair_checks([a, b]) if c.subject.quantity == "yaw_rate"]
    assert not yaw.passed


def test_a_pair_that_is_not_steady_is_compared_on_its_trajectory():
    case = "tracking/imd/id25/A15"
    a = _fake("tracking", case, "standalone", steady=False, not_steady_reason="drifts")
    b = _fake("tracking", case, "mujoco")
    verdicts = {c.subject.quantity: c for c in pair_checks([a, b])}
    assert set(verdicts) == {"steady", "trajectory"}  # the steady figures are not compared
    assert verdicts["steady"].verdict == "not steady"
    assert "standalone: drifts" in verdicts["steady"].reason
    assert verdicts["trajectory"].passed  # identical tilt series
    theta = [0.0] * 201
    theta[50] = 0.01 * math.radians(10)  # 1 % of A at t = 5 s
    (traj,) = [c for c in pair_checks([a, _with(b, series={"theta_x": theta})])
               if c.subject.quantity == "trajectory"]  # fmt: skip
    assert not traj.passed and traj.measured == pytest.approx(0.01)
    theta[50], theta[150] = 0.0, 1.0  # after the 10 s horizon: not compared
    (traj,) = [c for c in pair_checks([a, _with(b, series={"theta_x": theta})])
               if c.subject.quantity == "trajectory"]  # fmt: skip
    assert traj.passed


def test_a_run_that_ends_early_against_one_that_does_not_fails():
    b = _with(_fake("sweep", "sweep/imd/A10/T5", "mujoco"), status="fell", t_end=3.0,
              reason="tilt beyond 60°", steady=None)  # fmt: skip
    (c,) = pair_checks([_fake("sweep", "sweep/imd/A10/T5", "standalone"), b])
    assert not c.passed and "fell at 3 s" in c.reason


def test_tolerances_follow_the_form():
    sc = Scenario("x", engine="mujoco", variant="imd", mujoco_timestep=2e-3)
    assert tolerance(sc, "speed", -4.0)[0] == pytest.approx(1e-3)
    tol, why = tolerance(sc, "attitude_error_rms", -4.0)
    assert tol == pytest.approx(1e-3 + 4.0 * 2e-3 / 2) and "zero-order hold" in why
    freebody = sc.with_(mujoco_form="freebody")
    assert tolerance(freebody, "radius", -4.0)[0] == pytest.approx(4.5e-2)


def _run(planned: list[Run], **kw) -> Results:
    return Results.of(planned, run_all([r.scenario for r in planned], **kw))


@pytest.mark.parametrize("wrong_param", [{"l": 0.69 * 1.01}, {"r": 0.106 * 1.01}])
def test_a_twin_one_percent_off_fails_at_every_grid_point(wrong_param):
    """Teeth for the per-grid-point checks: l or r 1 % off in the MJCF only (the standalone side
    keeps Table 3.3). Every sweep point of both variants and both MuJoCo IMD forms must fail on
    its steady speed and radius (measured: 2.3e-3-2.5e-3 for l, 1.3e-3-2.0e-3 for r, against
    1e-3); the correct twin passes at the same points."""
    grid = {"ball_yaw": ((10.0,), (4.0,)), "imd": ((8.0,), (5.0,))}
    planned = grid_runs(grid, ("standalone", "mujoco"))
    wrong = [Run(r.scenario.for_twin(wrong_param), r.experiment, r.case) for r in planned]
    for scenarios, should_pass in ((wrong, False), (planned, True)):
        checks = pair_checks(_run(scenarios, cache_dir=None, jobs=2, quiet=True).values())
        pairs = {(c.subject.case, c.subject.form) for c in checks}
        assert pairs == {
            ("sweep/ball_yaw/A10/T4", "mujoco"),
            ("sweep/imd/A8/T5", "mujoco"),
            ("sweep/imd/A8/T5", "mujoco-frictionloss"),
        }
        for c in checks:
            if c.subject.quantity in ("speed", "radius"):
                assert c.passed is should_pass, (c.id, c.measured, c.tolerance)


@pytest.mark.slow
def test_the_default_reports_shipped_imd_passes_its_spiral_out_transients(tmp_path):
    """The default report's IMD tracking cases on the shipped ``ballbot_imd.xml`` (its contact
    pair) pass stage 4, the spiral-out transients included (the 0.3.0 file's damper failed
    ``tracking/imd/id25/A15``: 0.0119 against 0.0031). Teeth: the same cases with the damper in
    the file's place fail there (measured 0.0119), since the check is the file's, not widened."""
    ctx = Context(level="default", engines=("standalone", "mujoco"), params=BallbotParams.thesis())
    chosen = [r for r in runs(ctx) if r.experiment == "tracking" and r.scenario.variant == "imd"
              and r.scenario.controller in ("id25", "id3d")
              and r.form in ("standalone", "mujoco")]  # fmt: skip
    assert {r.scenario.controller for r in chosen} == {"id25", "id3d"} and len(chosen) == 8
    results = _run(chosen, cache_dir=tmp_path / "cache", jobs=2, quiet=True)
    checks = pair_checks(results.values())
    assert len(checks) >= 4 and all(c.passed for c in checks), [
        (c.id, c.measured, c.tolerance) for c in checks if not c.passed
    ]
    # the damper stands in for the file: its results as the file's runs, so stage 4 checks it
    files = [r for r in chosen if r.form == "mujoco"]
    damper = [r.scenario.with_(mujoco_imd="damper") for r in files]
    soft = run_all(damper, tmp_path / "cache", jobs=2, quiet=True)
    stand_ins = Results({r.name: Result.from_entry(r, soft[r.name]) for r in files})
    failed = {c.id for c in pair_checks((results | stand_ins).values()) if not c.passed}
    assert "pair/tracking/imd/id25/A15/mujoco/trajectory" in failed


# -- the cache is checked before it is trusted ---------------------------------------------------

_SHORT = Scenario("cache/circle/standalone", period=2.0, t_setup=2.0, settle=2.0, duration=10.0,
                  sample_rate=20.0)  # fmt: skip
_OTHER = _SHORT.with_(name="cache/circle/other", amplitude_deg=5.0)


def _corrupt(path, how, other):
    import os

    text = path.read_text()
    if how == "bad utf-8":
        path.write_bytes(b"\xff\xfe" + text.encode()[2:])
    elif how in ("list", "number", "string", "empty object"):
        path.write_text({"list": "[1, 2]", "number": "5", "string": '"x"', "empty object": "{}"}[how])
    elif how == "steady 5":
        entry = json.loads(text)
        entry["steady"] = 5
        path.write_text(json.dumps(entry))
    elif how == "bit flip":
        entry = json.loads(text)
        entry["steady"]["speed_mps"] *= 1 + 2**-40
        path.write_text(json.dumps(entry))
    elif how == "deep nesting":
        path.write_text("[" * 100_000 + "]" * 100_000)
    elif how == "another scenario's":
        path.write_text(other.read_text())
    elif how == "truncated":
        path.write_text(text[: len(text) // 2])
    elif how == "symlink to /dev/zero":
        path.unlink()
        path.symlink_to("/dev/zero")
    elif how == "fifo":
        path.unlink()
        os.mkfifo(path)
    elif how == "oversized":
        with path.open("a") as f:
            f.truncate(17 * 2**20)


@pytest.mark.parametrize(
    "how",
    ["bad utf-8", "list", "number", "string", "empty object", "steady 5", "bit flip",
     "deep nesting", "another scenario's", "truncated", "symlink to /dev/zero", "fifo",
     "oversized"],
)  # fmt: skip
def test_a_damaged_cache_entry_is_recomputed_with_a_warning(tmp_path, capsys, how):
    """Any unreadable, malformed, special, oversized or foreign entry is a cache miss: the run
    is recomputed, its result is the clean run's, a warning line names the entry, and nothing
    blocks (a fifo is passed over, not opened for reading). A special file in the entry's place
    is left as it is (not the tool's to replace): the result is then not cached."""
    cache = tmp_path / "cache"
    clean = run_all([_SHORT, _OTHER], cache, jobs=1, quiet=True)
    path = cache / f"{_SHORT.key()}.json"
    _corrupt(path, how, cache / f"{_OTHER.key()}.json")
    capsys.readouterr()
    again = run_all([_SHORT], cache, jobs=1, quiet=True)[_SHORT.name]
    err = capsys.readouterr().err
    assert f"cache entry {path}" in err and "recomputing it" in err
    assert {k: v for k, v in again.items() if k != "wall_time_s"} == {
        k: v for k, v in clean[_SHORT.name].items() if k != "wall_time_s"
    }
    special = how in ("symlink to /dev/zero", "fifo")
    assert path.is_symlink() or path.is_fifo() if special else path.is_file()
    if not special:  # stored again, and now read back clean
        assert run_all([_SHORT], cache, jobs=1, quiet=True)[_SHORT.name] == again
        assert "warning" not in capsys.readouterr().err


def test_a_kept_trajectory_that_does_not_match_its_entry_is_recomputed(tmp_path, capsys):
    """A kept trajectory (the report's headline .npz) is checked against the digest its entry
    recorded: a changed byte makes the entry a miss, recomputed; a missing .npz a plain miss."""
    from ballbot.validation.scenarios import load_trajectory

    kept = _SHORT.with_(keep_trajectory=True)
    cache = tmp_path / "cache"
    first = run_all([kept], cache, jobs=1, quiet=True)[kept.name]
    npz = cache / f"{kept.key()}.npz"
    data = bytearray(npz.read_bytes())
    data[len(data) // 2] ^= 1
    npz.write_bytes(bytes(data))
    capsys.readouterr()
    again = run_all([kept], cache, jobs=1, quiet=True)[kept.name]
    assert "trajectory that does not match" in capsys.readouterr().err
    assert again["steady"] == first["steady"]
    assert len(load_trajectory(kept, cache)) == len(load_trajectory(kept, cache).times) > 0
    npz.unlink()
    run_all([kept], cache, jobs=1, quiet=True)
    assert "warning" not in capsys.readouterr().err and npz.is_file()


def test_pairs_and_grids_read_no_names():
    """Stage 4, the sweep grids and the report's worst points select on the runs' typed fields:
    results under arbitrary names (not one ``/`` in them) give the same checks and grids as
    under the names the harness gives."""
    from ballbot.validation.experiments.sweeps import sweep_grid, worst_rows

    named = [
        _fake("sweep", "sweep/imd/A10/T5", "standalone"),
        _fake("sweep", "sweep/imd/A10/T5", "mujoco", radius_m=1.0002),
        _fake("sweep", "sweep/imd/A12/T5", "standalone"),
        _fake("sweep", "sweep/imd/A12/T5", "mujoco", radius_m=1.02),
    ]
    named = [Result.from_entry(Run(r.scenario.with_(amplitude_deg=a), r.run.experiment,
                                   r.run.case), r.entry)
             for r, a in zip(named, (10.0, 10.0, 12.0, 12.0), strict=True)]  # fmt: skip
    anonymous = [Result.from_entry(Run(r.scenario.with_(name=f"run {i}"), r.run.experiment,
                                       f"case {i // 2}"), r.entry)
                 for i, r in enumerate(named)]  # fmt: skip

    def seen(results):
        checks = pair_checks(results)
        return ([(c.subject.quantity, c.measured, c.passed) for c in checks],
                [row[2:] for row in worst_rows(checks)],
                sweep_grid(results, "imd", "mujoco", "radius_m")[2].tolist())  # fmt: skip

    a, b = seen(named), seen(anonymous)
    assert a == b and len(a[0]) == 8
    assert a[2] == [[1.0002], [1.02]]  # by amplitude, from the scenarios' fields
    assert [row[-1] for row in a[1] if row[0] == "radius"] == ["**FAIL**"]  # A12's 2 %
