"""Load a registered robot into MuJoCo and Pinocchio and convert states between the two.

Conventions (checked on MuJoCo 4.0.1 and Pinocchio 4.1.0, see tests/test_robot.py):

- MuJoCo free joint ``root``: qpos = (x, y, z, qw, qx, qy, qz); qvel = (v, w) with v the linear velocity
  of the body origin in the WORLD frame and w the angular velocity in the LOCAL body frame.
- Pinocchio free flyer: q = (x, y, z, qx, qy, qz, qw); v = (v, w), both in the LOCAL body frame.

So ``mj_to_pin`` reorders the quaternion and rotates the linear velocity into the body frame. Joint
orders differ too (both follow the tree), hence every map here is by joint name.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from hoapexp.errors import DataError
from hoapexp.robot.registry import RobotSpec, get_robot


def _check_file(path: Path, what: str) -> None:
    if not Path(path).is_file():
        raise DataError(str(path), f"{what} not found", "check the robot registry and robots/")


def _vec(x: np.ndarray, n: int, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise DataError(what, f"expected shape ({n},), got {a.shape}", "pass one state vector, not a batch")
    return a


class LoadedRobot:
    """A robot loaded into MuJoCo (scene with floor) and Pinocchio (robot only, free-flyer root).

    Attributes:
        spec: the :class:`RobotSpec`.
        mj_model: ``mujoco.MjModel`` of ``spec.scene_file``.
        pin_model: ``pinocchio.Model`` of ``spec.model_file``.
        mj_qpos_adr, mj_dof_adr, mj_actuator_id, pin_q_idx, pin_v_idx: ``{joint name: index}`` for the
            ``spec.joints``; ``*_idx``/``*_adr`` are integer indices into qpos/qvel/ctrl/q/v.
    """

    def __init__(self, spec: RobotSpec, mj_model: mujoco.MjModel, pin_model: pin.Model):
        self.spec, self.mj_model, self.pin_model = spec, mj_model, pin_model
        self._pin_data = pin_model.createData()
        names = spec.joints
        self.mj_qpos_adr: dict[str, int] = {}
        self.mj_dof_adr: dict[str, int] = {}
        self.mj_actuator_id: dict[str, int] = {}
        self.pin_q_idx: dict[str, int] = {}
        self.pin_v_idx: dict[str, int] = {}
        for n in names:
            jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, n)
            aid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_ACTUATOR, n)
            if jid < 0 or aid < 0 or not pin_model.existJointName(n):
                raise DataError(str(spec.model_file), f"joint or actuator '{n}' missing",
                                "the model must name every joint of the registry spec")
            self.mj_qpos_adr[n] = int(mj_model.jnt_qposadr[jid])
            self.mj_dof_adr[n] = int(mj_model.jnt_dofadr[jid])
            self.mj_actuator_id[n] = aid
            pj = pin_model.joints[pin_model.getJointId(n)]
            self.pin_q_idx[n], self.pin_v_idx[n] = int(pj.idx_q), int(pj.idx_v)
        # Index arrays in canonical order, for vectorised gathers/scatters.
        self._mj_q = np.array([self.mj_qpos_adr[n] for n in names])
        self._mj_v = np.array([self.mj_dof_adr[n] for n in names])
        self._pin_q = np.array([self.pin_q_idx[n] for n in names])
        self._pin_v = np.array([self.pin_v_idx[n] for n in names])
        self._base_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, spec.base_body)
        if self._base_id < 0:
            raise DataError(str(spec.model_file), f"base body '{spec.base_body}' missing")
        root = int(mj_model.body_jntadr[self._base_id])
        if root < 0 or mj_model.jnt_type[root] != mujoco.mjtJoint.mjJNT_FREE:
            raise DataError(str(spec.model_file), f"'{spec.base_body}' has no free joint")
        self._root_q, self._root_v = int(mj_model.jnt_qposadr[root]), int(mj_model.jnt_dofadr[root])
        self._home_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_KEY, spec.home_key)
        if self._home_id < 0:
            raise DataError(str(spec.scene_file), f"keyframe '{spec.home_key}' missing")

    @property
    def base_body_id(self) -> int:
        """MuJoCo body id of ``spec.base_body``."""
        return self._base_id

    def total_mass(self) -> float:
        """Mass of the robot (MuJoCo subtree of the base body), kg."""
        return float(self.mj_model.body_subtreemass[self._base_id])

    def home_qpos(self) -> np.ndarray:
        """(nq,) MuJoCo qpos of the home keyframe (a copy)."""
        return self.mj_model.key_qpos[self._home_id].copy()

    def home_ctrl(self) -> np.ndarray:
        """(nu,) MuJoCo ctrl of the home keyframe (a copy)."""
        return self.mj_model.key_ctrl[self._home_id].copy()

    def joint_vector(self, qpos: np.ndarray) -> np.ndarray:
        """(25,) joint angles in canonical ``spec.joints`` order from a (nq,) MuJoCo qpos."""
        return _vec(qpos, self.mj_model.nq, "qpos")[self._mj_q].copy()

    def set_joints(self, qpos: np.ndarray, q25: np.ndarray) -> np.ndarray:
        """Write (25,) canonical-order angles ``q25`` into the (nq,) MuJoCo ``qpos`` in place; returns it."""
        _vec(qpos, self.mj_model.nq, "qpos")
        qpos[self._mj_q] = _vec(q25, len(self.spec.joints), "q25")
        return qpos

    def ctrl_vector(self, q25: np.ndarray) -> np.ndarray:
        """(nu,) MuJoCo ctrl whose actuator for each joint targets the (25,) canonical angles ``q25``."""
        ctrl = np.zeros(self.mj_model.nu)
        ctrl[[self.mj_actuator_id[n] for n in self.spec.joints]] = _vec(q25, len(self.spec.joints), "q25")
        return ctrl

    def random_state(self, rng: np.random.Generator, spread: float = 0.3, speed: float = 2.0
                     ) -> tuple[np.ndarray, np.ndarray]:
        """A random moving state for model checks: (nq,) qpos with every joint uniform in its range, the base
        at a normal offset (``spread`` m) in a uniformly random orientation; (nv,) qvel normal (``speed``)."""
        m = self.mj_model
        lo, hi = m.jnt_range[[m.joint(n).id for n in self.spec.joints]].T
        qpos = self.home_qpos()
        self.set_joints(qpos, rng.uniform(lo, hi))
        qpos[self._root_q : self._root_q + 3] = rng.normal(0.0, spread, 3)
        quat = rng.normal(size=4)
        qpos[self._root_q + 3 : self._root_q + 7] = quat / np.linalg.norm(quat)
        return qpos, rng.normal(0.0, speed, m.nv)

    def mj_to_pin(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo (nq,) qpos and (nv,) qvel -> Pinocchio (nq,) q and (nv,) v (see module docstring)."""
        qpos = _vec(qpos, self.mj_model.nq, "qpos")
        qvel = _vec(qvel, self.mj_model.nv, "qvel")
        q = np.zeros(self.pin_model.nq)
        v = np.zeros(self.pin_model.nv)
        rq, rv = self._root_q, self._root_v
        quat_wxyz = qpos[rq + 3 : rq + 7] / np.linalg.norm(qpos[rq + 3 : rq + 7])
        q[0:3] = qpos[rq : rq + 3]
        q[3:7] = quat_wxyz[[1, 2, 3, 0]]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat_wxyz)
        v[0:3] = rot.reshape(3, 3).T @ qvel[rv : rv + 3]  # world -> body frame
        v[3:6] = qvel[rv + 3 : rv + 6]  # already in the body frame
        q[self._pin_q] = qpos[self._mj_q]
        v[self._pin_v] = qvel[self._mj_v]
        return q, v

    def com_pin(self, qpos: np.ndarray) -> np.ndarray:
        """(3,) centre of mass in the world frame from Pinocchio, for a MuJoCo qpos."""
        q, _ = self.mj_to_pin(qpos, np.zeros(self.mj_model.nv))
        return pin.centerOfMass(self.pin_model, self._pin_data, q).copy()

    def centroidal_angular_momentum_pin(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """(3,) angular momentum about the COM, world-aligned axes, from Pinocchio (kg m^2/s)."""
        q, v = self.mj_to_pin(qpos, qvel)
        hg = pin.computeCentroidalMomentum(self.pin_model, self._pin_data, q, v)
        return np.array(hg.angular)

    def angular_momentum_mj(self, data: mujoco.MjData) -> np.ndarray:
        """(3,) MuJoCo angular momentum of the base subtree about its COM, world frame.

        Runs ``mj_subtreeVel`` on ``data`` (needs positions and velocities computed, e.g. ``mj_forward``).
        """
        mujoco.mj_subtreeVel(self.mj_model, data)
        return data.subtree_angmom[self._base_id].copy()


def load_robot(name_or_spec: str | RobotSpec) -> LoadedRobot:
    """Load a registered robot (name or spec): MuJoCo from the scene file, Pinocchio from the robot file
    (MJCF, or URDF with a free-flyer root)."""
    spec = get_robot(name_or_spec) if isinstance(name_or_spec, str) else name_or_spec
    _check_file(spec.model_file, "robot model file")
    _check_file(spec.scene_file, "robot scene file")
    try:
        scene = str(spec.scene_file)
        mj_model = mujoco.MjModel.from_binary_path(scene) if scene.endswith(".mjb") else \
            mujoco.MjModel.from_xml_path(scene)
    except ValueError as e:
        raise DataError(str(spec.scene_file), f"MuJoCo cannot load it: {e}".splitlines()[0]) from e
    try:
        if Path(spec.model_file).suffix == ".urdf":
            pin_model = pin.buildModelFromUrdf(str(spec.model_file), pin.JointModelFreeFlyer())
        else:
            pin_model = pin.buildModelFromMJCF(str(spec.model_file))
    except (RuntimeError, ValueError) as e:
        raise DataError(str(spec.model_file), f"Pinocchio cannot load it: {e}".splitlines()[0]) from e
    if pin_model.joints[1].shortname() != "JointModelFreeFlyer":
        raise DataError(str(spec.model_file), "Pinocchio root joint is not a free flyer",
                        "the base body needs a <freejoint/>")
    return LoadedRobot(spec, mj_model, pin_model)
