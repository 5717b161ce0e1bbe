"""The steps whose /tf is published, followed from step to step: logs.tf_packer's chain."""

import numpy as np

def follow(nxt: np.ndarray, first: int) -> np.ndarray: ...
