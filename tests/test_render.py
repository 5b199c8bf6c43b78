"""``ballbot render`` and ``ballbot accuracy`` from the user's side."""

import json

import matplotlib.image
import numpy as np
import pytest

from ballbot.cli.app import main
from ballbot.mjcf.render import render_scenes, view_names


def test_render_draws_the_scene_offscreen(tmp_path):
    """EGL (or OSMesa) in a child process: a non-uniform picture with the sky above the robot."""
    (path,) = render_scenes(tmp_path, ["scene"], 96, 72)
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (72, 96)
    assert image[..., :3].std() > 0.05  # not one flat colour
    assert set(view_names()) >= {"scene", "scene_imd", "collision", "fallen"}


def test_the_drive_scenes_show_their_wheels(tmp_path):
    """The omni scene's close view draws the wheels and rollers (dark grey) over the ball: it
    differs from the same scene seen whole, and it has roller-coloured pixels."""
    close, whole = render_scenes(tmp_path, ["scene_omni_wheels", "scene_omni"], 160, 120)
    a, b = matplotlib.image.imread(close)[..., :3], matplotlib.image.imread(whole)[..., :3]
    assert a.shape == b.shape and np.abs(a - b).mean() > 0.02
    grey = (np.ptp(a, axis=-1) < 0.04) & (a.mean(axis=-1) < 0.35)  # the rollers' 0.15–0.3 grey
    assert grey.mean() > 0.005


def test_render_command_refuses_bad_input_without_writing(tmp_path, capsys, monkeypatch):
    out = tmp_path / "pics"
    with pytest.raises(SystemExit) as info:
        main(["render", "--out", str(out), "no_such_view"])
    assert info.value.code == 2 and "unknown view no_such_view" in capsys.readouterr().err
    monkeypatch.setenv("MUJOCO_GL", "glx")  # no display here: no OpenGL for offscreen work
    with pytest.raises(SystemExit) as info:
        main(["render", "--out", str(out), "scene"])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "no headless OpenGL" in err and "libegl1" in err
    assert not out.exists()
    out.mkdir()
    (out / "scene.png").mkdir()  # not a regular file: left alone
    with pytest.raises(SystemExit) as info:
        main(["render", "--out", str(out), "scene"])
    assert info.value.code == 2 and "not a regular file" in capsys.readouterr().err


def test_accuracy_command_writes_its_table(tmp_path):
    """One integrator and time step: the standalone run and the twin with the scene's options
    and with MuJoCo's defaults (a short circle: T = 1 s, 21 s)."""
    out = tmp_path / "acc"
    args = ["accuracy", "--variant", "ball_yaw", "--integrator", "RK4", "--timestep", "0.002"]
    args += ["--period", "1", "--duration", "21", "--quiet", "--out", str(out)]
    assert main(args) == 0
    table = json.loads((out / "accuracy.json").read_text())
    rows = table["rows"]
    assert [(r["option_set"], r["integrator"], r["timestep_s"]) for r in rows] == [
        ("scene", "RK4", 0.002),
        ("defaults", "RK4", 0.002),
    ]
    # a fast 1 s circle at 2 ms, where MuJoCo raises the contact's 2 ms solref time constant to
    # 2 dt: the softer rolling contact costs 3.6e-3 in steady speed (measured), 1e-2 allowed
    for r in rows:
        assert r["status"] == "ok" and abs(r["speed_rel"]) < 1e-2
        assert r["slip_mps"] < 1e-4 and r["imd_violation_radps"] is None
    assert np.isfinite(rows[0]["ball_yaw_radps"])
    md = (out / "accuracy.md").read_text()
    assert md.count("| ball_yaw |") == 2 and "RK4" in md
    assert all(r["real_time_factor"] > 1 for r in rows) and md.count("× |") == 2


def test_accuracy_has_a_row_for_the_fast_scene_where_its_step_is_asked():
    """The fast scene (RK4 at 5 ms, its own options) joins the table when RK4 and 5 ms are in it."""
    from ballbot.validation.accuracy import accuracy_scenarios

    fast = [s for s in accuracy_scenarios(("imd",)) if s.mujoco_option_set == "fast"]
    assert [(s.name, s.mujoco_integrator, s.mujoco_timestep) for s in fast] == [
        ("accuracy/imd/mujoco/fast", None, None)]
    assert not [s for s in accuracy_scenarios(("imd",), timesteps=(0.002,))
                if s.mujoco_option_set == "fast"]  # fmt: skip
