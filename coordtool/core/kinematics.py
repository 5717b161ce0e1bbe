"""Kinematics of the nonholonomic mobile manipulator (eq. 1-10): FK, J_m, manipulability."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coordtool.core.compiled_arm import compiled_arm
from coordtool.core.joints import ArmJoints
from coordtool.core.settings import RobotConfig
from coordtool.errors import BadConfigError
from coordtool.kernels.control import MAX_JOINTS, manipulability_gradient_of

__all__ = [
    "ArmKinematics",
    "MobileManipulator",
    "base_transform",
    "integrate_arc",
    "integrate_base",
    "rpy_from_rotation",
]


def base_transform(base: np.ndarray) -> np.ndarray:
    """T_world_base (4x4) of a planar base pose (x_b [m], y_b [m], theta_b [rad])."""
    c, s = math.cos(base[2]), math.sin(base[2])
    return np.array(
        [[c, -s, 0.0, base[0]], [s, c, 0.0, base[1]], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )


def rpy_from_rotation(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)) of a 3x3 rotation."""
    return np.asarray(pin.rpy.matrixToRpy(R))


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
    def n_u(self) -> int:
        """Size of u: two wheel speeds plus the arm joints."""
        return 2 + self.n_joints

    # --- arm (eq. 1, J_a) -------------------------------------------------------------
    def arm(self, q: np.ndarray) -> ArmKinematics:
        """End-effector pose and Jacobian of the arm in its base frame.

        Args:
            q: (n,) joint positions [rad].
        """
        if self._compiled is not None:  # no Python call into Pinocchio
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
        """Yoshikawa manipulability sqrt(det(J_a J_a^T)) of the arm."""
        return float(np.sqrt(max(np.linalg.det(J_a @ J_a.T), 0.0)))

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
        grad = np.empty(J_a.shape[1])
        return manipulability_gradient_of(J_a, grad), grad

    # --- base (eq. 4-9) ---------------------------------------------------------------
    @staticmethod
    def admissible_map(theta: float) -> np.ndarray:
        """J_b^adm (3x2): [v, omega] -> (x_b dot, y_b dot, theta_b dot) (eq. 7, cos/sin order)."""
        return np.array([[np.cos(theta), 0.0], [np.sin(theta), 0.0], [0.0, 1.0]])

    # --- whole robot (eq. 2, 3, 10) ---------------------------------------------------
    def fk(self, base: np.ndarray, q: np.ndarray) -> np.ndarray:
        """T_world_ee (4x4): world pose of the end-effector (eq. 2).

        Args:
            base: (3,) base pose (x_b [m], y_b [m], theta_b [rad]) in the world.
            q: (n,) joint positions [rad].
        """
        return base_transform(np.asarray(base, float)) @ self.T_base_arm @ self.arm(q).T_arm_ee

    def base_jacobian(self, base: np.ndarray, q: np.ndarray) -> np.ndarray:
        """J_b = dh/d(x_b, y_b, theta_b) (6x3) of eq. 3, world-aligned twist at the end-effector."""
        T = self.fk(base, q)
        dx, dy = T[0, 3] - base[0], T[1, 3] - base[1]
        J_b = np.zeros((6, 3))
        J_b[0, 0] = J_b[1, 1] = 1.0
        J_b[0, 2], J_b[1, 2], J_b[5, 2] = -dy, dx, 1.0
        return J_b

    def jacobian(self, base: np.ndarray, q: np.ndarray) -> np.ndarray:
        """J_m (6 x (2+n)) of eq. 10: u -> world-aligned end-effector twist [v; omega]."""
        return self.whole_body(np.asarray(base, float), np.asarray(q, float))[1]

    def whole_body(
        self, base: np.ndarray, q: np.ndarray, arm: ArmKinematics | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """T_world_ee (4x4) and J_m (6 x (2+n)) from one kinematics pass.

        J_m = [J_b J_b^adm J_b^u, R J_a]: the base columns in closed form, the arm columns
        rotated from the arm base frame to the world.
        """
        if arm is None:
            arm = self.arm(q)
        T_world_arm = self.world_arm(base)
        T = T_world_arm @ arm.T_arm_ee
        R = T_world_arm[:3, :3]
        c, s = math.cos(base[2]), math.sin(base[2])
        dx, dy = T[0, 3] - base[0], T[1, 3] - base[1]
        J = np.empty((6, self.n_u))
        # columns [v, omega] of J_b J_b^adm (eq. 3, 7) times J_b^u (eq. 9)
        a, b = self.half_r, self.r_over_w
        J[:, :2] = 0.0
        J[0, 0], J[0, 1] = a * c + b * dy, a * c - b * dy
        J[1, 0], J[1, 1] = a * s - b * dx, a * s + b * dx
        J[5, 0], J[5, 1] = -b, b
        J[:3, 2:] = R @ arm.J_a[:3]
        J[3:, 2:] = R @ arm.J_a[3:]
        return T, J

    def world_arm(self, base: np.ndarray) -> np.ndarray:
        """T_world_arm (4x4): the arm's mounting flange in the world, for a base pose (3,)."""
        return base_transform(base) @ self.T_base_arm


def integrate_base(
    base: np.ndarray, d_m: float, v_mps: float, omega_rad_s: float, dt_s: float
) -> tuple[np.ndarray, float]:
    """Exact motion of the unicycle (eq. 7) over dt with v and omega held.

    Args:
        base: (3,) pose (x_b, y_b, theta_b) at the start.
        d_m: signed travelled distance at the start.

    Returns:
        ((3,) pose at the end, travelled distance at the end).
    """
    x, y, th = float(base[0]), float(base[1]), float(base[2])
    x, y, th = integrate_arc(x, y, th, v_mps, omega_rad_s, dt_s)
    return np.array([x, y, th]), d_m + v_mps * dt_s


def integrate_arc(
    x: float, y: float, th: float, v_mps: float, omega_rad_s: float, dt_s: float
) -> tuple[float, float, float]:
    """integrate_base on plain floats, for the plant's sub-steps: (x, y, theta) at the end."""
    dth = omega_rad_s * dt_s
    if abs(dth) > 1e-9:
        radius = v_mps / omega_rad_s
        return (
            x + radius * (math.sin(th + dth) - math.sin(th)),
            y - radius * (math.cos(th + dth) - math.cos(th)),
            th + dth,
        )
    # second-order expansion of the arc: exact to rounding for tiny turns
    mid = th + 0.5 * dth
    return x + v_mps * dt_s * math.cos(mid), y + v_mps * dt_s * math.sin(mid), th + dth
