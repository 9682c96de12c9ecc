// Single- and multiple-shooting views of an optim::Problem for the peer solvers.
#include "mpm/optim/shooting.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace mpm::optim {

namespace {

bool finite_diff_data(const StageData& d) {
  return d.Fx.allFinite() && d.Fu.allFinite() && d.lx.allFinite() && d.lu.allFinite() && d.Cx.allFinite() &&
         d.Cu.allFinite();
}

}  // namespace

// ------------------------------------------------------------------------------------------
// Single shooting

SingleShooting::SingleShooting(const Problem& problem) : problem_(problem) {
  problem_.check();
  N_ = problem_.horizon();
  nx_ = problem_.nx();
  var_offset_.resize(N_ + 1);
  row_offset_.resize(N_ + 1);
  int v = 0, r = 0;
  for (int k = 0; k < N_; ++k) {
    const StageModel& s = *problem_.stages[k];
    var_offset_[k] = v;
    row_offset_[k] = r;
    v += s.nu();
    for (int i = 0; i < s.nc(); ++i) {
      is_eq_.push_back(i < s.n_eq());
      (i < s.n_eq() ? eq_rows_ : in_rows_).push_back(r + i);
    }
    r += s.nc();
  }
  var_offset_[N_] = v;
  row_offset_[N_] = r;
  const TerminalModel& t = *problem_.terminal;
  for (int i = 0; i < t.nc(); ++i) {
    is_eq_.push_back(i < t.n_eq());
    (i < t.n_eq() ? eq_rows_ : in_rows_).push_back(r + i);
  }
  r += t.nc();
  n_ = v;
  m_ = r;
  nnz_ = 0;
  for (int k = 0; k < N_; ++k) nnz_ += problem_.stages[k]->nc() * var_offset_[k + 1];
  nnz_ += t.nc() * n_;

  z_ = VectorXd::Zero(n_);
  us_.resize(N_);
  datas_.resize(N_);
  for (int k = 0; k < N_; ++k) {
    us_[k] = VectorXd::Zero(problem_.stages[k]->nu());
    datas_[k] = problem_.stages[k]->create_data();
  }
  xs_.assign(N_ + 1, VectorXd::Zero(nx_));
  terminal_data_ = t.create_data();
  c_ = VectorXd::Zero(m_);
  lambda_ = VectorXd::Zero(nx_);
  lambda_next_ = VectorXd::Zero(nx_);
  S_ = MatrixXd::Zero(nx_, n_);
  S_next_ = MatrixXd::Zero(nx_, n_);
  J_ = MatrixXd::Zero(m_, n_);
}

std::string SingleShooting::row_name(int row) const {
  for (int k = 0; k < N_; ++k)
    if (row < row_offset_[k + 1]) return problem_.stages[k]->constraint_name(row - row_offset_[k]);
  return problem_.terminal->constraint_name(row - row_offset_[N_]);
}

void SingleShooting::bounds(double* lower, double* upper) const {
  for (int k = 0; k < N_; ++k) {
    const StageModel& s = *problem_.stages[k];
    for (int j = 0; j < s.nu(); ++j) {
      lower[var_offset_[k] + j] = s.u_lower[j];
      upper[var_offset_[k] + j] = s.u_upper[j];
    }
  }
}

void SingleShooting::pack(const std::vector<VectorXd>& us, double* z) const {
  for (int k = 0; k < N_; ++k)
    for (int j = 0; j < problem_.stages[k]->nu(); ++j) z[var_offset_[k] + j] = us[k][j];
}

void SingleShooting::unpack(const double* z, std::vector<VectorXd>& us) const {
  for (int k = 0; k < N_; ++k)
    for (int j = 0; j < problem_.stages[k]->nu(); ++j) us[k][j] = z[var_offset_[k] + j];
}

bool SingleShooting::same_point(const double* z) const {
  return have_point_ && std::memcmp(z, z_.data(), sizeof(double) * n_) == 0;
}

bool SingleShooting::evaluate(const double* z) {
  if (same_point(z)) return point_ok_;
  std::memcpy(z_.data(), z, sizeof(double) * n_);
  have_point_ = true;
  have_diff_ = have_jac_ = false;
  unpack(z, us_);
  ++n_value_evals_;
  point_ok_ = rollout(problem_, us_, xs_, datas_, *terminal_data_);
  objective_ = terminal_data_->cost;
  for (int k = 0; k < N_; ++k) {
    objective_ += datas_[k]->cost;
    c_.segment(row_offset_[k], problem_.stages[k]->nc()) = datas_[k]->c;
  }
  c_.tail(problem_.terminal->nc()) = terminal_data_->c;
  point_ok_ = point_ok_ && std::isfinite(objective_);
  return point_ok_;
}

namespace {
// calc_diff of every stage and the terminal at the current point; false if anything is not finite.
// Shared by both views.
bool differentiate_all(const Problem& problem, const std::vector<VectorXd>& xs, const std::vector<VectorXd>& us,
                       std::vector<std::unique_ptr<StageData>>& datas, TerminalData& terminal_data) {
  bool ok = true;
  for (int k = 0; k < problem.horizon(); ++k) {
    problem.stages[k]->calc_diff(*datas[k], xs[k], us[k]);
    ok = ok && finite_diff_data(*datas[k]);
  }
  problem.terminal->calc_diff(terminal_data, xs[problem.horizon()]);
  return ok && terminal_data.lx.allFinite() && terminal_data.Cx.allFinite();
}
}  // namespace

bool SingleShooting::differentiate() {
  if (!point_ok_) return false;
  if (have_diff_) return true;
  ++n_diff_evals_;
  have_diff_ = differentiate_all(problem_, xs_, us_, datas_, *terminal_data_);
  return have_diff_;
}

bool SingleShooting::gradient(const double* z, double* g) {
  if (!evaluate(z) || !differentiate()) return false;
  lambda_ = terminal_data_->lx;
  for (int k = N_ - 1; k >= 0; --k) {
    const StageData& d = *datas_[k];
    const int nu = problem_.stages[k]->nu();
    Eigen::Map<VectorXd> gk(g + var_offset_[k], nu);
    gk.noalias() = d.lu;
    gk.noalias() += d.Fu.transpose() * lambda_;
    lambda_next_.noalias() = d.lx;
    lambda_next_.noalias() += d.Fx.transpose() * lambda_;
    lambda_.swap(lambda_next_);
  }
  return true;
}

bool SingleShooting::jacobian(const double* z) {
  if (!evaluate(z) || !differentiate()) return false;
  if (have_jac_) return true;
  // S = dx_k/dz; only the first var_offset(k) columns are non-zero at stage k.
  for (int k = 0; k < N_; ++k) {
    const StageData& d = *datas_[k];
    const int nu = problem_.stages[k]->nu(), nc = problem_.stages[k]->nc();
    const int off = var_offset_[k], r = row_offset_[k];
    if (nc > 0) {
      if (off > 0) J_.block(r, 0, nc, off).noalias() = d.Cx * S_.leftCols(off);
      J_.block(r, off, nc, nu) = d.Cu;
    }
    if (off > 0) S_next_.leftCols(off).noalias() = d.Fx * S_.leftCols(off);
    S_next_.middleCols(off, nu) = d.Fu;
    S_.swap(S_next_);
  }
  const int nc = problem_.terminal->nc();
  if (nc > 0) J_.bottomRows(nc).noalias() = terminal_data_->Cx * S_;
  have_jac_ = true;
  return true;
}

void SingleShooting::jacobian_structure(int* rows, int* cols) const {
  int e = 0;
  for (int k = 0; k <= N_; ++k) {
    const int nc = k < N_ ? problem_.stages[k]->nc() : problem_.terminal->nc();
    const int width = k < N_ ? var_offset_[k + 1] : n_;
    for (int i = 0; i < nc; ++i)
      for (int j = 0; j < width; ++j) {
        rows[e] = row_offset_[k] + i;
        cols[e] = j;
        ++e;
      }
  }
}

void SingleShooting::jacobian_values(double* values) const {
  int e = 0;
  for (int k = 0; k <= N_; ++k) {
    const int nc = k < N_ ? problem_.stages[k]->nc() : problem_.terminal->nc();
    const int width = k < N_ ? var_offset_[k + 1] : n_;
    for (int i = 0; i < nc; ++i)
      for (int j = 0; j < width; ++j) values[e++] = J_(row_offset_[k] + i, j);
  }
}

// ------------------------------------------------------------------------------------------
// Multiple shooting

MultipleShooting::MultipleShooting(const Problem& problem) : problem_(problem) {
  problem_.check();
  N_ = problem_.horizon();
  nx_ = problem_.nx();
  u_offset_.resize(N_);
  x_offset_.assign(N_ + 1, -1);
  row_offset_.resize(N_ + 1);
  int v = 0, r = 0;
  nnz_ = 0;
  for (int k = 0; k < N_; ++k) {
    const StageModel& s = *problem_.stages[k];
    u_offset_[k] = v;
    v += s.nu();
    x_offset_[k + 1] = v;
    v += nx_;
    row_offset_[k] = r;
    for (int i = 0; i < nx_; ++i) is_eq_.push_back(1);
    for (int i = 0; i < s.nc(); ++i) is_eq_.push_back(i < s.n_eq());
    r += nx_ + s.nc();
    const int nx_prev = k > 0 ? nx_ : 0;
    nnz_ += nx_ * (nx_prev + s.nu() + 1) + s.nc() * (nx_prev + s.nu());
  }
  row_offset_[N_] = r;
  const TerminalModel& t = *problem_.terminal;
  for (int i = 0; i < t.nc(); ++i) is_eq_.push_back(i < t.n_eq());
  r += t.nc();
  nnz_ += t.nc() * nx_;
  n_ = v;
  m_ = r;

  z_ = VectorXd::Zero(n_);
  us_.resize(N_);
  datas_.resize(N_);
  for (int k = 0; k < N_; ++k) {
    us_[k] = VectorXd::Zero(problem_.stages[k]->nu());
    datas_[k] = problem_.stages[k]->create_data();
  }
  xs_.assign(N_ + 1, VectorXd::Zero(nx_));
  xs_[0] = problem_.x0;
  terminal_data_ = t.create_data();
  c_ = VectorXd::Zero(m_);
}

std::string MultipleShooting::row_name(int row) const {
  for (int k = 0; k < N_; ++k) {
    if (row < row_offset_[k] + nx_)
      return "defect x[" + std::to_string(row - row_offset_[k]) + "] of stage " + std::to_string(k);
    if (row < row_offset_[k + 1]) return problem_.stages[k]->constraint_name(row - row_offset_[k] - nx_);
  }
  return problem_.terminal->constraint_name(row - row_offset_[N_]);
}

void MultipleShooting::bounds(double* lower, double* upper) const {
  for (int k = 0; k < N_; ++k) {
    const StageModel& s = *problem_.stages[k];
    for (int j = 0; j < s.nu(); ++j) {
      lower[u_offset_[k] + j] = s.u_lower[j];
      upper[u_offset_[k] + j] = s.u_upper[j];
    }
    for (int i = 0; i < nx_; ++i) {
      lower[x_offset_[k + 1] + i] = -std::numeric_limits<double>::infinity();
      upper[x_offset_[k + 1] + i] = std::numeric_limits<double>::infinity();
    }
  }
}

void MultipleShooting::pack(const std::vector<VectorXd>& us, const std::vector<VectorXd>& xs, double* z) const {
  for (int k = 0; k < N_; ++k) {
    for (int j = 0; j < problem_.stages[k]->nu(); ++j) z[u_offset_[k] + j] = us[k][j];
    for (int i = 0; i < nx_; ++i) z[x_offset_[k + 1] + i] = xs[k + 1][i];
  }
}

void MultipleShooting::unpack(const double* z, std::vector<VectorXd>& us, std::vector<VectorXd>& xs) const {
  xs[0] = problem_.x0;
  for (int k = 0; k < N_; ++k) {
    for (int j = 0; j < problem_.stages[k]->nu(); ++j) us[k][j] = z[u_offset_[k] + j];
    for (int i = 0; i < nx_; ++i) xs[k + 1][i] = z[x_offset_[k + 1] + i];
  }
}

bool MultipleShooting::same_point(const double* z) const {
  return have_point_ && std::memcmp(z, z_.data(), sizeof(double) * n_) == 0;
}

bool MultipleShooting::evaluate(const double* z) {
  if (same_point(z)) return point_ok_;
  std::memcpy(z_.data(), z, sizeof(double) * n_);
  have_point_ = true;
  have_diff_ = false;
  unpack(z, us_, xs_);
  ++n_value_evals_;
  bool ok = true;
  objective_ = 0;
  for (int k = 0; k < N_; ++k) {
    const StageModel& s = *problem_.stages[k];
    StageData& d = *datas_[k];
    s.calc(d, xs_[k], us_[k]);
    ok = ok && d.x_next.allFinite() && std::isfinite(d.cost) && d.c.allFinite();
    objective_ += d.cost;
    c_.segment(row_offset_[k], nx_) = xs_[k + 1] - d.x_next;
    c_.segment(row_offset_[k] + nx_, s.nc()) = d.c;
  }
  problem_.terminal->calc(*terminal_data_, xs_[N_]);
  objective_ += terminal_data_->cost;
  c_.tail(problem_.terminal->nc()) = terminal_data_->c;
  point_ok_ = ok && std::isfinite(objective_) && terminal_data_->c.allFinite();
  return point_ok_;
}

bool MultipleShooting::differentiate() {
  if (!point_ok_) return false;
  if (have_diff_) return true;
  ++n_diff_evals_;
  have_diff_ = differentiate_all(problem_, xs_, us_, datas_, *terminal_data_);
  return have_diff_;
}

bool MultipleShooting::gradient(const double* z, double* g) {
  if (!evaluate(z) || !differentiate()) return false;
  for (int k = 0; k < N_; ++k) {
    const StageData& d = *datas_[k];
    const int nu = problem_.stages[k]->nu();
    Eigen::Map<VectorXd>(g + u_offset_[k], nu) = d.lu;
    Eigen::Map<VectorXd> gx(g + x_offset_[k + 1], nx_);
    if (k + 1 < N_)
      gx = datas_[k + 1]->lx;
    else
      gx = terminal_data_->lx;
  }
  return true;
}

void MultipleShooting::jacobian_structure(int* rows, int* cols) const {
  int e = 0;
  auto put = [&](int r, int c) {
    rows[e] = r;
    cols[e] = c;
    ++e;
  };
  for (int k = 0; k < N_; ++k) {
    const StageModel& s = *problem_.stages[k];
    const int r0 = row_offset_[k];
    for (int i = 0; i < nx_ + s.nc(); ++i) {
      if (k > 0)
        for (int j = 0; j < nx_; ++j) put(r0 + i, x_offset_[k] + j);
      for (int j = 0; j < s.nu(); ++j) put(r0 + i, u_offset_[k] + j);
      if (i < nx_) put(r0 + i, x_offset_[k + 1] + i);
    }
  }
  for (int i = 0; i < problem_.terminal->nc(); ++i)
    for (int j = 0; j < nx_; ++j) put(row_offset_[N_] + i, x_offset_[N_] + j);
}

bool MultipleShooting::jacobian_values(const double* z, double* values) {
  if (!evaluate(z) || !differentiate()) return false;
  int e = 0;
  for (int k = 0; k < N_; ++k) {
    const StageModel& s = *problem_.stages[k];
    const StageData& d = *datas_[k];
    for (int i = 0; i < nx_; ++i) {  // defect x_{k+1} - f(x_k, u_k)
      if (k > 0)
        for (int j = 0; j < nx_; ++j) values[e++] = -d.Fx(i, j);
      for (int j = 0; j < s.nu(); ++j) values[e++] = -d.Fu(i, j);
      values[e++] = 1.0;
    }
    for (int i = 0; i < s.nc(); ++i) {
      if (k > 0)
        for (int j = 0; j < nx_; ++j) values[e++] = d.Cx(i, j);
      for (int j = 0; j < s.nu(); ++j) values[e++] = d.Cu(i, j);
    }
  }
  for (int i = 0; i < problem_.terminal->nc(); ++i)
    for (int j = 0; j < nx_; ++j) values[e++] = terminal_data_->Cx(i, j);
  return true;
}

// ------------------------------------------------------------------------------------------
// Results

bool finish_peer_results(const Problem& problem, const std::vector<VectorXd>& us,
                         const std::vector<VectorXd>* multipliers, SolverResults& results) {
  SingleShooting ss(problem);
  const int n = ss.n(), m = ss.m(), N = problem.horizon();
  VectorXd z(n), lo(n), hi(n), g(n);
  ss.pack(us, z.data());
  ss.bounds(lo.data(), hi.data());
  const bool ok = ss.evaluate(z.data());
  results.us = ss.us();
  results.xs = ss.xs();
  results.objective = ss.objective();
  results.worst_constraint.clear();
  results.stationarity = results.complementarity = 0;
  if (!ok) {
    results.feasibility = std::numeric_limits<double>::infinity();
    results.stationarity = std::numeric_limits<double>::infinity();
    results.worst_constraint = "non-finite rollout";
    return false;
  }
  results.feasibility =
      max_violation(problem, results.us, ss.stage_data(), ss.terminal_data(), &results.worst_constraint);
  if (!ss.gradient(z.data(), g.data()) || !ss.jacobian(z.data())) {
    results.stationarity = std::numeric_limits<double>::infinity();
    return true;
  }
  const MatrixXd& J = ss.jacobian_matrix();
  const VectorXd& c = ss.constraints();
  auto at_bound = [&](int j) {
    const double tol = 1e-7;
    return z[j] <= lo[j] + tol * std::max(1.0, std::abs(lo[j])) || z[j] >= hi[j] - tol * std::max(1.0, std::abs(hi[j]));
  };

  VectorXd lambda = VectorXd::Zero(m);
  const bool given = multipliers && static_cast<int>(multipliers->size()) == N + 1;
  if (given) {
    for (int k = 0; k <= N; ++k) {
      const int nc = k < N ? problem.stages[k]->nc() : problem.terminal->nc();
      if ((*multipliers)[k].size() == nc) lambda.segment(ss.row_offset(k), nc) = (*multipliers)[k];
    }
  } else if (m > 0) {
    // Least-squares multipliers over the equalities and the nearly active inequalities, on the
    // variables not at a bound: min || g_F + J_AF^T lambda_A ||, inequality parts clipped >= 0.
    std::vector<int> active, free_vars;
    for (int i = 0; i < m; ++i)
      if (ss.is_equality(i) || c[i] >= -1e-6) active.push_back(i);
    for (int j = 0; j < n; ++j)
      if (!at_bound(j)) free_vars.push_back(j);
    if (!active.empty() && !free_vars.empty()) {
      MatrixXd A(free_vars.size(), active.size());
      VectorXd b(free_vars.size());
      for (size_t a = 0; a < free_vars.size(); ++a) {
        b[a] = -g[free_vars[a]];
        for (size_t i = 0; i < active.size(); ++i) A(a, i) = J(active[i], free_vars[a]);
      }
      const VectorXd la = A.completeOrthogonalDecomposition().solve(b);
      for (size_t i = 0; i < active.size(); ++i)
        lambda[active[i]] = ss.is_equality(active[i]) ? la[i] : std::max(0.0, la[i]);
    }
  }
  if (!given) {
    results.multipliers.assign(N + 1, VectorXd());
    for (int k = 0; k <= N; ++k) {
      const int nc = k < N ? problem.stages[k]->nc() : problem.terminal->nc();
      results.multipliers[k] = lambda.segment(ss.row_offset(k), nc);
    }
  }
  const VectorXd grad_l = g + J.transpose() * lambda;
  double stat = 0;
  for (int j = 0; j < n; ++j) {
    const double p = std::clamp(z[j] - grad_l[j], lo[j], hi[j]) - z[j];
    stat = std::max(stat, std::abs(p));
  }
  double comp = 0;
  for (int i : ss.inequality_rows()) comp = std::max(comp, std::abs(lambda[i] * c[i]));
  results.stationarity = stat;
  results.complementarity = comp;
  return true;
}

}  // namespace mpm::optim
