// NeFIK: learned inverse kinematics of the Delta (include/mpm/learning/nefik.hpp, docs/nefik.md).
#include "mpm/learning/nefik.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/kinematics/delta.hpp"

namespace mpm::learning {

namespace {

constexpr const char* kFormat = "mpmplan-nefik";
constexpr int kVersion = 1;
constexpr int kMaxRefineSteps = 10;
constexpr int kMaxSamples = 1000000;  // training or evaluation positions: beyond, hours of work

// The limb closure in the limb's frame: g(th) = K - rho cos th - z sin th (times 2b), whose
// roots are the limb's IK; the Newton step needs only sin/cos of the current guess.
inline double newton_refine(double theta, const Eigen::Vector3d& f, int steps) {
  const double rho = f[0], z = f[1], K = f[2];
  for (int s = 0; s < steps; ++s) {
    const double c = std::cos(theta), sn = std::sin(theta);
    const double g = K - rho * c - z * sn;
    const double dg = rho * sn - z * c;  // = R sin(th - alpha): 0 only at the limb singularity
    if (!(std::abs(dg) > 1e-12)) break;
    double step = g / dg;
    // A guess far off near the singularity could jump to the other root: keep steps modest.
    if (step > 0.2) step = 0.2;
    if (step < -0.2) step = -0.2;
    theta -= step;
  }
  return theta;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

NefikTrainOptions default_nefik_train_options() {
  NefikTrainOptions o;
  o.anfis.shape = MembershipShape::gaussian;
  o.anfis.method = TrainingMethod::levenberg_marquardt;
  o.anfis.cluster_outputs = false;
  o.anfis.clustering.radius = 0.15;
  o.anfis.max_epochs = 60;
  o.anfis.patience = 10;
  o.anfis.lm_damping = 0.1;  // 1e-3 overshoots here (early stops at 5e-4 rad for some seeds)
  o.anfis.validation_fraction = 0.15;
  o.anfis.test_fraction = 0.15;
  o.anfis.seed = 1;
  return o;
}

NefikWorkspace::NefikWorkspace(const NefikModel& nefik) : anfis(nefik.anfis) {}

namespace {
// (rho, z, K) of the limb closure K - rho cos th - z sin th = 0 at platform position p.
Eigen::Vector3d limb_closure(const Model& model, int limb, const Vector3& p) {
  const Geometry& g = model.geometry;
  const Vector3 dir = limb_direction(limb);
  const double rho = p.dot(dir) + g.u - g.e;
  const double t = dir.x() * p.y() - dir.y() * p.x();  // across the limb: (z x u_i) . p
  const double z = p.z();
  const double K = (rho * rho + t * t + z * z + g.b * g.b - g.a * g.a) / (2 * g.b);
  return {rho, z, K};
}

// sqrt(R^2 - K^2) = R sin(beta), R = |(rho, z)|: the IK's acos(K/R) has an infinite slope where
// beta -> 0 (the limb stretched or folded), asin of this feature over R does not.
inline double sine_feature(const Eigen::Vector3d& c) {
  return std::sqrt(std::max(0.0, c[0] * c[0] + c[1] * c[1] - c[2] * c[2]));
}
}  // namespace

Eigen::Vector3d nefik_features(const Model& model, int limb, const Vector3& p) {
  const Eigen::Vector3d c = limb_closure(model, limb, p);
  return {c[0], c[1], sine_feature(c)};
}

void sample_nefik_positions(const Model& model, int count, std::uint64_t seed, Eigen::MatrixXd& positions,
                            Eigen::MatrixXd& angles, double margin) {
  positions.resize(count, 3);
  angles.resize(count, 3);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Vector5& lo = model.limits.q_min;
  const Vector5& hi = model.limits.q_max;
  int k = 0, tries = 0;
  while (k < count) {
    if (++tries > 100 * count + 1000)
      throw InputError("nefik sampling", "fewer than 1 % of the joint triples within the limits assemble");
    Vector3 th;
    for (int i = 0; i < 3; ++i) th[i] = lo[2 + i] - margin + (hi[2 + i] - lo[2 + i] + 2 * margin) * unit(rng);
    const DeltaFkResult fk = delta_fk(model, th);
    if (!fk.ok) continue;
    // Label with the closed-form IK (the reference NeFIK is compared with); FK of a triple on
    // the other branch would give a label that IK does not return. Beyond the limits (margin)
    // delta_ik refuses, so there the label is each limb's working root.
    bool consistent = true;
    if (margin > 0) {
      for (int i = 0; i < 3 && consistent; ++i) {
        std::array<double, 2> roots{};
        consistent = limb_ik(model, i, fk.platform, roots) && std::abs(roots[0] - th[i]) <= 1e-9;
      }
    } else {
      const DeltaIkResult ik = delta_ik(model, fk.platform);
      consistent = ik.reachable && (ik.theta - th).cwiseAbs().maxCoeff() <= 1e-9;
      if (consistent) th = ik.theta;
    }
    if (!consistent) continue;
    positions.row(k) = fk.platform.transpose();
    angles.row(k) = th.transpose();
    ++k;
  }
}

NefikModel train_nefik(const Model& model, const NefikTrainOptions& options, NefikReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.samples < 50) throw InputError("--samples", "at least 50 positions are needed");
  if (options.samples > kMaxSamples)
    throw InputError("--samples",
                     "at most " + std::to_string(kMaxSamples) + " positions, got " + std::to_string(options.samples));
  if (!(options.margin >= 0) || !(options.margin <= 0.5)) throw InputError("--margin", "must lie in [0, 0.5] rad");
  if (options.refine_steps < 0 || options.refine_steps > kMaxRefineSteps)
    throw InputError("--refine-steps", "must lie in 0.." + std::to_string(kMaxRefineSteps));
  Eigen::MatrixXd positions, angles;
  sample_nefik_positions(model, options.samples, options.seed, positions, angles, options.margin);
  // Every limb's sample trains the one limb ANFIS: 3x the data.
  const int n = options.samples;
  Eigen::MatrixXd X(3 * n, 3), Y(3 * n, 1);
  for (int k = 0; k < n; ++k)
    for (int i = 0; i < 3; ++i) {
      X.row(3 * k + i) = nefik_features(model, i, positions.row(k).transpose()).transpose();
      Y(3 * k + i, 0) = angles(k, i);
    }
  NefikModel nefik;
  nefik.robot_digest = model_digest(model);
  nefik.refine_steps = options.refine_steps;
  nefik.train_samples = n;
  nefik.seed = options.seed;
  nefik.margin = options.margin;
  TrainReport tr;
  try {
    nefik.anfis = train_anfis(X, Y, options.anfis, &tr);
  } catch (const std::invalid_argument& e) {
    throw InputError("nefik training", e.what());
  }
  nefik.anfis.input_names = {"rho", "z", "s"};
  nefik.anfis.output_names = {"theta"};
  if (report) {
    report->samples = n;
    report->limb_samples = 3 * n;
    report->anfis = tr;
    report->seconds = seconds_since(t0);
  }
  return nefik;
}

Vector3 nefik_ik(const Model& model, const NefikModel& nefik, NefikWorkspace& ws, const Vector3& platform, int steps) {
  if (steps < 0) steps = nefik.refine_steps;
  Vector3 theta;
  for (int i = 0; i < 3; ++i) {
    ws.closure = limb_closure(model, i, platform);
    ws.features << ws.closure[0], ws.closure[1], sine_feature(ws.closure);
    const double guess = evaluate(nefik.anfis, ws.anfis, ws.features)[0];
    theta[i] = steps > 0 ? newton_refine(guess, ws.closure, steps) : guess;
  }
  return theta;
}

bool nefik_in_domain(const Model& model, const NefikModel& nefik, const Vector3& platform) {
  for (int i = 0; i < 3; ++i)
    if (!in_domain(nefik.anfis, nefik_features(model, i, platform))) return false;
  return true;
}

void check_nefik_robot(const Model& model, const NefikModel& nefik, const std::string& source) {
  const std::string digest = model_digest(model);
  if (nefik.robot_digest != digest)
    throw InputError(source, "NeFIK model trained for robot " + nefik.robot_digest + ", not for this robot (" + digest +
                                 "); retrain with `mpm nefik train`");
}

NefikEvaluation evaluate_nefik(const Model& model, const NefikModel& nefik, int samples, std::uint64_t seed) {
  if (samples < 1) throw InputError("--samples", "must be at least 1");
  if (samples > kMaxSamples)
    throw InputError("--samples",
                     "at most " + std::to_string(kMaxSamples) + " positions, got " + std::to_string(samples));
  Eigen::MatrixXd positions, angles;
  sample_nefik_positions(model, samples, seed, positions, angles);
  NefikEvaluation ev;
  ev.samples = samples;
  ev.refine_steps = nefik.refine_steps;
  NefikWorkspace ws(nefik);
  std::vector<Vector3> pts(static_cast<std::size_t>(samples)), out(static_cast<std::size_t>(samples));
  for (int k = 0; k < samples; ++k) pts[static_cast<std::size_t>(k)] = positions.row(k).transpose();

  // Accuracy, pure and refined, against the closed-form labels.
  double se_a = 0, se_r = 0;
  for (int k = 0; k < samples; ++k) {
    const Vector3& p = pts[static_cast<std::size_t>(k)];
    const Vector3 ref = angles.row(k).transpose();
    const Vector3 ea = nefik_ik(model, nefik, ws, p, 0) - ref;
    const Vector3 th = nefik_ik(model, nefik, ws, p);
    const Vector3 er = th - ref;
    se_a += ea.squaredNorm();
    se_r += er.squaredNorm();
    ev.max_error_anfis = std::max(ev.max_error_anfis, ea.cwiseAbs().maxCoeff());
    ev.max_error_refined = std::max(ev.max_error_refined, er.cwiseAbs().maxCoeff());
    const DeltaFkResult fk = delta_fk(model, th);
    ev.max_fk_error = std::max(ev.max_fk_error, fk.ok ? (fk.platform - p).norm() : INFINITY);
    if (!nefik_in_domain(model, nefik, p)) ++ev.outside_domain;
  }
  ev.rmse_anfis = std::sqrt(se_a / (3.0 * samples));
  ev.rmse_refined = std::sqrt(se_r / (3.0 * samples));

  // Timings: each method over all points, repeated so that the run lasts long enough to time;
  // the sum of the answers is kept so that the compiler cannot drop the calls.
  const int repeats = std::max(1, 50000 / samples);
  double sink = 0;
  auto time_it = [&](auto&& query) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r)
      for (const Vector3& p : pts) sink += query(p)[0];
    return 1e9 * seconds_since(t0) / (static_cast<double>(repeats) * samples);
  };
  ev.ns_per_query_anfis = time_it([&](const Vector3& p) { return nefik_ik(model, nefik, ws, p, 0); });
  ev.ns_per_query_refined = time_it([&](const Vector3& p) { return nefik_ik(model, nefik, ws, p); });
  ev.ns_per_query_closed_form = time_it([&](const Vector3& p) { return delta_ik(model, p).theta; });
  if (!std::isfinite(sink)) ev.max_error_anfis = INFINITY;  // never for finite answers; keeps `sink` used
  return ev;
}

nlohmann::json nefik_to_json(const NefikModel& nefik) {
  return {{"format", kFormat},
          {"version", kVersion},
          {"robot_digest", nefik.robot_digest},
          {"refine_steps", nefik.refine_steps},
          {"train_samples", nefik.train_samples},
          {"seed", nefik.seed},
          {"margin", nefik.margin},
          {"features", {"rho", "z", "s"}},
          {"anfis", anfis_to_json(nefik.anfis)}};
}

NefikModel nefik_from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source, "a NeFIK model must be a JSON object");
  auto need = [&](const char* key) -> const nlohmann::json& {
    if (!j.contains(key)) throw InputError(source + ": " + key, "missing");
    return j.at(key);
  };
  const auto& format = need("format");
  if (!format.is_string() || format.get<std::string>() != kFormat)
    throw InputError(source + ": format", std::string("expected \"") + kFormat + "\"");
  const auto& version = need("version");
  if (!version.is_number_integer() || version != kVersion)  // not get<int>(): 4294967297 would wrap to 1
    throw InputError(source + ": version", "expected " + std::to_string(kVersion));
  NefikModel m;
  const auto& digest = need("robot_digest");
  if (!digest.is_string() || digest.get<std::string>().empty())
    throw InputError(source + ": robot_digest", "must be a non-empty string");
  m.robot_digest = digest.get<std::string>();
  const auto& steps = need("refine_steps");
  // As long long: get<int>() would wrap 4294967297 to 1 (and a value beyond 2^63 reads negative).
  if (!steps.is_number_integer() || steps.get<long long>() < 0 || steps.get<long long>() > kMaxRefineSteps)
    throw InputError(source + ": refine_steps", "must be an integer in 0.." + std::to_string(kMaxRefineSteps));
  m.refine_steps = static_cast<int>(steps.get<long long>());
  if (j.contains("train_samples") && j.at("train_samples").is_number_integer() && j.at("train_samples") >= 0 &&
      j.at("train_samples") <= kMaxSamples)
    m.train_samples = static_cast<int>(j.at("train_samples").get<long long>());
  if (j.contains("seed") && j.at("seed").is_number_unsigned()) m.seed = j.at("seed").get<std::uint64_t>();
  if (j.contains("margin") && j.at("margin").is_number()) m.margin = j.at("margin").get<double>();
  m.anfis = anfis_from_json(need("anfis"), source + ": anfis");
  if (m.anfis.inputs() != 3 || m.anfis.outputs() != 1)
    throw InputError(source + ": anfis", "a NeFIK ANFIS has 3 inputs (rho, z, s) and 1 output");
  return m;
}

void save_nefik(const NefikModel& nefik, const std::string& path) {
  write_file_atomic(path, nefik_to_json(nefik).dump() + "\n");
}

NefikModel load_nefik(const std::string& path) {
  const std::string text = read_input_file(path, "the NeFIK model file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range.406 for 1e999
    throw InputError(path, std::string("not valid JSON: ") + e.what());
  }
  return nefik_from_json(j, path);
}

NefikModel load_nefik(const std::string& path, const Model& model) {
  NefikModel m = load_nefik(path);
  check_nefik_robot(model, m, path);
  return m;
}

}  // namespace mpm::learning
