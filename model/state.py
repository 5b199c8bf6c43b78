"""The thesis state vector (3.13) and its named parts.

``x = [p_b(3), P_b(3), q_b(4), L_b(3), p_r(3), P_r(3), q_r(4), L_r(3)]`` (length 26), positions
and momenta in W, quaternions scalar-first (docs/design.md §2). Every simulator reports its state in this
layout; these slices are the only place that knows the indices.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import numpy.typing as npt

STATE_SIZE = 26

P_B = slice(0, 3)  # body COM position in W (m)
MOM_B = slice(3, 6)  # body linear momentum in W (kg m/s)
Q_B = slice(6, 10)  # body orientation, W <- B
ANG_B = slice(10, 13)  # body angular momentum about its COM, in W (kg m²/s)
P_R = slice(13, 16)  # ball centre position in W (m)
MOM_R = slice(16, 19)  # ball linear momentum in W
Q_R = slice(19, 23)  # ball orientation, W <- R
ANG_R = slice(23, 26)  # ball angular momentum about its centre, in W

NAMES = ("p_b", "P_b", "q_b", "L_b", "p_r", "P_r", "q_r", "L_r")
SLICES = (P_B, MOM_B, Q_B, ANG_B, P_R, MOM_R, Q_R, ANG_R)


def real_vector(value: npt.ArrayLike, name: str, size: int | tuple[int, ...]) -> np.ndarray:
    """``value`` as a 1-D float array of one of the lengths ``size``, or ``ValueError`` naming
    ``name``: a complex value is refused (a cast would drop its imaginary part silently), and
    so is any other shape, such as (3, 1) for (3,)."""
    sizes = (size,) if isinstance(size, int) else tuple(size)
    if np.iscomplexobj(value):
        raise ValueError(f"{name} must be real, got a complex value")
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers, got {value!r:.80}") from None
    if v.ndim != 1 or v.shape[0] not in sizes:
        want = " or ".join(f"({n},)" for n in sizes)
        raise ValueError(f"{name} must have shape {want}, got {v.shape}")
    return v


def check_state(x: np.ndarray) -> np.ndarray:
    """Return ``x`` as a real float array of shape (26,), or raise ``ValueError``."""
    return real_vector(x, "thesis state", STATE_SIZE)


def split(x: np.ndarray) -> dict[str, np.ndarray]:
    """The named parts of a state (views into ``x``)."""
    return {name: x[s] for name, s in zip(NAMES, SLICES, strict=True)}


def join(
    p_b: npt.ArrayLike,
    P_b: npt.ArrayLike,
    q_b: npt.ArrayLike,
    L_b: npt.ArrayLike,
    p_r: npt.ArrayLike,
    P_r: npt.ArrayLike,
    q_r: npt.ArrayLike,
    L_r: npt.ArrayLike,
) -> np.ndarray:
    """Assemble a state vector from its parts (thesis (3.13) order)."""
    return np.concatenate([p_b, P_b, q_b, L_b, p_r, P_r, q_r, L_r]).astype(float)


#: The largest fall tilt: at 90 degrees the body lies level with the ball's centre, and beyond it
#: its centre of mass would sink below the ball's and its shell through the floor, which the
#: model (no contact for the body) would not stop. Reaching it is always a fall.
MAX_FALL_TILT_DEG = 90.0
