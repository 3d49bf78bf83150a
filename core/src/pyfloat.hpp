// Python's float semantics where the agents rely on them: math.hypot and math.dist, and
// the built-in min and max of two floats.
//
// CPython computes hypot and dist with its own vector norm, not libm's hypot: the squares
// summed in double-length arithmetic and one differential correction of the square root
// (Modules/mathmodule.c, vector_norm). The twins below do the same operations in the same
// order, so that a distance here is the Python agents' to the bit. Each product's and
// sum's low part is exact (an FMA for the product, Fast2Sum for the sum); how it is
// obtained does not change the value.
#pragma once

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace mmagents {

namespace detail {

struct Split {
  double hi;
  double lo;
};

// x * y and its rounding error, exactly.
inline Split exact_product(double x, double y) {
  const double hi = x * y;
  return {hi, std::fma(x, y, -hi)};
}

// a + b and its rounding error, exactly, for |a| >= |b|.
inline Split exact_sum(double a, double b) {
  const double hi = a + b;
  return {hi, (a - hi) + b};
}

// frexp(x)'s exponent e (x = m 2^e, 0.5 <= m < 1), read from a normal x's bits (libm's
// frexp for a subnormal one): the same number, without a call a norm.
inline int frexp_exponent(double x) {
  std::uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const int biased = static_cast<int>((bits >> 52) & 0x7ff);
  if (biased == 0) {
    int exponent = 0;
    std::frexp(x, &exponent);
    return exponent;
  }
  return biased - 1022;
}

// ldexp(1.0, k) for -1074 <= k <= 1023, built from its bits (exact, as ldexp's).
inline double power_of_two(int k) {
  const std::uint64_t bits = k >= -1022 ? static_cast<std::uint64_t>(k + 1023) << 52
                                        : std::uint64_t{1} << (k + 1074);
  double x;
  std::memcpy(&x, &bits, sizeof x);
  return x;
}

// The norm of n magnitudes (each >= 0) whose largest is `largest`.
inline double vector_norm(int n, double* magnitudes, double largest, bool nan) {
  if (std::isinf(largest)) return largest;
  if (nan) return NAN;
  if (largest == 0.0 || n <= 1) return largest;
  const int exponent = frexp_exponent(largest);
  if (exponent < -1023) {  // subnormal: scale up first
    for (int i = 0; i < n; ++i) magnitudes[i] /= DBL_MIN;
    return DBL_MIN * vector_norm(n, magnitudes, largest / DBL_MIN, nan);
  }
  const double scale = power_of_two(-exponent);
  double sum = 1.0, low_products = 0.0, low_sums = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = magnitudes[i] * scale;
    const Split square = exact_product(x, x);
    const Split added = exact_sum(sum, square.hi);
    sum = added.hi;
    low_products += square.lo;
    low_sums += added.lo;
  }
  double h = std::sqrt(sum - 1.0 + (low_products + low_sums));
  const Split square = exact_product(-h, h);
  const Split added = exact_sum(sum, square.hi);
  sum = added.hi;
  low_products += square.lo;
  low_sums += added.lo;
  const double residual = sum - 1.0 + (low_products + low_sums);
  h += residual / (2.0 * h);
  return h / scale;
}

inline double norm_of(int n, double* values) {
  double largest = 0.0;
  bool nan = false;
  for (int i = 0; i < n; ++i) {
    const double x = std::fabs(values[i]);
    values[i] = x;
    nan = nan || std::isnan(x);
    if (x > largest) largest = x;
  }
  return vector_norm(n, values, largest, nan);
}

}  // namespace detail

// math.hypot(x, y)
inline double py_hypot(double x, double y) {
  double v[2] = {x, y};
  return detail::norm_of(2, v);
}

// math.hypot(x, y, z)
inline double py_hypot(double x, double y, double z) {
  double v[3] = {x, y, z};
  return detail::norm_of(3, v);
}

// math.hypot(x, y) < bound, for a bound > 0: decided by the larger magnitude alone when it
// reaches the bound (the norm is no less: CPython's is faithfully rounded, and a float no
// greater than the exact norm rounds down to no less than itself), else computed. NaN
// compares False either way.
inline bool py_hypot_below(double x, double y, double bound) {
  if (std::fabs(x) >= bound || std::fabs(y) >= bound) return false;
  return py_hypot(x, y) < bound;
}

// math.dist(p, q) of two 3-vectors.
inline double py_dist(const double* p, const double* q) {
  double v[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
  return detail::norm_of(3, v);
}

// Python's min(a, b) and max(a, b) of floats: the first unless the second is strictly less
// (greater).
inline double py_min(double a, double b) { return b < a ? b : a; }
// np.minimum and np.maximum of two doubles (a NaN in either gives NaN), as numpy's loops.
inline double np_minimum(double a, double b) { return (a <= b || std::isnan(a)) ? a : b; }
inline double np_maximum(double a, double b) { return (a >= b || std::isnan(a)) ? a : b; }
inline double py_max(double a, double b) { return b > a ? b : a; }

}  // namespace mmagents
