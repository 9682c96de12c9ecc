// Task files (docs/task-file.md): the shipped examples, the loader's strictness (every rejection
// names `file: key.path` and the reason), the task_to_yaml -> task_from_yaml round trip, the
// thesis cases and the semantic checks of validate_task against the embedded robot.
//
// Reachability is judged here independently of validate_task's search: by a brute-force scan of
// delta_ik over a fine grid of platform positions at one height.
//
// The test suites are named task_* so that `ctest -R task` selects them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "mpm/io/robot_yaml.hpp"
#include "mpm/io/task_yaml.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/model/model.hpp"
#include "mpm/planning/task.hpp"
#include "test_util.hpp"

namespace {

namespace fs = std::filesystem;
using mpm::InputError;
using mpm::Vector5;
using mpm::planning::Goal;
using mpm::planning::Task;
using mpm::planning::ThesisCase;
using mpm::planning::ViaPoint;

constexpr const char* kSource = "test-task.yaml";

// The thesis's configurations (SPEC.md §5, thesis Sec. 7.5), written out here.
Vector5 thesis_start() { return (Vector5() << 0, 0, 1.3, 0.8, 1.4).finished(); }
Vector5 thesis_goal() { return (Vector5() << 1, 0.8, 1.1, 1.2, 1.1).finished(); }

const std::string kStart = "start: {q: [0, 0, 1.3, 0.8, 1.4]}\n";
const std::string kGoal = "goal: {q: [1, 0.8, 1.1, 1.2, 1.1]}\n";
const std::string kMinimal = kStart + kGoal;

std::string example(const std::string& name) { return std::string(MPM_SOURCE_DIR) + "/examples/tasks/" + name; }

// The message of the InputError that `f` throws ("" and a test failure when it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

std::string load_error(const std::string& text) {
  return error_of([&] { mpm::task_from_yaml(text, kSource); });
}

Task parse(const std::string& text) { return mpm::task_from_yaml(text, kSource); }

std::string validate_error(const Task& t, const mpm::Model& m = mpm::default_model()) {
  return error_of([&] { mpm::planning::validate_task(m, t); });
}

// Scratch directory, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    path_ =
        fs::temp_directory_path() / ("mpm-task-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = path_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }

 private:
  fs::path path_;
  static inline int counter_ = 0;
};

// Brute force: does delta_ik accept any platform position at height z_p on a 1 mm grid over
// |x_p|, |y_p| <= a + b + e (a box holding the whole workspace)?
bool height_reachable_brute(const mpm::Model& m, double z_p) {
  const double R = m.geometry.a + m.geometry.b + m.geometry.e;
  for (double x = -R; x <= R; x += 1e-3)
    for (double y = -R; y <= R; y += 1e-3)
      if (mpm::delta_ik(m, mpm::Vector3(x, y, z_p)).reachable) return true;
  return false;
}

mpm::Vector4 start_pose(const mpm::Model& m, const Task& t) {
  mpm::Data data(m);
  EXPECT_EQ(mpm::forward_kinematics(m, data, t.start_base, t.start_q), mpm::FkFailure::none);
  return data.pose;
}

// ---- the shipped examples --------------------------------------------------------------------

TEST(task_examples, EveryShippedExampleLoadsAndValidates) {
  const char* files[] = {"thesis_min_time.yaml", "thesis_min_energy.yaml", "thesis_time_energy.yaml",
                         "cartesian_via_point.yaml"};
  int n = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(std::string(MPM_SOURCE_DIR) + "/examples/tasks")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    SCOPED_TRACE(e.path().string());
    const Task t = mpm::load_task(e.path().string());
    EXPECT_FALSE(t.name.empty());
    const mpm::Model m = t.robot.empty() ? mpm::default_model() : mpm::load_model(t.robot);
    EXPECT_NO_THROW(mpm::planning::validate_task(m, t));
  }
  EXPECT_EQ(n, static_cast<int>(std::size(files))) << "a shipped task file is not listed in this test";
  for (const char* f : files) EXPECT_TRUE(fs::exists(example(f))) << f;
}

TEST(task_examples, ThesisFilesAreTheThesisCases) {
  const std::pair<const char*, ThesisCase> files[] = {{"thesis_min_time.yaml", ThesisCase::min_time},
                                                      {"thesis_min_energy.yaml", ThesisCase::min_energy},
                                                      {"thesis_time_energy.yaml", ThesisCase::time_energy}};
  for (auto [f, c] : files) {
    SCOPED_TRACE(f);
    const Task t = mpm::load_task(example(f));
    const Task ref = mpm::planning::thesis_case(c);
    EXPECT_TRUE(t.robot.empty());
    EXPECT_EQ(t.start_q, thesis_start());
    EXPECT_EQ(t.start_qd, Vector5::Zero());
    EXPECT_EQ(t.start_base.x, 0);
    EXPECT_EQ(t.start_base.y, 0);
    EXPECT_EQ(t.start_base.phi, 0);
    EXPECT_EQ(t.goal.kind, Goal::Kind::joints);
    EXPECT_EQ(t.goal.q, thesis_goal());
    EXPECT_TRUE(t.via_points.empty());
    EXPECT_EQ(t.N, 50);
    // The file's weights are the library's case (for case 3 to ~1e-15: the file writes decimals).
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(t.weights.U[i], ref.weights.U[i], 1e-15);
      EXPECT_EQ(t.weights.Q[i], ref.weights.Q[i]);
    }
    EXPECT_NEAR(t.weights.w_t, ref.weights.w_t, 1e-15);
    EXPECT_EQ(t.weights.delta, ref.weights.delta);
  }
}

TEST(task_examples, CartesianExampleHasTheIntendedGeometry) {
  const Task t = mpm::load_task(example("cartesian_via_point.yaml"));
  // The robot path is resolved against the task file's folder.
  ASSERT_FALSE(t.robot.empty());
  EXPECT_TRUE(fs::equivalent(t.robot, std::string(MPM_SOURCE_DIR) + "/examples/robots/thesis.yaml"));
  const mpm::Model m = mpm::load_model(t.robot);
  EXPECT_EQ(t.start_q, thesis_start());
  ASSERT_EQ(t.goal.kind, Goal::Kind::pose);
  ASSERT_EQ(t.via_points.size(), 1u);
  const ViaPoint& v = t.via_points[0];
  EXPECT_EQ(v.kind, ViaPoint::Kind::position);
  EXPECT_FALSE(v.timed());
  EXPECT_EQ(v.knot, -1);
  const mpm::Vector4 s = start_pose(m, t);
  const Eigen::Vector3d p0 = s.head<3>(), p1 = t.goal.pose.head<3>(), pv = v.pose.head<3>();
  const double dist = (p1 - p0).norm();
  // About 27 cm ahead at the same heading (the base drives along it: the kind of world goal the
  // planner solves today, docs/planning.md).
  EXPECT_GT(dist, 0.2);
  EXPECT_LT(dist, 0.35);
  EXPECT_NEAR(t.goal.pose[3] - s[3], 0.0, 1e-12);
  // Between start and goal and off the straight line by a few centimetres.
  const Eigen::Vector3d dir = (p1 - p0) / dist;
  const double along = (pv - p0).dot(dir), off = ((pv - p0) - along * dir).norm();
  EXPECT_GT(along / dist, 0.2);
  EXPECT_LT(along / dist, 0.8);
  EXPECT_GT(off, 0.01);
  EXPECT_LT(off, 0.15 * dist);
  // Both heights are reachable by the brute-force scan too.
  EXPECT_TRUE(height_reachable_brute(m, p1.z() - m.geometry.h));
  EXPECT_TRUE(height_reachable_brute(m, pv.z() - m.geometry.h));
  // Both weights of the mix are on.
  EXPECT_GT(t.weights.w_t, 0);
  EXPECT_GT(t.weights.U.minCoeff(), 0);
}

TEST(task_examples, TheDocumentsExamplesParseAndValidate) {
  // Every ```yaml block of docs/task-file.md is a task the loader and validate_task accept
  // (with the embedded robot: the blocks' relative robot paths point nowhere from here).
  std::ifstream in(std::string(MPM_SOURCE_DIR) + "/docs/task-file.md");
  ASSERT_TRUE(in) << "docs/task-file.md";
  std::vector<std::string> blocks;
  std::string line, block;
  bool inside = false;
  while (std::getline(in, line)) {
    if (!inside && line == "```yaml") {
      inside = true;
      block.clear();
    } else if (inside && line == "```") {
      inside = false;
      blocks.push_back(block);
    } else if (inside) {
      block += line + "\n";
    }
  }
  ASSERT_GE(blocks.size(), 2u);
  for (const std::string& b : blocks) {
    SCOPED_TRACE(b);
    Task t;
    ASSERT_NO_THROW(t = parse(b));
    EXPECT_NO_THROW(mpm::planning::validate_task(mpm::default_model(), t));
  }
}

// ---- reading every field -----------------------------------------------------------------------

TEST(task_yaml, MinimalFileGetsTheDefaults) {
  const Task t = parse(kMinimal);
  const Task d;  // the struct's defaults
  ASSERT_NE(d.solver.max_iterations, 500) << "EveryFieldIsRead needs a non-default value";
  EXPECT_TRUE(t.name.empty());
  EXPECT_TRUE(t.robot.empty());
  EXPECT_EQ(t.start_q, thesis_start());
  EXPECT_EQ(t.start_qd, Vector5::Zero());
  EXPECT_EQ(t.start_qdd, Vector5::Zero());
  EXPECT_EQ(t.start_base.x, 0);
  EXPECT_EQ(t.start_base.phi, 0);
  EXPECT_EQ(t.goal.q, thesis_goal());
  EXPECT_EQ(t.goal.qdd, Vector5::Zero());
  EXPECT_TRUE(t.via_points.empty());
  EXPECT_EQ(t.weights.U, Vector5::Ones());
  EXPECT_EQ(t.weights.w_t, 1);
  EXPECT_EQ(t.weights.Q, Vector5::Zero());
  EXPECT_EQ(t.weights.delta, 0);
  EXPECT_EQ(t.N, 50);
  EXPECT_EQ(t.discretisation, mpm::planning::Discretisation::piecewise_linear);
  EXPECT_FALSE(t.limits.q_min || t.limits.q_max || t.limits.qd_max || t.limits.qdd_max || t.limits.qddd_max ||
               t.limits.tau_min || t.limits.tau_max || t.limits.h_min || t.limits.h_max);
  EXPECT_EQ(t.manipulability_min, 0);
  // The solver options keep the struct's defaults (the planner's, which may change).
  EXPECT_EQ(t.solver.solver, "default");
  EXPECT_EQ(t.solver.tolerance, d.solver.tolerance);
  EXPECT_EQ(t.solver.max_iterations, d.solver.max_iterations);
  EXPECT_EQ(t.solver.time_limit, d.solver.time_limit);
  EXPECT_FALSE(t.solver.verbose);
}

TEST(task_yaml, EveryFieldIsRead) {
  const std::string text = R"(
name: every field
robot: robots/other.yaml
start:
  q: [0.1, -0.2, 1.0, 1.1, 1.2]
  qd: [0.01, 0.02, 0.03, 0.04, 0.05]
  qdd: [0.1, 0.2, 0.3, 0.4, 0.5]
  base: [1.5, -2.5, 0.25]
goal:
  pose: [0.7, 0.8, 0.5, -0.3]
  qdd: [-0.1, -0.2, -0.3, -0.4, -0.5]
via_points:
  - {position: [0.1, 0.2, 0.45], time: 0.6, knot: 12}
  - pose: [0.3, 0.4, 0.47, 0.2]
  - q: [0.5, 0.4, 1.2, 1.0, 1.3]
    knot: 40
weights:
  U: [1, 2, 3, 4, 5]
  w_t: 0.75
  Q: 0.5
  delta: 0.125
N: 60
discretisation: adams_bashforth
limits:
  q_min: [-5, -5, 0.7, 0.7, 0.7]
  q_max: [5, 5, 1.6, 1.6, 1.6]
  qd_max: [1, 1, 1.5, 1.5, 1.5]
  qdd_max: [4, 4, 4, 4, 4]
  qddd_max: [40, 40, 40, 40, 40]
  tau_min: [-0.5, -0.5, -2, -2, -2]
  tau_max: [0.5, 0.5, 2, 2, 2]
  h_min: 0.002
  h_max: 0.2
manipulability_min: 1.0e-4
solver:
  name: nlopt-auglag
  tolerance: 1e-8
  max_iterations: 500
  time_limit: 12.5
  verbose: true
)";
  const Task t = parse(text);
  EXPECT_EQ(t.name, "every field");
  EXPECT_EQ(t.robot, "robots/other.yaml");  // task_from_yaml leaves it as written
  EXPECT_EQ(t.start_q, (Vector5() << 0.1, -0.2, 1.0, 1.1, 1.2).finished());
  EXPECT_EQ(t.start_qd, (Vector5() << 0.01, 0.02, 0.03, 0.04, 0.05).finished());
  EXPECT_EQ(t.start_qdd, (Vector5() << 0.1, 0.2, 0.3, 0.4, 0.5).finished());
  EXPECT_EQ(t.start_base.x, 1.5);
  EXPECT_EQ(t.start_base.y, -2.5);
  EXPECT_EQ(t.start_base.phi, 0.25);
  EXPECT_EQ(t.goal.kind, Goal::Kind::pose);
  EXPECT_EQ(t.goal.pose, mpm::Vector4(0.7, 0.8, 0.5, -0.3));
  EXPECT_EQ(t.goal.qdd, (Vector5() << -0.1, -0.2, -0.3, -0.4, -0.5).finished());
  ASSERT_EQ(t.via_points.size(), 3u);
  EXPECT_EQ(t.via_points[0].kind, ViaPoint::Kind::position);
  EXPECT_EQ(t.via_points[0].pose.head<3>(), Eigen::Vector3d(0.1, 0.2, 0.45));
  EXPECT_EQ(t.via_points[0].time, 0.6);
  EXPECT_TRUE(t.via_points[0].timed());
  EXPECT_EQ(t.via_points[0].knot, 12);
  EXPECT_EQ(t.via_points[1].kind, ViaPoint::Kind::pose);
  EXPECT_EQ(t.via_points[1].pose, mpm::Vector4(0.3, 0.4, 0.47, 0.2));
  EXPECT_FALSE(t.via_points[1].timed());
  EXPECT_EQ(t.via_points[1].knot, -1);
  EXPECT_EQ(t.via_points[2].kind, ViaPoint::Kind::joints);
  EXPECT_EQ(t.via_points[2].q, (Vector5() << 0.5, 0.4, 1.2, 1.0, 1.3).finished());
  EXPECT_EQ(t.via_points[2].knot, 40);
  EXPECT_EQ(t.weights.U, (Vector5() << 1, 2, 3, 4, 5).finished());
  EXPECT_EQ(t.weights.w_t, 0.75);
  EXPECT_EQ(t.weights.Q, Vector5::Constant(0.5));  // a scalar is broadcast
  EXPECT_EQ(t.weights.delta, 0.125);
  EXPECT_EQ(t.N, 60);
  EXPECT_EQ(t.discretisation, mpm::planning::Discretisation::adams_bashforth);
  ASSERT_TRUE(t.limits.q_min && t.limits.q_max && t.limits.qd_max && t.limits.qdd_max && t.limits.qddd_max &&
              t.limits.tau_min && t.limits.tau_max && t.limits.h_min && t.limits.h_max);
  EXPECT_EQ(*t.limits.q_min, (Vector5() << -5, -5, 0.7, 0.7, 0.7).finished());
  EXPECT_EQ(*t.limits.q_max, (Vector5() << 5, 5, 1.6, 1.6, 1.6).finished());
  EXPECT_EQ(*t.limits.qd_max, (Vector5() << 1, 1, 1.5, 1.5, 1.5).finished());
  EXPECT_EQ(*t.limits.qdd_max, Vector5::Constant(4));
  EXPECT_EQ(*t.limits.qddd_max, Vector5::Constant(40));
  EXPECT_EQ(*t.limits.tau_min, (Vector5() << -0.5, -0.5, -2, -2, -2).finished());
  EXPECT_EQ(*t.limits.tau_max, (Vector5() << 0.5, 0.5, 2, 2, 2).finished());
  EXPECT_EQ(*t.limits.h_min, 0.002);
  EXPECT_EQ(*t.limits.h_max, 0.2);
  EXPECT_EQ(t.manipulability_min, 1e-4);
  EXPECT_EQ(t.solver.solver, "nlopt-auglag");
  EXPECT_EQ(t.solver.tolerance, 1e-8);
  EXPECT_EQ(t.solver.max_iterations, 500);
  EXPECT_EQ(t.solver.time_limit, 12.5);
  EXPECT_TRUE(t.solver.verbose);
}

TEST(task_yaml, AcceptedSpellings) {
  // Every discretisation name and every solver name.
  for (const char* d : {"piecewise_linear", "piecewise_constant", "adams_bashforth"}) {
    const Task t = parse(kMinimal + "discretisation: " + d + "\n");
    EXPECT_STREQ(mpm::planning::to_string(t.discretisation), d);
  }
  for (const char* s :
       {"default", "newton", "lbfgs", "ipopt", "ipopt-dense", "ipopt-sparse", "nlopt-auglag", "nlopt-slsqp"})
    EXPECT_EQ(parse(kMinimal + "solver: {name: " + s + "}\n").solver.solver, s);
  // N written as a float without fraction, the extremes of its range.
  EXPECT_EQ(parse(kMinimal + "N: 1e3\n").N, 1000);
  EXPECT_EQ(parse(kMinimal + "N: 2\n").N, 2);
  EXPECT_EQ(parse(kMinimal + "N: 2000\n").N, 2000);
  // An empty via-point list; a goal with qdd only besides q.
  EXPECT_TRUE(parse(kMinimal + "via_points: []\n").via_points.empty());
  // Zero weights are fine as long as one term is on.
  const Task t = parse(kMinimal + "weights: {U: 0, w_t: 0, Q: 0, delta: 2}\n");
  EXPECT_EQ(t.weights.delta, 2);
  EXPECT_EQ(t.weights.U, Vector5::Zero());
}

// ---- task_to_yaml round trip -----------------------------------------------------------------

void expect_same(const Task& a, const Task& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.robot, b.robot);
  EXPECT_EQ(a.start_q, b.start_q);
  EXPECT_EQ(a.start_qd, b.start_qd);
  EXPECT_EQ(a.start_qdd, b.start_qdd);
  EXPECT_EQ(a.start_base.x, b.start_base.x);
  EXPECT_EQ(a.start_base.y, b.start_base.y);
  EXPECT_EQ(a.start_base.phi, b.start_base.phi);
  EXPECT_EQ(a.goal.kind, b.goal.kind);
  if (a.goal.kind == Goal::Kind::joints) {
    EXPECT_EQ(a.goal.q, b.goal.q);
  } else {
    EXPECT_EQ(a.goal.pose, b.goal.pose);
  }
  EXPECT_EQ(a.goal.qdd, b.goal.qdd);
  ASSERT_EQ(a.via_points.size(), b.via_points.size());
  for (std::size_t i = 0; i < a.via_points.size(); ++i) {
    const ViaPoint &x = a.via_points[i], &y = b.via_points[i];
    EXPECT_EQ(x.kind, y.kind);
    if (x.kind == ViaPoint::Kind::joints) {
      EXPECT_EQ(x.q, y.q);
    }
    if (x.kind == ViaPoint::Kind::pose) {
      EXPECT_EQ(x.pose, y.pose);
    }
    if (x.kind == ViaPoint::Kind::position) {
      EXPECT_EQ(x.pose.head<3>(), y.pose.head<3>());
    }
    EXPECT_EQ(x.timed(), y.timed());
    if (x.timed()) {
      EXPECT_EQ(x.time, y.time);
    }
    EXPECT_EQ(x.knot, y.knot);
  }
  EXPECT_EQ(a.weights.U, b.weights.U);
  EXPECT_EQ(a.weights.w_t, b.weights.w_t);
  EXPECT_EQ(a.weights.Q, b.weights.Q);
  EXPECT_EQ(a.weights.delta, b.weights.delta);
  EXPECT_EQ(a.N, b.N);
  EXPECT_EQ(a.discretisation, b.discretisation);
  auto same_opt = [](const auto& x, const auto& y, const char* k) {
    EXPECT_EQ(x.has_value(), y.has_value()) << k;
    if (x && y) {
      EXPECT_EQ(*x, *y) << k;
    }
  };
  same_opt(a.limits.q_min, b.limits.q_min, "q_min");
  same_opt(a.limits.q_max, b.limits.q_max, "q_max");
  same_opt(a.limits.qd_max, b.limits.qd_max, "qd_max");
  same_opt(a.limits.qdd_max, b.limits.qdd_max, "qdd_max");
  same_opt(a.limits.qddd_max, b.limits.qddd_max, "qddd_max");
  same_opt(a.limits.tau_min, b.limits.tau_min, "tau_min");
  same_opt(a.limits.tau_max, b.limits.tau_max, "tau_max");
  same_opt(a.limits.h_min, b.limits.h_min, "h_min");
  same_opt(a.limits.h_max, b.limits.h_max, "h_max");
  EXPECT_EQ(a.manipulability_min, b.manipulability_min);
  EXPECT_EQ(a.solver.solver, b.solver.solver);
  EXPECT_EQ(a.solver.tolerance, b.solver.tolerance);
  EXPECT_EQ(a.solver.max_iterations, b.solver.max_iterations);
  EXPECT_EQ(a.solver.time_limit, b.solver.time_limit);
  EXPECT_EQ(a.solver.dense_refinements, b.solver.dense_refinements);
  EXPECT_EQ(a.solver.verbose, b.solver.verbose);
}

TEST(task_yaml, RoundTripOfEveryField) {
  Task t;
  t.name = "round: trip # with 'quotes' and \"more\"";
  t.robot = "/some/where/robot file.yaml";
  t.start_q << 1.0 / 3, -2.0 / 7, 1.1, 0.9 + 1e-13, 1.4;
  t.start_qd << 1e-17, -0.5, 0.25, 1.0 / 9, 0;
  t.start_qdd << -1.5, 2.5, 0, 0, 3.0 / 11;
  t.start_base = {12.345678901234567, -9.87654321, 3.0};
  t.goal.kind = Goal::Kind::pose;
  t.goal.pose << 0.1 / 3, 7.0 / 3, 0.5, -1.0 / 6;
  t.goal.qdd << 0.1, 0.2, 0.3, 0.4, 0.5;
  ViaPoint a, b, c;
  a.kind = ViaPoint::Kind::position;
  a.pose << 0.3, 1.0 / 7, 0.45, 0;
  b.kind = ViaPoint::Kind::pose;
  b.pose << -0.2, 0.4, 0.47, 2.0 / 3;
  b.time = 0.123456789;
  c.kind = ViaPoint::Kind::joints;
  c.q << 1, 2, 1.2, 1.3, 1.4;
  c.time = 1.75;
  c.knot = 33;
  t.via_points = {a, b, c};
  t.weights.U << 0, 1.0 / 3, 2, 1e-9, 5;
  t.weights.w_t = 1.0 / 1.2;
  t.weights.Q << 0.5, 0, 0, 0, 0.25;
  t.weights.delta = 1e-3 / 3;
  t.N = 77;
  t.discretisation = mpm::planning::Discretisation::piecewise_constant;
  t.limits.q_max = (Vector5() << 9, 9, 1.6, 1.6, 1.6).finished();
  t.limits.tau_min = Vector5::Constant(-1.0 / 3);
  t.limits.h_max = 0.2 / 3;
  t.manipulability_min = 1.0 / 3000;
  t.solver.solver = "ipopt-sparse";
  t.solver.tolerance = 1e-7 / 3;
  t.solver.max_iterations = 123456;
  t.solver.time_limit = 0.1;
  t.solver.verbose = true;
  t.solver.dense_refinements = 7;
  const std::string text = mpm::task_to_yaml(t);
  SCOPED_TRACE(text);
  const Task back = parse(text);
  expect_same(t, back);
  // And a joint goal with no via-points and no overrides; the thesis cases.
  for (const Task& x :
       {mpm::planning::thesis_case(ThesisCase::min_time, 20), mpm::planning::thesis_case(ThesisCase::min_energy),
        mpm::planning::thesis_case(ThesisCase::time_energy, 100)}) {
    SCOPED_TRACE(x.name);
    expect_same(x, parse(mpm::task_to_yaml(x)));
  }
}

// ---- load_task -------------------------------------------------------------------------------

TEST(task_yaml, LoadTaskResolvesTheRobotAndNamesTheTask) {
  TempDir dir;
  const std::string rel = dir.write("sub/task.yaml", "robot: ../robots/r.yaml\n" + kMinimal);
  const Task t = mpm::load_task(rel);
  EXPECT_EQ(t.name, rel);  // no name: the file path
  EXPECT_EQ(fs::path(t.robot), (dir.path() / "robots" / "r.yaml").lexically_normal());
  const std::string abs = dir.write("abs.yaml", "name: named\nrobot: /abs/robot.yaml\n" + kMinimal);
  const Task u = mpm::load_task(abs);
  EXPECT_EQ(u.name, "named");
  EXPECT_EQ(u.robot, "/abs/robot.yaml");
  // No robot key: the embedded robot.
  EXPECT_TRUE(mpm::load_task(dir.write("none.yaml", kMinimal)).robot.empty());
  // Errors of a loaded file name the file.
  const std::string bad = dir.write("bad.yaml", kMinimal + "N: 1\n");
  const std::string msg = error_of([&] { mpm::load_task(bad); });
  EXPECT_NE(msg.find(bad + ": N"), std::string::npos) << msg;
}

TEST(task_yaml, UnreadableFilesNameTheFile) {
  TempDir dir;
  const std::string missing = (dir.path() / "nope.yaml").string();
  std::string msg = error_of([&] { mpm::load_task(missing); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
  msg = error_of([&] { mpm::load_task(dir.path().string()); });
  EXPECT_NE(msg.find(dir.path().string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("is a directory"), std::string::npos) << msg;
  const std::string empty = dir.write("empty.yaml", "");
  msg = error_of([&] { mpm::load_task(empty); });
  EXPECT_NE(msg.find(empty + ": empty task file"), std::string::npos) << msg;
  if (::geteuid() != 0) {  // root reads anything
    const std::string locked = dir.write("locked.yaml", kMinimal);
    fs::permissions(locked, fs::perms::none);
    msg = error_of([&] { mpm::load_task(locked); });
    EXPECT_NE(msg.find(locked), std::string::npos) << msg;
  }
}

// ---- malformed files: table-driven -----------------------------------------------------------

struct Bad {
  const char* what;  // nullptr: "non-finite <key> <value>"
  std::string text;
  std::string key;     // "" = the file itself
  std::string reason;  // a part of the message
};

void PrintTo(const Bad& b, std::ostream* os) { *os << (b.what ? b.what : "non-finite") << " (" << b.key << ")"; }

class task_malformed : public ::testing::TestWithParam<Bad> {};

TEST_P(task_malformed, IsRejectedNamingKeyAndReason) {
  const Bad& b = GetParam();
  const std::string msg = load_error(b.text);
  const std::string where = std::string(kSource) + ": " + (b.key.empty() ? "" : b.key + ": ");
  EXPECT_EQ(msg.rfind(where, 0), 0u) << "message: " << msg << "\nexpected to start with: " << where;
  EXPECT_NE(msg.find(b.reason), std::string::npos) << "message: " << msg << "\nexpected reason: " << b.reason;
}

const std::string S = kStart, G = kGoal, M = kMinimal;

std::vector<Bad> malformed_cases() {
  std::vector<Bad> v = {
      // unknown keys at every level
      {"unknown top-level key", M + "speed: 3\n", "speed", "unknown key"},
      {"unknown start key", "start: {q: [0, 0, 1.3, 0.8, 1.4], qdot: [0, 0, 0, 0, 0]}\n" + G, "start.qdot",
       "unknown key"},
      {"unknown goal key", S + "goal: {q: [1, 0.8, 1.1, 1.2, 1.1], qd: [0, 0, 0, 0, 0]}\n", "goal.qd", "unknown key"},
      {"unknown via key", M + "via_points: [{position: [0, 0, 0.5], when: 1}]\n", "via_points[0].when", "unknown key"},
      {"unknown weights key", M + "weights: {R: 1}\n", "weights.R", "unknown key"},
      {"unknown limits key", M + "limits: {qd_min: [0, 0, 0, 0, 0]}\n", "limits.qd_min", "unknown key"},
      {"unknown solver key", M + "solver: {method: lbfgs}\n", "solver.method", "unknown key"},
      {"unknown key lists the allowed ones", M + "Weights: {}\n", "Weights", "allowed: N, discretisation"},
      // duplicates
      {"duplicate top-level key", M + "N: 10\nN: 20\n", "N", "duplicate key"},
      {"duplicate nested key", "start: {q: [0, 0, 1.3, 0.8, 1.4], q: [0, 0, 1, 1, 1]}\n" + G, "start.q",
       "duplicate key"},
      {"duplicate via key", M + "via_points: [{position: [0, 0, 0.5], time: 1, time: 2}]\n", "via_points[0].time",
       "duplicate key"},
      // missing required keys
      {"missing start", G, "start", "missing required key"},
      {"missing start.q", "start: {qd: [0, 0, 0, 0, 0]}\n" + G, "start.q", "missing required key"},
      {"missing goal", S, "goal", "missing required key"},
      {"goal with neither q nor pose", S + "goal: {qdd: [0, 0, 0, 0, 0]}\n", "goal", "exactly one of q or pose"},
      {"goal with both q and pose", S + "goal: {q: [1, 0.8, 1.1, 1.2, 1.1], pose: [0, 0, 0.5, 0]}\n", "goal",
       "exactly one of q or pose, not both"},
      {"via with no kind", M + "via_points: [{time: 1}]\n", "via_points[0]", "exactly one of position, pose or q"},
      {"via with two kinds", M + "via_points: [{position: [0, 0, 0.5], q: [0, 0, 1, 1, 1]}]\n", "via_points[0]",
       "not several"},
      // wrong types
      {"string for number", M + "N: fifty\n", "N", "expected a number, got 'fifty'"},
      {"string in a vector", "start: {q: [0, 0, a, 0.8, 1.4]}\n" + G, "start.q[2]", "expected a number, got 'a'"},
      {"scalar for list", "start: {q: 1.3}\n" + G, "start.q", "expected a list of 5 numbers"},
      {"map for list", "start: {q: {a: 1}}\n" + G, "start.q", "expected a list of 5 numbers"},
      {"list of 4 for a 5-vector", S + "goal: {q: [1, 0.8, 1.1, 1.2]}\n", "goal.q", "expected 5 numbers"},
      {"list of 6 for a 5-vector", "start: {q: [0, 0, 1.3, 0.8, 1.4, 0], qd: [0, 0, 0, 0, 0]}\n" + G, "start.q",
       "got 6"},
      {"list of 3 for a pose", S + "goal: {pose: [0.5, 0, 0.5]}\n", "goal.pose", "expected 4 numbers [x, y, z, phi]"},
      {"list of 4 for a position", M + "via_points: [{position: [0.5, 0, 0.5, 0]}]\n", "via_points[0].position",
       "expected 3 numbers [x, y, z]"},
      {"list of 2 for a base", "start: {q: [0, 0, 1.3, 0.8, 1.4], base: [0, 0]}\n" + G, "start.base",
       "expected 3 numbers [xm, ym, phim]"},
      {"list for a scalar weight", M + "weights: {w_t: [1, 2]}\n", "weights.w_t", "expected a number"},
      {"list of 3 for U", M + "weights: {U: [1, 2, 3]}\n", "weights.U", "expected 5 numbers"},
      {"map for Q", M + "weights: {Q: {a: 1}}\n", "weights.Q", "expected a number or a list of 5"},
      {"start not a map", "start: [0, 0, 1.3, 0.8, 1.4]\n" + G, "start", "expected a mapping"},
      {"goal not a map", S + "goal: 3\n", "goal", "expected a mapping"},
      {"via_points not a list", M + "via_points: {position: [0, 0, 0.5]}\n", "via_points", "expected a list"},
      {"via not a map", M + "via_points: [[0, 0, 0.5]]\n", "via_points[0]", "expected a mapping"},
      {"weights not a map", M + "weights: 1\n", "weights", "expected a mapping"},
      {"name not a string", M + "name: [a, b]\n", "name", "expected a string"},
      {"robot not a string", M + "robot: {file: x}\n", "robot", "expected a string"},
      {"name with a carriage return", M + "name: \"case 1\\r\"\n", "name",
       "expected printable UTF-8 text: control character 0xD at byte 7"},
      {"name of invalid UTF-8", M + "name: ab\xFF\n", "name", "invalid UTF-8 at byte 3"},
      {"robot path with a newline", M + "robot: \"robot\\n.yaml\"\n", "robot", "control character 0xA at byte 6"},
      {"empty robot", M + "robot: ''\n", "robot", "empty string"},
      {"verbose not a bool", M + "solver: {verbose: maybe}\n", "solver.verbose", "expected true or false"},
      {"null integer", M + "N:\n", "N", "expected an integer"},
      {"null number", M + "weights: {w_t: }\n", "weights.w_t", "expected a number"},
      {"null list", "start: {q: }\n" + G, "start.q", "expected a list of 5 numbers"},
      {"max_iterations not an integer", M + "solver: {max_iterations: 10.5}\n", "solver.max_iterations",
       "expected an integer"},
      {"knot not an integer", M + "via_points: [{position: [0, 0, 0.5], knot: 2.5}]\n", "via_points[0].knot",
       "expected an integer"},
      // N
      {"N = 1", M + "N: 1\n", "N", "must be at least 2"},
      {"N = 0", M + "N: 0\n", "N", "must be at least 2"},
      {"N negative", M + "N: -4\n", "N", "must be at least 2"},
      {"N = 2.5", M + "N: 2.5\n", "N", "expected an integer, got '2.5'"},
      {"N = 1e9", M + "N: 1e9\n", "N", "must be at most 2000"},
      {"N = 2001", M + "N: 2001\n", "N", "must be at most 2000"},
      // weights
      {"negative scalar U", M + "weights: {U: -1}\n", "weights.U", "weight must be >= 0"},
      {"negative U entry", M + "weights: {U: [1, 1, -0.5, 1, 1]}\n", "weights.U[2]", "weight must be >= 0"},
      {"negative w_t", M + "weights: {w_t: -0.1}\n", "weights.w_t", "weight must be >= 0"},
      {"negative Q", M + "weights: {Q: [0, 0, 0, 0, -1]}\n", "weights.Q[4]", "weight must be >= 0"},
      {"negative delta", M + "weights: {delta: -2}\n", "weights.delta", "weight must be >= 0"},
      {"all-zero weights", M + "weights: {U: 0, w_t: 0}\n", "weights", "the cost is identically zero"},
      {"all-zero weights, all given", M + "weights: {U: [0, 0, 0, 0, 0], w_t: 0, Q: 0, delta: 0}\n", "weights",
       "the cost is identically zero"},
      // limit overrides
      {"inverted q override", M + "limits: {q_min: [0, 0, 1.0, 1, 1], q_max: [1, 1, 0.9, 2, 2]}\n", "limits.q_min[2]",
       "inverted limits"},
      {"inverted tau override", M + "limits: {tau_min: [0, 0, 0, 0, 1], tau_max: [1, 1, 1, 1, 0.5]}\n",
       "limits.tau_min[4]", "inverted limits"},
      {"h_min > h_max", M + "limits: {h_min: 0.3, h_max: 0.2}\n", "limits.h_min", "inverted limits"},
      {"zero qd_max", M + "limits: {qd_max: [1, 0, 1, 1, 1]}\n", "limits.qd_max[1]", "must be positive"},
      {"negative qdd_max", M + "limits: {qdd_max: [1, 1, 1, -1, 1]}\n", "limits.qdd_max[3]", "must be positive"},
      {"zero qddd_max", M + "limits: {qddd_max: [0, 1, 1, 1, 1]}\n", "limits.qddd_max[0]", "must be positive"},
      {"zero h_min", M + "limits: {h_min: 0}\n", "limits.h_min", "must be positive"},
      {"negative h_max", M + "limits: {h_max: -0.1}\n", "limits.h_max", "must be positive"},
      {"limits list of 4", M + "limits: {tau_max: [1, 1, 1, 1]}\n", "limits.tau_max", "expected 5 numbers"},
      // solver and discretisation
      {"unknown solver", M + "solver: {name: cplex}\n", "solver.name", "unknown solver 'cplex'"},
      {"unknown solver lists the names", M + "solver: {name: IPOPT}\n", "solver.name", "nlopt-slsqp"},
      {"zero tolerance", M + "solver: {tolerance: 0}\n", "solver.tolerance", "must be positive"},
      {"negative tolerance", M + "solver: {tolerance: -1e-6}\n", "solver.tolerance", "must be positive"},
      {"zero time_limit", M + "solver: {time_limit: 0}\n", "solver.time_limit", "must be positive"},
      {"zero max_iterations", M + "solver: {max_iterations: 0}\n", "solver.max_iterations", "must be at least 1"},
      {"negative dense_refinements", M + "solver: {dense_refinements: -1}\n", "solver.dense_refinements", "-1"},
      {"dense_refinements not an integer", M + "solver: {dense_refinements: 2.5}\n", "solver.dense_refinements",
       "expected an integer"},
      {"dense_refinements not a number", M + "solver: {dense_refinements: many}\n", "solver.dense_refinements", ""},
      {"unknown discretisation", M + "discretisation: runge_kutta\n", "discretisation",
       "expected 'piecewise_linear', 'piecewise_constant' or 'adams_bashforth', got 'runge_kutta'"},
      {"discretisation not a string", M + "discretisation: [a]\n", "discretisation", "expected a string"},
      // via-points and the floor
      {"via time zero", M + "via_points: [{position: [0, 0, 0.5], time: 0}]\n", "via_points[0].time",
       "must be positive"},
      {"via time negative", M + "via_points: [{position: [0, 0, 0.5]}, {q: [0, 0, 1, 1, 1], time: -1}]\n",
       "via_points[1].time", "must be positive"},
      {"via knot zero", M + "via_points: [{position: [0, 0, 0.5], knot: 0}]\n", "via_points[0].knot",
       "must be at least 1"},
      {"negative manipulability_min", M + "manipulability_min: -0.1\n", "manipulability_min", "must be >= 0"},
      // the file itself
      {"empty file", "", "", "empty task file"},
      {"comments only", "# nothing here\n", "", "empty task file"},
      {"a list, not a mapping", "- 1\n- 2\n", "", "expected a mapping of keys"},
      {"a scalar, not a mapping", "42\n", "", "expected a mapping of keys"},
      {"malformed YAML (unclosed list)", "start: {q: [0, 0, 1.3\n", "", "malformed YAML"},
      {"malformed YAML (bad indentation)", "start:\n  q: [0, 0, 1.3, 0.8, 1.4]\n    qd: 1\n", "", "malformed YAML"},
  };
  // .nan and .inf in each numeric family.
  const std::pair<std::string, std::string> families[] = {
      {"start.q[2]", "start: {q: [0, 0, @, 0.8, 1.4]}\n" + G},
      {"start.qd[0]", "start: {q: [0, 0, 1.3, 0.8, 1.4], qd: [@, 0, 0, 0, 0]}\n" + G},
      {"start.qdd[4]", "start: {q: [0, 0, 1.3, 0.8, 1.4], qdd: [0, 0, 0, 0, @]}\n" + G},
      {"start.base[2]", "start: {q: [0, 0, 1.3, 0.8, 1.4], base: [0, 0, @]}\n" + G},
      {"goal.q[1]", S + "goal: {q: [1, @, 1.1, 1.2, 1.1]}\n"},
      {"goal.pose[3]", S + "goal: {pose: [0.5, 0, 0.5, @]}\n"},
      {"goal.qdd[0]", S + "goal: {q: [1, 0.8, 1.1, 1.2, 1.1], qdd: [@, 0, 0, 0, 0]}\n"},
      {"via_points[0].position[1]", M + "via_points: [{position: [0, @, 0.5]}]\n"},
      {"via_points[0].pose[0]", M + "via_points: [{pose: [@, 0, 0.5, 0]}]\n"},
      {"via_points[0].q[3]", M + "via_points: [{q: [0, 0, 1, @, 1]}]\n"},
      {"via_points[0].time", M + "via_points: [{position: [0, 0, 0.5], time: @}]\n"},
      {"via_points[0].knot", M + "via_points: [{position: [0, 0, 0.5], knot: @}]\n"},
      {"weights.U", M + "weights: {U: @}\n"},
      {"weights.U[1]", M + "weights: {U: [1, @, 1, 1, 1]}\n"},
      {"weights.w_t", M + "weights: {w_t: @}\n"},
      {"weights.Q", M + "weights: {Q: @}\n"},
      {"weights.delta", M + "weights: {delta: @}\n"},
      {"N", M + "N: @\n"},
      {"limits.q_min[0]", M + "limits: {q_min: [@, 0, 0, 0, 0]}\n"},
      {"limits.tau_max[2]", M + "limits: {tau_max: [1, 1, @, 1, 1]}\n"},
      {"limits.qddd_max[4]", M + "limits: {qddd_max: [1, 1, 1, 1, @]}\n"},
      {"limits.h_min", M + "limits: {h_min: @}\n"},
      {"limits.h_max", M + "limits: {h_max: @}\n"},
      {"manipulability_min", M + "manipulability_min: @\n"},
      {"solver.tolerance", M + "solver: {tolerance: @}\n"},
      {"solver.max_iterations", M + "solver: {max_iterations: @}\n"},
      {"solver.time_limit", M + "solver: {time_limit: @}\n"},
  };
  for (const auto& [key, text] : families)
    for (const char* bad : {".nan", ".inf", "-.inf", ".NaN"}) {
      std::string t = text;
      t.replace(t.find('@'), 1, bad);
      v.push_back({nullptr, t, key, std::string("value must be finite, got '") + bad + "'"});
    }
  return v;
}

// Unique test names: the index and the description (or the key and value), alphanumerics only.
std::string case_name(const ::testing::TestParamInfo<Bad>& info) {
  const Bad& b = info.param;
  const std::string text =
      b.what ? std::string(b.what) : "non finite " + b.key + " " + b.reason.substr(b.reason.find('\'') + 1);
  std::string name = std::to_string(info.index) + "_";
  bool gap = false;
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      if (gap && name.back() != '_') name += '_';
      name += c;
      gap = false;
    } else {
      gap = true;
    }
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Table, task_malformed, ::testing::ValuesIn(malformed_cases()), case_name);

// ---- the thesis cases ------------------------------------------------------------------------

TEST(task_thesis_cases, StartGoalAndWeights) {
  for (ThesisCase c : {ThesisCase::min_time, ThesisCase::min_energy, ThesisCase::time_energy}) {
    const Task t = mpm::planning::thesis_case(c, 37);
    SCOPED_TRACE(t.name);
    EXPECT_EQ(t.N, 37);
    EXPECT_EQ(t.start_q, thesis_start());
    EXPECT_EQ(t.start_qd, Vector5::Zero());
    EXPECT_EQ(t.start_base.x, 0);
    EXPECT_EQ(t.start_base.y, 0);
    EXPECT_EQ(t.start_base.phi, 0);
    EXPECT_EQ(t.goal.kind, Goal::Kind::joints);
    EXPECT_EQ(t.goal.q, thesis_goal());
    EXPECT_EQ(t.goal.qdd, Vector5::Zero());
    EXPECT_TRUE(t.via_points.empty());
    EXPECT_TRUE(t.robot.empty());
    EXPECT_EQ(t.weights.Q, Vector5::Zero());
    EXPECT_EQ(t.weights.delta, 0);
    EXPECT_FALSE(t.name.empty());
    // The embedded robot accepts every case.
    EXPECT_NO_THROW(mpm::planning::validate_task(mpm::default_model(), t));
  }
  const Task t1 = mpm::planning::thesis_case(ThesisCase::min_time);
  EXPECT_EQ(t1.N, 50);
  EXPECT_EQ(t1.weights.U, Vector5::Zero());
  EXPECT_EQ(t1.weights.w_t, 1);
  const Task t2 = mpm::planning::thesis_case(ThesisCase::min_energy);
  EXPECT_EQ(t2.weights.U, Vector5::Ones());
  EXPECT_EQ(t2.weights.w_t, 0);
  // Case 3: w_t = 1/T*, U = I/E*, both positive, U isotropic; a plausible T* (the cycloidal
  // minimum-time profile of the thesis takes about a second) and E* (positive and finite).
  const Task t3 = mpm::planning::thesis_case(ThesisCase::time_energy);
  EXPECT_GT(t3.weights.w_t, 0);
  EXPECT_GT(t3.weights.U[0], 0);
  EXPECT_EQ(t3.weights.U, Vector5::Constant(t3.weights.U[0]));
  const double T_star = 1 / t3.weights.w_t;
  EXPECT_GT(T_star, 0.1);
  EXPECT_LT(T_star, 50 * mpm::default_model().limits.h_max);
  EXPECT_TRUE(std::isfinite(1 / t3.weights.U[0]));
  // thesis_task keeps the given weights.
  mpm::planning::Weights w;
  w.U << 1, 2, 3, 4, 5;
  w.w_t = 7;
  const Task tt = mpm::planning::thesis_task(w, 12);
  EXPECT_EQ(tt.weights.U, w.U);
  EXPECT_EQ(tt.weights.w_t, 7);
  EXPECT_EQ(tt.N, 12);
  EXPECT_EQ(tt.goal.q, thesis_goal());
}

TEST(task_discretisation, NamesRoundTrip) {
  using mpm::planning::Discretisation;
  EXPECT_STREQ(mpm::planning::to_string(Discretisation::piecewise_linear), "piecewise_linear");
  EXPECT_STREQ(mpm::planning::to_string(Discretisation::piecewise_constant), "piecewise_constant");
  EXPECT_STREQ(mpm::planning::to_string(Discretisation::adams_bashforth), "adams_bashforth");
  for (Discretisation d :
       {Discretisation::piecewise_linear, Discretisation::piecewise_constant, Discretisation::adams_bashforth})
    EXPECT_EQ(mpm::planning::discretisation_from_string(mpm::planning::to_string(d)), d);
  EXPECT_FALSE(mpm::planning::discretisation_from_string("Piecewise_Linear"));
  EXPECT_FALSE(mpm::planning::discretisation_from_string(""));
}

TEST(task_limit_overrides, OnlyTheGivenLimitsChange) {
  const mpm::Model& m = mpm::default_model();
  Task t = mpm::planning::thesis_case(ThesisCase::time_energy);
  const mpm::Model same = mpm::planning::apply_limit_overrides(m, t);
  EXPECT_EQ(same.limits.q_min, m.limits.q_min);
  EXPECT_EQ(same.limits.tau_max, m.limits.tau_max);
  EXPECT_EQ(same.limits.h_max, m.limits.h_max);
  t.limits.tau_max = Vector5::Constant(0.75);
  t.limits.h_min = 0.01;
  const mpm::Model o = mpm::planning::apply_limit_overrides(m, t);
  EXPECT_EQ(o.limits.tau_max, Vector5::Constant(0.75));
  EXPECT_EQ(o.limits.h_min, 0.01);
  EXPECT_EQ(o.limits.tau_min, m.limits.tau_min);
  EXPECT_EQ(o.limits.q_min, m.limits.q_min);
  EXPECT_EQ(o.limits.q_max, m.limits.q_max);
  EXPECT_EQ(o.limits.qd_max, m.limits.qd_max);
  EXPECT_EQ(o.limits.qdd_max, m.limits.qdd_max);
  EXPECT_EQ(o.limits.qddd_max, m.limits.qddd_max);
  EXPECT_EQ(o.limits.h_max, m.limits.h_max);
  EXPECT_EQ(o.geometry.a, m.geometry.a);
  EXPECT_EQ(o.inertia.m_c, m.inertia.m_c);
  // Idempotent: applying twice is applying once.
  const mpm::Model twice = mpm::planning::apply_limit_overrides(o, t);
  EXPECT_EQ(twice.limits.tau_max, o.limits.tau_max);
  EXPECT_EQ(twice.limits.h_min, o.limits.h_min);
}

// ---- semantic checks (validate_task) ---------------------------------------------------------

Task base_task() { return mpm::planning::thesis_case(ThesisCase::time_energy); }

void expect_invalid(const Task& t, const std::string& key, const std::string& reason,
                    const mpm::Model& m = mpm::default_model()) {
  const std::string msg = validate_error(t, m);
  EXPECT_EQ(msg.rfind(key, 0), 0u) << "message: " << msg << "\nexpected key: " << key;
  EXPECT_NE(msg.find(reason), std::string::npos) << "message: " << msg << "\nexpected reason: " << reason;
}

TEST(task_validate, StartOutsideTheJointLimits) {
  Task t = base_task();
  t.start_q[3] = 1.7;  // th2 > 1.65
  expect_invalid(t, "start.q th2", "outside the joint limits");
  t = base_task();
  t.start_q[0] = -10.5;  // thL < -10
  expect_invalid(t, "start.q thL", "outside the joint limits");
  // Within the limits after an override that widens them.
  t.limits.q_min = (Vector5() << -11, -10, 0.65, 0.65, 0.65).finished();
  EXPECT_NO_THROW(mpm::planning::validate_task(mpm::default_model(), t));
  // Outside after an override that narrows them.
  t = base_task();
  t.limits.q_max = (Vector5() << 10, 10, 1.2, 1.65, 1.65).finished();
  expect_invalid(t, "start.q th1", "outside the joint limits");
}

TEST(task_validate, StartDeltaThatDoesNotAssemble) {
  // th1 = th3 at the bottom of their range, th2 at the top: the three sphere centres form a
  // flat triangle whose circumradius exceeds the upper-link length a, so the spheres have no
  // common point (the independent geometry of test_util.hpp), yet every angle is in the limits.
  const mpm::Model& m = mpm::default_model();
  Task t = base_task();
  t.start_q << 0, 0, 0.65, 1.65, 0.65;
  ASSERT_GT(mpm_test::Geo(m).circumradius(t.start_q.tail<3>()), m.geometry.a);
  expect_invalid(t, "start.q", "does not assemble");
  t = base_task();
  t.goal.q << 0, 0, 0.65, 1.65, 0.65;
  expect_invalid(t, "goal.q", "does not assemble");
  t = base_task();
  ViaPoint v;
  v.kind = ViaPoint::Kind::joints;
  v.q << 0, 0, 0.65, 1.65, 0.65;
  t.via_points = {v};
  expect_invalid(t, "via_points[0].q", "does not assemble");
}

TEST(task_validate, RatesAtStartAndGoal) {
  Task t = base_task();
  t.start_qd[2] = 2.5;  // qd_max = 2
  expect_invalid(t, "start.qd th1", "exceeds qd_max");
  t.start_qd[2] = -2.5;
  expect_invalid(t, "start.qd th1", "exceeds qd_max");
  t.start_qd[2] = 1.9;
  EXPECT_NO_THROW(mpm::planning::validate_task(mpm::default_model(), t));
  t.start_qd[1] = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(t, "start.qd[1]", "finite");
  t = base_task();
  t.start_qdd[4] = 6;  // qdd_max = 5
  expect_invalid(t, "start.qdd th3", "exceeds qdd_max");
  t = base_task();
  t.goal.qdd[0] = -5.5;
  expect_invalid(t, "goal.qdd thL", "exceeds qdd_max");
  // An override raises the bound.
  t.limits.qdd_max = Vector5::Constant(6);
  EXPECT_NO_THROW(mpm::planning::validate_task(mpm::default_model(), t));
  t = base_task();
  t.start_base.phi = std::numeric_limits<double>::infinity();
  expect_invalid(t, "start.base", "finite");
}

TEST(task_validate, GoalJointsOutsideTheLimits) {
  Task t = base_task();
  t.goal.q[4] = 0.6;
  expect_invalid(t, "goal.q th3", "outside the joint limits");
}

TEST(task_validate, ReachabilityOfPoseGoals) {
  const mpm::Model& m = mpm::default_model();
  Task t = base_task();
  t.goal.kind = Goal::Kind::pose;
  // A height the Delta reaches (that of a configuration inside the limits): reachable from any
  // x, y and heading, because the base moves and turns freely.
  const mpm::DeltaFkResult fk = mpm::delta_fk(m, mpm::Vector3(1.2, 1.0, 1.3));
  ASSERT_TRUE(fk.ok);
  const double z = m.geometry.h + fk.platform.z();
  for (const mpm::Vector4& pose : {mpm::Vector4(5, -3, z, 1), mpm::Vector4(-40, 25, z, -3), mpm::Vector4(0, 0, z, 0)}) {
    t.goal.pose = pose;
    EXPECT_NO_THROW(mpm::planning::validate_task(m, t)) << pose.transpose();
  }
  // Far too high, and below the floor.
  t.goal.pose << 0.5, 0, 2.0, 0;
  expect_invalid(t, "goal.pose", "unreachable: no platform position at height z = 2");
  t.goal.pose << 0.5, 0, 0.1, 0;
  expect_invalid(t, "goal.pose", "unreachable");
  // Not finite.
  t.goal.pose << 0.5, std::numeric_limits<double>::quiet_NaN(), 0.5, 0;
  expect_invalid(t, "goal.pose", "finite");
}

TEST(task_validate, ReachabilityAgreesWithABruteForceScanNearTheTop) {
  // The highest platform position within the limits: every lower link raised to q_max (the
  // brute-force scan confirms that nothing is reachable 2 mm higher).
  const mpm::Model& m = mpm::default_model();
  const mpm::DeltaFkResult top = mpm::delta_fk(m, m.limits.q_max.tail<3>());
  ASSERT_TRUE(top.ok);
  const double z_top = top.platform.z();
  ASSERT_FALSE(height_reachable_brute(m, z_top + 2e-3));
  ASSERT_TRUE(height_reachable_brute(m, z_top - 1e-3));
  Task t = base_task();
  t.goal.kind = Goal::Kind::pose;
  t.goal.pose << 1, 1, m.geometry.h + z_top - 1e-3, 0.5;
  EXPECT_NO_THROW(mpm::planning::validate_task(m, t));
  t.goal.pose << 1, 1, m.geometry.h + z_top + 2e-3, 0.5;
  expect_invalid(t, "goal.pose", "unreachable");
  // The same for a position via-point.
  t = base_task();
  ViaPoint v;
  v.kind = ViaPoint::Kind::position;
  v.pose << 0.3, 0.2, m.geometry.h + z_top + 2e-3, 0;
  t.via_points = {v};
  expect_invalid(t, "via_points[0].position", "unreachable");
  t.via_points[0].pose.z() = m.geometry.h + z_top - 1e-3;
  EXPECT_NO_THROW(mpm::planning::validate_task(m, t));
}

TEST(task_validate, ReachabilityNearTheBottomOfTheWorkspace) {
  // The bottom of the workspace borders a parallel singularity, where the slices at one height
  // are thin. The lowest height at which the brute-force scan finds a point (bisection to
  // 0.05 mm between a height it reaches and one it does not), then 0.5 mm above it: reachable.
  const mpm::Model& m = mpm::default_model();
  double lo = 0.0, hi = 0.2;
  ASSERT_FALSE(height_reachable_brute(m, lo));
  ASSERT_TRUE(height_reachable_brute(m, hi));
  while (hi - lo > 5e-5) {
    const double mid = 0.5 * (lo + hi);
    (height_reachable_brute(m, mid) ? hi : lo) = mid;
  }
  RecordProperty("lowest_brute_force_height", mpm_test::sci(hi, 6));
  Task t = base_task();
  t.goal.kind = Goal::Kind::pose;
  t.goal.pose << -1, 2, m.geometry.h + hi + 5e-4, -0.4;
  EXPECT_NO_THROW(mpm::planning::validate_task(m, t)) << "z_p = " << hi + 5e-4;
  t.goal.pose.z() = m.geometry.h + hi - 2e-3;
  expect_invalid(t, "goal.pose", "unreachable");
}

TEST(task_validate, ReachabilityAgreesWithABruteForceScanOverHeights) {
  // Sweep heights across (and beyond) the workspace; where the brute-force scan on its 1 mm grid
  // finds a point, validate_task must accept. Where the scan finds none, validate_task may still
  // find a thin slice the grid misses, but not 1 cm beyond the scanned range.
  const mpm::Model& m = mpm::default_model();
  Task t = base_task();
  t.goal.kind = Goal::Kind::pose;
  double lo = 1, hi = -1;
  for (double z_p = 0.0; z_p <= 0.5; z_p += 0.02) {
    const bool brute = height_reachable_brute(m, z_p);
    if (brute) lo = std::min(lo, z_p), hi = std::max(hi, z_p);
    t.goal.pose << 0.2, -0.1, m.geometry.h + z_p, 0.3;
    bool ok = true;
    try {
      mpm::planning::validate_task(m, t);
    } catch (const InputError&) {
      ok = false;
    }
    if (brute) {
      EXPECT_TRUE(ok) << "z_p = " << z_p;
    }
  }
  ASSERT_LT(lo, hi);
  for (double z_p : {lo - 0.03, hi + 0.03}) {
    t.goal.pose << 0.2, -0.1, m.geometry.h + z_p, 0.3;
    expect_invalid(t, "goal.pose", "unreachable");
  }
}

TEST(task_validate, ViaPoints) {
  const mpm::Model& m = mpm::default_model();
  Task t = base_task();
  ViaPoint v;
  v.kind = ViaPoint::Kind::joints;
  v.q << 0.5, 0.4, 1.2, 1.0, 1.25;
  t.via_points = {v};
  EXPECT_NO_THROW(mpm::planning::validate_task(m, t));
  t.via_points[0].q[2] = 1.8;
  expect_invalid(t, "via_points[0].q th1", "outside the joint limits");
  // Knot in 1..N-1.
  t.via_points[0].q[2] = 1.2;
  for (int k : {1, 25, 49}) {
    t.via_points[0].knot = k;
    EXPECT_NO_THROW(mpm::planning::validate_task(m, t)) << k;
  }
  for (int k : {0, 50, 51, -2}) {
    t.via_points[0].knot = k;
    expect_invalid(t, "via_points[0].knot", "1..49");
  }
  t.N = 10;
  t.via_points[0].knot = 10;
  expect_invalid(t, "via_points[0].knot", "1..9");
  // Via-points in order: knots and times increase.
  t = base_task();
  ViaPoint a, b;
  a.kind = b.kind = ViaPoint::Kind::position;
  a.pose << 0, 0, 0.5, 0;
  b.pose << 0.1, 0, 0.5, 0;
  a.knot = 30;
  b.knot = 20;
  t.via_points = {a, b};
  expect_invalid(t, "via_points[1].knot", "in order");
  a.knot = b.knot = -1;
  a.time = 0.8;
  b.time = 0.5;
  t.via_points = {a, b};
  expect_invalid(t, "via_points[1].time", "in order");
  // A time the knots cannot reach: beyond (N-1) h_max, or below knot * h_min.
  b.time = 0.9;
  t.via_points = {a, b};
  EXPECT_NO_THROW(mpm::planning::validate_task(m, t));
  t.via_points[1].time = 49 * m.limits.h_max + 0.1;
  expect_invalid(t, "via_points[1].time", "cannot be reached");
  t.via_points = {a};
  t.via_points[0].knot = 10;
  t.via_points[0].time = 5e-3;  // < 10 * h_min
  expect_invalid(t, "via_points[0].time", "cannot be reached");
  t.via_points[0].time = -1;
  expect_invalid(t, "via_points[0].time", "must be positive");
  // Pose via-point unreachable.
  ViaPoint p;
  p.kind = ViaPoint::Kind::pose;
  p.pose << 0, 0, 3, 0;
  t.via_points = {p};
  expect_invalid(t, "via_points[0].pose", "unreachable");
}

TEST(task_validate, NWeightsAndOptions) {
  Task t = base_task();
  t.N = 1;
  expect_invalid(t, "N", "at least 2");
  t = base_task();
  t.weights.U.setZero();
  t.weights.w_t = 0;
  expect_invalid(t, "weights", "the cost is identically zero");
  t.weights.Q[3] = 1e-3;  // one term on is enough
  EXPECT_NO_THROW(mpm::planning::validate_task(mpm::default_model(), t));
  t = base_task();
  t.weights.w_t = -1;
  expect_invalid(t, "weights.w_t", ">= 0");
  t = base_task();
  t.weights.U[2] = std::numeric_limits<double>::infinity();
  expect_invalid(t, "weights.U[2]", "finite");
  t = base_task();
  t.weights.delta = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(t, "weights.delta", "finite");
  t = base_task();
  t.solver.solver = "gurobi";
  expect_invalid(t, "solver.name", "unknown solver");
  t = base_task();
  t.solver.tolerance = 0;
  expect_invalid(t, "solver.tolerance", "positive");
  t = base_task();
  t.solver.max_iterations = 0;
  expect_invalid(t, "solver.max_iterations", "at least 1");
  t = base_task();
  t.solver.time_limit = -1;
  expect_invalid(t, "solver.time_limit", "positive");
  t = base_task();
  t.solver.dense_refinements = -1;
  expect_invalid(t, "solver.dense_refinements", "[0, 100]");
  t = base_task();
  t.manipulability_min = -1;
  expect_invalid(t, "manipulability_min", ">= 0");
}

TEST(task_validate, ManipulabilityFloorAtStartAndGoal) {
  const mpm::Model& m = mpm::default_model();
  mpm::Data data(m);
  Task t = base_task();
  ASSERT_EQ(mpm::kinematic_analysis(m, data, t.start_base, t.start_q), mpm::FkFailure::none);
  const double w_start = data.manipulability;
  ASSERT_EQ(mpm::kinematic_analysis(m, data, t.start_base, t.goal.q), mpm::FkFailure::none);
  const double w_goal = data.manipulability;
  t.manipulability_min = 0.5 * std::min(w_start, w_goal);
  EXPECT_NO_THROW(mpm::planning::validate_task(m, t));
  t.manipulability_min = 2 * std::max(w_start, w_goal);
  expect_invalid(t, "manipulability_min", "below the floor");
}

TEST(task_validate, LimitsAfterTheOverrides) {
  Task t = base_task();
  t.limits.h_min = 0.3;  // the robot's h_max is 0.25
  expect_invalid(t, "limits.h_min", "h_min 0.3 must be <= h_max 0.25");
  t.limits.h_max = 0.4;
  EXPECT_NO_THROW(mpm::planning::validate_task(mpm::default_model(), t));
  t = base_task();
  t.limits.q_min = (Vector5() << -10, -10, 0.65, 1.7, 0.65).finished();  // above th2's q_max 1.65
  expect_invalid(t, "limits.q_min[3]", "inverted limits");
  t = base_task();
  t.limits.tau_max = (Vector5() << 1, 1, 3, 3, -3.5).finished();  // below tau_min -3
  expect_invalid(t, "limits.tau_min[4]", "inverted limits");
  t = base_task();
  t.limits.qd_max = (Vector5() << 2, 2, 0, 2, 2).finished();
  expect_invalid(t, "limits.qd_max[2]", "positive");
  // The result does not depend on whether the model has the overrides already.
  t = base_task();
  t.limits.h_min = 0.3;
  const mpm::Model overridden = mpm::planning::apply_limit_overrides(mpm::default_model(), t);
  expect_invalid(t, "limits.h_min", "h_min 0.3 must be <= h_max 0.25", overridden);
}

// One rule for a robot's limits and a task's (mpm::limits_problem): the same limits get the same
// verdict, with the same key, whether they come from a robot or from a task's overrides.
TEST(task_validate, LimitsFollowTheRobotFilesRule) {
  struct Case {
    const char* what;
    void (*edit)(mpm::Limits&);
  };
  const Case cases[] = {
      {"equal q bounds", [](mpm::Limits& L) { L.q_min[2] = L.q_max[2]; }},
      {"equal tau bounds", [](mpm::Limits& L) { L.tau_max[1] = L.tau_min[1]; }},
      {"h_max below h_min", [](mpm::Limits& L) { L.h_max = L.h_min / 2; }},
      {"equal periods", [](mpm::Limits& L) { L.h_max = L.h_min; }},
      {"zero jerk bound", [](mpm::Limits& L) { L.qddd_max[0] = 0; }},
      {"a NaN torque bound", [](mpm::Limits& L) { L.tau_max[3] = std::nan(""); }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    mpm::Model robot = mpm::default_model();
    c.edit(robot.limits);
    std::string robot_key;
    try {
      mpm::validate_model(robot, "robot.yaml");
    } catch (const mpm::InputError& e) {
      robot_key = e.input();
      const std::string prefix = "robot.yaml: ";
      if (robot_key.rfind(prefix, 0) == 0) robot_key = robot_key.substr(prefix.size());
    }
    Task t = base_task();
    t.limits.q_min = robot.limits.q_min;
    t.limits.q_max = robot.limits.q_max;
    t.limits.qddd_max = robot.limits.qddd_max;
    t.limits.tau_min = robot.limits.tau_min;
    t.limits.tau_max = robot.limits.tau_max;
    t.limits.h_min = robot.limits.h_min;
    t.limits.h_max = robot.limits.h_max;
    std::string task_key;
    try {
      mpm::planning::validate_task(mpm::default_model(), t);
    } catch (const mpm::InputError& e) {
      task_key = e.input();
    }
    EXPECT_EQ(robot_key, task_key);
    EXPECT_EQ(robot_key.empty(), std::string(c.what) == "equal periods");
  }
}

TEST(task_validate, LoadedFileThroughValidation) {
  // The loader accepts these (their checks need the robot); validate_task rejects them.
  const std::pair<std::string, std::pair<std::string, std::string>> cases[] = {
      {"start: {q: [0, 0, 1.3, 2.0, 1.4]}\n" + kGoal, {"start.q th2", "outside the joint limits"}},
      {"start: {q: [0, 0, 1.3, 0.8, 1.4], qd: [0, 0, 0, 0, 3]}\n" + kGoal, {"start.qd th3", "qd_max"}},
      {kStart + "goal: {pose: [1, 2, 5, 0]}\n", {"goal.pose", "unreachable"}},
      {kMinimal + "via_points: [{position: [0, 0, 0.5], knot: 50}]\n", {"via_points[0].knot", "1..49"}},
      {kMinimal + "limits: {h_min: 0.5}\n", {"limits.h_min", "inverted limits"}},
  };
  for (const auto& [text, expect] : cases) {
    SCOPED_TRACE(text);
    const Task t = parse(text);
    expect_invalid(t, expect.first, expect.second);
  }
}

}  // namespace
