"""The operator's desired end-effector path: twists integrated in time, indexed by progress s."""

from __future__ import annotations

import math

import numpy as np

from coordtool.control.polyline import GrowingArray, Polyline
from coordtool.kernels.control import interpolate_rotation, rotate_world

__all__ = ["DesiredPath", "arc_length_rate", "pose_embedding"]


def arc_length_rate(twist: np.ndarray, rho_m: float) -> float:
    """Generalised arc-length rate ds/dt = sqrt(|v|^2 + (rho |omega|)^2) [m/s].

    rho = 0 is the paper's exact definition (distance travelled by the end-effector).
    """
    vx, vy, vz, wx, wy, wz = twist.tolist()
    return math.sqrt(vx * vx + vy * vy + vz * vz + rho_m * rho_m * (wx * wx + wy * wy + wz * wz))


def pose_embedding(p: np.ndarray, R: np.ndarray, w_pos: float, w_rot: float) -> np.ndarray:
    """A pose as a Euclidean vector: squared distances are w_pos |dp|^2 + w_rot theta^2.

    The rotation enters through its matrix: |R1 - R2|_F^2 = 4 (1 - cos theta) ~ 2 theta^2,
    so sqrt(w_rot / 2) vec(R) weighs a small rotation theta by w_rot theta^2.
    """
    out = np.empty(12)
    out[:3] = np.sqrt(w_pos) * p
    out[3:] = np.sqrt(0.5 * w_rot) * R.reshape(9)
    return out


class DesiredPath:
    """r_d: the desired end-effector pose, integrated from world-aligned twists.

    Over a step dt with twist [v; omega] held: p += v dt, R = exp(omega dt) R (world-frame
    angular velocity). Progress s grows by the generalised arc length. A node is kept only
    when s grows, so an operator's hold collapses to one point of the path.

    Attributes (per node): s, p (3), R (3x3), t_arrive_s, t_depart_s (last time the
    desired pose was at that node: during a hold it is the time the hold ends).
    """

    def __init__(
        self,
        T_world_ee: np.ndarray,
        t0_s: float,
        rho_m: float,
        window_back: int = 50,
        window_ahead: int = 400,
    ) -> None:
        self.rho_m = rho_m
        self.p = T_world_ee[:3, 3].copy()
        self.R = T_world_ee[:3, :3].copy()
        self.s = 0.0
        self.t_s = t0_s
        self._nodes = GrowingArray(14)  # p (3) | R (9) | t_arrive, t_depart
        self._row = np.empty(14)
        self._w_rot = rho_m * rho_m
        self.polyline = Polyline(12, window_back, window_ahead)
        self._append_node()

    def _append_node(self) -> None:
        row = self._row
        row[:3] = self.p
        row[3:12] = self.R.reshape(9)
        row[12] = row[13] = self.t_s
        self._nodes.append(row)
        self.polyline.append_pose(self.s, self.p, self.R, 1.0, self._w_rot)

    def advance(self, twist: np.ndarray, dt: float) -> bool:
        """Integrate one step of the held twist (6,); True when a new node was added."""
        ds = arc_length_rate(twist, self.rho_m) * dt
        self.t_s += dt
        if ds <= 0.0:
            self._nodes.last[13] = self.t_s
            return False
        self.p = self.p + twist[:3] * dt
        self.R = self.R.copy()  # callers may hold the previous R
        rotate_world(self.R, twist[3:], dt)
        self.s += ds
        self._append_node()
        return True

    def release_before(self, k: int) -> None:
        """Nodes before k will not be asked for again (their memory may be reused)."""
        self._nodes.release_before(k)
        self.polyline.release_before(k)

    def __len__(self) -> int:
        return len(self.polyline)

    @property
    def node_s(self) -> np.ndarray:
        """(n,) progress of the nodes [m]."""
        return self.polyline.s

    @property
    def length(self) -> float:
        """Total progress s of the path so far [m]."""
        return self.s

    def pose_at(self, k: int, alpha: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (p (3,), R (3, 3)) at fraction alpha of segment k."""
        nodes = self._nodes
        node = nodes.row(k)
        if alpha <= 0.0 or k + 1 >= len(nodes):
            return node[:3].copy(), node[3:12].reshape(3, 3).copy()
        nxt = nodes.row(k + 1)
        R = np.empty((3, 3))
        interpolate_rotation(R, node[3:12], nxt[3:12], alpha)
        return node[:3] + alpha * (nxt[:3] - node[:3]), R

    def position_at(self, k: int, alpha: float) -> np.ndarray:
        """Desired position (3,) at fraction alpha of segment k (pose_at without the rotation)."""
        nodes = self._nodes
        node = nodes.row(k)
        if alpha <= 0.0 or k + 1 >= len(nodes):
            return node[:3].copy()
        return node[:3] + alpha * (nodes.row(k + 1)[:3] - node[:3])

    def depart_time(self, k: int, alpha: float) -> float:
        """Last time [s] the desired pose was at fraction alpha of segment k."""
        nodes = self._nodes
        t_depart = float(nodes.row(k)[13])
        if alpha <= 0.0 or k + 1 >= len(nodes):
            return t_depart
        return t_depart + alpha * (float(nodes.row(k + 1)[12]) - t_depart)
