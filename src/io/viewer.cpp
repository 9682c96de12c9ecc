#include "mpm/io/viewer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/kinematics/detail/delta_impl.hpp"

#ifndef MPM_THREE_JS_DEFAULT
#define MPM_THREE_JS_DEFAULT "/usr/share/javascript/three/three.min.js"
#endif

// The page template, embedded at build time from viewer/ (viewer/viewer_assets.cpp.in).
namespace mpm::detail {
extern const std::string_view kViewerHtml;
extern const std::string_view kViewerCss;
extern const std::string_view kViewerJs;
}  // namespace mpm::detail

namespace mpm {

FkFailure robot_points(const Model& model, const BasePose& base, const Vector5& q, double parallelogram_half_width,
                       RobotPoints& out) {
  if (!std::isfinite(base.x) || !std::isfinite(base.y) || !std::isfinite(base.phi)) return FkFailure::not_finite;
  const DeltaFkResult fk = delta_fk(model, q.tail<3>());
  if (!fk.ok) return fk.failure;
  const Geometry& g = model.geometry;
  const Matrix3 R = rotation_z(base.phi);
  const Vector3 x_m = R.col(0), y_m = R.col(1);
  const Vector3 m(base.x, base.y, 0.0);
  out.heading = base.phi;
  out.axle_centre = m + Vector3(0, 0, g.r);
  out.wheel_left = out.axle_centre + 0.5 * g.d * y_m;
  out.wheel_right = out.axle_centre - 0.5 * g.d * y_m;
  out.cart_centre = m - g.l_a * x_m + Vector3(0, 0, 0.5 * g.h);
  out.delta_base = delta_base_position(model, base);
  out.platform = world_pose(model, base, fk.platform).head<3>();
  for (int i = 0; i < 3; ++i) {
    const Vector3 u = limb_direction(i);
    Vector3 b_i, db_i;
    detail::lower_link<double>(g, i, std::cos(q[2 + i]), std::sin(q[2 + i]), b_i, db_i);
    out.shoulder[i] = out.delta_base + R * (g.e * u);
    out.elbow[i] = out.shoulder[i] + R * b_i;
    out.wrist[i] = out.platform + R * (g.u * u);
    // The elbow and wrist joints turn about t_i = e_z x u_i; the two rods sit on that axis.
    const Vector3 t = R * Vector3(-u.y(), u.x(), 0.0) * parallelogram_half_width;
    out.parallelogram[i] = {out.elbow[i] + t, out.elbow[i] - t, out.wrist[i] + t, out.wrist[i] - t};
  }
  return FkFailure::none;
}

KnotLimitStatus knot_limit_status(const Model& model, const planning::PlanResult& result, size_t k, double tolerance) {
  KnotLimitStatus st;
  const Limits& L = model.limits;
  const planning::Knot& kn = result.knots.at(k);
  const double tol = tolerance;
  // Upper bound L on v: active when |v - L| <= tol max(1, |L|), violated when v exceeds it by more.
  auto upper = [&](double v, double bound, const std::string& name) {
    const double margin = tol * std::max(1.0, std::abs(bound));
    if (v > bound + margin) {
      std::ostringstream os;
      os.precision(3);
      os << name << " (by " << v - bound << ")";
      st.violated.push_back(os.str());
    } else if (std::abs(v - bound) <= margin) {
      st.active.push_back(name);
    }
  };
  auto lower = [&](double v, double bound, const std::string& name) { upper(-v, -bound, name); };
  const bool has_next = k + 1 < result.knots.size();
  const bool jerk = has_next && result.discretisation == "piecewise_linear" && kn.h > 0;
  for (int j = 0; j < 5; ++j) {
    const std::string jn = kJointNames[j];
    upper(kn.q[j], L.q_max[j], "q_max " + jn);
    lower(kn.q[j], L.q_min[j], "q_min " + jn);
    upper(std::abs(kn.qd[j]), L.qd_max[j], "qd_max " + jn);
    upper(std::abs(kn.qdd[j]), L.qdd_max[j], "qdd_max " + jn);
    if (jerk) upper(std::abs(result.knots[k + 1].qdd[j] - kn.qdd[j]) / kn.h, L.qddd_max[j], "qddd_max " + jn);
    upper(kn.tau[j], L.tau_max[j], "tau_max " + jn);
    lower(kn.tau[j], L.tau_min[j], "tau_min " + jn);
  }
  if (has_next) {
    lower(kn.h, L.h_min, "h_min");
    upper(kn.h, L.h_max, "h_max");
  }
  return st;
}

namespace {

// Viewer coordinates are metres; 1e-9 m is far below what a screen shows and keeps the page
// small. P is written at full precision (the page reports it, and tests compare it).
double rounded(double v) { return std::round(v * 1e9) / 1e9; }

nlohmann::json point(const Vector3& p, bool full = false) {
  if (full) return nlohmann::json::array({p.x(), p.y(), p.z()});
  return nlohmann::json::array({rounded(p.x()), rounded(p.y()), rounded(p.z())});
}

// Drawing sizes of the parts the model gives no shape for (the cart box, wheel width, castor),
// chosen from the model's lengths so that the picture looks like the robot.
struct DrawingSizes {
  double wheel_width, cart_length, cart_width, cart_height, castor_radius;
};

DrawingSizes drawing_sizes(const Geometry& g) {
  DrawingSizes d;
  d.wheel_width = 0.15 * g.d;
  d.cart_length = 2 * std::max({g.l_a, g.l_b + g.e, g.r});
  d.cart_width = 0.75 * g.d;
  d.cart_height = 0.6 * g.h;
  d.castor_radius = std::min(g.r, 0.5 * (g.h - d.cart_height));  // touches the box
  return d;
}

nlohmann::json frame_json(const Model& model, const DrawingSizes& ds, double t, const BasePose& base, const Vector5& q,
                          const RobotPoints& p) {
  const Geometry& g = model.geometry;
  const Vector3 x_m(std::cos(base.phi), std::sin(base.phi), 0.0);
  // The cart box: centred on the cart's mass centre A, its top at the Delta base (height h);
  // the castor under its rear end.
  Vector3 cart = p.cart_centre;
  cart.z() = g.h - 0.5 * ds.cart_height;
  Vector3 castor = p.cart_centre - (0.5 * ds.cart_length - ds.castor_radius) * x_m;
  castor.z() = ds.castor_radius;
  nlohmann::json f;
  f["t"] = t;
  f["q"] = json_vector(q);
  f["P"] = point(p.platform, true);
  f["ground"] = point(Vector3(base.x, base.y, 0.0));
  f["axle"] = point(p.axle_centre);
  f["wheelL"] = point(p.wheel_left);
  f["wheelR"] = point(p.wheel_right);
  f["cart"] = point(cart);
  f["castor"] = point(castor);
  f["B"] = point(p.delta_base);
  f["heading"] = p.heading;
  nlohmann::json A = nlohmann::json::array(), E = nlohmann::json::array(), C = nlohmann::json::array(),
                 rods = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    A.push_back(point(p.shoulder[i]));
    E.push_back(point(p.elbow[i]));
    C.push_back(point(p.wrist[i]));
    nlohmann::json r = nlohmann::json::array();
    for (const Vector3& v : p.parallelogram[i]) r.push_back(point(v));
    rods.push_back(r);
  }
  f["A"] = A;
  f["elbow"] = E;
  f["C"] = C;
  f["rods"] = rods;
  return f;
}

RobotPoints points_or_throw(const Model& model, const BasePose& base, const Vector5& q, double half_width,
                            const std::string& where) {
  RobotPoints p;
  const FkFailure f = robot_points(model, base, q, half_width, p);
  if (f != FkFailure::none) throw InputError(where, std::string("the Delta cannot be assembled: ") + to_string(f));
  return p;
}

}  // namespace

nlohmann::json viewer_scene_json(const Model& model, const planning::PlanResult& result, const ViewerOptions& options) {
  if (result.knots.size() < 2) throw InputError("knots", "a trajectory needs at least two knots");
  if (!(options.rate > 0) || !std::isfinite(options.rate) || options.rate > 10000)
    throw InputError("rate", "must be a frame rate in (0, 10000] Hz");
  const double hw = options.parallelogram_half_width;
  const Geometry& g = model.geometry;
  const DrawingSizes ds = drawing_sizes(g);
  nlohmann::json scene;
  nlohmann::json warnings = nlohmann::json::array();

  // Knots first (an error then names the knot), with their limit status; the file's poses are
  // checked against the model's FK.
  nlohmann::json knots = nlohmann::json::array();
  double worst_pose_error = 0;
  size_t worst_pose_knot = 0;
  int n_active = 0, n_violated = 0;
  for (size_t k = 0; k < result.knots.size(); ++k) {
    const planning::Knot& kn = result.knots[k];
    const std::string where = "knots[" + std::to_string(k) + "]";
    const RobotPoints p = points_or_throw(model, kn.base, kn.q, hw, where);
    const double err = kn.pose.allFinite() ? (kn.pose.head<3>() - p.platform).norm() : 0.0;
    if (err > worst_pose_error) {
      worst_pose_error = err;
      worst_pose_knot = k;
    }
    const KnotLimitStatus st = knot_limit_status(model, result, k, options.tolerance);
    n_active += !st.active.empty();
    n_violated += !st.violated.empty();
    nlohmann::json j;
    j["index"] = k;
    j["t"] = kn.t;
    j["h"] = kn.h;
    j["P"] = point(p.platform, true);
    j["axle"] = point(p.axle_centre);
    j["ground"] = point(Vector3(kn.base.x, kn.base.y, 0.0));
    j["active"] = st.active;
    j["violated"] = st.violated;
    knots.push_back(j);
  }
  if (worst_pose_error > 1e-6) {
    std::ostringstream os;
    os.precision(3);
    os << "knots[" << worst_pose_knot << "].pose is " << worst_pose_error
       << " m from the robot's forward kinematics: the plan was made with another robot (use --robot)";
    warnings.push_back(os.str());
  }
  scene["knots"] = knots;

  // Frames: the exact interpolation of the discretisation (sample_plan), then the last knot.
  nlohmann::json frames = nlohmann::json::array();
  const std::vector<planning::Knot> samples = planning::sample_plan(model, result, options.rate);
  for (const planning::Knot& s : samples)
    frames.push_back(frame_json(model, ds, s.t, s.base, s.q,
                                points_or_throw(model, s.base, s.q, hw, "frame at t = " + std::to_string(s.t))));
  const planning::Knot& last = result.knots.back();
  if (samples.empty() || samples.back().t < last.t - 1e-12)
    frames.push_back(frame_json(
        model, ds, last.t, last.base, last.q,
        points_or_throw(model, last.base, last.q, hw, "knots[" + std::to_string(result.knots.size() - 1) + "]")));
  scene["frames"] = frames;
  scene["rate"] = options.rate;

  nlohmann::json summary;
  summary["status"] = result.status;
  summary["message"] = result.message;
  summary["solver"] = result.solver;
  summary["discretisation"] = result.discretisation;
  summary["duration"] = json_number(result.duration);
  summary["max_violation"] = json_number(result.max_violation);
  summary["worst_violation"] = result.worst_violation;
  summary["max_violation_knots"] = json_number(result.max_violation_knots);
  summary["objective_total"] = json_number(result.objective.total);
  summary["energy"] = json_number(result.objective.energy);
  nlohmann::json binding = nlohmann::json::array();
  for (const auto& b : result.binding) binding.push_back({{"name", b.name}, {"knots", b.knots}});
  summary["binding"] = binding;
  summary["knots_active"] = n_active;
  summary["knots_violated"] = n_violated;
  summary["tolerance"] = options.tolerance;
  summary["source"] = options.source;
  summary["robot"] = model.name;
  scene["summary"] = summary;

  nlohmann::json dim;
  dim["wheel_radius"] = g.r;
  dim["wheel_width"] = ds.wheel_width;
  dim["track"] = g.d;
  dim["cart_length"] = ds.cart_length;
  dim["cart_width"] = ds.cart_width;
  dim["cart_height"] = ds.cart_height;
  dim["castor_radius"] = ds.castor_radius;
  dim["e"] = g.e;
  dim["u"] = g.u;
  dim["a"] = g.a;
  dim["b"] = g.b;
  dim["h"] = g.h;
  scene["dimensions"] = dim;
  scene["warnings"] = warnings;
  return scene;
}

namespace {

// Inlined text must not close its <script>/<style> element early.
std::string escape_for_element(std::string_view text, std::string_view closer, std::string_view replacement) {
  std::string out;
  out.reserve(text.size());
  size_t pos = 0;
  for (;;) {
    const size_t hit = text.find(closer, pos);
    if (hit == std::string_view::npos) break;
    out.append(text.substr(pos, hit - pos));
    out.append(replacement);
    pos = hit + closer.size();
  }
  out.append(text.substr(pos));
  return out;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

std::string viewer_html(const nlohmann::json& scene, const std::string& three_js, const std::string& orbit_controls_js,
                        const std::string& title) {
  // "</" cannot occur in JSON outside strings; in strings "<\/" is the same text.
  const std::string scene_text = escape_for_element(scene.dump(), "</", "<\\/");
  const std::string t = html_escape(title.empty() ? "mpm view" : title);
  // The template's markers, each replaced once, in the order they appear.
  const std::pair<std::string_view, std::string> parts[] = {
      {"@MPM_TITLE@", t},
      {"/*@MPM_CSS@*/", escape_for_element(detail::kViewerCss, "</style", "<\\/style")},
      {"@MPM_TITLE@", t},
      {"/*@MPM_THREE_JS@*/", escape_for_element(three_js, "</script", "<\\/script")},
      {"/*@MPM_ORBIT_CONTROLS_JS@*/", escape_for_element(orbit_controls_js, "</script", "<\\/script")},
      {"/*@MPM_SCENE@*/", scene_text},
      {"/*@MPM_VIEWER_JS@*/", escape_for_element(detail::kViewerJs, "</script", "<\\/script")},
  };
  const std::string_view tpl = detail::kViewerHtml;
  std::string out;
  out.reserve(tpl.size() + three_js.size() + orbit_controls_js.size() + scene_text.size() + 65536);
  size_t pos = 0;
  for (const auto& [marker, text] : parts) {
    const size_t hit = tpl.find(marker, pos);
    if (hit == std::string_view::npos)
      throw std::logic_error("viewer template lacks the marker " + std::string(marker));
    out.append(tpl.substr(pos, hit - pos));
    out.append(text);
    pos = hit + marker.size();
  }
  out.append(tpl.substr(pos));
  return out;
}

std::string three_js_path() {
  const char* env = std::getenv("MPM_THREE_JS");
  return env && *env ? std::string(env) : std::string(MPM_THREE_JS_DEFAULT);
}

std::pair<std::string, std::string> load_three_js() {
  namespace fs = std::filesystem;
  const std::string path = three_js_path();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError("three.js",
                     "not found at " + path + " (install Debian's libjs-three, or set MPM_THREE_JS to three.min.js)");
  std::string three = read_input_file(path, "three.js");
  if (three.find("REVISION") == std::string::npos)
    throw InputError(path, "does not look like three.js (no REVISION in it)");
  // Debian: .../three/three.min.js and .../three/examples/js/controls/OrbitControls.js.
  std::string orbit;
  const fs::path controls = fs::path(path).parent_path() / "examples/js/controls/OrbitControls.js";
  if (fs::is_regular_file(controls, ec)) orbit = read_input_file(controls.string(), "OrbitControls.js");
  return {std::move(three), std::move(orbit)};
}

}  // namespace mpm
