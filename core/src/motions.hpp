// How far a motion keeps the margin (mmagents/scene/motions.py): conservative advancement,
// each body's speed bounded. One function per Python twin, the same operations in the same
// order (plain IEEE doubles, no contraction), so that a motion's reach is the Python
// World's to the bit.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "pyfloat.hpp"

namespace mmagents {

// motions.DIP_M, CUT_M and _SLOWEST.
constexpr double DIP_M = 0.0005;
constexpr double CUT_M = 0.0001;
constexpr double SLOWEST = 1e-12;

// motions.Start: a state's facts, shared by every motion that leaves it.
struct Start {
  Eigen::VectorXd q;
  std::vector<double> slack;  // each pair's distance less its limit [m]: a bound or exact
  std::vector<char> exact;  // which of slack are measured
  std::vector<Eigen::Vector3d> centres;  // each body's AABB centre in the world [m]
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;  // the joints' Jacobians, data.J
};

// motions.Motion: the pairs a motion of some joints can bring closer.
struct Motion {
  std::vector<int> pairs;
  std::vector<int> ends;  // each pair's moved body, then each pair's still one
  std::vector<double> radii;  // the AABB radius of each of ends [m]
  int column = -1, columns = 0;  // the one moving joint's tangent coordinates (-1: several)
};

// motions.rates: each pair's closing speed bound [m per unit of motion], into `speeds`.
inline void rates(const Start& start, const Eigen::VectorXd& delta, const Motion& motion,
                  const std::vector<double>& weights, std::vector<double>& speeds) {
  const size_t half = motion.pairs.size();
  speeds.assign(half, 0.0);
  if (motion.column < 0) {  // several joints: weights . |delta|, one term after another
    double bound = 0.0;
    for (Eigen::Index i = 0; i < delta.size(); ++i) bound += weights[i] * std::fabs(delta[i]);
    speeds.assign(half, py_max(bound, SLOWEST));
    return;
  }
  double twist[6];  // the joint's columns times its coordinates' steps, column by column
  for (int row = 0; row < 6; ++row) {
    twist[row] = start.jacobian(row, motion.column) * delta[motion.column];
    for (int c = 1; c < motion.columns; ++c)
      twist[row] = twist[row] + start.jacobian(row, motion.column + c) * delta[motion.column + c];
  }
  const double wx = twist[3], wy = twist[4], wz = twist[5];
  const double turn = std::sqrt(wx * wx + wy * wy + wz * wz);
  std::vector<double> all(2 * half);
  for (size_t k = 0; k < 2 * half; ++k) {  // |v + w x p| + |w| r at each end
    const Eigen::Vector3d& p = start.centres[motion.ends[k]];
    const double vx = twist[0] + (wy * p[2] - wz * p[1]);
    const double vy = twist[1] + (wz * p[0] - wx * p[2]);
    const double vz = twist[2] + (wx * p[1] - wy * p[0]);
    all[k] = std::sqrt(vx * vx + vy * vy + vz * vz) + turn * motion.radii[k];
  }
  for (size_t k = 0; k < half; ++k) {  // np.maximum(np.minimum(moved, still), _SLOWEST)
    const double slower = std::fmin(all[k], all[half + k]);
    speeds[k] = std::fmax(slower, SLOWEST);
  }
}

// motions.horizon: up to where a pair measured at t with this slack need not be measured:
// until it could have closed its slack and DIP_M more, and by the end where it could have
// closed its slack before it.
inline double horizon(double t, double slack, double speed) {
  const double further = t + (slack + DIP_M) / speed;
  if (t + slack / speed >= 1.0) return further;
  return py_min(further, 1.0);
}

// motions._carried: whether a slack of at least `bound` at t carries `pair` past the end.
inline bool carried(double t, const std::vector<double>& speeds, int pair, double bound) {
  return horizon(t, bound, speeds[pair]) > 1.0;
}

// motions._bisect: the last point of [low, high] where `pairs` hold, to CUT_M of travel.
template <class SlackAt>
double bisect(SlackAt& slack_at, const std::vector<int>& pairs, double low, double high,
              double fastest) {
  std::vector<double> found;
  while ((high - low) * fastest > CUT_M) {
    const double middle = 0.5 * (low + high);
    slack_at(middle, pairs, found, nullptr);
    double least = found[0];
    for (double s : found) least = py_min(least, s);
    if (least < 0.0)
      high = middle;
    else
      low = middle;
  }
  return low;
}

// motions.advance: how far along a motion the margin holds (1.0 all the way). slack_at(t,
// which, found, carried) gives the slack at t of the pairs `which` (places in `slack`), or a
// lower bound that `carried` (nullptr: none) says carries a pair past the end.
template <class SlackAt>
double advance(SlackAt& slack_at, const std::vector<double>& slack,
               const std::vector<double>& speeds) {
  const size_t n = slack.size();
  double least = 0.0;
  for (size_t i = 0; i < n; ++i) least = i == 0 ? slack[0] : py_min(least, slack[i]);
  if (least < 0.0) return 0.0;
  std::vector<double> measured(n, 0.0), horizons(n), found;
  for (size_t i = 0; i < n; ++i) horizons[i] = horizon(0.0, slack[i], speeds[i]);
  std::vector<int> due, crossed;
  while (n > 0) {
    double t = horizons[0];
    for (double h : horizons) t = py_min(t, h);
    if (t > 1.0) break;
    due.clear();
    for (size_t i = 0; i < n; ++i)
      if (horizons[i] <= t) due.push_back(static_cast<int>(i));
    slack_at(t, due, found,
             [&](int i, double bound) { return carried(t, speeds, i, bound); });
    crossed.clear();
    for (size_t k = 0; k < due.size(); ++k)
      if (found[k] < 0.0) crossed.push_back(due[k]);
    if (!crossed.empty()) {
      double low = measured[crossed[0]], fastest = speeds[crossed[0]];
      for (int i : crossed) low = py_min(low, measured[i]);
      for (int i : crossed) fastest = py_max(fastest, speeds[i]);
      return bisect(slack_at, crossed, low, t, fastest);
    }
    if (t >= 1.0) break;
    for (size_t k = 0; k < due.size(); ++k) {
      measured[due[k]] = t;
      horizons[due[k]] = horizon(t, found[k], speeds[due[k]]);
    }
  }
  return 1.0;
}

}  // namespace mmagents
