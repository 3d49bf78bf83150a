// The Control agents that run compiled: the Joint agent (mmagents/agents/joint.py) and the
// Mobile base agent (mobile_base.py). Each decides from the round's DKM pass alone, as its
// Python twin does, and learns which way its accepted moves went.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "policies.hpp"
#include "rotations.hpp"
#include "sweep.hpp"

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

// The robot's state: the base (x [m], y [m], theta [rad]) if any, and the joint values.
struct State {
  Base base{0.0, 0.0, 0.0};
  std::vector<double> joints;
};

// A PROPOSE's content: who, which move, f_Obj after it [m], and the moved coordinate(s).
struct Proposal {
  int agent = -1;  // the agent's place in the team
  Move move = UP;
  double f_obj = 0.0;
  double value = 0.0;  // a joint's new value [rad or m]
  Base base{0.0, 0.0, 0.0};  // the base's, for the base agent
};

// What one Control agent drives and how it sizes its moves.
struct Agent {
  bool is_base = false;
  // A Joint agent: its joint's place in the state's values, its q and v columns, its limits.
  int index = -1;
  int idx_q = 0, idx_v = 0;
  bool prismatic = false, continuous = false;
  double lower = 0.0, upper = 0.0;
  StepPolicy footstep;  // a joint's, or the base's translation
  StepPolicy rotation;  // the base's rotation
  std::optional<Proposal> kept;  // this round's proposal, until it is accepted
};

inline Vec3 linear(const Snapshot& snap, int column) {
  return {snap.columns(0, column), snap.columns(1, column), snap.columns(2, column)};
}

inline Vec3 angular(const Snapshot& snap, int column) {
  return {snap.columns(3, column), snap.columns(4, column), snap.columns(5, column)};
}

// JointAgent.best_move
inline std::optional<Proposal> joint_best_move(const Agent& agent, int self, const State& state,
                                               double f_obj, const Vec3& target,
                                               const Snapshot& snap) {
  const Vec3& p = snap.effector;
  const Vec3 offset{p.x - target.x, p.y - target.y, p.z - target.z};
  const Vec3 velocity = linear(snap, agent.idx_v);
  const Vec3 axis = angular(snap, agent.idx_v);
  const Vec3 bent = bend(axis, velocity);
  Twist twist;
  if (snap.alignment) twist = snap.alignment->about(axis);
  const JointSweep sweep{state.joints[agent.index], agent.lower, agent.upper, offset, velocity,
                         agent.prismatic ? nullptr : &bent, twist};
  const std::optional<JointMove> move =
      agent.footstep.kind == PolicyKind::EXACT ? exact_joint_move(agent.footstep, sweep, f_obj)
                                               : fixed_joint_move(agent.footstep, sweep, f_obj);
  if (!move) return std::nullopt;
  Proposal proposal;
  proposal.agent = self;
  proposal.move = move->move;
  proposal.f_obj = move->after;
  proposal.value = move->value;
  return proposal;
}

// MobileBaseAgent.best_move
inline std::optional<Proposal> base_best_move(const Agent& agent, int self, const State& state,
                                              double f_obj, const Vec3& target,
                                              const Snapshot& snap) {
  const Vec3& p = snap.effector;
  const Vec3 offset{p.x - target.x, p.y - target.y, p.z - target.z};
  const Vec3 heading = linear(snap, agent.idx_v);
  const Vec3 turning = linear(snap, agent.idx_v + 2);
  const Vec3 axis = angular(snap, agent.idx_v + 2);
  Twist twist;
  if (snap.alignment) twist = snap.alignment->about(axis);
  const BaseSweep sweep{state.base, offset, heading, turning, bend(axis, turning), axis, twist};
  const std::optional<BaseMove> move =
      agent.footstep.kind == PolicyKind::EXACT
          ? exact_base_move(agent.footstep, agent.rotation, sweep, f_obj)
          : fixed_base_move(agent.footstep, agent.rotation, sweep, f_obj);
  if (!move) return std::nullopt;
  Proposal proposal;
  proposal.agent = self;
  proposal.move = move->move;
  proposal.f_obj = move->after;
  proposal.base = move->base;
  return proposal;
}

// ControlAgent.decide (no scene: a scene's solves run on the Python agents).
inline std::optional<Proposal> decide(Agent& agent, int self, const State& state, double f_obj,
                                      const Vec3& target, const Snapshot& snap) {
  agent.kept = agent.is_base ? base_best_move(agent, self, state, f_obj, target, snap)
                             : joint_best_move(agent, self, state, f_obj, target, snap);
  return agent.kept;
}

// ControlAgent.execute and accepted: the footstep learns which way the move went.
inline bool execute(Agent& agent) {
  if (!agent.kept) return false;
  const Move move = agent.kept->move;
  if (!agent.is_base) {
    agent.footstep.accepted(move == UP ? 1 : -1);
  } else if (move == FORWARD || move == BACKWARD) {
    agent.footstep.accepted(move == FORWARD ? 1 : -1);
  } else {
    agent.rotation.accepted(move == LEFT || move == ARC_LEFT ? 1 : -1);
  }
  return true;
}

inline void reset(Agent& agent) {
  agent.kept.reset();
  agent.footstep.reset();
  agent.rotation.reset();
}

}  // namespace mmagents
