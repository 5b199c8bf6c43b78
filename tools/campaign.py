"""A robustness campaign for the ``ballbot`` command line: generated cases, run as a new (and a
hostile) user would run them, each classified.

Every case runs the real ``ballbot`` command in a subprocess of its own session
(``start_new_session``), in a temporary working folder of its own seeded with a user's files (a
plain file, a folder named like a workbench staging folder ``.ballbot-partial-123-x/``, a
``.notes.partial-999999-keep/`` folder, a file that begins with the Rerun magic ``RRF2``, a fifo,
a character device, a dangling symlink), with HOME, the XDG folders and TMPDIR inside the
campaign's temporary area, never the repository's ``out/`` or the user's files. The cases are
generated from ``--seed`` (deterministic): random flag values of every subcommand (boundary and
hostile numbers, unknown choices, missing and empty values), hostile output targets (devices, a
fifo, read-only folders, dangling symlinks, files where folders go, long names, a full disk),
corrupted parameter files, trajectory files and cache entries, damaged manifests and locks, a
damaged environment, SIGKILL at random points followed by a rerun into the same ``--out``,
Ctrl-C/SIGTERM/SIGHUP, two commands on one folder at once, and reruns over the tool's own
outputs (with and without a user's edit in between).

Each case is classified into these categories (each must be 0):

* ``tracebacks``: a Python traceback, a fatal error or a panic in stderr/stdout, an exit status
  outside the documented set {0, 1, 2, 130, 141} (README: usage errors and failed runs 2, a
  failed validation check 1, Ctrl-C/SIGTERM 130, a closed stdout 141), or death by a signal the
  case did not send;
* ``hangs``: the case's timeout reached, or a command that did not stop within
  ``STOP_GRACE_S`` of the Ctrl-C/SIGTERM/SIGHUP the case sent;
* ``orphans``: processes of the case's session (or carrying its environment token) still alive
  ``ORPHAN_GRACE_S`` after the command ended (polled: the wait ends as soon as none is left);
* ``lost_files``: a user's file or folder changed or vanished, or anything the command was not
  asked to write (``--out``, ``--rrd``, ``--json``, ``--cache``) changed or vanished;
* ``nonstrict_json``: a ``.json``/``.jsonl`` file the command wrote that does not parse as
  strict JSON (NaN and Infinity refused);
* ``unclear_messages``: a Python warning (``RuntimeWarning: …``), a bare logging record
  (``WARNING:root:…``) or a library's raw log line leaking to stderr, or exit status 2 without
  a ``ballbot: error: …`` line;
* ``stray_files``: a new file outside the targets (``MUJOCO_LOG.TXT``, a staging folder left
  behind by a command that was not killed);
* ``failed_reruns``: the rerun after a kill, or a second command that should succeed, did not
  exit 0 with complete outputs;
* ``incomplete_outputs``: exit 0 without every output the command promises, or a new output
  folder left half-written (outputs are all-or-nothing);
* ``setup_failures``: a fixture (a real small run whose outputs other cases corrupt) failed.

Usage::

    .venv/bin/python tools/campaign.py                   # 540 cases, --jobs 2: ~20 min
    .venv/bin/python tools/campaign.py --sample 20       # a fast deterministic sample
    .venv/bin/python tools/campaign.py --only rrd --json rrd.json
    .venv/bin/python tools/campaign.py --list            # the generated cases, not run
    .venv/bin/python tools/campaign.py --case params-012 --keep   # one case again, kept

(measured: 540 cases in 1226 s on 2 cores shared with other work; the validate fixture alone,
``validate --quick``, takes 1.5-4 min). ``--json OUT`` writes the tally, every failing case
(command line, environment, setup, exit status, reasons, stderr tail) and a line per case, as
strict JSON. The exit status is 0 when every category is 0, else 1. Run as root, the campaign
makes read-only folders and a full disk real in a mount namespace of its own per case
(``unshare``; without it, read-only means chmod 555); every case runs under a 6 GiB
address-space limit (``prlimit``), so that a hostile input cannot take the machine's memory.
"""

from __future__ import annotations

import argparse
import base64
import concurrent.futures
import contextlib
import dataclasses
import hashlib
import json
import math
import os
import random
import re
import shlex
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import ClassVar

REPO = Path(__file__).resolve().parents[1]
DEFAULT_BALLBOT = REPO / ".venv" / "bin" / "ballbot"

#: the exit statuses the README and --help document
DOCUMENTED_STATUSES = (0, 1, 2, 130, 141)

CATEGORIES = (
    "tracebacks",
    "hangs",
    "orphans",
    "lost_files",
    "nonstrict_json",
    "unclear_messages",
    "stray_files",
    "failed_reruns",
    "incomplete_outputs",
    "setup_failures",
)

#: how long survivors of a case's session may take to go once the command has ended
ORPHAN_GRACE_S = 5.0
#: how long a command may take to stop after the Ctrl-C/SIGTERM/SIGHUP a case sent (README: a
#: second; a watchdog ends a stuck process after 5 s)
STOP_GRACE_S = 10.0
#: the environment variable that marks every process of a case (found in /proc/PID/environ)
TOKEN_VAR = "BALLBOT_CAMPAIGN_CASE"
#: address-space limit of every case (a hostile input must not take the machine's memory)
MEMORY_LIMIT = 6 << 30

SUBCOMMANDS = (
    "simulate", "mjcf", "render", "accuracy", "validate", "sweep", "bench", "linearize", "view",
    "rrd",
)  # fmt: skip

# -- the cases ------------------------------------------------------------------------------------


@dataclasses.dataclass
class Case:
    """One generated case: ``ballbot ARGV`` run in a fresh folder after ``setup``.

    Paths in ``argv``, ``setup`` and ``outputs`` are relative to the case's folder (its working
    directory). ``setup`` actions run before the ``pre`` commands (whose outputs are then the
    tool's own), ``post`` actions after them (a user's edit of a tool's file makes it theirs)."""

    id: str
    family: str
    command: str
    argv: list
    note: str = ""
    setup: list = dataclasses.field(default_factory=list)
    pre: list = dataclasses.field(default_factory=list)
    post: list = dataclasses.field(default_factory=list)
    env: dict = dataclasses.field(default_factory=dict)
    timeout: float = 60.0
    cost: float = 3.0
    signal: dict | None = None
    rerun: bool = False
    twin: dict | None = None
    outputs: list = dataclasses.field(default_factory=list)
    atomic: bool = False
    stdout: str = "file"  # or "closed" (as `| head` that has gone)
    stderr: str = "file"  # or "closed"
    stdin: str = "null"  # or "closed"
    needs: list = dataclasses.field(default_factory=list)
    memory_limit: bool = True

    def command_line(self) -> str:
        env = " ".join(
            f"{k}={shlex.quote(v)}" if v is not None else f"-u {k}" for k, v in self.env.items()
        )
        prefix = f"env {env} " if env else ""
        redirect = (" 2>&-" if self.stderr == "closed" else "") + (
            " <&-" if self.stdin == "closed" else ""
        ) + (" | true" if self.stdout == "closed" else "")  # true: a reader already gone
        return f"{prefix}ballbot {shlex.join(str(a) for a in self.argv)}{redirect}"


# -- value pools ----------------------------------------------------------------------------------

#: numbers a hostile user types where a number goes (boundaries, non-finite, exponent forms,
#: ints, text, unicode digits and minus, whitespace, empty)
HOSTILE_NUMBERS = [
    "0", "-0", "0.0", "1e-300", "5e-324", "1e308", "-1e308", "1e309", "nan", "NaN", "-nan", "inf",
    "-inf", "Infinity", "-1e3", "-1E+3", "1e3", "3", "-1", "0x10", "1_000", "1e", "", " ", "abc",
    "1" * 400, "1.5.2", "\u0663", "+5", " 5 ", "--", "-", "1e-7", "\u22121", "5\n",
]  # fmt: skip

HOSTILE_INTS = ["0", "-1", "1.5", "1e3", "abc", "", " ", "99999999999999999999", "0x2", "2.0", "-0"]

#: output folder targets: kind -> (path, setup actions)
FOLDER_TARGETS = {
    "new": ("out", []),
    "nested": ("deep/er/out", []),
    "empty-dir": ("mine", [["userdir", "mine"]]),
    "user-dir": ("mine", [["userdir", "mine"], ["userfile", "mine/notes.txt", "my notes"]]),
    "dot": (".", []),
    "devnull": ("/dev/null", []),
    "chardev": ("nulldev", []),
    "fifo": ("fifo", []),
    "file": ("notes.txt", []),
    "under-file": ("notes.txt/sub", []),
    "dangling": ("dangling", []),
    "link-dir": ("linkdir", [["userdir", "realdir"], ["symlink", "linkdir", "realdir"]]),
    "link-loop": ("loop", [["symlink", "loop", "loop"]]),
    "readonly-parent": ("ro/out", [["readonly", "ro"]]),
    "readonly": ("ro", [["readonly", "ro"]]),
    "diskfull": ("full/out", [["diskfull", "full", 48]]),
    "name-255": ("x" * 255, []),
    "name-256": ("x" * 256, []),
    "path-4200": ("/".join(["d" * 200] * 21), []),
    "empty": ("", []),
    "space": (" ", []),
    "dash": ("-", []),
    "newline": ("out\nx", []),
    "unicode": ("\u00e7\u0131kt\u0131-\u00fc", []),
    "badbytes": (os.fsdecode(b"out-\xff\xfe"), []),
    "stage-like": (".ballbot-partial-123-x", []),
    "notes-stage": (".notes.partial-999999-keep", []),
    "tilde": ("~/out", []),
    "under-device": ("/dev/null/out", []),
    "proc": ("/proc/self/campaign-out", []),
    "trailing-slash": ("out/", []),
    # a user's symlinks named like outputs, inside the folder: never written through
    "link-inside": ("mine", [["userdir", "mine"]] + [
        ["symlink", f"mine/{n}", "../notes.txt"]
        for n in ("summary.json", "results.jsonl", "accuracy.json", "ballbot.xml", "scene.png")
    ]),
}
#: targets after which a command stops before any work (for the expensive commands)
REFUSED_FOLDERS = (
    "devnull", "chardev", "fifo", "file", "under-file", "dangling", "link-loop", "name-256",
    "path-4200", "empty", "space", "under-device",
)  # fmt: skip

#: output file targets: kind -> (path with {ext}, setup actions)
FILE_TARGETS = {
    "new": ("x{ext}", []),
    "nested": ("deep/er/x{ext}", []),
    "user-file": ("notes.txt", []),
    "user-rrd": ("mine.rrd", []),
    "user-empty": ("empty{ext}", [["toolfile", "empty{ext}", ""]]),
    "devnull": ("/dev/null", []),
    "dev-full": ("/dev/full", []),
    "chardev": ("nulldev", []),
    "fifo": ("fifo", []),
    "dir": ("mydir", [["userdir", "mydir"]]),
    "dangling": ("dangling", []),
    "link-user": ("link{ext}", [["symlink", "link{ext}", "notes.txt"]]),
    "link-devnull": ("link{ext}", [["symlink", "link{ext}", "/dev/null"]]),
    "under-file": ("notes.txt/x{ext}", []),
    "readonly-parent": ("ro/x{ext}", [["readonly", "ro"]]),
    "diskfull": ("full/x{ext}", [["diskfull", "full", 16]]),
    "name-256": ("x" * 252 + "{ext}", []),
    "empty": ("", []),
    "space": (" ", []),
    "dash": ("-", []),
    "trailing-slash": ("newdir/", []),
    "dot": (".", []),
    "badbytes": (os.fsdecode(b"x-\xff{ext}"), []),
    "stdout": ("/dev/stdout", []),
    "stderr": ("/dev/stderr", []),
    "fd-1": ("/proc/self/fd/1", []),
}
REFUSED_FILES = (
    "user-file", "user-rrd", "devnull", "dev-full", "chardev", "fifo", "dir", "dangling",
    "link-user", "link-devnull", "under-file", "name-256", "empty", "space", "dot",
)  # fmt: skip

#: the user's own files in every case folder (all must survive every case)
STANDARD_SEEDS = [
    ["userfile", "notes.txt", "my notes: do not lose\n"],
    ["userdir", ".ballbot-partial-123-x"],
    ["userfile", ".ballbot-partial-123-x/keep.txt", "looks like a stage, is mine"],
    # a marker that names another folder: not a proof that this one is the tool's
    [
        "userfile",
        ".ballbot-partial-123-x/.ballbot-stage.json",
        '{"stage": ".ballbot-partial-999-y", "pid": 123, "token": "0123456789abcdef0123456789abcdef"}',
    ],
    ["userdir", ".notes.partial-999999-keep"],
    ["userfile", ".notes.partial-999999-keep/keep.txt", "mine too"],
    ["userbytes", "mine.rrd", base64.b64encode(b"RRF2" + bytes(range(256)) * 4).decode()],
    ["fifo", "fifo"],
    ["chardev", "nulldev"],
    ["symlink", "dangling", "nowhere/x"],
]

#: every command's promised outputs in its --out (simulate: the run; render: per view)
SIMULATE_OUTPUTS = (
    "trajectory.npz", "summary.json", "attitude.png", "attitude_error.png", "ball_path.png",
    "yaw_rate.png",
)  # fmt: skip
VALIDATE_OUTPUTS = ("report.html", "report.md", "metrics.json", "figures", "fig4_3.rrd")
SWEEP_OUTPUTS = ("results.jsonl", "summary.json")
ACCURACY_OUTPUTS = ("accuracy.json", "accuracy.md")
RENDER_VIEWS = (
    "scene", "scene_imd", "scene_freebody", "scene_freebody_imd", "scene_mjx", "scene_imd_mjx",
    "collision", "fallen",
)  # fmt: skip

#: the cheapest form of each command (README, --help)
CHEAP = {
    "simulate": ["simulate", "--duration", "0.5"],
    "mjcf": ["mjcf"],
    "render": ["render", "--width", "16", "--height", "16", "scene"],
    "accuracy": [
        "accuracy", "--variant", "ball_yaw", "--integrator", "Euler", "--timestep", "0.01",
        "--duration", "21", "--period", "1", "--jobs", "1", "--quiet",
    ],
    "validate": ["validate", "--quick", "--jobs", "1", "--quiet"],
    "sweep": [
        "sweep", "--grid", "quick", "--engine", "standalone", "--variant", "ball_yaw", "--jobs",
        "1", "--quiet",
    ],
    "bench": ["bench", "--quick", "--grid", "sample", "--jobs", "1"],
    "linearize": ["linearize"],
    "view": ["view"],
    "rrd": ["rrd"],
}  # fmt: skip
COST = {
    "simulate": 4, "mjcf": 3, "render": 9, "accuracy": 5, "validate": 200, "sweep": 4,
    "bench": 35, "linearize": 3, "view": 3, "rrd": 4,
}  # fmt: skip

SIM_NUMBERS = {
    "--amplitude": ["10", "5", "0", "89", "89.0001", "45", "12.33"],
    "--period": ["5", "1e-3", "0.5", "1e6", "60", "5.56"],
    "--t-setup": ["10", "0", "1e6", "0.1"],
    "--heading": ["0", "90", "-45", "1e308", "720"],
    "--duration": ["0.001", "0.01", "0.2", "1"],
    "--kp": ["1000", "0", "-1000", "1e12", "1e-300", "5"],
    "--kd": ["200", "0", "-5", "1e9"],
    "--kp-yaw": ["100", "0", "-1"],
    "--kd-yaw": ["50", "0", "1e6"],
    "--torque-limit": ["50", "0", "-1", "1e-300", "1e300"],
    "--initial-tilt": ["5", "0", "-5", "59", "61", "89", "-89"],
    "--push": ["100", "-100", "0", "1000", "-1e3", "1e3", "1000.0001"],
    "--damping": ["0.5", "0", "3.68", "1e6", "1e-7"],
    "--settle": ["10", "0", "1e6"],
    "--rtol": ["1e-5", "1", "10", "1e-300"],
    "--atol": ["1e-8", "1", "1e-300"],
    "--max-step": ["0.1", "1e-6", "1e3", "1e-7"],
    "--reset-interval": ["1", "0", "1e-3", "1e6", "5e-4"],
    "--sample-rate": ["100", "1", "1e-3", "0.5", "1e5", "3"],
    "--fall-tilt": ["60", "0.001", "180", "181", "1"],
    "--timestep": ["0.001", "0.002", "0.01", "0.1", "1e-4"],
}
SIM_CHOICES = {
    "--engine": ["standalone", "mujoco", "mujoco", "Mujoco", "", "bullet"],
    "--variant": ["unconstrained", "damped", "ball_yaw", "imd", "rigid", ""],
    "--controller": ["pd", "id25", "id3d", "lqr", "mpc"],
    "--reference": ["circle", "line", "upright", "square"],
    "--tilt-rate": ["world", "swing", "body"],
    "--integrator": ["RK4", "implicitfast", "implicit", "Euler", "euler"],
    "--option-set": ["scene", "defaults", "mjx", "none"],
    "--imd": ["pair", "frictionloss", "damper", "none"],
    "--form": ["tree", "freebody", "forest"],
}
PARAMS_VALUES = [
    "thesis", "cmu", "kugle", "Kugle", "nope", "", "notes.txt", "fifo", "nulldev", "/dev/null",
    "dangling", ".", "mine.rrd", "/dev/zero",
]  # fmt: skip
SIM_TEXTS = {
    "--lqr-q": [
        "theta_x=1e4,theta_y=1e4", "psi=0", "bogus=1", "theta_x=nan", "theta_x=-1", "theta_x",
        "=,", "", ",", "theta_x=1e4,theta_x=2", "theta_x=1e308", "v_x=1e-300", "theta_x=inf",
        "THETA_X=1", "theta_x=0,theta_y=0,psi=0,p_x=0,p_y=0",
    ],
    "--lqr-r": ["tau_x=1", "tau_z=0", "tau_x=-1", "tau_q=1", "tau_x=nan", "", "tau_x=1e-300"],
    "--params": PARAMS_VALUES,
    "--connect": [
        "rerun+http://127.0.0.1:1/proxy", "bogus", "", "http://[::1",
        "rerun+http://127.0.0.1:99999/proxy", "rerun+http://256.1.1.1:9876/proxy",
        "rerun+http://localhost:0/proxy", "rerun+http:///proxy",
    ],
}  # fmt: skip
MISUSED_SWITCHES = ["--bogus", "-x", "--kp", "--out", "--feedforward=1", "--quiet=yes", "-"]
SCHEDULERS = [
    "bogus", "tcp://", "tcp://127.0.0.1:0", "tcp://127.0.0.1:1", "tcp://host:notaport",
    "udp://127.0.0.1:8786", "", "tcp://[::1", "127.0.0.1:99999",
]  # fmt: skip

# -- generation -----------------------------------------------------------------------------------


def _flag(rng: random.Random, flag: str, value: str) -> list[str]:
    """``--flag value`` or ``--flag=value`` (a value that starts with a dash needs the latter
    to be read as a value; both forms are tried)."""
    return [f"{flag}={value}"] if rng.random() < 0.4 else [flag, value]


#: hostile numbers that are valid long durations (1000 s): not given to --duration
LONG = ("1e3", "1_000", "1E3")


def _number(rng: random.Random, sound: list[str], flag: str = "") -> str:
    if rng.random() < 0.5:
        return rng.choice(sound)
    pool = [v for v in HOSTILE_NUMBERS if flag != "--duration" or v not in LONG]
    return rng.choice(pool)


def _folder_target(rng: random.Random, hostile: float = 0.25, allowed=None) -> tuple[str, str]:
    kinds = list(allowed or FOLDER_TARGETS)
    if allowed is None and rng.random() >= hostile:
        return "new", "out"
    kind = rng.choice(kinds)
    return kind, FOLDER_TARGETS[kind][0]


def _file_target(rng: random.Random, ext: str, hostile: float = 0.3, allowed=None):
    kinds = list(allowed or FILE_TARGETS)
    if allowed is None and rng.random() >= hostile:
        kind = "new"
    else:
        kind = rng.choice(kinds)
    path, setup = FILE_TARGETS[kind]
    actions = [[x.replace("{ext}", ext) if isinstance(x, str) else x for x in a] for a in setup]
    return kind, path.replace("{ext}", ext), actions


def _folder_setup(kind: str) -> list:
    return [list(a) for a in FOLDER_TARGETS[kind][1]]


def _outputs(target_kind: str, target: str, names) -> list[str]:
    """The promised output paths, where a target's kind lets the campaign know them."""
    if target_kind in ("new", "nested", "empty-dir", "user-dir", "dot", "unicode", "tilde"):
        return [str(Path(target) / n) for n in names]
    if target_kind == "link-dir":
        return [str(Path("realdir") / n) for n in names]
    return []


class Generator:
    """The cases of one seed. Each case draws from its own random stream (seed, family,
    index), so that a case is the same whatever the campaign's size (``--case ID``)."""

    #: family -> (weight: its cases out of 540, cap or None)
    FAMILIES: ClassVar = {
        "usage": (30, 30),
        "flags-simulate": (57, None),
        "flags-mjcf": (14, None),
        "flags-render": (12, None),
        "flags-accuracy": (14, None),
        "flags-validate": (10, 14),
        "flags-sweep": (22, None),
        "flags-bench": (10, 14),
        "flags-linearize": (16, None),
        "flags-view": (12, None),
        "flags-rrd": (12, None),
        "outputs": (54, None),
        "params": (60, None),
        "npz": (56, 60),
        "cache-sweep": (26, 40),
        "cache-accuracy": (10, 16),
        "cache-validate": (3, 3),
        "manifest": (17, 17),
        "env": (37, 37),
        "kill": (16, 16),
        "signal": (26, 26),
        "concurrency": (6, 6),
        "own": (20, 20),
    }

    def __init__(self, seed: int) -> None:
        self.seed = seed

    def rng(self, family: str, index: int) -> random.Random:
        return random.Random(f"{self.seed}:{family}:{index}")

    def counts(self, n: int) -> dict[str, int]:
        total = sum(w for w, _ in self.FAMILIES.values())
        counts = {}
        for family, (weight, cap) in self.FAMILIES.items():
            k = max(1, round(n * weight / total)) if n >= len(self.FAMILIES) else 0
            counts[family] = min(k, cap) if cap is not None else k
        if n < len(self.FAMILIES):  # a tiny campaign: one case each of the first families
            for family in list(self.FAMILIES)[:n]:
                counts[family] = 1
        diff = n - sum(counts.values())
        uncapped = [f for f, (_, cap) in self.FAMILIES.items() if cap is None]
        i = 0
        while diff:
            family = uncapped[i % len(uncapped)]
            step = 1 if diff > 0 else -1
            if counts[family] + step >= 1:
                counts[family] += step
                diff -= step
            i += 1
        return counts

    def generate(self, n: int) -> list[Case]:
        cases = []
        for family, k in self.counts(n).items():
            for i in range(k):
                cases.append(self.case(family, i))
        return cases

    def case(self, family: str, index: int) -> Case:
        rng = self.rng(family, index)
        cid = f"{family}-{index:03d}"
        if family.startswith("flags-"):
            case = getattr(self, "flags_" + family[6:])(rng, index)
        else:
            case = getattr(self, family.replace("-", "_"))(rng, index)
        case.id, case.family = cid, family
        return case

    # -- usage: help, version, missing and misspelt things ------------------------------------

    def usage(self, rng: random.Random, index: int) -> Case:
        fixed = [
            ([], "no command"),
            (["--help"], "top-level help"),
            (["-h"], "short help"),
            (["--version"], "version"),
            (["bogus"], "unknown command"),
            (["simulate"], "missing required --out"),
            (["simulate", "--out"], "--out without its value"),
            (["simulate", "--out=--"], "--out=--"),
            (["simulate", "--out="], "--out= (empty)"),
            (["--vers"], "abbreviated --version"),
            (["simulate", "--dur", "0.5", "--quiet", "--out", "out"], "abbreviated --duration"),
            (["--help"], "help with stdout closed (| head)"),
            (["simulate", "--help"], "simulate help with stdout closed"),
            (["linearize"], "linearize with stdout closed (| head)"),
            (["simulate", "--bogus"], "usage error with stderr closed"),
            (["simulate", "--duration", "0.5", "--quiet", "--out", "out"], "stdin closed"),
            (["SIMULATE", "--out", "out"], "command in capitals"),
            (["simulate", "--out", "out", "extra", "args"], "stray positional arguments"),
            (["rrd"], "rrd without inputs"),
            (["view"], "view without a file"),
        ]
        fixed += [([c, "--help"], f"{c} --help") for c in SUBCOMMANDS]
        argv, note = fixed[index % len(fixed)]
        case = Case("", "", argv[0] if argv and argv[0] in SUBCOMMANDS else "-", list(argv), note)
        if "stdout closed" in note:
            case.stdout = "closed"
        if "stderr closed" in note:
            case.stderr = "closed"
        if "stdin closed" in note:
            case.stdin = "closed"
        if argv[:1] == ["simulate"] and "out" in argv and "--help" not in argv:
            case.cost = 4
        return case

    # -- random flag values per subcommand ----------------------------------------------------

    def flags_simulate(self, rng: random.Random, index: int) -> Case:
        argv = list(CHEAP["simulate"])
        notes, setup, cost = [], [], 4.0
        if index < 2:  # MJX: refused combinations only (a jitted run costs minutes)
            bad = [["--variant", "damped"], ["--integrator", "bogus"], ["--form", "forest"]]
            argv += ["--engine", "mjx", *rng.choice(bad)]
            notes.append("engine mjx with a refused flag")
        for _ in range(rng.randint(1, 4)):
            kind = rng.random()
            if kind < 0.5:
                flag = rng.choice(sorted(SIM_NUMBERS))
                value = _number(rng, SIM_NUMBERS[flag], flag)
                if flag == "--timestep" and value in ("1e-4",):
                    cost += 6
                argv += _flag(rng, flag, value)
            elif kind < 0.75:
                flag = rng.choice(sorted(SIM_CHOICES))
                argv += _flag(rng, flag, rng.choice(SIM_CHOICES[flag]))
            elif kind < 0.92:
                flag = rng.choice(sorted(SIM_TEXTS))
                argv += _flag(rng, flag, rng.choice(SIM_TEXTS[flag]))
            elif kind < 0.96:
                argv.append("--feedforward")
            else:
                argv.append(rng.choice(MISUSED_SWITCHES))
        if "mujoco" in argv or any(a.endswith("=mujoco") for a in argv):
            cost += 2
        if rng.random() < 0.7:
            argv.append("--quiet")
        if index % 40 == 7:  # the live viewer, where no viewer can open
            argv.append("--spawn")
            cost += 15
        kind, out = _folder_target(rng, hostile=0.15)
        setup += _folder_setup(kind)
        argv += ["--out", out]
        rrd_kind = None
        if rng.random() < 0.3:
            rrd_kind, rrd, more = _file_target(rng, ".rrd", hostile=0.4)
            setup += more
            argv += ["--rrd", rrd]
        outputs = _outputs(kind, out, SIMULATE_OUTPUTS)
        if rrd_kind == "new" and outputs:
            outputs.append("x.rrd")
        return Case(
            "", "", "simulate", argv, "; ".join(notes) or f"--out {kind}, --rrd {rrd_kind}",
            setup=setup, outputs=outputs, atomic=kind in ("new", "nested"), cost=cost,
            timeout=120 + (60 if "--spawn" in argv else 0),
        )  # fmt: skip

    def flags_mjcf(self, rng: random.Random, index: int) -> Case:
        argv = ["mjcf"]
        for _ in range(rng.randint(1, 3)):
            pick = rng.random()
            if pick < 0.3:
                argv += _flag(rng, "--variant", rng.choice(["ball_yaw", "imd", "bogus", ""]))
            elif pick < 0.5:
                argv += _flag(rng, "--form", rng.choice(["tree", "freebody", "forest"]))
            elif pick < 0.75:
                argv += _flag(rng, "--damping", _number(rng, ["0.5", "0", "3.68", "1e6"]))
            else:
                argv += _flag(rng, "--params", rng.choice(PARAMS_VALUES))
        kind, out = _folder_target(rng, hostile=0.25)
        argv += ["--out", out]
        return Case("", "", "mjcf", argv, f"--out {kind}", setup=_folder_setup(kind),
                    atomic=kind in ("new", "nested"))  # fmt: skip

    def flags_render(self, rng: random.Random, index: int) -> Case:
        argv = ["render"]
        sizes = ["16", "32", "15", "4097", "0", "-16", "16.0", "1e3", "", " 16", "0x10"]
        for flag in ("--width", "--height"):
            if rng.random() < 0.6:
                argv += _flag(rng, flag, rng.choice(sizes))
            else:
                argv += [flag, "16"]
        views = rng.sample(RENDER_VIEWS, rng.randint(1, 2))
        if rng.random() < 0.3:
            views.append(rng.choice(["bogus", "scene", "SCENE", "", "scene.png", "../scene"]))
        if index == 0:
            argv = ["render", "--width", "4096", "--height", "16", "scene"]
            views = []
        kind, out = _folder_target(rng, hostile=0.3)
        argv += [*views, "--out", out]
        names = [f"{v}.png" for v in dict.fromkeys(views or ["scene"])]
        return Case("", "", "render", argv, f"--out {kind}", setup=_folder_setup(kind),
                    outputs=_outputs(kind, out, names), atomic=kind in ("new", "nested"),
                    cost=COST["render"], timeout=180)  # fmt: skip

    def flags_accuracy(self, rng: random.Random, index: int) -> Case:
        argv = list(CHEAP["accuracy"])
        setup: list = []
        for _ in range(rng.randint(1, 3)):
            pick = rng.random()
            if pick < 0.2:
                argv += _flag(rng, "--amplitude", _number(rng, ["10", "1", "89", "0"]))
            elif pick < 0.35:
                argv += _flag(rng, "--period", _number(rng, ["1", "0.5", "2", "1e-3"]))
            elif pick < 0.5:
                argv += _flag(rng, "--duration", _number(rng, ["21", "20", "20.999", "25"], "--duration"))
            elif pick < 0.6:
                argv += _flag(rng, "--integrator", rng.choice(["RK4", "implicit", "euler", ""]))
            elif pick < 0.7:
                argv += _flag(rng, "--timestep", _number(rng, ["0.005", "0.1", "0.01", "0.2"]))
            elif pick < 0.8:
                argv += _flag(rng, "--variant", rng.choice(["imd", "both", "bogus"]))
            elif pick < 0.88:
                argv += _flag(rng, "--jobs", rng.choice(["2", "32", "33", *HOSTILE_INTS]))
            elif pick < 0.94:
                argv += ["--scheduler", rng.choice(SCHEDULERS)]
            else:
                kind, cache = _folder_target(rng, allowed=list(FOLDER_TARGETS))
                setup += _folder_setup(kind)
                argv += ["--cache", cache]
        kind, out = _folder_target(rng, hostile=0.2)
        setup += _folder_setup(kind)
        argv += ["--out", out]
        return Case("", "", "accuracy", argv, f"--out {kind}", setup=setup,
                    outputs=_outputs(kind, out, ACCURACY_OUTPUTS), cost=COST["accuracy"] + 3,
                    timeout=240)  # fmt: skip

    def flags_validate(self, rng: random.Random, index: int) -> Case:
        """validate takes minutes: every case carries one thing it must refuse at once."""
        argv = list(CHEAP["validate"])
        setup: list = []
        refused = [
            ["--full"], ["--engine", "bogus"], ["--engine", ""], ["--jobs", "0"], ["--jobs", "-1"],
            ["--jobs", "abc"], ["--jobs", "99999"], ["--scheduler", rng.choice(SCHEDULERS)],
            ["--params", "nope"], ["--params", ""], ["--params", "fifo"], ["--params", "notes.txt"],
            ["--bogus"], ["--quick=1"], ["--jobs", "2", "--scheduler", "tcp://127.0.0.1:8786"],
        ]  # fmt: skip
        bad = rng.choice(refused)
        others = [["--engine", "standalone"], ["--params", "cmu"], ["--quiet"], ["--jobs", "2"]]
        extra = rng.sample(others, rng.randint(0, 2))
        kind, out = _folder_target(rng, hostile=0.0)
        if rng.random() < 0.4:  # or the output itself is the refused thing
            kind, out = _folder_target(rng, allowed=REFUSED_FOLDERS)
            bad = []
        elif rng.random() < 0.2:
            ckind, cache = _folder_target(rng, allowed=REFUSED_FOLDERS)
            setup += _folder_setup(ckind)
            bad = ["--cache", cache]
        setup += _folder_setup(kind)
        for item in extra:
            argv += item
        argv += [*bad, "--out", out]
        return Case("", "", "validate", argv, f"refused at once ({' '.join(bad) or kind})",
                    setup=setup, cost=4, timeout=300)  # fmt: skip

    def flags_sweep(self, rng: random.Random, index: int) -> Case:
        argv = list(CHEAP["sweep"])
        setup: list = []
        cost = 4.0
        engine = "standalone"
        for _ in range(rng.randint(1, 3)):
            pick = rng.random()
            if pick < 0.2:
                argv += _flag(rng, "--grid", rng.choice(["quick", "default", "thesis", "full", ""]))
            elif pick < 0.35:
                engine = rng.choice(["standalone", "mujoco", "both", "bogus", ""])
                argv += _flag(rng, "--engine", engine)
            elif pick < 0.5:
                argv += _flag(rng, "--variant", rng.choice(["ball_yaw", "imd", "both", "rigid"]))
            elif pick < 0.7:
                argv += _flag(rng, "--jobs", rng.choice(["1", "2", "3", "32", "33", *HOSTILE_INTS]))
            elif pick < 0.8:
                argv += ["--scheduler", rng.choice(SCHEDULERS)]
            else:
                kind, cache = _folder_target(rng, allowed=list(FOLDER_TARGETS))
                setup += _folder_setup(kind)
                argv += ["--cache", cache]
        if engine in ("mujoco", "both"):  # only the quick grid on MuJoCo
            argv += ["--grid", "quick", "--variant", "ball_yaw"]
            cost += 15
        kind, out = _folder_target(rng, hostile=0.2)
        setup += _folder_setup(kind)
        argv += ["--out", out]
        if rng.random() < 0.2:
            argv.remove("--quiet")
        return Case("", "", "sweep", argv, f"--out {kind}", setup=setup,
                    outputs=_outputs(kind, out, SWEEP_OUTPUTS), cost=cost, timeout=300)  # fmt: skip

    def flags_bench(self, rng: random.Random, index: int) -> Case:
        argv = ["bench"]
        setup: list = []
        if index < 2:  # two real (quick) measurements, with a JSON record
            kind, path, more = _file_target(rng, ".json", allowed=["new", "user-empty"])
            if index == 1:  # a user's notes that merely hold the record's keys
                path, more = "bench.json", [["userfile", "bench.json", json.dumps(
                    {"versions": "mine", "machine": "my laptop", "step_cost": 1, "notes": "keep"})]]
                kind = "user-lookalike"
            argv = [*CHEAP["bench"], "--json", path]
            return Case("", "", "bench", argv, f"a quick benchmark, --json {kind}", setup=more,
                        outputs=[path] if kind == "new" else [], cost=COST["bench"],
                        timeout=400)  # fmt: skip
        refused = [
            ["--grid", "bogus"], ["--grid", ""], ["--jobs", "0"], ["--jobs", "-1"], ["--jobs", "33"],
            ["--jobs", "abc"], ["--bogus"], ["--json"], ["--quick=yes"],
        ]  # fmt: skip
        if rng.random() < 0.6:
            kind, path, setup = _file_target(rng, ".json", allowed=REFUSED_FILES)
            argv += [*CHEAP["bench"][1:], "--json", path]
            note = f"--json {kind}"
        else:
            bad = rng.choice(refused)
            argv += [*CHEAP["bench"][1:], *bad]
            note = " ".join(bad)
        return Case("", "", "bench", argv, f"refused at once ({note})", setup=setup, cost=4,
                    timeout=400)  # fmt: skip

    def flags_linearize(self, rng: random.Random, index: int) -> Case:
        argv = ["linearize"]
        setup: list = []
        for _ in range(rng.randint(0, 3)):
            pick = rng.random()
            if pick < 0.35:
                argv += _flag(rng, "--variant", rng.choice(["ball_yaw", "imd", "damped", "", "x"]))
            elif pick < 0.65:
                argv += _flag(rng, "--damping", _number(rng, ["0.5", "0", "1e6", "3.68"]))
            else:
                argv += _flag(rng, "--params", rng.choice(PARAMS_VALUES))
        kind = None
        if rng.random() < 0.7:
            kind, path, setup = _file_target(rng, ".json", hostile=0.5)
            argv += ["--json", path]
        if index == 0:  # a user's notes that merely hold a record's keys
            kind, path = "user-lookalike", "lin.json"
            setup = [["userfile", "lin.json", json.dumps(
                {"A": [], "B": [], "eigenvalues": [], "coordinates": [], "notes": "mine"})]]
            argv = ["linearize", "--json", path]
        outputs = [path] if kind == "new" else []
        return Case("", "", "linearize", argv, f"--json {kind}", setup=setup, outputs=outputs)

    def flags_view(self, rng: random.Random, index: int) -> Case:
        kinds = [
            ("missing.rrd", [], "missing"), ("mine.rrd", [], "a user's RRF2 file"),
            ("run.rrd", [["fixture", "traj", "sim.rrd", "run.rrd"]], "a real recording"),
            ("empty.rrd", [["userfile", "empty.rrd", ""]], "empty"),
            ("mydir", [["userdir", "mydir"]], "a folder"), ("fifo", [], "a fifo"),
            ("nulldev", [], "a device"), ("/dev/zero", [], "/dev/zero"),
            ("dangling", [], "a dangling symlink"),
            ("cut.rrd", [["fixture", "traj", "sim.rrd", "cut.rrd"], ["truncate", "cut.rrd", 0.5]],
             "a truncated recording"),
            ("junk.rrd", [["userbytes", "junk.rrd", base64.b64encode(
                b"RRF2" + random.Random(index).randbytes(300)).decode()]], "RRF2 + garbage"),
            ("", [], "an empty name"),
        ]  # fmt: skip
        path, setup, note = kinds[index % len(kinds)]
        needs = ["traj"] if any(a[0] == "fixture" for a in setup) else []
        return Case("", "", "view", ["view", path], note, setup=setup, needs=needs,
                    env={"DISPLAY": None, "WAYLAND_DISPLAY": None})  # fmt: skip

    def flags_rrd(self, rng: random.Random, index: int) -> Case:
        setup = [["fixture", "traj", "sim/trajectory.npz", "a.npz"]]
        needs = ["traj"]
        inputs = ["a.npz"]
        if rng.random() < 0.4:
            setup.append(["fixture", "traj_mujoco", "sim/trajectory.npz", "b.npz"])
            needs.append("traj_mujoco")
            inputs.append("b.npz")
        if rng.random() < 0.3:
            inputs.append(rng.choice(["a.npz", "missing.npz", "fifo", "notes.txt", "nulldev",
                                      "dangling", "/dev/zero", "mydir", ""]))  # fmt: skip
            if inputs[-1] == "mydir":
                setup.append(["userdir", "mydir"])
        argv = ["rrd", *inputs]
        if rng.random() < 0.5:
            argv += _flag(rng, "--ghost", rng.choice(
                ["standalone", "mujoco", "standalone2", "bogus", "", "Standalone"]))
        kind, out, more = _file_target(rng, ".rrd", hostile=0.35)
        setup += more
        argv += ["--out", out]
        return Case("", "", "rrd", argv, f"--out {kind}", setup=setup, needs=needs,
                    outputs=[out] if kind == "new" else [])  # fmt: skip

    # -- hostile output targets for every command ---------------------------------------------

    def outputs(self, rng: random.Random, index: int) -> Case:
        command = rng.choices(
            ["simulate", "sweep", "linearize", "rrd", "mjcf", "render", "accuracy", "validate",
             "bench"], weights=[25, 15, 15, 12, 10, 6, 7, 5, 5])[0]  # fmt: skip
        setup: list = []
        needs: list = []
        argv = list(CHEAP[command])
        cost, timeout = float(COST[command]), 180.0
        if command in ("simulate", "mjcf", "render", "accuracy", "sweep", "validate"):
            allowed = REFUSED_FOLDERS if command == "validate" else list(FOLDER_TARGETS)
            flag = "--out"
            if command in ("accuracy", "sweep", "validate") and rng.random() < 0.3:
                flag = "--cache"
            if command == "simulate" and rng.random() < 0.35:
                flag = "--rrd"
            if flag == "--rrd":
                kind, target, more = _file_target(rng, ".rrd", allowed=list(FILE_TARGETS))
                setup += more
                argv += ["--quiet", "--out", "out", "--rrd", target]
            else:
                kind, target = _folder_target(rng, allowed=allowed)
                setup += _folder_setup(kind)
                if flag == "--cache":
                    argv += ["--cache", target, "--out", "out"]
                else:
                    argv += ["--out", target]
                    if command == "simulate":
                        argv.append("--quiet")
            if command == "validate":
                cost, timeout = 4.0, 300.0
        elif command in ("linearize", "bench"):
            allowed = REFUSED_FILES if command == "bench" else list(FILE_TARGETS)
            kind, target, setup = _file_target(rng, ".json", allowed=allowed)
            flag = "--json"
            argv += ["--json", target]
            if command == "bench":
                cost, timeout = 4.0, 400.0
        else:  # rrd
            kind, target, setup = _file_target(rng, ".rrd", allowed=list(FILE_TARGETS))
            setup = [["fixture", "traj", "sim/trajectory.npz", "a.npz"], *setup]
            needs = ["traj"]
            flag = "--out"
            argv += ["a.npz", "--out", target]
        if index % 11 == 3 and command == "simulate":  # the output and the recording collide
            target = rng.choice(["out/summary.json", "out", "out/trajectory.npz"])
            argv = [*CHEAP["simulate"], "--quiet", "--out", "out", "--rrd", target]
            kind, flag = "inside --out", "--rrd"
        if index % 13 == 5 and command == "sweep":  # the cache and the results collide
            argv = [*CHEAP["sweep"], "--out", "out",
                    "--cache", rng.choice(["out", "out/results.jsonl", "out/summary.json"])]
            kind, flag = "collides with --out", "--cache"
        return Case("", "", command, argv, f"{flag} {kind}", setup=setup, needs=needs, cost=cost,
                    timeout=timeout)  # fmt: skip

    # -- parameter files ----------------------------------------------------------------------

    TOML_BODIES: ClassVar = [
        ("empty", b"", False),
        ("subset", b"m_b = 51.66\nI_b = [12.59, 12.48, 0.66]\nD_v = 3.68\n", False),
        ("wrong-key", b"m_bb = 1\n", True),
        ("case-key", b"M_B = 51\n", True),
        ("quoted-key", b'"m b" = 1\n', True),
        ("table-key", b"[m_b]\nx = 1\n", True),
        ("zero-mass", b"m_b = 0\n", True),
        ("negative-mass", b"m_r = -1.5\n", True),
        ("minus-zero", b"m_b = -0.0\n", True),
        ("zero-radius", b"r = 0\n", True),
        ("negative-l", b"l = -0.3\n", True),
        ("zero-g", b"g = 0\n", None),
        ("negative-D_v", b"D_v = -1\n", True),
        ("I_r-too-large", b"I_r = 0.0183\n", True),
        ("I_r-huge", b"I_r = 1e3\n", True),
        ("I_r-at-limit", b"I_r = 0.018277\n", None),
        ("nan", b"m_b = nan\n", True),
        ("inf", b"r = inf\n", True),
        ("-inf", b"l = -inf\n", True),
        ("nan-in-array", b"I_b = [nan, 1, 1]\n", True),
        ("string", b'm_b = "heavy"\n', True),
        ("bool", b"m_b = true\n", True),
        ("date", b"m_b = 2026-12-16\n", True),
        ("inline-table", b"m_b = { a = 1 }\n", True),
        ("array-for-scalar", b"m_b = [1, 2]\n", True),
        ("scalar-for-array", b"I_b = 12\n", True),
        ("short-array", b"I_b = [1, 2]\n", True),
        ("long-array", b"I_b = [1, 2, 3, 4]\n", True),
        ("nested-array", b"I_b = [[1, 2, 3]]\n", True),
        ("string-array", b'I_b = ["a", "b", "c"]\n', True),
        ("empty-array", b"I_b = []\n", True),
        ("triangle", b"I_b = [1, 1, 3]\n", True),
        ("below-bound", b"m_b = 1e-7\n", True),
        ("above-bound", b"m_b = 1e7\n", True),
        ("at-bounds", b"m_b = 1e6\nm_r = 1e-6\n", None),
        ("big-int", b"m_b = " + b"9" * 400 + b"\n", True),
        ("huge-float", b"m_b = 1e308\n", True),
        ("denormal", b"I_r = 5e-324\n", True),
        ("duplicate-key", b"m_b = 1\nm_b = 2\n", True),
        ("no-value", b"m_b =\n", True),
        ("no-key", b"= 3\n", True),
        ("unterminated", b'm_b = "abc\n', True),
        ("unclosed-table", b"[provenance\n", True),
        ("provenance", b'm_b = 40\n[provenance]\nsource = "me"\n', False),
        ("provenance-scalar", b"provenance = 5\n", None),
        ("provenance-deep", b"[provenance.a.b.c]\nx = nan\n", None),
        ("nul-byte", b"m_b = 1\x00\n", True),
        ("bad-utf8", b"m_b = 1 # \xff\xfe\n", True),
        ("utf16", "m_b = 40\n".encode("utf-16"), True),
        ("bom", b"\xef\xbb\xbfm_b = 40\n", None),
        ("deep-array", b"x = " + b"[" * 5000 + b"]" * 5000 + b"\n", True),
        ("deep-inline-table", b"x = " + b"{a = " * 3000 + b"1" + b"}" * 3000 + b"\n", True),
        ("big-comment", b"# " + b"x" * (8 << 20) + b"\nm_b = 40\n", False),
        ("all-extreme", b"m_b = 1e-6\nm_r = 1e6\nl = 1e-6\nr = 1e6\nI_r = 1\n", None),
    ]

    def params(self, rng: random.Random, index: int) -> Case:
        setup: list = []
        if index < len(self.TOML_BODIES):
            label, body, invalid = self.TOML_BODIES[index]
        elif rng.random() < 0.3:
            label, body, invalid = "binary", rng.randbytes(rng.choice([1, 16, 64, 512])), True
        elif rng.random() < 0.6:  # random plausible values for a few keys
            keys = rng.sample(["m_b", "m_r", "l", "r", "g", "I_r", "D_v", "I_b"], rng.randint(1, 3))
            lines = []
            for key in keys:
                if key == "I_b":
                    v = [10 ** rng.uniform(-2, 2) for _ in range(3)]
                    lines.append(f"I_b = [{', '.join(f'{x:.4g}' for x in v)}]")
                else:
                    lines.append(f"{key} = {10 ** rng.uniform(-3, 3):.4g}")
            label, body, invalid = "random-values", "\n".join(lines).encode() + b"\n", None
        else:
            label, body, invalid = rng.choice(self.TOML_BODIES)
        path = "robot.toml"
        if index >= len(self.TOML_BODIES) and rng.random() < 0.25:  # where the file is
            where = rng.choice(["kugle", "link.toml", "missing.toml", "dir.toml", "sub/robot.toml"])
            if where == "kugle":  # a file named like a shipped set: the file wins, with a note
                path = "kugle"
            elif where == "link.toml":
                setup.append(["symlink", "link.toml", "robot.toml"])
                path = where
            elif where == "dir.toml":
                setup.append(["userdir", "dir.toml"])
                path = where
            else:
                path = where
            label += f" at {where}"
        if path not in ("missing.toml", "dir.toml"):
            target = "robot.toml" if path == "link.toml" else path
            setup.append(["userbytes", target, base64.b64encode(body).decode()])
        command = rng.choices(["simulate", "linearize", "mjcf", "validate"], [62, 20, 12, 6])[0]
        if command == "validate" and invalid is not True:
            command = "simulate"
        if command == "simulate":
            argv = [*CHEAP["simulate"], "--params", path, "--quiet", "--out", "out"]
            if rng.random() < 0.35:
                argv[1:1] = ["--engine", "mujoco", "--variant", rng.choice(["ball_yaw", "imd"])]
        elif command == "linearize":
            argv = ["linearize", "--params", path, "--json", "lin.json"]
            if rng.random() < 0.5:
                argv += ["--variant", "imd"]
        elif command == "mjcf":
            argv = ["mjcf", "--params", path, "--out", "xml"]
        else:
            argv = [*CHEAP["validate"], "--params", path, "--out", "out"]
        return Case("", "", command, argv, f"parameter file: {label}", setup=setup,
                    cost=5, timeout=300 if command == "validate" else 120)  # fmt: skip

    # -- trajectory files for rrd -------------------------------------------------------------

    NPZ_RECIPES: ClassVar = [
        "meta-list", "meta-number", "meta-string", "meta-null", "meta-nan", "meta-bad-json",
        "meta-deep", "meta-missing", "meta-2d", "meta-bytes", "engine-int", "engine-list",
        "engine-dict", "engine-null", "engine-unknown", "engine-empty", "engine-slash",
        "engine-long", "engine-newline", "engine-mujoco", "status-int", "variant-unknown",
        "params-list", "params-r-zero", "params-r-nan", "params-l-text", "params-m-negative",
        "geometry-dict", "geometry-bad", "geometry-nan", "times-scalar", "times-2d",
        "times-empty", "times-one", "times-nan", "times-decreasing", "times-huge", "times-zero",
        "arrays-nan", "arrays-inf", "quaternion-zero", "missing-array", "missing-names",
        "names-mismatch", "names-int", "times-text", "times-complex", "times-bool",
        "times-object", "times-structured", "lying-header", "truncated-half", "truncated-tiny",
        "empty-file", "not-zip", "zip-no-arrays",
    ]

    def npz(self, rng: random.Random, index: int) -> Case:
        recipe = self.NPZ_RECIPES[index % len(self.NPZ_RECIPES)]
        setup = [["npz", "bad.npz", recipe]]
        needs = ["traj"]
        inputs = ["bad.npz"]
        if rng.random() < 0.3:
            setup.append(["fixture", "traj", "sim/trajectory.npz", "good.npz"])
            inputs.insert(0, "good.npz")
        argv = ["rrd", *inputs, "--out", "x.rrd"]
        if rng.random() < 0.3:
            argv += ["--ghost", rng.choice(["standalone", "bogus", "mujoco"])]
        return Case("", "", "rrd", argv, f"trajectory: {recipe}", setup=setup, needs=needs)

    # -- corrupted cache entries ----------------------------------------------------------------

    CORRUPTIONS: ClassVar = [
        "bad-utf8", "json-list", "json-number", "json-string", "json-null", "empty-object",
        "empty-file", "wrong-types", "bit-flip", "deep-nesting", "another-entry",
        "symlink-devzero", "symlink-other", "symlink-dangling", "fifo", "directory",
        "truncated", "oversized", "chardev", "trailing-junk", "huge-number", "forged-types",
        "forged-nan", "forged-status", "forged-series", "forged-surrogate",
    ]

    def _cache_case(self, rng, index, fixture: str, command: str, outputs) -> Case:
        kinds = rng.sample(self.CORRUPTIONS, rng.randint(1, 3))
        kinds[0] = self.CORRUPTIONS[index % len(self.CORRUPTIONS)]
        kinds = list(dict.fromkeys(kinds))
        base = {  # the fixture's commands (sweep: both variants)
            "sweep": ["sweep", "--grid", "quick", "--engine", "standalone", "--jobs", "1", "--quiet"],
            "accuracy": CHEAP["accuracy"],
            "validate": CHEAP["validate"],
        }[command]
        setup = [["fixture", fixture, "out", "out"]]
        post = [["corrupt", "out/cache", k, i] for i, k in enumerate(kinds)]
        argv = [*base, "--out", "out"]
        if command != "validate" and rng.random() < 0.3:  # the cache given apart
            setup = [["fixture", fixture, "out/cache", "mycache"]]
            post = [["corrupt", "mycache", k, i] for i, k in enumerate(kinds)]
            argv = [*base, "--cache", "mycache", "--out", "new"]
            outputs = [f"new/{n}" for n in outputs]
        else:
            outputs = [f"out/{n}" for n in outputs]
        cost = {"sweep": 4, "accuracy": 5, "validate": 40}[command]
        return Case("", "", command, argv, f"cache entries: {', '.join(kinds)}", setup=setup,
                    post=post, needs=[fixture], outputs=outputs, cost=cost,
                    timeout=600 if command == "validate" else 180)  # fmt: skip

    def cache_sweep(self, rng: random.Random, index: int) -> Case:
        return self._cache_case(rng, index, "sweep", "sweep", SWEEP_OUTPUTS)

    def cache_accuracy(self, rng: random.Random, index: int) -> Case:
        return self._cache_case(rng, index, "accuracy", "accuracy", ACCURACY_OUTPUTS)

    def cache_validate(self, rng: random.Random, index: int) -> Case:
        case = self._cache_case(rng, index, "validate", "validate", VALIDATE_OUTPUTS)
        if index == 0:  # the headline's kept trajectory damaged too
            case.post.append(["corrupt", "out/cache", "npz-bit-flip", 0])
            case.note += ", kept trajectory bit-flipped"
        return case

    # -- damaged manifests, locks and stages ----------------------------------------------------

    MANIFEST_DAMAGE: ClassVar = [
        "manifest-bad-json", "manifest-list", "manifest-files-number", "manifest-entry-text",
        "manifest-folder-entry", "manifest-old-format", "manifest-fifo", "manifest-devzero",
        "manifest-dir", "manifest-deep", "manifest-huge", "lock-fifo", "lock-dir",
        "lock-symlink", "lock-devzero", "stage-forged-live", "manifest-bad-utf8",
    ]

    def manifest(self, rng: random.Random, index: int) -> Case:
        damage = self.MANIFEST_DAMAGE[index % len(self.MANIFEST_DAMAGE)]
        if damage.startswith("lock"):
            argv = [*CHEAP["sweep"], "--out", "out"]
            outputs = [f"out/{n}" for n in SWEEP_OUTPUTS]
            command = "sweep"
        else:
            command = rng.choice(["simulate", "mjcf", "sweep"])
            argv = {
                "simulate": [*CHEAP["simulate"], "--quiet", "--out", "out"],
                "mjcf": ["mjcf", "--out", "out"],
                "sweep": [*CHEAP["sweep"], "--out", "out"],
            }[command]
            outputs = {"simulate": [f"out/{n}" for n in SIMULATE_OUTPUTS], "mjcf": [],
                       "sweep": [f"out/{n}" for n in SWEEP_OUTPUTS]}[command]  # fmt: skip
        return Case("", "", command, argv, f"the tool's own folder, then {damage}",
                    pre=[argv], post=[["damage", "out", damage]], outputs=outputs, cost=8,
                    timeout=120)  # fmt: skip

    # -- a damaged environment ------------------------------------------------------------------

    ENVIRONMENTS: ClassVar = [
        ({"MPLBACKEND": "bogus"}, "simulate"),
        ({"MPLBACKEND": "bogus"}, "sweep"),
        ({"MPLBACKEND": "bogus"}, "validate"),
        ({"MPLBACKEND": "module://nope"}, "simulate"),
        ({"MPLBACKEND": "GTK4Agg"}, "simulate"),
        ({"MPLBACKEND": "TkAgg"}, "simulate"),
        ({"MPLBACKEND": ""}, "simulate"),
        ({"MUJOCO_GL": "bogus"}, "render"),
        ({"MUJOCO_GL": "bogus"}, "simulate-mujoco"),
        ({"MUJOCO_GL": "bogus"}, "mjcf"),
        ({"MUJOCO_GL": "glfw"}, "render"),
        ({"MUJOCO_GL": "osmesa"}, "render"),
        ({"MUJOCO_GL": ""}, "render"),
        ({"LC_ALL": "C", "LANG": "C"}, "simulate"),
        ({"LC_ALL": "C", "LANG": "C"}, "help"),
        ({"PYTHONIOENCODING": "ascii"}, "help"),
        ({"PYTHONIOENCODING": "ascii"}, "linearize"),
        ({"LC_ALL": "tr_TR.UTF-8"}, "simulate"),
        ({"HOME": None}, "simulate"),
        ({"HOME": "notes.txt"}, "simulate"),
        ({"MPLCONFIGDIR": "notes.txt"}, "simulate"),
        ({"TMPDIR": "notes.txt"}, "sweep"),
        ({"COLUMNS": "0"}, "help"),
        ({"COLUMNS": "1"}, "help"),
        ({"COLUMNS": "-5"}, "help"),
        ({"COLUMNS": "100000"}, "help"),
        ({"TERM": "dumb"}, "sweep-progress"),
        ({"OMP_NUM_THREADS": "0"}, "simulate"),
        ({"OMP_NUM_THREADS": "abc"}, "linearize"),
        ({"BALLBOT_IMPLEMENTATION": "bogus"}, "simulate"),
        ({"BALLBOT_IMPLEMENTATION": "python"}, "simulate-short"),
        ({"DISPLAY": ":99"}, "view"),
        ({"RERUN": "off"}, "simulate-rrd"),
        ({"RERUN": "off"}, "rrd"),
        ({"PATH": ""}, "simulate"),
        ({"XDG_RUNTIME_DIR": "notes.txt", "XDG_CACHE_HOME": "notes.txt"}, "simulate-rrd"),
        ({"DISPLAY": None, "WAYLAND_DISPLAY": None}, "simulate-spawn"),
    ]

    def env(self, rng: random.Random, index: int) -> Case:
        env, what = self.ENVIRONMENTS[index % len(self.ENVIRONMENTS)]
        setup, needs, outputs, cost = [], [], [], 4.0
        if what == "simulate":
            argv = [*CHEAP["simulate"], "--quiet", "--out", "out"]
            outputs = [f"out/{n}" for n in SIMULATE_OUTPUTS]
        elif what == "simulate-mujoco":
            argv = [*CHEAP["simulate"], "--engine", "mujoco", "--quiet", "--out", "out"]
        elif what == "simulate-short":
            argv = ["simulate", "--duration", "0.05", "--quiet", "--out", "out"]
            cost = 20
        elif what == "simulate-spawn":  # the live viewer, where none can open
            argv = [*CHEAP["simulate"], "--quiet", "--out", "out", "--spawn"]
            cost = 25
        elif what == "simulate-rrd":
            argv = [*CHEAP["simulate"], "--quiet", "--out", "out", "--rrd", "run.rrd"]
            outputs = ["run.rrd", *(f"out/{n}" for n in SIMULATE_OUTPUTS)]
        elif what == "sweep":
            argv = [*CHEAP["sweep"], "--out", "out"]
        elif what == "sweep-progress":
            argv = [a for a in CHEAP["sweep"] if a != "--quiet"] + ["--out", "out"]
        elif what == "validate":
            argv = [*CHEAP["validate"], "--out", "out"]
        elif what == "render":
            argv = [*CHEAP["render"], "--out", "out"]
            cost = COST["render"]
        elif what == "mjcf":
            argv = ["mjcf", "--out", "out"]
        elif what == "help":
            argv = [rng.choice(["simulate", "validate", "linearize"]), "--help"]
        elif what == "linearize":
            argv = ["linearize", "--json", "lin.json"]
            outputs = ["lin.json"]
        elif what == "view":
            argv = ["view", "run.rrd"]
            setup, needs = [["fixture", "traj", "sim.rrd", "run.rrd"]], ["traj"]
        else:  # rrd
            argv = ["rrd", "a.npz", "--out", "x.rrd"]
            setup, needs = [["fixture", "traj", "sim/trajectory.npz", "a.npz"]], ["traj"]
            outputs = ["x.rrd"]
        command = argv[0]
        note = ", ".join(f"{k}={v!r}" if v is not None else f"{k} unset" for k, v in env.items())
        return Case("", "", command, argv, note, setup=setup, needs=needs, env=dict(env),
                    outputs=outputs, cost=cost, timeout=300 if command == "validate" else 120)

    # -- SIGKILL at a random point, then the same command again -------------------------------

    def kill(self, rng: random.Random, index: int) -> Case:
        plans = [
            ("sweep-mujoco", 2), ("sweep-mujoco", 1), ("simulate", None), ("sweep-standalone", 2),
            ("simulate-mujoco", None), ("sweep-mujoco", 2), ("simulate", None),
            ("validate", None), ("sweep-standalone", 2), ("simulate-rrd", None),
            ("sweep-group", 2), ("validate", None), ("simulate-mujoco", None), ("sweep-mujoco", 1),
            ("simulate", None), ("sweep-standalone", 2),
        ]
        what, jobs = plans[index % len(plans)]
        setup, needs, to = [], [], "leader"
        trigger: dict = {"after": "delay", "delay": round(rng.uniform(0.5, 6.0), 2)}
        if what.startswith("sweep"):
            engine = "mujoco" if what == "sweep-mujoco" else "standalone"
            grid = "quick" if engine == "mujoco" else "default"
            argv = ["sweep", "--grid", grid, "--engine", engine, "--variant", "ball_yaw",
                    "--jobs", str(jobs or 2), "--quiet", "--out", "out"]  # fmt: skip
            outputs = [f"out/{n}" for n in SWEEP_OUTPUTS]
            cost = 30 if engine == "mujoco" else 10
            if what == "sweep-group":
                to = "group"
            if engine == "mujoco" and rng.random() < 0.5:
                trigger = {"after": "glob", "pattern": "out/cache/*.json", "count": 1,
                           "delay": round(rng.uniform(0, 2), 2)}  # fmt: skip
            elif engine == "standalone":
                trigger = {"after": "delay", "delay": round(rng.uniform(0.3, 3.5), 2)}
        elif what.startswith("simulate"):
            argv = ["simulate", "--duration", "30", "--out", "out"]
            cost = 15
            if what == "simulate-mujoco":
                argv = ["simulate", "--engine", "mujoco", "--duration", "8", "--out", "out"]
            if what == "simulate-rrd":
                argv += ["--rrd", "run.rrd"]
            outputs = [f"out/{n}" for n in SIMULATE_OUTPUTS]
            if what == "simulate-rrd":
                outputs.append("run.rrd")
            trigger = {"after": "delay", "delay": round(rng.uniform(0.3, 5.0), 2)}
        else:  # validate on a cache of which about a third is gone
            argv = [*CHEAP["validate"], "--out", "out"]
            setup = [["fixture", "validate", "out", "out"]]
            needs = ["validate"]
            outputs = [f"out/{n}" for n in VALIDATE_OUTPUTS]
            trigger = {"after": "delay", "delay": round(rng.uniform(2.0, 30.0), 1)}
            cost = 120
            return Case("", "", "validate", argv, f"SIGKILL {to} after {trigger}, then rerun",
                        setup=setup, post=[["thin-cache", "out/cache", 3]], needs=needs,
                        signal={"sig": "SIGKILL", "to": to, **trigger}, rerun=True,
                        outputs=outputs, cost=cost, timeout=900)  # fmt: skip
        return Case("", "", argv[0], argv, f"SIGKILL {to} after {trigger}, then rerun",
                    setup=setup, needs=needs, signal={"sig": "SIGKILL", "to": to, **trigger},
                    rerun=True, outputs=outputs, cost=cost, timeout=300)  # fmt: skip

    # -- Ctrl-C, SIGTERM, SIGHUP ----------------------------------------------------------------

    def signal(self, rng: random.Random, index: int) -> Case:
        plans = [
            ("sweep-mujoco", "SIGINT", "group"), ("sweep-mujoco", "SIGTERM", "leader"),
            ("simulate", "SIGINT", "group"), ("serve", "SIGINT", "group"),
            ("sweep-mujoco", "SIGHUP", "leader"), ("simulate", "SIGTERM", "leader"),
            ("serve", "SIGTERM", "leader"), ("accuracy", "SIGINT", "group"),
            ("render", "SIGTERM", "leader"), ("bench", "SIGINT", "group"),
            ("sweep-double", "SIGINT", "group"), ("serve", "SIGKILL", "leader"),
            ("validate", "SIGTERM", "leader"), ("simulate-mujoco", "SIGINT", "group"),
            ("sweep-mujoco", "SIGINT", "group"), ("linearize", "SIGINT", "group"),
            ("simulate", "SIGHUP", "leader"), ("mjcf", "SIGTERM", "leader"),
            ("serve", "SIGINT", "group"), ("sweep-mujoco", "SIGTERM", "group"),
            ("simulate-startup", "SIGINT", "group"), ("sweep-startup", "SIGTERM", "leader"),
            # while the command line imports numpy, MuJoCo, Rerun (about the first 2 s)
            ("linearize-startup", "SIGTERM", "leader"), ("linearize-startup", "SIGINT", "group"),
            ("linearize-startup", "SIGTERM", "leader"), ("linearize-startup", "SIGHUP", "leader"),
        ]
        what, sig, to = plans[index % len(plans)]
        trigger: dict = {"after": "delay", "delay": round(rng.uniform(0.5, 6.0), 2)}
        setup, needs, post, outputs, rerun, cost, atomic = [], [], [], [], False, 12.0, False
        if what.startswith("sweep"):
            argv = ["sweep", "--grid", "quick", "--engine", "mujoco", "--variant", "ball_yaw",
                    "--jobs", "2", "--quiet", "--out", "out"]  # fmt: skip
            rerun, outputs, cost = True, [f"out/{n}" for n in SWEEP_OUTPUTS], 30
            if what == "sweep-double":
                trigger["again"] = 0.3
            if what == "sweep-startup":  # while it imports, or opens its pool
                trigger = {"after": "delay", "delay": round(rng.uniform(0.1, 2.5), 2)}
        elif what.startswith("simulate"):
            argv = ["simulate", "--duration", "30", "--out", "out", "--rrd", "run.rrd"]
            if what == "simulate-mujoco":
                argv = ["simulate", "--engine", "mujoco", "--duration", "8", "--out", "out"]
            outputs, atomic = [f"out/{n}" for n in SIMULATE_OUTPUTS], True
            trigger = {"after": "delay", "delay": round(rng.uniform(0.3, 4.0), 2)}
            if what == "simulate-startup":
                trigger = {"after": "delay", "delay": round(rng.uniform(0.02, 0.6), 2)}
        elif what == "serve":
            argv = ["simulate", "--duration", "0.5", "--quiet", "--out", "out", "--serve"]
            trigger = {"after": "stderr", "pattern": "Ctrl-C", "delay": round(rng.uniform(0, 1), 2)}
            cost = 8
        elif what == "accuracy":
            argv = ["accuracy", "--variant", "ball_yaw", "--integrator", "RK4", "--duration", "21",
                    "--period", "1", "--jobs", "2", "--quiet", "--out", "out"]  # fmt: skip
            rerun, outputs, cost = True, [f"out/{n}" for n in ACCURACY_OUTPUTS], 30
        elif what == "render":
            argv = ["render", "--width", "64", "--height", "48", "--out", "out"]
            outputs, atomic, cost = [f"out/{v}.png" for v in RENDER_VIEWS], True, 20
            trigger = {"after": "delay", "delay": round(rng.uniform(0.5, 5.0), 2)}
        elif what == "bench":
            argv = [*CHEAP["bench"], "--json", "b.json"]
            trigger = {"after": "delay", "delay": round(rng.uniform(3, 15), 1)}
            cost = 20
        elif what == "validate":
            argv = [*CHEAP["validate"], "--out", "out"]
            setup, needs = [["fixture", "validate", "out", "out"]], ["validate"]
            post = [["thin-cache", "out/cache", 4]]
            trigger = {"after": "delay", "delay": round(rng.uniform(2, 20), 1)}
            rerun, outputs, cost = True, [f"out/{n}" for n in VALIDATE_OUTPUTS], 90
        elif what.startswith("linearize"):
            argv = ["linearize", "--json", "lin.json"]
            trigger = {"after": "delay", "delay": round(rng.uniform(0.2, 3.0), 2)}
            if what == "linearize-startup":
                trigger = {"after": "delay", "delay": round(rng.uniform(0.5, 1.8), 2)}
            cost = 4
        else:  # mjcf
            argv = ["mjcf", "--out", "out"]
            atomic = True
            trigger = {"after": "delay", "delay": round(rng.uniform(0.2, 3.0), 2)}
            cost = 4
        return Case("", "", argv[0], argv, f"{sig} to the {to} after {trigger}" +
                    (", then rerun" if rerun else ""), setup=setup, needs=needs, post=post,
                    signal={"sig": sig, "to": to, **trigger}, rerun=rerun, outputs=outputs,
                    atomic=atomic, cost=cost, timeout=900 if what == "validate" else 240)

    # -- two commands on one folder at once -----------------------------------------------------

    def concurrency(self, rng: random.Random, index: int) -> Case:
        plans = ["sweep-same-out", "simulate-same-out", "sweep-shared-cache", "sweep-same-out",
                 "mjcf-same-out", "sweep-same-out"]  # fmt: skip
        what = plans[index % len(plans)]
        if what == "sweep-same-out":
            argv = ["sweep", "--grid", "quick", "--engine", "mujoco", "--variant", "ball_yaw",
                    "--jobs", "1", "--quiet", "--out", "out"]  # fmt: skip
            twin = {"argv": argv, "after": "glob", "pattern": "out/.ballbot-lock", "count": 1,
                    "delay": round(rng.uniform(0, 1), 2), "expect": [0, 2]}  # fmt: skip
            cost = 20
        elif what == "sweep-shared-cache":
            argv = ["sweep", "--grid", "quick", "--engine", "mujoco", "--variant", "ball_yaw",
                    "--jobs", "1", "--quiet", "--cache", "cache", "--out", "a"]  # fmt: skip
            twin = {"argv": [*argv[:-1], "b"], "after": "delay", "delay": 0.5, "expect": [0]}
            cost = 25
        elif what == "simulate-same-out":
            argv = ["simulate", "--duration", "5", "--quiet", "--out", "out"]
            twin = {"argv": argv, "after": "delay", "delay": round(rng.uniform(0, 2), 2),
                    "expect": [0, 2]}  # fmt: skip
            cost = 8
        else:
            argv = ["mjcf", "--out", "out"]
            twin = {"argv": argv, "after": "delay", "delay": round(rng.uniform(0, 1), 2),
                    "expect": [0, 2]}  # fmt: skip
            cost = 6
        return Case("", "", argv[0], argv, f"{what}: a second command {twin['after']}",
                    twin=twin, cost=cost, timeout=300)  # fmt: skip

    # -- the tool's own earlier outputs, with and without a user's edit ------------------------

    def own(self, rng: random.Random, index: int) -> Case:
        plans = [
            ("simulate", False), ("simulate", True), ("mjcf", False), ("mjcf", True),
            ("rrd", False), ("rrd", True), ("linearize", False), ("linearize", True),
            ("sweep", False), ("sweep", True), ("render", False), ("simulate-rrd", False),
            ("simulate-rrd", True), ("accuracy", False), ("simulate-user-file", True),
            ("simulate-other-tool", False), ("render", True), ("mjcf-variant", False),
            ("simulate-link", False), ("sweep-add-file", True),
        ]
        what, edit = plans[index % len(plans)]
        setup, needs, post = [], [], []
        outputs: list = []
        if what in ("simulate", "simulate-user-file", "simulate-link"):
            argv = [*CHEAP["simulate"], "--quiet", "--out", "out"]
            outputs = [f"out/{n}" for n in SIMULATE_OUTPUTS]
            if edit:
                post = [["edit", rng.choice([f"out/{n}" for n in SIMULATE_OUTPUTS])]]
            if what == "simulate-user-file":  # a user's file put in the tool's folder
                post = [["userfile", "out/summary.json.bak", "mine"],
                        ["replace", "out/attitude.png", "my own picture"]]  # fmt: skip
            if what == "simulate-link":
                setup = [["userdir", "real"], ["symlink", "out", "real"]]
                outputs = [f"real/{n}" for n in SIMULATE_OUTPUTS]
            pre = [argv]
        elif what == "simulate-other-tool":  # a sweep's folder given to simulate
            argv = [*CHEAP["simulate"], "--quiet", "--out", "out"]
            pre = [[*CHEAP["sweep"], "--out", "out"]]
            outputs = [f"out/{n}" for n in SIMULATE_OUTPUTS]
        elif what.startswith("simulate-rrd"):
            argv = [*CHEAP["simulate"], "--quiet", "--out", "out", "--rrd", "run.rrd"]
            pre = [argv]
            outputs = ["run.rrd"]
            if edit:
                post = [["edit", "run.rrd"]]
        elif what.startswith("mjcf"):
            argv = ["mjcf", "--out", "out"]
            pre = [argv]
            if what == "mjcf-variant":
                argv = ["mjcf", "--variant", "imd", "--out", "out"]
            if edit:
                post = [["edit", "out/ballbot.xml"]]
        elif what == "rrd":
            setup = [["fixture", "traj", "sim/trajectory.npz", "a.npz"]]
            needs = ["traj"]
            argv = ["rrd", "a.npz", "--out", "x.rrd"]
            pre = [argv]
            outputs = ["x.rrd"]
            if edit:
                post = [["edit", "x.rrd"]]
        elif what == "linearize":
            argv = ["linearize", "--json", "lin.json"]
            pre = [["linearize", "--variant", "imd", "--json", "lin.json"]]
            outputs = ["lin.json"]
            if edit:
                post = [["edit-json", "lin.json"]]
        elif what.startswith("sweep"):
            argv = [*CHEAP["sweep"], "--out", "out"]
            pre = [argv]
            outputs = [f"out/{n}" for n in SWEEP_OUTPUTS]
            if edit:
                post = [["edit", "out/summary.json"]]
            if what == "sweep-add-file":
                post = [["userfile", "out/cache/notes.txt", "mine"]]
        elif what == "render":
            argv = [*CHEAP["render"], "--out", "out"]
            pre = [argv]
            outputs = ["out/scene.png"]
            if edit:
                post = [["edit", "out/scene.png"]]
        else:  # accuracy
            argv = [*CHEAP["accuracy"], "--out", "out"]
            pre = [argv]
            outputs = [f"out/{n}" for n in ACCURACY_OUTPUTS]
        if edit:  # the edited file is the user's now: refused, so nothing is promised
            outputs = []
        cost = (COST.get(argv[0], 4) + 3) * 2
        return Case("", "", argv[0], argv,
                    f"{what}: rerun over its own outputs" + (" after a user's edit" if edit else ""),
                    setup=setup, pre=pre, post=post, needs=needs, outputs=outputs, cost=cost,
                    timeout=300)  # fmt: skip


# -- setting a case up --------------------------------------------------------------------------


class SetupError(Exception):
    pass


def _digest(entry: dict) -> str:
    body = {k: v for k, v in entry.items() if k != "digest"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def _cache_entries(cache: Path, intact: bool = False) -> list[Path]:
    """The cache's entries (``intact``: only those that are still whole JSON objects)."""
    found = sorted(p for p in cache.glob("*.json") if p.is_file() and not p.is_symlink())
    if intact:
        found = [p for p in found if _json_object(p)]
    return found


def _json_object(path: Path) -> bool:
    try:
        return isinstance(json.loads(path.read_bytes()), dict)
    except (ValueError, RecursionError, OSError):
        return False


def corrupt_entry(cache: Path, kind: str, which: int, rng: random.Random) -> str:
    """Damage one entry of a real cache; returns the entry's name."""
    entries = _cache_entries(cache, intact=True)  # not one an earlier damage already took
    others = _cache_entries(cache)
    if not entries or len(others) < 2:
        raise SetupError(f"no intact cache entry (or no second one) in {cache}")
    path = entries[which % len(entries)]
    others.remove(path)
    other = others[which % len(others)]
    data = path.read_bytes()
    entry = json.loads(data)

    def forged(change) -> bytes:
        e = json.loads(data)
        change(e)
        e["digest"] = _digest(e)
        return json.dumps(e).encode()

    if kind == "npz-bit-flip":
        npzs = sorted(cache.glob("*.npz"))
        if not npzs:
            raise SetupError(f"no kept trajectory in {cache}")
        blob = bytearray(npzs[0].read_bytes())
        blob[len(blob) // 2] ^= 0x10
        npzs[0].write_bytes(bytes(blob))
        return npzs[0].name
    simple = {
        "bad-utf8": data[:40] + b"\xff\xfe\xfa" + data[40:],
        "json-list": b"[1, 2, 3]",
        "json-number": b"42",
        "json-string": b'"an entry"',
        "json-null": b"null",
        "empty-object": b"{}",
        "empty-file": b"",
        "deep-nesting": b"[" * 200_000 + b"]" * 200_000,
        "another-entry": other.read_bytes(),
        "truncated": data[: len(data) // 2],
        "oversized": data[:-1] + b" " * (17 << 20) + b"}",
        "trailing-junk": data + b"garbage",
        "huge-number": data.replace(b'"t_end": ', b'"t_end": 1e999, "x": ', 1),
    }
    if kind in simple:
        path.write_bytes(simple[kind])
    elif kind == "wrong-types":
        e = dict(entry)
        e.update(status=5, steady="fast", series=[], t_end="late")
        path.write_text(json.dumps(e))
    elif kind == "bit-flip":
        blob = bytearray(data)
        pos = rng.randrange(len(blob))
        blob[pos] ^= 1 << rng.randrange(8)
        path.write_bytes(bytes(blob))
    elif kind == "forged-types":
        path.write_bytes(forged(lambda e: e.update(steady="fast", t_end="late", status=5)))
    elif kind == "forged-nan":

        def nan(e):
            e["t_end"] = math.nan
            if isinstance(e.get("steady"), dict):
                e["steady"]["speed_mps"] = math.inf

        path.write_bytes(forged(nan))
    elif kind == "forged-status":
        path.write_bytes(forged(lambda e: e.update(status="fell", reason=["x"], steady={})))
    elif kind == "forged-series":
        path.write_bytes(forged(lambda e: e.update(series={"t": "abc"}, residuals_max=7)))
    elif kind == "forged-surrogate":
        path.write_bytes(forged(lambda e: e.update(reason="\ud800 lone surrogate")))
    elif kind in ("symlink-devzero", "symlink-other", "symlink-dangling"):
        path.unlink()
        target = {"symlink-devzero": "/dev/zero", "symlink-other": other.name,
                  "symlink-dangling": "nowhere.json"}[kind]  # fmt: skip
        path.symlink_to(target)
    elif kind == "fifo":
        path.unlink()
        os.mkfifo(path)
    elif kind == "directory":
        path.unlink()
        path.mkdir()
        (path / "inside.txt").write_text("x")
    elif kind == "chardev":
        path.unlink()
        _make_null_device(path)
    else:
        raise SetupError(f"unknown corruption {kind}")
    return path.name


def damage_folder(out: Path, kind: str) -> None:
    manifest = out / ".ballbot-outputs.json"
    lock = out / ".ballbot-lock"
    text = manifest.read_text() if manifest.is_file() else "{}"
    if kind == "manifest-bad-json":
        manifest.write_text(text[: len(text) // 2])
    elif kind == "manifest-list":
        manifest.write_text("[1, 2]")
    elif kind == "manifest-files-number":
        manifest.write_text('{"files": 5}')
    elif kind == "manifest-entry-text":
        data = json.loads(text)
        data["files"] = dict.fromkeys(data.get("files", {}), "x")
        manifest.write_text(json.dumps(data))
    elif kind == "manifest-folder-entry":
        data = json.loads(text)
        data["files"] = {n: {"folder": 5} for n in data.get("files", {})}
        manifest.write_text(json.dumps(data))
    elif kind == "manifest-old-format":
        data = json.loads(text)
        manifest.write_text(json.dumps({"names": sorted(data.get("files", {}))}))
    elif kind == "manifest-fifo":
        manifest.unlink()
        os.mkfifo(manifest)
    elif kind == "manifest-devzero":
        manifest.unlink()
        manifest.symlink_to("/dev/zero")
    elif kind == "manifest-dir":
        manifest.unlink()
        manifest.mkdir()
    elif kind == "manifest-deep":
        manifest.write_text("[" * 100_000 + "]" * 100_000)
    elif kind == "manifest-huge":
        manifest.write_text('{"files": {' + ", ".join(f'"f{i}": [1, 2]' for i in range(400_000))
                            + "}}")  # fmt: skip
    elif kind == "manifest-bad-utf8":
        manifest.write_bytes(b'{"files": {"\xff\xfe": [1, 2]}}')
    elif kind == "lock-fifo":
        lock.unlink(missing_ok=True)
        os.mkfifo(lock)
    elif kind == "lock-dir":
        lock.unlink(missing_ok=True)
        lock.mkdir()
    elif kind == "lock-symlink":
        lock.unlink(missing_ok=True)
        lock.symlink_to("../notes.txt")
    elif kind == "lock-devzero":
        lock.unlink(missing_ok=True)
        lock.symlink_to("/dev/zero")
    elif kind == "stage-forged-live":  # a stage marker naming a live process (this one)
        stage = out / ".ballbot-partial-1-live"
        stage.mkdir()
        marker = {"stage": stage.name, "pid": os.getpid(), "token": "0" * 32}
        (stage / ".ballbot-stage.json").write_text(json.dumps(marker))
    else:
        raise SetupError(f"unknown damage {kind}")


def write_npz(path: Path, source: Path, recipe: str, rng: random.Random) -> None:
    """A trajectory file derived from a real one (``source``), damaged as ``recipe`` says."""
    import io
    import zipfile

    import numpy as np

    with np.load(source, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["metadata_json"]))
    n = len(arrays["times"])

    def set_meta(value: str) -> None:
        arrays["metadata_json"] = np.array(value)

    def with_meta(change) -> None:
        m = json.loads(json.dumps(meta))
        change(m)
        set_meta(json.dumps(m))

    def resize(k: int) -> None:
        for name, a in list(arrays.items()):
            if name not in ("metadata_json", "residual_names") and a.ndim >= 1 and len(a) == n:
                arrays[name] = a[:k]

    r = recipe
    raw: bytes | None = None
    if r == "meta-list":
        set_meta("[1, 2]")
    elif r == "meta-number":
        set_meta("5")
    elif r == "meta-string":
        set_meta('"metadata"')
    elif r == "meta-null":
        set_meta("null")
    elif r == "meta-nan":
        set_meta("NaN")
    elif r == "meta-bad-json":
        set_meta('{"engine": "standalone",')
    elif r == "meta-deep":
        set_meta("[" * 100_000 + "]" * 100_000)
    elif r == "meta-missing":
        del arrays["metadata_json"]
    elif r == "meta-2d":
        arrays["metadata_json"] = np.array([json.dumps(meta), "{}"])
    elif r == "meta-bytes":
        arrays["metadata_json"] = np.array(json.dumps(meta).encode())
    elif r.startswith("engine-"):
        value = {
            "engine-int": 5, "engine-list": ["standalone"], "engine-dict": {"a": 1},
            "engine-null": None, "engine-unknown": "bullet", "engine-empty": "",
            "engine-slash": "a/b/../c", "engine-long": "e" * 10_000, "engine-newline": "std\nalone",
            "engine-mujoco": "mujoco",
        }[r]  # fmt: skip
        with_meta(lambda m: m.__setitem__("engine", value))
    elif r == "status-int":
        with_meta(lambda m: m.__setitem__("status", 3))
    elif r == "variant-unknown":
        with_meta(lambda m: m.__setitem__("variant", "rigid"))
    elif r == "params-list":
        with_meta(lambda m: m.__setitem__("parameters", [1, 2]))
    elif r == "params-r-zero":
        with_meta(lambda m: m.setdefault("parameters", {}).__setitem__("r", 0))
    elif r == "params-r-nan":
        with_meta(lambda m: m.setdefault("parameters", {}).__setitem__("r", math.nan))
    elif r == "params-l-text":
        with_meta(lambda m: m.setdefault("parameters", {}).__setitem__("l", "long"))
    elif r == "params-m-negative":
        with_meta(lambda m: m.setdefault("parameters", {}).__setitem__("m_b", -5))
    elif r == "geometry-dict":
        with_meta(lambda m: m.__setitem__("geometry", {"a": 1}))
    elif r == "geometry-bad":
        with_meta(lambda m: m.__setitem__("geometry", [{"size": [1, 2]}, 5]))
    elif r == "geometry-nan":
        shape = {"size": [math.nan, 1, 1], "pos": [0, 0, 0], "quat": [1, 0, 0, 0],
                 "rgba": [1, 1, 1, 1], "type": "sphere"}  # fmt: skip
        with_meta(lambda m: m.__setitem__("geometry", [shape]))
    elif r == "times-scalar":
        arrays["times"] = np.array(1.0)
    elif r == "times-2d":
        arrays["times"] = arrays["times"].reshape(-1, 1)
    elif r == "times-empty":
        resize(0)
    elif r == "times-one":
        resize(1)
    elif r == "times-nan":
        t = arrays["times"].copy()
        t[n // 2] = np.nan
        arrays["times"] = t
    elif r == "times-decreasing":
        arrays["times"] = arrays["times"][::-1].copy()
    elif r == "times-huge":
        arrays["times"] = arrays["times"] * 1e306
    elif r == "times-zero":
        arrays["times"] = np.zeros(n)
    elif r in ("arrays-nan", "arrays-inf"):
        value = np.nan if r == "arrays-nan" else np.inf
        for name in ("p_b", "p_r", "q_b", "tau_b", "attitude", "energy"):
            arrays[name] = np.full_like(arrays[name], value, dtype=float)
    elif r == "quaternion-zero":
        arrays["q_b"] = np.zeros_like(arrays["q_b"])
        arrays["q_r"] = np.zeros_like(arrays["q_r"])
    elif r == "missing-array":
        del arrays["q_b"]
    elif r == "missing-names":
        del arrays["residual_names"]
    elif r == "names-mismatch":
        arrays["residual_names"] = np.array(["only_one"])
    elif r == "names-int":
        arrays["residual_names"] = np.arange(arrays["residuals"].shape[1])
    elif r == "times-text":
        arrays["times"] = np.array(["t"] * n)
    elif r == "times-complex":
        arrays["times"] = arrays["times"] + 1j
    elif r == "times-bool":
        arrays["times"] = np.ones(n, dtype=bool)
    elif r == "times-object":
        arrays["times"] = np.array([object()] * n, dtype=object)
    elif r == "times-structured":
        arrays["times"] = np.zeros(n, dtype=[("a", float), ("b", int)])
    elif r == "lying-header":  # an .npy header that declares 10^12 samples
        buf = io.BytesIO()
        np.savez(buf, **{k: v for k, v in arrays.items() if k != "times"})
        header = ("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,), }")
        header = header.ljust(117) + "\n"
        npy = b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode()
        npy += b"\x00" * 64
        zbuf = io.BytesIO(buf.getvalue())
        with zipfile.ZipFile(zbuf, "a") as z:
            z.writestr("times.npy", npy)
        raw = zbuf.getvalue()
    elif r in ("truncated-half", "truncated-tiny"):
        blob = source.read_bytes()
        raw = blob[: len(blob) // 2] if r == "truncated-half" else blob[:10]
    elif r == "empty-file":
        raw = b""
    elif r == "not-zip":
        raw = b"this is not a trajectory\n" * 10
    elif r == "zip-no-arrays":
        zbuf = io.BytesIO()
        with zipfile.ZipFile(zbuf, "w") as z:
            z.writestr("readme.txt", "nothing here")
        raw = zbuf.getvalue()
    else:
        raise SetupError(f"unknown npz recipe {r}")
    if raw is None:
        buf = io.BytesIO()
        np.savez(buf, **arrays)  # object arrays pickle: the reader must refuse them
        raw = buf.getvalue()
    path.write_bytes(raw)


def _make_null_device(path: Path) -> None:
    """A character device like /dev/null at ``path`` (root may make one), else a fifo."""
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (PermissionError, OSError):
        os.mkfifo(path)


# -- running ----------------------------------------------------------------------------------------


def _tool(name: str) -> str:
    """The absolute path of a helper program (a case may run with PATH emptied)."""
    return shutil.which(name) or name


SH = _tool("sh")
UNSHARE = shutil.which("unshare")
MOUNT = shutil.which("mount")
PRLIMIT = shutil.which("prlimit")
HEAD = _tool("head")


def _mount_namespace_works(probe_dir: Path) -> bool:
    """Whether a case can run in a mount namespace of its own with a read-only bind mount and a
    tiny tmpfs (util-linux unshare, as root), so that read-only folders and a full disk are real
    even for root."""
    if UNSHARE is None or MOUNT is None:
        return False
    probe_dir.mkdir(parents=True, exist_ok=True)
    ro, full = probe_dir / "ro", probe_dir / "full"
    ro.mkdir(exist_ok=True)
    full.mkdir(exist_ok=True)
    script = (
        f"{MOUNT} --bind {shlex.quote(str(ro))} {shlex.quote(str(ro))} && "
        f"{MOUNT} -o remount,bind,ro {shlex.quote(str(ro))} && "
        f"{MOUNT} -t tmpfs -o size=16k tmpfs {shlex.quote(str(full))} && "
        f"! touch {shlex.quote(str(ro / 'x'))} 2>/dev/null"
    )
    try:
        done = subprocess.run(
            [UNSHARE, "--mount", "--propagation", "private", SH, "-c", script],
            capture_output=True,
            timeout=20,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


def _proc_stat(pid: int) -> tuple[str, int, int] | None:
    """(state, process group, session) of ``pid`` from /proc."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            data = f.read()
    except OSError:
        return None
    fields = data[data.rfind(b")") + 2 :].split()
    return fields[0].decode(), int(fields[2]), int(fields[3])


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace").strip()[:300]
    except OSError:
        return "?"


def survivors(sessions: list[int], token: str) -> list[tuple[int, str]]:
    """Live (not zombie) processes of the given sessions or process groups, or carrying the
    case's environment token."""
    found = []
    me = os.getpid()
    mark = f"{TOKEN_VAR}={token}".encode()
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        pid = int(entry)
        if pid == me:
            continue
        st = _proc_stat(pid)
        if st is None or st[0] in ("Z", "X"):
            continue
        hit = st[2] in sessions or st[1] in sessions
        if not hit:
            try:
                with open(f"/proc/{pid}/environ", "rb") as f:
                    hit = mark in f.read().split(b"\0")
            except OSError:
                hit = False
        if hit:
            found.append((pid, _cmdline(pid)))
    return found


def wait_for_survivors(sessions: list[int], token: str, grace: float) -> list[tuple[int, str]]:
    """Poll until no process of the case is left, at most ``grace`` seconds; the survivors."""
    deadline = time.monotonic() + grace
    while True:
        left = survivors(sessions, token)
        if not left or time.monotonic() >= deadline:
            return left
        time.sleep(0.1)


def kill_all(sessions: list[int], token: str) -> None:
    """SIGKILL every process of the case (its sessions, and its token), by pid."""
    for _ in range(3):
        left = survivors(sessions, token)
        if not left:
            return
        for pid, _ in left:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)
        time.sleep(0.2)


def snapshot(root: Path) -> dict[str, tuple]:
    """Everything under ``root`` (not following symlinks): rel -> (kind, mode, size, content)."""
    out: dict[str, tuple] = {}

    def walk(folder: Path, rel: str) -> None:
        try:
            names = sorted(os.listdir(folder))
        except OSError:
            return
        for name in names:
            path = folder / name
            r = f"{rel}{name}"
            try:
                st = os.lstat(path)
            except OSError:
                continue
            kind = stat.S_IFMT(st.st_mode)
            perm = stat.S_IMODE(st.st_mode)
            if stat.S_ISREG(kind):
                h = hashlib.sha256()
                try:
                    with open(path, "rb") as f:
                        while chunk := f.read(1 << 20):
                            h.update(chunk)
                    content = h.hexdigest()
                except OSError as exc:
                    content = f"unreadable: {exc}"
                out[r] = ("file", perm, st.st_size, content)
            elif stat.S_ISLNK(kind):
                out[r] = ("link", 0, 0, os.readlink(path))
            elif stat.S_ISDIR(kind):
                out[r] = ("dir", perm, 0, "")
                walk(path, r + "/")
            elif stat.S_ISFIFO(kind):
                out[r] = ("fifo", perm, 0, "")
            elif stat.S_ISCHR(kind) or stat.S_ISBLK(kind):
                out[r] = ("device", perm, 0, str(st.st_rdev))
            else:
                out[r] = ("other", perm, 0, "")

    walk(root, "")
    return out


def _strict(token: str):
    raise ValueError(f"non-strict JSON constant {token}")


def strict_problem(path: Path) -> str | None:
    """Why ``path`` (.json or .jsonl) is not strict JSON, or None."""
    try:
        text = path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        return f"unreadable or not UTF-8 ({exc})"
    try:
        if path.name.endswith(".jsonl"):
            for i, line in enumerate(text.splitlines(), 1):
                if line.strip():
                    try:
                        json.loads(line, parse_constant=_strict)
                    except ValueError as exc:
                        return f"line {i}: {exc}"
        else:
            json.loads(text, parse_constant=_strict)
    except (ValueError, RecursionError) as exc:
        return str(exc)[:200]
    return None


TRACEBACK_RE = re.compile(
    r"Traceback \(most recent call last\)|Fatal Python error|Segmentation fault|core dumped|"
    r"panicked at"
)
WARNING_RE = re.compile(r"\b[A-Z]\w*Warning\b: ")
LOGGING_RE = re.compile(r"^(?:WARNING|ERROR|CRITICAL):[\w.]*:", re.M)
RAW_LOG_RE = re.compile(
    r"\x1b\[[0-9;]*m\s*(?:WARN|ERROR)\b|^\S*\d{4}-\d\d-\d\dT[\d:.]+Z\S*\s+(?:WARN|ERROR)\b", re.M
)
ERROR_LINE_RE = re.compile(r"^ballbot(?: [a-z]+)?: error: \S", re.M)


class Campaign:
    def __init__(self, ballbot: Path, workdir: Path, jobs: int, seed: int, quiet: bool,
                 keep: bool, timeout_scale: float) -> None:  # fmt: skip
        self.ballbot = ballbot
        self.python = ballbot.parent / "python"
        self.root = workdir
        self.jobs = jobs
        self.seed = seed
        self.quiet = quiet
        self.keep = keep
        self.timeout_scale = timeout_scale
        self.orphan_grace = ORPHAN_GRACE_S
        self.fixture_locks: dict[str, threading.Lock] = {}
        self.fixture_done: dict[str, Path | str] = {}
        self.lock = threading.Lock()
        self.print_lock = threading.Lock()
        (self.root / "cases").mkdir(parents=True, exist_ok=True)
        (self.root / "logs").mkdir(exist_ok=True)
        (self.root / "fixtures").mkdir(exist_ok=True)
        self.namespaces = _mount_namespace_works(self.root / "probe")
        self.mpl = self.root / "mplconfig"
        self.mpl.mkdir(exist_ok=True)
        self._warm_matplotlib()

    def _warm_matplotlib(self) -> None:
        """One font cache for every case (in the campaign's area), built once: otherwise each
        case's fresh config folder would rebuild it and say so on stderr."""
        env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "MPLCONFIGDIR": str(self.mpl),
               "HOME": str(self.root), "MPLBACKEND": "Agg"}  # fmt: skip
        with contextlib.suppress(OSError, subprocess.TimeoutExpired):
            subprocess.run([str(self.python), "-c", "import matplotlib.font_manager"], env=env,
                           capture_output=True, timeout=120)  # fmt: skip

    # -- environment and command line ---------------------------------------------------------

    def env_for(self, sandbox: Path, case: Case, token: str) -> dict[str, str]:
        for sub in ("home", "tmp", "config", "cache", "data", "state", "runtime"):
            (sandbox / sub).mkdir(parents=True, exist_ok=True)
        os.chmod(sandbox / "runtime", 0o700)
        env = {
            "PATH": os.environ.get("PATH", "/usr/bin:/bin"),
            "LANG": "C.UTF-8",
            "HOME": str(sandbox / "home"),
            "XDG_CONFIG_HOME": str(sandbox / "config"),
            "XDG_CACHE_HOME": str(sandbox / "cache"),
            "XDG_DATA_HOME": str(sandbox / "data"),
            "XDG_STATE_HOME": str(sandbox / "state"),
            "XDG_RUNTIME_DIR": str(sandbox / "runtime"),
            "TMPDIR": str(sandbox / "tmp"),
            "MPLCONFIGDIR": str(self.mpl),
            TOKEN_VAR: token,
        }
        for key, value in case.env.items():
            if value is None:
                env.pop(key, None)
            else:
                env[key] = value
        return env

    def wrap(self, case: Case, folder: Path, argv: list[str], mounts: list) -> list[str]:
        cmd = [str(self.ballbot), *argv]
        if case.stderr == "closed" or case.stdin == "closed":
            redir = ("exec 2>&-; " if case.stderr == "closed" else "") + (
                "exec 0<&-; " if case.stdin == "closed" else ""
            )
            cmd = [SH, "-c", redir + 'exec "$@"', "sh", *cmd]
        if mounts and self.namespaces:
            parts = []
            for kind, rel, *rest in mounts:
                p = shlex.quote(str(folder / rel))
                if kind == "readonly":
                    parts.append(f"{MOUNT} --bind {p} {p} && {MOUNT} -o remount,bind,ro {p}")
                else:
                    size = int(rest[0])  # then filled: a disk with no byte left
                    fill = shlex.quote(str(folder / rel / ".fill"))
                    parts.append(f"{MOUNT} -t tmpfs -o size={size}k,mode=0777 tmpfs {p} && "
                                 f"{{ {HEAD} -c {size + 64}k /dev/zero > {fill} 2>/dev/null; "
                                 "true; }")  # fmt: skip
            script = " && ".join(parts) + ' && exec "$@"'
            cmd = [UNSHARE, "--mount", "--propagation", "private", SH, "-c", script, "sh", *cmd]
        if case.memory_limit and PRLIMIT:
            cmd = [PRLIMIT, f"--as={MEMORY_LIMIT}", "--", *cmd]
        return cmd

    # -- fixtures -----------------------------------------------------------------------------

    FIXTURES: ClassVar = {
        "traj": [["simulate", "--duration", "0.5", "--quiet", "--out", "sim", "--rrd", "sim.rrd"]],
        "traj_mujoco": [["simulate", "--engine", "mujoco", "--duration", "0.5", "--quiet",
                         "--out", "sim"]],
        "sweep": [["sweep", "--grid", "quick", "--engine", "standalone", "--jobs", "1", "--quiet",
                   "--out", "out"]],
        "accuracy": [[*CHEAP["accuracy"], "--out", "out"]],
        "validate": [["validate", "--quick", "--jobs", "2", "--quiet", "--out", "out"]],
    }  # fmt: skip

    def fixture(self, name: str) -> Path:
        with self.lock:
            lock = self.fixture_locks.setdefault(name, threading.Lock())
        with lock:
            done = self.fixture_done.get(name)
            if isinstance(done, Path):
                return done
            if isinstance(done, str):
                raise SetupError(done)
            folder = self.root / "fixtures" / name
            shutil.rmtree(folder, ignore_errors=True)
            folder.mkdir(parents=True)
            sandbox = self.root / "fixtures" / f".{name}-sandbox"
            for argv in self.FIXTURES[name]:
                token = f"fixture-{name}-{os.getpid()}"
                env = self.env_for(sandbox, Case("", "", "", []), token)
                try:
                    done = subprocess.run([str(self.ballbot), *argv], cwd=folder, env=env,
                                          capture_output=True, timeout=1200,
                                          start_new_session=True)  # fmt: skip
                    ok = done.returncode == 0
                    why = f"exit {done.returncode}: {done.stderr.decode(errors='replace')[-600:]}"
                except subprocess.TimeoutExpired:
                    ok, why = False, "timed out"
                if not ok:
                    message = f"fixture {name} (ballbot {shlex.join(argv)}) failed: {why}"
                    self.fixture_done[name] = message
                    raise SetupError(message)
            self.fixture_done[name] = folder
            return folder

    # -- setup actions --------------------------------------------------------------------------

    def apply(self, folder: Path, actions: list, origins: dict, rng: random.Random,
              mounts: list) -> None:  # fmt: skip
        for action in actions:
            kind, args = action[0], action[1:]
            if kind == "userfile":
                p = folder / args[0]
                p.parent.mkdir(parents=True, exist_ok=True)
                p.write_text(args[1])
            elif kind == "toolfile":  # a file the tool may write over (an empty file)
                p = folder / args[0]
                p.parent.mkdir(parents=True, exist_ok=True)
                p.write_text(args[1])
                origins[args[0]] = "tool"
            elif kind == "userbytes":
                p = folder / args[0]
                p.parent.mkdir(parents=True, exist_ok=True)
                p.write_bytes(base64.b64decode(args[1]))
            elif kind == "userdir":
                (folder / args[0]).mkdir(parents=True, exist_ok=True)
            elif kind == "fifo":
                with contextlib.suppress(FileExistsError):
                    os.mkfifo(folder / args[0])
            elif kind == "chardev":
                if not (folder / args[0]).exists():
                    _make_null_device(folder / args[0])
            elif kind == "symlink":
                p = folder / args[0]
                if not p.is_symlink():
                    p.parent.mkdir(parents=True, exist_ok=True)
                    p.symlink_to(args[1])
            elif kind in ("readonly", "diskfull"):
                p = folder / args[0]
                p.mkdir(parents=True, exist_ok=True)
                if kind == "readonly":
                    (p / "keep.txt").write_text("in a read-only folder")
                if self.namespaces:
                    mounts.append(action)
                elif kind == "readonly":
                    os.chmod(p, 0o555)
            elif kind == "fixture":  # a copy of a fixture's file or folder (the tool's own)
                source = self.fixture(args[0]) / args[1]
                target = folder / args[2]
                target.parent.mkdir(parents=True, exist_ok=True)
                if source.is_dir():
                    shutil.copytree(source, target, symlinks=True, dirs_exist_ok=True)
                else:
                    shutil.copy2(source, target)
                prefix = args[2]
                origins[f"prefix:{prefix}"] = "tool"
                if prefix.endswith(".npz") or prefix.endswith(".rrd"):
                    origins[f"prefix:{prefix}"] = "user"  # an input the user gives: theirs
            elif kind == "truncate":
                p = folder / args[0]
                data = p.read_bytes()
                p.write_bytes(data[: int(len(data) * float(args[1]))])
            elif kind == "npz":
                write_npz(folder / args[0], self.fixture("traj") / "sim" / "trajectory.npz",
                          args[1], rng)  # fmt: skip
            elif kind == "corrupt":
                corrupt_entry(folder / args[0], args[1], int(args[2]), rng)
            elif kind == "thin-cache":  # remove every k-th cache entry (a run to resume)
                for i, p in enumerate(_cache_entries(folder / args[0])):
                    if i % int(args[1]) == 0:
                        p.unlink()
            elif kind == "damage":
                damage_folder(folder / args[0], args[1])
            elif kind == "edit":  # a user's edit of a tool's file: the file is theirs now
                p = folder / args[0]
                with open(p, "ab") as f:
                    f.write(b"\n<!-- my edit -->\n")
                origins[args[0]] = "user"
            elif kind == "edit-json":
                p = folder / args[0]
                data = json.loads(p.read_text())
                data["my_note"] = "keep this"
                p.write_text(json.dumps(data))
                origins[args[0]] = "user"
            elif kind == "replace":  # a user's own file in place of a tool's output
                p = folder / args[0]
                p.unlink()
                p.write_text(args[1])
                origins[args[0]] = "user"
            else:
                raise SetupError(f"unknown setup action {kind}")

    # -- one command --------------------------------------------------------------------------

    def launch(self, case: Case, folder: Path, argv, env, mounts, tag: str):
        env = {**env, TOKEN_VAR: f"{env[TOKEN_VAR]}-{tag}"}  # each command's own mark
        logs = self.root / "logs" / case.id  # the folder of the user's redirections
        logs.mkdir(parents=True, exist_ok=True)
        out_path = logs / f"{tag}.out"
        err_path = logs / f"{tag}.err"
        err = open(err_path, "wb")  # closed in finish()
        stdin = subprocess.DEVNULL
        if case.stdout == "closed":
            r, w = os.pipe()
            proc = subprocess.Popen(self.wrap(case, folder, argv, mounts), cwd=folder, env=env,
                                    stdin=stdin, stdout=w, stderr=err, start_new_session=True)
            os.close(w)
            os.close(r)  # the reader is gone before the command writes
            out = None
        else:
            out = open(out_path, "wb")
            proc = subprocess.Popen(self.wrap(case, folder, argv, mounts), cwd=folder, env=env,
                                    stdin=stdin, stdout=out, stderr=err, start_new_session=True)
        inodes = {p: os.stat(p).st_ino for p in (out_path, err_path) if p.exists()}
        return {"proc": proc, "out": out, "err": err, "out_path": out_path, "err_path": err_path,
                "start": time.monotonic(), "argv": list(argv), "token": env[TOKEN_VAR],
                "inodes": inodes, "logs": logs}  # fmt: skip

    @staticmethod
    def _text(path: Path) -> str:
        try:
            return path.read_bytes().decode("utf-8", errors="backslashreplace")
        except OSError:
            return ""

    def wait_trigger(self, run, trigger: dict, folder: Path, deadline: float) -> bool:
        """Wait for the readiness point (a stderr line, a file, or a delay); False if the
        command ended first."""
        proc = run["proc"]
        after = trigger.get("after", "delay")
        if after == "stderr":
            while time.monotonic() < deadline and proc.poll() is None:
                if trigger.get("pattern", "\n") in self._text(run["err_path"]):
                    break
                time.sleep(0.05)
        elif after == "glob":
            while time.monotonic() < deadline and proc.poll() is None:
                if len(list(folder.glob(trigger["pattern"]))) >= trigger.get("count", 1):
                    break
                time.sleep(0.05)
        delay = float(trigger.get("delay", 0))
        end = time.monotonic() + delay
        while time.monotonic() < end and proc.poll() is None:
            time.sleep(0.02)
        return proc.poll() is None

    def finish(self, run, timeout_at: float, sent: int | None = None,
               sent_at: float | None = None) -> dict:  # fmt: skip
        proc = run["proc"]
        token = run["token"]
        hung = None
        limit = timeout_at
        if sent_at is not None and sent in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            limit = min(timeout_at, sent_at + STOP_GRACE_S)
        try:
            proc.wait(timeout=max(0.0, limit - time.monotonic()))
        except subprocess.TimeoutExpired:
            hung = (
                f"did not stop within {STOP_GRACE_S:g} s of {signal.Signals(sent).name}"
                if limit < timeout_at
                else f"timed out after {timeout_at - run['start']:.0f} s"
            )
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            kill_all([proc.pid], token)
            proc.wait()
        elapsed = time.monotonic() - run["start"]
        for f in (run["out"], run["err"]):
            if f is not None:
                f.close()
        # the files stdout and stderr were redirected to are the user's: a command that writes
        # "to /dev/stdout" by replacing the file behind it destroys what the user had there
        replaced = []
        for path, inode in run["inodes"].items():
            try:
                now = os.stat(path).st_ino
            except OSError:
                now = None
            if now != inode:
                stream = "stdout" if path.suffix == ".out" else "stderr"
                replaced.append(f"the file its {stream} was redirected to was replaced (not "
                                "written through)")  # fmt: skip
        for extra in sorted(run["logs"].iterdir()):
            if extra.name.startswith("."):  # a manifest or stage beside the user's log files
                replaced.append(f"{extra.name} written beside the file stdout went to")
                _remove(extra)
        left = wait_for_survivors([proc.pid], token, self.orphan_grace)
        if left:
            kill_all([proc.pid], token)
        return {
            "argv": run["argv"],
            "status": proc.returncode,
            "seconds": round(elapsed, 2),
            "hung": hung,
            "orphans": [f"{pid}: {cmd}" for pid, cmd in left],
            "stdout": self._text(run["out_path"]) if run["out"] is not None else "",
            "stderr": self._text(run["err_path"]),
            "sent": signal.Signals(sent).name if sent else None,
            "redirections": replaced,
        }

    def run_command(self, case: Case, folder: Path, argv, env, mounts, token, tag,
                    with_signal: bool) -> dict:  # fmt: skip
        run = self.launch(case, folder, argv, env, mounts, tag)
        timeout_at = run["start"] + case.timeout * self.timeout_scale
        sent = sent_at = None
        twin_result = None
        if with_signal and case.signal:
            sig = getattr(signal, case.signal["sig"])
            if self.wait_trigger(run, case.signal, folder, timeout_at):
                target = run["proc"].pid
                with contextlib.suppress(ProcessLookupError):
                    if case.signal.get("to") == "group":
                        os.killpg(target, sig)
                    else:
                        os.kill(target, sig)
                sent, sent_at = sig, time.monotonic()
                if case.signal.get("again"):
                    time.sleep(float(case.signal["again"]))
                    with contextlib.suppress(ProcessLookupError):
                        os.killpg(target, sig)
        if with_signal and case.twin:
            self.wait_trigger(run, case.twin, folder, timeout_at)
            twin_run = self.launch(case, folder, case.twin["argv"], env, mounts, tag + "-twin")
            twin_result = self.finish(twin_run, timeout_at)
        result = self.finish(run, timeout_at, sent, sent_at)
        if twin_result is not None:
            result["twin"] = twin_result
        return result

    # -- a whole case ---------------------------------------------------------------------------

    def run_case(self, case: Case) -> dict:
        folder = self.root / "cases" / case.id
        sandbox = self.root / "cases" / f".{case.id}-sandbox"
        for p in (folder, sandbox):
            _remove(p)
        folder.mkdir(parents=True)
        token = f"{case.id}-{os.getpid()}-{time.monotonic_ns()}"
        env = self.env_for(sandbox, case, token)
        rng = random.Random(f"{self.seed}:setup:{case.id}")
        origins: dict[str, str] = {}
        mounts: list = []
        result: dict = {"id": case.id, "family": case.family, "command": case.command,
                        "note": case.note, "categories": {}}  # fmt: skip
        started = time.monotonic()
        try:
            self.apply(folder, STANDARD_SEEDS + case.setup, origins, rng, mounts)
            seeded = snapshot(folder)
            for i, argv in enumerate(case.pre):
                pre = self.run_command(case, folder, argv, env, mounts, token, f"pre{i}", False)
                if pre["status"] != 0 or pre["hung"]:
                    raise SetupError(
                        f"preparatory ballbot {shlex.join(argv)} ended {pre['status']}: "
                        + _tail(pre["stderr"])
                    )
            if case.pre:
                now = snapshot(folder)
                for rel, info in now.items():
                    if seeded.get(rel) != info:
                        origins[rel] = "tool"
            self.apply(folder, case.post, origins, rng, mounts)
        except (SetupError, OSError, ValueError) as exc:
            result["categories"]["setup_failures"] = [str(exc)[:800]]
            result["seconds"] = round(time.monotonic() - started, 2)
            self._cleanup(folder, sandbox, keep=True)
            return result
        before = snapshot(folder)
        devices = _device_state()
        main = self.run_command(case, folder, case.argv, env, mounts, token, "main", True)
        runs = [("main", main)]
        if case.rerun:
            rerun = self.run_command(case, folder, case.argv, env, mounts, token, "rerun", False)
            runs.append(("rerun", rerun))
        after = snapshot(folder)
        result["runs"] = {tag: _brief(r) for tag, r in runs}
        result["seconds"] = round(time.monotonic() - started, 2)
        self.classify(case, folder, before, after, origins, runs, devices, result)
        failed = bool(result["categories"])
        self._cleanup(folder, sandbox, keep=failed and self.keep)
        return result

    def _cleanup(self, folder: Path, sandbox: Path, keep: bool) -> None:
        _remove(sandbox)
        if not keep:
            _remove(folder)

    # -- classification -------------------------------------------------------------------------

    def classify(self, case, folder, before, after, origins, runs, devices, result) -> None:
        cats: dict[str, list[str]] = {}

        def add(category: str, why: str) -> None:
            cats.setdefault(category, []).append(why)

        targets = _targets(case.argv, folder)
        if case.twin:
            targets += _targets(case.twin["argv"], folder)
        final_tag, final = runs[-1]
        killed = [r for _, r in runs if r["sent"] == "SIGKILL"]
        for tag, r in runs:
            outputs_to_check = [r]
            if "twin" in r:
                outputs_to_check.append(r["twin"])
            for i, rr in enumerate(outputs_to_check):
                label = tag if i == 0 else f"{tag} (second command)"
                self._classify_run(case, label, rr, add)
        # the twin's expected status
        if case.twin and "twin" in runs[0][1]:
            t = runs[0][1]["twin"]
            if t["status"] not in case.twin.get("expect", DOCUMENTED_STATUSES) and not t["hung"]:
                add("failed_reruns", f"second command ended {t['status']}, expected "
                    f"{case.twin.get('expect')}: {_tail(t['stderr'])}")  # fmt: skip
        if case.rerun and final_tag == "rerun" and final["status"] != 0 and not final["hung"]:
            add("failed_reruns", f"rerun ended {final['status']}: {_tail(final['stderr'])}")
        # outputs
        if final["status"] == 0 and case.outputs:
            missing = [o for o in case.outputs if not (folder / o).exists()]
            if missing:
                cat = "failed_reruns" if final_tag == "rerun" else "incomplete_outputs"
                add(cat, f"exit 0 without {', '.join(missing)}")
        if case.atomic and case.outputs and not case.rerun:
            there = [o for o in case.outputs if (folder / o).exists()]
            if there and len(there) != len(case.outputs):
                add("incomplete_outputs", f"exit {final['status']} left a partial output: "
                    f"{', '.join(there)} of {', '.join(case.outputs)}")  # fmt: skip
        # files
        for rel, info in before.items():
            origin = _origin(rel, origins)
            allowed = _under(rel, targets)
            now = after.get(rel)
            if origin == "tool" and allowed:
                continue
            if now is None:
                add("lost_files", f"{rel!r} ({origin}'s {info[0]}) vanished")
            elif _changed(info, now):
                add("lost_files", f"{rel!r} ({origin}'s {info[0]}) changed: {_diff(info, now)}")
        for name, state in _device_state().items():
            if state != devices.get(name):
                add("lost_files", f"{name} is no longer the device it was")
                _restore_device(name)
        stages_ok = bool(killed) and not case.rerun  # a killed run may leave its stage
        new = [rel for rel in after if rel not in before]
        stages: list[str] = []
        reported: list[str] = []
        for rel in new:  # sorted: a folder comes before what is in it
            if any(rel.startswith(s + "/") for s in stages + reported):
                continue  # inside a stage, or a stray folder: judged with it
            base = rel.rsplit("/", 1)[-1]
            if base.startswith(".ballbot-partial-") and after[rel][0] == "dir":
                stages.append(rel)
                if not stages_ok and _is_tool_stage(folder / rel):
                    add("stray_files", f"staging folder {rel!r} left behind")
                continue
            if not _under(rel, targets) and not _ancestor(rel, targets, after[rel][0]):
                add("stray_files", f"{rel!r} written outside the targets {sorted(set(targets))}")
                reported.append(rel)
        for rel, info in after.items():
            if info[0] != "file" or not rel.endswith((".json", ".jsonl")):
                continue
            if before.get(rel) == info or info[2] > (32 << 20):
                continue
            problem = strict_problem(folder / rel)
            if problem:
                add("nonstrict_json", f"{rel}: {problem}")
        for category, reasons in cats.items():
            result["categories"][category] = list(dict.fromkeys(reasons))[:12]

    def _classify_run(self, case: Case, tag: str, r: dict, add) -> None:
        text = r["stderr"] + "\n" + r["stdout"]
        status = r["status"]
        sent = getattr(signal, r["sent"]) if r["sent"] else None
        if r["hung"]:
            add("hangs", f"{tag}: {r['hung']}")
        if TRACEBACK_RE.search(text):
            m = TRACEBACK_RE.search(text)
            add("tracebacks", f"{tag}: {_exception_line(text, m.start())}")
        elif status is not None and status < 0:
            if not r["hung"] and -status != sent:
                add("tracebacks", f"{tag}: killed by {_signame(-status)}, which the case did not "
                    "send")  # fmt: skip
        elif status not in DOCUMENTED_STATUSES:
            add("tracebacks", f"{tag}: exit status {status}, not one of {DOCUMENTED_STATUSES}: "
                f"{_tail(r['stderr'])}")  # fmt: skip
        if r["orphans"]:
            add("orphans", f"{tag}: {len(r['orphans'])} left: " + "; ".join(r["orphans"][:4]))
        for why in r.get("redirections", []):
            add("lost_files", f"{tag}: {why}")
        for regex, what in ((WARNING_RE, "a Python warning"), (LOGGING_RE, "a bare logging line"),
                            (RAW_LOG_RE, "a library's raw log line")):  # fmt: skip
            m = regex.search(r["stderr"])
            if m:
                add("unclear_messages", f"{tag}: {what} on stderr: {_line_at(r['stderr'], m.start())}")
        if status == 2 and not r["hung"] and case.stderr != "closed":  # closed: nowhere to say
            where = r["stderr"]
            if not ERROR_LINE_RE.search(where):
                add("unclear_messages", f"{tag}: exit 2 without a 'ballbot: error: …' line: "
                    f"{_tail(where) or '(nothing on stderr)'}")  # fmt: skip


def _signame(n: int) -> str:
    try:
        return signal.Signals(n).name
    except ValueError:
        return f"signal {n}"


def _tail(text: str, lines: int = 3) -> str:
    return " | ".join(line.strip() for line in text.strip().splitlines()[-lines:])[:500]


def _line_at(text: str, pos: int) -> str:
    start = text.rfind("\n", 0, pos) + 1
    end = text.find("\n", pos)
    return text[start : end if end >= 0 else None].strip()[:240]


def _exception_line(text: str, pos: int) -> str:
    """The exception line that ends a traceback starting at ``pos`` (or the line there)."""
    lines = text[pos:].splitlines()
    for line in lines[1:]:
        if line and not line.startswith((" ", "\t", "Traceback", "During handling", "The above")):
            return line.strip()[:300]
    return lines[0][:300] if lines else ""


def _brief(r: dict) -> dict:
    out = {k: r[k] for k in ("argv", "status", "seconds", "hung", "sent")}
    out["stderr_tail"] = "\n".join(r["stderr"].rstrip().splitlines()[-15:])[-3000:]
    out["stdout_tail"] = "\n".join(r["stdout"].rstrip().splitlines()[-5:])[-1000:]
    if r["orphans"]:
        out["orphans"] = r["orphans"]
    if "twin" in r:
        out["twin"] = _brief(r["twin"])
    return out


OUTPUT_FLAGS = ("--out", "--rrd", "--json", "--cache")


def _targets(argv: list[str], folder: Path) -> list[str]:
    """The relative paths (in the case folder) that the command was asked to write."""
    found = []
    args = [str(a) for a in argv]
    for i, a in enumerate(args):
        value = None
        for flag in OUTPUT_FLAGS:
            if a == flag and i + 1 < len(args):
                value = args[i + 1]
            elif a.startswith(flag + "="):
                value = a[len(flag) + 1 :]
        if value is None or not value.strip():
            continue
        file_output = a.startswith(("--rrd", "--json")) or (args[:1] == ["rrd"] and "--out" in a)
        for candidate in (value, os.path.realpath(folder / value)):
            p = Path(candidate)
            if not p.is_absolute():
                p = folder / p
            try:
                rel = os.path.relpath(os.path.normpath(p), folder)
            except ValueError:
                continue
            if not rel.startswith(".."):
                found.append("" if rel == "." else rel)
                if file_output:  # a single file is recorded in its folder's manifest
                    parent = os.path.dirname(rel)
                    found.append(os.path.join(parent, ".ballbot-outputs.json"))
    return found


def _under(rel: str, targets: list[str]) -> bool:
    return any(t == "" or rel == t or rel.startswith(t.rstrip("/") + "/") for t in targets)


def _ancestor(rel: str, targets: list[str], kind: str) -> bool:
    """A new folder on the way to a target (``--out deep/er/out`` makes ``deep``)."""
    return kind == "dir" and any(t.startswith(rel.rstrip("/") + "/") for t in targets)


def _origin(rel: str, origins: dict) -> str:
    if rel in origins:
        return origins[rel]
    best, origin = -1, "user"
    for key, value in origins.items():
        if key.startswith("prefix:"):
            p = key[7:]
            if (rel == p or rel.startswith(p + "/")) and len(p) > best:
                best, origin = len(p), value
    return origin


def _changed(a: tuple, b: tuple) -> bool:
    if a[0] != b[0]:
        return True
    if a[0] == "dir":
        return a[1] != b[1]
    return a != b


def _diff(a: tuple, b: tuple) -> str:
    if a[0] != b[0]:
        return f"a {a[0]} became a {b[0]}"
    if a[1] != b[1]:
        return f"mode {oct(a[1])} -> {oct(b[1])}"
    if a[2] != b[2]:
        return f"size {a[2]} -> {b[2]}"
    return "content"


def _is_tool_stage(path: Path) -> bool:
    return (path / ".ballbot-stage.json").exists() or not any(path.iterdir())


def _device_state() -> dict[str, tuple]:
    out = {}
    for name in ("/dev/null", "/dev/full", "/dev/zero"):
        try:
            st = os.lstat(name)
            out[name] = (stat.S_IFMT(st.st_mode), st.st_rdev)
        except OSError:
            out[name] = None
    return out


def _restore_device(name: str) -> None:
    numbers = {"/dev/null": (1, 3), "/dev/zero": (1, 5), "/dev/full": (1, 7)}[name]
    with contextlib.suppress(OSError):
        if os.path.lexists(name):
            os.unlink(name)
        os.mknod(name, stat.S_IFCHR | 0o666, os.makedev(*numbers))
        os.chmod(name, 0o666)


def _remove(path: Path) -> None:
    if not os.path.lexists(path):
        return
    for root, dirs, _ in os.walk(path):
        for d in dirs:
            with contextlib.suppress(OSError):
                p = os.path.join(root, d)
                if not os.path.islink(p):
                    os.chmod(p, 0o755)
    with contextlib.suppress(OSError):
        os.chmod(path, 0o755)
    if path.is_symlink() or not path.is_dir():
        path.unlink()
    else:
        shutil.rmtree(path, ignore_errors=True)


# -- the whole campaign ---------------------------------------------------------------------------


def select_sample(cases: list[Case], k: int, seed: int) -> list[Case]:
    """A fast deterministic sample: cheap cases only (no minutes-long fixture), spread over the
    families in turn."""
    cheap_fixtures = {"traj", "sweep"}
    pool = [c for c in cases if c.cost <= 5 and not c.signal and not c.twin
            and set(c.needs) <= cheap_fixtures]  # fmt: skip
    by_family: dict[str, list[Case]] = {}
    for c in pool:
        by_family.setdefault(c.family, []).append(c)
    rng = random.Random(f"{seed}:sample")
    for group in by_family.values():
        rng.shuffle(group)
    families = sorted(by_family)
    rng.shuffle(families)
    chosen: list[Case] = []
    while len(chosen) < k and any(by_family.values()):
        for family in families:
            if by_family[family] and len(chosen) < k:
                chosen.append(by_family[family].pop())
    return chosen


def tally(results: list[dict]) -> dict[str, int]:
    counts = {"cases": len(results)}
    for category in CATEGORIES:
        counts[category] = sum(1 for r in results if category in r["categories"])
    return counts


def _order(cases: list[Case]) -> list[Case]:
    """Longest first (a short tail), except that the cases on the minutes-long validate fixture
    wait until it is likely built (a worker would otherwise sit waiting for it)."""

    def key(c: Case) -> float:
        return -(min(c.cost, 15.0) if "validate" in c.needs else c.cost)

    return sorted(cases, key=key)


def run_campaign(cases: list[Case], campaign: Campaign) -> list[dict]:
    order = _order(cases)
    results: list[dict] = []
    done = 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=campaign.jobs) as pool:
        needed = sorted({n for c in cases for n in c.needs}, key=lambda n: n != "validate")
        for name in needed:  # built first, by the first free worker each
            pool.submit(_prefetch, campaign, name)
        futures = {pool.submit(campaign.run_case, c): c for c in order}
        for future in concurrent.futures.as_completed(futures):
            case = futures[future]
            try:
                r = future.result()
            except Exception as exc:  # the campaign's own failure: reported as the case's
                r = {"id": case.id, "family": case.family, "command": case.command,
                     "note": case.note, "categories": {"setup_failures": [
                         f"campaign error: {type(exc).__name__}: {exc}"]}}  # fmt: skip
            r["command_line"] = case.command_line()
            r["env"] = case.env
            r["setup"] = _short_setup(case)
            results.append(r)
            done += 1
            if not campaign.quiet:
                verdict = ", ".join(r["categories"]) or "ok"
                status = "/".join(str(x["status"]) for x in r.get("runs", {}).values())
                with campaign.print_lock:
                    print(f"[{done}/{len(cases)}] {case.id} {status or '-'} "
                          f"{r.get('seconds', 0):.1f}s {verdict}", file=sys.stderr, flush=True)
    results.sort(key=lambda r: r["id"])
    return results


def _prefetch(campaign: Campaign, name: str) -> None:
    with contextlib.suppress(SetupError):  # the cases that need it report the failure
        campaign.fixture(name)


def _short_setup(case: Case) -> list:
    out = []
    for a in [*case.setup, *(["pre", *p] for p in case.pre), *case.post]:
        out.append([str(x)[:120] for x in a])
    return out


def report(results: list[dict], counts: dict, args, wall: float, campaign: Campaign) -> dict:
    failing = [r for r in results if r["categories"]]
    return {
        "seed": args.seed,
        "jobs": args.jobs,
        "wall_time_s": round(wall, 1),
        "ballbot": str(campaign.ballbot),
        "mount_namespaces": campaign.namespaces,
        "documented_statuses": list(DOCUMENTED_STATUSES),
        "tally": counts,
        "failures": failing,
        "cases": [
            {
                "id": r["id"],
                "statuses": [x["status"] for x in r.get("runs", {}).values()],
                "seconds": r.get("seconds"),
                "categories": sorted(r["categories"]),
            }
            for r in results
        ],
    }


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="campaign.py",
        description="Generated robustness cases for every ballbot subcommand and file input, "
        "each run in a subprocess of its own and classified (module docstring). Exit status 0 "
        "when every category is 0.",
    )
    p.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    p.add_argument("--cases", type=int, default=540, help="cases to generate (default 540)")
    p.add_argument("--only", choices=SUBCOMMANDS, help="keep only this subcommand's cases")
    p.add_argument("--sample", type=int, metavar="K", help="a fast deterministic sample of K")
    p.add_argument("--case", action="append", metavar="ID", help="run this case (repeatable)")
    p.add_argument("--jobs", type=int, default=2, help="cases at once (default 2)")
    p.add_argument("--json", type=Path, metavar="OUT", help="write the tally and failures here")
    p.add_argument("--list", action="store_true", help="print the generated cases, run nothing")
    p.add_argument("--workdir", type=Path, help="campaign folder (default: a new temporary one)")
    p.add_argument("--keep", action="store_true", help="keep the folders of failing cases")
    p.add_argument("--ballbot", type=Path, default=DEFAULT_BALLBOT, help="the command to test")
    p.add_argument("--timeout-scale", type=float, default=1.0, help="scale every case timeout")
    p.add_argument("--quiet", action="store_true", help="no line per case")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    gen = Generator(args.seed)
    if args.case:
        cases = []
        for cid in args.case:
            family, _, index = cid.rpartition("-")
            if family not in Generator.FAMILIES or not index.isdigit():
                print(f"campaign.py: error: no case {cid!r}", file=sys.stderr)
                return 2
            cases.append(gen.case(family, int(index)))
    else:
        cases = gen.generate(args.cases)
    if args.only:
        cases = [c for c in cases if c.command == args.only]
    if args.sample:
        cases = select_sample(cases, args.sample, args.seed)
    if args.list:
        for c in cases:
            line = f"{c.id:22s} {c.command_line()}  # {c.note}"
            print(line.replace("\n", "\\n"))
        return 0
    if not args.ballbot.exists():
        print(f"campaign.py: error: {args.ballbot} not found (--ballbot)", file=sys.stderr)
        return 2
    own_tmp = args.workdir is None
    workdir = Path(tempfile.mkdtemp(prefix="ballbot-campaign-")) if own_tmp else args.workdir
    workdir.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    campaign = Campaign(args.ballbot.absolute(), workdir.absolute(), max(1, args.jobs),
                        args.seed, args.quiet, args.keep, args.timeout_scale)  # fmt: skip
    try:
        results = run_campaign(cases, campaign)
    finally:
        if own_tmp and not args.keep:
            _remove(workdir)
    counts = tally(results)
    wall = time.monotonic() - t0
    if args.json:
        data = report(results, counts, args, wall, campaign)
        args.json.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    print(" ".join(f"{k}={v}" for k, v in counts.items()) + f" ({wall:.0f} s)")
    if args.keep:
        print(f"case folders kept in {workdir}", file=sys.stderr)
    return 0 if all(counts[c] == 0 for c in CATEGORIES) else 1


if __name__ == "__main__":
    sys.exit(main())
