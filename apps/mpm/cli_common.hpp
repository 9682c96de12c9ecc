#pragma once
// Helpers shared by the subcommands of `mpm` (main.cpp and the cmd_*.cpp files): the common
// options, argument checks and all-or-nothing output writing.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/io/robot_yaml.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/planning/planner.hpp"

namespace mpm::cli {

using mpm::InputError;

struct Common {
  std::string robot;  // empty: the embedded thesis robot
  bool json = false;
};

// For file and folder options whose empty value means "not given" (the default robot, task, no
// files): an explicit empty string (e.g. an unset shell variable) is bad input, not the default.
inline std::string non_empty(const std::string& s) {
  return s.empty() ? "expected a file name, got an empty string" : std::string();
}

// An output file (`option PATH`) must be creatable: checked before any solve or training, so that a
// bad path costs nothing.
inline void check_out_file(const std::string& path, const std::string& option = "--out") {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(option + " " + path, "is a folder, expected a file name");
  const fs::path parent = fs::absolute(path, ec).parent_path();
  if (ec || !fs::is_directory(parent, ec))
    throw InputError(option + " " + path, "its folder does not exist (" + parent.string() + ")");
  if (::access(parent.c_str(), W_OK) != 0)
    throw InputError(option + " " + path,
                     "its folder " + parent.string() + " is not writable: " + std::strerror(errno));
}

inline void add_common(CLI::App* sub, Common& c, bool uses_robot = true) {
  if (uses_robot)
    sub->add_option("--robot", c.robot, "robot YAML file (default: the embedded thesis robot)")->check(non_empty);
  sub->add_flag("--json", c.json, "print exactly one JSON object on stdout");
}

inline mpm::Model resolve_model(const Common& c) {
  return c.robot.empty() ? mpm::default_model() : mpm::load_model(c.robot);
}

// Finite-value check for numeric options (CLI11 accepts "nan" and "inf" as doubles).
/// A positive, finite number of seconds (--time-limit of plan, pareto and dataset).
inline double parse_seconds(const std::string& text, const std::string& option) {
  double v = 0;
  try {
    size_t used = 0;
    v = std::stod(text, &used);
    if (used != text.size()) v = 0;
  } catch (const std::exception&) {
    v = 0;
  }
  if (!std::isfinite(v) || !(v > 0))
    throw mpm::InputError(option, "must be a positive number of seconds, got '" + text + "'");
  return v;
}

inline void require_finite(const std::vector<double>& v, const std::string& name) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) throw InputError(name + "[" + std::to_string(i) + "]", "value must be finite");
}

inline mpm::Vector5 joints_arg(const std::vector<double>& v, const mpm::Model& model, const std::string& name) {
  require_finite(v, name);
  mpm::Vector5 q;
  for (int i = 0; i < 5; ++i) q[i] = v[i];
  mpm::check_joint_limits(model, q, name);
  return q;
}

inline mpm::BasePose base_arg(const std::vector<double>& v, const std::string& name) {
  require_finite(v, name);
  return {v[0], v[1], v[2]};
}

inline void print(const nlohmann::json& j, bool json, const std::function<void()>& text) {
  if (json)
    std::cout << j.dump(2) << "\n";
  else
    text();
}

inline std::string fmt_vec(const nlohmann::json& a) {
  std::string s = "[";
  for (size_t i = 0; i < a.size(); ++i) {
    if (i) s += ", ";
    s += a[i].is_null() ? "null" : std::to_string(a[i].get<double>());
  }
  return s + "]";
}

// --out DIR must be an existing folder or creatable: checked before any solve, so that a bad
// path costs nothing and leaves nothing behind.
inline void check_out_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path p = fs::absolute(dir, ec);
  if (ec) throw InputError("--out " + dir, ec.message());
  // exists() sets ec for errors other than "not found" (a name too long, a loop of links).
  if (fs::exists(p, ec)) {
    if (!fs::is_directory(p, ec)) throw InputError("--out " + dir, "exists and is not a folder");
    return;
  }
  if (ec) throw InputError("--out " + dir, ec.message());
  for (fs::path a = p.parent_path(); !a.empty(); a = a.parent_path()) {
    if (fs::exists(a, ec)) {
      if (!fs::is_directory(a, ec))
        throw InputError("--out " + dir, "cannot create the folder: " + a.string() + " is not a folder");
      return;
    }
    if (a == a.parent_path()) break;
  }
}

// Creates DIR and writes the files; nothing is left behind if any step fails.
inline void write_outputs(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // The folders this call creates, deepest first: removed again (each only if empty) on failure.
  std::vector<fs::path> created;
  for (fs::path a = fs::absolute(dir, ec); !ec && !a.empty() && !fs::exists(a, ec) && !ec; a = a.parent_path()) {
    created.push_back(a);
    if (a == a.parent_path()) break;
  }
  auto remove_created = [&] {
    for (const fs::path& a : created) fs::remove(a, ec);
  };
  if (!created.empty() && !fs::create_directories(dir, ec) && !fs::is_directory(dir, ec)) {
    const std::string reason = ec ? ec.message() : "not created";
    remove_created();
    throw InputError("--out " + dir, "cannot create the folder: " + reason);
  }
  std::vector<std::pair<std::string, std::string>> paths;
  paths.reserve(files.size());
  for (const auto& [name, text] : files) paths.emplace_back((fs::path(dir) / name).string(), text);
  try {
    mpm::write_files_atomic(paths);
  } catch (...) {
    remove_created();
    throw;
  }
}

/// The human summary of a plan result (mpm plan, mpm online without --json).
inline void print_plan_summary(const mpm::planning::PlanResult& r) {
  std::cout << "status:        " << r.status << (r.message.empty() ? "" : " (" + r.message + ")") << "\n"
            << "solver:        " << r.solver << ", " << r.discretisation
            << ", N = " << (r.knots.empty() ? 0 : r.knots.size() - 1) << "\n"
            << "duration:      " << r.duration << " s" << (r.duration_at_max ? " (capped: every h at h_max)" : "")
            << "\n"
            << "objective:     " << r.objective.total << " (time " << r.objective.time << ", energy "
            << r.objective.energy << ", kinetic " << r.objective.kinetic << ", singularity " << r.objective.singularity
            << ")\n"
            << "max violation: " << r.max_violation << (r.worst_violation.empty() ? "" : " (" + r.worst_violation + ")")
            << "; at the knots " << r.max_violation_knots << "\n"
            << "solve time:    " << r.solve_time_ms << " ms, " << r.outer_iterations << " outer / "
            << r.inner_iterations << " inner iterations\n"
            << "binding:       ";
  if (r.binding.empty()) std::cout << "none";
  for (size_t i = 0; i < r.binding.size(); ++i)
    std::cout << (i ? ", " : "") << r.binding[i].name << " (" << r.binding[i].knots << ")";
  std::cout << "\n";
}

/// A subcommand defined outside main.cpp: its parsed CLI11 app and what runs it (the exit code).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// Registered by main.cpp; each adds its subcommands to `app` (after main's own).
void add_nefik_command(CLI::App& app, std::vector<Command>& out);    // cmd_nefik.cpp: mpm nefik
void add_dataset_command(CLI::App& app, std::vector<Command>& out);  // cmd_dataset.cpp: mpm dataset
void add_online_commands(CLI::App& app, std::vector<Command>& out);  // cmd_online.cpp: mpm train, mpm online

}  // namespace mpm::cli
