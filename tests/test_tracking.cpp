// A plan, tracked (control/tracking.hpp; docs/dynamics.md §8): a real plan of the thesis's case 3
// run through the closed loop (RK4 on the forward dynamics of the simulated robot, joint-space
// computed torque with the planning robot's model, planned torques as feedforward).
//
//  * Same robot, no initial error: the feedforward is exact, so the robot follows the plan to RK4
//    accuracy and the feedback torque stays ~0. The desired motion is the planner's own
//    (plan_state against planning::sample_plan), and the feedforward equals the knots' torques.
//  * Same robot, initial offset: every joint error obeys edd + kd edot + kp e = 0, i.e. with
//    kp = w^2, kd = 2w, e(t) = (e0 + w e0 t) exp(-w t) (edot(0) = 0).
//  * A heavier platform (and joint friction): the feedforward is wrong; the error is larger, and
//    shrinks monotonically as kp grows.
//  * Torque excess against lowered limits, against bounds from the plan's own torques.
//  * The CLI: `mpm simulate --trajectory` on a plan file, --out, and bad inputs (exit 2).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "mpm/control/tracking.hpp"
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/io/robot_yaml.hpp"
#include "mpm/planning/planner.hpp"
#include "mpm/planning/task.hpp"
#include "test_util.hpp"

namespace {

using mpm::Vector5;
using mpm::planning::Discretisation;
using mpm::planning::PlanResult;
using namespace mpm_test;

const mpm::Model& robot() { return mpm::default_model(); }

// The thesis's case 3 (time and energy) with few knots, planned once per discretisation.
const PlanResult& case3(Discretisation d = Discretisation::piecewise_linear) {
  static std::map<Discretisation, PlanResult> cache;
  auto it = cache.find(d);
  if (it == cache.end()) {
    mpm::planning::Task t = mpm::planning::thesis_case(mpm::planning::ThesisCase::time_energy, 20);
    t.discretisation = d;
    it = cache.emplace(d, mpm::planning::plan(robot(), t)).first;
  }
  return it->second;
}

mpm::Model heavier_platform(double factor) {
  mpm::Model m = robot();
  m.inertia.m_p *= factor;
  return m;
}

template <class V>
double max_abs(const V& v) {
  return v.cwiseAbs().maxCoeff();
}

TEST(Tracking, PlanStateIsThePlannersInterpolation) {
  const PlanResult& plan = case3();
  ASSERT_GE(plan.knots.size(), 3u);
  const std::vector<mpm::planning::Knot> ref = mpm::planning::sample_plan(robot(), plan, 997.0);
  double worst_q = 0, worst_base = 0;
  for (const auto& s : ref) {
    const mpm::PlanState st = mpm::plan_state(robot(), plan, s.t);
    worst_q = std::max({worst_q, max_abs(st.q - s.q), max_abs(st.qd - s.qd), max_abs(st.qdd - s.qdd)});
    worst_base = std::max({worst_base, std::abs(st.base.x - s.base.x), std::abs(st.base.y - s.base.y),
                           std::abs(st.base.phi - s.base.phi)});
  }
  EXPECT_LT(worst_q, 1e-12);
  EXPECT_LT(worst_base, 1e-12);
}

TEST(Tracking, SameRobotFollowsThePlanToIntegrationAccuracy) {
  for (Discretisation d : {Discretisation::piecewise_linear, Discretisation::piecewise_constant}) {
    SCOPED_TRACE(mpm::planning::to_string(d));
    const PlanResult& plan = case3(d);
    ASSERT_GE(plan.knots.size(), 3u);
    mpm::TrackingOptions o;  // defaults: dt = 1 ms, kp = 400, kd = 40
    const mpm::TrackingResult r = mpm::track_plan(robot(), robot(), plan, o);
    RecordProperty("max_joint_error_" + std::string(to_string(d)), sci(r.joint_error_max.maxCoeff(), 3));
    // RK4's global error is ~ (h / tau)^4 times the motion, h <= 1 ms, tau ~ 0.1 s (the shortest
    // time scale of the plan and of the loop, 1/w = 50 ms): ~1e-8 of ~1 rad; 1e-6 has margin
    // (seen: ~4e-11, the truncation is smaller still because the motion is nearly polynomial).
    EXPECT_LT(r.joint_error_max.maxCoeff(), 1e-6);
    EXPECT_LT(r.max_position_error, 1e-6);
    EXPECT_LT(r.max_feedback_torque.maxCoeff(), 1e-4);
    EXPECT_NEAR(r.duration, plan.knots.back().t, 1e-12);
    EXPECT_GE(r.steps, static_cast<long>(std::ceil(plan.knots.back().t / o.dt)));
    // Every knot is a step point; there the feedforward is the knot's planned torque and the
    // desired configuration the knot's. (With piecewise-constant accelerations the last knot's
    // qdd is not the last interval's, and the motion ends on the interval's.)
    int matched = 0;
    const size_t checked = d == Discretisation::piecewise_constant ? plan.knots.size() - 1 : plan.knots.size();
    for (size_t k = 0; k < checked; ++k)
      for (const auto& kn = plan.knots[k]; const auto& s : r.samples)
        if (std::abs(s.t - kn.t) < 1e-12) {
          ++matched;
          EXPECT_LT(max_abs(s.tau_feedforward - kn.tau), 1e-9) << "t = " << kn.t;
          EXPECT_LT(max_abs(s.q_desired - kn.q), 1e-12) << "t = " << kn.t;
          EXPECT_LT(max_abs(s.pose_desired - kn.pose), 1e-9) << "t = " << kn.t;
          break;
        }
    EXPECT_EQ(matched, static_cast<int>(checked));
  }
}

TEST(Tracking, InitialOffsetDecaysAsTheCriticallyDampedResponse) {
  const PlanResult& plan = case3();
  Vector5 offset;
  offset << 0.05, -0.04, 0.03, -0.02, 0.025;
  for (double w : {6.0, 15.0}) {
    mpm::TrackingOptions o;
    o.kp = w * w;
    o.kd = 2 * w;
    o.initial_offset = offset;
    const mpm::TrackingResult r = mpm::track_plan(robot(), robot(), plan, o);
    ASSERT_GT(r.samples.size(), 100u);
    const Vector5 e0 = -offset;  // e = q_d - q
    double worst = 0;
    for (const auto& s : r.samples) {
      const Vector5 analytic = (e0 + w * e0 * s.t) * std::exp(-w * s.t);
      worst = std::max(worst, max_abs((s.q_desired - s.q) - analytic));
    }
    RecordProperty("worst_deviation_w" + std::to_string(static_cast<int>(w)), sci(worst, 3));
    EXPECT_LT(worst, 1e-8) << "w = " << w;
    // The error is real (the offset is 5 cm of wheel angle) and decays.
    EXPECT_NEAR(r.joint_error_max[0], 0.05, 1e-12);
    EXPECT_LT(max_abs(r.final_joint_error), 0.05 * (1 + w * plan.duration) * std::exp(-w * plan.duration) + 1e-8);
  }
}

TEST(Tracking, HeavierPlatformErrorIsBoundedAndShrinksWithGain) {
  const PlanResult& plan = case3();
  const mpm::Model heavy = heavier_platform(1.5);
  const mpm::TrackingResult exact = mpm::track_plan(robot(), robot(), plan, {});
  std::vector<double> errs, ee;
  for (double kp : {25.0, 100.0, 400.0, 1600.0}) {
    mpm::TrackingOptions o;
    o.kp = kp;
    o.kd = 2 * std::sqrt(kp);
    const mpm::TrackingResult r = mpm::track_plan(robot(), heavy, plan, o);
    errs.push_back(r.joint_error_max.maxCoeff());
    ee.push_back(r.max_position_error);
    RecordProperty("max_joint_error_kp" + std::to_string(static_cast<int>(kp)), sci(errs.back(), 3));
    // Feedback does real work: the planned torques alone do not carry the heavier platform.
    EXPECT_GT(r.max_feedback_torque.tail<3>().maxCoeff(), 0.05) << "kp = " << kp;
    EXPECT_EQ(r.max_joint_limit_violation, 0.0) << "kp = " << kp;
  }
  for (size_t i = 0; i + 1 < errs.size(); ++i) {
    EXPECT_LT(errs[i + 1], errs[i]) << "kp step " << i;
    EXPECT_LT(ee[i + 1], ee[i]) << "kp step " << i;
  }
  // Larger than the same-robot error by orders of magnitude, yet bounded: +0.4 kg on the
  // platform is up to ~0.5 N m more gravity torque on a Delta joint against M_ii ~ 0.05-0.075
  // kg m^2, so e ~ 0.5 / (0.06 kp): ~0.3 rad at kp = 25, and the joints stay in their range.
  EXPECT_GT(errs[1], 1e3 * exact.joint_error_max.maxCoeff());
  EXPECT_LT(errs[0], 0.5);
  // At high gain the error is proportional to 1/kp (the mismatch torque over M kp): x4 in kp gives
  // at least x3 less error.
  EXPECT_LT(errs[3], errs[2] / 3);
}

TEST(Tracking, JointFrictionIsCorrectedByFeedback) {
  const PlanResult& plan = case3();
  mpm::Model rough = robot();
  rough.friction.viscous << 0.05, 0.05, 0.2, 0.2, 0.2;
  rough.friction.coulomb << 0.02, 0.02, 0.1, 0.1, 0.1;
  double prev = INFINITY;
  for (double kp : {100.0, 400.0}) {
    mpm::TrackingOptions o;
    o.kp = kp;
    o.kd = 2 * std::sqrt(kp);
    o.hold = 0.5;
    const mpm::TrackingResult r = mpm::track_plan(robot(), rough, plan, o);
    EXPECT_GT(r.joint_error_max.maxCoeff(), 1e-4);
    EXPECT_LT(r.joint_error_max.maxCoeff(), prev);
    prev = r.joint_error_max.maxCoeff();
    // At rest the friction vanishes (tanh(0) = 0) and the error decays during the hold.
    EXPECT_LT(max_abs(r.final_joint_error), max_abs(r.joint_error_at_plan_end));
    EXPECT_NEAR(r.duration, plan.duration + 0.5, 1e-12);
  }
}

TEST(Tracking, TorqueExcessAgainstLoweredLimits) {
  const PlanResult& plan = case3();
  // The plan's torque envelope on a dense grid (the planner's own samples, 20 kHz) and at the knots.
  Vector5 hi = Vector5::Constant(-INFINITY), lo = Vector5::Constant(INFINITY);
  for (const auto& s : mpm::planning::sample_plan(robot(), plan, 20000.0)) {
    hi = hi.cwiseMax(s.tau);
    lo = lo.cwiseMin(s.tau);
  }
  Vector5 hi_k = Vector5::Constant(-INFINITY), lo_k = Vector5::Constant(INFINITY);
  for (const auto& k : plan.knots) {
    hi_k = hi_k.cwiseMax(k.tau);
    lo_k = lo_k.cwiseMin(k.tau);
  }
  // Lower the upper limit of th1 and th3 by 0.4 N m below the peak, raise the lower limit of th2
  // 0.3 N m above its minimum; the wheel limits stay.
  mpm::Model low = robot();
  low.limits.tau_max[2] = hi[2] - 0.4;
  low.limits.tau_max[4] = hi[4] - 0.4;
  low.limits.tau_min[3] = lo[3] + 0.3;
  ASSERT_LT(low.limits.tau_min[3], low.limits.tau_max[3]);
  const mpm::TrackingResult r = mpm::track_plan(robot(), low, plan, {});
  EXPECT_TRUE(r.torque_limits_exceeded);
  const Vector5 lower_bound(0, 0, hi_k[2] - low.limits.tau_max[2], low.limits.tau_min[3] - lo_k[3],
                            hi_k[4] - low.limits.tau_max[4]);
  for (int j = 2; j < 5; ++j) {
    EXPECT_GE(r.max_torque_excess[j], lower_bound[j] - 1e-6) << "joint " << j;
    // Above the 20 kHz envelope by no more than its sampling error and the feedback torque of
    // the integration error (seen: 2e-6 N m).
    EXPECT_LE(r.max_torque_excess[j], (j == 3 ? 0.3 : 0.4) + 1e-5) << "joint " << j;
    // Steps are <= 1 ms apart; the torque moves by far less than 0.01 N m between them.
    EXPECT_NEAR(r.max_torque_excess[j], j == 3 ? 0.3 : 0.4, 0.01) << "joint " << j;
  }
  EXPECT_EQ(r.max_torque_excess[0], 0.0);
  EXPECT_EQ(r.max_torque_excess[1], 0.0);
  // Same dynamics: the torques are the planned ones, max |tau| the plan's envelope.
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(r.max_abs_tau[j], std::max(hi[j], -lo[j]), 0.01) << "joint " << j;

  // With limits 1 N m above the envelope on every joint, nothing is exceeded.
  mpm::Model wide = robot();
  wide.limits.tau_max = hi + Vector5::Ones();
  wide.limits.tau_min = lo - Vector5::Ones();
  const mpm::TrackingResult ok = mpm::track_plan(robot(), wide, plan, {});
  EXPECT_FALSE(ok.torque_limits_exceeded);
  EXPECT_EQ(ok.max_torque_excess.maxCoeff(), 0.0);
}

TEST(Tracking, RejectsBadPlansAndOptions) {
  const PlanResult& good = case3();
  auto expect_error = [](const std::function<void()>& f, const std::string& part) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one containing '" << part << "'";
    } catch (const mpm::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  PlanResult nan_plan = good;
  nan_plan.knots[3].qd[2] = NAN;
  expect_error([&] { mpm::validate_plan_for_tracking(robot(), nan_plan, "f.json"); }, "f.json: knots[3].qd[2]");
  PlanResult jump = good;
  jump.knots[4].q[3] += 0.01;
  expect_error([&] { mpm::validate_plan_for_tracking(robot(), jump, "f.json"); }, "f.json: knots[4]");
  PlanResult one = good;
  one.knots.resize(1);
  expect_error([&] { mpm::validate_plan_for_tracking(robot(), one, "f.json"); }, "at least two");
  PlanResult disc = good;
  disc.discretisation = "splines";
  expect_error([&] { mpm::validate_plan_for_tracking(robot(), disc, "f.json"); }, "f.json: discretisation");
  // The plan belongs to the embedded robot, not to a heavier one.
  expect_error([&] { mpm::validate_plan_for_tracking(heavier_platform(2), good, "f.json"); }, "f.json: knots[0].tau");
  mpm::TrackingOptions o;
  o.kd = -1;
  expect_error([&] { mpm::track_plan(robot(), robot(), good, o); }, "kd");
  o = {};
  o.dt = 0;
  expect_error([&] { mpm::track_plan(robot(), robot(), good, o); }, "dt");
}

// ---- CLI ---------------------------------------------------------------------------------------

std::string write_text(const std::string& stem, const std::string& text) {
  const fs::path p = fresh_path(stem);
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

std::string plan_file() {
  static const std::string path = write_text("trajectory.json", mpm::plan_result_to_json(case3()).dump(2) + "\n");
  return path;
}

std::string heavy_robot_file() {
  std::string yaml = mpm::default_model_yaml();
  const std::string key = "m_p: 0.8";
  const size_t at = yaml.find(key);
  EXPECT_NE(at, std::string::npos);
  yaml.replace(at, key.size(), "m_p: 1.2");
  return write_text("heavy.yaml", yaml);
}

void expect_exit2(const std::vector<std::string>& args, const std::vector<std::string>& names) {
  expect_failure(args, names);
  const CliRun r = run_mpm(args);
  EXPECT_EQ(r.exit_code, 2) << describe(args, r);
  EXPECT_EQ(r.err.rfind("mpm: error: ", 0), 0u) << describe(args, r);
}

TEST(TrackingCli, JsonObjectAndOutFolder) {
  const std::string dir = fresh_path("track-out").string();
  const std::vector<std::string> args = {"simulate", "--trajectory", plan_file(), "--out", dir, "--json"};
  const json j = run_json(args);
  ASSERT_TRUE(j.contains("max_joint_error")) << j.dump().substr(0, 500);
  EXPECT_LT(j["max_joint_error"].get<double>(), 1e-6);
  EXPECT_EQ(j["kp"].get<double>(), 400);
  EXPECT_EQ(j["kd"].get<double>(), 40);
  EXPECT_EQ(j["plan_status"], case3().status);
  EXPECT_NEAR(j["plan_duration"].get<double>(), case3().duration, 1e-12);
  for (const char* k : {"joint_error_rms", "joint_error_max", "final_joint_error", "max_abs_tau", "max_torque_excess",
                        "max_feedback_torque", "tau_min", "tau_max"})
    EXPECT_EQ(vec(j[k]).size(), 5u) << k;
  EXPECT_TRUE(j["torque_limits_exceeded"].is_boolean());
  // The files: the same object, and a CSV with one row per sample.
  const json written = json::parse(slurp(fs::path(dir) / "tracking.json"));
  EXPECT_EQ(written, j);
  const std::string csv = slurp(fs::path(dir) / "tracking.csv");
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv.substr(0, csv.find('\n') + 1), mpm::tracking_csv_header());
  const long rows = std::count(csv.begin(), csv.end(), '\n') - 1;
  EXPECT_EQ(rows, static_cast<long>(j["samples"].size()));
  const size_t columns = std::count(csv.begin(), csv.begin() + csv.find('\n'), ',') + 1;
  EXPECT_EQ(columns, 1u + 7 * 5 + 8 + 2);
  // Default --sample-every 10 on ~1 ms steps: samples ~10 ms apart, the last at the end.
  const json& samples = j["samples"];
  EXPECT_NEAR(samples.back()["t"].get<double>(), case3().duration, 1e-9);
}

TEST(TrackingCli, HeavierRobotGivesLargerErrorAndGainsAreTaken) {
  const json base = run_json({"simulate", "--trajectory", plan_file(), "--json"});
  const json heavy = run_json(
      {"simulate", "--trajectory", plan_file(), "--robot", heavy_robot_file(), "--kp", "100", "--kd", "20", "--json"});
  const json stiff = run_json(
      {"simulate", "--trajectory", plan_file(), "--robot", heavy_robot_file(), "--kp", "1600", "--kd", "80", "--json"});
  ASSERT_TRUE(heavy.contains("max_joint_error") && stiff.contains("max_joint_error") &&
              base.contains("max_joint_error"));
  EXPECT_GT(heavy["max_joint_error"].get<double>(), 1e3 * base["max_joint_error"].get<double>());
  EXPECT_LT(stiff["max_joint_error"].get<double>(), heavy["max_joint_error"].get<double>() / 8);
  EXPECT_EQ(stiff["kp"].get<double>(), 1600);
  EXPECT_EQ(stiff["kd"].get<double>(), 80);
}

TEST(TrackingCli, BadInputsExitTwoAndNameTheFile) {
  const std::string good = slurp(plan_file());
  // Missing.
  const std::string missing = (scratch_dir() / "no-such-trajectory.json").string();
  expect_exit2({"simulate", "--trajectory", missing, "--json"}, {missing, "cannot open"});
  // Empty, truncated, not JSON.
  const std::string empty = write_text("empty.json", "");
  expect_exit2({"simulate", "--trajectory", empty, "--json"}, {empty, "empty"});
  const std::string truncated = write_text("truncated.json", good.substr(0, good.size() / 2));
  expect_exit2({"simulate", "--trajectory", truncated, "--json"}, {truncated, "truncated"});
  const std::string garbage = write_text("garbage.json", "{\"status\": converged}");
  expect_exit2({"simulate", "--trajectory", garbage, "--json"}, {garbage, "malformed JSON"});
  // Valid JSON, not a result.
  const std::string array = write_text("array.json", "[1, 2, 3]");
  expect_exit2({"simulate", "--trajectory", array, "--json"}, {array});
  json j = json::parse(good);
  // Six joints instead of five.
  json six = j;
  six["knots"][0]["q"].push_back(0.0);
  const std::string six_path = write_text("six.json", six.dump());
  expect_exit2({"simulate", "--trajectory", six_path, "--json"}, {six_path, "knots[0].q", "5"});
  // NaN: JSON writes it as null (and a literal NaN is not JSON).
  json nan = j;
  nan["knots"][2]["tau"][3] = nullptr;
  const std::string nan_path = write_text("nan.json", nan.dump());
  expect_exit2({"simulate", "--trajectory", nan_path, "--json"}, {nan_path, "knots[2].tau[3]", "finite"});
  std::string literal = good;
  const size_t at = literal.find("\"duration\": ");
  ASSERT_NE(at, std::string::npos);
  literal.replace(at, std::string("\"duration\": ").size(), "\"duration\": NaN, \"x\": ");
  const std::string literal_path = write_text("literal-nan.json", literal);
  expect_exit2({"simulate", "--trajectory", literal_path, "--json"}, {literal_path, "malformed JSON"});
  // No knots (a failed solve).
  json none = j;
  none["knots"] = json::array();
  const std::string none_path = write_text("none.json", none.dump());
  expect_exit2({"simulate", "--trajectory", none_path, "--json"}, {none_path, "knots"});
  // Planned with another robot than the one named as the planning robot.
  expect_exit2({"simulate", "--trajectory", plan_file(), "--plan-robot", heavy_robot_file(), "--json"},
               {plan_file(), "tau", "--plan-robot"});
  // Options of the scenarios, and bad values.
  expect_exit2({"simulate", "--trajectory", plan_file(), "--scenario", "line", "--json"}, {"--scenario"});
  expect_exit2({"simulate", "--trajectory", plan_file(), "--kp", "nan", "--json"}, {"--kp"});
  expect_exit2({"simulate", "--trajectory", plan_file(), "--hold", "-1", "--json"}, {"--hold"});
  expect_exit2({"simulate", "--trajectory", plan_file(), "--initial-offset", "0", "0", "inf", "0", "0", "--json"},
               {"--initial-offset"});
  // An --out below a file: nothing written, exit 2.
  const std::string file = write_text("a-file", "x");
  expect_exit2({"simulate", "--trajectory", plan_file(), "--out", file + "/sub", "--json"}, {"--out"});
  EXPECT_EQ(slurp(file), "x");
}

}  // namespace
