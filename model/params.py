"""Physical parameters of the ballbot (thesis Table 3.3; docs/design.md §2, §3).

``BallbotParams`` is a frozen, validated dataclass. ``BallbotParams.thesis()`` returns Table 3.3
with the damping default of erratum E6; ``BallbotParams.from_toml(path)`` reads a parameter file
whose keys are the field names (any subset; the rest are the thesis values)::

    # my_robot.toml
    m_b = 51.66            # kg
    I_b = [12.59, 12.48, 0.66]   # kg m², principal moments in B
    D_v = 0.5              # N m s/rad

An invalid value raises :class:`ParameterError` (a ``ValueError``) naming the field.

Shipped parameter sets (``model/robots/NAME.toml``, package data): :func:`robot_names` lists
them, ``BallbotParams.named(NAME)`` loads one and :func:`provenance` returns its ``[provenance]``
table (source, table or page, a note per value, which values are assumed or unknown and why).
:func:`resolve_params` is what ``--params NAME|FILE.toml`` does: an existing path is a file,
anything else must be a shipped name.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import math
import reprlib
import stat
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

GRAVITY = 9.81  # m/s², thesis/docs/design.md §2

# Erratum E6: the thesis gives no value for the ball–ground viscous damping D_v. 0.5 N·m·s/rad is
# small, as the thesis's remark on 1.838 (calculated, no damping) vs 1.832 m/s (simulated) implies.
DEFAULT_DAMPING = 0.5  # N m s / rad


#: a parameter file is a few lines; anything far larger is not one
MAX_FILE_BYTES = 1_000_000

#: the table of a parameter file that holds where its values come from (not parameters)
PROVENANCE_KEY = "provenance"
#: the table of a parameter file that describes its drive (model/drive.py; not parameters)
DRIVE_KEY = "drive"

_REPR = reprlib.Repr()
_REPR.maxlist = _REPR.maxtuple = 6
_REPR.maxstring = _REPR.maxother = 60


def _short(value: object) -> str:
    """``repr(value)``, shortened: a million-element array in a message helps nobody."""
    return _REPR.repr(value)


class ParameterError(ValueError):
    """A parameter is missing, malformed or physically invalid; the message names the field."""


#: every positive parameter (SI units) must lie in this range: it spans robots from a
#: millimetre to a kilometre and from a milligram to a thousand tonnes, far beyond any ballbot,
#: while keeping the model's solves well away from overflow and underflow (outside it, e.g.
#: m_b = 1e20 or g = 1e12, the constraint solve becomes singular mid-run)
PLAUSIBLE = (1e-6, 1e6)


def _finite(name: str, value: object) -> float:
    """``value`` as a finite float, or a ParameterError naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{name} must be a number, got {_short(value)}")
    try:
        value = float(value)
    except OverflowError:
        raise ParameterError(
            f"{name} must be finite, got an integer of {len(str(value))} digits"
        ) from None
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite, got {value}")
    return value


def _positive_finite(name: str, value: float) -> float:
    value = _finite(name, value)
    if value <= 0.0:
        raise ParameterError(f"{name} must be positive, got {value}")
    low, high = PLAUSIBLE
    if not low <= value <= high:
        raise ParameterError(
            f"{name} = {value:g} is outside the range {low:g} to {high:g} (SI units) that the "
            "model handles"
        )
    return value


@dataclass(frozen=True)
class BallbotParams:
    """Ballbot parameters in SI units (thesis Tables 3.1, 3.3).

    Attributes:
        m_b: body mass (kg).
        I_b: principal moments of inertia of the body about its COM, in B (kg m²); B's axes are
            taken to be principal axes (thesis Table 3.3 gives only diagonal entries).
        m_r: ball mass (kg).
        I_r: ball moment of inertia about its centre (kg m², isotropic sphere). The thesis value
            0.018 is a hollow-sphere value, 2/3 m r² = 0.0183 (erratum E7).
        l: distance from the ball centre to the body COM (m).
        r: ball radius (m).
        D_v: viscous ball–ground damping on the ball's horizontal angular velocity (N m s/rad),
            thesis (3.39) with errata E3, E6.
        g: gravitational acceleration (m/s²).
    """

    m_b: float = 51.66
    I_b: tuple[float, float, float] = (12.59, 12.48, 0.66)
    m_r: float = 2.44
    I_r: float = 0.018
    l: float = 0.69
    r: float = 0.106
    D_v: float = DEFAULT_DAMPING
    g: float = GRAVITY
    # None only until __post_init__ sets it (a frozen dataclass's derived field)
    _arrays: dict[str, np.ndarray] = field(default=None, init=False, repr=False, compare=False)  # type: ignore[arg-type]

    def __post_init__(self) -> None:
        for name in ("m_b", "m_r", "I_r", "l", "r", "g"):
            object.__setattr__(self, name, _positive_finite(name, getattr(self, name)))
        d = _finite("D_v", self.D_v)
        if d < 0.0 or d > PLAUSIBLE[1]:
            raise ParameterError(
                f"D_v must be finite, non-negative and at most {PLAUSIBLE[1]:g}, got {d:g}"
            )
        object.__setattr__(self, "D_v", d)
        inertia = self.I_b
        if isinstance(inertia, (str, bytes)) or np.ndim(inertia) != 1 or len(inertia) != 3:
            raise ParameterError(
                f"I_b must be three principal moments [Ixx, Iyy, Izz], got {_short(inertia)}"
            )
        moments = tuple(_positive_finite(f"I_b[{i}]", v) for i, v in enumerate(inertia))
        a, b, c = moments
        # Triangle inequality of a physical rigid body (docs/design.md §3); a little slack for round-off.
        slack = 1e-12 * (a + b + c)
        if a + b < c - slack or b + c < a - slack or a + c < b - slack:
            raise ParameterError(
                f"I_b = {list(moments)} violates the triangle inequality "
                "(each principal moment must not exceed the sum of the other two)"
            )
        object.__setattr__(self, "I_b", moments)
        # A ball of mass m_r within radius r: I = (2/3) ∫ ρ |x|² dV <= (2/3) m_r r², the thin
        # hollow sphere's (all its mass at r); no rigid ball can have more.
        shell = 2.0 / 3.0 * self.m_r * self.r**2
        if self.I_r > shell * (1.0 + 1e-12):
            raise ParameterError(
                f"I_r = {self.I_r:g} kg m² exceeds 2/3 m_r r² = {shell:g} kg m², the thin hollow "
                "sphere's, the most a ball of mass m_r and radius r can have"
            )
        object.__setattr__(self, "_arrays", {"I_b": np.diag(moments)})

    # -- constructors -------------------------------------------------------------------------

    @classmethod
    def thesis(cls) -> BallbotParams:
        """Table 3.3 of the thesis, g = 9.81, D_v = 0.5 (erratum E6)."""
        return cls()

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], source: str = "parameters") -> BallbotParams:
        """Build from a mapping of field names (any subset); unknown keys are an error."""
        names = [f.name for f in dataclasses.fields(cls) if f.init]
        if not isinstance(data, Mapping):
            raise ParameterError(
                f"{source}: parameters must be a table of name = value, got {type(data).__name__}"
            )
        odd = [key for key in data if not isinstance(key, str)]
        if odd:
            raise ParameterError(f"{source}: parameter names must be strings, got {odd[0]!r}")
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise ParameterError(
                f"{source}: unknown parameter(s) {', '.join(unknown)}; known: {', '.join(names)}"
            )
        values = dict(data)
        if "I_b" in values and isinstance(values["I_b"], list):
            values["I_b"] = tuple(values["I_b"])
        try:
            return cls(**values)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None

    def with_overrides(
        self, overrides: Mapping[str, Any], source: str = "parameters"
    ) -> BallbotParams:
        """These parameters with the fields of ``overrides`` replaced, validated as
        :meth:`from_mapping` validates."""
        return type(self).from_mapping({**self.to_dict(), **overrides}, source)

    @classmethod
    def from_toml(cls, path: str | Path) -> BallbotParams:
        """Read a TOML parameter file (keys = field names; missing ones take the thesis value)."""
        data = _file_data(Path(path))
        return cls.from_mapping(_without_provenance(data, str(path)), source=str(path))

    @classmethod
    def named(cls, name: str) -> BallbotParams:
        """The shipped parameter set ``name`` (:func:`robot_names`), e.g. ``"kugle"``."""
        data = _parse_toml(_robot_text(name), f"parameter set {name}")
        return cls.from_mapping(
            _without_provenance(data, f"parameter set {name}"), source=f"parameter set {name}"
        )

    # -- views ---------------------------------------------------------------------------------

    def to_dict(self) -> dict[str, float | list[float]]:
        """Plain mapping of the fields (JSON/TOML friendly)."""
        return {
            "m_b": self.m_b,
            "I_b": list(self.I_b),
            "m_r": self.m_r,
            "I_r": self.I_r,
            "l": self.l,
            "r": self.r,
            "D_v": self.D_v,
            "g": self.g,
        }

    def to_toml(self) -> str:
        """TOML text that :meth:`from_toml` reads back to an equal object."""
        lines = []
        for key, value in self.to_dict().items():
            if isinstance(value, list):
                lines.append(f"{key} = [{', '.join(repr(float(v)) for v in value)}]")
            else:
                lines.append(f"{key} = {float(value)!r}")
        return "\n".join(lines) + "\n"

    @property
    def inertia_body(self) -> np.ndarray:
        """I_b as a 3×3 matrix in B (kg m²)."""
        return self._arrays["I_b"]

    @property
    def total_mass(self) -> float:
        return self.m_b + self.m_r


# -- file contents and shipped parameter sets ------------------------------------------------------


def _file_data(path: Path) -> dict[str, Any]:
    """The TOML of a parameter file: a regular UTF-8 file of at most MAX_FILE_BYTES."""
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):  # a fifo would block, /dev/zero never end
            raise ParameterError(f"parameter file {path} is not a regular file")
        if st.st_size > MAX_FILE_BYTES:
            raise ParameterError(
                f"parameter file {path} holds {st.st_size} bytes (at most {MAX_FILE_BYTES})"
            )
        text = path.read_text(encoding="utf-8").removeprefix("\ufeff")  # a BOM is no key
    except OSError as exc:
        raise ParameterError(f"cannot read parameter file {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ParameterError(
            f"{path}: not a UTF-8 text file (byte {exc.start}: {exc.reason})"
        ) from None
    return _parse_toml(text, str(path))


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{source}: not valid TOML ({exc})") from None
    except RecursionError:
        raise ParameterError(f"{source}: not valid TOML (nested too deeply)") from None


def _without_provenance(data: dict[str, Any], source: str) -> dict[str, Any]:
    """``data`` without its ``[provenance]`` and ``[drive]`` tables (each must be a table if
    present): what is left are the parameters."""
    for key, what in ((PROVENANCE_KEY, "notes on where the values come from"),
                      (DRIVE_KEY, "the drive's geometry (model/drive.py)")):  # fmt: skip
        if key in data and not isinstance(data[key], Mapping):
            raise ParameterError(
                f"{source}: {key} must be a table ([{key}]) of {what}, got {_short(data[key])}"
            )
    return {k: v for k, v in data.items() if k not in (PROVENANCE_KEY, DRIVE_KEY)}


def _robots_folder() -> Traversable:
    return importlib.resources.files("ballbot.model") / "robots"


def robot_names() -> tuple[str, ...]:
    """The names of the shipped parameter sets (``model/robots/*.toml``), sorted."""
    return tuple(
        sorted(
            f.name.removesuffix(".toml")
            for f in _robots_folder().iterdir()
            if f.name.endswith(".toml")
        )
    )


def _robot_text(name: str) -> str:
    if name not in robot_names():
        raise ParameterError(
            f"no parameter set named {_short(name)}; known: {', '.join(robot_names())}"
        )
    return (_robots_folder() / f"{name}.toml").read_text(encoding="utf-8")


def provenance(name: str) -> dict[str, Any]:
    """The ``[provenance]`` table of the shipped set ``name``: ``source``, ``table_or_page``,
    ``actuation``, ``values`` (a note per parameter), ``assumed`` and ``unknown`` (parameter
    names) with a reason for each in ``reasons``."""
    data = _parse_toml(_robot_text(name), f"parameter set {name}")
    return dict(data.get(PROVENANCE_KEY, {}))


def drive_table(spec: str | Path | None) -> tuple[dict[str, Any] | None, str]:
    """The ``[drive]`` table of what ``--params SPEC`` names (:func:`resolve_params`'s rule: an
    existing path is a file, else a shipped set; None: the thesis's set), or None when it
    records no drive; and the source's label. The file's parameters are checked as they are
    for ``--params``."""
    spec = "thesis" if spec is None else spec
    path = Path(spec)
    if path.exists() or path.is_symlink():
        data, label = _file_data(path), str(path)
    else:
        data, label = _parse_toml(_robot_text(str(spec)), f"parameter set {spec}"), str(spec)
    BallbotParams.from_mapping(_without_provenance(data, label), source=label)
    table = data.get(DRIVE_KEY)
    return (dict(table) if isinstance(table, Mapping) else None), label


def resolve_params(spec: str | Path) -> tuple[BallbotParams, str]:
    """What ``--params SPEC`` means: (parameters, label).

    An existing path is a parameter file (label: the path): a path always wins, so a file in
    the current folder named exactly like a shipped set (``kugle``, no suffix) is read instead
    of the set (the command line says so on stderr; :func:`shadowed_set` tells). Otherwise
    ``spec`` must be a shipped set's name (label: the name). Anything else is a
    :class:`ParameterError` that lists the known names.
    """
    path = Path(spec)
    if path.exists() or path.is_symlink():
        # a file named like a set is labelled as the file it is, not as the set
        label = f"./{path}" if str(path) in robot_names() else str(path)
        return BallbotParams.from_toml(path), label
    name = str(spec)
    if name in robot_names():
        return BallbotParams.named(name), name
    raise ParameterError(
        f"--params {_short(name)}: no such file, and not a shipped parameter set "
        f"(known: {', '.join(robot_names())})"
    )


def shadowed_set(spec: str | Path) -> str | None:
    """The shipped set that the existing file ``spec`` hides from ``--params`` (None: none)."""
    name = str(spec)
    return name if name in robot_names() and Path(spec).exists() else None
