"""The ``ballbot simulate`` command as a user runs it."""

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ballbot.cli.app import main
from ballbot.model.trajectory import Trajectory

FAST = ["--t-setup", "1", "--settle", "1", "--period", "2", "--duration", "6", "--quiet"]
OUTPUTS = {
    "trajectory.npz",
    "summary.json",
    "attitude.png",
    "attitude_error.png",
    "ball_path.png",
    "yaw_rate.png",
}


def test_simulate_writes_trajectory_summary_and_plots(tmp_path):
    out = tmp_path / "run"
    assert (
        main(["simulate", "--variant", "imd", "--controller", "id3d", *FAST, "--out", str(out)])
        == 0
    )
    assert {p.name for p in out.iterdir()} == OUTPUTS | {".ballbot-outputs.json"}  # + manifest
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert set(summary["steady"]) >= {"speed_mps", "radius_m", "yaw_rate_radps", "window"}
    assert summary["steady"]["window"] == {"t_start": 2.0, "t_end": 6.0, "periods": 2}
    assert set(summary["attitude_error_deg"]) >= {"rms_steady", "max_steady"}
    assert summary["variant"] == "imd" and summary["controller"]["name"] == "id3d"
    traj = Trajectory.load(out / "trajectory.npz")
    assert len(traj) == 601 and traj.metadata["command"][:2] == ["ballbot", "simulate"]
    for png in OUTPUTS - {"trajectory.npz", "summary.json"}:
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*partial*"))


def test_params_file_and_damping_flag(tmp_path):
    params = tmp_path / "robot.toml"
    params.write_text("m_b = 40.0\n")
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--params",
                str(params),
                "--damping",
                "3.68",
                "--controller",
                "pd",
                *FAST,
                "--out",
                str(out),
            ]
        )
        == 0
    )
    meta = json.loads((out / "summary.json").read_text())["parameters"]
    assert meta["m_b"] == 40.0 and meta["D_v"] == 3.68


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--variant", "rigid"], "invalid choice: 'rigid'"),
        (["--controller", "mpc"], "invalid choice: 'mpc'"),
        (["--engine", "bullet"], "invalid choice: 'bullet'"),
        (["--amplitude", "-3"], "must be >= 0"),
        (["--duration", "abc"], "must be a number"),
        (["--period", "0"], "must be >= 0.001"),
        (["--period", "1e-300"], "must be >= 0.001"),  # would never end
        (["--duration", "1e308"], "must be <= 1e+06"),
        (["--sample-rate", "1e308"], "must be <= 100000"),
        (["--engine", "mujoco", "--timestep", "1e-300"], "must be >= 1e-06"),
        (["--max-step", "1e-300"], "must be >= 1e-06"),
        (["--reset-interval", "1e-300"], "must be >= 0.001 (or 0)"),
        (["--duration", "1e6", "--sample-rate", "1e5"], "would record 1e+11 samples"),
        (["--kp=--"], "argument --kp: expected a value"),
        (["--out="], "must not be empty"),
        (["--connect", "not a url"], "is not a Rerun address"),
        (["--connect="], "is not a Rerun address"),
        (["--connect", "rerun+http://127.0.0.1:1/proxy"], "nothing accepts connections at"),
        (["--connect", "rerun+http://127.0.0.1:99999/proxy"], "has a bad port"),
        (["--connect", "rerun+http:///proxy"], "names no host"),
        (["--damping", "nan"], "must be finite"),
        (["--controller", "lqr", "--lqr-q", "theta_x"], "expected NAME=WEIGHT"),
        (["--controller", "lqr", "--lqr-q", "theta_x=nan"], "must be finite and >= 0"),
        (["--controller", "lqr", "--lqr-q", "p_x=1"], "p_x is not weighted by this design"),
        (["--controller", "lqr", "--lqr-q", "THETA_X=1"], "THETA_X is not a coordinate"),
        (["--controller", "lqr", "--lqr-r", "tau_x=0"], "R weight tau_x must be > 0"),
        (["--controller", "lqr", "--variant", "imd", "--lqr-r", "tau_z=1"], "tau_z is not"),
        (["--controller", "lqr", "--variant", "damped"], "covers ball_yaw and imd"),
        (["--controller", "lqr", "--kp", "5"], "tune lqr by --lqr-q/--lqr-r"),
        (["--controller", "lqr", "--kp-yaw", "5"], "--kp-yaw is for pd, id25 and id3d"),
        (["--controller", "lqr", "--tilt-rate", "swing"], "its tilt rate is always the exact"),
        (["--initial-tilt", "70"], "starts at or beyond the fall"),
        (["--initial-tilt", "-30", "--fall-tilt", "20"], "starts at or beyond the fall"),
        (["--controller", "pd", "--lqr-q", "theta_x=1"], "apply to the lqr controller"),
        (["--torque-limit", "0"], "must be > 0"),
        (["--initial-tilt", "95"], "must be <= 89"),
        (["--push", "inf"], "must be finite"),
    ],
)
def test_bad_flags_exit_2_and_write_nothing(tmp_path, capsys, flags, message):
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--out", str(out), "--quiet", *flags])
    assert info.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and not list(tmp_path.iterdir())


def test_a_short_run_works_and_says_why_it_has_no_steady_figures(tmp_path, capsys):
    """A quick look (10 s, shorter than spiral-out + settle + one period): exit 0, the record
    and the .rrd are written, and summary.json gives steady = null with the reason."""
    out, rrd = tmp_path / "run", tmp_path / "run.rrd"
    assert main(["simulate", "--duration", "10", "--out", str(out), "--rrd", str(rrd)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["steady"] is None
    assert "no whole period of 5 s" in summary["steady_note"]
    assert summary["attitude_error_deg"]["rms_steady"] is None
    assert summary["attitude_error_deg"]["max_overall"] > 0
    assert rrd.stat().st_size > 0 and (out / "trajectory.npz").exists()
    assert "steady metrics unavailable: no whole period" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("m_b = -1\n", "m_b must be positive"),
        ("m_b = \n", "not valid TOML"),
        ("wheels = 3\n", "unknown parameter"),
        ("m_b = " + "9" * 300 + "\n", "outside the range"),  # a float too large for the model
        ("g = 1e12\n", "outside the range"),
        ("m_b = 1e-300\n", "outside the range"),
    ],
)
def test_bad_params_file_exits_2(tmp_path, capsys, text, message):
    params = tmp_path / "bad.toml"
    params.write_text(text)
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--params", str(params), "--out", str(tmp_path / "run"), *FAST])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


def test_diverging_run_exits_2_with_its_record(tmp_path, capsys):
    """A controller too weak to hold the body: it falls, the record says so, exit status 2."""
    out = tmp_path / "run"
    code = main(
        ["simulate", "--controller", "pd", "--kp", "50", "--kd", "1", *FAST, "--out", str(out)]
    )
    assert code == 2
    assert "run ended early (fell)" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "fell" and summary["steady"] is None
    assert Trajectory.load(out / "trajectory.npz").status == "fell"


def test_console_script(tmp_path):
    """The installed ``ballbot`` entry point (the venv's bin folder, as ``make test`` installs it)."""
    exe = Path(sys.executable).parent / "ballbot"
    res = subprocess.run([str(exe), "simulate", "--help"], capture_output=True, text=True)
    assert res.returncode == 0 and "--variant" in res.stdout
    res = subprocess.run(
        [str(exe), "simulate", "--variant", "x", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "invalid choice" in res.stderr and "Traceback" not in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_option_set_is_a_mujoco_flag(tmp_path, capsys):
    out = tmp_path / "run"
    flags = ["--engine", "standalone", "--option-set", "defaults"]
    with pytest.raises(SystemExit) as info:
        main(["simulate", *flags, *FAST, "--out", str(out)])
    assert info.value.code == 2
    assert "--option-set does not apply to --engine standalone" in capsys.readouterr().err
    assert not out.exists()


def test_option_set_defaults_runs_on_mujoco(tmp_path):
    """MuJoCo's own physics options instead of the scene file's, recorded in summary.json."""
    out = tmp_path / "run"
    flags = ["--engine", "mujoco", "--option-set", "defaults", "--variant", "ball_yaw"]
    fast = ["--t-setup", "1", "--settle", "1", "--period", "2", "--duration", "4", "--quiet"]
    assert main(["simulate", *flags, "--controller", "pd", *fast, "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["engine"] == "mujoco"
    assert summary["options"]["option_set"] == "defaults"


@pytest.mark.parametrize(
    "kind", ["device", "fifo", "folder", "under a file", "a user's file", "dangling symlink"]
)
@pytest.mark.parametrize(
    "command",
    [
        ["simulate", "--duration", "10", "--quiet", "--rrd"],
        ["bench", "--quick", "--json"],
        ["rrd", "RUN", "--out"],
    ],
)
def test_an_output_file_that_is_not_a_regular_file_is_refused_and_left_alone(
    tmp_path, capsys, kind, command
):
    """``--rrd``, ``--json``, ``--out FILE``: an existing device, fifo or folder is never
    written over (the atomic rename would replace it, as it once replaced /dev/null as root);
    the command stops before any work with exit status 2."""
    import os
    import stat

    target = {
        "device": Path(os.devnull),
        "fifo": tmp_path / "fifo",
        "folder": tmp_path / "folder",
        "under a file": tmp_path / "afile.txt" / "x.rrd",
        "a user's file": tmp_path / "notes.txt",
        "dangling symlink": tmp_path / "link",
    }[kind]
    if kind == "a user's file":
        target.write_text("mine")
    elif kind == "dangling symlink":
        target.symlink_to(tmp_path / "nowhere" / "x")
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "folder":
        target.mkdir()
    elif kind == "under a file":
        target.parent.write_text("mine")
    before = target.lstat() if target.exists() or target.is_symlink() else None
    argv = [a if a != "RUN" else str(tmp_path / "missing_run.npz") for a in command]
    if command[0] == "rrd":  # a real run to convert, so that only the target is wrong
        run = tmp_path / "run"
        assert (
            main(
                [
                    "simulate",
                    "--duration",
                    "2",
                    "--t-setup",
                    "0",
                    "--settle",
                    "0",
                    "--period",
                    "1",
                    "--quiet",
                    "--out",
                    str(run),
                ]
            )
            == 0
        )
        argv[1] = str(run / "trajectory.npz")
        capsys.readouterr()
    with pytest.raises(SystemExit) as info:
        main(
            [
                *argv,
                str(target),
                *(["--out", str(tmp_path / "o")] if command[0] == "simulate" else []),
            ]
        )
    assert info.value.code == 2
    assert "ballbot: error:" in capsys.readouterr().err
    if before is not None:
        after = target.lstat()
        assert stat.S_IFMT(after.st_mode) == stat.S_IFMT(before.st_mode)
        assert after.st_ino == before.st_ino
    if kind == "under a file":
        assert target.parent.read_text() == "mine"
    if kind == "a user's file":
        assert target.read_text() == "mine"
    if kind == "dangling symlink":
        assert target.is_symlink() and not (tmp_path / "nowhere").exists()


def test_a_previous_recording_is_replaced_and_a_symlink_followed(tmp_path):
    """What --rrd may replace: its own earlier recording, also through the user's symlink
    (the file is replaced, the link stays a link)."""
    real, link = tmp_path / "real.rrd", tmp_path / "link.rrd"
    argv = ["simulate", "--duration", "1", "--quiet", "--out", str(tmp_path / "run")]
    assert main([*argv, "--rrd", str(real)]) == 0
    first = real.stat().st_ino
    link.symlink_to(real)
    assert main([*argv, "--rrd", str(link)]) == 0
    assert link.is_symlink() and real.is_file() and real.stat().st_ino != first
    assert real.read_bytes()[:4] == b"RRF2"
    assert not (tmp_path / "o").exists()


def test_atomic_target_refuses_a_device_as_the_python_api():
    import os
    import stat

    from ballbot.model.fileio import NotAFileError, atomic_target

    with pytest.raises(NotAFileError, match="is a device"), atomic_target(os.devnull):
        pass
    assert stat.S_ISCHR(Path(os.devnull).lstat().st_mode)


def _strict(text: str):
    def refuse(constant):
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize(
    "flags",
    [
        ["--amplitude", "0"],  # a ball at rest: its path has no finite radius
        ["--engine", "mujoco", "--controller", "pd", "--kp", "1", "--kd", "0"],  # it falls
    ],
)
def test_summary_json_is_strict_with_a_reason_for_every_null(tmp_path, flags):
    out = tmp_path / "run"
    main(["simulate", "--duration", "30", "--quiet", "--out", str(out), *flags])
    summary = _strict((out / "summary.json").read_text())
    for where, why in summary.get("nulls", {}).items():
        assert why in ("NaN", "Infinity", "-Infinity"), where
    if flags[0] == "--amplitude":
        assert summary["steady"]["radius_m"] is None
        assert summary["nulls"]["steady.radius_m"] == "Infinity"
    else:
        assert summary["status"] == "fell"


def test_a_parameter_file_that_is_not_utf8_exits_2(tmp_path, capsys):
    params = tmp_path / "latin1.toml"
    params.write_bytes('m_b = 51.66 # "Kütle"\n'.encode("latin-1"))
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--params", str(params), "--out", str(tmp_path / "run"), *FAST])
    assert info.value.code == 2 and "not a UTF-8 text file" in capsys.readouterr().err


def test_a_users_file_or_folder_in_out_is_never_replaced(tmp_path, capsys):
    """Only this tool's own previous outputs are replaced (the folder's manifest lists them):
    a user's folder named like an output, with a file inside, stays, and nothing is written."""
    out = tmp_path / "run"
    (out / "attitude.png").mkdir(parents=True)
    (out / "attitude.png" / "keep.txt").write_text("mine")
    with pytest.raises(SystemExit) as info:
        main(["simulate", *FAST, "--quiet", "--out", str(out)])
    assert info.value.code == 2 and "did not write" in capsys.readouterr().err
    assert (out / "attitude.png" / "keep.txt").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir()) == ["attitude.png"]
    # the tool's own outputs are replaced on the next run into the same folder
    other = tmp_path / "again"
    assert main(["simulate", *FAST, "--quiet", "--out", str(other)]) == 0
    first = (other / "summary.json").stat().st_mtime_ns
    assert main(["simulate", *FAST, "--quiet", "--out", str(other)]) == 0
    assert (other / "summary.json").stat().st_mtime_ns >= first
    assert not list(tmp_path.glob(".*partial*"))


def test_a_staging_folder_left_by_a_killed_run_is_cleaned_up_and_a_users_is_not(tmp_path):
    """A stage of a killed run is removed only with the proof it carries (the marker written at
    its creation, naming it, and its process gone); folders that merely look like stages, a dead
    pid in their names, are the user's and kept, with their files."""
    import json
    import secrets

    from ballbot.validation.staging import STAGE_MARKER

    out = tmp_path / "run"
    dead = tmp_path / ".ballbot-partial-999999999-abcd1234"  # no such process
    dead.mkdir()
    (dead / "summary.json").write_text("{}")
    marker = {"stage": dead.name, "pid": 999999999, "token": secrets.token_hex(16)}
    (dead / STAGE_MARKER).write_text(json.dumps(marker))
    users = [tmp_path / ".notes.partial-999999-keep", tmp_path / ".ballbot-partial-999998-mine"]
    for folder in users:
        folder.mkdir()
        (folder / "notes.txt").write_text("mine")
    other = tmp_path / ".ballbot-partial-999997-copied"  # a marker naming another folder
    other.mkdir()
    (other / STAGE_MARKER).write_text(json.dumps({**marker, "stage": dead.name}))
    assert main(["simulate", *FAST, "--quiet", "--out", str(out)]) == 0
    assert not dead.exists()
    assert all((f / "notes.txt").read_text() == "mine" for f in users) and other.is_dir()
    assert not (out / STAGE_MARKER).exists()


@pytest.mark.parametrize(
    "args",
    [["--help"], ["simulate", "--help"], ["simulate", "--duration", "1"], ["linearize"]],
)
@pytest.mark.parametrize("entry", ["ballbot.cli.app", "ballbot.cli.entry"])
def test_a_closed_output_pipe_ends_quietly(tmp_path, args, entry):
    """``ballbot … | head -0``: the reader is gone before the first line; no traceback, and the
    status a SIGPIPE death would give (141). The run's files are still written."""
    import subprocess
    import sys

    if "simulate" in args and "--help" not in args:
        args = [*args, "--out", str(tmp_path / "run")]
    r, w = os.pipe()
    os.close(r)  # no reader: the first write fails with EPIPE
    child = subprocess.run(
        [sys.executable, "-c", f"import sys; from {entry} import main; sys.exit(main())", *args],
        stdout=w,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
    )
    os.close(w)
    # a command's output is flushed inside it, so a closed pipe is caught there (the
    # interpreter's own flush at exit said "Exception ignored" and gave status 120); --help's
    # text is dropped quietly, status 0
    assert child.returncode == (0 if "--help" in args else 141), child.stderr
    assert "Traceback" not in child.stderr and "Exception ignored" not in child.stderr
    if "--out" in args:
        assert (tmp_path / "run" / "summary.json").exists()


def test_a_mujoco_warning_leaves_no_log_file_and_names_the_loop_time(tmp_path, monkeypatch, capsys):
    """MuJoCo appends warnings to MUJOCO_LOG.TXT in the current directory by default; the
    command line keeps them to its record. The reason gives the loop's time: MuJoCo resets the
    data on a bad qvel, so data.time (0.002 s here) would say the run failed at its start."""
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "run"
    argv = ["simulate", "--engine", "mujoco", "--kp", "1e6", "--duration", "2", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 2
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "non_finite"
    t = float(summary["reason"].rsplit("t = ", 1)[1].split()[0])
    assert 0.2 < t <= 2.0 and math.isclose(t, summary["t_end_s"], abs_tol=0.02), summary["reason"]


def test_a_killed_runs_temporary_file_is_removed_by_the_next_run(tmp_path):
    """A hard kill (SIGKILL, the watchdog's exit) leaves the temporary in its staging folder
    beside the target; the next write removes the stages whose marker proves them this tool's
    and whose process is gone. A running process's stage, a user's file named like an old-style
    temporary (`.run.rrd.999999999.abcd.tmp`, dead pid and all: removed before) and a user's
    folder named like a stage are kept."""
    import json

    from ballbot.model.fileio import STAGE_MARKER, atomic_target, make_stage

    target = tmp_path / "run.rrd"
    dead = make_stage(tmp_path)
    (dead / "run.rrd").write_text("partial")
    marker = json.loads((dead / STAGE_MARKER).read_text())
    (dead / STAGE_MARKER).write_text(json.dumps({**marker, "pid": 999999999}))  # no such pid
    running = make_stage(tmp_path)
    users = [tmp_path / ".run.rrd.999999999.abcd.tmp", tmp_path / ".ballbot-partial-999999-mine"]
    users[0].write_text("mine")
    users[1].mkdir()
    (users[1] / "notes.txt").write_text("mine")
    with atomic_target(target) as tmp:
        tmp.write_text("done")
    assert target.read_text() == "done" and not dead.exists() and running.exists()
    assert users[0].read_text() == "mine" and (users[1] / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["run.rrd", running.name, users[0].name, users[1].name]
    )


def test_a_users_folder_or_changed_file_in_place_of_an_output_is_kept(tmp_path, capsys):
    """The manifest lists this tool's files with their size and time: a folder the user put in
    place of summary.json, or a file of theirs in place of a plot, is refused, not deleted."""
    out = tmp_path / "run"
    argv = ["simulate", "--duration", "1", "--quiet", "--out", str(out)]
    assert main(argv) == 0
    (out / "summary.json").unlink()
    (out / "summary.json").mkdir()
    (out / "summary.json" / "notes.txt").write_text("precious")
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2 and (out / "summary.json" / "notes.txt").read_text() == "precious"
    shutil.rmtree(out / "summary.json")
    (out / "attitude.png").write_text("my own plot")
    with pytest.raises(SystemExit):
        main(argv)
    assert (out / "attitude.png").read_text() == "my own plot"
    (out / "attitude.png").unlink()
    assert main(argv) == 0  # its own unchanged outputs it replaces


@pytest.mark.parametrize(
    "kind", ["a user's file", "a symlink to a user's file", "a device", "a fifo", "a folder"]
)
def test_a_sweep_leaves_what_is_not_its_own_alone(tmp_path, kind):
    out = tmp_path / "sweep"
    out.mkdir()
    notes = tmp_path / "notes.txt"
    notes.write_text("mine")
    target = out / "results.jsonl"
    if kind == "a user's file":
        target.write_text("mine")
    elif kind == "a symlink to a user's file":
        target.symlink_to(notes)
    elif kind == "a device":
        target.symlink_to(os.devnull)
    elif kind == "a fifo":
        os.mkfifo(target)
    else:
        target.mkdir()
    argv = ["sweep", "--grid", "quick", "--engine", "standalone", "--variant", "ball_yaw"]
    with pytest.raises(SystemExit) as info:
        main([*argv, "--quiet", "--jobs", "1", "--out", str(out)])
    assert info.value.code == 2
    assert notes.read_text() == "mine"
    if kind == "a user's file":
        assert target.read_text() == "mine"


def test_an_out_that_is_a_mount_point_or_has_a_long_name_works(tmp_path):
    """The staging folder lies inside an existing --out (the renames stay on its filesystem)
    and has a short name of its own (a 240-character --out still fits)."""
    long = tmp_path / ("x" * 240)
    argv = ["simulate", "--duration", "1", "--quiet"]
    assert main([*argv, "--out", str(long)]) == 0 and (long / "summary.json").exists()
    assert main([*argv, "--out", str(long)]) == 0  # and again, inside it
    assert not [p for p in long.iterdir() if p.name.startswith(".ballbot-partial-")]


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("x = " + "[" * 1000 + "]" * 1000, "nested too deeply"),
        ("I_b = [" + ", ".join(["1.0"] * 100_000) + "]", "three principal moments"),
    ],
)
def test_pathological_parameter_files_give_a_short_clear_error(tmp_path, capsys, body, message):
    path = tmp_path / "p.toml"
    path.write_text(body)
    with pytest.raises(SystemExit) as info:
        main(["mjcf", "--params", str(path), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert info.value.code == 2 and message in err and len(err) < 2000


def test_a_fifo_or_device_as_an_input_is_refused_at_once(tmp_path, capsys):
    fifo = tmp_path / "ff"
    os.mkfifo(fifo)
    for argv in (
        ["simulate", "--params", str(fifo), "--out", str(tmp_path / "o")],
        ["simulate", "--params", "/dev/zero", "--out", str(tmp_path / "o")],
        ["rrd", "--out", str(tmp_path / "o.rrd"), str(fifo)],
    ):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2 and "not a regular file" in capsys.readouterr().err


def test_an_output_folder_of_this_tools_is_replaced_and_a_changed_one_is_not(tmp_path):
    """A report's ``figures/`` is recorded in the manifest with every file in it, so the next
    run replaces it (``make report`` twice); a file added to it, or one of its files changed,
    makes it the user's: refused before anything moves."""
    from ballbot.validation.staging import OutputConflict, StagedOutput, check_outputs

    out = tmp_path / "report"

    def write(text):
        with StagedOutput(out) as stage:
            (stage / "figures").mkdir()
            (stage / "figures" / "a.png").write_text(text)
            (stage / "metrics.json").write_text(text)

    write("first")
    write("second")  # its own folder, unchanged: replaced
    assert (out / "figures" / "a.png").read_text() == "second"
    assert sorted(p.name for p in out.iterdir()) == [
        ".ballbot-outputs.json",
        "figures",
        "metrics.json",
    ]
    (out / "figures" / "mine.txt").write_text("notes")
    with pytest.raises(OutputConflict, match="figures"):
        check_outputs(out, ["figures"])
    with pytest.raises(OutputConflict):
        write("third")
    assert (out / "figures" / "mine.txt").read_text() == "notes"
    assert (out / "figures" / "a.png").read_text() == "second"
    (out / "figures" / "mine.txt").unlink()
    (out / "figures" / "a.png").write_text("edited by hand")
    with pytest.raises(OutputConflict):
        write("fourth")
    assert (out / "figures" / "a.png").read_text() == "edited by hand"


def test_validate_refuses_at_once_an_out_that_another_command_is_writing(tmp_path, capsys):
    """Two reports into one --out do not mix: the second stops before any work (exit 2; no
    scenario ran, so its cache was never made)."""
    from ballbot.validation.staging import exclusive

    out = tmp_path / "report"
    with exclusive(out):
        with pytest.raises(SystemExit) as info:
            main(["validate", "--quick", "--quiet", "--out", str(out)])
    assert info.value.code == 2 and "being written by another" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == [".ballbot-lock"]


def test_a_users_file_that_looks_like_a_recording_is_not_replaced(tmp_path, capsys):
    """Ownership is proved by the manifest, not by content: a user's file that begins with a
    recording's magic bytes is refused by ``rrd --out`` and ``simulate --rrd`` (exit 2, the
    file as it was); the tool's own recording is replaced."""
    argv = ["simulate", "--duration", "1", "--quiet", "--out", str(tmp_path / "run")]
    assert main([*argv, "--rrd", str(tmp_path / "own.rrd")]) == 0
    mine = tmp_path / "mine.rrd"
    mine.write_bytes(b"RRF2 my own notes")
    for cmd in (["rrd", str(tmp_path / "run" / "trajectory.npz"), "--out", str(mine)],
                [*argv, "--rrd", str(mine)]):  # fmt: skip
        with pytest.raises(SystemExit) as info:
            main(cmd)
        assert info.value.code == 2 and "is not a Rerun recording this tool wrote" in (
            capsys.readouterr().err
        )
        assert mine.read_bytes() == b"RRF2 my own notes"
    own = tmp_path / "own.rrd"
    assert main(["rrd", str(tmp_path / "run" / "trajectory.npz"), "--out", str(own)]) == 0
    assert main(["rrd", str(tmp_path / "run" / "trajectory.npz"), "--out", str(own)]) == 0


def test_a_negative_number_in_exponent_form_is_a_value(tmp_path):
    """``--push -1e-3`` is the number, as ``--push=-1e-3`` is (argparse alone reads ``-1e-3``
    as an unknown option)."""
    out = tmp_path / "run"
    assert main(["simulate", "--duration", "1", "--push", "-1e-3", "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert "-0.001" in json.dumps(summary) or "-1e-03" in json.dumps(summary)


@pytest.mark.parametrize("jobs", ["0", "99999999999999999999"])
@pytest.mark.parametrize("command", [["sweep", "--grid", "quick"], ["bench", "--quick"]])
def test_jobs_out_of_bounds_is_a_usage_error(tmp_path, capsys, command, jobs):
    out = ["--out", str(tmp_path / "o")] if command[0] == "sweep" else []
    with pytest.raises(SystemExit) as info:
        main([*command, "--jobs", jobs, *out])
    assert info.value.code == 2 and "--jobs must be from 1 to" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_bad_mplbackend_is_one_line_and_status_2(tmp_path):
    """matplotlib refuses MPLBACKEND=bogus when it is imported: one line naming it, status 2,
    nothing written (it was a traceback from the first plot)."""
    import subprocess
    import sys

    out = tmp_path / "run"
    bad = subprocess.run(
        [sys.executable, "-c", "from ballbot.cli.entry import main; import sys; "
         "sys.exit(main())", "simulate", "--duration", "1", "--quiet", "--out", str(out)],
        env={**os.environ, "MPLBACKEND": "bogus"}, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().splitlines() == [
        "ballbot: error: MPLBACKEND='bogus' is not a matplotlib backend; unset it or set it to "
        "Agg (every plot of this tool is written to a file)"
    ]
    assert not out.exists()


_BAD_TRAJECTORIES = {
    "metadata a list": ("metadata_json", "[1, 2]"),
    "metadata a number": ("metadata_json", "5"),
    "metadata NaN": ("metadata_json", "NaN"),
    "engine a dict": ("metadata_json", '{"engine": {"a": 1}}'),
    "engine a list": ("metadata_json", '{"engine": [1]}'),
    "engine an int": ("metadata_json", '{"engine": 3}'),
    "parameters a list": ("metadata_json", '{"parameters": [1]}'),
    "a negative radius": ("metadata_json", '{"parameters": {"r": -1}}'),
    "geometry a dict": ("metadata_json", '{"geometry": {"a": 1}}'),
    "a shape without sizes": ("metadata_json", '{"geometry": [{"body": "ball"}]}'),
    "times a scalar": ("times", 0.0),
    "times 2-D": ("times", [[0.0, 0.1]]),
}


@pytest.mark.parametrize("case", sorted(_BAD_TRAJECTORIES))
def test_a_malformed_trajectory_file_is_a_message_not_a_traceback(tmp_path, capsys, case):
    """``ballbot rrd`` on a .npz whose metadata or arrays are not a trajectory's (as the second
    campaign of issue 23 found them): status 2, "not a ballbot trajectory" and what is wrong,
    no output written."""
    out = tmp_path / "run"
    assert main(["simulate", "--duration", "1", "--quiet", "--out", str(out)]) == 0
    with np.load(out / "trajectory.npz", allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    key, value = _BAD_TRAJECTORIES[case]
    arrays[key] = np.array(value)
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    with pytest.raises(SystemExit) as info:
        main(["rrd", str(bad), "--out", str(tmp_path / "x.rrd")])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "not a ballbot trajectory" in err and "Traceback" not in err
    assert not (tmp_path / "x.rrd").exists()


def test_every_flag_of_every_command_says_what_it_is():
    """``--help`` of each command explains every argument (help text present) and each
    command has a description or a help line of its own."""
    import argparse

    from ballbot.cli.app import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    silent = []
    for name, parser in sub.choices.items():
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            if not (action.help and action.help.strip()) or action.help == argparse.SUPPRESS:
                silent.append(f"{name} {'/'.join(action.option_strings) or action.dest}")
    assert silent == []


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_an_output_folder_gets_the_users_umask(tmp_path, umask):
    """Every command's new --out folder has the mode the user's umask gives a folder (simulate,
    mjcf, render and rrd made theirs 0700 through the staging folder, validate 0755)."""
    previous = os.umask(umask)
    try:
        out = tmp_path / "run"
        assert main(["simulate", "--duration", "1", "--quiet", "--out", str(out)]) == 0
        exported = tmp_path / "mjcf"
        assert main(["mjcf", "--out", str(exported)]) == 0
    finally:
        os.umask(previous)
    for folder in (out, exported):
        assert folder.stat().st_mode & 0o777 == 0o777 & ~umask


def test_a_run_without_steady_figures_says_where_it_ended(tmp_path, capsys):
    """The README's LQR push: no steady window, so the summary and the last line say where
    the robot ended (station kept: back near its start, upright) instead of only "steady
    metrics unavailable"."""
    out = tmp_path / "push"
    argv = ["simulate", "--controller", "lqr", "--reference", "upright", "--push", "100",
            "--torque-limit", "50", "--duration", "10", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    printed = capsys.readouterr().out
    end = json.loads((out / "summary.json").read_text())["end"]
    assert end["t_s"] == pytest.approx(10.0) and end["max_tilt_deg"] > 5.0
    assert end["tilt_deg"] < 0.1 and end["ball_travel_m"] < 0.01 and end["ball_speed_mps"] < 0.01
    assert f"at 10 s: tilt {end['tilt_deg']:.3g} deg" in printed


def _flags_by_name():
    """{option string: [(command, action), …]} over every subcommand of ``ballbot``."""
    import argparse

    from ballbot.cli.app import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    flags: dict[str, list] = {}
    for name, parser in sub.choices.items():
        for action in parser._actions:
            for option in action.option_strings:
                flags.setdefault(option, []).append((name, action))
    return flags


def test_a_flag_has_the_same_bounds_on_every_command():
    """A flag that several commands take is parsed by one type (commands.common.FLAG_TYPES):
    ``accuracy`` accepted ``--timestep 1e-9``, ``--timestep 1`` and ``--period 1e-300``, which
    ``simulate`` refuses."""
    differing = {
        flag: sorted(name for name, _ in uses)
        for flag, uses in _flags_by_name().items()
        if len({id(action.type) for _, action in uses}) > 1
    }
    assert differing == {}


@pytest.mark.parametrize(
    "flag, value",
    [("--timestep", "1e-9"), ("--timestep", "1"), ("--period", "1e-300"), ("--duration", "1e300"),
     ("--amplitude", "1e300"), ("--settle", "1e300"), ("--t-setup", "1e300"), ("--push", "1e300"),
     ("--push", "-1e4")],
)  # fmt: skip
def test_a_value_of_unbounded_effort_is_refused_by_every_command_that_takes_it(capsys, flag, value):
    """Each command with the flag refuses the value at parse time, naming the flag (the run
    would not end, or would end in a fall or a non-finite state after all the work)."""
    commands = [name for name, _ in _flags_by_name()[flag]]
    assert commands
    for command in commands:
        with pytest.raises(SystemExit) as info:
            main([command, flag, value, "--out", "unused"])
        err = capsys.readouterr().err
        assert info.value.code == 2 and f"argument {flag}: value must be" in err, (command, err)
    assert not Path("unused").exists()


def test_a_capped_record_says_so_and_one_without_a_second_sample_is_refused(tmp_path, capsys):
    """MuJoCo samples every whole number of steps: at --timestep 0.02 the 100 Hz asked are
    50 Hz, said in summary.json's record and on stderr (it recorded fewer samples without a
    word). A --duration shorter than one sample period would record t = 0 only: refused."""
    out = tmp_path / "coarse"
    argv = ["simulate", "--engine", "mujoco", "--timestep", "0.02", "--controller", "pd",
            "--duration", "1", "--quiet", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    record = json.loads((out / "summary.json").read_text())["record"]
    assert record["samples"] == 51 and record["sample_rate_hz"] == pytest.approx(50.0)
    assert record["sample_rate_asked_hz"] == 100.0 and not record["complete"]
    assert "50 Hz, not the 100 Hz asked" in capsys.readouterr().err
    full = tmp_path / "full"
    assert main(["simulate", "--duration", "1", "--quiet", "--out", str(full)]) == 0
    record = json.loads((full / "summary.json").read_text())["record"]
    assert record == {"samples": 101, "sample_rate_hz": pytest.approx(100.0),
                      "sample_rate_asked_hz": 100.0, "t_last_s": 1.0, "complete": True,
                      "notes": []}  # fmt: skip
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--duration", "0.001", "--out", str(tmp_path / "short")])
    assert info.value.code == 2 and "shorter than one sample period" in capsys.readouterr().err
    assert not (tmp_path / "short").exists()


def test_a_fall_through_the_floor_is_a_fall(tmp_path, capsys):
    """Past 90 degrees the body would sink through the floor (the model has no contact for it),
    so no fall tilt above 90 is taken, by the command or the Python API: --fall-tilt 180 let
    the body reach z = -0.56 m and said ok."""
    from ballbot.mjcf.plant import MuJoCoOptions
    from ballbot.model.simulation import SimulationOptions

    with pytest.raises(SystemExit) as info:
        main(["simulate", "--fall-tilt", "180", "--out", str(tmp_path / "x")])
    assert info.value.code == 2 and "--fall-tilt: value must be <= 90" in capsys.readouterr().err
    for options in (SimulationOptions, MuJoCoOptions):
        with pytest.raises(ValueError, match="through the floor"):
            options(fall_tilt_deg=120.0)
    out = tmp_path / "falls"
    argv = ["simulate", "--controller", "pd", "--kp", "0", "--kd", "0", "--initial-tilt", "30",
            "--fall-tilt", "90", "--duration", "10", "--quiet", "--out", str(out)]  # fmt: skip
    assert main(argv) == 2
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "fell" and summary["end"]["max_tilt_deg"] <= 90.5
    assert summary["record"]["notes"][0].startswith("ended early (fell)")


def _read_only(folder: Path) -> bool:
    """Make ``folder`` unwritable for this process: mode 0555, and for root (whom modes do not
    stop) the immutable attribute. False if neither holds here."""
    folder.chmod(0o555)
    if os.geteuid() == 0 and shutil.which("chattr"):
        subprocess.run(["chattr", "+i", str(folder)], capture_output=True)
    try:
        (folder / "probe").touch()
    except OSError:
        return True
    (folder / "probe").unlink()
    return False


def _writable_again(folder: Path) -> None:
    if os.geteuid() == 0 and shutil.which("chattr"):
        subprocess.run(["chattr", "-i", str(folder)], capture_output=True)
    folder.chmod(0o755)


@pytest.mark.parametrize(
    "argv, flag",
    [(["validate", "--quick", "--out", "{ro}"], "--out"),
     (["simulate", "--duration", "1", "--out", "{ro}/new/deeper"], "--out"),
     (["mjcf", "--out", "{ro}"], "--out"),
     (["sweep", "--grid", "quick", "--out", "{tmp}/fine", "--cache", "{ro}/cache"], "--cache"),
     (["simulate", "--duration", "1", "--out", "{tmp}/fine", "--rrd", "{ro}/run.rrd"], "--rrd"),
     (["bench", "--quick", "--json", "{ro}/bench.json"], "--json")],
)  # fmt: skip
def test_an_output_that_cannot_be_written_is_refused_before_the_work(
    tmp_path, capsys, monkeypatch, argv, flag
):
    """A read-only --out (or --cache, --rrd, --json) is refused at once with status 2, naming
    the user's path: validate ran the whole job first, and the others named their staging
    folder inside it."""
    ro = tmp_path / "ro"
    ro.mkdir()
    if not _read_only(ro):  # root without CAP_LINUX_IMMUTABLE: the folder's answer simulated
        real_access = os.access
        monkeypatch.setattr(os, "access", lambda p, m: Path(p) != ro and real_access(p, m))
    try:
        with pytest.raises(SystemExit) as info:
            main([a.format(ro=ro, tmp=tmp_path) for a in argv])
        err = capsys.readouterr().err
        assert info.value.code == 2, err
        assert err.startswith(f"ballbot: error: {flag} {ro}") and "cannot write into" in err
        assert ".ballbot-" not in err and not (tmp_path / "fine").exists()
        assert sorted(os.listdir(ro)) == []
    finally:
        _writable_again(ro)


@pytest.mark.parametrize("command", [["linearize"], ["bench", "--quick", "--grid", "sample"]])
def test_a_json_record_replaces_only_its_own_file(tmp_path, monkeypatch, capsys, command):
    """--json replaces a file only when the folder's manifest lists it as this tool's: a user's
    file that merely has a record's keys was replaced (the third campaign's flags-bench-001,
    flags-linearize-000, own-007)."""
    monkeypatch.chdir(tmp_path)
    keys = {"A": 1, "B": 2, "eigenvalues": 3, "coordinates": 4, "versions": 5, "machine": 6,
            "step_cost": 7}  # fmt: skip
    Path("mine.json").write_text(json.dumps(keys))
    with pytest.raises(SystemExit) as info:
        main([*command, "--json", "mine.json"])
    assert info.value.code == 2 and "not a" in capsys.readouterr().err
    assert json.loads(Path("mine.json").read_text()) == keys
    if command[0] == "linearize":  # its own record is replaced on the next run
        assert main([*command, "--json", "own.json"]) == 0
        assert main([*command, "--json", "own.json"]) == 0


@pytest.mark.parametrize("flag", ["--rrd", "--json"])
def test_a_process_stream_is_not_a_file_name(tmp_path, capsys, flag):
    """--rrd /dev/stdout replaced the file the shell had redirected stdout to (the rename of
    an all-or-nothing write does not write through); such a name is refused at once."""
    argv = (["simulate", "--duration", "1", "--out", str(tmp_path / "o"), "--rrd", "/dev/stdout"]
            if flag == "--rrd" else ["linearize", "--json", "/dev/stderr"])  # fmt: skip
    with pytest.raises(SystemExit) as info:
        main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2 and "is a process's open file (/proc/self/fd/" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["off", "0", "False"])
def test_rerun_turned_off_is_refused_where_a_recording_is_written(tmp_path, monkeypatch, capsys,
                                                                  value):  # fmt: skip
    """RERUN=off makes rerun-sdk drop every call with a warning: a --rrd, an rrd or a report's
    recording would silently be empty or missing."""
    monkeypatch.setenv("RERUN", value)
    recording = ["simulate", "--duration", "1", "--out", str(tmp_path / "o"), "--rrd",
                 str(tmp_path / "r.rrd")]  # fmt: skip
    for argv in (recording, ["validate", "--quick", "--out", str(tmp_path / "v")]):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2 and "turns Rerun's recording off" in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == []
    assert main(["simulate", "--duration", "1", "--quiet", "--out", str(tmp_path / "o")]) == 0


@pytest.mark.parametrize("damage", ["fifo", "/dev/zero", "deep nesting", "bad utf-8"])
def test_a_damaged_manifest_neither_hangs_nor_crashes(tmp_path, capsys, damage):
    """The manifest is read as a cache entry is: a fifo there hung mjcf, a link to /dev/zero was
    a MemoryError, deep nesting a RecursionError (the third campaign's manifest cases). A
    fifo or device is refused before the work; garbage reads as no manifest."""
    out = tmp_path / "out"
    out.mkdir()
    manifest = out / ".ballbot-outputs.json"
    if damage == "fifo":
        os.mkfifo(manifest)
    elif damage == "/dev/zero":
        manifest.symlink_to("/dev/zero")
    elif damage == "deep nesting":
        manifest.write_text("[" * 100_000 + "]" * 100_000)
    else:
        manifest.write_bytes(b"\xff\xfe{")
    code = None
    try:
        code = main(["mjcf", "--out", str(out)])
    except SystemExit as exc:
        code = exc.code
    if damage in ("fifo", "/dev/zero"):
        assert code == 2 and "not this tool's manifest" in capsys.readouterr().err
        assert sorted(os.listdir(out)) == [manifest.name]
    else:
        assert code == 0 and (out / "scene.xml").is_file()


@pytest.mark.parametrize("damage", ["fifo", "folder", "/dev/zero"])
def test_a_lock_that_is_not_a_file_is_refused_at_once(tmp_path, capsys, damage):
    """A fifo in place of the sweep's lock blocked its open for ever (the third campaign's one
    hang after the first fixes); a folder or a link to a device there is not ours either."""
    out = tmp_path / "out"
    out.mkdir()
    lock = out / ".ballbot-lock"
    if damage == "fifo":
        os.mkfifo(lock)
    elif damage == "folder":
        lock.mkdir()
    else:
        lock.symlink_to("/dev/zero")
    with pytest.raises(SystemExit) as info:
        main(["sweep", "--grid", "quick", "--engine", "standalone", "--variant", "ball_yaw",
              "--jobs", "1", "--quiet", "--out", str(out)])  # fmt: skip
    assert info.value.code == 2 and "is not this tool's lock" in capsys.readouterr().err
    assert sorted(os.listdir(out)) == [lock.name]


def test_help_imports_none_of_the_heavy_libraries():
    """``ballbot --help`` and every command's ``--help`` import no MuJoCo, scipy, matplotlib,
    Rerun or JAX (a fresh interpreter each): their start-up is the parsers' (numpy and the
    model's names), not the engines' (issue 26: 2–3 s of CPU before, ~0.35 s after, measured by
    hand; a timed test would not hold on a busy machine, this one cannot drift)."""
    from ballbot.cli.app import COMMANDS

    heavy = ("mujoco", "scipy", "matplotlib", "rerun", "jax")
    for command in ["", *(c.__name__.rsplit(".", 1)[-1] for c in COMMANDS)]:
        argv = [command, "--help"] if command else ["--help"]
        code = (
            "import sys\n"
            "from ballbot.cli.app import main\n"
            "try:\n"
            f"    main({argv!r})\n"
            "except SystemExit:\n"
            "    pass\n"
            f"print([m for m in {heavy!r} if m in sys.modules], file=sys.stderr)\n"
        )
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=120)  # fmt: skip
        assert done.returncode == 0, done.stderr
        assert done.stderr.strip().splitlines()[-1] == "[]", (command, done.stderr)
