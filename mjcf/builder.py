"""Build the ballbot MuJoCo model for any ``BallbotParams`` and variant, by editing an ``MjSpec``.

The shipped XML files (thesis Table 3.3) are the starting point; :func:`build_spec` edits the
parameters, the time step and the integrator in the spec (no string templating) and recomputes
the ``home`` keyframe's static penetration. :func:`export` writes standalone XML for other
projects.

Three forms of the IMD constraint 4 (relative yaw about body z held at zero), docs/mjcf.md;
``imd=None`` (the default) is the file's own (:data:`FILE_IMD`):

* ``imd="pair"`` (``ballbot_imd.xml``'s): a contact ``<pair>`` between two tiny spheres
  centred on the ball centre's axis, whose only live Jacobian row is its torsional one, the
  relative spin about body z: a hard velocity constraint solved with the other contacts.
* ``imd="frictionloss"`` (Python only, tree form, set after compile): a dry-friction constraint
  on robot_rot's z dof, the same row by another mechanism (MJCF's ``frictionloss`` on a ball
  joint acts on all three axes, so it cannot be written in the file): the pair's cross-check.
* ``imd="damper"`` (``ballbot_freebody_imd.xml``'s, and the tree file's before 0.4.0, kept to
  measure what a soft IMD costs): a ``general`` actuator with bias −kv·(ω_b − ω_r)·z_b,
  kv = 5 N m s/rad as built here (the 0.3.0 tree file's), 3 in the free-body file; it slips
  by τ_bz / kv, which averages out on a steady circle but not over a spiral-out. The free-body
  file keeps it: between two free bodies the pair's normal and sliding
  rows are live and duplicate the joint equality's (docs/mjcf.md measures what that costs).
"""

from __future__ import annotations

import importlib.resources
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, SupportsIndex, cast

import mujoco
import numpy as np

from ballbot.model import BallbotParams
from ballbot.model.controllers import body_torque_limit

from . import names as N

if TYPE_CHECKING:
    import numpy.typing as npt

INTEGRATORS = {name: getattr(mujoco.mjtIntegrator, f"mjINT_{name.upper()}")
               for name in N.INTEGRATOR_NAMES}  # fmt: skip
IMD_FORMS = N.IMD_FORMS
#: the IMD form each MJCF form's file holds (``imd=None``)
FILE_IMD = {"tree": "pair", "freebody": "damper"}


def imd_of(imd: str | None, form: str) -> str:
    """The IMD form that ``imd`` means for an MJCF ``form`` (None: the file's own)."""
    return imd or FILE_IMD[form]


DAMPER_KV = 5.0  # N m s/rad: the 0.3.0 files' imd_damper (stable under every integrator to 5 ms)
# Physics options: the scene file's (what the model is accurate with), MuJoCo's defaults — what a
# scene without an <option> gives the included robot file, and what MjSpec.attach keeps when the
# parent scene sets none (mjcf/README.md, "Options") — or the MJX scene's (scene*_mjx.xml: options
# and contact pairs for float32 MJX and MuJoCo Warp), or the fast scene's (scene*_fast.xml: MuJoCo's
# default solver options with RK4 at 5 ms, for speed at 0.5 %).
OPTION_SETS = N.OPTION_SETS
DEFAULT_IMD_FRICTIONLOSS = 1e4  # N m: far above any τ_bz the controllers ask for


class TwinError(ValueError):
    """The MuJoCo twin cannot be built as asked (unknown variant, integrator, …)."""


def xml_path(variant: str = "ball_yaw", scene: bool = True, form: str = "tree") -> Path:
    """Path of a shipped XML file (``scene*.xml`` with floor and light, or the robot alone).

    ``form``: ``tree`` (the default; ball joint at the ball centre) or ``freebody`` (two free
    bodies joined by an equality constraint, the thesis's own formulation)."""
    if variant not in N.MJCF_VARIANTS:
        raise TwinError(
            f"the MuJoCo twin has variants {', '.join(N.MJCF_VARIANTS)}, not {variant!r} "
            "(unconstrained/damped leave the ball's yaw free, which a contact cannot)"
        )
    if form not in N.FORMS:
        raise TwinError(f"unknown form {form!r}; choose one of {', '.join(N.FORMS)}")
    robot, scene_file = N.FILES[(variant, form)]
    return Path(str(importlib.resources.files("ballbot.mjcf") / (scene_file if scene else robot)))


def _check(
    params: BallbotParams | None,
    variant: str,
    integrator: str | None,
    imd: str | None,
    form: str = "tree",
    option_set: str = "scene",
) -> None:
    if params is not None and not isinstance(params, BallbotParams):
        raise TypeError("params must be a BallbotParams")
    if option_set not in OPTION_SETS:
        raise TwinError(
            f"unknown option set {option_set!r}; choose one of {', '.join(OPTION_SETS)}"
        )
    if option_set in ("mjx", "fast") and form != "tree":
        raise TwinError(f"the {option_set} scenes exist for the tree form only")
    xml_path(variant, form=form)  # validates the variant and form
    if integrator is not None and integrator not in INTEGRATORS:
        raise TwinError(
            f"unknown integrator {integrator!r}; choose one of {', '.join(INTEGRATORS)}"
        )
    _check_imd(variant, imd, form)


def build_spec(
    params: BallbotParams | None = None,
    variant: str = "ball_yaw",
    scene: bool = True,
    timestep: float | None = None,
    integrator: str | None = None,
    form: str = "tree",
    option_set: str = "scene",
    imd: str | None = None,
) -> mujoco.MjSpec:
    """The shipped model as an ``MjSpec``, edited to ``params`` (None: Table 3.3 as shipped).

    ``option_set="defaults"`` replaces the scene file's ``<option>`` by MuJoCo's defaults (then
    ``timestep`` and ``integrator`` apply on top, and the gravity of ``params``). ``imd``: the
    IMD form (module docstring; None: the file's); the spec of ``frictionloss`` has no IMD
    mechanism until :func:`set_imd_form` sets the dof's friction on the compiled model."""
    _check(params, variant, integrator, imd, form, option_set)
    path = xml_path(variant, scene, form)
    if option_set in ("mjx", "fast"):
        if not scene:
            raise TwinError(f"the {option_set} option set is a scene's (scene=True)")
        path = path.parent / (N.MJX_FILES if option_set == "mjx" else N.FAST_FILES)[variant]
    spec = mujoco.MjSpec.from_file(str(path))
    if option_set == "defaults":
        spec.option = mujoco.MjSpec().option
    if timestep is not None:
        if not (np.isfinite(timestep) and timestep > 0):
            raise TwinError(f"timestep must be positive, got {timestep}")
        spec.option.timestep = float(timestep)
    if integrator is not None:
        spec.option.integrator = INTEGRATORS[integrator]
    if params is not None:
        _apply_params(spec, params, form)
        if scene:  # a global option: the scene's, never the robot file's
            spec.option.gravity = [0.0, 0.0, -params.g]
    if variant == "imd" and imd_of(imd, form) != FILE_IMD[form]:
        _replace_imd_pair(spec, imd)
    return spec


def _check_imd(variant: str, imd: str | None, form: str) -> None:
    if imd is None:
        return
    if imd not in IMD_FORMS:
        raise TwinError(f"unknown IMD form {imd!r}; choose one of {', '.join(IMD_FORMS)}")
    if variant != "imd":
        raise TwinError("--imd applies to the imd variant only")
    if form == "freebody" and imd != FILE_IMD[form]:
        raise TwinError(
            f"the free-body IMD exists with its file's damper only, not {imd!r} (a contact pair "
            "between two free bodies duplicates the joint equality's rows; frictionloss needs "
            "the tree form's relative-yaw dof)"
        )


def _replace_imd_pair(spec: mujoco.MjSpec, imd: str | None) -> None:
    """Remove the tree file's IMD pair; for ``damper`` add the 0.3.0 file's damper instead."""
    spec.delete(spec.pair(N.IMD_PAIR))
    for name in N.IMD_GEOMS:
        spec.delete(spec.geom(name))
    if imd != "damper":
        return
    damper = spec.add_actuator(
        name=N.IMD_DAMPER,
        gaintype=mujoco.mjtGain.mjGAIN_FIXED,
        biastype=mujoco.mjtBias.mjBIAS_AFFINE,
    )
    damper.gainprm[0] = 0.0  # its ctrl is ignored
    damper.biasprm[:3] = [0.0, 0.0, -DAMPER_KV]
    damper.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    damper.trntype = mujoco.mjtTrn.mjTRN_JOINT  # the z entry of robot_rot's qvel, (ω_b − ω_r)·z_b
    damper.target = N.ROBOT_JOINT
    damper.gear = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]


def _apply_params(spec: mujoco.MjSpec, p: BallbotParams, form: str = "tree") -> None:
    ball, robot = spec.body(N.BALL_BODY), spec.body(N.ROBOT_BODY)
    l0, r0 = _shipped_lengths(spec, form)
    ball.pos = [0.0, 0.0, p.r]
    ball.mass = p.m_r
    ball.inertia = [p.I_r, p.I_r, p.I_r]
    ball.ipos = [0.0, 0.0, 0.0]
    robot.mass = p.m_b
    robot.inertia = list(p.I_b)
    robot.ipos = [0.0, 0.0, 0.0]
    if form == "tree":
        robot.pos = [0.0, 0.0, p.l]
        spec.joint(N.ROBOT_JOINT).pos = [0.0, 0.0, -p.l]
        spec.joint(N.BALL_JOINT).damping = [p.D_v, 0.0, 0.0]  # MjSpec: damping is a 3-vector
    else:
        robot.pos = [0.0, 0.0, p.r + p.l]
        spec.site(N.JOINT_SITE).pos = [0.0, 0.0, -p.l]
        eq = spec.equality(N.JOINT_EQUALITY)
        eq.data = [0.0, 0.0, -p.l, *list(eq.data)[3:]]
        for name in N.BALL_DAMPERS:
            damper = spec.actuator(name)
            damper.biasprm = [0.0, 0.0, -p.D_v, *list(damper.biasprm)[3:]]
    limit = body_torque_limit(p)
    for name in N.MOTORS:
        motor = spec.actuator(name)
        if motor is not None:  # the IMD files have no tau_z
            motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            motor.ctrlrange = [-limit, limit]
    for name in (N.BALL_GEOM, N.BALL_VISUAL):
        spec.geom(name).size = [p.r, 0.0, 0.0]
    if spec.geom(N.IMD_GEOMS[1]) is not None:  # the IMD pair's robot sphere: 1 mm above the centre
        spec.geom(N.IMD_GEOMS[1]).pos = [0.0, 0.0, -p.l + N.IMD_PAIR_OFFSET]
    _place_body_geoms(spec, l0, r0, p)


def set_torque_limit(model: mujoco.MjModel, limit: float | None) -> None:
    """Set the body-torque motors' ``ctrlrange`` of the compiled ``model`` to ±``limit`` (N m),
    or lift it (None). The shipped files' motors stop at the parameter set's limit
    (:func:`ballbot.model.controllers.body_torque_limit`); the twin of a run without a limit, as
    the thesis's robot has none, must not."""
    for name in N.MOTORS:
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        if i < 0:
            continue
        model.actuator_ctrllimited[i] = limit is not None
        model.actuator_ctrlrange[i] = [0.0, 0.0] if limit is None else [-limit, limit]


def _shipped_lengths(spec: mujoco.MjSpec, form: str) -> tuple[float, float]:
    """(l, r) the spec's geometry was drawn for (read before :func:`_apply_params` edits it)."""
    r0 = float(spec.geom(N.BALL_GEOM).size[0])
    if form == "tree":
        return float(spec.body(N.ROBOT_BODY).pos[2]), r0
    return float(-spec.site(N.JOINT_SITE).pos[2]), r0


def _place_body_geoms(spec: mujoco.MjSpec, l0: float, r0: float, p: BallbotParams) -> None:
    """Fit the robot's visual and collision shapes (robot frame, origin at its COM) to l and r.

    The shapes carry no mass (the inertial is the parameters'). The body keeps its top and is
    shortened from below where a short l or a large ball would put its bottom less than the
    shipped gap above the ball (a body collision shape reaching the floor would hold the robot
    up); the strut spans the ball's top to the body's bottom, as drawn in the shipped files.
    """
    body, capsule = spec.geom(N.BODY_VISUAL), spec.geom(N.BODY_COLLISION)
    strut, strut_capsule = spec.geom(N.STRUT_VISUAL), spec.geom(N.STRUT_COLLISION)
    top = body.pos[2] + body.size[1]
    bottom0 = body.pos[2] - body.size[1]
    gap = bottom0 - (r0 - l0)  # body bottom above the ball's top in the shipped files (m)
    ball_top = p.r - p.l
    radius = capsule.size[0]
    bottom = max(bottom0, ball_top + gap)
    top = max(top, bottom + 2.0 * radius + 0.01)
    body.pos = [body.pos[0], body.pos[1], 0.5 * (top + bottom)]
    body.size = [body.size[0], 0.5 * (top - bottom), 0.0]
    capsule.fromto = [0.0, 0.0, bottom + radius, 0.0, 0.0, top - radius]
    strut.size = [strut.size[0], max(0.5 * (bottom - ball_top), 0.005), 0.0]
    strut.pos = [0.0, 0.0, 0.5 * (bottom + ball_top)]
    r_strut = strut_capsule.size[0]
    lower = ball_top + r_strut
    strut_capsule.fromto = [0.0, 0.0, lower, 0.0, 0.0, max(bottom + r_strut, lower + 1e-3)]


def form_of(model: mujoco.MjModel) -> str:
    """``tree`` or ``freebody``, from the joints the model has."""
    return (
        "freebody"
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, N.BALL_FREE) >= 0
        else "tree"
    )


def _vertical_dofs(
    model: mujoco.MjModel,
) -> tuple[tuple[SupportsIndex, SupportsIndex], tuple[SupportsIndex, SupportsIndex] | None]:
    """qpos/dof addresses of the ball's height (and, free-body form, the robot's)."""
    J = mujoco.mjtObj.mjOBJ_JOINT
    if form_of(model) == "tree":
        jz = mujoco.mj_name2id(model, J, N.SLIDE_JOINTS[2])
        return (model.jnt_qposadr[jz], model.jnt_dofadr[jz]), None
    jb, jr = mujoco.mj_name2id(model, J, N.BALL_FREE), mujoco.mj_name2id(model, J, N.ROBOT_FREE)
    return (
        (model.jnt_qposadr[jb] + 2, model.jnt_dofadr[jb] + 2),
        (model.jnt_qposadr[jr] + 2, model.jnt_dofadr[jr] + 2),
    )


def _bisect(
    f: Callable[[float], float], lo: float = 0.0, hi: float = 1e-2, tol: float = 1e-15
) -> float:
    """Root of an increasing f on [lo, hi]."""
    if f(hi) <= 0.0:
        raise TwinError("no contact equilibrium within 1 cm of penetration (is there a floor?)")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if f(mid) > 0.0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def static_equilibrium(model: mujoco.MjModel) -> tuple[float, float]:
    """(δ, s): the ball's static penetration (m) and, in the free-body form, how far the soft
    joint lets the robot sag below the ball centre + l (m; 0 for the tree form).

    Bisection on the heights so that the vertical accelerations vanish at rest, upright
    (``mj_forward``: the contact's and the joint's softness, and the time step's solref clamp).
    """
    data = mujoco.MjData(model)
    (ib, db), robot = _vertical_dofs(model)
    q0 = np.array(model.qpos0)

    def qacc(depth: float, sag: float) -> npt.NDArray[np.float64]:
        mujoco.mj_resetData(model, data)
        data.qpos[:] = q0
        data.qpos[ib] -= depth
        if robot is not None:
            data.qpos[robot[0]] -= depth + sag
        mujoco.mj_forward(model, data)
        acc: npt.NDArray[np.float64] = data.qacc
        return acc

    if robot is None:
        return _bisect(lambda d: qacc(d, 0.0)[db]), 0.0

    def sag_for(depth: float) -> float:
        return _bisect(lambda sg: qacc(depth, sg)[robot[1]], lo=-1e-2, tol=1e-14)

    delta = _bisect(lambda d: qacc(d, sag_for(d))[db], tol=1e-14)
    return delta, sag_for(delta)


def static_penetration(model: mujoco.MjModel) -> float:
    """The ball's static penetration δ (m); see :func:`static_equilibrium`."""
    return static_equilibrium(model)[0]


def set_imd_form(
    model: mujoco.MjModel, imd: str | None, frictionloss: float = DEFAULT_IMD_FRICTIONLOSS
) -> None:
    """Give a compiled tree-form IMD model built with ``imd="frictionloss"`` (no pair, no damper)
    its constraint: dry friction on robot_rot's z dof, as stiff as the ball's contact."""
    if imd != "frictionloss":
        return
    if form_of(model) != "tree":
        raise TwinError(
            "the frictionloss IMD acts on the tree form's relative-yaw dof; the "
            "free-body form has no such dof (its file holds the damper)"
        )
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, N.ROBOT_JOINT)
    dof_z = model.jnt_dofadr[j] + 2
    geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, N.BALL_GEOM)
    model.dof_frictionloss[dof_z] = frictionloss
    model.dof_solref[dof_z] = model.geom_solref[geom]  # as stiff as the contact
    model.dof_solimp[dof_z] = model.geom_solimp[geom]


def build_model(
    params: BallbotParams | None = None,
    variant: str = "ball_yaw",
    timestep: float | None = None,
    integrator: str | None = None,
    imd: str | None = None,
    scene: bool = True,
    form: str = "tree",
    option_set: str = "scene",
) -> mujoco.MjModel:
    """Compiled model (scene with floor by default) for ``params``, ``variant`` and ``form``,
    with the scene file's physics options or MuJoCo's defaults (``option_set``).

    The ``home`` keyframe is re-placed at this model's static penetration.
    """
    spec = build_spec(params, variant, scene, timestep, integrator, form, option_set, imd)
    return compile_scene(spec, variant, imd, scene)


def compile_scene(
    spec: mujoco.MjSpec, variant: str, imd: str | None = None, scene: bool = True
) -> mujoco.MjModel:
    """Compile a spec of :func:`build_spec` (or one edited after it, such as a floor replaced by
    terrain that is flat under the robot): a scene's ``home`` keyframe re-placed at the model's
    static penetration, the IMD form ``imd`` set on the compiled model."""
    model = spec.compile()
    if scene:
        _place_home(spec, model)
        model = spec.compile()
    if variant == "imd":
        set_imd_form(model, imd)
    return model


def _place_home(spec: mujoco.MjSpec, model: mujoco.MjModel) -> float:
    delta, sag = static_equilibrium(model)
    qpos = np.array(model.qpos0)
    (ib, _), robot = _vertical_dofs(model)
    qpos[ib] -= delta
    if robot is not None:
        qpos[robot[0]] -= delta + sag
    spec.key(N.HOME_KEY).qpos = qpos
    return delta


_GEOM_TYPES = {
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
}


def visual_geoms(model: mujoco.MjModel) -> list[dict[str, Any]]:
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


def export(params: BallbotParams, variant: str, out: str | Path, form: str = "tree") -> list[Path]:
    """Write ``ballbot[_freebody][_imd].xml`` (robot, edited to ``params``) and its ``scene``
    file to ``out``.

    The robot file is the spec's own XML output without the ``<compiler>`` element MjSpec writes,
    so, like the shipped file, it sets nothing global and can be included into any scene. The
    scene file is the shipped one with its ``home`` keyframe (and gravity) for ``params``.
    """
    xml_path(variant, form=form)
    robot_name, scene_name = N.FILES[(variant, form)]
    robot_spec = build_spec(params, variant, scene=False, form=form)
    model = build_model(params, variant, form=form)  # the scene, home keyframe placed
    home = model.key_qpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, N.HOME_KEY)]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    robot_path = out / robot_name
    robot_xml = _with_shipped_defaults(
        robot_spec.to_xml(), xml_path(variant, scene=False, form=form)
    )
    robot_path.write_text(_header(params, variant) + _without_globals(robot_xml))
    scene_path = out / scene_name
    scene_path.write_text(
        f"<!-- Ballbot scene ({variant}) exported by ballbot-workbench; includes {robot_name} -->\n"
        + _scene_for(xml_path(variant, scene=True, form=form), home, params.g)
    )
    return [robot_path, scene_path]


def _with_shipped_defaults(xml: str, shipped: Path) -> str:
    """``MjSpec.to_xml`` output with the shipped file's ``ballbot`` class restored.

    The shipped class sets every attribute an including scene's ``main`` class could supply, at
    MuJoCo's own defaults, so that the scene's defaults cannot reach the robot (mjcf/README.md).
    ``to_xml`` drops every value equal to MuJoCo's default (and a vector's trailing defaults),
    which would open the exported file to them again. Parameters never edit the classes, so the
    shipped class is the exported one, spelt out."""
    root = ET.fromstring(xml)
    # every robot file defines the ballbot class, and to_xml writes it back: neither is None
    ours = cast(ET.Element, ET.parse(shipped).getroot().find(".//default[@class='ballbot']"))
    theirs = cast(ET.Element, root.find(".//default[@class='ballbot']"))
    for child in ours:
        if not isinstance(child.tag, str) or child.tag == "default":
            continue  # comments; the sub-classes (their partial vectors fill up from this one)
        target = theirs.find(child.tag)
        if target is None:
            target = ET.Element(child.tag)
            theirs.insert(0, target)
        target.attrib.update(child.attrib)
    return ET.tostring(root, encoding="unicode")


#: (element tag, attribute) -> the compiled model's array it was written from (by the element's
#: id; ``jnt``: the joint's qpos/dof address): what :func:`full_precision` writes back
_PRECISE: dict[tuple[str, str], tuple[str, str]] = {
    ("body", "pos"): ("body", "body_pos"), ("body", "quat"): ("body", "body_quat"),
    ("inertial", "pos"): ("body", "body_ipos"), ("inertial", "quat"): ("body", "body_iquat"),
    ("inertial", "mass"): ("body", "body_mass"),
    ("inertial", "diaginertia"): ("body", "body_inertia"),
    ("joint", "pos"): ("joint", "jnt_pos"), ("joint", "axis"): ("joint", "jnt_axis"),
    ("joint", "stiffness"): ("joint", "jnt_stiffness"),
    ("joint", "springref"): ("qpos", "qpos_spring"), ("joint", "damping"): ("dof", "dof_damping"),
    ("joint", "armature"): ("dof", "dof_armature"),
    ("geom", "size"): ("geom", "geom_size"), ("geom", "pos"): ("geom", "geom_pos"),
    ("geom", "quat"): ("geom", "geom_quat"),
    ("general", "gear"): ("actuator", "actuator_gear"),
    ("general", "ctrlrange"): ("actuator", "actuator_ctrlrange"),
    ("pair", "friction"): ("pair", "pair_friction"), ("pair", "solref"): ("pair", "pair_solref"),
    ("pair", "solimp"): ("pair", "pair_solimp"),
}  # fmt: skip


def full_precision(xml: str, model: mujoco.MjModel) -> str:
    """``MjSpec.to_xml`` output with its numbers at full precision.

    ``to_xml`` writes six significant digits (0.42125075588961003 as 0.421251, a gear of 13/3
    as 4.33333), which moves a drive's balanced inertial off the body's COM. Each named
    element's attributes of :data:`_PRECISE` are written again from ``model``, the compiled
    spec, with the shortest repr that reads back to the same double."""
    root = ET.fromstring(xml)
    kinds = {"body": mujoco.mjtObj.mjOBJ_BODY, "joint": mujoco.mjtObj.mjOBJ_JOINT,
             "geom": mujoco.mjtObj.mjOBJ_GEOM, "general": mujoco.mjtObj.mjOBJ_ACTUATOR,
             "pair": mujoco.mjtObj.mjOBJ_PAIR}  # fmt: skip

    def rewrite(element: ET.Element, tag: str, i: int) -> None:
        for (t, attr), (index, array) in _PRECISE.items():
            if t != tag or attr not in element.attrib:
                continue
            n = len(element.attrib[attr].split())
            j = i
            if index == "qpos":
                j = int(model.jnt_qposadr[i])
            elif index == "dof":
                j = int(model.jnt_dofadr[i])
            values = np.atleast_1d(getattr(model, array)[j]).reshape(-1)[:n]
            element.set(attr, " ".join(repr(float(v)) for v in values))

    for element in root.iter():
        tag = element.tag if element.tag != "motor" else "general"
        if tag not in kinds or "name" not in element.attrib:
            continue
        i = mujoco.mj_name2id(model, kinds[tag], element.attrib["name"])
        if i < 0:
            continue
        rewrite(element, tag, i)
        if tag == "body":
            for inertial in element.findall("inertial"):
                rewrite(inertial, "inertial", i)
    return ET.tostring(root, encoding="unicode")


def _without_globals(xml: str) -> str:
    """``MjSpec.to_xml`` output without its ``<compiler>`` element (the angles it writes are
    quaternions, so the unit setting is not needed, and it would change an including scene)."""
    root = ET.fromstring(xml)
    for element in root.findall("compiler"):
        root.remove(element)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def _scene_for(shipped: Path, home: np.ndarray, g: float,
               options: dict[str, str] | None = None) -> str:  # fmt: skip
    """The shipped scene file's text with the ``home`` keyframe's qpos, the gravity and any
    further ``<option>`` attributes set."""
    root = ET.parse(shipped, ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))).getroot()
    for key in root.iter("key"):
        if key.get("name") == N.HOME_KEY:
            key.set("qpos", " ".join(f"{v:.10g}" for v in home))
    if g != 9.81:
        option = cast(ET.Element, root.find("option"))  # every shipped scene sets its options
        option.set("gravity", f"0 0 {-g:.10g}")
    for name, value in (options or {}).items():
        cast(ET.Element, root.find("option")).set(name, value)
    return ET.tostring(root, encoding="unicode") + "\n"


def _header(params: BallbotParams, variant: str) -> str:
    lines = [f"{k} = {v}" for k, v in params.to_dict().items() if k != "g"]
    # gravity is global: the robot file leaves it to the scene that includes it
    lines.append(
        f"g = {params.g} is set by the exported scene file only; a scene of your own keeps its "
        "own gravity"
    )
    return (
        "<!-- Ballbot MJCF, variant "
        f"{variant}, exported by ballbot-workbench for the parameters\n     "
        + "\n     ".join(lines)
        + "\n     See the workbench's mjcf/README.md for the mapping of the thesis constraints. -->\n"
    )
