"""The drive-level MJCF twin: omniwheels with passive rollers, or the inverse mouse-ball drive's
rollers, built on stock MuJoCo from a :class:`ballbot.model.drive.Drive` (docs/mjcf.md, "The
drive-level files").

The ideal files apply τ_b between body and ball as three motors on ``robot_rot``. Here each
contact of the drive is a wheel on the robot body, on the ball's side of the contact, and the
torques reach the ball through friction only:

* **wheel** (``ballbot_wheel<i>``): two joints, a radial ``slide`` (the suspension: a spring
  pressing the wheel onto the ball with a preload, critically damped) and the ``hinge``
  ``wheel<i>`` about its axle, directed so that its rate is φ̇_i = S_i ω_rel of
  model/drive.py (D.1). The hinge's armature makes the spin inertia the drive's J_i (the wheel's
  own axial inertia and the rollers' included), so the standalone model with the same drive sees
  the same inertia;
* **rollers** (``ballbot_roller<i>_<k>``): ``ROLLERS`` bodies around the rim, each on a passive
  hinge along the rim's tangent, with a prolate spheroid (an ``ellipsoid`` geom) that touches the
  ball through an explicit contact ``<pair>``. A spheroid with semi-axes b (across) and
  a = √(b ρ) (along its axle), centred at ρ − b from the wheel's axle, has the wheel's radius ρ
  to second order in the angle (a barrel roller's job): the rim is round to 0.13 % at 12
  rollers. The roller's spin leaves the ball free across the drive direction, as an omniwheel's
  rollers do;
* **motors** ``motor<i>`` on the driven wheels' hinges, with the drive's gear and a
  ``ctrlrange`` of the parameter set's motor torque limit (``[drive] motor_torque_limit``).

The robot body's inertial is what is left of the parameter set's m_b and I_b (about the COM, at
l above the ball centre) once the wheels and rollers are placed, so that the robot's rigid
composite (wheels locked) is the parameter set's body (:func:`ballbot.mjcf.mapping.Layout` reads
the composite).

The IMD's rollers are plain cylinders in the real drive; the ball slides along them across the
drive direction. Stock MuJoCo's contacts have isotropic friction, so here they are omniwheels
too: the same wheel with passive rollers, which leaves the ball free in the same direction (the
stated substitute; docs/mjcf.md).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ballbot.model import BallbotParams
from ballbot.model.drive import Drive

from . import names as N
from .builder import (
    TwinError,
    _bisect,
    _header,
    _scene_for,
    _with_shipped_defaults,
    _without_globals,
    build_spec,
    compile_scene,
    full_precision,
    xml_path,
)
from .mapping import composite_at_qpos0, descendants

#: passive rollers per wheel: the rim's radius ripples by 0.13 % at 12 (module docstring); the
#: steady figures change by < 0.05 % from 12 to 24 (docs/mjcf.md)
ROLLERS = 12
#: a roller's half-width b across its axle as a fraction of the wheel radius ρ
ROLLER_WIDTH = 0.3
ROLLER_MASS = 5e-3  # kg: a small omniwheel roller's (its spin adds 4.5e-7 kg m² about its axle)
#: viscous damping of a roller's spin (N m s/rad): a free roller stops within ~50 ms instead of
#: spinning up under soft contacts (MuJoCo's default options); across the ball's 74× lever
#: (r/b)² it adds 7e-4 N m s/rad to the ball's lateral rolling, 0.15 % of D_v = 0.5
ROLLER_DAMPING = 1e-5
#: the wheel's own mass where the parameter set gives none (kg); it rides with the body either way
WHEEL_MASS = 0.27
#: how far the suspension's spring is compressed at its preload (m): stiffness = preload / this
SQUEEZE = 0.04
#: the suspension's damping ratio (critical; 3 was tried against the coarse-step chatter of
#: mjcf/README.md and changed nothing)
SUSPENSION_DAMPING = 1.0
#: the convex collider's tolerance in the drive scenes (MuJoCo's default: 1e-6). A roller is an
#: ellipsoid, which MuJoCo collides with the ball by its general convex routine; at the default
#: tolerance its contact point and normal do not follow motions below ~1e-5 m, and the robot's
#: small-signal dynamics are wrong: the balance pole of kugle's omni twin is 3.90 /s there, of
#: cmu's IMD twin 2.93 /s, against 5.27 and 4.14 of the standalone model with the drive (docs/
#: mjcf.md, "The drive-level twin"). At 1e-10 both agree to 0.15 % (validation/linearization.py,
#: drive_balance_poles)
CCD_TOLERANCE = 1e-10
FRICTION = 1.5  # sliding friction of a roller on the ball (elliptic cone, condim 3)
#: the roller contacts' solref and solimp: the ball's own (mjcf/ballbot.xml, ballbot_collision)
ROLLER_SOLREF = (0.002, 1.0)
ROLLER_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: the variant each drive kind drives: the omniwheels give all three torques, the IMD two
VARIANT = {"omni": "ball_yaw", "imd-rollers": "imd"}


def variant_of(drive: Drive) -> str:
    return VARIANT[drive.kind]


def preload(params: BallbotParams, drive: Drive) -> float:
    """Each wheel's normal force at rest (N): the body's weight shared by the contacts' vertical
    components, as on a ballbot that stands on its wheels (Kugle: 16.154 × 9.82 / (3 cos 45°) =
    74.8 N). The ball joint carries the weight here; the preload only sets the friction the
    drive has to work with."""
    cz = float(np.mean([c.normal[2] for c in drive.contacts]))
    if cz <= 1e-6:
        raise TwinError(f"the {drive.kind} drive's contacts are not above the ball's equator")
    return params.m_b * params.g / (len(drive.contacts) * cz)


def _quat(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.column_stack([x, y, z]).reshape(-1))
    return q


def _wheel_parts(rho: float) -> tuple[float, float, float]:
    """(b, a, R_c): a roller's semi-axes across and along its axle, and its centre's distance
    from the wheel's axle (module docstring)."""
    b = ROLLER_WIDTH * rho
    return b, math.sqrt(b * rho), rho - b


def add_drive(
    spec: mujoco.MjSpec,
    params: BallbotParams,
    drive: Drive,
    rollers: int = ROLLERS,
) -> None:
    """Replace the ideal motors of a tree-form ``spec`` (built for ``params``) by ``drive``'s
    wheels, ``rollers`` rollers on each, and motors (module docstring). The wheels sit at zero
    penetration; the builder moves them to their rest (:func:`build_drive_spec`)."""
    if rollers < 3:
        raise ValueError(f"a wheel needs at least 3 rollers around its rim, not {rollers}")
    for name in N.MOTORS:
        if (a := spec.actuator(name)) is not None:
            spec.delete(a)
    robot = spec.body(N.ROBOT_BODY)
    # every element in the robot files' own class, immune to an including scene's defaults
    cls = spec.find_default("ballbot")
    ball_centre = np.array([0.0, 0.0, -params.l])
    k = preload(params, drive) / SQUEEZE
    wheel_mass = WHEEL_MASS if drive.wheel_mass is None else drive.wheel_mass
    for i, c in enumerate(drive.contacts):
        n, t = np.asarray(c.normal), np.asarray(c.direction)
        w = np.cross(n, t)
        rho = c.radius
        b, a, rc = _wheel_parts(rho)
        # wheel frame: x towards the ball centre (the slide), z = −w (the hinge: its rate is
        # +S_i ω_rel, D.1), y = z × x
        x, z = -n, -w
        wheel = robot.add_body(name=N.WHEEL_BODY.format(i), pos=ball_centre + (params.r + rho) * n,
                               quat=_quat(x, np.cross(z, x), z))  # fmt: skip
        own = 0.5 * wheel_mass * (0.6 * rho) ** 2  # a wheel's mass near its rim, not a disc's
        # MjSpec's ipos is undefined (NaN) until set, and then the compiler moves the COM
        wheel.mass, wheel.ipos, wheel.inertia = wheel_mass, [0.0, 0.0, 0.0], [own / 2, own / 2, own]
        wheel.explicitinertial = True
        mount = wheel.add_joint(default=cls, name=N.MOUNT_JOINT.format(i), type=mujoco.mjtJoint.mjJNT_SLIDE,
                                axis=[1.0, 0.0, 0.0])  # fmt: skip
        mount.stiffness = [k, 0.0, 0.0]
        mount.springref = SQUEEZE
        carried = wheel_mass + rollers * ROLLER_MASS  # what moves on the slide
        mount.damping = [2.0 * SUSPENSION_DAMPING * math.sqrt(k * carried), 0.0, 0.0]
        hinge = wheel.add_joint(default=cls, name=N.WHEEL_JOINT.format(i), type=mujoco.mjtJoint.mjJNT_HINGE,
                                axis=[0.0, 0.0, 1.0])  # fmt: skip
        armature = c.inertia - own - rollers * ROLLER_MASS * rc**2
        if armature < 0.0:
            raise TwinError(
                f"the drive's wheel inertia {c.inertia:g} kg m² is less than its own wheel's "
                f"{own + rollers * ROLLER_MASS * rc**2:.3g} (mass {wheel_mass:g} kg at radius "
                f"{rho:g} m); give the drive's inertia or a lighter wheel"
            )
        hinge.armature = armature
        wheel.add_geom(default=cls, name=N.WHEEL_VISUAL.format(i), type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                       size=[0.55 * rho, 0.35 * b, 0.0], contype=0, conaffinity=0, group=2,
                       rgba=[0.75, 0.75, 0.78, 1.0])  # fmt: skip
        for j in range(rollers):
            phi = 2.0 * math.pi * j / rollers
            radial = np.array([math.cos(phi), math.sin(phi), 0.0])
            axle = np.array([-math.sin(phi), math.cos(phi), 0.0])
            name = N.ROLLER.format(i, j)
            roller = wheel.add_body(name=name, pos=rc * radial,
                                    quat=_quat(radial, np.cross(axle, radial), axle))  # fmt: skip
            roller.mass, roller.ipos, roller.explicitinertial = ROLLER_MASS, [0.0, 0.0, 0.0], True
            across = 0.2 * ROLLER_MASS * (a * a + b * b)
            roller.inertia = [across, across, 0.4 * ROLLER_MASS * b * b]
            spin = roller.add_joint(default=cls, name=name, type=mujoco.mjtJoint.mjJNT_HINGE,
                                    axis=[0.0, 0.0, 1.0])  # fmt: skip
            spin.damping = [ROLLER_DAMPING, 0.0, 0.0]
            roller.add_geom(default=cls, name=name, type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[b, b, a],
                            contype=0, conaffinity=0, group=2,
                            rgba=[0.15, 0.15, 0.15, 1.0] if j % 2 else [0.3, 0.3, 0.3, 1.0])  # fmt: skip
            pair = spec.add_pair(default=cls, name=name, geomname1=N.BALL_GEOM, geomname2=name)
            pair.condim = 3
            pair.friction = [FRICTION, FRICTION, 0.005, 1e-4, 1e-4]
            pair.solref = list(ROLLER_SOLREF)
            pair.solimp = list(ROLLER_SOLIMP)
        if c.driven:
            motor = spec.add_actuator(default=cls, name=N.WHEEL_MOTOR.format(i),
                                      trntype=mujoco.mjtTrn.mjTRN_JOINT,
                                      target=N.WHEEL_JOINT.format(i))  # fmt: skip
            motor.gear = [c.gear, 0.0, 0.0, 0.0, 0.0, 0.0]
            if drive.motor_limit is not None:
                motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
                motor.ctrlrange = [-drive.motor_limit, drive.motor_limit]
            else:
                motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        spec.add_sensor(name=N.ENCODER.format(i), type=mujoco.mjtSensor.mjSENS_JOINTPOS,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=N.WHEEL_JOINT.format(i))  # fmt: skip


def _balance_inertial(spec: mujoco.MjSpec, params: BallbotParams) -> None:
    """Set the robot body's own inertial so that it and the drive's parts, locked, are the
    parameter set's body: mass m_b, COM at the robot's origin, inertia I_b about it."""
    model = spec.compile()
    robot = model.body(N.ROBOT_BODY).id
    m_a, c_a, J_c = composite_at_qpos0(model, descendants(model, robot), robot)
    J_a = J_c + m_a * (c_a @ c_a * np.eye(3) - np.outer(c_a, c_a))  # about the robot's origin
    m_own = params.m_b - m_a
    if m_own <= 0.0:
        raise TwinError(f"the drive's parts ({m_a:.3g} kg) outweigh the body ({params.m_b:g} kg)")
    c_own = -m_a * c_a / m_own
    I_own = np.diag(params.I_b) - J_a - m_own * (c_own @ c_own * np.eye(3) - np.outer(c_own, c_own))
    if np.min(np.linalg.eigvalsh(I_own)) <= 0.0:
        raise TwinError("the drive's parts carry more inertia than the body's I_b leaves them")
    body = spec.body(N.ROBOT_BODY)
    body.mass, body.ipos, body.inertia = m_own, c_own, [0.0, 0.0, 0.0]
    body.fullinertia = [
        I_own[0, 0],
        I_own[1, 1],
        I_own[2, 2],
        I_own[0, 1],
        I_own[0, 2],
        I_own[1, 2],
    ]
    body.explicitinertial = True


def _flip(f: Callable[[float, int], float], i: int, s: float) -> float:
    return f(s, i)


def _seat_wheels(spec: mujoco.MjSpec, drive: Drive) -> None:
    """Move each wheel to its rest on the ball (the roller's static penetration under the
    preload), so that qpos0 and the ``home`` keyframe start at rest: the mount's springref then
    keeps the same preload at slide 0."""
    model = spec.compile()
    data = mujoco.MjData(model)
    mounts = [model.joint(N.MOUNT_JOINT.format(i)) for i in range(len(drive.contacts))]
    q0 = np.array(model.qpos0)

    def qacc(depth: float, i: int) -> float:
        data.qpos[:] = q0
        data.qvel[:] = 0.0
        data.qpos[mounts[i].qposadr[0]] = depth
        mujoco.mj_forward(model, data)
        return -float(data.qacc[mounts[i].dofadr[0]])

    for i in range(len(drive.contacts)):
        depth = _bisect(functools.partial(_flip, qacc, i), hi=SQUEEZE, tol=1e-12)
        wheel, joint = spec.body(N.WHEEL_BODY.format(i)), spec.joint(N.MOUNT_JOINT.format(i))
        axis = data.xmat[model.body(N.WHEEL_BODY.format(i)).id].reshape(3, 3)[:, 0]
        robot = data.xmat[model.body(N.ROBOT_BODY).id].reshape(3, 3)
        wheel.pos = np.asarray(wheel.pos) + depth * (robot.T @ axis)
        joint.springref = SQUEEZE - depth


def build_drive_spec(
    params: BallbotParams,
    drive: Drive,
    *,
    scene: bool = True,
    timestep: float | None = None,
    integrator: str | None = None,
    option_set: str = "scene",
    rollers: int = ROLLERS,
) -> mujoco.MjSpec:
    """The drive-level twin as an ``MjSpec`` (module docstring): the tree-form ideal file of
    the drive's variant, edited to ``params``, with ``drive`` in place of its motors.

    The wheels are seated, and the body's inertial balanced, in the scene (on its floor, under
    its gravity and time step): the robot alone (``scene=False``) takes the scene's values, so
    that the file a user includes rests where the scene's keyframe does."""
    drive.check(params.r, 3 if variant_of(drive) == "ball_yaw" else 2)
    spec = build_spec(params, variant_of(drive), True, timestep, integrator, "tree", option_set)
    if option_set == "scene":
        spec.option.ccd_tolerance = CCD_TOLERANCE
    add_drive(spec, params, drive, rollers)
    _seat_wheels(spec, drive)
    _balance_inertial(spec, params)
    if scene:
        return spec
    robot = build_spec(params, variant_of(drive), False, timestep, integrator, "tree", option_set)
    add_drive(robot, params, drive, rollers)
    for i in range(len(drive.contacts)):
        robot.body(N.WHEEL_BODY.format(i)).pos = spec.body(N.WHEEL_BODY.format(i)).pos
        robot.joint(N.MOUNT_JOINT.format(i)).springref = spec.joint(
            N.MOUNT_JOINT.format(i)
        ).springref
    ours, theirs = robot.body(N.ROBOT_BODY), spec.body(N.ROBOT_BODY)
    ours.mass, ours.ipos, ours.inertia = theirs.mass, theirs.ipos, [0.0, 0.0, 0.0]
    ours.fullinertia, ours.explicitinertial = theirs.fullinertia, True
    return robot


def build_drive_model(params: BallbotParams, drive: Drive, **kw: Any) -> mujoco.MjModel:
    """The compiled drive-level twin (a scene, its ``home`` keyframe at rest)."""
    return compile_scene(build_drive_spec(params, drive, **kw), variant_of(drive), None,
                         kw.get("scene", True))  # fmt: skip


def export_drive(params: BallbotParams, drive: Drive, out: str | Path, **kw: Any) -> list[Path]:
    """Write ``ballbot_<kind>.xml`` and ``scene_<kind>.xml`` (``N.DRIVE_FILES``) to ``out``."""
    robot_name, scene_name = N.DRIVE_FILES[drive.kind]
    variant = variant_of(drive)
    shipped = xml_path(variant, scene=False)
    robot_spec = build_drive_spec(params, drive, scene=False, **kw)
    model = build_drive_model(params, drive, **kw)
    home = model.key_qpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, N.HOME_KEY)]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    robot_xml = _with_shipped_defaults(full_precision(robot_spec.to_xml(), robot_spec.compile()),
                                       shipped)  # fmt: skip
    robot_path = out / robot_name
    robot_path.write_text(_header(params, variant).replace(
        "<!-- Ballbot MJCF, variant", f"<!-- Ballbot MJCF with its {drive.kind} drive, variant", 1)
        + _without_globals(robot_xml))  # fmt: skip
    scene = _scene_for(xml_path(variant, scene=True), home, params.g,
                       {"ccd_tolerance": f"{CCD_TOLERANCE:g}"}).replace(
        f'file="{N.FILES[(variant, "tree")][0]}"', f'file="{robot_name}"'
    )
    scene_path = out / scene_name
    scene_path.write_text(f"<!-- Ballbot scene ({variant}, {drive.kind} drive) exported by "
                          f"ballbot-workbench; includes {robot_name} -->\n" + scene)  # fmt: skip
    return [robot_path, scene_path]
