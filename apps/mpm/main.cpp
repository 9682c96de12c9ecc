// mpm — command-line front end of mpmplan. A thin layer over the library: parse, call, print.
// Every subcommand takes --json (exactly one JSON object on stdout); errors go to stderr with a
// message naming the bad input and a non-zero exit code.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <cerrno>  // mpm plot: execv
#include <cstdlib>
#include <cstring>
#include <unistd.h>

#include "mpm/io/json.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/io/viewer.hpp"
#include "mpm/io/robot_yaml.hpp"
#include "mpm/io/task_yaml.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/kinematics/workspace.hpp"
#include "mpm/planning/planner.hpp"
#include "mpm/control/simulation.hpp"
#include "mpm/control/tracking.hpp"
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/trajectory/cycloid.hpp"
#include "cli_common.hpp"

namespace {

using namespace mpm::cli;

// ---- planning helpers ---------------------------------------------------------------------

// Options shared by `plan` and `pareto`.
struct PlanArgs {
  std::string task;        // empty: the thesis's case 3
  std::string solver;      // empty: the task's
  std::string N;           // empty: the task's (a string, so that "nan" or "2.5" get our message)
  std::string out;         // empty: no files
  std::string time_limit;  // empty: the task's solver.time_limit
};

std::string solver_list() {
  std::string s;
  for (const char* n : mpm::planning::kSolverNames) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

int parse_knots(const std::string& text) {
  size_t used = 0;
  long long n = 0;
  try {
    n = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size())
    throw InputError("--N", "expected an integer number of intervals, got '" + text + "'");
  // The task file's bound (docs/task-file.md): a larger N is a solve of minutes and gigabytes.
  if (n < 2 || n > 2000) throw InputError("--N", "must lie in [2, 2000], got " + text);
  return static_cast<int>(n);
}

// Task, robot and overrides resolved as SPEC §7 says: --robot over the task's robot over the
// embedded default; then the task's limit overrides, validate_task.
struct Resolved {
  mpm::planning::Task task;
  mpm::Model model;
};

Resolved resolve_task(const PlanArgs& a, const Common& c) {
  Resolved r;
  // A bad --time-limit or --N is reported before the task file is read.
  const double time_limit = a.time_limit.empty() ? 0 : parse_seconds(a.time_limit, "--time-limit");
  if (a.task.empty()) {
    r.task = mpm::planning::thesis_case(mpm::planning::ThesisCase::time_energy, a.N.empty() ? 50 : parse_knots(a.N));
  } else {
    const int n = a.N.empty() ? 0 : parse_knots(a.N);
    r.task = mpm::load_task(a.task);
    if (n) r.task.N = n;
  }
  if (!a.solver.empty()) {
    if (!mpm::planning::is_solver_name(a.solver))
      throw InputError("--solver", "unknown solver '" + a.solver + "' (one of: " + solver_list() + ")");
    r.task.solver.solver = a.solver;
  }
  if (time_limit > 0) r.task.solver.time_limit = time_limit;
  const std::string robot = !c.robot.empty() ? c.robot : r.task.robot;
  const mpm::Model base = robot.empty() ? mpm::default_model() : mpm::load_model(robot);
  r.model = mpm::planning::apply_limit_overrides(base, r.task);
  mpm::planning::validate_task(r.model, r.task);
  return r;
}

void add_plan_args(CLI::App* sub, PlanArgs& a, const std::string& out_files) {
  sub->add_option("TASK", a.task, "task YAML file (default: the thesis's case 3, time and energy)")->check(non_empty);
  sub->add_option("--solver", a.solver, "solver: " + solver_list() + " (default: the task's)");
  sub->add_option("--N", a.N, "number of intervals (default: the task's; >= 2)");
  sub->add_option("--time-limit", a.time_limit, "wall-clock limit of each solve in seconds (default: the task's)")
      ->type_name("SECONDS");
  sub->add_option("--out", a.out,
                  "folder (created if needed) for " + out_files + "; written only after a solve, all or none")
      ->check(non_empty);
}

// ---- mpm plot --------------------------------------------------------------------------------
// The figures are drawn by the Python package (python/mpmplan/plot.py, docs/figures.md): this
// finds the package next to the executable (build tree <build>/python, installed
// <prefix>/lib/python3/dist-packages), resolves the robot whose limits are drawn and replaces
// itself with `/usr/bin/python3 -m mpmplan.plot`, whose exit code and messages are ours.
struct PlotArgs {
  std::string result;
  std::string out = ".";
  std::string task;    // the plan's task: its robot and limit overrides give the limits drawn
  std::string name;    // file-name prefix (default: the result's)
  std::string format;  // default: png,svg
};

[[noreturn]] void run_plot(const PlotArgs& a, const Common& c) {
  namespace fs = std::filesystem;
  nlohmann::json model;
  if (!a.task.empty()) {
    PlanArgs pa;
    pa.task = a.task;
    model = mpm::model_to_json(resolve_task(pa, c).model);
  } else {
    model = mpm::model_to_json(resolve_model(c));
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw InputError("plot", "cannot locate the mpm executable: " + ec.message());
  const fs::path bin = exe.parent_path();
  std::string package;
  for (const fs::path& dir : {bin / ".." / "python", bin / ".." / "lib" / "python3" / "dist-packages"})
    if (fs::exists(dir / "mpmplan" / "plot.py", ec)) {
      package = fs::weakly_canonical(dir, ec).string();
      break;
    }
  if (package.empty())
    throw InputError("plot", "the mpmplan Python package was not found next to " + exe.string() + " (looked in " +
                                 (bin / ".." / "python").string() + " and " +
                                 (bin / ".." / "lib/python3/dist-packages").string() + ")");
  const char* old_path = std::getenv("PYTHONPATH");
  const std::string path = package + (old_path && *old_path ? ":" + std::string(old_path) : std::string());
  ::setenv("PYTHONPATH", path.c_str(), 1);
  ::setenv("MPM_CLI", exe.c_str(), 1);
  ::setenv("MPM_PLOT_PROG", "mpm", 1);
  const std::string python = "/usr/bin/python3";
  std::vector<std::string> args = {python,  "-m",  "mpmplan.plot", a.result,
                                   "--out", a.out, "--model-json", model.dump()};
  if (!a.name.empty()) args.insert(args.end(), {"--name", a.name});
  if (!a.format.empty()) args.insert(args.end(), {"--format", a.format});
  if (c.json) args.push_back("--json");
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::cout.flush();
  ::execv(python.c_str(), argv.data());
  throw InputError(python, std::string("cannot run the figures' Python: ") + std::strerror(errno));
}

// ---- mpm view --------------------------------------------------------------------------------
// The 3D viewer page of a plan result (src/io/viewer.cpp, docs/viewer.md).
struct ViewArgs {
  std::string result;
  std::string out;
  std::string task;  // the plan's task: its robot and limit overrides give the limits marked
  double rate = 60;
};

int run_view(const ViewArgs& a, const Common& c) {
  namespace fs = std::filesystem;
  if (!std::isfinite(a.rate) || !(a.rate > 0) || a.rate > 10000)
    throw InputError("--rate", "must be a frame rate in (0, 10000] Hz, got " + std::to_string(a.rate));
  std::error_code ec;
  if (fs::is_directory(a.out, ec)) throw InputError("--out " + a.out, "is a folder, expected an .html file name");
  const fs::path parent = fs::absolute(a.out, ec).parent_path();
  if (!fs::is_directory(parent, ec))
    throw InputError("--out " + a.out, "folder " + parent.string() + " does not exist");
  if (fs::is_directory(a.result, ec))
    throw InputError(a.result, "is a directory, expected a result file (DIR/trajectory.json)");
  const mpm::planning::PlanResult result = mpm::read_plan_result_file(a.result);
  if (result.knots.size() < 2)
    throw InputError(a.result, "has no trajectory (" + std::to_string(result.knots.size()) + " knots; status " +
                                   result.status + ")");
  mpm::Model model;
  if (!a.task.empty()) {
    PlanArgs pa;
    pa.task = a.task;
    model = resolve_task(pa, c).model;
  } else {
    model = resolve_model(c);
  }
  const auto [three, orbit] = mpm::load_three_js();
  mpm::ViewerOptions vo;
  vo.rate = a.rate;
  vo.source = a.result;
  nlohmann::json scene;
  try {
    scene = mpm::viewer_scene_json(model, result, vo);
  } catch (const InputError& e) {
    throw InputError(a.result, e.what());
  }
  const std::string title = "mpm view: " + fs::path(a.result).filename().string() + " (" + result.status + ", " +
                            std::to_string(result.duration) + " s)";
  const std::string html = mpm::viewer_html(scene, three, orbit, title);
  mpm::write_file_atomic(a.out, html);
  for (const auto& w : scene["warnings"])
    std::cerr << "mpm: warning: " << a.result << ": " << w.get<std::string>() << "\n";
  nlohmann::json j;
  j["out"] = a.out;
  j["bytes"] = html.size();
  j["frames"] = scene["frames"].size();
  j["rate"] = a.rate;
  j["duration"] = mpm::json_number(result.duration);
  j["knots"] = scene["knots"].size();
  j["knots_active"] = scene["summary"]["knots_active"];
  j["knots_violated"] = scene["summary"]["knots_violated"];
  j["warnings"] = scene["warnings"];
  print(j, c.json, [&] {
    std::cout << "wrote " << a.out << ": " << j["frames"] << " frames at " << a.rate << " Hz over " << result.duration
              << " s; " << j["knots_active"] << " of " << j["knots"] << " knots with a limit active, "
              << j["knots_violated"] << " violated\n";
  });
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "mpm — kinematics, dynamics and trajectory planning of a mobile parallel manipulator\n"
      "(a 3-RRPaR Delta-like robot on a two-wheeled differential-drive base).\n"
      "Joint order everywhere: thL thR th1 th2 th3 (radians). SI units."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mpmplan 0.1.0");

  // --- model ---------------------------------------------------------------------------------
  Common model_opt;
  CLI::App* model_cmd = app.add_subcommand("model", "print the resolved robot model");
  add_common(model_cmd, model_opt);
  bool model_yaml = false;
  model_cmd->add_flag("--yaml", model_yaml, "print the model as a robot file");

  // --- fk ------------------------------------------------------------------------------------
  Common fk_opt;
  std::vector<double> fk_joints, fk_base{0, 0, 0};
  CLI::App* fk_cmd = app.add_subcommand(
      "fk", "forward kinematics: platform position, world pose, Jacobians, singularity, conditioning");
  add_common(fk_cmd, fk_opt);
  fk_cmd->add_option("--joints", fk_joints, "thL thR th1 th2 th3 (rad)")->expected(5)->required();
  fk_cmd->add_option("--base", fk_base, "base pose xm ym phim (m, m, rad; default 0 0 0)")->expected(3);

  // --- ik ------------------------------------------------------------------------------------
  Common ik_opt;
  std::vector<double> ik_platform, ik_pose, ik_base{0, 0, 0};
  CLI::App* ik_cmd =
      app.add_subcommand("ik", "inverse kinematics of the Delta from a platform position (frame B) or a world point");
  add_common(ik_cmd, ik_opt);
  auto* plat_o = ik_cmd->add_option("--platform", ik_platform, "xp yp zp in frame B (m)")->expected(3);
  auto* pose_o = ik_cmd->add_option("--pose", ik_pose, "x y z of P in the world (m)")->expected(3);
  ik_cmd->add_option("--base", ik_base, "base pose xm ym phim for --pose (default 0 0 0)")->expected(3);
  plat_o->excludes(pose_o);

  // --- workspace -------------------------------------------------------------------------------
  Common ws_opt;
  int ws_resolution = 15;
  bool ws_summary = false;
  CLI::App* ws_cmd =
      app.add_subcommand("workspace", "sample the reachable platform positions (frame B) with their condition numbers");
  add_common(ws_cmd, ws_opt);
  ws_cmd->add_option("--resolution", ws_resolution, "grid points per axis (2..400)");
  ws_cmd->add_flag("--summary", ws_summary, "omit the list of points");

  // --- profile -------------------------------------------------------------------------------
  Common pr_opt;
  std::vector<double> pr_from, pr_to;
  int pr_samples = 81;
  CLI::App* pr_cmd =
      app.add_subcommand("profile", "minimum-time cycloidal profile between two configurations, with its torques");
  add_common(pr_cmd, pr_opt);
  pr_cmd->add_option("--from", pr_from, "start thL thR th1 th2 th3 (rad)")->expected(5)->required();
  pr_cmd->add_option("--to", pr_to, "goal thL thR th1 th2 th3 (rad)")->expected(5)->required();
  pr_cmd->add_option("--samples", pr_samples, "number of samples including both ends (default 81)");

  // --- dynamics ------------------------------------------------------------------------------
  Common dy_opt;
  std::vector<double> dy_joints, dy_qd{0, 0, 0, 0, 0}, dy_qdd{0, 0, 0, 0, 0}, dy_base{0, 0, 0};
  CLI::App* dy_cmd =
      app.add_subcommand("dynamics", "inverse dynamics, mass matrix, gravity, Coriolis and energy at one state");
  add_common(dy_cmd, dy_opt);
  dy_cmd->add_option("--joints", dy_joints, "thL thR th1 th2 th3 (rad)")->expected(5)->required();
  dy_cmd->add_option("--qd", dy_qd, "joint rates x5 (rad/s; default 0)")->expected(5);
  dy_cmd->add_option("--qdd", dy_qdd, "joint accelerations x5 (rad/s^2; default 0)")->expected(5);
  dy_cmd->add_option("--base", dy_base, "base pose xm ym phim (the dynamics do not depend on it)")->expected(3);

  // --- simulate ------------------------------------------------------------------------------
  Common si_opt;
  std::string si_scenario = "line";
  mpm::SimulationOptions si;
  CLI::App* si_cmd = app.add_subcommand("simulate", "closed-loop task-space control of the thesis scenarios (RK4)");
  add_common(si_cmd, si_opt);
  si_cmd->add_option("--scenario", si_scenario, "line | parabola | hold")
      ->check(CLI::IsMember({"line", "parabola", "hold"}));
  si_cmd->add_option("--duration", si.duration, "seconds (default 10)");
  si_cmd->add_option("--kp", si.gains.kp, "K_P = kp I (default 25; 400 with --trajectory)");
  si_cmd->add_option("--kd", si.gains.kd, "K_D = kd I (default 10; 40 with --trajectory)");
  si_cmd->add_option("--dt", si.dt, "RK4 step (default 0.001 s)");
  si_cmd->add_option("--self-motion", si.self_motion_rate,
                     "constant secondary rate qdot_s per joint (thesis Fig. 5.6/5.7: 0.001, 0.0001)");
  si_cmd->add_option("--joint-limit-gain", si.joint_limit_gain,
                     "gain of the joint-limit-avoidance secondary task (default 200)");
  si_cmd->add_option("--sample-every", si.sample_every, "record every k-th step (default 10)");
  // simulate --trajectory: a plan result tracked in joint space (docs/dynamics.md §8).
  std::string si_trajectory, si_plan_robot, si_out;
  std::vector<double> si_offset;
  double si_hold = 0;
  si_cmd
      ->add_option("--trajectory", si_trajectory,
                   "track a plan result (DIR/trajectory.json of mpm plan --out DIR) with joint-space computed "
                   "torque instead of a scenario; --robot is then the simulated robot")
      ->check(non_empty);
  si_cmd
      ->add_option("--plan-robot", si_plan_robot,
                   "with --trajectory: the robot the plan was made with (default: the embedded robot)")
      ->check(non_empty);
  si_cmd
      ->add_option("--initial-offset", si_offset,
                   "with --trajectory: q(0) - q_d(0) as thL thR th1 th2 th3 (rad; default 0)")
      ->expected(5);
  si_cmd->add_option("--hold", si_hold, "with --trajectory: seconds simulated after the plan's end (default 0)");
  si_cmd
      ->add_option("--out", si_out,
                   "with --trajectory: folder (created if needed) for tracking.json (the --json object) and "
                   "tracking.csv; all or none")
      ->check(non_empty);

  // --- plan ----------------------------------------------------------------------------------
  Common pl_opt;
  PlanArgs pl_args;
  double pl_rate = 1000;
  bool pl_verbose = false;
  CLI::App* pl_cmd =
      app.add_subcommand("plan",
                         "optimal trajectory of a task (thesis Ch. 6-7): limits, torques, the time-energy cost.\n"
                         "Exit code: 0 when the solve converged, 1 when it did not (max_iterations, infeasible, ...;\n"
                         "the result is still printed and written), 2 for bad input.");
  add_common(pl_cmd, pl_opt);
  add_plan_args(pl_cmd, pl_args, "trajectory.json (the --json object), knots.csv, samples.csv");
  pl_cmd->add_option("--rate", pl_rate, "sampling rate of DIR/samples.csv in Hz (default 1000)");
  pl_cmd->add_flag("--verbose", pl_verbose, "print the solver's per-iteration log on stderr");

  // --- pareto --------------------------------------------------------------------------------
  Common pa_opt;
  PlanArgs pa_args;
  int pa_points = 0;
  CLI::App* pa_cmd =
      app.add_subcommand("pareto",
                         "time-energy Pareto front of a task: K plans weighting T/T* and E/E* by alpha and 1 - alpha.\n"
                         "Exit code: 0 when every point converged, 1 otherwise, 2 for bad input.");
  add_common(pa_cmd, pa_opt);
  add_plan_args(pa_cmd, pa_args, "pareto.json (the --json object), pareto.csv");
  pa_cmd->add_option("--points", pa_points, "number of points K >= 2, from alpha = 1 to 0")->required();

  // --- view ----------------------------------------------------------------------------------
  Common vw_opt;
  ViewArgs vw_args;
  CLI::App* vw_cmd = app.add_subcommand(
      "view",
      "3D viewer of a plan result: one self-contained HTML page (three.js inlined, works from\n"
      "file://) animating the robot along the trajectory (docs/viewer.md). Exit code 2 for bad input\n"
      "(nothing written).");
  add_common(vw_cmd, vw_opt);
  vw_cmd->add_option("RESULT", vw_args.result, "result file (DIR/trajectory.json of mpm plan --out DIR)")->required();
  vw_cmd->add_option("--out", vw_args.out, "the HTML file to write (atomically)")->required();
  vw_cmd
      ->add_option("--task", vw_args.task, "the plan's task file: its robot and limit overrides give the limits marked")
      ->check(non_empty);
  vw_cmd->add_option("--rate", vw_args.rate, "frames per second computed for the page (default 60)");

  // --- plot ----------------------------------------------------------------------------------
  Common pt_opt;
  PlotArgs pt_args;
  CLI::App* pt_cmd =
      app.add_subcommand("plot",
                         "figures (PNG and SVG) of a result file: a plan (trajectory.json, knots.csv, samples.csv), a\n"
                         "Pareto front (pareto.json), mpm simulate or mpm profile --json output (docs/figures.md).\n"
                         "Runs /usr/bin/python3 -m mpmplan.plot. Exit code 2 for bad input (nothing written).");
  add_common(pt_cmd, pt_opt);
  pt_cmd->add_option("RESULT", pt_args.result, "result file")->required();
  pt_cmd->add_option("--out", pt_args.out, "folder (created if needed) for NAME_<figure>.png/.svg (default .)");
  pt_cmd
      ->add_option("--task", pt_args.task, "the plan's task file: its robot and limit overrides give the limits drawn")
      ->check(non_empty);
  pt_cmd->add_option("--name", pt_args.name, "file-name prefix (default: the result file's name, or its folder's)");
  pt_cmd->add_option("--format", pt_args.format, "comma-separated: png, svg, pdf (default png,svg)");

  // Subcommands defined in their own files (cmd_*.cpp).
  std::vector<mpm::cli::Command> commands;
  mpm::cli::add_nefik_command(app, commands);
  mpm::cli::add_dataset_command(app, commands);
  mpm::cli::add_online_commands(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 checks "a subcommand is required" before it reports unexpected words, so `mpm foo`
    // would not name `foo`: name the first word it could not place instead.
    if (app.get_subcommands().empty() && !app.remaining().empty()) {
      std::string names;
      for (const CLI::App* sub : app.get_subcommands({})) names += (names.empty() ? "" : ", ") + sub->get_name();
      std::cerr << "mpm: error: unknown subcommand or argument '" << app.remaining().front()
                << "' (subcommands: " << names << "; run with --help for more information)\n";
      return 2;
    }
    // --help and --version are successes, printed by CLI11 as usual.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    // Every other parse error is bad input: the one convention of the CLI (docs/cli-errors.md).
    std::cerr << "mpm: error: " << e.what() << " (run with --help for more information)\n";
    return 2;
  }

  try {
    for (const mpm::cli::Command& c : commands)
      if (*c.app) return c.run();
    if (*model_cmd) {
      const mpm::Model model = resolve_model(model_opt);
      if (model_yaml) {
        std::cout << mpm::model_to_yaml(model);
        return 0;
      }
      const nlohmann::json j = mpm::model_to_json(model);
      print(j, model_opt.json, [&] { std::cout << j.dump(2) << "\n"; });
    } else if (*fk_cmd) {
      const mpm::Model model = resolve_model(fk_opt);
      const mpm::Vector5 q = joints_arg(fk_joints, model, "--joints");
      const mpm::BasePose base = base_arg(fk_base, "--base");
      mpm::Data data(model);
      const mpm::FkFailure f = mpm::kinematic_analysis(model, data, base, q);
      if (f != mpm::FkFailure::none) throw InputError("--joints", mpm::to_string(f));
      const nlohmann::json j = mpm::kinematics_to_json(data);
      print(j, fk_opt.json, [&] {
        std::cout << "platform (frame B): " << fmt_vec(j["platform"]) << " m\n"
                  << "pose [x y z phi]:   " << fmt_vec(j["pose"]) << "\n"
                  << "det A = " << data.det_a << ", det B = " << data.det_b
                  << ", singularity: " << mpm::to_string(data.singularity) << "\n"
                  << "condition number of J = " << data.condition_number << ", manipulability = " << data.manipulability
                  << "\n"
                  << "J =\n"
                  << data.J << "\n";
      });
    } else if (*ik_cmd) {
      const mpm::Model model = resolve_model(ik_opt);
      mpm::DeltaIkResult ik;
      nlohmann::json j;
      if (!ik_platform.empty()) {
        require_finite(ik_platform, "--platform");
        ik = mpm::delta_ik(model, {ik_platform[0], ik_platform[1], ik_platform[2]});
        j["platform"] = ik_platform;
      } else if (!ik_pose.empty()) {
        require_finite(ik_pose, "--pose");
        const mpm::BasePose base = base_arg(ik_base, "--base");
        ik = mpm::inverse_kinematics_world(model, base, {ik_pose[0], ik_pose[1], ik_pose[2]});
        j["pose"] = ik_pose;
        j["base"] = ik_base;
      } else {
        throw InputError("ik", "give --platform xp yp zp or --pose x y z [--base xm ym phim]");
      }
      j["reachable"] = ik.reachable;
      j["delta"] = ik.reachable ? mpm::json_vector(ik.theta) : nlohmann::json();
      if (ik.reachable) {
        nlohmann::json br = nlohmann::json::array();
        for (auto b : ik.branch) br.push_back(b == mpm::LimbBranch::working ? "working" : "other");
        j["branch"] = br;
      } else {
        j["reason"] = ik.failed_limb >= 0 ? std::string("limb ") + std::to_string(ik.failed_limb + 1) + ": " +
                                                mpm::to_string(ik.failure)
                                          : std::string(mpm::to_string(ik.failure));
      }
      print(j, ik_opt.json, [&] {
        if (ik.reachable)
          std::cout << "delta [th1 th2 th3] = " << fmt_vec(j["delta"]) << " rad\n";
        else
          std::cout << "unreachable (" << j["reason"].get<std::string>() << ")\n";
      });
    } else if (*ws_cmd) {
      const mpm::Model model = resolve_model(ws_opt);
      const mpm::WorkspaceResult ws = mpm::sample_workspace(model, {ws_resolution});
      nlohmann::json j = mpm::workspace_to_json(ws);
      if (ws_summary) j.erase("points");
      print(j, ws_opt.json, [&] {
        std::cout << ws.points.size() << " of " << ws.grid_points << " grid points reachable in box "
                  << fmt_vec(j["box_min"]) << " .. " << fmt_vec(j["box_max"]) << "\n"
                  << "condition number of J in [" << j["condition_number_min"] << ", " << j["condition_number_max"]
                  << "]\n";
      });
    } else if (*pr_cmd) {
      const mpm::Model model = resolve_model(pr_opt);
      require_finite(pr_from, "--from");
      require_finite(pr_to, "--to");
      mpm::Vector5 qa, qb;
      for (int i = 0; i < 5; ++i) {
        qa[i] = pr_from[i];
        qb[i] = pr_to[i];
      }
      const mpm::CycloidProfile prof = mpm::cycloid_min_time(model, qa, qb, "--from", "--to");
      const mpm::ProfileTorques tq = mpm::profile_torques(model, prof, pr_samples);
      const nlohmann::json j = mpm::profile_to_json(prof, tq);
      print(j, pr_opt.json, [&] {
        std::cout << "duration T = " << prof.duration << " s (binding: joint "
                  << j["binding"]["joint"].get<std::string>() << ", " << j["binding"]["limit"].get<std::string>()
                  << " limit)\n"
                  << "per joint T_j = " << fmt_vec(j["per_joint"]) << "\n"
                  << "max |tau| = " << fmt_vec(j["max_abs_tau"]) << " N m; "
                  << (tq.feasible ? "within the torque limits" : "CLAMPED to the torque limits") << "\n";
      });
    } else if (*dy_cmd) {
      const mpm::Model model = resolve_model(dy_opt);
      const mpm::Vector5 q = joints_arg(dy_joints, model, "--joints");
      require_finite(dy_qd, "--qd");
      require_finite(dy_qdd, "--qdd");
      (void)base_arg(dy_base, "--base");
      mpm::Vector5 qd, qdd;
      for (int i = 0; i < 5; ++i) {
        qd[i] = dy_qd[i];
        qdd[i] = dy_qdd[i];
      }
      mpm::DynamicsData dyn(model);
      const mpm::Vector5 tau = mpm::inverse_dynamics(model, dyn, q, qd, qdd);
      mpm::dynamics_terms(model, dyn, q, qd);
      const nlohmann::json j = mpm::dynamics_to_json(model, dyn, q, qd, tau);
      print(j, dy_opt.json, [&] {
        std::cout << "tau      = " << fmt_vec(j["tau"]) << " N m\n"
                  << "gravity  = " << fmt_vec(j["gravity"]) << "\n"
                  << "coriolis = " << fmt_vec(j["coriolis"]) << "\n"
                  << "M =\n"
                  << dyn.M << "\n";
      });
    } else if (*si_cmd && !si_trajectory.empty()) {
      for (const char* o : {"--scenario", "--duration", "--self-motion", "--joint-limit-gain"})
        if (si_cmd->count(o) > 0) throw InputError(o, "applies to the scenarios, not to --trajectory");
      if (!(si_hold >= 0 && si_hold <= 3600)) throw InputError("--hold", "must lie in [0, 3600] s");
      if (!si_out.empty()) check_out_dir(si_out);
      // An ifstream opens a directory without error on Linux; reading it then yields no text.
      std::error_code ec;
      if (std::filesystem::is_directory(si_trajectory, ec))
        throw InputError(si_trajectory, "is a directory, expected a result file (DIR/trajectory.json)");
      const mpm::Model robot = resolve_model(si_opt);
      const mpm::Model plan_robot = si_plan_robot.empty() ? mpm::default_model() : mpm::load_model(si_plan_robot);
      const mpm::planning::PlanResult plan = mpm::read_plan_result_file(si_trajectory);
      mpm::validate_plan_for_tracking(plan_robot, plan, si_trajectory);
      mpm::TrackingOptions to;
      to.dt = si.dt;
      if (si_cmd->count("--kp") > 0) to.kp = si.gains.kp;
      if (si_cmd->count("--kd") > 0) to.kd = si.gains.kd;
      if (!si_offset.empty()) {
        require_finite(si_offset, "--initial-offset");
        for (int i = 0; i < 5; ++i) to.initial_offset[i] = si_offset[i];
      }
      to.hold = si_hold;
      to.sample_every = si.sample_every;
      const mpm::TrackingResult r = mpm::track_plan(plan_robot, robot, plan, to);
      const nlohmann::json j = mpm::tracking_to_json(si_trajectory, plan, robot, to, r);
      if (!si_out.empty())
        write_outputs(si_out, {{"tracking.json", j.dump(2) + "\n"}, {"tracking.csv", mpm::tracking_csv(r)}});
      print(j, si_opt.json, [&] {
        std::cout << "tracked " << si_trajectory << " (" << r.plan_duration << " s"
                  << (to.hold > 0 ? " + " + std::to_string(to.hold) + " s hold" : std::string()) << ", kp " << to.kp
                  << ", kd " << to.kd << ", " << r.steps << " RK4 steps)\n"
                  << "joint error max " << fmt_vec(j["joint_error_max"]) << " rad (largest "
                  << r.joint_error_max.maxCoeff() << ")\n"
                  << "joint error RMS " << fmt_vec(j["joint_error_rms"]) << " rad\n"
                  << "EE position error: max " << r.max_position_error << " m, final " << r.final_position_error
                  << " m\n"
                  << "max |tau| " << fmt_vec(j["max_abs_tau"]) << " N m; "
                  << (r.torque_limits_exceeded ? "TORQUE LIMITS EXCEEDED by " + fmt_vec(j["max_torque_excess"]) + " N m"
                                               : std::string("within the torque limits"))
                  << "\n";
      });
    } else if (*si_cmd) {
      for (const char* o : {"--plan-robot", "--initial-offset", "--hold", "--out"})
        if (si_cmd->count(o) > 0) throw InputError(o, "applies to --trajectory, not to the scenarios");
      const mpm::Model model = resolve_model(si_opt);
      si.scenario = si_scenario == "line"       ? mpm::Scenario::line
                    : si_scenario == "parabola" ? mpm::Scenario::parabola
                                                : mpm::Scenario::hold;
      const mpm::SimulationResult r = mpm::simulate(model, si);
      const nlohmann::json j = mpm::simulation_to_json(si, r);
      print(j, si_opt.json, [&] {
        std::cout << "scenario " << si_scenario << ", " << si.duration << " s: max position error "
                  << r.max_position_error << " m, final " << r.final_position_error << " m, final heading error "
                  << r.final_heading_error << " rad\n"
                  << "condition number of J: max " << r.max_condition_number << ", final " << r.final_condition_number
                  << "\n"
                  << (r.max_joint_limit_violation <= 0
                          ? std::string("joint limits held")
                          : "JOINT LIMITS VIOLATED by up to " + std::to_string(r.max_joint_limit_violation) + " rad")
                  << "\n";
      });
    } else if (*pl_cmd) {
      if (!std::isfinite(pl_rate) || !(pl_rate > 0) || pl_rate > 1e6)
        throw InputError("--rate", "must be a sampling rate in (0, 1e6] Hz, got " + std::to_string(pl_rate));
      if (!pl_args.out.empty()) check_out_dir(pl_args.out);
      Resolved rs = resolve_task(pl_args, pl_opt);
      if (pl_verbose) rs.task.solver.verbose = true;
      const mpm::planning::PlanResult r = mpm::planning::plan(rs.model, rs.task);
      const nlohmann::json j = mpm::plan_result_to_json(r);
      if (!pl_args.out.empty()) {
        // Everything computed first; then the folder and the three files, all or nothing.
        const std::string traj = j.dump(2) + "\n";
        const std::string knots = mpm::knots_csv(r);
        // A failed solve may return no trajectory: then the sample file holds the header only.
        const std::string samples = r.knots.size() >= 2
                                        ? mpm::samples_csv(mpm::planning::sample_plan(rs.model, r, pl_rate))
                                        : mpm::plan_csv_header();
        write_outputs(pl_args.out, {{"trajectory.json", traj}, {"knots.csv", knots}, {"samples.csv", samples}});
      }
      print(j, pl_opt.json, [&] { print_plan_summary(r); });
      return r.status == "converged" ? 0 : 1;
    } else if (*pa_cmd) {
      if (pa_points < 2 || pa_points > 1000)
        throw InputError("--points", "must lie in [2, 1000], got " + std::to_string(pa_points));
      if (!pa_args.out.empty()) check_out_dir(pa_args.out);
      const Resolved rs = resolve_task(pa_args, pa_opt);
      const std::vector<mpm::planning::ParetoPoint> front = mpm::planning::pareto_front(rs.model, rs.task, pa_points);
      const nlohmann::json j = mpm::pareto_to_json(front);
      if (!pa_args.out.empty())
        write_outputs(pa_args.out, {{"pareto.json", j.dump(2) + "\n"}, {"pareto.csv", mpm::pareto_csv(front)}});
      bool all_converged = true;
      for (const auto& p : front) all_converged = all_converged && p.status == "converged";
      print(j, pa_opt.json, [&] {
        std::cout << "min time T* = " << j["min_time"] << " s, min energy E* = " << j["min_energy"] << "\n"
                  << "  alpha   duration [s]   energy      status\n";
        for (const auto& p : front) {
          char line[160];
          std::snprintf(line, sizeof line, "  %5.3f   %12.6g   %10.6g  %s\n", p.weight_time, p.duration, p.energy,
                        p.status.c_str());
          std::cout << line;
        }
      });
      return all_converged ? 0 : 1;
    } else if (*vw_cmd) {
      return run_view(vw_args, vw_opt);
    } else if (*pt_cmd) {
      run_plot(pt_args, pt_opt);
    }
  } catch (const InputError& e) {
    // Library options are named without dashes; say them as the user typed them.
    static const char* kOptionInputs[] = {"duration",         "dt",           "kp",      "kd",         "self-motion",
                                          "joint-limit-gain", "sample_every", "samples", "resolution", "points"};
    for (const char* name : kOptionInputs)
      if (e.input() == name) {
        std::string flag = name;
        std::replace(flag.begin(), flag.end(), '_', '-');
        std::cerr << "mpm: error: --" << flag << e.what() + e.input().size() << "\n";
        return 2;
      }
    std::cerr << "mpm: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "mpm: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
