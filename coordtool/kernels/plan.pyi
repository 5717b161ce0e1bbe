"""The plan's node table indexed by s (eq. 13-14) and its projections (eq. 15)."""

import numpy as np

from coordtool.kernels.polyline import Polyline, Projection

class PlanPoint:
    k: int
    alpha: float
    sdot: float
    r_b: np.ndarray
    rdot_b: np.ndarray
    p_a: np.ndarray
    R_a: np.ndarray
    twist_a: np.ndarray
    u_a: np.ndarray
    q_a: np.ndarray

class PlanTable:
    n_joints: int
    base_line: Polyline
    arm_line: Polyline
    def __init__(
        self,
        n_joints: int,
        w_d: float,
        w_theta: float,
        w_pos: float,
        w_rot: float,
        window_back: int,
        window_ahead: int,
        J_bu: np.ndarray,
        wheel_limit: float,
        qd_max: np.ndarray,
        q_min: np.ndarray,
        q_max: np.ndarray,
    ) -> None: ...
    def __len__(self) -> int: ...
    def append_node(
        self, s: float, d_b: float, theta_b: float, T_arm_ee: np.ndarray, q: np.ndarray
    ) -> None: ...
    def set_last_motion(
        self, u: np.ndarray, J_a: np.ndarray, q: np.ndarray, dt: float, sdot: float
    ) -> tuple[float, float]: ...
    def project_base(self, d_b: float, theta_b: float, k_prev: int) -> Projection: ...
    def project_arm(self, T_arm_ee: np.ndarray, k_prev: int) -> Projection: ...
    def release_before(self, k: int) -> None: ...
    def at(self, s: float) -> PlanPoint: ...
