# distutils: language = c++
# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False
"""The arm's end-effector pose and frame Jacobian through Pinocchio's C++ API (one call)."""

cdef extern from "arm_model.hpp" namespace "coordtool":
    cdef cppclass ArmModel:
        int add_joint(int kind, int parent, const double* placement,
                      const double* axis) except +
        void set_frame(int parent_joint, const double* placement) except +
        int n()
        int nq()
        bint complete()
        void kinematics(const double* q, double* T, double* J) noexcept nogil
        void pose(const double* q, double* T) noexcept nogil

ARM_JOINT_KINDS = (
    "JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
    "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned",
    "JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned",
)
"""Pinocchio's joint models the kernel has, by kind index; the last four are continuous."""


cdef class PinocchioArm:
    """A serial arm rebuilt joint by joint in C++; ``kinematics`` is one compiled call.

    q has one coordinate per joint (``n``, Pinocchio's nv): a continuous joint's angle, which
    the kernel turns into Pinocchio's (cos, sin).
    """

    cdef ArmModel model
    cdef int _n

    def add_joint(self, int kind, int parent, const double[::1] placement,
                  const double[::1] axis):
        """Add a joint (kind: index in ARM_JOINT_KINDS) under parent; its index.

        Args:
            placement: (12,) rotation (row-major) and translation in the parent joint.
            axis: (3,) the unit axis of an unaligned joint (ignored by the others).
        """
        if placement.shape[0] != 12 or axis.shape[0] != 3:
            raise ValueError("placement (12,) and axis (3,) expected")
        return self.model.add_joint(kind, parent, &placement[0], &axis[0])

    def set_frame(self, int parent_joint, const double[::1] placement):
        """Fix the end-effector frame to parent_joint at placement (12,); the model is done."""
        if placement.shape[0] != 12:
            raise ValueError("placement (12,) expected")
        self.model.set_frame(parent_joint, &placement[0])
        self._n = self.model.n()

    @property
    def n(self):
        """Number of joint coordinates q (one per joint; Pinocchio's nv)."""
        return self.model.n()

    @property
    def nq(self):
        """Size of Pinocchio's configuration (n plus one per continuous joint)."""
        return self.model.nq()

    def kinematics(self, const double[::1] q, double[:, ::1] T_out, double[:, ::1] J_out):
        """T_arm_ee (4, 4) and J_a (6, n), LOCAL_WORLD_ALIGNED, of q (n,), into the outputs."""
        if not self.model.complete():
            raise ValueError("set_frame first")
        if (q.shape[0] != self._n or T_out.shape[0] != 4 or T_out.shape[1] != 4
                or J_out.shape[0] != 6 or J_out.shape[1] != self._n):
            raise ValueError(f"q ({self._n},), T_out (4, 4) and J_out (6, {self._n}) expected")
        self.model.kinematics(&q[0], &T_out[0, 0], &J_out[0, 0])

    def pose(self, const double[::1] q, double[:, ::1] T_out):
        """kinematics()'s T_arm_ee (4, 4) alone, bit for bit, of q (n,), into T_out."""
        if not self.model.complete():
            raise ValueError("set_frame first")
        if q.shape[0] != self._n or T_out.shape[0] != 4 or T_out.shape[1] != 4:
            raise ValueError(f"q ({self._n},) and T_out (4, 4) expected")
        self.model.pose(&q[0], &T_out[0, 0])

    def jacobians(self, const double[:, ::1] q, double[:, :, ::1] J_out):
        """J_a (N, 6, n), LOCAL_WORLD_ALIGNED, at each of the postures q (N, n), into J_out."""
        if not self.model.complete():
            raise ValueError("set_frame first")
        cdef Py_ssize_t N = q.shape[0], i
        if (q.shape[1] != self._n or J_out.shape[0] != N or J_out.shape[1] != 6
                or J_out.shape[2] != self._n):
            raise ValueError(f"q (N, {self._n}) and J_out (N, 6, {self._n}) expected")
        cdef double T[16]
        with nogil:
            for i in range(N):
                self.model.kinematics(&q[i, 0], T, &J_out[i, 0, 0])


cdef void arm_kinematics(object arm, const double* q, double* T, double* J) noexcept:
    """PinocchioArm.kinematics at pointers, for the compiled loop (kernels/loop.pyx).

    arm: a complete PinocchioArm (the caller checks, once per run); q (n); T (16) and J
    (6 n) row-major, as kinematics writes them.
    """
    (<PinocchioArm>arm).model.kinematics(q, T, J)


cdef void arm_pose(object arm, const double* q, double* T) noexcept:
    """arm_kinematics()'s T alone (PinocchioArm.pose at pointers): no Jacobian."""
    (<PinocchioArm>arm).model.pose(q, T)
