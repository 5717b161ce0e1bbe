"""The operator's desired end-effector path: twists integrated in time, indexed by progress s."""

import numpy as np

from coordtool.kernels.polyline import Polyline

class DesiredPath:
    rho_m: float
    s: float
    t_s: float
    polyline: Polyline
    def __init__(
        self,
        T_world_ee: np.ndarray,
        t0_s: float,
        rho_m: float,
        window_back: int = ...,
        window_ahead: int = ...,
    ) -> None: ...
    def advance(self, twist: np.ndarray, dt: float) -> bool: ...
    def advance_rows(
        self,
        twists: np.ndarray,
        dt: float,
        p: np.ndarray,
        R: np.ndarray,
        first_step: int,
        release_every: int,
        keep: int,
    ) -> None: ...
    def release_before(self, k: int) -> None: ...
    def __len__(self) -> int: ...
    @property
    def p(self) -> np.ndarray: ...
    @property
    def R(self) -> np.ndarray: ...
    @property
    def length(self) -> float: ...
    def pose_at(self, k: int, alpha: float) -> tuple[np.ndarray, np.ndarray]: ...
    def distance_to(self, k: int, alpha: float, p: np.ndarray) -> float: ...
    def depart_time(self, k: int, alpha: float) -> float: ...
