#include "mpm/io/json.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdint>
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
  j["geometry"] = {{"a", g.a}, {"b", g.b}, {"e", g.e},     {"u", g.u},    {"d", g.d},
                   {"h", g.h}, {"r", g.r}, {"l_a", g.l_a}, {"l_b", g.l_b}};
  j["inertia"] = {{"m_a", in.m_a}, {"m_b", in.m_b}, {"m_p", in.m_p}, {"m_c", in.m_c},
                  {"I_p", in.I_p}, {"I_c", in.I_c}, {"I_f", in.I_f}};
  j["masses"] = {{"m_a", in.m_a}, {"m_b", in.m_b}, {"m_p", in.m_p}, {"m_c", in.m_c}};
  j["gravity"] = m.gravity;
  j["limits"] = {{"q_min", json_vector(L.q_min)},
                 {"q_max", json_vector(L.q_max)},
                 {"qd_max", json_vector(L.qd_max)},
                 {"qdd_max", json_vector(L.qdd_max)},
                 {"qddd_max", json_vector(L.qddd_max)},
                 {"tau_min", json_vector(L.tau_min)},
                 {"tau_max", json_vector(L.tau_max)},
                 {"h_min", L.h_min},
                 {"h_max", L.h_max}};
  j["friction"] = {{"viscous", json_vector(m.friction.viscous)},
                   {"coulomb", json_vector(m.friction.coulomb)},
                   {"coulomb_velocity", m.friction.coulomb_velocity}};
  j["dynamics"] = to_string(m.dynamics);
  j["singularity_tolerance"] = m.singularity_tolerance;
  j["joint_order"] = kJointNames;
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

nlohmann::json profile_to_json(const CycloidProfile& prof, const ProfileTorques& tq) {
  nlohmann::json j;
  j["duration"] = prof.duration;
  j["per_joint"] = json_vector(prof.per_joint);
  j["binding"] = {{"joint", prof.binding_joint >= 0 ? kJointNames[prof.binding_joint] : "none"},
                  {"limit", to_string(prof.binding_limit)}};
  j["torque_feasible"] = tq.feasible;
  j["max_abs_tau"] = json_vector(tq.max_abs_tau);
  j["clamped_samples"] = tq.clamped_samples;
  j["max_torque_excess"] = json_vector(tq.max_excess);
  nlohmann::json samples = nlohmann::json::array();
  for (const ProfileSample& sm : tq.samples) {
    nlohmann::json cl = nlohmann::json::array();
    for (bool c : sm.clamped) cl.push_back(c);
    samples.push_back({{"t", sm.t},
                       {"q", json_vector(sm.state.q)},
                       {"qd", json_vector(sm.state.qd)},
                       {"qdd", json_vector(sm.state.qdd)},
                       {"qddd", json_vector(sm.state.qddd)},
                       {"tau", json_vector(sm.tau)},
                       {"tau_clamped", json_vector(sm.tau_clamped)},
                       {"clamped", cl}});
  }
  j["samples"] = std::move(samples);
  return j;
}

nlohmann::json dynamics_to_json(const Model& model, DynamicsData& dyn, const Vector5& q, const Vector5& qd,
                                const Vector5& tau) {
  nlohmann::json j;
  j["model"] = to_string(model.dynamics);
  j["tau"] = json_vector(tau);
  j["mass_matrix"] = json_matrix(dyn.M);
  j["gravity"] = json_vector(dyn.gravity);
  j["coriolis"] = json_vector(dyn.coriolis);
  j["friction"] = json_vector(dyn.friction);
  if (model.dynamics == DynamicsVariant::coupled) {
    const Energy en = energy(model, dyn, q, qd);
    j["energy"] = en.total();
    j["kinetic_energy"] = en.kinetic;
    j["potential_energy"] = en.potential;
  } else {
    j["energy"] = nullptr;  // the thesis variants have no consistent energy
  }
  return j;
}

nlohmann::json simulation_to_json(const SimulationOptions& si, const SimulationResult& r) {
  nlohmann::json j;
  j["scenario"] = to_string(si.scenario);
  j["duration"] = si.duration;
  j["kp"] = si.gains.kp;
  j["kd"] = si.gains.kd;
  j["self_motion_rate"] = si.self_motion_rate;
  j["joint_limit_gain"] = si.joint_limit_gain;
  j["dt"] = si.dt;
  j["max_joint_limit_violation"] = r.max_joint_limit_violation;
  j["joint_limits_ok"] = r.max_joint_limit_violation <= 0;
  j["max_position_error"] = r.max_position_error;
  j["final_position_error"] = r.final_position_error;
  j["final_heading_error"] = r.final_heading_error;
  j["max_heading_error"] = r.max_heading_error;
  j["max_condition_number"] = json_number(r.max_condition_number);
  j["final_condition_number"] = json_number(r.final_condition_number);
  nlohmann::json samples = nlohmann::json::array();
  for (const SimulationSample& sm : r.samples)
    samples.push_back({{"t", sm.t},
                       {"base", {sm.base.x, sm.base.y, sm.base.phi}},
                       {"q", json_vector(sm.q)},
                       {"qd", json_vector(sm.qd)},
                       {"tau", json_vector(sm.tau)},
                       {"pose", json_vector(sm.pose)},
                       {"pose_desired", json_vector(sm.pose_desired)},
                       {"position_error", sm.position_error},
                       {"heading_error", sm.heading_error},
                       {"condition_number", json_number(sm.condition_number)}});
  j["samples"] = std::move(samples);
  return j;
}

namespace {
// A FIFO opened for reading blocks until a writer opens it, forever if none does. Opened
// non-blocking, it is polled instead: data or a writer that came and went end the wait, and
// `wait_s` without either is an error (a process substitution's writer is there in
// milliseconds).
std::string read_fifo(const std::string& path, const std::string& what, std::size_t max_bytes, double wait_s) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw InputError(path, "cannot open " + what + ": " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  std::string text;
  char buffer[1 << 16];
  bool writer_seen = false;  // read() = 0 means the end only once a writer has been there
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n > 0) {
      writer_seen = true;
      if (text.size() + static_cast<std::size_t>(n) > max_bytes)
        throw InputError(path, what + " is larger than " + std::to_string(max_bytes >> 20) + " MiB");
      text.append(buffer, static_cast<std::size_t>(n));
      continue;
    }
    if (n == 0 && writer_seen) return text;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN) throw InputError(path, "cannot read " + what + ": " + std::strerror(errno));
    if (n < 0) writer_seen = true;  // EAGAIN: a writer is there, without data yet
    // Wait for data or for a writer to come and go. A writer seen, the wait has no bound (a
    // slow producer); none yet, it ends at the deadline.
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (!writer_seen && left.count() <= 0)
      throw InputError(path, "cannot read " + what + ": a FIFO that no process writes to (waited " +
                                 std::to_string(static_cast<int>(wait_s)) + " s)");
    pollfd p{fd, POLLIN, 0};
    const int timeout = writer_seen ? -1 : static_cast<int>(std::min<long long>(left.count(), 1 << 30));
    const int r = ::poll(&p, 1, timeout);
    if (r < 0 && errno != EINTR) throw InputError(path, "cannot read " + what + ": " + std::strerror(errno));
    if (r > 0 && (p.revents & (POLLIN | POLLHUP))) writer_seen = true;
  }
}
}  // namespace

std::string read_input_file(const std::string& path, const std::string& what, std::size_t max_bytes,
                            double fifo_wait_s) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec) throw InputError(path, "cannot open " + what + ": " + ec.message());
  if (fs::is_directory(st)) throw InputError(path, "cannot open " + what + ": is a directory");
  if (!fs::is_regular_file(st) && !fs::is_fifo(st)) {
    const char* kind = fs::is_character_file(st) ? "a character device"
                       : fs::is_block_file(st)   ? "a block device"
                       : fs::is_socket(st)       ? "a socket"
                                                 : "not a file";
    throw InputError(path, "cannot open " + what + ": " + kind + ", not a regular file");
  }
  if (fs::is_fifo(st)) return read_fifo(path, what, max_bytes, fifo_wait_s);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open " + what + ": " + std::strerror(errno));
  // Read in chunks so that a pipe that never ends stops at the bound instead of exhausting memory.
  std::string text;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    if (text.size() + static_cast<std::size_t>(in.gcount()) > max_bytes)
      throw InputError(path, what + " is larger than " + std::to_string(max_bytes >> 20) + " MiB");
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw InputError(path, "cannot read " + what);
  return text;
}

void write_file_atomic(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  // The rename below would replace whatever is there: never a folder, a device or a FIFO
  // (`--out /dev/null` run as root must not turn /dev/null into a regular file).
  {
    std::error_code ec;
    const fs::file_status st = fs::status(target, ec);
    if (fs::exists(st) && !fs::is_regular_file(st))
      throw InputError(path,
                       fs::is_directory(st) ? "is a folder, expected a file name" : "exists and is not a regular file");
  }
  std::random_device rd;
  const fs::path tmp = target.parent_path() / (target.filename().string() + ".tmp" + std::to_string(rd()));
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

std::string model_digest(const Model& model) {
  const std::string text = model_to_json(model).dump();
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace mpm
