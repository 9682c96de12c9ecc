#pragma once
/// \file
/// A plan, tracked (issue 7 item 5; docs/dynamics.md §8): a planned trajectory (the knots of a
/// plan result, SPEC §7) run through the closed loop in joint space.
///
/// Two robots take part. The *planning* robot is the one the plan was made with: the controller
/// knows only it, so it gives the feedforward and the model of the computed-torque law. The
/// *simulated* robot is the plant (e.g. the same robot with joint friction or a heavier
/// platform): forward dynamics of it are integrated, and its torque limits are the ones checked.
///
/// Control law, with e = q_d - q and v = qdd_d + K_D edot + K_P e:
///   tau = tau_ff(t) + [ID(q, qd, v) - ID(q_d, qd_d, qdd_d)] = ID(q, qd, v),
/// ID the planning robot's inverse dynamics and tau_ff = ID(q_d, qd_d, qdd_d) the planned torque
/// (equal to the knots' `tau` at the knots). With zero error the feedback part is exactly zero;
/// when both robots are the same the closed loop is edd + K_D edot + K_P e = 0 exactly.
///
/// The desired motion between knots is the discretisation's own interpolation
/// (planning::interval_state, the base by integrate_base_polynomial), as in planning::sample_plan.
/// The RK4 steps are aligned with the knots: each interval is cut into equal steps no longer than
/// `dt`, so no step straddles the jump of qdd (piecewise_constant) or of the jerk (piecewise_linear).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mpm/planning/planner.hpp"

namespace mpm {

struct TrackingOptions {
  double dt = 1e-3;  ///< largest RK4 step (s)
  /// K_P = kp I, K_D = kd I. Defaults: a double pole at -20 rad/s (critically damped, time
  /// constant 50 ms against plans of about 1 s). A model error leaves an error of about
  /// M^-1 (torque error) / kp, and the joint inertias are small (M_ii ~ 0.05 kg m^2), so the
  /// thesis's task-space kp = 25 would leave ~0.15 rad for a 25 % heavier platform
  /// (docs/dynamics.md §8).
  double kp = 400;
  double kd = 40;
  Vector5 initial_offset = Vector5::Zero();  ///< q(0) - q_d(0) (rad); qd(0) = qd_d(0)
  double hold = 0;                           ///< seconds simulated after the plan's end, the final knot held (qd_d = 0)
  int sample_every = 1;                      ///< record every k-th step (the first and the last always)
};

struct TrackingSample {
  double t = 0;
  Vector5 q_desired = Vector5::Zero(), qd_desired = Vector5::Zero(), q = Vector5::Zero(), qd = Vector5::Zero();
  Vector5 tau = Vector5::Zero();              ///< applied torque
  Vector5 tau_feedforward = Vector5::Zero();  ///< planned torque ID(q_d, qd_d, qdd_d) of the planning robot
  BasePose base_desired, base;
  Vector4 pose_desired = Vector4::Zero(),
          pose = Vector4::Zero();  ///< world [x, y, z, phi] of P (desired: planning robot's FK)
  double position_error = 0;       ///< |P_d - P| (m)
  double heading_error = 0;        ///< phi_d - phi, wrapped (rad)
};

struct TrackingResult {
  std::vector<TrackingSample> samples;
  double duration = 0;  ///< simulated time: the plan's duration plus `hold`
  double plan_duration = 0;
  long steps = 0;  ///< RK4 steps taken
  // Joint error e = q_d - q over every step (RMS: time-weighted, trapezoidal).
  Vector5 joint_error_rms = Vector5::Zero(), joint_error_max = Vector5::Zero();
  Vector5 final_joint_error = Vector5::Zero(), final_joint_rate_error = Vector5::Zero();
  /// Errors at the plan's end time (before the hold), for comparison with the final ones.
  Vector5 joint_error_at_plan_end = Vector5::Zero();
  double position_error_at_plan_end = 0;
  // End-effector errors (m, rad).
  double max_position_error = 0, rms_position_error = 0, final_position_error = 0;
  double max_heading_error = 0, final_heading_error = 0;
  // Torques against the simulated robot's limits.
  Vector5 max_abs_tau = Vector5::Zero();
  Vector5 max_torque_excess = Vector5::Zero();  ///< max over time of max(tau - tau_max, tau_min - tau, 0)
  /// What counts as exceeded: the planner's own "active" band, 1e-4 max(1, |bound|) (the larger
  /// bound of the joint), so that a plan on its limits to solver tolerance is not "exceeded".
  Vector5 torque_tolerance = Vector5::Zero();
  bool torque_limits_exceeded = false;            ///< some max_torque_excess > torque_tolerance
  Vector5 max_feedback_torque = Vector5::Zero();  ///< max over time of |tau - tau_ff|
  /// Largest amount by which any joint left [q_min, q_max] of the simulated robot (0: held).
  double max_joint_limit_violation = 0;
};

/// Desired state of a plan at time t (clamped to [0, T]): the discretisation's interpolation.
struct PlanState {
  Vector5 q = Vector5::Zero(), qd = Vector5::Zero(), qdd = Vector5::Zero();
  BasePose base;
};
PlanState plan_state(const Model& plan_model, const planning::PlanResult& plan, double t);

/// 1e-4 max(1, |tau_min|, |tau_max|) per joint: TrackingResult::torque_tolerance.
Vector5 torque_tolerance(const Model& robot);

/// Checks that a plan result can be tracked, naming `source` and the field in the InputError:
/// at least two knots; every number finite (a null in the file is NaN); t_0 = 0, h_k > 0 and
/// t_{k+1} = t_k + h_k; a known discretisation; each knot's (q, qd) following from the previous
/// one by that interpolation; and the knots' torques equal to the planning robot's inverse
/// dynamics (otherwise the plan was made with another robot: pass that one as plan_model).
void validate_plan_for_tracking(const Model& plan_model, const planning::PlanResult& plan, const std::string& source);

/// Runs the closed loop (validate_plan_for_tracking first). Throws InputError for bad options,
/// a simulated robot that is not `coupled`, or when the Delta leaves its workspace (naming t).
TrackingResult track_plan(const Model& plan_model, const Model& robot, const planning::PlanResult& plan,
                          const TrackingOptions& options);

/// Reads a result file written by `mpm plan --out` (DIR/trajectory.json) with
/// plan_result_from_json; InputError("<path>", reason) for an unreadable, empty, truncated or
/// malformed file, and "<path>: <field>" for a bad field.
planning::PlanResult read_plan_result_file(const std::string& path);

/// The --json object of `mpm simulate --trajectory` (fields in docs/dynamics.md §8); non-finite
/// numbers as null.
nlohmann::json tracking_to_json(const std::string& trajectory, const planning::PlanResult& plan, const Model& robot,
                                const TrackingOptions& options, const TrackingResult& result);

/// Header of tracking_csv: t, q_des_*, q_*, qd_des_*, qd_*, tau_*, tau_ff_*, e_*, x_des, y_des,
/// z_des, phi_des, x, y, z, phi, position_error, heading_error (* = thL thR th1 th2 th3).
std::string tracking_csv_header();

/// One row per recorded sample, 17 significant digits.
std::string tracking_csv(const TrackingResult& result);

}  // namespace mpm
