"""Progress on stderr, one library for all of it: tqdm (well kept, rate and ETA built in, and
silent when stderr is not a terminal). Two shapes: runs done of a batch of scenarios
(:class:`ProgressBar`) and the simulated seconds of one run (:class:`Progress`)."""

from __future__ import annotations

import shutil
from typing import Any

from tqdm import tqdm


def _bar(**kw) -> tqdm:
    # a terminal that reports no size (a bare pty: 0 x 0) would make tqdm hide the bar (it
    # hides bars below the screen's last row): take a 100 x 20 screen then
    size = shutil.get_terminal_size((100, 20))
    return tqdm(ncols=size.columns or 100, nrows=size.lines or 20, leave=True, **kw)


class ProgressBar:
    """Runs done of a batch of scenarios on stderr, with rate and ETA and the failures so far
    (tqdm: a well-kept progress library; silent when stderr is not a terminal or ``quiet``)."""

    def __init__(self, label: str, total: int, done: int = 0, quiet: bool = False) -> None:
        self.failed = 0
        self.done = done  # counted here: a disabled tqdm bar counts nothing
        self.bar = _bar(
            total=total,
            initial=done,
            desc=label,
            unit="run",
            disable=True if quiet or total == 0 else None,  # None: off when not a terminal
        )

    def step(self, result: dict) -> None:
        self.done += 1
        if result.get("status") != "ok":
            self.failed += 1
            self.bar.set_postfix(failed=self.failed, refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


class Progress:
    """Simulated seconds of one run on stderr, with rate and ETA (as the scenario batches'
    ProgressBar; silent when stderr is not a terminal or when not ``enabled``). Called by the
    simulators as ``progress(done_s, total_s)``; closes itself at the end."""

    def __init__(self, label: str, enabled: bool = True) -> None:
        self.label = label
        self.enabled = enabled
        self.bar: Any = None  # a tqdm bar, made on the first call (when the total is known)

    def __call__(self, done: float, total: float) -> None:
        if self.bar is None:
            self.bar = _bar(
                total=float(total),
                desc=self.label,
                unit=" s",
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:g} s simulated "
                "[{elapsed}<{remaining}, {rate_fmt}]",
                disable=None if self.enabled else True,
            )
        self.bar.n = min(float(done), float(total))
        self.bar.refresh()
        if done >= total:
            self.bar.close()
