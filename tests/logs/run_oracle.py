"""RunPacker's fields as numpy computed them, array by array: the compiled packing's oracle.

The package lays a window out in one kernel (kernels.run_steps through logs.run_packer);
this is the numpy it replaced, kept to test it byte for byte, with what the /tf oracle
(tests/logs/tf_oracle.py) and tests/logs/test_step_records.py share of it.

Its sines and cosines are libm's, element by element, as the kernels call them: numpy's
own np.sin and np.cos equal them here (numpy 2.4 on x86-64, glibc), so the kernels' files
are the numpy writer's byte for byte, but a numpy built with its own vectorised sin/cos
may differ from libm in the last bit; against libm the tests hold anywhere.
"""

from __future__ import annotations

import math

import numpy as np

from coordtool.errors import BadResultError
from coordtool.logs.run_packer import NS, RunPacker
from coordtool.logs.step_records import StepLayout, StepRecords, steps_records
from coordtool.logs.unwrap import unwrap_continued


def _libm(f):
    """f (math.sin or math.cos) on every element of a float array; x - x where x is not
    finite, as glibc's sin and cos return there (a NaN as it came, the default NaN for an
    infinity), where math's raise on an infinity."""
    each = np.frompyfunc(lambda v: f(v) if math.isfinite(v) else v - v, 1, 1)
    return lambda x: np.asarray(each(np.asarray(x, dtype=np.float64)), dtype=np.float64)


sin, cos = _libm(math.sin), _libm(math.cos)


def laid_out(layout: StepLayout, t_ns: np.ndarray) -> np.ndarray:
    """(K,) steps of layout: its template (every other field 0), every record's times t_ns
    (K,) [ns]."""
    out = np.empty(t_ns.size, dtype=layout.dtype)
    layout.bytes_of(out)[:] = layout.template
    for i in range(layout.channel_ids.size):
        out[f"{i}.log"] = out[f"{i}.publish"] = t_ns
    return out


def planar_poses(base: np.ndarray) -> np.ndarray:
    """(K, 7) x y z [m] and quaternion x y z w of planar base poses (K, 3) x y [m], theta [rad].

    z and the quaternion's x, y are 0: a turn about z by theta, w = cos(theta / 2) (not
    sign-normalised).
    """
    out = np.zeros((base.shape[0], 7))
    out[:, :2] = base[:, :2]
    half = base[:, 2] / 2
    out[:, 5], out[:, 6] = sin(half), cos(half)
    return out


def quaternions_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """(K, 4) x, y, z, w of R = Rz(yaw) Ry(pitch) Rx(roll), from (K, 3) roll, pitch, yaw [rad]."""
    half = rpy / 2
    cr, cp, cy = cos(half).T
    sr, sp, sy = sin(half).T
    return np.column_stack([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ])  # fmt: skip


class NumpyRunPacker(RunPacker):
    """A RunPacker (its layout, windows, checks) whose pack is the numpy one."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._wheels = np.zeros(2)  # wheel angles at step _next - 1
        self._unwrap = 0.0  # np.unwrap's correction of theta at step _next - 1

    def pack(self, a: int, b: int) -> StepRecords:
        if a != self._next or not a < b <= self.steps:
            raise ValueError(f"window {a}..{b} after {self._next} of {self.steps} steps")
        n = self.robot.n_joints
        lo = max(a - 1, 0)
        hi = max(b, min(2, self.steps))
        t = self.t_ns(lo, hi)
        if np.any(np.diff(t) < 0):
            raise BadResultError(f"{self.run.controller}: step times decrease near step {a}")
        w = self.run.window(lo, hi)
        win = slice(a - lo, b - lo)
        t_win = t[win]
        out = laid_out(self.layout, t_win)
        sec, nsec = t_win // NS, t_win % NS
        for i in range(4):
            out[f"{i}.stamp_sec"], out[f"{i}.stamp_nsec"] = sec, nsec
        position, velocity = out["0.position"], out["0.velocity"]
        position[:, :n], position[:, n:] = w.q[win], self._wheel_angles(a, b, t, w.u)
        velocity[:, :n], velocity[:, n:] = w.u[win, 2 : 2 + n], w.u[win, :2]
        out["1.pose"] = planar_poses(w.base[win])
        twist = out["1.twist"]
        body = self._body_twist(a, b, w.base, t)
        twist[:, 0], twist[:, 5] = body[:, 0], body[:, 1]
        rows = np.concatenate([w.pose[win], w.pose_ref[win]])
        clean = np.nan_to_num(rows)
        quat = quaternions_from_rpy(clean[:, 3:])
        ok = np.all(np.isfinite(rows), axis=1)
        present: list[np.ndarray | None] = [None, None]
        for i, at in ((2, slice(0, b - a)), (3, slice(b - a, None))):
            pose = out[f"{i}.pose"]
            pose[:, :3], pose[:, 3:] = clean[at, :3], quat[at]
            present.append(None if ok[at].all() else ok[at])
        self._next = b
        lay = self.layout
        return steps_records(t_win, lay.channel_ids, lay.bytes_of(out), lay.sizes, present)

    def _wheel_angles(self, a: int, b: int, t: np.ndarray, u: np.ndarray) -> np.ndarray:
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
        lo = max(a - 1, 0)
        theta, corrections = unwrap_continued(base[:, 2], self._unwrap)
        self._unwrap = float(corrections[b - 1 - lo])
        dt = np.diff(t) / NS
        dt[dt <= 0] = np.inf
        dx, dy = np.diff(base[:, 0]), np.diff(base[:, 1])
        th = base[:-1, 2]
        rows = np.column_stack([(dx * cos(th) + dy * sin(th)) / dt, np.diff(theta) / dt])
        if a > 0:
            return rows[: b - a]
        if not rows.shape[0]:
            return np.zeros((b, 2))
        return np.vstack([rows[:1], rows])[:b]
