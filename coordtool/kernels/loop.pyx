# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""The whole closed-loop step compiled: controller, contour tracker, trace row, plant.

One LoopKernel steps a built-in controller (traditional or perceptive) with the plant over
a block of instants, writing each step's row straight into the recorder's buffers, with
no Python call per step. It is core.loop.ClosedLoop's step in the same order, through the
same functions (laws.pyx, path.pyx, plan.pyx, polyline.pyx, plant.pyx and the arm's
compiled Pinocchio model), so its rows are ClosedLoop's to the last bit; core/loop.py
chooses it (core/compiled_loop.py builds it) and ClosedLoop stays the reference.
"""

import numpy as np

from libc.math cimport NAN, sqrt

from coordtool.kernels.arm import PinocchioArm

from coordtool.kernels.arm cimport arm_kinematics, arm_pose
from coordtool.kernels.checks cimport MAX_U, need_shape, need_size
from coordtool.kernels.guard cimport limit_damp, limit_push
from coordtool.kernels.laws cimport (
    compose, perceptive_ptr, record_row_ptr, task_space_ptr, world_arm,
)
from coordtool.kernels.path cimport DesiredPath
from coordtool.kernels.plan cimport PlanTable
from coordtool.kernels.plant cimport ArmLag, BaseLag, arc, normal_draws
from coordtool.kernels.polyline cimport ProjC
from coordtool.kernels.so3 cimport load_matrix
from coordtool.kernels.tracking cimport Tracker

cdef enum:
    _ROW = 22  # the floats of a trace row (laws.record_row_ptr; core.trace.ROW_WIDTH)

TRADITIONAL_LAW = 0
PERCEPTIVE_LAW = 1


cdef class LoopKernel:
    """One controller's closed loop from its first step, compiled (see the module).

    The plant's state arrays (base, wheel, q, qd) and lag kernels are the Plant's own,
    updated in place; the desired path and the plan are the controller's, the contour
    tracker the ClosedLoop's. What else the loop keeps (the measurement, the plan's
    segments and nominal robot, s*) is held here from the initial measurement on, as the
    Python objects hold it.
    """

    cdef object arm
    cdef int n, law
    cdef double dt, t0, complete, rest
    cdef double T_base_arm[16]
    cdef double half_r, r_over_w, k_r, k_null, damping
    cdef double k_b, k_a, k_posture, lead_tol
    cdef double J_bu_inv[4]
    cdef bint world_reference, guard_active, slip, noisy
    cdef double gain, damper_rate, slip_v, slip_w, noise_m, noise_rad, noise_q
    cdef Py_ssize_t release_every, release_behind
    cdef double[::1] zone_lo, zone_hi, stop_lo, stop_hi, scale
    cdef BaseLag base_lag
    cdef ArmLag arm_lag
    cdef double[::1] base, wheel, q, qd
    cdef DesiredPath path
    cdef Tracker tracker
    cdef PlanTable table
    cdef Py_ssize_t k_b_seg, k_a_seg
    cdef double s_star
    # the measurement of the coming step
    cdef double m_base[3]
    cdef double m_q[MAX_U]
    cdef double m_d_b
    # the plan's nominal robot (perceptive): base pose, distance, joints, arm kinematics
    cdef double n_base[3]
    cdef double n_q[MAX_U]
    cdef double n_T[16]
    cdef double n_J[6 * MAX_U]
    cdef double n_d
    cdef double no_push[MAX_U]  # the perceptive law's u0, zero (PerceptiveController._no_push)
    cdef double p_last[6]  # end-effector positions of the last two rows
    cdef readonly Py_ssize_t k
    cdef readonly double d_b, progress
    cdef readonly bint done

    def __init__(self, int law, arm, const double[:, ::1] T_base_arm, double half_r,
                 double r_over_w, double t0, double dt, tuple gains, tuple perceptive,
                 tuple guard, const double[::1] scale, BaseLag base_lag not None,
                 ArmLag arm_lag not None, double[::1] base, double[::1] wheel, double[::1] q,
                 double[::1] qd, double d_b, tuple noise, DesiredPath path not None,
                 Tracker tracker not None, PlanTable table, const double[::1] m_base,
                 double m_d_b, const double[::1] m_q, tuple rules):
        """A kernel for a loop that has taken no step yet (core/compiled_loop.py makes it).

        Args:
            law: TRADITIONAL_LAW or PERCEPTIVE_LAW; arm: the robot's PinocchioArm.
            T_base_arm: (4, 4) the arm's mounting; half_r, r_over_w: the base's geometry.
            t0, dt: the first instant and the control period [s].
            gains: (k_r, k_null, damping); perceptive: (k_b, k_a, k_posture, lead_tol_m,
                world_reference, J_bu_inv (2, 2)).
            guard: (active, gain, damper_rate, zone_lo, zone_hi, stop_lo, stop_hi) of
                core.limits' LimitGuard; scale: (2+n,) W^-1/2 of the pseudo-inverse.
            base_lag, arm_lag, base, wheel, q, qd, d_b: the Plant's kernels and state.
            noise: (slip, slip_v_std, slip_omega_std, noisy, base_noise_m, base_noise_rad,
                joint_noise_rad).
            path: the controller's desired path; tracker: the loop's PathTracker on it,
                stepped in place.
            table: the plan (perceptive) or None.
            m_base, m_d_b, m_q: the loop's first measurement.
            rules: core.loop's (COMPLETE_FRACTION, REST_SPEED_MPS, steps between releases of
                path nodes, RELEASE_BEHIND).
        """
        cdef int i
        self.n = q.shape[0]
        if not 1 <= self.n <= MAX_U - 2 or law not in (TRADITIONAL_LAW, PERCEPTIVE_LAW):
            raise ValueError(f"LoopKernel: law {law} with {self.n} joints")
        if law == PERCEPTIVE_LAW and table is None:
            raise ValueError("LoopKernel: the perceptive law needs its plan")
        need_shape(T_base_arm.shape[0], T_base_arm.shape[1], 4, 4, "LoopKernel", "T_base_arm")
        need_size(scale.shape[0], self.n + 2, "LoopKernel", "scale")
        need_size(base.shape[0], 3, "LoopKernel", "base")
        need_size(wheel.shape[0], 2, "LoopKernel", "wheel")
        need_size(qd.shape[0], self.n, "LoopKernel", "qd")
        need_size(m_base.shape[0], 3, "LoopKernel", "m_base")
        need_size(m_q.shape[0], self.n, "LoopKernel", "m_q")
        if not isinstance(arm, PinocchioArm) or arm.n != self.n:
            raise ValueError(f"LoopKernel: arm is {type(arm).__name__}; expected a "
                             f"PinocchioArm of {self.n} joints")
        arm.kinematics(np.zeros(self.n), np.empty((4, 4)), np.empty((6, self.n)))  # complete
        self.law, self.arm, self.t0, self.dt = law, arm, t0, dt
        load_matrix(T_base_arm, self.T_base_arm)
        self.half_r, self.r_over_w = half_r, r_over_w
        self.k_r, self.k_null, self.damping = gains
        self.k_b, self.k_a, self.k_posture, self.lead_tol, self.world_reference, J = perceptive
        cdef const double[:, :] Jv = J
        need_shape(Jv.shape[0], Jv.shape[1], 2, 2, "LoopKernel", "J_bu_inv")
        self.J_bu_inv[0], self.J_bu_inv[1] = Jv[0, 0], Jv[0, 1]
        self.J_bu_inv[2], self.J_bu_inv[3] = Jv[1, 0], Jv[1, 1]
        self.guard_active, self.gain, self.damper_rate = guard[:3]
        self.zone_lo, self.zone_hi, self.stop_lo, self.stop_hi = guard[3:]
        need_size(self.zone_lo.shape[0], self.n, "LoopKernel", "zone_lo")
        need_size(self.zone_hi.shape[0], self.n, "LoopKernel", "zone_hi")
        need_size(self.stop_lo.shape[0], self.n, "LoopKernel", "stop_lo")
        need_size(self.stop_hi.shape[0], self.n, "LoopKernel", "stop_hi")
        self.scale = scale.copy()
        self.base_lag, self.arm_lag = base_lag, arm_lag
        self.base, self.wheel, self.q, self.qd, self.d_b = base, wheel, q, qd, d_b
        (self.slip, self.slip_v, self.slip_w, self.noisy, self.noise_m, self.noise_rad,
         self.noise_q) = noise
        if tracker.path is not path:
            raise ValueError("LoopKernel: the tracker follows another path")
        self.path, self.tracker, self.table = path, tracker, table
        self.complete, self.rest, self.release_every, self.release_behind = rules
        if self.release_every < 1:
            raise ValueError(f"LoopKernel: release_every {self.release_every}; expected >= 1")
        self.k_b_seg = self.k_a_seg = self.k = 0
        self.s_star = 0.0
        self.progress = 0.0
        for i in range(6):
            self.p_last[i] = NAN
        for i in range(3):
            self.m_base[i] = self.n_base[i] = m_base[i]
        for i in range(self.n):
            self.m_q[i] = self.n_q[i] = m_q[i]
            self.no_push[i] = 0.0
        self.m_d_b = self.n_d = m_d_b
        arm_kinematics(self.arm, self.n_q, self.n_T, self.n_J)

    @property
    def draws_per_step(self):
        """Normal draws a step takes (the Plant's rule, plant.pyx normal_draws)."""
        return normal_draws(self.slip, self.noisy, self.n)

    @property
    def last_positions(self):
        """(6,) the end-effector positions of rows k & 1 = 0 and 1 (ClosedLoop's _p)."""
        return [self.p_last[i] for i in range(6)]

    @property
    def measurement(self):
        """(base (3,), d_b, q (n,)) the measurement of the coming step."""
        return ([self.m_base[i] for i in range(3)], self.m_d_b,
                [self.m_q[i] for i in range(self.n)])

    def run(self, const double[:, ::1] twists, const unsigned char[:, ::1] blocked,
            const double[::1] noise, Py_ssize_t n_cmd, double[:, ::1] f, double[:, ::1] u,
            double[:, ::1] base, double[:, ::1] q, unsigned char[:, ::1] blocked_out,
            double[::1] progress, Py_ssize_t row0):
        """Step over the instants of twists (N, 6), blocked (N, 2) (base, arm); the rows go
        to row0.. of the recorder's buffers f, u, base, q, blocked_out, progress.

        noise: the N steps' normal draws (draws_per_step each, in the plant's order).
        Returns the steps taken: N, or fewer when the run is done (after step n_cmd, the
        path completed and the end-effector at rest; then ``done`` is set).
        """
        cdef Py_ssize_t N = twists.shape[0], i, r, kb
        cdef Py_ssize_t per = normal_draws(self.slip, self.noisy, self.n)
        need_shape(N, twists.shape[1], N, 6, "LoopKernel.run", "twists")
        need_shape(blocked.shape[0], blocked.shape[1], N, 2, "LoopKernel.run", "blocked")
        if noise.shape[0] < N * per or row0 < 0 or f.shape[0] < row0 + N:
            raise ValueError(f"LoopKernel.run: {noise.shape[0]} draws and rows from {row0} "
                             f"of {f.shape[0]} for {N} steps")
        r = f.shape[0]
        need_shape(r, f.shape[1], r, _ROW, "LoopKernel.run", "f")
        need_shape(u.shape[0], u.shape[1], r, self.n + 2, "LoopKernel.run", "u")
        need_shape(base.shape[0], base.shape[1], r, 3, "LoopKernel.run", "base")
        need_shape(q.shape[0], q.shape[1], r, self.n, "LoopKernel.run", "q")
        need_shape(blocked_out.shape[0], blocked_out.shape[1], r, 2, "LoopKernel.run",
                   "blocked_out")
        need_size(progress.shape[0], f.shape[0], "LoopKernel.run", "progress")
        if self.done:
            return 0
        for i in range(N):
            r = row0 + i
            kb = self.k
            self._step(&twists[i, 0], blocked[i, 0], blocked[i, 1],
                       &noise[i * per] if per else NULL, &f[r, 0], &u[r, 0], &base[r, 0],
                       &q[r, 0], &blocked_out[r, 0], &progress[r])
            if kb >= n_cmd and self._at_rest():
                self.done = True
                return i + 1
        return N

    cdef bint _at_rest(self) noexcept:
        """ClosedLoop.done() without its step-count guard (the caller's k >= n_cmd >= 1)."""
        cdef Py_ssize_t a = 3 * ((self.k - 1) & 1), b = 3 * (self.k & 1)
        cdef double dx, dy, dz
        if self.k < 2 or not self.progress >= self.complete:
            return False
        dx = self.p_last[a] - self.p_last[b]
        dy = self.p_last[a + 1] - self.p_last[b + 1]
        dz = self.p_last[a + 2] - self.p_last[b + 2]
        return sqrt(dx * dx + dy * dy + dz * dz) / self.dt < self.rest

    cdef int _step(self, const double* twist, bint blocked_base, bint blocked_arm,
                   const double* noise, double* row, double* u, double* base_out,
                   double* q_out, unsigned char* blocked_out, double* progress) except -1:
        """ClosedLoop.step: control, track, record, advance the plant, measure."""
        cdef double t = self.t0 + self.k * self.dt, s_d = self.path.s
        cdef double R[9]
        cdef double p[3]
        cdef double p_ref[3]
        cdef double R_ref[9]
        cdef double Ta[16]
        cdef double Rw[9]
        cdef double pw[3]
        cdef double s_star = NAN, s_a = NAN, s_b = NAN, contour, lag, s_ee
        cdef Py_ssize_t i, mark
        if self.law == TRADITIONAL_LAW:
            self._traditional(twist, u, R, p, p_ref, R_ref)
        else:
            self._perceptive(twist, u, R, p, p_ref, R_ref, &s_b, &s_a)
            s_star = self.s_star
        if self.noisy:  # the tracker and the row take the true pose
            arm_pose(self.arm, &self.q[0], Ta)
            world_arm(&self.base[0], self.T_base_arm, Rw, pw)
            compose(Rw, pw, Ta, R, p)
        self.tracker.update_ptr(p, R, t, &contour, &s_ee, &lag)
        if self.k % self.release_every == 0:  # the path far behind the tracker is not used again
            mark = self.tracker.k - self.release_behind
            if self.law == TRADITIONAL_LAW:  # the controller's release_before(mark)
                self.path.release_before(mark)
            else:
                i = min(mark, min(self.k_b_seg, self.k_a_seg) - self.release_behind)
                self.table.release_before(i)
                self.path.release_before(i)
            self.path.polyline.release_before(mark)  # ClosedLoop.step's: the tracker's alone
        if self.path.s <= 0.0:
            self.progress = 1.0
        else:
            s_ee = s_ee / self.path.s
            self.progress = s_ee if s_ee < 1.0 else 1.0
        record_row_ptr(row, t, R, p, p_ref, R_ref, contour, lag, s_d, s_star, s_a, s_b)
        for i in range(3):
            base_out[i] = self.m_base[i]
            self.p_last[3 * (self.k & 1) + i] = p[i]
        for i in range(self.n):
            q_out[i] = self.m_q[i]
        blocked_out[0], blocked_out[1] = blocked_base, blocked_arm
        progress[0] = self.progress
        self._plant(u, blocked_base, blocked_arm, noise)
        self.k += 1
        return 0

    cdef int _traditional(self, const double* twist, double* u, double* R, double* p,
                          double* p_ref, double* R_ref) except -1:
        """TraditionalController.step: eq. 11-12 against r_d(t), then r_d advances."""
        cdef double Ta[16]
        cdef double Ja[6 * MAX_U]
        cdef double u0[MAX_U]
        cdef int i
        for i in range(3):
            p_ref[i] = self.path._p[i]
        for i in range(9):
            R_ref[i] = self.path._R[i]
        arm_kinematics(self.arm, self.m_q, Ta, Ja)
        limit_push(self.n, self.guard_active, self.gain, &self.zone_lo[0], &self.zone_hi[0],
                   self.m_q, u0)
        task_space_ptr(u, R, p, Ja, Ta, self.m_base, self.T_base_arm, p_ref, R_ref, twist,
                       self.k_r, self.k_null, self.damping, self.half_r, self.r_over_w, u0,
                       &self.scale[0], self.n)
        limit_damp(self.n, self.guard_active, self.damper_rate, &self.stop_lo[0], &self.stop_hi[0], &u[2], self.m_q)
        self.path.advance_ptr(twist, self.dt)
        return 0

    cdef int _extend(self, const double* twist) except -1:
        """MotionPlan.extend: the nominal robot under eq. 11-12 takes the new command."""
        cdef double p_d[3]
        cdef double R_d[9]
        cdef double un[MAX_U]
        cdef double u0[MAX_U]
        cdef double R[9]
        cdef double p[3]
        cdef double s_before = self.path.s, v, omega, sdot
        cdef int i
        for i in range(3):
            p_d[i] = self.path._p[i]
        for i in range(9):
            R_d[i] = self.path._R[i]
        if not self.path.advance_ptr(twist, self.dt):
            return 0  # a hold: no length in s, nothing to plan
        limit_push(self.n, self.guard_active, self.gain, &self.zone_lo[0], &self.zone_hi[0],
                   self.n_q, u0)
        task_space_ptr(un, R, p, self.n_J, self.n_T, self.n_base, self.T_base_arm, p_d, R_d,
                       twist, self.k_r, self.k_null, self.damping, self.half_r,
                       self.r_over_w, u0, &self.scale[0], self.n)
        limit_damp(self.n, self.guard_active, self.damper_rate, &self.stop_lo[0], &self.stop_hi[0], &un[2], self.n_q)
        sdot = (self.path.s - s_before) / self.dt
        self.table.set_last_motion_ptr(un, self.n_J, self.n_q, self.dt, sdot, &v, &omega)
        arc(&self.n_base[0], &self.n_base[1], &self.n_base[2], v, omega, self.dt)
        self.n_d += v * self.dt
        arm_kinematics(self.arm, self.n_q, self.n_T, self.n_J)
        self.table.append_node_ptr(self.path.s, self.n_d, self.n_base[2], self.n_T, self.n_q)
        return 0

    cdef int _perceptive(self, const double* twist, double* u, double* R, double* p,
                         double* p_ref, double* R_ref, double* s_b, double* s_a) except -1:
        """PerceptiveController.step: the plan takes the command, s_b and s_a are located
        from the measurement, eq. 16 at s* = min(s_b, s_a)."""
        cdef double Ta[16]
        cdef double Ja[6 * MAX_U]
        cdef ProjC pb, pa
        self._extend(twist)
        arm_kinematics(self.arm, self.m_q, Ta, Ja)
        self.table.project_base_c(self.m_d_b, self.m_base[2], self.k_b_seg, &pb)
        self.table.project_arm_c(Ta, self.k_a_seg, &pa)
        self.k_b_seg, self.k_a_seg = pb.k, pa.k
        self.s_star = perceptive_ptr(
            u, R, p, p_ref, R_ref, self.table, self.path, pb.s, pa.s, self.s_star, self.dt,
            Ja, Ta, self.m_q, self.m_base, self.m_d_b, self.T_base_arm, self.J_bu_inv,
            self.k_b, self.k_a, self.k_posture, self.damping, self.lead_tol,
            self.world_reference, self.no_push, &self.scale[2])
        limit_damp(self.n, self.guard_active, self.damper_rate, &self.stop_lo[0], &self.stop_hi[0], &u[2], self.m_q)
        s_b[0], s_a[0] = pb.s, pa.s
        return 0

    cdef void _plant(self, const double* u, bint blocked_base, bint blocked_arm,
                     const double* noise) noexcept:
        """Plant.step then Plant.measure, their normal draws from noise."""
        cdef double v_scale = 1.0, w_scale = 1.0
        cdef Py_ssize_t i
        if self.slip:
            v_scale, w_scale = 1.0 + noise[0] * self.slip_v, 1.0 + noise[1] * self.slip_w
            noise = noise + 2
        if blocked_base:
            self.wheel[0] = self.wheel[1] = 0.0
        else:
            self.d_b = self.base_lag.step_ptr(u, v_scale, w_scale, self.d_b)
        if blocked_arm:
            for i in range(self.n):
                self.qd[i] = 0.0
        else:
            self.arm_lag.step_ptr(&u[2])
        if not self.noisy:
            for i in range(3):
                self.m_base[i] = self.base[i]
            for i in range(self.n):
                self.m_q[i] = self.q[i]
            self.m_d_b = self.d_b
            return
        self.m_base[0] = self.base[0] + noise[0] * self.noise_m
        self.m_base[1] = self.base[1] + noise[1] * self.noise_m
        self.m_base[2] = self.base[2] + noise[2] * self.noise_rad
        self.m_d_b = self.d_b + noise[0] * self.noise_m
        for i in range(self.n):
            self.m_q[i] = self.q[i] + noise[3 + i] * self.noise_q
