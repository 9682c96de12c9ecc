#include "mpm/trajectory/cycloid.hpp"

#include <array>
#include <cmath>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"

namespace mpm {

namespace {
constexpr double kTwoPi = 6.283185307179586;
}  // namespace

const char* to_string(ProfileLimit l) {
  switch (l) {
    case ProfileLimit::none: return "none";
    case ProfileLimit::velocity: return "velocity";
    case ProfileLimit::acceleration: return "acceleration";
    case ProfileLimit::jerk: return "jerk";
  }
  return "?";
}

CycloidProfile cycloid_min_time(const Model& model, const Vector5& q_from, const Vector5& q_to,
                                const std::string& from_name, const std::string& to_name) {
  check_joint_limits(model, q_from, from_name);
  check_joint_limits(model, q_to, to_name);
  CycloidProfile p;
  p.q_start = q_from;
  p.q_goal = q_to;
  const Limits& L = model.limits;
  for (int j = 0; j < 5; ++j) {
    const double dq = std::abs(q_to[j] - q_from[j]);
    const double tv = 2 * dq / L.qd_max[j];
    const double ta = std::sqrt(kTwoPi * dq / L.qdd_max[j]);
    const double tj = std::cbrt(kTwoPi * kTwoPi * dq / L.qddd_max[j]);
    p.per_joint[j] = std::max({tv, ta, tj});
    if (dq > 0 && p.per_joint[j] > p.duration) {
      p.duration = p.per_joint[j];
      p.binding_joint = j;
      p.binding_limit = (tv >= ta && tv >= tj) ? ProfileLimit::velocity
                        : (ta >= tj)           ? ProfileLimit::acceleration
                                               : ProfileLimit::jerk;
    }
  }
  return p;
}

CycloidState cycloid_state(const CycloidProfile& p, double t) {
  CycloidState st;
  const Vector5 dq = p.q_goal - p.q_start;
  if (!(p.duration > 0)) {
    st.q = p.q_goal;
    st.qd = st.qdd = st.qddd = Vector5::Zero();
    return st;
  }
  const double T = p.duration;
  const double s = std::clamp(t / T, 0.0, 1.0);
  const double w = kTwoPi * s;
  st.q = p.q_start + dq * (s - std::sin(w) / kTwoPi);
  st.qd = dq * ((1 - std::cos(w)) / T);
  st.qdd = dq * (kTwoPi * std::sin(w) / (T * T));
  st.qddd = dq * (kTwoPi * kTwoPi * std::cos(w) / (T * T * T));
  return st;
}

ProfileTorques profile_torques(const Model& model, const CycloidProfile& profile, int n) {
  if (n < 2 || n > 1000000) throw InputError("samples", "must lie in [2, 1000000], got " + std::to_string(n));
  ProfileTorques out;
  out.samples.resize(n);
  DynamicsData dyn(model);
  const Limits& L = model.limits;
  for (int k = 0; k < n; ++k) {
    ProfileSample& s = out.samples[k];
    s.t = profile.duration * k / (n - 1);
    s.state = cycloid_state(profile, s.t);
    s.tau = inverse_dynamics(model, dyn, s.state.q, s.state.qd, s.state.qdd);
    for (int j = 0; j < 5; ++j) {
      s.tau_clamped[j] = std::clamp(s.tau[j], L.tau_min[j], L.tau_max[j]);
      s.clamped[j] = s.tau_clamped[j] != s.tau[j];
      out.max_abs_tau[j] = std::max(out.max_abs_tau[j], std::abs(s.tau[j]));
      if (s.clamped[j]) {
        ++out.clamped_samples[j];
        out.max_excess[j] = std::max(out.max_excess[j], std::abs(s.tau[j] - s.tau_clamped[j]));
        out.feasible = false;
      }
    }
  }
  return out;
}

}  // namespace mpm
