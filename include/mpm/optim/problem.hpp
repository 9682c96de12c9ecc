#pragma once
/// \file
/// A discrete-time optimal control problem with stage structure (Crocoddyl/aligator style).
/// The solvers in optim/ see only this: states x_k, controls u_k, explicit transitions
/// x_{k+1} = f_k(x_k, u_k), stage costs l_k(x_k, u_k), stage constraints c_k(x_k, u_k), box
/// bounds on u_k and a terminal cost/constraint on x_N. Nothing here knows about robots.
///
/// Constraint rows: the first n_eq rows of c are equalities (c = 0), the remaining n_in rows are
/// inequalities (c <= 0). A model's calc() fills values, calc_diff() (called after calc() at the
/// same point) fills first derivatives and a positive semi-definite approximation of the cost
/// Hessian (Gauss–Newton), which the Newton-type solver uses and the others ignore.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

namespace mpm::optim {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using VecRef = Eigen::Ref<const VectorXd>;

/// Every buffer one stage writes. Sized once by StageModel::create_data().
struct StageData {
  StageData(int nx, int nu, int nc);
  virtual ~StageData() = default;
  VectorXd x_next;         ///< f(x, u)
  double cost = 0;         ///< l(x, u)
  VectorXd c;              ///< constraint values (equalities first)
  MatrixXd Fx, Fu;         ///< df/dx (nx x nx), df/du (nx x nu)
  VectorXd lx, lu;         ///< dl/dx, dl/du
  MatrixXd lxx, lxu, luu;  ///< PSD approximation of the cost Hessian blocks (lxu is nx x nu)
  MatrixXd Cx, Cu;         ///< dc/dx (nc x nx), dc/du (nc x nu)
};

class StageModel {
 public:
  StageModel(int nx, int nu, int n_eq, int n_in);
  virtual ~StageModel() = default;

  int nx() const { return nx_; }
  int nu() const { return nu_; }
  int n_eq() const { return n_eq_; }
  int n_in() const { return n_in_; }
  int nc() const { return n_eq_ + n_in_; }

  /// Box bounds on u (entries may be +-infinity). Sized nu by the constructor.
  VectorXd u_lower, u_upper;

  /// Fills d.x_next, d.cost and d.c.
  virtual void calc(StageData& d, const VecRef& x, const VecRef& u) const = 0;
  /// Requires calc() at the same (x, u). Fills Fx, Fu, lx, lu, lxx, lxu, luu, Cx, Cu.
  virtual void calc_diff(StageData& d, const VecRef& x, const VecRef& u) const = 0;
  virtual std::unique_ptr<StageData> create_data() const;
  /// Optional second-order term of the transition for DDP-type solvers: adds
  /// sum_i lambda_i d^2 f_i / dz^2 (z = (x, u), nz x nz) to Hzz. Requires calc_diff at (x, u).
  /// The default adds nothing (the Gauss–Newton / iLQR approximation).
  virtual void add_transition_hessian(StageData& d, const VecRef& x, const VecRef& u, const VecRef& lambda,
                                      MatrixXd& Hzz) const;
  /// Human-readable name of constraint row `row` (e.g. "torque th2 <= tau_max at knot 7").
  virtual std::string constraint_name(int row) const;

 private:
  int nx_, nu_, n_eq_, n_in_;
};

struct TerminalData {
  TerminalData(int nx, int nc);
  virtual ~TerminalData() = default;
  double cost = 0;
  VectorXd c;
  VectorXd lx;
  MatrixXd lxx;
  MatrixXd Cx;
};

class TerminalModel {
 public:
  TerminalModel(int nx, int n_eq, int n_in);
  virtual ~TerminalModel() = default;
  int nx() const { return nx_; }
  int n_eq() const { return n_eq_; }
  int n_in() const { return n_in_; }
  int nc() const { return n_eq_ + n_in_; }
  virtual void calc(TerminalData& d, const VecRef& x) const = 0;
  virtual void calc_diff(TerminalData& d, const VecRef& x) const = 0;
  virtual std::unique_ptr<TerminalData> create_data() const;
  virtual std::string constraint_name(int row) const;

 private:
  int nx_, n_eq_, n_in_;
};

/// x_0 is fixed; N = stages.size() transitions; all stages share nx.
struct Problem {
  VectorXd x0;
  std::vector<std::shared_ptr<const StageModel>> stages;
  std::shared_ptr<const TerminalModel> terminal;

  int horizon() const { return static_cast<int>(stages.size()); }
  int nx() const { return static_cast<int>(x0.size()); }
  /// Total number of control variables sum_k nu_k.
  int n_controls() const;
  /// Throws std::invalid_argument if the sizes do not chain.
  void check() const;
};

/// x_{k+1} = f(x_k, u_k) from x0 with cost and constraints evaluated (calc only).
/// Returns false if a non-finite value appeared. xs has N+1 entries, datas N, terminal 1.
bool rollout(const Problem& problem, const std::vector<VectorXd>& us, std::vector<VectorXd>& xs,
             std::vector<std::unique_ptr<StageData>>& datas, TerminalData& terminal_data);

}  // namespace mpm::optim
