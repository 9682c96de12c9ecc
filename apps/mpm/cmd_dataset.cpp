// mpm dataset — datasets of offline-optimal trajectories (docs/dataset.md): solve random
// start/goal pairs on every core into a JSON Lines file, resumable through FILE.partial;
// `mpm dataset merge` joins the files of the shards of one dataset.
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <thread>
#include <tuple>

#include "cli_common.hpp"
#include "mpm/planning/dataset.hpp"

namespace mpm::cli {
namespace {

namespace fs = std::filesystem;
using mpm::planning::Dataset;
using mpm::planning::DatasetOptions;
using mpm::planning::DatasetRecord;

// Numbers are taken as text and parsed here, so that "abc", "2.5" or "-1" get our message and
// exit code 2 like every other bad input (CLI11's own conversion errors have other codes).
struct DatasetArgs {
  std::string count;  // empty: not given
  std::string seed = "1";
  std::string out;
  std::string shard = "0/1";
  std::string threads = "0";
  std::string N = "20";
  std::string weights = "time-energy";
  std::string time_limit = "60";
  Common common;
};

// A whole decimal integer in [lo, hi].
long long parse_integer(const std::string& text, const std::string& name, long long lo, long long hi) {
  size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw InputError(name, "expected an integer, got '" + text + "'");
  if (v < lo || v > hi)
    throw InputError(name, "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + text);
  return v;
}

std::uint64_t parse_seed(const std::string& text) {
  size_t used = 0;
  unsigned long long v = 0;
  const bool digits = !text.empty() && std::isdigit(static_cast<unsigned char>(text[0]));
  try {
    if (digits) v = std::stoull(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (!digits || used != text.size())
    throw InputError("--seed", "expected an integer in [0, 2^64 - 1], got '" + text + "'");
  return v;
}

struct MergeArgs {
  std::string out;
  std::vector<std::string> shards;
  bool json = false;
};

// "K/M" with 0 <= K < M.
std::pair<int, int> parse_shard(const std::string& text) {
  const size_t slash = text.find('/');
  long long k = -1, m = -1;
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size();
  if (ok) {
    try {
      size_t a = 0, b = 0;
      const std::string ks = text.substr(0, slash), ms = text.substr(slash + 1);
      k = std::stoll(ks, &a);
      m = std::stoll(ms, &b);
      ok = a == ks.size() && b == ms.size() && std::isdigit(static_cast<unsigned char>(ks[0])) &&
           std::isdigit(static_cast<unsigned char>(ms[0]));
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok) throw InputError("--shard", "expected K/M (this run is shard K of M, 0 <= K < M), got '" + text + "'");
  if (m < 1 || m > 1000000 || k < 0 || k >= m)
    throw InputError("--shard", "expected 0 <= K < M, got '" + text + "' (shards are numbered from 0)");
  return {static_cast<int>(k), static_cast<int>(m)};
}

// An in-place progress bar on a terminal (stderr): records done, rate and time left.
class ProgressBar {
 public:
  explicit ProgressBar(bool on) : on_(on), begin_(std::chrono::steady_clock::now()) {}
  void update(int done, int total) {
    if (!on_) return;
    if (first_ < 0) first_ = done;  // records kept from a resumed run do not count for the rate
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin_).count();
    const double rate = s > 0 ? (done - first_) / s : 0;
    const int width = 30, filled = total > 0 ? width * done / total : width;
    std::string bar(filled, '#');
    bar += std::string(width - filled, '.');
    char eta[64] = "";
    if (rate > 0 && done < total) std::snprintf(eta, sizeof eta, ", %.0f s left", (total - done) / rate);
    std::fprintf(stderr, "\rdataset [%s] %d/%d  %.2f records/s%s   ", bar.c_str(), done, total, rate, eta);
    if (done == total) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

 private:
  bool on_;
  int first_ = -1;
  std::chrono::steady_clock::time_point begin_;
};

nlohmann::json status_counts(const Dataset& data, int& redraws) {
  std::map<std::string, int> counts;
  redraws = 0;
  for (const DatasetRecord& r : data.records) {
    ++counts[r.status];
    redraws += r.redraws;
  }
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [status, n] : counts) j[status] = n;
  return j;
}

std::string counts_text(const nlohmann::json& counts) {
  std::string s;
  for (auto it = counts.begin(); it != counts.end(); ++it)
    s += (s.empty() ? "" : ", ") + it.key() + " " + std::to_string(it.value().get<int>());
  return s;
}

int run_dataset(const DatasetArgs& a) {
  if (a.count.empty()) throw InputError("--count", "required: the number of records (>= 1)");
  DatasetOptions o = mpm::planning::default_dataset_options();
  o.count = static_cast<int>(parse_integer(a.count, "--count", 1, planning::kMaxDatasetRecords));
  if (a.out.empty()) throw InputError("--out", "required: the dataset file to write (JSON Lines)");
  o.seed = parse_seed(a.seed);
  o.N = static_cast<int>(parse_integer(a.N, "--N", 2, planning::kMaxIntervals));
  o.threads = static_cast<int>(parse_integer(a.threads, "--threads", 0, 4096));
  const double time_limit = parse_seconds(a.time_limit, "--time-limit");
  std::tie(o.shard_index, o.shard_count) = parse_shard(a.shard);
  try {
    o.weights = mpm::planning::dataset_weights(a.weights);
  } catch (const InputError& e) {
    throw InputError("--weights", e.what() + e.input().size() + 2);
  }
  o.solver.time_limit = time_limit;
  check_out_file(a.out);
  const mpm::Model model = resolve_model(a.common);
  const nlohmann::json header = mpm::planning::dataset_header_json(model, o);

  // Resume: keep the finished records of an interrupted run with the same header, then rewrite
  // FILE.partial cleanly (its last line may have been cut by the kill) and append to it.
  const std::string partial = a.out + ".partial";
  Dataset kept;
  kept.options = mpm::planning::dataset_options_from_json(header, "header");
  kept.robot_digest = header["robot_digest"].get<std::string>();
  kept.records = mpm::planning::read_dataset_partial(partial, header);
  mpm::write_file_atomic(partial, mpm::planning::dataset_text(kept));
  std::FILE* f = std::fopen(partial.c_str(), "ab");
  if (!f) throw InputError(partial, std::string("cannot append: ") + std::strerror(errno));
  auto append = [&](const DatasetRecord& r) {
    const std::string line = mpm::planning::dataset_record_to_json(r).dump() + "\n";
    if (std::fwrite(line.data(), 1, line.size(), f) != line.size() || std::fflush(f) != 0)
      throw InputError(partial, std::string("cannot append a record: ") + std::strerror(errno));
  };

  ProgressBar bar(::isatty(STDERR_FILENO) == 1);
  const auto begin = std::chrono::steady_clock::now();
  Dataset data;
  try {
    data = mpm::planning::generate_dataset(
        model, o, [&](int done, int total) { bar.update(done, total); }, kept.records, append);
  } catch (...) {
    std::fclose(f);
    throw;
  }
  std::fclose(f);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  mpm::planning::write_dataset(data, a.out);
  std::error_code ec;
  fs::remove(partial, ec);

  int redraws = 0;
  const nlohmann::json counts = status_counts(data, redraws);
  const int solved = static_cast<int>(data.records.size() - kept.records.size());
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency());
  nlohmann::json j = {{"out", a.out},
                      {"count", o.count},
                      {"shard", {{"index", o.shard_index}, {"count", o.shard_count}}},
                      {"records", data.records.size()},
                      {"solved", solved},
                      {"resumed", kept.records.size()},
                      {"status", counts},
                      {"redraws", redraws},
                      {"threads", threads},
                      {"robot_digest", data.robot_digest},
                      {"elapsed_s", elapsed},
                      {"records_per_s", elapsed > 0 ? solved / elapsed : 0.0}};
  print(j, a.common.json, [&] {
    std::printf("dataset: %zu records of %d (shard %d/%d) -> %s\n", data.records.size(), o.count, o.shard_index,
                o.shard_count, a.out.c_str());
    std::printf("  status:  %s\n", counts_text(counts).c_str());
    std::printf("  solved %d now (%zu kept from an interrupted run), %d pairs redrawn\n", solved, kept.records.size(),
                redraws);
    std::printf("  %.2f s on %d threads, %.2f records/s\n", elapsed, threads, elapsed > 0 ? solved / elapsed : 0.0);
  });
  return 0;
}

int run_merge(const MergeArgs& a) {
  if (a.out.empty()) throw InputError("--out", "required: the merged dataset file");
  if (a.shards.empty()) throw InputError("merge", "no shard files given");
  check_out_file(a.out);
  std::vector<Dataset> shards;
  for (const std::string& s : a.shards) shards.push_back(mpm::planning::read_dataset(s));
  const Dataset merged = mpm::planning::merge_datasets(shards, a.shards);
  mpm::planning::write_dataset(merged, a.out);
  int redraws = 0;
  const nlohmann::json counts = status_counts(merged, redraws);
  nlohmann::json j = {{"out", a.out},
                      {"count", merged.options.count},
                      {"shards", a.shards.size()},
                      {"records", merged.records.size()},
                      {"status", counts},
                      {"redraws", redraws},
                      {"robot_digest", merged.robot_digest}};
  print(j, a.json, [&] {
    std::printf("merged %zu shards: %zu records -> %s\n", a.shards.size(), merged.records.size(), a.out.c_str());
    std::printf("  status:  %s\n", counts_text(counts).c_str());
  });
  return 0;
}

}  // namespace

void add_dataset_command(CLI::App& app, std::vector<Command>& out) {
  auto args = std::make_shared<DatasetArgs>();
  auto margs = std::make_shared<MergeArgs>();
  CLI::App* ds = app.add_subcommand(
      "dataset", "solve random start/goal pairs into a dataset of optimal trajectories (docs/dataset.md)");
  ds->add_option("--count", args->count, "number of records of the whole dataset (all shards)")->type_name("INT");
  ds->add_option("--seed", args->seed, "seed: record i depends only on (seed, i) (default 1)")->type_name("UINT");
  ds->add_option("--out", args->out,
                 "dataset file (JSON Lines), written at the end; FILE.partial holds finished records meanwhile");
  ds->add_option("--shard", args->shard, "K/M: solve the records i with i % M == K (default 0/1)");
  ds->add_option("--threads", args->threads, "solver threads (default 0: every core)")->type_name("INT");
  ds->add_option("--N", args->N, "intervals of each solve (default 20)")->type_name("INT");
  ds->add_option("--weights", args->weights,
                 "time-energy (thesis case 3, default), time, energy, or W_T,W_U (w_t and U = W_U I)");
  ds->add_option("--time-limit", args->time_limit, "seconds per solve (default 60)")->type_name("SECONDS");
  add_common(ds, args->common);
  ds->require_subcommand(0, 1);

  CLI::App* merge = ds->add_subcommand("merge", "join the files of a dataset's shards into the single run's file");
  merge->add_option("--out", margs->out, "merged dataset file")->required();
  merge->add_option("SHARD", margs->shards, "the shards' dataset files")->required();
  merge->add_flag("--json", margs->json, "print exactly one JSON object on stdout");

  out.push_back({ds, [args, margs, merge] { return *merge ? run_merge(*margs) : run_dataset(*args); }});
}

}  // namespace mpm::cli
