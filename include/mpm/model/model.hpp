#pragma once
/// \file
/// The robot model: constants only (geometry, masses, limits). Buffers live in mpm::Data.
///
/// Joint order everywhere: q = [thL, thR, th1, th2, th3] (left wheel, right wheel, Delta angles).
#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <string>

namespace mpm {

using Vector5 = Eigen::Matrix<double, 5, 1>;
using Vector4 = Eigen::Vector4d;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Matrix4x5 = Eigen::Matrix<double, 4, 5>;
using Matrix5x4 = Eigen::Matrix<double, 5, 4>;
using Matrix5 = Eigen::Matrix<double, 5, 5>;

/// Lengths of the MPM (metres). See docs/kinematics.md for the frames.
struct Geometry {
  double a = 0;    ///< upper (parallelogram) link length
  double b = 0;    ///< lower (actuated) link length
  double e = 0;    ///< |B A_i|: base triangle radius
  double u = 0;    ///< |P C_i|: moving platform radius
  double d = 0;    ///< wheel track
  double h = 0;    ///< height of the Delta base B above the floor plane of M
  double r = 0;    ///< wheel radius
  double l_a = 0;  ///< cart mass centre A, behind M along -X_M
  double l_b = 0;  ///< Delta base B, behind M along -X_M
};

/// Mass model of thesis Ch. 5.1 (kg, kg m^2).
struct Inertia {
  double m_a = 0;  ///< each end mass of an upper link (half at B_i, half at C_i)
  double m_b = 0;  ///< lower link (uniform rod)
  double m_p = 0;  ///< moving platform
  double m_c = 0;  ///< cart
  double I_p = 0;  ///< platform about the vertical
  double I_c = 0;  ///< cart about the vertical through A
  double I_f = 0;  ///< wheel + rotor about its axis
};

/// Joint, rate and torque limits; all 5-vectors in joint order.
struct Limits {
  Vector5 q_min = Vector5::Zero();
  Vector5 q_max = Vector5::Zero();
  Vector5 qd_max = Vector5::Zero();
  Vector5 qdd_max = Vector5::Zero();
  Vector5 qddd_max = Vector5::Zero();
  Vector5 tau_min = Vector5::Zero();
  Vector5 tau_max = Vector5::Zero();
  double h_min = 0;  ///< smallest sampling period of the planner (s)
  double h_max = 0;  ///< largest sampling period of the planner (s)
};

/// The first problem of a set of limits, as the key that names it ("limits.q_min[2]",
/// "limits.h_min") and the reason. One rule for a robot file and for a task's overridden limits:
/// every value finite; q_min < q_max and tau_min < tau_max per joint (a pair names its _min key);
/// qd_max, qdd_max, qddd_max and h_min > 0; h_min <= h_max (equal: fixed periods).
struct LimitsProblem {
  std::string key, reason;
};
std::optional<LimitsProblem> limits_problem(const Limits& limits);

/// Smooth viscous + Coulomb joint friction: f = viscous*qd + coulomb*tanh(qd/coulomb_velocity).
struct Friction {
  Vector5 viscous = Vector5::Zero();
  Vector5 coulomb = Vector5::Zero();
  double coulomb_velocity = 1e-2;  ///< smoothing velocity of the tanh (rad/s)
};

/// Which dynamic model the robot uses (docs/dynamics.md).
enum class DynamicsVariant {
  coupled,            ///< exact Lagrangian model of the whole MPM (default)
  thesis,             ///< the thesis's printed H, G and platform constraint forces (sign fixed, ERRATA D3)
  thesis_simplified,  ///< the thesis's tau = H qdd + G alone (its "dynamic parameters")
};

/// Everything constant about one robot. Cheap to copy; never modified by algorithms.
struct Model {
  std::string name;
  Geometry geometry;
  Inertia inertia;
  Limits limits;
  Friction friction;
  DynamicsVariant dynamics = DynamicsVariant::coupled;
  double gravity = 9.81;  ///< m/s^2, along -z
  /// Relative tolerance of the singularity classification: |det A|/a^3 and min|B_ii|/(a b).
  double singularity_tolerance = 1e-6;

  /// Angle phi_i = i*pi/2 of limb i (0-based index 0..2 is i = 1..3).
  static double limb_angle(int limb);
};

/// The thesis robot (Li, Xu & Liu 2006 parameters), parsed from the embedded copy of
/// examples/robots/thesis.yaml.
const Model& default_model();

/// The exact YAML text of the embedded default robot.
std::string default_model_yaml();

const char* to_string(DynamicsVariant v);

/// Names of the joints in joint order: "thL", "thR", "th1", "th2", "th3".
extern const char* const kJointNames[5];

/// A cheap 64-bit hash of every parameter of the model (its bytes): equal for equal models, so a
/// workspace can remember which robot it has already validated without re-serialising it. Not
/// stable across platforms: never store it (files record mpm::model_digest).
std::uint64_t model_fingerprint(const Model& model);

/// Throws mpm::InputError naming `name` and the joint when q is not finite or outside
/// [q_min, q_max].
void check_joint_limits(const Model& model, const Vector5& q, const std::string& name);

}  // namespace mpm
