"""A window of one controller's steps laid out as its message records: logs.run_packer's fields."""

import numpy as np

def pack_steps(
    t_ns: np.ndarray,
    first: int,
    q: np.ndarray,
    u: np.ndarray,
    base: np.ndarray,
    pose: np.ndarray,
    pose_ref: np.ndarray,
    state: np.ndarray,
    at: np.ndarray,
    out: np.ndarray,
    ok: np.ndarray,
) -> int: ...
