"""An operator's hand on a spaceball: the twist follows each segment's target with a lag."""

import numpy as np

def hand_twists(
    starts: np.ndarray,
    targets: np.ndarray,
    out: np.ndarray,
    smooth: float,
    dt: float,
    bands: np.ndarray,
    deadband: float,
) -> None: ...
