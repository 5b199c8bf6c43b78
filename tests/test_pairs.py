"""Stage 4 over every cross-engine pair: steady state is tested before it is compared, a pair
that is not steady is compared on its trajectory, and a wrong twin fails at the grid points."""

import copy
import json
import math

import pytest

from ballbot.model.analysis import STEADY_RADIUS_FIT
from ballbot.validation.experiments import grid_scenarios
from ballbot.validation.pairs import BALL_YAW_YAW_FLOOR, groups, pair_checks, tolerance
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


def _fake(name, engine="standalone", variant="imd", **steady):
    base = {
        "speed_mps": 2.0,
        "radius_m": 1.0,
        "yaw_rate_radps": -2.0,
        "attitude_error_rms_deg": 4.0,
        "steady": True,
        "not_steady_reason": "",
    }
    t = [0.1 * i for i in range(201)]
    return {
        "status": "ok",
        "scenario": {
            "name": name,
            "engine": engine,
            "variant": variant,
            "amplitude_deg": 10.0,
            "mujoco_form": "tree",
            "mujoco_imd": None,
            "mujoco_timestep": None,
        },
        "steady": {**base, **steady},
        "series": {"t": t, "theta_x": [0.0] * len(t), "theta_y": [0.0] * len(t)},
    }


def _results(*rs):
    return {r["scenario"]["name"]: r for r in rs}


def test_pairs_are_grouped_by_case_and_compared_quantity_by_quantity():
    res = _results(
        _fake("sweep/imd/standalone/A10/T5"),
        _fake("sweep/imd/mujoco/A10/T5", "mujoco", speed_mps=2.0 * 1.0005, radius_m=1.01),
        _fake("tracking/imd/pd_1/A10/standalone"),  # single engine: no pair
    )
    assert set(groups(res)) == {"sweep/imd/A10/T5"}
    checks = {c["details"]["quantity"]: c for c in pair_checks(res)}
    assert set(checks) == {"speed", "radius", "yaw_rate", "attitude_error_rms"}
    assert checks["speed"]["passed"] and math.isclose(checks["speed"]["measured"], 5e-4)
    assert not checks["radius"]["passed"] and checks["radius"]["verdict"] == "failed"
    assert checks["radius"]["details"]["signed"] == pytest.approx(0.01)


def test_the_ball_yaw_bodys_yaw_rate_is_compared_in_absolute_terms():
    zero = {"yaw_rate_radps": 1e-9}
    res = _results(
        _fake("fig4_3/ball_yaw/standalone", variant="ball_yaw", **zero),
        _fake("fig4_3/ball_yaw/mujoco", "mujoco", variant="ball_yaw", yaw_rate_radps=5e-9),
    )
    (yaw,) = [c for c in pair_checks(res) if c["details"]["quantity"] == "yaw_rate"]
    assert yaw["id"] == "closed_loop_ball_yaw_mujoco_yaw_rate"  # stage 4's ids kept
    assert yaw["passed"] and yaw["measured"] == pytest.approx(4e-9)  # relative would be 4
    assert yaw["tolerance"] == BALL_YAW_YAW_FLOOR
    res["fig4_3/ball_yaw/mujoco"]["steady"]["yaw_rate_radps"] = 2e-6
    (yaw,) = [c for c in pair_checks(res) if c["details"]["quantity"] == "yaw_rate"]
    assert not yaw["passed"]


def test_a_pair_that_is_not_steady_is_compared_on_its_trajectory():
    a = _fake("tracking/imd/id25/A15/standalone", steady=False, not_steady_reason="drifts")
    b = _fake("tracking/imd/id25/A15/mujoco", "mujoco")
    checks = pair_checks(_results(a, b))
    verdicts = {c["details"]["quantity"]: c for c in checks}
    assert set(verdicts) == {"steady", "trajectory"}  # the steady figures are not compared
    assert verdicts["steady"]["verdict"] == "not steady"
    assert "standalone: drifts" in verdicts["steady"]["reason"]
    assert verdicts["trajectory"]["passed"]  # identical tilt series
    b = copy.deepcopy(b)
    b["series"]["theta_x"][50] = 0.01 * math.radians(10)  # 1 % of A at t = 5 s
    (traj,) = [c for c in pair_checks(_results(a, b)) if c["details"]["quantity"] == "trajectory"]
    assert not traj["passed"] and traj["measured"] == pytest.approx(0.01)
    b["series"]["theta_x"][50] = 0.0
    b["series"]["theta_x"][150] = 1.0  # after the 10 s horizon: not compared
    (traj,) = [c for c in pair_checks(_results(a, b)) if c["details"]["quantity"] == "trajectory"]
    assert traj["passed"]


def test_a_run_that_ends_early_against_one_that_does_not_fails():
    b = _fake("sweep/imd/mujoco/A10/T5", "mujoco")
    b.update(status="fell", t_end=3.0, reason="tilt beyond 60°", steady=None)
    (c,) = pair_checks(_results(_fake("sweep/imd/standalone/A10/T5"), b))
    assert not c["passed"] and "fell at 3 s" in c["reason"]


def test_tolerances_follow_the_form():
    sc = {"variant": "imd", "mujoco_form": "tree", "mujoco_imd": None, "mujoco_timestep": 2e-3}
    assert tolerance(sc, "speed", -4.0)[0] == pytest.approx(1e-3)
    tol, why = tolerance(sc, "attitude_error_rms", -4.0)
    assert tol == pytest.approx(1e-3 + 4.0 * 2e-3 / 2) and "zero-order hold" in why
    assert tolerance({**sc, "mujoco_form": "freebody"}, "radius", -4.0)[0] == pytest.approx(4.5e-2)


@pytest.mark.parametrize("wrong_param", [{"l": 0.69 * 1.01}, {"r": 0.106 * 1.01}])
def test_a_twin_one_percent_off_fails_at_every_grid_point(wrong_param):
    """Teeth for the per-grid-point checks: l or r 1 % off in the MJCF only (the standalone side
    keeps Table 3.3). Every sweep point of both variants and both MuJoCo IMD forms must fail on
    its steady speed and radius (measured: 2.3e-3-2.5e-3 for l, 1.3e-3-2.0e-3 for r, against
    1e-3); the correct twin passes at the same points."""
    grid = {"ball_yaw": ((10.0,), (4.0,)), "imd": ((8.0,), (5.0,))}
    scen = grid_scenarios(grid, ("standalone", "mujoco"))
    wrong = [s if s.engine == "standalone" else s.with_(twin_params=wrong_param) for s in scen]
    for scenarios, should_pass in ((wrong, False), (scen, True)):
        checks = pair_checks(run_all(scenarios, None, jobs=2, quiet=True))
        pairs = {(c["details"]["case"], c["details"]["form"]) for c in checks}
        assert pairs == {
            ("sweep/ball_yaw/A10/T4", "mujoco"),
            ("sweep/imd/A8/T5", "mujoco"),
            ("sweep/imd/A8/T5", "mujoco-frictionloss"),
        }
        for c in checks:
            if c["details"]["quantity"] in ("speed", "radius"):
                assert c["passed"] is should_pass, (c["id"], c["measured"], c["tolerance"])


def test_the_default_reports_shipped_imd_passes_its_spiral_out_transients(tmp_path):
    """The default report's IMD tracking cases on the shipped ``ballbot_imd.xml`` (its contact
    pair) pass stage 4, the spiral-out transients included (the 0.3.0 file's damper failed
    ``tracking/imd/id25/A15``: 0.0119 against 0.0031). Teeth: the same cases with the damper in
    the file's place fail there (measured 0.0119), since the check is the file's, not widened."""
    from ballbot.validation.experiments import plan, scenarios

    chosen = [
        s
        for s in scenarios(plan("default"))
        if s.name.startswith("tracking/imd/id") and s.name.endswith(("/standalone", "/mujoco"))
    ]
    assert {s.name.split("/")[2] for s in chosen} == {"id25", "id3d"} and len(chosen) == 8
    damper = [s.with_(mujoco_imd="damper") for s in chosen if s.engine == "mujoco"]
    results = run_all(chosen, tmp_path / "cache", jobs=2, quiet=True)
    checks = pair_checks(results)
    assert len(checks) >= 4 and all(c["passed"] for c in checks), [
        (c["id"], c["measured"], c["tolerance"]) for c in checks if not c["passed"]
    ]
    # the damper stands in for the file: named as the file's runs, so stage 4 checks it
    soft = run_all(damper, tmp_path / "cache", jobs=2, quiet=True)
    for name, r in soft.items():
        r["scenario"]["mujoco_imd"] = None
        results[name] = r
    failed = {c["id"] for c in pair_checks(results) if not c["passed"]}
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
