"""A controller's transforms: the fixed ones once (/tf_static), the moving ones at a rate (/tf)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from coordtool.kernels.published import follow
from coordtool.kernels.transforms import TfRecords
from coordtool.logs.link_poses import LinkPoses, rigid_pairs
from coordtool.logs.quaternions import quaternions_from_matrices
from coordtool.logs.run_layouts import tf_layout
from coordtool.logs.run_packer import NS, WORLD_FRAME, RunWindows, log_times
from coordtool.logs.step_records import StepLayout, StepRecords, step_layout

if TYPE_CHECKING:
    from coordtool.core.kinematics import MobileManipulator

__all__ = ["BLOCK_STEPS", "TfPacker", "published_steps", "static_message"]

# Against the step clock's float rounding: log times are t_s rounded to whole ns, so a
# step one period on can read a nanosecond short (t_s's own error is ~1e-13 s at an hour).
_TOLERANCE_NS = 10


BLOCK_STEPS = 16_384
"""Steps decided at a time: published_steps' memory is a block's, not the run's."""


def published_steps(
    t_s: np.ndarray, rate_hz: float, t0_ns: int = 0, block: int = BLOCK_STEPS
) -> tuple[np.ndarray, np.ndarray]:
    """(P,) indices of the steps whose /tf is published at most at rate_hz, and (P,) their
    log times t0_ns + t_s rounded to ns.

    The first step, then every step at least 1 / rate_hz after the last published one
    (less _TOLERANCE_NS), and the last step unless its time is the last published one's
    (tf2 drops a repeated stamp): a rate at or above the steps' gives every step (repeated
    times too, when the period is within the tolerance). Decided block
    steps at a time, the last published time carried from one block to the next.

    Args:
        t_s: (K,) non-decreasing step times [s].
        rate_hz: the most messages a second, > 0 and finite.
    """
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"tf rate {rate_hz} Hz: expected a positive finite number")
    # t_ns are whole: >= ceil is >= period - tolerance; at most 2^62, so t + need fits (a
    # period past that, or past a float's range for a tiny rate, is never reached)
    period_ns = NS / rate_hz
    need = 2**62 if period_ns >= 2**62 else math.ceil(period_ns - _TOLERANCE_NS)
    k = t_s.size
    steps, times = [np.empty(0, np.int64)], [np.empty(0, np.int64)]
    last: int | None = None  # the log time of the last step published
    for lo in range(0, k, block):
        t = log_times(t_s[lo : lo + block], t0_ns)
        kept = _kept(t, need, last)
        if kept.size:
            steps.append(kept + lo)
            times.append(t[kept])
            last = int(times[-1][-1])
    t_last = log_times(t_s[k - 1 :], t0_ns)
    if last is not None and int(t_last[0]) > last:  # and the last step, at a time of its own
        steps.append(np.array([k - 1]))
        times.append(t_last)
    return np.concatenate(steps), np.concatenate(times)


def _kept(t_ns: np.ndarray, need: int, last: int | None) -> np.ndarray:
    """Indices of a block's steps published, the last before it at last [ns] (None: none)."""
    if need <= 0:
        return np.arange(t_ns.size)
    i = 0 if last is None else int(np.searchsorted(t_ns, last + need, side="left"))
    if i >= t_ns.size:
        return np.empty(0, np.int64)
    nxt = np.searchsorted(t_ns, t_ns + need, side="left")  # first step need on
    return follow(nxt, i)  # i + 1 on where nxt is not ahead: progress where times decrease


class TfPacker:
    """One controller's /tf at its published steps, window by window (a writer's source).

    Each message holds the transforms that move, frames prefixed ``<controller>/``:
    world -> base_link (the measured base pose, as odom's) and every arm link pair across
    a moving joint; those that never change (base_link -> arm root, pairs within one
    rigid body) are ``static``, for /tf_static.

    Attributes:
        static: the fixed transforms: (S,) (parent, child) frames and (S, 7) their x y z
            [m] and quaternion x y z w.
        steps: the number of /tf messages (published_steps of the run's step times).
    """

    def __init__(
        self,
        robot: MobileManipulator,
        run: RunWindows,
        channel: int,
        t0_ns: int,
        rate_hz: float,
    ) -> None:
        self.run = run
        p = f"{run.controller}/"
        links = robot.arm_link_poses(robot.home)
        root = links[0][1] if links and links[0][0] == "arm_root" else "arm_base_link"
        pairs = [(a, b) for a, b, _ in links if a != "arm_root"]
        fixed = rigid_pairs(robot.model, pairs)
        moving = [pair for pair, f in zip(pairs, fixed, strict=True) if not f]
        rigid = [pair for pair, f in zip(pairs, fixed, strict=True) if f]
        self._link_poses = LinkPoses(robot.model, moving, robot.joints.configuration)
        T_ba = robot.T_base_arm
        root_T = np.concatenate([T_ba[:3, 3], quaternions_from_matrices(T_ba[None, :3, :3])[0]])
        fixed_T = np.empty((0, 7))
        if rigid:  # any posture: they do not move
            poses = LinkPoses(robot.model, rigid, robot.joints.configuration)
            fixed_T = poses.vectors(robot.home[None])[0]
        self.static = (
            ((p + "base_link", p + root), *((p + a, p + b) for a, b in rigid)),
            np.vstack([root_T, fixed_T]),
        )
        frames = [(WORLD_FRAME, p + "base_link"), *((p + a, p + b) for a, b in moving)]
        # an arm of other joints: its links' poses are numpy's, given to the kernel
        self._given = bool(moving) and self._link_poses.linear is None
        self.layout = step_layout([(channel, tf_layout(frames))])
        self._steps, self._t = published_steps(run.t_s, rate_hz, t0_ns)
        self.steps = int(self._steps.size)
        self._records = _records(self.layout, len(frames), self._steps, self._t, self._link_poses)
        # a message a step, always present: StepRecords' other columns are constants
        self._columns = _columns(0, self.layout)

    def t_ns(self, a: int, b: int) -> np.ndarray:
        """(b - a,) log times of published messages a..b [ns]."""
        return self._t[a:b]

    def pack(self, a: int, b: int) -> StepRecords:
        """The records of published messages a..b (a < b), valid until the next pack."""
        lo = int(self._steps[a])
        w = self.run.window(lo, int(self._steps[b - 1]) + 1)
        if self._given:
            links = self._link_poses.vectors(w.q[self._steps[a:b] - lo])
            out = self._records.pack(a, b, w.base, poses=links)
        else:
            out = self._records.pack(a, b, w.base, w.q)
        k = b - a
        if self._columns[0].size < k:
            self._columns = _columns(k, self.layout)
        step_bytes, present, offsets = (c[:k] for c in self._columns)
        return StepRecords(
            out.reshape(-1), step_bytes, self._t[a:b], self.layout.channel_ids, present, offsets
        )


def _columns(k: int, layout: StepLayout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """StepRecords' step_bytes (k,), present (k, 1) and offsets (k, 1) of k /tf messages."""
    return np.full(k, layout.sizes[0]), np.ones((k, 1), bool), np.zeros((k, 1), np.int64)


def _records(
    layout: StepLayout, transforms: int, steps: np.ndarray, t_ns: np.ndarray, links: LinkPoses
) -> TfRecords:
    """The compiled packer of /tf messages of transforms (the base's first) in layout, at
    steps (P,) and times t_ns (P,) [ns]; links: the moving pairs."""
    log_at, publish_at = layout.offsets(["0.log", "0.publish"]).tolist()

    def offsets(name: str) -> np.ndarray:
        return layout.offsets([name.format(i) for i in range(transforms)])

    return TfRecords(
        layout.template, log_at, publish_at,
        offsets("0.s{}_sec"), offsets("0.s{}_nsec"), offsets("0.T{}"), steps, t_ns,
        links.linear,
    )  # fmt: skip


def static_message(packers: list[TfPacker], t_ns: int) -> np.ndarray:
    """(size,) uint8 the /tf_static TFMessage of every packer's fixed transforms, stamped t_ns."""
    frames = [pair for p in packers for pair in p.static[0]]
    layout = tf_layout(frames)
    if not frames:  # no controller: a TFMessage of no transforms
        return layout.template.copy()
    poses = np.vstack([p.static[1] for p in packers])
    columns: dict[str, np.ndarray] = {}
    for i, pose in enumerate(poses):
        columns[f"s{i}_sec"], columns[f"s{i}_nsec"] = np.array([t_ns // NS]), np.array([t_ns % NS])
        columns[f"T{i}"] = pose[None]
    return layout.pack(columns)[0]
