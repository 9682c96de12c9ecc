// The 3D viewer (`mpm view`, src/io/viewer.cpp): the drawn points against the kinematic
// definitions, the limit marks against the limits, the page's inlined data, the CLI's errors.
// The page itself is tested in headless Chromium by tests/viewer/check_viewer_page.py.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "cli_runner.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/io/viewer.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/planning/task.hpp"

namespace {

using namespace mpm_test;
using mpm::Vector3;
using mpm::Vector5;

const mpm::Model& model() { return mpm::default_model(); }

// Random joint vectors inside the limits at which the Delta assembles.
std::vector<std::pair<mpm::BasePose, Vector5>> random_configurations(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const mpm::Limits& L = model().limits;
  std::vector<std::pair<mpm::BasePose, Vector5>> out;
  while (static_cast<int>(out.size()) < n) {
    Vector5 q;
    for (int j = 0; j < 5; ++j) q[j] = L.q_min[j] + u(rng) * (L.q_max[j] - L.q_min[j]);
    if (!mpm::delta_fk(model(), q.tail<3>()).ok) continue;
    out.push_back({{4 * u(rng) - 2, 4 * u(rng) - 2, 6.4 * u(rng) - 3.2}, q});
  }
  return out;
}

TEST(RobotPoints, SatisfyTheLinkLengthsAndTheWorldPose) {
  const mpm::Geometry& g = model().geometry;
  const double hw = 0.03;
  mpm::Data data(model());
  for (const auto& [base, q] : random_configurations(50)) {
    mpm::RobotPoints p;
    ASSERT_EQ(mpm::robot_points(model(), base, q, hw, p), mpm::FkFailure::none);
    ASSERT_EQ(mpm::forward_kinematics(model(), data, base, q), mpm::FkFailure::none);
    EXPECT_LT((p.platform - data.pose.head<3>()).norm(), 1e-14);
    const Vector3 x_m(std::cos(base.phi), std::sin(base.phi), 0), y_m(-std::sin(base.phi), std::cos(base.phi), 0);
    // Wheels on the axle through M at height r, the left one at +d/2 along Y_M.
    EXPECT_LT((p.axle_centre - Vector3(base.x, base.y, g.r)).norm(), 1e-14);
    EXPECT_NEAR((p.wheel_left - p.axle_centre).dot(y_m), g.d / 2, 1e-14);
    EXPECT_NEAR((p.wheel_right - p.axle_centre).dot(y_m), -g.d / 2, 1e-14);
    EXPECT_NEAR((p.wheel_left - p.wheel_right).norm(), g.d, 1e-14);
    // B at -l_b X_M and height h; the cart centre A at -l_a X_M.
    EXPECT_LT((p.delta_base - (Vector3(base.x, base.y, g.h) - g.l_b * x_m)).norm(), 1e-14);
    EXPECT_NEAR((p.cart_centre - Vector3(base.x, base.y, 0)).dot(x_m), -g.l_a, 1e-14);
    EXPECT_DOUBLE_EQ(p.heading, base.phi);
    for (int i = 0; i < 3; ++i) {
      // Shoulders on the base circle of radius e in the plane of B, at phi_m + (i+1) pi/2.
      const double ang = base.phi + (i + 1) * M_PI / 2;
      EXPECT_LT((p.shoulder[i] - p.delta_base - g.e * Vector3(std::cos(ang), std::sin(ang), 0)).norm(), 1e-14);
      // The actuated link (length b) rises at th_i from the horizontal, in the limb's plane.
      const Vector3 lower = p.elbow[i] - p.shoulder[i];
      EXPECT_NEAR(lower.norm(), g.b, 1e-14);
      const Vector3 dir(std::cos(ang), std::sin(ang), 0);
      EXPECT_NEAR(std::atan2(lower.z(), lower.dot(dir)), q[2 + i], 1e-12);
      EXPECT_NEAR(lower.dot(Vector3(-std::sin(ang), std::cos(ang), 0)), 0, 1e-14);
      // The loop closure: the upper link (length a) from the elbow to C_i = P + u (dir).
      EXPECT_LT((p.wrist[i] - p.platform - g.u * Vector3(std::cos(ang), std::sin(ang), 0)).norm(), 1e-14);
      EXPECT_NEAR((p.wrist[i] - p.elbow[i]).norm(), g.a, 1e-12);
      // The parallelogram: two rods of length a, parallel to B_i C_i, 2 hw apart along the
      // joint axis (horizontal, normal to the limb's plane).
      const auto& r = p.parallelogram[i];
      for (int k = 0; k < 2; ++k) {
        EXPECT_LT(((r[2 + k] - r[k]) - (p.wrist[i] - p.elbow[i])).norm(), 1e-14);
        EXPECT_NEAR((r[2 + k] - r[k]).norm(), g.a, 1e-12);
      }
      const Vector3 axis = r[0] - r[1];
      EXPECT_NEAR(axis.norm(), 2 * hw, 1e-14);
      EXPECT_NEAR(axis.z(), 0, 1e-15);
      EXPECT_NEAR(axis.dot(lower), 0, 1e-14);
      EXPECT_LT(((r[0] + r[1]) / 2 - p.elbow[i]).norm(), 1e-15);
      EXPECT_LT(((r[2] + r[3]) / 2 - p.wrist[i]).norm(), 1e-15);
    }
  }
}

TEST(RobotPoints, ReportTheFkFailure) {
  mpm::RobotPoints p;
  Vector5 q;
  q << 0, 0, 1.3, 0.8, 1.4;
  EXPECT_EQ(mpm::robot_points(model(), {0, 0, NAN}, q, 0.03, p), mpm::FkFailure::not_finite);
  q[3] = NAN;
  EXPECT_EQ(mpm::robot_points(model(), {0, 0, 0}, q, 0.03, p), mpm::FkFailure::not_finite);
}

// Three knots; knot 0 sits on some limits, knot 1 beyond others, knot 2 within all.
mpm::planning::PlanResult synthetic_result() {
  const mpm::Limits& L = model().limits;
  mpm::planning::PlanResult r;
  r.status = "converged";
  r.discretisation = "piecewise_constant";
  mpm::planning::Knot k;
  k.q << 0, 0, 1.3, 0.8, 1.4;
  r.knots = {k, k, k};
  r.knots[0].t = 0;
  r.knots[0].h = L.h_min;                        // on h_min
  r.knots[0].tau[3] = L.tau_max[3];              // on tau_max th2
  r.knots[0].qd[0] = -L.qd_max[0] * (1 - 1e-6);  // |qd| on qd_max thL, from below
  r.knots[0].q[2] = L.q_min[2];                  // on q_min th1
  r.knots[1].t = L.h_min;
  r.knots[1].h = 0.5 * (L.h_min + L.h_max);
  r.knots[1].qd[4] = L.qd_max[4] + 0.25;   // beyond qd_max th3
  r.knots[1].tau[1] = L.tau_min[1] - 1.0;  // beyond tau_min thR
  r.knots[2].t = r.knots[1].t + r.knots[1].h;
  r.knots[2].h = 0;  // last knot: no period checked
  r.duration = r.knots[2].t;
  return r;
}

bool has(const std::vector<std::string>& v, const std::string& prefix) {
  for (const auto& s : v)
    if (s.rfind(prefix, 0) == 0) return true;
  return false;
}

TEST(KnotLimitStatus, MarksActiveAndViolatedLimits) {
  const mpm::planning::PlanResult r = synthetic_result();
  const mpm::KnotLimitStatus s0 = mpm::knot_limit_status(model(), r, 0, 1e-4);
  EXPECT_EQ(s0.active.size(), 4u);
  EXPECT_TRUE(has(s0.active, "h_min"));
  EXPECT_TRUE(has(s0.active, "tau_max th2"));
  EXPECT_TRUE(has(s0.active, "qd_max thL"));
  EXPECT_TRUE(has(s0.active, "q_min th1"));
  EXPECT_TRUE(s0.violated.empty());
  const mpm::KnotLimitStatus s1 = mpm::knot_limit_status(model(), r, 1, 1e-4);
  EXPECT_TRUE(s1.active.empty());
  ASSERT_EQ(s1.violated.size(), 2u);
  EXPECT_TRUE(has(s1.violated, "qd_max th3 (by 0.25"));
  EXPECT_TRUE(has(s1.violated, "tau_min thR (by 1"));
  const mpm::KnotLimitStatus s2 = mpm::knot_limit_status(model(), r, 2, 1e-4);
  EXPECT_TRUE(s2.active.empty());
  EXPECT_TRUE(s2.violated.empty());
  // A value 2e-4 (relative) inside its bound is not active at 1e-4, but is at 1e-3.
  mpm::planning::PlanResult r2 = r;
  r2.knots[2].tau[2] = model().limits.tau_max[2] - 2e-4 * std::max(1.0, model().limits.tau_max[2]);
  EXPECT_TRUE(mpm::knot_limit_status(model(), r2, 2, 1e-4).active.empty());
  EXPECT_TRUE(has(mpm::knot_limit_status(model(), r2, 2, 1e-3).active, "tau_max th1"));
}

TEST(KnotLimitStatus, JerkOfPiecewiseLinearPlans) {
  mpm::planning::PlanResult r = synthetic_result();
  r.discretisation = "piecewise_linear";
  const double h = r.knots[1].h;
  r.knots[2].qdd[2] = model().limits.qddd_max[2] * h;  // jerk exactly qddd_max th1 on interval 1
  const mpm::KnotLimitStatus s1 = mpm::knot_limit_status(model(), r, 1, 1e-4);
  EXPECT_TRUE(has(s1.active, "qddd_max th1"));
}

// A real plan (thesis case 3, N = 10), shared by the tests below.
const mpm::planning::PlanResult& small_plan() {
  static const mpm::planning::PlanResult r =
      mpm::planning::plan(model(), mpm::planning::thesis_case(mpm::planning::ThesisCase::time_energy, 10));
  return r;
}

TEST(ViewerScene, FramesFollowTheTrajectoryAndEndOnTheGoal) {
  const mpm::planning::PlanResult& r = small_plan();
  ASSERT_EQ(r.knots.size(), 11u);
  mpm::ViewerOptions o;
  o.rate = 60;
  const nlohmann::json scene = mpm::viewer_scene_json(model(), r, o);
  const auto& frames = scene["frames"];
  const double T = r.knots.back().t;
  const size_t on_grid = static_cast<size_t>(std::floor(T * 60 + 1e-9)) + 1;
  ASSERT_GE(frames.size(), on_grid);
  ASSERT_LE(frames.size(), on_grid + 1);
  EXPECT_DOUBLE_EQ(frames.back()["t"].get<double>(), T);
  // Each frame's P is the world FK of the sampled state: check it at the knots that fall on a
  // frame time (t = 0) and at the end against the knots' own poses.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(frames[0]["P"][i].get<double>(), r.knots[0].pose[i], 1e-12);
    EXPECT_NEAR(frames.back()["P"][i].get<double>(), r.knots.back().pose[i], 1e-12);
  }
  // Frame times are 1/rate apart; P moves continuously (no frame far from its neighbours).
  for (size_t f = 1; f + 1 < frames.size(); ++f) {
    EXPECT_NEAR(frames[f]["t"].get<double>() - frames[f - 1]["t"].get<double>(), 1.0 / 60, 1e-12);
    double step = 0;
    for (int i = 0; i < 3; ++i)
      step = std::max(step, std::abs(frames[f]["P"][i].get<double>() - frames[f - 1]["P"][i].get<double>()));
    EXPECT_LT(step, 0.05) << "frame " << f;
  }
  // Knot marks agree with the planner's own binding counts (which cover knots 0..N-1).
  const auto& knots = scene["knots"];
  ASSERT_EQ(knots.size(), r.knots.size());
  EXPECT_FALSE(r.binding.empty()) << "case 3 has active limits";
  for (const auto& b : r.binding) {
    int n = 0;
    for (size_t k = 0; k + 1 < knots.size(); ++k)
      for (const auto& a : knots[k]["active"]) n += a.get<std::string>() == b.name;
    EXPECT_EQ(n, b.knots) << b.name;
  }
  EXPECT_TRUE(scene["warnings"].empty()) << scene["warnings"].dump();
}

TEST(ViewerScene, WarnsWhenTheFilesPosesAreNotTheRobots) {
  const mpm::planning::PlanResult& r = small_plan();
  mpm::Model other = model();
  other.geometry.h += 0.05;  // another robot: the Delta base 5 cm higher
  const nlohmann::json scene = mpm::viewer_scene_json(other, r, {});
  ASSERT_EQ(scene["warnings"].size(), 1u);
  EXPECT_NE(scene["warnings"][0].get<std::string>().find("another robot"), std::string::npos);
}

TEST(ViewerScene, RejectsUnusableInput) {
  mpm::planning::PlanResult r = small_plan();
  mpm::ViewerOptions o;
  o.rate = 0;
  EXPECT_THROW(mpm::viewer_scene_json(model(), r, o), mpm::InputError);
  r.knots.resize(1);
  EXPECT_THROW(mpm::viewer_scene_json(model(), r, {}), mpm::InputError);
  r = small_plan();
  r.knots[4].q.tail<3>() << 0, 1.3, 0;  // limbs 1 and 3 horizontal: their spheres are 2(e - u + b) > 2a apart
  try {
    mpm::viewer_scene_json(model(), r, {});
    ADD_FAILURE() << "no error";
  } catch (const mpm::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be assembled"), std::string::npos) << e.what();
  }
}

TEST(ViewerHtml, InlinesThreeJsAndTheScene) {
  mpm::ViewerOptions o;
  o.source = "odd</script><b>name";
  const nlohmann::json scene = mpm::viewer_scene_json(model(), small_plan(), o);
  const std::string three = "/* three */ var THREE = {REVISION: '0'}; var s = '</script>';";
  const std::string page = mpm::viewer_html(scene, three, "", "A <title> & more");
  EXPECT_EQ(page.find("@MPM_"), std::string::npos) << "a template marker was left";
  EXPECT_NE(page.find("var THREE = {REVISION: '0'}"), std::string::npos);
  EXPECT_NE(page.find("<title>A &lt;title&gt; &amp; more</title>"), std::string::npos);
  // Nothing inlined closes its element early: the only "</script" are the template's own.
  size_t closers = 0;
  for (size_t p = page.find("</script"); p != std::string::npos; p = page.find("</script", p + 1)) ++closers;
  size_t openers = 0;
  for (size_t p = page.find("<script"); p != std::string::npos; p = page.find("<script", p + 1)) ++openers;
  EXPECT_EQ(closers, openers);
  // The scene reads back from its element unchanged.
  const std::string open = "<script type=\"application/json\" id=\"mpm-scene\">";
  const size_t a = page.find(open);
  ASSERT_NE(a, std::string::npos);
  const size_t b = page.find("</script>", a);
  const nlohmann::json back = nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()));
  EXPECT_EQ(back, scene);
  EXPECT_EQ(page.find("src=\"http"), std::string::npos);
}

TEST(LoadThreeJs, FindsDebiansCopyOrNamesThePath) {
  const auto [three, orbit] = mpm::load_three_js();
  EXPECT_NE(three.find("REVISION"), std::string::npos);
  EXPECT_NE(orbit.find("OrbitControls"), std::string::npos);
  ::setenv("MPM_THREE_JS", "/nonexistent/three.min.js", 1);
  try {
    mpm::load_three_js();
    ADD_FAILURE() << "no error";
  } catch (const mpm::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/three.min.js"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("libjs-three"), std::string::npos) << e.what();
  }
  ::unsetenv("MPM_THREE_JS");
}

// ---- the CLI --------------------------------------------------------------------------------

fs::path plan_dir() {
  static const fs::path dir = [] {
    const fs::path d = fresh_path("view-plan");
    const CliRun r = run_mpm({"plan", "--N", "10", "--out", d.string(), "--json"});
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
    return d;
  }();
  return dir;
}

TEST(CliView, WritesThePage) {
  const fs::path result = plan_dir() / "trajectory.json";
  const fs::path page = fresh_path("view") += ".html";
  const json j = run_json({"view", result.string(), "--out", page.string(), "--rate", "30", "--json"});
  ASSERT_TRUE(fs::exists(page));
  const json plan = json::parse(slurp(result));
  EXPECT_EQ(j["out"], page.string());
  EXPECT_EQ(j["knots"], plan["knots"].size());
  const double T = plan["duration"];
  EXPECT_GE(j["frames"].get<double>(), std::floor(T * 30) + 1);
  EXPECT_LE(j["frames"].get<double>(), std::floor(T * 30) + 2);
  EXPECT_EQ(j["bytes"].get<size_t>(), fs::file_size(page));
  const std::string html = slurp(page);
  EXPECT_NE(html.find("REVISION"), std::string::npos);
  EXPECT_NE(html.find("mpmViewer"), std::string::npos);
  // Human output names the file.
  const CliRun r = run_mpm({"view", result.string(), "--out", page.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(page.string()), std::string::npos) << r.out;
}

// Exit 2, "mpm: error:" naming the input and the reason; an existing page is left untouched.
void expect_view_error(const std::vector<std::string>& args, const std::vector<std::string>& names,
                       const fs::path& page) {
  const CliRun r = run_mpm(args);
  EXPECT_EQ(r.exit_code, 2) << describe(args, r);
  EXPECT_EQ(r.err.rfind("mpm: error: ", 0), 0u) << describe(args, r);
  for (const auto& n : names)
    EXPECT_NE(r.err.find(n), std::string::npos) << "stderr lacks '" << n << "': " << describe(args, r);
  EXPECT_EQ(slurp(page), "previous page") << describe(args, r);
  // No temporary file is left next to it.
  size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(page.parent_path())) ++entries;
  EXPECT_EQ(entries, 1u) << describe(args, r);
}

TEST(CliView, BadInputNamesTheFileAndTheReason) {
  const fs::path dir = fresh_path("view-bad");
  fs::create_directories(dir / "out");
  const fs::path page = dir / "out" / "page.html";
  { std::ofstream(page) << "previous page"; }
  const std::string good = slurp(plan_dir() / "trajectory.json");
  auto write = [&](const std::string& name, const std::string& text) {
    const fs::path p = dir / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  };
  const std::string missing = (dir / "missing.json").string();
  expect_view_error({"view", missing, "--out", page.string()}, {missing, "cannot open"}, page);
  const std::string truncated = write("truncated.json", good.substr(0, good.size() / 2));
  expect_view_error({"view", truncated, "--out", page.string()}, {truncated, "JSON"}, page);
  const std::string empty = write("empty.json", "\n");
  expect_view_error({"view", empty, "--out", page.string()}, {empty, "empty"}, page);
  const std::string array = write("array.json", "[1, 2]");
  expect_view_error({"view", array, "--out", page.string()}, {array, "object"}, page);
  json bad = json::parse(good);
  bad["knots"][3]["q"] = {1, 2};
  const std::string field = write("field.json", bad.dump());
  expect_view_error({"view", field, "--out", page.string()}, {field, "knots[3].q"}, page);
  bad = json::parse(good);
  bad["knots"][2]["q"] = {0, 0, 0, 1.3, 0};  // the Delta does not assemble
  const std::string unassembled = write("unassembled.json", bad.dump());
  expect_view_error({"view", unassembled, "--out", page.string()}, {unassembled, "knots[2]", "assembled"}, page);
  bad = json::parse(good);
  bad["knots"] = json::array();
  bad["status"] = "numerical_error";
  const std::string no_knots = write("no-knots.json", bad.dump());
  expect_view_error({"view", no_knots, "--out", page.string()}, {no_knots, "no trajectory", "numerical_error"}, page);
  const std::string dir_input = (dir / "out").string();
  expect_view_error({"view", dir_input, "--out", page.string()}, {dir_input, "directory"}, page);
  const std::string ok = (plan_dir() / "trajectory.json").string();
  expect_view_error({"view", ok, "--out", page.string(), "--rate", "0"}, {"--rate"}, page);
  expect_view_error({"view", ok, "--out", page.string(), "--rate", "nan"}, {"--rate"}, page);
  expect_view_error({"view", ok, "--out", (dir / "out").string()}, {"--out", "is a folder"}, page);
  expect_view_error({"view", ok, "--out", (dir / "nope" / "p.html").string()}, {"--out", "does not exist"}, page);
  expect_view_error({"view", ok, "--out", page.string(), "--robot", missing}, {missing}, page);
  ::setenv("MPM_THREE_JS", (dir / "no-three.js").c_str(), 1);
  expect_view_error({"view", ok, "--out", page.string()}, {"three.js", "no-three.js", "libjs-three"}, page);
  ::unsetenv("MPM_THREE_JS");
}

}  // namespace
