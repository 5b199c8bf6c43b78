"""``Trajectory``: the sampled record of one run — the common currency of every engine.

The standalone simulator, the MuJoCo twin and the Rerun viewer all produce or consume this type.
Arrays are sampled at ``times`` (N,); all vectors are in W unless noted.

===============  =========  ===============================================================
field            shape      meaning
===============  =========  ===============================================================
times            (N,)       s
q_b              (N, 4)     body orientation, scalar-first
w_b              (N, 3)     body angular velocity (rad/s)
p_b              (N, 3)     body COM position (m)
p_r              (N, 3)     ball centre position (m)
v_r              (N, 3)     ball centre velocity ṗ_r (m/s)
q_r              (N, 4)     ball orientation
w_r              (N, 3)     ball angular velocity (rad/s)
tau_b            (N, 3)     input torque in B (N m); z = 0 for the IMD
contact_force    (N, 3)     ground reaction force on the ball F_r (N)
reference        (N, 2)     θ_ref (rad)
attitude         (N, 2)     θ, the swing angles of docs/design.md §4 (rad)
yaw              (N,)       ψ, the twist angle, unwrapped (rad)
yaw_rate         (N,)       ψ̇ (rad/s), from q_b and w_b (no numerical differentiation)
residuals        (N, K)     constraint residuals, columns named by ``residual_names``
energy           (N,)       total mechanical energy (J)
metadata         dict       variant, controller, reference, parameters, versions, status, …
===============  =========  ===============================================================

``metadata["status"]`` is ``"ok"`` for a completed run, otherwise the reason it ended early
(``"fell"``, ``"non_finite"``, ``"solver_failure"``) with ``metadata["reason"]`` explaining it.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from . import quaternion as quat
from .fileio import atomic_target

#: metadata entries that readers use, and the JSON types they must have
_TEXT_METADATA = ("engine", "status", "reason", "variant", "implementation")
_GEOMETRY_LENGTHS = {"size": 3, "pos": 3, "quat": 4, "rgba": 4}
_ENGINE_NAME = re.compile(r"[A-Za-z0-9_.-]{1,64}")


def _number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v)


def _metadata_problem(meta: object) -> str | None:
    """What makes a trajectory file's metadata unusable by its readers (None: nothing)."""
    if not isinstance(meta, dict):
        return f"its metadata is {type(meta).__name__}, not an object"
    for key in _TEXT_METADATA:
        if key in meta and not isinstance(meta[key], str):
            return f"metadata {key!r} is {type(meta[key]).__name__}, not text"
    engine = meta.get("engine", "run")
    if not _ENGINE_NAME.fullmatch(engine):  # it names the recording's entities
        return f"metadata 'engine' is {engine[:40]!r}, not a name (letters, digits, '_', '-', '.')"
    params = meta.get("parameters", {})
    if not isinstance(params, dict):
        return f"metadata 'parameters' is {type(params).__name__}, not an object"
    for key in ("r", "l"):
        if key in params and not (_number(params[key]) and params[key] > 0):
            return f"metadata parameter {key!r} is {params[key]!r}, not a positive number"
    geometry = meta.get("geometry") or []
    if not isinstance(geometry, list):
        return f"metadata 'geometry' is {type(geometry).__name__}, not a list"
    for shape in geometry:
        if not isinstance(shape, dict) or not all(
            isinstance(shape.get(k), list)
            and len(shape[k]) >= n
            and all(_number(v) for v in shape[k])
            for k, n in _GEOMETRY_LENGTHS.items()
        ):
            return f"metadata 'geometry' holds {str(shape)[:60]!r}, not a shape"
    return None


ARRAY_FIELDS = (
    "times",
    "q_b",
    "w_b",
    "p_b",
    "p_r",
    "v_r",
    "q_r",
    "w_r",
    "tau_b",
    "contact_force",
    "reference",
    "attitude",
    "yaw",
    "yaw_rate",
    "residuals",
    "energy",
)

FORMAT_VERSION = 1


def attitude_series(q_b: np.ndarray, w_b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(θ (N,2), unwrapped ψ (N,), ψ̇ (N,)) from body quaternions and angular velocities.

    ψ = 2 atan2(q_z, q_w) (docs/design.md §4 twist), so ψ̇ = 2 (q_w q̇_z − q_z q̇_w) / (q_w² + q_z²) with
    q̇ = ½ ω ∘ q (thesis (3.36)).
    """
    # Vectorised form of quaternion.swing_twist and quaternion.rate over all samples (the
    # per-sample loop cost more than a compiled 60 s closed loop).
    q_b = np.asarray(q_b, dtype=float).reshape(-1, 4)
    w_b = np.asarray(w_b, dtype=float).reshape(-1, 3)
    q = q_b / np.linalg.norm(q_b, axis=1)[:, None]
    w, x, y, z = q.T
    psi = 2.0 * np.arctan2(z, w)
    psi = (psi + np.pi) % (2.0 * np.pi) - np.pi
    zb0, zb1, zb2 = quat.to_matrices(q)[:, :, 2].T  # body z in W
    horizontal = np.hypot(zb0, zb1)
    tilt = np.arctan2(horizontal, zb2)
    upright = horizontal < 1e-300
    scale = np.divide(tilt, horizontal, out=np.zeros_like(tilt), where=~upright)
    theta = np.column_stack([-zb1 * scale, zb0 * scale])
    # q̇ = ½ [0, ω] ∘ q: only its w and z components enter ψ̇
    dq0 = 0.5 * (-w_b[:, 0] * x - w_b[:, 1] * y - w_b[:, 2] * z)
    dq3 = 0.5 * (w_b[:, 2] * w + w_b[:, 0] * y - w_b[:, 1] * x)
    psi_dot = 2.0 * (w * dq3 - z * dq0) / (w**2 + z**2)
    return theta, np.unwrap(psi), psi_dot


#: the largest time a record may hold (s): 31 years; Rerun's time line counts nanoseconds in 64 bits
MAX_TIME_S = 1e9


@dataclass
class Trajectory:
    """Sampled run record; see the module docstring for the fields."""

    times: np.ndarray
    q_b: np.ndarray
    w_b: np.ndarray
    p_b: np.ndarray
    p_r: np.ndarray
    v_r: np.ndarray
    q_r: np.ndarray
    w_r: np.ndarray
    tau_b: np.ndarray
    contact_force: np.ndarray
    reference: np.ndarray
    attitude: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    residuals: np.ndarray
    energy: np.ndarray
    residual_names: tuple[str, ...] = ()
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.times)
        widths = {"q_b": 4, "q_r": 4, "reference": 2, "attitude": 2}
        for name in ARRAY_FIELDS:
            raw = np.asarray(getattr(self, name))
            if np.iscomplexobj(raw):  # a cast would drop the imaginary part with a warning
                raise ValueError(f"Trajectory.{name} is complex")
            value = raw.astype(float)
            setattr(self, name, value)
            if len(value) != n:
                raise ValueError(f"Trajectory.{name} has {len(value)} samples, times has {n}")
            if name in ("times", "yaw", "yaw_rate", "energy"):
                expected: tuple[int, ...] = (n,)
            elif name == "residuals":
                expected = (n, len(self.residual_names))
            else:
                expected = (n, widths.get(name, 3))
            if value.shape != expected:
                raise ValueError(f"Trajectory.{name} must have shape {expected}, got {value.shape}")
        t = self.times
        if len(t) and not (np.all(np.isfinite(t)) and np.all(np.abs(t) <= MAX_TIME_S)):
            raise ValueError(f"Trajectory.times must be finite and within ±{MAX_TIME_S:g} s")
        if np.any(np.diff(t) < 0):
            raise ValueError("Trajectory.times must not decrease")
        self.residual_names = tuple(self.residual_names)

    # -- convenience -----------------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.times)

    @property
    def status(self) -> str:
        status: str = self.metadata.get("status", "ok")
        return status

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def max_residual(self) -> np.ndarray:
        """Largest constraint residual per sample (N,)."""
        if self.residuals.shape[1] == 0:
            return np.zeros(len(self))
        largest: np.ndarray = self.residuals.max(axis=1)
        return largest

    @property
    def attitude_error(self) -> np.ndarray:
        """θ_ref − θ (N, 2), rad."""
        error: np.ndarray = self.reference - self.attitude
        return error

    def residual(self, name: str) -> np.ndarray:
        """One named residual column (N,)."""
        return self.residuals[:, self.residual_names.index(name)]

    # -- files -----------------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write a ``.npz`` atomically (temporary file in the same folder, then rename)."""
        path = Path(path)
        arrays = {name: getattr(self, name) for name in ARRAY_FIELDS}
        arrays["residual_names"] = np.array(self.residual_names, dtype=str)
        meta = {"format_version": FORMAT_VERSION, **self.metadata}
        arrays["metadata_json"] = np.array(json.dumps(meta, default=_json_default))
        with atomic_target(path) as tmp, open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a file written by :meth:`save`; raises ``ValueError`` for a file that is not one."""
        path = Path(path)
        if path.exists() and not path.is_file():  # a fifo would block, a device never end
            raise ValueError(f"{path}: not a regular file")
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [n for n in (*ARRAY_FIELDS, "metadata_json") if n not in data.files]
                if missing:
                    raise ValueError(
                        f"{path}: not a ballbot trajectory (missing {', '.join(missing)})"
                    )
                arrays = {name: data[name] for name in ARRAY_FIELDS}
                names = tuple(str(s) for s in data["residual_names"])
                meta = json.loads(str(data["metadata_json"]))
        except (OSError, EOFError) as exc:
            raise ValueError(f"{path}: cannot read trajectory ({exc})") from None
        except Exception as exc:  # zipfile.BadZipFile, pickle refusal, JSON errors
            if isinstance(exc, ValueError) and str(exc).startswith(str(path)):
                raise
            raise ValueError(f"{path}: not a ballbot trajectory file ({exc})") from None
        problem = _metadata_problem(meta) or (
            f"times has shape {np.shape(arrays['times'])}, not (N,)"
            if np.ndim(arrays["times"]) != 1
            else None
        )
        if problem:
            raise ValueError(f"{path}: not a ballbot trajectory ({problem})")
        try:
            return cls(**arrays, residual_names=names, metadata=meta)
        except (TypeError, ValueError) as exc:  # shapes that do not fit together
            raise ValueError(f"{path}: not a ballbot trajectory ({exc})") from None

    @classmethod
    def concatenate(
        cls, parts: list[Trajectory], metadata: dict[str, Any] | None = None
    ) -> Trajectory:
        """One trajectory from consecutive parts (e.g. the chunks a live run streamed)."""
        if not parts:
            raise ValueError("nothing to concatenate")
        names = parts[0].residual_names
        if any(p.residual_names != names for p in parts):
            raise ValueError("parts have different residual columns")
        kw = {name: np.concatenate([getattr(p, name) for p in parts]) for name in ARRAY_FIELDS}
        # ψ is unwrapped per part: re-unwrap across the joins
        kw["yaw"] = np.unwrap(kw["yaw"])
        meta = dict(parts[-1].metadata if metadata is None else metadata)
        return cls(**kw, residual_names=names, metadata=meta)

    def slice(self, start: int, stop: int | None = None) -> Trajectory:
        """Samples [start, stop) as a new trajectory (same metadata)."""
        kw = {name: getattr(self, name)[start:stop] for name in ARRAY_FIELDS}
        return Trajectory(**kw, residual_names=self.residual_names, metadata=dict(self.metadata))


def _json_default(obj: object) -> object:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def field_names() -> tuple[str, ...]:
    return tuple(f.name for f in fields(Trajectory))
