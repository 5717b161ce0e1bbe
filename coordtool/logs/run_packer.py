"""One controller's steps as MCAP message records (CDR packed in numpy), window by window."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from coordtool.errors import BadResultError
from coordtool.logs.quaternions import quaternions_from_rpy
from coordtool.logs.run_layouts import (
    joint_state_layout,
    odometry_layout,
    pose_stamped_layout,
)
from coordtool.logs.run_topics import CONTROLLER_TOPICS, controller_topic
from coordtool.logs.step_records import StepRecords, step_layout, steps_records
from coordtool.logs.unwrap import unwrap_continued

if TYPE_CHECKING:
    from coordtool.core.kinematics import MobileManipulator

__all__ = [
    "NS",
    "WORLD_FRAME",
    "RunPacker",
    "RunRows",
    "RunSteps",
    "RunWindows",
    "log_times",
    "planar_poses",
]

WORLD_FRAME = "world"
NS = 1_000_000_000


def planar_poses(base: np.ndarray) -> np.ndarray:
    """(K, 7) x y z [m] and quaternion x y z w of planar base poses (K, 3) x y [m], theta [rad].

    z and the quaternion's x, y are 0: a turn about z by theta, w = cos(theta / 2) (not
    sign-normalised).
    """
    out = np.zeros((base.shape[0], 7))
    out[:, :2] = base[:, :2]
    half = base[:, 2] / 2
    out[:, 5], out[:, 6] = np.sin(half), np.cos(half)
    return out


def log_times(t_s: np.ndarray, t0_ns: int) -> np.ndarray:
    """(K,) int64 log times [ns] of times t_s (K,) [s]: t0_ns + t_s rounded to whole ns.

    Every source of a log stamps its messages so, so that one step's messages share a time.
    """
    return t0_ns + np.round(t_s * NS).astype(np.int64)


class RunSteps(Protocol):
    """What a run log needs of one controller's run (a ControllerTrace has it).

    Attributes:
        controller: its name, the topic namespace and frame prefix.
        t_s: (K,) non-decreasing step times [s].
        pose, pose_ref: (K, 6) measured and reference end-effector pose x y z [m],
            roll pitch yaw [rad]; NaN where undefined.
        u: (K, 2 + n) commands u_l, u_r, u_1..u_n [rad/s].
        base: (K, 3) measured base x [m], y [m], theta [rad].
        q: (K, n) measured arm joints [rad].
    """

    @property
    def controller(self) -> str: ...
    @property
    def t_s(self) -> np.ndarray: ...
    @property
    def pose(self) -> np.ndarray: ...
    @property
    def pose_ref(self) -> np.ndarray: ...
    @property
    def u(self) -> np.ndarray: ...
    @property
    def base(self) -> np.ndarray: ...
    @property
    def q(self) -> np.ndarray: ...


@runtime_checkable
class RunWindows(Protocol):
    """A run read a window of steps at a time (e.g. from a file), not held whole.

    Attributes:
        controller: as RunSteps'.
        t_s: (K,) every step's time [s] (the only array of the whole run).
    """

    @property
    def controller(self) -> str: ...
    @property
    def t_s(self) -> np.ndarray: ...
    def window(self, lo: int, hi: int) -> RunSteps:
        """Steps lo..hi (0 <= lo < hi <= K) as a RunSteps of hi - lo steps."""
        ...


@dataclass(frozen=True, slots=True)
class RunRows:
    """Some steps of a run, as a RunSteps: views of a run held whole, or rows read back."""

    controller: str
    t_s: np.ndarray
    pose: np.ndarray
    pose_ref: np.ndarray
    u: np.ndarray
    base: np.ndarray
    q: np.ndarray


def _rows(r: RunSteps, rows: slice) -> RunRows:
    """Views of rows of r."""
    return RunRows(
        r.controller, r.t_s[rows], r.pose[rows], r.pose_ref[rows], r.u[rows], r.base[rows],
        r.q[rows],
    )  # fmt: skip


class _Whole:
    """A RunSteps held whole, read window by window as a RunWindows."""

    def __init__(self, run: RunSteps) -> None:
        self.run = run
        self.controller, self.t_s = run.controller, run.t_s

    def window(self, lo: int, hi: int) -> RunSteps:
        return _rows(self.run, slice(lo, hi))


class _Recent:
    """A RunWindows that keeps the last window it read, and gives steps within it as views.

    The run's /tf source (logs.tf_packer) reads its steps of a chunk after the run's own
    window of the same chunk, which holds them: they are read (from a file) once.
    """

    def __init__(self, run: RunWindows) -> None:
        self._run = run
        self.controller, self.t_s = run.controller, run.t_s
        self._span = (0, 0)
        self._last: RunSteps | None = None

    def window(self, lo: int, hi: int) -> RunSteps:
        a, b = self._span
        if self._last is None or not a <= lo < hi <= b:
            self._last, self._span = self._run.window(lo, hi), (lo, hi)
            a = lo
        return _rows(self._last, slice(lo - a, hi - a))


class RunPacker:
    """Packs one controller's messages window by window, windows in order.

    Messages per step, in order: ``joint_states`` (arm then wheel joints; wheel angles
    integrated from u_l, u_r; velocities are the commands), ``odom`` (twist from the
    measured base motion by backward differences), ``ee_pose`` and ``ee_pose_desired``
    (left out where NaN); its transforms are logs.tf_packer's.
    """

    def __init__(
        self,
        robot: MobileManipulator,
        run: RunSteps | RunWindows,
        channels: dict[str, int],
        t0_ns: int,
    ) -> None:
        self.robot, self.t0_ns = robot, t0_ns
        self.run: RunWindows = _Recent(run if isinstance(run, RunWindows) else _Whole(run))
        p = f"{run.controller}/"
        names = [*robot.joint_names, *robot.wheel_joint_names]
        self.channels = [
            channels[controller_topic(run.controller, leaf)] for leaf, _ in CONTROLLER_TOPICS
        ]
        pose = pose_stamped_layout(WORLD_FRAME)
        layouts = [
            joint_state_layout(names),
            odometry_layout(WORLD_FRAME, p + "base_link"),
            pose,
            pose,
        ]
        self.layout = step_layout(list(zip(self.channels, layouts, strict=True)))
        self.steps = int(run.t_s.size)
        self._next = 0  # first step of the next window
        self._wheels = np.zeros(2)  # wheel angles at step _next - 1
        self._unwrap = 0.0  # np.unwrap's correction of theta at step _next - 1
        # Every window is laid out here: a new array of each (~0.7 MB) would be new pages
        # of memory to fault in, window after window.
        self._buffer = np.empty(0, dtype=self.layout.dtype)

    def t_ns(self, a: int, b: int) -> np.ndarray:
        """(b - a,) log times of steps a..b [ns]."""
        return log_times(self.run.t_s[a:b], self.t0_ns)

    def pack(self, a: int, b: int) -> StepRecords:
        """The records of steps a..b (a < b); a must be where the previous window ended.

        The records are valid until the next pack, which lays its own out in their place.

        Raises:
            BadResultError: the step times decrease.
        """
        if a != self._next or not a < b <= self.steps:
            raise ValueError(f"window {a}..{b} after {self._next} of {self.steps} steps")
        n = self.robot.n_joints
        lo = max(a - 1, 0)  # one step back, for the differences
        hi = max(b, min(2, self.steps))  # one step on for the first: its speed is the second's
        t = self.t_ns(lo, hi)
        if np.any(np.diff(t) < 0):
            raise BadResultError(f"{self.run.controller}: step times decrease near step {a}")
        w = self.run.window(lo, hi)  # steps lo..hi; steps a..b are win
        win = slice(a - lo, b - lo)
        t_win = t[win]
        if self._buffer.size < b - a:
            self._buffer = np.empty(b - a, dtype=self.layout.dtype)
        # fields "{message}.{slot}", zero but the times
        out = self.layout.empty(b - a, t_win, self._buffer)
        sec, nsec = t_win // NS, t_win % NS
        for i in range(4):
            out[f"{i}.stamp_sec"], out[f"{i}.stamp_nsec"] = sec, nsec
        position, velocity = out["0.position"], out["0.velocity"]
        position[:, :n], position[:, n:] = w.q[win], self._wheel_angles(a, b, t, w.u)
        velocity[:, :n], velocity[:, n:] = w.u[win, 2 : 2 + n], w.u[win, :2]
        base = w.base[win]
        out["1.pose"] = planar_poses(base)
        twist = out["1.twist"]
        body = self._body_twist(a, b, w.base, t)
        twist[:, 0], twist[:, 5] = body[:, 0], body[:, 1]  # forward speed, yaw rate; others 0
        rows = np.concatenate([w.pose[win], w.pose_ref[win]])  # both at once: half the calls
        clean = np.nan_to_num(rows)
        quat = quaternions_from_rpy(clean[:, 3:])
        ok = np.all(np.isfinite(rows), axis=1)  # a reference may be undefined before it starts
        present: list[np.ndarray | None] = [None, None]
        for i, at in ((2, slice(0, b - a)), (3, slice(b - a, None))):
            pose = out[f"{i}.pose"]
            pose[:, :3], pose[:, 3:] = clean[at, :3], quat[at]
            present.append(None if ok[at].all() else ok[at])
        self._next = b
        lay = self.layout
        return steps_records(t_win, lay.channel_ids, lay.bytes_of(out), lay.sizes, present)

    def _wheel_angles(self, a: int, b: int, t: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(b - a, 2) wheel angles [rad]: the commanded speeds integrated, each held over its step.

        Args:
            t: log times [ns] from step max(a - 1, 0) on.
            u: the commands (2 + n) of the same steps.
        """
        lo = max(a - 1, 0)
        dt = np.diff(t[: b - lo]) / NS
        inc = u[: b - 1 - lo, :2] * dt[:, None]
        if a == 0:
            wheels = np.vstack([np.zeros(2), np.cumsum(inc, axis=0)])
        else:
            wheels = np.cumsum(np.vstack([self._wheels, inc]), axis=0)[1:]
        self._wheels = wheels[-1]
        return wheels

    def _body_twist(self, a: int, b: int, base: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(b - a, 2) measured forward speed [m/s] and yaw rate [rad/s], backward differences.

        The first step copies the second's; a run of one step has zeros.

        Args:
            base: (hi - lo, 3) base poses of steps lo = max(a - 1, 0) to hi (b or more).
            t: log times [ns] of the same steps.
        """
        lo = max(a - 1, 0)
        theta, corrections = unwrap_continued(base[:, 2], self._unwrap)
        self._unwrap = float(corrections[b - 1 - lo])
        dt = np.diff(t) / NS
        dt[dt <= 0] = np.inf  # repeated times carry no motion
        dx, dy = np.diff(base[:, 0]), np.diff(base[:, 1])
        th = base[:-1, 2]
        rows = np.column_stack([(dx * np.cos(th) + dy * np.sin(th)) / dt, np.diff(theta) / dt])
        if a > 0:
            return rows[: b - a]
        if not rows.shape[0]:
            return np.zeros((b, 2))
        return np.vstack([rows[:1], rows])[:b]
