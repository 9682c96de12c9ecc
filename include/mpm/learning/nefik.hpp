#pragma once
/// \file
/// NeFIK: learned inverse kinematics of the Delta (SPEC §6; thesis Ch. 4.2). A platform position
/// p (frame B) maps to the three Delta angles th1..th3.
///
/// Features: limb i's angle depends on p only through p's coordinates in limb i's own frame
/// (rho = p.u_i + u - e along the limb, t = p.(z x u_i) across it, z), and only on t^2, since the
/// loop closure |w - b_i| = a reads 2 b (K - rho cos th - z sin th) = 0 with
/// K = (rho^2 + t^2 + z^2 + b^2 - a^2) / (2 b); its working root is th = alpha - beta with
/// alpha = atan2(z, rho), cos beta = K / R, R = |(rho, z)|. The limbs are identical, so one
/// single-output ANFIS serves all three, trained on every limb's samples (3x the data). Its
/// inputs are (rho, z, s) with s = sqrt(R^2 - K^2) = R sin beta: with K instead of s the map has
/// acos's infinite slope where the limb nears its singularity (beta -> 0), with s it is smooth
/// (th = alpha - asin(s / R)) and the ANFIS error drops about fourfold. Optionally a few Newton
/// steps on the scalar closure refine the guess (`refine_steps`); evaluate_nefik reports the pure
/// ANFIS and the refined error separately.
///
/// Model/workspace split as in Pinocchio: NefikModel is constant, NefikWorkspace holds the
/// buffers; nefik_ik allocates nothing. Details: docs/nefik.md.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "mpm/learning/anfis.hpp"
#include "mpm/model/model.hpp"

namespace mpm::learning {

/// A trained NeFIK (constant during queries).
struct NefikModel {
  std::string robot_digest;  ///< mpm::model_digest of the robot it was trained on
  Anfis anfis;               ///< (rho, z, s) of one limb -> that limb's angle
  /// Newton steps on the limb closure applied by nefik_ik after the ANFIS guess (0: pure ANFIS).
  int refine_steps = 0;
  int train_samples = 0;   ///< platform positions used for training (each gives 3 limb samples)
  std::uint64_t seed = 0;  ///< the sampling seed
  double margin = 0;       ///< widening of the joint limits used for the training samples (rad)
};

struct NefikTrainOptions {
  int samples = 4000;  ///< platform positions, FK of joint triples uniform within the limits
  std::uint64_t seed = 1;
  /// Training joints are drawn from the limits widened by this much (rad) on each side, so that
  /// positions within the limits lie inside the training domain (no extrapolation at its edge).
  double margin = 0.1;
  int refine_steps = 2;  ///< stored in the model, used by nefik_ik
  TrainOptions anfis;    ///< ANFIS structure and learning (defaults set by default_nefik_train_options)
};

/// The defaults used by `mpm nefik train`: Gaussian MFs, LM training, clustering on the inputs.
NefikTrainOptions default_nefik_train_options();

struct NefikReport {
  int samples = 0;       ///< platform positions
  int limb_samples = 0;  ///< 3 * samples
  TrainReport anfis;     ///< the ANFIS training report (RMSE in rad, per limb sample)
  double seconds = 0;    ///< whole training, sampling included
};

/// Buffers of nefik_ik; sized once for a given NefikModel.
struct NefikWorkspace {
  NefikWorkspace() = default;
  explicit NefikWorkspace(const NefikModel& nefik);
  AnfisWorkspace anfis;
  Eigen::Vector3d features = Eigen::Vector3d::Zero();  ///< ANFIS inputs of the current limb
  Eigen::Vector3d closure = Eigen::Vector3d::Zero();   ///< (rho, z, K) of the current limb
};

/// Samples the workspace (seeded), trains the ANFIS and returns the model for `model`.
/// Throws mpm::InputError for bad options (samples < 50, margin outside [0, 0.5], refine_steps
/// outside 0..10) or when training fails.
NefikModel train_nefik(const Model& model, const NefikTrainOptions& options, NefikReport* report = nullptr);

/// The ANFIS inputs (rho, z, s) of limb `limb` at platform position p (see the file comment).
Eigen::Vector3d nefik_features(const Model& model, int limb, const Vector3& platform);

/// Learned IK: p -> (th1, th2, th3), with `steps` Newton steps on each limb closure
/// (steps < 0: the model's refine_steps). Allocation-free and unchecked: the robot is checked
/// once, by load_nefik(path, model) or check_nefik_robot. Outside the training domain the answer
/// is an extrapolation: check with nefik_in_domain.
Vector3 nefik_ik(const Model& model, const NefikModel& nefik, NefikWorkspace& ws, const Vector3& platform,
                 int steps = -1);

/// True when every limb's features lie in the ANFIS training box.
bool nefik_in_domain(const Model& model, const NefikModel& nefik, const Vector3& platform);

/// Throws mpm::InputError(source, ...) when nefik.robot_digest differs from model_digest(model).
void check_nefik_robot(const Model& model, const NefikModel& nefik, const std::string& source);

struct NefikEvaluation {
  int samples = 0;
  double rmse_anfis = 0, max_error_anfis = 0;      ///< pure ANFIS (no refinement), rad, over all joints
  double rmse_refined = 0, max_error_refined = 0;  ///< with the model's refine_steps
  int refine_steps = 0;
  double max_fk_error = 0;  ///< max |FK(nefik_ik(p)) - p| (m), refined
  int outside_domain = 0;   ///< test points whose features leave the training box
  double ns_per_query_anfis = 0, ns_per_query_refined = 0, ns_per_query_closed_form = 0;
};

/// Held-out check against the closed-form delta_ik on `samples` positions drawn independently
/// (FK of uniform joint triples, seeded), with per-query timings of each method.
NefikEvaluation evaluate_nefik(const Model& model, const NefikModel& nefik, int samples, std::uint64_t seed);

/// The sampling used by training and evaluation: `count` platform positions (rows of the first
/// matrix), FK of joint triples uniform within the limits widened by `margin`, with their IK
/// angles (rows of the second): delta_ik's for margin 0 (reachable positions), else each limb's
/// working root (triples whose FK leads to another root are skipped).
void sample_nefik_positions(const Model& model, int count, std::uint64_t seed, Eigen::MatrixXd& positions,
                            Eigen::MatrixXd& angles, double margin = 0.0);

/// {"format": "mpmplan-nefik", "version": 1, "robot_digest", "refine_steps", "train_samples",
/// "seed", "margin", "features", "anfis": {...}}; nefik_from_json throws mpm::InputError naming `source` and the key.
nlohmann::json nefik_to_json(const NefikModel& nefik);
NefikModel nefik_from_json(const nlohmann::json& j, const std::string& source);
void save_nefik(const NefikModel& nefik, const std::string& path);  ///< atomic (temp file + rename)
NefikModel load_nefik(const std::string& path);
/// load_nefik, then check_nefik_robot: refuses a model trained for another robot.
NefikModel load_nefik(const std::string& path, const Model& model);

}  // namespace mpm::learning
