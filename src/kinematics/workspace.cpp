#include "mpm/kinematics/workspace.hpp"

#include <Eigen/SVD>
#include <limits>

#include "mpm/io/error.hpp"
#include "mpm/kinematics/kinematics.hpp"

namespace mpm {

WorkspaceResult sample_workspace(const Model& model, const WorkspaceOptions& options) {
  if (options.resolution < 2 || options.resolution > 400)
    throw InputError("resolution", "must lie in [2, 400], got " + std::to_string(options.resolution));
  const int n = options.resolution;
  WorkspaceResult res;
  res.resolution = n;
  const double inf = std::numeric_limits<double>::infinity();
  res.box_min = Vector3::Constant(inf);
  res.box_max = Vector3::Constant(-inf);
  const Vector3 lo = model.limits.q_min.tail<3>(), hi = model.limits.q_max.tail<3>();
  auto grid = [n](double a, double b, int i) { return a + (b - a) * i / (n - 1); };
  // Bounding box from FK over a joint grid (the limits bound the joints, not the positions).
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Vector3 th(grid(lo[0], hi[0], i), grid(lo[1], hi[1], j), grid(lo[2], hi[2], k));
        const DeltaFkResult fk = delta_fk(model, th);
        if (!fk.ok) continue;
        res.box_min = res.box_min.cwiseMin(fk.platform);
        res.box_max = res.box_max.cwiseMax(fk.platform);
      }
  if (!(res.box_min.array() <= res.box_max.array()).all()) return res;  // no assembly at all
  Data data(model);
  const BasePose base;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        ++res.grid_points;
        const Vector3 p(grid(res.box_min[0], res.box_max[0], i), grid(res.box_min[1], res.box_max[1], j),
                        grid(res.box_min[2], res.box_max[2], k));
        const DeltaIkResult ik = delta_ik(model, p);
        if (!ik.reachable) continue;
        Vector5 q;
        q << 0, 0, ik.theta;
        data.platform = p;
        data.pose = world_pose(model, base, p);
        jacobian(model, data, base, q);
        kinematic_indices(model, data);
        Eigen::JacobiSVD<Matrix3> svd(data.Jp);
        // A copy: through a reference GCC 12 warns maybe-uninitialized inside JacobiSVD (a false
        // positive) and -Werror stops the build.
        const Vector3 sv = svd.singularValues();  // NOLINT(performance-unnecessary-copy-initialization)
        const double cp = sv[2] > 0 ? sv[0] / sv[2] : inf;
        res.points.push_back({p, ik.theta, data.condition_number, cp, data.singularity});
      }
  return res;
}

}  // namespace mpm
