#pragma once
/// \file
/// ANFIS: first-order Sugeno fuzzy inference (Jang 1993) with shared premises and any number of
/// outputs (SPEC §6; thesis Ch. 4.2). Rule r fires with w_r = prod_i mu_ri(x_i) (product t-norm),
/// normalised wn_r = w_r / sum w, and each output is y_o = sum_r wn_r (p_ro . x + p_ro0).
/// Structure from subtractive clustering (Chiu 1994): one rule per cluster centre, so the rule
/// count follows the data, not (membership functions)^(inputs). Learning: hybrid (least squares
/// for the consequents, gradient for the premises) or Levenberg–Marquardt. Inputs and outputs are
/// scaled internally; the training domain is kept so that callers can tell extrapolation.
///
/// Model/workspace split as in Pinocchio: `Anfis` holds parameters only; `AnfisWorkspace` the
/// buffers; evaluate(anfis, ws, x) allocates nothing. Details: docs/anfis.md.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace mpm::learning {

enum class MembershipShape {
  gaussian,          ///< mu = exp(-(x - c)^2 / (2 sigma^2)); parameters c, sigma
  generalized_bell,  ///< mu = 1 / (1 + |(x - c) / a|^(2 b)); parameters c, a, b
};
const char* to_string(MembershipShape s);

/// The parameters of a trained ANFIS (constant during evaluation).
struct Anfis {
  MembershipShape shape = MembershipShape::gaussian;
  std::vector<std::string> input_names, output_names;  ///< for JSON/FLL; may be empty
  /// Affine scaling: xs = (x - input_offset) ./ input_scale, y = output_offset + output_scale .* ys.
  Eigen::VectorXd input_offset, input_scale, output_offset, output_scale;
  /// Premises in scaled input space, rules x inputs: centre c, width (sigma or a), slope b (bell).
  Eigen::MatrixXd centers, widths, slopes;
  /// Consequents in scaled space: (rules * (inputs + 1)) x outputs. Row r*(inputs+1)+i is the
  /// coefficient of xs_i in rule r; row r*(inputs+1)+inputs its constant.
  Eigen::MatrixXd consequents;
  /// Box (unscaled) of the training inputs, per input.
  Eigen::VectorXd domain_min, domain_max;

  int inputs() const { return static_cast<int>(input_offset.size()); }
  int outputs() const { return static_cast<int>(output_offset.size()); }
  int rules() const { return static_cast<int>(centers.rows()); }
  int parameters() const;  ///< premise + consequent parameter count
};

/// Buffers for evaluate(); sized once for a given Anfis.
struct AnfisWorkspace {
  AnfisWorkspace() = default;
  explicit AnfisWorkspace(const Anfis& anfis);
  Eigen::VectorXd xs;          ///< scaled input
  Eigen::VectorXd firing;      ///< w_r
  Eigen::VectorXd normalised;  ///< wn_r
  Eigen::VectorXd regressor;   ///< wn_r * [xs; 1], length rules * (inputs + 1)
  Eigen::VectorXd output;      ///< y (unscaled)
  double max_firing = 0;       ///< max_r w_r at the last evaluation (small: far from every rule)
};

/// y = ANFIS(x). Allocation-free; x must have anfis.inputs() entries. Returns ws.output.
const Eigen::VectorXd& evaluate(const Anfis& anfis, AnfisWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x);

/// True when x lies in the training box widened by `margin` times its extent on each side.
bool in_domain(const Anfis& anfis, const Eigen::Ref<const Eigen::VectorXd>& x, double margin = 0.0);

struct SubtractiveClusteringOptions {
  double radius = 0.5;   ///< r_a, in the unit hypercube of the (min-max normalised) data
  double squash = 1.25;  ///< r_b = squash * r_a
  double accept = 0.5;   ///< accept ratio (Chiu's epsilon-bar)
  double reject = 0.15;  ///< reject ratio (Chiu's epsilon-underbar)
  int max_clusters = 500;
};

/// Cluster centres (rows) of `points` (rows: samples, columns: dimensions), in the same units as
/// the points. Deterministic. Throws std::invalid_argument on empty or non-finite input.
Eigen::MatrixXd subtractive_clustering(const Eigen::MatrixXd& points, const SubtractiveClusteringOptions& options = {});

enum class TrainingMethod {
  hybrid,               ///< least squares (consequents) + gradient descent (premises), Jang's step-size rules
  levenberg_marquardt,  ///< LM on the premises, consequents re-solved by least squares each step
};

struct TrainOptions {
  MembershipShape shape = MembershipShape::gaussian;
  TrainingMethod method = TrainingMethod::hybrid;
  SubtractiveClusteringOptions clustering;
  /// Clustering is done on the joint [input, output] space (as Chiu and MATLAB's genfis2) when
  /// true, on the inputs only when false.
  bool cluster_outputs = true;
  /// Initial membership widths as this multiple of genfis2's (sigma = radius / sqrt 8 in the unit
  /// box): wider functions blend the rules' linear consequents more smoothly, and the number of
  /// rules (the clustering radius) and their overlap can be chosen apart.
  double width_factor = 1;
  int max_epochs = 100;
  double step_size = 0.01;   ///< hybrid: initial premise step (adapted by Jang's rules)
  double lm_damping = 1e-3;  ///< levenberg_marquardt: initial damping
  double ridge = 1e-9;       ///< Tikhonov term of the consequent least squares (scaled space)
  double validation_fraction = 0.15;
  double test_fraction = 0.15;
  int patience = 10;       ///< early stopping: epochs without a validation improvement
  std::uint64_t seed = 1;  ///< the split's shuffle
};

struct TrainReport {
  int rules = 0;
  int epochs = 0;           ///< epochs run
  int best_epoch = 0;       ///< the epoch whose parameters were kept (lowest validation RMSE)
  std::string stop_reason;  ///< "max_epochs" | "early_stopping" | "converged"
  int train_samples = 0, validation_samples = 0, test_samples = 0;
  /// RMSE over all outputs (unscaled units) on each part of the split, at the kept parameters.
  double train_rmse = 0, validation_rmse = 0, test_rmse = 0;
  Eigen::VectorXd test_rmse_per_output;
  std::vector<double> train_history, validation_history;  ///< per epoch
  double seconds = 0;
};

/// Trains an ANFIS on X (samples x inputs) -> Y (samples x outputs). Deterministic for a given
/// seed. Throws std::invalid_argument for inconsistent sizes, too few samples or non-finite data.
Anfis train_anfis(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const TrainOptions& options = {},
                  TrainReport* report = nullptr);

/// JSON form ({"format": "mpmplan-anfis", "version": 1, ...}); anfis_from_json is its inverse and
/// throws mpm::InputError naming `source` and the key for anything malformed.
nlohmann::json anfis_to_json(const Anfis& anfis);
Anfis anfis_from_json(const nlohmann::json& j, const std::string& source);
void save_anfis(const Anfis& anfis, const std::string& path);  ///< atomic (temp file + rename)
Anfis load_anfis(const std::string& path);

/// The same system in fuzzylite's FLL (TakagiSugeno: AlgebraicProduct conjunction, Linear
/// output terms, WeightedAverage defuzzifier), with the scaling folded into the parameters, so
/// that fuzzylite computes the same outputs from unscaled inputs.
std::string anfis_to_fll(const Anfis& anfis, const std::string& engine_name = "mpmplan");

/// Premise parameter vector order used below (and by training): rule-major, rule r contributing
/// [c_r1..c_rn, w_r1..w_rn] (Gaussian) or [c_r1..c_rn, a_r1..a_rn, b_r1..b_rn] (bell), scaled units.
/// Jacobian (outputs x premise parameters) of the unscaled outputs at x, consequents fixed.
void premise_jacobian(const Anfis& anfis, AnfisWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::MatrixXd& jacobian);
/// Gradient wrt the premises (consequents fixed) of the training objective
/// E = sum_k ||ys_k - ANFIS_scaled(xs_k)||^2 over the samples X (rows) -> Y, in scaled outputs:
/// the batch code path of hybrid and LM training, exposed for tests.
Eigen::VectorXd premise_gradient(const Anfis& anfis, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y);

}  // namespace mpm::learning
