// The `mpm` command line (SPEC.md §7), run as a real process: stdout and stderr are captured
// separately, --json output must be exactly one JSON object, and every bad input must give a
// non-zero exit, a message on stderr naming the input, and nothing on stdout.
//
// Reference numbers: ERRATA.md (platform position at the thesis start configuration) and
// SPEC.md §1/§2 (geometry, world pose b + R(phi) p); Jacobians are checked against an
// independent computation from the loop-closure equations and against finite differences of the
// CLI's own FK.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include <sstream>
#include <string>
#include <vector>

#include "mpm/model/model.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using namespace mpm_test;

std::vector<std::string> joints_args(const Eigen::Matrix<double, 5, 1>& q) {
  return {"--joints", num(q[0]), num(q[1]), num(q[2]), num(q[3]), num(q[4])};
}

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// ---- independent reference ------------------------------------------------------------------------

// SPEC.md §1 numbers.
constexpr double kA = 0.2, kB = 0.2, kE = 0.16, kU = 0.12, kD = 0.4, kH = 0.2, kR = 0.08, kLb = 0.1;
// ERRATA.md: platform position in frame B at th = (1.3, 0.8, 1.4).
const Eigen::Vector3d kStartPlatform(-0.1176100603272921, 0.013369270243835036, 0.3332355759827128);
const Eigen::Vector3d kStartTheta(1.3, 0.8, 1.4);

Eigen::Vector3d world_point(const Eigen::Vector3d& p, double xm, double ym, double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  const Eigen::Vector3d b(xm - kLb * c, ym - kLb * s, kH);
  return b + Eigen::Vector3d(c * p.x() - s * p.y(), s * p.x() + c * p.y(), p.z());
}

// A and B of SPEC §2 (A rows = (p + c_i - e_i - b_i)^T; B_ii = d/dth_i of the loop closure),
// phi_i = i pi/2.
void loop_closure_jacobians(const Eigen::Vector3d& p, const Eigen::Vector3d& th, Eigen::Matrix3d& A,
                            Eigen::Matrix3d& B) {
  B.setZero();
  for (int i = 0; i < 3; ++i) {
    const double phi = (i + 1) * std::numbers::pi / 2;
    const Eigen::Vector3d ui(std::cos(phi), std::sin(phi), 0);
    const Eigen::Vector3d bi =
        kB * Eigen::Vector3d(std::cos(th[i]) * ui.x(), std::cos(th[i]) * ui.y(), std::sin(th[i]));
    const Eigen::Vector3d w = p + kU * ui - kE * ui - bi;
    A.row(i) = w.transpose();
    const Eigen::Vector3d dbi =
        kB * Eigen::Vector3d(-std::sin(th[i]) * ui.x(), -std::sin(th[i]) * ui.y(), std::cos(th[i]));
    B(i, i) = w.dot(dbi);
  }
}

Eigen::Vector3d vec3(const json& a) {
  const auto v = vec(a);
  EXPECT_EQ(v.size(), 3u) << a.dump();
  return v.size() == 3 ? Eigen::Vector3d(v[0], v[1], v[2]) : Eigen::Vector3d::Constant(NAN);
}

Eigen::Vector4d vec4(const json& a) {
  const auto v = vec(a);
  EXPECT_EQ(v.size(), 4u) << a.dump();
  return v.size() == 4 ? Eigen::Vector4d(v[0], v[1], v[2], v[3]) : Eigen::Vector4d::Constant(NAN);
}

const std::vector<std::string> kStartJoints = {"--joints", "0", "0", "1.3", "0.8", "1.4"};

// ---- model --------------------------------------------------------------------------------------

TEST(Cli, ModelJsonHasLimitsGeometryAndMasses) {
  const json j = run_json({"model", "--json"});
  ASSERT_TRUE(j.contains("limits")) << j.dump();
  const json& L = j["limits"];
  for (const char* k : {"q_min", "q_max", "qd_max", "qdd_max", "qddd_max", "tau_min", "tau_max"}) {
    ASSERT_TRUE(L.contains(k)) << k;
    EXPECT_EQ(vec(L[k]).size(), 5u) << k << ": " << L[k].dump();
  }
  for (const char* k : {"h_min", "h_max"}) {
    ASSERT_TRUE(L.contains(k) && L[k].is_number()) << k;
  }
  EXPECT_GT(L["h_max"].get<double>(), L["h_min"].get<double>());
  // Thesis joint ranges (SPEC §1).
  const auto qmin = vec(L["q_min"]), qmax = vec(L["q_max"]);
  const std::vector<double> ref_min{-10, -10, 0.65, 0.65, 0.65}, ref_max{10, 10, 1.65, 1.65, 1.65};
  for (int i = 0; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(qmin[i], ref_min[i]) << i;
    EXPECT_DOUBLE_EQ(qmax[i], ref_max[i]) << i;
  }
  ASSERT_TRUE(j.contains("geometry"));
  const json& g = j["geometry"];
  const std::vector<std::pair<const char*, double>> geometry{{"a", 0.2},  {"b", 0.2},   {"e", 0.16},
                                                             {"u", 0.12}, {"d", 0.4},   {"h", 0.2},
                                                             {"r", 0.08}, {"l_a", 0.2}, {"l_b", 0.1}};
  for (auto [k, v] : geometry) {
    ASSERT_TRUE(g.contains(k)) << k;
    EXPECT_DOUBLE_EQ(g[k].get<double>(), v) << k;
  }
  // Masses (under "masses" and/or "inertia").
  ASSERT_TRUE(j.contains("masses") || j.contains("inertia")) << j.dump();
  const json& m = j.contains("masses") ? j["masses"] : j["inertia"];
  const std::vector<std::pair<const char*, double>> masses{{"m_a", 0.2}, {"m_b", 0.5}, {"m_p", 0.8}, {"m_c", 7.5}};
  for (auto [k, v] : masses) {
    ASSERT_TRUE(m.contains(k)) << k;
    EXPECT_DOUBLE_EQ(m[k].get<double>(), v) << k;
  }
}

TEST(Cli, RobotFileOptionGivesTheSameModelAsTheDefault) {
  const json def = run_json({"model", "--json"});
  const json shipped =
      run_json({"model", "--robot", std::string(MPM_SOURCE_DIR) + "/examples/robots/thesis.yaml", "--json"});
  EXPECT_EQ(def, shipped);
  // fk with the shipped file: same numbers.
  EXPECT_EQ(run_json(concat({"fk", "--json"}, kStartJoints)),
            run_json(concat({"fk", "--json", "--robot", std::string(MPM_SOURCE_DIR) + "/examples/robots/thesis.yaml"},
                            kStartJoints)));
}

TEST(Cli, RobotFileOptionIsHonoured) {
  // A robot with a longer upper link reaches a different platform position.
  std::string text = mpm::default_model_yaml();
  const auto pos = text.find("\n  a: 0.2");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 9, "\n  a: 0.25");
  const fs::path f = fresh_path("robot-long-a") += ".yaml";
  std::ofstream(f) << text;
  const json m = run_json({"model", "--robot", f.string(), "--json"});
  EXPECT_DOUBLE_EQ(m["geometry"]["a"].get<double>(), 0.25);
  const json fk = run_json(concat({"fk", "--robot", f.string(), "--json"}, kStartJoints));
  const Eigen::Vector3d p = vec3(fk["platform"]);
  EXPECT_GT((p - kStartPlatform).norm(), 1e-3);
  // Still on the loop closure with a = 0.25: |p + c_i - e_i - b_i| = 0.25.
  Eigen::Matrix3d A, B;
  loop_closure_jacobians(p, kStartTheta, A, B);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(A.row(i).norm(), 0.25, 1e-12) << "limb " << i;
}

TEST(Cli, BadRobotFilesAreRejected) {
  const std::string base = mpm::default_model_yaml();
  {
    const fs::path f = fresh_path("robot-unknown") += ".yaml";
    std::ofstream(f) << base << "wheelbase: 0.5\n";
    expect_failure({"model", "--robot", f.string(), "--json"}, {"wheelbase", f.string()});
    expect_failure(concat({"fk", "--robot", f.string(), "--json"}, kStartJoints), {"wheelbase"});
  }
  {
    std::string text = base;
    const auto pos = text.find("\n  m_c: 7.5");
    ASSERT_NE(pos, std::string::npos);
    text.replace(pos, 11, "\n  m_c: .nan");
    const fs::path f = fresh_path("robot-nan") += ".yaml";
    std::ofstream(f) << text;
    expect_failure({"model", "--robot", f.string(), "--json"}, {"inertia.m_c", "finite"});
    expect_failure({"ik", "--robot", f.string(), "--platform", "0", "0", "0.3", "--json"}, {"inertia.m_c"});
  }
  expect_failure({"model", "--robot", "/nonexistent/mpm-robot.yaml", "--json"}, {"/nonexistent/mpm-robot.yaml"});
}

// ---- fk -----------------------------------------------------------------------------------------

TEST(Cli, FkAtTheStartConfigurationMatchesTheReference) {
  const json j = run_json(concat({"fk", "--json"}, kStartJoints));
  for (const char* k : {"platform", "pose", "jacobian", "jacobian_parallel", "det_a", "det_b", "singularity",
                        "condition_number", "manipulability"})
    ASSERT_TRUE(j.contains(k)) << "missing " << k << " in " << j.dump();
  const Eigen::Vector3d p = vec3(j["platform"]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p[i], kStartPlatform[i], 1e-12) << i;
  // Base at the origin: pose = b + p with b = (-l_b, 0, h), phi = 0.
  const Eigen::Vector4d pose = vec4(j["pose"]);
  const Eigen::Vector3d w = world_point(kStartPlatform, 0, 0, 0);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(pose[i], w[i], 1e-12) << i;
  EXPECT_EQ(pose[3], 0.0);

  const Eigen::MatrixXd J = mat(j["jacobian"], 4, 5);
  const Eigen::MatrixXd Jp = mat(j["jacobian_parallel"], 3, 3);
  // Independent A, B and J_p = A^-1 B from the loop closure at the reference platform position.
  Eigen::Matrix3d A, B;
  loop_closure_jacobians(kStartPlatform, kStartTheta, A, B);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(A.row(i).norm(), kA, 1e-12) << "loop closure, limb " << i;
  // ERRATA K6: diag B = (0.022960, 0.035299, 0.021846) at the start configuration.
  EXPECT_NEAR(B(0, 0), 0.022960, 5e-7);
  EXPECT_NEAR(B(1, 1), 0.035299, 5e-7);
  EXPECT_NEAR(B(2, 2), 0.021846, 5e-7);
  const Eigen::Matrix3d Jp_ref = A.inverse() * B;
  EXPECT_LT((Jp - Jp_ref).cwiseAbs().maxCoeff(), 1e-10) << "Jp =\n" << Jp << "\nref =\n" << Jp_ref;
  EXPECT_NEAR(j["det_a"].get<double>(), A.determinant(), 1e-12);
  EXPECT_NEAR(j["det_b"].get<double>(), B.determinant(), 1e-14);
  EXPECT_EQ(j["singularity"], "none");
  // J (ERRATA K9) at phi = 0: Delta block = [J_p rows 1..3; 0], phi row = [-r/d, r/d, 0, 0, 0].
  EXPECT_LT((J.block(0, 2, 3, 3) - Jp_ref).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT(J.block(3, 2, 1, 3).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(J(3, 0), -kR / kD, 1e-15);
  EXPECT_NEAR(J(3, 1), kR / kD, 1e-15);
  EXPECT_EQ(J(2, 0), 0.0);
  EXPECT_EQ(J(2, 1), 0.0);
  // Condition number and manipulability of the printed J (SPEC §2: sqrt(det J J^T)).
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  const auto& sv = svd.singularValues();
  EXPECT_NEAR(j["condition_number"].get<double>(), sv[0] / sv[3], 1e-9 * sv[0] / sv[3]);
  const double manip = std::sqrt((J * J.transpose()).determinant());
  EXPECT_NEAR(j["manipulability"].get<double>(), manip, 1e-9 * manip);
}

TEST(Cli, FkWithABaseComposesTheWorldPose) {
  const double xm = 1, ym = 2, phi = 0.5;
  const json j = run_json(concat({"fk", "--base", "1", "2", "0.5", "--json"}, kStartJoints));
  const Eigen::Vector3d p = vec3(j["platform"]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p[i], kStartPlatform[i], 1e-12) << i;
  const Eigen::Vector4d pose = vec4(j["pose"]);
  const Eigen::Vector3d w = world_point(kStartPlatform, xm, ym, phi);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(pose[i], w[i], 1e-12) << i;
  EXPECT_NEAR(pose[3], phi, 1e-15);

  // J: the Delta block is R(phi) J_p, and the wheel columns are the velocity of P carried by
  // the base: v [c, s] + omega z x R(phi) (p_x - l_b, p_y), v = r/2 (wL + wR), omega = r/d (wR - wL).
  const Eigen::MatrixXd J = mat(j["jacobian"], 4, 5);
  Eigen::Matrix3d A, B;
  loop_closure_jacobians(kStartPlatform, kStartTheta, A, B);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((J.block(0, 2, 3, 3) - R * A.inverse() * B).cwiseAbs().maxCoeff(), 1e-10) << J;
  const double c = std::cos(phi), s = std::sin(phi);
  const Eigen::Vector2d arm(c * (kStartPlatform.x() - kLb) - s * kStartPlatform.y(),
                            s * (kStartPlatform.x() - kLb) + c * kStartPlatform.y());
  const Eigen::Vector2d z_cross_arm(-arm.y(), arm.x());
  const Eigen::Vector2d colL = kR / 2 * Eigen::Vector2d(c, s) - kR / kD * z_cross_arm;
  const Eigen::Vector2d colR = kR / 2 * Eigen::Vector2d(c, s) + kR / kD * z_cross_arm;
  EXPECT_NEAR(J(0, 0), colL.x(), 1e-12);
  EXPECT_NEAR(J(1, 0), colL.y(), 1e-12);
  EXPECT_NEAR(J(0, 1), colR.x(), 1e-12);
  EXPECT_NEAR(J(1, 1), colR.y(), 1e-12);
  EXPECT_NEAR(J(3, 0), -kR / kD, 1e-15);
  EXPECT_NEAR(J(3, 1), kR / kD, 1e-15);
}

TEST(Cli, WheelAnglesDoNotMoveTheEndEffector) {
  const json a = run_json(concat({"fk", "--base", "1", "2", "0.5", "--json"}, kStartJoints));
  const json b = run_json({"fk", "--base", "1", "2", "0.5", "--joints", "3.5", "-7.25", "1.3", "0.8", "1.4", "--json"});
  const Eigen::Vector4d pa = vec4(a["pose"]), pb = vec4(b["pose"]);
  EXPECT_LT((pa - pb).cwiseAbs().maxCoeff(), 1e-15) << pa.transpose() << " vs " << pb.transpose();
  EXPECT_LT((vec3(a["platform"]) - vec3(b["platform"])).cwiseAbs().maxCoeff(), 1e-15);
  // ... while the base pose does.
  const json c = run_json(concat({"fk", "--base", "1.5", "2", "0.5", "--json"}, kStartJoints));
  EXPECT_NEAR(vec4(c["pose"])[0] - pa[0], 0.5, 1e-12);
}

TEST(Cli, FkJacobianMatchesFiniteDifferencesOfFk) {
  // Central differences of the CLI's own pose over the Delta angles, at a rotated base.
  const Eigen::Matrix<double, 5, 1> q0 = (Eigen::Matrix<double, 5, 1>() << 0.3, -0.2, 1.1, 1.2, 0.95).finished();
  const std::vector<std::string> base = {"--base", "-0.4", "0.7", "2.2"};
  const json j0 = run_json(concat(concat({"fk", "--json"}, base), joints_args(q0)));
  const Eigen::MatrixXd J = mat(j0["jacobian"], 4, 5);
  const double step = 1e-6;
  for (int k = 2; k < 5; ++k) {
    Eigen::Matrix<double, 5, 1> qp = q0, qm = q0;
    qp[k] += step;
    qm[k] -= step;
    const Eigen::Vector4d pp = vec4(run_json(concat(concat({"fk", "--json"}, base), joints_args(qp)))["pose"]);
    const Eigen::Vector4d pm = vec4(run_json(concat(concat({"fk", "--json"}, base), joints_args(qm)))["pose"]);
    const Eigen::Vector4d fd = (pp - pm) / (2 * step);
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(J(r, k), fd[r], 1e-8) << "J(" << r << "," << k << ")";
  }
}

// ---- ik -----------------------------------------------------------------------------------------

TEST(Cli, IkOfTheReferencePlatformReturnsTheStartAngles) {
  const CliRun r = run_mpm(
      {"ik", "--platform", num(kStartPlatform.x()), num(kStartPlatform.y()), num(kStartPlatform.z()), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["reachable"], true);
  const Eigen::Vector3d th = vec3(j["delta"]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(th[i], kStartTheta[i], 1e-10) << i;
}

TEST(Cli, IkOfAnUnreachablePointSaysSo) {
  const CliRun r = run_mpm({"ik", "--platform", "1", "1", "1", "--json"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["reachable"], false);
  ASSERT_TRUE(j.contains("delta"));
  EXPECT_TRUE(j["delta"].is_null());
  // Below the base plane, on the axis: no angle in [0.65, 1.65] closes the loops there.
  const json low = run_json({"ik", "--platform", "0", "0", "-0.05", "--json"});
  EXPECT_EQ(low["reachable"], false);
  EXPECT_TRUE(low["delta"].is_null());
}

TEST(Cli, IkFromAWorldPointIsConsistentWithFk) {
  const std::vector<std::vector<std::string>> bases = {{"0", "0", "0"}, {"1", "2", "0.5"}, {"-3.5", "0.25", "-2.8"}};
  const std::vector<Eigen::Vector3d> thetas = {kStartTheta, {1.1, 1.2, 1.1}, {0.9, 1.1, 1.3}};
  for (const auto& b : bases) {
    for (const auto& th : thetas) {
      SCOPED_TRACE("base " + b[0] + " " + b[1] + " " + b[2]);
      const json fk = run_json(
          {"fk", "--base", b[0], b[1], b[2], "--joints", "0.4", "-1", num(th[0]), num(th[1]), num(th[2]), "--json"});
      const Eigen::Vector4d pose = vec4(fk["pose"]);
      const json ik =
          run_json({"ik", "--pose", num(pose[0]), num(pose[1]), num(pose[2]), "--base", b[0], b[1], b[2], "--json"});
      ASSERT_EQ(ik["reachable"], true) << ik.dump();
      const Eigen::Vector3d back = vec3(ik["delta"]);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(back[i], th[i], 1e-9) << i;
    }
  }
  // The reference start point in the world at base (1, 2, 0.5), computed independently.
  const Eigen::Vector3d w = world_point(kStartPlatform, 1, 2, 0.5);
  const json ik = run_json({"ik", "--pose", num(w.x()), num(w.y()), num(w.z()), "--base", "1", "2", "0.5", "--json"});
  ASSERT_EQ(ik["reachable"], true) << ik.dump();
  const Eigen::Vector3d th = vec3(ik["delta"]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(th[i], kStartTheta[i], 1e-10) << i;
  // The same world point seen from a base 1 m away is out of reach: exit 0, reachable false.
  const CliRun far = run_mpm({"ik", "--pose", num(w.x()), num(w.y()), num(w.z()), "--base", "2", "2", "0.5", "--json"});
  EXPECT_EQ(far.exit_code, 0) << far.err;
  const json jf = json::parse(far.out);
  EXPECT_EQ(jf["reachable"], false);
  EXPECT_TRUE(jf["delta"].is_null());
}

// ---- workspace ----------------------------------------------------------------------------------

TEST(Cli, WorkspaceJsonHasPoints) {
  const json j = run_json({"workspace", "--resolution", "6", "--json"});
  ASSERT_TRUE(j.contains("points")) << j.dump().substr(0, 500);
  ASSERT_TRUE(j["points"].is_array());
  ASSERT_FALSE(j["points"].empty());
  EXPECT_LE(j["points"].size(), 6u * 6u * 6u);
  // Every point is reachable: IK of its platform position gives its angles, within the limits.
  int checked = 0;
  for (const json& pt : j["points"]) {
    ASSERT_TRUE(pt.contains("platform"));
    const Eigen::Vector3d p = vec3(pt["platform"]);
    if (pt.contains("delta")) {
      const Eigen::Vector3d th = vec3(pt["delta"]);
      for (int i = 0; i < 3; ++i) {
        EXPECT_GE(th[i], 0.65 - 1e-12);
        EXPECT_LE(th[i], 1.65 + 1e-12);
      }
      Eigen::Matrix3d A, B;
      loop_closure_jacobians(p, th, A, B);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(A.row(i).norm(), kA, 1e-9) << "loop closure";
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

// ---- bad arguments ----------------------------------------------------------------------------

TEST(Cli, BadArgumentsAreRejected) {
  expect_failure({"fk", "--joints", "1", "2", "3", "--json"}, {"--joints"});  // count
  expect_failure({"fk", "--joints", "0", "0", "1.3", "0.8", "1.4", "1", "--json"}, {"--joints"});
  expect_failure({"fk", "--joints", "a", "b", "c", "d", "e", "--json"}, {"--joints"});    // not numbers
  expect_failure({"fk", "--joints", "0", "0", "nan", "1", "1", "--json"}, {"--joints"});  // NaN
  expect_failure({"fk", "--joints", "0", "0", "1", "inf", "1", "--json"}, {"--joints"});  // inf
  expect_failure({"fk", "--joints", "0", "0", "3", "1", "1", "--json"}, {"--joints"});    // range
  expect_failure({"fk", "--joints", "11", "0", "1", "1", "1", "--json"}, {"--joints"});   // wheel range
  expect_failure({"fk", "--json"}, {"--joints"});                                         // missing
  expect_failure(concat({"fk", "--base", "0", "0", "--json"}, kStartJoints), {"--base"});
  expect_failure(concat({"fk", "--base", "0", "nan", "0", "--json"}, kStartJoints), {"--base"});
  expect_failure(concat({"fk", "--bogus", "--json"}, kStartJoints), {"--bogus"});
  expect_failure({"ik", "--platform", "0", "0", "--json"}, {"--platform"});
  expect_failure({"ik", "--platform", "0", "x", "0.3", "--json"}, {"--platform"});
  expect_failure({"ik", "--platform", "0", "nan", "0.3", "--json"}, {"--platform"});
  expect_failure({"ik", "--pose", "0", "0", "inf", "--json"}, {"--pose"});
  expect_failure({"ik", "--json"}, {"--platform", "--pose"});  // missing
  expect_failure({"workspace", "--resolution", "x", "--json"}, {"--resolution"});
  expect_failure({"workspace", "--resolution", "1", "--json"}, {"resolution"});
  expect_failure({"frobnicate", "--json"}, {"frobnicate"});  // subcommand
  expect_failure({}, {"subcommand"});
}

TEST(Cli, HelpMentionsTheOptions) {
  const CliRun top = run_mpm({"--help"});
  EXPECT_EQ(top.exit_code, 0) << top.err;
  for (const char* s : {"model", "fk", "ik", "workspace"})
    EXPECT_NE(top.out.find(s), std::string::npos) << s << "\n" << top.out;
  const CliRun fk = run_mpm({"fk", "--help"});
  EXPECT_EQ(fk.exit_code, 0) << fk.err;
  for (const char* s : {"--joints", "--base", "--robot", "--json"})
    EXPECT_NE(fk.out.find(s), std::string::npos) << s << "\n" << fk.out;
  const CliRun ik = run_mpm({"ik", "--help"});
  EXPECT_EQ(ik.exit_code, 0) << ik.err;
  for (const char* s : {"--platform", "--pose", "--base", "--json"})
    EXPECT_NE(ik.out.find(s), std::string::npos) << s << "\n" << ik.out;
}

TEST(Cli, TextOutputWithoutJson) {
  // Without --json the commands print text (and still succeed).
  const CliRun r = run_mpm(concat({"fk"}, kStartJoints));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(r.out.empty());
  EXPECT_NE(r.out.find("platform"), std::string::npos) << r.out;
}

}  // namespace
