// mpm nefik train|eval|ik — learned inverse kinematics of the Delta (docs/nefik.md).
#include <memory>

#include "cli_common.hpp"
#include "mpm/learning/nefik.hpp"

namespace mpm::cli {
namespace {

using mpm::learning::NefikModel;

struct NefikArgs {
  Common common;
  std::string out, model_path;
  int samples = -1;  // -1: the subcommand's default
  std::uint64_t seed = 0;
  bool seed_given = false;
  int refine_steps = -1;
  double radius = 0;
  double margin = -1;
  int epochs = 0;
  std::vector<double> position;
};

nlohmann::json report_json(const learning::NefikReport& r, const NefikModel& m) {
  return {{"samples", r.samples},
          {"limb_samples", r.limb_samples},
          {"rules", r.anfis.rules},
          {"parameters", m.anfis.parameters()},
          {"epochs", r.anfis.epochs},
          {"best_epoch", r.anfis.best_epoch},
          {"stop_reason", r.anfis.stop_reason},
          {"train_rmse", json_number(r.anfis.train_rmse)},
          {"validation_rmse", json_number(r.anfis.validation_rmse)},
          {"test_rmse", json_number(r.anfis.test_rmse)},
          {"refine_steps", m.refine_steps},
          {"margin", m.margin},
          {"robot_digest", m.robot_digest},
          {"seconds", r.seconds}};
}

// NefikArgs's -1 and 0 defaults stand for "not given" only: a value given on the command line
// (`sub.count`) is always used, so that --samples -1 or --radius 0 is checked, not the default.
int run_train(const NefikArgs& a, const CLI::App& sub) {
  const Model model = resolve_model(a.common);
  if (a.out.empty()) throw InputError("--out", "required");
  check_out_file(a.out);
  learning::NefikTrainOptions o = learning::default_nefik_train_options();
  if (sub.count("--samples") > 0) o.samples = a.samples;
  if (a.seed_given) o.seed = o.anfis.seed = a.seed;
  if (sub.count("--refine-steps") > 0) o.refine_steps = a.refine_steps;
  if (sub.count("--margin") > 0) o.margin = a.margin;  // checked by train_nefik
  if (sub.count("--radius") > 0) {
    if (!(a.radius > 0) || !(a.radius <= 2)) throw InputError("--radius", "must lie in (0, 2]");
    o.anfis.clustering.radius = a.radius;
  }
  if (sub.count("--epochs") > 0) {
    if (a.epochs < 1) throw InputError("--epochs", "must be at least 1");
    o.anfis.max_epochs = a.epochs;
  }
  learning::NefikReport rep;
  const NefikModel m = learning::train_nefik(model, o, &rep);
  learning::save_nefik(m, a.out);
  nlohmann::json j = report_json(rep, m);
  j["model"] = a.out;
  print(j, a.common.json, [&] {
    std::cout << "NeFIK trained on " << rep.samples << " positions (" << rep.limb_samples
              << " limb samples): " << rep.anfis.rules << " rules, " << m.anfis.parameters() << " parameters, "
              << rep.anfis.epochs << " epochs (" << rep.anfis.stop_reason << ")\n"
              << "ANFIS RMSE (rad): train " << rep.anfis.train_rmse << ", validation " << rep.anfis.validation_rmse
              << ", test " << rep.anfis.test_rmse << "\n"
              << "refine steps: " << m.refine_steps << "; " << rep.seconds << " s; written to " << a.out << "\n";
  });
  return 0;
}

int run_eval(const NefikArgs& a, const CLI::App& sub) {
  const Model model = resolve_model(a.common);
  if (a.model_path.empty()) throw InputError("--model", "required");
  const NefikModel m = learning::load_nefik(a.model_path, model);
  const int samples = sub.count("--samples") > 0 ? a.samples : 10000;
  if (samples < 1) throw InputError("--samples", "must be at least 1");
  // A seed away from training's default, so that the default evaluation is held out.
  const std::uint64_t seed = a.seed_given ? a.seed : 20261217;
  const learning::NefikEvaluation ev = learning::evaluate_nefik(model, m, samples, seed);
  const nlohmann::json j = {{"samples", ev.samples},
                            {"seed", seed},
                            {"refine_steps", ev.refine_steps},
                            {"rules", m.anfis.rules()},
                            {"anfis", {{"rmse", ev.rmse_anfis}, {"max_error", ev.max_error_anfis}}},
                            {"refined", {{"rmse", ev.rmse_refined}, {"max_error", ev.max_error_refined}}},
                            {"max_fk_error", json_number(ev.max_fk_error)},
                            {"outside_domain", ev.outside_domain},
                            {"ns_per_query",
                             {{"anfis", ev.ns_per_query_anfis},
                              {"refined", ev.ns_per_query_refined},
                              {"closed_form", ev.ns_per_query_closed_form}}}};
  print(j, a.common.json, [&] {
    std::cout << "held-out positions: " << ev.samples << " (seed " << seed << "), " << ev.outside_domain
              << " outside the training box\n"
              << "pure ANFIS:   RMSE " << ev.rmse_anfis << " rad, max " << ev.max_error_anfis << " rad, "
              << ev.ns_per_query_anfis << " ns/query\n"
              << "refined (" << ev.refine_steps << " Newton steps): RMSE " << ev.rmse_refined << " rad, max "
              << ev.max_error_refined << " rad, " << ev.ns_per_query_refined << " ns/query\n"
              << "closed-form delta_ik: " << ev.ns_per_query_closed_form << " ns/query\n"
              << "max |FK(NeFIK(p)) - p|: " << ev.max_fk_error << " m\n";
  });
  return 0;
}

int run_ik(const NefikArgs& a, const CLI::App& sub) {
  const Model model = resolve_model(a.common);
  if (a.model_path.empty()) throw InputError("--model", "required");
  require_finite(a.position, "--position");
  const bool refine_given = sub.count("--refine-steps") > 0;
  if (refine_given && (a.refine_steps < 0 || a.refine_steps > 10))
    throw InputError("--refine-steps", "must lie in 0..10");
  const NefikModel m = learning::load_nefik(a.model_path, model);
  const Vector3 p(a.position[0], a.position[1], a.position[2]);
  learning::NefikWorkspace ws(m);
  const Vector3 th = learning::nefik_ik(model, m, ws, p, a.refine_steps);
  const bool in_domain = learning::nefik_in_domain(model, m, p);
  const DeltaIkResult ref = delta_ik(model, p);
  nlohmann::json j = {{"position", json_vector(p)},
                      {"theta", json_vector(th)},
                      {"refine_steps", a.refine_steps >= 0 ? a.refine_steps : m.refine_steps},
                      {"in_domain", in_domain},
                      {"closed_form", ref.reachable ? json_vector(ref.theta) : nlohmann::json(nullptr)}};
  print(j, a.common.json, [&] {
    std::cout << "theta (NeFIK): " << fmt_vec(j["theta"]) << (in_domain ? "" : "  (outside the training domain)")
              << "\ntheta (closed form): "
              << (ref.reachable ? fmt_vec(j["closed_form"]) : std::string("unreachable: ") + to_string(ref.failure))
              << "\n";
  });
  return 0;
}

// CLI11 would wrap "-1" round to 2^64 - 1 for the unsigned seed.
std::string non_negative_seed(const std::string& s) {
  return !s.empty() && s[0] == '-' ? "expected an integer in [0, 2^64 - 1], got '" + s + "'" : std::string();
}

}  // namespace

void add_nefik_command(CLI::App& app, std::vector<Command>& out) {
  auto args = std::make_shared<NefikArgs>();
  CLI::App* nf = app.add_subcommand("nefik", "learned inverse kinematics of the Delta (NeFIK): train, eval, ik");
  nf->require_subcommand(1, 1);

  CLI::App* train = nf->add_subcommand("train", "sample the workspace by FK and train the NeFIK ANFIS");
  train->add_option("--out", args->out, "model file to write (JSON)")->required();
  train->add_option("--samples", args->samples, "platform positions (default 4000)");
  train->add_option("--seed", args->seed, "sampling and split seed (default 1)")
      ->check(non_negative_seed)
      ->each([args](const std::string&) { args->seed_given = true; });
  train->add_option("--refine-steps", args->refine_steps, "Newton steps stored in the model (default 2)");
  train->add_option("--margin", args->margin,
                    "widening of the joint limits for the training samples, rad (default 0.1)");
  train->add_option("--radius", args->radius, "subtractive clustering radius (default 0.15)");
  train->add_option("--epochs", args->epochs, "maximum LM epochs (default 60)");
  add_common(train, args->common);

  CLI::App* eval = nf->add_subcommand("eval", "held-out accuracy and speed against the closed-form IK");
  eval->add_option("--model", args->model_path, "NeFIK model file")->required();
  eval->add_option("--samples", args->samples, "held-out positions (default 10000)");
  eval->add_option("--seed", args->seed, "held-out sampling seed (default 20261217)")
      ->check(non_negative_seed)
      ->each([args](const std::string&) { args->seed_given = true; });
  add_common(eval, args->common);

  CLI::App* ik = nf->add_subcommand("ik", "one query: the Delta angles of a platform position");
  ik->add_option("--model", args->model_path, "NeFIK model file")->required();
  ik->add_option("--position", args->position, "x y z in the Delta's base frame (m)")->expected(3)->required();
  ik->add_option("--refine-steps", args->refine_steps, "Newton steps (default: the model's)");
  add_common(ik, args->common);

  out.push_back({nf, [args, train, eval, ik] {
                   if (*train) return run_train(*args, *train);
                   if (*eval) return run_eval(*args, *eval);
                   return run_ik(*args, *ik);
                 }});
}

}  // namespace mpm::cli
