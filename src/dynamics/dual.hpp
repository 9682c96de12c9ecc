#pragma once
// A forward-mode dual number with N derivative directions, fully inline, for the exact
// derivatives of inverse dynamics. Eigen's AutoDiffScalar computes the same values but its
// expression templates do not inline here (34 us against 7 us per derivative call, measured with
// bench_dynamics when this type replaced it);
// this type is the minimum that kane.hpp needs: + - * /, sin, cos, sqrt, comparisons.
#include <Eigen/Core>
#include <array>
#include <cmath>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MPM_DUAL_MEMBERWISE_COPIES 1
#endif
#endif
#if !defined(MPM_DUAL_MEMBERWISE_COPIES) && defined(__SANITIZE_ADDRESS__)
#define MPM_DUAL_MEMBERWISE_COPIES 1
#endif
#ifndef MPM_DUAL_MEMBERWISE_COPIES
#define MPM_DUAL_MEMBERWISE_COPIES 0
#endif

namespace mpm::detail {

template <int N>
struct Dual {
  double v = 0;
  std::array<double, N> d{};

  Dual() = default;
  Dual(double value) : v(value) {}  // NOLINT: implicit, like a double
  Dual(double value, int direction) : v(value) { d[direction] = 1; }
#if MPM_DUAL_MEMBERWISE_COPIES
  // Under AddressSanitizer the implicit copies are a checked memcpy of 8 (N + 1) bytes, on ASan's
  // slow path above 64 bytes: a third of a sanitized planner run. Member-wise copies avoid it
  // there; elsewhere the implicit ones stay (member-wise: 11 % slower derivatives in Release).
  Dual(const Dual& o) : v(o.v) {
    for (int i = 0; i < N; ++i) d[i] = o.d[i];
  }
  Dual& operator=(const Dual& o) {
    v = o.v;
    for (int i = 0; i < N; ++i) d[i] = o.d[i];
    return *this;
  }
#endif

  Dual& operator+=(const Dual& o) {
    v += o.v;
    for (int i = 0; i < N; ++i) d[i] += o.d[i];
    return *this;
  }
  Dual& operator-=(const Dual& o) {
    v -= o.v;
    for (int i = 0; i < N; ++i) d[i] -= o.d[i];
    return *this;
  }
  Dual& operator*=(const Dual& o) {
    for (int i = 0; i < N; ++i) d[i] = d[i] * o.v + v * o.d[i];
    v *= o.v;
    return *this;
  }
  Dual& operator/=(const Dual& o) {
    const double inv = 1.0 / o.v;
    v *= inv;
    for (int i = 0; i < N; ++i) d[i] = (d[i] - v * o.d[i]) * inv;
    return *this;
  }
};

template <int N>
inline Dual<N> operator+(Dual<N> a, const Dual<N>& b) {
  return a += b;
}
template <int N>
inline Dual<N> operator-(Dual<N> a, const Dual<N>& b) {
  return a -= b;
}
template <int N>
inline Dual<N> operator*(Dual<N> a, const Dual<N>& b) {
  return a *= b;
}
template <int N>
inline Dual<N> operator/(Dual<N> a, const Dual<N>& b) {
  return a /= b;
}
template <int N>
inline Dual<N> operator+(Dual<N> a, double b) {
  a.v += b;
  return a;
}
template <int N>
inline Dual<N> operator+(double b, Dual<N> a) {
  a.v += b;
  return a;
}
template <int N>
inline Dual<N> operator-(Dual<N> a, double b) {
  a.v -= b;
  return a;
}
template <int N>
inline Dual<N> operator-(double b, const Dual<N>& a) {
  return Dual<N>(b) - a;
}
template <int N>
inline Dual<N> operator*(Dual<N> a, double b) {
  a.v *= b;
  for (auto& x : a.d) x *= b;
  return a;
}
template <int N>
inline Dual<N> operator*(double b, Dual<N> a) {
  return a * b;
}
template <int N>
inline Dual<N> operator/(Dual<N> a, double b) {
  return a * (1.0 / b);
}
template <int N>
inline Dual<N> operator/(double b, const Dual<N>& a) {
  return Dual<N>(b) / a;
}
template <int N>
inline Dual<N> operator-(Dual<N> a) {
  a.v = -a.v;
  for (auto& x : a.d) x = -x;
  return a;
}
template <int N>
inline Dual<N> operator+(const Dual<N>& a) {
  return a;
}

#define MPM_DUAL_COMPARE(op)                                    \
  template <int N>                                              \
  inline bool operator op(const Dual<N>& a, const Dual<N>& b) { \
    return a.v op b.v;                                          \
  }                                                             \
  template <int N>                                              \
  inline bool operator op(const Dual<N>& a, double b) {         \
    return a.v op b;                                            \
  }                                                             \
  template <int N>                                              \
  inline bool operator op(double a, const Dual<N>& b) {         \
    return a op b.v;                                            \
  }
MPM_DUAL_COMPARE(<)
MPM_DUAL_COMPARE(>)
MPM_DUAL_COMPARE(<=)
MPM_DUAL_COMPARE(>=)
MPM_DUAL_COMPARE(==)
MPM_DUAL_COMPARE(!=)
#undef MPM_DUAL_COMPARE

template <int N>
inline Dual<N> chain(const Dual<N>& a, double value, double slope) {
  Dual<N> r(value);
  for (int i = 0; i < N; ++i) r.d[i] = slope * a.d[i];
  return r;
}
template <int N>
inline Dual<N> sin(const Dual<N>& a) {
  return chain(a, std::sin(a.v), std::cos(a.v));
}
template <int N>
inline Dual<N> cos(const Dual<N>& a) {
  return chain(a, std::cos(a.v), -std::sin(a.v));
}
template <int N>
inline Dual<N> sqrt(const Dual<N>& a) {
  const double s = std::sqrt(a.v);
  return chain(a, s, 0.5 / s);
}
template <int N>
inline double value_of(const Dual<N>& a) {
  return a.v;
}
template <int N>
inline Dual<N> abs(const Dual<N>& a) {
  return a.v < 0 ? -a : a;
}

}  // namespace mpm::detail

namespace Eigen {
template <int N>
struct NumTraits<mpm::detail::Dual<N>> : NumTraits<double> {
  using Real = mpm::detail::Dual<N>;
  using NonInteger = mpm::detail::Dual<N>;
  using Nested = mpm::detail::Dual<N>;
  using Literal = double;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = N + 1,
    AddCost = N + 1,
    MulCost = 2 * N + 1,
  };
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<mpm::detail::Dual<N>, double, BinaryOp> {
  using ReturnType = mpm::detail::Dual<N>;
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<double, mpm::detail::Dual<N>, BinaryOp> {
  using ReturnType = mpm::detail::Dual<N>;
};
}  // namespace Eigen
