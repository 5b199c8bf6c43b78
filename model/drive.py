"""The drive between body and ball: omniwheels or the inverse mouse-ball drive's rollers, as a
layer over the thesis model (docs/design.md §3.1).

The thesis applies an ideal torque τ_b between body and ball. A real ballbot applies it through
wheels or rollers that touch the ball. Each :class:`Contact` is one of them, in B:

- ``normal`` n_i: the unit vector from the ball centre to where it touches the ball;
- ``direction`` t_i: the unit direction, tangent to the ball there, in which it drives the
  ball's surface (the omniwheel's rim, a roller's surface);
- ``radius`` ρ_i, ``inertia`` J_i (about its axle, with whatever spins with it: the rotor and
  gears reflected through the gear, J_rotor G²), ``gear`` G_i (the motor turns G_i times per
  turn of the wheel: wheel torque = G_i × motor torque) and ``driven`` (an idler has no motor).

With ω_rel = R_bᵀ (ω_r − ω_b) the ball's rotation relative to the body, in B, rolling without
slip along t_i gives each wheel's rate (its rim speed is the ball's surface speed along t_i):

    φ̇_i = (r / ρ_i) w_i · ω_rel,   w_i = n_i × t_i                         (D.1)

so φ̇ = S ω_rel with the rows S_i = (r / ρ_i) w_i. The motors' power Σ τ_m,i G_i φ̇_i equals the
power of τ_b, which acts +R_b τ_b on the body and −R_b τ_b on the ball (−τ_b · ω_rel), so

    τ_b = A τ_m,   A = −S_dᵀ G                                              (D.2)

(S_d the driven rows). The wheels' kinetic energy ½ Σ J_i φ̇_i² = ½ ω_relᵀ J_d ω_rel adds the
drive's inertia to the model,

    J_d = Σ_i J_i S_iᵀ S_i   (in B, constant)                              (D.3)

which model/equations.py's rows carry (its ``drive`` term). It is the model of
mindThomas/Kugle-MATLAB (Model/EulerLagrange_QuaternionModelDerivation.m: T_w = ½ J_w dψ_i²,
dψ_i = (ω_rel × p_c,i) · d_m,i / r_w): only the wheels' spin relative to the body is counted;
their mass and the rest of their inertia ride with the body (in I_b).

A drive must be able to produce the torques its variant actuates: all three for ball_yaw, τ_x
and τ_y for the IMD (whose body-z torque is the IMD constraint's). :meth:`Drive.check` refuses a
geometry that cannot, naming why (too few driven contacts, a zenith angle of 0° or 90°,
coincident azimuths).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .params import ParameterError, drive_table

#: the drive kinds a parameter set's ``[drive]`` table names
KINDS = ("omni", "imd-rollers")
#: a drive produces every torque it must when the smallest singular value of its torque map on
#: those torques, relative to the largest of its whole map, is above this (a geometry within
#: round-off of a singular one fails)
RANK_TOL = 1e-9


class DriveError(ParameterError):
    """A drive that cannot work: a malformed contact, or a geometry that cannot produce every
    torque its variant actuates; the message says why (a ParameterError: bad input)."""


def _unit(v: Sequence[float], what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise DriveError(f"{what} must be three finite numbers, got {list(np.ravel(a))[:6]}")
    n = float(np.linalg.norm(a))
    if n < 1e-12:
        raise DriveError(f"{what} has no direction (its norm is {n:g})")
    return a / n


def _positive(value: float, what: str, allow_zero: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise DriveError(f"{what} must be {'non-negative' if allow_zero else 'positive'} and "
                         f"finite, got {value!r}")  # fmt: skip
    return v


@dataclass(frozen=True)
class Contact:
    """One wheel or roller on the ball (module docstring); vectors in B."""

    normal: tuple[float, float, float]
    direction: tuple[float, float, float]
    radius: float
    inertia: float = 0.0
    gear: float = 1.0
    driven: bool = True

    def __post_init__(self) -> None:
        n = _unit(self.normal, "a contact's normal")
        t = _unit(self.direction, "a contact's drive direction")
        if abs(float(n @ t)) > 1e-9:
            raise DriveError(
                f"a contact's drive direction {t.round(6).tolist()} is not tangent to the ball at "
                f"its normal {n.round(6).tolist()} (their dot product is {float(n @ t):.3g})"
            )
        object.__setattr__(self, "normal", tuple(float(c) for c in n))
        object.__setattr__(self, "direction", tuple(float(c) for c in t))
        object.__setattr__(self, "radius", _positive(self.radius, "a wheel's radius"))
        object.__setattr__(self, "inertia", _positive(self.inertia, "a wheel's inertia", True))
        object.__setattr__(self, "gear", _positive(self.gear, "a gear ratio"))

    @property
    def axis(self) -> np.ndarray:
        """w_i = n_i × t_i: the axis of the ball's relative rotation this contact senses (D.1)."""
        return np.asarray(np.cross(self.normal, self.direction), dtype=float)


@functools.lru_cache(maxsize=64)
def _motor_map(drive: Drive, r: float, n_inputs: int) -> np.ndarray:
    M = np.asarray(np.linalg.pinv(drive.torque_matrix(r)[:n_inputs]), dtype=float)
    M.setflags(write=False)
    return M


@dataclass(frozen=True)
class Drive:
    """The wheels or rollers of a ballbot (module docstring)."""

    kind: str
    contacts: tuple[Contact, ...]
    #: each motor's torque limit (N m, at the motor: the wheel gets G times it); None: unlimited
    motor_limit: float | None = None
    #: each wheel's (or roller's) own mass (kg), which rides with the body (in m_b, I_b); the
    #: drive-level MJCF places it (None: its default)
    wheel_mass: float | None = None

    def __post_init__(self) -> None:
        if not self.contacts:
            raise DriveError("a drive needs at least one contact")
        object.__setattr__(self, "contacts", tuple(self.contacts))
        if self.motor_limit is not None:
            object.__setattr__(
                self, "motor_limit", _positive(self.motor_limit, "a motor's torque limit")
            )
        if self.wheel_mass is not None:
            object.__setattr__(self, "wheel_mass", _positive(self.wheel_mass, "a wheel's mass"))

    @property
    def driven(self) -> tuple[Contact, ...]:
        return tuple(c for c in self.contacts if c.driven)

    def speed_matrix(self, r: float) -> np.ndarray:
        """S (n × 3): the wheels' rates φ̇ = S ω_rel (D.1), every contact, in order."""
        return np.array([(r / c.radius) * c.axis for c in self.contacts])

    def torque_matrix(self, r: float) -> np.ndarray:
        """A (3 × n_driven): τ_b = A τ_m (D.2), τ_m the motors' torques."""
        S = np.array([(r / c.radius) * c.axis for c in self.driven])
        return np.asarray(-(S.T * np.array([c.gear for c in self.driven])), dtype=float)

    def inertia(self, r: float) -> np.ndarray:
        """J_d (3 × 3, in B): the drive's inertia seen by the ball's relative rotation (D.3)."""
        S = self.speed_matrix(r)
        J = np.array([c.inertia for c in self.contacts])
        return np.asarray((S.T * J) @ S, dtype=float)

    def check(self, r: float, n_inputs: int) -> None:
        """Refuse a drive that cannot produce the ``n_inputs`` torques of its variant (3: τ_x,
        τ_y, τ_z; 2: τ_x, τ_y), with a message that says why."""
        needed = np.eye(3)[:n_inputs]
        driven = self.driven
        if len(driven) < n_inputs:
            raise DriveError(
                f"a {self.kind} drive with {len(driven)} driven "
                f"{'wheel' if len(driven) == 1 else 'wheels'} cannot produce the {n_inputs} "
                f"torque components its variant actuates ({', '.join(_AXES[:n_inputs])})"
            )
        full = self.torque_matrix(r)
        u, s, _ = np.linalg.svd(needed @ full)
        if s[-1] > RANK_TOL * np.linalg.norm(full, 2):  # relative to the drive's own scale
            return
        missing = u[:, -1]  # the torque direction the motors reach least
        axes = np.array([c.axis for c in driven])
        why = []
        if np.all(np.abs(axes[:, 2]) < 1e-9):
            why.append("every wheel's axis lies in the body's x-y plane (a zenith angle of 0°, the "
                       "wheels on top of the ball, drives no yaw)")  # fmt: skip
        if np.all(np.linalg.norm(np.cross(axes, axes[0]), axis=1) < 1e-9):
            why.append("the wheels' axes are all parallel (a zenith angle of 90°, the wheels on "
                       "the equator, drives only yaw; or the wheels are lined up)")  # fmt: skip
        normals = np.array([c.normal for c in driven])
        if (
            len(driven) > 1
            and min(
                float(np.linalg.norm(normals[i] - normals[j]))
                for i in range(len(driven))
                for j in range(i + 1, len(driven))
            )
            < 1e-9
        ):
            why.append("two wheels touch the ball at the same point (coincident azimuths)")
        torque = ", ".join(f"{v:+.3g}" for v in missing)
        raise DriveError(
            f"this {self.kind} drive cannot produce every torque its variant actuates: no motor "
            f"torques give a body torque along ({torque}) of ({', '.join(_AXES[:n_inputs])})"
            + (": " + "; ".join(why) if why else "")
        )

    def motor_torques(
        self, tau_b: Sequence[float] | np.ndarray, r: float, n_inputs: int = 3
    ) -> np.ndarray:
        """The motor torques τ_m that give the body torque ``tau_b`` (its first ``n_inputs``
        components; for the IMD the drive's body-z torque is left to the IMD constraint): the
        exact inverse of (D.2) for as many driven wheels as components, the least-squares one
        (the smallest motor torques) for more."""
        return np.asarray(
            self.motor_map(r, n_inputs) @ np.asarray(tau_b, dtype=float)[:n_inputs], dtype=float
        )

    def motor_map(self, r: float, n_inputs: int = 3) -> np.ndarray:
        """M (n_driven × ``n_inputs``): :meth:`motor_torques` is τ_m = M τ_b[:n_inputs], M the
        pseudo-inverse of (D.2)'s first ``n_inputs`` rows (read-only: computed once per drive,
        r and n_inputs, since a closed loop asks for it at every step)."""
        return _motor_map(self, float(r), int(n_inputs))

    def saturate(
        self, tau_b: Sequence[float] | np.ndarray, r: float, n_inputs: int = 3
    ) -> np.ndarray:
        """``tau_b`` as the motors deliver it: its motor torques (:meth:`motor_torques`) clipped
        to ±``motor_limit`` and mapped back (D.2), in its first ``n_inputs`` components. Where
        no motor saturates (or there is no limit), ``tau_b`` itself, bit for bit."""
        tau = np.array(tau_b, dtype=float)
        if self.motor_limit is None:
            return tau
        motors = self.motor_torques(tau, r, n_inputs)
        if np.all(np.abs(motors) <= self.motor_limit):
            return tau
        clipped = np.clip(motors, -self.motor_limit, self.motor_limit)
        tau[:n_inputs] = self.body_torque(clipped, r)[:n_inputs]
        return tau

    def body_torque(self, tau_m: Sequence[float], r: float) -> np.ndarray:
        """τ_b of motor torques (D.2), all three components."""
        return np.asarray(self.torque_matrix(r) @ np.asarray(tau_m, dtype=float), dtype=float)

    def wheel_rates(self, omega_rel: Sequence[float], r: float) -> np.ndarray:
        """φ̇ (rad/s) of the ball's rotation relative to the body, in B (D.1)."""
        return np.asarray(self.speed_matrix(r) @ np.asarray(omega_rel, dtype=float), dtype=float)

    def describe(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "motor_limit": self.motor_limit,
            "wheel_mass": self.wheel_mass,
            "contacts": [
                {"normal": list(c.normal), "direction": list(c.direction), "radius": c.radius,
                 "inertia": c.inertia, "gear": c.gear, "driven": c.driven}
                for c in self.contacts
            ],
        }  # fmt: skip


_AXES = ("τ_x", "τ_y", "τ_z")


def omni(zenith_deg: float, wheel_radius: float, inertia: float = 0.0, gear: float = 1.0,
         azimuths_deg: Sequence[float] = (0.0, 120.0, 240.0), motor_torque_limit: float | None = None,
         wheel_mass: float | None = None) -> Drive:  # fmt: skip
    """Omniwheels on the upper hemisphere: wheel i touches the ball at zenith angle α (from body
    z) and azimuth γ_i, n_i = (sin α cos γ_i, sin α sin γ_i, cos α), and drives it along the
    horizontal tangent t_i = (−sin γ_i, cos γ_i, 0) (Kugle's geometry; its α = 45°, γ_i = 0°,
    120°, 240°)."""
    alpha = math.radians(_angle(zenith_deg, "the zenith angle"))
    if not azimuths_deg:
        raise DriveError("an omniwheel drive needs at least one wheel")
    contacts = []
    for g in azimuths_deg:
        gamma = math.radians(_angle(g, "an azimuth"))
        n = (math.sin(alpha) * math.cos(gamma), math.sin(alpha) * math.sin(gamma), math.cos(alpha))
        t = (-math.sin(gamma), math.cos(gamma), 0.0)
        contacts.append(Contact(n, t, wheel_radius, inertia, gear))
    return Drive("omni", tuple(contacts), motor_torque_limit, wheel_mass)


def imd_rollers(zenith_deg: float, roller_radius: float, inertia: float = 0.0,
                gear: float = 1.0, motor_torque_limit: float | None = None,
                wheel_mass: float | None = None) -> Drive:  # fmt: skip
    """The inverse mouse-ball drive's rollers: two driven rollers and two idlers opposite them,
    at zenith angle α. The roller that drives the ball about body x touches it at azimuth 90°
    (n = (0, sin α, cos α)), its axle along x, so it drives along t = x × n; the one for body y
    at azimuth 0° (n = (sin α, 0, cos α)), its axle along y; the idlers at 270° and 180° press
    the ball back and spin with it. They sense no relative yaw: the IMD constraint holds it."""
    alpha = math.radians(_angle(zenith_deg, "the zenith angle"))
    s, c = math.sin(alpha), math.cos(alpha)
    out = []
    for axle, normal, driven in (
        ((1.0, 0.0, 0.0), (0.0, s, c), True),
        ((0.0, 1.0, 0.0), (s, 0.0, c), True),
        ((1.0, 0.0, 0.0), (0.0, -s, c), False),
        ((0.0, 1.0, 0.0), (-s, 0.0, c), False),
    ):
        t = np.cross(axle, normal)
        out.append(Contact(normal, tuple(t), roller_radius, inertia, gear, driven))
    return Drive("imd-rollers", tuple(out), motor_torque_limit, wheel_mass)


def _angle(value: float, what: str) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise DriveError(f"{what} must be finite, got {value!r}")
    return v


#: the keys of a parameter set's ``[drive]`` table, by kind
TABLE_KEYS = {
    "omni": (
        "kind",
        "zenith_deg",
        "azimuths_deg",
        "wheel_radius",
        "inertia",
        "gear",
        "motor_torque_limit",
        "wheel_mass",
    ),
    "imd-rollers": (
        "kind",
        "zenith_deg",
        "roller_radius",
        "inertia",
        "gear",
        "motor_torque_limit",
        "wheel_mass",
    ),
}


def from_table(table: Mapping[str, Any], source: str = "drive") -> Drive:
    """A drive from a parameter set's ``[drive]`` table (``kind`` one of :data:`KINDS`)."""
    if not isinstance(table, Mapping):
        raise DriveError(f"{source}: [drive] must be a table")
    kind = table.get("kind")
    if kind not in KINDS:
        raise DriveError(f"{source}: [drive] kind must be one of {', '.join(KINDS)}, got {kind!r}")
    unknown = sorted(set(table) - set(TABLE_KEYS[kind]) - {"provenance"})
    if unknown:
        raise DriveError(f"{source}: [drive] has unknown key(s) {', '.join(unknown)}; "
                         f"known for {kind}: {', '.join(TABLE_KEYS[kind])}")  # fmt: skip
    values = {k: v for k, v in table.items() if k not in ("kind", "provenance")}
    try:
        if kind == "omni":
            return omni(**values)
        return imd_rollers(**values)
    except TypeError as exc:
        raise DriveError(f"{source}: [drive]: {exc}") from None
    except DriveError as exc:
        raise DriveError(f"{source}: {exc}") from None


def resolve_drive(kind: str | None, spec: str | Path | None) -> Drive | None:
    """What ``--drive KIND`` with ``--params SPEC`` means: the ``[drive]`` table of the
    parameter set or file, which must be of that kind (``None`` or ``"ideal"``: no drive, the
    thesis's ideal torque)."""
    if kind in (None, "ideal"):
        return None
    if kind not in KINDS:
        raise DriveError(f"unknown drive {kind!r}; choose one of ideal, {', '.join(KINDS)}")
    table, label = drive_table(spec)
    if table is None:
        raise DriveError(
            f"--drive {kind}: the parameters {label} record no drive (a [drive] table; the "
            "shipped set kugle has an omniwheel one)"
        )
    if table.get("kind") not in KINDS:
        from_table(table, label)  # says what is wrong with it
    if table.get("kind") != kind:
        raise DriveError(f"--drive {kind}: the parameters {label} record a "
                         f"{table.get('kind')!r} drive")  # fmt: skip
    return from_table(table, label)
