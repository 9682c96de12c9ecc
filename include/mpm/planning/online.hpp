#pragma once
/// \file
/// The AL-ANFIS online planner (SPEC §6; thesis 7.6): an ANFIS trained on offline-optimal
/// trajectories (planning/dataset.hpp) answers a start/goal query with a whole trajectory in
/// microseconds, in the plan result contract of SPEC §7.
///
/// The trajectory is a shape in normalised time s = t / T,
///   q(s) = q0 + (qT - q0) c(s) + beta * sum_m a_m b_m(s),
/// c the cycloid s - sin(2 pi s) / (2 pi) and b_m(s) = s^3 (1 - s)^3 P_m(2 s - 1) (P_m Legendre).
/// c and every b_m have zero first and second derivatives at both ends, so whatever the ANFIS
/// predicts, the trajectory starts at q0 and ends exactly at qT at rest with zero acceleration.
/// The ANFIS predicts log(T / T_cyc) (T_cyc: the cycloid's minimum time for the pair) and the
/// coefficients a_m (5 per basis function) from the features of the pair. The answer is then
/// made safe: beta in [0, 1] is lowered until the joint limits hold, the duration stretched by
/// lambda >= 1 until the rate, acceleration, jerk and torque limits hold on a dense grid, and the
/// result says whether and by how much. Details and measured figures: docs/online.md.
#include <cstdint>
#include <string>
#include <vector>

#include "mpm/learning/anfis.hpp"
#include "mpm/planning/planner.hpp"

namespace mpm::planning {

struct Dataset;  // planning/dataset.hpp

/// The trajectory family above, evaluated in normalised time.
struct ShapeBasis {
  int functions = 8;  ///< M
  /// Monomial coefficients of b_m(s), row m, column p: coefficient of s^p (degree 6 + M - 1).
  Eigen::MatrixXd monomials;
  explicit ShapeBasis(int functions = 8);
};

/// A predicted trajectory before the safety pass: duration and shape coefficients (5 x M).
struct OnlineShape {
  Vector5 q_start = Vector5::Zero(), q_goal = Vector5::Zero();
  double duration = 0;                  ///< T (seconds)
  Eigen::Matrix<double, 5, Eigen::Dynamic> coefficients;  ///< a_m, column m
  double residual_scale = 1;            ///< beta
};

/// The trained planner: what it was trained for, and the ANFIS.
struct OnlineModel {
  std::string robot_digest;             ///< mpm::model_digest of the robot it was trained on
  Weights weights;                      ///< the objective the dataset optimised
  int N = 20;                           ///< intervals of the answers (raised when h_max needs more)
  int basis_functions = 8;
  learning::Anfis anfis;                ///< features (8) -> [log(T / T_cyc), a (5 M, joint-major)]
  nlohmann::json training;              ///< the training report, kept for docs and `mpm online --json`
};

/// Per-query buffers (sized for one OnlineModel); online_plan allocates only the result.
struct OnlineWorkspace {
  explicit OnlineWorkspace(const OnlineModel& model);
  learning::AnfisWorkspace anfis;
  Eigen::VectorXd features;
  ShapeBasis basis;
};

/// The eight features of a pair: the wheel displacements and the Delta joints at both ends.
/// The wheel angles themselves do not enter: the dynamics do not depend on them.
void online_features(const Vector5& q_start, const Vector5& q_goal, Eigen::Ref<Eigen::VectorXd> out);

/// q, dq/ds, d2q/ds2, d3q/ds3 of a shape at s in [0, 1] (derivatives in normalised time).
struct ShapeState {
  Vector5 q, dq, ddq, dddq;
};
ShapeState shape_state(const ShapeBasis& basis, const OnlineShape& shape, double s);

/// Least-squares coefficients of the basis for a planned trajectory (its start, goal, duration):
/// the projection the ANFIS learns to predict. `samples` points on a uniform grid in s.
OnlineShape fit_shape(const Model& model, const ShapeBasis& basis, const PlanResult& plan, int samples = 200);

/// The prediction only (ANFIS -> T and coefficients), no safety pass. `in_domain` is set to
/// whether the features lie inside the training box and near some rule.
OnlineShape predict_shape(const Model& model, const OnlineModel& om, OnlineWorkspace& ws, const Vector5& q_start,
                          const Vector5& q_goal, bool* in_domain = nullptr);

struct OnlineOptions {
  int dense_samples = 8;        ///< checks per output interval besides the knots
  double max_time_scale = 20;   ///< give up (status infeasible) beyond this stretch
};

/// The answer in the plan result contract, plus what the safety pass did.
struct OnlineResult {
  PlanResult plan;              ///< status "converged" when every limit holds (knots and dense grid)
  bool in_domain = true;        ///< the query lies inside the training domain
  std::string domain_message;   ///< why not, when !in_domain
  double predicted_duration = 0;///< T before stretching
  double time_scale = 1;        ///< lambda (duration = lambda T)
  bool scaled = false;          ///< lambda > 1
  double residual_scale = 1;    ///< beta (1: the prediction as is; 0: the bare cycloid shape)
  double predict_us = 0, total_us = 0;  ///< measured latencies of this call
};

/// Plans start -> goal (joint goal, base at `base`) with the trained model. Throws InputError for
/// a start/goal outside the limits, a robot other than the training one, or NaN.
OnlineResult online_plan(const Model& model, const OnlineModel& om, OnlineWorkspace& ws, const Vector5& q_start,
                         const Vector5& q_goal, const BasePose& base = {}, const OnlineOptions& options = {});

/// The cost of eq. 6.5 (no singularity term) of a result's knots with the given weights, as the
/// planner reports it: sum_k [tau_k^T U tau_k + w_t + qd_k^T Q qd_k] h_k.
double trajectory_cost(const Weights& weights, const std::vector<Knot>& knots);

/// Joint RMSE between two trajectories compared at `points` equally spaced normalised times
/// (the thesis's 21 points), each interpolated exactly from its own knots.
double normalised_joint_rmse(const Model& model, const PlanResult& a, const PlanResult& b, int points = 21);

struct OnlineTrainOptions {
  int basis_functions = 8;
  learning::TrainOptions anfis;  ///< defaults set by train_online_model when left untouched
};

/// Accuracy of an online model against offline optima (held-out records).
struct OnlineAccuracy {
  int pairs = 0;
  double joint_rmse_mean = 0, joint_rmse_max = 0;     ///< normalised_joint_rmse, rad
  double cost_ratio_mean = 0, cost_ratio_max = 0;     ///< online cost / offline cost
  double projection_rmse_mean = 0;                    ///< the basis's own floor (fit_shape vs offline)
  int scaled = 0;                                     ///< answers that needed stretching
  int out_of_domain = 0;
  int not_converged = 0;
};

/// Trains on the converged records of `data` (split into train/validation/test by the ANFIS
/// options) and measures the accuracy on the test split. Throws InputError when the dataset has
/// too few converged records.
OnlineModel train_online_model(const Model& model, const Dataset& data, const OnlineTrainOptions& options,
                               OnlineAccuracy* test_accuracy = nullptr);

OnlineAccuracy evaluate_online_model(const Model& model, const OnlineModel& om, const Dataset& data,
                                     const std::vector<int>& records);

nlohmann::json online_model_to_json(const OnlineModel& om);
OnlineModel online_model_from_json(const nlohmann::json& j, const std::string& source);
void save_online_model(const OnlineModel& om, const std::string& path);  ///< atomic
OnlineModel load_online_model(const std::string& path);

}  // namespace mpm::planning
