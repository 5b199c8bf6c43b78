"""Attitude controllers of thesis §4.1 (DESIGN §4).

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
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import quaternion as quat
from .params import BallbotParams
from .planar import Decoupled25DModel
from .references import ReferenceSample
from .spatial import SpatialModel

CONTROLLERS = ("pd", "id25", "id3d")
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


def wrap_angle(a: float) -> float:
    """Angle in (−π, π]."""
    return float((a + np.pi) % (2.0 * np.pi) - np.pi)


def ball_rate_from_velocity(v_r: np.ndarray, radius: float) -> np.ndarray:
    """Ball angular velocity (ω_x, ω_y, 0) implied by rolling (3.32) at ball velocity ``v_r``."""
    return np.array([-v_r[1] / radius, v_r[0] / radius, 0.0])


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


class _AttitudeController:
    """Shared parts: tilt/yaw errors and the world → body torque mapping."""

    name = "base"

    def __init__(self, gains: Gains, actuated_yaw: bool, tilt_rate: str = "world") -> None:
        if tilt_rate not in TILT_RATES:
            raise ValueError(f"unknown tilt rate {tilt_rate!r}; choose {', '.join(TILT_RATES)}")
        self.gains = gains
        #: whether the plant actuates τ_z (False for the IMD, thesis §3.2.3)
        self.actuated_yaw = actuated_yaw
        #: "world": ė uses ω_b,xy (DESIGN §4, the thesis's PD); "swing": the exact θ̇
        self.tilt_rate = tilt_rate

    def errors(self, meas: Measurement, ref: ReferenceSample):
        """(θ, e, ė, ψ): attitude, tilt error, its rate, yaw.

        With ``tilt_rate="world"`` (default, DESIGN §4) the measured tilt rate is ω_b,xy in W,
        which for a body yawing at ψ̇ about its tilted z axis contains ψ̇ (z_x, z_y) that is not
        a tilt rate; ``"swing"`` uses the exact θ̇ (:func:`quaternion.swing_rate`).
        """
        theta, psi = quat.swing_twist(meas.q_b)
        e = ref.theta - theta
        if self.tilt_rate == "world":
            rate = np.asarray(meas.w_b)[:2]
        else:
            rate = quat.swing_rate(meas.q_b, np.asarray(meas.w_b))
        return theta, e, ref.theta_dot - rate, psi

    def yaw_torque(self, meas: Measurement, ref: ReferenceSample, psi: float) -> float:
        if not self.actuated_yaw:
            return 0.0
        g = self.gains
        return g.kp_yaw * wrap_angle(ref.psi - psi) - g.kd_yaw * float(meas.w_b[2])

    def to_body(self, q_b: np.ndarray, tau_w: np.ndarray) -> np.ndarray:
        """τ_b = R_bᵀ τ_W; the IMD keeps only x, y (DESIGN §4)."""
        tau_b = quat.to_matrix(quat.normalize(np.asarray(q_b, dtype=float))).T @ tau_w
        if not self.actuated_yaw:
            tau_b[2] = 0.0
        return tau_b

    def describe(self) -> dict:
        return {
            "name": self.name,
            "actuated_yaw": self.actuated_yaw,
            "tilt_rate": self.tilt_rate,
            **self.gains.__dict__,
        }


class PDController(_AttitudeController):
    """Pure PD attitude control, thesis §4.1.1."""

    name = "pd"
    #: this class's controller number in the compiled core (model/_core.c, model/fast.py); a
    #: subclass does not inherit it (fast.controller_spec reads the class's own attribute), so it
    #: runs the Python loop
    core_kind: ClassVar[int] = 0

    def torque(self, meas: Measurement, ref: ReferenceSample) -> np.ndarray:
        _, e, e_dot, psi = self.errors(meas, ref)
        g = self.gains
        tau_xy = g.kp * e + g.kd * e_dot
        tau_w = np.array([tau_xy[0], tau_xy[1], self.yaw_torque(meas, ref, psi)])
        return self.to_body(meas.q_b, tau_w)


class ID25Controller(_AttitudeController):
    """Inverse dynamics on the decoupled 2.5D model, thesis §4.1.2."""

    name = "id25"
    #: this class's controller number in the compiled core (model/_core.c, model/fast.py); a
    #: subclass does not inherit it (fast.controller_spec reads the class's own attribute), so it
    #: runs the Python loop
    core_kind: ClassVar[int] = 1

    def __init__(
        self,
        gains: Gains,
        params: BallbotParams,
        actuated_yaw: bool,
        feedforward: bool = False,
        damping: str = "ground",
        tilt_rate: str = "world",
    ) -> None:
        super().__init__(gains, actuated_yaw, tilt_rate)
        self.model = Decoupled25DModel(params, damping)
        self.feedforward = feedforward
        self._radius = params.r

    def torque(self, meas: Measurement, ref: ReferenceSample) -> np.ndarray:
        theta, e, e_dot, psi = self.errors(meas, ref)
        g = self.gains
        v = g.kp * e + g.kd * e_dot
        if self.feedforward:
            v = v + ref.theta_ddot
        w_r = ball_rate_from_velocity(meas.v_r, self._radius)
        tau_xy = self.model.world_torque(theta, meas.w_b, w_r, v)
        tau_w = np.array([tau_xy[0], tau_xy[1], self.yaw_torque(meas, ref, psi)])
        return self.to_body(meas.q_b, tau_w)

    def describe(self) -> dict:
        return {**super().describe(), "feedforward": self.feedforward}


class ID3DController(_AttitudeController):
    """Inverse dynamics on the 3D model, thesis §4.1.3, (4.2)–(4.5)."""

    name = "id3d"
    #: this class's controller number in the compiled core (model/_core.c, model/fast.py); a
    #: subclass does not inherit it (fast.controller_spec reads the class's own attribute), so it
    #: runs the Python loop
    core_kind: ClassVar[int] = 2

    def __init__(
        self,
        gains: Gains,
        model: SpatialModel,
        feedforward: bool = False,
        tilt_rate: str = "world",
    ) -> None:
        super().__init__(gains, model.n_inputs == 3, tilt_rate)
        #: the controller's internal model (normally the plant's parameters and variant)
        self.model = model
        self.feedforward = feedforward

    def torque(self, meas: Measurement, ref: ReferenceSample) -> np.ndarray:
        _, e, e_dot, psi = self.errors(meas, ref)
        g = self.gains
        target = np.empty(3)
        target[:2] = g.kp * e + g.kd * e_dot
        target[2] = self.yaw_torque(meas, ref, psi)
        x = self.model.state_from_measurement(meas.q_b, meas.w_b, meas.p_r, meas.v_r)
        if self.feedforward:
            I_bw = self.model.kinematics(x).I_bw
            target[:2] += (I_bw @ np.array([ref.theta_ddot[0], ref.theta_ddot[1], 0.0]))[:2]
        return self.model.inverse_dynamics(x, target[: self.model.n_inputs]).tau_b

    def describe(self) -> dict:
        return {**super().describe(), "feedforward": self.feedforward, "model": self.model.variant}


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
):
    """Controller by CLI name for a plant of ``plant_model``'s variant.

    The internal model (id25, id3d) uses ``params`` if given, else the plant's parameters.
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
    gains = gains or DEFAULT_GAINS[name]
    params = params or plant_model.params
    actuated_yaw = plant_model.n_inputs == 3
    if name == "pd":
        if feedforward:
            raise ValueError("the pure PD controller has no feed-forward option")
        return PDController(gains, actuated_yaw, tilt_rate)
    if name == "id25":
        return ID25Controller(gains, params, actuated_yaw, feedforward, tilt_rate=tilt_rate)
    return ID3DController(gains, SpatialModel(params, plant_model.variant), feedforward, tilt_rate)
