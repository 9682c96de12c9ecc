#pragma once
/// \file
/// JSON forms of the library's results (the CLI's --json output, SPEC §7 names).
#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "mpm/control/simulation.hpp"
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/kinematics/workspace.hpp"
#include "mpm/trajectory/cycloid.hpp"
#include "mpm/model/data.hpp"

namespace mpm {

/// Non-finite numbers become null (JSON has no inf/NaN).
nlohmann::json json_number(double v);
nlohmann::json json_vector(const Eigen::Ref<const Eigen::VectorXd>& v);
/// Row-major list of rows.
nlohmann::json json_matrix(const Eigen::Ref<const Eigen::MatrixXd>& m);

/// The resolved robot: `geometry`, `inertia`, `limits` (SPEC §7 field names), `friction`, ...
nlohmann::json model_to_json(const Model& model);

/// A short fingerprint of the resolved robot (16 hex digits, FNV-1a of model_to_json's dump):
/// learned models and datasets record it, so that they refuse a robot they were not made for.
std::string model_digest(const Model& model);

/// `platform`, `pose`, `jacobian`, `jacobian_parallel`, `det_a`, `det_b`, `singularity`,
/// `condition_number`, `manipulability`, `null_space` (after kinematic_analysis).
nlohmann::json kinematics_to_json(const Data& data);

nlohmann::json workspace_to_json(const WorkspaceResult& ws);

/// `duration`, `per_joint`, `binding`, torque report and `samples` (t, q, qd, qdd, qddd, tau, ...).
nlohmann::json profile_to_json(const CycloidProfile& profile, const ProfileTorques& torques);

/// `model`, `tau`, `mass_matrix`, `gravity`, `coriolis`, `friction`, `energy` (+ kinetic and
/// potential; null for the thesis variants) at (q, qd) with dyn filled by dynamics_terms.
nlohmann::json dynamics_to_json(const Model& model, DynamicsData& dyn, const Vector5& q, const Vector5& qd,
                                const Vector5& tau);

/// The options echoed, the error summary and the recorded `samples`.
nlohmann::json simulation_to_json(const SimulationOptions& options, const SimulationResult& result);

/// Input files larger than this are refused (read_input_file): a task, robot, result or model
/// file is kilobytes to megabytes; datasets pass their own, larger bound.
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{256} << 20;  // 256 MiB

/// The whole content of the input file `path` (`what` names it in messages: "task file"). Throws
/// InputError naming the path when it cannot be opened or read (with the system's reason), when
/// it is a folder, or a device or socket rather than a regular file or a pipe (/dev/zero or
/// /dev/urandom would never end), or when it holds more than `max_bytes`. A FIFO (e.g. a shell's
/// `<(...)`) is read to its end; one that no process opens for writing within `fifo_wait_s`
/// seconds is an error rather than a wait without end.
std::string read_input_file(const std::string& path, const std::string& what,
                            std::size_t max_bytes = kMaxInputFileBytes, double fifo_wait_s = 30);

/// Writes `text` to `path` atomically (a temporary file in the same folder, then rename), so a
/// failed run never leaves a half-written file. Throws InputError on failure.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace mpm
