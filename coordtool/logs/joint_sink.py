"""JointState sink: the arm's and the wheels' joints, matched by name in any order."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from coordtool.errors import BadLogError
from coordtool.logs.rawjoints import decode_names, parse_cdr, parse_ros1
from coordtool.logs.row_files import rows_buffer
from coordtool.logs.sink_base import MAX_POSITION, MAX_SPEED, Msg, header_stamp, timed_rows
from coordtool.logs.timing import TopicTime
from coordtool.logs.validate import check_finite

__all__ = ["JointSink", "absent_velocities", "joint_columns", "skipped_note"]

# (arm columns, wheel columns, arm joints lacking, wheel joints lacking) of a name list
_Layout = tuple[np.ndarray | None, np.ndarray | None, tuple[str, ...], tuple[str, ...]]


def skipped_note(sink: JointSink, group: int) -> str | None:
    """One line on the messages of a JointSink that named a group only in part, or None."""
    skipped = sink.skipped[group]
    if not skipped:
        return None
    what = ("arm", "wheel")[group]
    total = sum(skipped.values())
    lacking, count = max(skipped.items(), key=lambda kv: kv[1])
    return (
        f"{sink.topic}: {total} of {sink.messages} messages name only some {what} joints "
        f"and give no {what} sample (most often lacking {', '.join(lacking)}: {count})"
    )


class JointSink:
    """Joint states of two named groups (arm, wheels), matched by name in any order.

    A message contributes to a group when it names every joint of that group, so that
    arm and wheels may come in one message or in separate ones; other joints are ignored.
    """

    def __init__(
        self,
        source: Path,
        topic: str,
        *,
        arm_names: Sequence[str],
        wheel_names: Sequence[str],
        capacity: int,
        renames: Mapping[str, str] | None = None,
        cdr: bool = True,
        deserialize: Callable[[bytes | memoryview], Msg] | None = None,
        spill: Path | None = None,
        expect: int = 0,
    ) -> None:
        self.source, self.topic, self.stamped = source, topic, True
        self.arm_names, self.wheel_names = tuple(arm_names), tuple(wheel_names)
        # Columns: q then qd, so one row write per message; qd is NaN when absent.
        self.arm = rows_buffer(spill, "arm", 2 * len(arm_names), capacity, expect)
        self.wheels = rows_buffer(spill, "wheels", 2 * len(wheel_names), capacity, expect)
        # stamp and log time of every message
        self.received = rows_buffer(spill, "received", 0, capacity, expect)
        self.first_names: tuple[str, ...] | None = None
        self.seen_names: dict[str, None] = {}  # every name met, in order (log names)
        self._renames = dict(renames or {})
        self._index: dict[object, _Layout] = {}
        # per group, {joints lacking: messages}: messages naming some of the group's
        # joints but not all, which give no sample of it (reported, not silently dropped)
        self.skipped: tuple[dict[tuple[str, ...], int], dict[tuple[str, ...], int]] = ({}, {})
        self._cdr = cdr
        self._parse = parse_cdr if cdr else parse_ros1
        self._deserialize = deserialize
        self._last_key = b""
        self.messages = 0

    def __len__(self) -> int:
        return len(self.arm) + len(self.wheels)

    def _lookup(self, key: object, names: tuple[str, ...]) -> _Layout:
        if self.first_names is None:
            self.first_names = names
        self.seen_names.update(dict.fromkeys(names))
        renames = self._renames
        where: dict[str, int] = {}
        for i, name in enumerate(names):
            mapped = renames.get(name, name)
            if mapped in where:
                twice = name if mapped == name else f"{name} (mapped to {mapped})"
                raise BadLogError(
                    f"{self.source}: {self.topic}: message {self.messages} names joint "
                    f"{twice} twice; expected each joint once"
                )
            where[mapped] = i
        groups = []
        partial: list[tuple[str, ...]] = []
        for wanted in (self.arm_names, self.wheel_names):
            lacking = tuple(n for n in wanted if n not in where)
            ok = bool(wanted) and not lacking
            groups.append(np.array([where[n] for n in wanted]) if ok else None)
            # some of the group's joints but not all: the message gives no sample of it
            partial.append(lacking if lacking and len(lacking) < len(wanted) else ())
        layout = (groups[0], groups[1], partial[0], partial[1])
        self._index[key] = layout
        return layout

    def push(self, msg: Msg, log_ns: int) -> None:
        key = tuple(msg.name)
        idx = self._index.get(key) or self._lookup(key, key)
        self._take(header_stamp(msg.header), log_ns, len(key), msg.position, msg.velocity, idx)

    def push_raw(self, raw: bytes | memoryview, log_ns: int) -> None:
        """Take one raw message; 2-3 times faster than deserialize then push."""
        parsed = self._parse(raw, self._last_key)
        if parsed is None:
            if self._deserialize is None:
                raise BadLogError(f"{self.source}: {self.topic}: big-endian CDR is not supported")
            self.push(self._deserialize(raw), log_ns)
            return
        t, key, n, pos, vel = parsed
        self._last_key = key
        idx = self._index.get(key) or self._lookup(key, decode_names(key, self._cdr))
        self._take(t, log_ns, n, pos, vel, idx)

    def _take(
        self,
        t: int,
        log_ns: int,
        n_names: int,
        pos: np.ndarray,
        vel: np.ndarray,
        idx: _Layout,
    ) -> None:
        if len(pos) != n_names or len(vel) not in (0, n_names):
            raise BadLogError(
                f"{self.source}: {self.topic}: message {self.messages} has {n_names} names, "
                f"{len(pos)} positions and {len(vel)} velocities; expected one position "
                "(and none or one velocity) per name"
            )
        self.messages += 1
        self.received.next_row(t, log_ns)
        arm, wheels, arm_lacking, wheels_lacking = idx
        for group, buf, lacking, skipped in (
            (arm, self.arm, arm_lacking, self.skipped[0]),
            (wheels, self.wheels, wheels_lacking, self.skipped[1]),
        ):
            if group is None:
                if lacking:
                    skipped[lacking] = skipped.get(lacking, 0) + 1
                continue
            row = buf.next_row(t, log_ns)
            k = group.size
            row[:k] = pos[group]
            row[k:] = vel[group] if len(vel) else np.nan

    def stamps(self) -> tuple[np.ndarray, ...]:
        return (self.received.times(),)  # per message: a message feeds arm and wheels

    def log_times(self) -> tuple[np.ndarray, ...]:
        return (self.received.log_times(),)

    def arrays(
        self, group: str, time: TopicTime
    ) -> tuple[np.ndarray, tuple[str, ...], np.ndarray, np.ndarray] | None:
        """Validated (times [ns], names, (N, n) q, (N, n) qd) of "arm" or "wheels", or None.

        Times follow the topic's rule; samples it drops (zero stamps) are left out.
        """
        buf, names = (
            (self.arm, self.arm_names) if group == "arm" else (self.wheels, self.wheel_names)
        )
        if not len(buf):
            return None
        t_ns, rows = timed_rows(self.source, self.topic, buf, time)
        if not t_ns.size:
            return None
        n = len(names)
        fields, bound = joint_columns(names)
        absent = absent_velocities(rows, n)
        check_finite(self.source, self.topic, rows, fields, allow_nan=absent, bound=bound)
        return t_ns, names, rows[:, :n], rows[:, n:]


def joint_columns(names: Sequence[str]) -> tuple[list[str], list[float]]:
    """The field names (as errors name them) and magnitude bounds of a group's q | qd."""
    fields = [f"position of {j}" for j in names] + [f"velocity of {j}" for j in names]
    return fields, [MAX_POSITION] * len(names) + [MAX_SPEED] * len(names)


def absent_velocities(rows: np.ndarray, n: int) -> np.ndarray:
    """(K, 2n) bool, True where NaN is allowed in rows q | qd (K, 2n): a message's qd.

    A whole-NaN velocity block is a message without velocities; a single NaN is bad data.
    """
    absent = np.zeros(rows.shape, dtype=bool)
    absent[:, n:] = np.isnan(rows[:, n:]).all(axis=1, keepdims=True)
    return absent
