"""One controller's steps as MCAP message records (CDR packed in numpy), window by window."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from coordtool.errors import BadResultError
from coordtool.kernels.run_steps import pack_steps
from coordtool.logs.run_layouts import (
    joint_state_layout,
    odometry_layout,
    pose_stamped_layout,
)
from coordtool.logs.run_topics import CONTROLLER_TOPICS, controller_topic
from coordtool.logs.step_records import StepLayout, StepRecords, step_layout, steps_records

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
]

WORLD_FRAME = "world"
NS = 1_000_000_000


def _field_offsets(layout: StepLayout) -> np.ndarray:
    """(22,) int64 the byte offsets in a step of the fields kernels.run_steps.pack_steps writes."""
    names = [f"{i}.{f}" for i in range(4) for f in ("log", "publish", "stamp_sec", "stamp_nsec")]
    names += ["0.position", "0.velocity", "1.pose", "1.twist", "2.pose", "3.pose"]
    return layout.offsets(names)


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


class _View:
    """A field of _Rows: the view of its run's array at the rows, made as it is read."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, rows: _Rows, owner: type | None = None) -> np.ndarray:
        return getattr(rows._run, self.name)[rows._rows]


class _Rows:
    """Rows of a RunSteps as a RunSteps: each array's view made as it is read.

    A window's reader reads some of its arrays (the /tf source its base and joints), not
    always all six: a view of each, every window, would be made for nothing.
    """

    __slots__ = ("_rows", "_run", "controller")
    t_s, pose, pose_ref, u, base, q = _View(), _View(), _View(), _View(), _View(), _View()

    def __init__(self, run: RunSteps, rows: slice) -> None:
        self._run, self._rows, self.controller = run, rows, run.controller


class _Whole:
    """A RunSteps held whole, read window by window as a RunWindows."""

    def __init__(self, run: RunSteps) -> None:
        self.run = run
        self.controller, self.t_s = run.controller, run.t_s

    def window(self, lo: int, hi: int) -> RunSteps:
        return _Rows(self.run, slice(lo, hi))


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
            return self._last
        return _Rows(self._last, slice(lo - a, hi - a))


class RunPacker:
    """Packs one controller's messages window by window, windows in order.

    Messages per step, in order: ``joint_states`` (arm then wheel joints; wheel angles
    integrated from u_l, u_r; velocities are the commands), ``odom`` (twist from the
    measured base motion by backward differences), ``ee_pose`` and ``ee_pose_desired``
    (left out where not finite); its transforms are logs.tf_packer's. A window is laid out
    by one kernel (kernels.run_steps.pack_steps), each number as numpy computed it before
    (tests/logs/run_oracle.py).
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
        self._fields = _field_offsets(self.layout)
        self._next = 0  # first step of the next window
        # at step _next - 1: wheel angles [rad], np.unwrap's correction of theta [rad]
        self._state = np.zeros(3)
        # Every window is laid out here, not in a new array (~0.7 MB) each window, and the
        # template's constant bytes (names, covariances: most of a step) are copied in
        # once, not every window.
        self._buffer = np.empty(0, dtype=self.layout.dtype)
        self._ok = np.empty(0, dtype=bool)  # (2, K) each step's pose, pose_ref finite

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
        lo = max(a - 1, 0)  # one step back, for the differences
        hi = max(b, min(2, self.steps))  # one step on for the first: its speed is the second's
        t = self.t_ns(lo, hi)
        w = self.run.window(lo, hi)  # steps lo..hi
        lay = self.layout
        if self._buffer.size < b - a:
            self._buffer = np.empty(b - a, dtype=lay.dtype)
            lay.bytes_of(self._buffer)[:] = lay.template  # its constant bytes, for every window
            self._ok = np.empty(2 * (b - a), dtype=bool)
        ok = self._ok[: 2 * (b - a)].reshape(2, b - a)
        out = lay.bytes_of(self._buffer[: b - a])
        absent = pack_steps(
            t, a - lo, w.q, w.u, w.base, w.pose, w.pose_ref, self._state, self._fields, out,
            ok.view(np.uint8),
        )  # fmt: skip
        if absent < 0:
            raise BadResultError(f"{self.run.controller}: step times decrease near step {a}")
        self._next = b
        # a reference may be undefined before it starts
        present = [None, None, ok[0] if absent & 1 else None, ok[1] if absent & 2 else None]
        return steps_records(t[a - lo : b - lo], lay.channel_ids, out, lay.sizes, present)
