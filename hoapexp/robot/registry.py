"""Robots known to hoapexp: a small frozen-dataclass registry (robot_descriptions style).

Every place that needs a robot's files, joint names or sensor names reads them from a :class:`RobotSpec`
found with :func:`get_robot`, never from paths or name lists spread through the code.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hoapexp.errors import ConfigError
from hoapexp.paths import ROBOTS_DIR

_LEG = tuple(f"{side}leg_joint_{i}" for side in "lr" for i in range(1, 7))
_ARM5 = tuple(f"{side}arm_joint_{i}" for side in "lr" for i in range(1, 6))
_ARM4 = tuple(f"{side}arm_joint_{i}" for side in "lr" for i in range(1, 5))


@dataclass(frozen=True)
class RobotSpec:
    """Names and limits of one robot model.

    ``joints`` is the canonical order (the order of ``Recording.q`` columns); MuJoCo's and Pinocchio's
    own orders follow the kinematic tree, so always map by name (see :mod:`hoapexp.robot.loader`).
    """

    name: str
    model_file: Path  # robot only (used for Pinocchio)
    scene_file: Path  # robot + floor + light + camera (used for MuJoCo)
    joints: tuple[str, ...]
    motion_joints: tuple[str, ...]
    base_body: str = "base_link"
    imu_site: str = "imu"
    gyro_sensor: str = "imu_gyro"
    acc_sensor: str = "imu_acc"
    foot_touch_sensors: tuple[str, str] = ("lfoot_touch", "rfoot_touch")
    foot_sites: tuple[str, str] = ("lfoot_sole", "rfoot_sole")
    home_key: str = "home"
    max_torque: float = 9.0  # N m, every joint
    max_joint_speed: float = 5.0  # rad/s, every joint (MuJoCo position actuators do not enforce it)
    #: per side (left, right): the shoulder pitch, shoulder roll, upper-arm yaw and elbow that swing the arm
    #: as the robot walks, and the sign of each that swings the arm forward, out, about its axis, and bends
    #: the elbow (the legs are found from the feet: hoapexp.gait.body)
    arms: tuple[tuple[str, str, str, str], tuple[str, str, str, str]] = (
        ("larm_joint_1", "larm_joint_2", "larm_joint_3", "larm_joint_4"),
        ("rarm_joint_1", "rarm_joint_2", "rarm_joint_3", "rarm_joint_4"))
    arm_signs: tuple[tuple[float, ...], tuple[float, ...]] = ((1.0, 1.0, 1.0, -1.0), (1.0, -1.0, 1.0, -1.0))
    #: the pattern generator corrects the plan by its whole-body dynamics (hoapexp.gait.dynamics) by default,
    #: and the walk study's runs set off as the recording did (regen.start): off for HOAP-2, which walks its
    #: kinematic plan and whose session, segmentation and walk study are measured on it; on for the G1,
    #: which falls within its first steps without the correction (benchmarks/bench_robots.py), and whose
    #: replayed cycle entered from standing falls sooner (the walk study with regen.start=home)
    whole_body: bool = False

    @property
    def n_joints(self) -> int:
        return len(self.joints)


HOAP2 = RobotSpec(
    name="hoap2",
    model_file=ROBOTS_DIR / "hoap2" / "hoap2.xml",
    scene_file=ROBOTS_DIR / "hoap2" / "scene.xml",
    joints=("body_joint_1", *_LEG, *_ARM5, "head_joint_1", "head_joint_2"),
    motion_joints=(*_LEG, *_ARM4),
)

ROBOTS: dict[str, RobotSpec] = {HOAP2.name: HOAP2}


def _g1() -> RobotSpec:
    """The Unitree G1 of example-robot-data (29 hinges; :mod:`hoapexp.robot.erd` builds its scene)."""
    from hoapexp.robot.erd import ERD_ROBOTS, joint_limits, scene_file, urdf_path

    urdf = urdf_path(ERD_ROBOTS["g1"])
    limits = joint_limits(urdf)
    joints = tuple(limits)
    arms = tuple(n for n in joints if "shoulder" in n or "elbow" in n)
    legs = tuple(n for n in joints if any(k in n for k in ("hip", "knee", "ankle")))
    return RobotSpec(
        name="g1", model_file=urdf, scene_file=scene_file("g1"), joints=joints, motion_joints=(*legs, *arms),
        base_body="pelvis", max_torque=max(e for e, _ in limits.values()),
        max_joint_speed=min(v for _, v in limits.values()),
        arms=tuple(tuple(f"{side}_{j}_joint" for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw",
                                                         "elbow")) for side in ("left", "right")),
        # the arm hangs along -z and the forearm points forward at zero: +pitch (about +y) swings it back,
        # +roll out on the left and in on the right, -elbow raises the forearm (bends the elbow)
        arm_signs=((-1.0, 1.0, 1.0, -1.0), (-1.0, -1.0, 1.0, -1.0)), whole_body=True)


#: robots whose spec is built on first use (their files come from a package)
_BUILT = {"g1": _g1}


def get_robot(name: str) -> RobotSpec:
    """The registered robot called ``name``; raises :class:`ConfigError` for unknown names."""
    if name not in ROBOTS and name in _BUILT:
        ROBOTS[name] = _BUILT[name]()
    if name not in ROBOTS:
        raise ConfigError("robot.name", name, "one of: " + ", ".join(sorted({*ROBOTS, *_BUILT})))
    return ROBOTS[name]
