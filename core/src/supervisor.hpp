// The Supervisory agent (mmagents/agents/supervisor.py) over the compiled agents: the
// contract-net rounds of one attempt, run in one call. Each round INFORMs the active
// agents (one DKM pass, shared), collects their proposals, accepts the lowest that its own
// DKM confirms (ties: the first agent in order) and has the winner execute it; messages are
// counted as DirectRuntime counts them.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <vector>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "agents.hpp"

namespace mmagents {

// The supervisor's checks (mmagents/agents/checks.py and supervisor.py).
constexpr double DKM_TOLERANCE = 1e-9;
constexpr int STALL_WINDOW = 100;
constexpr double STALL_GAIN = 1e-5;

enum class Status : int { REACHED, NO_IMPROVING_MOVE, ITERATION_LIMIT, STALLED, UNREACHABLE };

// Performatives in mmagents.agents.protocol.Performative's order.
enum Performative : int { INFORM, CFP, PROPOSE, REFUSE, ACCEPT, REJECT, ACK, FAILURE, COUNT };

// An accepted move: the proposal, with f_Obj by the supervisor's DKM.
struct Step {
  Proposal proposal;
  double f_obj;
};

// An agent left out: who, in which round, and why (its proposed f_Obj and the DKM's).
struct Failure {
  int agent;
  int round;
  int reason;  // 0: its f_Obj was not the DKM's; 1: not finite; 2: a base not finite
  double proposed;
  double checked;
};

struct Outcome {
  Status status = Status::ITERATION_LIMIT;
  double f_obj_init = 0.0, f_obj = 0.0;
  std::vector<Step> steps;
  std::vector<std::array<double, 2>> errors;  // a pose target's (position [m], angle [rad])
  std::vector<Failure> failures;
  int rounds = 0;
  std::array<long, COUNT> counts{};
  State state;
};

// One attempt's problem, as the Attempt gives it (SI units).
struct Problem {
  Vec3 target{0.0, 0.0, 0.0};
  double epsilon = 0.0;
  double z_min = 0.0, z_max = 0.0;
  Aim aim;
  double epsilon_rot = M_PI;
  long max_iterations = 0;
};

class Supervisor {
 public:
  Supervisor(const pinocchio::Model& model, pinocchio::FrameIndex frame, std::vector<Agent> agents,
             std::vector<int> joint_q, std::vector<int> joint_continuous, int base_q)
      : model_(model),
        data_(model),
        frame_(frame),
        agents_(std::move(agents)),
        joint_q_(std::move(joint_q)),
        joint_continuous_(std::move(joint_continuous)),
        base_q_(base_q),
        jacobian_(6, model.nv) {}

  // The state's joint value an agent drives (its place), -1 for the base agent.
  int index_of(int agent) const { return agents_[agent].is_base ? -1 : agents_[agent].index; }

  // Supervisor.run: from `start` (q0 its configuration) until the target is met or the
  // attempt ends short; `active` the agents' places, in tie-break order.
  Outcome run(const Eigen::VectorXd& q0, const State& start, const Problem& problem,
              std::vector<int> active, const std::function<void(long, double)>& on_move) {
    for (Agent& agent : agents_) reset(agent);
    aim_ = problem.aim;
    Outcome out;
    out.state = start;
    Eigen::VectorXd q = q0;
    Snapshot snap;
    measured(q, problem.target, snap);
    double f_obj = snap.cost(problem.target);
    out.f_obj_init = out.f_obj = f_obj;
    const bool pose = aim_.set;
    if (pose) out.errors.push_back(errors(snap, problem.target));
    const double epsilon = problem.epsilon;
    if (!(problem.z_min - epsilon <= problem.target.z && problem.target.z <= problem.z_max + epsilon)) {
      out.status = Status::UNREACHABLE;
      return out;
    }
    bool met = is_met(out, f_obj, problem);
    int number = 0;
    std::vector<Proposal> proposals;
    Snapshot after;
    Eigen::VectorXd moved(q.size());
    while (!met && static_cast<long>(out.steps.size()) < problem.max_iterations) {
      number += 1;
      // INFORM (and the first round's CFP) to every active agent; PROPOSE or REFUSE.
      const long n_active = static_cast<long>(active.size());
      out.counts[INFORM] += n_active;
      if (number == 1) out.counts[CFP] += n_active;
      proposals.clear();
      for (int self : active) {
        std::optional<Proposal> proposal =
            decide(agents_[self], self, out.state, f_obj, problem.target, snap);
        if (proposal) proposals.push_back(*proposal);
      }
      out.counts[PROPOSE] += static_cast<long>(proposals.size());
      out.counts[REFUSE] += n_active - static_cast<long>(proposals.size());
      // The lowest proposal the own DKM confirms (sorted stably: ties keep agent order).
      std::stable_sort(proposals.begin(), proposals.end(),
                       [](const Proposal& a, const Proposal& b) { return a.f_obj < b.f_obj; });
      const Proposal* best = nullptr;
      double checked = 0.0;
      for (const Proposal& proposal : proposals) {
        if (!well_formed(proposal, f_obj, number, active, out)) continue;
        moved = q;
        move(moved, proposal);
        measured(moved, problem.target, after);
        checked = after.cost(problem.target);
        if (!(std::fabs(checked - proposal.f_obj) <= DKM_TOLERANCE * (1.0 + checked))) {
          fail(proposal.agent, number, 0, proposal.f_obj, checked, active, out);
        } else if (checked < f_obj) {
          best = &proposal;
          break;
        }
      }
      if (best == nullptr) {
        out.status = Status::NO_IMPROVING_MOVE;
        out.rounds = number;
        return finish(out, met);
      }
      // ACCEPT_PROPOSAL to the winner, REJECT_PROPOSAL to the others; its ACK.
      out.counts[ACCEPT] += 1;
      out.counts[REJECT] += static_cast<long>(active.size()) - 1;
      if (execute(agents_[best->agent])) out.counts[ACK] += 1;
      apply(out.state, *best);
      q = moved;
      std::swap(snap, after);
      f_obj = checked;
      out.steps.push_back({*best, f_obj});
      out.f_obj = f_obj;
      if (pose) out.errors.push_back(errors(snap, problem.target));
      met = is_met(out, f_obj, problem);
      if (on_move) on_move(static_cast<long>(out.steps.size()), f_obj);
      if (!met && stalled(out)) {
        out.status = Status::STALLED;
        out.rounds = number;
        return finish(out, met);
      }
    }
    out.rounds = number;
    out.status = Status::ITERATION_LIMIT;
    return finish(out, met);
  }

 private:
  static Outcome& finish(Outcome& out, bool met) {
    if (met) out.status = Status::REACHED;
    return out;
  }

  bool is_met(const Outcome& out, double f_obj, const Problem& problem) const {
    if (out.errors.empty()) return f_obj < problem.epsilon;
    const auto& last = out.errors.back();
    return last[0] < problem.epsilon && last[1] < problem.epsilon_rot;
  }

  static std::array<double, 2> errors(const Snapshot& snap, const Vec3& target) {
    const double p[3] = {snap.effector.x, snap.effector.y, snap.effector.z};
    const double t[3] = {target.x, target.y, target.z};
    return {py_dist(p, t), snap.alignment->angle()};
  }

  // Kinematics.snapshot: one DKM pass (Pinocchio's frame Jacobian, which also places the
  // frame) and, for a pose target, the alignment.
  void measured(const Eigen::VectorXd& q, const Vec3& target, Snapshot& snap) {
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

  // Supervisor._moved: q with the proposing agent's coordinates as it proposes.
  void move(Eigen::VectorXd& q, const Proposal& proposal) const {
    const Agent& agent = agents_[proposal.agent];
    if (agent.is_base) {
      q[base_q_] = proposal.base.x;
      q[base_q_ + 1] = proposal.base.y;
      q[base_q_ + 2] = std::cos(proposal.base.theta);
      q[base_q_ + 3] = std::sin(proposal.base.theta);
    } else if (joint_continuous_[agent.index]) {
      q[joint_q_[agent.index]] = std::cos(proposal.value);
      q[joint_q_[agent.index] + 1] = std::sin(proposal.value);
    } else {
      q[joint_q_[agent.index]] = proposal.value;
    }
  }

  void apply(State& state, const Proposal& proposal) const {
    const Agent& agent = agents_[proposal.agent];
    if (agent.is_base)
      state.base = proposal.base;
    else
      state.joints[agent.index] = proposal.value;
  }

  // checks.malformed, for what a compiled agent could get wrong: a value that is not finite.
  bool well_formed(const Proposal& proposal, double f_obj, int number, std::vector<int>& active,
                   Outcome& out) {
    int reason = -1;
    if (!std::isfinite(proposal.f_obj))
      reason = 1;
    else if (agents_[proposal.agent].is_base &&
             !(std::isfinite(proposal.base.x) && std::isfinite(proposal.base.y) &&
               std::isfinite(proposal.base.theta)))
      reason = 2;
    if (reason < 0) return true;
    fail(proposal.agent, number, reason, proposal.f_obj, f_obj, active, out);
    return false;
  }

  void fail(int agent, int number, int reason, double proposed, double checked,
            std::vector<int>& active, Outcome& out) {
    auto place = std::find(active.begin(), active.end(), agent);
    if (place == active.end()) return;
    active.erase(place);
    out.failures.push_back({agent, number, reason, proposed, checked});
    out.counts[FAILURE] += 1;
  }

  static bool stalled(const Outcome& out) {
    const auto& steps = out.steps;
    const long n = static_cast<long>(steps.size());
    if (n < STALL_WINDOW) return false;
    const double before = n > STALL_WINDOW ? steps[n - STALL_WINDOW - 1].f_obj : out.f_obj_init;
    return before - steps[n - 1].f_obj < STALL_GAIN;
  }

  const pinocchio::Model& model_;
  pinocchio::Data data_;
  pinocchio::FrameIndex frame_;
  std::vector<Agent> agents_;
  std::vector<int> joint_q_;
  std::vector<int> joint_continuous_;
  int base_q_;
  pinocchio::Data::Matrix6x jacobian_;
  Aim aim_;
};

}  // namespace mmagents
