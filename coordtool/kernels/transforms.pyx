# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""A controller's /tf records in one pass: its base's and arm links' poses, stamped (logs).

Every expression is evaluated in the order and association of the numpy it replaced, with
libm's sin and cos (numpy's float64 ones equal them) and no contraction into fused
multiply-adds (pyproject.toml builds this with -ffp-contract=off): the records are the
same bytes.
"""

import numpy as np

from libc.math cimport cos, sin
from libc.string cimport memcpy

from coordtool.kernels.checks cimport need_index, need_shape, need_size
from coordtool.kernels.stamps cimport split_stamp


cdef inline void _shepperd_signed(double* q) noexcept nogil:
    """q (x, y, z, w) times 1 or -1: w positive where 3 w^2 > |v|^2, else the component
    of the largest square (the first of equals), as quaternions_from_matrices signs them."""
    cdef double x = q[0], y = q[1], z = q[2], w = q[3]
    cdef double xx = x * x, yy = y * y, zz = z * z, key, sign
    if xx >= yy and xx >= zz:
        key = x
    elif yy >= zz:
        key = y
    else:
        key = z
    if 3.0 * (w * w) > xx + yy + zz:
        key = w
    sign = -1.0 if key < 0 else 1.0
    q[0] = x * sign
    q[1] = y * sign
    q[2] = z * sign
    q[3] = w * sign


cdef inline void _base_pose(double x, double y, double theta, double* out) noexcept nogil:
    """out (7) x y z, quaternion x y z w of the planar pose: a turn about z by theta, signed."""
    cdef double half = theta / 2.0
    out[0] = x
    out[1] = y
    out[2] = 0.0
    out[3] = 0.0
    out[4] = 0.0
    out[5] = sin(half)
    out[6] = cos(half)
    _shepperd_signed(out + 3)


cdef enum:
    _TERMS = 17  # a pair's p0, u, v (3 each), Q0, Q1 (4 each), back to back


cdef inline void _link_pose(double half, const double* f, double* out) noexcept nogil:
    """out (7) x y z, quaternion x y z w of a pair's form f (_TERMS) at half angle half."""
    cdef double ch = cos(half), sh = sin(half)
    cdef double c = 1.0 - 2.0 * sh * sh, s = 2.0 * sh * ch
    cdef int i
    for i in range(3):
        out[i] = c * f[3 + i] + f[i] + s * f[6 + i]
    for i in range(4):
        out[3 + i] = ch * f[9 + i] + sh * f[13 + i]
    _shepperd_signed(out + 3)


cdef class LinearPoses:
    """Pairs' T_parent_child as linear forms in their joint's angle theta (logs.link_poses).

    Translation p0 + cos(theta) u + sin(theta) v, with cos(theta) = 1 - 2 sh^2 and
    sin(theta) = 2 sh ch of the half angle's sh, ch; quaternion ch Q0 + sh Q1, Shepperd
    signed. A pair of no joint (joint -1) takes half angle q[0] * 0.0, as numpy's did.

    Attributes:
        joint: (L,) int64 index of each pair's angle in q, -1 for a constant pair.
        p0, u, v: (L, 3) translation terms [m]; Q0, Q1: (L, 4) quaternion terms.
        pairs: L.
    """

    cdef readonly object joint, p0, u, v, Q0, Q1
    cdef readonly Py_ssize_t pairs
    cdef Py_ssize_t columns  # q's columns needed: past the largest joint index, at least 1
    cdef object _forms  # (L, _TERMS) float64 each pair's terms
    cdef const long long* _j
    cdef const double* _f

    def __init__(self, joint, p0, u, v, Q0, Q1):
        cdef Py_ssize_t n, i
        cdef const long long[::1] j
        cdef const double[:, ::1] f
        # copies, read-only: the kernel reads joint's indices and the terms as they were checked
        self.joint = np.array(joint, dtype=np.int64)
        self.p0, self.u, self.v, self.Q0, self.Q1 = (
            np.array(a, dtype=np.float64) for a in (p0, u, v, Q0, Q1)
        )
        n = self.joint.shape[0]
        for a, cols, name in ((self.p0, 3, "p0"), (self.u, 3, "u"), (self.v, 3, "v"),
                              (self.Q0, 4, "Q0"), (self.Q1, 4, "Q1")):
            if a.ndim != 2:
                raise ValueError(f"LinearPoses: {name} has {a.ndim} dimensions; expected 2")
            need_shape(a.shape[0], a.shape[1], n, cols, "LinearPoses", name)
        self._forms = np.concatenate([self.p0, self.u, self.v, self.Q0, self.Q1], axis=1)
        for a in (self.joint, self.p0, self.u, self.v, self.Q0, self.Q1, self._forms):
            a.flags.writeable = False
        j, f = self.joint, self._forms
        self._j = &j[0] if n else NULL
        self._f = &f[0, 0] if n else NULL
        self.pairs, self.columns = n, 1
        for i in range(n):
            need_index(self._j[i], -1, 1 << 30, "LinearPoses", "joint[i]")
            self.columns = max(self.columns, self._j[i] + 1)

    cdef int need_q(self, Py_ssize_t cols, str where) except -1:
        """q of enough columns for every pair's joint."""
        if cols < self.columns:
            raise ValueError(f"{where}: q has {cols} columns; expected >= {self.columns}")
        return 0

    cdef void row(self, const char* q, Py_ssize_t stride, double* out) noexcept nogil:
        """out (L, 7) every pair's x y z [m], quaternion x y z w at joints q (n,) [rad],
        q's values stride bytes apart."""
        cdef Py_ssize_t l, j
        cdef double half
        for l in range(self.pairs):
            j = self._j[l]
            if j >= 0:
                half = (<const double*>(q + j * stride))[0] * 0.5
            else:
                half = (<const double*>q)[0] * 0.0
            _link_pose(half, self._f + l * _TERMS, out + 7 * l)

    def vectors(self, const double[:, :] q):
        """(K, L, 7) x y z [m] and quaternion x y z w of every pair, for joints q (K, n) [rad]."""
        cdef Py_ssize_t k
        self.need_q(q.shape[1], "LinearPoses.vectors")
        out = np.empty((q.shape[0], self.pairs, 7))
        if not (q.shape[0] and self.pairs):
            return out
        cdef double[:, :, ::1] o = out
        for k in range(q.shape[0]):
            self.row(<const char*>&q[k, 0], q.strides[1], &o[k, 0, 0])
        return out


cdef class TfRecords:
    """/tf Message records of one controller's published steps, a window at a time.

    A record holds the base's world pose, then its link pairs', each stamped at its time.
    The records are laid out in a buffer kept from window to window, the template copied
    into each of its rows once (when it grows): a pack writes only the fields.

    Args:
        template: (W,) uint8 a record with zeros in its fields (logs.step_records).
        log_at, publish_at: offsets of the record's int64 log and publish times [ns].
        sec_at, nsec_at, pose_at: (M,) offsets of each transform's int32 stamp sec,
            uint32 nsec and 7 float64 x y z, quaternion x y z w (M = 1 + the pairs).
        steps: (P,) int64 the step of each message; t_ns: (P,) its log time [ns].
        links: the pairs' linear forms, or None: their poses are given to pack.
    """

    cdef const unsigned char[::1] template
    cdef Py_ssize_t log_at, publish_at, transforms
    cdef const long long[::1] sec_at, nsec_at, pose_at, steps, t_ns
    cdef LinearPoses links
    cdef double[:, ::1] scratch  # (M - 1, 7) the links' poses of one record
    cdef object buffer  # (>= a window's messages, W) uint8 the records

    def __init__(self, const unsigned char[::1] template, Py_ssize_t log_at,
                 Py_ssize_t publish_at, const long long[::1] sec_at,
                 const long long[::1] nsec_at, const long long[::1] pose_at,
                 const long long[::1] steps, const long long[::1] t_ns,
                 LinearPoses links=None):
        cdef Py_ssize_t m = sec_at.shape[0], w = template.shape[0], i
        need_size(nsec_at.shape[0], m, "TfRecords", "nsec_at")
        need_size(pose_at.shape[0], m, "TfRecords", "pose_at")
        need_size(t_ns.shape[0], steps.shape[0], "TfRecords", "t_ns")
        if m < 1:
            raise ValueError("TfRecords: no transform; expected the base's at least")
        if links is not None:
            need_size(links.pairs, m - 1, "TfRecords", "links.pairs")
        need_index(log_at, 0, w - 7, "TfRecords", "log_at")
        need_index(publish_at, 0, w - 7, "TfRecords", "publish_at")
        for i in range(m):
            need_index(sec_at[i], 0, w - 3, "TfRecords", "sec_at[i]")
            need_index(nsec_at[i], 0, w - 3, "TfRecords", "nsec_at[i]")
            need_index(pose_at[i], 0, w - 55, "TfRecords", "pose_at[i]")
        self.template, self.log_at, self.publish_at = template, log_at, publish_at
        self.sec_at, self.nsec_at, self.pose_at = sec_at, nsec_at, pose_at
        self.steps, self.t_ns = steps, t_ns
        self.transforms, self.links = m, links
        self.scratch = np.empty((max(m - 1, 1), 7))
        self.buffer = np.empty((0, w), dtype=np.uint8)

    def pack(self, Py_ssize_t a, Py_ssize_t b, const double[:, :] base,
             const double[:, :] q=None, const double[:, :, ::1] poses=None):
        """(b - a, W) uint8 the records of messages a..b (0 <= a < b <= P), read-only, valid
        until the next pack (they are laid out in one buffer, window after window).

        Args:
            base: (R, 3) base x [m], y [m], theta [rad] of steps steps[a] on.
            q: (R, n) joints [rad] of the same steps (with links).
            poses: (b - a, M - 1, 7) the pairs' poses (without links).
        """
        cdef Py_ssize_t k = b - a, w = self.template.shape[0], m = self.transforms
        cdef Py_ssize_t i, r, l, first
        cdef long long t
        cdef unsigned int sec32, nsec32
        cdef unsigned char* rec
        cdef double pose[7]
        cdef const double* links
        cdef unsigned char[:, ::1] out
        if not 0 <= a < b <= self.steps.shape[0]:
            raise IndexError(f"TfRecords.pack: messages {a}..{b} of {self.steps.shape[0]}")
        if base.shape[1] != 3:
            raise ValueError(f"TfRecords.pack: base has {base.shape[1]} columns; expected 3")
        if m > 1 and self.links is not None:
            if q is None:
                raise ValueError("TfRecords.pack: no q; expected the joints of the links")
            self.links.need_q(q.shape[1], "TfRecords.pack")
            need_size(q.shape[0], base.shape[0], "TfRecords.pack", "q rows")
        elif m > 1:
            if poses is None:
                raise ValueError("TfRecords.pack: no poses; expected the links' poses")
            if poses.shape[0] != k or poses.shape[1] != m - 1 or poses.shape[2] != 7:
                raise ValueError(
                    f"TfRecords.pack: poses has shape ({poses.shape[0]}, {poses.shape[1]}, "
                    f"{poses.shape[2]}); expected ({k}, {m - 1}, 7)")
        first = self.steps[a]
        for i in range(a, b):
            need_index(self.steps[i] - first, 0, base.shape[0], "TfRecords.pack",
                       "steps[i] - steps[a]")
        if self.buffer.shape[0] < k:
            self.buffer = np.empty((k, w), dtype=np.uint8)
            out = self.buffer
            for i in range(k):
                memcpy(&out[i, 0], &self.template[0], w)
        out = self.buffer
        for i in range(k):
            rec = &out[i, 0]
            r = self.steps[a + i] - first
            t = self.t_ns[a + i]
            memcpy(rec + self.log_at, &t, 8)
            memcpy(rec + self.publish_at, &t, 8)
            split_stamp(t, &sec32, &nsec32)
            for l in range(m):
                memcpy(rec + self.sec_at[l], &sec32, 4)
                memcpy(rec + self.nsec_at[l], &nsec32, 4)
            _base_pose(base[r, 0], base[r, 1], base[r, 2], pose)
            memcpy(rec + self.pose_at[0], pose, 56)
            if m == 1:
                continue
            if self.links is not None:
                self.links.row(<const char*>&q[r, 0], q.strides[1], &self.scratch[0, 0])
                links = &self.scratch[0, 0]
            else:
                links = &poses[i, 0, 0]
            for l in range(m - 1):
                memcpy(rec + self.pose_at[1 + l], links + 7 * l, 56)
        records = self.buffer[:k]
        records.flags.writeable = False  # the rows keep the template's bytes for the next pack
        return records
