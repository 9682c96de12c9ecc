#pragma once
/// \file
/// Workspace sampler: a Cartesian grid over the bounding box of the Delta's reachable set (within
/// the joint limits), each point tested by IK and annotated with conditioning.
#include <vector>

#include "mpm/model/data.hpp"

namespace mpm {

struct WorkspacePoint {
  Vector3 platform;                  ///< in frame B
  Vector3 theta;                     ///< IK solution
  double condition_number;           ///< of the 4x5 MPM Jacobian J (base heading irrelevant)
  double condition_number_parallel;  ///< of J_p
  Singularity singularity;
};

struct WorkspaceOptions {
  int resolution = 15;  ///< grid points per axis (>= 2)
};

struct WorkspaceResult {
  Vector3 box_min = Vector3::Zero();
  Vector3 box_max = Vector3::Zero();
  int resolution = 0;
  int grid_points = 0;
  std::vector<WorkspacePoint> points;  ///< reachable grid points
};

/// The box is the bounding box of FK over a joint-space grid of the same resolution.
WorkspaceResult sample_workspace(const Model& model, const WorkspaceOptions& options);

}  // namespace mpm
