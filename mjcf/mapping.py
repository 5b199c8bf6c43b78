"""MuJoCo state (qpos, qvel) ↔ thesis state vector (3.13) — the only module with raw indices.

Thesis layout: ``x = [p_b, P_b, q_b, L_b, p_r, P_r, q_r, L_r]`` (W; docs/design.md §2).
MuJoCo's, for the tree world → ball → robot (all indices resolved from the joint names):

* slide joints ``ball_x/y/z``: qpos = ball-centre displacement from the ball body's ``pos``,
  qvel = v_r;
* ball joint ``ball_rot``: qpos = q_r (W ← R), qvel = ω_r expressed in R;
* ball joint ``robot_rot``: qpos = q_r* ∘ q_b (relative), qvel = (ω_b − ω_r) expressed in B —
  its z entry is the IMD constraint (3.45).

Ground height: the thesis ball sits at z = r; a soft MuJoCo contact at rest sits δ deeper
(the static penetration, :func:`ballbot.mjcf.builder.static_penetration`). The map shifts both
bodies vertically by δ (thesis z = MuJoCo z + δ) in both directions, so round trips are exact
and the thesis's upright rest state maps onto MuJoCo's contact equilibrium.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import mujoco
import numpy as np

from ballbot.model import quaternion as quat
from ballbot.model import state as S

from . import names as N
from .builder import form_of, static_equilibrium

if TYPE_CHECKING:
    from ballbot.model.drive import Drive

#: the state map's spec (:func:`map_spec`), in order: each field's name, size and C type.
#: tools/codegen.py writes ``mjcf/_loop.c``'s ``Map``, its unpacking and the fields' offsets from
#: this list (``mjcf/_map.h``), so the two sides read one layout. ``form``: 0 the tree (the ball's
#: slide joints ``slide_*``, ``ball_origin``), 1 the free bodies (``z_shift_robot``); ``motor``:
#: the actuator of each body axis (−1: none) of the ``nu`` the model has.
MAP_FIELDS = (
    ("form", 1, "int"), ("ball_qpos", 1, "int"), ("robot_qpos", 1, "int"),
    ("ball_dof", 1, "int"), ("robot_dof", 1, "int"), ("slide_qpos", 3, "int"),
    ("slide_dof", 3, "int"), ("slide_axis", 9, "double"), ("ball_origin", 3, "double"),
    ("z_shift", 1, "double"), ("z_shift_robot", 1, "double"), ("motor", 3, "int"),
    ("nu", 1, "int"), ("m_b", 1, "double"), ("m_r", 1, "double"), ("lever_b", 3, "double"),
    ("I_b", 9, "double"), ("I_r", 9, "double"),
)  # fmt: skip
#: the entries of the state map's spec
MAP_SIZE = sum(size for _, size, _ in MAP_FIELDS)


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i: int = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise ValueError(f"model has no {kind.name[6:].lower()} named {name!r}")
    return i


@dataclass(frozen=True)
class Layout:
    """Addresses and inertial constants of a compiled ballbot model, resolved by name."""

    slide_qpos: np.ndarray  # (3,)
    slide_dof: np.ndarray  # (3,)
    slide_axis: np.ndarray  # (3, 3), rows: joint axes in W
    ball_qpos: int  # ball_rot: 4 qpos entries from here
    ball_dof: int  # ball_rot: 3 dofs from here
    robot_qpos: int
    robot_dof: int
    ball_origin: np.ndarray  # ball centre in W at qpos = 0
    lever_b: np.ndarray  # ball centre → robot COM, in B (0, 0, l)
    m_b: float
    I_b: np.ndarray  # (3, 3) about the robot COM, in B
    m_r: float
    I_r: np.ndarray  # (3, 3) about the ball centre, in R
    ball_body: int
    robot_body: int
    ball_geom: int

    @classmethod
    def of(cls, model: mujoco.MjModel) -> Layout:
        J = mujoco.mjtObj.mjOBJ_JOINT
        slides = [_id(model, J, n) for n in N.SLIDE_JOINTS]
        jb, jr = _id(model, J, N.BALL_JOINT), _id(model, J, N.ROBOT_JOINT)
        for j, kind in zip([*slides, jb, jr], ["SLIDE"] * 3 + ["BALL"] * 2, strict=True):
            if model.jnt_type[j] != getattr(mujoco.mjtJoint, f"mjJNT_{kind}"):
                raise ValueError(f"joint {mujoco.mj_id2name(model, J, j)!r} must be {kind.lower()}")
        ball = _id(model, mujoco.mjtObj.mjOBJ_BODY, N.BALL_BODY)
        robot = _id(model, mujoco.mjtObj.mjOBJ_BODY, N.ROBOT_BODY)
        if model.body_parentid[ball] != 0 or model.body_parentid[robot] != ball:
            raise ValueError("expected the tree world -> ball -> robot")
        if np.any(model.body_quat[ball] != [1, 0, 0, 0]) or np.any(
            model.body_quat[robot] != [1, 0, 0, 0]
        ):
            raise ValueError("ball and robot bodies must not be rotated at qpos0")
        anchor = model.jnt_pos[jr]  # robot_rot anchor in the robot frame
        if np.max(np.abs(model.body_pos[robot] + anchor)) > 1e-12:
            raise ValueError("robot_rot must be located at the ball centre")
        parts = descendants(model, robot)

        def inertia(body: int) -> np.ndarray:
            R = quat.to_matrix(model.body_iquat[body])
            I: np.ndarray = R @ np.diag(model.body_inertia[body]) @ R.T
            return I

        m_b, I_b = float(model.body_mass[robot]), inertia(robot)
        com = model.body_ipos[robot]
        if parts:  # a drive's wheels (mjcf/drive.py): the body is their rigid composite
            m_b, com, I_b = composite_at_qpos0(model, [robot, *parts], robot)
        if np.max(np.abs(model.body_ipos[ball])) > 0 or np.max(np.abs(com)) > 1e-9:
            raise ValueError("ball and robot bodies must have their origin at their COM (the "
                             "robot's with the parts it carries)")  # fmt: skip

        return cls(
            slide_qpos=np.array([model.jnt_qposadr[j] for j in slides]),
            slide_dof=np.array([model.jnt_dofadr[j] for j in slides]),
            slide_axis=np.array([model.jnt_axis[j] for j in slides]),
            ball_qpos=int(model.jnt_qposadr[jb]),
            ball_dof=int(model.jnt_dofadr[jb]),
            robot_qpos=int(model.jnt_qposadr[jr]),
            robot_dof=int(model.jnt_dofadr[jr]),
            ball_origin=model.body_pos[ball].copy(),
            lever_b=-anchor.copy(),
            m_b=m_b,
            I_b=I_b,
            m_r=float(model.body_mass[ball]),
            I_r=inertia(ball),
            ball_body=ball,
            robot_body=robot,
            ball_geom=_id(model, mujoco.mjtObj.mjOBJ_GEOM, N.BALL_GEOM),
        )


def descendants(model: mujoco.MjModel, ancestor: int) -> list[int]:
    """The bodies below ``ancestor`` in the kinematic tree."""
    out = []
    for body in range(model.nbody):
        b = body
        while b > 0:
            b = int(model.body_parentid[b])
            if b == ancestor:
                out.append(body)
                break
    return out


def composite_at_qpos0(
    model: mujoco.MjModel, bodies: list[int], frame_body: int
) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, COM, inertia about the COM) of ``bodies`` locked at qpos0, in ``frame_body``'s
    frame (its origin and axes)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    R0 = data.xmat[frame_body].reshape(3, 3)
    origin = data.xpos[frame_body]
    mass, first = 0.0, np.zeros(3)
    for b in bodies:
        mass += float(model.body_mass[b])
        first += float(model.body_mass[b]) * (R0.T @ (data.xipos[b] - origin))
    com = first / mass
    I = np.zeros((3, 3))
    for b in bodies:
        m = float(model.body_mass[b])
        R = R0.T @ data.ximat[b].reshape(3, 3)
        d = R0.T @ (data.xipos[b] - origin) - com
        I += R @ np.diag(model.body_inertia[b]) @ R.T + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, I


@dataclass(frozen=True)
class Velocities:
    """World-frame kinematics of a MuJoCo state (what the thesis map needs)."""

    q_b: np.ndarray
    q_r: np.ndarray
    w_b: np.ndarray
    w_r: np.ndarray
    v_r: np.ndarray
    relative_rate_b: np.ndarray  # (ω_b − ω_r) in B: robot_rot's qvel


def state_map(model: mujoco.MjModel, drive: Drive | None = None) -> StateMap | FreeBodyMap:
    """The state map for a compiled ballbot model of either form; ``drive``: the drive a
    drive-level model (mjcf/drive.py) was built with, whose motors :meth:`_Common.ctrl` drives."""
    if form_of(model) == "freebody":
        if drive is not None:
            raise ValueError("the drive-level twin is of the tree form")
        return FreeBodyMap(model)
    smap = StateMap(model)
    smap.drive = drive
    return smap


class _Common:
    """What both forms share: contact force, actuators, writing a state."""

    if TYPE_CHECKING:  # each form defines it

        def from_thesis(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def _init_common(self, model: mujoco.MjModel) -> None:
        self.model = model
        A = mujoco.mjtObj.mjOBJ_ACTUATOR
        self._motors = [mujoco.mj_name2id(model, A, name) for name in N.MOTORS]
        self.ball_body = _id(model, mujoco.mjtObj.mjOBJ_BODY, N.BALL_BODY)
        self.robot_body = _id(model, mujoco.mjtObj.mjOBJ_BODY, N.ROBOT_BODY)
        self.ball_geom = _id(model, mujoco.mjtObj.mjOBJ_GEOM, N.BALL_GEOM)
        #: the IMD pair's sphere on the robot (-1: a model without the pair)
        self.imd_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, N.IMD_GEOMS[1])

    def set_state(self, data: mujoco.MjData, x: np.ndarray) -> None:
        """Write a thesis state into ``data`` (qpos, qvel; call ``mj_forward`` after)."""
        data.qpos[:], data.qvel[:] = self.from_thesis(x)

    def _contact_wrench(
        self, data: mujoco.MjData, gid: int
    ) -> tuple[np.ndarray, np.ndarray, mujoco.MjContact | None]:
        """(force in W (3,), torque in W (3,), contact or None) that the first active contact
        of geom ``gid`` exerts on that geom (zeros and None: no such contact)."""
        for i in range(data.ncon if gid >= 0 else 0):
            c = data.contact[i]
            if c.efc_address < 0 or gid not in (c.geom1, c.geom2):
                continue
            f6 = np.zeros(6)
            mujoco.mj_contactForce(self.model, data, i, f6)
            frame = c.frame.reshape(3, 3)  # rows: normal (geom1 → geom2), tangents, in W
            # mj_contactForce gives the force geom1 exerts on geom2, in the contact frame
            sign = 1.0 if c.geom2 == gid else -1.0
            return sign * (frame.T @ f6[:3]), sign * (frame.T @ f6[3:]), c
        return np.zeros(3), np.zeros(3), None

    def ball_contact(
        self, data: mujoco.MjData
    ) -> tuple[np.ndarray, np.ndarray, mujoco.MjContact | None]:
        """(force on the ball from the ground in W (3,), torque on it in W (3,), contact or None)."""
        return self._contact_wrench(data, self.ball_geom)

    def imd_torque(self, data: mujoco.MjData) -> float:
        """The IMD pair's constraint torque on the robot about body z (N m): the thesis's τ_bz
        (constraint 4's torque, +z_b on the body, −z_b on the ball). 0 without the pair or
        its contact (docs/mjcf.md)."""
        _, torque, _ = self._contact_wrench(data, self.imd_geom)
        return float(data.xmat[self.robot_body].reshape(3, 3)[:, 2] @ torque)

    #: the drive of a drive-level model (its motors take the wheels' torques), None: ideal
    drive: Drive | None = None

    def ctrl(self, tau_b: np.ndarray) -> np.ndarray:
        """``data.ctrl`` for the body-frame torque ``tau_b`` (3,), by actuator name: the three
        (IMD: two) ideal motors, or a drive's motor torques (Drive.motor_torques, the inverse
        of D.2; MuJoCo clamps them to their ctrlrange: saturation at the motors)."""
        u = np.zeros(self.model.nu)
        if self.drive is not None:
            return self._drive_ctrl(tau_b, u)
        for i, a in enumerate(self._motors):
            if a >= 0:
                u[a] = tau_b[i]
            elif tau_b[i] != 0.0:
                raise ValueError(
                    f"{N.MOTORS[i]} is not actuated in this model (IMD: tau_z must be 0)"
                )
        return u


    def _drive_ctrl(self, tau_b: np.ndarray, u: np.ndarray) -> np.ndarray:
        drive = cast("Drive", self.drive)
        n_inputs = 3 if self.imd_geom < 0 else 2
        if n_inputs == 2 and tau_b[2] != 0.0:
            raise ValueError("tau_z is not actuated in this model (IMD: tau_z must be 0)")
        r = float(self.model.geom_size[self.ball_geom][0])
        motors = drive.motor_torques(tau_b, r, n_inputs)
        u[self._drive_actuators(drive)] = motors
        return u

    def _drive_actuators(self, drive: Drive) -> list[int]:
        """The motors' actuator ids, in the order of the drive's driven wheels (looked up
        once: a closed loop asks at every step)."""
        cached = getattr(self, "_drive_ids", None)
        if cached is None or cached[0] is not drive:
            ids = [_id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, N.WHEEL_MOTOR.format(i))
                   for i, c in enumerate(drive.contacts) if c.driven]  # fmt: skip
            cached = self._drive_ids = (drive, ids)
        return cached[1]


class StateMap(_Common):
    """Both directions of the state mapping for one compiled model (tree form)."""

    form = "tree"

    def __init__(self, model: mujoco.MjModel, z_shift: float | None = None) -> None:
        self._init_common(model)
        self.layout = Layout.of(model)
        #: thesis z − MuJoCo z (m); default: the static penetration δ of this model
        self.z_shift = static_equilibrium(model)[0] if z_shift is None else float(z_shift)

    # -- MuJoCo → thesis ----------------------------------------------------------------------

    def velocities(self, qpos: np.ndarray, qvel: np.ndarray) -> Velocities:
        L = self.layout
        q_r = quat.normalize(np.asarray(qpos[L.ball_qpos : L.ball_qpos + 4], dtype=float))
        q_rel = quat.normalize(np.asarray(qpos[L.robot_qpos : L.robot_qpos + 4], dtype=float))
        q_b = quat.product(q_r, q_rel)
        w_r = quat.to_matrix(q_r) @ qvel[L.ball_dof : L.ball_dof + 3]
        rel = np.array(qvel[L.robot_dof : L.robot_dof + 3], dtype=float)
        w_b = w_r + quat.to_matrix(q_b) @ rel
        v_r = L.slide_axis.T @ qvel[L.slide_dof]
        return Velocities(q_b, q_r, w_b, w_r, v_r, rel)

    def ball_position(self, qpos: np.ndarray) -> np.ndarray:
        """Ball centre in thesis coordinates (z shifted by δ)."""
        L = self.layout
        p = L.ball_origin + L.slide_axis.T @ qpos[L.slide_qpos]
        shifted: np.ndarray = p + np.array([0.0, 0.0, self.z_shift])
        return shifted

    def to_thesis(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Thesis state (26,) of a MuJoCo state."""
        L = self.layout
        k = self.velocities(qpos, qvel)
        p_r = self.ball_position(qpos)
        R_b, R_r = quat.to_matrix(k.q_b), quat.to_matrix(k.q_r)
        d_b = R_b @ L.lever_b
        v_b = k.v_r + np.cross(k.w_b, d_b)
        return S.join(
            p_r + d_b,
            L.m_b * v_b,
            k.q_b,
            R_b @ L.I_b @ R_b.T @ k.w_b,
            p_r,
            L.m_r * k.v_r,
            k.q_r,
            R_r @ L.I_r @ R_r.T @ k.w_r,
        )

    # -- thesis → MuJoCo ----------------------------------------------------------------------

    def from_thesis(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(qpos, qvel) of a thesis state. The body's position and momentum are implied by the
        joint in MuJoCo; a state that violates constraint 1 loses that violation."""
        L = self.layout
        x = S.check_state(x)
        qpos = np.array(self.model.qpos0, dtype=float)
        qvel = np.zeros(self.model.nv)
        p_r = x[S.P_R] - np.array([0.0, 0.0, self.z_shift])
        qpos[L.slide_qpos] = L.slide_axis @ (p_r - L.ball_origin)
        qvel[L.slide_dof] = L.slide_axis @ (x[S.MOM_R] / L.m_r)
        q_b, q_r = quat.normalize(x[S.Q_B]), quat.normalize(x[S.Q_R])
        R_b, R_r = quat.to_matrix(q_b), quat.to_matrix(q_r)
        w_b = np.linalg.solve(R_b @ L.I_b @ R_b.T, x[S.ANG_B])
        w_r = np.linalg.solve(R_r @ L.I_r @ R_r.T, x[S.ANG_R])
        qpos[L.ball_qpos : L.ball_qpos + 4] = q_r
        qpos[L.robot_qpos : L.robot_qpos + 4] = quat.product(quat.conjugate(q_r), q_b)
        qvel[L.ball_dof : L.ball_dof + 3] = R_r.T @ w_r
        qvel[L.robot_dof : L.robot_dof + 3] = R_b.T @ (w_b - w_r)
        return qpos, qvel

    # -- accelerations, contact, actuators ------------------------------------------------------

    def accelerations(self, data: mujoco.MjData) -> dict[str, np.ndarray]:
        """World-frame ω̇_b, ω̇_r and ball acceleration a_r from ``data.qacc`` (after mj_forward).

        ω_r = R_r ν_r ⇒ ω̇_r = R_r ν̇_r (the ω × ω term vanishes); ω_b = ω_r + R_b ν_rel ⇒
        ω̇_b = ω̇_r + R_b ν̇_rel + ω_b × (R_b ν_rel).
        """
        L = self.layout
        k = self.velocities(data.qpos, data.qvel)
        R_b, R_r = quat.to_matrix(k.q_b), quat.to_matrix(k.q_r)
        wdot_r = R_r @ data.qacc[L.ball_dof : L.ball_dof + 3]
        rel_w = R_b @ k.relative_rate_b
        wdot_b = wdot_r + R_b @ data.qacc[L.robot_dof : L.robot_dof + 3] + np.cross(k.w_b, rel_w)
        a_r = L.slide_axis.T @ data.qacc[L.slide_dof]
        return {"wdot_b": wdot_b, "wdot_r": wdot_r, "a_r": a_r}


class FreeBodyMap(_Common):
    """The state mapping of the free-body form: two free joints, as the thesis state itself.

    Free joints: qpos = (body origin in W, orientation), qvel = (linear velocity in W,
    angular velocity in the body frame). Both bodies are shifted vertically: the ball by its
    static penetration δ, the robot by δ + s (s: the soft joint's static sag), so the thesis's
    upright rest state maps onto MuJoCo's equilibrium.
    """

    form = "freebody"

    def __init__(self, model: mujoco.MjModel) -> None:
        self._init_common(model)
        J = mujoco.mjtObj.mjOBJ_JOINT
        jb, jr = _id(model, J, N.BALL_FREE), _id(model, J, N.ROBOT_FREE)
        for j in (jb, jr):
            if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE:
                raise ValueError(f"joint {mujoco.mj_id2name(model, J, j)!r} must be free")
        self.ball_qpos, self.ball_dof = int(model.jnt_qposadr[jb]), int(model.jnt_dofadr[jb])
        self.robot_qpos, self.robot_dof = int(model.jnt_qposadr[jr]), int(model.jnt_dofadr[jr])
        self.m_b = float(model.body_mass[self.robot_body])
        self.m_r = float(model.body_mass[self.ball_body])
        R = quat.to_matrix(model.body_iquat[self.robot_body])
        self.I_b = R @ np.diag(model.body_inertia[self.robot_body]) @ R.T
        R = quat.to_matrix(model.body_iquat[self.ball_body])
        self.I_r = R @ np.diag(model.body_inertia[self.ball_body]) @ R.T
        site = _id(model, mujoco.mjtObj.mjOBJ_SITE, N.JOINT_SITE)
        self.lever_b = -model.site_pos[site].copy()  # ball centre → robot COM, in B
        delta, sag = static_equilibrium(model)
        self.z_shift = delta  # ball
        self.z_shift_robot = delta + sag

    def velocities(self, qpos: np.ndarray, qvel: np.ndarray) -> Velocities:
        q_r = quat.normalize(np.asarray(qpos[self.ball_qpos + 3 : self.ball_qpos + 7], dtype=float))
        q_b = quat.normalize(
            np.asarray(qpos[self.robot_qpos + 3 : self.robot_qpos + 7], dtype=float)
        )
        w_r = quat.to_matrix(q_r) @ qvel[self.ball_dof + 3 : self.ball_dof + 6]
        R_b = quat.to_matrix(q_b)
        w_b = R_b @ qvel[self.robot_dof + 3 : self.robot_dof + 6]
        v_r = np.array(qvel[self.ball_dof : self.ball_dof + 3], dtype=float)
        return Velocities(q_b, q_r, w_b, w_r, v_r, R_b.T @ (w_b - w_r))

    def ball_position(self, qpos: np.ndarray) -> np.ndarray:
        p_r: np.ndarray = np.array(qpos[self.ball_qpos : self.ball_qpos + 3]) + np.array(
            [0.0, 0.0, self.z_shift]
        )
        return p_r

    def robot_position(self, qpos: np.ndarray) -> np.ndarray:
        p_b: np.ndarray = np.array(qpos[self.robot_qpos : self.robot_qpos + 3]) + np.array(
            [0.0, 0.0, self.z_shift_robot]
        )
        return p_b

    def joint_gap(self, qpos: np.ndarray) -> float:
        """|robot's joint point − ball centre| (m), the violation of constraint 1 (3.21)."""
        q_b = quat.normalize(
            np.asarray(qpos[self.robot_qpos + 3 : self.robot_qpos + 7], dtype=float)
        )
        joint = (
            np.array(qpos[self.robot_qpos : self.robot_qpos + 3])
            - quat.to_matrix(q_b) @ self.lever_b
        )
        return float(np.linalg.norm(joint - qpos[self.ball_qpos : self.ball_qpos + 3]))

    def joint_gaps(self, qpos_rows: np.ndarray) -> np.ndarray:
        """:meth:`joint_gap` of many states at once (rows of qpos)."""
        qpos_rows = np.asarray(qpos_rows, dtype=float).reshape(-1, self.model.nq)
        q = qpos_rows[:, self.robot_qpos + 3 : self.robot_qpos + 7]
        R = quat.to_matrices(q / np.linalg.norm(q, axis=1)[:, None])
        joint = qpos_rows[:, self.robot_qpos : self.robot_qpos + 3] - R @ self.lever_b
        gaps: np.ndarray = np.linalg.norm(
            joint - qpos_rows[:, self.ball_qpos : self.ball_qpos + 3], axis=1
        )
        return gaps

    def to_thesis(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        k = self.velocities(qpos, qvel)
        R_b, R_r = quat.to_matrix(k.q_b), quat.to_matrix(k.q_r)
        v_b = np.array(qvel[self.robot_dof : self.robot_dof + 3], dtype=float)
        return S.join(
            self.robot_position(qpos),
            self.m_b * v_b,
            k.q_b,
            R_b @ self.I_b @ R_b.T @ k.w_b,
            self.ball_position(qpos),
            self.m_r * k.v_r,
            k.q_r,
            R_r @ self.I_r @ R_r.T @ k.w_r,
        )

    def from_thesis(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = S.check_state(x)
        qpos = np.array(self.model.qpos0, dtype=float)
        qvel = np.zeros(self.model.nv)
        q_b, q_r = quat.normalize(x[S.Q_B]), quat.normalize(x[S.Q_R])
        R_b, R_r = quat.to_matrix(q_b), quat.to_matrix(q_r)
        qpos[self.ball_qpos : self.ball_qpos + 3] = x[S.P_R] - np.array([0.0, 0.0, self.z_shift])
        qpos[self.ball_qpos + 3 : self.ball_qpos + 7] = q_r
        qpos[self.robot_qpos : self.robot_qpos + 3] = x[S.P_B] - np.array(
            [0.0, 0.0, self.z_shift_robot]
        )
        qpos[self.robot_qpos + 3 : self.robot_qpos + 7] = q_b
        qvel[self.ball_dof : self.ball_dof + 3] = x[S.MOM_R] / self.m_r
        qvel[self.ball_dof + 3 : self.ball_dof + 6] = R_r.T @ np.linalg.solve(
            R_r @ self.I_r @ R_r.T, x[S.ANG_R]
        )
        qvel[self.robot_dof : self.robot_dof + 3] = x[S.MOM_B] / self.m_b
        qvel[self.robot_dof + 3 : self.robot_dof + 6] = R_b.T @ np.linalg.solve(
            R_b @ self.I_b @ R_b.T, x[S.ANG_B]
        )
        return qpos, qvel

    def accelerations(self, data: mujoco.MjData) -> dict[str, np.ndarray]:
        """World-frame ω̇_b, ω̇_r, a_r from ``data.qacc`` (free joints: ω̇ = R ν̇)."""
        k = self.velocities(data.qpos, data.qvel)
        return {
            "wdot_b": quat.to_matrix(k.q_b) @ data.qacc[self.robot_dof + 3 : self.robot_dof + 6],
            "wdot_r": quat.to_matrix(k.q_r) @ data.qacc[self.ball_dof + 3 : self.ball_dof + 6],
            "a_r": np.array(data.qacc[self.ball_dof : self.ball_dof + 3]),
        }


def map_spec(state_map: StateMap | FreeBodyMap) -> np.ndarray:
    """The state map (either form) as the compiled MuJoCo loop reads it
    (:func:`ballbot.mjcf.plant.mj_spec`): its indices, the z shifts, the motors and the
    inertials, in the float layout of :data:`MAP_SIZE` entries that ``mjcf/_loop.c``'s ``Map``
    unpacks."""
    # the tree map keeps its indices and inertials in a Layout, the free-body map on itself
    src: Layout | FreeBodyMap = state_map.layout if isinstance(state_map, StateMap) else state_map
    tree = isinstance(src, Layout)
    values: dict[str, Any] = {
        "form": 0 if tree else 1,
        "ball_qpos": src.ball_qpos, "robot_qpos": src.robot_qpos,
        "ball_dof": src.ball_dof, "robot_dof": src.robot_dof,
        "z_shift": state_map.z_shift, "motor": [float(a) for a in state_map._motors],
        "nu": state_map.model.nu, "m_b": src.m_b, "m_r": src.m_r, "lever_b": src.lever_b,
        "I_b": src.I_b, "I_r": src.I_r,
    }  # fmt: skip
    if isinstance(src, Layout):  # the ball's slide joints
        values.update(slide_qpos=src.slide_qpos, slide_dof=src.slide_dof,
                      slide_axis=src.slide_axis, ball_origin=src.ball_origin)  # fmt: skip
    else:
        values["z_shift_robot"] = src.z_shift_robot
    parts = []
    for name, size, _ in MAP_FIELDS:
        value = np.asarray(values.get(name, np.zeros(size)), dtype=float).reshape(-1)
        if value.size != size:
            raise ValueError(f"the state map's {name} has {value.size} entries, not {size}")
        parts.append(value)
    return np.concatenate(parts)
