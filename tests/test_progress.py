"""Progress on stderr (validation/progress.py, tqdm): drawn on a terminal with rate and ETA,
silent when stderr is not a terminal (CI logs, pipes) or when asked to be quiet."""

import os
import pty
import subprocess
import sys

SCRIPT = """
from ballbot.validation.progress import Progress, ProgressBar
bar = ProgressBar("validate (quick)", 3)
for status in ("ok", "fell", "ok"):
    bar.step({"status": status})
bar.close()
p = Progress("mujoco imd/id3d")
for t in (1.0, 2.0, 4.0):
    p(t, 4.0)
"""


def _on_a_terminal(code: str) -> str:
    """Run ``code`` with stderr on a fresh pseudo-terminal (0 x 0, as in CI's ptys). Started by
    subprocess (fork + exec in one step), not os.fork: the suite may have JAX's threads."""
    master, slave = pty.openpty()
    child = subprocess.Popen(
        [sys.executable, "-c", code], stdin=slave, stdout=slave, stderr=slave, close_fds=True
    )
    os.close(slave)
    out = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the child closed the terminal
            break
        if not chunk:
            break
        out += chunk
    os.close(master)
    child.wait(timeout=60)
    return out.decode(errors="replace")


def test_bars_are_drawn_on_a_terminal_with_counts_rate_and_failures():
    text = _on_a_terminal(SCRIPT)
    assert "validate (quick)" in text and "3/3" in text and "failed=1" in text
    assert "run/s" in text  # the rate
    assert "mujoco imd/id3d" in text and "4.0/4 s simulated" in text and "100%" in text


def test_bars_are_silent_off_a_terminal():
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=60, check=True
    )
    assert done.stderr == "" and done.stdout == ""
