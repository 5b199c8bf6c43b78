"""Generated bad input for the command line and the parameter files (hypothesis, seeded).

Each generated case runs the real command in this process and must end as a user expects:
exit 0 with a complete record, or exit 2 with ``ballbot: error: …`` (a run that fails writes its
partial record and says so) — never an exception, never a traceback. Around every case sit a
device, a fifo, a user's folder and a user's file; none may be touched. The cases are
derandomized (the same ones on every run) and the runs kept to a fraction of a second, so that
the whole module costs about 15 s (BALLBOT_FUZZ_EXAMPLES scales the campaign up).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import stat
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from ballbot.cli.app import main
from ballbot.model import BallbotParams, ParameterError, SpatialModel

#: cases per test in the default run; a longer campaign: BALLBOT_FUZZ_EXAMPLES=2000
EXAMPLES = int(os.environ.get("BALLBOT_FUZZ_EXAMPLES", "100"))

FUZZ = settings(
    derandomize=True,  # seeded: the same cases every run
    database=None,
    deadline=None,
    max_examples=EXAMPLES,
    suppress_health_check=[HealthCheck.too_slow],
)

#: numbers a user may type: sound ones (half of the cases, so that runs start and go deep),
#: and absurd ones
SOUND = st.one_of(
    st.floats(min_value=1e-3, max_value=1e3).map(lambda v: f"{v:.4g}"),
    st.sampled_from(["0", "1", "2", "5", "10", "100", "1e-4", "1e4", "0.5"]),
)
ABSURD = st.one_of(
    st.sampled_from(["0", "-0", "1", "-1", "1e-300", "1e300", "1e308", "-1e308", "nan", "inf"]),
    st.sampled_from(["-inf", "1e-12", "0.001", "1e12", "10" * 160, "0x10", "1_0", "", " ", "--"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
    st.text(max_size=8),
)
NUMBERS = st.one_of(SOUND, ABSURD)

#: simulate's flags that take a value (the run's length is set by the harness below)
VALUE_FLAGS = [
    "--amplitude", "--period", "--t-setup", "--heading", "--kp", "--kd", "--kp-yaw", "--kd-yaw",
    "--damping", "--settle", "--rtol", "--atol", "--max-step", "--reset-interval",
    "--sample-rate", "--fall-tilt", "--timestep", "--torque-limit", "--initial-tilt", "--push",
]  # fmt: skip
CHOICE_FLAGS = {
    "--engine": ["standalone", "mujoco", "bullet", ""],
    "--variant": ["unconstrained", "damped", "ball_yaw", "imd", "rigid"],
    "--controller": ["pd", "id25", "id3d", "lqr", "mpc"],
    "--reference": ["circle", "line", "upright", "square"],
    "--tilt-rate": ["world", "swing", "body"],
    "--integrator": ["Euler", "RK4", "implicitfast", "euler"],
    "--form": ["tree", "freebody", "forest"],
    "--imd": ["pair", "damper", "frictionloss", "none"],
}
SWITCHES = ["--feedforward", "--quiet", "--spawn"]


@st.composite
def simulate_flags(draw) -> list[str]:
    argv: list[str] = []
    for _ in range(draw(st.integers(0, 4))):
        kind = draw(st.integers(0, 2))
        if kind == 0:
            flag, value = draw(st.sampled_from(VALUE_FLAGS)), draw(NUMBERS)
            argv += [f"{flag}={value}"] if draw(st.booleans()) else [flag, value]
        elif kind == 1:
            flag = draw(st.sampled_from(sorted(CHOICE_FLAGS)))
            argv += [flag, draw(st.sampled_from(CHOICE_FLAGS[flag]))]
        else:
            argv.append(draw(st.sampled_from([*SWITCHES[:2], "--bogus", "-x", "--kp"])))
    return argv


class Surroundings:
    """What a run must leave alone: a fifo, a user's folder holding a file named like an output,
    a user's file, a dangling symlink (and /dev/null, a device, as an output target)."""

    def __init__(self, root: Path):
        self.root = root
        self.fifo = root / "fifo"
        os.mkfifo(self.fifo)
        self.folder = root / "mine"
        (self.folder / "attitude.png").mkdir(parents=True)
        (self.folder / "attitude.png" / "keep.txt").write_text("user data")
        self.file = root / "notes.txt"
        self.file.write_text("user notes")
        self.dangling = root / "dangling"
        self.dangling.symlink_to(root / "nowhere" / "x")
        self.targets = [
            "/dev/null", str(self.fifo), str(self.folder), str(self.file), str(self.dangling),
            str(self.file / "sub"), str(root / "out"), "",
        ]  # fmt: skip

    def check(self) -> None:
        assert stat.S_ISCHR(os.stat("/dev/null").st_mode), "/dev/null was replaced"
        assert stat.S_ISFIFO(os.stat(self.fifo).st_mode), "the fifo was replaced"
        assert (self.folder / "attitude.png" / "keep.txt").read_text() == "user data"
        assert self.file.read_text() == "user notes"
        assert self.dangling.is_symlink() and not (self.root / "nowhere").exists()


def run_cli(argv: list[str]) -> tuple[int, str]:
    """``ballbot ARGV`` in this process: (exit status, stderr)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = main(argv)
        except SystemExit as exc:  # argparse and parser.exit
            status = exc.code if isinstance(exc.code, int) else 2
    return status, err.getvalue()


def assert_clean_outcome(status: int, err: str, out: Path | None) -> None:
    last = err.strip().splitlines()[-1] if err.strip() else "ok"
    event(f"exit {status}: {re.sub(r'/tmp/[^/ ]+', '<tmp>', last)[:70]}")
    assert "Traceback" not in err, err
    assert status in (0, 2), (status, err)
    if status == 2:
        assert "error:" in err, err
    if out is not None and status == 0:
        summary = (out / "summary.json").read_text()
        json.loads(summary, parse_constant=_refuse)  # strict JSON: no NaN/Infinity


def _refuse(token: str):
    raise AssertionError(f"summary.json holds {token}")


@pytest.mark.slow
@FUZZ
@given(
    flags=simulate_flags(),
    out_pick=st.one_of(st.just(6), st.integers(0, 7)),  # the sound --out half of the time
    rrd_pick=st.one_of(st.just(-1), st.integers(-1, 8)),
)
def test_generated_simulate_flags_end_cleanly(flags, out_pick, rrd_pick):
    with tempfile.TemporaryDirectory() as tmp:
        where = Surroundings(Path(tmp))
        where.targets.append(str(where.root / "run.rrd"))
        out = where.targets[out_pick]
        argv = ["simulate", *flags, "--duration", "0.2", "--sample-rate", "50", "--out", out]
        if rrd_pick >= 0:
            argv += ["--rrd", where.targets[rrd_pick]]
        status, err = run_cli([*argv, "--quiet"])
        produced = Path(out) if out == str(where.root / "out") else None
        assert_clean_outcome(status, err, produced)
        where.check()


#: parameter file bodies: TOML from generated tables, and raw bytes
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(lambda v: "nan" if math.isnan(v) else repr(v)),
    st.integers(min_value=-(10**400), max_value=10**400).map(str),
    st.sampled_from(["1e-300", "1e300", "0", "-1", "true", '"heavy"', "[1, 2]", "[0.1, 0.1, 0.1]",
                     "[1e300, 1, 1]", "{ a = 1 }", "[]", "2026-12-16"]),
)  # fmt: skip
KNOWN = st.sampled_from(["m_b", "m_r", "l", "r", "g", "I_b", "I_r", "D_v"])
KEYS = st.one_of(KNOWN, KNOWN, KNOWN, st.sampled_from(["zz", "M_B", '"m b"']))
PLAUSIBLE = st.one_of(
    st.floats(min_value=1e-5, max_value=1e5).map(repr),
    st.lists(st.floats(min_value=1e-5, max_value=1e5), min_size=3, max_size=3).map(
        lambda v: "[" + ", ".join(map(repr, v)) + "]"
    ),
)


@st.composite
def parameter_files(draw) -> bytes:
    if draw(st.integers(0, 5)) == 0:
        return draw(st.binary(max_size=64))
    values = st.one_of(PLAUSIBLE, VALUES)  # half in the plausible range: models get built
    lines = [f"{draw(KEYS)} = {draw(values)}" for _ in range(draw(st.integers(0, 4)))]
    if draw(st.integers(0, 5)) == 0:
        lines.append(draw(st.sampled_from(["[params]", "m_b =", "= 3", "m_b = 1 = 2"])))
    return "\n".join(lines).encode()


@FUZZ
@given(body=parameter_files())
def test_generated_parameter_files_load_or_name_the_problem(body):
    """The library: a file loads, or ParameterError says why; what loads builds a model."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "robot.toml"
        path.write_bytes(body)
        try:
            params = BallbotParams.from_toml(path)
        except ParameterError as exc:
            assert str(exc)
            return
        SpatialModel(params, "ball_yaw").consistent_state()


@settings(FUZZ, max_examples=max(1, EXAMPLES // 2))
@given(body=parameter_files(), engine=st.sampled_from(["standalone", "mujoco"]))
def test_generated_parameter_files_end_cleanly_on_both_engines(body, engine):
    """The command line on both engines (and the MJCF export): exit 0 or 2, no traceback."""
    with tempfile.TemporaryDirectory() as tmp:
        where = Surroundings(Path(tmp))
        path = where.root / "robot.toml"
        path.write_bytes(body)
        out = where.root / "out"
        argv = ["simulate", "--engine", engine, "--params", str(path), "--duration", "0.2"]
        status, err = run_cli([*argv, "--sample-rate", "50", "--out", str(out), "--quiet"])
        assert_clean_outcome(status, err, out)
        status, err = run_cli(["mjcf", "--params", str(path), "--out", str(where.root / "xml")])
        assert_clean_outcome(status, err, None)
        where.check()
