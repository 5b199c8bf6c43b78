"""All-or-nothing output folders: files are written to a hidden staging folder and moved into
place only when every one of them is complete.

Only this tool's own outputs are ever replaced: each output folder keeps a manifest
(``MANIFEST``) of the files the workbench wrote there, each with its size and modification
time, and of the folders it wrote (a report's ``figures/``) with those of every file in them. A
name that the manifest does not list, or whose file or folder has changed since (the user's own
``attitude.png`` put in its place, a file added to ``figures/``), is not touched: the command
stops with :class:`OutputConflict` and moves nothing. A folder recorded by a manifest of before
this rule (as ``null``) cannot be proved this tool's and is refused likewise.

The staging folder lies inside the output folder when that exists (so the final renames stay
on its filesystem: a mount point works, and a read-only parent does not matter), else beside
it, renamed into place whole. Its name is short and fixed (``.ballbot-partial-PID-XXXX``), so
that a long output name still fits. The staging folder of a killed run is removed by the next
run only if it is provably this tool's: it holds the marker (``STAGE_MARKER``) written at its
creation, naming that very folder with a random token, and its process is gone. A name that
merely looks like a stage (a user's ``.notes.partial-999999-keep/``) is never touched.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import stat
import types
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

from ballbot.model.fileio import (  # noqa: F401 - STAGE_* are part of this module's API
    STAGE_MARKER,
    STAGE_PREFIX,
    NotAFileError,
    atomic_target,
    check_file_target,
    make_stage,
    read_regular,
    remove_stale_stages,
)

fcntl: types.ModuleType | None
try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock
    fcntl = None

MANIFEST = ".ballbot-outputs.json"
MAX_MANIFEST_BYTES = 4 << 20  # a report's manifest is ~2 kB; a figure folder adds ~60 B a file


class OutputConflict(Exception):
    """An output name is taken by something this tool did not write."""


def _fingerprint(path: Path) -> list[int] | dict | None:
    """[size, mtime_ns] of a regular file (not followed through a symlink); for a folder that
    holds regular files only, {"folder": {name: [size, mtime_ns]}}; else None."""
    try:
        st = path.lstat()
    except OSError:
        return None
    if stat.S_ISREG(st.st_mode):
        return [st.st_size, st.st_mtime_ns]
    if not stat.S_ISDIR(st.st_mode):
        return None
    try:
        files = {child.name: _fingerprint(child) for child in path.iterdir()}
    except OSError:
        return None
    if any(not isinstance(f, list) for f in files.values()):
        return None  # a subfolder, link, fifo, …: never written by this tool
    return {"folder": dict(sorted(files.items()))}


def _same(now, recorded) -> bool:
    """A fingerprint against the manifest's (a list from JSON for a file, a dict for a folder;
    None: a name of the first manifest format, trusted as a regular file only)."""
    if recorded is None:
        return isinstance(now, list)
    if isinstance(now, dict):  # JSON gives lists back, so a folder compares as written
        return isinstance(recorded, dict) and recorded.get("folder") == now["folder"]
    return now == recorded


def _manifest(out: Path) -> dict[str, list[int] | dict | None]:
    """name → fingerprint of this tool's files in ``out`` (None: an older manifest's name,
    trusted as a regular file only)."""
    try:  # read back with care: a fifo, /dev/zero or deep nesting there is no manifest
        raw = read_regular(out / MANIFEST, MAX_MANIFEST_BYTES)
        data = json.loads(raw) if raw is not None else {}
    except (OSError, ValueError, RecursionError):  # DamagedFile and bad UTF-8 are ValueErrors
        return {}
    if isinstance(data, dict) and isinstance(data.get("files"), dict):
        return {str(k): v for k, v in data["files"].items()}
    if isinstance(data, dict) and isinstance(data.get("names"), list):  # the first format
        return {str(n): None for n in data["names"]}
    return {}


def _ours(out: Path, name: str, manifest: dict) -> bool:
    if name not in manifest:
        return False
    now = _fingerprint(out / name)
    return now is not None and _same(now, manifest[name])


def check_outputs(out: str | Path, names) -> None:
    """Raise :class:`OutputConflict` if any of ``names`` exists in ``out`` and is not one of this
    tool's previous outputs there, unchanged (call it before the work, to fail early)."""
    out = Path(out)
    if not out.is_dir():
        return
    try:  # the manifest itself: a fifo or device there is refused before anything is moved
        check_file_target(out / MANIFEST)
    except NotAFileError as exc:
        raise OutputConflict(
            f"{exc}: it is not this tool's manifest of {out} (move it away)"
        ) from None
    manifest = _manifest(out)
    taken = sorted(n for n in names if (out / n).exists() or (out / n).is_symlink())
    foreign = [n for n in taken if not _ours(out, n, manifest)]
    if foreign:
        older = [n for n in foreign if n in manifest and manifest[n] is None and (out / n).is_dir()]
        raise OutputConflict(
            f"{out} already holds {', '.join(foreign)}, which this tool did not write (or which "
            "has changed since); not replacing it (choose another --out, or move it away)"
            + (
                f"; {', '.join(older)}: a folder recorded by an older version without its "
                "contents, so it cannot be proved this tool's (move it away once)"
                if older
                else ""
            )
        )


class StagedOutput:
    """Context manager: ``with StagedOutput(out) as stage: write into stage / "name"``.

    On a clean exit every file of the staging folder is renamed into ``out`` (created if
    needed; this tool's own unchanged previous outputs of the same name are replaced, anything
    else there is left alone, and a name taken by something else stops it with
    :class:`OutputConflict` before anything is moved). On an exception the staging folder is
    removed and ``out`` is untouched.
    """

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.stage: Path | None = None

    def __enter__(self) -> Path:
        home = self.out if self.out.is_dir() else self.out.resolve().parent
        home.mkdir(parents=True, exist_ok=True)
        remove_stale_stages(home)
        self.stage = make_stage(home)  # renamed into place whole: it has the user's umask
        return self.stage

    def __exit__(self, exc_type, exc, tb) -> Literal[False]:
        assert self.stage is not None
        try:
            if exc_type is None:
                (self.stage / STAGE_MARKER).unlink()
                names = [item.name for item in sorted(self.stage.iterdir())]
                check_outputs(self.out, names)
                if not self.out.exists() and not self.out.is_symlink():
                    self._write_manifest(self.stage, names, {})
                    os.replace(self.stage, self.out)  # the whole folder at once
                else:
                    manifest = _manifest(self.out)
                    for name in names:
                        old = self.out / name
                        if old.is_dir() and not old.is_symlink():  # ours (checked): into the
                            os.replace(old, self.stage / f".replaced-{name}")  # stage, removed
                        os.replace(self.stage / name, old)
                    self._write_manifest(self.out, names, manifest)
        finally:
            shutil.rmtree(self.stage, ignore_errors=True)
        return False

    @staticmethod
    def _write_manifest(folder: Path, names: list[str], previous: dict) -> None:
        files = {n: v for n, v in previous.items() if (folder / n).exists()}
        files.update({n: _fingerprint(folder / n) for n in names})
        try:  # whole or not at all; a fifo or device in its place is refused, never opened
            with atomic_target(folder / MANIFEST) as tmp:
                tmp.write_text(json.dumps({"files": files}, indent=1) + "\n")
        except NotAFileError as exc:
            raise OutputConflict(
                f"{exc}: it is not this tool's manifest of {folder} (move it away)"
            ) from None


def claim_outputs(out: str | Path, names, exact: bool = True) -> None:
    """Record ``names`` in ``out``'s manifest as this tool's, for files written in place rather
    than staged (a sweep's streamed ``results.jsonl``). ``exact=False`` records the name
    without its size and time: a file that keeps growing, recognised as ours while it is a
    regular file."""
    out = Path(out)
    manifest = _manifest(out)
    for name in names:
        manifest[name] = _fingerprint(out / name) if exact else None
    StagedOutput._write_manifest(out, [], manifest)


def owns_file(path: str | Path) -> bool:
    """Whether ``path`` is a file this tool wrote and nobody changed since: its folder's
    manifest lists it with its size and time (:func:`claim_file`). Content that merely looks
    like an output (a Rerun recording's magic bytes) proves nothing. A symlink is judged by
    the file it leads to (which is what gets replaced)."""
    path = Path(path).resolve()
    return _ours(path.parent, path.name, _manifest(path.parent))


def claim_file(path: str | Path) -> None:
    """Record a single file this tool has just written (``--rrd``, ``rrd --out``) in its
    folder's manifest, so that a later run may replace it (through a symlink: the file it leads
    to, which is what was written)."""
    path = Path(path).resolve()
    claim_outputs(path.parent, [path.name])


LOCK = ".ballbot-lock"


@contextlib.contextmanager
def exclusive(out: str | Path) -> Iterator[None]:
    """Hold ``out``'s lock for a command that writes into it over time (a sweep streams its
    results): a second such command on the same folder stops with :class:`OutputConflict`
    instead of mixing its records in. The lock goes with the process (``flock``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lock = out / LOCK
    try:  # never blocks: a fifo opened without a reader fails at once (ENXIO)
        fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o666)
    except OSError as exc:
        raise OutputConflict(
            f"{lock} is not this tool's lock ({exc.strerror}); move it away"
        ) from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise OutputConflict(f"{lock} is not this tool's lock (not a regular file); move it away")
    try:
        try:
            if fcntl is not None:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputConflict(
                f"{out} is being written by another ballbot command; wait for it or choose "
                "another --out"
            ) from None
        yield
    finally:
        os.close(fd)
