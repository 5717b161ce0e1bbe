"""The plant's per-step integration: base sub-steps along exact arcs, the arm's lag."""

import numpy as np

class BaseLag:
    def __init__(
        self,
        base: np.ndarray,
        wheel: np.ndarray,
        wheel_limit: float,
        half_r: float,
        turn: float,
        mean_b: float,
        decay_b: float,
        h: float,
        n_sub: int,
        dt: float,
        ideal: bool,
    ) -> None: ...
    def step(self, u_cmd: np.ndarray, v_scale: float, w_scale: float, d_b: float) -> float: ...

def normal_draws(slip: bool, noisy: bool, n_joints: int) -> int: ...
def arc_step(base: np.ndarray, v: float, omega: float, dt: float) -> None: ...

class ArmLag:
    def __init__(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qd_max: np.ndarray,
        q_min: np.ndarray,
        q_max: np.ndarray,
        dt: float,
        gain: float,
        decay: float,
        ideal: bool,
    ) -> None: ...
    def step(self, u_cmd: np.ndarray, offset: int) -> None: ...
