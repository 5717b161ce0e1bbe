"""Task-space control laws (eq. 11-12, 16), manipulability gradient and pose errors."""

import numpy as np

from coordtool.kernels.path import DesiredPath
from coordtool.kernels.plan import PlanTable

MAX_JOINTS: int
TRACE_ROW: int

def world_ee(
    T_out: np.ndarray, base: np.ndarray, T_base_arm: np.ndarray, T_arm_ee: np.ndarray
) -> None: ...
def resolve_task(
    u: np.ndarray, J: np.ndarray, xdot: np.ndarray, u0: np.ndarray, damping: float
) -> None: ...
def task_space_command(
    u: np.ndarray,
    T_out: np.ndarray,
    J_a: np.ndarray,
    T_arm_ee: np.ndarray,
    base: np.ndarray,
    T_base_arm: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    twist: np.ndarray,
    k_r: float,
    k_null: float,
    damping: float,
    half_r: float,
    r_over_w: float,
    u0_arm: np.ndarray,
    scale: np.ndarray,
) -> None: ...
def manipulability_gradient_of(J_a: np.ndarray, grad: np.ndarray) -> float: ...
def perceptive_command(
    u: np.ndarray,
    T_world_ee: np.ndarray,
    p_ref: np.ndarray,
    R_ref: np.ndarray,
    plan: PlanTable,
    desired: DesiredPath,
    s_b: float,
    s_a: float,
    s_star_prev: float,
    dt: float,
    J_a: np.ndarray,
    T_a: np.ndarray,
    q: np.ndarray,
    base: np.ndarray,
    d_b: float,
    T_base_arm: np.ndarray,
    J_bu_inv: np.ndarray,
    k_b: float,
    k_a: float,
    k_posture: float,
    damping: float,
    lead_tol_m: float,
    world_reference: bool,
    u0_arm: np.ndarray,
    scale_arm: np.ndarray,
) -> float: ...
def record_row(
    row: np.ndarray,
    t_s: float,
    T: np.ndarray,
    p_ref: np.ndarray,
    R_ref: np.ndarray,
    e_contour: float,
    lag: float,
    s_d: float,
    s_star: float,
    s_a: float,
    s_b: float,
) -> None: ...
