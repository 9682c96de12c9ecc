#include "mpm/io/robot_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "mpm/io/json.hpp"
#include "yaml_reader.hpp"

namespace mpm {
namespace {

using io_detail::Reader;

void check_positive(const Reader& rd, double v, const std::string& key) {
  if (!(v > 0)) rd.fail(key, "must be positive, got " + std::to_string(v));
}

}  // namespace

void validate_model(const Model& m, const std::string& source) {
  Reader rd(source);
  const Geometry& g = m.geometry;
  const std::pair<double, const char*> lengths[] = {{g.a, "geometry.a"}, {g.b, "geometry.b"}, {g.e, "geometry.e"},
                                                    {g.u, "geometry.u"}, {g.d, "geometry.d"}, {g.h, "geometry.h"},
                                                    {g.r, "geometry.r"}};
  for (auto [v, k] : lengths) {
    if (!std::isfinite(v)) rd.fail(k, "value must be finite");
    check_positive(rd, v, k);
  }
  // l_a and l_b are offsets along -X_M: any finite value (zero or negative = in front) is valid.
  if (!std::isfinite(g.l_a)) rd.fail("geometry.l_a", "value must be finite");
  if (!std::isfinite(g.l_b)) rd.fail("geometry.l_b", "value must be finite");
  const Inertia& in = m.inertia;
  const std::pair<double, const char*> masses[] = {
      {in.m_a, "inertia.m_a"}, {in.m_b, "inertia.m_b"}, {in.m_p, "inertia.m_p"}, {in.m_c, "inertia.m_c"},
      {in.I_p, "inertia.I_p"}, {in.I_c, "inertia.I_c"}, {in.I_f, "inertia.I_f"}};
  for (auto [v, k] : masses) {
    if (!std::isfinite(v)) rd.fail(k, "value must be finite");
    check_positive(rd, v, k);
  }
  if (!std::isfinite(m.gravity) || m.gravity < 0) rd.fail("gravity", "must be finite and >= 0");
  if (const auto problem = limits_problem(m.limits)) rd.fail(problem->key, problem->reason);
  for (int i = 0; i < 5; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    if (!(m.friction.viscous[i] >= 0) || !std::isfinite(m.friction.viscous[i]))
      rd.fail(std::string("friction.viscous").append(idx), "must be finite and >= 0");
    if (!(m.friction.coulomb[i] >= 0) || !std::isfinite(m.friction.coulomb[i]))
      rd.fail(std::string("friction.coulomb").append(idx), "must be finite and >= 0");
  }
  if (!std::isfinite(m.friction.coulomb_velocity) || !(m.friction.coulomb_velocity > 0))
    rd.fail("friction.coulomb_velocity", "must be positive");
  if (!std::isfinite(m.singularity_tolerance) || !(m.singularity_tolerance > 0) || m.singularity_tolerance >= 1)
    rd.fail("singularity_tolerance", "must lie in (0, 1)");
}

Model model_from_yaml(const std::string& text, const std::string& source) {
  Reader rd(source);
  const YAML::Node root = rd.single_document(text, "robot");
  rd.check_keys(root, "",
                {"name", "geometry", "inertia", "gravity", "limits", "friction", "dynamics", "singularity_tolerance"});
  Model m;
  if (root["name"]) {
    m.name = rd.text(root["name"], "name");
  }
  {
    const YAML::Node g = rd.require(root, "", "geometry");
    rd.check_keys(g, "geometry", {"a", "b", "e", "u", "d", "h", "r", "l_a", "l_b"});
    auto get = [&](const char* k) { return rd.number(rd.require(g, "geometry", k), std::string("geometry.") + k); };
    m.geometry = {get("a"), get("b"), get("e"), get("u"), get("d"), get("h"), get("r"), get("l_a"), get("l_b")};
  }
  {
    const YAML::Node n = rd.require(root, "", "inertia");
    rd.check_keys(n, "inertia", {"m_a", "m_b", "m_p", "m_c", "I_p", "I_c", "I_f"});
    auto get = [&](const char* k) { return rd.number(rd.require(n, "inertia", k), std::string("inertia.") + k); };
    m.inertia = {get("m_a"), get("m_b"), get("m_p"), get("m_c"), get("I_p"), get("I_c"), get("I_f")};
  }
  if (root["gravity"]) m.gravity = rd.number(root["gravity"], "gravity");
  {
    const YAML::Node n = rd.require(root, "", "limits");
    rd.check_keys(n, "limits",
                  {"q_min", "q_max", "qd_max", "qdd_max", "qddd_max", "tau_min", "tau_max", "h_min", "h_max"});
    auto vec = [&](const char* k) { return rd.vector5(rd.require(n, "limits", k), std::string("limits.") + k); };
    m.limits.q_min = vec("q_min");
    m.limits.q_max = vec("q_max");
    m.limits.qd_max = vec("qd_max");
    m.limits.qdd_max = vec("qdd_max");
    m.limits.qddd_max = vec("qddd_max");
    m.limits.tau_min = vec("tau_min");
    m.limits.tau_max = vec("tau_max");
    m.limits.h_min = rd.number(rd.require(n, "limits", "h_min"), "limits.h_min");
    m.limits.h_max = rd.number(rd.require(n, "limits", "h_max"), "limits.h_max");
  }
  if (const YAML::Node f = root["friction"]) {
    rd.check_keys(f, "friction", {"viscous", "coulomb", "coulomb_velocity"});
    if (f["viscous"]) m.friction.viscous = rd.vector5(f["viscous"], "friction.viscous");
    if (f["coulomb"]) m.friction.coulomb = rd.vector5(f["coulomb"], "friction.coulomb");
    if (f["coulomb_velocity"])
      m.friction.coulomb_velocity = rd.number(f["coulomb_velocity"], "friction.coulomb_velocity");
  }
  if (const YAML::Node d = root["dynamics"]) {
    const std::string v = d.IsScalar() ? d.Scalar() : "";
    if (v == "coupled")
      m.dynamics = DynamicsVariant::coupled;
    else if (v == "thesis")
      m.dynamics = DynamicsVariant::thesis;
    else if (v == "thesis_simplified")
      m.dynamics = DynamicsVariant::thesis_simplified;
    else
      rd.fail("dynamics", "expected 'coupled', 'thesis' or 'thesis_simplified', got '" + v + "'");
  }
  if (root["singularity_tolerance"])
    m.singularity_tolerance = rd.number(root["singularity_tolerance"], "singularity_tolerance");
  validate_model(m, source);
  return m;
}

Model load_model(const std::string& path) { return model_from_yaml(read_input_file(path, "robot file"), path); }

std::string model_to_yaml(const Model& m) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  auto vec = [&](const Vector5& v) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 5; ++i) out << v[i];
    out << YAML::EndSeq;
  };
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << m.name;
  const Geometry& g = m.geometry;
  out << YAML::Key << "geometry" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "a" << YAML::Value << g.a << YAML::Key << "b" << YAML::Value << g.b;
  out << YAML::Key << "e" << YAML::Value << g.e << YAML::Key << "u" << YAML::Value << g.u;
  out << YAML::Key << "d" << YAML::Value << g.d << YAML::Key << "h" << YAML::Value << g.h;
  out << YAML::Key << "r" << YAML::Value << g.r << YAML::Key << "l_a" << YAML::Value << g.l_a;
  out << YAML::Key << "l_b" << YAML::Value << g.l_b << YAML::EndMap;
  const Inertia& in = m.inertia;
  out << YAML::Key << "inertia" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "m_a" << YAML::Value << in.m_a << YAML::Key << "m_b" << YAML::Value << in.m_b;
  out << YAML::Key << "m_p" << YAML::Value << in.m_p << YAML::Key << "m_c" << YAML::Value << in.m_c;
  out << YAML::Key << "I_p" << YAML::Value << in.I_p << YAML::Key << "I_c" << YAML::Value << in.I_c;
  out << YAML::Key << "I_f" << YAML::Value << in.I_f << YAML::EndMap;
  out << YAML::Key << "gravity" << YAML::Value << m.gravity;
  const Limits& L = m.limits;
  out << YAML::Key << "limits" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "q_min" << YAML::Value;
  vec(L.q_min);
  out << YAML::Key << "q_max" << YAML::Value;
  vec(L.q_max);
  out << YAML::Key << "qd_max" << YAML::Value;
  vec(L.qd_max);
  out << YAML::Key << "qdd_max" << YAML::Value;
  vec(L.qdd_max);
  out << YAML::Key << "qddd_max" << YAML::Value;
  vec(L.qddd_max);
  out << YAML::Key << "tau_min" << YAML::Value;
  vec(L.tau_min);
  out << YAML::Key << "tau_max" << YAML::Value;
  vec(L.tau_max);
  out << YAML::Key << "h_min" << YAML::Value << L.h_min;
  out << YAML::Key << "h_max" << YAML::Value << L.h_max << YAML::EndMap;
  out << YAML::Key << "friction" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "viscous" << YAML::Value;
  vec(m.friction.viscous);
  out << YAML::Key << "coulomb" << YAML::Value;
  vec(m.friction.coulomb);
  out << YAML::Key << "coulomb_velocity" << YAML::Value << m.friction.coulomb_velocity << YAML::EndMap;
  out << YAML::Key << "dynamics" << YAML::Value << to_string(m.dynamics);
  out << YAML::Key << "singularity_tolerance" << YAML::Value << m.singularity_tolerance;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace mpm
