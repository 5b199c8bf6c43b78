"""Names of the elements of the ballbot MJCF files — the only place the XML's names are spelled.

tests/test_mjcf.py checks that the XML files define exactly these names.
"""

BALL_BODY = "ball"
ROBOT_BODY = "robot"
SLIDE_JOINTS = ("ball_x", "ball_y", "ball_z")
BALL_JOINT = "ball_rot"  # the ball's rotation (ball joint; damping = D_v)
ROBOT_JOINT = "robot_rot"  # the robot's rotation relative to the ball, at the ball centre
# Everything else the robot files define is namespaced "ballbot_…" so that the files can be
# included into any scene (mjcf/README.md, "Using it in another project").
BALL_GEOM = "ballbot_ball"  # collision sphere
BALL_VISUAL = "ballbot_ball_visual"
BODY_VISUAL = "ballbot_body_visual"
STRUT_VISUAL = "ballbot_strut_visual"
HEADING_VISUAL = "ballbot_heading_visual"
BODY_COLLISION = "ballbot_body_collision"  # capsule around the body cylinder
STRUT_COLLISION = "ballbot_strut_collision"  # capsule over the strut between ball and body
IMU_SITE = "ballbot_imu"
BALL_ROBOT_EXCLUDE = "ballbot_ball_robot"  # <contact><exclude>: the strut reaches into the ball
MATERIALS = ("ballbot_ball", "ballbot_body", "ballbot_heading")
TEXTURES = ("ballbot_ball",)
DEFAULT_CLASSES = (
    "ballbot",
    "ballbot_visual",
    "ballbot_collision",
    "ballbot_ball_collision",
    "ballbot_body_collision",
)
SENSORS = ("body_quat", "body_gyro", "ball_pos", "ball_linvel")
FLOOR_GEOM = "floor"  # scene files
MOTORS = ("tau_x", "tau_y", "tau_z")  # body-frame torques on ROBOT_JOINT
# IMD constraint 4 (robot files since 0.4.0): a contact pair whose only live row is the relative
# spin about body z (docs/mjcf.md)
IMD_PAIR = "ballbot_imd"
IMD_GEOMS = ("ballbot_imd_ball", "ballbot_imd_robot")  # on the ball at its centre; on the robot
IMD_CLASS = "ballbot_imd"  # the IMD files' default class of the pair's two spheres
IMD_PAIR_OFFSET = 1e-3  # m: the robot sphere's centre above the ball centre along body z
# the soft IMD of the 0.3.0 files, built by ballbot.mjcf.builder (imd="damper") only
IMD_DAMPER = "imd_damper"
HOME_KEY = "home"  # scene files: upright at rest at the static penetration

# free-body form (two free bodies + an equality connect; mjcf/ballbot_freebody*.xml)
BALL_FREE = "ball_free"
ROBOT_FREE = "robot_free"
BALL_SITE = "ballbot_ball_centre"
JOINT_SITE = "ballbot_joint"  # on the robot at the ball centre: the torques' reference frame
JOINT_EQUALITY = "ballbot_joint"  # constraint 1 (3.21) as <connect>
BALL_DAMPERS = ("ball_damping_x", "ball_damping_y", "ball_damping_z")

# (variant, form) -> (robot file, scene file)
FILES = {
    ("ball_yaw", "tree"): ("ballbot.xml", "scene.xml"),
    ("imd", "tree"): ("ballbot_imd.xml", "scene_imd.xml"),
    ("ball_yaw", "freebody"): ("ballbot_freebody.xml", "scene_freebody.xml"),
    ("imd", "freebody"): ("ballbot_freebody_imd.xml", "scene_freebody_imd.xml"),
}
MJCF_VARIANTS = ("ball_yaw", "imd")
FORMS = ("tree", "freebody")
#: MuJoCo's integrators the builder sets (builder.INTEGRATORS maps them to mjtIntegrator)
INTEGRATOR_NAMES = ("RK4", "implicitfast", "implicit", "Euler")
#: how a file holds the IMD's constraint 4 (builder, docs/mjcf.md)
IMD_FORMS = ("pair", "frictionloss", "damper")
#: the physics options a twin is built with: the scene file's, MuJoCo's defaults, the MJX
#: scene's, the fast scene's (scene*_fast.xml)
OPTION_SETS = ("scene", "defaults", "mjx", "fast")

# MJX scenes (Menagerie convention: scene_mjx.xml per variant): the same robot files, options and
# contact pairs for float32 MJX and MuJoCo Warp; tree form only
MJX_FILES = {"ball_yaw": "scene_mjx.xml", "imd": "scene_imd_mjx.xml"}
MJX_SCENES = tuple(f.removesuffix(".xml") for f in MJX_FILES.values())
# fast scenes: the same robot files under MuJoCo's default solver options and RK4 at 5 ms, the
# cheapest option set measured to hold 0.5 % of the standalone model (mjcf/README.md, "Speed");
# tree form only
FAST_FILES = {"ball_yaw": "scene_fast.xml", "imd": "scene_imd_fast.xml"}
FAST_INTEGRATOR, FAST_TIMESTEP = "RK4", 0.005  # what the fast scenes set (tests/test_mjcf.py)
BALL_PAIR = "ballbot_floor_ball"  # MJX scenes: the ball–floor contact as an explicit pair

# drive-level files (mjcf/drive.py): a wheel per drive contact i, its rollers j, its motor
WHEEL_BODY = "ballbot_wheel{}"
MOUNT_JOINT = "ballbot_wheel{}_mount"  # the suspension's radial slide
WHEEL_JOINT = "wheel{}"  # the wheel's hinge: its rate is φ̇_i of model/drive.py (D.1)
WHEEL_MOTOR = "motor{}"  # on the driven wheels' hinges, gear G_i, ctrlrange the motor limit
WHEEL_VISUAL = "ballbot_wheel{}_visual"
ROLLER = "ballbot_roller{}_{}"  # body, hinge, geom and contact pair of roller j on wheel i
ENCODER = "wheel{}_angle"  # jointpos sensor of each wheel's hinge
#: drive kind -> (robot file, scene file)
DRIVE_FILES = {
    "omni": ("ballbot_omni.xml", "scene_omni.xml"),
    "imd-rollers": ("ballbot_imd_rollers.xml", "scene_imd_rollers.xml"),
}
