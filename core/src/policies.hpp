// The footstep policies that run compiled: exact (mmagents/agents/policies/exact.py, with
// streak.py's over-relaxation) and fixed (fixed.py, through stepped.py's moves). Each
// function is its Python twin's, operation by operation.
#pragma once

#include <cmath>
#include <optional>

#include "pyfloat.hpp"
#include "sweep.hpp"

namespace mmagents {

// The elementary moves, in mmagents/agents/moves.py's names (the binding maps them).
enum Move : int { UP, DOWN, FORWARD, BACKWARD, RIGHT, LEFT, ARC_LEFT, ARC_RIGHT };

struct Base {
  double x, y, theta;
};

// One joint's axis as the round's DKM pass sees it (JointSweep); `bent` null for a slide.
struct JointSweep {
  double value, lower, upper;
  Vec3 offset, velocity;
  const Vec3* bent;
  Twist twist;
};

// The base's drive and turn as the round's DKM pass sees them (BaseSweep).
struct BaseSweep {
  Base base;
  Vec3 offset, heading, turning, bent, axis;
  Twist twist;
};

struct JointMove {
  Move move;
  double value;
  double after;  // f_Obj after the move [m]
};

struct BaseMove {
  Move move;
  Base base;
  double after;
};

enum class PolicyKind : int { FIXED = 0, EXACT = 1 };

// One agent's footstep on one coordinate: a fixed step, or exact footsteps with their
// streak (Streak: accepted moves in a row the same way, and the relaxation on it).
struct StepPolicy {
  PolicyKind kind = PolicyKind::FIXED;
  double step = 0.0;  // fixed: the footstep [rad or m]
  double gain = 0.0, cap = 1.0, to_limit = 1.0;  // exact
  int last_direction = 0;
  int streak = 0;
  double relaxation = 1.0;

  void reset() {
    last_direction = 0;
    streak = 0;
    relaxation = py_min(cap, 1.0);
  }

  // Streak._count (the exact policy's accepted); a fixed step ignores what happens.
  void accepted(int direction) {
    if (kind != PolicyKind::EXACT) return;
    const bool same = direction == last_direction;
    streak = same ? streak + 1 : 0;
    last_direction = direction;
    relaxation = py_min(cap, 1.0 + gain * static_cast<double>(streak));
  }
};

// ExactStep.joint_move
inline std::optional<JointMove> exact_joint_move(const StepPolicy& policy, const JointSweep& s,
                                                 double f_obj) {
  const double value = s.value, lowest = s.lower, highest = s.upper;
  const double lower = lowest - value, upper = highest - value;
  double move_to;
  if (s.twist.set)
    move_to = moved_to(s.offset, s.velocity, s.bent, s.twist, lower, upper);
  else if (s.bent == nullptr)
    move_to = slide_to(s.offset, s.velocity, lower, upper);
  else
    move_to = turn_to(s.offset, s.velocity, *s.bent, lower, upper);
  if (move_to == 0.0) return std::nullopt;
  double partial = move_to;
  if (move_to == lower || move_to == upper) partial = move_to * policy.to_limit;
  const double enough = f_obj * (1.0 - MIN_GAIN);
  // dict.fromkeys((relaxation * partial, partial, move_to)): each distinct value once, in order
  const double tries[3] = {policy.relaxation * partial, partial, move_to};
  for (int i = 0; i < 3; ++i) {
    const double move_by = tries[i];
    bool seen = false;
    for (int j = 0; j < i; ++j) seen = seen || tries[j] == move_by;
    if (seen) continue;
    const double candidate = py_min(py_max(value + move_by, lowest), highest);
    if (candidate == value) return std::nullopt;
    const double by = candidate - value;
    const double distance = moved_by(s.offset, s.velocity, s.bent, by, s.twist);
    if (distance < enough) return JointMove{candidate > value ? UP : DOWN, candidate, distance};
  }
  return std::nullopt;
}

struct Arc {
  double distance;
  Base base;
  double angle;
};

constexpr double VERTICAL = 1e-9;

// exact.arc: the arc that puts the effector right above or below the target.
inline std::optional<Arc> arc(const BaseSweep& s) {
  const double x = s.base.x, y = s.base.y, theta = s.base.theta;
  const double h0 = s.heading.x, h1 = s.heading.y;
  const double v0 = s.turning.x, v1 = s.turning.y;
  const double a0 = s.axis.x, a1 = s.axis.y, a2 = s.axis.z;
  if (std::fabs(a0) > VERTICAL || std::fabs(a1) > VERTICAL || std::fabs(a2 - 1.0) > VERTICAL)
    return std::nullopt;
  if (std::fabs(h0 - std::cos(theta)) > VERTICAL || std::fabs(h1 - std::sin(theta)) > VERTICAL)
    return std::nullopt;
  const double l0 = -h1, l1 = h0;
  const double ax = v1, ay = -v0;
  const double ex = s.offset.x, ey = s.offset.y, ez = s.offset.z;
  const double bx = ax - ex, by = ay - ey;
  const double across = ex * l0 + ey * l1;
  if (std::fabs(across) < MIN_LEVER) return std::nullopt;
  const double k = (ax * ax + ay * ay - bx * bx - by * by) / (2.0 * across);
  const double cx = k * l0, cy = k * l1;
  const double ux = ax - cx, uy = ay - cy, wx = bx - cx, wy = by - cy;
  const double angle = std::atan2(ux * wy - uy * wx, ux * wx + uy * wy);
  if (angle == 0.0) return std::nullopt;
  const double c = std::cos(angle), sn = std::sin(angle);
  const double px = cx + c * ux - sn * uy, py = cy + sn * ux + c * uy;
  double distance = py_hypot(px - bx, py - by, ez);
  if (s.twist.set) {
    const double half = std::sin(0.5 * angle);
    const double turned_term =
        s.twist.now + 2.0 * half * half * s.twist.along - sn * s.twist.across;
    distance = std::sqrt(py_max(0.0, distance * distance + turned_term));
  }
  const double ox = cx - (c * cx - sn * cy), oy = cy - (sn * cx + c * cy);
  return Arc{distance, {x + ox, y + oy, theta + angle}, angle};
}

// ExactStep.base_move (`drive` this policy, `rotation` the turn's).
inline std::optional<BaseMove> exact_base_move(const StepPolicy& drive_policy,
                                               const StepPolicy& rotation, const BaseSweep& s,
                                               double f_obj) {
  const double x = s.base.x, y = s.base.y, theta = s.base.theta;
  const double drive = slide_to(s.offset, s.heading, -INFINITY, INFINITY);
  const double turn = moved_to(s.offset, s.turning, &s.bent, s.twist, -M_PI, M_PI);
  const std::optional<Arc> along_arc = arc(s);
  const double enough = f_obj * (1.0 - MIN_GAIN);
  const double tries[2][2] = {{drive_policy.relaxation, rotation.relaxation}, {1.0, 1.0}};
  const int count = (tries[0][0] == 1.0 && tries[0][1] == 1.0) ? 1 : 2;
  for (int i = 0; i < count; ++i) {
    std::optional<BaseMove> best;
    double best_distance = enough;
    const double d = drive * tries[i][0], t = turn * tries[i][1];
    if (d != 0.0) {
      const double distance = moved_by(s.offset, s.heading, nullptr, d, s.twist);
      if (distance < best_distance) {
        best = BaseMove{d > 0 ? FORWARD : BACKWARD,
                        {x + d * std::cos(theta), y + d * std::sin(theta), theta}, distance};
        best_distance = distance;
      }
    }
    if (t != 0.0) {
      const double distance = moved_by(s.offset, s.turning, &s.bent, t, s.twist);
      if (distance < best_distance) {
        best = BaseMove{t > 0 ? LEFT : RIGHT, {x, y, theta + t}, distance};
        best_distance = distance;
      }
    }
    if (along_arc && along_arc->distance < best_distance) {
      best = BaseMove{along_arc->angle > 0 ? ARC_LEFT : ARC_RIGHT, along_arc->base,
                      along_arc->distance};
      best_distance = along_arc->distance;
    }
    if (best) return best;
  }
  return std::nullopt;
}

// SteppedPolicy._joint_try for a fixed step (no interpolation, no shrinking).
inline std::optional<JointMove> fixed_joint_move(const StepPolicy& policy, const JointSweep& s,
                                                 double f_obj) {
  const double value = s.value, step = policy.step;
  std::optional<JointMove> best;
  double best_distance = f_obj;
  const Move moves[2] = {UP, DOWN};
  const double candidates[2] = {value + step, value - step};
  for (int i = 0; i < 2; ++i) {
    const double candidate = candidates[i];
    if (!(s.lower <= candidate && candidate <= s.upper)) continue;
    const double by = candidate - value;
    const double distance = moved_by(s.offset, s.velocity, s.bent, by, s.twist);
    if (distance < best_distance) {
      best = JointMove{moves[i], candidate, distance};
      best_distance = distance;
    }
  }
  return best;
}

// SteppedPolicy._base_try for fixed steps: forward, backward, right, left.
inline std::optional<BaseMove> fixed_base_move(const StepPolicy& drive_policy,
                                               const StepPolicy& rotation, const BaseSweep& s,
                                               double f_obj) {
  const double x = s.base.x, y = s.base.y, theta = s.base.theta;
  const double step = drive_policy.step, turn = rotation.step;
  const double step_x = step * std::cos(theta), step_y = step * std::sin(theta);
  const BaseMove candidates[4] = {
      {FORWARD, {x + step_x, y + step_y, theta},
       moved_by(s.offset, s.heading, nullptr, step, s.twist)},
      {BACKWARD, {x - step_x, y - step_y, theta},
       moved_by(s.offset, s.heading, nullptr, -step, s.twist)},
      {RIGHT, {x, y, theta - turn}, moved_by(s.offset, s.turning, &s.bent, -turn, s.twist)},
      {LEFT, {x, y, theta + turn}, moved_by(s.offset, s.turning, &s.bent, turn, s.twist)},
  };
  std::optional<BaseMove> best;
  double best_distance = f_obj;
  for (const BaseMove& candidate : candidates) {
    if (candidate.after < best_distance) {
      best = candidate;
      best_distance = candidate.after;
    }
  }
  return best;
}

}  // namespace mmagents
