# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""An MCAP chunk's payload merged from its parts' step records, and its message indexes (logs)."""

import numpy as np

from libc.stdlib cimport free, malloc
from libc.string cimport memcpy

from coordtool.kernels.checks cimport need_index, need_shape, need_size


cdef struct _Part:
    const unsigned char* blob
    Py_ssize_t blob_bytes
    const long long* step_bytes
    const long long* t_ns
    const long long* channel_ids
    const unsigned char* present  # (K, C) row-major
    const long long* offsets  # (K, C) row-major
    Py_ssize_t k, c


def merge_parts(const long long[::1] order, list blobs, list step_bytes, list t_ns,
                list channel_ids, list present, list offsets, unsigned char[::1] payload):
    """Copy every step of P parts into payload in the given order; list their messages.

    Part p has K_p steps of C_p messages; the parts' steps, numbered part after part
    (N = sum K_p), go into payload back to back in the order `order` gives.

    Args:
        order: (N,) a permutation of the steps 0..N-1: the payload's order.
        blobs: P (B_p,) uint8, each part's step records back to back, steps in order.
        step_bytes: P (K_p,) int64 bytes of each step's records; sum = B_p.
        t_ns: P (K_p,) int64 log time of each step [ns].
        channel_ids: P (C_p,) int64 channel of each of a step's messages.
        present: P (K_p, C_p) uint8 (bool) whether each message is in its step's records.
        offsets: P (K_p, C_p) int64 each message's offset in its step's records.
        payload: (sum B_p,) uint8 written.

    Returns:
        (M,) int64 channel ids, log times [ns] and payload offsets of the present
        messages in payload order: step after step, each step's in channel order.
    """
    cdef Py_ssize_t n_parts = len(blobs), n = order.shape[0], p, j, u, k, c, total = 0
    cdef Py_ssize_t messages = 0, pos
    cdef const unsigned char[::1] b
    cdef const long long[::1] v
    cdef const unsigned char[:, ::1] mask
    cdef const long long[:, ::1] at
    cdef _Part* parts
    cdef Py_ssize_t* part_of
    cdef Py_ssize_t* first
    cdef long long* placed
    cdef long long* within
    for arg, name in ((step_bytes, "step_bytes"), (t_ns, "t_ns"), (channel_ids, "channel_ids"),
                      (present, "present"), (offsets, "offsets")):
        need_size(len(arg), n_parts, "merge_parts", name)
    held = []  # the memoryviews behind the pointers
    parts = <_Part*>malloc(max(n_parts, 1) * sizeof(_Part))
    part_of = <Py_ssize_t*>malloc(max(n, 1) * sizeof(Py_ssize_t))
    first = <Py_ssize_t*>malloc((n_parts + 1) * sizeof(Py_ssize_t))
    placed = <long long*>malloc(max(n, 1) * sizeof(long long))
    within = <long long*>malloc(max(n, 1) * sizeof(long long))
    if not (parts and part_of and first and placed and within):
        free(parts); free(part_of); free(first); free(placed); free(within)
        raise MemoryError("merge_parts")
    try:
        first[0] = 0
        for p in range(n_parts):
            v = step_bytes[p]
            k = v.shape[0]
            parts[p].k = k
            parts[p].step_bytes = &v[0] if k else NULL
            held.append(v)
            v = t_ns[p]
            need_size(v.shape[0], k, "merge_parts", f"t_ns[{p}]")
            parts[p].t_ns = &v[0] if k else NULL
            held.append(v)
            v = channel_ids[p]
            c = v.shape[0]
            parts[p].c = c
            parts[p].channel_ids = &v[0] if c else NULL
            held.append(v)
            mask = present[p]
            need_shape(mask.shape[0], mask.shape[1], k, c, "merge_parts", f"present[{p}]")
            parts[p].present = &mask[0, 0] if k and c else NULL
            held.append(mask)
            at = offsets[p]
            need_shape(at.shape[0], at.shape[1], k, c, "merge_parts", f"offsets[{p}]")
            parts[p].offsets = &at[0, 0] if k and c else NULL
            held.append(at)
            b = blobs[p]
            parts[p].blob = &b[0] if b.shape[0] else NULL
            parts[p].blob_bytes = b.shape[0]
            held.append(b)
            pos = 0
            for j in range(k):
                if parts[p].step_bytes[j] < 0:
                    raise ValueError(f"merge_parts: step_bytes[{p}][{j}] < 0")
                within[first[p] + j] = pos
                part_of[first[p] + j] = p
                pos += parts[p].step_bytes[j]
            need_size(b.shape[0], pos, "merge_parts", f"blobs[{p}]")
            for j in range(k * c):
                if parts[p].present[j]:
                    messages += 1
                    if not 0 <= parts[p].offsets[j] < parts[p].step_bytes[j // c]:
                        raise ValueError(
                            f"merge_parts: offsets[{p}] = {parts[p].offsets[j]} outside step "
                            f"{j // c} of {parts[p].step_bytes[j // c]} bytes")
            first[p + 1] = first[p] + k
            total += pos
        need_size(n, first[n_parts], "merge_parts", "order")
        need_size(payload.shape[0], total, "merge_parts", "payload")
        for j in range(n):  # order is a permutation: each step placed once
            placed[j] = -1
        pos = 0
        for j in range(n):
            u = order[j]
            need_index(u, 0, n, "merge_parts", "order[j]")
            if placed[u] >= 0:
                raise ValueError(f"merge_parts: step {u} twice in order")
            p = part_of[u]
            k = u - first[p]
            placed[u] = pos
            if parts[p].step_bytes[k]:
                memcpy(&payload[pos], parts[p].blob + within[u], parts[p].step_bytes[k])
            pos += parts[p].step_bytes[k]
        ids = np.empty(messages, dtype=np.int64)
        times = np.empty(messages, dtype=np.int64)
        offs = np.empty(messages, dtype=np.int64)
        _messages(parts, order, part_of, first, placed, ids, times, offs)
        return ids, times, offs
    finally:
        free(parts); free(part_of); free(first); free(placed); free(within)


cdef void _messages(const _Part* parts, const long long[::1] order, const Py_ssize_t* part_of,
                    const Py_ssize_t* first, const long long* placed, long long[::1] ids,
                    long long[::1] times, long long[::1] offs) noexcept:
    """Each present message's channel, time and payload offset, in payload order."""
    cdef Py_ssize_t j, p, k, c, u, m = 0
    for j in range(order.shape[0]):
        u = order[j]
        p = part_of[u]
        k = u - first[p]
        for c in range(parts[p].c):
            if parts[p].present[k * parts[p].c + c]:
                ids[m] = parts[p].channel_ids[c]
                times[m] = parts[p].t_ns[k]
                offs[m] = placed[u] + parts[p].offsets[k * parts[p].c + c]
                m += 1


def message_indexes(const long long[::1] ids, const long long[::1] log_times,
                    const long long[::1] offsets, const long long[::1] order):
    """A chunk's Message Index records (opcode 0x07), back to back, one per channel.

    Args:
        ids, log_times, offsets: (M,) each message's channel (0..65535), log time [ns]
            and offset in the chunk's records.
        order: (M,) a permutation of the messages by channel, then offset: the records'
            order and each record's entries'.

    Returns:
        (B,) uint8 the records; (G,) int64 each record's channel, its start in the bytes
        and its number of entries.
    """
    cdef Py_ssize_t m = ids.shape[0], j, g = 0, at = 0, e
    cdef long long channel, last = -1, length
    need_size(log_times.shape[0], m, "message_indexes", "log_times")
    need_size(offsets.shape[0], m, "message_indexes", "offsets")
    need_size(order.shape[0], m, "message_indexes", "order")
    for j in range(m):
        need_index(order[j], 0, m, "message_indexes", "order[j]")
        channel = ids[order[j]]
        if not 0 <= channel <= 65535:
            raise ValueError(f"message_indexes: channel {channel}; expected 0..65535")
        if channel < last:
            raise ValueError("message_indexes: order does not sort the messages by channel")
        if channel != last:
            g += 1
            last = channel
    out = np.zeros(15 * g + 16 * m, dtype=np.uint8)
    channels = np.empty(g, dtype=np.int64)
    starts = np.empty(g, dtype=np.int64)
    counts = np.empty(g, dtype=np.int64)
    cdef unsigned char[::1] b = out
    cdef long long[::1] ch = channels, st = starts, n = counts
    j = 0
    g = 0
    while j < m:
        channel = ids[order[j]]
        e = j
        while e < m and ids[order[e]] == channel:
            e += 1
        length = 16 * (e - j)
        ch[g], st[g], n[g] = channel, at, e - j
        b[at] = 0x07
        _put(&b[at + 1], 6 + length, 8)
        _put(&b[at + 9], channel, 2)
        _put(&b[at + 11], length, 4)
        at += 15
        while j < e:
            _put(&b[at], log_times[order[j]], 8)
            _put(&b[at + 8], offsets[order[j]], 8)
            at += 16
            j += 1
        g += 1
    return out, channels, starts, counts


cdef inline void _put(unsigned char* at, unsigned long long value, int size) noexcept:
    """The size low bytes of value, little-endian (MCAP's integers)."""
    cdef int i
    for i in range(size):
        at[i] = (value >> (8 * i)) & 0xFF
