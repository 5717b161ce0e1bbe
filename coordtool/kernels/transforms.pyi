"""A controller's /tf records in one pass: its base's and arm links' poses, stamped (logs)."""

import numpy as np

class LinearPoses:
    joint: np.ndarray
    p0: np.ndarray
    u: np.ndarray
    v: np.ndarray
    Q0: np.ndarray
    Q1: np.ndarray
    pairs: int
    def __init__(
        self,
        joint: np.ndarray,
        p0: np.ndarray,
        u: np.ndarray,
        v: np.ndarray,
        Q0: np.ndarray,
        Q1: np.ndarray,
    ) -> None: ...
    def vectors(self, q: np.ndarray) -> np.ndarray: ...

class TfRecords:
    def __init__(
        self,
        template: np.ndarray,
        log_at: int,
        publish_at: int,
        sec_at: np.ndarray,
        nsec_at: np.ndarray,
        pose_at: np.ndarray,
        steps: np.ndarray,
        t_ns: np.ndarray,
        links: LinearPoses | None = None,
    ) -> None: ...
    def pack(
        self,
        a: int,
        b: int,
        base: np.ndarray,
        q: np.ndarray | None = None,
        poses: np.ndarray | None = None,
    ) -> np.ndarray: ...
