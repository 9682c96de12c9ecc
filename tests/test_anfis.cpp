// ANFIS (learning/anfis.hpp): accuracy on smooth functions, exact least squares, analytic premise
// derivatives against finite differences, determinism, JSON round trip and rejection, the FLL
// export evaluated by fuzzylite itself, subtractive clustering, allocation-free evaluation.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <new>
#include <random>

#include <unistd.h>

#include <fl/Headers.h>

#include "mpm/io/error.hpp"
#include "mpm/learning/anfis.hpp"

#include "count_allocations.hpp"

using mpm_test::g_allocations;
using mpm_test::g_counting;

namespace {

using mpm::learning::Anfis;
using mpm::learning::AnfisWorkspace;
using mpm::learning::MembershipShape;
using mpm::learning::TrainingMethod;
using mpm::learning::TrainOptions;
using mpm::learning::TrainReport;

// Uniform samples in [lo, hi]^n from a fixed seed (independent of the library's shuffle).
Eigen::MatrixXd uniform_samples(int count, int n, double lo, double hi, unsigned seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::MatrixXd X(count, n);
  for (int k = 0; k < count; ++k)
    for (int i = 0; i < n; ++i) X(k, i) = u(g);
  return X;
}

// Two smooth outputs of two inputs.
Eigen::MatrixXd smooth_targets(const Eigen::MatrixXd& X) {
  Eigen::MatrixXd Y(X.rows(), 2);
  for (Eigen::Index k = 0; k < X.rows(); ++k) {
    const double a = X(k, 0), b = X(k, 1);
    Y(k, 0) = std::sin(2.0 * a) * std::cos(b);
    Y(k, 1) = a * b + 0.5 * a * a;
  }
  return Y;
}

double rmse_against(const Anfis& anfis, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y) {
  AnfisWorkspace ws(anfis);
  double sum = 0;
  for (Eigen::Index k = 0; k < X.rows(); ++k)
    sum += (mpm::learning::evaluate(anfis, ws, X.row(k).transpose()) - Y.row(k).transpose()).squaredNorm();
  return std::sqrt(sum / static_cast<double>(Y.size()));
}

Anfis small_trained(MembershipShape shape, TrainingMethod method = TrainingMethod::hybrid, int epochs = 5) {
  const Eigen::MatrixXd X = uniform_samples(200, 2, -1, 1, 7);
  TrainOptions opt;
  opt.shape = shape;
  opt.method = method;
  opt.max_epochs = epochs;
  opt.clustering.radius = 0.5;
  return mpm::learning::train_anfis(X, smooth_targets(X), opt);
}

TEST(Anfis, FitsSmoothFunctionOnHeldOutData) {
  const Eigen::MatrixXd X = uniform_samples(800, 2, -1, 1, 1);
  const Eigen::MatrixXd Y = smooth_targets(X);
  for (MembershipShape shape : {MembershipShape::gaussian, MembershipShape::generalized_bell}) {
    TrainOptions opt;
    opt.shape = shape;
    opt.clustering.radius = 0.4;
    opt.max_epochs = 60;
    TrainReport rep;
    const Anfis anfis = mpm::learning::train_anfis(X, Y, opt, &rep);
    // Independent held-out points, never seen by the split.
    const Eigen::MatrixXd Xh = uniform_samples(2000, 2, -0.95, 0.95, 99);
    const double rmse = rmse_against(anfis, Xh, smooth_targets(Xh));
    std::printf("[ shape %s ] rules %d epochs %d (best %d, %s) train %.3g val %.3g test %.3g held-out %.3g  %.3f s\n",
                mpm::learning::to_string(shape), rep.rules, rep.epochs, rep.best_epoch, rep.stop_reason.c_str(),
                rep.train_rmse, rep.validation_rmse, rep.test_rmse, rmse, rep.seconds);
    EXPECT_LT(rmse, 0.01);
    EXPECT_LT(rep.test_rmse, 0.01);
    EXPECT_EQ(rep.train_samples + rep.validation_samples + rep.test_samples, 800);
    EXPECT_EQ(rep.test_rmse_per_output.size(), 2);
    // The report's test RMSE is the per-output RMSEs' quadratic mean.
    EXPECT_NEAR(rep.test_rmse, std::sqrt(rep.test_rmse_per_output.squaredNorm() / 2), 1e-12);
  }
}

TEST(Anfis, LeastSquaresRecoversAGloballyLinearFunctionExactly) {
  // Any premises represent y = C x + d exactly (the normalised firings sum to one), so the
  // consequent least squares must recover it to rounding.
  const Eigen::MatrixXd X = uniform_samples(300, 3, -2, 3, 3);
  Eigen::MatrixXd C(2, 3);
  C << 1.5, -0.7, 2.0, 0.3, 0.0, -1.2;
  const Eigen::Vector2d d(0.25, -4.0);
  const Eigen::MatrixXd Y = (X * C.transpose()).rowwise() + d.transpose();
  TrainOptions opt;
  opt.ridge = 0;
  opt.max_epochs = 3;
  TrainReport rep;
  const Anfis anfis = mpm::learning::train_anfis(X, Y, opt, &rep);
  const Eigen::MatrixXd Xh = uniform_samples(500, 3, -2, 3, 4);
  const Eigen::MatrixXd Yh = (Xh * C.transpose()).rowwise() + d.transpose();
  EXPECT_LT(rmse_against(anfis, Xh, Yh), 1e-9);
  EXPECT_EQ(rep.stop_reason, "converged");
}

// E = sum_k ||(y_k - ANFIS(x_k)) ./ output_scale||^2, computed through evaluate().
double scaled_sse(const Anfis& anfis, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y) {
  AnfisWorkspace ws(anfis);
  double e = 0;
  for (Eigen::Index k = 0; k < X.rows(); ++k)
    e += (mpm::learning::evaluate(anfis, ws, X.row(k).transpose()) - Y.row(k).transpose())
             .cwiseQuotient(anfis.output_scale)
             .squaredNorm();
  return e;
}

// The premise parameter p (rule-major order) of a copy.
double& premise(Anfis& a, int p) {
  const int n = a.inputs(), T = a.shape == MembershipShape::gaussian ? 2 : 3;
  const int r = p / (n * T), t = (p / n) % T, i = p % n;
  return t == 0 ? a.centers(r, i) : t == 1 ? a.widths(r, i) : a.slopes(r, i);
}

TEST(Anfis, PremiseGradientAndJacobianMatchCentralDifferences) {
  for (MembershipShape shape : {MembershipShape::gaussian, MembershipShape::generalized_bell}) {
    const Anfis anfis = small_trained(shape);
    const Eigen::MatrixXd X = uniform_samples(40, 2, -1, 1, 11);
    const Eigen::MatrixXd Y = smooth_targets(X) + 0.1 * uniform_samples(40, 2, -1, 1, 12);
    const Eigen::VectorXd g = mpm::learning::premise_gradient(anfis, X, Y);
    const int np = anfis.rules() * anfis.inputs() * (shape == MembershipShape::gaussian ? 2 : 3);
    ASSERT_EQ(g.size(), np);
    const double h = 1e-6;
    double worst = 0;
    for (int p = 0; p < np; ++p) {
      Anfis plus = anfis, minus = anfis;
      premise(plus, p) += h;
      premise(minus, p) -= h;
      const double fd = (scaled_sse(plus, X, Y) - scaled_sse(minus, X, Y)) / (2 * h);
      worst = std::max(worst, std::abs(fd - g[p]) / std::max(1.0, std::abs(fd)));
    }
    EXPECT_LT(worst, 1e-6) << mpm::learning::to_string(shape);

    // Per-sample Jacobian of the unscaled outputs.
    AnfisWorkspace ws(anfis), ws2(anfis);
    Eigen::MatrixXd J;
    const Eigen::VectorXd x = X.row(3).transpose();
    mpm::learning::premise_jacobian(anfis, ws, x, J);
    ASSERT_EQ(J.rows(), anfis.outputs());
    ASSERT_EQ(J.cols(), np);
    double worst_j = 0;
    for (int p = 0; p < np; ++p) {
      Anfis plus = anfis, minus = anfis;
      premise(plus, p) += h;
      premise(minus, p) -= h;
      AnfisWorkspace wp(plus), wm(minus);
      const Eigen::VectorXd fd =
          (mpm::learning::evaluate(plus, wp, x) - mpm::learning::evaluate(minus, wm, x)) / (2 * h);
      worst_j = std::max(worst_j, (fd - J.col(p)).cwiseAbs().maxCoeff() / std::max(1.0, fd.cwiseAbs().maxCoeff()));
    }
    EXPECT_LT(worst_j, 1e-6) << mpm::learning::to_string(shape);
  }
}

TEST(Anfis, TrainingIsDeterministicForASeed) {
  const Eigen::MatrixXd X = uniform_samples(300, 2, -1, 1, 5);
  const Eigen::MatrixXd Y = smooth_targets(X);
  for (TrainingMethod method : {TrainingMethod::hybrid, TrainingMethod::levenberg_marquardt}) {
    TrainOptions opt;
    opt.method = method;
    opt.max_epochs = 8;
    opt.seed = 42;
    TrainReport r1, r2, r3;
    const Anfis a1 = mpm::learning::train_anfis(X, Y, opt, &r1);
    const Anfis a2 = mpm::learning::train_anfis(X, Y, opt, &r2);
    EXPECT_EQ(mpm::learning::anfis_to_json(a1).dump(), mpm::learning::anfis_to_json(a2).dump());
    EXPECT_EQ(r1.train_history, r2.train_history);
    EXPECT_EQ(r1.validation_history, r2.validation_history);
    opt.seed = 43;  // another split: another model
    const Anfis a3 = mpm::learning::train_anfis(X, Y, opt, &r3);
    EXPECT_NE(mpm::learning::anfis_to_json(a1).dump(), mpm::learning::anfis_to_json(a3).dump());
  }
}

TEST(Anfis, HybridAndLevenbergMarquardtReduceTheTrainingError) {
  const Eigen::MatrixXd X = uniform_samples(400, 2, -1, 1, 8);
  const Eigen::MatrixXd Y = smooth_targets(X);
  for (TrainingMethod method : {TrainingMethod::hybrid, TrainingMethod::levenberg_marquardt}) {
    TrainOptions opt;
    opt.method = method;
    opt.max_epochs = 30;
    opt.patience = 30;
    TrainReport rep;
    mpm::learning::train_anfis(X, Y, opt, &rep);
    ASSERT_GE(rep.train_history.size(), 2u);
    const double first = rep.train_history.front();
    const double best = *std::min_element(rep.train_history.begin(), rep.train_history.end());
    std::printf("[ %s ] training RMSE %.4g -> %.4g in %d epochs (%s)\n",
                method == TrainingMethod::hybrid ? "hybrid" : "LM", first, best, rep.epochs, rep.stop_reason.c_str());
    EXPECT_LT(best, 0.9 * first);
    if (method == TrainingMethod::levenberg_marquardt) {
      // LM accepts only decreasing steps.
      for (std::size_t e = 1; e < rep.train_history.size(); ++e)
        EXPECT_LE(rep.train_history[e], rep.train_history[e - 1]);
    }
  }
}

TEST(Anfis, EarlyStoppingKeepsTheBestValidationEpochOnNoisyData) {
  const Eigen::MatrixXd X = uniform_samples(150, 2, -1, 1, 21);
  std::mt19937_64 g(22);
  std::normal_distribution<double> noise(0.0, 0.3);
  Eigen::MatrixXd Y = smooth_targets(X);
  for (Eigen::Index k = 0; k < Y.size(); ++k) Y.data()[k] += noise(g);
  TrainOptions opt;
  opt.method = TrainingMethod::levenberg_marquardt;
  opt.clustering.radius = 0.3;  // many rules for 150 noisy samples: overfits
  opt.max_epochs = 300;
  opt.patience = 5;
  TrainReport rep;
  const Anfis anfis = mpm::learning::train_anfis(X, Y, opt, &rep);
  std::printf("rules %d, epochs %d, best %d, %s\n", rep.rules, rep.epochs, rep.best_epoch, rep.stop_reason.c_str());
  EXPECT_EQ(rep.stop_reason, "early_stopping");
  EXPECT_EQ(rep.epochs, rep.best_epoch + 1 + opt.patience);
  const auto min_val = *std::min_element(rep.validation_history.begin(), rep.validation_history.end());
  EXPECT_EQ(rep.validation_history[static_cast<std::size_t>(rep.best_epoch)], min_val);
  EXPECT_NEAR(rep.validation_rmse, min_val, 1e-12);  // the kept parameters are the best epoch's
  EXPECT_TRUE(anfis.consequents.allFinite());
}

TEST(Anfis, JsonRoundTripIsExact) {
  for (MembershipShape shape : {MembershipShape::gaussian, MembershipShape::generalized_bell}) {
    Anfis a = small_trained(shape);
    a.input_names = {"u", "v"};
    a.output_names = {"p", "q"};
    const std::string path =
        (std::filesystem::temp_directory_path() / ("test_anfis_" + std::to_string(::getpid()) + ".json")).string();
    mpm::learning::save_anfis(a, path);
    const Anfis b = mpm::learning::load_anfis(path);
    std::filesystem::remove(path);
    EXPECT_EQ(b.shape, a.shape);
    EXPECT_EQ(b.input_names, a.input_names);
    EXPECT_EQ(b.output_names, a.output_names);
    EXPECT_EQ(b.input_offset, a.input_offset);
    EXPECT_EQ(b.input_scale, a.input_scale);
    EXPECT_EQ(b.output_offset, a.output_offset);
    EXPECT_EQ(b.output_scale, a.output_scale);
    EXPECT_EQ(b.centers, a.centers);
    EXPECT_EQ(b.widths, a.widths);
    EXPECT_EQ(b.slopes, a.slopes);
    EXPECT_EQ(b.consequents, a.consequents);
    EXPECT_EQ(b.domain_min, a.domain_min);
    EXPECT_EQ(b.domain_max, a.domain_max);
    EXPECT_EQ(b.parameters(), a.parameters());
  }
}

// The message of the InputError that anfis_from_json throws for j ("" when none).
std::string load_error(const nlohmann::json& j) {
  try {
    mpm::learning::anfis_from_json(j, "model.json");
  } catch (const mpm::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Anfis, MalformedJsonIsRejectedNamingFileAndKey) {
  const nlohmann::json good = mpm::learning::anfis_to_json(small_trained(MembershipShape::generalized_bell));
  EXPECT_EQ(load_error(good), "");
  auto expect_names = [](const std::string& message, const std::string& key) {
    EXPECT_NE(message.find("model.json"), std::string::npos) << message;
    EXPECT_NE(message.find(key), std::string::npos) << message;
  };
  nlohmann::json j = good;
  j.erase("widths");
  expect_names(load_error(j), "\"widths\"");
  j = good;
  j["centers"][0].erase(0);
  expect_names(load_error(j), "centers[0]");
  j = good;
  j["consequents"].erase(0);
  expect_names(load_error(j), "\"consequents\"");
  j = good;
  j["slopes"][1][1] = std::nan("");  // JSON has no NaN: it becomes null
  expect_names(load_error(nlohmann::json::parse(j.dump())), "slopes[1][1]");
  j = good;
  j["format"] = "something-else";
  expect_names(load_error(j), "\"format\"");
  j = good;
  j["input_scale"][0] = -1.0;
  expect_names(load_error(j), "\"input_scale\"");
  j = good;
  j["shape"] = "triangle";
  expect_names(load_error(j), "\"shape\"");
  // A file that is not JSON at all, and one that does not exist.
  const std::string path = (std::filesystem::temp_directory_path() / "test_anfis_broken.json").string();
  { std::ofstream(path) << "{ not json"; }
  try {
    mpm::learning::load_anfis(path);
    ADD_FAILURE() << "broken file accepted";
  } catch (const mpm::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  std::filesystem::remove(path);
  EXPECT_THROW(mpm::learning::load_anfis(path), mpm::InputError);
}

TEST(Anfis, FuzzyliteEvaluatesTheFllExportIdentically) {
  // fuzzylite drops every rule whose activation is not above its macheps (1e-6 by default), which
  // moves the output by up to ~1e-3 where only weakly firing rules cover x; ANFIS keeps them all.
  // macheps is a library-wide setting, not part of an FLL file (docs/anfis.md).
  const fl::scalar default_macheps = fl::fuzzylite::macheps();
  fl::fuzzylite::setMachEps(0.0);
  for (MembershipShape shape : {MembershipShape::gaussian, MembershipShape::generalized_bell}) {
    // Inputs with very different units, so that folding the scaling in is exercised.
    Eigen::MatrixXd X = uniform_samples(300, 3, 0, 1, 31);
    X.col(0) = 100.0 * X.col(0).array() - 20.0;
    X.col(2) = 0.01 * X.col(2).array() + 5.0;
    Eigen::MatrixXd Y(X.rows(), 2);
    for (Eigen::Index k = 0; k < X.rows(); ++k) {
      Y(k, 0) = std::sin(0.05 * X(k, 0)) + X(k, 1);
      Y(k, 1) = 1000.0 * (X(k, 2) - 5.0) * X(k, 1) - 3.0;
    }
    TrainOptions opt;
    opt.shape = shape;
    opt.max_epochs = 10;
    opt.clustering.radius = 0.35;
    Anfis anfis = mpm::learning::train_anfis(X, Y, opt);
    anfis.input_names = {"speed", "gain", "offset"};
    const std::string fll = mpm::learning::anfis_to_fll(anfis, "test");
    std::unique_ptr<fl::Engine> engine(fl::FllImporter().fromString(fll));
    std::string status;
    ASSERT_TRUE(engine->isReady(&status)) << status;
    ASSERT_EQ(static_cast<int>(engine->numberOfInputVariables()), 3);
    ASSERT_EQ(static_cast<int>(engine->numberOfOutputVariables()), 2);
    ASSERT_EQ(static_cast<int>(engine->getRuleBlock(0)->numberOfRules()), anfis.rules());
    AnfisWorkspace ws(anfis);
    // In the domain and up to 10 % beyond it on every side.
    const Eigen::MatrixXd U = uniform_samples(500, 3, -0.1, 1.1, 32);
    double worst = 0;
    for (Eigen::Index k = 0; k < U.rows(); ++k) {
      Eigen::VectorXd x(3);
      for (int i = 0; i < 3; ++i) x[i] = anfis.domain_min[i] + U(k, i) * (anfis.domain_max[i] - anfis.domain_min[i]);
      for (int i = 0; i < 3; ++i) engine->getInputVariable(static_cast<std::size_t>(i))->setValue(x[i]);
      engine->process();
      const Eigen::VectorXd& y = mpm::learning::evaluate(anfis, ws, x);
      for (int o = 0; o < 2; ++o) {
        const double yf = engine->getOutputVariable(static_cast<std::size_t>(o))->getValue();
        worst = std::max(worst, std::abs(yf - y[o]) / std::max(1.0, std::abs(y[o])));
      }
    }
    std::printf("[ %s ] %d rules: worst |fuzzylite - ANFIS| / max(1, |y|) = %.3g\n", mpm::learning::to_string(shape),
                anfis.rules(), worst);
    EXPECT_LT(worst, 1e-9);
  }
  fl::fuzzylite::setMachEps(default_macheps);
}

TEST(Anfis, SubtractiveClusteringFindsSeparatedBlobs) {
  const Eigen::Matrix3d truth = (Eigen::Matrix3d() << 0, 0, 0, 10, 0, 5, 0, 8, 10).finished();
  std::mt19937_64 g(3);
  std::normal_distribution<double> spread(0.0, 0.3);
  Eigen::MatrixXd points(300, 3);
  for (int k = 0; k < 300; ++k)
    for (int d = 0; d < 3; ++d) points(k, d) = truth(k % 3, d) + spread(g);
  const Eigen::MatrixXd centres = mpm::learning::subtractive_clustering(points);
  ASSERT_EQ(centres.rows(), 3);
  for (int c = 0; c < 3; ++c) {
    double nearest = 1e9;
    for (int t = 0; t < 3; ++t) nearest = std::min(nearest, (centres.row(c) - truth.row(t)).norm());
    EXPECT_LT(nearest, 0.5);  // a sample near the blob's mean (spread 0.3 per axis)
  }
  // Each blob got its own centre.
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) EXPECT_GT((centres.row(a) - centres.row(b)).norm(), 5.0);
  EXPECT_EQ(mpm::learning::subtractive_clustering(points), centres);  // deterministic
  EXPECT_THROW(mpm::learning::subtractive_clustering(Eigen::MatrixXd(0, 3)), std::invalid_argument);
}

TEST(Anfis, EvaluateAllocatesNothing) {
  const Anfis anfis = small_trained(MembershipShape::generalized_bell);
  AnfisWorkspace ws(anfis);
  Eigen::VectorXd x(2);
  double sink = 0;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 100; ++k) {
    x << -1.0 + 0.02 * k, 0.5 - 0.01 * k;
    sink += mpm::learning::evaluate(anfis, ws, x).sum() + ws.max_firing;
  }
  g_counting = false;
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(g_allocations.load(), 0);
  // The counter does see allocations.
  g_counting = true;
  auto* v = new std::vector<double>(10);
  g_counting = false;
  delete v;
  EXPECT_GT(g_allocations.load(), 0);
}

TEST(Anfis, DomainAndFiringFlagExtrapolation) {
  const Anfis anfis = small_trained(MembershipShape::gaussian);
  AnfisWorkspace ws(anfis);
  const Eigen::Vector2d inside(0.1, -0.2), outside(5.0, 5.0);
  EXPECT_TRUE(mpm::learning::in_domain(anfis, inside));
  EXPECT_FALSE(mpm::learning::in_domain(anfis, outside));
  EXPECT_TRUE(mpm::learning::in_domain(anfis, outside, 2.1));  // extent 2: 5 <= 1 + 2.1 * 2
  mpm::learning::evaluate(anfis, ws, inside);
  const double firing_inside = ws.max_firing;
  mpm::learning::evaluate(anfis, ws, outside);
  EXPECT_GT(firing_inside, 0.1);
  EXPECT_LT(ws.max_firing, 1e-6);
  EXPECT_TRUE(ws.output.allFinite());  // normalised in log space: no 0/0 far away
}

// The two sizes the planners need, briefly (20 epochs): timings are printed, not asserted.
TEST(Anfis, TrainsPlannerSizedProblems) {
  struct Case {
    int samples, inputs, outputs;
    double radius;
    bool cluster_outputs;
  };
  for (const Case c : {Case{1000, 8, 41, 0.75, false}, Case{10000, 3, 3, 0.5, true}}) {
    const Eigen::MatrixXd X = uniform_samples(c.samples, c.inputs, -1, 1, 51);
    const Eigen::MatrixXd W = uniform_samples(c.outputs, c.inputs, -1, 1, 52);
    // Smooth ridge functions y_o = sin(z), z = w_o . x (+ 0.3 z^2 on every third output).
    // Gentler in 8-D (z / 2): 700 training samples cannot pin down many local planes on a fast sine.
    Eigen::MatrixXd Y = (c.inputs == 8 ? 0.5 : 1.0) * X * W.transpose();
    for (Eigen::Index k = 0; k < Y.rows(); ++k)
      for (Eigen::Index o = 0; o < Y.cols(); ++o)
        Y(k, o) = std::sin(Y(k, o)) + (o % 3 == 0 ? 0.3 * Y(k, o) * Y(k, o) : 0.0);
    TrainOptions opt;
    opt.clustering.radius = c.radius;
    opt.cluster_outputs = c.cluster_outputs;
    opt.max_epochs = 20;
    TrainReport rep;
    mpm::learning::train_anfis(X, Y, opt, &rep);
    std::printf("[ %d x %d -> %d ] %d rules, %d epochs: train RMSE %.3g -> %.3g, test %.3g, %.2f s\n", c.samples,
                c.inputs, c.outputs, rep.rules, rep.epochs, rep.train_history.front(), rep.train_rmse, rep.test_rmse,
                rep.seconds);
    EXPECT_GE(rep.rules, 10);
    EXPECT_LE(rep.rules, 80);
    EXPECT_LT(rep.train_rmse, 0.9 * rep.train_history.front());
    EXPECT_LT(rep.test_rmse, c.inputs == 3 ? 2e-3 : 0.05);  // outputs' spread (std): 0.41 and 0.53
  }
}

TEST(Anfis, WidthFactorScalesTheInitialMembershipsAndNothingElse) {
  // With one premise epoch of a negligible step the memberships are the initial ones: the width
  // factor multiplies every width, the centres (the clustering's) stay, and the consequents are
  // re-fitted.
  const Eigen::MatrixXd X = uniform_samples(300, 3, -1, 1, 5);
  const Eigen::MatrixXd Y = smooth_targets(X);
  for (MembershipShape shape : {MembershipShape::gaussian, MembershipShape::generalized_bell}) {
    TrainOptions opt;
    opt.shape = shape;
    opt.max_epochs = 1;
    opt.step_size = 1e-12;
    opt.clustering.radius = 0.5;
    const Anfis narrow = mpm::learning::train_anfis(X, Y, opt);
    opt.width_factor = 3;
    const Anfis wide = mpm::learning::train_anfis(X, Y, opt);
    ASSERT_EQ(narrow.rules(), wide.rules());
    ASSERT_GT(narrow.rules(), 1);
    EXPECT_LT((wide.centers - narrow.centers).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((wide.widths - 3 * narrow.widths).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NE(wide.consequents, narrow.consequents);
    // Wider memberships overlap more: the strongest firing at a point between rules is higher.
    AnfisWorkspace wn(narrow), ww(wide);
    const Eigen::Vector3d mid = Eigen::Vector3d::Constant(0.37);
    mpm::learning::evaluate(narrow, wn, mid);
    mpm::learning::evaluate(wide, ww, mid);
    EXPECT_GT(ww.max_firing, wn.max_firing);
  }
  TrainOptions bad;
  bad.width_factor = 0;
  EXPECT_THROW(mpm::learning::train_anfis(X, Y, bad), std::invalid_argument);
  bad.width_factor = std::nan("");
  EXPECT_THROW(mpm::learning::train_anfis(X, Y, bad), std::invalid_argument);
}

TEST(Anfis, BadTrainingInputIsRejected) {
  const Eigen::MatrixXd X = uniform_samples(50, 2, -1, 1, 1);
  Eigen::MatrixXd Y = smooth_targets(X);
  EXPECT_THROW(mpm::learning::train_anfis(X, Y.topRows(49)), std::invalid_argument);
  Y(3, 1) = std::nan("");
  EXPECT_THROW(mpm::learning::train_anfis(X, Y), std::invalid_argument);
  TrainOptions opt;
  opt.validation_fraction = 0.6;
  opt.test_fraction = 0.5;
  EXPECT_THROW(mpm::learning::train_anfis(X, smooth_targets(X), opt), std::invalid_argument);
}

}  // namespace
