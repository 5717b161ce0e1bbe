// A serial arm as a Pinocchio model built joint by joint from numbers, and its kinematics.
//
// The Python side reads the joints of its own pinocchio.Model (placements, axes, parents)
// and the end-effector frame, and rebuilds the same model here, so that one call computes
// the end-effector pose and frame Jacobian with Pinocchio's C++ templates (header-only:
// nothing is linked, no object crosses between the two libraries).
//
// q is coordtool's: one coordinate per joint (n = Pinocchio's nv), a continuous joint's
// angle included; the kernel makes Pinocchio's configuration from it (cos, sin for a
// continuous joint, whose nq is 2), as core/joints.py ArmJoints.configuration does.
#pragma once

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace coordtool {

// The joint kinds the arm may have (the order of ARM_JOINT_KINDS in arm.pyx); the last four
// are continuous (unbounded revolute) joints.
enum JointKind { RX = 0, RY, RZ, R_AXIS, PX, PY, PZ, P_AXIS, RUBX, RUBY, RUBZ, RUB_AXIS };

class ArmModel {
 public:
  // placement: row-major rotation (9) then translation (3) of the joint in its parent.
  int add_joint(int kind, int parent, const double* placement, const double* axis) {
    if (data_) throw std::invalid_argument("add_joint after set_frame");
    if (parent < 0 || parent >= model_.njoints) throw std::invalid_argument("bad parent joint");
    const pinocchio::SE3 M = se3(placement);
    const std::string name = "joint_" + std::to_string(model_.njoints);
    const Eigen::Vector3d a(axis[0], axis[1], axis[2]);
    pinocchio::JointIndex id;
    switch (kind) {
      case RX: id = model_.addJoint(parent, pinocchio::JointModelRX(), M, name); break;
      case RY: id = model_.addJoint(parent, pinocchio::JointModelRY(), M, name); break;
      case RZ: id = model_.addJoint(parent, pinocchio::JointModelRZ(), M, name); break;
      case R_AXIS:
        id = model_.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(a), M, name);
        break;
      case PX: id = model_.addJoint(parent, pinocchio::JointModelPX(), M, name); break;
      case PY: id = model_.addJoint(parent, pinocchio::JointModelPY(), M, name); break;
      case PZ: id = model_.addJoint(parent, pinocchio::JointModelPZ(), M, name); break;
      case P_AXIS:
        id = model_.addJoint(parent, pinocchio::JointModelPrismaticUnaligned(a), M, name);
        break;
      case RUBX: id = model_.addJoint(parent, pinocchio::JointModelRUBX(), M, name); break;
      case RUBY: id = model_.addJoint(parent, pinocchio::JointModelRUBY(), M, name); break;
      case RUBZ: id = model_.addJoint(parent, pinocchio::JointModelRUBZ(), M, name); break;
      case RUB_AXIS:
        id = model_.addJoint(parent, pinocchio::JointModelRevoluteUnboundedUnaligned(a), M,
                             name);
        break;
      default: throw std::invalid_argument("unknown joint kind");
    }
    // every kind has one coordinate (nv 1): joint id's coordinate is q[id - 1]
    idx_q_.push_back(model_.joints[id].idx_q());
    unbounded_.push_back(kind >= RUBX);
    return static_cast<int>(id);
  }

  // The end-effector frame, fixed to parent_joint at placement; the model is complete.
  void set_frame(int parent_joint, const double* placement) {
    if (parent_joint < 0 || parent_joint >= model_.njoints)
      throw std::invalid_argument("bad frame parent joint");
    ee_ = model_.addFrame(
        pinocchio::Frame("ee", parent_joint, se3(placement), pinocchio::OP_FRAME));
    data_.reset(new pinocchio::Data(model_));
    J_ = pinocchio::Data::Matrix6x::Zero(6, model_.nv);
    q_ = Eigen::VectorXd::Zero(model_.nq);
  }

  // coordtool's coordinates (one per joint, Pinocchio's nv) and Pinocchio's nq
  int n() const { return model_.nv; }
  int nq() const { return model_.nq; }
  bool complete() const { return static_cast<bool>(data_); }

  // q (n): joint coordinates, a continuous joint's angle [rad]. T (row-major 4x4): pose of
  // the end-effector in the arm's root frame; J (row-major 6 x n): its frame Jacobian
  // [v; omega], LOCAL_WORLD_ALIGNED, as pinocchio.computeFrameJacobian gives it (one pass
  // along the frame's support).
  void kinematics(const double* q, double* T, double* J) noexcept {
    const int n = model_.nv;
    configure(q);
    pinocchio::computeFrameJacobian(model_, *data_, q_, ee_, pinocchio::LOCAL_WORLD_ALIGNED,
                                    J_);
    store_pose(T);
    for (int i = 0; i < 6; ++i)
      for (int k = 0; k < n; ++k) J[i * n + k] = J_(i, k);
  }

  // kinematics()'s T alone, bit for bit: computeFrameJacobian's own first half in
  // LOCAL_WORLD_ALIGNED (the forward step of each joint of the frame's support, then the
  // frame's placement), without the Jacobian's pass.
  void pose(const double* q, double* T) noexcept {
    typedef pinocchio::impl::ForwardKinematicZeroStep<
        double, 0, pinocchio::JointCollectionDefaultTpl, Eigen::VectorXd>
        Pass;
    configure(q);
    const pinocchio::Frame& frame = model_.frames[ee_];
    const pinocchio::Model::IndexVector& support = model_.supports[frame.parentJoint];
    for (size_t k = 1; k < support.size(); ++k) {
      const pinocchio::JointIndex i = support[k];
      Pass::run(model_.joints[i], data_->joints[i], Pass::ArgsType(model_, *data_, q_));
    }
    data_->oMf[ee_] = data_->oMi[frame.parentJoint] * frame.placement;
    store_pose(T);
  }

 private:
  // Pinocchio's configuration q_ of coordtool's q (cos, sin of a continuous joint's angle)
  void configure(const double* q) noexcept {
    const int n = model_.nv;
    for (int i = 0; i < n; ++i) {
      const int k = idx_q_[i];
      if (unbounded_[i]) {
        q_[k] = std::cos(q[i]);
        q_[k + 1] = std::sin(q[i]);
      } else {
        q_[k] = q[i];
      }
    }
  }

  // the frame's placement oMf[ee_] into T (row-major 4x4)
  void store_pose(double* T) const noexcept {
    const pinocchio::SE3& M = data_->oMf[ee_];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) T[4 * i + j] = M.rotation()(i, j);
      T[4 * i + 3] = M.translation()(i);
      T[12 + i] = 0.0;
    }
    T[15] = 1.0;
  }

  static pinocchio::SE3 se3(const double* m) {
    Eigen::Matrix3d R;
    R << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
    return pinocchio::SE3(R, Eigen::Vector3d(m[9], m[10], m[11]));
  }

  pinocchio::Model model_;
  std::unique_ptr<pinocchio::Data> data_;
  pinocchio::Data::Matrix6x J_;
  Eigen::VectorXd q_;  // Pinocchio's configuration (nq)
  std::vector<int> idx_q_;  // per joint: its first entry in q_
  std::vector<bool> unbounded_;  // per joint: continuous (q_ holds cos, sin)
  pinocchio::FrameIndex ee_ = 0;
};

}  // namespace coordtool
