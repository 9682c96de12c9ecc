#pragma once
/// \file
/// The AL-ANFIS online planner (SPEC §6; thesis 7.6): an ANFIS trained on offline-optimal
/// trajectories (planning/dataset.hpp) answers a start/goal query with a whole trajectory in
/// microseconds, in the plan result contract of SPEC §7.
///
/// A trajectory is described by a shape in normalised time s = t / T,
///   q(s) = q0 + (qT - q0) c(s) + sum_m a_m b_m(s),
/// c the cycloid s - sin(2 pi s) / (2 pi) and b_m(s) = s^3 (1 - s)^3 P_m(2 s - 1) (P_m Legendre),
/// which vanish with their first two derivatives at both ends. The ANFIS predicts log(T / T_cyc)
/// (T_cyc: the cycloid's minimum time for the pair) and the coefficients a_m (5 per function).
/// The answer is the planner's own discretisation (piecewise-linear accelerations, N equal
/// intervals): the jerks whose knots fit the shape in least squares subject to reaching q_T at
/// rest with zero acceleration exactly (one precomputed linear map). Then a safety pass: the
/// residual is scaled by beta in [0, 1] until the joint limits hold, the duration stretched by
/// lambda >= 1 until the rate, acceleration, jerk and torque limits hold on a dense grid; the
/// result says whether and by how much. Details and measured figures: docs/online.md.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/learning/anfis.hpp"
#include "mpm/model/data.hpp"
#include "mpm/planning/planner.hpp"
#include "mpm/trajectory/cycloid.hpp"

namespace mpm::planning {

struct Dataset;  // planning/dataset.hpp

/// c(s) and b_m(s), m < M, with their first three derivatives in s: row d = d-th derivative,
/// column 0 = the cycloid c, column 1 + m = b_m. `out` must be 4 x (M + 1).
void shape_functions(double s, int M, Eigen::Ref<Eigen::Matrix<double, 4, Eigen::Dynamic>> out);

/// A trajectory before discretisation: duration and shape coefficients (5 x M).
struct OnlineShape {
  Vector5 q_start = Vector5::Zero(), q_goal = Vector5::Zero();
  double duration = 0;                                    ///< T (seconds)
  Eigen::Matrix<double, 5, Eigen::Dynamic> coefficients;  ///< a_m, column m
};

/// q(s) of a shape (no discretisation).
Vector5 shape_position(const OnlineShape& shape, double s);

/// What the ANFIS sees of a pair (a model file's `features`). The wheel angles themselves never
/// enter: the dynamics do not depend on them.
enum class OnlineFeatures {
  /// 8: the wheel displacements and the Delta joints at both ends (the models of stops 13-21;
  /// a model file without `features`).
  pair,
  /// 19: those, each joint's share of the cycloid's minimum time T_j / T_cyc (which joint sets
  /// the pace, and how closely the others follow), each joint's |q_T - q_0|, and T_cyc. The
  /// optimum's shape changes with these through a max and absolute values, which the ANFIS's
  /// linear consequents cannot build from the signed joint values (docs/online.md).
  pair_timing,
};
const char* to_string(OnlineFeatures features);
/// Parses "pair" / "pair_timing" (InputError naming `source` otherwise).
OnlineFeatures online_features_from_string(const std::string& name, const std::string& source);
int online_feature_count(OnlineFeatures features);
std::vector<std::string> online_feature_names(OnlineFeatures features);

/// The trained planner: what it was trained for, and the ANFIS.
struct OnlineModel {
  std::string robot_digest;                               ///< mpm::model_digest of the robot it was trained on
  Weights weights;                                        ///< the objective the dataset optimised
  int N = 20;                                             ///< intervals of the answers (more when h_max needs more)
  int basis_functions = 8;                                ///< M
  OnlineFeatures features = OnlineFeatures::pair_timing;  ///< the ANFIS's inputs
  /// Out-of-domain threshold on the ANFIS's strongest rule firing (a query firing no rule more
  /// than this is far from every training pair); calibrated on the training pairs.
  double min_firing = 0;
  learning::Anfis anfis;    ///< features -> [log(T / T_cyc), a (5 M, joint-major)]
  nlohmann::json training;  ///< training report and test accuracy, as `mpm train` printed them
};

/// Per-query buffers and the precomputed discretisation maps for one OnlineModel; online_plan
/// allocates only results (its answer, and while re-timing a copy of the answer it may keep).
struct OnlineWorkspace {
  explicit OnlineWorkspace(const OnlineModel& model);
  int N = 0, M = 0, dense = -1;
  /// The robot (model_fingerprint) and the online model's robot digest last found to match, so
  /// that a query does not re-serialise the same robot to check it again.
  std::uint64_t verified_robot = 0;
  std::string verified_digest;
  learning::AnfisWorkspace anfis;
  DynamicsData dynamics;
  Data kinematics;
  Eigen::VectorXd features;
  /// jerks (s units) = cycloid_jerk * (qT - q0) + residual_jerk * a_j, for each joint j.
  Eigen::VectorXd cycloid_jerk;   ///< N
  Eigen::MatrixXd residual_jerk;  ///< N x M
  // Scratch: per joint, jerks of the cycloid part and of the residual part; dense grid states
  // (s units) of both parts; dense torque-check states.
  Eigen::Matrix<double, 5, Eigen::Dynamic> jerk_c, jerk_r, knot_qc, knot_qr, knot_dc, knot_dr, knot_ac, knot_ar;
  Eigen::Matrix<double, 5, Eigen::Dynamic> dense_q, dense_d, dense_a;
  /// The dense grid's torques as functions of the stretch (time_scaling_terms).
  Eigen::Matrix<double, 5, Eigen::Dynamic> tau_rate, tau_gravity;
  Eigen::Matrix<double, 5, Eigen::Dynamic> tau_grid;  ///< the torques on the grid at one trial stretch
  Eigen::Matrix<double, 5, Eigen::Dynamic> jerk;      ///< the answer's jerks (s units), after projection
  /// The per-joint projection onto the kinematic limits (a small QP solved by ADMM, see
  /// docs/online.md): rows of jerk, acceleration, rate, position and the goal in scaled jerks
  /// x = jerk / N^3, each row normalised; the ADMM matrix factored once per N (equal intervals) or
  /// per re-timing.
  struct Projection {
    Eigen::VectorXd width;         ///< N interval widths in normalised time (sum 1)
    Eigen::MatrixXd C;             ///< 5N x N, unit rows
    Eigen::VectorXd row_norm;      ///< the norms the rows were divided by
    Eigen::VectorXd row_scale;     ///< 1 / row_norm (products, not divisions)
    Eigen::MatrixXd H;             ///< position-fit Hessian (interior knots)
    Eigen::VectorXd rho;           ///< ADMM penalty per row (equalities larger)
    Eigen::VectorXd rho_inverse;   ///< 1 / rho
    Eigen::MatrixXd K, K_inverse;  ///< H + sigma I + C^T diag(rho) C, its inverse
    Eigen::LLT<Eigen::MatrixXd> K_factor;
    Eigen::MatrixXd goal_correction;                          ///< N x 3: E^T (E E^T)^-1 for the three goal rows
    Eigen::MatrixXd goal_rows;                                ///< 3 x N
    Eigen::VectorXd l, u, z, y, zn, x, x0, hx0, xt, zt, rhs;  ///< per-joint scratch
  } projection;                                               ///< equal intervals, built once per N
  /// The answer's interval widths in normalised time (sum 1): equal, or those of the re-timing.
  Eigen::VectorXd width;
  // Re-timing scratch: the projection on the re-timed widths (rebuilt per answer, no allocation),
  // each interval's speed factor, and the equal-interval answer's knot positions it keeps.
  Projection retime_projection;
  Eigen::VectorXd retime_factor;
  Eigen::Matrix<double, 5, Eigen::Dynamic> retime_target;
  void resize(int N, int M, int dense);
};

/// projection.C x and projection.C^T w (C: the 5N x N rows of OnlineWorkspace::Projection for its
/// N intervals of widths p.width) in O(N), by integrating the jerks forward and the adjoint backward; what each ADMM
/// iteration uses instead of the dense products (tests/test_online.cpp checks them against C).
void projection_rows(const OnlineWorkspace::Projection& p, int N, const Eigen::VectorXd& x, Eigen::VectorXd& z);
void projection_rows_transpose(const OnlineWorkspace::Projection& p, int N, const Eigen::VectorXd& w,
                               Eigen::VectorXd& g);

/// The features of a pair from its cycloid profile (cycloid_min_time: start, goal, T_j, T_cyc).
/// `out` must have online_feature_count(features) entries.
void online_features(const CycloidProfile& cycloid, OnlineFeatures features, Eigen::Ref<Eigen::VectorXd> out);

/// Least-squares coefficients of M basis functions for a planned trajectory (its start, goal and
/// duration): what the ANFIS learns to predict. `samples` points uniform in s.
OnlineShape fit_shape(const PlanResult& plan, int M, int samples = 200);

/// The prediction only (ANFIS -> T and coefficients), no discretisation or safety pass.
/// `max_firing`, when given, receives the strongest rule firing.
OnlineShape predict_shape(const Model& model, const OnlineModel& om, OnlineWorkspace& ws, const Vector5& q_start,
                          const Vector5& q_goal, double* max_firing = nullptr);

struct OnlineOptions {
  int dense_samples = 4;       ///< torque and limit checks per interval besides the knots
  double max_time_scale = 20;  ///< give up (status infeasible) beyond this stretch
  /// Project each joint's jerks onto its rate, acceleration, jerk and position limits at the
  /// predicted duration before any stretch (false: stretch only, as in the thesis's scaling).
  bool project = true;
  int projection_iterations = 50;  ///< ADMM iterations per joint at most
  /// When the answer had to be stretched by lambda > 1.05, realise the shape once more with the
  /// predicted duration stretched by (1 + lambda) / 2 and keep the answer of lower cost (eq. 6.5).
  bool retry_stretched = true;
  /// Re-time a stretched answer with unequal intervals: each interval as short as its own limits
  /// allow (never shorter than predicted), the knot positions kept; the cheaper answer is kept.
  bool retime = true;
};

/// The answer in the plan result contract, plus what the safety pass did.
struct OnlineResult {
  PlanResult plan;                ///< status "converged" when every limit holds (knots and dense grid)
  bool in_domain = true;          ///< the query lies inside the training domain
  std::string domain_message;     ///< why not, when !in_domain
  double predicted_duration = 0;  ///< T before stretching
  double time_scale = 1;          ///< duration / T (lambda of the equal intervals, or of the re-timing)
  bool scaled = false;            ///< duration != T
  std::string scaled_by;          ///< the limit that set the equal intervals' lambda ("" when not stretched)
  double uniform_time_scale = 1;  ///< lambda of the equal-interval answer (= time_scale unless retimed)
  bool retimed = false;           ///< unequal intervals (OnlineOptions::retime)
  double residual_scale =
      1;  ///< the smallest per-joint beta_j (1: every joint as predicted; 0: one on the cycloid path)
  double predict_us = 0, total_us = 0;  ///< measured latencies of this call
};

/// The result contract of SPEC §7 (plan_result_to_json) plus an `online` object: model,
/// in_domain, domain_message, predicted_duration, time_scale, scaled, scaled_by, uniform_time_scale,
/// retimed, residual_scale, predict_us, total_us. What `mpm online --json` prints.
nlohmann::json online_result_to_json(const OnlineResult& result, const std::string& model_path);

/// Discretises and makes safe a shape (the second half of online_plan; also used to measure
/// the basis's own accuracy on fitted shapes).
OnlineResult realise_shape(const Model& model, const OnlineModel& om, OnlineWorkspace& ws, const OnlineShape& shape,
                           const BasePose& base = {}, const OnlineOptions& options = {});

/// Plans start -> goal (joint goal at rest, base at `base`) with the trained model. Throws
/// InputError for a start/goal outside the limits or not assemblable, NaN, or a robot other than
/// the training one.
OnlineResult online_plan(const Model& model, const OnlineModel& om, OnlineWorkspace& ws, const Vector5& q_start,
                         const Vector5& q_goal, const BasePose& base = {}, const OnlineOptions& options = {});

/// The cost of eq. 6.5 (no singularity term) of a result's knots, as the planner sums it:
/// sum_k [tau_k^T U tau_k + w_t + qd_k^T Q qd_k] h_k.
double trajectory_cost(const Weights& weights, const std::vector<Knot>& knots);

/// The same cost as a time integral, sum over a `rate` Hz sampling of the exact interpolation
/// (sample_plan) by the trapezoidal rule: what the robot spends, independent of where the knots
/// are. The knot sum above is the planner's transcription of it; an optimiser with free h_k can
/// place short intervals where torques are high and lower the knot sum below the integral.
double trajectory_cost_integral(const Model& model, const Weights& weights, const PlanResult& plan, double rate = 2000);

/// Joint RMSE between two trajectories compared at `points` equally spaced normalised times
/// (the thesis's 21 points), each interpolated exactly from its own knots.
double normalised_joint_rmse(const PlanResult& a, const PlanResult& b, int points = 21);

struct OnlineTrainOptions {
  int basis_functions = 8;
  OnlineFeatures features = OnlineFeatures::pair_timing;
  double test_fraction = 0.15;  ///< records held out (chosen by a hash of their index)
  /// Its test_fraction is ignored (the split above is used). Clustering on the inputs only: the
  /// 41 outputs would otherwise dominate the distances and give one rule per sample.
  learning::TrainOptions anfis = [] {
    learning::TrainOptions o;
    o.cluster_outputs = false;
    // pair_timing features (19): radius 1 gives 26 rules on 850 pairs; memberships three times
    // genfis2's width and a small ridge (docs/online.md, "Training").
    o.clustering.radius = 1.0;
    o.width_factor = 3;
    o.ridge = 1e-5;
    o.max_epochs = 1000;  // early stopping ends it
    return o;
  }();
};

/// Accuracy of an online model against offline optima.
struct OnlineAccuracy {
  int pairs = 0;
  double joint_rmse_mean = 0, joint_rmse_median = 0, joint_rmse_p95 = 0,
         joint_rmse_max = 0;  ///< normalised_joint_rmse, rad
  /// online cost / offline cost, both by trajectory_cost_integral, over every answer
  double cost_ratio_mean = 0, cost_ratio_median = 0, cost_ratio_p95 = 0, cost_ratio_max = 0;
  /// the same mean over the answers returned `converged` only (the others must be re-solved
  /// offline, whatever they cost: they are counted in not_converged)
  double cost_ratio_mean_converged = 0;
  int within_5_percent = 0;                          ///< converged answers with a cost ratio <= 1.05
  double knot_cost_ratio_mean = 0;                   ///< the same by the knot sum (trajectory_cost)
  double projection_rmse_mean = 0;                   ///< the basis's own floor: the realised fit_shape vs offline
  double latency_us_median = 0, latency_us_p99 = 0;  ///< OnlineResult::total_us of the queries
  int scaled = 0;                                    ///< answers that needed stretching
  int retimed = 0;                                   ///< answers re-timed with unequal intervals
  int out_of_domain = 0;
  int not_converged = 0;
};

/// One pair of evaluate_online_model: the online answer against the record's offline optimum.
struct OnlinePairEvaluation {
  int record = 0;      ///< index into Dataset::records (of the merged files, for evaluate_online_model_on_files)
  int file = 0;        ///< which file (evaluate_online_model_on_files)
  int index = 0;       ///< DatasetRecord::index
  std::string status;  ///< the online answer's
  bool in_domain = true, scaled = false, retimed = false;
  double time_scale = 1;
  double joint_rmse = 0;  ///< normalised_joint_rmse, rad
  double cost_ratio = 0;  ///< trajectory_cost_integral, online / offline
  double total_us = 0;    ///< the query's latency
};
nlohmann::json online_accuracy_to_json(const OnlineAccuracy& a);

/// Trains on the converged records of `data` not held out, and measures the accuracy on the held
/// out ones. Throws InputError when the dataset is for another robot or has too few converged
/// records.
OnlineModel train_online_model(const Model& model, const Dataset& data, const OnlineTrainOptions& options,
                               OnlineAccuracy* test_accuracy = nullptr, std::vector<int>* test_records = nullptr);

/// online_plan on the given records (indices into data.records; records whose offline solve did
/// not converge are skipped). `pairs`, when given, receives one row per evaluated record.
OnlineAccuracy evaluate_online_model(const Model& model, const OnlineModel& om, const Dataset& data,
                                     const std::vector<int>& records, const OnlineOptions& options = {},
                                     std::vector<OnlinePairEvaluation>* pairs = nullptr);

/// evaluate_online_model over every record of dataset files (mpm evaluate): each file is read and
/// checked (check_dataset_fits_online_model) before any query.
struct OnlineEvaluation {
  OnlineAccuracy accuracy;
  std::vector<OnlinePairEvaluation> pairs;
  int records = 0;                        ///< in all files
  int records_not_converged_offline = 0;  ///< skipped: no optimum to compare with
};
OnlineEvaluation evaluate_online_model_on_files(const Model& model, const OnlineModel& om,
                                                const std::vector<std::string>& files,
                                                const OnlineOptions& options = {});
/// online_accuracy_to_json plus records and records_not_converged_offline (without the pairs).
nlohmann::json online_evaluation_to_json(const OnlineEvaluation& e);
/// The pairs as CSV: file,index,status,in_domain,scaled,retimed,time_scale,joint_rmse,cost_ratio,total_us.
std::string online_pairs_csv(const OnlineEvaluation& e);

/// Checks that `data` can measure `om`: the same robot (digest) and objective weights, the
/// planner's own discretisation. Throws InputError naming `source` otherwise.
void check_dataset_fits_online_model(const Model& model, const OnlineModel& om, const Dataset& data,
                                     const std::string& source);

nlohmann::json online_model_to_json(const OnlineModel& om);
OnlineModel online_model_from_json(const nlohmann::json& j, const std::string& source);
void save_online_model(const OnlineModel& om, const std::string& path);  ///< atomic
OnlineModel load_online_model(const std::string& path);

}  // namespace mpm::planning
