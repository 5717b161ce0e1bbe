"""A chunk's payload laid out from its parts' step records: the MCAP writer's merge (logs)."""

import numpy as np

def merge_parts(
    order: np.ndarray,
    blobs: list[np.ndarray],
    step_bytes: list[np.ndarray],
    t_ns: list[np.ndarray],
    channel_ids: list[np.ndarray],
    present: list[np.ndarray],
    offsets: list[np.ndarray],
    payload: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...
