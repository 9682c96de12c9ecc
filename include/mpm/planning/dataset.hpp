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

struct DatasetOptions {
  int count = 1000;                  ///< records 0 .. count-1 (of the whole dataset, all shards)
  std::uint64_t seed = 1;
  int N = 20;                        ///< intervals of each solve
  Discretisation discretisation = Discretisation::piecewise_linear;
  Weights weights;                   ///< default: thesis case 3 (set by default_dataset_options)
  SolverOptions solver;              ///< per solve (time_limit etc.)
  int threads = 0;                   ///< 0: every core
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
  std::string status;                ///< the plan status ("converged", ...) or "rejected"
  std::string message;
  int redraws = 0;                   ///< pairs redrawn (unassemblable, holding torque beyond limits)
  PlanResult result;                 ///< knots etc. (solve_time_ms zeroed: records are reproducible)
};

struct Dataset {
  DatasetOptions options;
  std::string robot_digest;          ///< mpm::model_digest of the robot
  std::vector<DatasetRecord> records;  ///< sorted by index
};

/// The pair of record `index` (deterministic in (seed, index)) and its solve.
DatasetRecord solve_dataset_record(const Model& model, const DatasetOptions& options, int index);

/// Solves this shard's records on options.threads threads; `progress(done, total)` is called
/// from the calling thread (may be empty). Records already in `existing` (resume) are kept.
Dataset generate_dataset(const Model& model, const DatasetOptions& options,
                         const std::function<void(int, int)>& progress = {},
                         const std::vector<DatasetRecord>& existing = {});

nlohmann::json dataset_header_json(const Model& model, const DatasetOptions& options);
nlohmann::json dataset_record_to_json(const DatasetRecord& record);
DatasetRecord dataset_record_from_json(const nlohmann::json& j, const std::string& source);

/// Reads a dataset file (header line + one record per line). Throws InputError naming the file
/// and line for anything malformed.
Dataset read_dataset(const std::string& path);
/// Writes atomically (temp file + rename), records sorted by index.
void write_dataset(const Dataset& data, const std::string& path);

}  // namespace mpm::planning
