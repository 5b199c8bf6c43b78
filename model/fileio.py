"""Write files all-or-nothing: to a temporary name on the same filesystem, renamed when
complete; and the staging folders whose marker proves them this tool's."""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path


class NotAFileError(OSError):
    """The target exists and is not a regular file: a device, fifo, socket or folder."""


def existing_target(path: str | Path, noun: str = "file") -> os.stat_result | None:
    """The status of an output target ``path`` (followed through a symlink), None when there
    is nothing there yet; :class:`NotAFileError` when nothing can be written there: a parent
    of it is a file, or it is a dangling symlink (the link is the user's, not ours)."""
    path = Path(path)
    try:
        st = path.lstat()
    except FileNotFoundError:
        return None
    except NotADirectoryError:  # a parent is a file: nothing can be written there
        raise NotAFileError(f"{path}: a parent of it is a file, not a folder") from None
    if stat.S_ISLNK(st.st_mode):
        try:
            st = path.stat()
        except FileNotFoundError:
            raise NotAFileError(
                f"{path} is a symlink to a missing {noun} ({os.readlink(path)}); not replacing "
                "the link"
            ) from None
    return st


def _process_stream(path: Path) -> str | None:
    """The /proc or /dev/fd link that ``path`` is or leads through (``/dev/stdout`` →
    ``/proc/self/fd/1``), else None. Such a name stands for an open file of a process: the
    rename of an all-or-nothing write would replace the file a shell redirected there instead
    of writing through it."""
    here = Path(os.path.abspath(path))
    for _ in range(40):  # the kernel's own limit on a chain of links
        if here.parts[1:2] == ("proc",) or here.parts[1:3] == ("dev", "fd"):
            return str(here)
        if not here.is_symlink():
            return None
        here = Path(os.path.abspath(here.parent / os.readlink(here)))
    return None


def check_file_target(path: str | Path) -> None:
    """Raise :class:`NotAFileError` when ``path`` exists (as itself, not through a symlink) and
    is not a regular file: writing "into" ``/dev/null``, a fifo or a folder must not replace it
    (and, as :func:`existing_target`, when nothing can be written there)."""
    if stream := _process_stream(Path(path)):
        raise NotAFileError(
            f"{path} is a process's open file ({stream}), not a file name: a replacement would "
            "not reach what it leads to; give a file name"
        )
    st = existing_target(path)
    if st is None:
        return
    if not stat.S_ISREG(st.st_mode):
        kind = (
            "a folder"
            if stat.S_ISDIR(st.st_mode)
            else "a device"
            if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
            else "a fifo"
            if stat.S_ISFIFO(st.st_mode)
            else "a socket"
            if stat.S_ISSOCK(st.st_mode)
            else "not a regular file"
        )
        raise NotAFileError(f"{path} exists and is {kind}; not writing over it")


def current_umask() -> int:
    """The process's umask (reading it means setting it: set back at once)."""
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _followed(path: Path) -> Path:
    """``path``, or where it links to when it is a symlink to an existing file: the file is
    replaced and the user's link stays a link."""
    return path.resolve() if path.is_symlink() and path.exists() else path


def alive(pid: str) -> bool:
    """Whether the process ``pid`` (from a temporary file's or folder's name) still runs; a
    name that holds no pid is not ours to judge (True: leave it)."""
    if not pid.isdigit():
        return True
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


#: A staging folder's name starts so; it is this tool's only if it holds ``STAGE_MARKER``.
STAGE_PREFIX = ".ballbot-partial-"
STAGE_MARKER = ".ballbot-stage.json"  # inside a staging folder: {"stage": its name, "pid", "token"}


def make_stage(home: Path) -> Path:
    """A new staging folder in ``home`` (``.ballbot-partial-PID-XXXX``, the user's umask), with
    the marker that proves it this tool's: its own name, this pid and a random token."""
    import json
    import secrets

    stage = Path(tempfile.mkdtemp(prefix=f"{STAGE_PREFIX}{os.getpid()}-", dir=home))
    os.chmod(stage, 0o777 & ~current_umask())  # mkdtemp makes 0700
    marker = {"stage": stage.name, "pid": os.getpid(), "token": secrets.token_hex(16)}
    (stage / STAGE_MARKER).write_text(json.dumps(marker))
    return stage


def stage_owner(folder: Path) -> str | None:
    """The pid recorded in a staging folder's marker, if the folder is provably one of this
    tool's stages (a real folder, not a link, whose regular marker file names it); else None."""
    import json

    if folder.is_symlink() or not folder.is_dir():
        return None
    marker = folder / STAGE_MARKER
    try:
        if not stat.S_ISREG(marker.lstat().st_mode) or marker.lstat().st_size > 4096:
            return None
        data = json.loads(marker.read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict) or data.get("stage") != folder.name:
        return None
    token, pid = data.get("token"), data.get("pid")
    if not (isinstance(token, str) and len(token) == 32 and isinstance(pid, int)):
        return None
    return str(pid)


def remove_stale_stages(home: Path) -> None:
    """Remove the staging folders in ``home`` left by killed runs of this tool: only those whose
    marker proves them ours and whose process is gone (a name alone proves nothing)."""
    import shutil

    with os.scandir(home) as entries:  # plain string tests: no pattern cache grows
        candidates = [Path(e.path) for e in entries if e.name.startswith(STAGE_PREFIX)]
    for old in candidates:
        pid = stage_owner(old)
        if pid is not None and not alive(pid):
            shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def atomic_target(path: str | Path, tidy: bool = True) -> Iterator[Path]:
    """Yield a temporary path; on success it becomes ``path`` (usual file mode), on an exception
    it is removed and ``path`` is untouched. A ``path`` that exists and is not a regular file (a
    device, fifo, socket or folder) or is a dangling symlink is refused with
    :class:`NotAFileError`, before and again just before the rename; a symlink to a file is
    followed.

    ``tidy`` (default): the temporary lies in a staging folder of its own beside ``path``
    (:func:`make_stage`), so that what a killed process leaves is provably this tool's and the
    next write removes it (:func:`remove_stale_stages`); a user's file whose name merely looks
    like a temporary is never touched. Caches, which write many files into one folder of their
    own, pass False: a plain hidden temporary beside ``path``, never cleaned up by name."""
    import shutil

    path = Path(path)
    check_file_target(path)
    path = _followed(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    stage = None
    if tidy:
        remove_stale_stages(path.parent)
        stage = make_stage(path.parent)
        tmp = stage / path.name[:64]
    else:
        fd, name = tempfile.mkstemp(prefix=f".{path.name[:64]}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
        tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp creates 0600
        check_file_target(path)  # it may have appeared meanwhile
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)


class DamagedFile(ValueError):
    """A file this tool reads back (a cache entry, a manifest) that is not what it wrote."""


def read_regular(path: Path, limit: int) -> bytes | None:
    """The bytes of a regular file of at most ``limit`` bytes (None: there is none), read
    without following a link and without blocking (a fifo, a device or a link to /dev/zero in
    its place is :class:`DamagedFile`, never opened for reading)."""
    try:
        st = path.lstat()
    except FileNotFoundError:
        return None
    if not stat.S_ISREG(st.st_mode):
        raise DamagedFile("is not a regular file")
    if st.st_size > limit:
        raise DamagedFile(f"has {st.st_size} bytes, more than it can have ({limit})")
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise DamagedFile("is not a regular file")
        chunks, size = [], 0
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
            size += len(chunk)
            if size > limit:
                raise DamagedFile(f"has more than {limit} bytes")
    finally:
        os.close(fd)
    return b"".join(chunks)


def strict_json(obj: object, indent: int | None = 1, note_nulls: bool = False) -> str:
    """``obj`` as strict JSON: non-finite floats (NaN, ±inf, which ``json`` would write as the
    non-standard NaN/Infinity) become null. With ``note_nulls`` (``obj`` a dict), the reason for
    each such null is recorded under ``"nulls"``: {"path.to.key": "NaN" | "Infinity" |
    "-Infinity"} — NaN where a value is undefined (e.g. a quality measure of a run that fell),
    ±Infinity where it is unbounded (e.g. the radius of a straight path)."""
    import json
    import math

    nulls: dict[str, str] = {}

    def clean(value: object, where: str) -> object:
        if isinstance(value, float) and not math.isfinite(value):
            nulls[where] = (
                "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
            )
            return None
        if isinstance(value, dict):
            return {k: clean(v, f"{where}.{k}" if where else str(k)) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [clean(v, f"{where}[{i}]") for i, v in enumerate(value)]
        return value

    out = clean(obj, "")
    if note_nulls and isinstance(out, dict) and nulls:
        out = {**out, "nulls": nulls}
    return json.dumps(out, indent=indent, allow_nan=False) + "\n"
