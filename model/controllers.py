"""Attitude controllers of thesis §4.1 (docs/design.md §4).

Every controller sees only what a real robot could measure — a :class:`Measurement` (time, body
attitude and angular velocity, ball position and velocity) — plus its own internal model, and
returns the input torque τ_b in B (a 3-vector; z = 0 when the plant is an IMD). So any controller
drives any plant, standalone or MuJoCo.

* :class:`PDController` (§4.1.1): e = θ_ref − θ, ė = θ̇_ref − ω_b,xy; τ_W = [Kp e + Kd ė, yaw];
  yaw = Kp_z wrap(ψ_ref − ψ) − Kd_z ω_b,z for three actuated torques, none for the IMD;
  τ_b = R_bᵀ τ_W (the IMD keeps x, y).
* :class:`ID25Controller` (§4.1.2): in each sagittal plane the planar model (2.21) is solved for
  τ with φ̈ = v = Kp e + Kd ė (PD as desired *acceleration*, gains in 1/s², 1/s);
  reference feed-forward (v += θ̈_ref) off by default.
* :class:`ID3DController` (§4.1.3): the augmented 3D system (4.2)–(4.5) is solved with
  L̇_b,x,y = τ*_x,y (and L̇_b,z = τ*_z for three torques), τ* the PD outputs (gains in N m/rad,
  N m s/rad); no feed-forward by default (the thesis explains its IMD result by this).
* :class:`LinearFeedback` (beyond the thesis): u = N r − K (z − z_ref) in the coordinates of
  :mod:`.linear`, with any gains K and N; :func:`lqr` designs them by the continuous-time LQR
  on the linearization about upright rest (Bryson's rule for the default weights).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np

from . import equations, laws, linear, planar
from .params import BallbotParams
from .planar import Decoupled25DModel
from .references import ReferenceSample
from .spatial import SpatialModel

if TYPE_CHECKING:
    import numpy.typing as npt

CONTROLLERS = ("pd", "id25", "id3d", "lqr")
TILT_RATES = ("world", "swing")


@dataclass(frozen=True)
class Measurement:
    """What the robot measures at time ``t`` (all in W).

    Attributes:
        t: time (s).
        q_b: body orientation (4,), W <- B.
        w_b: body angular velocity (3,), rad/s.
        p_r: ball centre position (3,), m.
        v_r: ball centre velocity (3,), m/s.
    """

    t: float
    q_b: np.ndarray
    w_b: np.ndarray
    p_r: np.ndarray
    v_r: np.ndarray


class Controller(Protocol):
    """What the simulators ask of a controller (every one of this module's, or a user's own):
    the torque τ_b in B for a measurement and a reference sample, and a description of itself
    for a run's metadata."""

    def torque(self, meas: Measurement, ref: ReferenceSample) -> np.ndarray: ...

    def describe(self) -> dict[str, Any]: ...


def wrap_angle(a: float) -> float:
    """Angle in [−π, π)."""
    return laws.NUMERIC.wrap(a)


def ball_rate_from_velocity(v_r: np.ndarray, radius: float) -> np.ndarray:
    """Ball angular velocity (ω_x, ω_y, 0) implied by rolling (3.32) at ball velocity ``v_r``
    (model/equations.py's :func:`~ballbot.model.equations.ball_rate`)."""
    return np.asarray(equations.ball_rate(laws.NUMERIC, radius, v_r))


@dataclass(frozen=True)
class Gains:
    """PD gains on the tilt (kp, kd) and on the yaw (kp_yaw, kd_yaw)."""

    kp: float
    kd: float
    kp_yaw: float = 100.0
    kd_yaw: float = 50.0

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "kp_yaw", "kd_yaw"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"gain {name} must be finite and >= 0, got {v}")


#: N m per component of τ_b for Table 3.3, the body torque the shipped ideal MJCF files' motors
#: reach (their ``ctrlrange``) and the limit of the report's controller comparison. The thesis
#: gives no motor data: this is an assumption, a seventh of the body's gravity torque lying flat
#: (m_b g l = 350 N m), so that the motors hold an 8.2° lean statically (docs/design.md §2).
THESIS_TORQUE_LIMIT = 50.0


def body_torque_limit(params: BallbotParams) -> float:
    """The motors' limit per component of τ_b (N m) for ``params``: :data:`THESIS_TORQUE_LIMIT`
    scaled by the robot's gravity torque m_b g l against Table 3.3's (cmu: 50.0, kugle: 9.555)."""
    thesis = BallbotParams.thesis()
    return THESIS_TORQUE_LIMIT * (params.m_b * params.g * params.l) / (
        thesis.m_b * thesis.g * thesis.l
    )


def check_torque_limit(limit: float | None) -> float | None:
    """``limit`` (N m, > 0) as a float, or None for no limit."""
    if limit is None:
        return None
    if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not limit > 0:
        raise ValueError(f"torque limit must be a number > 0 (N m), got {limit!r}")
    return float(limit) if math.isfinite(limit) else None


# -- the pieces of the laws, written once against model/laws.py's algebra ``a`` -----------------
# (``c``: the law's parameters by attribute, ``m``: the Measurement, ``ref``: the reference
# sample; the readable path evaluates them with numbers, tools/codegen.py into C)


def tilt_errors(a: Any, c: Any, m: Any, ref: Any) -> tuple[Any, Any, Any, Any]:
    """(θ, e, ė, ψ): the swing attitude, the tilt error θ_ref − θ, its rate and the yaw.

    ``c.swing`` false (tilt_rate "world", docs/design.md §4: the thesis's PD): the measured tilt
    rate is ω_b,xy in W, which for a body yawing at ψ̇ about its tilted z axis contains
    ψ̇ (z_x, z_y), not a tilt rate; true: the exact θ̇ (:func:`quaternion.swing_rate`)."""
    theta, psi = a.swing_twist(m.q_b)
    rate = a.select(c.swing, lambda: a.swing_rate(m.q_b, m.w_b), lambda: m.w_b[:2])
    return theta, ref.theta - theta, ref.theta_dot - rate, psi


def yaw_torque(a: Any, c: Any, m: Any, ref: Any, psi: Any) -> Any:
    """Kp_z wrap(ψ_ref − ψ) − Kd_z ω_b,z where the plant actuates τ_z, else 0."""
    return a.select(
        c.actuated_yaw, lambda: c.kp_yaw * a.wrap(ref.psi - psi) - c.kd_yaw * m.w_b[2], 0.0
    )


def to_body(a: Any, c: Any, q_b: Any, tau_w: Any) -> Any:
    """τ_b = R_bᵀ τ_W; the IMD keeps only x, y (docs/design.md §4)."""
    tau_b = a.transpose(a.rotation(a.normalize(q_b))) @ tau_w
    return a.vec(tau_b[0], tau_b[1], a.select(c.actuated_yaw, tau_b[2], 0.0))


#: the parameters of every attitude controller's law (model/laws.py)
ATTITUDE_SPEC: tuple[laws.Param | laws.ModelParam, ...] = tuple(
    laws.Param(name) for name in ("kp", "kd", "kp_yaw", "kd_yaw", "actuated_yaw", "swing")
)


class _Saturating:
    """What every controller ends with: the motors' saturation, each component of τ_b (each
    motor axis in B) clipped to ±``torque_limit`` (N m; None: no limit), after the control law.
    The thesis gives no limit; the comparison of controllers
    (validation/experiments/controllers.py) sets one, without which every controller here
    recovers from a 59° initial tilt (the fall is at 60°).

    A compiled law's class (model/laws.py) gives its law and its ``parameters``; ``torque``
    evaluates the law with numbers (the compiled core runs the same law's C)."""

    torque_limit: float | None = None
    actuated_yaw: bool = True
    SPEC: ClassVar[tuple[laws.Param | laws.ModelParam, ...]] = ()

    def saturate(self, tau_b: np.ndarray) -> np.ndarray:
        if self.torque_limit is None:
            return tau_b
        clipped: np.ndarray = np.clip(tau_b, -self.torque_limit, self.torque_limit)
        return clipped

    def parameters(self) -> dict[str, Any]:
        """The law's parameters by name (``SPEC``'s)."""
        raise NotImplementedError

    @staticmethod
    def law(a: Any, c: Any, m: Any, ref: Any) -> Any:
        raise NotImplementedError

    def torque(self, meas: Measurement, ref: ReferenceSample) -> np.ndarray:
        tau_b = laws.evaluate(type(self), self.parameters(), meas, ref)
        return self.saturate(np.asarray(tau_b, dtype=float))


class _AttitudeController(_Saturating):
    """Shared parts: tilt/yaw errors and the world → body torque mapping."""

    name = "base"
    SPEC = ATTITUDE_SPEC

    def __init__(
        self,
        gains: Gains,
        actuated_yaw: bool,
        tilt_rate: str = "world",
        torque_limit: float | None = None,
    ) -> None:
        self.torque_limit = check_torque_limit(torque_limit)
        if tilt_rate not in TILT_RATES:
            raise ValueError(f"unknown tilt rate {tilt_rate!r}; choose {', '.join(TILT_RATES)}")
        self.gains = gains
        #: whether the plant actuates τ_z (False for the IMD, thesis §3.2.3)
        self.actuated_yaw = actuated_yaw
        #: "world": ė uses ω_b,xy (docs/design.md §4, the thesis's PD); "swing": the exact θ̇
        self.tilt_rate = tilt_rate

    def parameters(self) -> dict[str, Any]:
        return {**self.gains.__dict__, "actuated_yaw": self.actuated_yaw,
                "swing": self.tilt_rate == "swing"}  # fmt: skip

    def errors(
        self, meas: Measurement, ref: ReferenceSample
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(θ, e, ė, ψ): attitude, tilt error, its rate, yaw (:func:`tilt_errors`)."""
        theta, e, e_dot, psi = laws.evaluate(type(self), self.parameters(), meas, ref,
                                             law=tilt_errors)
        return theta, e, e_dot, psi

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "actuated_yaw": self.actuated_yaw,
            "tilt_rate": self.tilt_rate,
            "torque_limit": self.torque_limit,
            **self.gains.__dict__,
        }


@laws.controller
class PDController(_AttitudeController):
    """Pure PD attitude control, thesis §4.1.1."""

    name = "pd"

    @staticmethod
    def law(a: Any, c: Any, m: Any, ref: Any) -> Any:
        _, e, e_dot, psi = tilt_errors(a, c, m, ref)
        tau_xy = c.kp * e + c.kd * e_dot
        return to_body(a, c, m.q_b, a.vec(tau_xy[0], tau_xy[1], yaw_torque(a, c, m, ref, psi)))


@laws.controller
class ID25Controller(_AttitudeController):
    """Inverse dynamics on the decoupled 2.5D model, thesis §4.1.2."""

    name = "id25"
    SPEC = (*ATTITUDE_SPEC, laws.Param("feedforward"), laws.Param("thesis_damping"),
            laws.Param("D_v", check="nonnegative"),
            *(laws.Param(n, check="positive") for n in ("m_b", "m_r", "l", "r", "g", "I_r")),
            laws.Param("I_b", (3,), check="positive"))  # fmt: skip

    def __init__(
        self,
        gains: Gains,
        params: BallbotParams,
        actuated_yaw: bool,
        feedforward: bool = False,
        damping: str = "ground",
        tilt_rate: str = "world",
        torque_limit: float | None = None,
    ) -> None:
        super().__init__(gains, actuated_yaw, tilt_rate, torque_limit)
        self.model = Decoupled25DModel(params, damping)
        self.feedforward = feedforward

    def parameters(self) -> dict[str, Any]:
        p = self.model.params
        return {
            **super().parameters(), "feedforward": self.feedforward,
            "thesis_damping": self.model.damping == "thesis", "D_v": p.D_v, "m_b": p.m_b,
            "m_r": p.m_r, "l": p.l, "r": p.r, "g": p.g, "I_r": p.I_r,
            "I_b": tuple(float(i) for i in p.I_b),
        }  # fmt: skip

    @staticmethod
    def law(a: Any, c: Any, m: Any, ref: Any) -> Any:
        """In each sagittal plane i (planar.py's equations on the plane of world axis i):
        φ = θ_i, φ̇ = ω_b,i, θ̇ = ω_r,i − ω_b,i; the world torque asked for is −τ_i."""
        theta, e, e_dot, psi = tilt_errors(a, c, m, ref)
        v = c.kp * e + c.kd * e_dot + a.select(c.feedforward, lambda: ref.theta_ddot, a.vec(0.0, 0.0))
        w_r = equations.ball_rate(a, c.r, m.v_r)
        tau = [planar.inverse(a, c, i, c.D_v, c.thesis_damping, theta[i], m.w_b[i],
                              w_r[i] - m.w_b[i], v[i])[1] for i in (0, 1)]  # fmt: skip
        return to_body(a, c, m.q_b, a.vec(-tau[0], -tau[1], yaw_torque(a, c, m, ref, psi)))

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "feedforward": self.feedforward}


@laws.controller
class ID3DController(_AttitudeController):
    """Inverse dynamics on the 3D model, thesis §4.1.3, (4.2)–(4.5)."""

    name = "id3d"
    SPEC = (*ATTITUDE_SPEC, laws.Param("feedforward"), laws.MODEL)

    def __init__(
        self,
        gains: Gains,
        model: SpatialModel,
        feedforward: bool = False,
        tilt_rate: str = "world",
        torque_limit: float | None = None,
    ) -> None:
        super().__init__(gains, model.n_inputs == 3, tilt_rate, torque_limit)
        #: the controller's internal model (normally the plant's parameters and variant)
        self.model = model
        self.feedforward = feedforward

    def parameters(self) -> dict[str, Any]:
        return {**super().parameters(), "feedforward": self.feedforward, "model": self.model}

    @staticmethod
    def law(a: Any, c: Any, m: Any, ref: Any) -> Any:
        """L̇_b,x,y = τ*_x,y (and L̇_b,z = τ*_z for three torques), τ* the PD outputs (plus the
        feed-forward I_b,W θ̈_ref), on the consistent state a robot infers from the measurement
        (the ball's rate by rolling, its yaw rate zero: constraint 3)."""
        _, e, e_dot, psi = tilt_errors(a, c, m, ref)
        w_r = equations.ball_rate(a, a.param(c.model, "r"), m.v_r)
        x = a.consistent_state(c.model, m.q_b, m.w_b, w_r, m.p_r[0], m.p_r[1])
        tilt = c.kp * e + c.kd * e_dot
        ff = a.select(
            c.feedforward,
            lambda: a.inertia_world(c.model, x) @ a.vec(ref.theta_ddot[0], ref.theta_ddot[1], 0.0),
            lambda: a.vec(0.0, 0.0, 0.0),
        )
        target = a.vec(tilt[0] + ff[0], tilt[1] + ff[1], yaw_torque(a, c, m, ref, psi))
        return a.inverse_dynamics(c.model, x, target)

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "feedforward": self.feedforward, "model": self.model.variant}


# -- linear state feedback and LQR (beyond the thesis) -------------------------------------------

#: Bryson's rule: Q_ii = 1 / z_i,max², R_jj = 1 / u_j,max², with these largest acceptable
#: excursions of the coordinates of :mod:`.linear` (rad, m, rad/s, m/s) and of the torques (N m).
#: Chosen so that the tracking LQR's tilt gains come out near the thesis PD's defaults
#: (K_θ ≈ 1006 N m/rad, K_θ̇ ≈ 80 N m s/rad against 1000 and 50) and the fastest closed-loop pole
#: of either design near 30 rad/s (tracking −29.7, station keeping −30.8), well inside what a
#: 1–2 ms MuJoCo step resolves; the position and velocity tolerances are loose, so that station
#: keeping does not ask for a large tilt.
BRYSON_TOLERANCES = {
    "theta_x": math.radians(3.0),
    "theta_y": math.radians(3.0),
    "psi": math.radians(10.0),
    "p_x": 0.5,
    "p_y": 0.5,
    "theta_x_dot": math.radians(60.0),
    "theta_y_dot": math.radians(60.0),
    "psi_dot": 1.0,
    "v_x": 1.0,
    "v_y": 1.0,
}
BRYSON_TORQUES = {"tau_x": 50.0, "tau_y": 50.0, "tau_z": 20.0}


def design_coordinates(variant: str, keep_station: bool) -> tuple[str, ...]:
    """The coordinates an LQR of ``variant`` weights.

    Keeping station: all of :data:`linear.COORDINATES` but the IMD's ψ and ψ̇ (its free yaw has
    no input: the pair is not stabilizable, so the Riccati equation has no solution with them).
    Tracking a tilt reference: the attitude and its rates only; a tilt reference moves the ball,
    so its position and velocity are not held (as by the thesis's controllers), and their one
    effect on the attitude at rest, the damping's, is cancelled by the feed-forward (:func:`lqr`).
    """
    drop = set() if keep_station else {"p_x", "p_y", "v_x", "v_y"}
    if variant == "imd":
        drop |= {"psi", "psi_dot"}
    return tuple(c for c in linear.COORDINATES if c not in drop)


#: the reference vector r of :class:`LinearFeedback`'s feed-forward N r
REFERENCE_TERMS = ("theta_x", "theta_y", "theta_x_dot", "theta_y_dot", "theta_x_ddot",
                   "theta_y_ddot")  # fmt: skip


@laws.controller
class LinearFeedback(_Saturating):
    """u = N r − K (z − z_ref) in the coordinates z of :mod:`.linear`, any gains K and N.

    The measurement gives z exactly (swing–twist angles, their rates by
    :func:`quaternion.swing_rate` and :func:`quaternion.twist_rate`). The target is
    z_ref = (θ_ref, ψ_ref, station, θ̇_ref, 0, 0): the reference's tilt and yaw, the ball held at
    ``station``, no yaw rate, no velocity; r = (θ_ref, θ̇_ref, θ̈_ref) feeds forward. The
    horizontal pairs (θ, p − station, θ̇, v and the reference's) are turned into the heading
    frame (rotated by −ψ), where a linearization about ψ = 0 holds at any yaw (the model is
    invariant under rotations about the vertical); the torque is turned back, τ_W = R_z(ψ) u,
    and τ_b = R_bᵀ τ_W (the IMD keeps x, y).

    Attributes:
        K: (3, 10) feedback gains on z − z_ref (N m per unit of each coordinate).
        N: (3, 6) feed-forward gains on r (:data:`REFERENCE_TERMS`).
        station: (2,) the ball position held (m); K's position columns say how firmly.
    """

    name = "linear"
    # compiled: the one generic path by which every K and N, the LQR's or a user's, runs so
    SPEC = (laws.Param("actuated_yaw"), laws.Param("K", (3, len(linear.COORDINATES))),
            laws.Param("N", (3, len(REFERENCE_TERMS))), laws.Param("station", (2,)))  # fmt: skip
    tilt_rate = "swing"  # the exact θ̇: z's rates are the chart's

    def __init__(
        self,
        K: npt.ArrayLike,
        actuated_yaw: bool,
        N: npt.ArrayLike | None = None,
        station: npt.ArrayLike = (0.0, 0.0),
        name: str = "linear",
        design: dict[str, Any] | None = None,
        torque_limit: float | None = None,
    ) -> None:
        self.torque_limit = check_torque_limit(torque_limit)

        def matrix(value: npt.ArrayLike | None, shape: tuple[int, ...], what: str) -> np.ndarray:
            a = np.zeros(shape) if value is None else np.array(value, dtype=float)
            if a.shape != shape or not np.all(np.isfinite(a)):
                raise ValueError(f"{what} must be finite, of shape {shape}")
            return a

        self.K = matrix(K, (3, len(linear.COORDINATES)), "K")
        self.N = matrix(N, (3, len(REFERENCE_TERMS)), "N")
        self.station = matrix(station, (2,), "station")
        self.actuated_yaw = bool(actuated_yaw)
        if not self.actuated_yaw:  # no τ_z
            self.K[2], self.N[2] = 0.0, 0.0
        self.name = name
        #: how K and N were made (weights, closed-loop poles), for describe()
        self.design = design or {}

    def parameters(self) -> dict[str, Any]:
        return {"actuated_yaw": self.actuated_yaw, "K": self.K, "N": self.N,
                "station": self.station}  # fmt: skip

    @staticmethod
    def error(a: Any, c: Any, m: Any, ref: Any) -> tuple[Any, Any, Any]:
        """(z − z_ref, r) in the heading frame, and the yaw ψ that frame is turned by."""
        theta, psi = a.swing_twist(m.q_b)
        theta_dot = a.swing_rate(m.q_b, m.w_b)
        cos, sin = a.cos(psi), a.sin(psi)

        def heading(v: Any) -> Any:  # turned by −ψ
            return a.vec(cos * v[0] + sin * v[1], -sin * v[0] + cos * v[1])

        r = [*heading(ref.theta), *heading(ref.theta_dot), *heading(ref.theta_ddot)]
        th, rate = heading(theta), heading(theta_dot)
        rel = heading(a.vec(m.p_r[0] - c.station[0], m.p_r[1] - c.station[1]))
        v = heading(m.v_r)
        e = a.vec(th[0] - r[0], th[1] - r[1], a.wrap(psi - ref.psi), rel[0], rel[1],
                  rate[0] - r[2], rate[1] - r[3], a.twist_rate(m.q_b, m.w_b, theta, theta_dot),
                  v[0], v[1])  # fmt: skip
        return e, a.vec(*r), psi

    @staticmethod
    def law(a: Any, c: Any, m: Any, ref: Any) -> Any:
        e, r, psi = LinearFeedback.error(a, c, m, ref)
        u = c.N @ r - c.K @ e
        cos, sin = a.cos(psi), a.sin(psi)  # turned back, τ_W = R_z(ψ) u
        return to_body(a, c, m.q_b, a.vec(cos * u[0] - sin * u[1], sin * u[0] + cos * u[1], u[2]))

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "actuated_yaw": self.actuated_yaw,
            "torque_limit": self.torque_limit,
            "K": self.K.tolist(),
            "N": self.N.tolist(),
            "station": self.station.tolist(),
            **self.design,
        }


def _weights(
    names: Sequence[str],
    defaults: Mapping[str, float],
    given: Mapping[str, float] | None,
    what: str,
) -> np.ndarray:
    """The diagonal of Q or R: Bryson's 1/max² from ``defaults``, entries of ``given`` (weights
    by coordinate or input name) in their place."""
    given = dict(given or {})
    every = linear.COORDINATES if what == "Q" else tuple(BRYSON_TORQUES)
    strangers = sorted(set(given) - set(every))
    if strangers:
        kind = "coordinate" if what == "Q" else "input"
        raise ValueError(
            f"LQR {what}: {', '.join(strangers)} is not a {kind}; the {kind}s are "
            f"{', '.join(every)}"
        )
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ValueError(
            f"LQR {what}: {', '.join(unknown)} is not weighted by this design; choose from "
            f"{', '.join(names)}"
        )
    out = []
    for n in names:
        w = given.get(n, 1.0 / defaults[n] ** 2)
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w):
            raise ValueError(f"LQR {what} weight {n} must be a finite number, got {w!r}")
        if w < 0 or (what == "R" and w == 0):
            raise ValueError(
                f"LQR {what} weight {n} must be {'> 0' if what == 'R' else '>= 0'}, got {w}"
            )
        out.append(float(w))
    return np.array(out)


def _full_coordinates(lin: linear.Linearization) -> tuple[np.ndarray, np.ndarray]:
    """A (10, 10), B (10, 3) of a linearization in all of :data:`linear.COORDINATES` (the IMD's
    ψ̇ row and column and its τ_z column zero)."""
    n = len(linear.COORDINATES)
    idx = [linear.COORDINATES.index(c) for c in lin.coordinates]
    A, B = np.zeros((n, n)), np.zeros((n, 3))
    A[np.ix_(idx, idx)] = lin.A
    B[np.ix_(idx, range(lin.B.shape[1]))] = lin.B
    return A, B


def lqr(
    model: SpatialModel,
    q: Mapping[str, float] | None = None,
    r: Mapping[str, float] | None = None,
    keep_station: bool | None = None,
    station: npt.ArrayLike = (0.0, 0.0),
    torque_limit: float | None = None,
) -> LinearFeedback:
    """The continuous-time LQR of ``model`` about upright rest, as a :class:`LinearFeedback`.

    K = R⁻¹ Bᵀ P with P from ``scipy.linalg.solve_continuous_are`` on the linearization
    (:func:`linear.linearize`) restricted to :func:`design_coordinates`. Q and R are diagonal:
    Bryson's rule from :data:`BRYSON_TOLERANCES` and :data:`BRYSON_TORQUES`, with the entries
    of ``q`` / ``r`` (weights by name, e.g. ``{"theta_x": 1e4}``) in their place.

    ``keep_station``: hold the ball at ``station`` (balancing). Otherwise track the reference's
    tilt: the feed-forward N r is the linear model's inverse, the torque that gives
    θ̈ = θ̈_ref at θ = θ_ref, θ̇ = θ̇_ref, and the velocity's effect on θ̈ (the damping) is
    cancelled through K's velocity columns.
    """
    from scipy.linalg import solve_continuous_are

    if keep_station is None:  # no default: the two designs answer different references
        raise ValueError(
            "the LQR needs keep_station: True to balance and hold the ball at the station (for "
            "an upright reference), False to track a tilt reference (circle, line)"
        )
    lin = model.linearize()
    A, B = _full_coordinates(lin)
    names = design_coordinates(model.variant, keep_station)
    idx = [linear.COORDINATES.index(c) for c in names]
    inputs = lin.inputs
    Qd = _weights(names, BRYSON_TOLERANCES, q, "Q")
    Rd = _weights(inputs, BRYSON_TORQUES, r, "R")
    Ad, Bd = A[np.ix_(idx, idx)], B[np.ix_(idx, range(len(inputs)))]
    try:
        P = solve_continuous_are(Ad, Bd, np.diag(Qd), np.diag(Rd))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"the LQR's Riccati equation has no stabilizing solution: {exc}") from None
    Kd = np.linalg.solve(np.diag(Rd), Bd.T @ P)
    n = len(linear.COORDINATES)
    K = np.zeros((3, n))
    K[np.ix_(range(len(inputs)), idx)] = Kd
    # the linear model's inverse for the tilt: θ̈ = A_θ z + B_θ u solved for u (τ_x, τ_y)
    tilt = [linear.COORDINATES.index(c) for c in ("theta_x", "theta_y")]
    accel = [linear.COORDINATES.index(c) for c in ("theta_x_dot", "theta_y_dot")]
    B_inv = np.linalg.inv(B[np.ix_(accel, [0, 1])])
    A_acc = A[accel]
    N = np.zeros((3, len(REFERENCE_TERMS)))
    N[:2, 0:2] = -B_inv @ A_acc[:, tilt]
    N[:2, 2:4] = -B_inv @ A_acc[:, accel]
    N[:2, 4:6] = B_inv
    if not keep_station:
        vel = [linear.COORDINATES.index(c) for c in ("v_x", "v_y")]
        K[np.ix_([0, 1], vel)] += B_inv @ A_acc[:, vel]
    poles = np.linalg.eigvals(Ad - Bd @ Kd)
    poles = poles[np.lexsort((poles.imag, -poles.real))]
    design = {
        "design": "lqr",
        "keep_station": keep_station,
        "coordinates": list(names),
        "inputs": list(inputs),
        "Q_diag": Qd.tolist(),
        "R_diag": Rd.tolist(),
        "closed_loop_poles": [[float(p.real), float(p.imag)] for p in poles],
    }
    return LinearFeedback(K, model.n_inputs == 3, N, station, "lqr", design, torque_limit)


# Default gains per controller. pd: thesis Fig 4.4 (second set). id3d: the set the issue tracker
# uses for Fig 4.3 runs (N m/rad, N m s/rad). id25 asks for accelerations, so its gains are those
# of id3d divided by I_b,xx ≈ 12.6 kg m² (80 1/s², 16 1/s): the same closed-loop poles, to make the
# comparison of Figs 4.8 and 4.10 fair. The thesis gives no ID gains.
DEFAULT_GAINS = {
    "pd": Gains(1000.0, 50.0),
    "id25": Gains(80.0, 16.0),
    "id3d": Gains(1000.0, 200.0),
}


def make_controller(
    name: str,
    plant_model: SpatialModel,
    gains: Gains | None = None,
    feedforward: bool = False,
    params: BallbotParams | None = None,
    tilt_rate: str = "world",
    lqr_q: Mapping[str, float] | None = None,
    lqr_r: Mapping[str, float] | None = None,
    keep_station: bool | None = None,
    torque_limit: float | None = None,
) -> PDController | ID25Controller | ID3DController | LinearFeedback:
    """Controller by CLI name for a plant of ``plant_model``'s variant.

    The internal model (id25, id3d, and the linearization of lqr) uses ``params`` if given,
    else the plant's parameters. ``lqr_q``, ``lqr_r`` and ``keep_station`` are :func:`lqr`'s
    (``keep_station`` has no default: True for an upright reference, False for a circle or a
    line; its coordinates' rates are exact, so ``tilt_rate`` does not apply to it).
    ``torque_limit`` (N m, None: none) clips each component of τ_b (motor saturation).
    """
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
    if not isinstance(plant_model, SpatialModel):
        raise TypeError(
            f"make_controller: plant_model must be the plant's SpatialModel (it gives the variant "
            f"and, by default, the parameters), got {type(plant_model).__name__}"
        )
    if params is not None and not isinstance(params, BallbotParams):
        raise TypeError(
            f"make_controller: params must be BallbotParams, got {type(params).__name__}"
        )
    params = params or plant_model.params
    if name == "lqr":
        if plant_model.variant not in linear.LINEARIZED_VARIANTS:
            raise ValueError(
                f"the lqr controller is designed on the linearization, which covers "
                f"{' and '.join(linear.LINEARIZED_VARIANTS)}, not {plant_model.variant}"
            )
        if feedforward:
            raise ValueError("the LQR has no feed-forward option (its target is quasi-static)")
        model = SpatialModel(params, plant_model.variant)
        return lqr(model, lqr_q, lqr_r, keep_station, torque_limit=torque_limit)
    if lqr_q or lqr_r:
        raise ValueError(f"LQR weights apply to the lqr controller, not {name}")
    gains = gains or DEFAULT_GAINS[name]
    actuated_yaw = plant_model.n_inputs == 3
    if name == "pd":
        if feedforward:
            raise ValueError("the pure PD controller has no feed-forward option")
        return PDController(gains, actuated_yaw, tilt_rate, torque_limit)
    if name == "id25":
        return ID25Controller(
            gains, params, actuated_yaw, feedforward, tilt_rate=tilt_rate, torque_limit=torque_limit
        )
    model = SpatialModel(params, plant_model.variant)
    return ID3DController(gains, model, feedforward, tilt_rate, torque_limit)
