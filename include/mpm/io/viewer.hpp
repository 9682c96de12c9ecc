#pragma once
/// \file
/// The 3D viewer of a planned trajectory (`mpm view RESULT.json --out FILE.html`): one
/// self-contained HTML page with three.js inlined, which animates the robot along the plan.
///
/// Every body position the page draws is computed here, in C++, by the library's kinematics
/// (robot_points, sampled at a fixed rate by viewer_scene_json); the page only interpolates
/// linearly between those frames and draws. docs/viewer.md describes the page.
#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mpm/kinematics/kinematics.hpp"
#include "mpm/planning/planner.hpp"

namespace mpm {

/// World positions of the points the viewer draws, at one configuration (base pose, q).
/// Names follow docs/kinematics.md: limb i has the shoulder A_i (= B + R e_i, the actuated
/// joint), the elbow B_i (= A_i + R b_i) and the wrist C_i (= P + R c_i).
struct RobotPoints {
  Vector3 axle_centre = Vector3::Zero();  ///< M lifted to the wheel axle (height r)
  Vector3 wheel_left = Vector3::Zero();   ///< left wheel centre: axle_centre + (d/2) Y_M
  Vector3 wheel_right = Vector3::Zero();  ///< right wheel centre: axle_centre - (d/2) Y_M
  Vector3 cart_centre = Vector3::Zero();  ///< cart mass centre A: -l_a X_M, at height h/2
  Vector3 delta_base = Vector3::Zero();   ///< B: [x_m - l_b cos phi, y_m - l_b sin phi, h]
  std::array<Vector3, 3> shoulder{};      ///< A_i
  std::array<Vector3, 3> elbow{};         ///< B_i
  std::array<Vector3, 3> wrist{};         ///< C_i
  /// The parallelogram of limb i: two rods of length a, offset by +-half_width along the
  /// elbow's joint axis t_i = e_z x u_i (rotated to the world). [i][0..1] = elbow end of the
  /// rods (+, -), [i][2..3] = their wrist ends (+, -).
  std::array<std::array<Vector3, 4>, 3> parallelogram{};
  Vector3 platform = Vector3::Zero();  ///< P (world)
  double heading = 0;                  ///< phi_m
};

/// Fills `out` for (base, q); returns the FK status (out is filled only when none).
/// `parallelogram_half_width` is a drawing size (the model has no width for the parallelogram).
FkFailure robot_points(const Model& model, const BasePose& base, const Vector5& q, double parallelogram_half_width,
                       RobotPoints& out);

/// What the viewer marks at a knot: each limit within `tolerance` of its bound is "active",
/// each one beyond it by more than that is "violated".
struct KnotLimitStatus {
  std::vector<std::string> active;    ///< names as in PlanResult::binding, e.g. "tau_max th2"
  std::vector<std::string> violated;  ///< e.g. "qd_max thL (by 0.0123)"
};

/// Checks knot k of `result` against the model's limits: q_min/q_max, qd_max, qdd_max,
/// tau_min/tau_max, the period h_min/h_max (not on the last knot) and, for piecewise_linear,
/// the jerk qddd_max of the interval that starts there. A value v and bound L are "near" when
/// |v - L| <= tolerance * max(1, |L|): the rule the planner uses for PlanResult::binding.
KnotLimitStatus knot_limit_status(const Model& model, const planning::PlanResult& result, size_t k, double tolerance);

struct ViewerOptions {
  double rate = 60;                        ///< frames per second computed in C++
  double tolerance = 1e-4;                 ///< of knot_limit_status
  double parallelogram_half_width = 0.03;  ///< m, drawing only
  std::string title;                       ///< page title (default: "mpm view")
  std::string source;                      ///< the result file's name, shown on the page
};

/// The data the page draws, as one JSON object: `frames` (t and every point of robot_points,
/// from planning::sample_plan at options.rate, plus the last knot so that the animation ends
/// on the goal), `knots` (t, world P, base, active/violated limits), `summary` (status,
/// duration, max_violation, worst_violation, binding, ...), `dimensions` (drawing sizes from
/// the model) and `warnings` (e.g. knot poses in the file that the model's FK does not
/// reproduce: planned with another robot). Throws InputError when the result has fewer than two
/// knots or a configuration the Delta cannot assemble.
nlohmann::json viewer_scene_json(const Model& model, const planning::PlanResult& result, const ViewerOptions& options);

/// The self-contained page: the template (viewer/viewer.html, .css, .js, embedded at build
/// time), three.js and the scene inlined. `three_js` is the text of three.min.js,
/// `orbit_controls_js` that of OrbitControls.js (may be empty: the camera is then fixed).
std::string viewer_html(const nlohmann::json& scene, const std::string& three_js, const std::string& orbit_controls_js,
                        const std::string& title);

/// Where three.js is looked for: $MPM_THREE_JS if set, else the path found at configure time
/// (Debian's libjs-three: /usr/share/javascript/three/three.min.js).
std::string three_js_path();

/// Reads three.js (three_js_path) and, next to it, examples/js/controls/OrbitControls.js when
/// present. Throws InputError("three.js", ...) naming the path when three.js is missing.
std::pair<std::string, std::string> load_three_js();

}  // namespace mpm
