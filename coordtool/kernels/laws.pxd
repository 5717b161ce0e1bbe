# cython: language_level=3
# The control laws at pointers (row-major C arrays), for control.pyx's entry points and the
# compiled loop (loop.pyx). Poses: T (16), R (9), J (6 x m), all row-major.

from coordtool.kernels.path cimport DesiredPath
from coordtool.kernels.plan cimport PlanTable


cdef void world_arm(const double* base, const double* T_base_arm, double* R,
                    double* p) noexcept
cdef void compose(const double* R, const double* p, const double* T_arm_ee, double* R_out,
                  double* p_out) noexcept
cdef double manipulability_gradient(const double* Ja, int n, double* grad) noexcept
cdef void resolve(const double* J, int m, const double* xdot, double* u,
                  double damping) noexcept
cdef void task_space_ptr(double* u, double* R, double* p, const double* J_a,
                         const double* T_arm_ee, const double* base, const double* T_base_arm,
                         const double* p_d, const double* R_d, const double* twist, double k_r,
                         double k_null, double damping, double half_r, double r_over_w,
                         const double* u0_arm, const double* scale, int n) noexcept
cdef double perceptive_ptr(double* u, double* R_ee, double* p_ee, double* p_ref,
                           double* R_ref, PlanTable plan, DesiredPath desired, double s_b,
                           double s_a, double s_star_prev, double dt, const double* J_a,
                           const double* T_a, const double* q, const double* base, double d_b,
                           const double* T_base_arm, const double* J_bu_inv, double k_b,
                           double k_a, double k_posture, double damping, double lead_tol_m,
                           bint world_reference, const double* u0_arm,
                           const double* scale_arm) except? -1.0
cdef void record_row_ptr(double* row, double t_s, const double* R, const double* p,
                         const double* p_ref, const double* R_ref, double e_contour,
                         double lag, double s_d, double s_star, double s_a,
                         double s_b) noexcept
