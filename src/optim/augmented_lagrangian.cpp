// The augmented Lagrangian method of optim/augmented_lagrangian.hpp. Notation: c the constraint
// rows of a stage, lambda their multipliers, rho the penalty. PHR terms:
//   equality   psi(c) = lambda c + rho/2 c^2,                     dpsi/dc = lambda + rho c
//   inequality psi(c) = (max(0, lambda + rho c)^2 - lambda^2)/(2 rho), dpsi/dc = max(0, lambda + rho c)
// and the Gauss–Newton Hessian rho (dc)^T dc on the rows where dpsi/dc is "active".
#include "mpm/optim/augmented_lagrangian.hpp"

#include <LBFGSB.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>

namespace mpm::optim {
namespace {
using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

/// A matrix's non-zeros by column, taken from its values (an exact zero is skipped, so the
/// pattern is always right). The transition Jacobians of a stage are mostly identity and
/// diagonal blocks (the thesis transcription: 30 of 225 entries of F_x, 30 of 90 of F_u), and
/// the Riccati recursion's products with them are most of its work when done densely.
struct ColumnSparse {
  Eigen::VectorXi start, row;
  VectorXd val;
  int rows = 0, cols = 0;

  void reserve(int r, int c) {
    rows = r;
    cols = c;
    start = Eigen::VectorXi::Zero(c + 1);
    row = Eigen::VectorXi::Zero(r * c);
    val = VectorXd::Zero(r * c);
  }
  template <class Matrix>
  void assign(const Matrix& A) {
    int n = 0;
    for (int j = 0; j < cols; ++j) {
      start[j] = n;
      for (int i = 0; i < rows; ++i)
        if (A(i, j) != 0) {
          row[n] = i;
          val[n++] = A(i, j);
        }
    }
    start[cols] = n;
  }
  /// out = V A (V has `rows` columns).
  template <class Out>
  void left_product(const MatrixXd& V, Out& out) const {
    for (int j = 0; j < cols; ++j) {
      auto oj = out.col(j);
      oj.setZero();
      for (int p = start[j]; p < start[j + 1]; ++p) oj += val[p] * V.col(row[p]);
    }
  }
  /// out += A x.
  template <class In, class Out>
  void add_product(const In& x, Out& out) const {
    for (int j = 0; j < cols; ++j)
      for (int p = start[j]; p < start[j + 1]; ++p) out[row[p]] += val[p] * x[j];
  }
  /// out += A^T B (B has `rows` rows).
  template <class In, class Out>
  void add_transpose_product(const In& B, Out& out) const {
    for (int b = 0; b < B.cols(); ++b)
      for (int a = 0; a < cols; ++a) {
        double sum = 0;
        for (int p = start[a]; p < start[a + 1]; ++p) sum += val[p] * B(row[p], b);
        out(a, b) += sum;
      }
  }
};

const char* to_string(InnerSolver s) { return s == InnerSolver::newton ? "newton" : "lbfgs"; }

struct AlSolver::Impl {
  const Problem* pb = nullptr;
  AlSettings st;
  int N = 0, nx = 0, nu_total = 0;
  bool bounds_in_al = true;  // newton: bounds are AL inequalities; lbfgs: exact (L-BFGS-B)

  // Iterate and trial trajectories with their stage data.
  std::vector<VectorXd> us, xs, us_try, xs_try, us_best, xs_best, grad, costate;
  std::vector<std::unique_ptr<StageData>> dat, dat_try, dat_best;  // best: the step extension's
  std::unique_ptr<TerminalData> tdat, tdat_try, tdat_best;
  // Multipliers: stage rows, bound rows (lower, upper), terminal rows.
  std::vector<VectorXd> lam, lam_lo, lam_hi;
  VectorXd lamN;
  double rho = 10;
  // Per-stage AL coefficient buffers.
  std::vector<VectorXd> w, wd;  // dpsi/dc and the Gauss–Newton weight (rho or 0)
  VectorXd wN, wdN;
  // The Newton step's model of the PHR terms (see predict_active_set): linear coefficient and
  // curvature of each row, for stage rows, terminal rows and the bound rows (lower, upper).
  std::vector<VectorXd> wm, wdm, bm_lo, bm_hi, bdm_lo, bdm_hi;
  VectorXd wmN, wdmN;
  // The step of the linearised rollout: dxs[k], dus[k].
  std::vector<VectorXd> dxs, dus;
  VectorXd c_pred;  // scratch: the linearised rows of one stage
  long passes_total = 0;
  // Riccati workspace.
  std::vector<MatrixXd> K;
  std::vector<VectorXd> kff;
  std::vector<ColumnSparse> Fx_sparse, Fu_sparse;  // of dat[k]'s Jacobians (calc_diff_all)
  std::vector<VectorXd> Vx_at;                     // value function of the last backward pass at each stage
  std::vector<MatrixXd> Vxx_at;
  bool values_valid = false;
  double mu_of_values = 0;
  int last_changed_stage = -1;
  // The AL derivatives of each stage on the model's active rows (al_derivatives), recomputed
  // where stage_dirty is set: by a new model (model_from_current) or an active-set change.
  std::vector<VectorXd> ax_of, au_of;
  std::vector<MatrixXd> axx_of, axu_of, auu_of;
  std::vector<char> stage_dirty;
  VectorXd Vx, Qx, Qu;
  MatrixXd Vxx, Qxx, Quu, Qux, VF, VFu, CD, Hzz;
  Eigen::LLT<MatrixXd> llt;
  // L-BFGS-B buffers.
  VectorXd z, z_lb, z_ub, z_grad, z_best;
  double best_value = kInf;

  SolverResults res;
  Clock::time_point t_start;
  int inner_total = 0;
  int steps_taken = 0;  // accepted inner steps in the solve (an iteration may accept none)
  double newton_mu = 1e-8;

  bool out_of_time() const { return std::chrono::duration<double>(Clock::now() - t_start).count() > st.time_limit_s; }

  void log(const char* fmt, double a = 0, double b = 0, double c = 0, double d = 0, double e = 0, double f = 0,
           double g = 0) {
    if (!st.verbose) return;
    char buf[256];
    std::snprintf(buf, sizeof buf, fmt, a, b, c, d, e, f, g);
    if (st.log)
      st.log(buf);
    else
      std::cerr << buf << "\n";
  }

  void setup(const Problem& problem, const AlSettings& settings) {
    problem.check();
    pb = &problem;
    st = settings;
    N = problem.horizon();
    nx = problem.nx();
    nu_total = problem.n_controls();
    bounds_in_al = st.inner == InnerSolver::newton;
    us.resize(N);
    us_try.resize(N);
    us_best.resize(N);
    grad.resize(N);
    lam_lo.resize(N);
    lam_hi.resize(N);
    xs.assign(N + 1, VectorXd::Zero(nx));
    xs_try.assign(N + 1, VectorXd::Zero(nx));
    xs_best.assign(N + 1, VectorXd::Zero(nx));
    costate.assign(N + 1, VectorXd::Zero(nx));
    dat.clear();
    dat_try.clear();
    dat_best.clear();
    for (auto* v : {&wm, &wdm, &bm_lo, &bm_hi, &bdm_lo, &bdm_hi, &dus}) v->clear();
    dxs.assign(N + 1, VectorXd::Zero(nx));
    lam.resize(N);
    w.resize(N);
    wd.resize(N);
    K.resize(N);
    kff.resize(N);
    Fx_sparse.resize(N);
    Fu_sparse.resize(N);
    ax_of.assign(N, VectorXd::Zero(nx));
    au_of.resize(N);
    axx_of.assign(N, MatrixXd::Zero(nx, nx));
    axu_of.resize(N);
    auu_of.resize(N);
    for (int k = 0; k < N; ++k) {
      const int nu = problem.stages[k]->nu();
      au_of[k] = VectorXd::Zero(nu);
      axu_of[k] = MatrixXd::Zero(nx, nu);
      auu_of[k] = MatrixXd::Zero(nu, nu);
    }
    stage_dirty.assign(N, 1);
    Vx_at.assign(N + 1, VectorXd::Zero(nx));
    Vxx_at.assign(N + 1, MatrixXd::Zero(nx, nx));
    values_valid = false;
    int max_nc = 0, max_nu = 0;
    for (int k = 0; k < N; ++k) {
      const StageModel& m = *problem.stages[k];
      dat.push_back(m.create_data());
      dat_try.push_back(m.create_data());
      dat_best.push_back(m.create_data());
      us[k] = VectorXd::Zero(m.nu());
      us_try[k] = VectorXd::Zero(m.nu());
      us_best[k] = VectorXd::Zero(m.nu());
      grad[k] = VectorXd::Zero(m.nu());
      lam[k] = VectorXd::Zero(m.nc());
      lam_lo[k] = VectorXd::Zero(m.nu());
      lam_hi[k] = VectorXd::Zero(m.nu());
      w[k] = VectorXd::Zero(m.nc());
      wd[k] = VectorXd::Zero(m.nc());
      wm.push_back(VectorXd::Zero(m.nc()));
      wdm.push_back(VectorXd::Zero(m.nc()));
      for (auto* v : {&bm_lo, &bm_hi, &bdm_lo, &bdm_hi, &dus}) v->push_back(VectorXd::Zero(m.nu()));
      K[k] = MatrixXd::Zero(m.nu(), nx);
      kff[k] = VectorXd::Zero(m.nu());
      Fx_sparse[k].reserve(nx, nx);
      Fu_sparse[k].reserve(nx, m.nu());
      max_nc = std::max(max_nc, m.nc());
      max_nu = std::max(max_nu, m.nu());
    }
    tdat = problem.terminal->create_data();
    tdat_try = problem.terminal->create_data();
    tdat_best = problem.terminal->create_data();
    lamN = VectorXd::Zero(problem.terminal->nc());
    wN = VectorXd::Zero(problem.terminal->nc());
    wdN = VectorXd::Zero(problem.terminal->nc());
    wmN = VectorXd::Zero(problem.terminal->nc());
    wdmN = VectorXd::Zero(problem.terminal->nc());
    Vx = VectorXd::Zero(nx);
    Qx = VectorXd::Zero(nx);
    Vxx = MatrixXd::Zero(nx, nx);
    Qxx = MatrixXd::Zero(nx, nx);
    VF = MatrixXd::Zero(nx, nx);
    CD = MatrixXd::Zero(std::max(max_nc, problem.terminal->nc()), nx + max_nu);
    c_pred = VectorXd::Zero(max_nc);
    z = VectorXd::Zero(nu_total);
    z_lb = VectorXd::Zero(nu_total);
    z_ub = VectorXd::Zero(nu_total);
    z_grad = VectorXd::Zero(nu_total);
    z_best = VectorXd::Zero(nu_total);
    for (int k = 0, o = 0; k < N; o += problem.stages[k]->nu(), ++k) {
      z_lb.segment(o, problem.stages[k]->nu()) = problem.stages[k]->u_lower;
      z_ub.segment(o, problem.stages[k]->nu()) = problem.stages[k]->u_upper;
    }
    res.us = us;
    res.xs = xs;
    res.multipliers.resize(N + 1);
    for (int k = 0; k < N; ++k) res.multipliers[k] = lam[k];
    res.multipliers[N] = lamN;
    res.bound_multipliers_lower = lam_lo;
    res.bound_multipliers_upper = lam_hi;
    res.history.clear();
    res.history.reserve(st.max_outer_iterations + 2);
    res.worst_constraint.reserve(128);
    res.message.reserve(128);
  }

  // ---- AL pieces ----------------------------------------------------------------------------
  double psi_sum(const VectorXd& c, const VectorXd& l, int n_eq) const {
    double s = 0;
    for (int i = 0; i < c.size(); ++i) {
      if (i < n_eq) {
        s += l[i] * c[i] + 0.5 * rho * c[i] * c[i];
      } else {
        const double t = std::max(0.0, l[i] + rho * c[i]);
        s += (t * t - l[i] * l[i]) / (2 * rho);
      }
    }
    return s;
  }
  double bound_psi(int k, const VectorXd& u) const {
    if (!bounds_in_al) return 0;
    const StageModel& m = *pb->stages[k];
    double s = 0;
    for (int j = 0; j < m.nu(); ++j) {
      if (std::isfinite(m.u_upper[j])) {
        const double t = std::max(0.0, lam_hi[k][j] + rho * (u[j] - m.u_upper[j]));
        s += (t * t - lam_hi[k][j] * lam_hi[k][j]) / (2 * rho);
      }
      if (std::isfinite(m.u_lower[j])) {
        const double t = std::max(0.0, lam_lo[k][j] + rho * (m.u_lower[j] - u[j]));
        s += (t * t - lam_lo[k][j] * lam_lo[k][j]) / (2 * rho);
      }
    }
    return s;
  }
  // Merit of a rolled-out trajectory (calc done on datas).
  double merit(const std::vector<VectorXd>& u, const std::vector<std::unique_ptr<StageData>>& d,
               const TerminalData& td) const {
    double m = td.cost + psi_sum(td.c, lamN, pb->terminal->n_eq());
    for (int k = 0; k < N; ++k) m += d[k]->cost + psi_sum(d[k]->c, lam[k], pb->stages[k]->n_eq()) + bound_psi(k, u[k]);
    return m;
  }
  double objective(const std::vector<std::unique_ptr<StageData>>& d, const TerminalData& td) const {
    double f = td.cost;
    for (int k = 0; k < N; ++k) f += d[k]->cost;
    return f;
  }
  void coefficients(const VectorXd& c, const VectorXd& l, int n_eq, VectorXd& wk, VectorXd& wdk) const {
    for (int i = 0; i < c.size(); ++i) {
      const double t = l[i] + rho * c[i];
      if (i < n_eq) {
        wk[i] = t;
        wdk[i] = rho;
      } else {
        wk[i] = std::max(0.0, t);
        wdk[i] = t > 0 ? rho : 0.0;
      }
    }
  }

  bool calc_diff_all() {
    values_valid = false;  // a new linearisation: the stored value functions are stale
    for (int k = 0; k < N; ++k) {
      pb->stages[k]->calc_diff(*dat[k], xs[k], us[k]);
      coefficients(dat[k]->c, lam[k], pb->stages[k]->n_eq(), w[k], wd[k]);
      Fx_sparse[k].assign(dat[k]->Fx);
      Fu_sparse[k].assign(dat[k]->Fu);
    }
    pb->terminal->calc_diff(*tdat, xs[N]);
    coefficients(tdat->c, lamN, pb->terminal->n_eq(), wN, wdN);
    return true;
  }

  // AL gradient wrt u by the adjoint sweep (needs calc_diff_all). Returns the inf-norm of the
  // (projected, for lbfgs) gradient.
  double adjoint_gradient() {
    costate[N].noalias() = tdat->lx + tdat->Cx.transpose() * wN;
    double gmax = 0;
    for (int k = N - 1; k >= 0; --k) {
      const StageData& d = *dat[k];
      grad[k] = d.lu;
      grad[k].noalias() += d.Cu.transpose() * w[k];
      grad[k].noalias() += d.Fu.transpose() * costate[k + 1];
      add_bound_gradient(k, us[k], grad[k]);
      costate[k] = d.lx;
      costate[k].noalias() += d.Cx.transpose() * w[k];
      costate[k].noalias() += d.Fx.transpose() * costate[k + 1];
      gmax = std::max(gmax, projected_norm(k));
    }
    return gmax;
  }
  void add_bound_gradient(int k, const VectorXd& u, VectorXd& g) const {
    if (!bounds_in_al) return;
    const StageModel& m = *pb->stages[k];
    for (int j = 0; j < m.nu(); ++j) {
      if (std::isfinite(m.u_upper[j])) g[j] += std::max(0.0, lam_hi[k][j] + rho * (u[j] - m.u_upper[j]));
      if (std::isfinite(m.u_lower[j])) g[j] -= std::max(0.0, lam_lo[k][j] + rho * (m.u_lower[j] - u[j]));
    }
  }
  double projected_norm(int k) const {
    const StageModel& m = *pb->stages[k];
    double n = 0;
    for (int j = 0; j < m.nu(); ++j) {
      double g = grad[k][j];
      if (!bounds_in_al) {  // projected gradient of the box: P(u - g) - u
        const double p = std::clamp(us[k][j] - g, m.u_lower[j], m.u_upper[j]);
        g = us[k][j] - p;
      }
      n = std::max(n, std::abs(g));
    }
    return n;
  }

  // ---- Newton (Riccati) inner solver -------------------------------------------------------
  // The Newton step minimises a model of the AL: the cost and dynamics to second order, the
  // constraints linearised, and the PHR terms exact in the linearised rows — a convex piecewise
  // quadratic. Each piece (set of active inequality rows) is a quadratic that one Riccati pass
  // minimises; the pieces are searched by a primal-dual active-set iteration (Hintermüller, Ito
  // & Kunisch 2002): minimise on the current piece, predict the rows active at the minimiser,
  // repeat until the prediction is stable. Without it, every row that the step switches on is
  // missing from the model, the line search cuts the step, and the iteration crawls.
  static void model_row(double lam_i, double c_i, double c_pred, double rho, double& wm_i, double& wdm_i) {
    if (lam_i + rho * c_pred > 0) {
      wm_i = lam_i + rho * c_i;  // the piece's gradient at the current point (may be < 0)
      wdm_i = rho;
    } else {
      wm_i = 0;
      wdm_i = 0;
    }
  }
  // The model at the current point's active set (the plain Gauss–Newton AL step).
  void model_from_current() {
    for (int k = 0; k < N; ++k) {
      stage_dirty[k] = 1;
      wm[k] = w[k];
      wdm[k] = wd[k];
      if (bounds_in_al) model_bounds(k, us[k]);
    }
    wmN = wN;
    wdmN = wdN;
  }
  void model_bounds(int k, const VectorXd& u_pred) {
    const StageModel& m = *pb->stages[k];
    for (int j = 0; j < m.nu(); ++j) {
      bm_hi[k][j] = bdm_hi[k][j] = bm_lo[k][j] = bdm_lo[k][j] = 0;
      if (std::isfinite(m.u_upper[j]))
        model_row(lam_hi[k][j], us[k][j] - m.u_upper[j], u_pred[j] - m.u_upper[j], rho, bm_hi[k][j], bdm_hi[k][j]);
      if (std::isfinite(m.u_lower[j]))
        model_row(lam_lo[k][j], m.u_lower[j] - us[k][j], m.u_lower[j] - u_pred[j], rho, bm_lo[k][j], bdm_lo[k][j]);
    }
  }
  // The step of the last backward pass along the linearised dynamics (dxs, dus).
  void linear_rollout() {
    dxs[0].setZero();
    for (int k = 0; k < N; ++k) {
      dus[k] = kff[k];
      dus[k].noalias() += K[k] * dxs[k];
      dxs[k + 1].setZero();
      Fx_sparse[k].add_product(dxs[k], dxs[k + 1]);
      Fu_sparse[k].add_product(dus[k], dxs[k + 1]);
    }
  }
  // Re-selects the model's active rows at the linearised step; returns how many changed.
  // last_changed_stage: the highest stage index whose rows changed (N: the terminal rows), -1 if
  // none; the next backward pass can start there (the value functions above it are unchanged).
  int predict_active_set() {
    int changed = 0;
    last_changed_stage = -1;
    int at = 0;
    auto update = [&](double lam_i, double c_i, double c_pred, double& wm_i, double& wdm_i) {
      const bool was = wdm_i > 0;
      model_row(lam_i, c_i, c_pred, rho, wm_i, wdm_i);
      if (was != (wdm_i > 0)) {
        ++changed;
        last_changed_stage = at;
        if (at < N) stage_dirty[at] = 1;
      }
    };
    for (int k = 0; k < N; ++k) {
      at = k;
      const StageData& d = *dat[k];
      const int n_eq = pb->stages[k]->n_eq(), nc = static_cast<int>(d.c.size());
      auto cp = c_pred.head(nc);  // the linearised rows at the step, as two matrix-vector products
      cp.noalias() = d.Cx * dxs[k];
      cp.noalias() += d.Cu * dus[k];
      cp += d.c;
      for (int i = n_eq; i < nc; ++i) update(lam[k][i], d.c[i], cp[i], wm[k][i], wdm[k][i]);
      if (bounds_in_al) {
        const StageModel& m = *pb->stages[k];
        for (int j = 0; j < m.nu(); ++j) {
          const double up = us[k][j] + dus[k][j];
          if (std::isfinite(m.u_upper[j]))
            update(lam_hi[k][j], us[k][j] - m.u_upper[j], up - m.u_upper[j], bm_hi[k][j], bdm_hi[k][j]);
          if (std::isfinite(m.u_lower[j]))
            update(lam_lo[k][j], m.u_lower[j] - us[k][j], m.u_lower[j] - up, bm_lo[k][j], bdm_lo[k][j]);
        }
      }
    }
    at = N;
    for (int i = pb->terminal->n_eq(); i < tdat->c.size(); ++i) {
      const double cp = tdat->c[i] + tdat->Cx.row(i).dot(dxs[N]);
      update(lamN[i], tdat->c[i], cp, wmN[i], wdmN[i]);
    }
    return changed;
  }
  // Directional derivative of the AL along the linearised step (needs adjoint_gradient).
  double directional_derivative() const {
    double dd = 0;
    for (int k = 0; k < N; ++k) dd += grad[k].dot(dus[k]);
    return dd;
  }

  // The AL's derivatives at stage k on the model's active rows: the cost's plus, over the rows
  // with a positive model curvature (equalities and active inequalities; wm is 0 elsewhere),
  // C^T wm and the Gauss–Newton curvature rho C^T C, and the bound rows.
  void al_derivatives(int k) {
    const StageModel& m = *pb->stages[k];
    const StageData& d = *dat[k];
    const int nu = m.nu(), nc = m.nc();
    VectorXd& ax = ax_of[k];
    VectorXd& au = au_of[k];
    MatrixXd& axx = axx_of[k];
    MatrixXd& axu = axu_of[k];
    MatrixXd& auu = auu_of[k];
    ax = d.lx;
    au = d.lu;
    axx = d.lxx;
    axu = d.lxu;
    auu = d.luu;
    // Gather the active rows, scaled by sqrt(rho), into CD = [Cx Cu].
    int na = 0;
    for (int i = 0; i < nc; ++i) {
      if (wdm[k][i] <= 0) continue;
      ax.noalias() += wm[k][i] * d.Cx.row(i).transpose();
      au.noalias() += wm[k][i] * d.Cu.row(i).transpose();
      const double sr = std::sqrt(wdm[k][i]);
      CD.block(na, 0, 1, nx) = sr * d.Cx.row(i);
      CD.block(na, nx, 1, nu) = sr * d.Cu.row(i);
      ++na;
    }
    if (na > 0) {
      const auto A = CD.topLeftCorner(na, nx);
      const auto B = CD.block(0, nx, na, nu);
      axx.noalias() += A.transpose() * A;
      axu.noalias() += A.transpose() * B;
      auu.noalias() += B.transpose() * B;
    }
    if (bounds_in_al) {
      au.head(nu) += bm_hi[k] - bm_lo[k];
      auu.diagonal().head(nu) += bdm_hi[k] + bdm_lo[k];
    }
  }

  // Whether the last Q_uu that was not positive definite was at least finite: if so, a
  // regularisation that runs away means no descent step was found (a stall), not a NaN.
  bool quu_finite = true;

  // Backward pass with Gauss–Newton AL Hessians; false if Q_uu was not positive definite.
  // top < N: a pass after an active-set change at stages <= top only, with the same mu as the
  // last complete pass: the value functions above top are reused.
  bool backward(double mu, bool second_order, int top) {
    if (top >= N || top < 0 || !values_valid || mu != mu_of_values) {
      top = N;
      values_valid = false;
    }
    if (top == N) {
      Vx.noalias() = tdat->lx + tdat->Cx.transpose() * wmN;
      Vxx = tdat->lxx;
      for (int i = 0; i < wmN.size(); ++i)
        if (wdmN[i] > 0) Vxx.noalias() += wdmN[i] * tdat->Cx.row(i).transpose() * tdat->Cx.row(i);
      Vx_at[N] = Vx;
      Vxx_at[N] = Vxx;
    } else {
      Vx = Vx_at[top];
      Vxx = Vxx_at[top];
    }
    values_valid = false;  // until this pass completes
    for (int k = std::min(top, N) - 1; k >= 0; --k) {
      const StageModel& m = *pb->stages[k];
      const int nu = m.nu();
      // AL derivatives of the stage: they change only with the stage's active rows, so the
      // active-set passes after the first recompute them only where rows changed.
      if (stage_dirty[k]) {
        al_derivatives(k);
        stage_dirty[k] = 0;
      }
      const VectorXd& ax = ax_of[k];
      const VectorXd& au = au_of[k];
      const MatrixXd& axx = axx_of[k];
      const MatrixXd& axu = axu_of[k];
      const MatrixXd& auu = auu_of[k];
      // Q function (the products with F_x and F_u by their non-zeros)
      const ColumnSparse& Fx = Fx_sparse[k];
      const ColumnSparse& Fu = Fu_sparse[k];
      Qx = ax;
      Fx.add_transpose_product(Vx, Qx);
      Qu = au;
      Fu.add_transpose_product(Vx, Qu);
      Fx.left_product(Vxx, VF);
      Qxx = axx;
      Fx.add_transpose_product(VF, Qxx);
      Qux = axu.transpose();
      Fu.add_transpose_product(VF, Qux);
      Fu.left_product(Vxx, VFu);
      Quu = auu;
      Fu.add_transpose_product(VFu, Quu);
      if (second_order) {  // DDP: the co-state-weighted curvature of the transition
        Hzz.setZero();
        m.add_transition_hessian(*dat[k], xs[k], us[k], Vx, Hzz);
        Qxx += Hzz.topLeftCorner(nx, nx);
        Qux += Hzz.bottomLeftCorner(nu, nx);
        Quu += Hzz.bottomRightCorner(nu, nu);
      }
      Quu.diagonal().array() += mu;
      llt.compute(Quu);
      if (llt.info() != Eigen::Success) {
        quu_finite = Quu.allFinite();
        return false;
      }
      kff[k] = -Qu;
      llt.solveInPlace(kff[k]);
      K[k] = -Qux;
      llt.solveInPlace(K[k]);
      // Value function. With K = -Quu^-1 Qux and k = -Quu^-1 Qu for the regularised Quu, the
      // full expressions Qxx + K^T Quu K + K^T Qux + Qux^T K and Qx + K^T Quu k + K^T Qu + Qux^T k
      // reduce exactly to these.
      Vx = Qx;
      Vx.noalias() += Qux.transpose() * kff[k];
      Vxx = Qxx;
      Vxx.noalias() += Qux.transpose() * K[k];
      for (int i = 0; i < nx; ++i)  // symmetrise in place (an expression with .eval() would allocate)
        for (int j = i + 1; j < nx; ++j) Vxx(i, j) = Vxx(j, i) = 0.5 * (Vxx(i, j) + Vxx(j, i));
      Vx_at[k] = Vx;
      Vxx_at[k] = Vxx;
    }
    values_valid = true;
    mu_of_values = mu;
    return true;
  }

  // A backward pass whose Q_uu are positive definite, raising the Levenberg–Marquardt term mu
  // until they are. (Falling back to the Gauss–Newton step when the transition's curvature makes
  // Q_uu indefinite was tried: more iterations on the thesis cases, worse optima.) False when mu
  // runs away.
  bool regularised_backward(double& mu, int top) {
    while (!backward(mu, st.second_order_dynamics, top)) {
      top = N;
      mu = std::max(mu * 10, 1e-8);
      if (mu > 1e12) return false;
    }
    return true;
  }

  bool forward(double alpha) {
    xs_try[0] = pb->x0;
    for (int k = 0; k < N; ++k) {
      us_try[k] = us[k];
      us_try[k].noalias() += alpha * kff[k];
      VF.col(0) = xs_try[k] - xs[k];
      us_try[k].noalias() += K[k] * VF.col(0);
      pb->stages[k]->calc(*dat_try[k], xs_try[k], us_try[k]);
      if (!dat_try[k]->x_next.allFinite() || !std::isfinite(dat_try[k]->cost) || !dat_try[k]->c.allFinite())
        return false;
      xs_try[k + 1] = dat_try[k]->x_next;
    }
    pb->terminal->calc(*tdat_try, xs_try[N]);
    return std::isfinite(tdat_try->cost) && tdat_try->c.allFinite();
  }

  // Exchanges the trial trajectory with the step extension's best one (O(1): buffers swap).
  void swap_trial_and_best() {
    us_try.swap(us_best);
    xs_try.swap(xs_best);
    dat_try.swap(dat_best);
    std::swap(tdat_try, tdat_best);
  }

  void accept_trial() {
    ++steps_taken;
    us.swap(us_try);
    xs.swap(xs_try);
    dat.swap(dat_try);
    std::swap(tdat, tdat_try);
  }

  enum class InnerExit { converged, iterations, time, stalled, numerical, capped };

  // A Levenberg–Marquardt term that ran away on finite Q_uu: the current point stands (its
  // values and derivatives are finite) and the outer loop decides; on non-finite ones: a NaN.
  InnerExit regularisation_exit() const { return quu_finite ? InnerExit::stalled : InnerExit::numerical; }

  InnerExit inner_newton(double omega, double& gnorm) {
    double mu = std::max(newton_mu, st.newton_regularization);
    double current = merit(us, dat, *tdat);
    const int start_total = inner_total;
    for (;;) {
      calc_diff_all();
      gnorm = adjoint_gradient();
      if (!std::isfinite(gnorm)) return InnerExit::numerical;
      if (gnorm <= omega) return InnerExit::converged;
      if (inner_total >= st.max_iterations) return InnerExit::iterations;
      if (out_of_time()) return InnerExit::time;
      if (st.max_inner_per_outer > 0 && inner_total - start_total >= st.max_inner_per_outer) return InnerExit::capped;
      ++inner_total;
      bool accepted = false;
      int finite_trials = 0;
      for (int attempt = 0; attempt < 12 && !accepted; ++attempt) {
        double slope = 0;  // the AL's directional derivative along the step
        model_from_current();
        int top = N;  // the first pass of a step is complete, the later ones restart where rows changed
        for (int pass = 0;; ++pass) {
          if (!regularised_backward(mu, top)) return regularisation_exit();
          ++passes_total;
          linear_rollout();
          slope = directional_derivative();
          if (pass + 1 >= st.newton_active_set_passes || predict_active_set() == 0) break;
          top = last_changed_stage + 1;
        }
        if (slope > -1e-14 * (1 + std::abs(current))) {
          // The active-set search can end on a piece whose step is not a descent direction:
          // fall back to the plain step, and stop if that has no descent left either.
          model_from_current();
          if (!regularised_backward(mu, N)) return regularisation_exit();
          linear_rollout();
          slope = directional_derivative();
          if (slope > -1e-14 * (1 + std::abs(current))) return InnerExit::stalled;
        }
        for (double alpha = 1; alpha > 1e-3; alpha *= 0.5) {
          if (!forward(alpha)) continue;
          ++finite_trials;
          const double trial = merit(us_try, dat_try, *tdat_try);
          if (trial - current <= 1e-4 * alpha * slope) {
            double best_trial = trial;
            if (alpha == 1 && st.newton_step_extension > 1) {
              // Near a saddle of the AL the regularised step is short: extend it while the merit
              // keeps falling.
              // The best trial so far is kept in the `best` buffers, so the winner need not be
              // rolled out again.
              swap_trial_and_best();
              for (double a = 2; a <= st.newton_step_extension; a *= 2) {
                if (!forward(a)) break;
                const double t = merit(us_try, dat_try, *tdat_try);
                if (!(t < best_trial)) break;
                best_trial = t;
                swap_trial_and_best();
              }
              swap_trial_and_best();  // the trial buffers hold the best step again
            }
            accept_trial();
            current = best_trial;
            accepted = true;
            if (alpha == 1) mu = std::max(mu / 10, st.newton_regularization);
            break;
          }
        }
        if (!accepted) mu = std::max(mu * 10, 1e-6);
        if (mu > 1e12) break;
      }
      // Trial points far out may leave the model's domain (a Delta that cannot assemble): that
      // alone is a stall, which the outer loop handles. A current point that no longer evaluates
      // to finite values is a numerical failure.
      if (!accepted) return finite_trials == 0 && !forward(0) ? InnerExit::numerical : InnerExit::stalled;
    }
  }

  // ---- L-BFGS-B inner solver ---------------------------------------------------------------
  void unflatten(const VectorXd& v, std::vector<VectorXd>& u) const {
    for (int k = 0, o = 0; k < N; o += static_cast<int>(u[k].size()), ++k) u[k] = v.segment(o, u[k].size());
  }
  void flatten(const std::vector<VectorXd>& u, VectorXd& v) const {
    for (int k = 0, o = 0; k < N; o += static_cast<int>(u[k].size()), ++k) v.segment(o, u[k].size()) = u[k];
  }

  InnerExit inner_lbfgs(double omega, double& gnorm) {
    LBFGSpp::LBFGSBParam<double> param;
    param.m = st.lbfgs_memory;
    param.epsilon = omega;
    param.epsilon_rel = 0;
    param.max_iterations = std::max(1, st.max_iterations - inner_total);
    param.max_linesearch = 40;
    LBFGSpp::LBFGSBSolver<double> solver(param);
    flatten(us, z);
    z = z.cwiseMax(z_lb).cwiseMin(z_ub);
    bool timed_out = false;
    auto fun = [&](const VectorXd& x, VectorXd& g) -> double {
      if (out_of_time()) timed_out = true;
      unflatten(x, us);
      if (!rollout(*pb, us, xs, dat, *tdat)) {
        g.setZero();
        return 1e30;
      }
      calc_diff_all();
      adjoint_gradient();
      flatten(grad, g);
      const double v = merit(us, dat, *tdat);
      if (v < best_value) {  // LBFGS++ may leave x at a failed trial point when it throws
        best_value = v;
        z_best = x;
      }
      return v;
    };
    double fx = 0;
    int iters = 0;
    best_value = kInf;
    InnerExit exit = InnerExit::converged;
    try {
      iters = solver.minimize(fun, z, fx, z_lb, z_ub);
    } catch (const std::exception&) {
      exit = InnerExit::stalled;  // line search could not progress: take the best point so far
    }
    inner_total += iters;
    steps_taken += iters;
    // Re-evaluate at the best point seen (the solver's last call may have been a trial).
    if (best_value < kInf) z = z_best;
    unflatten(z, us);
    if (!rollout(*pb, us, xs, dat, *tdat)) return InnerExit::numerical;
    calc_diff_all();
    gnorm = adjoint_gradient();
    if (!std::isfinite(gnorm)) return InnerExit::numerical;
    if (gnorm <= omega) return InnerExit::converged;
    if (timed_out || out_of_time()) return InnerExit::time;
    if (inner_total >= st.max_iterations) return InnerExit::iterations;
    return exit == InnerExit::converged ? InnerExit::stalled : exit;
  }

  // ---- outer loop ---------------------------------------------------------------------------
  double feasibility(std::string* worst) const { return max_violation(*pb, us, dat, *tdat, worst); }

  double complementarity() const {
    double cm = 0;
    for (int k = 0; k < N; ++k)
      for (int i = pb->stages[k]->n_eq(); i < pb->stages[k]->nc(); ++i)
        cm = std::max(cm, std::abs(lam[k][i] * dat[k]->c[i]));
    for (int i = pb->terminal->n_eq(); i < pb->terminal->nc(); ++i) cm = std::max(cm, std::abs(lamN[i] * tdat->c[i]));
    return cm;
  }

  void update_multipliers() {
    for (int k = 0; k < N; ++k) {
      lam[k] = w[k];
      if (bounds_in_al) {
        const StageModel& m = *pb->stages[k];
        for (int j = 0; j < m.nu(); ++j) {
          if (std::isfinite(m.u_upper[j])) lam_hi[k][j] = std::max(0.0, lam_hi[k][j] + rho * (us[k][j] - m.u_upper[j]));
          if (std::isfinite(m.u_lower[j])) lam_lo[k][j] = std::max(0.0, lam_lo[k][j] + rho * (m.u_lower[j] - us[k][j]));
        }
      }
    }
    lamN = wN;
  }

  bool duals_fit(const SolverResults& d) const {
    const auto n = static_cast<size_t>(N);
    if (d.multipliers.size() != n + 1 || d.bound_multipliers_lower.size() != n ||
        d.bound_multipliers_upper.size() != n || !(d.penalty > 0))
      return false;
    for (int k = 0; k < N; ++k)
      if (d.multipliers[k].size() != lam[k].size() || d.bound_multipliers_lower[k].size() != lam_lo[k].size() ||
          d.bound_multipliers_upper[k].size() != lam_hi[k].size())
        return false;
    return d.multipliers[N].size() == lamN.size();
  }

  const SolverResults& solve(const std::vector<VectorXd>& us_init, const SolverResults* duals = nullptr) {
    t_start = Clock::now();
    const bool warm_duals = duals && duals_fit(*duals);
    for (int k = 0; k < N; ++k) {
      us[k] = us_init[k];
      if (warm_duals) {  // same sizes: plain copies, no allocation
        lam[k] = duals->multipliers[k];
        lam_lo[k] = duals->bound_multipliers_lower[k];
        lam_hi[k] = duals->bound_multipliers_upper[k];
      } else {
        lam[k].setZero();
        lam_lo[k].setZero();
        lam_hi[k].setZero();
      }
    }
    if (warm_duals)
      lamN = duals->multipliers[N];
    else
      lamN.setZero();
    res.history.clear();
    res.worst_constraint.clear();
    res.message.clear();
    inner_total = 0;
    steps_taken = 0;
    passes_total = 0;
    newton_mu = st.newton_regularization;
    // A warm start keeps the penalty it ended with (the multipliers are estimates for that rho).
    rho = warm_duals ? std::min(duals->penalty, st.penalty_max) : st.penalty_initial;
    double omega = 1 / rho, eta = 1 / std::pow(rho, st.eta_initial_exponent);
    Status status = Status::max_iterations;
    double gnorm = kInf, feas = kInf, feas_at_increase = kInf;
    int outer = 0, stagnant = 0, steps_at_increase = 0;
    bool stalled_infeasible = false;
    if (!rollout(*pb, us, xs, dat, *tdat)) {
      status = Status::numerical_error;
      res.message = "the initial guess gives non-finite values";
    } else {
      for (outer = 1; outer <= st.max_outer_iterations; ++outer) {
        const double omega_k = std::max(omega, st.tol_stationarity);
        const InnerExit ex =
            st.inner == InnerSolver::newton ? inner_newton(omega_k, gnorm) : inner_lbfgs(omega_k, gnorm);
        feas = feasibility(nullptr);
        const double compl_now = complementarity();
        res.history.push_back({outer, inner_total, objective(dat, *tdat), feas, gnorm, compl_now, rho});
        log("outer %3.0f  inner %5.0f  f % .9e  feas %.2e  stat %.2e  compl %.2e  rho %.1e", outer, inner_total,
            objective(dat, *tdat), feas, gnorm, compl_now, rho);
        if (ex == InnerExit::numerical) {
          status = Status::numerical_error;
          res.message = "non-finite values in the inner solver";
          break;
        }
        if (ex == InnerExit::time) {
          status = Status::time_limit;
          break;
        }
        if (ex == InnerExit::iterations) {
          status = Status::max_iterations;
          break;
        }
        if (feas <= std::max(eta, st.tol_feasibility)) {
          update_multipliers();
          if (feas <= st.tol_feasibility && gnorm <= st.tol_stationarity) {
            status = Status::converged;
            break;
          }
          eta = std::max(eta / std::pow(rho, st.eta_exponent_success), 0.1 * st.tol_feasibility);
          omega = std::max(omega / std::pow(rho, st.omega_exponent_success), st.tol_stationarity);
          // An inner solve that stalls at a feasible point whose gradient cannot shrink further is
          // as good as the arithmetic allows: accept it when the AL is stationary to 1e-3 of tol.
          if (ex == InnerExit::stalled && feas <= st.tol_feasibility && gnorm <= 100 * st.tol_stationarity) {
            status = Status::converged;
            res.message = "stationarity limited by round-off";
            break;
          }
        } else {
          // The violation at successive penalty increases: if raising the penalty no longer
          // halves it, the iterate sits at a local minimiser of the violation.
          stagnant = feas > 0.5 * feas_at_increase ? stagnant + 1 : 0;
          feas_at_increase = feas;
          if (stagnant == 0) steps_at_increase = steps_taken;
          if (st.stagnant_penalty_increases > 0 && stagnant >= st.stagnant_penalty_increases) {
            status = Status::infeasible;
            stalled_infeasible = true;
            break;
          }
          rho *= st.penalty_factor;
          if (rho > st.penalty_max) {
            status = Status::infeasible;
            break;
          }
          eta = 1 / std::pow(rho, st.eta_initial_exponent);
          omega = 1 / rho;
        }
        if (outer == st.max_outer_iterations) status = Status::max_iterations;
      }
    }
    // Results.
    res.status = status;
    for (int k = 0; k < N; ++k) {
      res.us[k] = us[k];
      res.xs[k] = xs[k];
      res.multipliers[k] = lam[k];
      res.bound_multipliers_lower[k] = lam_lo[k];
      res.bound_multipliers_upper[k] = lam_hi[k];
    }
    res.xs[N] = xs[N];
    res.multipliers[N] = lamN;
    res.penalty = rho;
    res.objective = objective(dat, *tdat);
    res.feasibility = feas;
    res.stationarity = gnorm;
    res.complementarity = complementarity();
    res.outer_iterations = std::min(outer, st.max_outer_iterations);
    res.inner_iterations = inner_total;
    log("Riccati passes %.0f over %.0f inner iterations", double(passes_total), double(inner_total));
    res.solve_time_ms = 1e3 * std::chrono::duration<double>(Clock::now() - t_start).count();
    if (status != Status::converged && status != Status::numerical_error) {
      std::string worst;
      res.feasibility = feasibility(&worst);
      res.worst_constraint = worst;
      if (stalled_infeasible)
        res.message =
            "constraint violation " + std::to_string(res.feasibility) + " did not halve over " +
            std::to_string(st.stagnant_penalty_increases) + " penalty increases in a row " +
            (steps_taken == steps_at_increase ? "(the inner solver took no step in them: it cannot move from this point"
                                              : "(a local minimiser of the violation") +
            "; the task may still be feasible from another start): " + worst;
      else if (status == Status::infeasible)
        res.message = "constraint violation " + std::to_string(res.feasibility) + " at the penalty cap: " + worst;
    }
    return res;
  }
};

AlSolver::AlSolver() : impl_(std::make_unique<Impl>()) {}
AlSolver::~AlSolver() = default;
AlSolver::AlSolver(AlSolver&&) noexcept = default;
AlSolver& AlSolver::operator=(AlSolver&&) noexcept = default;

void AlSolver::setup(const Problem& problem, const AlSettings& settings) {
  impl_->setup(problem, settings);
  Impl& I = *impl_;
  I.Qu = VectorXd::Zero(0);
  // Stage-size-dependent Riccati buffers (all stages share nu in practice; size for the largest).
  int max_nu = 0;
  for (const auto& s : problem.stages) max_nu = std::max(max_nu, s->nu());
  I.Qu = VectorXd::Zero(max_nu);
  I.Quu = MatrixXd::Zero(max_nu, max_nu);
  I.Qux = MatrixXd::Zero(max_nu, I.nx);
  I.VFu = MatrixXd::Zero(I.nx, max_nu);
  I.llt = Eigen::LLT<MatrixXd>(max_nu);
  I.Hzz = MatrixXd::Zero(I.nx + max_nu, I.nx + max_nu);
}

const SolverResults& AlSolver::solve(const std::vector<VectorXd>& us_init, const SolverResults* duals) {
  if (static_cast<int>(us_init.size()) != impl_->N)
    throw std::invalid_argument("AlSolver::solve: us_init has the wrong length");
  return impl_->solve(us_init, duals);
}

bool AlSolver::duals_fit(const SolverResults& duals) const { return impl_->duals_fit(duals); }

const SolverResults& AlSolver::results() const { return impl_->res; }

const SolverResults& AlSolver::resolve_in_place() { return impl_->solve(impl_->res.us); }

void AlSolver::set_multipliers(const std::vector<VectorXd>& multipliers, double penalty) {
  Impl& I = *impl_;
  for (int k = 0; k < I.N; ++k) I.lam[k] = multipliers[k];
  I.lamN = multipliers[I.N];
  I.rho = penalty;
}

double AlSolver::al_value_and_gradient(const std::vector<VectorXd>& us, std::vector<VectorXd>* gradient) {
  Impl& I = *impl_;
  for (int k = 0; k < I.N; ++k) I.us[k] = us[k];
  if (!rollout(*I.pb, I.us, I.xs, I.dat, *I.tdat)) return std::numeric_limits<double>::quiet_NaN();
  const double v = I.merit(I.us, I.dat, *I.tdat);
  if (gradient) {
    I.calc_diff_all();
    I.adjoint_gradient();
    *gradient = I.grad;
  }
  return v;
}

SolverResults solve_augmented_lagrangian(const Problem& problem, const std::vector<VectorXd>& us_init,
                                         const AlSettings& settings, const SolverResults* duals) {
  AlSolver solver;
  solver.setup(problem, settings);
  return solver.solve(us_init, duals);
}

}  // namespace mpm::optim
