// The DKM and the State -> q writes (mmagents/robot/kinematics.py): Kinematics.snapshot,
// its Snapshot, set_base and set_joint, the same Pinocchio calls as the Python's.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "policies.hpp"
#include "rotations.hpp"

namespace mmagents {

// One DKM pass at a configuration (Snapshot): the effector's position, its
// LOCAL_WORLD_ALIGNED Jacobian (6 x nv, a column per velocity coordinate), the alignment.
struct Snapshot {
  Vec3 effector{0.0, 0.0, 0.0};
  Eigen::Matrix<double, 6, Eigen::Dynamic> columns;
  std::optional<Alignment> alignment;

  // f_Obj here: the distance to the target [m], or with an alignment the pose cost.
  double cost(const Vec3& target) const {
    const double p[3] = {effector.x, effector.y, effector.z};
    const double t[3] = {target.x, target.y, target.z};
    const double distance = py_dist(p, t);
    if (!alignment) return distance;
    return std::sqrt(distance * distance + alignment->term());
  }
};

// set_base: a base (x [m], y [m], theta [rad]) into a planar joint's four coordinates of q.
inline void set_base(Eigen::VectorXd& q, int idx_q, const Base& base) {
  q[idx_q] = base.x;
  q[idx_q + 1] = base.y;
  q[idx_q + 2] = std::cos(base.theta);
  q[idx_q + 3] = std::sin(base.theta);
}

// set_joint: one joint value [rad or m] into q (cos and sin for a continuous joint).
inline void set_joint(Eigen::VectorXd& q, int idx_q, bool continuous, double value) {
  if (continuous) {
    q[idx_q] = std::cos(value);
    q[idx_q + 1] = std::sin(value);
  } else {
    q[idx_q] = value;
  }
}

// Kinematics: the DKM of one robot, on its own Pinocchio data; a pose target's aim set for
// the attempt.
class Kinematics {
 public:
  Kinematics(const pinocchio::Model& model, pinocchio::FrameIndex frame)
      : model_(model), data_(model), frame_(frame), jacobian_(6, model.nv) {}

  const pinocchio::Model& model() const { return model_; }
  const Aim& aim() const { return aim_; }
  void set_aim(const Aim& aim) { aim_ = aim; }

  // Kinematics.snapshot: one DKM pass (Pinocchio's frame Jacobian, which also places the
  // frame) and, for a pose target, the alignment.
  void snapshot(const Eigen::VectorXd& q, Snapshot& snap) {
    jacobian_.setZero();
    pinocchio::computeFrameJacobian(model_, data_, q, frame_, pinocchio::LOCAL_WORLD_ALIGNED,
                                    jacobian_);
    const pinocchio::SE3& placement = data_.oMf[frame_];
    const auto& t = placement.translation();
    snap.effector = {t[0], t[1], t[2]};
    snap.columns = jacobian_;
    if (aim_.set) {
      const auto& r = placement.rotation();
      const Matrix9 rotation{r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1),
                             r(1, 2), r(2, 0), r(2, 1), r(2, 2)};
      snap.alignment = align(rotation, aim_);
    } else {
      snap.alignment.reset();
    }
  }

  // Kinematics.placement: the effector's placement at q by the same two Pinocchio calls
  // (forwardKinematics, then updateFramePlacement), so the same numbers.
  const pinocchio::SE3& placement(const Eigen::VectorXd& q) {
    pinocchio::forwardKinematics(model_, data_, q);
    return pinocchio::updateFramePlacement(model_, data_, frame_);
  }

 private:
  const pinocchio::Model& model_;
  pinocchio::Data data_;
  pinocchio::FrameIndex frame_;
  pinocchio::Data::Matrix6x jacobian_;
  Aim aim_;
};

}  // namespace mmagents
