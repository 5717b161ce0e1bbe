# cython: language_level=3
# A record's builtin_interfaces/Time stamp of its log time, for the writer's kernels
# (run_steps, transforms): the numpy they replaced took t // 10^9 and t % 10^9 of int64 log
# times [ns] (floored) into the int32 sec and uint32 nsec fields.


cdef inline void split_stamp(long long t_ns, unsigned int* sec,
                             unsigned int* nsec) noexcept nogil:
    """sec, nsec the bits of the stamp of t_ns [ns]: sec = floor(t_ns / 10^9) wrapped to 32
    bits (int32's, as numpy's cast to the field), nsec = t_ns - 10^9 sec in [0, 10^9)."""
    # // is C's under cdivision (truncated: floored below), numpy's floor without it
    cdef long long s = t_ns // 1000000000, n = t_ns % 1000000000
    if n < 0:
        s, n = s - 1, n + 1000000000
    sec[0], nsec[0] = <unsigned int>s, <unsigned int>n
