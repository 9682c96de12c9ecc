#pragma once
/// \file
/// Closed-loop simulation of the task-space controller (thesis 5.3.2): fixed-step RK4 on the
/// full state (base pose, q, qdot, self-motion coordinate), the base pose integrated from the
/// wheel rates. The loci are ours (the thesis does not print them; docs/dynamics.md):
///  - line:     the base drives straight at 3 cm/s (phi_d = 0) while the Delta adds a lateral
///              4 mm/s and a vertical 2 mm/s drift;
///  - parabola: the base drives a 0.3 m-radius arc at 3 cm/s with phi_d = 0.1 t (the locus of P is
///              parabola-like, y ~ t^2 at first) while the Delta adds a 1 cm vertical oscillation;
///  - hold:     the pose stays at the start (for the thesis's condition-number experiment, where
///              only the self-motion qdot_s moves the robot: the base rolls, the Delta compensates).
/// Both start at the home configuration q = [0, 0, 1.15, 1.15, 1.15], base at the origin, with
/// the desired pose offset by `initial_error`.
#include <vector>

#include "mpm/control/task_space.hpp"

namespace mpm {

enum class Scenario { line, parabola, hold };
const char* to_string(Scenario s);

struct SimulationOptions {
  Scenario scenario = Scenario::line;
  double duration = 10;  ///< s
  double dt = 1e-3;      ///< RK4 step
  ControllerGains gains;
  /// Secondary rate qdot_s (each component) of the self-motion, as in the thesis's condition-number
  /// experiment (Fig. 5.6/5.7: 0.001 and 0.0001); the null coordinate tracks xdot_n = n^T qdot_s.
  double self_motion_rate = 0;
  /// Gain of the joint-limit-avoidance secondary task added to qdot_s (docs/kinematics.md): it
  /// keeps the Delta near the middle of its range while the base does the travelling. Without
  /// it the minimum-norm solution lets the Delta drift out of its workspace on long loci.
  double joint_limit_gain = 200;
  Vector5 q_home = (Vector5() << 0, 0, 1.15, 1.15, 1.15).finished();
  Vector3 initial_error = Vector3(0.01, -0.01, 0.005);  ///< desired minus actual P at t = 0 (m)
  int sample_every = 10;                                ///< record every k-th step
};

struct SimulationSample {
  double t = 0;
  BasePose base;
  Vector5 q, qd, tau;
  Vector4 pose, pose_desired;
  double position_error = 0;  ///< |P_d - P|
  double heading_error = 0;   ///< phi_d - phi (wrapped)
  double condition_number = 0;
};

struct SimulationResult {
  std::vector<SimulationSample> samples;
  double max_position_error = 0;
  double final_position_error = 0;
  double final_heading_error = 0;
  double max_heading_error = 0;
  double max_condition_number = 0;
  double final_condition_number = 0;
  /// Largest amount by which any joint left [q_min, q_max] (0: the limits held). The simulator
  /// does not enforce the limits; it reports them.
  double max_joint_limit_violation = 0;
};

/// Desired extended pose, rate and acceleration of a scenario at time t (self-motion part 0).
TaskReference scenario_reference(const Model& model, const SimulationOptions& options, double t);

/// Runs the closed loop. Throws InputError on bad options or when the robot leaves the workspace.
SimulationResult simulate(const Model& model, const SimulationOptions& options);

}  // namespace mpm
