// NeFIK (learned Delta IK): held-out accuracy against the closed-form IK, the FK closure of its
// answers, the feature geometry, JSON round trips, refusal of other robots and bad files, CLI.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>

#include "cli_runner.hpp"
#include "mpm/io/error.hpp"
#include "mpm/kinematics/delta.hpp"
#include "mpm/learning/nefik.hpp"

#include "count_mallocs.hpp"  // Eigen's heap goes through malloc: what tells whether nefik_ik allocates

namespace {

using namespace mpm;
using namespace mpm::learning;
using mpm_test::expect_failure;
using mpm_test::fresh_path;
using mpm_test::run_json;

// A model trained once for the training test (a few seconds): the default options but a seed of
// its own.
const NefikModel& trained() {
  static const NefikModel m = [] {
    NefikTrainOptions o = default_nefik_train_options();
    o.seed = 7;
    o.anfis.seed = 7;
    return train_nefik(default_model(), o);
  }();
  return m;
}

// The shipped model (trained by the same code): for the tests whose subject is a model's
// queries, files or checks rather than training, so that only the training tests pay for one.
const NefikModel& shipped() {
  static const NefikModel m =
      load_nefik(std::string(MPM_SOURCE_DIR) + "/examples/models/nefik_default.json", default_model());
  return m;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

TEST(Nefik, FeaturesSatisfyTheLimbClosureAtTheClosedFormAngle) {
  // The features describe each limb's closure at its IK angle; and limb i's
  // features at p equal limb 0's at p rotated by -(phi_i - phi_0) (the limbs are one limb, turned).
  const Model& model = default_model();
  Eigen::MatrixXd P, T;
  sample_nefik_positions(model, 200, 3, P, T);
  for (int k = 0; k < P.rows(); ++k) {
    const Vector3 p = P.row(k).transpose();
    for (int i = 0; i < 3; ++i) {
      // Features (rho, z, s = R sin beta): at the working root th = alpha - beta,
      // rho sin th - z cos th = -R sin beta = -s.
      const Eigen::Vector3d f = nefik_features(model, i, p);
      const double th = T(k, i);
      EXPECT_NEAR(f[0] * std::sin(th) - f[1] * std::cos(th), -f[2], 1e-12);
      const double phi = Model::limb_angle(i) - Model::limb_angle(0);
      const Vector3 q(std::cos(phi) * p.x() + std::sin(phi) * p.y(), -std::sin(phi) * p.x() + std::cos(phi) * p.y(),
                      p.z());
      EXPECT_LT((nefik_features(model, 0, q) - f).norm(), 1e-12);
    }
  }
}

TEST(Nefik, SamplesAreReachableAndLabelledByTheClosedFormIk) {
  const Model& model = default_model();
  Eigen::MatrixXd P, T;
  sample_nefik_positions(model, 300, 11, P, T);
  for (int k = 0; k < P.rows(); ++k) {
    const DeltaIkResult ik = delta_ik(model, P.row(k).transpose());
    ASSERT_TRUE(ik.reachable);
    EXPECT_LT((ik.theta - T.row(k).transpose()).norm(), 1e-12);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(T(k, i), model.limits.q_min[2 + i]);
      EXPECT_LE(T(k, i), model.limits.q_max[2 + i]);
    }
  }
}

TEST(Nefik, HeldOutTenThousandPositionsMeetTheTarget) {
  const Model& model = default_model();
  // A seed neither training (7) nor the CLI default uses.
  const NefikEvaluation ev = evaluate_nefik(model, trained(), 10000, 424242);
  EXPECT_EQ(ev.samples, 10000);
  EXPECT_EQ(ev.refine_steps, 2);
  // The target (issue 8): RMSE <= 1e-4 rad; met by the refined answer.
  EXPECT_LE(ev.rmse_refined, 1e-4);
  EXPECT_LE(ev.max_error_refined, 1e-3);
  // The pure ANFIS, without refinement, meets the target as well.
  EXPECT_LE(ev.rmse_anfis, 1e-4);
  EXPECT_LT(ev.max_error_anfis, 1e-2);
  EXPECT_LE(ev.rmse_refined, ev.rmse_anfis);
  // Its answers close the loop: FK of the learned angles is the queried position.
  EXPECT_LT(ev.max_fk_error, 1e-5);
}

TEST(Nefik, NewtonStepsOnlyImproveTheGuessAndFkClosesTheLoop) {
  const Model& model = default_model();
  const NefikModel& m = shipped();
  NefikWorkspace ws(m);
  Eigen::MatrixXd P, T;
  sample_nefik_positions(model, 2000, 99, P, T);
  double se[4] = {0, 0, 0, 0};
  for (int k = 0; k < P.rows(); ++k) {
    const Vector3 p = P.row(k).transpose();
    for (int s = 0; s < 4; ++s) se[s] += (nefik_ik(model, m, ws, p, s) - T.row(k).transpose()).squaredNorm();
    const DeltaFkResult fk = delta_fk(model, nefik_ik(model, m, ws, p));
    ASSERT_TRUE(fk.ok);
    EXPECT_LT((fk.platform - p).norm(), 1e-6);
  }
  EXPECT_LT(se[1], se[0]);
  EXPECT_LT(se[2], se[1]);
  EXPECT_LE(se[3], se[2] * (1 + 1e-6) + 1e-24);
  EXPECT_LT(std::sqrt(se[3] / (3.0 * P.rows())), 1e-8);
}

TEST(Nefik, QueriesAllocateNothing) {
  const Model& model = default_model();
  const NefikModel& m = shipped();
  NefikWorkspace ws(m);
  Eigen::MatrixXd P, T;
  sample_nefik_positions(model, 100, 17, P, T);
  std::vector<Vector3> pts;
  pts.reserve(P.rows());
  for (int k = 0; k < P.rows(); ++k) pts.push_back(P.row(k).transpose());
  double sink = nefik_ik(model, m, ws, pts[0])[0];  // warm-up
  // Control: the counter sees an Eigen heap allocation.
  mpm_test::g_mallocs = 0;
  mpm_test::g_counting = true;
  {
    Eigen::VectorXd v(1000);
    asm volatile("" : : "g"(v.data()) : "memory");  // keeps the allocation from being elided
    sink += static_cast<double>(v.size());
  }
  mpm_test::g_counting = false;
  EXPECT_GT(mpm_test::g_mallocs.load(), 0);
  mpm_test::g_mallocs = 0;
  mpm_test::g_counting = true;
  for (const Vector3& p : pts) sink += nefik_ik(model, m, ws, p)[0] + nefik_ik(model, m, ws, p, 0)[1];
  mpm_test::g_counting = false;
  EXPECT_EQ(mpm_test::g_mallocs.load(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(Nefik, TrainingIsDeterministicForASeed) {
  NefikTrainOptions o = default_nefik_train_options();
  o.samples = 300;
  o.anfis.max_epochs = 5;
  const NefikModel a = train_nefik(default_model(), o), b = train_nefik(default_model(), o);
  EXPECT_EQ(nefik_to_json(a).dump(), nefik_to_json(b).dump());
}

TEST(Nefik, SaveLoadRoundTripGivesBitIdenticalAnswers) {
  const Model& model = default_model();
  const NefikModel& m = shipped();
  const std::string path = fresh_path("nefik-roundtrip.json").string();
  save_nefik(m, path);
  const NefikModel back = load_nefik(path, model);
  EXPECT_EQ(back.robot_digest, m.robot_digest);
  EXPECT_EQ(back.refine_steps, m.refine_steps);
  NefikWorkspace wa(m), wb(back);
  Eigen::MatrixXd P, T;
  sample_nefik_positions(model, 500, 5, P, T);
  for (int k = 0; k < P.rows(); ++k) {
    const Vector3 p = P.row(k).transpose();
    for (int s : {0, 2}) {
      const Vector3 x = nefik_ik(model, m, wa, p, s), y = nefik_ik(model, back, wb, p, s);
      for (int i = 0; i < 3; ++i) EXPECT_EQ(x[i], y[i]);  // bit-identical, not merely close
    }
  }
}

TEST(Nefik, RefusesAModelTrainedForAnotherRobot) {
  const std::string path = fresh_path("nefik-other.json").string();
  save_nefik(shipped(), path);
  Model other = default_model();
  other.geometry.a += 1e-3;  // a slightly longer upper link: another robot
  EXPECT_THROW(load_nefik(path, other), InputError);
  EXPECT_THROW(check_nefik_robot(other, shipped(), "model"), InputError);
  EXPECT_NO_THROW(check_nefik_robot(default_model(), shipped(), "model"));
}

TEST(Nefik, MalformedModelFilesAreInputErrors) {
  const nlohmann::json good = nefik_to_json(shipped());
  auto expect_bad = [](const nlohmann::json& j, const std::string& what) {
    const std::string path = fresh_path("nefik-bad.json").string();
    write_text(path, j.dump());
    EXPECT_THROW(load_nefik(path), InputError) << what;
  };
  {
    const std::string path = fresh_path("nefik-notjson.json").string();
    write_text(path, "{\"format\": \"mpmplan-nefik\", ");
    EXPECT_THROW(load_nefik(path), InputError);
  }
  EXPECT_THROW(load_nefik(fresh_path("nefik-missing.json").string()), InputError);
  expect_bad(nlohmann::json::array(), "array");
  for (const char* key : {"format", "version", "robot_digest", "refine_steps", "anfis"}) {
    nlohmann::json j = good;
    j.erase(key);
    expect_bad(j, std::string("missing ") + key);
  }
  nlohmann::json j = good;
  j["format"] = "mpmplan-anfis";
  expect_bad(j, "format");
  j = good;
  j["version"] = 99;
  expect_bad(j, "version");
  j = good;
  j["refine_steps"] = -1;
  expect_bad(j, "refine_steps");
  j = good;
  j["anfis"] = "nope";
  expect_bad(j, "anfis");
}

TEST(Nefik, TrainOptionsAreChecked) {
  NefikTrainOptions o = default_nefik_train_options();
  o.samples = 10;
  EXPECT_THROW(train_nefik(default_model(), o), InputError);
  o = default_nefik_train_options();
  o.refine_steps = -1;
  EXPECT_THROW(train_nefik(default_model(), o), InputError);
}

TEST(Nefik, ShippedModelMeetsTheTarget) {
  const NefikModel& m = shipped();
  const NefikEvaluation ev = evaluate_nefik(default_model(), m, 10000, 31337);
  EXPECT_LE(ev.rmse_refined, 1e-4);
  EXPECT_LE(ev.rmse_anfis, 1e-4);
}

TEST(NefikCli, TrainEvalIkPrintJson) {
  const std::string model = fresh_path("nefik-cli.json").string();
  const auto tr = run_json({"nefik", "train", "--out", model, "--samples", "300", "--epochs", "5", "--json"});
  EXPECT_EQ(tr.value("samples", 0), 300);
  EXPECT_GT(tr.value("rules", 0), 0);
  ASSERT_TRUE(std::filesystem::exists(model));

  const auto ev = run_json({"nefik", "eval", "--model", model, "--samples", "500", "--json"});
  EXPECT_EQ(ev.value("samples", 0), 500);
  ASSERT_TRUE(ev.contains("refined"));
  EXPECT_GE(ev["anfis"]["rmse"].get<double>(), ev["refined"]["rmse"].get<double>());
  EXPECT_GT(ev["ns_per_query"]["closed_form"].get<double>(), 0);

  // One query at a reachable position: the answer agrees with the closed form it prints.
  const Vector3 th(1.1, 0.9, 1.3);
  const Vector3 p = delta_fk(default_model(), th).platform;
  const auto ik = run_json({"nefik", "ik", "--model", model, "--position", mpm_test::num(p.x()), mpm_test::num(p.y()),
                            mpm_test::num(p.z()), "--refine-steps", "4", "--json"});
  const auto t = mpm_test::vec(ik["theta"]), c = mpm_test::vec(ik["closed_form"]);
  ASSERT_EQ(t.size(), 3u);
  ASSERT_EQ(c.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c[i], th[i], 1e-9);
    EXPECT_NEAR(t[i], th[i], 1e-6);
  }
  EXPECT_TRUE(ik["in_domain"].get<bool>());
}

TEST(NefikCli, BadInputsFailWithAMessage) {
  const std::string model = fresh_path("nefik-cli-bad.json").string();
  write_text(model, "not json");
  expect_failure({"nefik", "eval", "--model", model, "--json"}, {"mpm: error:", model});
  expect_failure({"nefik", "eval", "--model", fresh_path("absent.json").string()}, {"mpm: error:"});
  expect_failure({"nefik", "train", "--out", fresh_path("few.json").string(), "--samples", "3"},
                 {"mpm: error:", "--samples"});
  expect_failure({"nefik", "train", "--out", (fresh_path("no-such-folder") / "m.json").string()}, {"--out"});
  const std::string good = fresh_path("nefik-cli-good.json").string();
  save_nefik(shipped(), good);
  expect_failure({"nefik", "ik", "--model", good, "--position", "0", "nan", "0.2"}, {"--position"});
  // A robot file for another robot: the model is refused.
  const std::string robot = fresh_path("other-robot.yaml").string();
  std::string yaml = default_model_yaml();
  const auto at = yaml.find("a: 0.2 ");
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at, 7, "a: 0.21 ");
  write_text(robot, yaml);
  expect_failure({"nefik", "eval", "--model", good, "--robot", robot}, {"mpm: error:", "robot"});
}

}  // namespace
