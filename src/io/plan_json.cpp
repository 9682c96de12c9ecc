// JSON and CSV forms of plan results and of the Pareto front (SPEC §7 names).
#include "mpm/io/plan_json.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>

#include "mpm/io/json.hpp"
#include "mpm/model/model.hpp"

namespace mpm {
namespace {

using nlohmann::json;
using planning::Knot;
using planning::PlanResult;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json knot_to_json(const Knot& k) {
  json j;
  j["t"] = json_number(k.t);
  j["h"] = json_number(k.h);
  j["q"] = json_vector(k.q);
  j["qd"] = json_vector(k.qd);
  j["qdd"] = json_vector(k.qdd);
  j["tau"] = json_vector(k.tau);
  j["base"] = json::array({json_number(k.base.x), json_number(k.base.y), json_number(k.base.phi)});
  j["pose"] = json_vector(k.pose);
  return j;
}

// ---- reader ------------------------------------------------------------------------------------

// Field paths in messages: "objective.total", "knots[3].q", "history[0].penalty".
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& reason) const {
    throw InputError(source_ + (field.empty() ? "" : ": " + field), reason);
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  const json& member(const json& obj, const std::string& path, const std::string& key) const {
    const auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }

  const json& object(const json& obj, const std::string& path, const std::string& key) const {
    const json& v = member(obj, path, key);
    if (!v.is_object()) fail(join(path, key), "expected an object, got " + type_of(v));
    return v;
  }

  // A number, or null for a non-finite value (written so by json_number).
  double number(const json& v, const std::string& field) const {
    if (v.is_null()) return kNaN;
    if (!v.is_number()) fail(field, "expected a number, got " + type_of(v));
    return v.get<double>();
  }
  double number(const json& obj, const std::string& path, const std::string& key) const {
    return number(member(obj, path, key), join(path, key));
  }
  double optional_number(const json& obj, const std::string& path, const std::string& key, double fallback) const {
    return obj.contains(key) ? number(obj, path, key) : fallback;
  }

  int integer(const json& obj, const std::string& path, const std::string& key) const {
    const json& v = member(obj, path, key);
    if (!v.is_number_integer()) fail(join(path, key), "expected an integer, got " + type_of(v));
    const auto i = v.get<long long>();
    if (i < 0 || i > std::numeric_limits<int>::max())
      fail(join(path, key), "expected a non-negative integer, got " + std::to_string(i));
    return static_cast<int>(i);
  }

  std::string string(const json& obj, const std::string& path, const std::string& key) const {
    const json& v = member(obj, path, key);
    if (!v.is_string()) fail(join(path, key), "expected a string, got " + type_of(v));
    return v.get<std::string>();
  }
  std::string optional_string(const json& obj, const std::string& path, const std::string& key) const {
    return obj.contains(key) ? string(obj, path, key) : std::string();
  }

  template <int Size>
  Eigen::Matrix<double, Size, 1> vector(const json& obj, const std::string& path, const std::string& key) const {
    const json& v = member(obj, path, key);
    const std::string field = join(path, key);
    if (!v.is_array() || v.size() != static_cast<size_t>(Size))
      fail(field, "expected an array of " + std::to_string(Size) + " numbers, got " +
                      (v.is_array() ? "an array of " + std::to_string(v.size()) : type_of(v)));
    Eigen::Matrix<double, Size, 1> out;
    for (int i = 0; i < Size; ++i) out[i] = number(v[i], field + "[" + std::to_string(i) + "]");
    return out;
  }

  const json& array(const json& obj, const std::string& path, const std::string& key) const {
    const json& v = member(obj, path, key);
    if (!v.is_array()) fail(join(path, key), "expected an array, got " + type_of(v));
    return v;
  }

  static std::string type_of(const json& v) {
    switch (v.type()) {
      case json::value_t::null: return "null";
      case json::value_t::boolean: return "a boolean";
      case json::value_t::string: return "a string";
      case json::value_t::array: return "an array";
      case json::value_t::object: return "an object";
      default: return v.is_number() ? "a number" : "a value of another type";
    }
  }

 private:
  std::string source_;
};

// %.17g: enough digits to read back the same double; non-finite as nan/inf.
void append_number(std::string& s, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  s += buf;
}

void append_row(std::string& s, const Knot& k) {
  const double head[] = {k.t, k.h};
  bool first = true;
  auto put = [&](double v) {
    if (!first) s += ',';
    first = false;
    append_number(s, v);
  };
  for (double v : head) put(v);
  for (const Vector5* v : {&k.q, &k.qd, &k.qdd, &k.tau})
    for (int i = 0; i < 5; ++i) put((*v)[i]);
  put(k.base.x);
  put(k.base.y);
  put(k.base.phi);
  for (int i = 0; i < 4; ++i) put(k.pose[i]);
  s += '\n';
}

std::string rows_csv(const std::vector<Knot>& knots) {
  std::string s = plan_csv_header();
  s.reserve(s.size() + knots.size() * 600);
  for (const Knot& k : knots) append_row(s, k);
  return s;
}

}  // namespace

json plan_result_to_json(const PlanResult& r) {
  json j;
  j["status"] = r.status;
  j["message"] = r.message;
  j["solver"] = r.solver;
  j["discretisation"] = r.discretisation;
  j["duration"] = json_number(r.duration);
  j["duration_at_max"] = r.duration_at_max;
  j["objective"] = {{"total", json_number(r.objective.total)},
                    {"time", json_number(r.objective.time)},
                    {"energy", json_number(r.objective.energy)},
                    {"kinetic", json_number(r.objective.kinetic)},
                    {"singularity", json_number(r.objective.singularity)}};
  j["max_violation"] = json_number(r.max_violation);
  j["worst_violation"] = r.worst_violation;
  j["max_violation_knots"] = json_number(r.max_violation_knots);
  j["iterations"] = {{"outer", r.outer_iterations}, {"inner", r.inner_iterations}};
  j["solve_time_ms"] = json_number(r.solve_time_ms);
  j["dense_refinements"] = r.dense_refinements;
  json binding = json::array();
  for (const auto& b : r.binding) binding.push_back({{"name", b.name}, {"knots", b.knots}});
  j["binding"] = std::move(binding);
  json knots = json::array();
  for (const Knot& k : r.knots) knots.push_back(knot_to_json(k));
  j["knots"] = std::move(knots);
  json history = json::array();
  for (const auto& h : r.history)
    history.push_back({{"outer", h.outer},
                       {"inner", h.inner},
                       {"objective", json_number(h.objective)},
                       {"feasibility", json_number(h.feasibility)},
                       {"stationarity", json_number(h.stationarity)},
                       {"complementarity", json_number(h.complementarity)},
                       {"penalty", json_number(h.penalty)}});
  j["history"] = std::move(history);
  return j;
}

PlanResult plan_result_from_json(const json& j, const std::string& source) {
  const Reader rd(source);
  if (!j.is_object()) rd.fail("", "expected a plan result object, got " + Reader::type_of(j));
  PlanResult r;
  r.status = rd.string(j, "", "status");
  if (r.status.empty()) rd.fail("status", "must not be empty");
  r.message = rd.optional_string(j, "", "message");
  r.solver = rd.optional_string(j, "", "solver");
  r.discretisation = rd.optional_string(j, "", "discretisation");
  r.duration = rd.number(j, "", "duration");
  if (j.contains("duration_at_max")) {
    if (!j["duration_at_max"].is_boolean())
      rd.fail("duration_at_max", "expected a boolean, got " + Reader::type_of(j["duration_at_max"]));
    r.duration_at_max = j["duration_at_max"].get<bool>();
  }
  const json& obj = rd.object(j, "", "objective");
  r.objective.total = rd.number(obj, "objective", "total");
  r.objective.time = rd.number(obj, "objective", "time");
  r.objective.energy = rd.number(obj, "objective", "energy");
  r.objective.kinetic = rd.number(obj, "objective", "kinetic");
  r.objective.singularity = rd.number(obj, "objective", "singularity");
  r.max_violation = rd.number(j, "", "max_violation");
  r.worst_violation = rd.optional_string(j, "", "worst_violation");
  r.max_violation_knots = rd.optional_number(j, "", "max_violation_knots", kNaN);
  const json& it = rd.object(j, "", "iterations");
  r.outer_iterations = rd.integer(it, "iterations", "outer");
  r.inner_iterations = rd.integer(it, "iterations", "inner");
  r.solve_time_ms = rd.number(j, "", "solve_time_ms");
  if (j.contains("dense_refinements")) r.dense_refinements = rd.integer(j, "", "dense_refinements");

  if (j.contains("binding")) {
    const json& b = rd.array(j, "", "binding");
    for (size_t i = 0; i < b.size(); ++i) {
      const std::string path = "binding[" + std::to_string(i) + "]";
      if (!b[i].is_object()) rd.fail(path, "expected an object, got " + Reader::type_of(b[i]));
      r.binding.push_back({rd.string(b[i], path, "name"), rd.integer(b[i], path, "knots")});
    }
  }

  const json& knots = rd.array(j, "", "knots");
  r.knots.reserve(knots.size());
  double t_prev = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < knots.size(); ++i) {
    const std::string path = "knots[" + std::to_string(i) + "]";
    const json& kj = knots[i];
    if (!kj.is_object()) rd.fail(path, "expected an object, got " + Reader::type_of(kj));
    Knot k;
    k.t = rd.number(kj, path, "t");
    k.h = rd.number(kj, path, "h");
    k.q = rd.vector<5>(kj, path, "q");
    k.qd = rd.vector<5>(kj, path, "qd");
    k.qdd = rd.vector<5>(kj, path, "qdd");
    k.tau = rd.vector<5>(kj, path, "tau");
    const Vector3 base = rd.vector<3>(kj, path, "base");
    k.base = {base[0], base[1], base[2]};
    k.pose = rd.vector<4>(kj, path, "pose");
    // Structure of the time grid (NaN-tolerant: a numerical_error result may hold NaNs).
    if (k.h < 0) rd.fail(path + ".h", "must be >= 0, got " + std::to_string(k.h));
    if (k.t < t_prev) rd.fail(path + ".t", "times must not decrease");
    if (std::isfinite(k.t)) t_prev = k.t;
    r.knots.push_back(k);
  }

  if (j.contains("history")) {
    const json& h = rd.array(j, "", "history");
    for (size_t i = 0; i < h.size(); ++i) {
      const std::string path = "history[" + std::to_string(i) + "]";
      if (!h[i].is_object()) rd.fail(path, "expected an object, got " + Reader::type_of(h[i]));
      optim::IterationLog l;
      l.outer = rd.integer(h[i], path, "outer");
      l.inner = rd.integer(h[i], path, "inner");
      l.objective = rd.number(h[i], path, "objective");
      l.feasibility = rd.number(h[i], path, "feasibility");
      l.stationarity = rd.number(h[i], path, "stationarity");
      l.complementarity = rd.number(h[i], path, "complementarity");
      l.penalty = rd.number(h[i], path, "penalty");
      r.history.push_back(l);
    }
  }
  return r;
}

std::string plan_csv_header() {
  std::string s = "t,h";
  for (const char* group : {"q", "qd", "qdd", "tau"})
    for (int i = 0; i < 5; ++i) s += std::string(",") + group + "_" + kJointNames[i];
  s += ",x_m,y_m,phi_m,x,y,z,phi\n";
  return s;
}

std::string knots_csv(const PlanResult& result) { return rows_csv(result.knots); }

std::string samples_csv(const std::vector<Knot>& samples) { return rows_csv(samples); }

double pareto_min_time(const std::vector<planning::ParetoPoint>& points) {
  for (const auto& p : points)
    if (p.weight_time == 1 && p.result.objective.time > 0) return p.duration / p.result.objective.time;
  return kNaN;
}

double pareto_min_energy(const std::vector<planning::ParetoPoint>& points) {
  for (const auto& p : points)
    if (p.weight_energy == 1 && p.result.objective.energy > 0) return p.energy / p.result.objective.energy;
  return kNaN;
}

json pareto_to_json(const std::vector<planning::ParetoPoint>& points) {
  json arr = json::array();
  for (const auto& p : points)
    arr.push_back({{"weight_time", json_number(p.weight_time)},
                   {"weight_energy", json_number(p.weight_energy)},
                   {"duration", json_number(p.duration)},
                   {"energy", json_number(p.energy)},
                   {"status", p.status},
                   {"message", p.result.message},
                   {"max_violation", json_number(p.result.max_violation)}});
  json j;
  j["points"] = std::move(arr);
  j["min_time"] = json_number(pareto_min_time(points));
  j["min_energy"] = json_number(pareto_min_energy(points));
  return j;
}

std::string pareto_csv(const std::vector<planning::ParetoPoint>& points) {
  std::string s = "weight_time,weight_energy,duration,energy,status,max_violation\n";
  for (const auto& p : points) {
    append_number(s, p.weight_time);
    s += ',';
    append_number(s, p.weight_energy);
    s += ',';
    append_number(s, p.duration);
    s += ',';
    append_number(s, p.energy);
    s += ',' + p.status + ',';
    append_number(s, p.result.max_violation);
    s += '\n';
  }
  return s;
}

void write_files_atomic(const std::vector<std::pair<std::string, std::string>>& files,
                        const std::function<void(size_t)>& before_rename) {
  namespace fs = std::filesystem;
  // Targets that write_file_atomic refuses (a folder, a device) fail before any file is replaced.
  for (const auto& f : files) {
    std::error_code ec;
    const fs::file_status st = fs::status(f.first, ec);
    if (fs::exists(st) && !fs::is_regular_file(st))
      throw InputError(f.first,
                       fs::is_directory(st) ? "is a folder, expected a file name" : "exists and is not a regular file");
  }
  // Three phases: every file is written to a temporary next to its target first (where a full
  // disk or a size limit fails); every existing target gets a second name (a hard link, else a
  // copy), so that it can be put back; then the temporaries are renamed into place. A failure in
  // any phase leaves every target as it was, an earlier run's files included.
  std::random_device rd;
  std::vector<fs::path> temps, backups(files.size());
  auto remove_all = [](const std::vector<fs::path>& paths) {
    for (const fs::path& p : paths) {
      std::error_code ec;
      if (!p.empty()) fs::remove(p, ec);
    }
  };
  for (const auto& [path, text] : files) {
    const fs::path target(path);
    temps.push_back(target.parent_path() / (target.filename().string() + ".tmp" + std::to_string(rd())));
    std::ofstream out(temps.back(), std::ios::binary);
    if (!out) {
      remove_all(temps);
      throw InputError(path, "cannot create file");
    }
    out << text;
    out.flush();
    if (!out) {
      out.close();
      remove_all(temps);
      throw InputError(path, "write failed");
    }
  }
  for (size_t i = 0; i < files.size(); ++i) {
    const fs::path target(files[i].first);
    std::error_code ec;
    if (!fs::exists(target, ec)) continue;
    backups[i] = target.parent_path() / (target.filename().string() + ".old" + std::to_string(rd()));
    fs::create_hard_link(target, backups[i], ec);
    if (ec) fs::copy_file(target, backups[i], ec);
    if (ec) {
      const std::string reason = ec.message();
      remove_all(temps);
      remove_all(backups);
      throw InputError(files[i].first, "cannot keep the previous file while replacing it: " + reason);
    }
  }
  for (size_t i = 0; i < files.size(); ++i) {
    if (before_rename) before_rename(i);
    std::error_code ec;
    fs::rename(temps[i], files[i].first, ec);
    if (!ec) continue;
    // A rename within one folder fails only if the folder changed under us: put back what the
    // earlier renames replaced (or remove what they created), then report.
    std::string reason = ec.message();
    for (size_t j = 0; j < i; ++j) {
      std::error_code restore;
      if (!backups[j].empty())
        fs::rename(backups[j], files[j].first, restore);
      else
        fs::remove(files[j].first, restore);
      if (restore) reason += "; and " + files[j].first + " could not be restored: " + restore.message();
    }
    remove_all(std::vector<fs::path>(temps.begin() + static_cast<std::ptrdiff_t>(i), temps.end()));
    remove_all(std::vector<fs::path>(backups.begin() + static_cast<std::ptrdiff_t>(i), backups.end()));
    throw InputError(files[i].first, "cannot rename temporary file: " + reason);
  }
  remove_all(backups);
}

}  // namespace mpm
