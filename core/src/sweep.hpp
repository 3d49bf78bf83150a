// Where an agent's move along its own axis takes the effector: the closed forms of
// mmagents/agents/sweep.py, one function per Python twin, the same names and operations.
#pragma once

#include <cmath>

#include "pyfloat.hpp"

namespace mmagents {

struct Vec3 {
  double x, y, z;
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};

// A turn's orientation terms (now, along, across) [m^2]; `set` false for a position target.
struct Twist {
  bool set = false;
  double now = 0.0, along = 0.0, across = 0.0;
};

constexpr double MIN_LEVER = 1e-9;
constexpr double TWO_PI = 2.0 * M_PI;
constexpr double MIN_GAIN = 1e-12;

inline Vec3 bend(const Vec3& a, const Vec3& v) {
  return {a.y * v.z - a.z * v.y, a.z * v.x - a.x * v.z, a.x * v.y - a.y * v.x};
}

inline double turned(const Vec3& offset, const Vec3& velocity, const Vec3& bent, double angle) {
  const double s = std::sin(angle);
  const double half = std::sin(0.5 * angle);
  const double c = 2.0 * half * half;
  return py_hypot(offset.x + s * velocity.x + c * bent.x, offset.y + s * velocity.y + c * bent.y,
                  offset.z + s * velocity.z + c * bent.z);
}

inline double slid(const Vec3& offset, const Vec3& direction, double length) {
  return py_hypot(offset.x + length * direction.x, offset.y + length * direction.y,
                  offset.z + length * direction.z);
}

inline double slide_to(const Vec3& offset, const Vec3& d, double lower, double upper) {
  const double norm = d.x * d.x + d.y * d.y + d.z * d.z;
  if (norm < MIN_LEVER * MIN_LEVER) return 0.0;
  const double along = -(offset.x * d.x + offset.y * d.y + offset.z * d.z) / norm;
  return py_min(py_max(along, lower), upper);
}

inline double within(double best, double lower, double upper) {
  if (lower <= best && best <= upper) return best;
  const double other = best > 0 ? best - TWO_PI : best + TWO_PI;
  if (lower <= other && other <= upper) return other;
  return std::cos(lower - best) >= std::cos(upper - best) ? lower : upper;
}

inline double turn_to(const Vec3& e, const Vec3& v, const Vec3& bent, double lower,
                      double upper) {
  const double lever = v.x * v.x + v.y * v.y + v.z * v.z;
  const double sine = e.x * v.x + e.y * v.y + e.z * v.z;
  const double cosine = e.x * bent.x + e.y * bent.y + e.z * bent.z + lever;
  if (lever < MIN_LEVER * MIN_LEVER || py_hypot_below(cosine, sine, MIN_LEVER * MIN_LEVER))
    return 0.0;
  return within(std::atan2(-sine, cosine), lower, upper);
}

inline double turned_pose(const Vec3& offset, const Vec3& velocity, const Vec3& bent,
                          const Twist& twist, double angle) {
  const double s = std::sin(angle);
  const double half = std::sin(0.5 * angle);
  const double c = 2.0 * half * half;
  const double x = offset.x + s * velocity.x + c * bent.x;
  const double y = offset.y + s * velocity.y + c * bent.y;
  const double z = offset.z + s * velocity.z + c * bent.z;
  return std::sqrt(
      py_max(0.0, x * x + y * y + z * z + twist.now + c * twist.along - s * twist.across));
}

inline double slid_pose(const Vec3& offset, const Vec3& direction, double now, double length) {
  const double x = offset.x + length * direction.x;
  const double y = offset.y + length * direction.y;
  const double z = offset.z + length * direction.z;
  return std::sqrt(x * x + y * y + z * z + now);
}

inline double turn_to_pose(const Vec3& e, const Vec3& v, const Vec3& bent, const Twist& twist,
                           double lower, double upper) {
  const double lever = v.x * v.x + v.y * v.y + v.z * v.z;
  const double sigma = 2.0 * (e.x * v.x + e.y * v.y + e.z * v.z) - twist.across;
  const double kappa = 2.0 * (e.x * bent.x + e.y * bent.y + e.z * bent.z + lever) + twist.along;
  if (py_hypot_below(sigma, kappa, MIN_LEVER * MIN_LEVER)) return 0.0;
  return within(std::atan2(-sigma, kappa), lower, upper);
}

// f_Obj (or the pose cost) after moving by `by`; `bent` null for a slide.
inline double moved_by(const Vec3& offset, const Vec3& velocity, const Vec3* bent, double by,
                       const Twist& twist) {
  if (!twist.set) return bent == nullptr ? slid(offset, velocity, by)
                                         : turned(offset, velocity, *bent, by);
  if (bent == nullptr) return slid_pose(offset, velocity, twist.now, by);
  return turned_pose(offset, velocity, *bent, twist, by);
}

inline double moved_to(const Vec3& offset, const Vec3& velocity, const Vec3* bent,
                       const Twist& twist, double lower, double upper) {
  if (bent == nullptr) return slide_to(offset, velocity, lower, upper);
  if (!twist.set) return turn_to(offset, velocity, *bent, lower, upper);
  return turn_to_pose(offset, velocity, *bent, twist, lower, upper);
}

}  // namespace mmagents
