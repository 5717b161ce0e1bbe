"""The whole closed-loop step compiled: controller, contour tracker, trace row, plant."""

import numpy as np

from coordtool.kernels.arm import PinocchioArm
from coordtool.kernels.path import DesiredPath
from coordtool.kernels.plan import PlanTable
from coordtool.kernels.plant import ArmLag, BaseLag
from coordtool.kernels.tracking import Tracker

TRADITIONAL_LAW: int
PERCEPTIVE_LAW: int

class LoopKernel:
    k: int
    d_b: float
    progress: float
    done: bool
    def __init__(
        self,
        law: int,
        arm: PinocchioArm,
        T_base_arm: np.ndarray,
        half_r: float,
        r_over_w: float,
        t0: float,
        dt: float,
        gains: tuple[float, float, float],
        perceptive: tuple[float, float, float, float, bool, np.ndarray],
        guard: tuple[bool, float, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        scale: np.ndarray,
        base_lag: BaseLag,
        arm_lag: ArmLag,
        base: np.ndarray,
        wheel: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        d_b: float,
        noise: tuple[float, ...],
        path: DesiredPath,
        tracker: Tracker,
        table: PlanTable | None,
        m_base: np.ndarray,
        m_d_b: float,
        m_q: np.ndarray,
        rules: tuple[float, float, int, int],
    ) -> None: ...
    @property
    def draws_per_step(self) -> int: ...
    @property
    def last_positions(self) -> list[float]: ...
    @property
    def measurement(self) -> tuple[list[float], float, list[float]]: ...
    def run(
        self,
        twists: np.ndarray,
        blocked: np.ndarray,
        noise: np.ndarray,
        n_cmd: int,
        f: np.ndarray,
        u: np.ndarray,
        base: np.ndarray,
        q: np.ndarray,
        blocked_out: np.ndarray,
        progress: np.ndarray,
        row0: int,
    ) -> int: ...
