"""Robots from the ``example-robot-data`` package: the MuJoCo scene built from the package's URDF with
``mujoco.MjSpec``, Pinocchio on the same URDF.

What the project adds to the URDF (``robots/<name>/README.md`` states it per robot):

- a free joint ``root`` on the base link (Pinocchio: its free flyer), the URDF's fixed links kept as bodies
  (``fusestatic`` off: the root link's mass stays the robot's);
- a position actuator per hinge, named as its joint: control range the joint's range, force limit the
  URDF's effort limit, stiffness ``kp = effort / SATURATION_RAD`` (the effort is reached at that error) and
  damping ``kv = kp * DAMPING_S``, HOAP-2's servo ratios (9 N m at 0.03 rad, 2 / 300 s);
- an IMU site on the base (gyro ``imu_gyro``, accelerometer ``imu_acc``), a sole site and a touch zone over
  each foot's contact points (``lfoot_touch``, ``rfoot_touch``);
- a floor, a light, a tracking camera ``track`` (as HOAP-2's scene) and a ``home`` keyframe standing on
  both feet: hips and ankles pitched by half the knee bend, so that the soles stay parallel to the pelvis,
  the base lowered until the soles touch the floor;
- the floor's and the soles' contacts with the time constant ``CONTACT_TIME`` (MuJoCo's soft contacts
  behave as a spring of that period, so a sole sinks about ``g * CONTACT_TIME**2`` under its load): at
  MuJoCo's default 0.02 s a G1 sole in single support sinks 2 mm at its inner edge and rolls 0.03 rad on
  its four contact points.

The scene is written once per package version, MuJoCo version and this module's code into the cache
folder (``$HOAPEXP_CACHE`` or ``~/.cache/hoapexp``, under ``robots/``) and loaded from there.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import re
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from hoapexp.errors import DataError

#: the servo error at which a joint's actuator reaches its effort limit (rad), and its damping time (s):
#: HOAP-2's servos (9 N m at 300 N m / rad, damping 2 N m s / rad)
SATURATION_RAD = 0.03
DAMPING_S = 2.0 / 300.0
#: the physics step (s), the session's control step; the contacts' time constant (s): five physics steps
#: (MuJoCo resolves two or more), a sole sinking about a quarter of a millimetre under the robot's weight
PHYSICS_STEP = 0.001
CONTACT_TIME = 5 * PHYSICS_STEP


@dataclass(frozen=True)
class ErdRobot:
    """One robot of example-robot-data: its URDF (below the package's ``robots`` folder), base link, the
    links whose collision spheres are the soles (left, right), the IMU's link and the home pose's knee
    bend (rad)."""

    urdf: str
    base: str
    feet: tuple[str, str]
    imu_link: str
    knee_bend: float
    legs: tuple[tuple[str, str, str], tuple[str, str, str]]  # (hip pitch, knee, ankle pitch) per side


ERD_ROBOTS = {
    "g1": ErdRobot(
        urdf="g1_description/urdf/g1_29dof_rev_1_0.urdf",
        base="pelvis",
        feet=("left_ankle_roll_link", "right_ankle_roll_link"),
        imu_link="imu_in_pelvis",
        knee_bend=0.6,
        legs=(("left_hip_pitch_joint", "left_knee_joint", "left_ankle_pitch_joint"),
              ("right_hip_pitch_joint", "right_knee_joint", "right_ankle_pitch_joint")),
    ),
}


def package_version() -> str:
    """The installed example-robot-data's version."""
    for dist in ("example-robot-data-loaders", "example-robot-data"):
        try:
            return importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            continue
    raise DataError("example-robot-data", "is not installed", 'pip install -e ".[dev]" installs it')


def urdf_path(robot: ErdRobot) -> Path:
    """The robot's URDF in the installed package."""
    from example_robot_data.robots_loader import getModelPath

    path = (Path(getModelPath(robot.urdf)) / robot.urdf).resolve()
    if not path.is_file():
        raise DataError(str(path), "not found in example-robot-data", "reinstall example-robot-data-loaders")
    return path


def _resolved_urdf(path: Path) -> str:
    """The URDF's text with ``package://`` mesh paths made absolute and MuJoCo's compiler options: fixed
    links kept as bodies, visual meshes dropped."""
    share = str(path.parents[4])  # <share>/example-robot-data/robots/<robot>/urdf/<file>
    text = path.read_text().replace("package://", share + "/")
    m = re.search(r"<robot[^>]*>", text)
    if m is None:
        raise DataError(str(path), "has no <robot> element")
    opts = '<mujoco><compiler fusestatic="false" discardvisual="true" strippath="false"/></mujoco>'
    return text[: m.end()] + opts + text[m.end():]


def _sole_spheres(spec: mujoco.MjSpec, link: str) -> np.ndarray:
    """(n, 4) x, y, z, radius of the sphere geoms of ``link`` (the sole's contact points), link frame."""
    out = [[*g.pos, g.size[0]] for g in spec.body(link).geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE]
    if len(out) < 3:
        raise DataError(link, f"has {len(out)} sphere contacts", "the sole needs at least three")
    return np.array(out)


def _add_sensors(spec: mujoco.MjSpec, robot: ErdRobot) -> None:
    imu = spec.body(robot.imu_link).add_site(name="imu", size=[0.005, 0.005, 0.005])
    spec.add_sensor(name="imu_gyro", type=mujoco.mjtSensor.mjSENS_GYRO, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname=imu.name)
    spec.add_sensor(name="imu_acc", type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=imu.name)
    for side, link in zip("lr", robot.feet, strict=True):
        s = _sole_spheres(spec, link)
        lo, hi = s[:, :2].min(0) - s[:, 3:4].max(), s[:, :2].max(0) + s[:, 3:4].max()
        z = float((s[:, 2] - s[:, 3]).min())
        body = spec.body(link)
        body.add_site(name=f"{side}foot_sole", pos=[*(0.5 * (lo + hi)), z], size=[0.005, 0.005, 0.005])
        zone = body.add_site(name=f"{side}foot_touch_site", type=mujoco.mjtGeom.mjGEOM_BOX,
                             pos=[*(0.5 * (lo + hi)), z], size=[*(0.5 * (hi - lo) + 0.005), 0.01],
                             rgba=[0.2, 0.9, 0.2, 0.3])
        spec.add_sensor(name=f"{side}foot_touch", type=mujoco.mjtSensor.mjSENS_TOUCH,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=zone.name)


def _add_actuators(spec: mujoco.MjSpec, efforts: dict[str, float]) -> None:
    for j in spec.joints:
        if j.type != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        kp = efforts[j.name] / SATURATION_RAD
        bias = [0.0, -kp, -kp * DAMPING_S] + [0.0] * 7
        spec.add_actuator(name=j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[kp] + [0.0] * 9,
                          biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=bias,
                          ctrllimited=True, ctrlrange=list(j.range), forcelimited=True,
                          forcerange=[-efforts[j.name], efforts[j.name]])


def joint_limits(path: Path) -> dict[str, tuple[float, float]]:
    """Each revolute joint of the URDF, in its order, with its (effort N m, velocity rad/s) limits."""
    out = {}
    for name, body in re.findall(r'<joint name="([^"]+)" type="revolute">(.*?)</joint>', path.read_text(),
                                 re.S):
        e, v = (re.search(rf'{k}="([0-9.eE+-]+)"', body) for k in ("effort", "velocity"))
        if e is None or v is None:
            raise DataError(str(path), f"joint '{name}' has no effort or velocity limit",
                            "the actuators' force limits and the joint speed limit need both")
        out[name] = (float(e.group(1)), float(v.group(1)))
    return out


def _home(model: mujoco.MjModel, robot: ErdRobot) -> tuple[np.ndarray, np.ndarray]:
    """(qpos, ctrl) of the home keyframe: knees bent by ``knee_bend``, hips and ankles pitched by half of
    it the other way, the base lowered onto the floor."""
    d = mujoco.MjData(model)
    mujoco.mj_resetData(model, d)
    for hip, knee, ankle in robot.legs:
        for name, angle in ((hip, -0.5 * robot.knee_bend), (knee, robot.knee_bend),
                            (ankle, -0.5 * robot.knee_bend)):
            d.qpos[model.jnt_qposadr[model.joint(name).id]] = angle
    mujoco.mj_kinematics(model, d)
    lowest = min(float(d.site(f"{s}foot_sole").xpos[2]) for s in "lr")
    d.qpos[2] -= lowest
    ctrl = np.array([d.qpos[model.jnt_qposadr[model.actuator_trnid[a, 0]]] for a in range(model.nu)])
    return d.qpos.copy(), ctrl


def build_scene(name: str) -> mujoco.MjSpec:
    """The MuJoCo scene of example-robot-data robot ``name`` (see the module docstring)."""
    robot = ERD_ROBOTS[name]
    path = urdf_path(robot)
    text = _resolved_urdf(path)
    spec = mujoco.MjSpec.from_string(text)
    spec.modelname = name
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.timestep = PHYSICS_STEP
    spec.body(robot.base).add_freejoint(name="root")
    _add_sensors(spec, robot)
    _add_actuators(spec, {n: e for n, (e, _) in joint_limits(path).items()})
    for link in robot.feet:
        for geom in spec.body(link).geoms:
            geom.solref = [CONTACT_TIME, 1.0]
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                            solref=[CONTACT_TIME, 1.0], rgba=[0.8, 0.8, 0.8, 1])
    spec.worldbody.add_light(pos=[0, 0, 3], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    model = spec.compile()
    qpos, ctrl = _home(model, robot)
    spec.add_key(name="home", qpos=list(qpos), ctrl=list(ctrl))
    _add_camera(spec, model, qpos)
    return spec


def _add_camera(spec: mujoco.MjSpec, model: mujoco.MjModel, home: np.ndarray) -> None:
    """The ``track`` camera (as HOAP-2's scene): following the centre of mass from the front left, looking
    down at the standing base from three times its height. MuJoCo keeps the camera's offset from the centre
    of mass at the model's reference posture, so the offset is set for the centre of mass at ``home``."""
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    com0 = d.subtree_com[0].copy()
    d.qpos[:] = home
    mujoco.mj_forward(model, d)
    x, y = np.array([-0.707, 0.707, 0.0]), np.array([-0.162, -0.162, 0.973])
    back = np.cross(x, y)  # the camera looks along -back
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, y, back]).ravel())
    height = float(home[2])
    pos = np.array([0.0, 0.0, height]) + 3.0 * height * back / np.linalg.norm(back)
    spec.worldbody.add_camera(name="track", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                              pos=list(pos - (d.subtree_com[0] - com0)), quat=list(quat))


def scene_file(name: str, cache_root: Path | None = None) -> Path:
    """The compiled scene of robot ``name`` (MuJoCo's binary model, exact; ``scene.xml`` beside it to read)
    in the cache, built on first use, keyed by the package's, MuJoCo's and this module's versions."""
    import tempfile

    from hoapexp.cache import default_cache_dir

    key = hashlib.sha256(f"{package_version()} {mujoco.__version__} {Path(__file__).read_bytes()!r}"
                         .encode()).hexdigest()[:12]
    root = Path(cache_root) if cache_root else default_cache_dir()
    if not os.access(root if root.exists() else root.parent, os.W_OK):
        root = Path(tempfile.gettempdir()) / "hoapexp"
    folder = root / "robots" / f"{name}-{key}"
    path = folder / "scene.mjb"
    if not path.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        spec = build_scene(name)
        (folder / "scene.xml").write_text(spec.to_xml())  # to read (MJCF rounds the numbers)
        tmp = folder / f".scene-{os.getpid()}.mjb"
        mujoco.mj_saveModel(spec.compile(), str(tmp), None)  # exact
        tmp.replace(path)  # whole or not at all: another process may build it at the same time
    return path
