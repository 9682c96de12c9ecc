// mpm train, mpm online, mpm evaluate — the AL-ANFIS online planner (docs/online.md).
#include <cstdio>

#include "cli_common.hpp"
#include "mpm/planning/dataset.hpp"
#include "mpm/planning/online.hpp"

namespace mpm::cli {

namespace {

struct TrainArgs {
  Common common;
  std::vector<std::string> data;
  std::string out;
  int basis = 8;
  double radius = mpm::planning::OnlineTrainOptions{}.anfis.clustering.radius;
  int epochs = mpm::planning::OnlineTrainOptions{}.anfis.max_epochs;
  std::string method = "hybrid";
  std::string features = mpm::planning::to_string(mpm::planning::OnlineTrainOptions{}.features);
  double test_fraction = 0.15;
  double ridge = mpm::planning::OnlineTrainOptions{}.anfis.ridge;
  double width = mpm::planning::OnlineTrainOptions{}.anfis.width_factor;
};

struct OnlineArgs {
  Common common;
  std::string model, out;
  std::vector<double> from, to, base{0, 0, 0};
  double rate = 1000;
  int dense = mpm::planning::OnlineOptions{}.dense_samples;
  double max_time_scale = mpm::planning::OnlineOptions{}.max_time_scale;
  bool retry_stretched = mpm::planning::OnlineOptions{}.retry_stretched;
  bool retime = mpm::planning::OnlineOptions{}.retime;
};

struct EvaluateArgs {
  Common common;
  std::string model, pairs;
  std::vector<std::string> data;
  int dense = mpm::planning::OnlineOptions{}.dense_samples;
  bool retry_stretched = mpm::planning::OnlineOptions{}.retry_stretched;
  bool retime = mpm::planning::OnlineOptions{}.retime;
};

int run_train(const TrainArgs& a) {
  namespace pl = mpm::planning;
  if (a.out.empty()) throw InputError("--out", "a model file is required");
  const mpm::Model model = resolve_model(a.common);
  if (!(a.radius > 0 && a.radius <= 2)) throw InputError("--radius", "expected a clustering radius in (0, 2]");
  if (a.epochs < 0 || a.epochs > 100000) throw InputError("--epochs", "expected 0 to 100000");
  pl::OnlineTrainOptions opt;
  opt.basis_functions = a.basis;
  opt.features = pl::online_features_from_string(a.features, "--features");
  opt.test_fraction = a.test_fraction;
  opt.anfis.clustering.radius = a.radius;
  opt.anfis.max_epochs = a.epochs;
  if (!(a.ridge >= 0 && a.ridge <= 1e6)) throw InputError("--ridge", "expected a value in [0, 1e6]");
  opt.anfis.ridge = a.ridge;
  if (!(a.width > 0 && a.width <= 100)) throw InputError("--width", "expected a factor in (0, 100]");
  opt.anfis.width_factor = a.width;
  if (a.method == "hybrid")
    opt.anfis.method = mpm::learning::TrainingMethod::hybrid;
  else if (a.method == "lm")
    opt.anfis.method = mpm::learning::TrainingMethod::levenberg_marquardt;
  else
    throw InputError("--method", "expected hybrid or lm, got \"" + a.method + "\"");
  check_out_file(a.out, "--out");
  // Several files (e.g. runs with different seeds) train one model: same robot, N and weights.
  pl::Dataset data = pl::read_dataset(a.data.at(0));
  for (size_t i = 1; i < a.data.size(); ++i) {
    const pl::Dataset more = pl::read_dataset(a.data[i]);
    const auto& o = more.options;
    if (more.robot_digest != data.robot_digest)
      throw InputError(a.data[i], "made for another robot than " + a.data[0] + " (robot_digest differs)");
    if (o.N != data.options.N || o.discretisation != data.options.discretisation ||
        o.weights.U != data.options.weights.U || o.weights.w_t != data.options.weights.w_t ||
        o.weights.Q != data.options.weights.Q || o.weights.delta != data.options.weights.delta)
      throw InputError(a.data[i], "its N, discretisation or weights differ from " + a.data[0] + "'s");
    data.records.insert(data.records.end(), more.records.begin(), more.records.end());
  }
  pl::OnlineAccuracy acc;
  const pl::OnlineModel om = pl::train_online_model(model, data, opt, &acc);
  pl::save_online_model(om, a.out);
  nlohmann::json j = om.training;
  j["model"] = a.out;
  j["anfis_rules"] = om.anfis.rules();
  j["anfis_parameters"] = om.anfis.parameters();
  print(j, a.common.json, [&] {
    std::printf("trained on %d pairs (%d held out): %d rules, %d parameters, %.1f s\n", j["train_pairs"].get<int>(),
                j["test_pairs"].get<int>(), om.anfis.rules(), om.anfis.parameters(), j["seconds"].get<double>());
    std::printf(
        "held-out pairs: joint RMSE mean %.4g rad (p95 %.4g, max %.4g), cost ratio mean %.4f (max %.4f; converged "
        "answers only %.4f)\n",
        acc.joint_rmse_mean, acc.joint_rmse_p95, acc.joint_rmse_max, acc.cost_ratio_mean, acc.cost_ratio_max,
        acc.cost_ratio_mean_converged);
    std::printf("  %d scaled, %d out of domain, %d not converged; the basis alone: %.4g rad\n", acc.scaled,
                acc.out_of_domain, acc.not_converged, acc.projection_rmse_mean);
    std::printf("model written to %s\n", a.out.c_str());
  });
  return 0;
}

int run_online(const OnlineArgs& a) {
  namespace pl = mpm::planning;
  if (!std::isfinite(a.rate) || !(a.rate > 0) || a.rate > 1e6)
    throw InputError("--rate", "must be a sampling rate in (0, 1e6] Hz");
  if (a.dense < 0 || a.dense > 1000) throw InputError("--dense", "expected 0 to 1000 samples per interval");
  if (!(a.max_time_scale >= 1 && a.max_time_scale <= 1e3)) throw InputError("--max-time-scale", "expected 1 to 1000");
  if (!a.out.empty()) check_out_dir(a.out);
  const mpm::Model model = resolve_model(a.common);
  const mpm::Vector5 q0 = joints_arg(a.from, model, "--from"), qT = joints_arg(a.to, model, "--to");
  const mpm::BasePose base = base_arg(a.base, "--base");
  const pl::OnlineModel om = pl::load_online_model(a.model);
  // Named by its file here: online_plan's own check can only say "online model".
  if (om.robot_digest != mpm::model_digest(model))
    throw InputError(a.model, "trained for the robot with digest " + om.robot_digest + ", not this one (" +
                                  mpm::model_digest(model) + "): train one for this robot (mpm train)");
  pl::OnlineWorkspace ws(om);
  pl::OnlineOptions opt;
  opt.dense_samples = a.dense;
  opt.max_time_scale = a.max_time_scale;
  opt.retry_stretched = a.retry_stretched;
  opt.retime = a.retime;
  const pl::OnlineResult r = pl::online_plan(model, om, ws, q0, qT, base, opt);
  const nlohmann::json j = mpm::planning::online_result_to_json(r, a.model);
  if (!a.out.empty()) {
    const std::string samples =
        r.plan.knots.size() >= 2 ? mpm::samples_csv(pl::sample_plan(model, r.plan, a.rate)) : mpm::plan_csv_header();
    write_outputs(
        a.out,
        {{"trajectory.json", j.dump(2) + "\n"}, {"knots.csv", mpm::knots_csv(r.plan)}, {"samples.csv", samples}});
  }
  print(j, a.common.json, [&] {
    print_plan_summary(r.plan);
    char retimed[64] = "";
    if (r.retimed) std::snprintf(retimed, sizeof retimed, ", re-timed from x%.4g", r.uniform_time_scale);
    std::printf(
        "online:        predicted T %.4g s, stretched x%.4g%s%s, residual x%.3g, %s; %.1f us (prediction %.1f us)\n",
        r.predicted_duration, r.time_scale, r.scaled ? (" by " + r.scaled_by).c_str() : "", retimed, r.residual_scale,
        r.in_domain ? "inside the training domain" : r.domain_message.c_str(), r.total_us, r.predict_us);
  });
  return r.plan.status == "converged" ? 0 : 1;
}

int run_evaluate(const EvaluateArgs& a) {
  namespace pl = mpm::planning;
  if (a.dense < 0 || a.dense > 1000) throw InputError("--dense", "expected 0 to 1000 samples per interval");
  if (!a.pairs.empty()) check_out_file(a.pairs, "--pairs");
  const mpm::Model model = resolve_model(a.common);
  const pl::OnlineModel om = pl::load_online_model(a.model);
  if (om.robot_digest != mpm::model_digest(model))
    throw InputError(a.model, "trained for the robot with digest " + om.robot_digest + ", not this one (" +
                                  mpm::model_digest(model) + ")");
  pl::OnlineOptions opt;
  opt.dense_samples = a.dense;
  opt.retry_stretched = a.retry_stretched;
  opt.retime = a.retime;
  const pl::OnlineEvaluation ev = pl::evaluate_online_model_on_files(model, om, a.data, opt);
  if (!a.pairs.empty()) mpm::write_file_atomic(a.pairs, pl::online_pairs_csv(ev));
  const pl::OnlineAccuracy& acc = ev.accuracy;
  nlohmann::json j = pl::online_evaluation_to_json(ev);
  j["model"] = a.model;
  print(j, a.common.json, [&] {
    std::printf("%d pairs (%d records, %d whose offline solve did not converge were skipped)\n", acc.pairs, ev.records,
                ev.records_not_converged_offline);
    std::printf("joint RMSE:  mean %.4g rad, median %.4g, p95 %.4g, max %.4g\n", acc.joint_rmse_mean,
                acc.joint_rmse_median, acc.joint_rmse_p95, acc.joint_rmse_max);
    std::printf(
        "cost ratio:  mean %.4f, median %.4f, p95 %.4f, max %.4f; converged answers only: mean %.4f, %d "
        "within 5 %%\n",
        acc.cost_ratio_mean, acc.cost_ratio_median, acc.cost_ratio_p95, acc.cost_ratio_max,
        acc.cost_ratio_mean_converged, acc.within_5_percent);
    std::printf(
        "answers:     %d not converged, %d stretched, %d re-timed, %d out of domain; latency median %.1f us, "
        "p99 %.1f us\n",
        acc.not_converged, acc.scaled, acc.retimed, acc.out_of_domain, acc.latency_us_median, acc.latency_us_p99);
  });
  return 0;
}

}  // namespace

void add_online_commands(CLI::App& app, std::vector<Command>& out) {
  auto ta = std::make_shared<TrainArgs>();
  CLI::App* tr = app.add_subcommand(
      "train", "train the AL-ANFIS online planner on a dataset of optimal trajectories (mpm dataset)");
  add_common(tr, ta->common);
  tr->add_option("--data", ta->data, "dataset file(s) written by mpm dataset (same robot, N and weights)")->required();
  tr->add_option("--out", ta->out, "model file to write (JSON, atomically)")->required();
  tr->add_option("--basis", ta->basis, "shape functions per joint (default 8)");
  tr->add_option("--radius", ta->radius,
                 "subtractive-clustering radius in the unit box of the features (default 1): smaller, more rules");
  tr->add_option("--epochs", ta->epochs, "most ANFIS training epochs (default 1000; early stopping on validation)");
  tr->add_option("--method", ta->method, "ANFIS training: hybrid (default) or lm");
  tr->add_option("--ridge", ta->ridge,
                 "Tikhonov term of the consequents' least squares, in the scaled space (default 1e-5)");
  tr->add_option("--width", ta->width,
                 "membership widths as a multiple of the clustering's (sigma = width * radius / sqrt 8; default 3)");
  tr->add_option("--features", ta->features,
                 "ANFIS inputs: pair_timing (default: 19, with each joint's share of the cycloid time) or pair (8)");
  tr->add_option("--test-fraction", ta->test_fraction, "records held out for the accuracy report (default 0.15)");
  out.push_back({tr, [ta] { return run_train(*ta); }});

  auto oa = std::make_shared<OnlineArgs>();
  CLI::App* on = app.add_subcommand("online", "plan start -> goal in microseconds with a trained online model");
  add_common(on, oa->common);
  on->add_option("--model", oa->model, "model file written by mpm train")->required();
  on->add_option("--from", oa->from, "start joints thL thR th1 th2 th3 (rad)")->required()->expected(5);
  on->add_option("--to", oa->to, "goal joints thL thR th1 th2 th3 (rad), reached at rest")->required()->expected(5);
  on->add_option("--base", oa->base, "start base pose x y phi (default 0 0 0)")->expected(3);
  on->add_option("--out", oa->out, "folder for trajectory.json, knots.csv, samples.csv (all or none)")
      ->check(non_empty);
  on->add_option("--rate", oa->rate, "samples.csv rate in Hz (default 1000)");
  on->add_option("--dense", oa->dense, "limit checks per interval besides the knots (default 4)");
  on->add_option("--max-time-scale", oa->max_time_scale, "largest duration stretch before infeasible (default 20)");
  on->add_flag("--retry-stretched,!--no-retry-stretched", oa->retry_stretched,
               "realise an answer stretched by more than 5 % once more at a pre-stretched duration and keep the "
               "cheaper one (default; --no-retry-stretched: one pass, about 1 % costlier on held-out pairs)");
  on->add_flag("--retime,!--no-retime", oa->retime,
               "re-time a stretched answer with unequal intervals, each as short as its own limits allow, and keep "
               "it when cheaper (default; --no-retime: equal intervals, about 3 % costlier and 45 % faster to answer)");
  out.push_back({on, [oa] { return run_online(*oa); }});

  auto ea = std::make_shared<EvaluateArgs>();
  CLI::App* ev = app.add_subcommand(
      "evaluate",
      "accuracy of an online model on the pairs of a dataset (mpm dataset with a seed it was not trained on): joint "
      "RMSE and cost against each offline optimum, statuses, latency");
  add_common(ev, ea->common);
  ev->add_option("--model", ea->model, "model file written by mpm train")->required();
  ev->add_option("--data", ea->data, "dataset file(s) written by mpm dataset (same robot and weights as the model)")
      ->required();
  ev->add_option("--pairs", ea->pairs, "CSV file to write with one row per pair (atomically)")->check(non_empty);
  ev->add_option("--dense", ea->dense, "limit checks per interval besides the knots (default 4)");
  ev->add_flag("--retry-stretched,!--no-retry-stretched", ea->retry_stretched, "as for mpm online (default on)");
  ev->add_flag("--retime,!--no-retime", ea->retime, "as for mpm online (default on)");
  out.push_back({ev, [ea] { return run_evaluate(*ea); }});
}

}  // namespace mpm::cli
