#include "mpm/io/json.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "mpm/io/error.hpp"

namespace mpm {

nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json json_vector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(json_number(v[i]));
  return a;
}

nlohmann::json json_matrix(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) a.push_back(json_vector(m.row(i).transpose()));
  return a;
}

nlohmann::json model_to_json(const Model& m) {
  const Geometry& g = m.geometry;
  const Inertia& in = m.inertia;
  const Limits& L = m.limits;
  nlohmann::json j;
  j["name"] = m.name;
  j["geometry"] = {{"a", g.a}, {"b", g.b}, {"e", g.e}, {"u", g.u}, {"d", g.d},
                   {"h", g.h}, {"r", g.r}, {"l_a", g.l_a}, {"l_b", g.l_b}};
  j["inertia"] = {{"m_a", in.m_a}, {"m_b", in.m_b}, {"m_p", in.m_p}, {"m_c", in.m_c},
                  {"I_p", in.I_p}, {"I_c", in.I_c}, {"I_f", in.I_f}};
  j["masses"] = {{"m_a", in.m_a}, {"m_b", in.m_b}, {"m_p", in.m_p}, {"m_c", in.m_c}};
  j["gravity"] = m.gravity;
  j["limits"] = {{"q_min", json_vector(L.q_min)},     {"q_max", json_vector(L.q_max)},
                 {"qd_max", json_vector(L.qd_max)},   {"qdd_max", json_vector(L.qdd_max)},
                 {"qddd_max", json_vector(L.qddd_max)}, {"tau_min", json_vector(L.tau_min)},
                 {"tau_max", json_vector(L.tau_max)}, {"h_min", L.h_min},
                 {"h_max", L.h_max}};
  j["friction"] = {{"viscous", json_vector(m.friction.viscous)},
                   {"coulomb", json_vector(m.friction.coulomb)},
                   {"coulomb_velocity", m.friction.coulomb_velocity}};
  j["dynamics"] = to_string(m.dynamics);
  j["singularity_tolerance"] = m.singularity_tolerance;
  j["joint_order"] = {"thL", "thR", "th1", "th2", "th3"};
  return j;
}

nlohmann::json kinematics_to_json(const Data& d) {
  nlohmann::json j;
  j["platform"] = json_vector(d.platform);
  j["pose"] = json_vector(d.pose);
  j["jacobian"] = json_matrix(d.J);
  j["jacobian_parallel"] = json_matrix(d.Jp);
  j["det_a"] = json_number(d.det_a);
  j["det_b"] = json_number(d.det_b);
  j["singularity"] = to_string(d.singularity);
  j["condition_number"] = json_number(d.condition_number);
  j["manipulability"] = json_number(d.manipulability);
  j["null_space"] = json_vector(d.null_space);
  return j;
}

nlohmann::json workspace_to_json(const WorkspaceResult& ws) {
  nlohmann::json j;
  j["resolution"] = ws.resolution;
  j["grid_points"] = ws.grid_points;
  j["reachable_points"] = ws.points.size();
  j["box_min"] = json_vector(ws.box_min);
  j["box_max"] = json_vector(ws.box_max);
  nlohmann::json pts = nlohmann::json::array();
  double cmin = INFINITY, cmax = 0;
  for (const WorkspacePoint& p : ws.points) {
    pts.push_back({{"platform", json_vector(p.platform)},
                   {"delta", json_vector(p.theta)},
                   {"condition_number", json_number(p.condition_number)},
                   {"condition_number_parallel", json_number(p.condition_number_parallel)},
                   {"singularity", to_string(p.singularity)}});
    if (std::isfinite(p.condition_number)) {
      cmin = std::min(cmin, p.condition_number);
      cmax = std::max(cmax, p.condition_number);
    }
  }
  j["condition_number_min"] = json_number(cmin);
  j["condition_number_max"] = json_number(ws.points.empty() ? NAN : cmax);
  j["points"] = std::move(pts);
  return j;
}

void write_file_atomic(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::random_device rd;
  const fs::path tmp = target.parent_path() /
                       (target.filename().string() + ".tmp" + std::to_string(rd()));
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(path, "cannot create file");
    out << text;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(path, "write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(path, "cannot rename temporary file: " + ec.message());
  }
}

}  // namespace mpm
