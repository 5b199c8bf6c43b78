"""The coupled 3D free-body ballbot model of thesis §3.2, with its four variants.

Two free rigid bodies (body B, ball R) with the state (3.13). At every evaluation the unknown
vector U of accelerations and constraint forces is solved from the linear system M U = N
(thesis (3.35), (3.44), (3.52)) built from these rows, declared once in :mod:`.equations`
(the compiled path's reduced solves are generated from the same text, docs/design.md §8):

=====================  ===========================================================  ===========
rows                   equation                                                      thesis
=====================  ===========================================================  ===========
``newton_b``           Ṗ_b − F_b = m_b g_w                                          (3.15)
``newton_r``           Ṗ_r − F_r + F_b = m_r g_w                                    (3.16)
``euler_b``            L̇_b + d_b × F_b − R_b e_z τ_bz = R_b τ_b                     (3.17),(3.50)
``euler_r``            L̇_r − r_w × F_r − e_z τ_rz + R_b e_z τ_bz = −R_b τ_b − D ω_r (3.39),(3.42),(3.49)
``omega_b``            I_b,W ω̇_b − L̇_b = −ω_b × L_b                                 (3.19)
``omega_r``            I_r,W ω̇_r − L̇_r = −ω_r × L_r                                 (3.20)
``joint``              Ṗ_b/m_b − Ṗ_r/m_r + Ω_{d_b} ω̇_b = ω_b × (ω_b × d_b)          (3.31)
``rolling``            Ṗ_r/m_r − Ω_{r_w} ω̇_r = 0                                    (3.33)
``ball_yaw``           e_z · ω̇_r = 0                                                (3.41), E4
``imd``                z_b · (ω̇_b − ω̇_r) = z_b · (ω_b × (ω_b − ω_r))               (3.48)
=====================  ===========================================================  ===========

with d_b = R_b [0, 0, l] (ball centre → body COM), r_w = [0, 0, −r], z_b = R_b e_z and
D = D_v diag(1, 1, 0) acting on the *ball's* angular velocity (erratum E3; the thesis writes w_b).

Variants (each a superset of the one before, docs/design.md §3):

* ``unconstrained``: constraints 1, 2 (joint, rolling), no damping whatever ``D_v`` says;
* ``damped``: + ball–ground viscous damping D_v (3.39);
* ``ball_yaw``: + constraint 3, the ball's vertical angular velocity is zero (3.41–3.44);
* ``imd``: + constraint 4, no relative yaw between body and ball about body z (3.45–3.52);
  only τ_x, τ_y are actuated.

The input torque τ_b is given in B and acts +R_b τ_b on the body, −R_b τ_b on the ball (docs/design.md §2).

Inverse dynamics (thesis §4.1.3, (4.2)–(4.5)): the input torque becomes unknown and the rows
L̇_b,x = τ*_x, L̇_b,y = τ*_y (and L̇_b,z = τ*_z when three torques are actuated) are appended.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import equations as EQ
from . import fast, linear
from . import quaternion as quat
from . import state as S
from .drive import Drive
from .params import BallbotParams

if TYPE_CHECKING:
    import numpy.typing as npt

VARIANTS = ("unconstrained", "damped", "ball_yaw", "imd")


class ModelError(RuntimeError):
    """The model cannot be evaluated at this state (singular system, non-finite values)."""


def _unit_direction(q: np.ndarray, name: str) -> np.ndarray:
    """``q`` unchanged, or ModelError when it has no direction to normalise to."""
    n = float(np.sqrt(q @ q))
    if not (math.isfinite(n) and n > 1e-12):
        raise ModelError(f"{name} = {q.tolist()} has no orientation (its norm is {n:g})")
    return q


def _projectable(x: np.ndarray) -> np.ndarray:
    """A state the reset projection can take: finite, with quaternions that have a direction.
    Both paths refuse the same states with the same ModelError (the compiled one would find a
    singular Jacobian, the Python one would return NaN)."""
    x = S.check_state(x)
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise ModelError(
            f"cannot project a state with non-finite entries (x[{bad[0]}] and others)"
            if bad.size > 1
            else f"cannot project a state with a non-finite x[{bad[0]}]"
        )
    _unit_direction(x[S.Q_B], "q_b (x[6:10])")
    _unit_direction(x[S.Q_R], "q_r (x[19:23])")
    return x


@dataclass(frozen=True)
class Solution:
    """The solved unknowns of M U = N, by name (all in W unless noted).

    Attributes:
        Pdot_b, Pdot_r: linear momentum derivatives of body and ball (N).
        Ldot_b, Ldot_r: angular momentum derivatives (N m).
        wdot_b, wdot_r: angular accelerations (rad/s²).
        F_b: constraint force on the body from the ball (N), thesis (3.15).
        F_r: constraint force on the ball from the ground (N), thesis (3.16).
        tau_rz: ball-yaw compensator torque about world z (N m), 0 where the variant has no
            constraint 3.
        tau_bz: IMD compensator torque about body z (N m), 0 where the variant has no constraint 4.
        tau_b: input torque in B (N m), 3-vector (z = 0 for the IMD); given (forward) or solved
            (inverse dynamics).
    """

    Pdot_b: np.ndarray
    Ldot_b: np.ndarray
    wdot_b: np.ndarray
    Pdot_r: np.ndarray
    Ldot_r: np.ndarray
    wdot_r: np.ndarray
    F_b: np.ndarray
    F_r: np.ndarray
    tau_rz: float
    tau_bz: float
    tau_b: np.ndarray


@dataclass(frozen=True)
class Kinematics:
    """Quantities derived once per evaluation from a state (all in W)."""

    q_b: np.ndarray  # unit body quaternion
    q_r: np.ndarray  # unit ball quaternion
    R_b: np.ndarray  # rotation W <- B
    d_b: np.ndarray  # ball centre -> body COM (m)
    v_b: np.ndarray  # body COM velocity (m/s)
    v_r: np.ndarray  # ball centre velocity (m/s)
    w_b: np.ndarray  # body angular velocity (rad/s)
    w_r: np.ndarray  # ball angular velocity (rad/s)
    I_bw: np.ndarray  # body inertia about its COM in W
    L_b: np.ndarray
    L_r: np.ndarray
    J_dw: np.ndarray  # the drive's inertia J_d in W (zero without a drive; model/drive.py)


@dataclass(frozen=True)
class Residuals:
    """Constraint residuals of a state (absolute values; units per entry).

    ``joint_position`` (m), ``ground_height`` (m), ``joint_velocity`` (m/s), ``rolling`` (m/s),
    ``ball_yaw_rate`` (rad/s, variants with constraint 3), ``imd_rate`` (rad/s, IMD only),
    ``quaternion_norm`` (dimensionless, |‖q‖ − 1| of body and ball).
    """

    joint_position: float
    ground_height: float
    joint_velocity: float
    rolling: float
    ball_yaw_rate: float
    imd_rate: float
    quaternion_norm: float

    def max(self) -> float:
        return max(
            self.joint_position,
            self.ground_height,
            self.joint_velocity,
            self.rolling,
            self.ball_yaw_rate,
            self.imd_rate,
            self.quaternion_norm,
        )

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


RESIDUAL_NAMES = tuple(Residuals.__dataclass_fields__)


class SpatialModel:
    """Thesis 3D ballbot model for one parameter set and variant.

    >>> from ballbot.model import BallbotParams, SpatialModel
    >>> m = SpatialModel(BallbotParams.thesis(), variant="ball_yaw")
    >>> x = m.consistent_state()            # upright, at rest
    >>> dx = m.derivative(x, [0.0, 0.0, 0.0])

    ``implementation``: ``"compiled"`` evaluates :meth:`derivative` and :meth:`project` (and
    closed loops of a :class:`~ballbot.model.simulation.StandaloneSimulator` on this model) with
    :mod:`ballbot.model.fast`; ``"python"`` with the straightforward code of this module;
    ``"auto"`` (default) compiled when built. The two agree to round-off.
    """

    def __init__(
        self,
        params: BallbotParams,
        variant: str = "ball_yaw",
        implementation: str = "auto",
        drive: Drive | None = None,
    ) -> None:
        if variant not in VARIANTS:
            raise ValueError(f"unknown variant {variant!r}; choose one of {', '.join(VARIANTS)}")
        if not isinstance(params, BallbotParams):
            raise TypeError("params must be a BallbotParams")
        if drive is not None and not isinstance(drive, Drive):
            raise TypeError("drive must be a model.drive.Drive")
        self.params = params
        #: the drive between body and ball (model/drive.py), or None: the thesis's ideal torque
        self.drive = drive
        self.variant = variant
        self.has_damping = variant != "unconstrained"
        self.has_ball_yaw = variant in ("ball_yaw", "imd")
        self.has_imd = variant == "imd"
        self.damping = params.D_v if self.has_damping else 0.0
        #: number of actuated torque components in B (thesis §3.2.3: the IMD has two)
        self.n_inputs = EQ.n_inputs(EQ.STRUCTURE_OF[variant])
        p = params
        #: the structure of M U = N (model/equations.py) and the parameters its rows read
        self.structure = EQ.STRUCTURE_OF[variant]
        if drive is not None:
            drive.check(p.r, self.n_inputs)  # it can produce the torques this variant actuates
        #: the drive's inertia J_d in B (model/drive.py's (D.3)); zero without a drive
        self.drive_inertia = np.zeros((3, 3)) if drive is None else drive.inertia(p.r)
        self._p = EQ.parameters(p, self.damping, self.drive_inertia)
        self.implementation = implementation
        #: whether the compiled fast path evaluates this model
        self.compiled = fast.resolve(implementation)
        self.spec = fast.model_spec(self)

    def __repr__(self) -> str:
        drive = "" if self.drive is None else f", drive={self.drive.kind!r}"
        return f"SpatialModel(variant={self.variant!r}, params={self.params!r}{drive})"

    # -- assembly --------------------------------------------------------------------------------

    def kinematics(self, x: np.ndarray) -> Kinematics:
        """Velocities, rotation and lever arm of a state (quaternions normalised, thesis §3.3;
        declared in model/equations.py)."""
        return Kinematics(**EQ.kinematics(EQ.NUMERIC, self._p, x))

    def _input_body(self, tau_b: npt.ArrayLike) -> np.ndarray:
        """Validated input torque τ_b as a 3-vector in B (z = 0 for the IMD)."""
        if self.has_imd:
            tau = S.real_vector(tau_b, "IMD input torque", (2, 3))
            if tau.shape == (3,):
                if tau[2] != 0.0:
                    raise ValueError("the IMD variant actuates only tau_x, tau_y; tau_z must be 0")
                tau = tau[:2]
            tau3 = np.array([tau[0], tau[1], 0.0])
        else:
            tau3 = S.real_vector(tau_b, "input torque", 3)
        return tau3

    def _solve_linear(self, M: np.ndarray, N: np.ndarray) -> np.ndarray:
        try:
            U = np.linalg.solve(M, N)
        except np.linalg.LinAlgError as exc:
            raise ModelError(f"singular constraint system ({exc})") from None
        if not np.all(np.isfinite(U)):
            raise ModelError("non-finite solution of the constraint system")
        return U

    def _solution(self, system: EQ.System, U: np.ndarray, tau3: np.ndarray) -> Solution:
        at = system.at
        return Solution(
            Pdot_b=U[at["Pdot_b"]],
            Ldot_b=U[at["Ldot_b"]],
            wdot_b=U[at["wdot_b"]],
            Pdot_r=U[at["Pdot_r"]],
            Ldot_r=U[at["Ldot_r"]],
            wdot_r=U[at["wdot_r"]],
            F_b=U[at["F_b"]],
            F_r=U[at["F_r"]],
            tau_rz=float(U[at["tau_rz"]][0]) if "tau_rz" in at else 0.0,
            tau_bz=float(U[at["tau_bz"]][0]) if "tau_bz" in at else 0.0,
            tau_b=tau3,
        )

    # -- public API ------------------------------------------------------------------------------

    def solve(self, x: np.ndarray, tau_b: npt.ArrayLike, k: Kinematics | None = None) -> Solution:
        """Solve M U = N at state ``x`` with input torque ``tau_b`` (in B; shape (2,) for IMD)."""
        x = S.check_state(x)
        k = self.kinematics(x) if k is None else k
        tau3 = self._input_body(tau_b)
        system = EQ.system(self._p, vars(k), self.structure, False, tau3)
        return self._solution(system, self._solve_linear(system.M, system.N), tau3)

    def derivative(
        self, x: np.ndarray, tau_b: npt.ArrayLike, k: Kinematics | None = None
    ) -> np.ndarray:
        """State derivative ẋ = f(x, τ_b) of thesis (3.36), quaternions normalised first.

        ``k``: the state's :meth:`kinematics`, if the caller has it already (the compiled path
        computes its own)."""
        if self.compiled:
            x = np.ascontiguousarray(S.check_state(x))
            tau3 = np.ascontiguousarray(self._input_body(tau_b))
            out = np.empty(S.STATE_SIZE)
            if fast.compiled.derivative(self.spec, x, tau3, out):
                raise ModelError("singular or non-finite constraint system")
            return out
        return self.derivative_python(x, tau_b, k)

    def derivative_python(
        self, x: np.ndarray, tau_b: npt.ArrayLike, k: Kinematics | None = None
    ) -> np.ndarray:
        """:meth:`derivative` by the straightforward path: M U = N assembled and solved whole."""
        x = S.check_state(x)
        k = self.kinematics(x) if k is None else k
        u = self.solve(x, tau_b, k)
        return self._derivative_from(k, u)

    def _derivative_from(self, k: Kinematics, u: Solution) -> np.ndarray:
        dx = np.empty(S.STATE_SIZE)
        dx[S.P_B] = k.v_b
        dx[S.MOM_B] = u.Pdot_b
        dx[S.Q_B] = quat.rate(k.q_b, k.w_b)
        dx[S.ANG_B] = u.Ldot_b
        dx[S.P_R] = k.v_r
        dx[S.MOM_R] = u.Pdot_r
        dx[S.Q_R] = quat.rate(k.q_r, k.w_r)
        dx[S.ANG_R] = u.Ldot_r
        return dx

    def inverse_dynamics(self, x: np.ndarray, Ldot_b_desired: npt.ArrayLike) -> Solution:
        """Torque that imposes L̇_b (thesis (4.2)–(4.5)); returns the full solution.

        ``Ldot_b_desired`` is (τ*_x, τ*_y, τ*_z) in W for three actuated torques, (τ*_x, τ*_y)
        for the IMD. The returned ``tau_b`` (in B) applied in :meth:`solve` reproduces the
        imposed components of L̇_b to round-off.
        """
        x = S.check_state(x)
        target = S.real_vector(Ldot_b_desired, f"{self.variant}: desired L̇_b", self.n_inputs)
        k = self.kinematics(x)
        system = EQ.system(self._p, vars(k), self.structure, True, target)
        U = self._solve_linear(system.M, system.N)
        tau3 = np.zeros(3)
        tau3[: self.n_inputs] = U[system.at["tau_b"]]
        return self._solution(system, U, tau3)

    # -- constraints, energy, consistent states ------------------------------------------------

    def velocity_jacobian(self, k: Kinematics) -> np.ndarray:
        """J with J v = 0 for v = [v_b, ω_b, v_r, ω_r] (12), the velocity-level constraints
        (model/equations.py)."""
        return EQ.velocity_jacobian(self._p, k.d_b, k.R_b[:, 2], self.structure)

    def residuals(self, x: np.ndarray, k: Kinematics | None = None) -> Residuals:
        """Constraint residuals of a state (model/equations.py); see :class:`Residuals`."""
        x = S.check_state(x)
        k = self.kinematics(x) if k is None else k
        left = EQ.residuals(EQ.NUMERIC, self._p, vars(k), x, self.structure)
        return Residuals(**{name: float(np.max(np.abs(v))) for name, v in left.items()})

    def energy(self, x: np.ndarray, k: Kinematics | None = None) -> float:
        """Total mechanical energy (J): kinetic + gravitational, potential zero at the ground
        (model/equations.py)."""
        x = S.check_state(x)
        k = self.kinematics(x) if k is None else k
        return float(EQ.energy(EQ.NUMERIC, self._p, vars(k), x))

    def kinetic_energy(self, x: np.ndarray) -> float:
        """Kinetic energy (J) of a state (model/equations.py)."""
        x = S.check_state(x)
        return float(EQ.kinetic_energy(EQ.NUMERIC, self._p, vars(self.kinematics(x))))

    def project(self, x: np.ndarray) -> np.ndarray:
        """The closest constraint-satisfying state (thesis §3.3 reset), in the kinetic-energy metric.

        Orientations are normalised and kept. Positions: the ball is put on the ground and the
        body on the joint, keeping the horizontal system COM (the mass-weighted closest point
        with orientations fixed). Velocities v = [v_b, ω_b, v_r, ω_r]: the M-orthogonal projection
        onto {J v = 0}, M = diag(m_b 1, I_b,W, m_r 1, I_r 1), i.e. the smallest change in kinetic
        energy norm.
        """
        x = _projectable(x)
        if self.compiled:
            x = np.ascontiguousarray(x)
            out = np.empty(S.STATE_SIZE)
            if fast.compiled.project(self.spec, x, out):
                raise ModelError("singular constraint Jacobian in the projection")
            return out
        return self.project_python(x)

    def project_python(self, x: np.ndarray) -> np.ndarray:
        """:meth:`project` by the straightforward path."""
        x = _projectable(x).copy()
        x[S.Q_B] = quat.normalize(x[S.Q_B])
        x[S.Q_R] = quat.normalize(x[S.Q_R])
        k = self.kinematics(x)
        grounded = EQ.grounded_positions(EQ.NUMERIC, self._p, x[S.P_B], x[S.P_R], k.d_b)
        x[S.P_R], x[S.P_B] = grounded["p_r"], grounded["p_b"]
        v = np.concatenate([k.v_b, k.w_b, k.v_r, k.w_r])
        J = self.velocity_jacobian(k)
        mass_inv = EQ.inverse_mass(self._p, k.R_b)  # the kinetic-energy metric's inverse
        A = J @ mass_inv @ J.T
        v = v - mass_inv @ J.T @ np.linalg.solve(A, J @ v)
        mom = EQ.momenta(EQ.NUMERIC, self._p, k.R_b, v[0:3], v[3:6], v[6:9], v[9:12])
        x[S.MOM_B], x[S.ANG_B], x[S.MOM_R], x[S.ANG_R] = (mom[n] for n in EQ.MOMENTA)
        return x

    def consistent_state(
        self,
        q_b: npt.ArrayLike = quat.IDENTITY,
        w_b: npt.ArrayLike = (0.0, 0.0, 0.0),
        w_r: npt.ArrayLike = (0.0, 0.0, 0.0),
        ball_xy: npt.ArrayLike = (0.0, 0.0),
        q_r: npt.ArrayLike = quat.IDENTITY,
    ) -> np.ndarray:
        """A constraint-consistent state from body attitude/rate, ball rate and ball position.

        The ball centre is at (x, y, r), the body COM at p_r + d_b; the ball velocity follows from
        rolling (3.32) and the body's from the joint. Where the given rates violate a velocity
        constraint of the variant (ball yaw, IMD), they are projected in the kinetic-energy metric.

        Args:
            q_b: body orientation (4,), normalised here.
            w_b: body angular velocity in W (3,), rad/s.
            w_r: ball angular velocity in W (3,), rad/s.
            ball_xy: ball centre position (2,), m.
            q_r: ball orientation (4,).
        """
        p = self.params
        q_b = quat.normalize(_unit_direction(S.real_vector(q_b, "q_b", 4), "q_b"))
        q_r = quat.normalize(_unit_direction(S.real_vector(q_r, "q_r", 4), "q_r"))
        w_b = S.real_vector(w_b, "w_b", 3)
        w_r = S.real_vector(w_r, "w_r", 3)
        ball_xy = S.real_vector(ball_xy, "ball_xy", 2)
        R_b = quat.to_matrix(q_b)
        d_b = R_b[:, 2] * p.l
        p_r = np.array([ball_xy[0], ball_xy[1], p.r], dtype=float)
        v = EQ.consistent_velocities(EQ.NUMERIC, self._p, d_b, w_b, w_r)
        mom = EQ.momenta(EQ.NUMERIC, self._p, R_b, v["v_b"], w_b, v["v_r"], w_r)
        x = S.join(p_r + d_b, mom["P_b"], q_b, mom["L_b"], p_r, mom["P_r"], q_r, mom["L_r"])
        return self.project(x)

    def linearize(
        self, x0: np.ndarray | None = None, u0: npt.ArrayLike | None = None
    ) -> linear.Linearization:
        """Continuous-time A, B about the consistent state ``x0`` (default upright rest) and
        input ``u0`` (default 0), in the minimal coordinates of :mod:`ballbot.model.linear`
        (tilt θ, yaw ψ, ball position and their rates), for ball_yaw and the IMD. Central
        differences through the exact solve; entries good to ~1e-9 relative (see there)."""
        return linear.linearize(self, x0, u0)

    # -- measurement interface -------------------------------------------------------------------

    def state_from_measurement(
        self,
        q_b: npt.ArrayLike,
        w_b: npt.ArrayLike,
        p_r: npt.ArrayLike,
        v_r: npt.ArrayLike,
        q_r: npt.ArrayLike = quat.IDENTITY,
    ) -> np.ndarray:
        """The consistent state a controller infers from what a robot measures.

        Body attitude ``q_b`` and rate ``w_b`` (IMU), ball position ``p_r`` and velocity ``v_r``
        (odometry). The ball's horizontal angular velocity follows from rolling (3.32); its yaw
        rate is taken as zero (constraint 3). Used by model-based controllers (docs/design.md §4).
        """
        p = self.params
        v_r = S.real_vector(v_r, "v_r", 3)
        p_r = S.real_vector(p_r, "p_r", 3)
        w_r = EQ.ball_rate(EQ.NUMERIC, p.r, v_r)
        return self.consistent_state(q_b, w_b, w_r, (p_r[0], p_r[1]), q_r)
