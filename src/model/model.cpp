#include "mpm/model/model.hpp"

#include <cmath>
#include <cstdio>
#include <type_traits>

#include "mpm/io/robot_yaml.hpp"
#include "mpm/model/data.hpp"

namespace mpm {

namespace detail {
extern const std::string_view kEmbeddedThesisRobotYaml;
}

double Model::limb_angle(int limb) { return (limb + 1) * 1.5707963267948966; }

const Model& default_model() {
  static const Model model = model_from_yaml(default_model_yaml(), "<embedded thesis robot>");
  return model;
}

std::string default_model_yaml() { return std::string(detail::kEmbeddedThesisRobotYaml); }

const char* const kJointNames[5] = {"thL", "thR", "th1", "th2", "th3"};

std::optional<LimitsProblem> limits_problem(const Limits& L) {
  auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return std::string(buf);
  };
  auto at = [](const char* key, int i) { return std::string("limits.") + key + "[" + std::to_string(i) + "]"; };
  const std::pair<const Vector5*, const char*> vectors[] = {
      {&L.q_min, "q_min"},       {&L.q_max, "q_max"},     {&L.qd_max, "qd_max"},  {&L.qdd_max, "qdd_max"},
      {&L.qddd_max, "qddd_max"}, {&L.tau_min, "tau_min"}, {&L.tau_max, "tau_max"}};
  for (const auto& [v, key] : vectors)
    for (int i = 0; i < 5; ++i)
      if (!std::isfinite((*v)[i])) return LimitsProblem{at(key, i), "value must be finite"};
  for (int i = 0; i < 5; ++i) {
    if (!(L.q_min[i] < L.q_max[i]))
      return LimitsProblem{at("q_min", i),
                           "inverted limits: q_min " + num(L.q_min[i]) + " must be < q_max " + num(L.q_max[i])};
    if (!(L.tau_min[i] < L.tau_max[i]))
      return LimitsProblem{at("tau_min", i),
                           "inverted limits: tau_min " + num(L.tau_min[i]) + " must be < tau_max " + num(L.tau_max[i])};
    for (const auto& [v, key] :
         {std::pair{L.qd_max[i], "qd_max"}, std::pair{L.qdd_max[i], "qdd_max"}, std::pair{L.qddd_max[i], "qddd_max"}})
      if (!(v > 0)) return LimitsProblem{at(key, i), "must be positive, got " + num(v)};
  }
  if (!std::isfinite(L.h_min) || !(L.h_min > 0))
    return LimitsProblem{"limits.h_min", "must be positive, got " + num(L.h_min)};
  if (!std::isfinite(L.h_max) || !(L.h_max > 0))
    return LimitsProblem{"limits.h_max", "must be positive, got " + num(L.h_max)};
  if (L.h_min > L.h_max)
    return LimitsProblem{"limits.h_min",
                         "inverted limits: h_min " + num(L.h_min) + " must be <= h_max " + num(L.h_max)};
  return std::nullopt;
}

namespace {
template <class T>
void hash_bytes(std::uint64_t& h, const T& value) {
  static_assert(std::is_trivially_copyable_v<T>, "hashed by its bytes");
  const auto* p = reinterpret_cast<const unsigned char*>(&value);
  for (std::size_t i = 0; i < sizeof(T); ++i) {  // FNV-1a
    h ^= p[i];
    h *= 1099511628211ULL;
  }
}
}  // namespace

std::uint64_t model_fingerprint(const Model& model) {
  std::uint64_t h = 1469598103934665603ULL;
  for (char c : model.name) hash_bytes(h, c);
  hash_bytes(h, model.name.size());
  hash_bytes(h, model.geometry);
  hash_bytes(h, model.inertia);
  const Limits& L = model.limits;
  for (const Vector5* v : {&L.q_min, &L.q_max, &L.qd_max, &L.qdd_max, &L.qddd_max, &L.tau_min, &L.tau_max})
    for (int j = 0; j < 5; ++j) hash_bytes(h, (*v)[j]);
  hash_bytes(h, L.h_min);
  hash_bytes(h, L.h_max);
  for (int j = 0; j < 5; ++j) {
    hash_bytes(h, model.friction.viscous[j]);
    hash_bytes(h, model.friction.coulomb[j]);
  }
  hash_bytes(h, model.friction.coulomb_velocity);
  hash_bytes(h, model.dynamics);
  hash_bytes(h, model.gravity);
  hash_bytes(h, model.singularity_tolerance);
  return h;
}

void check_joint_limits(const Model& model, const Vector5& q, const std::string& name) {
  for (int i = 0; i < 5; ++i) {
    if (!std::isfinite(q[i])) throw InputError(name + " " + kJointNames[i], "value must be finite");
    if (q[i] < model.limits.q_min[i] || q[i] > model.limits.q_max[i])
      throw InputError(name + " " + kJointNames[i], "value " + std::to_string(q[i]) + " outside the joint limits [" +
                                                        std::to_string(model.limits.q_min[i]) + ", " +
                                                        std::to_string(model.limits.q_max[i]) + "]");
  }
}

const char* to_string(DynamicsVariant v) {
  switch (v) {
    case DynamicsVariant::coupled: return "coupled";
    case DynamicsVariant::thesis: return "thesis";
    case DynamicsVariant::thesis_simplified: return "thesis_simplified";
  }
  return "?";
}

const char* to_string(Singularity s) {
  switch (s) {
    case Singularity::none: return "none";
    case Singularity::type1: return "type1";
    case Singularity::type2: return "type2";
    case Singularity::type3: return "type3";
  }
  return "?";
}

}  // namespace mpm
