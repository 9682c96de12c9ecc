// Regression tests of the bugs found by the libFuzzer targets of tests/fuzz:
// each input once made a loader let another exception than mpm::InputError escape (the CLI's
// "internal error", exit 3), hang, allocate gigabytes or convert an out-of-range double (UB).
// Each is now an InputError naming the file or field and the reason. The inputs are the files of
// tests/fuzz/regressions/<target>/, which the fuzzers' own regression tests also run.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "mpm/control/tracking.hpp"
#include "mpm/io/error.hpp"
#include "mpm/io/robot_yaml.hpp"
#include "mpm/io/task_yaml.hpp"
#include "mpm/io/viewer.hpp"
#include "mpm/learning/anfis.hpp"
#include "mpm/learning/nefik.hpp"
#include "mpm/model/model.hpp"
#include "mpm/planning/online.hpp"
#include "mpm/planning/planner.hpp"

namespace {

using mpm_test::run_mpm;

std::string regression(const std::string& target, const std::string& name) {
  return std::string(MPM_SOURCE_DIR) + "/tests/fuzz/regressions/" + target + "/" + name;
}

// Runs f, which must throw mpm::InputError whose input() starts with `input` and whose message
// contains every fragment.
template <class F>
void expect_input_error(F f, const std::string& input, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "accepted; expected an InputError naming " << input;
  } catch (const mpm::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.input().rfind(input, 0), 0u) << "input() = '" << e.input() << "', expected '" << input << "...'";
    EXPECT_EQ(what.rfind(input, 0), 0u) << "message does not name " << input << ": " << what;
    for (const std::string& f : fragments)
      EXPECT_NE(what.find(f), std::string::npos) << "message lacks '" << f << "': " << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-InputError (the CLI's internal error): " << e.what();
  }
}

// A hang that regressed would stall the suite: fail and stop the process after `seconds`.
template <class F>
void within_seconds(int seconds, F f) {
  auto done = std::async(std::launch::async, f);
  if (done.wait_for(std::chrono::seconds(seconds)) == std::future_status::timeout) {
    ADD_FAILURE() << "did not return within " << seconds << " s (a hang)";
    std::fflush(nullptr);
    std::_Exit(1);
  }
  done.get();
}

// ---- robot and task files: yaml-cpp's LoadAll never returned on a stray ',' ----------------------

TEST(FuzzRegressions, RobotFileOfALoneCommaIsMalformedNotAHang) {
  within_seconds(30, [] {
    expect_input_error([] { mpm::model_from_yaml(",", "robot.yaml"); }, "robot.yaml",
                       {"malformed YAML", "line 1, column 1"});
    const std::string path = regression("fuzz_robot_yaml", "stray_flow_end.yaml");
    expect_input_error([&] { mpm::load_model(path); }, path, {"malformed YAML"});
  });
}

TEST(FuzzRegressions, TaskFileWithAStrayCommaLineIsMalformedNotAHang) {
  within_seconds(30, [] {
    expect_input_error([] { mpm::task_from_yaml(",", "task.yaml"); }, "task.yaml",
                       {"malformed YAML", "line 1, column 1"});
    const std::string path = regression("fuzz_task_yaml", "stray_comma_line.yaml");
    expect_input_error([&] { mpm::load_task(path); }, path, {"malformed YAML", "line 5, column 1"});
  });
}

TEST(FuzzRegressions, SeveralYamlDocumentsAreStillCountedAfterTheProgressCheck) {
  const std::string robot = mpm::default_model_yaml();
  EXPECT_NO_THROW(mpm::model_from_yaml("---\n" + robot + "...\n---\n", "robot.yaml"));
  expect_input_error([&] { mpm::model_from_yaml(robot + "---\n" + robot, "robot.yaml"); }, "robot.yaml",
                     {"2 YAML documents"});
}

// ---- a robot name that the writer does not give back: "thesis\r" was written plainly and read
// back as "thesis" (model_to_yaml -> model_from_yaml changed the model) -------------------------

TEST(FuzzRegressions, RobotNameWithACarriageReturnIsRefused) {
  const std::string path = regression("fuzz_robot_yaml", "name_carriage_return.yaml");
  expect_input_error([&] { mpm::load_model(path); }, path + ": name", {"printable UTF-8", "control character 0xD"});
}

// ---- JSON numbers beyond a double: nlohmann's out_of_range.406 escaped the file readers ----------

TEST(FuzzRegressions, ResultFileWithANumberBeyondADoubleNamesTheFile) {
  const std::string path = regression("fuzz_result_json", "number_overflow.json");  // 4e644
  expect_input_error([&] { mpm::read_plan_result_file(path); }, path, {"malformed JSON", "number overflow"});
}

TEST(FuzzRegressions, NefikModelWithANumberBeyondADoubleNamesTheFile) {
  const std::string path = regression("fuzz_anfis_model", "number_overflow.json");  // 7e882
  expect_input_error([&] { mpm::learning::load_nefik(path); }, path, {"not valid JSON", "number overflow"});
  // The other two model readers already caught every JSON exception; they stay so.
  expect_input_error([&] { mpm::learning::load_anfis(path); }, path, {"not valid JSON"});
  expect_input_error([&] { mpm::planning::load_online_model(path); }, path, {"not valid JSON"});
}

TEST(FuzzRegressions, CliNamesAResultFileWithANumberBeyondADouble) {
  const std::string path = regression("fuzz_result_json", "number_overflow.json");
  const std::string out = mpm_test::fresh_path("overflow-view").string() + ".html";
  const mpm_test::CliRun r = run_mpm({"view", path, "--out", out});
  EXPECT_EQ(r.exit_code, 2) << mpm_test::describe({"view", path}, r);
  EXPECT_NE(r.err.find("mpm: error: " + path + ": malformed JSON"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

// ---- ANFIS matrices: claimed sizes over empty rows allocated rows x inputs doubles ---------------

TEST(FuzzRegressions, AnfisMatrixIsCheckedBeforeItIsAllocated) {
  // 10000 inputs and 30000 empty rows of centres: 170 kB that allocated 2.4 GB before the check.
  const std::string path = regression("fuzz_anfis_model", "huge_claimed_matrix.json");
  expect_input_error([&] { mpm::learning::load_anfis(path); }, path,
                     {"key \"centers[0]\"", "expected an array of 10000 numbers"});
  // 40000 inputs and 200000 rows (a 1 MB online model file): 64 GB, std::bad_alloc, exit 3.
  const int n = 40000, rules = 200000;
  nlohmann::json anfis = {{"format", "mpmplan-anfis"},
                          {"version", 1},
                          {"shape", "gaussian"},
                          {"inputs", n},
                          {"outputs", 1},
                          {"rules", rules}};
  for (const char* key : {"input_offset", "domain_min", "domain_max"}) anfis[key] = std::vector<double>(n, 0.0);
  anfis["input_scale"] = std::vector<double>(n, 1.0);
  anfis["output_offset"] = {0.0};
  anfis["output_scale"] = {1.0};
  anfis["centers"] = nlohmann::json(std::vector<nlohmann::json>(rules, nlohmann::json::array()));
  anfis["widths"] = nlohmann::json::array();
  anfis["consequents"] = nlohmann::json::array();
  const nlohmann::json model = {{"format", "mpmplan-online"},
                                {"version", 1},
                                {"robot_digest", "0"},
                                {"weights", {{"U", {1, 1, 1, 1, 1}}, {"w_t", 1}, {"Q", {0, 0, 0, 0, 0}}, {"delta", 0}}},
                                {"N", 20},
                                {"basis_functions", 1},
                                {"min_firing", 0},
                                {"training", nlohmann::json::object()},
                                {"anfis", anfis}};
  expect_input_error([&] { mpm::planning::online_model_from_json(model, "online.json"); }, "online.json: anfis",
                     {"key \"centers[0]\"", "expected an array of 40000 numbers"});
}

// ---- sampling a result whose last knot time is NaN, huge or negative (mpm view) -----------------

mpm::planning::PlanResult two_knots(double t_end) {
  mpm::planning::PlanResult r;
  r.status = "converged";
  r.discretisation = "piecewise_linear";
  mpm::planning::Knot a;
  a.q << 0, 0, 1.3, 0.8, 1.4;
  a.h = 1;
  mpm::planning::Knot b = a;
  b.t = t_end;
  b.h = 0;
  r.knots = {a, b};
  return r;
}

TEST(FuzzRegressions, SamplePlanRefusesALastKnotTimeWithNoSampleCount) {
  const mpm::Model& model = mpm::default_model();
  for (double t : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), -5.0}) {
    SCOPED_TRACE(t);
    expect_input_error([&] { mpm::planning::sample_plan(model, two_knots(t), 60); }, "knots[1].t",
                       {"must be finite and >= 0"});
  }
  // Finite but with more samples than a long holds: the sample cap, before the conversion.
  expect_input_error([&] { mpm::planning::sample_plan(model, two_knots(1e300), 60); }, "rate",
                     {"more than 5e7 samples"});
}

TEST(FuzzRegressions, ViewerRefusesTheFuzzedResultFiles) {
  const mpm::Model& model = mpm::default_model();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"last_knot_t_null.json", "must be finite and >= 0"},
      {"last_knot_t_negative.json", "must be finite and >= 0"},
      {"last_knot_t_1e300.json", "more than 5e7 samples"}};
  for (const auto& [name, reason] : cases) {
    SCOPED_TRACE(name);
    const mpm::planning::PlanResult r = mpm::read_plan_result_file(regression("fuzz_result_json", name));
    mpm::ViewerOptions vo;
    vo.rate = 60;
    expect_input_error([&] { mpm::viewer_scene_json(model, r, vo); },
                       reason == "more than 5e7 samples" ? "rate" : "knots[", {reason});
  }
}

TEST(FuzzRegressions, TrackingCountsTheStepsOfAHugeIntervalWithoutOverflow) {
  // A plan that ends at rest with a last interval of h = 1e300 s passes validate_plan_for_tracking;
  // its step count h / dt was converted to a long (undefined behaviour; UBSan stopped the run).
  const std::string path = regression("fuzz_result_json", "knot_h_1e300.json");
  const mpm::planning::PlanResult plan = mpm::read_plan_result_file(path);
  const mpm::Model& model = mpm::default_model();
  EXPECT_NO_THROW(mpm::validate_plan_for_tracking(model, plan, path));
  expect_input_error([&] { mpm::track_plan(model, model, plan, mpm::TrackingOptions{}); }, "dt",
                     {"more than 5e7 steps"});
}

TEST(FuzzRegressions, CliViewNamesAResultFileWhoseLastKnotTimeIsNull) {
  const std::string path = regression("fuzz_result_json", "last_knot_t_null.json");
  const std::string out = mpm_test::fresh_path("null-t-view").string() + ".html";
  const mpm_test::CliRun r = run_mpm({"view", path, "--out", out});
  EXPECT_EQ(r.exit_code, 2) << mpm_test::describe({"view", path}, r);
  EXPECT_NE(r.err.find("mpm: error: " + path + ": knots["), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("].t: must be finite and >= 0"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
