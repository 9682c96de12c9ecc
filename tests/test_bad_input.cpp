// Bad inputs through the CLI, one table (issue 9, item 3; docs/cli-errors.md). Every row writes its
// inputs into a fresh folder, runs the real `mpm` binary and checks the contract:
//   - the exit code: 2 for bad input (our checks and the argument parser's), 1 for a solve that ran
//     but did not converge (e.g. `infeasible`), 0 only where the docs call the answer a result
//     (an unreachable `mpm ik` point); never 3 (an internal error: a bug);
//   - exit 2: stderr starts with `mpm: error: ` and names the input and the reason; stdout is empty;
//   - exit 0 and 1: stdout is exactly one JSON object, not `converged` for exit 1, and the substrings
//     appear in it (status and message);
//   - nothing is left behind or changed: the row's folder (inputs, any --out target, temporary
//     files) is snapshotted before and after — every path, its kind and its bytes — and must be
//     identical; paths outside it (/proc) must still not exist.
// Read-only output folders: the tests run as root, for whom chmod removes no write permission, so
// "cannot write there" is made with a path under a regular FILE (`--out FILE/sub`: no one can
// create a folder inside a file) and with a path in /proc (where not even root can create files).
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <functional>
#include <map>
#include <set>

#include "cli_runner.hpp"

namespace {

using namespace mpm_test;

// ---- the table ------------------------------------------------------------------------------------

// One input to create in the row's folder before the run.
struct Input {
  enum Kind { text, folder, fifo } kind = text;
  std::string path;     // relative to the row's folder
  std::string content;  // for text; may hold {F} (the fixtures' folder)
};

struct Case {
  Case(std::string name_, std::vector<Input> inputs_, std::vector<std::string> argv_, int exit_code_,
       std::vector<std::string> expect_, std::vector<std::string> not_in_ = {})
      : name(std::move(name_)),
        inputs(std::move(inputs_)),
        argv(std::move(argv_)),
        exit_code(exit_code_),
        expect(std::move(expect_)),
        not_in(std::move(not_in_)) {}
  std::string name;  // the test's name: letters, digits and _
  std::vector<Input> inputs;
  std::vector<std::string> argv;  // {D}: the row's folder, {F}: fixtures, {SRC}: the checkout, {LONG}: 300 x
  int exit_code = 2;
  std::vector<std::string> expect;  // in stderr (exit 2) or in the stdout JSON (exit 0, 1)
  std::vector<std::string> not_in;  // must not appear there
  std::vector<std::string> absent;  // absolute paths that must not exist afterwards
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

// The table is built before main (INSTANTIATE_TEST_SUITE_P), where no failure can be reported:
// a mutation whose target is missing leaves this mark, which BadInputTable.IsSound looks for.
const std::string kBrokenMutation = "# MUTATION TARGET NOT FOUND: ";

std::string read_source(const std::string& rel) {
  const std::string s = slurp(fs::path(MPM_SOURCE_DIR) / rel);
  return s.empty() ? kBrokenMutation + rel + "\n" : s;
}

// `text` with the first `from` replaced by `to` (which must be there: the mutation is real).
std::string edit(const std::string& text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  if (at == std::string::npos) return text + "\n" + kBrokenMutation + from + "\n";
  std::string s = text;
  s.replace(at, from.size(), to);
  return s;
}

const std::string& robot_text() {
  static const std::string s = read_source("examples/robots/thesis.yaml");
  return s;
}

// A valid, cheap task (N = 10) to mutate; `extra` is appended at the top level.
std::string task(const std::string& extra = "") {
  return "start:\n  q: [0, 0, 1.3, 0.8, 1.4]\ngoal:\n  q: [1, 0.8, 1.1, 1.2, 1.1]\nN: 10\n" + extra;
}

std::string task_with(const std::string& start_q, const std::string& goal, const std::string& extra = "") {
  return "start:\n  q: " + start_q + "\ngoal:\n  " + goal + "\nN: 10\n" + extra;
}

// A start in the thesis robot's joint box where the Delta is at a parallel (type1) singularity:
// |det A|/a^3 = 1e-8 < singularity_tolerance (docs/kinematics.md §7), the edge of the assembly
// region (found by bisection along th2; `mpm fk` reports singularity "type1"). Holding it at rest
// needs ~5e7 N m.
const std::string kSingularQ = "[0, 0, 1.025, 1.6001098631888329, 1.3]";
const std::vector<std::string> kSingularArgs = {"0", "0", "1.025", "1.6001098631888329", "1.3"};
// The mirror image across th1 <-> th3: the straight joint path between the two leaves the
// workspace, so the planner's warm start cannot even be rolled out.
const std::string kSingularMirrorQ = "[0, 0, 1.3, 1.6001098631888329, 1.025]";

const std::string kBlob = std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x01\xff\xfe\x85 garbage", 29);

std::string half(const std::string& s) { return s.substr(0, s.size() / 2); }

std::vector<std::string> cat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

const std::vector<std::string> kFrom = {"--from", "0", "0", "1.3", "0.8", "1.4"};
const std::vector<std::string> kTo = {"--to", "1", "0.8", "1.1", "1.2", "1.1"};
const std::string kOnlineModel = "{SRC}/examples/models/online_default.json";
const std::string kNefikModel = "{SRC}/examples/models/nefik_default.json";

std::vector<Case> robot_cases() {
  const std::string& R = robot_text();
  auto robot = [](std::string name, std::string content, std::vector<std::string> expect) {
    return Case{std::move(name),
                {{Input::text, "robot.yaml", std::move(content)}},
                {"model", "--robot", "{D}/robot.yaml", "--json"},
                2,
                std::move(expect)};
  };
  return {
      robot("robot_bad_indentation", edit(R, "  b: 0.2", " b: 0.2"), {"robot.yaml", "malformed YAML"}),
      robot("robot_unclosed_bracket", edit(R, "[2, 2, 2, 2, 2]", "[2, 2, 2, 2, 2"), {"robot.yaml", "malformed YAML"}),
      robot("robot_tab_indentation", edit(R, "  a: 0.2", "\ta: 0.2"), {"robot.yaml", "malformed YAML"}),
      robot("robot_binary_blob", kBlob, {"robot.yaml", "malformed YAML"}),
      robot("robot_string_for_number", edit(R, "  a: 0.2", "  a: abc"),
            {"robot.yaml", "geometry.a", "expected a number"}),
      robot("robot_list_for_number", edit(R, "  a: 0.2", "  a: [1, 2]"),
            {"robot.yaml", "geometry.a", "expected a number"}),
      robot("robot_map_for_list", edit(R, "q_min:    [-10, -10, 0.65, 0.65, 0.65]", "q_min: {a: 1}"),
            {"robot.yaml", "limits.q_min", "expected a list of 5 numbers"}),
      robot("robot_list_of_wrong_length", edit(R, "[2, 2, 2, 2, 2]", "[2, 2, 2, 2]"),
            {"robot.yaml", "limits.qd_max", "expected 5 numbers", "got 4"}),
      robot("robot_nan", edit(R, "  a: 0.2", "  a: .nan"), {"robot.yaml", "geometry.a", "finite", ".nan"}),
      robot("robot_inf", edit(R, "m_c: 7.5", "m_c: .inf"), {"robot.yaml", "inertia.m_c", "finite", ".inf"}),
      robot("robot_minus_inf", edit(R, "gravity: 9.81", "gravity: -.inf"), {"robot.yaml", "gravity", "finite"}),
      robot("robot_1e400", edit(R, "  b: 0.2", "  b: 1e400"), {"robot.yaml", "geometry.b", "1e400"}),
      robot("robot_unknown_top_level_key", edit(R, "name: thesis", "name: thesis\ncolour: red"),
            {"robot.yaml", "colour", "unknown key"}),
      robot("robot_unknown_nested_key", edit(R, "  a: 0.2", "  a: 0.2\n  zz: 1"),
            {"robot.yaml", "geometry.zz", "unknown key"}),
      robot("robot_missing_required_key", edit(R, "  h_min: 0.001\n", ""), {"robot.yaml", "limits.h_min", "missing"}),
      robot("robot_missing_section", "name: x\n", {"robot.yaml", "geometry", "missing required key"}),
      robot("robot_duplicate_key", edit(R, "gravity: 9.81", "gravity: 9.81\ngravity: 1"),
            {"robot.yaml", "gravity", "duplicate key"}),
      robot("robot_h_min_zero", edit(R, "h_min: 0.001", "h_min: 0"), {"robot.yaml", "limits.h_min", "positive"}),
      robot("robot_h_min_negative", edit(R, "h_min: 0.001", "h_min: -0.001"),
            {"robot.yaml", "limits.h_min", "positive"}),
      robot("robot_h_min_above_h_max", edit(R, "h_max: 0.25", "h_max: 0.0005"),
            {"robot.yaml", "limits.h_min", "inverted"}),
      robot("robot_q_min_above_q_max", edit(R, "q_min:    [-10, -10, 0.65,", "q_min:    [-10, -10, 1.7,"),
            {"robot.yaml", "limits.q_min[2]", "inverted"}),
      robot("robot_empty_file", "", {"robot.yaml", "empty robot file"}),
      robot("robot_comments_only", "# nothing here\n", {"robot.yaml", "empty robot file"}),
      // A second document after `---` was ignored before (its keys unchecked).
      robot("robot_two_yaml_documents", R + "---\ncolour: red\n", {"robot.yaml", "2 YAML documents"}),
      {"robot_file_is_a_directory",
       {{Input::folder, "robot.yaml", ""}},
       {"model", "--robot", "{D}/robot.yaml"},
       2,
       {"robot.yaml", "is a directory"}},
      {"robot_file_missing", {}, {"model", "--robot", "{D}/nofile.yaml"}, 2, {"nofile.yaml", "cannot open robot file"}},
      // An empty --robot silently meant the embedded robot before.
      {"robot_option_empty", {}, {"model", "--robot", "", "--json"}, 2, {"--robot", "empty string"}},
      {"robot_path_too_long", {}, {"model", "--robot", "{D}/{LONG}.yaml"}, 2, {"cannot open robot file"}},
      // A loader that passes but a Delta that cannot assemble at the thesis start.
      {"robot_delta_cannot_assemble",
       {{Input::text, "robot.yaml", edit(R, "  e: 0.16", "  e: 5")}},
       {"fk", "--robot", "{D}/robot.yaml", "--joints", "0", "0", "1.3", "0.8", "1.4"},
       2,
       {"--joints", "no assembly"}},
  };
}

std::vector<Case> task_cases() {
  auto plan = [](std::string name, std::string content, std::vector<std::string> expect, int code = 2) {
    return Case{std::move(name),
                {{Input::text, "task.yaml", std::move(content)}},
                {"plan", "{D}/task.yaml", "--json"},
                code,
                std::move(expect)};
  };
  const std::string T = task();
  return {
      plan("task_bad_indentation", edit(T, "goal:\n  q:", "goal:\n   q: [1, 1, 1, 1, 1]\n  qdd:"),
           {"task.yaml", "malformed YAML"}),
      plan("task_unclosed_bracket", edit(T, "1.1]", "1.1"), {"task.yaml", "malformed YAML"}),
      plan("task_tab_indentation", edit(T, "  q: [0", "\tq: [0"), {"task.yaml", "malformed YAML"}),
      plan("task_binary_blob", kBlob, {"task.yaml", "malformed YAML"}),
      plan("task_string_for_number", task("weights: {U: abc}\n"),
           {"task.yaml", "weights.U", "expected a number", "abc"}),
      plan("task_map_for_list", edit(T, "q: [0, 0, 1.3, 0.8, 1.4]", "q: {a: 1}"),
           {"task.yaml", "start.q", "expected a list of 5"}),
      plan("task_list_for_map", task("weights: [1, 2]\n"), {"task.yaml", "weights", "expected a mapping"}),
      plan("task_list_of_wrong_length", edit(T, "[0, 0, 1.3, 0.8, 1.4]", "[0, 0, 1.3, 0.8]"),
           {"task.yaml", "start.q", "expected 5 numbers", "got 4"}),
      plan("task_via_point_list_of_wrong_length", task("via_points:\n  - {position: [0, 0]}\n"),
           {"task.yaml", "via_points[0].position", "expected 3 numbers"}),
      plan("task_unknown_top_level_key", task("goal2: 1\n"), {"task.yaml", "goal2", "unknown key"}),
      plan("task_unknown_nested_key", task("solver: {nme: x}\n"), {"task.yaml", "solver.nme", "unknown key"}),
      plan("task_unknown_limit_key", task("limits: {foo: 1}\n"), {"task.yaml", "limits.foo", "unknown key"}),
      plan("task_missing_start", "goal:\n  q: [1, 0.8, 1.1, 1.2, 1.1]\n",
           {"task.yaml", "start", "missing required key"}),
      plan("task_missing_start_q", edit(T, "  q: [0, 0, 1.3, 0.8, 1.4]", "  qd: [0, 0, 0, 0, 0]"),
           {"task.yaml", "start.q", "missing required key"}),
      plan("task_goal_without_q_or_pose", edit(T, "goal:\n  q: [1, 0.8, 1.1, 1.2, 1.1]", "goal: {}"),
           {"task.yaml", "goal", "exactly one of q or pose"}),
      plan("task_goal_with_q_and_pose", edit(T, "goal:\n", "goal:\n  pose: [0, 0, 0.5, 0]\n"),
           {"task.yaml", "goal", "not both"}),
      plan("task_duplicate_key", task("N: 12\n"), {"task.yaml", "N", "duplicate key"}),
      plan("task_nan", edit(T, "1.3, 0.8, 1.4]", ".nan, 0.8, 1.4]"), {"task.yaml", "start.q[2]", "finite", ".nan"}),
      plan("task_inf", edit(T, "1.2, 1.1]", "1.2, .inf]"), {"task.yaml", "goal.q[4]", "finite", ".inf"}),
      plan("task_minus_inf", task("weights: {w_t: -.inf}\n"), {"task.yaml", "weights.w_t", "finite"}),
      plan("task_1e400", edit(T, "0.8, 1.4]", "0.8, 1e400]"), {"task.yaml", "start.q[4]", "1e400"}),
      plan("task_N_huge", edit(T, "N: 10", "N: 1000000000"), {"task.yaml", "N", "at most 2000"}),
      plan("task_N_negative", edit(T, "N: 10", "N: -5"), {"task.yaml", "N", "at least 2"}),
      plan("task_N_zero", edit(T, "N: 10", "N: 0"), {"task.yaml", "N", "at least 2"}),
      plan("task_N_fraction", edit(T, "N: 10", "N: 2.5"), {"task.yaml", "N", "expected an integer"}),
      plan("task_N_nan", edit(T, "N: 10", "N: .nan"), {"task.yaml", "N", "finite"}),
      plan("task_h_min_zero", task("limits: {h_min: 0}\n"), {"task.yaml", "limits.h_min", "positive"}),
      plan("task_h_min_negative", task("limits: {h_min: -0.1}\n"), {"task.yaml", "limits.h_min", "positive"}),
      plan("task_h_max_zero", task("limits: {h_max: 0}\n"), {"task.yaml", "limits.h_max", "positive"}),
      plan("task_h_min_above_h_max", task("limits: {h_min: 0.2, h_max: 0.1}\n"),
           {"task.yaml", "limits.h_min", "inverted"}),
      plan("task_h_min_above_robot_h_max", task("limits: {h_min: 0.3}\n"),
           {"limits.h_min", "inverted", "after the overrides"}),
      plan("task_tau_min_above_tau_max", task("limits: {tau_min: [0, 0, 0, 0, 0], tau_max: [-1, -1, -1, -1, -1]}\n"),
           {"task.yaml", "limits.tau_min[0]", "inverted"}),
      plan("task_qd_max_zero", task("limits: {qd_max: [0, 1, 1, 1, 1]}\n"),
           {"task.yaml", "limits.qd_max[0]", "positive"}),
      plan("task_weights_all_zero", task("weights: {U: 0, w_t: 0}\n"), {"task.yaml", "weights", "identically zero"}),
      plan("task_weight_negative", task("weights: {U: -1}\n"), {"task.yaml", "weights.U", ">= 0"}),
      plan("task_unknown_solver", task("solver: {name: simplex}\n"), {"task.yaml", "solver.name", "unknown solver"}),
      plan("task_unknown_discretisation", task("discretisation: rk4\n"), {"task.yaml", "discretisation", "rk4"}),
      plan("task_solver_zero_iterations", task("solver: {max_iterations: 0}\n"),
           {"task.yaml", "solver.max_iterations", "at least 1"}),
      plan("task_empty_file", "", {"task.yaml", "empty task file"}),
      plan("task_comments_only", "# nothing\n", {"task.yaml", "empty task file"}),
      plan("task_top_level_list", "- 1\n- 2\n", {"task.yaml", "expected a mapping"}),
      plan("task_two_yaml_documents", T + "---\nfoo: 1\n", {"task.yaml", "2 YAML documents"}),
      plan("task_robot_key_missing_file", task("robot: missing.yaml\n"), {"missing.yaml", "cannot open robot file"}),
      plan("task_robot_key_empty", task("robot: \"\"\n"), {"task.yaml", "robot", "empty string"}),
      {"task_robot_key_binary_blob",
       {{Input::text, "task.yaml", task("robot: blob.yaml\n")}, {Input::text, "blob.yaml", "\x01\x02\x03\n"}},
       {"plan", "{D}/task.yaml", "--json"},
       2,
       {"blob.yaml"}},
      {"task_file_is_a_directory",
       {{Input::folder, "task.yaml", ""}},
       {"plan", "{D}/task.yaml", "--json"},
       2,
       {"task.yaml", "is a directory"}},
      {"task_file_missing", {}, {"plan", "{D}/nofile.yaml", "--json"}, 2, {"nofile.yaml", "cannot open task file"}},
      // An empty TASK silently planned the thesis's case 3 before.
      {"task_argument_empty", {}, {"plan", "", "--json"}, 2, {"TASK", "empty string"}},
      // Goals outside the workspace and starts the robot cannot hold (docs/task-file.md §3,
      // docs/planning.md "Statuses").
      plan("goal_joint_outside_limits", edit(T, "1.2, 1.1]", "1.2, 1.8]"), {"goal.q th3", "outside the joint limits"}),
      plan("goal_pose_unreachable", edit(T, "q: [1, 0.8, 1.1, 1.2, 1.1]", "pose: [0, 0, 2, 0]"),
           {"goal.pose", "unreachable"}),
      plan("goal_joint_delta_does_not_assemble", edit(T, "1.1, 1.2, 1.1]", "1.025, 1.65, 1.3]"),
           {"goal.q", "does not assemble"}),
      plan("via_point_unreachable", task("via_points:\n  - {position: [0, 0, 5]}\n"),
           {"via_points[0].position", "unreachable"}),
      plan("via_point_knot_out_of_range", task("via_points:\n  - {position: [-0.2, 0.01, 0.53], knot: 10}\n"),
           {"via_points[0].knot", "1..N-1"}),
      plan("via_point_time_unreachable", task("via_points:\n  - {position: [-0.2, 0.01, 0.53], time: 1000}\n"),
           {"via_points[0].time", "cannot be reached"}),
      plan("start_outside_joint_limits", edit(T, "0.8, 1.4]", "0.5, 1.4]"),
           {"start.q th2", "outside the joint limits"}),
      plan("start_rate_above_limit",
           edit(T, "  q: [0, 0, 1.3, 0.8, 1.4]\n", "  q: [0, 0, 1.3, 0.8, 1.4]\n  qd: [0, 0, 5, 0, 0]\n"),
           {"start.qd th1", "exceeds qd_max"}),
      plan("singular_start_below_manipulability_floor",
           task_with(kSingularQ, "q: [1, 0.8, 1.1, 1.2, 1.1]", "manipulability_min: 0.001\n"),
           {"manipulability_min", "start.q", "below the floor"}),
      // Exit 1: solves that ran and did not converge, the result printed, status and message say why.
      plan("singular_start_infeasible", task_with(kSingularQ, "q: [1, 0.8, 1.1, 1.2, 1.1]"),
           {"\"status\":\"infeasible\"", "start.q", "outside the limits"}, 1),
      plan("torque_limits_below_gravity_task_override",
           task("limits: {tau_min: [-1, -1, -0.1, -0.1, -0.1], tau_max: [1, 1, 0.1, 0.1, 0.1]}\n"),
           {"\"status\":\"infeasible\"", "start.q", "outside the limits [-0.1, 0.1]", "none (infeasible task)"}, 1),
      {"torque_limits_below_gravity_robot_file",
       {{Input::text, "robot.yaml",
         edit(edit(robot_text(), "tau_min:  [-1, -1, -3, -3, -3]", "tau_min:  [-1, -1, -0.1, -0.1, -0.1]"),
              "tau_max:  [ 1,  1,  3,  3,  3]", "tau_max:  [1, 1, 0.1, 0.1, 0.1]")}},
       {"plan", "--robot", "{D}/robot.yaml", "--N", "10", "--json"},
       1,
       {"\"status\":\"infeasible\"", "start.q", "outside the limits"}},
      plan("infeasible_period_limits", task("limits: {h_max: 0.002}\n"),
           {"\"status\":\"infeasible\"", "goal q", "did not halve"}, 1),
      // Rate limits 200x too small for the motion within N h_max: a failed solve (the message
      // names no constraint yet: docs/cli-errors.md, known gaps).
      plan("infeasible_rate_limits", task("limits: {qd_max: [0.01, 0.01, 0.01, 0.01, 0.01]}\n"),
           {"\"status\":\"infeasible\"", "goal q thL"}, 1),
      plan("solver_capped_iterations", task("solver: {max_iterations: 1}\n"),
           {"\"status\":\"max_iterations\"", "goal q"}, 1),
  };
}

std::vector<Case> number_cases() {
  auto run = [](std::string name, std::vector<std::string> argv, std::vector<std::string> expect, int code = 2) {
    return Case{std::move(name), {}, std::move(argv), code, std::move(expect)};
  };
  const std::vector<std::string> plan10 = {"plan", "--N", "10", "--json"};
  return {
      run("cli_no_subcommand", {}, {"subcommand is required"}),
      run("cli_unknown_subcommand", {"track", "--json"}, {"track", "unknown subcommand"}),
      run("cli_unknown_option", cat(plan10, {"--bogus"}), {"--bogus"}),
      run("plan_N_nan", {"plan", "--N", "nan", "--json"}, {"--N", "nan"}),
      run("plan_N_inf", {"plan", "--N", "inf", "--json"}, {"--N", "inf"}),
      run("plan_N_huge", {"plan", "--N", "1000000000", "--json"}, {"--N", "[2, 2000]"}),
      // --N accepted up to 100000 before, 50x the task file's bound: minutes and gigabytes.
      run("plan_N_above_task_file_bound", {"plan", "--N", "5000", "--json"}, {"--N", "[2, 2000]"}),
      run("plan_N_negative", {"plan", "--N", "-5", "--json"}, {"--N", "-5"}),
      run("plan_N_zero", {"plan", "--N", "0", "--json"}, {"--N", "[2, 2000]"}),
      run("plan_N_fraction", {"plan", "--N", "2.5", "--json"}, {"--N", "2.5"}),
      run("plan_rate_zero", cat(plan10, {"--rate", "0", "--out", "{D}/out"}), {"--rate", "sampling rate"}),
      run("plan_rate_negative", cat(plan10, {"--rate", "-1", "--out", "{D}/out"}), {"--rate", "sampling rate"}),
      run("plan_rate_nan", cat(plan10, {"--rate", "nan", "--out", "{D}/out"}), {"--rate", "nan"}),
      run("plan_solver_unknown", cat(plan10, {"--solver", "simplex"}), {"--solver", "unknown solver"}),
      run("plan_time_limit_zero", cat(plan10, {"--time-limit", "0"}), {"--time-limit", "positive"}),
      run("plan_time_limit_nan", cat(plan10, {"--time-limit", "nan"}), {"--time-limit", "nan"}),
      run("plan_time_limit_text", cat(plan10, {"--time-limit", "1min"}), {"--time-limit", "1min"}),
      run("pareto_time_limit_negative", {"pareto", "--points", "2", "--N", "10", "--time-limit", "-5", "--json"},
          {"--time-limit", "-5"}),
      run("pareto_points_one", {"pareto", "--points", "1", "--N", "10", "--json"}, {"--points", "[2, 1000]"}),
      run("pareto_points_nan", {"pareto", "--points", "nan", "--N", "10", "--json"}, {"--points", "nan"}),
      // bad_alloc (exit 3) before: the front reserved a billion points.
      run("pareto_points_huge", {"pareto", "--points", "1000000000", "--N", "10", "--json"}, {"--points", "[2, 1000]"}),
      run("pareto_N_nan", {"pareto", "--points", "2", "--N", "nan", "--json"}, {"--N", "nan"}),
      run("profile_from_nan", cat(cat({"profile", "--from", "nan", "0", "1.3", "0.8", "1.4"}, kTo), {"--json"}),
          {"--from[0]", "finite"}),
      run("profile_to_1e400",
          {"profile", "--from", "0", "0", "1.3", "0.8", "1.4", "--to", "1", "0.8", "1.1", "1.2", "1e400"},
          {"--to[4]", "finite"}),
      run("profile_to_outside_limits",
          {"profile", "--from", "0", "0", "1.3", "0.8", "1.4", "--to", "1", "0.8", "1.1", "1.2", "2"},
          {"--to th3", "outside the joint limits"}),
      run("profile_samples_zero", cat(cat({"profile"}, cat(kFrom, kTo)), {"--samples", "0"}),
          {"--samples", "must lie in"}),
      run("profile_samples_negative", cat(cat({"profile"}, cat(kFrom, kTo)), {"--samples", "-1"}), {"--samples", "-1"}),
      run("profile_from_four_numbers",
          {"profile", "--from", "0", "0", "1.3", "0.8", "--to", "1", "0.8", "1.1", "1.2", "1.1"},
          {"--from", "5 required"}),
      run("fk_joints_inf", {"fk", "--joints", "inf", "0", "1.3", "0.8", "1.4", "--json"}, {"--joints[0]", "finite"}),
      run("fk_joints_not_a_number", {"fk", "--joints", "0", "0", "1.3", "0.8", "abc", "--json"}, {"--joints", "abc"}),
      run("fk_base_nan", {"fk", "--joints", "0", "0", "1.3", "0.8", "1.4", "--base", "nan", "0", "0"},
          {"--base[0]", "finite"}),
      run("fk_joints_outside_limits", {"fk", "--joints", "0", "0", "1.3", "0.8", "1.7"},
          {"--joints th3", "outside the joint limits"}),
      run("fk_joints_delta_does_not_assemble", {"fk", "--joints", "0", "0", "1.025", "1.65", "1.3"},
          {"--joints", "no assembly"}),
      // A singular configuration is an answer too: its class, and a null (infinite) condition number.
      run("fk_singular_configuration", cat(cat({"fk", "--joints"}, kSingularArgs), {"--json"}),
          {"\"singularity\":\"type1\"", "\"condition_number\":null"}, 0),
      // An unreachable point is an answer, not an error (docs/kinematics.md §11: exit 0).
      run("ik_pose_unreachable", {"ik", "--pose", "0", "0", "5", "--json"}, {"\"reachable\":false", "out of reach"}, 0),
      run("ik_platform_nan", {"ik", "--platform", "nan", "0", "0.3", "--json"}, {"--platform[0]", "finite"}),
      run("ik_no_target", {"ik", "--json"}, {"ik", "--platform"}),
      run("ik_platform_and_pose", {"ik", "--platform", "0", "0", "0.3", "--pose", "0", "0", "0.5"},
          {"--platform", "--pose"}),
      run("ik_base_inf", {"ik", "--pose", "0", "0", "0.5", "--base", "0", "0", "inf"}, {"--base[2]", "finite"}),
      run("dynamics_qd_nan", {"dynamics", "--joints", "0", "0", "1.3", "0.8", "1.4", "--qd", "0", "0", "nan", "0", "0"},
          {"--qd[2]", "finite"}),
      run("workspace_resolution_huge", {"workspace", "--resolution", "100000"}, {"--resolution", "[2, 400]"}),
      run("simulate_duration_nan", {"simulate", "--duration", "nan", "--json"}, {"--duration", "(0, 3600]"}),
      run("simulate_duration_negative", {"simulate", "--duration", "-1", "--json"}, {"--duration", "(0, 3600]"}),
      run("simulate_dt_zero", {"simulate", "--dt", "0", "--json"}, {"--dt", "(0, 0.1]"}),
      // 1e12 RK4 steps before: a hang.
      run("simulate_dt_tiny", {"simulate", "--dt", "1e-12", "--duration", "1", "--json"}, {"--dt", "5e7 steps"}),
      run("simulate_sample_every_zero", {"simulate", "--sample-every", "0", "--json"}, {"--sample-every", ">= 1"}),
      run("simulate_scenario_unknown", {"simulate", "--scenario", "circle", "--json"}, {"--scenario", "circle"}),
      run("simulate_kp_inf", {"simulate", "--kp", "inf", "--json"}, {"--kp", "finite"}),
      run("simulate_self_motion_nan", {"simulate", "--self-motion", "nan", "--json"}, {"--self-motion", "finite"}),
      // Silently ignored before.
      run("simulate_out_without_trajectory", {"simulate", "--duration", "0.1", "--out", "{D}/out"},
          {"--out", "--trajectory"}),
      run("simulate_hold_without_trajectory", {"simulate", "--duration", "0.1", "--hold", "1"},
          {"--hold", "--trajectory"}),
      // A duration below dt/2 gave zero steps and a NaN (null) final error with exit 0 before.
      {"simulate_duration_below_half_step",
       {},
       {"simulate", "--duration", "0.0001", "--json"},
       0,
       {"\"final_position_error\":"},
       {"\"final_position_error\":null"}},
  };
}

std::vector<Case> result_file_cases() {
  // {F}/plan/trajectory.json is a real plan result (N = 10), {F}/empty_plan/trajectory.json an
  // infeasible one with no knots (fixtures()).
  const std::string traj = "{F}/plan/trajectory.json";
  auto in = [](const std::string& content) { return std::vector<Input>{{Input::text, "result.json", content}}; };
  const std::string trunc = "@half:{F}/plan/trajectory.json";
  std::vector<Case> v;
  // The same bad result file through the three readers: view, plot, simulate --trajectory.
  struct Bad {
    std::string tag;
    std::vector<Input> inputs;
    std::string view, plot, track;  // a reason each reader gives
  };
  const std::vector<Bad> bad = {
      {"truncated_result", in(trunc), "truncated JSON", "truncated file", "truncated JSON"},
      {"result_empty_file", in(""), "empty result file", "empty file", "empty result file"},
      {"result_is_an_array", in("[1, 2, 3]"), "expected a plan result object", "expected a JSON object",
       "expected a plan result object"},
      {"result_binary_blob", in(kBlob), "result.json", "result.json", "result.json"},
      {"result_is_a_directory",
       {{Input::folder, "result.json", ""}},
       "is a directory",
       "is a folder",
       "is a directory"},
      {"result_knot_q_not_a_list", in("@knot_q_string"), "knots[3].q", "knots[3].q", "knots[3].q"},
      {"result_knot_q_null", in("@knot_q_null"), "knots[3]", "knots[3].q[2]", "knots[3].q[2]"},
  };
  for (const Bad& b : bad) {
    v.push_back(
        {"view_" + b.tag, b.inputs, {"view", "{D}/result.json", "--out", "{D}/page.html"}, 2, {"result.json", b.view}});
    v.push_back({"plot_" + b.tag,
                 b.inputs,
                 {"plot", "{D}/result.json", "--out", "{D}/figs", "--format", "svg"},
                 2,
                 {"result.json", b.plot}});
    v.push_back({"track_" + b.tag,
                 b.inputs,
                 {"simulate", "--trajectory", "{D}/result.json", "--out", "{D}/track", "--json"},
                 2,
                 {"result.json", b.track}});
  }
  auto view = [&](std::string name, std::vector<Input> inputs, const std::vector<std::string>& extra,
                  std::vector<std::string> expect) {
    return Case{std::move(name), std::move(inputs), cat({"view", traj}, extra), 2, std::move(expect)};
  };
  v.push_back({"view_result_missing",
               {},
               {"view", "{D}/nofile.json", "--out", "{D}/page.html"},
               2,
               {"nofile.json", "cannot open"}});
  v.push_back({"view_result_without_knots",
               {},
               {"view", "{F}/empty_plan/trajectory.json", "--out", "{D}/page.html"},
               2,
               {"trajectory.json", "no trajectory"}});
  v.push_back(view("view_rate_zero", {}, {"--out", "{D}/page.html", "--rate", "0"}, {"--rate", "frame rate"}));
  v.push_back(view("view_rate_nan", {}, {"--out", "{D}/page.html", "--rate", "nan"}, {"--rate", "nan"}));
  v.push_back(view("view_out_is_a_folder", {{Input::folder, "page.html", ""}}, {"--out", "{D}/page.html"},
                   {"--out", "is a folder"}));
  v.push_back(view("view_out_folder_missing", {}, {"--out", "{D}/nodir/page.html"}, {"--out", "does not exist"}));
  v.push_back(
      view("view_out_under_a_file", {{Input::text, "file", "x"}}, {"--out", "{D}/file/page.html"}, {"--out", "file"}));
  v.push_back(view("view_out_in_proc", {}, {"--out", "/proc/mpm-bad-input-test.html"},
                   {"/proc/mpm-bad-input-test.html", "cannot create"}));
  v.back().absent = {"/proc/mpm-bad-input-test.html"};
  // write_file_atomic renamed over whatever was there before: a FIFO here, /dev/null as root.
  v.push_back(view("view_out_is_a_fifo", {{Input::fifo, "page.html", ""}}, {"--out", "{D}/page.html"},
                   {"page.html", "not a regular file"}));
  // A bad input leaves an existing page as it was.
  v.push_back({"view_bad_input_keeps_existing_page",
               {{Input::text, "page.html", "<html>old</html>\n"}},
               {"view", traj, "--out", "{D}/page.html", "--task", "{D}/nofile.yaml"},
               2,
               {"nofile.yaml", "cannot open task file"}});
  v.push_back(view("view_task_empty", {}, {"--out", "{D}/page.html", "--task", ""}, {"--task", "empty string"}));
  auto plot = [&](std::string name, std::vector<Input> inputs, const std::vector<std::string>& extra,
                  std::vector<std::string> expect) {
    return Case{std::move(name), std::move(inputs), cat({"plot", traj}, extra), 2, std::move(expect)};
  };
  v.push_back({"plot_result_missing",
               {},
               {"plot", "{D}/nofile.json", "--out", "{D}/figs"},
               2,
               {"nofile.json", "no such file"}});
  v.push_back({"plot_not_a_result",
               in("{\"status\": \"converged\"}"),
               {"plot", "{D}/result.json", "--out", "{D}/figs"},
               2,
               {"result.json", "not a result"}});
  v.push_back(plot("plot_unknown_format", {}, {"--out", "{D}/figs", "--format", "gif"}, {"--format", "gif"}));
  v.push_back(plot("plot_out_under_a_file", {{Input::text, "file", "x"}}, {"--out", "{D}/file/figs"},
                   {"--out", "cannot create the folder"}));
  v.push_back(
      plot("plot_out_in_proc", {}, {"--out", "/proc/mpm-bad-input-test/figs"}, {"--out", "cannot create the folder"}));
  v.back().absent = {"/proc/mpm-bad-input-test"};
  // makedirs created the parents before failing on the last name, and they stayed.
  v.push_back(plot("plot_out_name_too_long", {}, {"--out", "{D}/a/b/{LONG}", "--format", "svg"},
                   {"--out", "cannot create the folder"}));
  v.push_back(plot("plot_task_broken", {{Input::text, "task.yaml", "start: [\n"}},
                   {"--out", "{D}/figs", "--task", "{D}/task.yaml"}, {"task.yaml", "malformed YAML"}));
  auto track = [&](std::string name, std::vector<Input> inputs, const std::vector<std::string>& extra,
                   std::vector<std::string> expect) {
    return Case{std::move(name), std::move(inputs), cat({"simulate", "--trajectory", traj, "--json"}, extra), 2,
                std::move(expect)};
  };
  v.push_back(
      {"track_result_missing", {}, {"simulate", "--trajectory", "{D}/nofile.json"}, 2, {"nofile.json", "cannot open"}});
  v.push_back({"track_result_without_knots",
               {},
               {"simulate", "--trajectory", "{F}/empty_plan/trajectory.json", "--out", "{D}/track"},
               2,
               {"trajectory.json", "0 knots"}});
  v.push_back(track("track_dt_nan", {}, {"--dt", "nan"}, {"--dt", "(0, 0.1]"}));
  v.push_back(track("track_dt_tiny", {}, {"--dt", "1e-12"}, {"--dt", "5e7 steps"}));
  v.push_back(track("track_hold_inf", {}, {"--hold", "inf"}, {"--hold", "[0, 3600]"}));
  v.push_back(track("track_initial_offset_nan", {}, {"--initial-offset", "nan", "0", "0", "0", "0"},
                    {"--initial-offset[0]", "finite"}));
  v.push_back(track("track_scenario_option", {}, {"--duration", "5"}, {"--duration", "not to --trajectory"}));
  v.push_back(track("track_plan_robot_binary_blob", {{Input::text, "robot.yaml", kBlob}},
                    {"--plan-robot", "{D}/robot.yaml"}, {"robot.yaml", "malformed YAML"}));
  v.push_back(track("track_out_under_a_file", {{Input::text, "file", "x"}}, {"--out", "{D}/file/sub"},
                    {"--out", "not a folder"}));
  // A name too long for the file system: a std::filesystem error (exit 3) after the simulation before.
  v.push_back(track("track_out_name_too_long", {}, {"--out", "{D}/a/{LONG}"}, {"--out", "too long"}));
  v.push_back(track("track_trajectory_empty", {}, {"--trajectory", ""}, {"--trajectory", "empty string"}));
  return v;
}

std::vector<Case> output_cases() {
  std::vector<Case> v;
  const std::vector<std::string> plan10 = {"plan", "--N", "10", "--json"};
  v.push_back({"plan_out_under_a_file",
               {{Input::text, "file", "x"}},
               cat(plan10, {"--out", "{D}/file/sub"}),
               2,
               {"--out", "is not a folder"}});
  v.push_back({"plan_out_is_a_file",
               {{Input::text, "out", "x"}},
               cat(plan10, {"--out", "{D}/out"}),
               2,
               {"--out", "not a folder"}});
  v.push_back({"plan_out_in_proc",
               {},
               cat(plan10, {"--out", "/proc/mpm-bad-input-test/out"}),
               2,
               {"--out", "cannot create the folder"}});
  v.back().absent = {"/proc/mpm-bad-input-test"};
  // A std::filesystem error (exit 3) after the solve before, and the parent folder `a` left behind.
  v.push_back({"plan_out_name_too_long", {}, cat(plan10, {"--out", "{D}/a/{LONG}"}), 2, {"--out", "too long"}});
  // An empty --out silently wrote nothing before.
  v.push_back({"plan_out_empty", {}, cat(plan10, {"--out", ""}), 2, {"--out", "empty string"}});
  // knots.csv is a folder: trajectory.json was replaced, then removed again, losing the old one.
  v.push_back({"plan_out_holds_a_folder_named_like_a_file",
               {{Input::text, "out/trajectory.json", "{\"old\": true}\n"}, {Input::folder, "out/knots.csv", ""}},
               cat(plan10, {"--out", "{D}/out"}),
               2,
               {"knots.csv", "is a folder"}});
  // The output folder's parents are created only after a solve: a bad task leaves none of them.
  v.push_back({"plan_out_missing_parents_bad_task",
               {{Input::text, "task.yaml", edit(task(), "N: 10", "N: 1")}},
               {"plan", "{D}/task.yaml", "--out", "{D}/a/b/c"},
               2,
               {"task.yaml", "N"}});
  v.push_back({"pareto_out_under_a_file",
               {{Input::text, "file", "x"}},
               {"pareto", "--points", "2", "--N", "10", "--out", "{D}/file/front"},
               2,
               {"--out", "is not a folder"}});
  // A runtime_error (exit 3) before: the minimum-time anchor had no trajectory to normalise by.
  v.push_back({"pareto_singular_start_no_trajectory",
               {{Input::text, "task.yaml", task_with(kSingularQ, "q: " + kSingularMirrorQ)}},
               {"pareto", "{D}/task.yaml", "--points", "2", "--json"},
               1,
               {"\"status\":\"infeasible\"", "minimum-time anchor", "start.q", "outside the limits"}});
  v.push_back({"pareto_torque_limits_below_gravity",
               {{Input::text, "task.yaml",
                 task("limits: {tau_min: [-1, -1, -0.1, -0.1, -0.1], tau_max: [1, 1, 0.1, 0.1, 0.1]}\n")}},
               {"pareto", "{D}/task.yaml", "--points", "2", "--json"},
               1,
               {"\"status\":\"infeasible\"", "start.q"}});
  return v;
}

std::vector<Case> learning_cases() {
  std::vector<Case> v;
  // mpm online
  auto online = [&](std::string name, std::vector<Input> inputs, const std::vector<std::string>& argv,
                    std::vector<std::string> expect, int code = 2) {
    return Case{std::move(name), std::move(inputs), cat(cat({"online"}, argv), {"--json"}), code, std::move(expect)};
  };
  const std::vector<std::string> q = cat(kFrom, kTo);
  auto model = [](const std::string& content) { return std::vector<Input>{{Input::text, "model.json", content}}; };
  const std::vector<std::string> mine = cat({"--model", "{D}/model.json"}, q);
  v.push_back(online("online_model_truncated", model("@half:" + kOnlineModel), mine, {"model.json", "not valid JSON"}));
  v.push_back(online("online_model_empty", model(""), mine, {"model.json", "not valid JSON"}));
  v.push_back(online("online_model_is_a_directory", {{Input::folder, "model.json", ""}}, mine,
                     {"model.json", "is a directory"}));
  v.push_back(online("online_model_missing", {}, mine, {"model.json", "cannot open"}));
  v.push_back(
      online("online_model_is_a_nefik_model", model("@copy:" + kNefikModel), mine, {"model.json", "mpmplan-online"}));
  v.push_back(
      online("online_model_rows_missing", model("@online:centers_pop"), mine, {"model.json", "centers", "rows"}));
  v.push_back(online("online_model_null_entry", model("@online:centers_null"), mine,
                     {"model.json", "centers[0][0]", "not a number"}));
  v.push_back(
      online("online_model_unknown_key", model("@online:extra_key"), mine, {"model.json", "extra", "unknown key"}));
  v.push_back(online("online_model_N_huge", model("@online:N_huge"), mine, {"model.json", "N", "[2, 1000]"}));
  // One past the bound: an answer of 1001 intervals would take seconds (the projection is N^2).
  v.push_back(online("online_model_N_above_bound", model("@online:N_1001"), mine, {"model.json", "N", "[2, 1000]"}));
  // 2^32 + 1: read through a 32-bit int it would be 1, the valid version.
  v.push_back(online("online_model_anfis_version_wraps", model("@online:anfis_version_wrap"), mine,
                     {"model.json", "anfis", "version", "expected 1"}));
  // Named "online model", not the file, before.
  v.push_back(
      online("online_model_for_another_robot", model("@online:digest"), mine, {"model.json", "digest", "train one"}));
  const std::vector<std::string> shipped = {"--model", kOnlineModel};
  v.push_back(online("online_from_nan", {}, cat(cat(shipped, {"--from", "nan", "0", "1.3", "0.8", "1.4"}), kTo),
                     {"--from[0]", "finite"}));
  v.push_back(online("online_to_outside_limits", {},
                     cat(cat(shipped, kFrom), {"--to", "1", "0.8", "1.1", "1.2", "1.9"}),
                     {"--to th3", "outside the joint limits"}));
  v.push_back(online("online_rate_zero", {}, cat(cat(shipped, q), {"--rate", "0"}), {"--rate", "sampling rate"}));
  v.push_back(online("online_rate_nan", {}, cat(cat(shipped, q), {"--rate", "nan"}), {"--rate", "sampling rate"}));
  v.push_back(online("online_dense_negative", {}, cat(cat(shipped, q), {"--dense", "-1"}), {"--dense", "0 to 1000"}));
  v.push_back(online("online_max_time_scale_nan", {}, cat(cat(shipped, q), {"--max-time-scale", "nan"}),
                     {"--max-time-scale", "1 to 1000"}));
  v.push_back(online("online_retry_stretched_with_a_value", {}, cat(cat(shipped, q), {"--retry-stretched=maybe"}),
                     {"--retry-stretched", "maybe"}));
  v.push_back(
      online("online_retime_with_a_value", {}, cat(cat(shipped, q), {"--retime=perhaps"}), {"--retime", "perhaps"}));
  v.push_back(online("online_out_under_a_file", {{Input::text, "file", "x"}},
                     cat(cat(shipped, q), {"--out", "{D}/file/out"}), {"--out", "is not a folder"}));
  v.push_back(online("online_out_empty", {}, cat(cat(shipped, q), {"--out", ""}), {"--out", "empty string"}));
  v.push_back(
      online("online_out_name_too_long", {}, cat(cat(shipped, q), {"--out", "{D}/a/{LONG}"}), {"--out", "too long"}));
  v.push_back(online("online_singular_start_infeasible", {}, cat(cat(shipped, cat({"--from"}, kSingularArgs)), kTo),
                     {"\"status\":\"infeasible\"", "start", "tau th1"}, 1));
  // mpm nefik
  auto nefik = [&](std::string name, std::vector<Input> inputs, const std::vector<std::string>& argv,
                   std::vector<std::string> expect) {
    return Case{std::move(name), std::move(inputs), cat({"nefik"}, argv), 2, std::move(expect)};
  };
  const std::vector<std::string> eval_mine = {"eval", "--model", "{D}/model.json", "--samples", "10", "--json"};
  v.push_back(
      nefik("nefik_eval_model_truncated", model("@half:" + kNefikModel), eval_mine, {"model.json", "not valid JSON"}));
  v.push_back(nefik("nefik_eval_model_is_a_directory", {{Input::folder, "model.json", ""}}, eval_mine,
                    {"model.json", "is a directory"}));
  v.push_back(nefik("nefik_eval_model_missing", {}, eval_mine, {"model.json", "cannot open"}));
  v.push_back(nefik("nefik_eval_model_is_an_online_model", model("@copy:" + kOnlineModel), eval_mine,
                    {"model.json", "mpmplan-nefik"}));
  v.push_back(nefik("nefik_eval_model_for_another_robot", model("@nefik:digest"), eval_mine,
                    {"model.json", "not for this robot"}));
  // 2^32 + 1 would read as 1 through a 32-bit int: the valid version, one refine step.
  v.push_back(nefik("nefik_eval_model_version_wraps", model("@nefik:version_wrap"), eval_mine,
                    {"model.json", "version", "expected 1"}));
  v.push_back(nefik("nefik_eval_model_refine_steps_wrap", model("@nefik:refine_steps_wrap"), eval_mine,
                    {"model.json", "refine_steps", "0..10"}));
  v.push_back(nefik("nefik_ik_model_truncated", model("@half:" + kNefikModel),
                    {"ik", "--model", "{D}/model.json", "--position", "0", "0", "0.3"},
                    {"model.json", "not valid JSON"}));
  const std::vector<std::string> eval = {"eval", "--model", kNefikModel, "--json"};
  v.push_back(nefik("nefik_eval_samples_zero", {}, cat(eval, {"--samples", "0"}), {"--samples", "at least 1"}));
  // -1 was taken as "not given" (10000 samples) before; a billion ran for hours.
  v.push_back(nefik("nefik_eval_samples_negative", {}, cat(eval, {"--samples", "-1"}), {"--samples", "at least 1"}));
  v.push_back(nefik("nefik_eval_samples_huge", {}, cat(eval, {"--samples", "1000000000"}), {"--samples", "at most"}));
  // CLI11 wrapped -1 round to 2^64 - 1 before.
  v.push_back(nefik("nefik_eval_seed_negative", {}, cat(eval, {"--samples", "3", "--seed", "-1"}), {"--seed", "-1"}));
  const std::vector<std::string> ik = {"ik", "--model", kNefikModel, "--json"};
  v.push_back(
      nefik("nefik_ik_position_nan", {}, cat(ik, {"--position", "nan", "0", "0.3"}), {"--position[0]", "finite"}));
  v.push_back(nefik("nefik_ik_refine_steps_negative", {},
                    cat(ik, {"--position", "0", "0", "0.3", "--refine-steps", "-5"}), {"--refine-steps", "0..10"}));
  v.push_back(nefik("nefik_ik_refine_steps_too_many", {},
                    cat(ik, {"--position", "0", "0", "0.3", "--refine-steps", "11"}), {"--refine-steps", "0..10"}));
  const std::vector<std::string> train = {"train", "--out", "{D}/model.json", "--json"};
  v.push_back(nefik("nefik_train_out_under_a_file", {{Input::text, "file", "x"}},
                    {"train", "--out", "{D}/file/model.json", "--samples", "50"}, {"--out", "folder does not exist"}));
  v.push_back(
      nefik("nefik_train_out_is_a_folder", {{Input::folder, "model.json", ""}}, train, {"--out", "is a folder"}));
  v.push_back(nefik("nefik_train_samples_negative", {}, cat(train, {"--samples", "-3"}), {"--samples", "at least 50"}));
  v.push_back(nefik("nefik_train_samples_huge", {}, cat(train, {"--samples", "1000000000"}), {"--samples", "at most"}));
  v.push_back(nefik("nefik_train_radius_zero", {}, cat(train, {"--radius", "0"}), {"--radius", "(0, 2]"}));
  v.push_back(nefik("nefik_train_epochs_zero", {}, cat(train, {"--epochs", "0"}), {"--epochs", "at least 1"}));
  v.push_back(nefik("nefik_train_margin_nan", {}, cat(train, {"--margin", "nan"}), {"--margin", "[0, 0.5]"}));
  v.push_back(nefik("nefik_train_margin_minus_one", {}, cat(train, {"--margin", "-1"}), {"--margin", "[0, 0.5]"}));
  // mpm train (the online model) on a dataset of mpm dataset ({F}/ds.jsonl: 3 records, N = 10).
  auto tr = [&](std::string name, std::vector<Input> inputs, const std::vector<std::string>& argv,
                std::vector<std::string> expect) {
    return Case{std::move(name), std::move(inputs), cat({"train"}, argv), 2, std::move(expect)};
  };
  auto data = [](const std::string& content) { return std::vector<Input>{{Input::text, "ds.jsonl", content}}; };
  const std::vector<std::string> mine_data = {"--data", "{D}/ds.jsonl", "--out", "{D}/model.json"};
  v.push_back(tr("train_data_truncated", data("@twothirds:{F}/ds.jsonl"), mine_data, {"ds.jsonl", "cut short"}));
  v.push_back(tr("train_data_header_only", data("@lines1:{F}/ds.jsonl"), mine_data, {"ds.jsonl", "0 of 3 records"}));
  v.push_back(
      tr("train_data_without_header", data("@drop1:{F}/ds.jsonl"), mine_data, {"ds.jsonl:1", "not a dataset file"}));
  v.push_back(tr("train_data_empty", data(""), mine_data, {"ds.jsonl", "empty file"}));
  v.push_back(tr("train_data_binary_blob", data(kBlob), mine_data, {"ds.jsonl"}));
  v.push_back(
      tr("train_data_is_a_directory", {{Input::folder, "ds.jsonl", ""}}, mine_data, {"ds.jsonl", "is a directory"}));
  v.push_back(tr("train_data_missing", {}, mine_data, {"ds.jsonl", "cannot open the dataset file"}));
  // A damaged header's count listed 2^31 expected indices before: 8 GB and two minutes.
  v.push_back(tr("train_data_header_count_huge", data("@count_huge:{F}/ds.jsonl"), mine_data,
                 {"ds.jsonl", "count", "at most 10000000 records", "2147483647"}));
  v.push_back(tr("train_data_header_N_negative", data("@N_negative:{F}/ds.jsonl"), mine_data,
                 {"ds.jsonl:1", "N", "2..2000", "-5"}));
  v.push_back(tr("train_too_few_records", {}, {"--data", "{F}/ds.jsonl", "--out", "{D}/model.json"},
                 {"--data", "need at least 20"}));
  const std::vector<std::string> good = {"--data", "{F}/ds.jsonl"};
  v.push_back(tr("train_out_under_a_file", {{Input::text, "file", "x"}}, cat(good, {"--out", "{D}/file/model.json"}),
                 {"--out", "folder does not exist"}));
  v.push_back(tr("train_out_is_a_folder", {{Input::folder, "model.json", ""}}, cat(good, {"--out", "{D}/model.json"}),
                 {"--out", "is a folder"}));
  v.push_back(
      tr("train_radius_nan", {}, cat(good, {"--out", "{D}/model.json", "--radius", "nan"}), {"--radius", "(0, 2]"}));
  v.push_back(
      tr("train_method_unknown", {}, cat(good, {"--out", "{D}/model.json", "--method", "sgd"}), {"--method", "sgd"}));
  v.push_back(
      tr("train_basis_zero", {}, cat(good, {"--out", "{D}/model.json", "--basis", "0"}), {"--basis", "1 to 20"}));
  v.push_back(tr("train_epochs_negative", {}, cat(good, {"--out", "{D}/model.json", "--epochs", "-1"}),
                 {"--epochs", "0 to 100000"}));
  v.push_back(tr("train_test_fraction_nan", {}, cat(good, {"--out", "{D}/model.json", "--test-fraction", "nan"}),
                 {"--test-fraction"}));
  v.push_back(tr("train_features_unknown", {}, cat(good, {"--out", "{D}/model.json", "--features", "timing"}),
                 {"--features", "pair or pair_timing", "timing"}));
  v.push_back(
      tr("train_width_zero", {}, cat(good, {"--out", "{D}/model.json", "--width", "0"}), {"--width", "(0, 100]"}));
  // mpm evaluate (an online model against the optima of a dataset): the same dataset readers, and
  // a --pairs file that cannot be written is refused before any query.
  auto ev = [&](std::string name, std::vector<Input> inputs, const std::vector<std::string>& argv,
                std::vector<std::string> expect) {
    return Case{std::move(name), std::move(inputs), cat({"evaluate", "--model", kOnlineModel}, argv), 2,
                std::move(expect)};
  };
  const std::vector<std::string> evaluate_mine = {"--data", "{D}/ds.jsonl", "--json"};
  v.push_back(ev("evaluate_data_truncated", data("@twothirds:{F}/ds.jsonl"), evaluate_mine, {"ds.jsonl", "cut short"}));
  v.push_back(ev("evaluate_data_empty", data(""), evaluate_mine, {"ds.jsonl", "empty file"}));
  v.push_back(ev("evaluate_data_binary_blob", data(kBlob), evaluate_mine, {"ds.jsonl"}));
  v.push_back(ev("evaluate_data_is_a_directory", {{Input::folder, "ds.jsonl", ""}}, evaluate_mine,
                 {"ds.jsonl", "is a directory"}));
  v.push_back(ev("evaluate_data_missing", {}, evaluate_mine, {"ds.jsonl", "cannot open the dataset file"}));
  v.push_back(ev("evaluate_pairs_is_a_folder", {{Input::folder, "pairs.csv", ""}},
                 {"--data", "{F}/ds.jsonl", "--pairs", "{D}/pairs.csv"}, {"--pairs", "is a folder"}));
  v.push_back(ev("evaluate_dense_huge", {}, {"--data", "{F}/ds.jsonl", "--dense", "5000"}, {"--dense", "0 to 1000"}));
  v.push_back(
      tr("train_ridge_negative", {}, cat(good, {"--out", "{D}/model.json", "--ridge", "-1"}), {"--ridge", "[0, 1e6]"}));
  // mpm dataset
  auto ds = [&](std::string name, std::vector<Input> inputs, const std::vector<std::string>& argv,
                std::vector<std::string> expect) {
    return Case{std::move(name), std::move(inputs), cat({"dataset"}, argv), 2, std::move(expect)};
  };
  const std::vector<std::string> out = {"--out", "{D}/d.jsonl", "--threads", "1"};
  v.push_back(ds("dataset_count_zero", {}, cat({"--count", "0"}, out), {"--count", "0"}));
  v.push_back(ds("dataset_count_nan", {}, cat({"--count", "nan"}, out), {"--count", "nan"}));
  v.push_back(ds("dataset_count_huge", {}, cat({"--count", "1000000000000"}, out), {"--count", "must lie in"}));
  // Fits an int, but its index lists alone would take gigabytes.
  v.push_back(ds("dataset_count_above_bound", {}, cat({"--count", "10000001"}, out), {"--count", "10000000"}));
  v.push_back(ds("dataset_N_huge", {}, cat({"--count", "2", "--N", "1000000000"}, out), {"--N", "[2, 2000]"}));
  v.push_back(
      ds("dataset_N_above_task_file_bound", {}, cat({"--count", "2", "--N", "5000"}, out), {"--N", "[2, 2000]"}));
  v.push_back(
      ds("dataset_time_limit_nan", {}, cat({"--count", "2", "--time-limit", "nan"}, out), {"--time-limit", "nan"}));
  v.push_back(
      ds("dataset_time_limit_zero", {}, cat({"--count", "2", "--time-limit", "0"}, out), {"--time-limit", "positive"}));
  v.push_back(ds("dataset_shard_out_of_range", {}, cat({"--count", "2", "--shard", "2/2"}, out), {"--shard", "2/2"}));
  v.push_back(ds("dataset_weights_nan", {}, cat({"--count", "2", "--weights", "nan,1"}, out), {"--weights", "finite"}));
  v.push_back(ds("dataset_seed_negative", {}, cat({"--count", "2", "--seed", "-1"}, out), {"--seed", "-1"}));
  v.push_back(ds("dataset_out_missing", {}, {"--count", "2"}, {"--out", "required"}));
  v.push_back(ds("dataset_out_under_a_file", {{Input::text, "file", "x"}},
                 {"--count", "2", "--out", "{D}/file/d.jsonl"}, {"--out", "does not exist"}));
  v.push_back(ds("dataset_out_is_a_folder", {{Input::folder, "d.jsonl", ""}}, {"--count", "2", "--out", "{D}/d.jsonl"},
                 {"--out", "is a folder"}));
  v.push_back(ds("dataset_out_in_proc", {}, {"--count", "1", "--N", "10", "--out", "/proc/mpm-bad-input-test.jsonl"},
                 {"/proc/mpm-bad-input-test.jsonl", "cannot create"}));
  v.back().absent = {"/proc/mpm-bad-input-test.jsonl", "/proc/mpm-bad-input-test.jsonl.partial"};
  // The robot is read before FILE.partial is made: a bad one leaves no .partial.
  v.push_back(ds("dataset_robot_binary_blob", {{Input::text, "robot.yaml", kBlob}},
                 cat({"--count", "2", "--robot", "{D}/robot.yaml"}, out), {"robot.yaml", "malformed YAML"}));
  // A .partial of another run is not touched.
  v.push_back(ds("dataset_partial_is_garbage", {{Input::text, "d.jsonl.partial", "garbage\n"}},
                 cat({"--count", "2", "--N", "10"}, out), {"d.jsonl.partial", "not a dataset header"}));
  v.push_back(ds("dataset_merge_truncated", data("@twothirds:{F}/ds.jsonl"),
                 {"merge", "--out", "{D}/m.jsonl", "{D}/ds.jsonl"}, {"ds.jsonl", "cut short"}));
  v.push_back(ds("dataset_merge_same_shard_twice", {},
                 {"merge", "--out", "{D}/m.jsonl", "{F}/ds.jsonl", "{F}/ds.jsonl"}, {"ds.jsonl", "given twice"}));
  return v;
}

// Every reader given a device: /dev/zero never ends, so reading it hung (or ran out of memory)
// before; only regular files and pipes are read now (mpm::read_input_file, the package's
// read_input_text for plot).
std::vector<Case> device_cases() {
  const std::vector<std::string> expect = {"/dev/zero", "a character device, not a regular file"};
  auto dev = [&](std::string name, std::vector<std::string> argv) {
    return Case{std::move(name), {}, std::move(argv), 2, expect};
  };
  return {
      dev("robot_file_dev_zero", {"model", "--robot", "/dev/zero", "--json"}),
      dev("task_file_dev_zero", {"plan", "/dev/zero", "--json"}),
      dev("pareto_task_dev_zero", {"pareto", "/dev/zero", "--points", "2", "--json"}),
      dev("view_result_dev_zero", {"view", "/dev/zero", "--out", "{D}/page.html"}),
      dev("plot_result_dev_zero", {"plot", "/dev/zero", "--out", "{D}/figures"}),
      dev("simulate_trajectory_dev_zero", {"simulate", "--trajectory", "/dev/zero", "--json"}),
      dev("online_model_dev_zero", cat(cat({"online", "--model", "/dev/zero"}, cat(kFrom, kTo)), {"--json"})),
      dev("train_data_dev_zero", {"train", "--data", "/dev/zero", "--out", "{D}/model.json"}),
      dev("evaluate_data_dev_zero", {"evaluate", "--model", kOnlineModel, "--data", "/dev/zero"}),
      dev("evaluate_model_dev_zero", {"evaluate", "--model", "/dev/zero", "--data", "{F}/ds.jsonl"}),
      dev("nefik_model_dev_zero", {"nefik", "eval", "--model", "/dev/zero", "--json"}),
  };
}

std::vector<Case> all_cases() {
  std::vector<Case> v;
  for (auto part : {robot_cases(), task_cases(), number_cases(), result_file_cases(), output_cases(), learning_cases(),
                    device_cases()})
    v.insert(v.end(), part.begin(), part.end());
  return v;
}

// ---- fixtures: valid files made once by mpm itself ------------------------------------------------

// ctest runs every row in its own process, many at once, and under the sanitizers making these
// files takes a minute: they are made once per mpm binary, in a folder that all rows share, by
// whichever process gets the lock first; the others wait for it and reuse the files.
fs::path fixtures() {
  static const fs::path dir = [] {
    const auto stamp = fs::last_write_time(MPM_CLI_PATH).time_since_epoch().count();
    const fs::path d = fs::temp_directory_path() /
                       ("mpm-bad-input-fixtures-" + std::to_string(std::hash<std::string>{}(MPM_CLI_PATH)) + "-" +
                        std::to_string(stamp));
    const fs::path lock_path = d.string() + ".lock", done = d / "complete";
    const int lock = ::open(lock_path.c_str(), O_CREAT | O_RDWR, 0600);
    if (lock < 0 || ::flock(lock, LOCK_EX) != 0) ADD_FAILURE() << "cannot lock " << lock_path;
    struct Unlock {
      int fd;
      ~Unlock() {
        if (fd >= 0) ::close(fd);  // releases the lock
      }
    } unlock{lock};
    if (fs::exists(done)) return d;
    fs::remove_all(d);
    fs::create_directories(d);
    const std::vector<std::vector<std::string>> runs = {
        {"plan", "--N", "10", "--out", (d / "plan").string(), "--json"},
        {"plan", (d / "empty_plan.yaml").string(), "--out", (d / "empty_plan").string(), "--json"},
        {"dataset", "--count", "3", "--N", "10", "--threads", "1", "--out", (d / "ds.jsonl").string()},
    };
    // A task infeasible before solving whose warm start cannot be rolled out: no knots.
    std::ofstream(d / "empty_plan.yaml") << task_with(kSingularQ, "q: " + kSingularMirrorQ);
    bool ok = true;
    for (const auto& a : runs) {
      const CliRun r = run_mpm(a);
      ok = ok && (r.exit_code == 0 || r.exit_code == 1);
      EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << describe(a, r);
    }
    if (ok) std::ofstream(done) << "made by " << MPM_CLI_PATH << "\n";
    return d;
  }();
  return dir;
}

std::string expand(std::string s, const fs::path& dir) {
  // The fixtures are made only for the rows that use them.
  const std::pair<std::string, std::string> subs[] = {
      {"{D}", dir.string()},
      {"{F}", s.find("{F}") != std::string::npos ? fixtures().string() : ""},
      {"{SRC}", MPM_SOURCE_DIR},
      {"{LONG}", std::string(300, 'x')}};
  for (const auto& [from, to] : subs)
    for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
      s.replace(at, from.size(), to);
  return s;
}

// The text of an input: literal, or "@op:path" made from another file.
std::string content_of(const std::string& spec, const fs::path& dir) {
  if (spec.empty() || spec[0] != '@') return expand(spec, dir);
  const size_t colon = spec.find(':');
  const std::string op = spec.substr(1, colon - 1), arg = expand(spec.substr(colon + 1), dir);
  if (op == "knot_q_string" || op == "knot_q_null") {
    json j = json::parse(slurp(fixtures() / "plan/trajectory.json"));
    if (op == "knot_q_string")
      j["knots"][3]["q"] = "abc";
    else
      j["knots"][3]["q"][2] = nullptr;
    return j.dump();
  }
  if (op == "online") {
    json j = json::parse(slurp(fs::path(MPM_SOURCE_DIR) / "examples/models/online_default.json"));
    if (arg == "centers_pop") j["anfis"]["centers"].erase(j["anfis"]["centers"].size() - 1);
    if (arg == "centers_null") j["anfis"]["centers"][0][0] = nullptr;
    if (arg == "extra_key") j["extra"] = 1;
    if (arg == "N_huge") j["N"] = 1000000000;
    if (arg == "N_1001") j["N"] = 1001;
    if (arg == "anfis_version_wrap") j["anfis"]["version"] = 4294967297ULL;
    if (arg == "digest") j["robot_digest"] = "0123456789abcdef";
    return j.dump();
  }
  if (op == "nefik") {
    json j = json::parse(slurp(fs::path(MPM_SOURCE_DIR) / "examples/models/nefik_default.json"));
    if (arg == "digest") j["robot_digest"] = "0123456789abcdef";
    if (arg == "version_wrap") j["version"] = 4294967297ULL;
    if (arg == "refine_steps_wrap") j["refine_steps"] = 4294967297ULL;
    return j.dump();
  }
  const std::string text = slurp(arg);
  if (text.empty()) ADD_FAILURE() << "fixture " << arg << " is empty or missing";
  if (op == "copy") return text;
  if (op == "half") return half(text);
  if (op == "twothirds") return text.substr(0, text.size() * 2 / 3);
  std::vector<std::string> lines;
  for (size_t b = 0, e; b < text.size(); b = e + 1) {
    e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    lines.push_back(text.substr(b, e - b));
  }
  auto join = [](const std::vector<std::string>& ls) {
    std::string s;
    for (const auto& l : ls) s += l + "\n";
    return s;
  };
  if (op == "lines1") return join({lines.at(0)});
  if (op == "drop1") return join(std::vector<std::string>(lines.begin() + 1, lines.end()));
  if (op == "count_huge" || op == "N_negative") {
    json h = json::parse(lines.at(0));
    if (op == "count_huge")
      h["options"]["count"] = 2147483647;
    else
      h["options"]["N"] = -5;
    lines[0] = h.dump();
    return join(lines);
  }
  ADD_FAILURE() << "unknown input operation " << op;
  return "";
}

// ---- snapshots: every path under a folder, its kind and its bytes ----------------------------------

std::map<std::string, std::string> snapshot(const fs::path& root) {
  std::map<std::string, std::string> s;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    const fs::path rel = fs::relative(it->path(), root);
    const fs::file_status st = it->symlink_status();
    if (fs::is_regular_file(st))
      s[rel.string()] = "file:" + slurp(it->path());
    else if (fs::is_directory(st))
      s[rel.string()] = "folder";
    else
      s[rel.string()] = "other:" + std::to_string(static_cast<int>(st.type()));  // a FIFO is never read
  }
  return s;
}

std::string diff(const std::map<std::string, std::string>& before, const std::map<std::string, std::string>& after) {
  std::string d;
  for (const auto& [p, v] : after) {
    auto it = before.find(p);
    if (it == before.end())
      d += "  new: " + p + (p.find(".tmp") != std::string::npos ? " (a temp file)" : "") + "\n";
    else if (it->second != v)
      d += "  changed: " + p + "\n";
  }
  for (const auto& [p, v] : before)
    if (!after.count(p)) d += "  removed: " + p + "\n";
  return d;
}

// ---- the test ------------------------------------------------------------------------------------------

class BadInput : public ::testing::TestWithParam<Case> {};

TEST_P(BadInput, ExitCodeMessageAndNoFiles) {
  const Case& c = GetParam();
  const fs::path dir = fresh_path("bad-" + c.name);
  fs::create_directories(dir);
  for (const Input& in : c.inputs) {
    const fs::path p = dir / in.path;
    fs::create_directories(p.parent_path());
    if (in.kind == Input::folder) {
      fs::create_directories(p);
    } else if (in.kind == Input::fifo) {
      ASSERT_EQ(::mkfifo(p.c_str(), 0644), 0) << p;
    } else {
      std::ofstream(p, std::ios::binary) << content_of(in.content, dir);
    }
  }
  std::vector<std::string> argv;
  for (const std::string& a : c.argv) argv.push_back(expand(a, dir));
  const auto before = snapshot(dir);

  const CliRun r = run_mpm(argv);
  const std::string d = describe(argv, r);

  EXPECT_EQ(r.exit_code, c.exit_code) << d;
  EXPECT_NE(r.exit_code, 3) << "an internal error: an exception other than InputError escaped\n" << d;
  std::string where;  // what the substrings are looked for in
  if (c.exit_code == 2) {
    EXPECT_EQ(r.err.rfind("mpm: error: ", 0), 0u) << "stderr must start with 'mpm: error: '\n" << d;
    EXPECT_EQ(r.out.find_first_not_of(" \t\r\n"), std::string::npos) << "stdout not empty\n" << d;
    where = r.err;
  } else {
    json j;
    try {
      j = json::parse(r.out);
    } catch (const json::exception& e) {
      ADD_FAILURE() << "stdout is not exactly one JSON value: " << e.what() << "\n" << d;
    }
    EXPECT_TRUE(j.is_object()) << d;
    if (c.exit_code == 1) {
      if (j.contains("status")) {
        EXPECT_NE(j["status"], "converged") << d;
      }
      if (j.contains("points")) {
        for (const auto& p : j["points"]) EXPECT_NE(p["status"], "converged") << d;
      }
    }
    where = j.dump();
  }
  for (const std::string& s : c.expect)
    EXPECT_NE(where.find(expand(s, dir)), std::string::npos) << "lacks '" << s << "'\n" << d;
  for (const std::string& s : c.not_in) EXPECT_EQ(where.find(s), std::string::npos) << "has '" << s << "'\n" << d;

  const auto after = snapshot(dir);
  EXPECT_TRUE(before == after) << "files left behind or changed in " << dir << ":\n" << diff(before, after) << d;
  for (const std::string& p : c.absent) EXPECT_FALSE(fs::exists(p)) << p << " exists\n" << d;
  if (!HasFailure()) fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Table, BadInput, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });

// The table is large, its names are unique and every mutation found its target.
TEST(BadInputTable, IsSound) {
  const std::vector<Case> cases = all_cases();
  std::set<std::string> names;
  for (const Case& c : cases) {
    EXPECT_TRUE(names.insert(c.name).second) << "duplicate name " << c.name;
    for (const Input& in : c.inputs)
      EXPECT_EQ(in.content.find(kBrokenMutation), std::string::npos) << c.name << ": " << in.content;
  }
  EXPECT_GE(cases.size(), 80u);
}

}  // namespace
