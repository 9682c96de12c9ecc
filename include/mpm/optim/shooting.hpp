#pragma once
/// \file
/// Single- and multiple-shooting views of an optim::Problem as a flat NLP
///     min_z F(z)  s.t.  c_E(z) = 0,  c_I(z) <= 0,  z_l <= z <= z_u,
/// for the general-purpose peer solvers (IPOPT, NLopt; docs/peers.md). Robot-free: they see
/// only the stage models. Each view owns a workspace sized once by its constructor; evaluating
/// values, gradients and Jacobians allocates nothing after that. Every evaluation function takes
/// the point z and re-evaluates the models only when z differs from the last point it saw (the
/// solvers ask for f, g, their derivatives at the same z one after the other).
///
/// Single shooting: z = (u_0, ..., u_{N-1}); the states are the rollout from x_0. Rows: stage 0
/// rows, ..., stage N-1 rows, terminal rows (each block equalities first, as in the Problem).
/// The gradient of F comes from the backward adjoint sweep
///     lambda_N = grad phi(x_N),  g_k = l_u + F_u^T lambda_{k+1},  lambda_k = l_x + F_x^T lambda_{k+1},
/// the constraint Jacobian from forward sensitivities S_k = dx_k/dz,
///     S_0 = 0,  S_{k+1} = F_x S_k + F_u E_k,  dc_k/dz = C_x S_k + C_u E_k,
/// (E_k picks u_k out of z) so rows of stage k depend on u_0..u_k only: the Jacobian is block
/// lower-triangular, and jacobian_structure() lists exactly that pattern.
///
/// Multiple shooting: z = (u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N) (x_0 is fixed, not a variable).
/// Rows per stage k: the defect x_{k+1} - f(x_k, u_k) (nx equality rows), then c_k(x_k, u_k);
/// then the terminal rows c_N(x_N). Objective sum_k l_k(x_k, u_k) + phi(x_N). Sparse Jacobian in
/// triplet form with a fixed structure (dense blocks -F_x, -F_u, I (diagonal), C_x, C_u).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mpm/optim/solver.hpp"

namespace mpm::optim {

/// Stand-in for an infinite bound in NLP solvers that take finite numbers (IPOPT treats
/// |bound| >= 1e19 as none).
inline constexpr double kNlpInfinity = 1e20;

class SingleShooting {
 public:
  /// Checks the problem and sizes the workspace. The problem must outlive the view.
  explicit SingleShooting(const Problem& problem);

  const Problem& problem() const { return problem_; }
  int n() const { return n_; }                            ///< number of variables (sum nu_k)
  int m() const { return m_; }                            ///< number of constraint rows
  int var_offset(int k) const { return var_offset_[k]; }  ///< first variable of u_k; k = N gives n
  int row_offset(int k) const { return row_offset_[k]; }  ///< first row of stage k; k = N: terminal
  bool is_equality(int row) const { return is_eq_[row] != 0; }
  const std::vector<int>& equality_rows() const { return eq_rows_; }
  const std::vector<int>& inequality_rows() const { return in_rows_; }
  /// Name of a row ("stage k: <model's name>" or "terminal: <name>").
  std::string row_name(int row) const;

  /// Box bounds on z from u_lower/u_upper (infinities kept as they are).
  void bounds(double* lower, double* upper) const;
  void pack(const std::vector<VectorXd>& us, double* z) const;
  void unpack(const double* z, std::vector<VectorXd>& us) const;

  /// Rolls out at z (if z is new). False if a non-finite value appeared.
  bool evaluate(const double* z);
  /// F(z) (cost sum of the rollout), after evaluate(z).
  double objective() const { return objective_; }
  /// Stacked constraint values (m), after evaluate(z).
  const VectorXd& constraints() const { return c_; }
  /// Gradient of F at z into g (n entries), by the adjoint sweep.
  bool gradient(const double* z, double* g);
  /// Dense m x n Jacobian of the constraints at z (entries outside the structure stay zero).
  bool jacobian(const double* z);
  const MatrixXd& jacobian_matrix() const { return J_; }

  /// Lower-triangular block pattern: rows of stage k, columns 0..var_offset(k+1)-1; terminal rows,
  /// all columns. Row-major order of the triplets.
  int jacobian_nnz() const { return nnz_; }
  void jacobian_structure(int* rows, int* cols) const;
  /// The values of jacobian_matrix() in the order of jacobian_structure().
  void jacobian_values(double* values) const;

  /// The rollout of the last evaluated point.
  const std::vector<VectorXd>& us() const { return us_; }
  const std::vector<VectorXd>& xs() const { return xs_; }
  const std::vector<std::unique_ptr<StageData>>& stage_data() const { return datas_; }
  const TerminalData& terminal_data() const { return *terminal_data_; }

  /// Rollouts (model calc sweeps) and derivative sweeps (calc_diff over all stages) so far.
  std::int64_t value_evaluations() const { return n_value_evals_; }
  std::int64_t derivative_evaluations() const { return n_diff_evals_; }

 private:
  bool same_point(const double* z) const;
  bool differentiate();

  const Problem& problem_;
  int N_ = 0, nx_ = 0, n_ = 0, m_ = 0, nnz_ = 0;
  std::vector<int> var_offset_, row_offset_;
  std::vector<char> is_eq_;
  std::vector<int> eq_rows_, in_rows_;

  VectorXd z_;
  bool have_point_ = false, point_ok_ = false, have_diff_ = false, have_jac_ = false;
  std::vector<VectorXd> us_, xs_;
  std::vector<std::unique_ptr<StageData>> datas_;
  std::unique_ptr<TerminalData> terminal_data_;
  double objective_ = 0;
  VectorXd c_;
  VectorXd lambda_, lambda_next_;
  MatrixXd S_, S_next_, J_;
  std::int64_t n_value_evals_ = 0, n_diff_evals_ = 0;
};

class MultipleShooting {
 public:
  explicit MultipleShooting(const Problem& problem);

  const Problem& problem() const { return problem_; }
  int n() const { return n_; }
  int m() const { return m_; }
  int u_offset(int k) const { return u_offset_[k]; }  ///< first variable of u_k, k = 0..N-1
  int x_offset(int k) const { return x_offset_[k]; }  ///< first variable of x_k, k = 1..N (-1 for k = 0)
  /// First row of stage k (its nx defect rows, then its nc_k rows); k = N: the terminal rows.
  int row_offset(int k) const { return row_offset_[k]; }
  bool is_equality(int row) const { return is_eq_[row] != 0; }
  std::string row_name(int row) const;

  /// u bounds from the problem; the states are free (+-infinity).
  void bounds(double* lower, double* upper) const;
  void pack(const std::vector<VectorXd>& us, const std::vector<VectorXd>& xs, double* z) const;
  void unpack(const double* z, std::vector<VectorXd>& us, std::vector<VectorXd>& xs) const;

  /// Evaluates every stage at its own (x_k, u_k) from z (if z is new).
  bool evaluate(const double* z);
  double objective() const { return objective_; }
  const VectorXd& constraints() const { return c_; }
  bool gradient(const double* z, double* g);

  int jacobian_nnz() const { return nnz_; }
  void jacobian_structure(int* rows, int* cols) const;
  bool jacobian_values(const double* z, double* values);

  std::int64_t value_evaluations() const { return n_value_evals_; }
  std::int64_t derivative_evaluations() const { return n_diff_evals_; }

 private:
  bool same_point(const double* z) const;
  bool differentiate();

  const Problem& problem_;
  int N_ = 0, nx_ = 0, n_ = 0, m_ = 0, nnz_ = 0;
  std::vector<int> u_offset_, x_offset_, row_offset_;
  std::vector<char> is_eq_;

  VectorXd z_;
  bool have_point_ = false, point_ok_ = false, have_diff_ = false;
  std::vector<VectorXd> us_, xs_;
  std::vector<std::unique_ptr<StageData>> datas_;
  std::unique_ptr<TerminalData> terminal_data_;
  double objective_ = 0;
  VectorXd c_;
  std::int64_t n_value_evals_ = 0, n_diff_evals_ = 0;
};

/// The common end of every peer: rolls out `us` from x0 and fills results.us, xs, objective,
/// feasibility, worst_constraint; then stationarity and complementarity of the single-shooting
/// Lagrangian at that point, with `multipliers` (per stage nc_k, terminal last) if given, or
/// else with a least-squares estimate over the nearly active rows (stored in
/// results.multipliers). Stationarity is the inf-norm of P(z - grad L) - z, P the projection on
/// the u bounds. Returns false if the rollout was not finite.
bool finish_peer_results(const Problem& problem, const std::vector<VectorXd>& us,
                         const std::vector<VectorXd>* multipliers, SolverResults& results);

}  // namespace mpm::optim
