#include "mpm/optim/problem.hpp"

#include <cmath>
#include <stdexcept>

#include "mpm/optim/solver.hpp"

namespace mpm::optim {

StageData::StageData(int nx, int nu, int nc)
    : x_next(VectorXd::Zero(nx)),
      c(VectorXd::Zero(nc)),
      Fx(MatrixXd::Zero(nx, nx)),
      Fu(MatrixXd::Zero(nx, nu)),
      lx(VectorXd::Zero(nx)),
      lu(VectorXd::Zero(nu)),
      lxx(MatrixXd::Zero(nx, nx)),
      lxu(MatrixXd::Zero(nx, nu)),
      luu(MatrixXd::Zero(nu, nu)),
      Cx(MatrixXd::Zero(nc, nx)),
      Cu(MatrixXd::Zero(nc, nu)) {}

StageModel::StageModel(int nx, int nu, int n_eq, int n_in)
    : u_lower(VectorXd::Constant(nu, -INFINITY)),
      u_upper(VectorXd::Constant(nu, INFINITY)),
      nx_(nx),
      nu_(nu),
      n_eq_(n_eq),
      n_in_(n_in) {}

std::unique_ptr<StageData> StageModel::create_data() const { return std::make_unique<StageData>(nx_, nu_, nc()); }

void StageModel::add_transition_hessian(StageData&, const VecRef&, const VecRef&, const VecRef&, MatrixXd&) const {}

std::string StageModel::constraint_name(int row) const {
  return (row < n_eq_ ? "equality " : "inequality ") + std::to_string(row);
}

TerminalData::TerminalData(int nx, int nc)
    : c(VectorXd::Zero(nc)), lx(VectorXd::Zero(nx)), lxx(MatrixXd::Zero(nx, nx)), Cx(MatrixXd::Zero(nc, nx)) {}

TerminalModel::TerminalModel(int nx, int n_eq, int n_in) : nx_(nx), n_eq_(n_eq), n_in_(n_in) {}

std::unique_ptr<TerminalData> TerminalModel::create_data() const { return std::make_unique<TerminalData>(nx_, nc()); }

std::string TerminalModel::constraint_name(int row) const {
  return (row < n_eq_ ? "terminal equality " : "terminal inequality ") + std::to_string(row);
}

int Problem::n_controls() const {
  int n = 0;
  for (const auto& s : stages) n += s->nu();
  return n;
}

void Problem::check() const {
  if (stages.empty()) throw std::invalid_argument("optim::Problem: no stages");
  if (!terminal) throw std::invalid_argument("optim::Problem: no terminal model");
  for (size_t k = 0; k < stages.size(); ++k)
    if (stages[k]->nx() != nx())
      throw std::invalid_argument("optim::Problem: stage " + std::to_string(k) + " has nx " +
                                  std::to_string(stages[k]->nx()) + ", x0 has " + std::to_string(nx()));
  if (terminal->nx() != nx()) throw std::invalid_argument("optim::Problem: terminal nx mismatch");
}

bool rollout(const Problem& problem, const std::vector<VectorXd>& us, std::vector<VectorXd>& xs,
             std::vector<std::unique_ptr<StageData>>& datas, TerminalData& terminal_data) {
  const int N = problem.horizon();
  xs[0] = problem.x0;
  for (int k = 0; k < N; ++k) {
    StageData& d = *datas[k];
    problem.stages[k]->calc(d, xs[k], us[k]);
    if (!d.x_next.allFinite() || !std::isfinite(d.cost) || !d.c.allFinite()) return false;
    xs[k + 1] = d.x_next;
  }
  problem.terminal->calc(terminal_data, xs[N]);
  return std::isfinite(terminal_data.cost) && terminal_data.c.allFinite();
}

const char* to_string(Status s) {
  switch (s) {
    case Status::converged: return "converged";
    case Status::max_iterations: return "max_iterations";
    case Status::infeasible: return "infeasible";
    case Status::time_limit: return "time_limit";
    case Status::numerical_error: return "numerical_error";
  }
  return "?";
}

double max_violation(const Problem& problem, const std::vector<VectorXd>& us,
                     const std::vector<std::unique_ptr<StageData>>& datas, const TerminalData& terminal_data,
                     std::string* worst) {
  double v = 0;
  auto consider = [&](double val, auto name) {
    if (val > v) {
      v = val;
      if (worst) *worst = name();
    }
  };
  for (int k = 0; k < problem.horizon(); ++k) {
    const StageModel& m = *problem.stages[k];
    const StageData& d = *datas[k];
    for (int i = 0; i < m.nc(); ++i) {
      const double val = i < m.n_eq() ? std::abs(d.c[i]) : std::max(0.0, d.c[i]);
      consider(val, [&] { return m.constraint_name(i); });
    }
    for (int j = 0; j < m.nu(); ++j) {
      consider(m.u_lower[j] - us[k][j],
               [&] { return "lower bound of u[" + std::to_string(j) + "] at stage " + std::to_string(k); });
      consider(us[k][j] - m.u_upper[j],
               [&] { return "upper bound of u[" + std::to_string(j) + "] at stage " + std::to_string(k); });
    }
  }
  const TerminalModel& t = *problem.terminal;
  for (int i = 0; i < t.nc(); ++i) {
    const double val = i < t.n_eq() ? std::abs(terminal_data.c[i]) : std::max(0.0, terminal_data.c[i]);
    consider(val, [&] { return t.constraint_name(i); });
  }
  return v;
}

}  // namespace mpm::optim
