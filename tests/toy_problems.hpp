#pragma once
/// \file
/// Robot-free toy problems for the solvers of optim/ (ours and the peers), each with a solution
/// known on paper, so that a test can compare against a number that no solver produced.
///
///  (a) min_time_problem(): a minimum-time double integrator with a variable step. Two axes,
///      state x = (p1, v1, p2, v2), control u = (h, a1, a2), exact integration of a constant
///      acceleration over the step:  p+ = p + h v + h^2/2 a,  v+ = v + h a.
///      Stage cost l = h + eps * h * |a|^2, bounds h_min <= h <= h_max, |a_i| <= a_max, optional
///      velocity rows |v_i + h a_i| <= v_max (the velocity at the end of each step; with a
///      piecewise-constant acceleration |v| is largest at the knots, and v_0 = 0), terminal
///      equalities x_N = target (from rest at the origin). For eps = 0 the minimum time is
///      analytic (min_time_analytic): each axis rest to rest over a distance d needs
///      T = 2 sqrt(d / a_max) (bang-bang) if the peak speed sqrt(d a_max) stays within v_max,
///      else T = d / v_max + v_max / a_max (trapezoid); the slowest axis sets T*, the other
///      axis can always be slowed down. Both profiles are exactly representable with N >= 2
///      (bang-bang) or N >= 3 (trapezoid) stages, since the steps are free. The optimum is not
///      unique in (h, a) (only T* is), which is part of the test.
///  (b) box_lqr_problem(): x+ = x + u (scalar), l_k = w_k u_k^2 / 2, |u_k| <= b, x_0 = 1,
///      terminal equality x_N = 0, with a box that binds; the KKT point is worked out in
///      box_lqr_solution() below, multipliers included.
///
/// Every model fills exact first derivatives and a Gauss–Newton (PSD) cost Hessian in
/// calc_diff(). The sign convention for multipliers is L = J + sum_i lambda_i c_i, with
/// lambda_i >= 0 on the inequality rows c_i <= 0.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "mpm/optim/problem.hpp"

namespace mpm_test::toy {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using mpm::optim::Problem;
using mpm::optim::StageData;
using mpm::optim::StageModel;
using mpm::optim::TerminalData;
using mpm::optim::TerminalModel;
using mpm::optim::VecRef;

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// ------------------------------------------------------------------------------------------
// (a) Minimum-time double integrator

struct MinTimeOptions {
  int N = 10;
  double h_min = 0.01, h_max = 1.0;
  double a_max = 1.0;
  double v_max = kInf;       ///< finite: 4 inequality rows per stage (|v_i| <= v_max)
  double energy_weight = 0;  ///< eps in l = h + eps h |a|^2 (min_time_analytic needs 0)
  VectorXd target = (VectorXd(4) << 1, 0, 0.5, 0).finished();  ///< (p1, v1, p2, v2) at the end
};

/// Stage of the double integrator. State (p1, v1, p2, v2), control (h, a1, a2).
class DoubleIntegratorStage final : public StageModel {
 public:
  DoubleIntegratorStage(const MinTimeOptions& o, int k)
      : StageModel(4, 3, 0, std::isfinite(o.v_max) ? 4 : 0), eps_(o.energy_weight), v_max_(o.v_max), k_(k) {
    u_lower << o.h_min, -o.a_max, -o.a_max;
    u_upper << o.h_max, o.a_max, o.a_max;
  }

  void calc(StageData& d, const VecRef& x, const VecRef& u) const override {
    const double h = u[0];
    for (int i = 0; i < 2; ++i) {
      const double p = x[2 * i], v = x[2 * i + 1], a = u[1 + i];
      d.x_next[2 * i] = p + h * v + 0.5 * h * h * a;
      d.x_next[2 * i + 1] = v + h * a;
      if (n_in() > 0) {
        d.c[2 * i] = (v + h * a) - v_max_;
        d.c[2 * i + 1] = -(v + h * a) - v_max_;
      }
    }
    d.cost = h + eps_ * h * (u[1] * u[1] + u[2] * u[2]);
  }

  void calc_diff(StageData& d, const VecRef& x, const VecRef& u) const override {
    const double h = u[0];
    d.Fx.setZero();
    d.Fu.setZero();
    for (int i = 0; i < 2; ++i) {
      const double v = x[2 * i + 1], a = u[1 + i];
      d.Fx(2 * i, 2 * i) = 1;
      d.Fx(2 * i, 2 * i + 1) = h;
      d.Fx(2 * i + 1, 2 * i + 1) = 1;
      d.Fu(2 * i, 0) = v + h * a;        // dp+/dh
      d.Fu(2 * i, 1 + i) = 0.5 * h * h;  // dp+/da
      d.Fu(2 * i + 1, 0) = a;            // dv+/dh
      d.Fu(2 * i + 1, 1 + i) = h;        // dv+/da
      if (n_in() > 0) {
        d.Cx.row(2 * i).setZero();
        d.Cx.row(2 * i + 1).setZero();
        d.Cu.row(2 * i).setZero();
        d.Cu.row(2 * i + 1).setZero();
        d.Cx(2 * i, 2 * i + 1) = 1;
        d.Cx(2 * i + 1, 2 * i + 1) = -1;
        d.Cu(2 * i, 0) = a;
        d.Cu(2 * i, 1 + i) = h;
        d.Cu(2 * i + 1, 0) = -a;
        d.Cu(2 * i + 1, 1 + i) = -h;
      }
    }
    const double a2 = u[1] * u[1] + u[2] * u[2];
    d.lx.setZero();
    d.lu << 1 + eps_ * a2, 2 * eps_ * h * u[1], 2 * eps_ * h * u[2];
    // Gauss–Newton: eps h |a|^2 = |r|^2 with r = sqrt(eps h) a, so the PSD block is 2 R^T R,
    // R = dr/du = [sqrt(eps) a / (2 sqrt h), sqrt(eps h) I]. The time term is linear.
    d.lxx.setZero();
    d.lxu.setZero();
    d.luu.setZero();
    if (eps_ > 0 && h > 0) {
      Eigen::Matrix<double, 2, 3> R;
      R.col(0) = std::sqrt(eps_) / (2 * std::sqrt(h)) * u.tail<2>();
      R.rightCols<2>() = std::sqrt(eps_ * h) * Eigen::Matrix2d::Identity();
      d.luu = 2 * R.transpose() * R;
    }
  }

  std::string constraint_name(int row) const override {
    static const char* names[4] = {"v1 <= v_max", "v1 >= -v_max", "v2 <= v_max", "v2 >= -v_max"};
    return std::string(names[row]) + " at knot " + std::to_string(k_ + 1);
  }

 private:
  double eps_, v_max_;
  int k_;
};

/// Terminal equalities x_N = target (no terminal cost).
class TargetTerminal final : public TerminalModel {
 public:
  explicit TargetTerminal(const VectorXd& target)
      : TerminalModel(static_cast<int>(target.size()), static_cast<int>(target.size()), 0), target_(target) {}
  void calc(TerminalData& d, const VecRef& x) const override {
    d.cost = 0;
    d.c = x - target_;
  }
  void calc_diff(TerminalData& d, const VecRef&) const override {
    d.lx.setZero();
    d.lxx.setZero();
    d.Cx.setIdentity();
  }
  std::string constraint_name(int row) const override { return "x_N[" + std::to_string(row) + "] = target"; }

 private:
  VectorXd target_;
};

inline Problem min_time_problem(const MinTimeOptions& o = {}) {
  Problem p;
  p.x0 = VectorXd::Zero(4);
  for (int k = 0; k < o.N; ++k) p.stages.push_back(std::make_shared<DoubleIntegratorStage>(o, k));
  p.terminal = std::make_shared<TargetTerminal>(o.target);
  return p;
}

/// Rest-to-rest minimum time over distance d with |a| <= a_max, |v| <= v_max (paper formula).
inline double rest_to_rest_time(double d, double a_max, double v_max) {
  d = std::abs(d);
  if (std::sqrt(d * a_max) <= v_max) return 2 * std::sqrt(d / a_max);  // bang-bang
  return d / v_max + v_max / a_max;                                    // trapezoid
}

/// T* of min_time_problem for eps = 0 and a target at rest (the slowest axis). Meaningful when
/// N h_min <= T* <= N h_max and N >= 3.
inline double min_time_analytic(const MinTimeOptions& o) {
  return std::max(rest_to_rest_time(o.target[0], o.a_max, o.v_max), rest_to_rest_time(o.target[2], o.a_max, o.v_max));
}

/// A target out of reach: T* = 2 but N h_max = 1.
inline MinTimeOptions unreachable_min_time() {
  MinTimeOptions o;
  o.N = 4;
  o.h_max = 0.25;
  return o;
}

/// Warm start of duration T (like the planner's cycloid): equal steps h = T/N (clamped into
/// [h_min, h_max]) and on each axis a symmetric piecewise-constant accelerate/decelerate
/// profile, +alpha over the first floor(N/2) steps, 0 over the middle step if N is odd, -alpha
/// over the last floor(N/2), alpha chosen so that the axis arrives at rest at its target. It
/// meets the terminal equalities exactly; it respects |a| <= a_max and v_max only if T is long
/// enough (|alpha| may exceed a_max for a short T, and the peak speed alpha * floor(N/2) h
/// may exceed v_max).
inline std::vector<VectorXd> min_time_warm_start(const MinTimeOptions& o, double T) {
  const double h = std::clamp(T / o.N, o.h_min, o.h_max);
  const int m = o.N / 2;
  const double reach = (m * h) * (m * h) + (o.N % 2 ? m * h * h : 0.0);  // distance per unit alpha
  std::vector<VectorXd> us(o.N, VectorXd::Zero(3));
  for (int k = 0; k < o.N; ++k) {
    us[k][0] = h;
    const double sign = k < m ? 1.0 : (k >= o.N - m ? -1.0 : 0.0);
    for (int i = 0; i < 2; ++i) us[k][1 + i] = sign * (m > 0 ? o.target[2 * i] / reach : 0.0);
  }
  return us;
}

// ------------------------------------------------------------------------------------------
// (b) Scalar LQR with a binding box

/// x+ = x + u, l = w u^2 / 2; |u| <= b as bounds on u or (box_as_rows) as two inequality rows
/// u - b <= 0, -u - b <= 0.
class BoxLqrStage final : public StageModel {
 public:
  BoxLqrStage(double w, double b, bool box_as_rows, int k)
      : StageModel(1, 1, 0, box_as_rows ? 2 : 0), w_(w), b_(b), k_(k) {
    if (!box_as_rows) {
      u_lower[0] = -b;
      u_upper[0] = b;
    }
  }
  void calc(StageData& d, const VecRef& x, const VecRef& u) const override {
    d.x_next[0] = x[0] + u[0];
    d.cost = 0.5 * w_ * u[0] * u[0];
    if (n_in() > 0) {
      d.c[0] = u[0] - b_;
      d.c[1] = -u[0] - b_;
    }
  }
  void calc_diff(StageData& d, const VecRef&, const VecRef& u) const override {
    d.Fx(0, 0) = 1;
    d.Fu(0, 0) = 1;
    d.lx[0] = 0;
    d.lu[0] = w_ * u[0];
    d.lxx(0, 0) = 0;
    d.lxu(0, 0) = 0;
    d.luu(0, 0) = w_;  // exact (the cost is quadratic)
    if (n_in() > 0) {
      d.Cx.setZero();
      d.Cu(0, 0) = 1;
      d.Cu(1, 0) = -1;
    }
  }
  std::string constraint_name(int row) const override {
    return std::string(row == 0 ? "u <= b" : "u >= -b") + " at stage " + std::to_string(k_);
  }

 private:
  double w_, b_;
  int k_;
};

inline constexpr double kBoxLqrWeights[4] = {1, 1, 4, 4};
inline constexpr double kBoxLqrBound = 0.3;

inline Problem box_lqr_problem(bool box_as_rows = false) {
  Problem p;
  p.x0 = VectorXd::Constant(1, 1.0);
  for (int k = 0; k < 4; ++k)
    p.stages.push_back(std::make_shared<BoxLqrStage>(kBoxLqrWeights[k], kBoxLqrBound, box_as_rows, k));
  p.terminal = std::make_shared<TargetTerminal>(VectorXd::Zero(1));
  return p;
}

/// The KKT point of box_lqr_problem, by hand. x_N = 1 + sum u_k, so with the terminal
/// multiplier nu, stationarity reads w_k u_k + nu = 0 off the box, i.e. u_k = -nu / w_k, clamped
/// to [-b, b]. Without the box: 1/w = (1, 1, 1/4, 1/4), u = -(0.4, 0.4, 0.1, 0.1), which breaks
/// b = 0.3 on stages 0, 1. With u_0 = u_1 = -0.3 the remaining -0.4 is shared by the two w = 4
/// stages: u_2 = u_3 = -0.2, nu = 4 * 0.2 = 0.8 (and -nu / w_{0,1} = -0.8 < -b: clamped,
/// consistent). Objective (0.09 + 0.09) / 2 + 4 (0.04 + 0.04) / 2 = 0.25. The active lower
/// rows -u - b <= 0 of stages 0, 1 carry mu with w u + nu - mu = 0: mu = -0.3 + 0.8 = 0.5;
/// all other rows are inactive (mu = 0).
struct BoxLqrSolution {
  std::vector<double> u{-0.3, -0.3, -0.2, -0.2};
  double objective = 0.25;
  double terminal_multiplier = 0.8;
  /// multipliers of the rows (u - b, -u - b) of stage k when box_as_rows.
  std::vector<std::pair<double, double>> row_multipliers{{0, 0.5}, {0, 0.5}, {0, 0}, {0, 0}};
};
inline BoxLqrSolution box_lqr_solution() { return {}; }

/// Warm start of the LQR: all controls u0 (0 by default: infeasible for the terminal row).
inline std::vector<VectorXd> box_lqr_warm_start(double u0 = 0) {
  return std::vector<VectorXd>(4, VectorXd::Constant(1, u0));
}

}  // namespace mpm_test::toy
