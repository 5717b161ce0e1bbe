"""An MCAP chunk's payload merged from its parts' step records, and its message indexes (logs)."""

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
def message_indexes(
    ids: np.ndarray, log_times: np.ndarray, offsets: np.ndarray, order: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...
