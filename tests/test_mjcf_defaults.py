"""The robot files are immune to the defaults of a scene that includes them.

An <include>d file's default classes become children of the including scene's ``main`` class, so
whatever the robot's own ``ballbot`` classes leave unset comes from the scene's <default>. The
robot files therefore set every attribute a default can supply (MuJoCo 3.2's set). Tested the
way a plain MuJoCo user meets the files: ``mujoco`` only, no ``ballbot`` import.

* Each robot file, included into a scene whose main class sets nearly everything to something
  hostile, compiles to exactly the robot it is in the same scene without defaults: every array
  of every body, joint, dof, geom, site, actuator, pair, equality, sensor, exclude, material and
  texture of the robot, compared exactly. Likewise attached with MjSpec.attach into a parent
  spec with those defaults.
* The scene's own elements keep the scene's defaults: they compile the same with and without
  the robot.
* In the hostile scene the robot stands on the floor for 1 s with zero controls.
* What remains: a floor still adds its margin to the ball's contact, and a floor of priority
  >= 1 mixes with or overrides the ball's contact parameters (measured); attributes newer than
  MuJoCo 3.2 in the scene's main class still reach the robot (the exact list is checked).
"""

from pathlib import Path

import mujoco
import numpy as np
import pytest

MJCF = Path(__file__).parents[1] / "mjcf"
ROBOTS = ("ballbot.xml", "ballbot_imd.xml", "ballbot_freebody.xml", "ballbot_freebody_imd.xml")
BALL_RADIUS = 0.106

# A main class that sets every attribute of MuJoCo 3.2 a default can supply to a value that is
# not MuJoCo's default. Not here: fromto (a main-class fromto breaks every sphere and plane of
# the scene itself), user (sized by the scene's nuser_*), hfield, and solmix (gone in 4.1; in 3.2
# to 4.0 it reaches geom_solmix, which matters only against a floor of the ball's priority).
HOSTILE = """
  <default>
    <joint type="slide" group="5" pos="0.01 0.02 0.03" axis="1 1 0" ref="0.1" springref="0.3"
           stiffness="5" damping="3" armature="0.7" frictionloss="0.2" limited="true"
           range="-0.5 0.5" margin="0.01" solreflimit="0.05 2" solimplimit="0.5 0.6 0.01 0.4 3"
           solreffriction="0.05 2" solimpfriction="0.5 0.6 0.01 0.4 3" actuatorfrclimited="true"
           actuatorfrcrange="-1 1" actuatorgravcomp="true"/>
    <geom type="box" contype="0" conaffinity="0" condim="1" group="4" priority="7"
          size="0.3 0.2 0.1" pos="0.01 0 0" euler="10 20 30" material="user_material"
          mesh="user_mesh" fitscale="2" rgba="1 0 0 1" friction="0.1 0.2 0.3" solref="0.1 0.5"
          solimp="0.5 0.6 0.1 0.3 4" margin="0.02" gap="0.01" mass="3" density="5"
          shellinertia="true" fluidshape="ellipsoid" fluidcoef="1 2 3 4 5"/>
    <site type="box" group="5" pos="0.1 0 0" euler="0 90 0" size="0.2 0.1 0.1"
          material="user_material" rgba="0 1 0 1"/>
    <general ctrllimited="true" ctrlrange="-0.5 0.5" forcelimited="true" forcerange="-1 1"
             actlimited="true" actrange="-1 1" gear="3 0 0 0 0 0" group="3" dyntype="filter"
             dynprm="0.3" gaintype="affine" gainprm="2 3 4" biastype="affine"
             biasprm="1 2 3 4 5 6 7 8 9 10" actearly="true" cranklength="0.1"/>
    <pair condim="1" friction="0.1 0.1 0.1 0.1 0.1" solref="0.1 1" solreffriction="0.1 1"
          solimp="0.5 0.6 0.01 0.5 2" margin="0.1" gap="0.1"/>
    <equality active="false" solref="0.5 1" solimp="0.5 0.6 0.01 0.5 2"/>
    <material texture="user_texture" texrepeat="3 3" texuniform="true" emission="1" specular="1"
              shininess="0" reflectance="0.5" rgba="1 0 1 1"/>
  </default>
"""

# Attributes newer than MuJoCo 3.2, which the robot files cannot set without dropping 3.2: what
# each does to the robot from the scene's main class in MuJoCo 4.1 (measured; checked below so
# that the list stays exact). "error": the robot does not compile (nor would a scene's own
# element of the same kind).
TREE = ("ballbot.xml", "ballbot_imd.xml")
FREE = ("ballbot_freebody.xml", "ballbot_freebody_imd.xml")
NEWER = {
    # polynomial spring and damper terms (3.7) on ball_rot and robot_rot; free joints take no
    # defaults
    '<joint stiffness="0 1 1" damping="0 1 1"/>': {
        TREE: {"jnt_stiffnesspoly", "dof_dampingpoly"},
        FREE: set(),
    },
    '<joint springyield="0.5"/>': {TREE: {"jnt_springyield", "jnt_plasticadr"}, FREE: set()},  # 4.0
    '<geom adhesion="10"/>': {ROBOTS: {"geom_adhesion"}},  # 3.11: the ball's contact pulls
    '<geom surfacevel="1 0 0 0 0 0"/>': {ROBOTS: {"geom_surfacevel"}},  # 4.0: a conveyor ball
    '<geom castshadow="false"/>': {ROBOTS: {"geom_castshadow"}},  # 4.0
    # actuator damping and armature (3.7), added to robot_rot; site transmissions refuse them
    '<general damping="5" armature="1"/>': {
        TREE: {"actuator_damping", "actuator_armature", "jnt_actuatorid"}
        | {"dof_M0", "dof_invweight0", "body_invweight0", "actuator_acc0"},
        FREE: "error",
    },
    '<general delay="0.01" nsample="3"/>': {  # 3.5: a delayed control
        ROBOTS: {"actuator_delay", "actuator_history", "actuator_historyadr"}
    },
    '<general velrange="-1 1" ffrange="-1 1" input="vel"/>': {ROBOTS: set()},  # no effect here
    '<general inheritrange="1"/>': {TREE: set(), FREE: "error"},
    '<pair adhesion="10"/>': {ROBOTS: set()},  # 3.11; a robot with a pair (IMD): below
    '<texture colorspace="linear"/>': {ROBOTS: {"tex_colorspace"}},  # 3.3.3, visual only
    '<texture mark="edge" markrgb="1 0 0"/>': {ROBOTS: set()},  # the texture says mark="none"
    '<site mesh="user_mesh"/>': {ROBOTS: "error"},  # 4.0: a mesh on a sphere site
}
NEWER_IMD_PAIR = {"pair_adhesion"}  # pair adhesion (3.11) reaches the IMD contact pair

SCENE = """
<mujoco model="a foreign scene">
  {defaults}
  <asset>
    <texture name="user_texture" type="2d" builtin="flat" width="8" height="8" rgb1="1 1 1"/>
    <material name="user_material" texture="user_texture"/>
    <mesh name="user_mesh" vertex="0 0 0 0.1 0 0 0 0.1 0 0 0 0.1"/>
  </asset>
  <worldbody>
    <!-- the user's floor: its own contact and placement, the defaults' for the rest (euler, as
         MuJoCo < 3.16 ignored a quat under a main-class euler) -->
    <geom name="user_floor" type="plane" size="0 0 0.05" mesh="" pos="0 0 0" euler="0 0 0"
          contype="1" conaffinity="1" {floor}/>
    <body name="user_crate" pos="2 0 0.3">
      <joint name="user_hinge" type="hinge" axis="0 1 0"/>
      <geom name="user_crate" type="box" mesh="" size="0.1 0.2 0.3"/>
      <site name="user_site"/>
    </body>
  </worldbody>
  <contact><pair name="user_pair" geom1="user_floor" geom2="user_crate"/></contact>
  <equality><joint name="user_lock" joint1="user_hinge"/></equality>
  <actuator><general name="user_motor" joint="user_hinge"/></actuator>
  <sensor><jointpos name="user_angle" joint="user_hinge"/></sensor>
  {robot}
</mujoco>
"""

# model array prefix -> (count, object type); dofs are named by their joint
KINDS = {
    "body_": ("nbody", mujoco.mjtObj.mjOBJ_BODY),
    "jnt_": ("njnt", mujoco.mjtObj.mjOBJ_JOINT),
    "dof_": ("nv", None),
    "geom_": ("ngeom", mujoco.mjtObj.mjOBJ_GEOM),
    "site_": ("nsite", mujoco.mjtObj.mjOBJ_SITE),
    "actuator_": ("nu", mujoco.mjtObj.mjOBJ_ACTUATOR),
    "pair_": ("npair", mujoco.mjtObj.mjOBJ_PAIR),
    "eq_": ("neq", mujoco.mjtObj.mjOBJ_EQUALITY),
    "sensor_": ("nsensor", mujoco.mjtObj.mjOBJ_SENSOR),
    "exclude_": ("nexclude", mujoco.mjtObj.mjOBJ_EXCLUDE),
    "mat_": ("nmat", mujoco.mjtObj.mjOBJ_MATERIAL),
    "tex_": ("ntex", mujoco.mjtObj.mjOBJ_TEXTURE),
}
DOFS = {mujoco.mjtJoint.mjJNT_FREE: 6, mujoco.mjtJoint.mjJNT_BALL: 3}
# fields of the whole scene: an address into the bounding-volume hierarchy, which the scene's own
# geoms size (a crate that does not collide has none, which moves the robot's), and the count of
# simple dofs that follow a dof, which runs on into the next body's dofs
SCENE_WIDE = {"body_bvhadr", "dof_simplenum"}
PREFIX = "r/"  # MjSpec.attach


FLOOR_CONTACT = 'priority="0" margin="0" gap="0"'  # the user's floor's own (MuJoCo's defaults)


def scene(robot: str | None, defaults: str = "", floor: str = FLOOR_CONTACT) -> mujoco.MjModel:
    include = f'<include file="{MJCF / robot}"/>' if robot else ""
    text = SCENE.format(defaults=defaults, floor=floor, robot=include)
    return mujoco.MjSpec.from_string(text).compile()


def attached(robot: str, defaults: str = "") -> mujoco.MjModel:
    parent = mujoco.MjSpec.from_string(
        SCENE.format(defaults=defaults, floor=FLOOR_CONTACT, robot="")
    )
    child = mujoco.MjSpec.from_file(str(MJCF / robot))
    parent.attach(child, frame=parent.worldbody.add_frame(), prefix=PREFIX)
    return parent.compile()


def names(model: mujoco.MjModel) -> dict[str, set[str]]:
    """prefix -> names of the model's objects of that kind (dofs: their joints'; no world)."""
    out = {}
    for prefix, (count, obj) in KINDS.items():
        if obj is None:
            continue
        found = {mujoco.mj_id2name(model, obj, i) for i in range(getattr(model, count))}
        out[prefix] = found - {None, "", "world"}
    out["dof_"] = out["jnt_"]
    return out


def rows(model: mujoco.MjModel, prefix: str, name: str) -> list[int]:
    if prefix == "dof_":
        j = model.joint(name)
        return list(range(j.dofadr[0], j.dofadr[0] + DOFS.get(j.type[0], 1)))
    return [mujoco.mj_name2id(model, KINDS[prefix][1], name)]


def differences(a: mujoco.MjModel, b: mujoco.MjModel, which: dict[str, set[str]]) -> list[str]:
    """Every array of the objects ``which`` (prefix -> names) that differs between two models,
    compared exactly, ids included (the two models must have the same structure)."""
    found = []
    for prefix, objects in which.items():
        count = KINDS[prefix][0]
        fields = [
            f
            for f in dir(a)
            if f.startswith(prefix)
            and isinstance(getattr(a, f), np.ndarray)
            and getattr(a, f).shape[:1] == (getattr(a, count),)
            and f not in SCENE_WIDE
        ]
        for name in sorted(objects):
            ra, rb = rows(a, prefix, name), rows(b, prefix, name)
            if ra != rb:
                found.append(f"{prefix}{name}: id {ra} != {rb}")
                continue
            for f in fields:
                va, vb = getattr(a, f)[ra], getattr(b, f)[rb]
                if va.shape != vb.shape or not np.array_equal(va, vb, equal_nan=True):
                    found.append(f"{f}[{name}]: {va.tolist()} != {vb.tolist()}")
        if prefix == "tex_":  # the pixels
            for name in objects:
                ta, tb = a.texture(name), b.texture(name)
                da = a.tex_data[ta.adr[0] : ta.adr[0] + ta.height[0] * ta.width[0] * ta.nchannel[0]]
                db = b.tex_data[tb.adr[0] : tb.adr[0] + tb.height[0] * tb.width[0] * tb.nchannel[0]]
                if not np.array_equal(da, db):
                    found.append(f"tex_data[{name}]")
    return found


def robot_names(robot: str, prefix: str = "") -> dict[str, set[str]]:
    alone = names(mujoco.MjModel.from_xml_path(str(MJCF / robot)))
    return {kind: {prefix + name for name in found} for kind, found in alone.items()}


@pytest.mark.parametrize("robot", ROBOTS)
def test_an_included_robot_ignores_the_scenes_defaults(robot):
    neutral, hostile = scene(robot), scene(robot, HOSTILE)
    assert differences(neutral, hostile, robot_names(robot)) == []
    # the hostile block does reach the scene's own elements (it is not a no-op)
    assert hostile.geom("user_crate").contype[0] == 0 and hostile.joint("user_hinge").limited[0]
    assert hostile.actuator("user_motor").forcelimited[0] and not hostile.eq("user_lock").active0


@pytest.mark.parametrize("robot", ROBOTS)
def test_an_attached_robot_ignores_the_parents_defaults(robot):
    """MjSpec.attach keeps the child's own class tree (measured: it was immune already)."""
    neutral, hostile = attached(robot), attached(robot, HOSTILE)
    assert differences(neutral, hostile, robot_names(robot, PREFIX)) == []


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("defaults", ["", HOSTILE], ids=["no defaults", "hostile defaults"])
def test_the_scenes_own_elements_keep_the_scenes_defaults(robot, defaults):
    """The scene's floor, crate, joint, actuator, sensor, pair, equality, material and texture
    compile the same with and without the robot (the world body, whose subtree mass holds the
    robot's, aside)."""
    bare, with_robot = scene(None, defaults), scene(robot, defaults)
    own = names(bare)
    assert own["geom_"] == {"user_floor", "user_crate"}
    assert differences(bare, with_robot, own) == []
    assert with_robot.opt == bare.opt  # and no physics option


def _ball_floor_contact(model, data):
    ball, floor = model.geom("ballbot_ball").id, model.geom("user_floor").id
    found = [c for c in data.contact[: data.ncon] if {c.geom1, c.geom2} == {ball, floor}]
    assert len(found) == 1
    return found[0]


def _stand(model, seconds=1.0):
    """Zero controls from qpos0 (upright, ball centre at r): the lowest, highest and last height
    of the ball's centre."""
    data = mujoco.MjData(model)
    ball = model.body("ball").id
    mujoco.mj_forward(model, data)
    z = [data.xpos[ball][2]]
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
        z.append(data.xpos[ball][2])
    assert np.all(np.isfinite(data.qpos))
    return min(z), max(z), z[-1]


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_robot_stands_on_the_floor_of_a_hostile_scene(robot):
    """1 s, zero controls, the scene's options (MuJoCo's defaults): the ball stays on the floor
    (today's failures: through the floor without contype, 2 cm up on the defaults' margin)."""
    model = scene(robot, HOSTILE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.xpos[model.body("ball").id][2] == BALL_RADIUS
    low, high, _ = _stand(model)
    assert BALL_RADIUS - 1e-4 < low <= high < BALL_RADIUS + 1e-4, (low, high)


# -- what a floor can still change --------------------------------------------------------------

BALL_CONTACT = {  # the ball's collision class in the robot files (MuJoCo raises mu to 1e-5)
    "dim": 4,
    "friction": [2, 2, 1, 1e-5, 1e-5],
    "solref": [0.002, 1],
    "solimp": [0.9999, 0.9999, 0.001, 0.5, 2],
    "margin": 0.0,
}
FLOOR = 'friction="0.5 0.02 0.001" solref="0.01 0.5" solimp="0.8 0.9 0.01 0.5 2" condim="6"'


def _contact_parameters(robot, floor, defaults=HOSTILE):
    model = scene(robot, defaults, floor)
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    # lower the ball into the floor by 1 um so that the contact exists at qpos0 for any margin
    z = model.joint("ball_free" if "freebody" in robot else "ball_z")
    data.qpos[z.qposadr[0] + (2 if "freebody" in robot else 0)] -= 1e-6
    mujoco.mj_forward(model, data)
    c = _ball_floor_contact(model, data)
    return {
        "dim": int(c.dim),
        "friction": c.friction.tolist(),
        "solref": c.solref.tolist(),
        "solimp": c.solimp.tolist(),
        "margin": c.includemargin,
    }


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_floor_of_priority_0_does_not_change_the_balls_contact(robot):
    """The ball's collision geoms have priority 1: a floor below it (MuJoCo's default 0) has
    no say in condim, friction, solref, solimp, whatever it sets."""
    assert _contact_parameters(robot, FLOOR_CONTACT, defaults="") == BALL_CONTACT
    assert _contact_parameters(robot, f"{FLOOR_CONTACT} {FLOOR}") == BALL_CONTACT


def test_what_a_floor_still_changes():
    """MuJoCo's rules, on this robot: the floor's margin adds to the ball's (0), whatever the
    priority, and the ball rests that much higher (placed at r it first hops, 8 cm for a 1 cm
    margin); the floor's gap only widens detection (MuJoCo 4.1: contacts between margin and
    margin + gap exert no force); a floor of the ball's priority (1) mixes with it (condim and
    friction: the maximum, solref and solimp: the average); a floor of higher priority decides
    alone."""
    robot = "ballbot.xml"
    got = _contact_parameters(robot, f'priority="0" margin="0.01" gap="0.005" {FLOOR}')
    assert got == {**BALL_CONTACT, "margin": 0.01}
    _, high, end = _stand(scene(robot, HOSTILE, 'priority="0" margin="0.01" gap="0"'))
    assert end == pytest.approx(BALL_RADIUS + 0.01, abs=1e-4) and high > BALL_RADIUS + 0.05
    low, high, _ = _stand(scene(robot, HOSTILE, 'priority="0" margin="0" gap="0.01"'))
    assert BALL_RADIUS - 1e-4 < low <= high < BALL_RADIUS + 1e-4
    mixed = _contact_parameters(robot, f'priority="1" margin="0" gap="0" {FLOOR}')
    assert mixed["dim"] == 6 and mixed["friction"] == [2, 2, 1, 0.001, 0.001]  # the maximum
    assert mixed["solref"] == pytest.approx([(0.002 + 0.01) / 2, (1 + 0.5) / 2])
    assert mixed["solimp"] == pytest.approx([0.89995, 0.94995, 0.0055, 0.5, 2])
    above = _contact_parameters(robot, f'priority="2" margin="0" gap="0" {FLOOR}')
    assert above["dim"] == 6 and above["friction"] == [0.5, 0.5, 0.02, 0.001, 0.001]
    assert above["solref"] == [0.01, 0.5] and above["solimp"] == [0.8, 0.9, 0.01, 0.5, 2]


def _newer_cases():
    for attributes, effects in NEWER.items():
        for robots, effect in effects.items():
            for robot in robots:
                yield pytest.param(attributes, robot, effect, id=f"{robot}-{attributes}")


@pytest.mark.parametrize(("attributes", "robot", "effect"), list(_newer_cases()))
def test_attributes_newer_than_mujoco_3_2_still_reach_the_robot(attributes, robot, effect):
    """The files keep MuJoCo 3.2 able to load them, so they cannot set what 3.2 lacks: in a
    scene's main class those attributes still reach the robot, in exactly these arrays."""
    defaults = HOSTILE + f"<default>{attributes}</default>"
    if effect == "error":
        with pytest.raises(ValueError):
            scene(robot, defaults)
        return
    if "<pair" in attributes and mujoco.MjModel.from_xml_path(str(MJCF / robot)).npair:
        effect = NEWER_IMD_PAIR
    reached = differences(scene(robot, HOSTILE), scene(robot, defaults), robot_names(robot))
    assert {d.split("[")[0] for d in reached} == effect
