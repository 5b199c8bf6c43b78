"""All-or-nothing output folders: files are written to a hidden staging folder beside the
target and moved into place only when every one of them is complete."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path


class StagedOutput:
    """Context manager: ``with StagedOutput(out) as stage: write into stage / "name"``.

    On a clean exit every file of the staging folder is renamed into ``out`` (created if
    needed; files of the same name are replaced, others left alone). On an exception the
    staging folder is removed and ``out`` is untouched.
    """

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.stage: Path | None = None

    def __enter__(self) -> Path:
        parent = self.out.resolve().parent
        parent.mkdir(parents=True, exist_ok=True)
        self.stage = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.partial-", dir=parent))
        return self.stage

    def __exit__(self, exc_type, exc, tb) -> bool:
        assert self.stage is not None
        try:
            if exc_type is None:
                self.out.mkdir(parents=True, exist_ok=True)
                for item in sorted(self.stage.iterdir()):
                    target = self.out / item.name
                    if target.is_dir() and not target.is_symlink():
                        shutil.rmtree(target)
                    os.replace(item, target)
        finally:
            shutil.rmtree(self.stage, ignore_errors=True)
        return False
