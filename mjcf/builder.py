"""Build the ballbot MuJoCo model for any ``BallbotParams`` and variant, by editing an ``MjSpec``.

The shipped XML files (thesis Table 3.3) are the starting point; :func:`build_spec` edits the
parameters, the time step and the integrator in the spec (no string templating) and recomputes
the ``home`` keyframe's static penetration. :func:`export` writes standalone XML for other
projects.

Two forms of the IMD constraint 4 (relative yaw about body z held at zero):

* ``imd="damper"`` (the XML file's, portable): a ``general`` actuator with bias −kv·qvel_z on the
  z axis of the robot's ball joint; violation ≈ τ_bz / kv; needs ``implicitfast``.
* ``imd="frictionloss"`` (Python only, set after compile): a dry-friction constraint on that one
  dof, solved with the contacts (MJCF's ``frictionloss`` on a ball joint acts on all three axes,
  so it cannot be written in the file). Exact to the contact softness; works with RK4.
"""

from __future__ import annotations

import importlib.resources
import shutil
from pathlib import Path

import mujoco
import numpy as np

from ballbot.model import BallbotParams

from . import names as N

INTEGRATORS = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
}
IMD_FORMS = ("damper", "frictionloss")
DEFAULT_IMD_FRICTIONLOSS = 1e4  # N m: far above any τ_bz the controllers ask for


class TwinError(ValueError):
    """The MuJoCo twin cannot be built as asked (unknown variant, integrator, …)."""


def xml_path(variant: str = "ball_yaw", scene: bool = True) -> Path:
    """Path of a shipped XML file (``scene*.xml`` with floor and light, or the robot alone)."""
    if variant not in N.FILES:
        raise TwinError(
            f"the MuJoCo twin has variants {', '.join(N.MJCF_VARIANTS)}, not {variant!r} "
            "(unconstrained/damped leave the ball's yaw free, which a contact cannot)"
        )
    robot, scene_file = N.FILES[variant]
    return Path(str(importlib.resources.files("ballbot.mjcf") / (scene_file if scene else robot)))


def _check(params, variant, integrator, imd):
    if params is not None and not isinstance(params, BallbotParams):
        raise TypeError("params must be a BallbotParams")
    xml_path(variant)  # validates the variant
    if integrator is not None and integrator not in INTEGRATORS:
        raise TwinError(
            f"unknown integrator {integrator!r}; choose one of {', '.join(INTEGRATORS)}"
        )
    if imd not in IMD_FORMS:
        raise TwinError(f"unknown IMD form {imd!r}; choose one of {', '.join(IMD_FORMS)}")


def build_spec(
    params: BallbotParams | None = None,
    variant: str = "ball_yaw",
    scene: bool = True,
    timestep: float | None = None,
    integrator: str | None = None,
) -> mujoco.MjSpec:
    """The shipped model as an ``MjSpec``, edited to ``params`` (None: Table 3.3 as shipped)."""
    _check(params, variant, integrator, "damper")
    spec = mujoco.MjSpec.from_file(str(xml_path(variant, scene)))
    if timestep is not None:
        if not (np.isfinite(timestep) and timestep > 0):
            raise TwinError(f"timestep must be positive, got {timestep}")
        spec.option.timestep = float(timestep)
    if integrator is not None:
        spec.option.integrator = INTEGRATORS[integrator]
    if params is not None:
        _apply_params(spec, params)
    return spec


def _apply_params(spec: mujoco.MjSpec, p: BallbotParams) -> None:
    ball, robot = spec.body(N.BALL_BODY), spec.body(N.ROBOT_BODY)
    ball.pos = [0.0, 0.0, p.r]
    ball.mass = p.m_r
    ball.inertia = [p.I_r, p.I_r, p.I_r]
    ball.ipos = [0.0, 0.0, 0.0]
    robot.pos = [0.0, 0.0, p.l]
    robot.mass = p.m_b
    robot.inertia = list(p.I_b)
    robot.ipos = [0.0, 0.0, 0.0]
    spec.joint(N.ROBOT_JOINT).pos = [0.0, 0.0, -p.l]
    spec.joint(N.BALL_JOINT).damping = [p.D_v, 0.0, 0.0]  # MjSpec: damping is a 3-vector
    for name in (N.BALL_GEOM, N.BALL_VISUAL):
        spec.geom(name).size = [p.r, 0.0, 0.0]
    # visuals follow the geometry: the strut spans the ball top to the body cylinder's bottom
    body = spec.geom(N.BODY_VISUAL)
    bottom = body.pos[2] - body.size[1]
    top_of_ball = -p.l + p.r
    strut = spec.geom(N.STRUT_VISUAL)
    strut.size = [strut.size[0], max(0.5 * (bottom - top_of_ball), 0.01), 0.0]
    strut.pos = [0.0, 0.0, 0.5 * (bottom + top_of_ball)]
    spec.option.gravity = [0.0, 0.0, -p.g]


def static_penetration(model: mujoco.MjModel, tol: float = 1e-15) -> float:
    """Depth δ (m) at which the upright robot at rest is in vertical equilibrium on the floor.

    Bisection on the ball's z slide so that its acceleration vanishes at rest (``mj_forward``,
    so it includes the contact softness of solref/solimp and the time step's solref clamp).
    """
    data = mujoco.MjData(model)
    jz = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, N.SLIDE_JOINTS[2])
    iz, dz = model.jnt_qposadr[jz], model.jnt_dofadr[jz]
    ball = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, N.BALL_BODY)
    radius = model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, N.BALL_GEOM), 0]
    touch = model.body_pos[ball][2] - radius  # slide value where the sphere touches z = 0

    def acceleration(depth: float) -> float:
        mujoco.mj_resetData(model, data)
        data.qpos[iz] = touch - depth
        mujoco.mj_forward(model, data)
        return float(data.qacc[dz])

    lo, hi = 0.0, 1e-2
    if acceleration(hi) <= 0.0:
        raise TwinError("no contact equilibrium within 1 cm of penetration (is there a floor?)")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if acceleration(mid) > 0.0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def set_imd_form(model: mujoco.MjModel, imd: str, frictionloss: float = DEFAULT_IMD_FRICTIONLOSS):
    """Switch a compiled IMD model to the ``frictionloss`` form (see the module docstring)."""
    if imd == "damper":
        return
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, N.ROBOT_JOINT)
    dof_z = model.jnt_dofadr[j] + 2
    geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, N.BALL_GEOM)
    model.dof_frictionloss[dof_z] = frictionloss
    model.dof_solref[dof_z] = model.geom_solref[geom]  # as stiff as the contact
    model.dof_solimp[dof_z] = model.geom_solimp[geom]
    damper = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, N.IMD_DAMPER)
    model.actuator_biasprm[damper, :] = 0.0


def build_model(
    params: BallbotParams | None = None,
    variant: str = "ball_yaw",
    timestep: float | None = None,
    integrator: str | None = None,
    imd: str = "damper",
    scene: bool = True,
) -> mujoco.MjModel:
    """Compiled model (scene with floor by default) for ``params`` and ``variant``.

    The ``home`` keyframe is re-placed at this model's static penetration.
    """
    _check(params, variant, integrator, imd)
    if imd != "damper" and variant != "imd":
        raise TwinError("--imd applies to the imd variant only")
    spec = build_spec(params, variant, scene, timestep, integrator)
    model = spec.compile()
    if scene:
        _place_home(spec, model)
        model = spec.compile()
    if variant == "imd":
        set_imd_form(model, imd)
    return model


def _place_home(spec: mujoco.MjSpec, model: mujoco.MjModel) -> float:
    delta = static_penetration(model)
    key = spec.key(N.HOME_KEY)
    qpos = np.array(model.qpos0)
    jz = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, N.SLIDE_JOINTS[2])
    qpos[model.jnt_qposadr[jz]] = -delta
    key.qpos = qpos
    return delta


_GEOM_TYPES = {
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
}


def visual_geoms(model: mujoco.MjModel) -> list[dict]:
    """The visual geoms (group 2) of the ball and robot bodies as plain data, for viewers.

    Each entry: body ("ball"/"robot"), type, size (MJCF), pos and quat in the body frame, rgba
    (the material's where the geom has one)."""
    out = []
    bodies = {
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, N.BALL_BODY): "ball",
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, N.ROBOT_BODY): "robot",
    }
    for g in range(model.ngeom):
        body = bodies.get(int(model.geom_bodyid[g]))
        kind = _GEOM_TYPES.get(int(model.geom_type[g]))
        if body is None or kind is None or model.geom_group[g] != 2:
            continue
        mat = model.geom_matid[g]
        rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
        out.append(
            {
                "body": body,
                "type": kind,
                "size": [float(v) for v in model.geom_size[g]],
                "pos": [float(v) for v in model.geom_pos[g]],
                "quat": [float(v) for v in model.geom_quat[g]],
                "rgba": [float(v) for v in rgba],
            }
        )
    return out


def export(params: BallbotParams, variant: str, out: str | Path) -> list[Path]:
    """Write ``ballbot[_imd].xml`` (robot, edited to ``params``) and its ``scene`` file to ``out``.

    The robot file is the spec's own XML output, so it loads anywhere with
    ``mujoco.MjModel.from_xml_path``; the scene file is copied and includes it.
    """
    robot_name, scene_name = N.FILES[variant] if variant in N.FILES else (None, None)
    scene_spec = build_spec(params, variant, scene=True)
    robot_spec = build_spec(params, variant, scene=False)
    delta_model = scene_spec.compile()
    _place_home(robot_spec, delta_model)  # keyframe for this parameter set
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    robot_path = out / robot_name
    robot_path.write_text(_header(params, variant) + robot_spec.to_xml())
    scene_path = out / scene_name
    shutil.copyfile(xml_path(variant, scene=True), scene_path)
    return [robot_path, scene_path]


def _header(params: BallbotParams, variant: str) -> str:
    lines = [f"{k} = {v}" for k, v in params.to_dict().items()]
    return (
        "<!-- Ballbot MJCF, variant "
        f"{variant}, exported by ballbot-workbench for the parameters\n     "
        + "\n     ".join(lines)
        + "\n     See the workbench's mjcf/README.md for the mapping of the thesis constraints. -->\n"
    )
