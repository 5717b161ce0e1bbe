# distutils: language = c++
# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False
"""The arm's end-effector pose and frame Jacobian through Pinocchio's C++ API (one call)."""

cdef extern from "arm_model.hpp" namespace "coordtool":
    cdef cppclass ArmModel:
        int add_joint(int kind, int parent, const double* placement,
                      const double* axis) except +
        void set_frame(int parent_joint, const double* placement) except +
        int nq()
        bint complete()
        void kinematics(const double* q, double* T, double* J) noexcept nogil

ARM_JOINT_KINDS = (
    "JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
    "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned",
)


cdef class PinocchioArm:
    """A serial arm rebuilt joint by joint in C++; ``kinematics`` is one compiled call."""

    cdef ArmModel model
    cdef int n

    def add_joint(self, int kind, int parent, const double[::1] placement,
                  const double[::1] axis):
        """Add a joint (kind: index in ARM_JOINT_KINDS) under parent; its index.

        Args:
            placement: (12,) rotation (row-major) and translation in the parent joint.
            axis: (3,) the axis of an unaligned joint (ignored by the others).
        """
        if placement.shape[0] != 12 or axis.shape[0] != 3:
            raise ValueError("placement (12,) and axis (3,) expected")
        return self.model.add_joint(kind, parent, &placement[0], &axis[0])

    def set_frame(self, int parent_joint, const double[::1] placement):
        """Fix the end-effector frame to parent_joint at placement (12,); the model is done."""
        if placement.shape[0] != 12:
            raise ValueError("placement (12,) expected")
        self.model.set_frame(parent_joint, &placement[0])
        self.n = self.model.nq()

    @property
    def nq(self):
        """Number of joint positions."""
        return self.model.nq()

    def kinematics(self, const double[::1] q, double[:, ::1] T_out, double[:, ::1] J_out):
        """T_arm_ee (4, 4) and J_a (6, n), LOCAL_WORLD_ALIGNED, written into the outputs."""
        if not self.model.complete():
            raise ValueError("set_frame first")
        if (q.shape[0] != self.n or T_out.shape[0] != 4 or T_out.shape[1] != 4
                or J_out.shape[0] != 6 or J_out.shape[1] != self.n):
            raise ValueError(f"q ({self.n},), T_out (4, 4) and J_out (6, {self.n}) expected")
        self.model.kinematics(&q[0], &T_out[0, 0], &J_out[0, 0])
