// The Control agents that run compiled: the Joint agent (mmagents/agents/joint.py) and the
// Mobile base agent (mobile_base.py). Each decides from the round's DKM pass alone, as its
// Python twin does, keeps its move to a scene's margin (control.py's _kept_clear), and
// learns which way its accepted moves went.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "kinematics.hpp"
#include "policies.hpp"
#include "rotations.hpp"
#include "sweep.hpp"
#include "world.hpp"

namespace mmagents {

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
  bool shortens = false;  // a move that would leave the margin is cut short (exact footsteps)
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

// An INFORM's content: the round's state, its f_Obj, its q (nq,) and the supervisor's DKM
// pass there (shared read-only by the agents).
struct Inform {
  const State& state;
  double f_obj;
  const Eigen::VectorXd& q;
  const Snapshot& snapshot;
};

// The agent's own coordinates of q as `proposal` moves them (Supervisor._moved's write, and
// Kinematics.q of the proposed state: the other coordinates are the round's).
inline void set_own(Eigen::VectorXd& q, const Agent& agent, const Proposal& proposal) {
  if (agent.is_base)
    set_base(q, agent.idx_q, proposal.base);
  else
    set_joint(q, agent.idx_q, agent.continuous, proposal.value);
}

// JointAgent.cut: the joint `fraction` of the way to its moved value (a straight line in it).
inline Proposal joint_cut(const Agent& agent, const State& state, const Proposal& moved,
                          double fraction) {
  const double start = state.joints[agent.index];
  Proposal cut = moved;
  cut.value = start + fraction * (moved.value - start);
  return cut;
}

// MobileBaseAgent.cut: the base `fraction` of the way to the moved one's, on its drive, turn
// or arc (pin.integrate of pin.difference, then the State's base of that q).
inline Proposal base_cut(const Agent& agent, const pinocchio::Model& model,
                         const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to,
                         const Proposal& moved, double fraction, double theta_from) {
  Eigen::VectorXd delta(model.nv), q(model.nq);
  pinocchio::difference(model, q_from, q_to, delta);
  const Eigen::VectorXd step = delta * fraction;
  pinocchio::integrate(model, q_from, step, q);
  const int i = agent.idx_q;
  Proposal cut = moved;
  // The heading turned by the fraction of the move's turn, continuous with the path's.
  cut.base = {q[i], q[i + 1], theta_from + step[agent.idx_v + 2]};
  return cut;
}

// ControlAgent._kept_clear: the proposal if its motion keeps the world's margin, else cut
// short (an agent that shortens) at the last point that keeps it, if that still lowers
// f_Obj by a fresh DKM pass there, else none.
inline std::optional<Proposal> kept_clear(const Agent& agent, const Proposal& proposal,
                                          const Inform& inform, const Vec3& target, World& world,
                                          Kinematics& kinematics) {
  Eigen::VectorXd q_to = inform.q;
  set_own(q_to, agent, proposal);
  const double reach = world.reach(inform.q, q_to);
  if (reach >= 1.0) return proposal;
  if (!agent.shortens || reach <= 0.0) return std::nullopt;
  Proposal cut = agent.is_base
                     ? base_cut(agent, kinematics.model(), inform.q, q_to, proposal, reach,
                                inform.state.base.theta)
                     : joint_cut(agent, inform.state, proposal, reach);
  Eigen::VectorXd q = inform.q;
  set_own(q, agent, cut);
  Snapshot there;
  kinematics.snapshot(q, there);
  cut.f_obj = there.cost(target);
  if (cut.f_obj >= inform.f_obj) return std::nullopt;
  return cut;
}

// ControlAgent.decide: the best move, kept to the world's margin (none: no scene).
inline std::optional<Proposal> decide(Agent& agent, int self, const Inform& inform,
                                      const Vec3& target, World* world,
                                      Kinematics& kinematics) {
  const Snapshot& snap = inform.snapshot;
  agent.kept = agent.is_base
                   ? base_best_move(agent, self, inform.state, inform.f_obj, target, snap)
                   : joint_best_move(agent, self, inform.state, inform.f_obj, target, snap);
  if (agent.kept && world != nullptr)
    agent.kept = kept_clear(agent, *agent.kept, inform, target, *world, kinematics);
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
