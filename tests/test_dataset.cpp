// Datasets of optimal trajectories (planning/dataset.hpp, `mpm dataset`): determinism whatever
// the threads and shards, the sampling box and its rejections checked with independent code
// (inverse dynamics, validate_task), the plans reaching their goals, the file's round trip and
// its errors, and the CLI: shard/merge equality, resume after kill -9, bad input.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <set>
#include <thread>

#include "cli_runner.hpp"
#include "test_budget.hpp"
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/model/model.hpp"
#include "mpm/planning/dataset.hpp"

namespace {

using namespace mpm;
using namespace mpm::planning;
using mpm_test::fresh_path;
using mpm_test::run_json;
using mpm_test::run_mpm;
using mpm_test::slurp;

constexpr int kCount = 6;
constexpr int kN = 10;
constexpr std::uint64_t kSeed = 11;

DatasetOptions small_options(int threads = 1) {
  DatasetOptions o = default_dataset_options();
  o.count = kCount;
  o.N = kN;
  o.seed = kSeed;
  o.threads = threads;
  // The records are the same whatever the threads only while no solve runs into its time limit:
  // give the sanitized build (about 16x slower) the same margin as the Release build.
  o.solver.time_limit = mpm_test::time_limit(o.solver.time_limit);
  return o;
}

// The reference: the whole small dataset on two threads, computed once.
const Dataset& reference() {
  static const Dataset d = generate_dataset(default_model(), small_options(2));
  return d;
}

std::string record_text(const DatasetRecord& r) { return dataset_record_to_json(r).dump(); }

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// Independent of the planner: the torque that holds q at rest, inside the limits?
bool holds_at_rest(const Model& m, const Vector5& q) {
  DynamicsData dyn(m);
  try {
    const Vector5 tau = inverse_dynamics(m, dyn, q, Vector5::Zero(), Vector5::Zero());
    return (tau.array() <= m.limits.tau_max.array() + 1e-9).all() &&
           (tau.array() >= m.limits.tau_min.array() - 1e-9).all();
  } catch (const InputError&) {
    return false;
  }
}

bool assemblable(const Model& m, const Vector5& start, const Vector5& goal) {
  Task t = thesis_case(ThesisCase::time_energy, kN);
  t.start_q = start;
  t.goal.q = goal;
  try {
    validate_task(m, t);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

// ---- library ------------------------------------------------------------------------------------

TEST(Dataset, ThreadCountDoesNotChangeTheRecords) {
  const Dataset one = generate_dataset(default_model(), small_options(1));
  ASSERT_EQ(one.records.size(), static_cast<size_t>(kCount));
  for (int i = 0; i < kCount; ++i) EXPECT_EQ(one.records[i].index, i);
  EXPECT_EQ(dataset_text(one), dataset_text(reference()));
  EXPECT_EQ(one.robot_digest, model_digest(default_model()));
}

TEST(Dataset, RecordAloneEqualsTheRecordInABatch) {
  for (int i : {0, 3, kCount - 1})
    EXPECT_EQ(record_text(solve_dataset_record(default_model(), small_options(), i)),
              record_text(reference().records[i]))
        << "record " << i;
}

TEST(Dataset, ShardsTogetherAreTheSingleRun) {
  std::vector<Dataset> shards;
  size_t total = 0;
  for (int k = 0; k < 3; ++k) {
    DatasetOptions o = small_options(2);
    o.shard_index = k;
    o.shard_count = 3;
    shards.push_back(generate_dataset(default_model(), o));
    for (const auto& r : shards.back().records) EXPECT_EQ(r.index % 3, k);
    total += shards.back().records.size();
  }
  EXPECT_EQ(total, static_cast<size_t>(kCount));
  // Merged in any order, the union is the single run byte for byte.
  const Dataset merged = merge_datasets({shards[2], shards[0], shards[1]}, {"s2", "s0", "s1"});
  EXPECT_EQ(dataset_text(merged), dataset_text(reference()));

  // A missing shard, a shard given twice, or a shard of another seed are refused, named.
  EXPECT_THROW(merge_datasets({shards[0], shards[1]}, {"s0", "s1"}), InputError);
  try {
    merge_datasets({shards[0], shards[1], shards[2], shards[1]}, {"s0", "s1", "s2", "again"});
    ADD_FAILURE() << "duplicate shard accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("again"), std::string::npos) << e.what();
  }
  Dataset other = shards[1];
  other.options.seed = kSeed + 1;
  EXPECT_THROW(merge_datasets({shards[0], other, shards[2]}, {"s0", "other", "s2"}), InputError);
  Dataset robot = shards[1];
  robot.robot_digest = "0000000000000000";
  EXPECT_THROW(merge_datasets({shards[0], robot, shards[2]}, {"s0", "robot", "s2"}), InputError);
}

TEST(Dataset, PairsAreDrawnInTheBoxAndRejectionsAreRedrawn) {
  const Model& m = default_model();
  Vector5 lo, hi;
  dataset_sample_box(m, small_options(), lo, hi);
  // The documented box: wheels in [-2, 2], the Delta within its limits less 0.05 rad.
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(lo[i], -2);
    EXPECT_EQ(hi[i], 2);
  }
  for (int i = 2; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(lo[i], m.limits.q_min[i] + 0.05);
    EXPECT_DOUBLE_EQ(hi[i], m.limits.q_max[i] - 0.05);
  }
  for (const DatasetRecord& r : reference().records) {
    EXPECT_TRUE((r.start.array() >= lo.array()).all() && (r.start.array() <= hi.array()).all()) << r.index;
    EXPECT_TRUE((r.goal.array() >= lo.array()).all() && (r.goal.array() <= hi.array()).all()) << r.index;
    // The stored pair is the redraws-th candidate of (seed, index); every earlier candidate
    // is one the Delta cannot assemble or hold at rest, and the stored one is neither.
    Vector5 a, b;
    dataset_pair(kSeed, r.index, r.redraws, lo, hi, a, b);
    EXPECT_EQ(a, r.start);
    EXPECT_EQ(b, r.goal);
    for (int k = 0; k < r.redraws; ++k) {
      dataset_pair(kSeed, r.index, k, lo, hi, a, b);
      EXPECT_FALSE(assemblable(m, a, b) && holds_at_rest(m, a) && holds_at_rest(m, b))
          << "record " << r.index << " candidate " << k << " was feasible but redrawn";
    }
    EXPECT_TRUE(assemblable(m, r.start, r.goal)) << r.index;
    EXPECT_TRUE(holds_at_rest(m, r.start) && holds_at_rest(m, r.goal)) << r.index;
  }

  // The candidates are uniform on the box: each coordinate's mean and variance over many
  // (index, redraw) draws within 5 standard errors of (lo+hi)/2 and (hi-lo)^2/12; no two equal.
  constexpr int kDraws = 20000;
  Eigen::Matrix<double, 10, 1> sum = Eigen::Matrix<double, 10, 1>::Zero(), sum2 = sum;
  std::set<double> firsts;
  for (int k = 0; k < kDraws; ++k) {
    Vector5 a, b;
    dataset_pair(kSeed, k / 4, k % 4, lo, hi, a, b);
    Eigen::Matrix<double, 10, 1> u;
    for (int i = 0; i < 5; ++i) {
      u[i] = (a[i] - lo[i]) / (hi[i] - lo[i]);
      u[5 + i] = (b[i] - lo[i]) / (hi[i] - lo[i]);
    }
    ASSERT_TRUE((u.array() >= 0).all() && (u.array() < 1).all());
    sum += u;
    sum2 += u.cwiseProduct(u);
    firsts.insert(a[0]);
  }
  EXPECT_EQ(firsts.size(), static_cast<size_t>(kDraws));
  for (int i = 0; i < 10; ++i) {
    const double mean = sum[i] / kDraws, var = sum2[i] / kDraws - mean * mean;
    EXPECT_NEAR(mean, 0.5, 5 * std::sqrt(1.0 / 12 / kDraws)) << i;
    EXPECT_NEAR(var, 1.0 / 12, 5 * std::sqrt(1.0 / 180 / kDraws)) << i;  // Var((u - 1/2)^2) = 1/80 - 1/144 = 1/180
  }
  // Another seed gives other pairs.
  Vector5 a1, b1, a2, b2;
  dataset_pair(kSeed, 0, 0, lo, hi, a1, b1);
  dataset_pair(kSeed + 1, 0, 0, lo, hi, a2, b2);
  EXPECT_NE(a1, a2);
}

TEST(Dataset, ConvergedPlansRunFromStartToGoal) {
  int converged = 0;
  for (const DatasetRecord& r : reference().records) {
    EXPECT_EQ(r.status, r.result.status);
    EXPECT_EQ(r.result.solve_time_ms, 0) << "records must not depend on the clock";
    if (r.status != "converged") continue;
    ++converged;
    ASSERT_EQ(r.result.knots.size(), static_cast<size_t>(kN + 1));
    EXPECT_LE((r.result.knots.front().q - r.start).cwiseAbs().maxCoeff(), 1e-12) << r.index;
    EXPECT_LE((r.result.knots.back().q - r.goal).cwiseAbs().maxCoeff(), 1e-5) << r.index;
    EXPECT_LE(r.result.knots.back().qd.cwiseAbs().maxCoeff(), 1e-5) << r.index;
    double t = 0;
    for (const Knot& k : r.result.knots) {
      EXPECT_NEAR(k.t, t, 1e-9);
      t += k.h;
    }
    EXPECT_NEAR(r.result.duration, r.result.knots.back().t, 1e-9);
  }
  EXPECT_GE(converged, kCount - 1) << "of " << kCount;
}

TEST(Dataset, RecordAndFileRoundTrip) {
  for (const DatasetRecord& r : reference().records) {
    const nlohmann::json j = dataset_record_to_json(r);
    const DatasetRecord back = dataset_record_from_json(nlohmann::json::parse(j.dump()), "test");
    EXPECT_EQ(back.start, r.start);  // bit for bit: JSON numbers keep every double
    EXPECT_EQ(back.goal, r.goal);
    ASSERT_EQ(back.result.knots.size(), r.result.knots.size());
    for (size_t k = 0; k < r.result.knots.size(); ++k) {
      EXPECT_EQ(back.result.knots[k].q, r.result.knots[k].q);
      EXPECT_EQ(back.result.knots[k].tau, r.result.knots[k].tau);
    }
    EXPECT_EQ(back.result.objective.total, r.result.objective.total);
    EXPECT_EQ(dataset_record_to_json(back), j);
  }
  const std::string path = fresh_path("roundtrip").string() + ".jsonl";
  write_dataset(reference(), path);
  const Dataset back = read_dataset(path);
  EXPECT_EQ(dataset_text(back), dataset_text(reference()));
  EXPECT_EQ(slurp(path), dataset_text(reference()));
  const DatasetOptions o = back.options;
  EXPECT_EQ(o.count, kCount);
  EXPECT_EQ(o.seed, kSeed);
  EXPECT_EQ(o.N, kN);
  EXPECT_EQ(o.weights.w_t, default_dataset_options().weights.w_t);
}

// The message names the file and the line (or says what is missing).
void expect_file_error(const std::string& path, const std::string& text, const std::string& where) {
  write_text(path, text);
  try {
    read_dataset(path);
    ADD_FAILURE() << "accepted: " << where;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
  }
}

TEST(Dataset, MalformedFilesAreRefusedNamingFileAndLine) {
  const std::string text = dataset_text(reference());
  const std::vector<std::string> lines = lines_of(text);
  ASSERT_EQ(lines.size(), static_cast<size_t>(kCount + 1));
  const std::string p = fresh_path("bad").string() + ".jsonl";
  // Cut in the middle of the last record (an interrupted copy).
  expect_file_error(p, text.substr(0, text.size() - 40), p + ":" + std::to_string(kCount + 1));
  // Cut at a line boundary: records missing.
  std::string cut;
  for (int k = 0; k < 4; ++k) cut += lines[k] + "\n";
  expect_file_error(p, cut, p + ":5");
  expect_file_error(p, "", p + ":1");
  expect_file_error(p, "{\"format\": \"something else\"}\n", p + ":1");
  expect_file_error(p, lines[0] + "\n" + "not json\n", p + ":2");
  // Records out of order.
  expect_file_error(p, lines[0] + "\n" + lines[2] + "\n" + lines[1] + "\n", p + ":2");
  // A record with a field of the wrong type.
  nlohmann::json bad = nlohmann::json::parse(lines[1]);
  bad["start"] = "zero";
  expect_file_error(p, lines[0] + "\n" + bad.dump() + "\n", p + ":2: start");
  EXPECT_THROW(read_dataset(p + ".does-not-exist"), InputError);
}

TEST(Dataset, PartialFileKeepsCompleteLinesOfTheSameRun) {
  const Model& m = default_model();
  const nlohmann::json header = dataset_header_json(m, small_options());
  const std::vector<std::string> lines = lines_of(dataset_text(reference()));
  const std::string p = fresh_path("partial").string();
  EXPECT_TRUE(read_dataset_partial(p, header).empty());  // no file
  // Header, records 0 and 3, then record 4 cut by a kill.
  write_text(p, lines[0] + "\n" + lines[1] + "\n" + lines[4] + "\n" + lines[5].substr(0, 30));
  const auto kept = read_dataset_partial(p, header);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(record_text(kept[0]), lines[1]);
  EXPECT_EQ(record_text(kept[1]), lines[4]);
  // Resuming from them gives the uninterrupted dataset, solving only the rest.
  int solved = 0;
  const Dataset resumed = generate_dataset(m, small_options(2), {}, kept, [&](const DatasetRecord&) { ++solved; });
  EXPECT_EQ(solved, kCount - 2);
  EXPECT_EQ(dataset_text(resumed), dataset_text(reference()));
  // Another run's partial file is refused.
  DatasetOptions other = small_options();
  other.seed = 99;
  EXPECT_THROW(read_dataset_partial(p, dataset_header_json(m, other)), InputError);
}

// The header records how many dense refinements the solves may use (the records depend on it);
// a header written before the key existed reads as 0 (those files were solved without), and a
// run with another value does not resume such a file.
TEST(Dataset, HeaderRecordsTheDenseRefinements) {
  const Model& m = default_model();
  DatasetOptions o = small_options();
  o.solver.dense_refinements = 3;
  nlohmann::json header = dataset_header_json(m, o);
  EXPECT_EQ(dataset_options_from_json(header, "h").solver.dense_refinements, 3);
  header["options"]["solver"].erase("dense_refinements");
  EXPECT_EQ(dataset_options_from_json(header, "h").solver.dense_refinements, 0);
  const std::string p = fresh_path("old_header").string();
  write_text(p, header.dump() + "\n");
  EXPECT_THROW(read_dataset_partial(p, dataset_header_json(m, small_options())), InputError);
}

TEST(Dataset, BadOptionsAreInputErrors) {
  DatasetOptions o = small_options();
  o.count = 0;
  EXPECT_THROW(check_dataset_options(o), InputError);
  o = small_options();
  o.shard_index = 2;
  o.shard_count = 2;
  EXPECT_THROW(check_dataset_options(o), InputError);
  o.shard_index = 0;
  EXPECT_NO_THROW(check_dataset_options(o));
  EXPECT_THROW(dataset_weights("fast"), InputError);
  EXPECT_THROW(dataset_weights("1,-1"), InputError);
  EXPECT_EQ(dataset_weights("0.5,2").w_t, 0.5);
  EXPECT_EQ(dataset_weights("time").w_t, thesis_case(ThesisCase::min_time).weights.w_t);
}

// ---- CLI ----------------------------------------------------------------------------------------

std::vector<std::string> cli_args(const std::string& out, int count = kCount) {
  return mpm_test::scaled_time_limit({"dataset", "--count", std::to_string(count), "--seed", std::to_string(kSeed),
                                      "--N", std::to_string(kN), "--out", out},
                                     default_dataset_options().solver.time_limit);
}

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(DatasetCli, FileEqualsTheLibrarysAndShardsMergeToIt) {
  const std::string dir = fresh_path("cli").string();
  std::filesystem::create_directories(dir);
  const std::string single = dir + "/single.jsonl";
  const nlohmann::json j = run_json(plus(cli_args(single), {"--threads", "2", "--json"}));
  EXPECT_EQ(j["records"], kCount);
  EXPECT_EQ(j["solved"], kCount);
  int sum = 0;
  for (auto& [status, n] : j["status"].items()) sum += n.get<int>();
  EXPECT_EQ(sum, kCount);
  EXPECT_EQ(slurp(single), dataset_text(reference()));
  EXPECT_FALSE(std::filesystem::exists(single + ".partial"));

  std::vector<std::string> merge = {"dataset", "merge", "--out", dir + "/merged.jsonl"};
  for (int k = 0; k < 2; ++k) {
    const std::string shard = dir + "/shard" + std::to_string(k) + ".jsonl";
    run_json(plus(cli_args(shard), {"--shard", std::to_string(k) + "/2", "--threads", "1", "--json"}));
    merge.push_back(shard);
  }
  const nlohmann::json mj = run_json(plus(merge, {"--json"}));
  EXPECT_EQ(mj["records"], kCount);
  EXPECT_EQ(slurp(dir + "/merged.jsonl"), slurp(single));

  // One shard only: refused, naming the missing record; no output.
  mpm_test::expect_failure({"dataset", "merge", "--out", dir + "/half.jsonl", merge[4]}, {"mpm: error:", "record 1"});
  EXPECT_FALSE(std::filesystem::exists(dir + "/half.jsonl"));
  // A truncated shard: refused, naming the file and line.
  const std::string text = slurp(merge[4]);
  write_text(dir + "/cut.jsonl", text.substr(0, text.size() - 10));
  mpm_test::expect_failure({"dataset", "merge", "--out", dir + "/cut-merged.jsonl", dir + "/cut.jsonl", merge[5]},
                           {"mpm: error:", dir + "/cut.jsonl:"});
  EXPECT_FALSE(std::filesystem::exists(dir + "/cut-merged.jsonl"));
}

// Starts `mpm ARGS` without waiting (stdout/stderr to /dev/null).
pid_t spawn_mpm(const std::vector<std::string>& args) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  std::vector<std::string> storage{MPM_CLI_PATH};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(storage.size() + 1);
  for (auto& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, MPM_CLI_PATH, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

TEST(DatasetCli, ResumesAfterKill9WithoutLosingRecords) {
  constexpr int kMany = 16;
  const std::string dir = fresh_path("resume").string();
  std::filesystem::create_directories(dir);
  const std::string out = dir + "/data.jsonl", partial = out + ".partial";
  const auto args = plus(cli_args(out, kMany), {"--threads", "1"});
  const pid_t pid = spawn_mpm(args);
  ASSERT_GT(pid, 0);
  // Wait for the header and two records in FILE.partial, then kill without warning.
  size_t lines = 0;
  for (int wait = 0; wait < 60000 && lines < 3; ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const std::string t = slurp(partial);
    lines = static_cast<size_t>(std::count(t.begin(), t.end(), '\n'));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed: make it longer";
  EXPECT_FALSE(std::filesystem::exists(out)) << "the final file is written only at the end";
  const std::string before = slurp(partial);
  const size_t kept = static_cast<size_t>(std::count(before.begin(), before.end(), '\n')) - 1;
  ASSERT_GE(kept, 2u);
  ASSERT_LT(kept, static_cast<size_t>(kMany));

  const nlohmann::json j = run_json(plus(args, {"--json"}));
  EXPECT_EQ(j["resumed"].get<size_t>(), kept);
  EXPECT_EQ(j["solved"].get<size_t>() + kept, static_cast<size_t>(kMany));
  EXPECT_FALSE(std::filesystem::exists(partial));
  // The same bytes as an uninterrupted run.
  const std::string whole = dir + "/whole.jsonl";
  run_json(plus(cli_args(whole, kMany), {"--threads", "2", "--json"}));
  EXPECT_EQ(slurp(out), slurp(whole));
  // The records kept were not solved again: the resumed file starts with them, unchanged.
  const auto kept_lines = lines_of(before);
  const auto final_lines = lines_of(slurp(out));
  for (size_t k = 1; k < kept_lines.size(); ++k)
    EXPECT_NE(std::find(final_lines.begin(), final_lines.end(), kept_lines[k]), final_lines.end());
}

TEST(DatasetCli, BadInputExits2AndLeavesNoFile) {
  const std::string dir = fresh_path("badcli").string();
  std::filesystem::create_directories(dir);
  const std::string out = dir + "/d.jsonl";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"dataset", "--count", "0", "--out", out}, "--count"},
      {{"dataset", "--count", "-3", "--out", out}, "--count"},
      {{"dataset", "--count", "2.5", "--out", out}, "--count"},
      {{"dataset", "--count", "4", "--seed", "-1", "--out", out}, "--seed"},
      {{"dataset", "--count", "4", "--threads", "x", "--out", out}, "--threads"},
      {{"dataset", "--count", "4", "--time-limit", "0", "--out", out}, "--time-limit"},
      {{"dataset", "--count", "4", "--shard", "2/2", "--out", out}, "--shard"},
      {{"dataset", "--count", "4", "--shard", "1-2", "--out", out}, "--shard"},
      {{"dataset", "--count", "4", "--shard", "/2", "--out", out}, "--shard"},
      {{"dataset", "--count", "4", "--weights", "fast", "--out", out}, "--weights"},
      {{"dataset", "--count", "4", "--N", "1", "--out", out}, "--N"},
      {{"dataset", "--count", "4"}, "--out"},
      {{"dataset", "--count", "4", "--out", dir + "/no/such/folder/d.jsonl"}, "does not exist"},
      {{"dataset", "--count", "4", "--out", dir}, "is a folder"},
      {{"dataset", "merge", "--out", out, dir + "/missing.jsonl"}, "missing.jsonl"},
  };
  for (const auto& [args, name] : cases) {
    const mpm_test::CliRun r = run_mpm(args);
    EXPECT_EQ(r.exit_code, 2) << mpm_test::describe(args, r);
    EXPECT_NE(r.err.find("mpm: error: "), std::string::npos) << mpm_test::describe(args, r);
    EXPECT_NE(r.err.find(name), std::string::npos) << mpm_test::describe(args, r);
    EXPECT_TRUE(r.out.empty()) << mpm_test::describe(args, r);
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "a failed run left a file behind";
  // A partial file of other options is refused, not overwritten.
  write_text(out + ".partial", lines_of(dataset_text(reference()))[0] + "\n");
  const mpm_test::CliRun r = run_mpm({"dataset", "--count", "4", "--seed", "5", "--out", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(".partial"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
