"""Offscreen pictures of the shipped scenes (the images of mjcf/README.md).

MuJoCo chooses its OpenGL backend once, when ``mujoco`` is first imported (``MUJOCO_GL``); a
process that imported it without a headless backend cannot render offscreen. So
:func:`render_scenes` renders in a child process (``python -m ballbot.mjcf.render``), trying the
backend the user set in ``MUJOCO_GL``, else EGL, then OSMesa, and raises :class:`RenderError`
naming what to install when none works. :func:`render_views` does the rendering itself, in a
process whose ``MUJOCO_GL`` is already headless.

Views (each a PNG): one per shipped scene in its ``home`` keyframe, plus ``collision.png`` (the
ball-yaw robot with its collision capsules shown) and ``fallen.png`` (the same robot after a
passive fall, lying on its body with the ball held off the floor).

Each view compiles its own scene, but the four CPU scenes' pictures are byte-identical, and so
are the two MJX scenes': the robot files share their visual geoms, materials and home pose (the
home heights differ by less than 1 um, far below a pixel), and what tells them apart is not
drawn (the free joints, the connect and the sites lie inside the ball or the body, the IMD
pair's spheres are 1 mm and in the hidden group 4, and the IMD files have one motor fewer).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from ballbot.model.lifeline import dying_with_this_process

from . import names as N

if TYPE_CHECKING:  # annotations only: mujoco is imported late, once MUJOCO_GL is settled
    from mujoco import MjData, MjModel, MjvCamera

BACKENDS = ("egl", "osmesa")
WIDTH, HEIGHT = 640, 480
# camera: a three-quarter view of the whole upright robot (m, deg)
LOOKAT = (0.0, 0.0, 0.72)
DISTANCE, AZIMUTH, ELEVATION = 3.0, 135.0, -12.0
EXTRA_VIEWS = ("collision", "fallen")
#: the drive-level scenes (mjcf/drive.py), and a close view of each drive with the body's
#: visuals translucent: the wheels, their rollers and where they touch the ball
DRIVE_VIEWS = tuple(Path(scene).stem for _, scene in N.DRIVE_FILES.values())
CLOSE_VIEWS = {f"{name}_wheels": name for name in DRIVE_VIEWS}


class RenderError(RuntimeError):
    """No headless OpenGL backend could render (the message says what was tried)."""


def view_names() -> list[str]:
    """Names of the pictures :func:`render_views` writes (without ``.png``)."""
    scenes = [Path(scene).stem for _, scene in N.FILES.values()]
    return [*scenes, *N.MJX_SCENES, *EXTRA_VIEWS, *DRIVE_VIEWS, *CLOSE_VIEWS]


def _scene_path(name: str) -> Path:
    from .builder import xml_path

    return xml_path().parent / f"{name}.xml"


def _camera(
    mujoco: ModuleType,
    lookat: Sequence[float] = LOOKAT,
    distance: float = DISTANCE,
    azimuth: float = AZIMUTH,
    elevation: float = ELEVATION,
) -> MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    return cam


def _fall(mujoco: ModuleType, model: MjModel, data: MjData, seconds: float = 3.0) -> None:
    """Passive fall from the home pose with a 0.3 rad/s tilt rate, zero control."""
    mujoco.mj_resetDataKeyframe(model, data, model.key(N.HOME_KEY).id)
    data.qvel[model.joint(N.ROBOT_JOINT).dofadr[0]] = 0.3
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)


def render_views(
    out: Path, names: list[str] | None = None, width: int = WIDTH, height: int = HEIGHT
) -> list[Path]:
    """Render the views ``names`` (default: all) to ``out/NAME.png``; the caller's process must
    have a headless ``MUJOCO_GL``. Each file is written to a temporary name and renamed."""
    import matplotlib.image
    import mujoco
    import numpy as np

    written = []
    for name in names or view_names():
        scene = "scene" if name in EXTRA_VIEWS else CLOSE_VIEWS.get(name, name)
        model = mujoco.MjModel.from_xml_path(str(_scene_path(scene)))
        data = mujoco.MjData(model)
        option = mujoco.MjvOption()
        cam = _camera(mujoco)
        if name == "fallen":
            _fall(mujoco, model, data)
            robot = data.xipos[model.body(N.ROBOT_BODY).id]
            cam = _camera(mujoco, lookat=(robot[0], robot[1], 0.2), distance=2.6, elevation=-20)
        else:
            mujoco.mj_resetDataKeyframe(model, data, model.key(N.HOME_KEY).id)
            mujoco.mj_forward(model, data)
        if name in CLOSE_VIEWS:  # the ball's top, from above and aside; the body see-through
            ball = data.xpos[model.body(N.BALL_BODY).id]
            radius = float(model.geom_size[model.geom(N.BALL_GEOM).id][0])
            cam = _camera(mujoco, lookat=(ball[0], ball[1], ball[2] + 0.6 * radius),
                          distance=7.0 * radius, azimuth=150.0, elevation=-30.0)  # fmt: skip
            for g in (model.geom(N.BODY_VISUAL).id, model.geom(N.STRUT_VISUAL).id):
                model.geom_rgba[g, 3] = 0.2
        if name == "collision":  # collision capsules (group 3) over translucent visuals
            option.geomgroup[3] = 1
            for g in range(model.ngeom):
                if model.geom_group[g] == 2:
                    model.geom_rgba[g, 3] = 0.25
                    model.geom_matid[g] = -1
                elif model.geom_group[g] == 3:
                    model.geom_rgba[g] = (0.9, 0.2, 0.2, 0.6)
        with mujoco.Renderer(model, height, width) as renderer:
            renderer.update_scene(data, cam, option)
            image = renderer.render()
        if not np.any(image):
            raise RenderError(f"{name}: the renderer returned a black image")
        target = out / f"{name}.png"
        _refuse_special(target)
        tmp = out / f".{name}.png.tmp{os.getpid()}"
        matplotlib.image.imsave(tmp, image, format="png")
        os.replace(tmp, target)
        written.append(target)
    return written


def _refuse_special(target: Path) -> None:
    if (target.exists() and not target.is_file()) or target.is_symlink():
        raise RenderError(f"{target} exists and is not a regular file; not replacing it")


def render_scenes(
    out: Path, names: list[str] | None = None, width: int = WIDTH, height: int = HEIGHT
) -> list[Path]:
    """Render in a child process, trying ``MUJOCO_GL`` if set, else EGL then OSMesa."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RenderError(f"--out {out} exists and is not a folder")
    for name in names or view_names():
        _refuse_special(out / f"{name}.png")
    out.mkdir(parents=True, exist_ok=True)
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    backends = (chosen,) if chosen else BACKENDS
    failures = []
    for backend in backends:
        env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
        cmd = [sys.executable, "-m", "ballbot.mjcf.render", str(out), str(width), str(height)]
        done = subprocess.run(  # the child ends with this process, SIGKILL included
            dying_with_this_process([*cmd, *(names or [])]),
            env=env,
            capture_output=True,
            text=True,
        )
        if done.returncode == 0:
            return [out / line for line in done.stdout.split()]
        lines = (done.stderr.strip() or f"exit status {done.returncode}").splitlines()
        failures.append(f"{backend}: {lines[-1]}")
    raise RenderError(
        "no headless OpenGL to render with ("
        + "; ".join(failures)
        + "). Install EGL (Debian: libegl1 libgl1-mesa-dri) or OSMesa (libosmesa6), "
        "or set MUJOCO_GL to a backend that works here"
    )


def _main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m ballbot.mjcf.render")
    parser.add_argument("out", type=Path)
    parser.add_argument("width", type=int)
    parser.add_argument("height", type=int)
    parser.add_argument("names", nargs="*")
    args = parser.parse_args(argv)
    for path in render_views(args.out, args.names or None, args.width, args.height):
        print(path.name)
    return 0


if __name__ == "__main__":  # pragma: no cover (run by render_scenes in a child process)
    sys.exit(_main(sys.argv[1:]))
