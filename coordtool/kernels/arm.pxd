# cython: language_level=3
# The compiled arm's kinematics for the other kernels (plain C: no C++ type crosses here).

cdef void arm_kinematics(object arm, const double* q, double* T, double* J) noexcept
cdef void arm_pose(object arm, const double* q, double* T) noexcept
