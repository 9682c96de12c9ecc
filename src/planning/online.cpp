// The AL-ANFIS online planner (planning/online.hpp, docs/online.md).
#include "mpm/planning/online.hpp"

#include <algorithm>
#include <array>
#include <iterator>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

#include <Eigen/Dense>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/kinematics/base.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/planning/dataset.hpp"
#include "mpm/planning/transcription.hpp"
#include "mpm/trajectory/cycloid.hpp"

namespace mpm::planning {

namespace {

constexpr double kPi = 3.14159265358979323846;
// The projection aims 0.5 % inside the kinematic limits, so that ADMM's inexactness and the exact
// goal correction rarely leave anything for the stretch (each stretch trial re-checks torques).
constexpr double kInside = 0.995;
// The most intervals an answer may have (the model's N, and N as the stretch grows it): the
// projection works on dense (N x N) matrices, so the time grows with N^2 (N = 1000: 4 s and
// 165 MB for one answer here); beyond this an answer is no longer an online answer.
constexpr int kMaxAnswerIntervals = 1000;

using Clock = std::chrono::steady_clock;
double micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

// One interval of constant jerk j (s units) of length ds from (q, d, a).
inline void step(double& q, double& d, double& a, double j, double ds) {
  q += d * ds + a * (ds * ds / 2) + j * (ds * ds * ds / 6);
  d += a * ds + j * (ds * ds / 2);
  a += j * ds;
}

// The linear map from shape positions at the interior knots (and the goal) to the jerks of the
// discretisation: least squares on the knots 1..N-1 subject to q_N = goal, q'_N = q''_N = 0
// (everything relative to the start, in s units with ds = 1/N). Returns X (N x (N-1)) and x_goal
// (N) with jerks = X y + x_goal * (qT - q0).
void discretisation_map(int N, Eigen::MatrixXd& X, Eigen::VectorXd& x_goal) {
  const double ds = 1.0 / N;
  // Impulse responses: position at knots 1..N, rate and acceleration at N, for unit jerk i.
  Eigen::MatrixXd P(N, N), E(3, N);
  for (int i = 0; i < N; ++i) {
    double q = 0, d = 0, a = 0;
    for (int k = 0; k < N; ++k) {
      step(q, d, a, k == i ? 1.0 : 0.0, ds);
      P(k, i) = q;
    }
    E(0, i) = q;
    E(1, i) = d;
    E(2, i) = a;
  }
  // Scale the unknowns so that the system is well conditioned (a unit jerk moves q by ~ds^3).
  const double scale = 1.0 / (ds * ds * ds);
  const Eigen::MatrixXd Pi = P.topRows(N - 1) * scale;
  const Eigen::MatrixXd Es = E * scale;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N + 3, N + 3);
  K.topLeftCorner(N, N) = Pi.transpose() * Pi;
  K.topLeftCorner(N, N).diagonal().array() += 1e-12 * K.topLeftCorner(N, N).trace() / N;
  K.topRightCorner(N, 3) = Es.transpose();
  K.bottomLeftCorner(3, N) = Es;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(N + 3, N);  // columns: y_1..y_{N-1}, goal
  rhs.topLeftCorner(N, N - 1) = Pi.transpose();
  rhs(N, N - 1) = 1.0;
  const Eigen::MatrixXd sol = K.fullPivLu().solve(rhs);
  X = sol.topLeftCorner(N, N - 1) * scale;
  x_goal = sol.col(N - 1).head(N) * scale;
}

// Exact state at knots and `dense` interior points per interval of the jerk sequences (5 x N),
// s units (interval k of width[k], the widths summing to 1), relative to the start: columns
// g = k (dense + 1) + i.
void dense_states(const Eigen::Matrix<double, 5, Eigen::Dynamic>& jerk, const Eigen::VectorXd& width, int dense,
                  Eigen::Matrix<double, 5, Eigen::Dynamic>& q, Eigen::Matrix<double, 5, Eigen::Dynamic>& d,
                  Eigen::Matrix<double, 5, Eigen::Dynamic>& a) {
  const int N = static_cast<int>(width.size());
  for (int j = 0; j < 5; ++j) {
    double qq = 0, dd = 0, aa = 0;
    for (int k = 0; k < N; ++k) {
      const double ds = width[k];
      const int g0 = k * (dense + 1);
      q(j, g0) = qq;
      d(j, g0) = dd;
      a(j, g0) = aa;
      const double jj = jerk(j, k);
      for (int i = 1; i <= dense; ++i) {
        double q1 = qq, d1 = dd, a1 = aa;
        step(q1, d1, a1, jj, ds * i / (dense + 1));
        q(j, g0 + i) = q1;
        d(j, g0 + i) = d1;
        a(j, g0 + i) = a1;
      }
      step(qq, dd, aa, jj, ds);
    }
    const int gN = N * (dense + 1);
    q(j, gN) = qq;
    d(j, gN) = dd;
    a(j, gN) = aa;
  }
}

std::string limit_name(const char* limit, int j) { return std::string(limit) + " " + kJointNames[j]; }

// Fraction of a knot interval at time t of a plan, and the interval index.
struct PlanCursor {
  const PlanResult& plan;
  Discretisation d;
  int k = 0;
  explicit PlanCursor(const PlanResult& p) : plan(p) {
    const auto dd = discretisation_from_string(p.discretisation);
    d = dd ? *dd : Discretisation::piecewise_linear;
  }
  Vector5 q_at(double t) {
    const auto& kn = plan.knots;
    const int last = static_cast<int>(kn.size()) - 1;
    if (last <= 0) return kn.empty() ? Vector5::Zero() : kn[0].q;
    if (t <= kn[0].t) return kn[0].q;
    if (t >= kn[last].t) return kn[last].q;
    if (kn[k].t > t) k = 0;
    while (k + 1 < last && kn[k + 1].t <= t) ++k;
    const double h = kn[k].h;
    const double s = h > 0 ? std::clamp((t - kn[k].t) / h, 0.0, 1.0) : 0.0;
    return interval_state(d, kn[k], kn[k + 1], s).q;
  }
};

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = p * (v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// Rows of the per-joint projection (docs/online.md), in scaled jerks x_i = jerk_i / N^3 so that
// positions are O(x): jerk k (N rows), acceleration at knots 1..N-1, rate at knots 1..N-1 and at
// every interval's midpoint (N), position at knots 1..N-1, then q_N, q'_N, q''_N; interval k of
// p.width[k] in normalised time. Allocates only when N changes (the re-timing rebuilds it per answer).
void build_projection(const Eigen::VectorXd& width, OnlineWorkspace::Projection& p) {
  const int N = static_cast<int>(width.size()), rows = 5 * N;
  const double s3 = 1.0 / (static_cast<double>(N) * N * N);
  const int rA = N, rD = 2 * N - 1, rDm = 3 * N - 2, rQ = 4 * N - 2, rE = 5 * N - 3;
  p.width = width;
  p.C.setZero(rows, N);
  for (int i = 0; i < N; ++i) {
    double q = 0, d = 0, a = 0;
    for (int k = 0; k < N; ++k) {
      const double j = k == i ? 1.0 / s3 : 0.0, ds = width[k];  // x_i = 1
      double qm = q, dm = d, am = a;
      step(qm, dm, am, j, ds / 2);
      p.C(rDm + k, i) = dm;
      step(q, d, a, j, ds);
      if (k + 1 < N) {
        p.C(rA + k, i) = a;
        p.C(rD + k, i) = d;
        p.C(rQ + k, i) = q;
      }
    }
    p.C(i, i) = 1.0 / s3;
    p.C(rE, i) = q;
    p.C(rE + 1, i) = d;
    p.C(rE + 2, i) = a;
  }
  p.H.resize(N, N);
  p.H.noalias() = p.C.middleRows(rQ, N - 1).transpose() * p.C.middleRows(rQ, N - 1);
  p.H.diagonal().array() += 1e-8 * p.H.trace() / N;
  p.goal_rows = p.C.bottomRows(3);
  const Eigen::Matrix3d gram = p.goal_rows * p.goal_rows.transpose();
  p.goal_correction.resize(N, 3);
  p.goal_correction.noalias() = p.goal_rows.transpose() * gram.inverse();
  p.row_norm = p.C.rowwise().norm();
  p.row_scale = p.row_norm.cwiseInverse();
  p.C = p.row_scale.asDiagonal() * p.C;
  const double rho = 0.1 * p.H.trace() / N, rho_goal = 1e3 * rho;
  p.rho.setConstant(rows, rho);
  p.rho.tail(3).setConstant(rho_goal);
  p.rho_inverse = p.rho.cwiseInverse();
  // K = H + sigma I + C^T diag(rho) C, with rho the same on every row but the goal's three.
  p.K.resize(N, N);
  p.K.noalias() = p.C.transpose() * p.C;
  p.K *= rho;
  p.K.noalias() += (rho_goal - rho) * (p.C.bottomRows(3).transpose() * p.C.bottomRows(3));
  p.K += p.H;
  p.K.diagonal().array() += 1e-6 * rho;  // sigma
  // Its inverse: each ADMM iteration is then one matrix-vector product instead of two
  // triangular solves (which Eigen does not vectorise at these sizes).
  p.K_factor.compute(p.K);
  p.K_inverse.setIdentity(N, N);
  p.K_factor.solveInPlace(p.K_inverse);
  for (auto* v : {&p.l, &p.u, &p.z, &p.y, &p.zn, &p.zt}) v->resize(rows);
  for (auto* v : {&p.x, &p.x0, &p.hx0, &p.xt, &p.rhs}) v->resize(N);
}

}  // namespace

// z = C x without forming the product: C maps scaled jerks to the rows' states, which one
// forward integration gives in O(N) (the dense product is O(N^2); rows normalised as in C).
void projection_rows(const OnlineWorkspace::Projection& p, int N, const Eigen::VectorXd& x, Eigen::VectorXd& z) {
  const double inv_s3 = static_cast<double>(N) * N * N;
  const int rA = N, rD = 2 * N - 1, rDm = 3 * N - 2, rQ = 4 * N - 2, rE = 5 * N - 3;
  double q = 0, d = 0, a = 0;
  for (int k = 0; k < N; ++k) {
    const double j = x[k] * inv_s3, ds = p.width[k];
    z[k] = j;
    z[rDm + k] = d + a * (ds / 2) + j * (ds * ds / 8);
    step(q, d, a, j, ds);
    if (k + 1 < N) {
      z[rA + k] = a;
      z[rD + k] = d;
      z[rQ + k] = q;
    }
  }
  z[rE] = q;
  z[rE + 1] = d;
  z[rE + 2] = a;
  z.head(5 * N).array() *= p.row_scale.array();
}

// g = C^T w by the adjoint of the same integration, O(N).
void projection_rows_transpose(const OnlineWorkspace::Projection& p, int N, const Eigen::VectorXd& w,
                               Eigen::VectorXd& g) {
  const double inv_s3 = static_cast<double>(N) * N * N;
  const int rA = N, rD = 2 * N - 1, rDm = 3 * N - 2, rQ = 4 * N - 2, rE = 5 * N - 3;
  auto wn = [&](int r) { return w[r] * p.row_scale[r]; };
  // adjoints of the state (q, d, a) after interval k
  double Lq = wn(rE), Ld = wn(rE + 1), La = wn(rE + 2);
  for (int k = N - 1; k >= 0; --k) {
    const double ds = p.width[k];
    if (k + 1 < N) {
      Lq += wn(rQ + k);
      Ld += wn(rD + k);
      La += wn(rA + k);
    }
    const double wm = wn(rDm + k);
    g[k] = (wn(k) + Lq * (ds * ds * ds / 6) + Ld * (ds * ds / 2) + La * ds + wm * (ds * ds / 8)) * inv_s3;
    // back through the step to the state before interval k (q's adjoint passes unchanged), plus
    // the midpoint row's share; a before d, which it reads
    La += Lq * (ds * ds / 2) + Ld * ds + wm * (ds / 2);
    Ld += Lq * ds + wm;
  }
}

namespace {

// Times t where the rate d + a t + j t^2 / 2 of a constant-jerk interval vanishes (the position's
// interior extrema); returns how many (0 to 2), not restricted to the interval.
int rate_zeros(double d, double a, double j, double roots[2]) {
  int n = 0;
  if (std::abs(j) > 1e-300) {
    const double disc = a * a - 2 * j * d;
    if (disc >= 0) {
      roots[n++] = (-a + std::sqrt(disc)) / j;
      roots[n++] = (-a - std::sqrt(disc)) / j;
    }
  } else if (std::abs(a) > 1e-300) {
    roots[n++] = -d / a;
  }
  return n;
}

// Smallest and largest position (relative to the start) of a jerk sequence from rest, exact:
// each interval's cubic checked at its ends and where its rate vanishes.
void position_extremes(const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& jerk,
                       const Eigen::VectorXd& width, double& lo, double& hi) {
  double q = 0, d = 0, a = 0;
  lo = hi = 0;
  for (Eigen::Index k = 0; k < width.size(); ++k) {
    const double j = jerk[k], ds = width[k];
    double roots[2];
    const int nr = rate_zeros(d, a, j, roots);
    for (int i = 0; i < nr; ++i)
      if (roots[i] > 0 && roots[i] < ds) {
        const double t = roots[i], qt = q + d * t + a * t * t / 2 + j * t * t * t / 6;
        lo = std::min(lo, qt);
        hi = std::max(hi, qt);
      }
    step(q, d, a, j, ds);
    lo = std::min(lo, q);
    hi = std::max(hi, q);
  }
}

// Projects one joint's jerks (s units, T the duration) onto its limits: minimises the change of
// the interior knot positions subject to |jerk| <= j T^3, |qdd| <= a T^2, |qd| <= v T at the knots
// and midpoints, the position limits, and the goal exactly. ADMM (the OSQP iteration, fixed rho,
// relaxation 1.6) from the unprojected jerks; the goal rows are re-imposed exactly at the end.
// With `target` (the N-1 interior knot positions, s units) the fit is to those positions instead
// of to the unprojected jerks' own, which then only start the iteration (the re-timing).
// Returns false when the rows cannot all be met (the stretch then repairs what is left).
bool project_joint(OnlineWorkspace::Projection& p, Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> jerk, int N,
                   double T, double v_max, double a_max, double j_max, double lo, double hi, double delta,
                   int iterations,
                   const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>* target = nullptr) {
  const double ds = 1.0 / N, s3 = ds * ds * ds;
  const int rA = N, rD = 2 * N - 1, rDm = 3 * N - 2, rQ = 4 * N - 2, rE = 5 * N - 3;
  auto bound = [&](int r0, int count, double lower, double upper) {
    for (int r = r0; r < r0 + count; ++r) {
      p.l[r] = lower * p.row_scale[r];
      p.u[r] = upper * p.row_scale[r];
    }
  };
  bound(0, N, -j_max * T * T * T, j_max * T * T * T);
  bound(rA, N - 1, -a_max * T * T, a_max * T * T);
  bound(rD, N - 1, -v_max * T, v_max * T);
  bound(rDm, N, -v_max * T, v_max * T);
  bound(rQ, N - 1, lo, hi);
  bound(rE, 1, delta, delta);
  bound(rE + 1, 2, 0, 0);
  p.x0 = jerk.transpose() * s3;
  projection_rows(p, N, p.x0, p.zt);
  const double tol = 1e-9;
  if (!target && ((p.zt - p.u).array() <= tol * p.u.cwiseAbs().array().max(1e-12)).all() &&
      ((p.l - p.zt).array() <= tol * p.l.cwiseAbs().array().max(1e-12)).all())
    return true;  // nothing to project
  p.x = p.x0;
  p.z = p.zt.cwiseMax(p.l).cwiseMin(p.u);
  p.y.setZero();
  const double alpha = 1.6, sigma = 1e-6 * p.rho[0];
  // The fit's linear term, the same in every iteration: H x0, or P^T target (P: the unnormalised
  // position rows, C^T of the target rows times their norms).
  if (target) {
    p.zn.setZero();
    for (int k = 0; k + 1 < N; ++k) p.zn[rQ + k] = (*target)[k] * p.row_norm[rQ + k];
    projection_rows_transpose(p, N, p.zn, p.hx0);
  } else {
    p.hx0.noalias() = p.H * p.x0;
  }
  bool converged = false;
  const Eigen::Index rows = p.z.size();
  p.zn = p.rho.cwiseProduct(p.z) - p.y;
  for (int it = 0; it < iterations && !converged; ++it) {
    p.rhs = sigma * p.x + p.hx0;
    projection_rows_transpose(p, N, p.zn, p.xt);
    p.rhs += p.xt;
    p.xt.noalias() = p.K_inverse * p.rhs;
    projection_rows(p, N, p.xt, p.zt);
    p.x = alpha * p.xt + (1 - alpha) * p.x;
    // Relaxed z, its projection onto [l, u], the dual step, and the next iteration's rho z - y,
    // in one pass over the rows.
    for (Eigen::Index r = 0; r < rows; ++r) {
      const double zr = alpha * p.zt[r] + (1 - alpha) * p.z[r];
      const double zp = std::min(std::max(zr + p.y[r] * p.rho_inverse[r], p.l[r]), p.u[r]);  // u wins if l > u
      p.y[r] += p.rho[r] * (zr - zp);
      p.z[r] = zp;
      p.zn[r] = p.rho[r] * zp - p.y[r];
    }
    if (it % 10 == 9) {
      projection_rows(p, N, p.x, p.zt);
      const double primal = (p.zt - p.z).cwiseAbs().maxCoeff();
      converged = primal <= 1e-6 * std::max(1.0, p.z.cwiseAbs().maxCoeff());
    }
  }
  // The goal rows exactly (a small change: the stretch repairs what it disturbs).
  Eigen::Vector3d e(delta, 0, 0);
  p.x += p.goal_correction * (e - p.goal_rows * p.x);
  jerk = p.x.transpose() / s3;
  return converged;
}
}  // namespace

void shape_functions(double s, int M, Eigen::Ref<Eigen::Matrix<double, 4, Eigen::Dynamic>> out) {
  const double w = 2 * kPi;
  out(0, 0) = s - std::sin(w * s) / w;
  out(1, 0) = 1 - std::cos(w * s);
  out(2, 0) = w * std::sin(w * s);
  out(3, 0) = w * w * std::cos(w * s);
  // g = u^3 with u = s (1 - s): zero with two derivatives at both ends.
  const double u = s * (1 - s), u1 = 1 - 2 * s, u2 = -2;
  const double g0 = u * u * u, g1 = 3 * u * u * u1, g2 = 6 * u * u1 * u1 + 3 * u * u * u2,
               g3 = 6 * u1 * u1 * u1 + 18 * u * u1 * u2;
  // Legendre P_m(x), x = 2 s - 1, and its x-derivatives by the three-term recursion.
  const double x = 2 * s - 1;
  double p[4] = {1, 0, 0, 0}, pm[4] = {0, 0, 0, 0};  // P_m and P_{m-1} with derivatives
  for (int m = 0; m < M; ++m) {
    // d/ds = 2 d/dx
    const double P = p[0], Ps = 2 * p[1], Pss = 4 * p[2], Psss = 8 * p[3];
    out(0, 1 + m) = g0 * P;
    out(1, 1 + m) = g1 * P + g0 * Ps;
    out(2, 1 + m) = g2 * P + 2 * g1 * Ps + g0 * Pss;
    out(3, 1 + m) = g3 * P + 3 * g2 * Ps + 3 * g1 * Pss + g0 * Psss;
    double next[4];
    next[0] = ((2 * m + 1) * x * p[0] - m * pm[0]) / (m + 1);
    for (int d = 1; d < 4; ++d) next[d] = pm[d] + (2 * m + 1) * p[d - 1];
    for (int d = 0; d < 4; ++d) {
      pm[d] = p[d];
      p[d] = next[d];
    }
  }
}

Vector5 shape_position(const OnlineShape& shape, double s) {
  const int M = static_cast<int>(shape.coefficients.cols());
  Eigen::Matrix<double, 4, Eigen::Dynamic> f(4, M + 1);
  shape_functions(s, M, f);
  Vector5 q = shape.q_start + (shape.q_goal - shape.q_start) * f(0, 0);
  for (int m = 0; m < M; ++m) q += shape.coefficients.col(m) * f(0, 1 + m);
  return q;
}

OnlineWorkspace::OnlineWorkspace(const OnlineModel& model)
    : anfis(model.anfis), features(online_feature_count(model.features)) {
  resize(model.N, model.basis_functions, OnlineOptions{}.dense_samples);
}

void OnlineWorkspace::resize(int n, int m, int d) {
  if (n == N && m == M && d == dense) return;
  if (n != N || m != M) {
    Eigen::MatrixXd X;
    Eigen::VectorXd xg;
    discretisation_map(n, X, xg);
    // Shape positions at the interior knots: cycloid and basis functions.
    Eigen::VectorXd c(n - 1);
    Eigen::MatrixXd B(n - 1, m);
    Eigen::Matrix<double, 4, Eigen::Dynamic> f(4, m + 1);
    for (int k = 1; k < n; ++k) {
      shape_functions(static_cast<double>(k) / n, m, f);
      c[k - 1] = f(0, 0);
      B.row(k - 1) = f.row(0).tail(m);
    }
    cycloid_jerk = X * c + xg;
    residual_jerk = X * B;
    build_projection(Eigen::VectorXd::Constant(n, 1.0 / n), projection);
    retime_projection = projection;
  }
  N = n;
  M = m;
  dense = d;
  jerk_c.resize(5, N);
  jerk_r.resize(5, N);
  jerk.resize(5, N);
  width.setConstant(N, 1.0 / N);
  retime_factor.resize(N);
  retime_target.resize(5, N + 1);
  const int G = N * (dense + 1) + 1;
  for (auto* a : {&knot_qc, &knot_qr, &knot_dc, &knot_dr, &knot_ac, &knot_ar, &dense_q, &dense_d, &dense_a, &tau_rate,
                  &tau_gravity, &tau_grid})
    a->resize(5, G);
}

const char* to_string(OnlineFeatures f) { return f == OnlineFeatures::pair ? "pair" : "pair_timing"; }

OnlineFeatures online_features_from_string(const std::string& name, const std::string& source) {
  if (name == "pair") return OnlineFeatures::pair;
  if (name == "pair_timing") return OnlineFeatures::pair_timing;
  throw InputError(source, "expected pair or pair_timing, got \"" + name + "\"");
}

int online_feature_count(OnlineFeatures f) { return f == OnlineFeatures::pair ? 8 : 19; }

std::vector<std::string> online_feature_names(OnlineFeatures f) {
  std::vector<std::string> names = {"dthL",      "dthR",     "th1_start", "th2_start",
                                    "th3_start", "th1_goal", "th2_goal",  "th3_goal"};
  if (f == OnlineFeatures::pair_timing) {
    for (int j = 0; j < 5; ++j) names.push_back(std::string("time_share_") + kJointNames[j]);
    for (int j = 0; j < 5; ++j) names.push_back(std::string("abs_d") + kJointNames[j]);
    names.push_back("T_cyc");
  }
  return names;
}

void online_features(const CycloidProfile& cyc, OnlineFeatures f, Eigen::Ref<Eigen::VectorXd> out) {
  out[0] = cyc.q_goal[0] - cyc.q_start[0];
  out[1] = cyc.q_goal[1] - cyc.q_start[1];
  for (int i = 0; i < 3; ++i) {
    out[2 + i] = cyc.q_start[2 + i];
    out[5 + i] = cyc.q_goal[2 + i];
  }
  if (f == OnlineFeatures::pair) return;
  for (int j = 0; j < 5; ++j) {
    // A pair that does not move has no pace to share: 0 (no joint sets it).
    out[8 + j] = cyc.duration > 0 ? cyc.per_joint[j] / cyc.duration : 0.0;
    out[13 + j] = std::abs(cyc.q_goal[j] - cyc.q_start[j]);
  }
  out[18] = cyc.duration;
}

OnlineShape fit_shape(const PlanResult& plan, int M, int samples) {
  if (plan.knots.size() < 2 || !(plan.duration > 0)) throw InputError("fit_shape", "the plan has no duration");
  OnlineShape sh;
  sh.q_start = plan.knots.front().q;
  sh.q_goal = plan.knots.back().q;
  sh.duration = plan.duration;
  PlanCursor cur(plan);
  Eigen::MatrixXd B(samples, M), R(samples, 5);
  Eigen::Matrix<double, 4, Eigen::Dynamic> f(4, M + 1);
  const Vector5 dq = sh.q_goal - sh.q_start;
  for (int i = 0; i < samples; ++i) {
    const double s = static_cast<double>(i) / (samples - 1);
    shape_functions(s, M, f);
    B.row(i) = f.row(0).tail(M);
    R.row(i) = (cur.q_at(s * plan.duration) - sh.q_start - dq * f(0, 0)).transpose();
  }
  sh.coefficients = B.colPivHouseholderQr().solve(R).transpose();
  return sh;
}

OnlineShape predict_shape(const Model& model, const OnlineModel& om, OnlineWorkspace& ws, const Vector5& q_start,
                          const Vector5& q_goal, double* max_firing) {
  const CycloidProfile cyc = cycloid_min_time(model, q_start, q_goal, "start", "goal");
  online_features(cyc, om.features, ws.features);
  const Eigen::VectorXd& y = learning::evaluate(om.anfis, ws.anfis, ws.features);
  if (max_firing) *max_firing = ws.anfis.max_firing;
  OnlineShape sh;
  sh.q_start = q_start;
  sh.q_goal = q_goal;
  const double t_cyc = cyc.duration;
  // Outputs clamped to the training range widened by 10 %: no wild extrapolation.
  auto out = [&](int i) {
    const double off = om.anfis.output_offset[i], sc = om.anfis.output_scale[i];
    return std::clamp(y[i], off - 0.1 * std::abs(sc), off + 1.1 * std::abs(sc));
  };
  sh.duration = t_cyc * std::exp(out(0));
  const int M = om.basis_functions;
  sh.coefficients.resize(5, M);
  for (int j = 0; j < 5; ++j)
    for (int m = 0; m < M; ++m) sh.coefficients(j, m) = out(1 + j * M + m);
  return sh;
}

double trajectory_cost(const Weights& w, const std::vector<Knot>& knots) {
  double c = 0;
  for (const Knot& k : knots)
    c += (k.tau.dot(w.U.cwiseProduct(k.tau)) + w.w_t + k.qd.dot(w.Q.cwiseProduct(k.qd))) * k.h;
  return c;
}

double trajectory_cost_integral(const Model& model, const Weights& w, const PlanResult& plan, double rate) {
  if (plan.knots.size() < 2) return 0;
  const std::vector<Knot> s = sample_plan(model, plan, rate);
  auto f = [&](const Knot& k) { return k.tau.dot(w.U.cwiseProduct(k.tau)) + w.w_t + k.qd.dot(w.Q.cwiseProduct(k.qd)); };
  double c = 0;
  for (size_t i = 0; i + 1 < s.size(); ++i) c += 0.5 * (f(s[i]) + f(s[i + 1])) * (s[i + 1].t - s[i].t);
  // The samples stop at the last multiple of 1/rate: the rest up to the goal knot.
  const Knot& end = plan.knots.back();
  if (end.t > s.back().t) c += 0.5 * (f(s.back()) + f(end)) * (end.t - s.back().t);
  return c;
}

double normalised_joint_rmse(const PlanResult& a, const PlanResult& b, int points) {
  PlanCursor ca(a), cb(b);
  double sum = 0;
  for (int i = 0; i < points; ++i) {
    const double s = points > 1 ? static_cast<double>(i) / (points - 1) : 0.0;
    sum += (ca.q_at(s * a.duration) - cb.q_at(s * b.duration)).squaredNorm();
  }
  return std::sqrt(sum / (5.0 * points));
}

namespace {

bool torque_bound(const std::string& limit) {
  return limit.rfind("tau_", 0) == 0 || limit.rfind("the workspace", 0) == 0;
}

std::string too_many_intervals(double duration, double h_max) {
  return "the duration " + std::to_string(duration) + " s needs more than " + std::to_string(kMaxAnswerIntervals) +
         " intervals of at most h_max = " + std::to_string(h_max) + " s: re-solve offline";
}

// Between three neighbouring grid samples a, b, c of a smooth quantity (equally spaced in time),
// the extremum of the parabola through them when it falls between a and c: where a torque peaks
// between the grid points (found by fuzzing-scale sweeps: 1 answer in 3000 broke a torque limit by
// up to 2e-3 N m between its grid points). Returns false when the parabola has no such extremum.
bool parabola_peak(double a, double b, double c, double& peak) {
  const double curvature = a - 2 * b + c;
  if (curvature == 0) return false;
  const double x = -(c - a) / (2 * curvature);
  if (!(std::abs(x) < 1)) return false;
  peak = b - (c - a) * (c - a) / (8 * curvature);
  return true;
}

// The answer when inverse dynamics meets a configuration the Delta cannot assemble.
OnlineResult leaves_workspace(const OnlineShape& shape, const InputError& e) {
  OnlineResult res;
  res.plan.status = "infeasible";
  res.plan.message = std::string("the predicted path leaves the workspace: ") + e.what();
  res.plan.solver = "al-anfis";
  res.plan.discretisation = to_string(Discretisation::piecewise_linear);
  res.predicted_duration = shape.duration;
  return res;
}

OnlineResult realise_shape_unchecked(const Model& model, const OnlineModel& om, OnlineWorkspace& ws,
                                     const OnlineShape& shape, const BasePose& base, const OnlineOptions& options) {
  const Limits& L = model.limits;
  OnlineResult res;
  PlanResult& r = res.plan;
  r.solver = "al-anfis";
  r.discretisation = to_string(Discretisation::piecewise_linear);
  res.predicted_duration = shape.duration;
  const Vector5 q0 = shape.q_start, dq = shape.q_goal - shape.q_start;
  const double T = shape.duration;
  const int dense = std::max(0, options.dense_samples);
  int N0 = std::max(om.N, 2);
  if (T * options.max_time_scale / N0 < L.h_min) {
    // so short that even the largest stretch stays below h_min: fewer intervals
    N0 = std::max(2, static_cast<int>(std::floor(T * options.max_time_scale / L.h_min)));
  }
  if (T / L.h_max > kMaxAnswerIntervals) {
    r.status = "infeasible";
    r.message = too_many_intervals(T, L.h_max);
    return res;
  }
  if (T / N0 > L.h_max) N0 = static_cast<int>(std::ceil(T / L.h_max));

  // The answer's state: beta (joint limits, per joint), then lambda (rates, accelerations, jerks,
  // torques) on N intervals of widths ws.width.
  Vector5 beta = Vector5::Ones();
  double lambda = 1;
  int N = N0;
  // Whether the last stretch computed the time-scaling terms on its whole grid (one that stops at
  // the kinematic stretch does not get to them; one whose path leaves the workspace stops
  // part-way). Without them the final check evaluates inverse dynamics itself.
  bool assembles = false;
  std::string set_by;
  // The torques at grid point g at base duration Tb stretched by lam: tau = rate / (lam Tb)^2 +
  // gravity + f(qd), from the time-scaling terms (the path is fixed while the time scale varies).
  const auto grid_tau = [&](int g, double lam, double Tb) {
    const double s = 1 / (lam * Tb);
    return Vector5(s * s * ws.tau_rate.col(g) + ws.tau_gravity.col(g) +
                   friction_torque(model, Vector5(s * ws.dense_d.col(g))));
  };
  // Torques that hold their limits with a margin of 0.1 % of the range, so that points between
  // the grid points hold too; `which`, when given, names the first that fails.
  const auto tau_joint_holds = [&](int j, double tau, std::string* which) {
    const double margin = 1e-3 * (L.tau_max[j] - L.tau_min[j]);
    if (tau <= L.tau_max[j] - margin && tau >= L.tau_min[j] + margin) return true;
    if (which) *which = limit_name(tau > L.tau_max[j] - margin ? "tau_max" : "tau_min", j);
    return false;
  };
  const auto tau_holds = [&](const Vector5& tau, std::string* which) {
    for (int j = 0; j < 5; ++j)
      if (!tau_joint_holds(j, tau[j], which)) return false;
    return true;
  };
  // Visits the torques' interpolated peaks between the grid points of each interval (equally
  // spaced there) from the samples in ws.tau_grid: visit(j, peak) returns false to stop, and
  // then so does this.
  const auto visit_torque_peaks = [&](const auto& visit) {
    const int G = static_cast<int>(ws.tau_grid.cols());
    for (int g = 1; g + 1 < G; ++g) {
      if (g % (dense + 1) == 0) continue;  // a knot: its neighbours lie in two intervals
      for (int j = 0; j < 5; ++j) {
        double peak;
        if (parabola_peak(ws.tau_grid(j, g - 1), ws.tau_grid(j, g), ws.tau_grid(j, g + 1), peak) && !visit(j, peak))
          return false;
      }
    }
    return true;
  };

  // The smallest stretch lambda >= 1 of the grid in ws (jerks, dense states, widths) at base
  // duration Tb: the kinematic bound, then the torques on the dense grid. Sets lambda, set_by,
  // assembles, and r.status / r.message when no stretch up to max_time_scale holds.
  auto stretch = [&](double Tb) {
    const int G = N * (dense + 1) + 1;
    assembles = false;
    // lambda >= the kinematic bound: qd = D / (lambda Tb), qdd = A / (lambda Tb)^2, jerk / (lambda Tb)^3.
    lambda = 1;
    set_by.clear();
    auto raise = [&](double need, const char* limit, int j) {  // j < 0: no joint
      if (need > lambda * (1 + 1e-12)) {
        lambda = need;
        set_by = j < 0 ? std::string(limit) : limit_name(limit, j);
      }
    };
    for (int j = 0; j < 5; ++j) {
      const double dmax = ws.dense_d.row(j).cwiseAbs().maxCoeff();
      double dvertex = 0;  // qd is quadratic within an interval: its interior extremum
      for (int k = 0; k < N; ++k) {
        const double jk = ws.jerk(j, k), ds = ws.width[k];
        const int g0 = k * (dense + 1);
        if (jk != 0) {
          const double sig = -ws.dense_a(j, g0) / jk;
          if (sig > 0 && sig < ds)
            dvertex = std::max(dvertex, std::abs(ws.dense_d(j, g0) + ws.dense_a(j, g0) * sig + jk * sig * sig / 2));
        }
      }
      const double amax = ws.dense_a.row(j).cwiseAbs().maxCoeff();
      const double jmax = ws.jerk.row(j).cwiseAbs().maxCoeff();
      raise(std::max(dmax, dvertex) / (Tb * L.qd_max[j]), "qd_max", j);
      raise(std::sqrt(amax / (Tb * Tb * L.qdd_max[j])), "qdd_max", j);
      raise(std::cbrt(jmax / (Tb * Tb * Tb * L.qddd_max[j])), "qddd_max", j);
    }
    raise(L.h_min / (Tb * ws.width.minCoeff()), "h_min", -1);
    if (lambda > options.max_time_scale) {
      r.status = "infeasible";
      char buf[200];
      std::snprintf(buf, sizeof buf, "%s needs the duration stretched %.4g x, beyond max_time_scale %.4g",
                    set_by.c_str(), lambda, options.max_time_scale);
      r.message = buf;
      return;
    }

    // Torque on the dense grid: the dynamics once per grid point (time_scaling_terms; the grid's
    // rates and accelerations are per unit of normalised time), each trial stretch a few
    // multiplications per point.
    assembles = true;
    for (int g = 0; g < G && assembles; ++g) {
      Vector5 rate = Vector5::Zero(), gravity = Vector5::Zero();
      try {
        time_scaling_terms(model, q0 + ws.dense_q.col(g), ws.dense_d.col(g), ws.dense_a.col(g), rate, gravity);
      } catch (const InputError&) {  // the path leaves the workspace
        assembles = false;
      }
      ws.tau_rate.col(g) = rate;
      ws.tau_gravity.col(g) = gravity;
    }
    auto torque_ok = [&](double lam, std::string* which) {
      if (!assembles) {
        if (which) *which = "the workspace (the Delta cannot assemble)";
        return false;
      }
      for (int g = 0; g < G; ++g) {
        ws.tau_grid.col(g) = grid_tau(g, lam, Tb);
        if (!tau_holds(ws.tau_grid.col(g), which)) return false;
      }
      return visit_torque_peaks([&](int j, double peak) { return tau_joint_holds(j, peak, which); });
    };
    std::string tau_limit;
    if (!torque_ok(lambda, &tau_limit)) {
      double lo = lambda, hi = lambda;
      bool found = false;
      while (hi < options.max_time_scale) {
        hi = std::min(hi * 1.25, options.max_time_scale);
        if (torque_ok(hi, nullptr)) {
          found = true;
          break;
        }
        lo = hi;
      }
      if (!found) {
        r.status = "infeasible";
        r.message = tau_limit + " cannot be met by stretching the duration up to " +
                    std::to_string(options.max_time_scale) + " x the prediction";
        lambda = hi;
      } else {
        for (int it = 0; it < 12 && hi - lo > 1e-4 * hi; ++it) {
          const double mid = 0.5 * (lo + hi);
          (torque_ok(mid, nullptr) ? hi : lo) = mid;
        }
        lambda = hi;
        set_by = tau_limit;
      }
    }
  };

  // One attempt at a residual cap, on equal intervals, with more intervals when the stretch needs
  // them. Fills ws and r.status.
  auto attempt = [&](const Vector5& beta_cap) {
    N = N0;
    r.status.clear();
    r.message.clear();
    constexpr int kPasses = 5;
    for (int pass = 0; pass < kPasses; ++pass) {
      ws.resize(N, static_cast<int>(shape.coefficients.cols()), dense);
      ws.width.setConstant(N, 1.0 / N);
      const int G = N * (dense + 1) + 1;
      // Jerks (s units) of the cycloid part and of the residual part, per joint.
      for (int j = 0; j < 5; ++j) {
        ws.jerk_c.row(j) = dq[j] * ws.cycloid_jerk.transpose();
        ws.jerk_r.row(j) = (ws.residual_jerk * shape.coefficients.row(j).transpose()).transpose();
      }
      dense_states(ws.jerk_c, ws.width, dense, ws.knot_qc, ws.knot_dc, ws.knot_ac);
      dense_states(ws.jerk_r, ws.width, dense, ws.knot_qr, ws.knot_dr, ws.knot_ar);

      // beta_j: the largest scale in [0, 1] of joint j's residual that keeps it inside its limits
      // (each joint its own: one joint near a limit does not flatten the others' shapes).
      beta = beta_cap;
      // Lowers beta_j so that the cycloid part qc plus beta_j times the residual qr holds q_j's limits.
      const auto hold_position = [&](int j, double qc, double qr) {
        if (qr > 0 && qc + beta[j] * qr > L.q_max[j]) beta[j] = std::max(0.0, (L.q_max[j] - qc) / qr);
        if (qr < 0 && qc + beta[j] * qr < L.q_min[j]) beta[j] = std::max(0.0, (L.q_min[j] - qc) / qr);
      };
      std::string joint_problem;
      for (int g = 0; g < G; ++g)
        for (int j = 0; j < 5; ++j) {
          const double qc = q0[j] + ws.knot_qc(j, g), qr = ws.knot_qr(j, g);
          if (qc > L.q_max[j] + 1e-9 || qc < L.q_min[j] - 1e-9) {
            joint_problem = limit_name(qc > L.q_max[j] ? "q_max" : "q_min", j);
            continue;
          }
          hold_position(j, qc, qr);
        }
      // Between grid points: each interval's position is a cubic in its local time; where its
      // rate vanishes inside the interval the position peaks. Tighten beta there too (the peak
      // moves a little with beta: three rounds).
      for (int round = 0; round < 3; ++round)
        for (int k = 0; k < N; ++k)
          for (int j = 0; j < 5; ++j) {
            const int g0 = k * (dense + 1);
            auto part = [&](const Eigen::Matrix<double, 5, Eigen::Dynamic>& q,
                            const Eigen::Matrix<double, 5, Eigen::Dynamic>& d,
                            const Eigen::Matrix<double, 5, Eigen::Dynamic>& a,
                            const Eigen::Matrix<double, 5, Eigen::Dynamic>& jk, double sig) {
              return q(j, g0) + d(j, g0) * sig + a(j, g0) * sig * sig / 2 + jk(j, k) * sig * sig * sig / 6;
            };
            const double D = ws.knot_dc(j, g0) + beta[j] * ws.knot_dr(j, g0),
                         A = ws.knot_ac(j, g0) + beta[j] * ws.knot_ar(j, g0),
                         Jk = ws.jerk_c(j, k) + beta[j] * ws.jerk_r(j, k), ds = 1.0 / N;
            double roots[2];
            const int nr = rate_zeros(D, A, Jk, roots);
            for (int i = 0; i < nr; ++i) {
              const double sig = roots[i];
              if (!(sig > 0 && sig < ds)) continue;
              const double qc = q0[j] + part(ws.knot_qc, ws.knot_dc, ws.knot_ac, ws.jerk_c, sig);
              const double qr = part(ws.knot_qr, ws.knot_dr, ws.knot_ar, ws.jerk_r, sig);
              hold_position(j, qc, qr);
            }
          }
      const auto scaled_jerk = [&](int j) { ws.jerk.row(j) = ws.jerk_c.row(j) + beta[j] * ws.jerk_r.row(j); };
      for (int j = 0; j < 5; ++j) scaled_jerk(j);
      if (options.project) {
        // Each joint onto its own kinematic and position limits at the predicted duration.
        // Positions are bounded at the knots; where a peak between knots still passes a limit,
        // the bound is tightened by the excess and the joint projected again.
        for (int j = 0; j < 5; ++j) {
          const double lo0 = L.q_min[j] - q0[j], hi0 = L.q_max[j] - q0[j];
          double lo = lo0 + 1e-4, hi = hi0 - 1e-4;
          for (int rep = 0; rep < 4; ++rep) {
            scaled_jerk(j);
            project_joint(ws.projection, ws.jerk.row(j), N, T, kInside * L.qd_max[j], kInside * L.qdd_max[j],
                          kInside * L.qddd_max[j], lo, hi, dq[j], options.projection_iterations);
            double qmin, qmax;
            position_extremes(ws.jerk.row(j), ws.width, qmin, qmax);
            if (qmax <= hi0 && qmin >= lo0) break;
            if (rep == 3) {  // still a peak past a limit: keep this joint unprojected (beta holds it)
              scaled_jerk(j);
              break;
            }
            if (qmax > hi0) hi -= qmax - hi0 + 1e-4;
            if (qmin < lo0) lo += lo0 - qmin + 1e-4;
          }
        }
        dense_states(ws.jerk, ws.width, dense, ws.dense_q, ws.dense_d, ws.dense_a);
      } else {
        for (int j = 0; j < 5; ++j) {
          ws.dense_q.row(j) = ws.knot_qc.row(j) + beta[j] * ws.knot_qr.row(j);
          ws.dense_d.row(j) = ws.knot_dc.row(j) + beta[j] * ws.knot_dr.row(j);
          ws.dense_a.row(j) = ws.knot_ac.row(j) + beta[j] * ws.knot_ar.row(j);
        }
      }

      stretch(T);
      if (!joint_problem.empty() && r.status.empty()) {
        r.status = "infeasible";
        r.message = joint_problem + ": the cycloid between start and goal leaves the joint limits";
      }
      if (lambda * T / N <= L.h_max * (1 + 1e-12) || !r.status.empty()) break;
      const double needed = std::ceil(lambda * T / L.h_max);  // more intervals, then again
      if (needed > kMaxAnswerIntervals) {
        r.status = "infeasible";
        r.message = too_many_intervals(lambda * T, L.h_max);
        break;
      }
      if (pass == kPasses - 1) {
        // ws holds this pass's N intervals: the answer stays on them, its h_max violation named.
        r.status = "infeasible";
        r.message = "the stretch still needs intervals longer than h_max after " + std::to_string(kPasses) +
                    " passes with more intervals: re-solve offline";
        break;
      }
      N = static_cast<int>(needed);
    }
  };
  std::string uniform_set_by;  // the limit that set the equal intervals' lambda

  // The result from ws at base duration Tb (knots in physical units, objective, violations on the
  // grid, status); `grid_cost` gets its cost (eq. 6.5, no singularity term) integrated over the
  // dense grid by the trapezoidal rule, which compares answers whatever their intervals.
  double grid_cost = 0;
  auto finish = [&](double Tb) {
    const int G = N * (dense + 1) + 1;
    const double Tl = lambda * Tb;
    res.time_scale = Tl / T;
    res.scaled = std::abs(res.time_scale - 1) > 1e-12;
    res.scaled_by = res.uniform_time_scale > 1 + 1e-12 ? uniform_set_by : "";
    r.objective = Objective{};
    r.max_violation = r.max_violation_knots = 0;
    r.worst_violation.clear();
    r.binding.clear();
    r.knots.resize(N + 1);
    // The torques on the grid at the chosen stretch, from the last stretch's time-scaling terms
    // (the same expression the stretch was chosen with; tests/test_dynamics.cpp checks it against
    // inverse dynamics to 1e-14). Without them (see `assembles`), inverse dynamics, which names
    // why a path outside the workspace fails.
    auto tau_at = [&](int g, const Vector5& qd) -> Vector5 {
      if (!assembles)
        return inverse_dynamics(model, ws.dynamics, q0 + ws.dense_q.col(g), qd, ws.dense_a.col(g) / (Tl * Tl));
      return grid_tau(g, lambda, Tb);
    };
    BasePose pose = base;
    double t = 0;
    for (int k = 0; k <= N; ++k) {
      Knot& kn = r.knots[k];
      const int g = k * (dense + 1);
      const double h = k < N ? Tl * ws.width[k] : 0.0;
      kn.t = k == N ? Tl : t;
      kn.h = h;
      t += h;
      kn.q = q0 + ws.dense_q.col(g);
      kn.qd = ws.dense_d.col(g) / Tl;
      kn.qdd = ws.dense_a.col(g) / (Tl * Tl);
      if (k == N) {  // exact by construction up to rounding: state it exactly
        kn.q = shape.q_goal;
        kn.qd.setZero();
        kn.qdd.setZero();
      }
      kn.tau = k == N ? inverse_dynamics(model, ws.dynamics, kn.q, kn.qd, kn.qdd) : tau_at(g, kn.qd);
      kn.base = pose;
      if (forward_kinematics(model, ws.kinematics, kn.base, kn.q) == FkFailure::none)
        kn.pose = ws.kinematics.pose;
      else
        kn.pose.setConstant(std::numeric_limits<double>::quiet_NaN());
      if (k < N) {
        const Eigen::Vector2d jerk(ws.jerk(0, k) / (Tl * Tl * Tl), ws.jerk(1, k) / (Tl * Tl * Tl));
        pose = integrate_base_polynomial(model, pose, kn.qd.head<2>(), kn.qdd.head<2>(), jerk, h);
      }
    }
    r.duration = Tl;
    r.objective.time = om.weights.w_t * Tl;
    for (const Knot& kn : r.knots) {
      r.objective.energy += kn.tau.dot(om.weights.U.cwiseProduct(kn.tau)) * kn.h;
      r.objective.kinetic += kn.qd.dot(om.weights.Q.cwiseProduct(kn.qd)) * kn.h;
    }
    r.objective.total = r.objective.time + r.objective.energy + r.objective.kinetic;
    const double h_shortest = Tl * ws.width.minCoeff(), h_longest = Tl * ws.width.maxCoeff();
    r.duration_at_max = h_longest >= L.h_max * (1 - 1e-9);

    // Violations on the grid (physical units), as the planner reports them; the worst one is
    // named once at the end (no strings per point).
    const char* worst_limit = nullptr;
    int worst_joint = -1;
    auto note = [&](double v, const char* limit, int j, bool at_knot) {
      if (v > r.max_violation) {
        r.max_violation = v;
        worst_limit = limit;
        worst_joint = j;
      }
      if (at_knot) r.max_violation_knots = std::max(r.max_violation_knots, v);
    };
    grid_cost = 0;
    double f_last = 0;
    for (int g = 0; g < G; ++g) {
      const bool at_knot = g % (dense + 1) == 0;
      const Vector5 q = q0 + ws.dense_q.col(g), qd = ws.dense_d.col(g) / Tl, qdd = ws.dense_a.col(g) / (Tl * Tl);
      const Vector5 tau = tau_at(g, qd);
      ws.tau_grid.col(g) = tau;
      for (int j = 0; j < 5; ++j) {
        note(q[j] - L.q_max[j], "q_max", j, at_knot);
        note(L.q_min[j] - q[j], "q_min", j, at_knot);
        note(std::abs(qd[j]) - L.qd_max[j], "qd_max", j, at_knot);
        note(std::abs(qdd[j]) - L.qdd_max[j], "qdd_max", j, at_knot);
        note(tau[j] - L.tau_max[j], "tau_max", j, at_knot);
        note(L.tau_min[j] - tau[j], "tau_min", j, at_knot);
      }
      const double f = tau.dot(om.weights.U.cwiseProduct(tau)) + om.weights.w_t + qd.dot(om.weights.Q.cwiseProduct(qd));
      if (g > 0) grid_cost += 0.5 * (f_last + f) * Tl * ws.width[(g - 1) / (dense + 1)] / (dense + 1);
      f_last = f;
    }
    // Between the grid points: the torques' interpolated peaks inside each interval.
    visit_torque_peaks([&](int j, double peak) {
      note(peak - L.tau_max[j], "tau_max", j, false);
      note(L.tau_min[j] - peak, "tau_min", j, false);
      return true;
    });
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < 5; ++j) note(std::abs(ws.jerk(j, k)) / (Tl * Tl * Tl) - L.qddd_max[j], "qddd_max", j, true);
    note(L.h_min - h_shortest, "h_min", -1, true);
    note(h_longest - L.h_max, "h_max", -1, true);
    const int gN = N * (dense + 1);
    const Vector5 q_end = q0 + ws.dense_q.col(gN);
    note((q_end - shape.q_goal).cwiseAbs().maxCoeff(), "goal.q", -1, true);
    note(ws.dense_d.col(gN).cwiseAbs().maxCoeff() / Tl, "goal qd", -1, true);
    if (worst_limit)
      r.worst_violation = worst_joint < 0 ? std::string(worst_limit) : limit_name(worst_limit, worst_joint);
    if (r.status.empty()) {
      // Relative slack as the planner's tolerance (docs/online.md): round-off, not a violation.
      if (r.max_violation <= 1e-9) {
        r.status = "converged";
      } else {
        r.status = "infeasible";
        char buf[160];
        std::snprintf(buf, sizeof buf, "%s violated by %.3g after the safety pass", r.worst_violation.c_str(),
                      r.max_violation);
        r.message = buf;
      }
    }
    if (!res.scaled_by.empty()) r.binding.push_back({res.scaled_by, 1});
  };

  // Re-timing (OnlineOptions::retime, docs/online.md): the equal intervals hold their limits at
  // the stretch that the most demanding one needs, so every other interval is slower than its
  // own limits require. Interval k gets a speed factor m_k in [1 / lambda, 1] (times its stretched
  // length; never faster than predicted): the smallest at which its grid points hold their rate,
  // acceleration and torque limits and its jerk its limit, adjacent factors within 15 % of each
  // other so that the speed changes smoothly. The jerks are then projected again on those
  // unequal widths, fitting the equal-interval answer's knot positions, and the stretch is
  // re-checked on the new grid. Returns false (ws then no longer holds the answer) when the
  // re-timed path would leave the position limits, the stretch fails, or there is nothing to gain.
  auto retime = [&](double Tb, double& Tr) -> bool {
    if (!assembles) return false;
    const double Tl = lambda * Tb;
    const int per = dense + 1;
    // The smallest speed factor in [lo, 1] at which grid point g holds its limits (the torques
    // hold at 1: the equal-interval answer's stretch).
    auto speed_factor = [&](int g, double lo) {
      double need = lo;
      for (int j = 0; j < 5; ++j) {
        need = std::max(need, std::abs(ws.dense_d(j, g)) / (Tl * kInside * L.qd_max[j]));
        need = std::max(need, std::sqrt(std::abs(ws.dense_a(j, g)) / (Tl * Tl * kInside * L.qdd_max[j])));
      }
      if (need >= 1) return 1.0;
      if (tau_holds(grid_tau(g, lambda * need, Tb), nullptr)) return need;
      double hi = 1;
      for (int it = 0; it < 10; ++it) {
        const double mid = 0.5 * (need + hi);
        (tau_holds(grid_tau(g, lambda * mid, Tb), nullptr) ? hi : need) = mid;
      }
      return hi;
    };
    Eigen::VectorXd& m = ws.retime_factor;
    for (int k = 0; k < N; ++k) {
      double need = std::max(1 / lambda, L.h_min / (Tl * ws.width[k]));
      for (int j = 0; j < 5; ++j)
        need = std::max(need, std::cbrt(std::abs(ws.jerk(j, k)) / (Tl * Tl * Tl * kInside * L.qddd_max[j])));
      for (int g = k * per; g <= (k + 1) * per && need < 1; ++g) need = std::max(need, speed_factor(g, need));
      m[k] = std::min(need, 1.0);
    }
    constexpr double kSmooth = 1.15;
    for (int k = 1; k < N; ++k) m[k] = std::max(m[k], m[k - 1] / kSmooth);
    for (int k = N - 2; k >= 0; --k) m[k] = std::max(m[k], m[k + 1] / kSmooth);
    const double total = ws.width.dot(m);  // the new duration over the old
    if (total > 0.995) return false;       // less than 0.5 % to gain
    Tr = Tl * total;
    for (int k = 0; k <= N; ++k) ws.retime_target.col(k) = ws.dense_q.col(k * per);
    // The old jerks, each interval m_k times shorter, start the projection.
    for (int k = 0; k < N; ++k) ws.jerk.col(k) *= std::pow(Tr / Tl, 3) / (m[k] * m[k] * m[k]);
    ws.width = ws.width.cwiseProduct(m) / total;
    build_projection(ws.width, ws.retime_projection);
    for (int j = 0; j < 5; ++j) {
      const double lo0 = L.q_min[j] - q0[j], hi0 = L.q_max[j] - q0[j];
      const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>> target =
          ws.retime_target.row(j).segment(1, N - 1);
      project_joint(ws.retime_projection, ws.jerk.row(j), N, Tr, kInside * L.qd_max[j], kInside * L.qdd_max[j],
                    kInside * L.qddd_max[j], lo0 + 1e-4, hi0 - 1e-4, dq[j], options.projection_iterations, &target);
      double qmin, qmax;
      position_extremes(ws.jerk.row(j), ws.width, qmin, qmax);
      if (qmax > hi0 || qmin < lo0) return false;
    }
    dense_states(ws.jerk, ws.width, dense, ws.dense_q, ws.dense_d, ws.dense_a);
    stretch(Tr);
    return r.status.empty() && lambda * Tr * ws.width.maxCoeff() <= L.h_max * (1 + 1e-12);
  };

  // The answer at a residual cap: equal intervals (attempt), the result, then up to three
  // re-timing rounds (each re-checks the stretch on the new grid, and what is left of it can be
  // re-timed again; a round is kept only if its answer holds every limit and costs less).
  auto answer = [&](const Vector5& cap) {
    attempt(cap);
    res.residual_scale = beta.minCoeff();
    res.uniform_time_scale = lambda;
    res.retimed = false;
    uniform_set_by = set_by;
    try {
      finish(T);
    } catch (const InputError& e) {  // a blend whose path the Delta cannot assemble: not an answer
      res = leaves_workspace(shape, e);
      return;
    }
    if (!options.retime || r.status != "converged") return;
    double Tb = T;
    for (int round = 0; round < 3 && lambda > 1 + 1e-9; ++round) {
      OnlineResult kept = res;
      const double kept_cost = grid_cost;
      r.status.clear();
      r.message.clear();
      double Tr = 0;
      const bool done = retime(Tb, Tr);
      if (done) finish(Tr);
      if (!done || r.status != "converged" || !(grid_cost < kept_cost * (1 - 1e-9))) {
        res = std::move(kept);
        grid_cost = kept_cost;
        return;
      }
      res.retimed = true;
      Tb = Tr;
    }
  };
  answer(Vector5::Ones());
  // A path error can put the Delta where gravity alone nearly saturates a torque: no stretch then
  // helps much. Blending towards the cycloid path (beta smaller) may: keep the cheapest answer
  // that holds every limit (re-timed where that pays), or the first one if none does.
  if (r.status != "converged" || (torque_bound(uniform_set_by) && res.uniform_time_scale > 1.5)) {
    // The residual caps to try: half, a quarter and none of the first answer's.
    const std::array<Vector5, 3> caps = {Vector5(0.5 * beta), Vector5(0.25 * beta), Vector5::Zero()};
    OnlineResult best = res;
    double best_cost = r.status == "converged" ? grid_cost : std::numeric_limits<double>::infinity();
    for (const Vector5& cap : caps) {
      answer(cap);
      if (r.status == "converged" && grid_cost < best_cost * (1 - 1e-9)) {
        best = res;
        best_cost = grid_cost;
      }
    }
    res = std::move(best);
  }
  return res;
}

OnlineResult realise_shape_once(const Model& model, const OnlineModel& om, OnlineWorkspace& ws,
                                const OnlineShape& shape, const BasePose& base, const OnlineOptions& options) {
  try {
    return realise_shape_unchecked(model, om, ws, shape, base, options);
  } catch (const InputError& e) {
    return leaves_workspace(shape, e);
  }
}
}  // namespace

OnlineResult realise_shape(const Model& model, const OnlineModel& om, OnlineWorkspace& ws, const OnlineShape& shape,
                           const BasePose& base, const OnlineOptions& options) {
  OnlineResult first = realise_shape_once(model, om, ws, shape, base, options);
  if (!options.retry_stretched || first.plan.status != "converged" || first.uniform_time_scale <= 1.05) return first;
  // The projection works at the predicted duration; where it cannot meet the limits there, the
  // whole answer is stretched by what is left. Projected at a duration half-way to that stretch
  // the shape usually meets more of them itself and needs less stretch in all: keep the cheaper
  // answer by the planner's cost (docs/online.md, "From a prediction to a trajectory", step 6).
  // Below a 5 % stretch the gain is small and the second pass would double the median latency.
  OnlineShape longer = shape;
  const double pre = 0.5 * (1 + first.uniform_time_scale);
  longer.duration *= pre;
  OnlineResult second = realise_shape_once(model, om, ws, longer, base, options);
  if (second.plan.status != "converged" || pre * second.time_scale > options.max_time_scale ||
      !(trajectory_cost(om.weights, second.plan.knots) < trajectory_cost(om.weights, first.plan.knots)))
    return first;
  second.predicted_duration = shape.duration;
  if (second.uniform_time_scale <= 1 + 1e-12) second.scaled_by = first.scaled_by;  // the pre-stretch's reason
  second.time_scale *= pre;
  second.uniform_time_scale *= pre;
  second.scaled = true;
  return second;
}

OnlineResult online_plan(const Model& model, const OnlineModel& om, OnlineWorkspace& ws, const Vector5& q_start,
                         const Vector5& q_goal, const BasePose& base, const OnlineOptions& options) {
  const auto t0 = Clock::now();
  const std::uint64_t robot = model_fingerprint(model);
  if (ws.verified_robot != robot || ws.verified_digest != om.robot_digest) {
    if (om.robot_digest != model_digest(model))
      throw InputError("online model", "trained for the robot with digest " + om.robot_digest + ", not this one (" +
                                           model_digest(model) + "): train one for this robot (mpm train)");
    ws.verified_robot = robot;
    ws.verified_digest = om.robot_digest;
  }
  check_joint_limits(model, q_start, "start");
  check_joint_limits(model, q_goal, "goal");
  if (!std::isfinite(base.x) || !std::isfinite(base.y) || !std::isfinite(base.phi))
    throw InputError("base", "value must be finite");
  for (const auto& [q, name] : {std::pair{q_start, "start"}, std::pair{q_goal, "goal"}})
    if (forward_kinematics(model, ws.kinematics, BasePose{}, q) != FkFailure::none)
      throw InputError(name, "the Delta cannot assemble at these joint angles");

  OnlineResult res;
  // Holding torque at either end: no trajectory can change it.
  for (const auto& [q, name] :
       {std::pair{q_start, "the start (start) at rest"}, std::pair{q_goal, "the goal (goal) at rest"}}) {
    const Vector5& tau = inverse_dynamics(model, ws.dynamics, q, Vector5::Zero(), Vector5::Zero());
    for (int j = 0; j < 5; ++j)
      if (tau[j] > model.limits.tau_max[j] + 1e-9 || tau[j] < model.limits.tau_min[j] - 1e-9) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s needs tau %s = %.6g N m, outside the limits [%.6g, %.6g]", name,
                      kJointNames[j], tau[j], model.limits.tau_min[j], model.limits.tau_max[j]);
        res.plan.status = "infeasible";
        res.plan.message = buf;
        res.plan.solver = "al-anfis";
        res.plan.discretisation = to_string(Discretisation::piecewise_linear);
        return res;
      }
  }

  double firing = 0;
  OnlineShape shape;
  const bool still = (q_goal - q_start).cwiseAbs().maxCoeff() == 0;
  if (still) {
    shape.q_start = q_start;
    shape.q_goal = q_goal;
    shape.duration = om.N * model.limits.h_min;  // nothing to do: stay put for the shortest plan
    shape.coefficients.setZero(5, om.basis_functions);
    firing = 1;
  } else {
    shape = predict_shape(model, om, ws, q_start, q_goal, &firing);
  }
  const auto t1 = Clock::now();
  OnlineOptions opt = options;
  res = realise_shape(model, om, ws, shape, base, opt);
  const auto t2 = Clock::now();

  // A pair that does not move is answered without the ANFIS (firing 1): no domain to leave,
  // and the workspace's features are still the previous query's.
  if (!still && !learning::in_domain(om.anfis, ws.features)) {
    res.in_domain = false;
    std::string which;
    for (int i = 0; i < om.anfis.inputs(); ++i)
      if (ws.features[i] < om.anfis.domain_min[i] || ws.features[i] > om.anfis.domain_max[i]) {
        if (!which.empty()) which += ", ";
        which += om.anfis.input_names.size() > static_cast<size_t>(i) ? om.anfis.input_names[i] : std::to_string(i);
      }
    res.domain_message = "outside the training box in " + which + ": the answer is safe but may be far from optimal";
  } else if (firing < om.min_firing) {
    res.in_domain = false;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "far from every training pair (strongest rule fires %.3g < %.3g): the answer is safe but may be "
                  "far from optimal",
                  firing, om.min_firing);
    res.domain_message = buf;
  }
  res.predict_us = micros(t0, t1);
  res.total_us = micros(t0, t2);
  res.plan.solve_time_ms = res.total_us / 1000;
  return res;
}

nlohmann::json online_result_to_json(const OnlineResult& r, const std::string& model_path) {
  nlohmann::json j = plan_result_to_json(r.plan);
  j["online"] = {{"model", model_path},
                 {"in_domain", r.in_domain},
                 {"domain_message", r.domain_message},
                 {"predicted_duration", r.predicted_duration},
                 {"time_scale", r.time_scale},
                 {"scaled", r.scaled},
                 {"scaled_by", r.scaled_by},
                 {"uniform_time_scale", r.uniform_time_scale},
                 {"retimed", r.retimed},
                 {"residual_scale", r.residual_scale},
                 {"predict_us", r.predict_us},
                 {"total_us", r.total_us}};
  return j;
}

nlohmann::json online_accuracy_to_json(const OnlineAccuracy& a) {
  return {{"pairs", a.pairs},
          {"joint_rmse_mean", a.joint_rmse_mean},
          {"joint_rmse_median", a.joint_rmse_median},
          {"joint_rmse_p95", a.joint_rmse_p95},
          {"joint_rmse_max", a.joint_rmse_max},
          {"cost_ratio_mean", a.cost_ratio_mean},
          {"cost_ratio_median", a.cost_ratio_median},
          {"cost_ratio_p95", a.cost_ratio_p95},
          {"cost_ratio_max", a.cost_ratio_max},
          {"cost_ratio_mean_converged", a.cost_ratio_mean_converged},
          {"within_5_percent", a.within_5_percent},
          {"knot_cost_ratio_mean", a.knot_cost_ratio_mean},
          {"projection_rmse_mean", a.projection_rmse_mean},
          {"latency_us_median", a.latency_us_median},
          {"latency_us_p99", a.latency_us_p99},
          {"scaled", a.scaled},
          {"retimed", a.retimed},
          {"out_of_domain", a.out_of_domain},
          {"not_converged", a.not_converged}};
}

OnlineAccuracy evaluate_online_model(const Model& model, const OnlineModel& om, const Dataset& data,
                                     const std::vector<int>& records, const OnlineOptions& options,
                                     std::vector<OnlinePairEvaluation>* pairs) {
  OnlineAccuracy acc;
  OnlineWorkspace ws(om);
  std::vector<double> rmse, ratio, latency;
  double proj = 0, knot_ratio = 0, converged_ratio = 0;
  if (pairs) pairs->clear();
  for (int i : records) {
    const DatasetRecord& rec = data.records.at(i);
    if (rec.status != "converged") continue;
    const OnlineResult on = online_plan(model, om, ws, rec.start, rec.goal, {}, options);
    OnlinePairEvaluation e;
    e.record = i;
    e.index = rec.index;
    e.status = on.plan.status;
    e.in_domain = on.in_domain;
    e.scaled = on.scaled;
    e.retimed = on.retimed;
    e.time_scale = on.time_scale;
    e.joint_rmse = normalised_joint_rmse(on.plan, rec.result);
    e.cost_ratio =
        trajectory_cost_integral(model, om.weights, on.plan) / trajectory_cost_integral(model, om.weights, rec.result);
    e.total_us = on.total_us;
    ++acc.pairs;
    if (e.status == "converged") {
      converged_ratio += e.cost_ratio;
      acc.within_5_percent += e.cost_ratio <= 1.05;
    } else {
      ++acc.not_converged;
    }
    acc.scaled += e.scaled;
    acc.retimed += e.retimed;
    acc.out_of_domain += !e.in_domain;
    rmse.push_back(e.joint_rmse);
    ratio.push_back(e.cost_ratio);
    latency.push_back(e.total_us);
    knot_ratio += trajectory_cost(om.weights, on.plan.knots) / trajectory_cost(om.weights, rec.result.knots);
    const OnlineResult fitted = realise_shape(model, om, ws, fit_shape(rec.result, om.basis_functions), {}, options);
    proj += normalised_joint_rmse(fitted.plan, rec.result);
    if (pairs) pairs->push_back(std::move(e));
  }
  if (acc.pairs == 0) return acc;
  acc.joint_rmse_mean = std::accumulate(rmse.begin(), rmse.end(), 0.0) / acc.pairs;
  acc.joint_rmse_median = quantile(rmse, 0.5);
  acc.joint_rmse_p95 = quantile(rmse, 0.95);
  acc.joint_rmse_max = *std::max_element(rmse.begin(), rmse.end());
  acc.cost_ratio_mean = std::accumulate(ratio.begin(), ratio.end(), 0.0) / acc.pairs;
  acc.cost_ratio_median = quantile(ratio, 0.5);
  acc.cost_ratio_p95 = quantile(ratio, 0.95);
  acc.cost_ratio_max = *std::max_element(ratio.begin(), ratio.end());
  const int converged = acc.pairs - acc.not_converged;
  acc.cost_ratio_mean_converged = converged > 0 ? converged_ratio / converged : 0;
  acc.projection_rmse_mean = proj / acc.pairs;
  acc.knot_cost_ratio_mean = knot_ratio / acc.pairs;
  acc.latency_us_median = quantile(latency, 0.5);
  acc.latency_us_p99 = quantile(latency, 0.99);
  return acc;
}

OnlineEvaluation evaluate_online_model_on_files(const Model& model, const OnlineModel& om,
                                                const std::vector<std::string>& files, const OnlineOptions& options) {
  if (files.empty()) throw InputError("--data", "no dataset file given");
  // Every file is checked before any query: a mismatch found after minutes of work helps no one.
  Dataset all;
  std::vector<int> file_of;
  for (size_t f = 0; f < files.size(); ++f) {
    Dataset d = read_dataset(files[f]);
    check_dataset_fits_online_model(model, om, d, files[f]);
    if (f == 0) {
      all = std::move(d);
    } else {
      all.records.insert(all.records.end(), std::make_move_iterator(d.records.begin()),
                         std::make_move_iterator(d.records.end()));
    }
    file_of.resize(all.records.size(), static_cast<int>(f));
  }
  OnlineEvaluation ev;
  ev.records = static_cast<int>(all.records.size());
  for (const DatasetRecord& r : all.records) ev.records_not_converged_offline += r.status != "converged";
  if (ev.records_not_converged_offline == ev.records)
    throw InputError("--data", "no record whose offline solve converged: nothing to compare with");
  std::vector<int> records(all.records.size());
  std::iota(records.begin(), records.end(), 0);
  ev.accuracy = evaluate_online_model(model, om, all, records, options, &ev.pairs);
  for (OnlinePairEvaluation& p : ev.pairs) p.file = file_of[p.record];
  return ev;
}

nlohmann::json online_evaluation_to_json(const OnlineEvaluation& e) {
  nlohmann::json j = online_accuracy_to_json(e.accuracy);
  j["records"] = e.records;
  j["records_not_converged_offline"] = e.records_not_converged_offline;
  return j;
}

std::string online_pairs_csv(const OnlineEvaluation& e) {
  std::string csv = "file,index,status,in_domain,scaled,retimed,time_scale,joint_rmse,cost_ratio,total_us\n";
  char line[256];
  for (const OnlinePairEvaluation& p : e.pairs) {
    std::snprintf(line, sizeof line, "%d,%d,%s,%d,%d,%d,%.17g,%.17g,%.17g,%.6g\n", p.file, p.index, p.status.c_str(),
                  p.in_domain, p.scaled, p.retimed, p.time_scale, p.joint_rmse, p.cost_ratio, p.total_us);
    csv += line;
  }
  return csv;
}

void check_dataset_fits_online_model(const Model& model, const OnlineModel& om, const Dataset& data,
                                     const std::string& source) {
  if (data.robot_digest != model_digest(model))
    throw InputError(source, "the dataset was made for the robot with digest " + data.robot_digest +
                                 ", not this one (" + model_digest(model) + ")");
  if (om.robot_digest != data.robot_digest)
    throw InputError(source, "the dataset was made for the robot with digest " + data.robot_digest +
                                 ", the online model for " + om.robot_digest);
  const Weights& w = data.options.weights;
  if (w.U != om.weights.U || w.w_t != om.weights.w_t || w.Q != om.weights.Q || w.delta != om.weights.delta)
    throw InputError(source,
                     "its objective weights differ from the online model's: the cost ratios would compare "
                     "different objectives");
  if (data.options.discretisation != Discretisation::piecewise_linear)
    throw InputError(source, "the online planner answers with piecewise-linear (jerk-limited) plans only");
}

OnlineModel train_online_model(const Model& model, const Dataset& data, const OnlineTrainOptions& options,
                               OnlineAccuracy* test_accuracy, std::vector<int>* test_records) {
  if (data.robot_digest != model_digest(model))
    throw InputError("--data", "the dataset was made for the robot with digest " + data.robot_digest +
                                   ", not this one (" + model_digest(model) + ")");
  if (data.options.discretisation != Discretisation::piecewise_linear)
    throw InputError("--data", "the online planner learns piecewise-linear (jerk-limited) plans only");
  if (data.options.N > kMaxAnswerIntervals)
    throw InputError("--data", "the dataset's plans have N = " + std::to_string(data.options.N) +
                                   " intervals; the online planner answers with at most " +
                                   std::to_string(kMaxAnswerIntervals));
  const int M = options.basis_functions;
  if (M < 1 || M > 20) throw InputError("--basis", "expected 1 to 20 basis functions, got " + std::to_string(M));
  if (!(options.test_fraction >= 0 && options.test_fraction < 0.9))
    throw InputError("--test-fraction", "expected a value in [0, 0.9)");
  std::vector<int> train, test;
  for (int i = 0; i < static_cast<int>(data.records.size()); ++i) {
    const DatasetRecord& rec = data.records[i];
    if (rec.status != "converged" || rec.result.knots.size() < 2) continue;
    const double u =
        static_cast<double>(splitmix64(static_cast<std::uint64_t>(rec.index) ^ 0x6f6e6c696e65ull) >> 11) * 0x1.0p-53;
    (u < options.test_fraction ? test : train).push_back(i);
  }
  if (train.size() < 20)
    throw InputError("--data", "only " + std::to_string(train.size()) +
                                   " converged training records (need at least 20): generate a larger dataset");
  const int n = static_cast<int>(train.size());
  const int n_features = online_feature_count(options.features);
  Eigen::MatrixXd X(n, n_features), Y(n, 1 + 5 * M);
  for (int r = 0; r < n; ++r) {
    const DatasetRecord& rec = data.records[train[r]];
    const CycloidProfile cyc = cycloid_min_time(model, rec.start, rec.goal);
    Eigen::VectorXd f(n_features);
    online_features(cyc, options.features, f);
    X.row(r) = f.transpose();
    const OnlineShape sh = fit_shape(rec.result, M);
    const double t_cyc = cyc.duration;
    Y(r, 0) = std::log(rec.result.duration / t_cyc);
    for (int j = 0; j < 5; ++j)
      for (int m = 0; m < M; ++m) Y(r, 1 + j * M + m) = sh.coefficients(j, m);
  }
  learning::TrainOptions to = options.anfis;
  to.test_fraction = 0;
  learning::TrainReport rep;
  OnlineModel om;
  om.robot_digest = data.robot_digest;
  om.weights = data.options.weights;
  om.N = data.options.N;
  om.basis_functions = M;
  om.features = options.features;
  om.anfis = learning::train_anfis(X, Y, to, &rep);
  om.anfis.input_names = online_feature_names(options.features);
  om.anfis.output_names.clear();
  om.anfis.output_names.push_back("log_duration_ratio");
  for (int j = 0; j < 5; ++j)
    for (int m = 0; m < M; ++m)
      om.anfis.output_names.push_back(std::string("a_") + kJointNames[j] + "_" + std::to_string(m));
  // Out-of-domain threshold: a quarter of the 1 % quantile of the strongest firing on the
  // training pairs.
  {
    learning::AnfisWorkspace aw(om.anfis);
    std::vector<double> fire(n);
    for (int r = 0; r < n; ++r) {
      learning::evaluate(om.anfis, aw, X.row(r).transpose());
      fire[r] = aw.max_firing;
    }
    om.min_firing = 0.25 * quantile(fire, 0.01);
  }
  OnlineAccuracy acc = evaluate_online_model(model, om, data, test);
  om.training = {{"records", static_cast<int>(data.records.size())},
                 {"train_pairs", n},
                 {"test_pairs", static_cast<int>(test.size())},
                 {"basis_functions", M},
                 {"rules", rep.rules},
                 {"epochs", rep.epochs},
                 {"best_epoch", rep.best_epoch},
                 {"stop_reason", rep.stop_reason},
                 {"train_rmse", rep.train_rmse},
                 {"validation_rmse", rep.validation_rmse},
                 {"seconds", rep.seconds},
                 {"test_accuracy", online_accuracy_to_json(acc)}};
  if (test_accuracy) *test_accuracy = acc;
  if (test_records) *test_records = test;
  return om;
}

// ----------------------------------------------------------------------------- JSON

namespace {

const nlohmann::json& field(const nlohmann::json& j, const char* key, const std::string& source) {
  if (!j.is_object()) throw InputError(source, "expected a JSON object");
  auto it = j.find(key);
  if (it == j.end()) throw InputError(source + ": " + key, "missing");
  return *it;
}
double number(const nlohmann::json& j, const char* key, const std::string& source) {
  const auto& v = field(j, key, source);
  if (!v.is_number()) throw InputError(source + ": " + key, "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(source + ": " + key, "value must be finite");
  return d;
}
Vector5 vector5(const nlohmann::json& j, const char* key, const std::string& source) {
  const auto& v = field(j, key, source);
  if (!v.is_array() || v.size() != 5) throw InputError(source + ": " + key, "expected a list of 5 numbers");
  Vector5 out;
  for (int i = 0; i < 5; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      throw InputError(source + ": " + key + "[" + std::to_string(i) + "]", "expected a finite number");
    out[i] = v[i].get<double>();
  }
  return out;
}

}  // namespace

nlohmann::json online_model_to_json(const OnlineModel& om) {
  return {{"format", "mpmplan-online"},
          {"version", 1},
          {"robot_digest", om.robot_digest},
          {"weights",
           {{"U", json_vector(om.weights.U)},
            {"w_t", om.weights.w_t},
            {"Q", json_vector(om.weights.Q)},
            {"delta", om.weights.delta}}},
          {"N", om.N},
          {"basis_functions", om.basis_functions},
          {"features", to_string(om.features)},
          {"min_firing", om.min_firing},
          {"training", om.training},
          {"anfis", learning::anfis_to_json(om.anfis)}};
}

OnlineModel online_model_from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source, "expected a JSON object (an mpmplan online model)");
  const auto& fmt = field(j, "format", source);
  if (!fmt.is_string() || fmt.get<std::string>() != "mpmplan-online")
    throw InputError(source + ": format", "expected \"mpmplan-online\" (a model written by mpm train)");
  if (number(j, "version", source) != 1) throw InputError(source + ": version", "expected 1");
  static const char* const known[] = {"format",          "version",  "robot_digest", "weights",  "N",
                                      "basis_functions", "features", "min_firing",   "training", "anfis"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::find_if(std::begin(known), std::end(known), [&](const char* k) { return it.key() == k; }) ==
        std::end(known))
      throw InputError(source + ": " + it.key(), "unknown key");
  OnlineModel om;
  const auto& dig = field(j, "robot_digest", source);
  if (!dig.is_string()) throw InputError(source + ": robot_digest", "expected a string");
  om.robot_digest = dig.get<std::string>();
  const auto& w = field(j, "weights", source);
  const std::string ws = source + ": weights";
  om.weights.U = vector5(w, "U", ws);
  om.weights.w_t = number(w, "w_t", ws);
  om.weights.Q = vector5(w, "Q", ws);
  om.weights.delta = number(w, "delta", ws);
  const double N = number(j, "N", source), M = number(j, "basis_functions", source);
  if (N != std::floor(N) || N < 2 || N > kMaxAnswerIntervals)
    throw InputError(source + ": N", "expected an integer in [2, " + std::to_string(kMaxAnswerIntervals) + "]");
  if (M != std::floor(M) || M < 1 || M > 20)
    throw InputError(source + ": basis_functions", "expected an integer in [1, 20]");
  om.N = static_cast<int>(N);
  om.basis_functions = static_cast<int>(M);
  // Models written before stop 22 have no `features`: they see the pair's eight.
  om.features = OnlineFeatures::pair;
  if (auto it = j.find("features"); it != j.end()) {
    if (!it->is_string()) throw InputError(source + ": features", "expected a string (pair or pair_timing)");
    om.features = online_features_from_string(it->get<std::string>(), source + ": features");
  }
  om.min_firing = number(j, "min_firing", source);
  om.training = field(j, "training", source);
  om.anfis = learning::anfis_from_json(field(j, "anfis", source), source + ": anfis");
  const int n_features = online_feature_count(om.features);
  if (om.anfis.inputs() != n_features || om.anfis.outputs() != 1 + 5 * om.basis_functions)
    throw InputError(source + ": anfis",
                     "expected " + std::to_string(n_features) + " inputs (features " + to_string(om.features) +
                         ") and " + std::to_string(1 + 5 * om.basis_functions) + " outputs, got " +
                         std::to_string(om.anfis.inputs()) + " and " + std::to_string(om.anfis.outputs()));
  return om;
}

void save_online_model(const OnlineModel& om, const std::string& path) {
  write_file_atomic(path, online_model_to_json(om).dump() + "\n");
}

OnlineModel load_online_model(const std::string& path) {
  const std::string text = read_input_file(path, "the model file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string("not valid JSON (truncated or damaged?): ") + e.what());
  }
  return online_model_from_json(j, path);
}

}  // namespace mpm::planning
