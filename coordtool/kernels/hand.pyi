"""An operator's hand on a spaceball: the twist follows each segment's target with a lag."""

import numpy as np

class Hand:
    i: int
    samples: int
    def __init__(
        self,
        starts: np.ndarray,
        targets: np.ndarray,
        samples: int,
        smooth: float,
        dt: float,
        bands: np.ndarray,
        deadband: float,
    ) -> None: ...
    def copy(self) -> Hand: ...
    def run(self, out: np.ndarray) -> None: ...
