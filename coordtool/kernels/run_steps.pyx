# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""A window of one controller's steps laid out as its message records: logs.run_packer's fields.

Every value is the one RunPacker's numpy computed before (docs/formats.md, run log), so
log.mcap keeps its bytes: each expression in numpy's order and rounding (built without
FMA contraction, pyproject.toml), sin and cos libm's (numpy's float64 ones are libm's),
sums in cumsum's order, angles unwrapped as np.unwrap, stamps by int64 floor division
(stamps.pxd).
"""

from libc.math cimport INFINITY, M_PI, cos, fabs, fmod, isfinite, sin
from libc.string cimport memcpy

from coordtool.kernels.checks cimport need_index, need_shape, need_size
from coordtool.kernels.stamps cimport split_stamp

cdef double _NS_F = 1e9

# the fields of a step, indices into pack_steps' `at`
cdef enum:
    _LOG = 0  # message i's record times and stamp: 4 i + _LOG, _PUBLISH, _SEC, _NSEC
    _PUBLISH = 1
    _SEC = 2
    _NSEC = 3
    _POSITION = 16  # joint_states
    _VELOCITY = 17
    _ODOM_POSE = 18
    _ODOM_TWIST = 19
    _EE_POSE = 20
    _EE_POSE_DESIRED = 21
    FIELDS = 22


cdef inline long long _diff(long long a, long long b) noexcept nogil:
    """a - b in int64, wrapping as numpy's."""
    return <long long>(<unsigned long long>a - <unsigned long long>b)


cdef inline double _np_mod(double a, double b) noexcept nogil:
    """np.mod(a, b) for b > 0, as numpy's: fmod's remainder moved into [0, b), a zero +0.0."""
    cdef double mod = fmod(a, b)
    if mod < 0:
        mod += b
    elif mod == 0:
        mod = 0.0
    return mod


cdef inline double _unwrap_fix(double dd) noexcept nogil:
    """np.unwrap's correction (period 2 pi) of a step dd [rad] between two samples."""
    cdef double ddmod = _np_mod(dd + M_PI, 2 * M_PI) - M_PI
    if ddmod == -M_PI and dd > 0:
        ddmod = M_PI
    if fabs(dd) < M_PI:
        return 0.0
    return ddmod - dd


cdef inline void _put(unsigned char* row, long long at, double x) noexcept nogil:
    memcpy(row + at, &x, 8)


cdef inline bint _ee_pose(const double* p, unsigned char* row, long long at) noexcept nogil:
    """Write p (6: x y z [m], roll pitch yaw [rad]) as x y z, quaternion x y z w if finite.

    The quaternion of R = Rz(yaw) Ry(pitch) Rx(roll). A pose not finite is left out of the
    log: its fields are not written.
    """
    cdef double cr, cp, cy, sr, sp, sy
    cdef int i
    for i in range(6):
        if not isfinite(p[i]):
            return False
    cr, sr = cos(p[3] / 2), sin(p[3] / 2)
    cp, sp = cos(p[4] / 2), sin(p[4] / 2)
    cy, sy = cos(p[5] / 2), sin(p[5] / 2)
    for i in range(3):
        _put(row, at + 8 * i, p[i])
    _put(row, at + 24, sr * cp * cy - cr * sp * sy)
    _put(row, at + 32, cr * sp * cy + sr * cp * sy)
    _put(row, at + 40, cr * cp * sy - sr * sp * cy)
    _put(row, at + 48, cr * cp * cy + sr * sp * sy)
    return True


def pack_steps(const long long[::1] t_ns, Py_ssize_t first, const double[:, :] q,
               const double[:, :] u, const double[:, :] base, const double[:, :] pose,
               const double[:, :] pose_ref, double[::1] state, const long long[::1] at,
               unsigned char[:, ::1] out, unsigned char[:, ::1] ok):
    """Lay out K steps of a run (joint_states, odom, ee_pose, ee_pose_desired) in out.

    The window's M rows are steps lo..hi of the run; its K steps are rows first..first + K:
    first 1 (row 0, the step before, for the differences) or 0 for the run's first window,
    whose step 0 has step 1's twist (row 1, beyond its steps if K is 1) or, in a run of one
    step, the template's zeros. Only the fields are written, every one but those of a pose
    that is not finite (its record is left out): out holds the rest of the layout's
    template, laid out once in a buffer kept from window to window.

    Args:
        t_ns: (M,) int64 log times [ns] of the rows.
        first: 0 (the run's first window) or 1.
        q: (M, n) arm joints [rad].
        u: (M, 2 + n) commands u_l, u_r, u_1..u_n [rad/s].
        base: (M, 3) base x, y [m], theta [rad].
        pose, pose_ref: (M, 6) measured and reference end-effector x y z [m], roll pitch yaw
            [rad]; not finite where absent.
        state: (3,) wheel angles [rad] at row first - 1 and the unwrap correction of theta
            [rad] at row 0 (all 0 for the first window); set to those of the last step.
        at: (22,) int64 byte offsets in a step of its fields: for message i in 0..3, 4 i +
            (log, publish, stamp_sec, stamp_nsec); then joint_states position, velocity
            (n + 2 each), odom pose (7), twist (6), ee_pose pose, ee_pose_desired pose (7).
        out: (K, W) uint8 steps laid out from their template, their fields written.
        ok: (2, K) uint8 written: whether each step's pose, pose_ref is finite.

    Returns:
        -1 where the times decrease (nothing written), else bit 0 set if a pose is not
        finite, bit 1 if a pose_ref is not.
    """
    cdef Py_ssize_t m = t_ns.shape[0], k = out.shape[0], width = out.shape[1]
    cdef Py_ssize_t n = q.shape[1], j, r, s, i
    cdef long long tt
    cdef long long sizes[FIELDS]
    cdef double p[6]
    cdef double wl, wr, dt, th, th_prev, total, v, w
    cdef unsigned char* row
    cdef int absent = 0
    cdef unsigned int sec32, nsec32
    need_index(first, 0, 2, "pack_steps", "first")
    need_index(k, 1, m - first + 1, "pack_steps", "steps")
    need_shape(q.shape[0], n, m, n, "pack_steps", "q")
    need_shape(u.shape[0], u.shape[1], m, n + 2, "pack_steps", "u")
    need_shape(base.shape[0], base.shape[1], m, 3, "pack_steps", "base")
    need_shape(pose.shape[0], pose.shape[1], m, 6, "pack_steps", "pose")
    need_shape(pose_ref.shape[0], pose_ref.shape[1], m, 6, "pack_steps", "pose_ref")
    need_size(state.shape[0], 3, "pack_steps", "state")
    need_size(at.shape[0], FIELDS, "pack_steps", "at")
    need_shape(ok.shape[0], ok.shape[1], 2, k, "pack_steps", "ok")
    for i in range(4):
        sizes[4 * i + _LOG], sizes[4 * i + _PUBLISH] = 8, 8
        sizes[4 * i + _SEC], sizes[4 * i + _NSEC] = 4, 4
    sizes[_POSITION], sizes[_VELOCITY] = 8 * (n + 2), 8 * (n + 2)
    sizes[_ODOM_POSE], sizes[_ODOM_TWIST] = 56, 48
    sizes[_EE_POSE], sizes[_EE_POSE_DESIRED] = 56, 56
    for i in range(FIELDS):  # no write out of a step's bytes
        need_index(at[i], 0, width - sizes[i] + 1, "pack_steps", f"at[{i}]")
    for r in range(1, m):
        if _diff(t_ns[r], t_ns[r - 1]) < 0:
            return -1
    wl, wr = state[0], state[1]
    for j in range(k):
        s = first + j
        row = &out[j, 0]
        tt = t_ns[s]
        split_stamp(tt, &sec32, &nsec32)
        for i in range(4):
            memcpy(row + at[4 * i + _LOG], &tt, 8)
            memcpy(row + at[4 * i + _PUBLISH], &tt, 8)
            memcpy(row + at[4 * i + _SEC], &sec32, 4)
            memcpy(row + at[4 * i + _NSEC], &nsec32, 4)
        # wheel angles: the commands integrated from 0 at step 0, each held over its step
        if s == 0:
            wl, wr = 0.0, 0.0
        else:
            dt = _diff(t_ns[s], t_ns[s - 1]) / _NS_F
            if s == 1 and first == 0:  # cumsum's first sum is its first term (-0.0 stays)
                wl, wr = u[0, 0] * dt, u[0, 1] * dt
            else:
                wl, wr = wl + u[s - 1, 0] * dt, wr + u[s - 1, 1] * dt
        for i in range(n):
            _put(row, at[_POSITION] + 8 * i, q[s, i])
            _put(row, at[_VELOCITY] + 8 * i, u[s, 2 + i])
        _put(row, at[_POSITION] + 8 * n, wl)
        _put(row, at[_POSITION] + 8 * n + 8, wr)
        _put(row, at[_VELOCITY] + 8 * n, u[s, 0])
        _put(row, at[_VELOCITY] + 8 * n + 8, u[s, 1])
        # odom's pose: x, y, a turn about z by theta (z and the quaternion's x, y are 0)
        _put(row, at[_ODOM_POSE], base[s, 0])
        _put(row, at[_ODOM_POSE] + 8, base[s, 1])
        _put(row, at[_ODOM_POSE] + 40, sin(base[s, 2] / 2))
        _put(row, at[_ODOM_POSE] + 48, cos(base[s, 2] / 2))
        for i in range(6):
            p[i] = pose[s, i]
        ok[0, j] = _ee_pose(p, row, at[_EE_POSE])
        for i in range(6):
            p[i] = pose_ref[s, i]
        ok[1, j] = _ee_pose(p, row, at[_EE_POSE_DESIRED])
        absent |= (0 if ok[0, j] else 1) | (0 if ok[1, j] else 2)
    state[0], state[1] = wl, wr
    # odom's twist, forward speed and yaw rate by backward differences (row r's from row r -
    # 1), of theta unwrapped from the correction at row 0 as the whole run's np.unwrap
    total = state[2]
    th_prev = base[0, 2] + total
    for r in range(1, m):
        total = total + _unwrap_fix(base[r, 2] - base[r - 1, 2])
        th = base[r, 2] + total
        dt = _diff(t_ns[r], t_ns[r - 1]) / _NS_F
        if dt <= 0:
            dt = INFINITY  # repeated times carry no motion
        v = (base[r, 0] - base[r - 1, 0]) * cos(base[r - 1, 2])
        w = (base[r, 1] - base[r - 1, 1]) * sin(base[r - 1, 2])
        v, w = (v + w) / dt, (th - th_prev) / dt
        j = r - first
        if j < k:
            _put(&out[j, 0], at[_ODOM_TWIST], v)
            _put(&out[j, 0], at[_ODOM_TWIST] + 40, w)
            if j == k - 1:
                state[2] = total
        if r == 1 and first == 0:
            _put(&out[0, 0], at[_ODOM_TWIST], v)
            _put(&out[0, 0], at[_ODOM_TWIST] + 40, w)
        th_prev = th
    return absent
