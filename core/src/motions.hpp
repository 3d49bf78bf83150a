// How far a motion keeps the margin (mmagents/scene/motions.py): conservative advancement,
// each body's speed bounded. One function per Python twin, the same operations in the same
// order (plain IEEE doubles, no contraction), so that a motion's reach is the Python
// World's to the bit.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include <pinocchio/spatial/se3.hpp>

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
  std::vector<Eigen::Vector3d> normals;  // each measured pair's plane, coal's unit normal
  std::vector<double> gaps;  // its gap across the plane less its limit [m] (-inf: none)
  std::vector<Eigen::Vector3d> guesses;  // where GJK ended on it
  std::vector<Eigen::Vector2i> hints;  // and the vertices its support functions ended at
  // The C++ World's own (no Python twin, no answer changed): each object's placement at the
  // state, and which pairs' slack is also bounded by their oriented boxes (World::boxed).
  std::vector<pinocchio::SE3> placements;
  std::vector<char> boxed;
};

// motions.Motion: the pairs a motion of some joints can bring closer.
struct Motion {
  std::vector<int> pairs;
  std::vector<int> ends;  // each pair's moved body, then each pair's still one
  std::vector<double> radii;  // the AABB radius of each of ends [m]
  int column = -1, columns = 0;  // the one moving joint's tangent coordinates (-1: several)
};

// motions.Found: what a pair's measurement at a point of a motion says of the rest of it.
struct Found {
  double slack;  // its distance less its limit [m] (or a lower bound)
  double gap;  // its gap across the plane between its shapes less its limit (-inf: none)
  double closing;  // how fast the gap can close [m per unit of motion] (inf: no plane)
};

// motions.slack_only: a Found of a slack alone (no plane).
inline Found slack_only(double slack) {
  return {slack, -std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
}

// motions.Screw: a motion of one joint, its bodies turned about a fixed screw.
struct Screw {
  double turn[3] = {0.0, 0.0, 0.0};  // w [rad per unit of motion]
  double slide[3] = {0.0, 0.0, 0.0};  // v, the world origin's velocity moved with them [m]
  double pitch = 0.0;  // v.w / |w|^2 (0 without a turn)
};

// motions.Rates: each pair's closing speed bound, and the screw (one joint moving); each
// pair's lever is lever() of it, computed for the pairs that need it alone.
struct Rates {
  std::vector<double> speeds;
  bool screwed = false;  // a Screw (one joint moves)
  Screw screw;
  double squared = 0.0;  // |w|^2
};

// v + w x p of the screw at p (Rates' twist), component by component.
inline void velocity(const Screw& s, const Eigen::Vector3d& p, double v[3]) {
  const double wx = s.turn[0], wy = s.turn[1], wz = s.turn[2];
  v[0] = s.slide[0] + (wy * p[2] - wz * p[1]);
  v[1] = s.slide[1] + (wz * p[0] - wx * p[2]);
  v[2] = s.slide[2] + (wx * p[1] - wy * p[0]);
}

// motions.rates: each pair's closing speed bound [m per unit of motion], and the motion's
// screw (one joint moving).
inline void rates(const Start& start, const Eigen::VectorXd& delta, const Motion& motion,
                  const std::vector<double>& weights, Rates& out) {
  const size_t half = motion.pairs.size();
  out.screwed = false;
  if (motion.column < 0) {  // several joints: weights . |delta|, one term after another
    double bound = 0.0;
    for (Eigen::Index i = 0; i < delta.size(); ++i) bound += weights[i] * std::fabs(delta[i]);
    out.speeds.assign(half, py_max(bound, SLOWEST));
    return;
  }
  double twist[6];  // the joint's columns times its coordinates' steps, column by column
  for (int row = 0; row < 6; ++row) {
    twist[row] = start.jacobian(row, motion.column) * delta[motion.column];
    for (int c = 1; c < motion.columns; ++c)
      twist[row] = twist[row] + start.jacobian(row, motion.column + c) * delta[motion.column + c];
  }
  const double wx = twist[3], wy = twist[4], wz = twist[5];
  out.squared = (wx * wx + wy * wy) + wz * wz;
  out.screwed = true;
  out.screw = Screw{{wx, wy, wz}, {twist[0], twist[1], twist[2]}, 0.0};
  if (out.squared > 0.0)
    out.screw.pitch = ((twist[0] * wx + twist[1] * wy) + twist[2] * wz) / out.squared;
  const double turn = std::sqrt(out.squared);
  out.speeds.resize(half);
  for (size_t k = 0; k < half; ++k) {  // |v + w x p| + |w| r at each end, the slower
    double moved[3], still[3];
    velocity(out.screw, start.centres[motion.ends[k]], moved);
    velocity(out.screw, start.centres[motion.ends[half + k]], still);
    const double a = std::sqrt(moved[0] * moved[0] + moved[1] * moved[1] + moved[2] * moved[2]) +
                     turn * motion.radii[k];
    const double b = std::sqrt(still[0] * still[0] + still[1] * still[1] + still[2] * still[2]) +
                     turn * motion.radii[half + k];
    out.speeds[k] = np_maximum(np_minimum(a, b), SLOWEST);  // np.maximum(np.minimum(...))
  }
}

// motions.rates' levers, of pair k of the motion: how far its points are from the screw's
// axis, the nearer body's: |w x (v + w x c)| / |w|^2 + r at each end (0 without a turn).
inline double lever(const Start& start, const Motion& motion, const Rates& rates, size_t k) {
  if (!(rates.squared > 0.0)) return 0.0;
  const size_t half = motion.pairs.size();
  const double wx = rates.screw.turn[0], wy = rates.screw.turn[1], wz = rates.screw.turn[2];
  double away[2];
  for (int end = 0; end < 2; ++end) {
    const size_t at = end == 0 ? k : half + k;
    double v[3];
    velocity(rates.screw, start.centres[motion.ends[at]], v);
    const double ax = wy * v[2] - wz * v[1], ay = wz * v[0] - wx * v[2], az = wx * v[1] - wy * v[0];
    away[end] = std::sqrt((ax * ax + ay * ay) + az * az) / rates.squared + motion.radii[at];
  }
  return np_minimum(away[0], away[1]);
}

// motions.closing: how fast a pair's gap across a plane of unit `normal` can close.
inline double closing(const Screw& screw, double lever, const Eigen::Vector3d& normal) {
  const double nx = normal[0], ny = normal[1], nz = normal[2];
  const double wx = screw.turn[0], wy = screw.turn[1], wz = screw.turn[2];
  if (wx == 0.0 && wy == 0.0 && wz == 0.0)
    return std::fabs((nx * screw.slide[0] + ny * screw.slide[1]) + nz * screw.slide[2]);
  const double along = std::fabs(screw.pitch * ((nx * wx + ny * wy) + nz * wz));
  const double cx = ny * wz - nz * wy, cy = nz * wx - nx * wz, cz = nx * wy - ny * wx;
  return along + std::sqrt((cx * cx + cy * cy) + cz * cz) * lever;
}

// motions.horizon: up to where a pair measured at t with this slack need not be measured:
// until it could have closed its slack and DIP_M more, and by the end where it could have
// closed its slack before it.
inline double horizon(double t, double slack, double speed) {
  const double further = t + (slack + DIP_M) / speed;
  if (t + slack / speed >= 1.0) return further;
  return py_min(further, 1.0);
}

// motions.later: up to where a pair found so at t need not be measured: the later bound's.
inline double later(double t, const Found& found, double speed) {
  double reach = horizon(t, found.slack, speed);
  if (found.closing < speed)
    reach = py_max(reach, horizon(t, found.gap, py_max(found.closing, SLOWEST)));
  return reach;
}

// motions._carried: whether a slack of at least `bound` at t carries `pair` past the end.
inline bool carried(double t, const std::vector<double>& speeds, int pair, double bound) {
  return horizon(t, bound, speeds[pair]) > 1.0;
}

// motions._cut: the last point where `pairs` hold, to CUT_M of travel, between `low` (where
// they hold, their least slack there `below`, NaN: not known) and `high` (where they do not,
// `above` < 0): each probe CUT_M / 2 of travel short of the false position's crossing (the
// Illinois way) and as far inside; the midpoint where `below` is not known, `above` is a
// touch (0), or three probes did not halve the interval. A probe holds where the slack is
// above zero.
template <class SlackAt>
double cut(SlackAt& slack_at, const std::vector<int>& pairs, double low, double below, double high,
           double above, double fastest) {
  std::vector<Found> found;
  std::vector<double> widths;
  const double inset = 0.5 * CUT_M / fastest;
  int side = 0;  // which end the last probe moved: 1 low, -1 high
  while ((high - low) * fastest > CUT_M) {
    const double width = high - low;
    double middle;
    if (!(below > 0.0 && 0.0 > above) ||
        (widths.size() >= 3 && width > 0.5 * widths[widths.size() - 3]))
      middle = 0.5 * (low + high);  // the slack at low not known (NaN), or a touch
    else
      middle = py_min(py_max(low + width * (below / (below - above)) - inset, low + inset),
                      high - inset);
    widths.push_back(width);
    slack_at(middle, pairs, found, nullptr);
    double least = found[0].slack;
    for (const Found& f : found) least = py_min(least, f.slack);
    if (least <= 0.0) {
      high = middle;
      above = least;
      if (side == -1) below *= 0.5;
      side = -1;
    } else {
      low = middle;
      below = least;
      if (side == 1) above *= 0.5;
      side = 1;
    }
  }
  return low;
}

// motions.advance: how far along a motion the margin holds (1.0 all the way). slack_at(t,
// which, found, carried) gives what the pairs `which` (places in `first`) are found at t, or
// a lower bound of the slack that `carried` (nullptr: none) says carries a pair past the end.
template <class SlackAt>
double advance(SlackAt& slack_at, const std::vector<Found>& first,
               const std::vector<double>& speeds) {
  const size_t n = first.size();
  double least = 0.0;
  for (size_t i = 0; i < n; ++i) least = i == 0 ? first[0].slack : py_min(least, first[i].slack);
  if (least < 0.0) return 0.0;
  std::vector<double> measured(n, 0.0), kept(n), horizons(n);
  std::vector<Found> found;
  for (size_t i = 0; i < n; ++i) {
    kept[i] = first[i].slack;
    horizons[i] = later(0.0, first[i], speeds[i]);
  }
  std::vector<int> due, crossed;
  std::vector<double> crossed_slack;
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
    crossed_slack.clear();
    for (size_t k = 0; k < due.size(); ++k)
      if (found[k].slack <= 0.0) {
        crossed.push_back(due[k]);
        crossed_slack.push_back(found[k].slack);
      }
    if (!crossed.empty()) {
      double low = measured[crossed[0]], fastest = speeds[crossed[0]];
      for (int i : crossed) low = py_min(low, measured[i]);
      for (int i : crossed) fastest = py_max(fastest, speeds[i]);
      double below = std::numeric_limits<double>::quiet_NaN();  // where all were measured
      bool all_there = true;
      for (int i : crossed) all_there = all_there && measured[i] == low;
      if (all_there) {
        below = kept[crossed[0]];
        for (int i : crossed) below = py_min(below, kept[i]);
      }
      double above = crossed_slack[0];
      for (double s : crossed_slack) above = py_min(above, s);
      return cut(slack_at, crossed, low, below, t, above, fastest);
    }
    if (t >= 1.0) break;
    for (size_t k = 0; k < due.size(); ++k) {
      measured[due[k]] = t;
      kept[due[k]] = found[k].slack;
      horizons[due[k]] = later(t, found[k], speeds[due[k]]);
    }
  }
  return 1.0;
}

}  // namespace mmagents
