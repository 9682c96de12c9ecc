// IPOPT on an optim::Problem: the single-shooting ("dense") and multiple-shooting ("sparse")
// forms of shooting.hpp as Ipopt::TNLPs. docs/peers.md lists what IPOPT is given.
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpJournalist.hpp>
#include <coin/IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <exception>
#include <iostream>
#include <mutex>
#include <string>

#include "mpm/optim/peers.hpp"
#include "mpm/optim/shooting.hpp"

namespace mpm::optim {

bool have_ipopt() { return true; }

namespace {

using Clock = std::chrono::steady_clock;
using Ipopt::Index;
using Ipopt::Number;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double finite_bound(double b) {
  if (b == -INFINITY || b <= -kNlpInfinity) return -kNlpInfinity;
  if (b == INFINITY || b >= kNlpInfinity) return kNlpInfinity;
  return b;
}

/// What both forms share: the start point, the wall clock, the history and the final point.
class PeerTnlp : public Ipopt::TNLP {
 public:
  PeerTnlp(const SolverSettings& settings, Clock::time_point t0, int n, int m)
      : settings_(settings), t0_(t0), z0_(VectorXd::Zero(n)), lo_(VectorXd::Zero(n)), hi_(VectorXd::Zero(n)), m_(m) {}

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj_value, Number inf_pr, Number inf_du,
                             Number mu, Number, Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = std::max(iterations_, static_cast<int>(iter));
    IterationLog log;
    log.outer = iter;
    log.inner = iter;
    log.objective = obj_value;
    log.feasibility = inf_pr;   // IPOPT's primal infeasibility (its scaled problem, bounds excluded)
    log.stationarity = inf_du;  // IPOPT's dual infeasibility
    log.penalty = mu;           // the barrier parameter
    history_.push_back(log);
    if (seconds_since(t0_) > settings_.time_limit_s) {
      stopped_on_time_ = true;
      return false;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*, Index m,
                         const Number*, const Number* lambda, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    final_status_ = status;
    z_final_ = Eigen::Map<const VectorXd>(x, n);
    lambda_final_ = lambda ? VectorXd(Eigen::Map<const VectorXd>(lambda, m)) : VectorXd::Zero(m);
    have_final_ = true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool init_lambda,
                          Number*) override {
    if (!init_x || init_lambda) return false;  // only a primal warm start is available
    for (Index j = 0; j < n; ++j) x[j] = z0_[j];
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number, Index, const Number*, bool, Index, Index*, Index*, Number*) override {
    return false;  // limited-memory quasi-Newton Hessian
  }

  VectorXd& start() { return z0_; }
  int iterations() const { return iterations_; }
  bool stopped_on_time() const { return stopped_on_time_; }
  bool have_final() const { return have_final_; }
  const VectorXd& z_final() const { return z_final_; }
  const VectorXd& lambda_final() const { return lambda_final_; }
  std::vector<IterationLog>& history() { return history_; }

 protected:
  const SolverSettings& settings_;
  Clock::time_point t0_;
  VectorXd z0_, lo_, hi_;
  int m_;
  int iterations_ = 0;
  bool stopped_on_time_ = false, have_final_ = false;
  Ipopt::SolverReturn final_status_ = Ipopt::UNASSIGNED;
  VectorXd z_final_, lambda_final_;
  std::vector<IterationLog> history_;
};

// The Jacobian values of each view (the single-shooting view computes them in a separate pass).
bool fill_jacobian(SingleShooting& view, const Number* x, Number* values) {
  if (!view.jacobian(x)) return false;
  view.jacobian_values(values);
  return true;
}
bool fill_jacobian(MultipleShooting& view, const Number* x, Number* values) { return view.jacobian_values(x, values); }

/// IPOPT's view of one form: SingleShooting (the dense form) or MultipleShooting (the sparse one).
template <class View>
class ViewTnlp final : public PeerTnlp {
 public:
  ViewTnlp(View& view, const SolverSettings& settings, Clock::time_point t0)
      : PeerTnlp(settings, t0, view.n(), view.m()), view_(view) {
    view_.bounds(lo_.data(), hi_.data());
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = view_.n();
    m = view_.m();
    nnz_jac_g = view_.jacobian_nnz();
    nnz_h_lag = 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index j = 0; j < n; ++j) {
      x_l[j] = finite_bound(lo_[j]);
      x_u[j] = finite_bound(hi_[j]);
    }
    for (Index i = 0; i < m; ++i) {
      g_l[i] = view_.is_equality(i) ? 0.0 : -kNlpInfinity;
      g_u[i] = 0.0;
    }
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& f) override {
    if (!view_.evaluate(x)) return false;
    f = view_.objective();
    return true;
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override { return view_.gradient(x, g); }
  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    if (!view_.evaluate(x)) return false;
    Eigen::Map<VectorXd>(g, m) = view_.constraints();
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    if (!values) {
      view_.jacobian_structure(iRow, jCol);
      return true;
    }
    return fill_jacobian(view_, x, values);
  }

 private:
  View& view_;
};

const char* ipopt_status_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "unknown IPOPT status";
}

void say(const SolverSettings& settings, const std::string& line) {
  if (!settings.verbose) return;
  if (settings.log)
    settings.log(line);
  else
    std::cerr << line << '\n';
}

/// IPOPT's own output at print level 5, line by line, to settings.log (or stderr) — never to
/// stdout, which belongs to the caller (mpm --json prints exactly one JSON object there).
class LogJournal final : public Ipopt::Journal {
 public:
  explicit LogJournal(const SolverSettings& settings) : Journal("mpm-log", Ipopt::J_ITERSUMMARY), settings_(settings) {}
  ~LogJournal() override { flush_lines(true); }

 protected:
  void PrintImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* str) override {
    buffer_ += str;
    flush_lines(false);
  }
  void PrintfImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* format, va_list ap) override {
    va_list copy;
    va_copy(copy, ap);
    const int n = std::vsnprintf(nullptr, 0, format, copy);
    va_end(copy);
    if (n > 0) {
      std::string text(static_cast<size_t>(n) + 1, '\0');
      std::vsnprintf(text.data(), text.size(), format, ap);
      text.resize(static_cast<size_t>(n));
      buffer_ += text;
    }
    flush_lines(false);
  }
  void FlushBufferImpl() override { flush_lines(false); }

 private:
  void flush_lines(bool all) {
    size_t p;
    while ((p = buffer_.find('\n')) != std::string::npos) {
      say(settings_, buffer_.substr(0, p));
      buffer_.erase(0, p + 1);
    }
    if (all && !buffer_.empty()) say(settings_, buffer_);
    if (all) buffer_.clear();
  }
  const SolverSettings& settings_;
  std::string buffer_;
};

}  // namespace

// Debian's IPOPT factorises with the sequential MUMPS, which keeps global state: two solves at
// once abort the whole process (MPI_ABORT in DMUMPS_LOAD_MEM_UPDATE, found by
// tests/test_determinism.cpp). IPOPT solves are therefore one at a time in a process; the time
// limit counts from when a solve gets its turn.
namespace {
std::mutex& ipopt_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

SolverResults solve_ipopt(const Problem& problem, const std::vector<VectorXd>& us_init, const SolverSettings& settings,
                          IpoptForm form) {
  const std::lock_guard<std::mutex> one_at_a_time(ipopt_mutex());
  const auto t0 = Clock::now();
  problem.check();
  const int N = problem.horizon();
  if (static_cast<int>(us_init.size()) != N)
    throw std::invalid_argument("solve_ipopt: us_init has " + std::to_string(us_init.size()) +
                                " entries, the problem has " + std::to_string(N) + " stages");

  // The warm start: the controls as given (clipped into their bounds) and, for the sparse form,
  // their rollout as the state variables.
  std::vector<VectorXd> us0 = us_init;
  for (int k = 0; k < N; ++k) us0[k] = us0[k].cwiseMax(problem.stages[k]->u_lower).cwiseMin(problem.stages[k]->u_upper);

  std::unique_ptr<SingleShooting> dense;
  std::unique_ptr<MultipleShooting> sparse;
  Ipopt::SmartPtr<PeerTnlp> nlp;
  if (form == IpoptForm::dense) {
    dense = std::make_unique<SingleShooting>(problem);
    auto* p = new ViewTnlp<SingleShooting>(*dense, settings, t0);
    dense->pack(us0, p->start().data());
    nlp = p;
  } else {
    sparse = std::make_unique<MultipleShooting>(problem);
    auto* p = new ViewTnlp<MultipleShooting>(*sparse, settings, t0);
    std::vector<VectorXd> xs(N + 1, VectorXd::Zero(problem.nx()));
    std::vector<std::unique_ptr<StageData>> datas(N);
    for (int k = 0; k < N; ++k) datas[k] = problem.stages[k]->create_data();
    auto td = problem.terminal->create_data();
    if (!rollout(problem, us0, xs, datas, *td))
      for (int k = 1; k <= N; ++k)
        if (!xs[k].allFinite()) xs[k] = xs[k - 1].allFinite() ? xs[k - 1] : problem.x0;
    sparse->pack(us0, xs, p->start().data());
    nlp = p;
  }

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto opts = app->Options();
  // The console journal (stdout) stays silent; with verbose IPOPT's print level 5 output goes
  // through LogJournal to settings.log or stderr.
  opts->SetIntegerValue("print_level", 0);
  if (settings.verbose) app->Jnlst()->AddJournal(new LogJournal(settings));
  opts->SetStringValue("sb", "yes");  // no banner
  opts->SetStringValue("hessian_approximation", "limited-memory");
  opts->SetNumericValue("tol", settings.tol_stationarity);
  opts->SetNumericValue("constr_viol_tol", settings.tol_feasibility);
  opts->SetStringValue("mu_strategy", "adaptive");
  opts->SetIntegerValue("max_iter", settings.max_iterations);
  // IPOPT 3.11 has a CPU-time limit only; the wall clock is checked in intermediate_callback.
  opts->SetNumericValue("max_cpu_time",
                        std::isfinite(settings.time_limit_s) ? std::max(settings.time_limit_s, 1e-6) : 1e20);
  opts->SetStringValue("linear_solver", "mumps");
  opts->SetStringValue("nlp_scaling_method", "gradient-based");
  // IPOPT relaxes every bound (variables and inequality rows) by bound_relax_factor (1e-8,
  // relative) and projects the result back on the variable bounds, which moves the rollout by
  // that much: keep the relaxation a tenth of the feasibility tolerance (the default for
  // tol_feasibility >= 1e-7).
  opts->SetNumericValue("bound_relax_factor", std::min(1e-8, 0.1 * settings.tol_feasibility));
  opts->SetNumericValue("nlp_lower_bound_inf", -kNlpInfinity);
  opts->SetNumericValue("nlp_upper_bound_inf", kNlpInfinity);

  SolverResults r;
  Ipopt::ApplicationReturnStatus st = app->Initialize("");  // "": no ipopt.opt file is read
  if (st == Ipopt::Solve_Succeeded) {
    try {
      st = app->OptimizeTNLP(nlp);
    } catch (const std::exception& e) {
      st = Ipopt::NonIpopt_Exception_Thrown;
      r.message = e.what();
    }
  }

  std::vector<VectorXd> us = us0;
  std::vector<VectorXd> multipliers;
  if (nlp->have_final()) {
    const VectorXd& z = nlp->z_final();
    const VectorXd& lam = nlp->lambda_final();
    multipliers.assign(N + 1, VectorXd());
    if (dense) {
      dense->unpack(z.data(), us);
      for (int k = 0; k <= N; ++k) {
        const int nc = k < N ? problem.stages[k]->nc() : problem.terminal->nc();
        multipliers[k] = lam.segment(dense->row_offset(k), nc);
      }
    } else {
      std::vector<VectorXd> xs(N + 1, VectorXd::Zero(problem.nx()));
      sparse->unpack(z.data(), us, xs);
      for (int k = 0; k < N; ++k)  // the rows after the defect rows of each stage
        multipliers[k] = lam.segment(sparse->row_offset(k) + problem.nx(), problem.stages[k]->nc());
      multipliers[N] = lam.segment(sparse->row_offset(N), problem.terminal->nc());
    }
  }
  const bool finite = finish_peer_results(problem, us, multipliers.empty() ? nullptr : &multipliers, r);
  if (!multipliers.empty()) r.multipliers = multipliers;

  r.outer_iterations = 0;  // no outer loop visible
  r.inner_iterations = nlp->iterations();
  r.function_evaluations = static_cast<int>(dense ? dense->value_evaluations() : sparse->value_evaluations());
  r.history = std::move(nlp->history());
  const std::string name = ipopt_status_name(st);
  const std::string prefix = std::string("IPOPT (") + (dense ? "dense" : "sparse") + "): " + name;
  switch (st) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level:
      if (finite && r.feasibility <= settings.tol_feasibility) {
        r.status = Status::converged;
        r.message = prefix;
      } else {
        r.status = Status::numerical_error;
        char buf[160];
        std::snprintf(buf, sizeof buf, "; the rolled-out controls violate the constraints by %.3g", r.feasibility);
        r.message = prefix + buf;
      }
      break;
    case Ipopt::Infeasible_Problem_Detected:
      r.status = Status::infeasible;
      r.message = prefix;
      break;
    case Ipopt::Maximum_Iterations_Exceeded:
      r.status = Status::max_iterations;
      r.message = prefix;
      break;
    case Ipopt::Maximum_CpuTime_Exceeded:
      r.status = Status::time_limit;
      r.message = prefix;
      break;
    case Ipopt::User_Requested_Stop:
      r.status = nlp->stopped_on_time() ? Status::time_limit : Status::numerical_error;
      r.message = prefix + (nlp->stopped_on_time() ? " (wall-clock time limit)" : "");
      break;
    default:
      r.status = Status::numerical_error;
      r.message = prefix + (r.message.empty() ? "" : ": " + r.message);
      break;
  }
  r.solve_time_ms = 1e3 * seconds_since(t0);
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s: %d iterations, %d evaluations, objective %.10g, violation %.3g, %.1f ms",
                r.message.c_str(), r.inner_iterations, r.function_evaluations, r.objective, r.feasibility,
                r.solve_time_ms);
  say(settings, buf);
  return r;
}

}  // namespace mpm::optim
