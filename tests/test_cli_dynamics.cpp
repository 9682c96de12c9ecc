// `mpm profile`, `mpm dynamics` and `mpm simulate` run as real processes (SPEC.md §7): stdout and
// stderr are captured separately, --json output must be exactly one JSON object, and every bad
// input must give a non-zero exit, a message on stderr naming the input, and nothing on stdout.
//
//
// Reference numbers: ERRATA.md (cycloid duration, gravity torques and mass-matrix diagonal at
// the thesis start configuration). Everything else is physics: the equation of motion
// tau = M qdd + c + g holds between the printed terms, c is quadratic in qd and zero at rest,
// the mass matrix is symmetric positive definite, the energy at rest is the potential energy,
// and the profile's samples are the cycloid sampled with its own boundary conditions.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using namespace mpm_test;

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
constexpr double kPi = 3.14159265358979323846;

Vec5 vec5(const json& a) {
  const auto v = vec(a);
  EXPECT_EQ(v.size(), 5u) << a.dump();
  Vec5 out = Vec5::Constant(NAN);
  for (size_t i = 0; i < v.size() && i < 5; ++i) out[static_cast<int>(i)] = v[i];
  return out;
}

std::vector<std::string> five(const std::string& flag, const Vec5& q) {
  return {flag, num(q[0]), num(q[1]), num(q[2]), num(q[3]), num(q[4])};
}

const Vec5 kStart = (Vec5() << 0, 0, 1.3, 0.8, 1.4).finished();
const Vec5 kGoal = (Vec5() << 1, 0.8, 1.1, 1.2, 1.1).finished();
const std::vector<std::string> kStartJoints = {"--joints", "0", "0", "1.3", "0.8", "1.4"};

// ---- profile ----------------------------------------------------------------------------------

TEST(CliProfile, ThesisCaseMatchesErrata) {
  const json j =
      run_json({"profile", "--from", "0", "0", "1.3", "0.8", "1.4", "--to", "1", "0.8", "1.1", "1.2", "1.1", "--json"});
  ASSERT_TRUE(j.contains("duration") && j["duration"].is_number()) << j.dump().substr(0, 500);
  const double T = j["duration"].get<double>();
  EXPECT_NEAR(T, 1.1209982432796, 1e-9);
  EXPECT_NEAR(T, std::sqrt(2 * kPi / 5), 1e-12);  // thL's acceleration limit (ERRATA)
  const Vec5 Tj = vec5(j["per_joint"]);
  const Vec5 errata_tj = (Vec5() << 1.120998, 1.002651, 0.540514, 0.708982, 0.618734).finished();
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(Tj[i], errata_tj[i], 1e-6) << i;
  EXPECT_DOUBLE_EQ(T, Tj.maxCoeff());

  ASSERT_TRUE(j.contains("samples") && j["samples"].is_array());
  const json& S = j["samples"];
  ASSERT_GE(S.size(), 2u);
  double prev_t = -1;
  Vec5 max_qd = Vec5::Zero(), max_qdd = Vec5::Zero();
  for (size_t k = 0; k < S.size(); ++k) {
    const json& s = S[k];
    for (const char* key : {"t", "q", "qd", "qdd", "tau"}) ASSERT_TRUE(s.contains(key)) << key << " in sample " << k;
    const double t = s["t"].get<double>();
    EXPECT_GT(t, prev_t);
    prev_t = t;
    const Vec5 q = vec5(s["q"]), qd = vec5(s["qd"]), qdd = vec5(s["qdd"]), tau = vec5(s["tau"]);
    EXPECT_TRUE(tau.allFinite());
    // The cycloid itself: q = q_I + dq (s - sin(2 pi s)/(2 pi)), s = t/T, and its derivatives.
    const double sn = t / T, w = 2 * kPi * sn;
    const Vec5 dq = kGoal - kStart;
    EXPECT_LE((q - (kStart + dq * (sn - std::sin(w) / (2 * kPi)))).norm(), 1e-12) << "sample " << k;
    EXPECT_LE((qd - dq * (1 - std::cos(w)) / T).norm(), 1e-12) << "sample " << k;
    EXPECT_LE((qdd - dq * 2 * kPi * std::sin(w) / (T * T)).norm(), 1e-11) << "sample " << k;
    max_qd = max_qd.cwiseMax(qd.cwiseAbs());
    max_qdd = max_qdd.cwiseMax(qdd.cwiseAbs());
  }
  EXPECT_EQ(S.front()["t"].get<double>(), 0);
  EXPECT_NEAR(S.back()["t"].get<double>(), T, 1e-12);
  EXPECT_LE((vec5(S.front()["q"]) - kStart).norm(), 1e-15);
  EXPECT_LE((vec5(S.back()["q"]) - kGoal).norm(), 1e-14);
  EXPECT_LE(vec5(S.front()["qd"]).norm() + vec5(S.back()["qd"]).norm(), 1e-14);
  // Limits hold (defaults 2 rad/s, 5 rad/s^2; the default 81 samples include s = 1/4).
  EXPECT_LE(max_qd.maxCoeff(), 2 + 1e-12);
  EXPECT_LE(max_qdd.maxCoeff(), 5 + 1e-12);
  if ((S.size() - 1) % 4 == 0) {
    EXPECT_NEAR(max_qdd[0], 5, 1e-9);
  }
  // The first sample is at rest: its torques are the gravity torques (ERRATA).
  const Vec5 g_ref = (Vec5() << 0, 0, 0.660493975635, 2.46003251843, 0.345644152585).finished();
  EXPECT_LE((vec5(S.front()["tau"]) - g_ref).cwiseAbs().maxCoeff(), 1e-9);
  // Max |tau| of the coupled model along the cycloid (ERRATA, 81 samples).
  if (j.contains("max_abs_tau")) {
    const Vec5 mt = vec5(j["max_abs_tau"]);
    const Vec5 errata = (Vec5() << 0.240, 0.194, 2.752, 2.675, 2.767).finished();
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(mt[i], errata[i], 1e-3) << i;
  }
}

// A sample's torque equals what `mpm dynamics` says at the same state (two subcommands, one model).
TEST(CliProfile, SampleTorqueEqualsDynamicsAtTheSameState) {
  const json j = run_json(
      concat(concat(concat({"profile"}, five("--from", kStart)), five("--to", kGoal)), {"--samples", "9", "--json"}));
  ASSERT_TRUE(j.contains("samples"));
  ASSERT_EQ(j["samples"].size(), 9u);
  for (int k : {2, 5}) {
    const json& s = j["samples"][k];
    const Vec5 q = vec5(s["q"]), qd = vec5(s["qd"]), qdd = vec5(s["qdd"]);
    const json d = run_json(concat(concat(concat({"dynamics"}, five("--joints", q)), five("--qd", qd)),
                                   concat(five("--qdd", qdd), {"--json"})));
    EXPECT_LE((vec5(d["tau"]) - vec5(s["tau"])).norm(), 1e-12 * (1 + vec5(s["tau"]).norm())) << "sample " << k;
  }
}

// ---- dynamics ---------------------------------------------------------------------------------

TEST(CliDynamics, AtRestAtTheStartConfiguration) {
  const json dj = run_json(concat(concat({"dynamics"}, kStartJoints), {"--json"}));
  for (const char* key : {"tau", "mass_matrix", "gravity", "coriolis", "energy"})
    ASSERT_TRUE(dj.contains(key)) << key << ": " << dj.dump().substr(0, 500);
  const Vec5 tau = vec5(dj["tau"]), g = vec5(dj["gravity"]), c = vec5(dj["coriolis"]);
  const Eigen::MatrixXd M = mat(dj["mass_matrix"], 5, 5);
  // ERRATA reference numbers.
  const Vec5 g_ref = (Vec5() << 0, 0, 0.660493975635, 2.46003251843, 0.345644152585).finished();
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(g[i], g_ref[i], 1e-9) << i;
  const Vec5 diag_ref = (Vec5() << 0.0456, 0.0447, 0.0480, 0.0749, 0.0462).finished();
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(M(i, i), diag_ref[i], 5e-5) << i;
  // Symmetric positive definite.
  EXPECT_LE((M - M.transpose()).norm(), 1e-14 * M.norm());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (M + M.transpose()));
  EXPECT_GT(es.eigenvalues().minCoeff(), 0);
  // At rest: no velocity terms, tau = gravity, energy = potential energy.
  EXPECT_LE(c.cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LE((tau - g).cwiseAbs().maxCoeff(), 1e-15);
  ASSERT_TRUE(dj["energy"].is_number());
  EXPECT_TRUE(std::isfinite(dj["energy"].get<double>()));
  if (dj.contains("kinetic_energy") && dj.contains("potential_energy")) {
    EXPECT_EQ(dj["kinetic_energy"].get<double>(), 0);
    EXPECT_NEAR(dj["energy"].get<double>(), dj["potential_energy"].get<double>(), 1e-12);
  }
  // Potential energy is positive (every mass is above the floor, the zero level) and the whole
  // robot (~10.3 kg) sits below 1 m: 0 < E < 10.3 * 9.81 * 1.
  EXPECT_GT(dj["energy"].get<double>(), 0);
  EXPECT_LT(dj["energy"].get<double>(), 10.3 * 9.81);
}

TEST(CliDynamics, EquationOfMotionAndQuadraticCoriolis) {
  const Vec5 qd = (Vec5() << 0.7, -0.4, 0.9, -1.1, 0.5).finished();
  const Vec5 qdd = (Vec5() << 1.5, -2.0, 3.0, 0.5, -1.0).finished();
  const Vec5 q = (Vec5() << 0.3, -0.2, 1.2, 1.0, 1.35).finished();
  const json j = run_json(concat(concat(concat({"dynamics"}, five("--joints", q)), five("--qd", qd)),
                                 concat(five("--qdd", qdd), {"--json"})));
  const Vec5 tau = vec5(j["tau"]), g = vec5(j["gravity"]), c = vec5(j["coriolis"]);
  const Eigen::MatrixXd M = mat(j["mass_matrix"], 5, 5);
  Vec5 f = Vec5::Zero();
  if (j.contains("friction")) f = vec5(j["friction"]);
  const Vec5 sum = M * qdd + c + g + f;
  EXPECT_LE((tau - sum).norm(), 1e-12 * (1 + tau.norm())) << "tau = M qdd + c + g + f";
  EXPECT_GT(c.norm(), 1e-4) << "the coupled model has velocity terms (ERRATA D5)";
  // c is quadratic in qd: doubling qd multiplies it by 4 (gravity and M unchanged).
  const json j2 = run_json(concat(concat(concat({"dynamics"}, five("--joints", q)), five("--qd", Vec5(2 * qd))),
                                  concat(five("--qdd", qdd), {"--json"})));
  const Vec5 c2 = vec5(j2["coriolis"]);
  EXPECT_LE((c2 - 4 * c).norm(), 1e-12 * c2.norm());
  EXPECT_LE((vec5(j2["gravity"]) - g).norm(), 1e-15);
  EXPECT_LE((mat(j2["mass_matrix"], 5, 5) - M).norm(), 1e-15);
  // Reversing qd leaves c unchanged (quadratic form); qdd = 0 leaves tau = c + g.
  const json j3 =
      run_json(concat(concat({"dynamics"}, five("--joints", q)), concat(five("--qd", Vec5(-qd)), {"--json"})));
  EXPECT_LE((vec5(j3["coriolis"]) - c).norm(), 1e-12 * c.norm());
  EXPECT_LE((vec5(j3["tau"]) - c - g).norm(), 1e-12 * (c + g).norm());
  // Kinetic energy 1/2 qd^T M qd.
  if (j.contains("kinetic_energy")) {
    EXPECT_NEAR(j["kinetic_energy"].get<double>(), 0.5 * qd.dot(M * qd), 1e-12);
  }
  // The wheel angles and the base pose do not change the dynamics (flat floor).
  Vec5 q_shift = q;
  q_shift[0] += 2.5;
  q_shift[1] -= 1.0;
  const json j4 = run_json(concat(concat(concat({"dynamics"}, five("--joints", q_shift)), five("--qd", qd)),
                                  concat(five("--qdd", qdd), {"--base", "1", "-2", "0.7", "--json"})));
  EXPECT_LE((vec5(j4["tau"]) - tau).norm(), 1e-12 * tau.norm());
}

// ---- simulate ---------------------------------------------------------------------------------

void check_simulation(const std::string& scenario) {
  const json j = run_json({"simulate", "--scenario", scenario, "--json"});
  for (const char* key : {"max_position_error", "final_position_error", "final_heading_error", "samples"})
    ASSERT_TRUE(j.contains(key)) << scenario << ": " << key;
  EXPECT_LT(j["final_position_error"].get<double>(), 1e-4) << scenario;
  EXPECT_LT(std::abs(j["final_heading_error"].get<double>()), 1e-4) << scenario;
  // The error starts at the initial error (0.01, -0.01, 0.005) m and decays; the maximum is at
  // least that (the desired point moves away while the robot starts at rest).
  const double e0 = std::sqrt(0.01 * 0.01 * 2 + 0.005 * 0.005);
  const double max_err = j["max_position_error"].get<double>();
  EXPECT_GE(max_err, e0 - 1e-12) << scenario;
  EXPECT_LT(max_err, 2 * e0) << scenario;
  const json& S = j["samples"];
  ASSERT_TRUE(S.is_array());
  ASSERT_GE(S.size(), 10u);
  EXPECT_EQ(S.front()["t"].get<double>(), 0);
  EXPECT_NEAR(S.back()["t"].get<double>(), 10, 1e-9);
  EXPECT_NEAR(S.front()["position_error"].get<double>(), e0, 1e-12);
  double max_sampled = 0;
  for (const json& s : S) max_sampled = std::max(max_sampled, s["position_error"].get<double>());
  EXPECT_LE(max_sampled, max_err);
  EXPECT_NEAR(S.back()["position_error"].get<double>(), j["final_position_error"].get<double>(), 1e-15);
  // The recorded error is |P_d - P| of the recorded poses.
  for (size_t k = 0; k < S.size(); k += 97) {
    const auto p = vec(S[k]["pose"]), pd = vec(S[k]["pose_desired"]);
    ASSERT_EQ(p.size(), 4u);
    ASSERT_EQ(pd.size(), 4u);
    const double e =
        std::sqrt((pd[0] - p[0]) * (pd[0] - p[0]) + (pd[1] - p[1]) * (pd[1] - p[1]) + (pd[2] - p[2]) * (pd[2] - p[2]));
    EXPECT_NEAR(S[k]["position_error"].get<double>(), e, 1e-12);
  }
  // The base moves (nonholonomic base drives the locus).
  const auto b0 = vec(S.front()["base"]), b1 = vec(S.back()["base"]);
  ASSERT_EQ(b1.size(), 3u);
  EXPECT_GT(std::hypot(b1[0] - b0[0], b1[1] - b0[1]), 0.1) << scenario;
}

TEST(CliSimulate, LineConverges) { check_simulation("line"); }
TEST(CliSimulate, ParabolaConverges) { check_simulation("parabola"); }

// ---- bad input ----------------------------------------------------------------------------------

TEST(CliDynamicsBadInput, NamesTheArgument) {
  expect_failure({"dynamics", "--joints", "0", "0", "nan", "1", "1", "--json"}, {"--joints"});
  expect_failure({"dynamics", "--joints", "0", "0", "1.3", "0.8", "1.4", "--qd", "1", "2", "3", "4", "--json"},
                 {"--qd"});
  expect_failure({"dynamics", "--joints", "0", "0", "1.3", "0.8", "1.4", "--qdd", "1", "inf", "3", "4", "5", "--json"},
                 {"--qdd"});
  expect_failure({"dynamics", "--joints", "0", "0", "1.3", "0.8", "3.0", "--json"}, {"--joints", "th3"});
  expect_failure(
      {"profile", "--from", "0", "0", "1.9", "0.8", "1.4", "--to", "1", "0.8", "1.1", "1.2", "1.1", "--json"},
      {"--from", "th1"});
  expect_failure(
      {"profile", "--from", "0", "0", "1.3", "0.8", "1.4", "--to", "1", "0.8", "1.1", "1.2", "nan", "--json"},
      {"--to"});
  expect_failure({"simulate", "--scenario", "circle", "--json"}, {"--scenario", "circle"});
  expect_failure({"simulate", "--duration", "-1", "--json"}, {"duration"});
  expect_failure({"simulate", "--dt", "0", "--json"}, {"dt"});
  expect_failure({"simulate", "--kp", "nan", "--json"}, {"kp"});
}

}  // namespace
