"""core.contour.PathTracker's arithmetic: the Python loop's update and the compiled loop's."""

import numpy as np

from coordtool.kernels.path import DesiredPath

class Tracker:
    path: DesiredPath
    w_rot: float
    lag_tol_m: float
    k: int
    k_front: int
    def __init__(self, path: DesiredPath, w_rot: float, lag_tol_m: float) -> None: ...
    def update(self, p: np.ndarray, R: np.ndarray, t_s: float) -> tuple[float, float, float]: ...
