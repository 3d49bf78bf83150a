// The Supervisory agent (mmagents/agents/supervisor.py) over the compiled agents: the
// contract-net rounds of one attempt, run in one call. Each round INFORMs the active
// agents (one DKM pass, shared), collects their proposals, accepts the lowest that its own
// DKM confirms (ties: the first agent in order) and has the winner execute it; messages are
// counted as DirectRuntime counts them.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <vector>

#include <optional>

#include "agents.hpp"
#include "kinematics.hpp"
#include "world.hpp"

namespace mmagents {

// The supervisor's checks (mmagents/agents/checks.py and supervisor.py).
constexpr double DKM_TOLERANCE = 1e-9;
constexpr int STALL_WINDOW = 100;
constexpr double STALL_GAIN = 1e-5;

enum class Status : int {
  REACHED,
  NO_IMPROVING_MOVE,
  ITERATION_LIMIT,
  STALLED,
  UNREACHABLE,
  TIME_LIMIT
};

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
  Eigen::VectorXd q;                // the configuration of `state`
  std::optional<double> clearance;  // with a world, the least clearance of the states [m]
};

// One attempt's problem, as the Attempt gives it (SI units).
struct Problem {
  Vec3 target{0.0, 0.0, 0.0};
  double epsilon = 0.0;
  double z_min = 0.0, z_max = 0.0;
  Aim aim;
  double epsilon_rot = M_PI;
  long max_iterations = 0;
  bool timed = false;  // whether no round begins at or past `deadline`
  std::chrono::steady_clock::time_point deadline{};
};

class Supervisor {
 public:
  Supervisor(const pinocchio::Model& model, pinocchio::FrameIndex frame, std::vector<Agent> agents)
      : kinematics_(model, frame), agents_(std::move(agents)) {}

  const pinocchio::Model& model() const { return kinematics_.model(); }
  Kinematics& kinematics() { return kinematics_; }

  // The state's joint value an agent drives (its place), -1 for the base agent.
  int index_of(int agent) const { return agents_[agent].is_base ? -1 : agents_[agent].index; }

  // Supervisor.run: from `start` (q0 its configuration) until the target is met or the
  // attempt ends short; `active` the agents' places, in tie-break order. With a world, every
  // accepted motion keeps its margin, and the outcome's clearance (from `clearance`, the
  // start's) is the least of the states'.
  Outcome run(const Eigen::VectorXd& q0, const State& start, const Problem& problem,
              std::vector<int> active, const std::function<void(long, double)>& on_move,
              World* world = nullptr, std::optional<double> clearance = std::nullopt) {
    for (Agent& agent : agents_) reset(agent);
    kinematics_.set_aim(problem.aim);
    world_ = world;
    Outcome out;
    out.state = start;
    out.q = q0;
    out.clearance = clearance;
    Snapshot snap;
    kinematics_.snapshot(q0, snap);
    out.f_obj_init = out.f_obj = snap.cost(problem.target);
    if (problem.aim.set) out.errors.push_back(errors(snap, problem.target));
    const double epsilon = problem.epsilon;
    if (!(problem.z_min - epsilon <= problem.target.z &&
          problem.target.z <= problem.z_max + epsilon)) {
      out.status = Status::UNREACHABLE;
      return out;
    }
    rounds(q0, snap, problem, active, on_move, out);
    return out;
  }

 private:
  // Supervisor._rounds: the rounds from q (its DKM pass `snap`) on.
  void rounds(Eigen::VectorXd q, Snapshot snap, const Problem& problem, std::vector<int>& active,
              const std::function<void(long, double)>& on_move, Outcome& out) {
    double f_obj = out.f_obj;
    bool met = is_met(out, f_obj, problem);
    int number = 0;
    Snapshot other;
    Snapshot* now = &snap;  // the round's DKM pass; `next` the winner's, then swapped
    Snapshot* next = &other;
    Eigen::VectorXd moved(q.size());
    out.status = Status::ITERATION_LIMIT;
    const auto expected = static_cast<size_t>(std::max(0L, std::min(problem.max_iterations, 512L)));
    out.steps.reserve(expected);
    if (problem.aim.set) out.errors.reserve(expected + 1);
    while (!met && static_cast<long>(out.steps.size()) < problem.max_iterations) {
      // A round that would begin at or past the deadline does not (Supervisor._rounds).
      if (problem.timed && std::chrono::steady_clock::now() >= problem.deadline) {
        out.status = Status::TIME_LIMIT;
        break;
      }
      number += 1;
      const Inform inform{out.state, f_obj, q, *now};
      const std::optional<Proposal> best =
          round(number, inform, problem.target, active, moved, *next, out);
      if (!best) {
        out.status = Status::NO_IMPROVING_MOVE;
        break;
      }
      apply(out.state, *best);
      q.swap(moved);  // the winner's q (moved is rewritten before it is read again)
      std::swap(now, next);
      f_obj = checked_;
      out.steps.push_back({*best, f_obj});
      out.f_obj = f_obj;
      if (problem.aim.set) out.errors.push_back(errors(*now, problem.target));
      met = is_met(out, f_obj, problem);
      if (on_move) on_move(static_cast<long>(out.steps.size()), f_obj);
      if (!met && stalled(out)) {
        out.status = Status::STALLED;
        break;
      }
    }
    out.rounds = number;
    out.q.swap(q);
    if (met) out.status = Status::REACHED;
  }

  // Supervisor._round: INFORM (and the first round's CFP) to every active agent; PROPOSE or
  // REFUSE; the best verified proposal accepted and executed (its q `moved`, its DKM pass
  // `after`), or none.
  std::optional<Proposal> round(int number, const Inform& inform, const Vec3& target,
                                std::vector<int>& active, Eigen::VectorXd& moved,
                                Snapshot& after, Outcome& out) {
    const long n_active = static_cast<long>(active.size());
    out.counts[INFORM] += n_active;
    if (number == 1) out.counts[CFP] += n_active;
    proposals_.clear();
    for (int self : active) {
      std::optional<Proposal> proposal =
          decide(agents_[self], self, inform, target, world_, kinematics_);
      if (proposal) proposals_.push_back(*proposal);
    }
    out.counts[PROPOSE] += static_cast<long>(proposals_.size());
    out.counts[REFUSE] += n_active - static_cast<long>(proposals_.size());
    const Proposal* best = verified_best(inform, number, target, active, moved, after, out);
    if (best == nullptr) return std::nullopt;
    // ACCEPT_PROPOSAL to the winner, REJECT_PROPOSAL to the others; its ACK.
    out.counts[ACCEPT] += 1;
    out.counts[REJECT] += static_cast<long>(active.size()) - 1;
    if (execute(agents_[best->agent])) out.counts[ACK] += 1;
    return *best;
  }

  // Supervisor._verified_best: the lowest proposal (sorted stably: ties keep agent order)
  // the own DKM confirms, that lowers f_Obj and whose motion the world admits.
  const Proposal* verified_best(const Inform& inform, int number, const Vec3& target,
                                std::vector<int>& active, Eigen::VectorXd& moved,
                                Snapshot& after, Outcome& out) {
    const bool nan = std::any_of(proposals_.begin(), proposals_.end(),
                                 [](const Proposal& p) { return std::isnan(p.f_obj); });
    const size_t first = nan ? 0 : least(proposals_);
    if (nan) sort_by_f_obj(proposals_);
    for (size_t k = 0; k < proposals_.size(); ++k) {
      if (k == 1 && !nan) insert_from(proposals_, 1);  // the first refused: all in order
      const Proposal& proposal = proposals_[k == 0 ? first : k];
      if (!well_formed(proposal, inform.f_obj, number, active, out)) continue;
      moved = inform.q;
      set_own(moved, agents_[proposal.agent], proposal);
      kinematics_.snapshot(moved, after);
      const double checked = after.cost(target);
      if (!(std::fabs(checked - proposal.f_obj) <= DKM_TOLERANCE * (1.0 + checked))) {
        fail(proposal.agent, number, 0, proposal.f_obj, checked, active, out);
      } else if (checked < inform.f_obj && admits(inform.q, moved, out)) {
        checked_ = checked;
        return &proposal;
      }
    }
    return nullptr;
  }

  // Supervisor._admits: with a world, whether the motion keeps the margin (its end's least
  // clearance noted).
  bool admits(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to, Outcome& out) {
    if (world_ == nullptr) return true;
    if (!world_->admits_motion(q_from, q_to)) return false;
    const double least = world_->clearance(q_to);
    out.clearance = out.clearance ? py_min(*out.clearance, least) : least;
    return true;
  }

  // Without a NaN, sorted(proposals, key=f_obj) (a stable sort) begins with the earliest of
  // the least: its place, found by one pass (most rounds accept it; else insert_from sorts
  // them all, and it comes first).
  static size_t least(const std::vector<Proposal>& items) {
    size_t found = 0;
    for (size_t k = 1; k < items.size(); ++k)
      if (items[k].f_obj < items[found].f_obj) found = k;
    return found;
  }

  // CPython's binarysort: items[start:] inserted one by one into the sorted items[:start]
  // (0 < start), each after its equals (stable), compared by `<` alone.
  static void insert_from(std::vector<Proposal>& items, size_t start) {
    for (; start < items.size(); ++start) {
      const Proposal pivot = items[start];
      size_t l = 0, r = start;
      do {
        const size_t p = l + ((r - l) >> 1);
        if (pivot.f_obj < items[p].f_obj)
          r = p;
        else
          l = p + 1;
      } while (l < r);
      for (size_t k = start; k > l; --k) items[k] = items[k - 1];
      items[l] = pivot;
    }
  }

  // sorted(proposals, key=f_obj) as CPython sorts fewer than 64 floats: the first run
  // (a strictly descending one reversed), then a binary insertion of the rest; comparisons
  // by `<` alone, so that even a NaN lands where the Python's sort puts it. No heap buffer
  // (std::stable_sort takes one a round).
  static void sort_by_f_obj(std::vector<Proposal>& items) {
    const size_t n = items.size();
    if (n < 2) return;
    size_t run = 2;  // count_run
    if (items[1].f_obj < items[0].f_obj) {
      while (run < n && items[run].f_obj < items[run - 1].f_obj) ++run;
      std::reverse(items.begin(), items.begin() + static_cast<std::ptrdiff_t>(run));
    } else {
      while (run < n && !(items[run].f_obj < items[run - 1].f_obj)) ++run;
    }
    insert_from(items, run);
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

  Kinematics kinematics_;
  std::vector<Agent> agents_;
  World* world_ = nullptr;  // the attempt's, or none
  std::vector<Proposal> proposals_;  // this round's
  double checked_ = 0.0;  // the accepted proposal's f_Obj by the own DKM
};

}  // namespace mmagents
