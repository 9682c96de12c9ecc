// Task files (YAML), format in docs/task-file.md. Strict like robot files (yaml_reader.hpp):
// unknown, duplicate and missing keys, wrong types, NaN/inf, wrong lengths and out-of-range
// values are InputErrors naming `source: key.path` and the reason. The checks that need the
// robot are planning::validate_task.
#include "mpm/io/task_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "mpm/io/json.hpp"
#include "yaml_reader.hpp"

namespace mpm {
namespace {

using io_detail::Reader;
using planning::Goal;
using planning::Task;
using planning::ViaPoint;

constexpr int kMaxIterations = 100000000;  // upper bound on solver.max_iterations

void read_start(const Reader& rd, const YAML::Node& n, Task& t) {
  rd.check_keys(n, "start", {"q", "qd", "qdd", "base"});
  t.start_q = rd.vector5(rd.require(n, "start", "q"), "start.q");
  if (n["qd"]) t.start_qd = rd.vector5(n["qd"], "start.qd");
  if (n["qdd"]) t.start_qdd = rd.vector5(n["qdd"], "start.qdd");
  if (n["base"]) {
    const Vector3 b = rd.vector<3>(n["base"], "start.base", "[xm, ym, phim]");
    t.start_base = BasePose{b[0], b[1], b[2]};
  }
}

void read_goal(const Reader& rd, const YAML::Node& n, Task& t) {
  rd.check_keys(n, "goal", {"q", "pose", "qdd"});
  const bool has_q = static_cast<bool>(n["q"]), has_pose = static_cast<bool>(n["pose"]);
  if (has_q && has_pose) rd.fail("goal", "give exactly one of q or pose, not both");
  if (!has_q && !has_pose) rd.fail("goal", "missing required key: exactly one of q or pose");
  if (has_q) {
    t.goal.kind = Goal::Kind::joints;
    t.goal.q = rd.vector5(n["q"], "goal.q");
  } else {
    t.goal.kind = Goal::Kind::pose;
    t.goal.pose = rd.vector<4>(n["pose"], "goal.pose", "[x, y, z, phi]");
  }
  if (n["qdd"]) t.goal.qdd = rd.vector5(n["qdd"], "goal.qdd");
}

ViaPoint read_via(const Reader& rd, const YAML::Node& n, const std::string& path) {
  rd.check_keys(n, path, {"position", "pose", "q", "time", "knot"});
  const int kinds = (n["position"] ? 1 : 0) + (n["pose"] ? 1 : 0) + (n["q"] ? 1 : 0);
  if (kinds > 1) rd.fail(path, "give exactly one of position, pose or q, not several");
  if (kinds == 0) rd.fail(path, "missing required key: exactly one of position, pose or q");
  ViaPoint v;
  if (n["position"]) {
    v.kind = ViaPoint::Kind::position;
    v.pose.head<3>() = rd.vector<3>(n["position"], path + ".position", "[x, y, z]");
  } else if (n["pose"]) {
    v.kind = ViaPoint::Kind::pose;
    v.pose = rd.vector<4>(n["pose"], path + ".pose", "[x, y, z, phi]");
  } else {
    v.kind = ViaPoint::Kind::joints;
    v.q = rd.vector5(n["q"], path + ".q");
  }
  if (n["time"]) {
    v.time = rd.number(n["time"], path + ".time");
    if (!(v.time > 0)) rd.fail(path + ".time", "must be positive, got '" + n["time"].Scalar() + "'");
  }
  // The range 1..N-1 is checked by validate_task (N may come later in the file).
  if (n["knot"]) v.knot = rd.integer(n["knot"], path + ".knot", 1, planning::kMaxIntervals - 1);
  return v;
}

void read_weights(const Reader& rd, const YAML::Node& n, Task& t) {
  rd.check_keys(n, "weights", {"U", "w_t", "Q", "delta"});
  auto scalar = [&](const YAML::Node& v, const std::string& key) {
    const double x = rd.number(v, key);
    if (x < 0) rd.fail(key, "weight must be >= 0, got '" + v.Scalar() + "'");
    return x;
  };
  // A number (broadcast to the five joints) or a list of 5.
  auto diagonal = [&](const YAML::Node& v, const std::string& key) -> Vector5 {
    if (v.IsScalar()) return Vector5::Constant(scalar(v, key));
    const Vector5 d = rd.scalar_or_vector5(v, key);
    for (int i = 0; i < 5; ++i)
      if (d[i] < 0) rd.fail(key + "[" + std::to_string(i) + "]", "weight must be >= 0, got " + std::to_string(d[i]));
    return d;
  };
  planning::Weights& w = t.weights;
  if (n["U"]) w.U = diagonal(n["U"], "weights.U");
  if (n["w_t"]) w.w_t = scalar(n["w_t"], "weights.w_t");
  if (n["Q"]) w.Q = diagonal(n["Q"], "weights.Q");
  if (n["delta"]) w.delta = scalar(n["delta"], "weights.delta");
  // Unset weights keep their defaults (U = 1, w_t = 1), so only an explicit choice gets here.
  if ((w.U.array() == 0).all() && w.w_t == 0 && (w.Q.array() == 0).all() && w.delta == 0)
    rd.fail("weights", "the cost is identically zero (U, w_t, Q and delta are all 0)");
}

void read_limits(const Reader& rd, const YAML::Node& n, Task& t) {
  rd.check_keys(n, "limits",
                {"q_min", "q_max", "qd_max", "qdd_max", "qddd_max", "tau_min", "tau_max", "h_min", "h_max"});
  planning::LimitOverrides& o = t.limits;
  auto vec = [&](const char* k, std::optional<Vector5>& out) {
    if (n[k]) out = rd.vector5(n[k], std::string("limits.") + k);
  };
  vec("q_min", o.q_min);
  vec("q_max", o.q_max);
  vec("qd_max", o.qd_max);
  vec("qdd_max", o.qdd_max);
  vec("qddd_max", o.qddd_max);
  vec("tau_min", o.tau_min);
  vec("tau_max", o.tau_max);
  if (n["h_min"]) o.h_min = rd.number(n["h_min"], "limits.h_min");
  if (n["h_max"]) o.h_max = rd.number(n["h_max"], "limits.h_max");
  // Pairs given together must not be inverted; a pair completed by the robot's value is checked
  // by validate_task.
  for (int i = 0; i < 5; ++i) {
    const std::string ix = "[" + std::to_string(i) + "]";
    // The same rule as mpm::limits_problem (strict for q and tau), checked here to name this file.
    if (o.q_min && o.q_max && !((*o.q_min)[i] < (*o.q_max)[i]))
      rd.fail("limits.q_min" + ix, "inverted limits: q_min " + std::to_string((*o.q_min)[i]) + " must be < q_max " +
                                       std::to_string((*o.q_max)[i]));
    if (o.tau_min && o.tau_max && !((*o.tau_min)[i] < (*o.tau_max)[i]))
      rd.fail("limits.tau_min" + ix, "inverted limits: tau_min " + std::to_string((*o.tau_min)[i]) +
                                         " must be < tau_max " + std::to_string((*o.tau_max)[i]));
    const std::pair<const std::optional<Vector5>*, const char*> rates[] = {
        {&o.qd_max, "limits.qd_max"}, {&o.qdd_max, "limits.qdd_max"}, {&o.qddd_max, "limits.qddd_max"}};
    for (auto [v, k] : rates)
      if (*v && !((**v)[i] > 0)) rd.fail(std::string(k) + ix, "must be positive, got " + std::to_string((**v)[i]));
  }
  if (o.h_min && !(*o.h_min > 0)) rd.fail("limits.h_min", "must be positive, got " + std::to_string(*o.h_min));
  if (o.h_max && !(*o.h_max > 0)) rd.fail("limits.h_max", "must be positive, got " + std::to_string(*o.h_max));
  if (o.h_min && o.h_max && *o.h_min > *o.h_max)
    rd.fail("limits.h_min",
            "inverted limits: h_min " + std::to_string(*o.h_min) + " must be <= h_max " + std::to_string(*o.h_max));
}

void read_solver(const Reader& rd, const YAML::Node& n, Task& t) {
  rd.check_keys(n, "solver", {"name", "tolerance", "max_iterations", "time_limit", "verbose", "dense_refinements"});
  planning::SolverOptions& s = t.solver;
  if (n["name"]) {
    s.solver = rd.string(n["name"], "solver.name");
    if (!planning::is_solver_name(s.solver)) {
      std::string list;
      for (const char* name : planning::kSolverNames) list += (list.empty() ? "" : ", ") + std::string(name);
      rd.fail("solver.name", "unknown solver '" + s.solver + "' (expected one of: " + list + ")");
    }
  }
  if (n["tolerance"]) {
    s.tolerance = rd.number(n["tolerance"], "solver.tolerance");
    if (!(s.tolerance > 0)) rd.fail("solver.tolerance", "must be positive, got '" + n["tolerance"].Scalar() + "'");
  }
  if (n["max_iterations"])
    s.max_iterations = rd.integer(n["max_iterations"], "solver.max_iterations", 1, kMaxIterations);
  if (n["time_limit"]) {
    s.time_limit = rd.number(n["time_limit"], "solver.time_limit");
    if (!(s.time_limit > 0)) rd.fail("solver.time_limit", "must be positive, got '" + n["time_limit"].Scalar() + "'");
  }
  if (n["verbose"]) s.verbose = rd.boolean(n["verbose"], "solver.verbose");
  if (n["dense_refinements"])
    s.dense_refinements = rd.integer(n["dense_refinements"], "solver.dense_refinements", 0, 100);
}

}  // namespace

planning::Task task_from_yaml(const std::string& text, const std::string& source) {
  Reader rd(source);
  const YAML::Node root = rd.single_document(text, "task");
  if (!root.IsMap()) rd.fail("", "expected a mapping of keys (name, robot, start, goal, ...)");
  rd.check_keys(root, "",
                {"name", "robot", "start", "goal", "via_points", "weights", "N", "discretisation", "limits",
                 "manipulability_min", "solver"});
  Task t;
  if (root["name"]) t.name = rd.text(root["name"], "name");
  if (root["robot"]) {
    t.robot = rd.text(root["robot"], "robot");
    if (t.robot.empty()) rd.fail("robot", "expected a file name, got an empty string");
  }
  read_start(rd, rd.require(root, "", "start"), t);
  read_goal(rd, rd.require(root, "", "goal"), t);
  if (const YAML::Node v = root["via_points"]) {
    if (!v.IsSequence()) rd.fail("via_points", "expected a list of via-points");
    for (std::size_t i = 0; i < v.size(); ++i)
      t.via_points.push_back(read_via(rd, v[i], "via_points[" + std::to_string(i) + "]"));
  }
  if (root["weights"]) read_weights(rd, root["weights"], t);
  if (root["N"]) t.N = rd.integer(root["N"], "N", 2, planning::kMaxIntervals);
  if (root["discretisation"]) {
    const std::string d = rd.string(root["discretisation"], "discretisation");
    const auto parsed = planning::discretisation_from_string(d);
    if (!parsed)
      rd.fail("discretisation",
              "expected 'piecewise_linear', 'piecewise_constant' or 'adams_bashforth', got '" + d + "'");
    t.discretisation = *parsed;
  }
  if (root["limits"]) read_limits(rd, root["limits"], t);
  if (root["manipulability_min"]) {
    t.manipulability_min = rd.number(root["manipulability_min"], "manipulability_min");
    if (t.manipulability_min < 0)
      rd.fail("manipulability_min", "must be >= 0, got '" + root["manipulability_min"].Scalar() + "'");
  }
  if (root["solver"]) read_solver(rd, root["solver"], t);
  return t;
}

planning::Task load_task(const std::string& path) {
  namespace fs = std::filesystem;
  planning::Task t = task_from_yaml(read_input_file(path, "task file"), path);
  if (t.name.empty()) t.name = path;
  if (!t.robot.empty() && fs::path(t.robot).is_relative())
    t.robot = (fs::path(path).parent_path() / t.robot).lexically_normal().string();
  return t;
}

std::string task_to_yaml(const planning::Task& t) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  auto seq = [&](const auto& v) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < static_cast<int>(v.size()); ++i) out << v[i];
    out << YAML::EndSeq;
  };
  auto key = [&](const char* k) -> YAML::Emitter& { return out << YAML::Key << k << YAML::Value; };
  out << YAML::BeginMap;
  if (!t.name.empty()) key("name") << t.name;
  if (!t.robot.empty()) key("robot") << t.robot;
  key("start") << YAML::BeginMap;
  key("q");
  seq(t.start_q);
  key("qd");
  seq(t.start_qd);
  key("qdd");
  seq(t.start_qdd);
  key("base");
  seq(Vector3(t.start_base.x, t.start_base.y, t.start_base.phi));
  out << YAML::EndMap;
  key("goal") << YAML::BeginMap;
  if (t.goal.kind == Goal::Kind::joints) {
    key("q");
    seq(t.goal.q);
  } else {
    key("pose");
    seq(t.goal.pose);
  }
  key("qdd");
  seq(t.goal.qdd);
  out << YAML::EndMap;
  if (!t.via_points.empty()) {
    key("via_points") << YAML::BeginSeq;
    for (const ViaPoint& v : t.via_points) {
      out << YAML::BeginMap;
      switch (v.kind) {
        case ViaPoint::Kind::position:
          key("position");
          seq(Vector3(v.pose.head<3>()));
          break;
        case ViaPoint::Kind::pose:
          key("pose");
          seq(v.pose);
          break;
        case ViaPoint::Kind::joints:
          key("q");
          seq(v.q);
          break;
      }
      if (v.timed()) key("time") << v.time;
      if (v.knot != -1) key("knot") << v.knot;
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  key("weights") << YAML::BeginMap;
  key("U");
  seq(t.weights.U);
  key("w_t") << t.weights.w_t;
  key("Q");
  seq(t.weights.Q);
  key("delta") << t.weights.delta;
  out << YAML::EndMap;
  key("N") << t.N;
  key("discretisation") << planning::to_string(t.discretisation);
  const planning::LimitOverrides& o = t.limits;
  if (o.q_min || o.q_max || o.qd_max || o.qdd_max || o.qddd_max || o.tau_min || o.tau_max || o.h_min || o.h_max) {
    key("limits") << YAML::BeginMap;
    const std::pair<const char*, const std::optional<Vector5>*> vecs[] = {
        {"q_min", &o.q_min},       {"q_max", &o.q_max},     {"qd_max", &o.qd_max},  {"qdd_max", &o.qdd_max},
        {"qddd_max", &o.qddd_max}, {"tau_min", &o.tau_min}, {"tau_max", &o.tau_max}};
    for (auto [k, v] : vecs)
      if (*v) {
        key(k);
        seq(**v);
      }
    if (o.h_min) key("h_min") << *o.h_min;
    if (o.h_max) key("h_max") << *o.h_max;
    out << YAML::EndMap;
  }
  key("manipulability_min") << t.manipulability_min;
  key("solver") << YAML::BeginMap;
  key("name") << t.solver.solver;
  key("tolerance") << t.solver.tolerance;
  key("max_iterations") << t.solver.max_iterations;
  key("time_limit") << t.solver.time_limit;
  key("verbose") << t.solver.verbose;
  key("dense_refinements") << t.solver.dense_refinements;
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace mpm
