// Datasets of offline-optimal trajectories (SPEC §6, issue 8; docs/dataset.md): sampling of
// start/goal pairs, the parallel solve, the JSON Lines file, resume and shard merging.
#include "mpm/planning/dataset.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <climits>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/model/model.hpp"

namespace mpm::planning {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

namespace {

using nlohmann::json;

constexpr const char* kFormat = "mpmplan-dataset";
constexpr int kVersion = 1;
constexpr double kSampleMargin = 0.05;  // rad inside each joint limit (as tests/test_planner.cpp)
// Candidate pairs per record before it is stored as "rejected"; a box where most pairs are
// unassemblable or cannot be held at rest is a bad box, not something to loop on forever.
constexpr int kMaxRedraws = 1000;

// A uniform in [0, 1) from the top 53 bits: the same on every platform, unlike
// std::uniform_real_distribution whose algorithm the standard leaves to the library.
double unit_uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

json weights_json(const Weights& w) {
  return {
      {"U", json_vector(w.U)}, {"w_t", json_number(w.w_t)}, {"Q", json_vector(w.Q)}, {"delta", json_number(w.delta)}};
}

json options_json(const DatasetOptions& o) {
  return {{"count", o.count},
          {"seed", o.seed},
          {"N", o.N},
          {"discretisation", to_string(o.discretisation)},
          {"weights", weights_json(o.weights)},
          {"solver",
           {{"name", o.solver.solver},
            {"tolerance", json_number(o.solver.tolerance)},
            {"max_iterations", o.solver.max_iterations},
            {"time_limit", json_number(o.solver.time_limit)},
            {"dense_refinements", o.solver.dense_refinements}}},
          {"sample_min", json_vector(o.sample_min)},
          {"sample_max", json_vector(o.sample_max)},
          {"shard", {{"index", o.shard_index}, {"count", o.shard_count}}}};
}

json header_json(const std::string& digest, const DatasetOptions& resolved) {
  return {{"format", kFormat}, {"version", kVersion}, {"robot_digest", digest}, {"options", options_json(resolved)}};
}

// ---- reading --------------------------------------------------------------------------------

[[noreturn]] void fail(const std::string& where, const std::string& reason) { throw InputError(where, reason); }

const json& member(const json& j, const std::string& where, const char* key) {
  if (!j.is_object()) fail(where, "expected an object");
  const auto it = j.find(key);
  if (it == j.end()) fail(where + ": " + key, "missing");
  return *it;
}

double number_of(const json& j, const std::string& where, const char* key) {
  const json& v = member(j, where, key);
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) fail(where + ": " + key, "expected a number");
  return v.get<double>();
}

long long integer_of(const json& j, const std::string& where, const char* key) {
  const json& v = member(j, where, key);
  if (!v.is_number_integer()) fail(where + ": " + key, "expected an integer");
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(LLONG_MAX))
    fail(where + ": " + key, "out of range");
  return v.get<long long>();
}

int int_of(const json& j, const std::string& where, const char* key) {
  const long long v = integer_of(j, where, key);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    fail(where + ": " + key, "out of range");
  return static_cast<int>(v);
}

std::string string_of(const json& j, const std::string& where, const char* key) {
  const json& v = member(j, where, key);
  if (!v.is_string()) fail(where + ": " + key, "expected a string");
  return v.get<std::string>();
}

Vector5 vector5_of(const json& j, const std::string& where, const char* key) {
  const json& v = member(j, where, key);
  if (!v.is_array() || v.size() != 5) fail(where + ": " + key, "expected an array of 5 numbers");
  Vector5 out;
  for (int i = 0; i < 5; ++i) {
    if (v[i].is_null())
      out[i] = std::numeric_limits<double>::quiet_NaN();
    else if (v[i].is_number())
      out[i] = v[i].get<double>();
    else
      fail(where + ": " + key, "expected an array of 5 numbers");
  }
  return out;
}

void check_header(const json& h, const std::string& where) {
  if (!h.is_object()) fail(where, "expected the dataset header object");
  if (!h.contains("format") || h["format"] != kFormat)
    fail(where, std::string("not a dataset file (the header's format must be \"") + kFormat + "\")");
  if (int_of(h, where, "version") != kVersion)
    fail(where + ": version",
         "unsupported dataset version " + h["version"].dump() + " (this build reads " + std::to_string(kVersion) + ")");
  string_of(h, where, "robot_digest");
}

// The text of a file as lines; `complete` tells whether the last one ended with '\n'.
std::vector<std::string> file_lines(const std::string& path, bool& last_complete, bool must_exist) {
  last_complete = true;
  std::error_code ec;
  if (!must_exist && !std::filesystem::exists(path, ec)) return {};
  // A dataset may be far larger than a model file (10^7 records at most, kMaxDatasetRecords).
  constexpr std::size_t kMaxDatasetFileBytes = std::size_t{16} << 30;
  const std::string text = read_input_file(path, "the dataset file", kMaxDatasetFileBytes);
  std::vector<std::string> lines;
  size_t begin = 0;
  while (begin < text.size()) {
    const size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      lines.push_back(text.substr(begin));
      last_complete = false;
      break;
    }
    lines.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return lines;
}

json parse_line(const std::string& line, const std::string& where) {
  try {
    return json::parse(line);
  } catch (const json::exception& e) {
    fail(where, std::string("not a JSON object (a damaged or truncated line): ") + e.what());
  }
}

// The options with everything that is not the shard: what the shards of one dataset share.
json without_shard(json header) {
  header["options"].erase("shard");
  return header;
}

}  // namespace

// ---- options and sampling -----------------------------------------------------------------------

DatasetOptions default_dataset_options() {
  DatasetOptions o;
  const Task t = thesis_case(ThesisCase::time_energy, o.N);
  o.weights = t.weights;
  o.solver = t.solver;
  o.discretisation = t.discretisation;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  o.sample_min << -2, -2, nan, nan, nan;
  o.sample_max << 2, 2, nan, nan, nan;
  return o;
}

void check_dataset_options(const DatasetOptions& o) {
  if (o.count < 1) fail("count", "must be at least 1, got " + std::to_string(o.count));
  if (o.count > kMaxDatasetRecords)
    fail("count",
         "at most " + std::to_string(kMaxDatasetRecords) + " records in one dataset, got " + std::to_string(o.count));
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
    fail("shard",
         "expected K/M with 0 <= K < M, got " + std::to_string(o.shard_index) + "/" + std::to_string(o.shard_count));
  if (o.N < 2 || o.N > kMaxIntervals)
    fail("N", "must lie in 2.." + std::to_string(kMaxIntervals) + ", got " + std::to_string(o.N));
  if (o.threads < 0) fail("threads", "must be >= 0 (0: every core), got " + std::to_string(o.threads));
  for (int i = 0; i < 5; ++i)
    if (std::isinf(o.sample_min[i]) || std::isinf(o.sample_max[i]))
      fail("sample_min", std::string("the box of ") + kJointNames[i] + " must be finite (NaN: from the limits)");
  if (!is_solver_name(o.solver.solver)) fail("solver", "unknown solver '" + o.solver.solver + "'");
}

void dataset_sample_box(const Model& model, const DatasetOptions& o, Vector5& lo, Vector5& hi) {
  for (int i = 0; i < 5; ++i) {
    lo[i] = std::isnan(o.sample_min[i]) ? model.limits.q_min[i] + kSampleMargin : o.sample_min[i];
    hi[i] = std::isnan(o.sample_max[i]) ? model.limits.q_max[i] - kSampleMargin : o.sample_max[i];
    if (!std::isfinite(lo[i]) || !std::isfinite(hi[i]) || !(lo[i] <= hi[i]))
      fail(std::string("sample box ") + kJointNames[i],
           "must be a finite interval lo <= hi, got [" + std::to_string(lo[i]) + ", " + std::to_string(hi[i]) + "]");
  }
}

std::uint64_t dataset_pair_seed(std::uint64_t seed, int index, int redraw) {
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ static_cast<std::uint64_t>(static_cast<std::uint32_t>(index)));
  return splitmix64(h ^ (static_cast<std::uint64_t>(static_cast<std::uint32_t>(redraw)) << 32));
}

void dataset_pair(std::uint64_t seed, int index, int redraw, const Vector5& lo, const Vector5& hi, Vector5& start,
                  Vector5& goal) {
  std::mt19937_64 rng(dataset_pair_seed(seed, index, redraw));
  for (int i = 0; i < 5; ++i) start[i] = lo[i] + (hi[i] - lo[i]) * unit_uniform(rng);
  for (int i = 0; i < 5; ++i) goal[i] = lo[i] + (hi[i] - lo[i]) * unit_uniform(rng);
}

std::vector<int> dataset_shard_indices(const DatasetOptions& o) {
  std::vector<int> out;
  for (int i = o.shard_index; i < o.count; i += o.shard_count) out.push_back(i);
  return out;
}

Weights dataset_weights(const std::string& spec) {
  if (spec == "time-energy") return thesis_case(ThesisCase::time_energy).weights;
  if (spec == "time") return thesis_case(ThesisCase::min_time).weights;
  if (spec == "energy") return thesis_case(ThesisCase::min_energy).weights;
  const size_t comma = spec.find(',');
  double wt = 0, wu = 0;
  bool ok = comma != std::string::npos;
  if (ok) {
    try {
      size_t a = 0, b = 0;
      const std::string s1 = spec.substr(0, comma), s2 = spec.substr(comma + 1);
      wt = std::stod(s1, &a);
      wu = std::stod(s2, &b);
      ok = a == s1.size() && b == s2.size();
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok) fail("weights", "expected time-energy, time, energy or W_T,W_U (two numbers), got '" + spec + "'");
  if (!std::isfinite(wt) || !std::isfinite(wu) || wt < 0 || wu < 0 || (wt == 0 && wu == 0))
    fail("weights", "W_T and W_U must be finite, >= 0 and not both 0, got '" + spec + "'");
  Weights w;
  w.w_t = wt;
  w.U = Vector5::Constant(wu);
  return w;
}

// ---- solving --------------------------------------------------------------------------------------

DatasetRecord solve_dataset_record(const Model& model, const DatasetOptions& o, int index) {
  Vector5 lo, hi;
  dataset_sample_box(model, o, lo, hi);
  DatasetRecord rec;
  rec.index = index;
  Task task = thesis_case(ThesisCase::time_energy, o.N);
  task.name = "dataset record " + std::to_string(index);
  task.weights = o.weights;
  task.discretisation = o.discretisation;
  task.solver = o.solver;
  task.solver.verbose = false;
  for (int redraw = 0; redraw <= kMaxRedraws; ++redraw) {
    rec.redraws = redraw;
    dataset_pair(o.seed, index, redraw, lo, hi, rec.start, rec.goal);
    task.start_q = rec.start;
    task.goal.q = rec.goal;
    PlanResult r;
    try {
      validate_task(model, task);
      r = plan(model, task);
    } catch (const InputError&) {
      continue;  // a start or goal the Delta cannot assemble: not a pair of the workspace
    } catch (const std::exception& e) {
      // Not the pair's fault as far as we know: keep it, with what went wrong.
      rec.status = "error";
      rec.message = e.what();
      rec.result = PlanResult();
      rec.result.status = rec.status;
      rec.result.message = rec.message;
      return rec;
    }
    if (r.solver == kInfeasibleTaskSolver) continue;  // start or goal cannot be held at rest
    r.solve_time_ms = 0;  // the only clock-dependent field: records are reproducible byte for byte
    r.history.clear();    // the solver's log: large, and not what a dataset is for
    rec.status = r.status;
    rec.message = r.message;
    rec.result = std::move(r);
    return rec;
  }
  rec.status = "rejected";
  rec.message = "no assemblable pair held within the torque limits in " + std::to_string(kMaxRedraws + 1) +
                " draws (is the sampling box inside the workspace?)";
  rec.result = PlanResult();
  rec.result.status = rec.status;
  rec.result.message = rec.message;
  return rec;
}

Dataset generate_dataset(const Model& model, const DatasetOptions& options,
                         const std::function<void(int, int)>& progress, const std::vector<DatasetRecord>& existing,
                         const std::function<void(const DatasetRecord&)>& on_record) {
  check_dataset_options(options);
  Dataset data;
  data.options = options;
  dataset_sample_box(model, options, data.options.sample_min, data.options.sample_max);
  data.robot_digest = model_digest(model);

  const std::vector<int> indices = dataset_shard_indices(options);
  const int total = static_cast<int>(indices.size());
  // Slot of each index of the shard; records from a resumed run go straight to their slot.
  std::vector<DatasetRecord> slots(indices.size());
  std::vector<char> have(indices.size(), 0);
  auto slot_of = [&](int index) -> int {
    if (index < options.shard_index || index >= options.count ||
        (index - options.shard_index) % options.shard_count != 0)
      return -1;
    return (index - options.shard_index) / options.shard_count;
  };
  int kept = 0;
  for (const DatasetRecord& r : existing) {
    const int s = slot_of(r.index);
    if (s < 0 || have[s]) continue;
    slots[s] = r;
    have[s] = 1;
    ++kept;
  }
  std::vector<int> todo;
  for (int s = 0; s < total; ++s)
    if (!have[s]) todo.push_back(s);
  const int n = static_cast<int>(todo.size());
  if (progress) progress(kept, total);

  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min(threads, n));
  // Work is handed out by an atomic counter; each result lands in its index's slot, so the
  // dataset does not depend on which thread solved what. Finished slots are queued for the
  // calling thread, which alone runs the callbacks (file appends, progress bar).
  std::atomic<int> next{0};
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<int> finished;
  auto work = [&] {
    for (int k = next++; k < n; k = next++) {
      const int s = todo[k];
      slots[s] = solve_dataset_record(model, data.options, indices[s]);
      {
        std::lock_guard<std::mutex> lock(mutex);
        finished.push_back(s);
      }
      cv.notify_one();
    }
  };
  std::vector<std::thread> pool;
  if (n > 0) {
    for (int t = 0; t < threads; ++t) pool.emplace_back(work);
    try {
      for (int done = 0; done < n;) {
        std::deque<int> batch;
        {
          std::unique_lock<std::mutex> lock(mutex);
          cv.wait(lock, [&] { return !finished.empty(); });
          batch.swap(finished);
        }
        for (int s : batch) {
          ++done;
          if (on_record) on_record(slots[s]);
          if (progress) progress(kept + done, total);
        }
      }
    } catch (...) {
      next = n;  // no new records; the ones in flight finish
      for (auto& t : pool) t.join();
      throw;
    }
    for (auto& t : pool) t.join();
  }
  data.records = std::move(slots);
  return data;
}

// ---- JSON ------------------------------------------------------------------------------------------

json dataset_header_json(const Model& model, const DatasetOptions& options) {
  DatasetOptions resolved = options;
  dataset_sample_box(model, options, resolved.sample_min, resolved.sample_max);
  return header_json(model_digest(model), resolved);
}

DatasetOptions dataset_options_from_json(const json& header, const std::string& source) {
  check_header(header, source);
  const std::string where = source + ": options";
  const json& o = member(header, source, "options");
  DatasetOptions out;
  out.count = int_of(o, where, "count");
  const json& seed = member(o, where, "seed");
  if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<long long>() >= 0))
    fail(where + ": seed", "expected a non-negative integer");
  out.seed = seed.get<std::uint64_t>();
  out.N = int_of(o, where, "N");
  const auto d = discretisation_from_string(string_of(o, where, "discretisation"));
  if (!d) fail(where + ": discretisation", "unknown discretisation");
  out.discretisation = *d;
  const json& w = member(o, where, "weights");
  out.weights.U = vector5_of(w, where + ": weights", "U");
  out.weights.w_t = number_of(w, where + ": weights", "w_t");
  out.weights.Q = vector5_of(w, where + ": weights", "Q");
  out.weights.delta = number_of(w, where + ": weights", "delta");
  const json& s = member(o, where, "solver");
  out.solver.solver = string_of(s, where + ": solver", "name");
  out.solver.tolerance = number_of(s, where + ": solver", "tolerance");
  out.solver.max_iterations = int_of(s, where + ": solver", "max_iterations");
  out.solver.time_limit = number_of(s, where + ": solver", "time_limit");
  // Files written before the planner's dense refinement existed (stop 19) were solved without it.
  out.solver.dense_refinements =
      s.contains("dense_refinements") ? int_of(s, where + ": solver", "dense_refinements") : 0;
  out.sample_min = vector5_of(o, where, "sample_min");
  out.sample_max = vector5_of(o, where, "sample_max");
  const json& sh = member(o, where, "shard");
  out.shard_index = int_of(sh, where + ": shard", "index");
  out.shard_count = int_of(sh, where + ": shard", "count");
  try {
    check_dataset_options(out);
  } catch (const InputError& e) {
    fail(where, e.what());
  }
  return out;
}

json dataset_record_to_json(const DatasetRecord& r) {
  return {{"index", r.index},
          {"start", json_vector(r.start)},
          {"goal", json_vector(r.goal)},
          {"status", r.status},
          {"message", r.message},
          {"redraws", r.redraws},
          {"result", plan_result_to_json(r.result)}};
}

DatasetRecord dataset_record_from_json(const json& j, const std::string& source) {
  if (!j.is_object()) fail(source, "expected a record object");
  DatasetRecord r;
  r.index = int_of(j, source, "index");
  if (r.index < 0) fail(source + ": index", "must be >= 0");
  r.start = vector5_of(j, source, "start");
  r.goal = vector5_of(j, source, "goal");
  r.status = string_of(j, source, "status");
  if (r.status.empty()) fail(source + ": status", "must not be empty");
  r.message = string_of(j, source, "message");
  r.redraws = int_of(j, source, "redraws");
  r.result = plan_result_from_json(member(j, source, "result"), source + ": result");
  return r;
}

std::string dataset_text(const Dataset& data) {
  std::vector<const DatasetRecord*> sorted;
  for (const auto& r : data.records) sorted.push_back(&r);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const DatasetRecord* a, const DatasetRecord* b) { return a->index < b->index; });
  std::string text = header_json(data.robot_digest, data.options).dump() + "\n";
  for (const DatasetRecord* r : sorted) text += dataset_record_to_json(*r).dump() + "\n";
  return text;
}

void write_dataset(const Dataset& data, const std::string& path) { write_file_atomic(path, dataset_text(data)); }

Dataset read_dataset(const std::string& path) {
  bool complete = true;
  const std::vector<std::string> lines = file_lines(path, complete, true);
  if (lines.empty()) fail(path + ":1", "empty file, expected the dataset header line");
  if (!complete)
    fail(path + ":" + std::to_string(lines.size()),
         "the last line has no end of line: the file was cut short (an interrupted copy or run?)");
  Dataset data;
  const json header = parse_line(lines[0], path + ":1");
  data.options = dataset_options_from_json(header, path + ":1");
  data.robot_digest = header["robot_digest"].get<std::string>();
  // The shard's indices K, K + M, ... below count, by arithmetic: a damaged header's count must
  // not make a list of billions.
  const long long K = data.options.shard_index, M = data.options.shard_count;
  const size_t expected_size = data.options.count > K ? static_cast<size_t>((data.options.count - 1 - K) / M + 1) : 0;
  auto expected = [&](size_t slot) { return static_cast<int>(K + static_cast<long long>(slot) * M); };
  for (size_t k = 1; k < lines.size(); ++k) {
    const std::string where = path + ":" + std::to_string(k + 1);
    DatasetRecord r = dataset_record_from_json(parse_line(lines[k], where), where);
    const size_t slot = data.records.size();
    if (slot >= expected_size)
      fail(where, "record index " + std::to_string(r.index) + " beyond the shard's " + std::to_string(expected_size) +
                      " records");
    if (r.index != expected(slot))
      fail(where, "record index " + std::to_string(r.index) + " where " + std::to_string(expected(slot)) +
                      " was expected (records sorted by index, each of the shard's once)");
    data.records.push_back(std::move(r));
  }
  if (data.records.size() != expected_size)
    fail(path + ":" + std::to_string(lines.size() + 1),
         "the file ends after " + std::to_string(data.records.size()) + " of " + std::to_string(expected_size) +
             " records (index " + std::to_string(expected(data.records.size())) + " missing: cut short?)");
  return data;
}

std::vector<DatasetRecord> read_dataset_partial(const std::string& path, const json& header) {
  bool complete = true;
  std::vector<std::string> lines = file_lines(path, complete, false);
  if (!complete) lines.pop_back();  // the line being written when the run was stopped
  if (lines.empty()) return {};
  json h;
  try {
    h = json::parse(lines[0]);
  } catch (const json::exception&) {
    fail(path + ":1", "not a dataset header (remove the file to start again)");
  }
  if (h != header)
    fail(path, "was written by a run with other options or another robot (header " + h.dump() +
                   "); rerun with the same options, or remove it to start again");
  const DatasetOptions o = dataset_options_from_json(h, path + ":1");
  std::vector<DatasetRecord> out;
  std::vector<char> seen(static_cast<size_t>(o.count), 0);
  for (size_t k = 1; k < lines.size(); ++k) {
    DatasetRecord r;
    try {
      const std::string where = path + ":" + std::to_string(k + 1);
      r = dataset_record_from_json(json::parse(lines[k]), where);
    } catch (const std::exception&) {
      break;  // damaged: keep what came before, solve the rest again
    }
    if (r.index >= o.count || r.index % o.shard_count != o.shard_index || seen[r.index]) continue;
    seen[r.index] = 1;
    out.push_back(std::move(r));
  }
  return out;
}

Dataset merge_datasets(const std::vector<Dataset>& shards, const std::vector<std::string>& sources) {
  if (shards.empty()) fail("merge", "no shard files given");
  auto name = [&](size_t i) { return i < sources.size() ? sources[i] : "shard " + std::to_string(i); };
  const json common = without_shard(header_json(shards[0].robot_digest, shards[0].options));
  Dataset out;
  out.options = shards[0].options;
  out.options.shard_index = 0;
  out.options.shard_count = 1;
  out.robot_digest = shards[0].robot_digest;
  std::vector<int> from(static_cast<size_t>(out.options.count), -1);
  for (size_t i = 0; i < shards.size(); ++i) {
    const json h = without_shard(header_json(shards[i].robot_digest, shards[i].options));
    if (shards[i].robot_digest != out.robot_digest)
      fail(name(i), "robot digest " + shards[i].robot_digest + " differs from " + name(0) + "'s " + out.robot_digest +
                        " (made for another robot)");
    if (h != common)
      fail(name(i),
           "options differ from " + name(0) + "'s (" + h["options"].dump() + " vs " + common["options"].dump() + ")");
    for (const DatasetRecord& r : shards[i].records) {
      if (r.index < 0 || r.index >= out.options.count)
        fail(name(i),
             "record index " + std::to_string(r.index) + " outside 0.." + std::to_string(out.options.count - 1));
      if (from[r.index] >= 0)
        fail(name(i), "record " + std::to_string(r.index) + " is also in " + name(from[r.index]) +
                          " (the same shard given twice?)");
      from[r.index] = static_cast<int>(i);
      out.records.push_back(r);
    }
  }
  for (int k = 0; k < out.options.count; ++k)
    if (from[k] < 0)
      fail("merge", "record " + std::to_string(k) + " is in none of the shards (is a shard missing? " +
                        std::to_string(out.records.size()) + " of " + std::to_string(out.options.count) + " records)");
  std::sort(out.records.begin(), out.records.end(),
            [](const DatasetRecord& a, const DatasetRecord& b) { return a.index < b.index; });
  return out;
}

}  // namespace mpm::planning
