#pragma once
/// \file
/// Minimum-time cycloidal point-to-point profile (thesis Ch. 4.1, corrected per ERRATA C1-C4):
///   q(t) = q_I + dq (s - sin(2 pi s)/(2 pi)),  s = t/T,
/// peak |qd| = 2|dq|/T, |qdd| = 2 pi |dq|/T^2, |qddd| = 4 pi^2 |dq|/T^3, so
///   T_j = max(2|dq_j|/v_max, sqrt(2 pi |dq_j|/a_max), cbrt(4 pi^2 |dq_j|/j_max)),  T = max_j T_j.
/// All joints share T (synchronised), so every joint's limits hold and the binding one is met
/// exactly. Torques along it come from inverse dynamics and are clamped to the torque limits
/// (thesis eq. 4.11-4.12); the clamping is reported, never hidden.
#include <string>
#include <vector>

#include "mpm/model/model.hpp"

namespace mpm {

enum class ProfileLimit { none, velocity, acceleration, jerk };
const char* to_string(ProfileLimit l);

struct CycloidProfile {
  Vector5 q_start = Vector5::Zero();
  Vector5 q_goal = Vector5::Zero();
  double duration = 0;                  ///< T = max_j T_j
  Vector5 per_joint = Vector5::Zero();  ///< T_j
  int binding_joint = -1;               ///< argmax_j T_j (-1 when q_start == q_goal)
  ProfileLimit binding_limit = ProfileLimit::none;
};

/// Validates q_from/q_to against the joint limits (InputError naming `from_name`/`to_name`).
CycloidProfile cycloid_min_time(const Model& model, const Vector5& q_from, const Vector5& q_to,
                                const std::string& from_name = "from", const std::string& to_name = "to");

struct CycloidState {
  Vector5 q, qd, qdd, qddd;
};

/// State at time t (clamped to [0, T]).
CycloidState cycloid_state(const CycloidProfile& profile, double t);

struct ProfileSample {
  double t = 0;
  CycloidState state;
  Vector5 tau = Vector5::Zero();          ///< inverse dynamics along the profile
  Vector5 tau_clamped = Vector5::Zero();  ///< clamped to [tau_min, tau_max] (eq. 4.12)
  std::array<bool, 5> clamped{};
};

struct ProfileTorques {
  std::vector<ProfileSample> samples;
  std::array<int, 5> clamped_samples{};  ///< per joint: how many samples needed clamping
  Vector5 max_abs_tau = Vector5::Zero();
  Vector5 max_excess = Vector5::Zero();  ///< largest amount by which |tau| exceeded its limit
  bool feasible = true;                  ///< no clamping anywhere
};

/// Samples the profile at n >= 2 equally spaced times (including 0 and T) with torques.
ProfileTorques profile_torques(const Model& model, const CycloidProfile& profile, int n);

}  // namespace mpm
