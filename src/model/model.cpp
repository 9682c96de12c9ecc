#include "mpm/model/model.hpp"

#include <cmath>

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
