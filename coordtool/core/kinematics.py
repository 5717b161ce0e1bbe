"""The mobile manipulator's kinematics: the arm (Pinocchio), FK (eq. 1-2), manipulability."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coordtool.core.compiled_arm import PinocchioArm, compiled_arm
from coordtool.core.joints import ArmJoints
from coordtool.core.settings import RobotConfig
from coordtool.errors import BadConfigError
from coordtool.kernels.control import MAX_JOINTS, manipulability_gradient_of, world_ee

__all__ = ["MAX_JOINTS", "ArmKinematics", "MobileManipulator"]


class ArmKinematics(NamedTuple):
    """The arm's end-effector pose and Jacobian in the arm base frame, for one q.

    Immutable; a NamedTuple, as it is made once or twice per control step.

    Attributes:
        T_arm_ee: (4, 4) pose of the end-effector in the arm base frame (eq. 1).
        J_a: (6, n) geometric Jacobian [v; omega] at the end-effector, aligned with the arm
            base frame.
    """

    T_arm_ee: np.ndarray
    J_a: np.ndarray


class MobileManipulator:
    """A wheeled base carrying a serial arm (Pinocchio for the arm, closed form for the base).

    Generalised velocity u = [u_l, u_r, q1dot..qn_dot]: wheel speeds [rad/s] of the left and
    right sides (eq. 9) then arm joint velocities (eq. 8), [rad/s] or [m/s] for a prismatic
    joint. q has one coordinate per joint (a continuous joint's angle, unbounded).
    """

    def __init__(
        self, config: RobotConfig, model: pin.Model, urdf_text: str, compiled: bool = True
    ) -> None:
        """Build from validated settings and the arm's Pinocchio model.

        Args:
            config: the robot's settings (settings.robot.load_robot_config reads them).
            model: the arm's model, built from ``urdf_text``.
            urdf_text: the URDF, kept for the run log's /robot_description.
            compiled: compute ``arm`` in the compiled kernel (Pinocchio's C++ API, the same
                figures); False keeps Pinocchio's Python API (for comparisons).
        """
        self.config = config
        self.name = config.name
        self.model = model
        self.urdf_text = urdf_text
        self._data = self.model.createData()
        if not self.model.existFrame(config.ee_frame):
            frames = [f.name for f in self.model.frames if f.name != "universe"]
            raise BadConfigError(
                f"{config.source}: ee_frame {config.ee_frame!r} is not a frame of "
                f"{config.urdf_path.name}; frames are {', '.join(frames)}"
            )
        self._ee_id = self.model.getFrameId(config.ee_frame)
        self.joints = ArmJoints.of_model(model, config.joint_limits, str(config.source))
        self.n_joints = self.joints.n
        if self.n_joints > MAX_JOINTS:
            raise BadConfigError(
                f"{config.urdf_path}: {self.n_joints} arm joints; "
                f"at most {MAX_JOINTS} are supported"
            )
        self.joint_names: tuple[str, ...] = tuple(self.model.names[1:])
        if len(config.home) != self.n_joints:
            raise BadConfigError(
                f"{config.source}: home has {len(config.home)} values, the arm has "
                f"{self.n_joints} joints"
            )
        self.q_min = self.joints.q_min.copy()
        self.q_max = self.joints.q_max.copy()
        self.qd_max = self.joints.qd_max.copy()
        self.home = np.asarray(config.home, dtype=float)
        for name, value, lo, hi in zip(
            self.joint_names, self.home, self.q_min, self.q_max, strict=True
        ):
            if not lo <= value <= hi:
                raise BadConfigError(
                    f"{config.source}: home {name} = {value:g} is outside the joint's limits "
                    f"[{lo:g}, {hi:g}]"
                )
        base = config.base
        self.wheel_radius = base.wheel_radius_m
        self.track_width = base.track_width_m
        self.wheelbase = base.wheelbase_m
        self.wheel_speed_limit = base.wheel_speed_limit_rad_s
        self.wheel_joint_names = config.wheel_joints
        R_mount = pin.rpy.rpyToMatrix(*config.mount.rpy_rad)
        self.T_base_arm = np.eye(4)
        self.T_base_arm[:3, :3] = R_mount
        self.T_base_arm[:3, 3] = config.mount.xyz_m
        r, W = self.wheel_radius, self.track_width
        self.J_bu = np.array([[r / 2, r / 2], [-r / W, r / W]])
        self.J_bu_inv = np.linalg.inv(self.J_bu)
        self.half_r, self.r_over_w = r / 2, r / W  # the closed-form base columns of J_m
        self._compiled = compiled_arm(self.model, self._ee_id) if compiled else None

    @property
    def compiled(self) -> PinocchioArm | None:
        """The arm's compiled model (``arm`` runs in it), or None (Pinocchio's Python API)."""
        return self._compiled

    @property
    def n_u(self) -> int:
        """Size of u: two wheel speeds plus the arm joints."""
        return 2 + self.n_joints

    # --- arm (eq. 1, J_a) -------------------------------------------------------------
    def arm(self, q: np.ndarray) -> ArmKinematics:
        """End-effector pose and Jacobian of the arm in its base frame.

        Args:
            q: (n,) joint positions [rad].
        """
        if self._compiled is not None:  # no Python call into Pinocchio (q: angles, as is)
            T, J = np.empty((4, 4)), np.empty((6, self.n_joints))
            self._compiled.kinematics(np.asarray(q, dtype=float), T, J)
            return ArmKinematics(T_arm_ee=T, J_a=J)
        data, ee = self._data, self._ee_id
        if self.joints.has_continuous:
            q = self.joints.configuration(q)
        # one pass along the end-effector's support: its placement and its Jacobian
        J = pin.computeFrameJacobian(self.model, data, q, ee, pin.LOCAL_WORLD_ALIGNED)
        return ArmKinematics(T_arm_ee=data.oMf[ee].homogeneous, J_a=J)

    def arm_link_poses(self, q: np.ndarray) -> list[tuple[str, str, np.ndarray]]:
        """(parent link, child link, T_parent_child) of every arm joint, for /tf.

        Args:
            q: (n,) joint positions [rad].
        """
        model, data = self.model, self._data
        pin.forwardKinematics(model, data, self.joints.configuration(q))
        pin.updateFramePlacements(model, data)
        out: list[tuple[str, str, np.ndarray]] = []
        for frame in list(model.frames)[1:]:
            if frame.type not in (pin.FrameType.BODY,):
                continue
            parent = model.frames[frame.parentFrame]
            parent_body = parent
            while parent_body.type != pin.FrameType.BODY and parent_body.parentFrame != 0:
                parent_body = model.frames[parent_body.parentFrame]
            T_world_parent = (
                data.oMf[model.getFrameId(parent_body.name)]
                if (parent_body.type == pin.FrameType.BODY)
                else pin.SE3.Identity()
            )
            parent_name = parent_body.name if parent_body.type == pin.FrameType.BODY else "arm_root"
            T = T_world_parent.inverse() * data.oMf[model.getFrameId(frame.name)]
            out.append((parent_name, frame.name, T.homogeneous))
        return out

    def manipulability(self, J_a: np.ndarray) -> float:
        """Yoshikawa manipulability sqrt(det(J_a J_a^T)) of the arm (the metrics' minimum)."""
        return float(np.sqrt(max(np.linalg.det(J_a @ J_a.T), 0.0)))

    def manipulabilities(self, q: np.ndarray) -> np.ndarray:
        """manipulability at each of the postures q (N, n): (N,), the same bits row by row.

        The Jacobians come from one compiled call where the arm has a compiled model: the
        metrics take it for every row of a run, 3.7-10x faster so than a row at a time
        through arm() and manipulability() (16,384 rows, side by side).
        """
        q = np.ascontiguousarray(q, dtype=float)
        J = np.empty((q.shape[0], 6, self.n_joints))
        if self._compiled is not None:
            self._compiled.jacobians(q, J)
        else:
            for i, qk in enumerate(q):
                J[i] = self.arm(qk).J_a
        return np.sqrt(np.maximum(np.linalg.det(J @ J.transpose(0, 2, 1)), 0.0))

    def manipulability_gradient(self, J_a: np.ndarray) -> tuple[float, np.ndarray]:
        """Manipulability w of the arm and its gradient dw/dq, in closed form.

        For revolute joints the Jacobian's derivative is dJ_i/dq_k = z_k x J_i for k < i and
        [z_i x Jv_k; 0] for k >= i (z: joint axes, J's angular rows), and
        dw/dq_k = w tr(J^+ dJ/dq_k) with J^+ = J^T (J J^T)^-1. With G = (J J^T)^-1 J the
        trace sums to z_k . sum_{i>k} C_i + Jv_k . sum_{i<=k} D_i with
        C_i = Jv_i x Gv_i + Jw_i x Gw_i and D_i = Gv_i x z_i: O(n), in the compiled
        kernel that the controllers use.

        Args:
            J_a: (6, n) arm Jacobian at the end-effector, any fixed alignment.

        Returns:
            (w, (n,) gradient).
        """
        grad = np.empty(np.shape(J_a)[-1])
        return manipulability_gradient_of(J_a, grad), grad

    # --- whole robot (eq. 2) ---------------------------------------------------------
    def fk(self, base: np.ndarray, q: np.ndarray) -> np.ndarray:
        """T_world_ee (4x4): world pose of the end-effector (eq. 2).

        T_world_base(base) T_base_arm T_arm_ee(q), composed by the kernel the closed loop
        uses (`world_ee`), so the loop and this agree to the last bit.

        Args:
            base: (3,) base pose (x_b [m], y_b [m], theta_b [rad]) in the world.
            q: (n,) joint positions [rad].
        """
        if self._compiled is not None:  # the pose alone, the bits of arm()'s: no Jacobian
            T_arm_ee = np.empty((4, 4))
            self._compiled.pose(np.asarray(q, dtype=float), T_arm_ee)
        else:
            T_arm_ee = self.arm(q).T_arm_ee
        T = np.empty((4, 4))
        world_ee(T, np.ascontiguousarray(base, float), self.T_base_arm, T_arm_ee)
        return T
