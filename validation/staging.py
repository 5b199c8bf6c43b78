"""All-or-nothing output folders: files are written to a hidden staging folder beside the
target and moved into place only when every one of them is complete.

Only this tool's own outputs are ever replaced: each output folder keeps a manifest
(``MANIFEST``) of the names the workbench wrote there. A file or folder of the same name that
the manifest does not list (the user's own ``attitude.png/`` folder, say) is not touched: the
command stops with :class:`OutputConflict` and moves nothing.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from ballbot.model.fileio import alive

MANIFEST = ".ballbot-outputs.json"


class OutputConflict(Exception):
    """An output name is taken by something this tool did not write."""


def _manifest(out: Path) -> set[str]:
    try:
        return set(json.loads((out / MANIFEST).read_text())["names"])
    except (OSError, ValueError, KeyError, TypeError):
        return set()


def check_outputs(out: str | Path, names) -> None:
    """Raise :class:`OutputConflict` if any of ``names`` exists in ``out`` and is not one of this
    tool's previous outputs there (call it before the work, to fail early)."""
    out = Path(out)
    if not out.is_dir():
        return
    ours = _manifest(out)
    taken = sorted(n for n in names if (out / n).exists() or (out / n).is_symlink())
    foreign = [n for n in taken if n not in ours]
    if foreign:
        raise OutputConflict(
            f"{out} already holds {', '.join(foreign)}, which this tool did not write; not "
            "replacing it (choose another --out, or move it away)"
        )


class StagedOutput:
    """Context manager: ``with StagedOutput(out) as stage: write into stage / "name"``.

    On a clean exit every file of the staging folder is renamed into ``out`` (created if
    needed; this tool's own previous outputs of the same name are replaced, anything else
    there is left alone, and a name taken by something else stops it with
    :class:`OutputConflict` before anything is moved). On an exception the staging folder is
    removed and ``out`` is untouched.
    """

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.stage: Path | None = None

    def __enter__(self) -> Path:
        parent = self.out.resolve().parent
        parent.mkdir(parents=True, exist_ok=True)
        for old in parent.glob(f".{self.out.name}.partial-*-*"):
            if not alive(old.name.split(".partial-")[1].split("-")[0]):  # left by a killed run
                shutil.rmtree(old, ignore_errors=True)
        prefix = f".{self.out.name}.partial-{os.getpid()}-"
        self.stage = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
        return self.stage

    def __exit__(self, exc_type, exc, tb) -> bool:
        assert self.stage is not None
        try:
            if exc_type is None:
                names = [item.name for item in sorted(self.stage.iterdir())]
                check_outputs(self.out, names)
                self.out.mkdir(parents=True, exist_ok=True)
                ours = _manifest(self.out) | set(names)
                for name in names:
                    target = self.out / name
                    if target.is_dir() and not target.is_symlink():
                        shutil.rmtree(target)
                    os.replace(self.stage / name, target)
                (self.out / MANIFEST).write_text(json.dumps({"names": sorted(ours)}) + "\n")
        finally:
            shutil.rmtree(self.stage, ignore_errors=True)
        return False
