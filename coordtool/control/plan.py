"""Motion plans indexed by s (eq. 13-14) and the perceptive references s_b, s_a, s* (eq. 15)."""

from __future__ import annotations

import numpy as np

from coordtool.config import ControllerSettings
from coordtool.control.base import Measurement
from coordtool.control.polyline import GrowingArray, Polyline, Projection
from coordtool.control.reference import DesiredPath
from coordtool.control.traditional import task_space_command
from coordtool.kernels.control import interpolate_rotation
from coordtool.kinematics import MobileManipulator, integrate_base

__all__ = ["MotionPlan", "PlanPoint"]

_VEL = 14  # first velocity column of a plan node row
_S_ROUNDING_M = 1e-12  # far below any physical resolution of s


class PlanPoint:
    """The plan at one progress s: references and feed-forward of both subsystems.

    Attributes:
        k: node index; the point lies at fraction alpha of the segment from node k.
        r_b: (2,) base reference [d_b, theta_b]; rdot_b: (2,) its velocity [v, omega].
        p_a, R_a: end-effector reference in the arm base frame; twist_a: (6,) its velocity.
        u_a: (n,) planned joint velocities (the plan's own null-space motion).
        sdot: the plan's nominal rate of progress ds/dt on this segment [m/s].
    """

    __slots__ = ("R_a", "alpha", "k", "p_a", "r_b", "rdot_b", "sdot", "twist_a", "u_a")

    def __init__(
        self,
        k: int,
        alpha: float,
        r_b: np.ndarray,
        rdot_b: np.ndarray,
        p_a: np.ndarray,
        R_a: np.ndarray,
        twist_a: np.ndarray,
        u_a: np.ndarray,
        sdot: float,
    ) -> None:
        self.k, self.alpha, self.sdot = k, alpha, sdot
        self.r_b, self.rdot_b = r_b, rdot_b
        self.p_a, self.R_a, self.twist_a, self.u_a = p_a, R_a, twist_a, u_a


class MotionPlan:
    """r_b^d(s), r_a^d(s) and their velocities, made as the operator's commands arrive.

    The nominal task-space controller (eq. 11-12) runs on the ideal model of the robot
    (no lag, slip or obstacles; exact integration). A step is taken only when the desired
    path advances (ds > 0), so a hold has zero length in s: the hold point's outgoing
    velocity is the one with which motion resumes, and the last point is at rest.

    Per node i: s_i, base r_b = [d_b, theta_b] and rdot_b = J_b^u u_b, arm pose in the arm
    base frame and its twist J_a u_a, and u_a (eq. 14).
    """

    def __init__(
        self,
        robot: MobileManipulator,
        settings: ControllerSettings,
        initial: Measurement,
        t0_s: float,
    ) -> None:
        self.robot = robot
        self.settings = settings
        self.desired = DesiredPath(
            robot.fk(initial.base, initial.q),
            t0_s,
            settings.rho_m,
            settings.window_back,
            settings.window_ahead,
        )
        self._base = initial.base.astype(float).copy()
        self._d = float(initial.d_b)
        self._q = initial.q.astype(float).copy()
        self._arm = robot.arm(self._q)
        n = robot.n_joints
        self._sqrt_wb = np.sqrt(np.asarray(settings.w_base, dtype=float))
        self._w_pos, self._w_rot = settings.w_arm_pos, settings.w_arm_rot
        self.base_line = Polyline(2, settings.window_back, settings.window_ahead)
        self.arm_line = Polyline(12, settings.window_back, settings.window_ahead)
        # one row per node: r_b (2) | p_a (3) | R_a (9) || rdot_b (2) | twist_a (6) | u_a (n) | sdot
        self._nodes = GrowingArray(_VEL + 9 + n)
        self._row = np.zeros(_VEL + 9 + n)
        self._append_node()

    # --- building (eq. 13-14) -----------------------------------------------------------
    def base_embedding(self, d_b: float, theta_b: float) -> np.ndarray:
        """(2,) r_b = [d_b, theta_b] weighted by sqrt(W_b)."""
        return self._sqrt_wb * np.array([d_b, theta_b])

    def _append_node(self) -> None:
        s = self.desired.s
        T_a = self._arm.T_arm_ee
        row = self._row  # velocities stay zero: the newest point is at rest
        row[0], row[1] = self._d, self._base[2]
        row[2:5] = T_a[:3, 3]
        row[5:_VEL] = T_a[:3, :3].reshape(9)
        self._nodes.append(row)
        self.base_line.append(s, self.base_embedding(self._d, self._base[2]))
        self.arm_line.append_pose(
            s, row[2:5], row[5:_VEL].reshape(3, 3), self._w_pos, self._w_rot
        )

    def extend(self, twist: np.ndarray, dt_s: float) -> None:
        """Take the operator's newest command (6,), held for dt_s, into the plan."""
        p_d, R_d, s_before = self.desired.p, self.desired.R, self.desired.s
        if not self.desired.advance(twist, dt_s):
            return  # a hold: no length in s, nothing to plan
        robot = self.robot
        u, _ = task_space_command(
            robot, self.settings, self._base, self._q, self._arm, p_d, R_d, twist
        )
        rdot_b = robot.J_bu @ u[:2]
        last = self._nodes.last
        last[_VEL : _VEL + 2] = rdot_b
        last[_VEL + 2 : _VEL + 8] = self._arm.J_a @ u[2:]
        last[_VEL + 8 : -1] = u[2:]
        last[-1] = (self.desired.s - s_before) / dt_s
        self._base, self._d = integrate_base(self._base, self._d, rdot_b[0], rdot_b[1], dt_s)
        self._q = self._q + u[2:] * dt_s
        self._arm = robot.arm(self._q)
        self._append_node()

    def __len__(self) -> int:
        return len(self.base_line)

    # --- perceptive references (eq. 15) ----------------------------------------------
    def project_base(self, meas: Measurement, k_prev: int) -> Projection:
        """s_b = argmin_s (r_b^d(s) - r_b)^T W_b (r_b^d(s) - r_b), windowed."""
        return self.base_line.project(self.base_embedding(meas.d_b, meas.base[2]), k_prev)

    def project_arm(self, T_arm_ee: np.ndarray, k_prev: int) -> Projection:
        """s_a = argmin_s (r_a^d(s) - r_a)^T W_a (r_a^d(s) - r_a), windowed."""
        return self.arm_line.project_pose(
            T_arm_ee[:3, 3], T_arm_ee[:3, :3], self._w_pos, self._w_rot, k_prev
        )

    def release_before(self, k: int) -> None:
        """Nodes before k will not be asked for again (their memory may be reused)."""
        self._nodes.release_before(k)
        self.base_line.release_before(k)
        self.arm_line.release_before(k)
        self.desired.release_before(k)

    def at(self, s: float) -> PlanPoint:
        """The plan at progress s: interpolated references, the segment's feed-forward."""
        k, alpha = self.base_line.locate(s)
        # a point within rounding of the segment's end is at the next node, whose
        # feed-forward (zero at the plan's end) applies, not the segment's
        if alpha >= 1.0 or self.base_line.s_at(k + 1) - s <= _S_ROUNDING_M:
            k, alpha = k + 1, 0.0
        nodes = self._nodes
        node = nodes.row(k)
        if alpha > 0.0:
            nxt = nodes.row(k + 1)
            pos = node[:5] + alpha * (nxt[:5] - node[:5])  # r_b and p_a
            Ra = np.empty((3, 3))
            interpolate_rotation(Ra, node[5:_VEL], nxt[5:_VEL], alpha)
        else:
            pos, Ra = node[:5].copy(), node[5:_VEL].reshape(3, 3).copy()
        return PlanPoint(
            k,
            alpha,
            pos[:2],
            node[_VEL : _VEL + 2],
            pos[2:5],
            Ra,
            node[_VEL + 2 : _VEL + 8],
            node[_VEL + 8 : -1],
            float(node[-1]),
        )
