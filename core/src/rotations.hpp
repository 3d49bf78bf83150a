// How far the effector's rotation is from a target's: mmagents/robot/rotations.py's
// Alignment, align and _align_axis, the same operations in the same order.
#pragma once

#include <array>
#include <cmath>

#include "pyfloat.hpp"
#include "sweep.hpp"

namespace mmagents {

using Matrix9 = std::array<double, 9>;  // a rotation, row by row

// The orientation half of a pose target (the CFP's Aim); `set` false for a position target.
struct Aim {
  bool set = false;
  Matrix9 rotation{};
  double weight = 0.0;
  int free = -1;  // the effector frame's axis (0, 1, 2) free to turn about; -1: none
};

struct Alignment {
  double weight2 = 0.0;
  double trace = 0.0;
  Vec3 skew{0.0, 0.0, 0.0};
  Matrix9 m{};

  double term() const { return py_max(0.0, weight2 * (3.0 - trace)); }

  double angle() const { return std::atan2(py_hypot(skew.x, skew.y, skew.z), trace - 1.0); }

  Twist about(const Vec3& a) const {
    const double ama = a.x * (m[0] * a.x + m[1] * a.y + m[2] * a.z) +
                       a.y * (m[3] * a.x + m[4] * a.y + m[5] * a.z) +
                       a.z * (m[6] * a.x + m[7] * a.y + m[8] * a.z);
    const double k = weight2;
    return {true, term(), k * (trace - ama), k * (a.x * skew.x + a.y * skew.y + a.z * skew.z)};
  }
};

inline Matrix9 misalignment(const Matrix9& r, const Matrix9& t) {
  return {r[0] * t[0] + r[1] * t[1] + r[2] * t[2], r[0] * t[3] + r[1] * t[4] + r[2] * t[5],
          r[0] * t[6] + r[1] * t[7] + r[2] * t[8], r[3] * t[0] + r[4] * t[1] + r[5] * t[2],
          r[3] * t[3] + r[4] * t[4] + r[5] * t[5], r[3] * t[6] + r[4] * t[7] + r[5] * t[8],
          r[6] * t[0] + r[7] * t[1] + r[8] * t[2], r[6] * t[3] + r[7] * t[4] + r[8] * t[5],
          r[6] * t[6] + r[7] * t[7] + r[8] * t[8]};
}

inline Alignment align_axis(const Matrix9& r, const Aim& aim) {
  const int k = aim.free;
  const Matrix9& t = aim.rotation;
  const double u0 = r[k], u1 = r[3 + k], u2 = r[6 + k];
  const double v0 = t[k], v1 = t[3 + k], v2 = t[6 + k];
  const double dot = u0 * v0 + u1 * v1 + u2 * v2;
  const Matrix9 m{2.0 * u0 * v0 + 1.0, 2.0 * u0 * v1,       2.0 * u0 * v2,
                  2.0 * u1 * v0,       2.0 * u1 * v1 + 1.0, 2.0 * u1 * v2,
                  2.0 * u2 * v0,       2.0 * u2 * v1,       2.0 * u2 * v2 + 1.0};
  return {aim.weight * aim.weight, 2.0 * dot + 1.0, {m[5] - m[7], m[6] - m[2], m[1] - m[3]}, m};
}

inline Alignment align(const Matrix9& rotation, const Aim& aim) {
  if (aim.free >= 0) return align_axis(rotation, aim);
  const Matrix9 m = misalignment(rotation, aim.rotation);
  return {aim.weight * aim.weight, m[0] + m[4] + m[8], {m[5] - m[7], m[6] - m[2], m[1] - m[3]}, m};
}

}  // namespace mmagents
