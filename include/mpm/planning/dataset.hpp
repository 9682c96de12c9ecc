#pragma once
/// \file
/// Datasets of offline-optimal trajectories (SPEC §6; issue 8): random start/goal pairs within
/// the limits, each solved by plan(), for training the online planner. Record i depends only on
/// (seed, i): its pair is drawn from a generator seeded by (seed, i), so that the dataset is the
/// same whatever the thread count, shard split or interruption. Failed solves are kept with
/// their status. File format (JSON Lines) and the CLI: docs/dataset.md.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mpm/planning/planner.hpp"

namespace mpm::planning {

/// The most records of one dataset: 10^7 is about a month of solves on a 2-core machine, and
/// beyond it the index lists alone take gigabytes. Larger sets: several datasets, other seeds.
inline constexpr int kMaxDatasetRecords = 10000000;

/// SplitMix64 (Steele, Lea & Flood 2014): the hash behind the records' seeds (record i depends
/// on (seed, i) only) and the online trainer's held-out split; the same on every platform.
std::uint64_t splitmix64(std::uint64_t x);

struct DatasetOptions {
  int count = 1000;  ///< records 0 .. count-1 (of the whole dataset, all shards)
  std::uint64_t seed = 1;
  int N = 20;  ///< intervals of each solve
  Discretisation discretisation = Discretisation::piecewise_linear;
  Weights weights;                       ///< default: thesis case 3 (set by default_dataset_options)
  SolverOptions solver;                  ///< per solve (time_limit etc.)
  int threads = 0;                       ///< 0: every core
  int shard_index = 0, shard_count = 1;  ///< this run solves records with index % count == index
  /// The sampling box of start and goal joints; NaN entries: the model's limits shrunk by margin.
  Vector5 sample_min = Vector5::Constant(std::numeric_limits<double>::quiet_NaN());
  Vector5 sample_max = Vector5::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// Thesis case 3's weights and solver settings at N = 20; wheels sampled in [-2, 2] rad, Delta
/// joints within their limits less 0.05 rad.
DatasetOptions default_dataset_options();

struct DatasetRecord {
  int index = 0;
  Vector5 start = Vector5::Zero(), goal = Vector5::Zero();
  std::string status;  ///< the plan status ("converged", ...) or "rejected"
  std::string message;
  int redraws = 0;    ///< pairs redrawn (unassemblable, holding torque beyond limits)
  PlanResult result;  ///< knots etc. (solve_time_ms zeroed: records are reproducible)
};

struct Dataset {
  DatasetOptions options;
  std::string robot_digest;            ///< mpm::model_digest of the robot
  std::vector<DatasetRecord> records;  ///< sorted by index
};

/// The pair of record `index` (deterministic in (seed, index)) and its solve.
DatasetRecord solve_dataset_record(const Model& model, const DatasetOptions& options, int index);

/// Solves this shard's records on options.threads threads; `progress(done, total)` is called
/// from the calling thread (may be empty). Records already in `existing` (resume) are kept.
/// `on_record` (may be empty) is called from the calling thread with each newly solved record,
/// in the order they finish (the CLI appends them to FILE.partial).
Dataset generate_dataset(const Model& model, const DatasetOptions& options,
                         const std::function<void(int, int)>& progress = {},
                         const std::vector<DatasetRecord>& existing = {},
                         const std::function<void(const DatasetRecord&)>& on_record = {});

/// Throws InputError ("count", "shard", "N", "threads", "sample_min"...) for options no run
/// can use: count not in 1..kMaxDatasetRecords, shard not 0 <= K < M, N not in 2..kMaxIntervals,
/// threads < 0, an empty or non-finite box.
void check_dataset_options(const DatasetOptions& options);

/// The sampling box with its NaN entries resolved: [q_min + margin, q_max - margin] of the model
/// (margin 0.05 rad). Throws InputError if an entry stays non-finite or empty.
void dataset_sample_box(const Model& model, const DatasetOptions& options, Vector5& lo, Vector5& hi);

/// The seed of record `index`'s `redraw`-th pair: SplitMix64 of (seed, index, redraw).
std::uint64_t dataset_pair_seed(std::uint64_t seed, int index, int redraw);
/// The `redraw`-th candidate pair of record `index`: ten uniforms (x >> 11) 2^-53 of a
/// std::mt19937_64 seeded by dataset_pair_seed, start then goal, mapped onto [lo, hi].
void dataset_pair(std::uint64_t seed, int index, int redraw, const Vector5& lo, const Vector5& hi, Vector5& start,
                  Vector5& goal);

/// The record indices of this shard: index % shard_count == shard_index, below count.
std::vector<int> dataset_shard_indices(const DatasetOptions& options);

/// Objective weights from a name: "time-energy" (thesis case 3), "time" (case 1), "energy"
/// (case 2), or "W_T,W_U": w_t = W_T and U = W_U I. Throws InputError("weights", ...).
Weights dataset_weights(const std::string& spec);

/// The options of a header (dataset_header_json's "options" member, inverse of that writer).
DatasetOptions dataset_options_from_json(const nlohmann::json& header, const std::string& source);

nlohmann::json dataset_header_json(const Model& model, const DatasetOptions& options);
nlohmann::json dataset_record_to_json(const DatasetRecord& record);
DatasetRecord dataset_record_from_json(const nlohmann::json& j, const std::string& source);

/// Reads a dataset file (header line + one record per line). Throws InputError naming the file
/// and line for anything malformed.
Dataset read_dataset(const std::string& path);
/// Writes atomically (temp file + rename), records sorted by index.
void write_dataset(const Dataset& data, const std::string& path);
/// The file's text: the header line, then one line per record (sorted by index).
std::string dataset_text(const Dataset& data);

/// The records of an interrupted run's FILE.partial whose header equals `header`: every complete
/// line up to the first that is cut short or unreadable (a kill can only damage the last one).
/// A missing file or one without a complete header line gives no records. Throws InputError if
/// the header differs (another seed, options or robot).
std::vector<DatasetRecord> read_dataset_partial(const std::string& path, const nlohmann::json& header);

/// The union of shards (sources name them in messages): same robot digest and options except
/// the shard; every index 0 .. count-1 exactly once. The result is the single run's dataset
/// (shard 0/1), so that write_dataset gives the same bytes.
Dataset merge_datasets(const std::vector<Dataset>& shards, const std::vector<std::string>& sources);

}  // namespace mpm::planning
